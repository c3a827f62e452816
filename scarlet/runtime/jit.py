"""The optional compiler (numba) for the project's compiled kernels.

When numba is installed (``pip install "scarlet-aggregates[fast]"``), :func:`compiled` compiles a
kernel written in plain Python; without it (or with ``SCARLET_NO_JIT=1`` set) it gives
``None`` and the callers run their pure-numpy reference paths, which the compiled
kernels are tested against.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

try:
    if os.environ.get("SCARLET_NO_JIT"):
        raise ImportError("disabled by SCARLET_NO_JIT")
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

#: True when compiled kernels are in use.
AVAILABLE = numba is not None


def compiled(function: Callable[..., Any], **options: Any) -> Any:
    """``function`` compiled in nopython mode (cached on disk), or ``None`` without numba.

    Parameters
    ----------
    function
        A kernel in the subset of Python that numba compiles.
    **options
        Further options of ``numba.njit`` (e.g. ``inline="always"``).
    """
    if numba is None:
        return None
    return numba.njit(cache=True, **options)(function)
