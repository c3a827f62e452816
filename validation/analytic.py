"""Analytic cases: aggregates whose porosity is known exactly.

* Two spheres in contact, grown by the engine (a core sphere and one coating sphere, in
  a loose and a dense setup, several seeds): the porosity depends only on the diameter
  ratio, 0.20 for equal spheres.
* Fixed arrangements of equal touching spheres — a regular tetrahedron, a 2×2×2 simple
  cubic block, a face-centred cubic unit cell, a chain of five — evaluated as given
  aggregates, and also assembled by
  each backend's own contact search (each sphere brought in along a line on which its
  first contact is its target position).
* Menger sponges of level 1–3 (built-in, and the level-2 and level-3 STL files), whose
  porosity inside their cube is 1 − (20/27)^n.

Every value is computed with both envelopes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from scarlet.backend.registry import get_backend
from scarlet.output.saved import evaluate_aggregate
from scarlet.placements import Aggregate, Placement, ShapeSpec
from scarlet.shapes.shape import Shape, load_shape
from scarlet_validation.compare import study_specs
from scarlet_validation.context import Context
from scarlet_validation.geometry import (
    Arrangement,
    arrangements,
    assemble,
    ball_pair_porosity,
    facet_depth,
    menger_porosity,
    polytope_terms,
    spheres_envelope_bias,
)
from scarlet_validation.report import markdown_table, number
from scarlet_validation.results import Row, Section
from scarlet_validation.run_types import RunRecord, Setting

TITLE = "Analytic cases"

#: Porosity tolerance of every analytic case with a sphere-exact representation.
POROSITY_TOLERANCE = 0.002
#: Contact tolerance of the assembled arrangements (the engine's default).
CONTACT_TOLERANCE = 1e-4
#: The paper's over-estimate of the Menger sponge porosity with its sphere method.
PAPER_MENGER = {2: 0.14, 3: 0.04}

#: The values the issue and specification §6 quote, and half a unit of their last digit: each is
#: checked against the derivation.
QUOTED = {
    "two equal spheres": (0.20, 5e-3),
    "regular tetrahedron of 4 touching spheres": (0.28773, 5e-6),
    "2×2×2 simple-cubic block": (0.39115, 5e-6),
    "chain of 5 touching spheres": (0.2857, 5e-5),
}

#: The lattice-cell porosities specification §6 quotes for the cubic blocks (the infinite
#: lattice's value, not the hull of the block), checked against 1 − n·(π/6)/a³.
QUOTED_CELL = {
    "2×2×2 simple-cubic block": (0.476, 5e-4),
    "face-centred cubic cell of 14 touching spheres": (0.2595, 5e-5),
}

SETUPS = {
    "loose": {"cone_aperture_deg": 1.0, "n_rays": 1, "n_orientations": 1},
    "dense": {"cone_aperture_deg": 90.0, "n_rays": 30, "n_orientations": 10},
}


def sphere_tolerance(envelope: str, sphere: Shape) -> float:
    """Porosity tolerance of a case made of faceted spheres under ``envelope``.

    0.002 for the mesh envelope; for the spheres envelope 0.002 plus its known volume
    shortfall for a ball (:func:`~scarlet_validation.geometry.spheres_envelope_bias`), which
    is what a hull dominated by one large sphere loses.
    """
    if envelope != "spheres":
        return POROSITY_TOLERANCE
    points = get_backend("spheres").validate_options({})["envelope_points_per_sphere"]
    return POROSITY_TOLERANCE + spheres_envelope_bias(sphere, points)


def sphere_settings(ctx: Context) -> list[Setting]:
    """The sphere backend at one sphere and at a realistic N_sp, and the exact backend."""
    return [
        Setting.of("spheres", {"n_spheres": 1}),
        Setting.of("spheres", {"n_spheres": ctx.profile.realistic_n_spheres}),
        Setting.of("exact"),
    ]


def two_sphere_document(ratio: float, setup: str, n_spheres: int) -> dict[str, Any]:
    """Config of a core sphere of diameter ``ratio`` hit by one sphere of diameter 1."""
    return {
        "core": {"shape": "sphere", "size": float(ratio)},
        "coating": [{"shape": "sphere"}],
        "sizes": {"values": [1.0]},
        "placement": dict(SETUPS[setup]),
        "spheres": {"n_spheres": n_spheres},
    }


def _two_spheres(ctx: Context) -> list[Row]:
    specs, cases = [], []
    for ratio in ctx.profile.analytic_ratios:
        for setup in SETUPS:
            doc = two_sphere_document(ratio, setup, ctx.profile.realistic_n_spheres)
            group = study_specs(
                doc,
                ".",
                f"two spheres {ratio:g}:1, {setup}",
                sphere_settings(ctx),
                ctx.profile.analytic_seeds,
            )
            specs += group
            cases += [(ratio, setup)] * len(group)
    records = ctx.run(specs, TITLE)
    groups: dict[tuple[float, str, str, str], list[RunRecord]] = {}
    for (ratio, setup), record in zip(cases, records, strict=True):
        groups.setdefault((ratio, setup, record.backend, record.setting), []).append(record)
    rows = []
    sphere = load_shape(ShapeSpec.of("sphere"))
    for (ratio, setup, backend, setting), runs in groups.items():
        expected = ball_pair_porosity(ratio)
        name = (
            "two equal spheres (grown)"
            if ratio == 1
            else f"two spheres, diameters {ratio:g}:1 (grown)"
        )
        for envelope in ("mesh", "spheres"):
            values = [r.porosity.get(envelope, math.nan) if r.ok else math.nan for r in runs]
            worst = max(values, key=lambda v: abs(v - expected) if math.isfinite(v) else math.inf)
            rows.append(
                Row(
                    name,
                    backend,
                    envelope,
                    f"{setting}, {setup}; worst of {len(runs)} seeds",
                    expected,
                    worst,
                    sphere_tolerance(envelope, sphere),
                    source="hull of two balls",
                )
            )
    return rows


def _evaluate(
    aggregate: Aggregate, shapes: Mapping[ShapeSpec, Shape], n_spheres: int
) -> dict[str, float]:
    results = evaluate_aggregate(
        aggregate, shapes, ["mesh", "spheres"], {"spheres": {"n_spheres": n_spheres}}
    )
    return {name: float(m["porosity"]) for name, m in results.items()}


def _arrangement_rows(ctx: Context, arrangement: Arrangement, sphere: Shape) -> list[Row]:
    expected = arrangement.porosity
    source = "Steiner formula"
    rows = []
    quotes = (
        (
            QUOTED,
            "quoted reference value",
            "issue 4 / specification §6",
            expected,
            "Steiner formula (derived below)",
        ),
        (
            QUOTED_CELL,
            "quoted lattice-cell porosity",
            "specification §6",
            arrangement.cell_porosity,
            "1 − n·(π/6)/a³ of the unit cell (not the hull of the block)",
        ),
    )
    for table, what, origin, derived, derivation in quotes:
        if arrangement.name in table:
            quoted, digits = table[arrangement.name]
            rows.append(
                Row(
                    f"{arrangement.name}: {what}",
                    "-",
                    "-",
                    origin,
                    derived,
                    quoted,
                    digits,
                    source=derivation,
                )
            )
    rows.append(
        Row(
            f"{arrangement.name}: Steiner formula, numerical check",
            "-",
            "-",
            "hull of 40,962 points per ball",
            expected,
            arrangement.sampled_porosity(6),
            2e-4,
            source=source,
        )
    )
    shapes = {sphere.spec: sphere}
    given = arrangement.aggregate(sphere)
    for n_spheres in sorted({1, ctx.profile.realistic_n_spheres}):
        values = _evaluate(given, shapes, n_spheres)
        for envelope, value in values.items():
            if envelope == "mesh" and n_spheres != 1:
                continue
            setting = "as given" if envelope == "mesh" else f"as given, N_sp={n_spheres}"
            rows.append(
                Row(
                    arrangement.name,
                    "given",
                    envelope,
                    setting,
                    expected,
                    value,
                    sphere_tolerance(envelope, sphere),
                    source=source,
                )
            )
    true_contacts = sum(len(arrangement.contacts(i)) for i in range(1, len(arrangement.centres)))
    # Two faceted spheres touch at a centre distance between D − 2·depth and D (plus the
    # contact gap), whatever the backend: that bounds the contact error.
    contact_bound = 2.0 * facet_depth(sphere) / sphere.feret + CONTACT_TOLERANCE
    for setting in sphere_settings(ctx):
        backend = get_backend(setting.backend)(setting.option_dict)
        label = setting.label()
        built = assemble(backend, sphere, arrangement, CONTACT_TOLERANCE)
        rows.append(
            Row(
                f"{arrangement.name}: centre distance error at contact / D",
                setting.backend,
                "-",
                f"{label}, assembled",
                0.0,
                built.contact_error,
                contact_bound,
                source="touching pairs at distance D",
            )
        )
        found = sum(len(p) for p in built.partners)
        rows.append(
            Row(
                f"{arrangement.name}: contacts reported",
                setting.backend,
                "-",
                f"{label}, assembled",
                float(true_contacts),
                float(found),
                source="touching pairs of the arrangement",
            )
        )
        if built.aggregate is None:
            continue
        n_spheres = setting.option_dict.get("n_spheres", ctx.profile.realistic_n_spheres)
        for envelope, value in _evaluate(built.aggregate, shapes, n_spheres).items():
            rows.append(
                Row(
                    arrangement.name,
                    setting.backend,
                    envelope,
                    f"{label}, assembled",
                    expected,
                    value,
                    sphere_tolerance(envelope, sphere),
                    source=source,
                )
            )
    return rows


def _menger_rows(ctx: Context) -> list[Row]:
    rows = []
    n_spheres = ctx.profile.realistic_n_spheres
    spheres = get_backend("spheres")({"n_spheres": n_spheres})
    specs = [(n, ShapeSpec.of("menger", {"level": n}), "built-in") for n in (1, 2, 3)]
    for level, spec, origin in specs:
        shape = load_shape(spec)
        aggregate = Aggregate(Placement(spec, 1.0, np.eye(3), np.zeros(3)))
        expected = menger_porosity(level)
        name = f"Menger sponge n = {level} ({origin})"
        results = evaluate_aggregate(
            aggregate, {spec: shape}, ["mesh", "spheres"], {"spheres": {"n_spheres": n_spheres}}
        )
        rows.append(
            Row(
                name,
                "given",
                "mesh",
                "the sponge alone",
                expected,
                results["mesh"]["porosity"],
                POROSITY_TOLERANCE,
                source="1 − (20/27)^n",
            )
        )
        rows.append(
            Row(
                name,
                "given",
                "spheres",
                f"the sponge alone, N_sp={n_spheres}",
                expected,
                results["spheres"]["porosity"],
                source="1 − (20/27)^n",
            )
        )
        # The paper's own definition: the spheres' volume inside the spheres' hull.
        packed = spheres.describe(spheres.prepare(shape))["packing_fraction"] * shape.volume
        paper = 1.0 - packed / results["spheres"]["volume_envelope"]
        reported = PAPER_MENGER.get(level)
        rows.append(
            Row(
                f"{name}: paper's definition (sphere volumes in the spheres envelope)",
                "given",
                "spheres",
                f"N_sp={n_spheres}",
                expected,
                paper,
                source=f"paper: +{100 * reported:.0f} %" if reported else "1 − (20/27)^n",
            )
        )
    return rows


def _derivation() -> str:
    lines = [
        "**Expected values.** For equal balls of radius r the convex hull is the Minkowski "
        "sum of the polytope P of their centres with a ball, so Steiner's formula gives its "
        "volume exactly: V = V_P + S_P·r + M_P·r² + (4/3)πr³, with V_P and S_P the volume "
        "and surface area of P and M_P = ½ Σ_edges ℓ_e (π − θ_e) its integral mean "
        "curvature (θ_e the interior dihedral angle at edge e; for a planar polygon "
        "S_P = 2·area and M_P = (π/2)·perimeter, for a segment of length ℓ M_P = πℓ). "
        "Spheres of diameter 1 (r = ½, centre spacing a = 1):",
        "",
    ]
    table = []
    for arrangement in arrangements():
        v, s, m = polytope_terms(arrangement.centres)
        hull = v + s * 0.5 + m * 0.25 + math.pi / 6.0
        table.append(
            [
                arrangement.name,
                number(v, 6),
                number(s, 6),
                number(m, 6),
                number(hull, 7),
                number(len(arrangement.centres) * math.pi / 6.0, 7),
                f"{arrangement.porosity:.6f}",
            ]
        )
    lines.append(
        markdown_table(["arrangement", "V_P", "S_P", "M_P", "V_hull", "ΣV_balls", "φ"], table)
    )
    lines += [
        "",
        "* Tetrahedron (edge a): V_P = a³/(6√2), S_P = √3·a², six edges with "
        "θ = arccos(1/3), so M_P = 3a(π − arccos(1/3)). With a = 1, r = ½: "
        "V = √2/12 + √3/2 + ¾(π − arccos ⅓) + π/6 = 2.940450 and "
        "φ = 1 − (2π/3)/V = 0.287730.",
        "* Cubic block (cube of edge a = 1): V_P = 1, S_P = 6, twelve right-angled edges, "
        "M_P = 3π; V = 1 + 3 + 3π/4 + π/6 = 4 + 11π/12 and "
        "φ = 1 − (4π/3)/(4 + 11π/12) = 1 − 16π/(48 + 11π) = 0.391146. (The cell porosity "
        "1 − π/6 = 0.476 of specification §6 is that of the lattice's unit cell; the envelope "
        "here is the convex hull of the block, so the exact value is 0.391146.)",
        "* Face-centred cubic unit cell (8 corners and 6 face centres of a cube of edge "
        "a = √2, so that face-diagonal neighbours touch): the centres span the cube, "
        "V_P = a³ = 2√2, S_P = 6a² = 12, M_P = 3πa = 3π√2; V = 2√2 + 6 + 3π√2/4 + π/6 "
        f"= {_fcc_hull():.6f} against 14·π/6, φ = {_fcc_porosity():.6f}. specification §6 quotes "
        "1 − π/(3√2) = 0.2595, the porosity of the lattice's unit cell (4 balls in a³); "
        "the hull of one cell holds whole balls that stick out of the cube, hence the "
        "larger value.",
        "* Chain of five (a segment of length 4a = 8r): M_P = 8πr, and the hull is a "
        "cylinder with two hemispherical ends, V = πr²·8r + (4/3)πr³ = (28/3)πr³, "
        "against a solid of 5·(4/3)πr³ = (20/3)πr³: φ = 1 − 20/28 = 2/7 = 0.285714.",
        "* Two balls of radii r₁ ≥ r₂ touching (d = r₁ + r₂, s = (r₁ − r₂)/d): the hull is "
        "a truncated cone tangent to both plus their outer caps, V = πr₁³(⅔ + s − s³/3) + "
        "πr₂³(⅔ − s + s³/3) + (π/3)d(1 − s²)²(r₁² + r₁r₂ + r₂²). Equal balls: "
        "V = (10/3)πr³, φ = 1 − (8/3)/(10/3) = 0.2 exactly; diameter ratios 3 and 10 give "
        f"{ball_pair_porosity(3):.6f} and {ball_pair_porosity(10):.6f}.",
        "* Menger sponge of level n inside its cube: each level keeps 20 of 27 sub-cubes, "
        "φ = 1 − (20/27)^n = 0.259259, 0.451303, 0.593557 for n = 1, 2, 3.",
        "",
        "The row *Steiner formula, numerical check* recomputes each hull independently from "
        "40,962 points on every ball (an inscribed polyhedron, so it may only fall short).",
    ]
    return "\n".join(lines)


def _fcc_hull() -> float:
    """Steiner volume of the hull of the FCC cell's balls (r = ½, a = √2)."""
    a = math.sqrt(2.0)
    return a**3 + 6 * a**2 * 0.5 + 3 * math.pi * a * 0.25 + math.pi / 6


