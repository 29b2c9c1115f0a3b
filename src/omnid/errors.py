"""Exception hierarchy shared by the pure core.

Every error the library raises on bad input derives from :class:`OmnidError`, so a node or a tool
can catch one class and print one line.  Each module defines its own subclass naming the idea
that failed (an unreachable pose, a bad parameter, a singular grasp layout).
"""
import os
import stat


class OmnidError(ValueError):
    """Base class of every error omnid raises on bad input or an impossible request."""


def one_line(text: object, limit: int = 300) -> str:
    """An error's text (or an exception's) for a one-line message: its whitespace, newlines
    included, collapsed to single spaces and cut at ``limit`` characters; an empty text gives
    the exception's class name."""
    joined = " ".join(str(text).split())
    if not joined and isinstance(text, BaseException):
        joined = type(text).__name__
    return joined if len(joined) <= limit else joined[:limit - 3] + "..."


def unreadable(path: str, what: str = "file") -> str:
    """Why ``path`` cannot be read as a ``what`` (a bag, a YAML file), '' when it is a regular
    file: "cannot read: no such file", "cannot read: a directory, not a bag" (a FIFO would
    block the open)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "cannot read: no such file"
    except OSError as e:
        return "cannot read: %s" % (e.strerror or e)
    if stat.S_ISREG(mode):
        return ""
    kind = "a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(
        mode) else "not a regular file"
    return "cannot read: %s, not a %s" % (kind, what)
