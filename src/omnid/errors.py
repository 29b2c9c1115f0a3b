"""Exception hierarchy shared by the pure core.

Every error the library raises on bad input derives from :class:`OmnidError`, so a node or a tool
can catch one class and print one line.  Each module defines its own subclass naming the idea
that failed (an unreachable pose, a bad parameter, a singular grasp layout).
"""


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