def _fcc_porosity() -> float:
    return 1.0 - 14 * (math.pi / 6) / _fcc_hull()


def _worst(rows: list[Row], backend: str, envelope: str) -> float:
    """Largest |error| of the sphere cases (not the Menger sponges) for one combination."""
    errors = [
        abs(r.error)
        for r in rows
        if r.backend == backend
        and r.envelope == envelope
        and not r.case.startswith("Menger")
        and ":" not in r.case
    ]
    return max(errors, default=math.nan)


def _advice(rows: list[Row]) -> str:
    """What the analytic numbers say, from the rows themselves."""
    sphere_rows = [r for r in rows if not r.case.startswith("Menger") and not r.measured_only]
    failed = [r for r in sphere_rows if not r.passed]
    parts = []
    if failed:
        parts.append(
            f"{len(failed)} sphere check(s) failed (see the table): the backend concerned "
            "does not reproduce an exactly known aggregate and should not be trusted until "
            "that is fixed."
        )
    else:
        parts.append(
            "Both backends reproduce every sphere case: the largest porosity error is "
            f"{number(_worst(rows, 'exact', 'mesh'), 2)} for the exact backend, "
            f"{number(_worst(rows, 'spheres', 'mesh'), 2)} for the sphere backend (mesh "
            f"envelope) and {number(_worst(rows, 'spheres', 'spheres'), 2)} with the spheres "
            "envelope, against a tolerance of 0.002. For a sphere the sphere backend's first "
            "sphere is the inscribed sphere, so it is exact already at N_sp = 1; the "
            "remaining errors come from the faceted meshes and from the finite point set "
            "of the spheres envelope."
        )
    menger = [r for r in rows if r.case.startswith("Menger") and r.envelope == "spheres"]
    own = [r for r in menger if ":" not in r.case]
    paper = [r for r in menger if "paper's definition" in r.case]
    if own:
        parts.append(
            "On the Menger sponges the mesh envelope is exact, while the spheres envelope "
            "(the hull of the packed spheres, with the exact solid volume) gives "
            + ", ".join(f"{number(r.value, 3)} for n = {r.case.split('n = ')[1][0]}" for r in own)
            + " against "
            + ", ".join(number(r.expected, 3) for r in own)
            + ": the spheres cannot reach the cube's corners and edges, so the hull shrinks "
            "below the solid and the porosity can even turn negative. The paper's own "
            "definition (sphere volumes inside the spheres' hull) gives "
            + ", ".join(number(r.value, 3) for r in paper)
            + ", an over-estimate as the paper reported (14 % for n = 2, 4 % for n = 3 with "
            "its packings). Neither is a porosity of the sponge: for angular or "
            'non-convex particles use the mesh envelope (`[placement] envelope = "mesh"`), '
            "whatever the backend."
        )
    return " ".join(parts)


