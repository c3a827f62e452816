"""Real aggregates: 27Sk21 (Sakurajima) and EJ15 (Eyjafjallajökull).

The example configs (``examples/*_loose.toml`` and ``*_tight.toml``: the measured coating
size tables, loose Ω = 1°, N_r = N_o = 1 and tight Ω = 50°, N_r = 30, N_o = 10), without
their ``scarlet-1.0`` preset (our defaults, 300 spheres per shape), are grown
in random and in sequential (largest first) order, with the paper's ash ellipsoids and
with spheres of the same equivalent diameters, by both backends for the same seeds. Each
configuration is a study of ``scarlet_validation.compare`` — the code path of
``scarlet compare``.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any

from scarlet.config.build_config import read_document
from scarlet_validation.compare import DEFAULT_SETTINGS, seeds_for, study_from_records, study_specs
from scarlet_validation.context import Context
from scarlet_validation.report import number
from scarlet_validation.results import Row, Section
from scarlet_validation.run_types import RunSpec

TITLE = "Real aggregates"

#: Agreement accepted between a backend and exact geometry on a real aggregate's mean
#: porosity: ``None`` for twice the standard error of the difference over the seeds.
POROSITY_TOLERANCE = None

#: Seed-to-seed standard deviation of the porosity (mesh envelope) by configuration and
#: backend, measured over many seeds: the standard error of a mean of a few seeds uses
#: it instead of the σ of those few (the σ of 2 values is below a third of the true σ
#: one time in four). Configurations not listed use the σ of their own runs. Measured
#: on :func:`configuration` of the label, seeds 1–16 (sphere backend, each of the 0.2
#: and 0.3 orientation streams: σ 0.0138 and 0.0157, pooled 0.0148 over 32 builds) and
#: 1–10 (exact backend, 0.0129; spheres envelope 0.0130 — the envelope shifts each
#: aggregate's porosity by a nearly constant amount, so one σ serves both envelopes).
SEED_SCATTER: dict[str, dict[str, float]] = {
    "EJ15 loose, random order, ellipsoids": {"spheres": 0.0148, "exact": 0.0129},
}


def configuration(ctx: Context, name: str, setup: str, order: str, shapes: str) -> dict[str, Any]:
    """The config document of one real-aggregate configuration."""
    doc = copy.deepcopy(read_document(ctx.examples / f"{name}_{setup}.toml"))
    # Our defaults, not the study's preset (the ``paper`` family runs that): N_sp = 300,
    # and the core sized by its equivalent diameter as in the published validation report
    # (the study gave it as a maximum length; the backend comparison does not depend on it).
    doc.pop("preset", None)
    doc["spheres"] = {"n_spheres": 300}
    doc["core"]["kind"] = "equivalent_diameter"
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
    kinds: dict[str, tuple[str, str]] = {}
    for name in p.real_aggregates:
        for setup in p.real_setups:
            for order in p.real_orders:
                for shapes in p.real_shapes:
                    doc = configuration(ctx, name, setup, order, shapes)
                    label = f"{name} {setup}, {order} order, {shapes}"
                    figure = f"real_{name}_{setup}_{order}_{shapes}.png"
                    studies.append((label, figure, doc))
                    kinds[label] = (setup, shapes)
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
        study = study_from_records(
            label, runs, ctx.out, figure, POROSITY_TOLERANCE, SEED_SCATTER.get(label)
        )
        section.rows += study.rows
        section.tables.append(study.table)
        section.figures += study.figures
    section.intro += (
        f"\n\n{p.real_repetitions} seeds per backend. Expected value: the exact backend's "
        "mean porosity (mesh envelope). Each porosity row is a comparison: the backend "
        "*agrees* with exact geometry when its mean differs by at most twice the standard "
        "error of the difference, 2·√(σ_b²/n_b + σ_exact²/n_exact) (the difference cannot "
        "be told from the seed-to-seed scatter), and *differs* otherwise — a finding about "
        "the method, not a failure of the software. σ is each backend's seed-to-seed "
        "standard deviation of the porosity: measured over many seeds where recorded ("
        + _recorded_text()
        + "), else the standard deviation of this run's seeds. With few seeds a "
        "comparison has little power: *agrees* then means that a difference of the size "
        "of the tolerance cannot be seen, not that there is none."
    )
    section.advice = _advice(section.rows, kinds)
    section.elapsed_s = time.perf_counter() - started
    return section


def _recorded_text() -> str:
    """The recorded seed-to-seed σ, in words, for the report."""
    return "; ".join(
        f"{label}: "
        + ", ".join(f"σ_{backend} = {number(sigma, 2)}" for backend, sigma in sigmas.items())
        for label, sigmas in SEED_SCATTER.items()
    )


def _expected_cost(spec: RunSpec) -> float:
    """Rough relative cost of a build: candidates per particle × particles."""
    doc = spec.document
    placement, sizes = doc.get("placement", {}), doc.get("sizes", {})
    candidates = placement.get("n_rays", 1) * placement.get("n_orientations", 1)
    return float(candidates * sizes.get("replicate", 1) * (2 if spec.check_repeat else 1))


def _advice(rows: list[Row], kinds: dict[str, tuple[str, str]]) -> str:
    """What the real-aggregate rows say about the sphere backend.

    The advice is given by particle shape and setup (``kinds``: configuration label →
    (setup, particle shapes)).
    """
    mesh = [r for r in rows if r.backend == "spheres" and r.envelope == "mesh"]
    if not mesh:
        return "No sphere-backend build finished."
    overlap_of = {
        r.case.removesuffix(": mesh interpenetration / ΣV"): r.value
        for r in rows
        if r.case.endswith("interpenetration / ΣV")
    }
    groups: dict[tuple[str, str], list[Row]] = {}
    for row in mesh:
        groups.setdefault(kinds[row.case.removesuffix(": porosity")], []).append(row)
    parts = []
    for (setup, shapes), group in sorted(groups.items(), key=lambda item: item[0][::-1]):
        errors = [r.error for r in group if math.isfinite(r.error)]
        overlaps = [
            overlap_of[label]
            for label in (r.case.removesuffix(": porosity") for r in group)
            if label in overlap_of and math.isfinite(overlap_of[label])
        ]
        agree = sum(r.passed for r in group)
        text = (
            f"{shapes}, {setup}: agrees in {agree} of {len(group)} configurations, "
            f"difference {number(min(errors), 2)} to {number(max(errors), 2)}"
        )
        if overlaps:
            text += f", meshes interpenetrating {100 * max(overlaps):.2g} % at most"
        parts.append(text)
    return (
        "The sphere backend (N_sp = 300, mesh envelope) against exact geometry, by particle "
        "shape and setup — "
        + "; ".join(parts)
        + ". A sphere is its own single inscribed sphere, so with spherical particles the "
        "two backends collide the same solids and agree. An ellipsoid packed with a few "
        "hundred spheres keeps parts of its surface uncovered: particles sink into each "
        "other there (the interpenetration column), every contact ends a little closer, and "
        "the aggregate comes out denser than exact geometry; the more candidates the "
        "selection compares (tight setups keep the most compact of N_r × N_o), the more "
        "surely it finds those gaps. For porosity studies of non-spherical particles in "
        "tight setups, and for contacts or printed replicas, use the exact backend; the "
        "sphere backend is a fast stand-in for spheres and, within the difference shown, "
        "for loose setups."
    )
