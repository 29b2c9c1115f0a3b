"""A pseudo-terminal that stands in for a USB-RS485 adapter, behind a stable symlink.

``PtyPort(link_path)`` opens a pty pair, sets the slave raw (no echo, no newline translation,
8-bit clean), makes the master non-blocking and points ``link_path`` at the slave
(/dev/pts/N), so the host opens ``link_path`` with pyserial as it would /dev/ttyUSB0.  The port
keeps its own slave descriptor open, so the pty outlives the host closing and reopening it.
``reopen()`` replaces the pair (a re-plugged adapter: the host's old descriptor fails, the link
path works again); ``close()`` closes both ends and removes the link.

Writes never block: when the host does not read and the pty's buffer is full, the rest of that
frame is dropped and counted (``frames_dropped``, ``bytes_dropped``).
"""
import errno
import fcntl
import itertools
import os
import termios
import tty

from omnid.errors import OmnidError

_temp_names = itertools.count()


class PtyError(OmnidError):
    """A bad link path (e.g. an existing file that is not a symlink), or use of a closed port."""


def _point_link(link_path: str, target: str) -> None:
    """Make ``link_path`` a symlink to ``target`` atomically, creating parent directories."""
    parent = os.path.dirname(os.path.abspath(link_path))
    temp = os.path.join(parent, ".%s.%d.%d.tmp" % (os.path.basename(link_path), os.getpid(),
                                                   next(_temp_names)))
    try:  # (a file where a folder of the path belongs, a read-only folder: one line, no trace)
        os.makedirs(parent, exist_ok=True)
        os.symlink(target, temp)
    except OSError as e:
        raise PtyError("%s: cannot make the link there: %s" % (link_path, e.strerror or e))
    try:
        os.replace(temp, link_path)
    except OSError:
        os.unlink(temp)
        raise


class PtyPort:
    """One emulated serial port: a pty pair and the stable symlink ``link_path`` to its slave."""

    def __init__(self, link_path: str) -> None:
        if not isinstance(link_path, str) or not link_path:
            raise PtyError("link_path: expected a file path, got %r" % (link_path,))
        if os.path.lexists(link_path) and not os.path.islink(link_path):
            raise PtyError("link_path %s: exists and is not a symlink; refusing to replace it"
                           % link_path)
        self.link_path = link_path
        self._master = -1
        self._slave = -1
        self._slave_name = ""
        self.frames_dropped = 0
        self.bytes_dropped = 0
        self.bytes_written = 0
        self.bytes_read = 0
        self.reopen()

    @property
    def is_open(self) -> bool:
        return self._master >= 0

    @property
    def master_fd(self) -> int:
        """The master's file descriptor (-1 while closed)."""
        return self._master

    def fileno(self) -> int:
        if self._master < 0:
            raise PtyError("port %s: closed" % self.link_path)
        return self._master

    @property
    def slave_name(self) -> str:
        """/dev/pts/N of the current pair ("" while closed)."""
        return self._slave_name

    def reopen(self) -> None:
        """Open a new pty pair and point the link at it; the old pair, if any, is closed."""
        master, slave = os.openpty()
        try:
            tty.setraw(slave, termios.TCSANOW)  # no echo, no line editing, no translation
            flags = fcntl.fcntl(master, fcntl.F_GETFL)
            fcntl.fcntl(master, fcntl.F_SETFL, flags | os.O_NONBLOCK)
            name = os.ttyname(slave)
            _point_link(self.link_path, name)
        except BaseException:
            os.close(master)
            os.close(slave)
            raise
        self._close_fds()
        self._master, self._slave, self._slave_name = master, slave, name

    def close(self) -> None:
        """Close both ends and remove the link (if it still points at this port)."""
        name = self._slave_name
        self._close_fds()
        try:
            if name and os.path.islink(self.link_path) and os.readlink(self.link_path) == name:
                os.unlink(self.link_path)
        except OSError:
            pass

    def _close_fds(self) -> None:
        for fd in (self._master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = -1
        self._slave_name = ""

    def read(self, max_bytes: int = 4096) -> bytes:
        """What the host wrote, without blocking (b"" if nothing)."""
        fd = self.fileno()
        try:
            data = os.read(fd, max_bytes)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError as e:
            if e.errno == errno.EIO:  # no slave open; cannot happen while we hold ours
                return b""
            raise
        self.bytes_read += len(data)
        return data

    def write(self, data: bytes) -> int:
        """Write one frame without blocking; returns the bytes written.

        If the pty's buffer fills (the host is not reading), the rest of the frame is dropped
        and counted.
        """
        fd = self.fileno()
        view = memoryview(bytes(data))
        written = 0
        while written < len(view):
            try:
                n = os.write(fd, view[written:])
            except InterruptedError:
                continue
            except (BlockingIOError, OSError) as e:
                if isinstance(e, BlockingIOError) or e.errno in (errno.EAGAIN, errno.EIO):
                    self.frames_dropped += 1
                    self.bytes_dropped += len(view) - written
                    break
                raise
            written += n
        self.bytes_written += written
        return written

    def __enter__(self) -> "PtyPort":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return "PtyPort(%r -> %r)" % (self.link_path, self._slave_name or "closed")
