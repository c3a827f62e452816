"""The optional compiler (numba) for the project's compiled kernels.

When numba is installed (``pip install "scarlet-aggregates[fast]"``), :func:`compiled`
compiles a kernel written in plain Python; without it (or with ``SCARLET_NO_JIT=1`` set)
it gives ``None`` and the callers run their pure-numpy reference paths, which the
compiled kernels are tested against.

numba itself (about a third of a second to import) is imported by :func:`compiled` only,
that is when a module of kernels is imported; :data:`AVAILABLE` is known without it. The
modules that hold kernels are imported where a kernel is about to run, so that a process
that runs none (a config check, a small build) never loads numba.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from importlib.util import find_spec
from typing import Any

#: True when compiled kernels are in use (numba installed, ``SCARLET_NO_JIT`` not set).
AVAILABLE = not os.environ.get("SCARLET_NO_JIT") and find_spec("numba") is not None


def compiled(function: Callable[..., Any], **options: Any) -> Any:
    """``function`` compiled in nopython mode (cached on disk), or ``None`` without numba.

    Parameters
    ----------
    function
        A kernel in the subset of Python that numba compiles.
    **options
        Further options of ``numba.njit`` (e.g. ``inline="always"``).
    """
    if not AVAILABLE:
        return None
    import numba

    return numba.njit(cache=True, **options)(function)
