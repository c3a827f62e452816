"""Particle–particle collisions on the flatness–elongation plane.

The 16 ellipsoids of the original study's ``particle_pairs`` (L = 10, elongation e = I/L
and flatness f = S/I in {0.25, 0.5, 0.75, 1}; generated here as built-in ellipsoids of
those axes) each collide with a copy of themselves: a core of maximum length
R × 10 is hit by one particle of maximum length 10, for size ratios R from 1 to 10, in a
loose setup (Ω = 1°, N_r = N_o = 1) and a dense one (Ω = 90°, N_r = 30, N_o = 10). Each
configuration is grown by the exact backend and by the sphere backend with one sphere per
particle (the inscribed sphere, as in the original study) and with a realistic N_sp,
for several seeds. For e = f = 1 (a sphere) the porosity is known exactly (hull of two
balls); elsewhere the exact backend is the reference.
"""

from __future__ import annotations

import csv
import io
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.files import atomic
from scarlet.placements import ShapeSpec
from scarlet.plotting.charts import plot_xy
from scarlet.shapes.shape import Shape, load_shape
from scarlet_validation.analytic import sphere_tolerance
from scarlet_validation.compare import study_specs
from scarlet_validation.context import Context
from scarlet_validation.figures import fe_maps
from scarlet_validation.geometry import ball_pair_porosity
from scarlet_validation.report import markdown_table, number
from scarlet_validation.results import Figure, Row, Section
from scarlet_validation.run_types import RunRecord, Setting
from scarlet_validation.runs import mean_std

TITLE = "Flatness–elongation plane"
GRID = (0.25, 0.5, 0.75, 1.0)
PARTICLE_SIZE = 10.0
SETUPS = {
    "loose": {"cone_aperture_deg": 1.0, "n_rays": 1, "n_orientations": 1},
    "dense": {"cone_aperture_deg": 90.0, "n_rays": 30, "n_orientations": 10},
}
SUMMARY_CSV = "fe_plane_summary.csv"


def particle(e: float, f: float) -> dict[str, Any]:
    """The shape table of the particle-pair ellipsoid with elongation e and flatness f."""
    return {"shape": "ellipsoid", "L": PARTICLE_SIZE, "e": e, "f": f}


def document(e: float, f: float, ratio: float, setup: str, n_spheres: int) -> dict[str, Any]:
    """Config of a core of size ratio × 10 hit by one copy of size 10."""
    return {
        "core": {**particle(e, f), "size": ratio * PARTICLE_SIZE},
        "coating": [particle(e, f)],
        "sizes": {"values": [PARTICLE_SIZE]},
        "placement": dict(SETUPS[setup]),
        "spheres": {"n_spheres": n_spheres},
    }


def settings(ctx: Context) -> list[Setting]:
    """Exact backend; sphere backend at N_sp = 1 and at the realistic N_sp."""
    return [
        Setting.of("exact"),
        Setting.of("spheres", {"n_spheres": 1}),
        Setting.of("spheres", {"n_spheres": ctx.profile.realistic_n_spheres}),
    ]


def _group(e: float, f: float, ratio: float, setup: str) -> str:
    return f"e={e:g}, f={f:g}, R={ratio:g}, {setup}"


def run(ctx: Context) -> Section:
    """Run the flatness–elongation study."""
    started = time.perf_counter()
    p = ctx.profile
    cells = [(e, f) for f in p.fe_flatnesses for e in p.fe_elongations]
    seeds = list(range(1, p.fe_repetitions + 1))
    specs, keys = [], []
    for e, f in cells:
        for ratio in p.fe_ratios:
            for setup in SETUPS:
                doc = document(e, f, ratio, setup, p.realistic_n_spheres)
                group = study_specs(doc, ".", _group(e, f, ratio, setup), settings(ctx), seeds)
                specs += group
                keys += [(e, f, ratio, setup)] * len(group)
    records = ctx.run(specs, TITLE)
    stats = _statistics(keys, records)
    sphere = load_shape(ShapeSpec.of("ellipsoid", {"L": PARTICLE_SIZE, "e": 1.0, "f": 1.0}))
    rows = _rows(stats, settings(ctx), sphere)
    section = Section("fe_plane", TITLE, intro=_intro(ctx), rows=rows)
    _write_summary(ctx.out / SUMMARY_CSV, stats)
    section.tables.append(_summary_table(stats, settings(ctx)))
    section.figures += _figures(ctx, stats, settings(ctx))
    section.advice = _advice(stats, settings(ctx))
    section.show_measured = False
    section.elapsed_s = time.perf_counter() - started
    return section


