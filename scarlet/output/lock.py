"""One process at a time per output folder: an exclusive lock held while it writes.

Two ``scarlet build`` (or ``scarlet sweep``, ``fit``, ``validate``) processes started on
the same output folder would interleave their files; with the lock the second one
refuses at once with a clear message and the first finishes alone.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

from scarlet.errors import ScarletError
from scarlet.files import atomic


def lock_path(folder: str | Path, what: str) -> Path:
    """The lock file of ``what`` (``"build"``, ``"sweep"``, ...) in ``folder``."""
    return Path(folder) / f".{what}.lock"


@contextlib.contextmanager
def folder_lock(folder: str | Path, what: str = "sweep") -> Iterator[None]:
    """Hold an exclusive lock on an output folder, so two runs never share it.

    The lock is an OS file lock (:mod:`filelock`: ``fcntl`` on POSIX, ``msvcrt`` on
    Windows), released if the process dies (even by SIGKILL).

    Parameters
    ----------
    folder
        The output folder (created if needed).
    what
        What runs in it (``"build"``, ``"sweep"``, ...): names the lock file and the
        message.

    Raises
    ------
    ScarletError
        If another process holds the lock.
    FileWriteError
        If the folder cannot be created or written (read-only, full).
    """
    from filelock import FileLock, Timeout

    path = lock_path(atomic.make_folder(folder), what)
    lock = FileLock(path, timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise ScarletError(
            f"{folder}: another {what} is running in this folder; wait for it to finish "
            "or use another --out folder"
        ) from None
    except OSError as exc:
        raise atomic.write_error(path, exc) from None
    try:
        yield
    finally:
        lock.release()
