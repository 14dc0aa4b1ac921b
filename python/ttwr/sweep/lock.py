"""One sweep per output folder at a time: an exclusive lock on ``OUT/.ttwr-sweep.lock``.

The lock is the operating system's (``flock``), so it is released by the kernel when its
holder dies, however it dies: a killed sweep never leaves a folder locked. The file holds the
holder's description (pid, host, start time) for the error the second sweep gets, and is
removed when the holder ends. Removing a lock file races with a process that opened it just
before: after locking, the holder checks that the path still names the file it locked, and
starts over if not.
"""

from __future__ import annotations

import datetime
import os
import socket
from pathlib import Path
from types import TracebackType

from ttwr import _ttwr

LOCK_FILE = ".ttwr-sweep.lock"
"""The lock file of a sweep folder."""

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: an exclusively created file instead
    fcntl = None  # type: ignore[assignment]


class FolderLock:
    """The exclusive lock of a sweep folder; :meth:`acquire` refuses with one line naming
    the holder when another sweep has it."""

    def __init__(self, folder: str | os.PathLike[str]):
        self.path = Path(folder) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Takes the lock, or raises :class:`ttwr.TtwrError` naming the sweep that holds it."""
        while self._fd is None:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | _exclusive(), 0o644)
            except FileExistsError:  # pragma: no cover - Windows: the file is the lock
                raise self._held(self.path.read_text(errors="replace").strip()) from None
            if not _lock(fd):
                holder = _read(fd)
                os.close(fd)
                raise self._held(holder)
            if _same_file(fd, self.path):
                self._fd = fd
            else:  # the previous holder removed the file between our open and our lock
                os.close(fd)
        os.ftruncate(self._fd, 0)
        os.write(self._fd, _holder().encode())
        return self

    def _held(self, holder: str) -> _ttwr.TtwrError:
        return _ttwr.TtwrError(
            f"{self.path.parent}: in use by another sweep ({holder or 'holder unknown'}); "
            "wait for it to end, or use another output folder"
        )

    def release(self) -> None:
        """Removes the lock file and releases the lock (a second call does nothing)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()


def _exclusive() -> int:
    return os.O_EXCL if fcntl is None else 0


def _lock(fd: int) -> bool:
    """Whether the exclusive lock was taken (without waiting)."""
    if fcntl is None:  # pragma: no cover - the exclusive create was the lock
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _same_file(fd: int, path: Path) -> bool:
    try:
        here = path.stat()
    except FileNotFoundError:
        return False
    mine = os.fstat(fd)
    return (here.st_dev, here.st_ino) == (mine.st_dev, mine.st_ino)


def _read(fd: int) -> str:
    try:
        text = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
    except OSError:
        text = ""
    return text or "a process that has not written its name yet"


def _holder() -> str:
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    return f"pid {os.getpid()} on {socket.gethostname()} since {now}"
