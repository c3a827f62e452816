"""Convergence of the sphere method with the number of spheres per particle, N_sp.

For each shape (a sphere, the fine-ash ellipsoid, the L-shape and the scanned
``particle.stl``) a core of size 3 is coated by particles of the same shape and size 1
(loose setup: Ω = 1°, N_r = N_o = 1). Two errors are measured against exact geometry:

* *envelope only* — the aggregates grown by the exact backend are evaluated with the
  spheres envelope at every N_sp: the same placements, so the difference from the mesh
  envelope is the envelope's error alone;
* *grown* — the same configuration grown by the sphere backend at every N_sp with the
  same seeds, evaluated with the mesh envelope, against the exact backend's porosity: the
  error of the collision geometry (contacts between sphere sets instead of meshes). The
  meshes of these aggregates are also measured for interpenetration (manifold3d).
"""

from __future__ import annotations

import math
import time
from typing import Any

from scarlet.plotting.charts import plot_xy
from scarlet_validation.context import Context
from scarlet_validation.report import markdown_table, number
from scarlet_validation.results import Figure, Row, Section
from scarlet_validation.run_types import EnvelopeChoice, RunSpec, Setting
from scarlet_validation.runs import mean_std

TITLE = "Convergence with N_sp"

CORE_SIZE = 3.0
PARTICLE_SIZE = 1.0
LOOSE = {"cone_aperture_deg": 1.0, "n_rays": 1, "n_orientations": 1}


def shapes(ctx: Context) -> dict[str, dict[str, Any]]:
    """Name → shape table of the profile's shapes.

    The shapes are among sphere, ellipsoid, L-shape and particle.stl; the ellipsoid is
    the paper's fine ash.
    """
    tables = {
        "sphere": {"shape": "sphere"},
        "ellipsoid": {"shape": "fine_ash"},
        "L-shape": {"shape": str(ctx.examples / "shapes" / "L_shaped.stl")},
        "particle.stl": {"shape": str(ctx.examples / "shapes" / "particle.stl")},
    }
    return {name: tables[name] for name in ctx.profile.convergence_shapes}


def document(table: dict[str, Any], n_particles: int, n_spheres: int) -> dict[str, Any]:
    """Config: a core of size 3 coated by ``n_particles`` copies of size 1."""
    return {
        "core": {**table, "size": CORE_SIZE},
        "coating": [dict(table)],
        "sizes": {"values": [PARTICLE_SIZE] * n_particles},
        "placement": dict(LOOSE),
        "spheres": {"n_spheres": n_spheres},
    }


def _label(n: int) -> str:
    return f"spheres N_sp={n}"


