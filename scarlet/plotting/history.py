"""The porosity history of a build as a chart: ``porosity.png``.

Drawn with Pillow (:mod:`scarlet.plotting.line_chart`), so that a build never loads
matplotlib.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from scarlet.errors import ScarletError
from scarlet.plotting.line_chart import LinePanel, draw_line_chart

#: Colours of the curves (matplotlib's tab:blue and tab:brown).
POROSITY_COLOUR = (31, 119, 180)
SIZE_COLOUR = (140, 86, 75)

_HISTORY_PLOTTED = ("n_particles", "porosity", "size")


def _history_columns(
    history: Sequence[Mapping[str, float]] | Mapping[str, Sequence[float]],
) -> dict[str, np.ndarray]:
    """The plotted columns of a history (rows or columns) as equal-length float arrays.

    ``n_particles`` and ``porosity`` are required, ``size`` is used when present; other
    columns are ignored.
    """
    if isinstance(history, Mapping):
        available = [key for key in _HISTORY_PLOTTED if key in history]
        rows = None
    else:
        rows = list(history)
        available = [key for key in _HISTORY_PLOTTED if not rows or key in rows[0]]
    for key in _HISTORY_PLOTTED[:2]:
        if key not in available:
            raise ScarletError(
                f"porosity history lacks the {key!r} column "
                f"(needs {', '.join(_HISTORY_PLOTTED[:2])}; {_HISTORY_PLOTTED[2]!r} is optional)"
            )
    try:
        if rows is None:
            columns = {k: np.asarray(history[k], dtype=float).reshape(-1) for k in available}
        else:
            columns = {k: np.array([float(row[k]) for row in rows]) for k in available}
    except KeyError as exc:
        raise ScarletError(f"porosity history row lacks column {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ScarletError(f"porosity history has a non-numeric value ({exc})") from None
    lengths = {k: len(v) for k, v in columns.items()}
    if len(set(lengths.values())) > 1:
        raise ScarletError(f"porosity history columns differ in length: {lengths}")
    return columns


def plot_history(
    history: Sequence[Mapping[str, float]] | Mapping[str, Sequence[float]],
    path: str | Path,
    *,
    title: str | None = None,
    xlabel: str | None = None,
    unit: str = "",
    per_merge: bool = False,
) -> None:
    """Plot porosity (and aggregate size, if recorded) against the number of collisions.

    This is the paper's "porosity in time" figure: one point per placed particle, x the
    ``n_particles`` column, porosity on a fixed 0–1 axis so that runs can be compared by
    eye. If a ``size`` column is present a second panel shows D_agg.

    Parameters
    ----------
    history
        Rows with ``n_particles`` (coating particles placed = collisions so far),
        ``porosity`` and optionally ``size`` (D_agg), as in ``history.csv`` and
        ``BuildResult.history``, or a mapping of those column names to arrays. Other
        columns (``density``, ``radius_gyration``, ...) are ignored.
    path
        Output image, written atomically.
    title
        Figure title.
    xlabel
        Label of the x axis (by default "number of collisions", or for ``per_merge``
        "monomers in the merged cluster").
    unit
        Length unit of the sizes (e.g. ``"µm"``), shown on the D_agg axis.
    per_merge
        The history of a cluster–cluster growth: one row per merge, ``n_particles`` the
        merged cluster's monomers, which do not grow from row to row (all the pairs of
        one generation, then the next). Each merge is then a point, on a logarithmic
        axis of the cluster's monomers, instead of a curve.

    Notes
    -----
    An empty history (an aggregate that is the core alone, which a config with no
    coating sizes produces) is not an error: the figure is written with empty axes and
    a note saying that no particle was placed, so that a build's output folder is
    always complete.

    Raises
    ------
    ScarletError
        If a required column is missing, columns differ in length, or a value is not
        a number.
    """
    columns = _history_columns(history)
    x, porosity = columns["n_particles"], columns["porosity"]
    panels = [
        LinePanel(
            porosity,
            POROSITY_COLOUR,
            "porosity φ",
            limits=(0.0, 1.0),
            corner=f"final φ = {porosity[-1]:.3f}" if len(x) else "",
        )
    ]
    size = columns.get("size")
    if size is not None:
        label = "aggregate size D_agg" + (f" ({unit})" if unit else "")
        panels.append(LinePanel(size, SIZE_COLOUR, label))
    if per_merge:
        x_limits = (1.0, 1.5 * float(x.max())) if len(x) else (1.0, 10.0)
        default_label = "monomers in the merged cluster"
    else:
        x_limits = (0.0, float(x.max()) * 1.02 + 0.25 if len(x) else 1.0)
        default_label = "number of collisions"
    draw_line_chart(
        path,
        x,
        panels,
        x_limits=x_limits,
        x_label=xlabel if xlabel is not None else default_label,
        title=title,
        note="" if len(x) else "no coating particle was placed\n(the aggregate is the core alone)",
        x_log=per_merge,
        connect=not per_merge,
    )
