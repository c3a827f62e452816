"""Memory estimates before a phase that may not fit (a union, a full-resolution file).

A phase that would need more memory than the machine has is refused up front with a
message that says what it needs, what is available and what to do, instead of being
killed by the kernel half-way (and losing the run).
"""

from __future__ import annotations

import os
from pathlib import Path

from scarlet.errors import ScarletError

_MEMINFO = Path("/proc/meminfo")
#: Share of the available memory a phase may plan to use (the rest is headroom for the
#: interpreter, the other phases' data and the estimate's error).
USABLE_FRACTION = 0.8


def available_bytes() -> int | None:
    """Memory available to a new allocation without swapping.

    ``MemAvailable`` on Linux, free physical pages elsewhere, or ``None`` when the
    platform does not say.
    """
    try:
        for line in _MEMINFO.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def require(phase: str, needed: float, advice: str, available: int | None = None) -> None:
    """Refuse ``phase`` if its estimated peak ``needed`` (bytes) does not fit.

    Parameters
    ----------
    phase
        What would run, as the user reads it (e.g. ``"the union of 5210 particles"``).
    needed
        Estimated peak memory of the phase, bytes.
    advice
        What to do instead (e.g. ``"set [output] stl = false"``).
    available
        Bytes available (default: :func:`available_bytes`); with no figure the phase runs.

    Raises
    ------
    ScarletError
        If ``needed`` exceeds :data:`USABLE_FRACTION` of the available memory.
    """
    free = available_bytes() if available is None else available
    if free is None or needed <= USABLE_FRACTION * free:
        return
    raise ScarletError(
        f"{phase} needs about {needed / 2**30:.1f} GB of memory and {free / 2**30:.1f} GB "
        f"is available: {advice}"
    )
