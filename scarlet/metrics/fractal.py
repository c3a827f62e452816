"""The mass–radius fractal dimension of a cored aggregate, fitted to its growth history."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: The fit must span this factor in R_g (a decade) to give a fractal dimension.
FRACTAL_MIN_SPAN = 10.0
#: ... and have at least this many rows where the coating outweighs the core.
FRACTAL_MIN_ROWS = 5
#: A mass–radius exponent of a 3-D object lies in [1, 3].
FRACTAL_RANGE = (1.0, 3.0)
#: The metrics a fit gives (:func:`fractal_fit`).
FIT_FIELDS = (
    "fractal_dimension",
    "fractal_dimension_ci95",
    "fractal_prefactor",
    "fractal_dimension_note",
    "fractal_fit_rows",
    "fractal_fit_span",
)


def _missing_fractal(reason: str, rows: int, span: float) -> dict[str, Any]:
    return {
        "fractal_dimension": None,
        "fractal_dimension_ci95": None,
        "fractal_prefactor": None,
        "fractal_dimension_note": reason,
        "fractal_fit_rows": rows,
        "fractal_fit_span": span,
    }


def fractal_fit(
    volumes: Sequence[float] | np.ndarray,
    radii_gyration: Sequence[float] | np.ndarray,
    core_volume: float,
    monomer_volume: float,
    monomer_radius: float,
    *,
    smallest: float | None = None,
) -> dict[str, Any]:
    """Mass–radius fractal dimension of a (cored) aggregate from its growth history.

    The aggregate's solid volume V (mass ∝ V) and radius of gyration R_g after every
    collision follow V / v = k_f · (R_g / a)^D_f where the aggregate is fractal (v and a:
    mean volume and volume-equivalent radius of a coating particle). Only the rows where
    the coating outweighs the core (V ≥ 2·V_core) are fitted, by least squares in
    log–log, with the slope's 95 % interval (Student t; the rows of one history are not
    independent, so it is a lower bound on the uncertainty). A value is reported only
    where those rows span at least a decade of R_g (:data:`FRACTAL_MIN_SPAN`) and the
    interval lies in [1, 3]; otherwise ``fractal_dimension`` is ``None`` and
    ``fractal_dimension_note`` says why (docs/fractal-dimension.md).

    Parameters
    ----------
    volumes, radii_gyration
        V and R_g after each collision (core included), in arrival order.
    core_volume
        V_core.
    monomer_volume, monomer_radius
        v and a of the coating particles.
    smallest
        Fit the rows with V ≥ ``smallest`` instead: a population of clusters (cluster–cluster
        growth, one row per merged cluster), whose mass is exact and whose R_g scatters
        about the law at a given mass; ``core_volume`` is then not used. ln(R_g/a) is
        then regressed on ln(V/v) and D_f is the inverse slope, its interval the inverse
        of the slope's (regressing the mass on a scattered R_g would bias D_f low by
        the scatter: 1.76–1.80 instead of 1.90–1.93 on the same BCCA clusters).

    Returns
    -------
    dict
        ``fractal_dimension``, ``fractal_dimension_ci95`` ([lo, hi]),
        ``fractal_prefactor`` (k_f), ``fractal_dimension_note`` (why there is no value,
        or ``None``), ``fractal_fit_rows`` and ``fractal_fit_span`` (R_g max / min of
        the fitted rows).
    """
    volume = np.asarray(volumes, dtype=float)
    rg = np.asarray(radii_gyration, dtype=float)
    threshold = 2.0 * core_volume if smallest is None else smallest
    keep = (volume >= threshold) & (rg > 0)
    rows = int(keep.sum())
    span = float(rg[keep].max() / rg[keep].min()) if rows else 1.0
    where = "where the coating outweighs the core"
    if smallest is not None:
        where = f"over the merged clusters of ≥ {smallest / monomer_volume:.3g} monomer volumes"
    if rows < FRACTAL_MIN_ROWS or not (monomer_volume > 0 and monomer_radius > 0):
        if smallest is None:
            share = float(volume[-1] / core_volume - 1.0) if volume.size and core_volume else 0
            reason = (
                f"the coating outweighs the core in only {rows} collisions (coating volume "
                f"{share:.3g} × the core's at the end)"
            )
        else:
            reason = f"{where}: only {rows} rows"
        return _missing_fractal(f"{reason}; {FRACTAL_MIN_ROWS} are needed", rows, span)
    if span < FRACTAL_MIN_SPAN:
        return _missing_fractal(
            f"R_g grows only {span:.3g}-fold {where}; a fit "
            f"needs a decade ({FRACTAL_MIN_SPAN:g}-fold)",
            rows,
            span,
        )
    # Only here: scipy.stats takes a third of a second to import, and most builds
    # have no fit (too few rows or too short a span).
    from scipy import stats

    mass = np.log(volume[keep] / monomer_volume)
    radius = np.log(rg[keep] / monomer_radius)
    quantile = float(stats.t.ppf(0.975, rows - 2))
    if smallest is None:
        fit = stats.linregress(radius, mass)
        dimension, prefactor = float(fit.slope), float(math.exp(fit.intercept))
        half = quantile * float(fit.stderr)
        low, high = dimension - half, dimension + half
    else:  # R_g scatters at a given (exact) mass: regress it on the mass, D_f = 1 / slope
        fit = stats.linregress(mass, radius)
        slope, half = float(fit.slope), quantile * float(fit.stderr)
        dimension = 1.0 / slope
        prefactor = float(math.exp(-fit.intercept / slope))
        low = 1.0 / (slope + half)
        high = 1.0 / (slope - half) if slope > half else math.inf
    slack = 1e-9  # round-off of an exact power law
    if not (FRACTAL_RANGE[0] - slack <= low and high <= FRACTAL_RANGE[1] + slack):
        verdict = (
            "consistent with a compact (non-fractal) aggregate"
            if low <= FRACTAL_RANGE[1] <= high
            else "no 3-D object has such an exponent"
        )
        return _missing_fractal(
            f"the mass–radius fit gives {dimension:.3g} with 95 % interval "
            f"[{low:.3g}, {high:.3g}], not within [1, 3]: {verdict}",
            rows,
            span,
        )
    return {
        "fractal_dimension": dimension,
        "fractal_dimension_ci95": [low, high],
        "fractal_prefactor": prefactor,
        "fractal_dimension_note": None,
        "fractal_fit_rows": rows,
        "fractal_fit_span": span,
    }
