"""The optional compiler (numba) of the packages' compiled kernels.

Kernels are compiled when numba is installed (``pip install "scarlet-aggregates[fast]"``)
and keep a pure-numpy reference path; ``SCARLET_NO_JIT=1`` forces the numpy path.
"""

from __future__ import annotations

import os
from types import ModuleType


def numba_or_none() -> ModuleType | None:
    """The numba module, or ``None`` when it is missing or ``SCARLET_NO_JIT`` is set."""
    if os.environ.get("SCARLET_NO_JIT"):
        return None
    try:
        import numba
    except ImportError:  # pragma: no cover - depends on the environment
        return None
    return numba
