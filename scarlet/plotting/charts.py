"""Charts: ensemble bands and parameter series (2-D plots, matplotlib).

(A build's own chart, porosity against collisions, is :mod:`scarlet.plotting.history`.)

Each chart is drawn on the Agg canvas and written atomically
(:mod:`scarlet.plotting.figure`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from scarlet.plotting.figure import new_figure, save_figure
from scarlet.plotting.line_chart import MARKERS_UP_TO


def _line_style(n_points: int) -> dict[str, object]:
    """Markers on short curves (a few collisions), plain lines on long ones."""
    return {"marker": "o", "markersize": 3} if n_points <= MARKERS_UP_TO else {}


def _series_colours(n: int) -> list[tuple[float, float, float, float]]:
    """Distinct colours: tab10 for up to 10 series, viridis beyond."""
    from matplotlib import colormaps

    if n <= 10:
        return [colormaps["tab10"](k) for k in range(n)]
    return [colormaps["viridis"](t) for t in np.linspace(0.0, 0.95, n)]


def band_statistics(curves: Sequence[Sequence[float]]) -> dict[str, np.ndarray]:
    """Mean and central 68 % band of repeated curves that may differ in length.

    Parameters
    ----------
    curves
        One curve per repetition; value k-1 of a curve belongs to x = k (e.g. the
        porosity after collision k). NaN values count as missing.

    Returns
    -------
    dict
        ``x`` (1 … longest length), ``count`` (repetitions with a value at x), ``mean``
        over those, and ``low`` / ``high``, their 16th and 84th percentiles (linear
        interpolation; NaN where fewer than two repetitions have a value). The
        percentile band is ±1σ for a normal spread but assumes no distribution.

    Raises
    ------
    ValueError
        If no curve has a value.
    """
    arrays = [np.asarray(c, dtype=float).reshape(-1) for c in curves]
    longest = max((len(a) for a in arrays), default=0)
    stack = np.full((len(arrays), longest), np.nan)
    for k, values in enumerate(arrays):
        stack[k, : len(values)] = values
    present = np.isfinite(stack)
    count = present.sum(axis=0)
    if not count.any():
        raise ValueError("band_statistics: the curves hold no values")
    mean = np.where(present, stack, 0.0).sum(axis=0) / np.maximum(count, 1)
    mean[count == 0] = np.nan
    low = np.full(longest, np.nan)
    high = np.full(longest, np.nan)
    band = count >= 2
    if band.any():
        low[band], high[band] = np.nanpercentile(stack[:, band], [16.0, 84.0], axis=0)
    return {
        "x": np.arange(1, longest + 1),
        "count": count,
        "mean": mean,
        "low": low,
        "high": high,
        "curves": stack,
    }


def plot_bands(
    curves: Mapping[str, Sequence[Sequence[float]]],
    path: str | Path,
    *,
    title: str | None = None,
    xlabel: str = "number of collisions",
    ylabel: str = "porosity φ",
    ylim: tuple[float, float] | None = (0.0, 1.0),
) -> None:
    """Plot the mean and the 68 % band of repeated curves, one colour per label.

    Each label's repetitions (e.g. porosity after collision 1, 2, ... of runs with
    different seeds) may differ in length. At collision k the statistics use the
    repetitions that reached k (see :func:`band_statistics`): the thick line is their
    **mean**, the shaded band spans their **16th to 84th percentiles** (the central
    68 %, ±1σ for a normal spread, without assuming one), drawn where at least two
    repetitions are present. Each repetition is also drawn as a thin faint line.

    Parameters
    ----------
    curves
        Label → list of curves (one per repetition); value k-1 of a curve is plotted at
        x = k.
    path
        Output image, written atomically.
    title, xlabel, ylabel
        Figure text.
    ylim
        y-axis limits (``None`` for automatic); porosity's full 0–1 range by default.

    Raises
    ------
    ValueError
        If there are no labels, or a label's curves hold no values.
    """
    if not curves:
        raise ValueError("plot_bands needs at least one label")
    stats = {}
    for label, reps in curves.items():
        try:
            stats[label] = band_statistics(reps)
        except ValueError:
            raise ValueError(f"plot_bands: label {label!r} has no data") from None
    fig = new_figure(7.5, 5.0)
    ax = fig.subplots()
    for (label, st), colour in zip(stats.items(), _series_colours(len(stats)), strict=True):
        x = st["x"]
        for rep in st["curves"]:
            ax.plot(x, rep, color=colour, lw=0.5, alpha=0.3)
        ax.fill_between(x, st["low"], st["high"], color=colour, alpha=0.25, lw=0)
        n_reps = len(st["curves"])
        ax.plot(
            x,
            st["mean"],
            color=colour,
            lw=1.8,
            label=f"{label} (n = {n_reps})",
            **_line_style(len(x)),
        )
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))
    ax.grid(True, alpha=0.3)
    ax.legend(title="mean, 16–84 % band", fontsize=8, title_fontsize=8)
    if title is not None:
        ax.set_title(title)
    save_figure(fig, path)


def plot_xy(
    points: Mapping[str, tuple[Sequence[float], Sequence[float], Sequence[float] | None]],
    path: str | Path,
    xlabel: str,
    ylabel: str,
    title: str | None = None,
    *,
    xscale: str = "linear",
    ylim: tuple[float, float] | None = None,
) -> None:
    """Plot one or more series y(x) with error bars (e.g. final porosity vs a parameter).

    Parameters
    ----------
    points
        Label → ``(x, y, yerr)``; ``yerr`` (one value per point, e.g. a standard
        deviation over repetitions) may be ``None``. Points are joined in order of x.
    path
        Output image, written atomically.
    xlabel, ylabel, title
        Figure text.
    xscale
        ``"linear"`` or ``"log"`` (e.g. for the number of spheres per particle).
    ylim
        y-axis limits, automatic by default.

    Raises
    ------
    ValueError
        If there are no series, or a series' arrays differ in length.
    """
    if not points:
        raise ValueError("plot_xy needs at least one series")
    fig = new_figure(7.0, 4.8)
    ax = fig.subplots()
    markers = "osD^vP*Xh<>"
    for k, ((label, (x, y, yerr)), colour) in enumerate(
        zip(points.items(), _series_colours(len(points)), strict=True)
    ):
        xs, ys = np.asarray(x, dtype=float).reshape(-1), np.asarray(y, dtype=float).reshape(-1)
        err = None if yerr is None else np.asarray(yerr, dtype=float).reshape(-1)
        if len(xs) != len(ys) or (err is not None and len(err) != len(xs)):
            raise ValueError(f"plot_xy: series {label!r} has x, y and yerr of different lengths")
        order = np.argsort(xs, kind="stable")
        ax.errorbar(
            xs[order],
            ys[order],
            yerr=None if err is None else err[order],
            color=colour,
            marker=markers[k % len(markers)],
            markersize=5,
            capsize=3,
            lw=1.3,
            label=label,
        )
    ax.set_xscale(xscale)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title is not None:
        ax.set_title(title)
    save_figure(fig, path)