def run(ctx: Context) -> Section:
    """Run the analytic cases."""
    started = time.perf_counter()
    sphere = load_shape(ShapeSpec.of("sphere"))
    rows = [
        Row(
            "two equal spheres: quoted reference value",
            "-",
            "-",
            "issue 4 / specification §6",
            ball_pair_porosity(1.0),
            *QUOTED["two equal spheres"],
            source="hull of two balls",
        )
    ]
    rows += _two_spheres(ctx)
    for arrangement in arrangements():
        rows += _arrangement_rows(ctx, arrangement, sphere)
    rows += _menger_rows(ctx)
    n = ctx.profile.realistic_n_spheres
    intro = (
        f"Spheres are the built-in `sphere`, a polyhedron of {len(sphere.mesh.faces):,} "
        "triangles inscribed in the ball of diameter 1: its volume is "
        f"{100 * (1 - sphere.volume / (math.pi / 6)):.2f} % below the ball's and its faces lie "
        f"up to {facet_depth(sphere):.2g} inside it, which bounds the contact error "
        "(centre distances between 1 − 2·depth and 1). *Grown*: the engine places a "
        "coating sphere on a "
        f"core sphere, loose (Ω = 1°, N_r = N_o = 1) and dense (Ω = 90°, N_r = 30, "
        f"N_o = 10), for seeds {', '.join(map(str, ctx.profile.analytic_seeds))}; the row "
        "shows the seed farthest from the expected value. *Given*: the arrangement is "
        "evaluated as an aggregate built directly from its placements (no collision "
        "search). *Assembled*: the backend places each sphere with its own contact "
        "search, the sphere coming in along the line from the centroid of those already "
        "placed through its target, on which the first contact is the target; the "
        "position error measures the backend's contact, and *contacts reported* counts "
        "the partners it returned against the true touching pairs (a faceted sphere "
        "touches its other neighbours only to within its facets, which can exceed the "
        "contact tolerance). The sphere backend is run with one sphere per particle (the "
        f"inscribed sphere) and with N_sp = {n}; the spheres envelope of an "
        f"exact-backend aggregate uses N_sp = {n}.\n\n" + _derivation()
    )
    advice = _advice(rows)
    return Section("analytic", TITLE, intro, rows, advice, elapsed_s=time.perf_counter() - started)
