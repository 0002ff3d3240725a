"""One run per output directory: an advisory lock that names its holder.

``OUT/run.lock`` is locked with ``flock`` for the life of the run, so the lock
ends with the process however it ends (even ``kill -9``): no stale lock to
clean up by hand. The file holds the holder's pid, host and start time, which
a second run quotes when it refuses.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

LOCK_NAME = "run.lock"


class DirectoryBusyError(RuntimeError):
    """Another run holds the output directory; the message names it."""


class RunLock:
    """``with RunLock(out):`` holds ``out`` for this process, or raises DirectoryBusyError."""

    def __init__(self, directory: str | os.PathLike):
        self.path = Path(directory) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> None:
        import fcntl

        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _describe(os.read(fd, 4096))
            os.close(fd)
            raise DirectoryBusyError(
                f"{self.path.parent} is in use by another run ({holder}); wait for it to "
                "finish or choose another --out"
            ) from None
        except BaseException:
            os.close(fd)
            raise
        started = time.strftime("%Y-%m-%d %H:%M:%S %Z", time.localtime())
        holder = {"pid": os.getpid(), "host": socket.gethostname(), "started": started}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder).encode(), 0)
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            os.close(self._fd)  # closing drops the flock
            self._fd = None

    def __enter__(self) -> RunLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _describe(data: bytes) -> str:
    try:
        holder = json.loads(data)
        return f"pid {holder['pid']} on {holder['host']}, started {holder['started']}"
    except (ValueError, KeyError, TypeError):
        return "a run that has not written its details yet"
