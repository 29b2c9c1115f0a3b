"""Exception hierarchy shared by the pure core.

Every error the library raises on bad input derives from :class:`OmnidError`, so a node or a tool
can catch one class and print one line.  Each module defines its own subclass naming the idea
that failed (an unreachable pose, a bad parameter, a singular grasp layout).
"""


class OmnidError(ValueError):
    """Base class of every error omnid raises on bad input or an impossible request."""