Stats = dict[tuple[float, float, float, str, str, str], dict[str, Any]]


def _statistics(keys: list[tuple[float, float, float, str]], records: list[RunRecord]) -> Stats:
    """Per (e, f, R, setup, backend, setting): porosity mean/std per envelope, overlap."""
    grouped: dict[tuple[float, float, float, str, str, str], list[RunRecord]] = {}
    for key, record in zip(keys, records, strict=True):
        grouped.setdefault((*key, record.backend, record.setting), []).append(record)
    stats: Stats = {}
    for key, runs in grouped.items():
        done = [r for r in runs if r.ok]
        entry: dict[str, Any] = {"n": len(done), "runs": len(runs)}
        for envelope in ("mesh", "spheres"):
            values = [r.porosity[envelope] for r in done if envelope in r.porosity]
            entry[envelope] = mean_std(values)
            entry[f"{envelope}_values"] = values
        entry["overlap"] = mean_std([r.overlap_fraction for r in done])
        stats[key] = entry
    return stats


def _rows(stats: Stats, methods: list[Setting], sphere: Shape) -> list[Row]:
    rows: list[Row] = []
    labels = [(m.backend, m.label()) for m in methods]
    for (e, f, ratio, setup, backend, setting), entry in stats.items():
        reference = stats.get((e, f, ratio, setup, "exact", labels[0][1]))
        where = f"e={e:g}, f={f:g}, R={ratio:g}, {setup}"
        if e == 1.0 and f == 1.0:
            expected = ball_pair_porosity(ratio)
            for envelope in ("mesh", "spheres"):
                values = entry[f"{envelope}_values"]
                worst = max(values, key=lambda v: abs(v - expected), default=math.nan)
                rows.append(
                    Row(
                        "FE plane, sphere pair (e = f = 1)",
                        backend,
                        envelope,
                        f"{setting}; R={ratio:g}, {setup}; worst of {entry['runs']}",
                        expected,
                        worst,
                        sphere_tolerance(envelope, sphere),
                        source="hull of two balls",
                    )
                )
            continue
        if reference is None:
            continue
        ref_mean = reference["mesh"][0]
        for envelope in ("mesh", "spheres"):
            if backend == "exact" and envelope == "mesh":
                continue
            rows.append(
                Row(
                    "FE plane, particle pair",
                    backend,
                    envelope,
                    f"{setting}; {where}; mean of {entry['n']}",
                    ref_mean,
                    entry[envelope][0],
                    source="exact backend, mesh envelope",
                )
            )
        if backend == "spheres":
            rows.append(
                Row(
                    "FE plane, mesh interpenetration / ΣV",
                    backend,
                    "-",
                    f"{setting}; {where}; mean of {entry['n']}",
                    0.0,
                    entry["overlap"][0],
                    source="exact overlap volume (manifold3d)",
                )
            )
    return rows


def _write_summary(path: Path, stats: Stats) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(
        [
            "e",
            "f",
            "ratio",
            "setup",
            "backend",
            "setting",
            "runs",
            "porosity_mesh_mean",
            "porosity_mesh_std",
            "porosity_spheres_mean",
            "porosity_spheres_std",
            "interpenetration_mean",
        ]
    )
    for (e, f, ratio, setup, backend, setting), entry in stats.items():
        writer.writerow(
            [
                e,
                f,
                ratio,
                setup,
                backend,
                setting,
                entry["n"],
                *entry["mesh"],
                *entry["spheres"],
                entry["overlap"][0],
            ]
        )
    atomic.write_text(path, buffer.getvalue())


