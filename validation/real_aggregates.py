"""Real aggregates: 27Sk21 (Sakurajima) and EJ15 (Eyjafjallajökull).

The example configs (``examples/*_loose.toml`` and ``*_tight.toml``: the measured coating
size tables, loose Ω = 1°, N_r = N_o = 1 and tight Ω = 50°, N_r = 30, N_o = 10) are grown
in random and in sequential (largest first) order, with the paper's ash ellipsoids and
with spheres of the same equivalent diameters, by both backends for the same seeds. Each
configuration is a study of ``validation.compare`` — the code path of
``scarlet compare``.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any

from scarlet.config import read_document
from validation.compare import DEFAULT_SETTINGS, seeds_for, study_from_records, study_specs
from validation.context import Context
from validation.report import number
from validation.results import Row, Section
from validation.runs import RunSpec

TITLE = "Real aggregates"

#: Agreement accepted between a backend and exact geometry on a real aggregate's mean
#: porosity: ``None`` for twice the standard error of the difference over the seeds.
POROSITY_TOLERANCE = None


def configuration(ctx: Context, name: str, setup: str, order: str, shapes: str) -> dict[str, Any]:
    """The config document of one real-aggregate configuration."""
    doc = copy.deepcopy(read_document(ctx.examples / f"{name}_{setup}.toml"))
    doc["sizes"]["order"] = order
    if shapes == "spheres":
        doc["core"] = {k: v for k, v in doc["core"].items() if k in ("size", "kind")}
        doc["core"]["shape"] = "sphere"
        doc["coating"] = [{"shape": "sphere"}]
    return doc


def run(ctx: Context) -> Section:
    """Grow every real-aggregate configuration with both backends."""
    started = time.perf_counter()
    p = ctx.profile
    section = Section("real_aggregates", TITLE, intro=__doc__.split("\n\n", 1)[1].strip())
    studies = []
    for name in p.real_aggregates:
        for setup in p.real_setups:
            for order in p.real_orders:
                for shapes in p.real_shapes:
                    doc = configuration(ctx, name, setup, order, shapes)
                    label = f"{name} {setup}, {order} order, {shapes}"
                    figure = f"real_{name}_{setup}_{order}_{shapes}.png"
                    studies.append((label, figure, doc))
    # One pool for every build, so that the workers stay busy across configurations.
    specs = [
        spec
        for label, _, doc in studies
        for spec in study_specs(
            doc, ctx.examples, label, DEFAULT_SETTINGS, seeds_for(doc, p.real_repetitions)
        )
    ]
    # Longest builds first, so that no worker is left with a long one at the end.
    specs.sort(key=_expected_cost, reverse=True)
    records = ctx.run(specs, TITLE)
    for label, figure, _ in studies:
        runs = [r for r in records if r.group == label]
        study = study_from_records(label, runs, ctx.out, figure, POROSITY_TOLERANCE)
        section.rows += study.rows
        section.tables.append(study.table)
        section.figures += study.figures
    section.intro += (
        f"\n\n{p.real_repetitions} seeds per backend. Expected value: the exact backend's "
        "mean porosity (mesh envelope). Each porosity row is a comparison: the backend "
        "*agrees* with exact geometry when its mean differs by at most twice the standard "
        "error of the difference (the seed-to-seed scatter), and *differs* otherwise — a "
        "finding about the method, not a failure of the software."
    )
    section.advice = _advice(section.rows)
    section.elapsed_s = time.perf_counter() - started
    return section


def _expected_cost(spec: RunSpec) -> float:
    """Rough relative cost of a build: candidates per particle × particles."""
    doc = spec.document
    placement, sizes = doc.get("placement", {}), doc.get("sizes", {})
    candidates = placement.get("n_rays", 1) * placement.get("n_orientations", 1)
    return float(candidates * sizes.get("replicate", 1) * (2 if spec.check_repeat else 1))


def _advice(rows: list[Row]) -> str:
    """What the real-aggregate rows say about the sphere backend."""
    mesh = [r for r in rows if r.backend == "spheres" and r.envelope == "mesh"]
    overlap = [r.value for r in rows if r.case.endswith("interpenetration / ΣV")]
    if not mesh:
        return "No sphere-backend build finished."
    agree = [r for r in mesh if r.passed]
    worst = max(mesh, key=lambda r: abs(r.error) if math.isfinite(r.error) else math.inf)
    text = (
        f"In {len(agree)} of {len(mesh)} configurations the sphere backend's mean porosity "
        "(mesh envelope) cannot be told from exact geometry's within the seed-to-seed "
        f"scatter; the largest difference is {number(worst.error, 2)} "
        f"({worst.case.removesuffix(': porosity')}, exact {number(worst.expected, 3)})."
    )
    if overlap:
        text += (
            f" Its meshes interpenetrate by {100 * min(overlap):.2g}–{100 * max(overlap):.2g} % "
            "of the solid volume."
        )
    differ = [r for r in mesh if not r.passed]
    if differ:
        overlap_of = {
            r.case.removesuffix(": mesh interpenetration / ΣV"): r.value
            for r in rows
            if r.case.endswith("interpenetration / ΣV")
        }
        listed = []
        for r in differ:
            label = r.case.removesuffix(": porosity")
            share = overlap_of.get(label, math.nan)
            inter = f", meshes interpenetrating {100 * share:.2g} %" if math.isfinite(share) else ""
            listed.append(f"{label} ({number(r.error, 2)} against {number(r.expected, 3)}{inter})")
        text += (
            " It differs beyond the scatter in: "
            + "; ".join(listed)
            + ". Where the candidate selection packs particles tightly, it finds the gaps "
            "that the spheres leave uncovered at the particles' surfaces, so the meshes "
            "sink into each other and the aggregate comes out denser than the real one."
        )
    return text + (
        " For the porosity and density of real aggregates the sphere backend with a few "
        "hundred spheres per particle is a fast stand-in where these rows agree; for "
        "contacts, printed replicas, or any configuration where they do not, use the exact "
        "backend."
    )
