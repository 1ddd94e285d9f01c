"""An exclusive lock on a results folder, so two runners never write the same store."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from bench.errors import InputError


class FolderLock:
    """``with FolderLock(folder):`` holds an exclusive ``flock`` on the folder itself.

    The lock goes with the process (also when it is killed) and leaves no file behind.

    Raises
    ------
    InputError
        on entry, if another process holds the lock.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self._fd: int | None = None

    def __enter__(self) -> "FolderLock":
        fd = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(f"{self.folder} is in use by another trajbench run; wait for it to finish "
                             "or choose another --out") from None
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)
        self._fd = None
