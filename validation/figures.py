"""Figures of the validation report that :mod:`scarlet.plotting` does not draw.

A scatter of one quantity against another (same aggregate, two envelopes) and maps on the
flatness–elongation plane. Both are created and written by the engine's
:mod:`scarlet.plotting.figure` (Agg canvas, its DPI, atomic writes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from scarlet.plotting.figure import new_figure, save_figure


def scatter(
    series: Mapping[str, tuple[Sequence[float], Sequence[float]]],
    path: str | Path,
    xlabel: str,
    ylabel: str,
    title: str | None = None,
    diagonal: bool = True,
) -> None:
    """Scatter plot of several labelled point sets, with the line y = x if asked.

    Parameters
    ----------
    series
        Label → (x values, y values).
    path
        Output PNG.
    xlabel, ylabel, title
        Figure text.
    diagonal
        Draw y = x over the data range.
    """
    from matplotlib import colormaps

    fig = new_figure(6.0, 5.4)
    ax = fig.subplots()
    colours = colormaps["tab10"]
    low, high = np.inf, -np.inf
    for k, (label, (x, y)) in enumerate(series.items()):
        xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if xs.size == 0:
            continue
        ax.scatter(xs, ys, s=14, alpha=0.7, color=colours(k % 10), label=f"{label} ({xs.size})")
        low = min(low, float(np.nanmin(xs)), float(np.nanmin(ys)))
        high = max(high, float(np.nanmax(xs)), float(np.nanmax(ys)))
    if diagonal and np.isfinite(low):
        ax.plot([low, high], [low, high], color="0.3", lw=0.8, ls="--", label="y = x")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title)
    save_figure(fig, path)


def fe_maps(
    maps: Mapping[str, np.ndarray],
    elongations: Sequence[float],
    flatnesses: Sequence[float],
    path: str | Path,
    colour_label: str,
    title: str | None = None,
    diverging: bool = False,
    columns: int = 3,
) -> None:
    """Maps of a quantity on the flatness–elongation plane, one panel per label.

    Parameters
    ----------
    maps
        Panel title → array (len(flatnesses), len(elongations)); NaN cells are blank.
    elongations, flatnesses
        The grid values e = I/L (x axis) and f = S/I (y axis).
    path
        Output PNG.
    colour_label
        Label of the colour bar.
    title
        Figure title.
    diverging
        Use a diverging colour map centred on zero (for differences).
    columns
        Panels per row.
    """
    panels = list(maps.items())
    n_rows = -(-len(panels) // columns)
    n_cols = min(columns, len(panels))
    fig = new_figure(3.4 * n_cols + 1.0, 3.1 * n_rows + 0.6)
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols, squeeze=False)).ravel()
    values = np.concatenate([np.asarray(m, dtype=float).ravel() for _, m in panels])
    finite = values[np.isfinite(values)]
    if diverging:
        bound = float(np.abs(finite).max()) if finite.size else 1.0
        vmin, vmax, cmap = -bound, bound, "RdBu_r"
    else:
        vmin = float(finite.min()) if finite.size else 0.0
        vmax = float(finite.max()) if finite.size else 1.0
        cmap = "viridis"
    image = None
    for ax, (label, grid) in zip(axes, panels, strict=False):
        data = np.asarray(grid, dtype=float)
        image = ax.imshow(
            data,
            origin="lower",
            cmap=cmap,
            vmin=vmin,
            vmax=vmax,
            aspect="equal",
            extent=(-0.5, len(elongations) - 0.5, -0.5, len(flatnesses) - 0.5),
        )
        for (i, j), value in np.ndenumerate(data):
            if np.isfinite(value):
                ax.text(
                    j,
                    i,
                    f"{value:.3f}",
                    ha="center",
                    va="center",
                    fontsize=6,
                    color="white" if not diverging else "black",
                )
        ax.set_xticks(range(len(elongations)), [f"{e:g}" for e in elongations])
        ax.set_yticks(range(len(flatnesses)), [f"{f:g}" for f in flatnesses])
        ax.set_xlabel("elongation e = I/L")
        ax.set_ylabel("flatness f = S/I")
        ax.set_title(label, fontsize=9)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=axes[: len(panels)].tolist(), label=colour_label, shrink=0.8)
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
