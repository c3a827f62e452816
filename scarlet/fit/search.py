"""``scarlet fit``: which settings grow aggregates that agree with an observed one.

Given a base build config, an observed aggregate (size, porosity, density and/or
settling velocity with their uncertainties) and the settings to search
(:mod:`scarlet.fit.spec`), the fit

1. builds the first setting once and, from its run time, says how long the whole fit
   will take;
2. builds a Latin-hypercube design of the search space, ``repetitions`` builds per
   setting, on the sweep runner (all cores or a Dask cluster; pictures off);
3. refines twice around the best settings, until ``budget`` builds are used;
4. writes ``fit.csv`` (one row per tried setting, ranked by misfit), ``fit.png``
   (porosity against size of every tried setting, with the observation's box, and the
   settling velocity against size when it is observed) and
   ``best.toml`` (the best setting as a build config, ready for ``scarlet build``).

The settings of every round are stored in ``fit.json`` before its builds start, so a
fit that is interrupted (or whose builds were retried after a lost worker) continues
with the same settings: it never tries more than ``budget`` builds, and what it found is
what an uninterrupted fit finds.

For each observed quantity q with value o ± s, a setting whose n builds give mean m and
standard deviation σ has the misfit term (m − o)² / (s² + σ²/n); the misfit is the sum
over the observed quantities, and the setting *agrees* when abs(m − o) ≤ √(s² + σ²/n) for
every quantity. The builds live in the sweep folder layout under ``--out``; running the
same fit again skips finished builds, so an interrupted fit loses nothing.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.config.build_config import BuildConfig, apply_overrides
from scarlet.errors import ScarletError
from scarlet.files import atomic
from scarlet.files.json_read import read_json, write_checked_json
from scarlet.files.toml_write import dumps
from scarlet.fit.spec import QUANTITIES, FitSpec, Observation, design, load_fit, refine
from scarlet.output.lock import folder_lock
from scarlet.sweep.driver import run_sweep
from scarlet.sweep.spec import SEED_KEY, SweepSpec

FIT_TABLE = "fit.csv"
FIT_PICTURE = "fit.png"
BEST_CONFIG = "best.toml"
#: The settings of the design and of each refinement round, stored before they run.
PLAN_FILE = "fit.json"
#: Refinement rounds after the space-filling design.
REFINE_ROUNDS = 2


@dataclass(frozen=True)
class Scored:
    """A tried setting and how its builds compare with the observation."""

    index: int
    point: Mapping[str, Any]
    stats: Mapping[str, tuple[float, float, int]]
    misfit: float
    agrees: bool


def score(observed: Sequence[Observation], values: Mapping[str, Sequence[float]]) -> tuple:
    """Misfit and agreement of one setting.

    Parameters
    ----------
    observed
        The observed quantities.
    values
        Quantity name -> the values of the setting's finished builds.

    Returns
    -------
    stats, misfit, agrees
        Quantity -> (mean, s.d., n); the misfit (``inf`` without builds); whether every
        quantity is within one combined standard deviation.
    """
    stats: dict[str, tuple[float, float, int]] = {}
    misfit, agrees = 0.0, True
    for q in observed:
        sample = np.asarray([v for v in values.get(q.name, ()) if v is not None], dtype=float)
        sample = sample[np.isfinite(sample)]
        if not len(sample):
            return stats, math.inf, False
        mean = float(sample.mean())
        sd = float(sample.std(ddof=1)) if len(sample) > 1 else 0.0
        stats[q.name] = (mean, sd, len(sample))
        combined = q.sd**2 + sd**2 / len(sample)
        misfit += (mean - q.value) ** 2 / combined
        agrees &= abs(mean - q.value) <= math.sqrt(combined)
    return stats, misfit, agrees


def _sweep(spec: FitSpec, points: Sequence[Mapping[str, Any]], repetitions: int) -> SweepSpec:
    doc = {
        "base": str(spec.base),
        "repetitions": repetitions,
        "seed": spec.seed,
        "title": spec.source.stem,
        "set": {"output.pictures": False, **spec.fixed},
        "runs": [{"label": f"s{i:03d}", **p} for i, p in enumerate(points)],
    }
    return SweepSpec.from_dict(doc, spec.source.parent, spec.source)


def _scores(spec: FitSpec, points: Sequence[Mapping[str, Any]], rows: Sequence[Mapping]) -> list:
    values: dict[int, dict[str, list[float]]] = {i: {} for i in range(len(points))}
    for row in rows:
        if row.get("status") != "ok":
            continue
        for q in spec.observed:
            values[row["set"]].setdefault(q.name, []).append(row.get(QUANTITIES[q.name]))
    return [Scored(i, p, *score(spec.observed, values[i])) for i, p in enumerate(points)]


def run_fit(
    fit: str | Path | FitSpec,
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    n_workers: int | None = None,
    progress: bool = False,
    cache_root: str | Path | bool | None = None,
) -> list[Scored]:
    """Run (or continue) a fit and write its table, picture and best config.

    Parameters
    ----------
    fit
        A fit file or a :class:`~scarlet.fit.spec.FitSpec`.
    out_dir
        Output folder; run again into it to continue an interrupted fit.
    scheduler, n_workers
        Where the builds run (see :func:`scarlet.sweep.driver.run_sweep`).
    progress
        Print the run-time estimate and progress bars (stderr).
    cache_root
        Preprocessing cache root of every build.

    Returns
    -------
    list of Scored
        Every tried setting, best (lowest misfit) first.

    Raises
    ------
    ScarletError
        If no build of any setting finished.
    """
    spec = fit if isinstance(fit, FitSpec) else load_fit(fit)
    out = Path(out_dir).resolve()
    with folder_lock(out, "fit"):
        return _run_fit(spec, out, scheduler, n_workers, progress, cache_root)


def _load_plan(out: Path, points: Sequence[Mapping[str, Any]]) -> list[list[dict[str, Any]]]:
    """The refinement rounds stored in ``fit.json`` (none for a new fit).

    Raises
    ------
    ScarletError
        If the stored fit began with other settings (the fit file was edited).
    """
    path = out / PLAN_FILE
    if not path.is_file():
        return []
    plan = read_json(path, "the fit's plan", "use a new --out folder")
    if plan.get("design") != json.loads(json.dumps(points)):
        raise ScarletError(
            f"{path}: this folder holds a fit made with other settings (the fit file was "
            "edited since); run it with the settings it was started with, or use a new "
            "--out folder"
        )
    return [list(r) for r in plan.get("rounds", [])]


def _run_fit(
    spec: FitSpec,
    out: Path,
    scheduler: str | None,
    n_workers: int | None,
    progress: bool,
    cache_root: str | Path | bool | None,
) -> list[Scored]:
    """:func:`run_fit` in its locked output folder."""
    options = {"scheduler": scheduler, "n_workers": n_workers, "cache_root": cache_root}
    planned = design(spec)
    rounds = _load_plan(out, planned)
    write_checked_json(out / PLAN_FILE, {"design": planned, "rounds": rounds})
    points = list(planned)
    first = run_sweep(_sweep(spec, points[:1], 1), out, plots=False, **options)[0]
    if first["status"] != "ok":
        raise ScarletError(f"the first build of the fit failed: {first['error']}")
    workers = n_workers or (os.cpu_count() or 1) if scheduler is None else None
    if progress:
        builds = spec.max_points * spec.repetitions
        hours = (first["run_time_s"] or 0.0) * builds / (workers or 1) / 3600.0
        where = f"{workers} local workers" if workers else f"the cluster at {scheduler}"
        print(
            f"fit: one build takes {first['run_time_s']:.1f} s; up to {builds} builds "
            f"(budget {spec.budget}) need about {hours:.2g} h on {where}",
            file=sys.stderr,
        )
    rows = run_sweep(_sweep(spec, points, spec.repetitions), out, plots=False,
                     progress=progress, **options)  # fmt: skip
    scored = _scores(spec, points, rows)
    for round_index in range(REFINE_ROUNDS):
        left = spec.max_points - len(points)
        share = math.ceil(left / (REFINE_ROUNDS - round_index))
        if round_index < len(rounds):  # planned before an interruption: the same again
            new = rounds[round_index]
        else:
            new = refine(spec, points, [s.misfit for s in scored], share, round_index)
            rounds.append(new)
            write_checked_json(out / PLAN_FILE, {"design": planned, "rounds": rounds})
        if not new:
            break
        points += new
        rows = run_sweep(_sweep(spec, points, spec.repetitions), out, plots=False,
                         progress=progress, **options)  # fmt: skip
        scored = _scores(spec, points, rows)
    ranked = sorted(scored, key=lambda s: (s.misfit, s.index))
    if not math.isfinite(ranked[0].misfit):
        raise ScarletError(f"no build of the fit finished; see {out / 'results.csv'}")
    atomic.write_text(out / FIT_TABLE, fit_table(spec, ranked))
    plot_fit(spec, ranked, out / FIT_PICTURE)
    write_best(spec, ranked[0], out / BEST_CONFIG)
    return ranked


def fit_table(spec: FitSpec, ranked: Sequence[Scored]) -> str:
    """``fit.csv``: rank, set, the searched keys, mean/sd/n per quantity, misfit, agrees."""
    keys = [d.key for d in spec.dimensions]
    names = [q.name for q in spec.observed]
    header = ["rank", "set", *keys]
    header += [f"{n}_{part}" for n in names for part in ("mean", "sd", "n")]
    header += ["misfit", "agrees"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for rank, s in enumerate(ranked, start=1):
        cells: list[Any] = [rank, s.index, *(s.point[k] for k in keys)]
        for n in names:
            mean, sd, count = s.stats.get(n, (math.nan, math.nan, 0))
            cells += [f"{mean:.6g}", f"{sd:.6g}", count]
        writer.writerow([*cells, f"{s.misfit:.6g}", str(s.agrees).lower()])
    return buffer.getvalue()


def plot_fit(spec: FitSpec, ranked: Sequence[Scored], path: Path) -> None:
    """Plot porosity against size of every tried setting and the observation.

    Porosity against size of every tried setting (mean ± 1 s.d.), the observation's box
    (±1 s.d. of each observed quantity) and the best setting marked; beside it the
    settling velocity against size when the velocity is observed.
    """
    from matplotlib.patches import Rectangle

    from scarlet.fit.settling_panel import VELOCITY, plot_settling_panel
    from scarlet.plotting.figure import new_figure, save_figure

    observed = {q.name: q for q in spec.observed}
    fig = new_figure(12.8 if VELOCITY in observed else 6.4, 4.8)
    ax = fig.add_subplot(1, 2 if VELOCITY in observed else 1, 1)
    if VELOCITY in observed:
        plot_settling_panel(fig.add_subplot(1, 2, 2), observed, ranked, ranked[0])
    if "size" in observed and "porosity" in observed:
        s, p = observed["size"], observed["porosity"]
        box = Rectangle((s.value - s.sd, p.value - p.sd), 2 * s.sd, 2 * p.sd)
        box.set(color="tab:green", alpha=0.2, label="observed ± 1 s.d.")
        ax.add_patch(box)
    elif "size" in observed:
        s = observed["size"]
        ax.axvspan(s.value - s.sd, s.value + s.sd, color="tab:green", alpha=0.2,
                   label="observed size ± 1 s.d.")  # fmt: skip
    elif "porosity" in observed:
        p = observed["porosity"]
        ax.axhspan(p.value - p.sd, p.value + p.sd, color="tab:green", alpha=0.2,
                   label="observed porosity ± 1 s.d.")  # fmt: skip
    finite = [r for r in ranked if {"size", "porosity"} <= set(r.stats)]
    for agrees, colour, label in ((False, "tab:grey", "tried"), (True, "tab:blue", "agrees")):
        group = [r for r in finite if r.agrees == agrees]
        if group:
            ax.errorbar([r.stats["size"][0] for r in group],
                        [r.stats["porosity"][0] for r in group],
                        xerr=[r.stats["size"][1] for r in group],
                        yerr=[r.stats["porosity"][1] for r in group],
                        fmt="o", ms=4, color=colour, alpha=0.8, label=label)  # fmt: skip
    if finite and finite[0] is ranked[0]:
        best = ranked[0]
        ax.plot(best.stats["size"][0], best.stats["porosity"][0], "*", ms=14, color="tab:red",
                label="best (lowest misfit)")  # fmt: skip
    if "porosity" in observed and "size" not in observed and not finite:
        ax.set_ylim(0, 1)
    ax.set_xlabel("size D_agg")
    ax.set_ylabel("porosity")
    ax.set_title(f"{spec.source.stem}: {len(ranked)} settings × {spec.repetitions} builds")
    ax.legend(fontsize="small")
    save_figure(fig, path)


def write_best(spec: FitSpec, best: Scored, path: Path) -> None:
    """The best setting as a complete build config (absolute paths, the base's seed)."""
    overrides = {**spec.fixed, **best.point}
    config = BuildConfig.from_dict(apply_overrides(spec.base_document, overrides), spec.base.parent)
    doc = config.to_dict()
    seed = spec.base_document.get("placement", {}).get("seed")
    if seed is not None:
        doc["placement"][SEED_KEY.split(".")[1]] = seed
    lines = [f"best setting of {spec.source.name} (base {spec.base.name}):"]
    lines += [f"  {k} = {v!r}" for k, v in best.point.items()]
    for name, (mean, sd, n) in best.stats.items():
        lines.append(f"  {name}: {mean:.4g} ± {sd:.2g} over {n} builds")
    lines.append(f"  misfit {best.misfit:.3g}, agrees with the observation: {best.agrees}")
    atomic.write_text(path, dumps(doc, "\n".join(lines)))


# ---------------------------------------------------------------------------- command
def configure_fit_parser(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``scarlet fit`` to ``p``."""
    p.add_argument("fit", type=Path, help="fit file (TOML): base, [observed], [search], budget")
    p.add_argument("--out", type=Path, required=True, help="output folder of the fit")
    p.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="run on an existing Dask cluster (default: a local cluster, one worker per core)",
    )  # fmt: skip
    p.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster")
    p.add_argument("--no-progress", action="store_true", help="no estimate or progress bars")


def run_fit_command(args: argparse.Namespace) -> int:
    """Run ``scarlet fit`` and print the best settings.

    The exit status is 0 whether or not any setting agrees: agreement is a finding, not
    an error.
    """
    try:
        ranked = run_fit(args.fit, args.out, scheduler=args.scheduler, n_workers=args.workers,
                         progress=not args.no_progress)  # fmt: skip
    except KeyboardInterrupt:
        print("scarlet: fit interrupted; run the same command again to continue", file=sys.stderr)
        return 130
    agreeing = [s for s in ranked if s.agrees]
    print(f"fit: {len(ranked)} settings tried, {len(agreeing)} agree with the observation")
    for rank, s in enumerate(ranked[:5], start=1):
        values = ", ".join(f"{k} = {v!r}" for k, v in s.point.items())
        print(f"  {rank}. misfit {s.misfit:.3g}{'  agrees' if s.agrees else ''}: {values}")
    print(f"table {args.out / FIT_TABLE}, picture {args.out / FIT_PICTURE}, "
          f"best config {args.out / BEST_CONFIG}")  # fmt: skip
    return 0
