r"""On-disk cache for per-shape preprocessing (sphere packings, convex parts).

Entries are ``.npz`` files keyed by a hash of the shape's content and the parameters
that produced them, so a changed file or a changed option never returns a stale entry.
The folder is ``$SCARLET_CACHE_DIR`` if set, else the platform's user cache folder
(:func:`platformdirs.user_cache_dir`: ``~/.cache/scarlet`` on Linux,
``~/Library/Caches/scarlet`` on macOS, ``%LOCALAPPDATA%\scarlet\Cache`` on Windows).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.files import atomic


def default_cache_dir() -> Path:
    """Return the cache folder: ``$SCARLET_CACHE_DIR`` or the platform's user cache folder."""
    env = os.environ.get("SCARLET_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    from platformdirs import user_cache_path

    return user_cache_path("scarlet", appauthor=False)


def cache_key(*parts: Any) -> str:
    """Hash JSON-serialisable ``parts`` into a stable hexadecimal key."""
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


class ArrayCache:
    """A folder of ``.npz`` entries for one kind of preprocessing.

    Parameters
    ----------
    namespace
        Sub-folder name, e.g. ``"spheres"`` or ``"coacd"``.
    root
        Cache root; ``None`` uses :func:`default_cache_dir`. ``False`` disables the
        cache (every lookup misses and nothing is written).
    """

    def __init__(self, namespace: str, root: str | os.PathLike[str] | bool | None = None):
        self.enabled = root is not False
        base = default_cache_dir() if root is None or isinstance(root, bool) else Path(root)
        self.folder = base / namespace

    def path(self, key: str) -> Path:
        """Return the file path of entry ``key``."""
        return self.folder / f"{key}.npz"

    def load(self, key: str) -> dict[str, np.ndarray] | None:
        """Return the arrays stored under ``key``, or ``None`` on a miss.

        A corrupt entry (e.g. from a full disk) counts as a miss.
        """
        if not self.enabled:
            return None
        file = self.path(key)
        if not file.is_file():
            return None
        try:
            with np.load(file, allow_pickle=False) as data:
                return {name: data[name] for name in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError):
            return None

    def save(self, key: str, arrays: Mapping[str, np.ndarray]) -> None:
        """Store ``arrays`` under ``key`` atomically (silently skipped if disabled)."""
        if not self.enabled:
            return
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
        # A read-only or full cache folder only costs recomputation next time.
        with contextlib.suppress(OSError):
            atomic.write_bytes(self.path(key), buffer.getvalue())
