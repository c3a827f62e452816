"""Length units: the symbol of the unit that ``[material] length_unit`` gives in metres."""

from __future__ import annotations

import numpy as np


def length_unit_label(metres_per_unit: float) -> str:
    """Symbol of a length unit given in metres (``1e-6`` → ``"µm"``), for axis labels.

    Units that are not a power of a thousand of the metre are written as a multiple of
    the metre (``2.5e-5`` → ``"2.5e-05 m"``).
    """
    for symbol, metres in (("m", 1.0), ("mm", 1e-3), ("µm", 1e-6), ("nm", 1e-9)):
        if np.isclose(metres_per_unit, metres, rtol=1e-9, atol=0.0):
            return symbol
    return f"{metres_per_unit:g} m"
