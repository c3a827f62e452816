"""Atomic file output: write to a temporary file in the same folder, then rename.

A reader never sees a half-written file, and an interrupted run leaves the previous
version (or nothing) in place. A write that the file system refuses (the disk full, a
read-only or forbidden folder) raises :class:`~scarlet.errors.FileWriteError`, naming
the file, what went wrong and, for a full disk, the space needed and the space free;
the file's previous version is left whole.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from scarlet.errors import FileWriteError

#: errno values of a full disk (ENOSPC) or quota (EDQUOT), which freeing space cures.
_FULL = {errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)}
_FORBIDDEN = {errno.EACCES, errno.EPERM}


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def _size(n_bytes: int) -> str:
    value = float(n_bytes)
    for unit in ("bytes", "kB", "MB", "GB"):
        if value < 1000 or unit == "GB":
            return f"{value:.0f} {unit}" if unit == "bytes" else f"{value:.1f} {unit}"
        value /= 1000
    raise AssertionError("unreachable")


def _free_space(folder: Path) -> int | None:
    try:
        return shutil.disk_usage(folder).free
    except OSError:
        return None


def write_error(target: Path, exc: OSError, needed: int | None = None) -> FileWriteError:
    """The :class:`FileWriteError` for an ``OSError`` raised while writing ``target``.

    Parameters
    ----------
    target
        The file (or folder) being written.
    exc
        What the file system said.
    needed
        Bytes the file needs (for a full disk), if known.
    """
    folder = target.parent
    if exc.errno in _FULL:
        free = _free_space(folder)
        amount = f"needs {_size(needed)}" if needed is not None else "needs more space"
        left = f", {_size(free)} free" if free is not None else ""
        text = (
            f"{target}: cannot write: the disk is full ({amount}{left} in {folder}); "
            "free some space and run the same command again to continue"
        )
    elif exc.errno == errno.EROFS:
        text = f"{target}: cannot write: {folder} is on a read-only file system; use another folder"
    elif exc.errno in _FORBIDDEN:
        text = f"{target}: cannot write: permission denied in {folder}; use another folder"
    else:
        text = f"{target}: cannot write ({exc.strerror or exc})"
    return FileWriteError(exc.errno or 0, text, str(target))


def make_folder(folder: str | os.PathLike[str]) -> Path:
    """Create ``folder`` (and its parents) if needed; :class:`FileWriteError` if it cannot."""
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise FileWriteError(
            errno.EEXIST, f"{path}: exists and is not a folder", str(path)
        ) from None
    except OSError as exc:
        raise write_error(path, exc) from None
    return path


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], size: int | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    Parameters
    ----------
    path
        Final destination. Its folder is created if needed.
    size
        The file's size in bytes, if known (named in the message of a full disk;
        otherwise the size written before the disk filled is named).

    Yields
    ------
    Path
        A temporary file path with the same suffix as ``path`` (some writers pick the
        format from the suffix). If the block raises, the temporary file is removed and
        ``path`` is left untouched.

    Raises
    ------
    FileWriteError
        If the file system refuses the write (full, read-only, forbidden).
    """
    target = Path(path)
    make_folder(target.parent)
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=target.parent
        )
    except OSError as exc:
        raise write_error(target, exc, size) from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp makes the file private (0600); give it the permissions of a normal file.
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, target)
    except OSError as exc:
        if not isinstance(exc, FileWriteError):
            written = tmp.stat().st_size if tmp.is_file() else None
            tmp.unlink(missing_ok=True)
            raise write_error(target, exc, size if size is not None else written) from None
        tmp.unlink(missing_ok=True)
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_all(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` with unbuffered ``os.write`` calls, then fsync."""
    fd = os.open(path, os.O_WRONLY | os.O_TRUNC)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
        os.fsync(fd)
    finally:
        os.close(fd)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path, len(data)) as tmp:
        _write_all(tmp, data)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")