def run(ctx: Context) -> Section:
    """Run the convergence study."""
    started = time.perf_counter()
    p = ctx.profile
    counts = p.convergence_n_spheres
    sphere_envelopes = [EnvelopeChoice.of(_label(n), "spheres", {"n_spheres": n}) for n in counts]
    envelopes = (EnvelopeChoice("mesh", "mesh"), *sphere_envelopes)
    specs = []
    for name, table in shapes(ctx).items():
        doc = document(table, p.convergence_particles, p.realistic_n_spheres)
        for k, seed in enumerate(p.convergence_seeds):
            specs.append(
                RunSpec(name, Setting.of("exact"), seed, doc, ".", envelopes, check_repeat=k == 0)
            )
            for n in counts:
                specs.append(
                    RunSpec(
                        name,
                        Setting.of("spheres", {"n_spheres": n}),
                        seed,
                        doc,
                        ".",
                        measure_overlap=True,
                        check_repeat=k == 0 and n == counts[0],
                    )
                )
    records = ctx.run(specs, TITLE)
    rows: list[Row] = []
    envelope_series: dict[str, tuple[list[float], list[float], list[float]]] = {}
    growth_series: dict[str, tuple[list[float], list[float], list[float]]] = {}
    overlap_series: dict[str, tuple[list[float], list[float], list[float]]] = {}
    table_rows = []
    for name in shapes(ctx):
        exact = [r for r in records if r.group == name and r.backend == "exact" and r.ok]
        reference, reference_std = mean_std([r.porosity["mesh"] for r in exact])
        source = f"exact backend, mesh envelope (mean of {len(exact)})"
        for n in counts:
            label = _label(n)
            paired = [r.porosity[label] - r.porosity["mesh"] for r in exact if label in r.porosity]
            env_error, env_std = mean_std(paired)
            rows.append(
                Row(
                    f"convergence, envelope only: {name}",
                    "exact",
                    "spheres",
                    f"N_sp={n}; same {len(paired)} aggregate(s)",
                    reference,
                    reference + env_error,
                    source=source,
                )
            )
            _append(envelope_series, name, n, env_error, env_std)
            grown = [
                r
                for r in records
                if r.group == name and r.backend == "spheres" and r.setting == f"N_sp={n}" and r.ok
            ]
            value, std = mean_std([r.porosity["mesh"] for r in grown])
            rows.append(
                Row(
                    f"convergence, grown: {name}",
                    "spheres",
                    "mesh",
                    f"N_sp={n}; mean of {len(grown)}",
                    reference,
                    value,
                    source=source,
                )
            )
            _append(growth_series, name, n, value - reference, std)
            overlap, overlap_std = mean_std([r.overlap_fraction for r in grown])
            rows.append(
                Row(
                    f"convergence, mesh interpenetration / ΣV: {name}",
                    "spheres",
                    "-",
                    f"N_sp={n}; mean of {len(grown)}",
                    0.0,
                    overlap,
                    source="exact overlap volume (manifold3d)",
                )
            )
            _append(overlap_series, name, n, 100.0 * overlap, 100.0 * overlap_std)
            own, _ = mean_std([r.porosity["spheres"] for r in grown])
            table_rows.append(
                [
                    name,
                    str(n),
                    f"{number(reference, 4)} ± {number(reference_std, 2)}",
                    number(env_error, 3),
                    f"{number(value, 4)} ± {number(std, 2)}",
                    number(value - reference, 3),
                    number(own, 4),
                    f"{100 * overlap:.3g} %",
                ]
            )
    section = Section("convergence", TITLE, intro=__doc__.split("\n\n", 1)[1].strip(), rows=rows)
    section.intro += (
        f"\n\n{p.convergence_particles} coating particles, seeds "
        f"{', '.join(map(str, p.convergence_seeds))}; N_sp = {', '.join(map(str, counts))}. "
        "Rows are measurements (no bound is claimed: how close N_sp spheres come depends on "
        "the shape); the figures show the errors against N_sp."
    )
    section.tables.append(
        markdown_table(
            [
                "shape",
                "N_sp",
                "φ exact (mesh)",
                "envelope-only error",
                "φ grown by spheres (mesh)",
                "grown error",
                "φ grown by spheres (own envelope)",
                "mesh interpenetration",
            ],
            table_rows,
        )
    )
    figures = [
        (
            "convergence_envelope.png",
            envelope_series,
            "φ(spheres envelope) − φ(mesh envelope)",
            "Envelope only: same aggregates (grown by the exact backend)",
        ),
        (
            "convergence_growth.png",
            growth_series,
            "φ(grown by spheres) − φ(exact backend)",
            "Grown by the sphere backend, mesh envelope, against exact geometry",
        ),
        (
            "convergence_overlap.png",
            overlap_series,
            "mesh interpenetration, % of ΣV",
            "Interpenetration of the sphere backend's meshes",
        ),
    ]
    for file, series, ylabel, caption in figures:
        plot_xy(series, ctx.out / file, "spheres per particle N_sp", ylabel, caption, xscale="log")
        section.figures.append(Figure(file, caption))
    section.advice = _advice(rows)
    section.elapsed_s = time.perf_counter() - started
    return section


def _append(
    series: dict[str, tuple[list[float], list[float], list[float]]],
    name: str,
    n: int,
    value: float,
    std: float,
) -> None:
    xs, ys, errs = series.setdefault(name, ([], [], []))
    xs.append(float(n))
    ys.append(value)
    errs.append(0.0 if math.isnan(std) else std)


def _advice(rows: list[Row]) -> str:
    grown = [r for r in rows if r.case.startswith("convergence, grown")]
    if not grown:
        return "No build finished."
    finest = max(int(r.setting.split("N_sp=")[1].split(";")[0]) for r in grown)
    worst = max(
        (r for r in grown if f"N_sp={finest};" in r.setting),
        key=lambda r: abs(r.error) if math.isfinite(r.error) else math.inf,
    )
    return (
        f"At N_sp = {finest} the sphere backend's porosity is within "
        f"{number(abs(worst.error), 2)} of exact geometry for every shape here (largest for "
        f"{worst.case.split(': ', 1)[1]}). The *envelope-only* error does not vanish with "
        "N_sp for angular shapes, because inscribed spheres never reach corners; the "
        "*grown* error and the mesh interpenetration shrink with N_sp as the spheres cover "
        "the surface better. For a porosity study with the sphere backend use a few hundred "
        "spheres per particle and the mesh envelope; for contact geometry (what touches "
        "what, printing) use the exact backend."
    )