def _errors(stats: Stats, setup: str, backend: str, setting: str, envelope: str) -> list[float]:
    out = []
    for (e, f, ratio, s, b, label), entry in stats.items():
        if (s, b, label) != (setup, backend, setting):
            continue
        reference = next(
            (v for k, v in stats.items() if k[:4] == (e, f, ratio, setup) and k[4] == "exact"),
            None,
        )
        if reference is not None and not (backend == "exact" and envelope == "mesh"):
            out.append(entry[envelope][0] - reference["mesh"][0])
    return [v for v in out if math.isfinite(v)]


def _summary_table(stats: Stats, methods: list[Setting]) -> str:
    body = []
    for setup in SETUPS:
        for method in methods:
            label = method.label()
            for envelope in ("mesh", "spheres"):
                if method.backend == "exact" and envelope == "mesh":
                    continue
                errors = np.asarray(_errors(stats, setup, method.backend, label, envelope))
                overlaps = [
                    v["overlap"][0]
                    for k, v in stats.items()
                    if k[3:] == (setup, method.backend, label) and math.isfinite(v["overlap"][0])
                ]
                body.append(
                    [
                        setup,
                        method.backend,
                        label,
                        envelope,
                        str(errors.size),
                        number(float(errors.mean()) if errors.size else math.nan, 3),
                        number(float(np.abs(errors).mean()) if errors.size else math.nan, 3),
                        number(float(np.abs(errors).max()) if errors.size else math.nan, 3),
                        f"{100 * float(np.mean(overlaps)):.3g} %" if overlaps else "—",
                    ]
                )
    header = [
        "setup",
        "backend",
        "setting",
        "envelope",
        "configurations",
        "mean error",
        "mean |error|",
        "max |error|",
        "mean interpenetration",
    ]
    return (
        "Porosity error against the exact backend (mesh envelope), over every (e, f, R) of "
        "the run; per-configuration means and standard deviations are in "
        f"[`{SUMMARY_CSV}`]({SUMMARY_CSV}).\n\n" + markdown_table(header, body)
    )


def _grid(
    stats: Stats,
    ratio: float,
    setup: str,
    backend: str,
    setting: str,
    what: str,
    ctx: Context,
    minus_exact: bool = False,
) -> np.ndarray:
    es, fs = ctx.profile.fe_elongations, ctx.profile.fe_flatnesses
    grid = np.full((len(fs), len(es)), np.nan)
    for i, f in enumerate(fs):
        for j, e in enumerate(es):
            entry = stats.get((e, f, ratio, setup, backend, setting))
            if entry is None:
                continue
            value = entry["overlap"][0] * 100.0 if what == "overlap" else entry[what][0]
            if minus_exact:
                ref = next(
                    (
                        v
                        for k, v in stats.items()
                        if k[:4] == (e, f, ratio, setup) and k[4] == "exact"
                    ),
                    None,
                )
                value = value - ref["mesh"][0] if ref else np.nan
            grid[i, j] = value
    return grid


