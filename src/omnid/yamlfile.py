"""Every YAML the package reads, read one way: bounded, UTF-8, no aliases, no deep nesting.

A hostile file must not hang a loader or raise past it (issue 17: a file that is not UTF-8, a
FIFO, a 100 MB file, a YAML alias bomb, 10 000 levels of nesting each got a traceback or a hang
from some loader).  ``read(path)`` refuses, in one line naming the file:

- what is not a regular file (a FIFO would block the open, a directory has no text);
- a file over ``MAX_BYTES`` (the package's largest is a few kB);
- bytes that are not UTF-8, naming the offset of the first bad one;
- any alias or anchor (the package ships none; ``&a [*a, *a, ...]`` nests into 10^9 nodes);
- nesting deeper than ``MAX_DEPTH`` mappings and sequences (the composer recurses);
- YAML that does not parse, with its line;
- a key given twice in one mapping, with its line (YAML's last-one-wins would silently take
  ``mass: 20`` written under ``mass: 15.6``).

A number with an exponent and no point (``1e308``, ``5e-3``) is a float, as in YAML 1.2 (YAML
1.1, PyYAML's, reads it as text, so ``mass: 1e3`` was "expected a number, got '1e3'").

``loads(text, source)`` does the same for text already in memory (a bag's configuration).
"""
import os
import re
from typing import Any

import yaml

from omnid.errors import OmnidError, one_line, unreadable

MAX_BYTES = 4 * 1024 * 1024
MAX_DEPTH = 32


class YamlFileError(OmnidError):
    """A YAML file or text the package refuses to read, with the file and the reason."""


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses aliases, anchors and duplicate keys, bounds the nesting, and
    reads YAML 1.2's exponent floats."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # (an unhashable key: the constructor says so, with its line)
                break
            if duplicate:
                raise YamlFileError("line %d: key %r given twice in one mapping"
                                    % (key_node.start_mark.line + 1, key))
        return super().construct_mapping(node, deep)

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        line = event.start_mark.line + 1 if event.start_mark is not None else 0
        if isinstance(event, yaml.AliasEvent):
            raise YamlFileError("line %d: an alias (*%s): aliases and anchors are refused"
                                % (line, event.anchor))
        if getattr(event, "anchor", None):
            raise YamlFileError("line %d: an anchor (&%s): aliases and anchors are refused"
                                % (line, event.anchor))
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise YamlFileError("line %d: nested deeper than %d levels" % (line, MAX_DEPTH))
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


_Loader.add_implicit_resolver(  # (copies SafeLoader's resolvers first: SafeLoader is unchanged)
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*(\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def loads(text: str, source: str) -> Any:
    """The YAML ``text`` (from ``source``, for the message) as Python data; YamlFileError."""
    loader = _Loader(text)
    try:
        return loader.get_single_data()
    except YamlFileError as e:
        raise YamlFileError("%s: %s" % (source, e))
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = " line %d:" % (mark.line + 1) if mark is not None else ""
        raise YamlFileError("%s:%s not valid YAML: %s"
                            % (source, where, one_line(getattr(e, "problem", None) or e)))
    except RecursionError:  # (the depth bound comes first; this is the last fence)
        raise YamlFileError("%s: nested too deeply" % source)
    finally:
        loader.dispose()


def read(path: str, max_bytes: int = MAX_BYTES) -> Any:
    """The YAML file at ``path`` as Python data; YamlFileError naming the file otherwise."""
    problem = unreadable(path, "YAML file")
    if problem:
        raise YamlFileError("%s: %s" % (path, problem))
    try:
        st = os.stat(path)
    except OSError as e:  # (gone since)
        raise YamlFileError("%s: cannot read: %s" % (path, e.strerror or e))
    if st.st_size > max_bytes:
        raise YamlFileError("%s: cannot read: %d bytes, more than the %d a YAML file here may be"
                            % (path, st.st_size, max_bytes))
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise YamlFileError("%s: cannot read: %s" % (path, e.strerror or e))
    if len(data) > max_bytes:
        raise YamlFileError("%s: cannot read: more than the %d bytes a YAML file here may be"
                            % (path, max_bytes))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise YamlFileError("%s: not UTF-8 text (byte %d)" % (path, e.start))
    return loads(text, path)