def _figures(ctx: Context, stats: Stats, methods: list[Setting]) -> list[Figure]:
    p = ctx.profile
    ratios = sorted({min(p.fe_ratios), max(p.fe_ratios)})
    figures = []
    labelled = [(m.backend, m.label()) for m in methods]
    for setup in SETUPS:
        panels = {
            f"{b} {s}, R={r:g}": _grid(stats, r, setup, b, s, "mesh", ctx)
            for r in ratios
            for b, s in labelled
        }
        file = f"fe_porosity_{setup}.png"
        fe_maps(
            panels,
            p.fe_elongations,
            p.fe_flatnesses,
            ctx.out / file,
            "porosity (mesh envelope), mean",
            f"Particle pairs, {setup} setup",
            columns=len(labelled),
        )
        figures.append(Figure(file, f"Mean porosity of particle pairs on the FE plane, {setup}"))
        diffs = {
            f"{b} {s} − exact, {env} env., R={r:g}": _grid(stats, r, setup, b, s, env, ctx, True)
            for r in ratios
            for b, s in labelled
            if b != "exact"
            for env in ("mesh",)
        }
        file = f"fe_difference_{setup}.png"
        fe_maps(
            diffs,
            p.fe_elongations,
            p.fe_flatnesses,
            ctx.out / file,
            "porosity difference",
            f"Sphere backend minus exact backend, {setup} setup",
            diverging=True,
            columns=len(labelled) - 1,
        )
        figures.append(
            Figure(file, f"Porosity of the sphere backend minus the exact backend, {setup}")
        )
        overlaps = {
            f"{b} {s}, R={r:g}": _grid(stats, r, setup, b, s, "overlap", ctx)
            for r in ratios
            for b, s in labelled
            if b != "exact"
        }
        file = f"fe_overlap_{setup}.png"
        fe_maps(
            overlaps,
            p.fe_elongations,
            p.fe_flatnesses,
            ctx.out / file,
            "mesh interpenetration, % of ΣV",
            f"Sphere backend meshes, {setup} setup",
            columns=len(labelled) - 1,
        )
        figures.append(Figure(file, f"Interpenetration of the sphere backend's meshes, {setup}"))
        series: dict[str, tuple[list[float], list[float], list[float] | None]] = {}
        rs = sorted(p.fe_ratios)
        series["two balls (analytic)"] = (rs, [ball_pair_porosity(r) for r in rs], None)
        corner = (min(p.fe_elongations), min(p.fe_flatnesses))
        for b, s in labelled:
            for e, f in ((1.0, 1.0), corner):
                means = [
                    stats.get((e, f, r, setup, b, s), {}).get("mesh", (np.nan, np.nan)) for r in rs
                ]
                series[f"{b} {s}, e={e:g} f={f:g}"] = (
                    rs,
                    [m[0] for m in means],
                    [0.0 if np.isnan(m[1]) else m[1] for m in means],
                )
        file = f"fe_ratio_{setup}.png"
        plot_xy(
            series,
            ctx.out / file,
            "size ratio R (core / particle maximum length)",
            "porosity (mesh envelope)",
            f"Particle pairs vs size ratio, {setup}",
        )
        figures.append(Figure(file, f"Porosity vs size ratio (mean ± std), {setup}"))
    return figures


def _intro(ctx: Context) -> str:
    p = ctx.profile
    return (
        __doc__.split("\n\n", 1)[1].strip()
        + f"\n\nThis run: e ∈ {{{', '.join(f'{v:g}' for v in p.fe_elongations)}}}, "
        f"f ∈ {{{', '.join(f'{v:g}' for v in p.fe_flatnesses)}}}, "
        f"R ∈ {{{', '.join(f'{v:g}' for v in p.fe_ratios)}}}, {p.fe_repetitions} seeds, "
        f"realistic N_sp = {p.realistic_n_spheres}. The table lists the checks (the sphere "
        "pair) and the report summarises the measured porosity differences; every "
        "configuration's row is in `results.csv`."
    )


def _advice(stats: Stats, methods: list[Setting]) -> str:
    parts = []
    for setup in SETUPS:
        for method in methods[1:]:
            errors = np.asarray(_errors(stats, setup, method.backend, method.label(), "mesh"))
            if errors.size:
                parts.append(
                    f"{method.backend} {method.label()} ({setup}): mean error "
                    f"{number(float(errors.mean()), 2)}, largest "
                    f"{number(float(np.abs(errors).max()), 2)}"
                )
    text = (
        "Against exact geometry (mesh envelope): " + "; ".join(parts) + ". One inscribed "
        "sphere per particle, as in the original particle-pair study, lets elongated and "
        "flat particles pass through each other until their inscribed spheres touch: their "
        "meshes interpenetrate and the porosity is that of a different aggregate. With a "
        "realistic N_sp the contacts approach the real ones. For non-spherical pairs use "
        "the exact backend, or the sphere backend with a few hundred spheres per particle."
    )
    single = [
        value["spheres"][0]
        for key, value in stats.items()
        if key[4] == "spheres" and key[5] == methods[1].label() and "spheres" in value
    ]
    if single and min(single) < 0.0:
        text += (
            f" The spheres envelope at {methods[1].label()} is no envelope of the "
            "particles at all: the hull of one inscribed sphere per particle holds a "
            "fraction of their volume, so the porosity computed with it falls to "
            f"{number(min(single), 3)} (the flattest, most elongated pair); that envelope "
            "is only meaningful when the spheres fill the particles."
        )
    return text
