"""Reproduction of the original study (Rossi & Bonadonna 2021): real aggregates.

The study's real-aggregate cases (``examples/EJ15_*.toml``, ``examples/27Sk21_loose.toml``)
are grown three ways, for the same seeds: under ``preset = "scarlet-1.0"`` (the study's
choices: spheres envelope, 15 spheres per fine-ash and 30 per coarse-ash ellipsoid, vertex
radius rule, Z–X–Z orientations, candidate closest to the core), with our defaults (mesh
envelope, 300 spheres per shape) and with the exact backend (mesh envelope). One more row
emulates a defect of the original code: its shape-by-size test made every 27Sk21 coating
particle a fine-ash ellipsoid (54 of the 750 should be coarse ash), those of 63 µm and
more at the coarse-ash length (``[[coating]] size_as``). The particle pair of the
study's Figs. 12–13 (``examples/pair_spheres.toml``: the pair script's own sphere, size
ratio 3, one sphere per particle), in Fig. 13's loose setup and Fig. 12's dense one, is
set beside the exact porosity of two touching balls. The table sets each
mean beside the study's published value, the original code's own figures (SCARLET-1.0 run
under GNU Octave by ``benchmarks/original/``, stored in
:mod:`scarlet_validation.original_code`) and the measured real aggregate.
"""

from __future__ import annotations

import copy
import time
from typing import Any

import numpy as np

from scarlet.cli.values import key_values
from scarlet.config.build_config import read_document
from scarlet.config.documents import apply_overrides
from scarlet_validation.compare import seeds_for
from scarlet_validation.context import Context
from scarlet_validation.geometry import ball_pair_porosity
from scarlet_validation.original_code import CASES, StoredCase, stored_cases
from scarlet_validation.report import number
from scarlet_validation.results import Row, Section
from scarlet_validation.run_types import EnvelopeChoice, RunRecord, RunSpec, Setting

TITLE = "Reproducing the original study"

#: The particle pair's size ratio (``examples/pair_spheres.toml``) and its exact porosity.
PAIR_RATIO = 3.0
PAIR_EXACT = ball_pair_porosity(PAIR_RATIO)

#: Case -> (example file, the study's value as text, the study's porosity range); for the
#: particle pair, the exact two-ball porosity ± 0.01.
STUDY = {
    "EJ15 loose": ("EJ15_loose", "73–76 %", (0.73, 0.76)),
    "EJ15 tight": ("EJ15_tight", "≈ 30 %", (0.28, 0.32)),
    "27Sk21 loose": ("27Sk21_loose", "≈ 73 % at ≈ 600 µm", (0.71, 0.75)),
    "pair loose": ("pair_spheres", f"two balls: {PAIR_EXACT:.3f}", (PAIR_EXACT - 0.01,
                                                                     PAIR_EXACT + 0.01)),
    "pair dense": ("pair_spheres", f"two balls: {PAIR_EXACT:.3f}", (PAIR_EXACT - 0.01,
                                                                     PAIR_EXACT + 0.01)),
}  # fmt: skip
#: Measured real aggregates (porosity range, D_agg in µm as text).
OBSERVED = {
    "EJ15": ("0.80–0.97", "≈ 200 µm"),
    "27Sk21": ("0.86 ± 0.04 (ρ 310 ± 50 kg/m³)", "635 ± 50 µm"),
}
#: How each case is grown: label, backend, envelope, document edit.
METHODS = ("preset", "our defaults", "exact")


def _document(
    ctx: Context, example: str, method: str, all_fine: bool, setup: tuple[str, ...] = ()
) -> dict[str, Any]:
    doc = copy.deepcopy(read_document(ctx.examples / f"{example}.toml"))
    doc = apply_overrides(doc, key_values(setup, "setup"))
    if method != "preset":
        doc.pop("preset", None)
        doc.setdefault("placement", {})["envelope"] = "mesh"
        doc["spheres"] = {"n_spheres": 300}
    if all_fine:
        # SCARLET-1.0's shape test: every particle the fine-ash shape, those ≥ 63 µm at
        # the coarse-ash length (so with about half their intended volume).
        doc["coating"] = [
            {"shape": "fine_ash", "size_range": [0.0, 63.0]},
            {"shape": "fine_ash", "size_range": [63.0, 1000.0], "size_as": "coarse_ash"},
        ]
    return doc


def _cases(ctx: Context) -> list[tuple[str, str, str, dict[str, Any]]]:
    """(case, method, envelope, document) of every configuration."""
    cases = []
    for case, (example, _, _) in STUDY.items():
        for method in METHODS:
            envelope = "spheres" if method == "preset" else "mesh"
            setup = CASES[case].setup if case in CASES else ()
            cases.append((case, method, envelope, _document(ctx, example, method, False, setup)))
    doc = _document(ctx, "27Sk21_loose", "preset", True)
    cases.append(("27Sk21 loose, all coating fine ash (original code's defect)", "preset",
                  "spheres", doc))  # fmt: skip
    return cases


def _verdict(value: float, bounds: tuple[float, float]) -> str:
    """Where ``value`` lies against the study's porosity range."""
    lo, hi = bounds
    if lo <= value <= hi:
        return "(within the study's range)"
    side, gap = ("above", value - hi) if value > hi else ("below", lo - value)
    return f"({side} the study's range by {number(gap, 2)})"


def _original_text(original: dict[str, StoredCase], case: str) -> str:
    """The original code's stored figures of ``case`` (run under Octave), as text."""
    stored = original.get(case)
    if stored is None:
        return "not run" if case in CASES else "–"
    s = stored.summary
    runs = s["porosity"].n
    if runs == 1:
        return f"{number(s['porosity'].mean, 3)} at {number(s['d_agg'].mean, 3)} µm (1 run)"
    return (
        f"{number(s['porosity'].mean, 3)} ± {number(s['porosity'].sd, 2)} at "
        f"{number(s['d_agg'].mean, 3)} µm ({runs} runs)"
    )


def _mean_sd(values: list[float]) -> tuple[float, float]:
    data = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if not len(data):
        return float("nan"), float("nan")
    return float(data.mean()), float(data.std(ddof=1)) if len(data) > 1 else 0.0


def run(ctx: Context) -> Section:
    """Grow the study's real-aggregate cases under the preset, our defaults and exact."""
    started = time.perf_counter()
    seeds_count = ctx.profile.paper_repetitions
    section = Section("paper", TITLE, intro=__doc__.split("\n\n", 1)[1].strip())
    specs = []
    cases = _cases(ctx)
    for case, method, envelope, doc in cases:
        backend = "exact" if method == "exact" else "spheres"
        envelopes = (EnvelopeChoice(envelope, envelope),)
        group = f"paper {case} [{method}]"
        for seed in seeds_for(doc, seeds_count):
            seed_doc = doc
            if method == "preset" and case in CASES and CASES[case].fills_per_run:
                # The original's script fills its particle anew in every run.
                seed_doc = apply_overrides(doc, key_values(CASES[case].per_seed(seed), "seed"))
            specs.append(
                RunSpec(group, Setting(backend), seed, seed_doc, str(ctx.examples), envelopes)
            )
    # The study's own settings first, exact geometry (the longest builds) last.
    specs.sort(key=lambda spec: spec.group.endswith("[exact]"))
    records = ctx.run(specs, TITLE)
    lines = [
        "| case | grown with | porosity | D_agg (µm) | study | original code | real aggregate |",
        "|---|---|---|---|---|---|---|",
    ]
    original = stored_cases()
    verdicts = []
    for case, method, envelope, _ in cases:
        runs: list[RunRecord] = [r for r in records if r.group == f"paper {case} [{method}]"]
        ok = [r for r in runs if r.error is None]
        porosity = _mean_sd([r.porosity.get(envelope, float("nan")) for r in ok])
        # D_agg = (6·V_ext/π)^(1/3) in the envelope the porosity uses.
        size = _mean_sd([(6.0 * r.volume_envelope.get(envelope, np.nan) / np.pi) ** (1 / 3)
                         for r in ok])  # fmt: skip
        key = case.split(",")[0]
        study_text, study_range = STUDY[key][1], STUDY[key][2]
        name = case.split()[0]
        setting = f"{method}, {envelope} envelope, {len(ok)} seeds"
        section.rows.append(Row(f"{case}: porosity", "exact" if method == "exact" else "spheres",
                                envelope, setting, float(np.mean(study_range)), porosity[0],
                                source=f"the study: {study_text}"))  # fmt: skip
        observed = OBSERVED.get(name, ("–", "–"))
        if method == "preset" and case in STUDY and np.isfinite(porosity[0]):
            verdicts.append(
                f"{case}: {number(porosity[0], 3)} {_verdict(porosity[0], study_range)}"
            )
        lines.append(
            f"| {case} | {method} ({envelope} envelope) | {number(porosity[0], 3)} ± "
            f"{number(porosity[1], 2)} | {number(size[0], 3)} ± {number(size[1], 2)} | "
            f"{study_text} | {_original_text(original, key)} | {observed[0]} at {observed[1]} |"
        )
    section.tables.append("\n".join(lines))
    section.intro += (
        f"\n\n{seeds_count} seeds per configuration. The porosity rows are measurements "
        "beside the study's value (no bound is claimed)."
    )
    section.advice = (
        "Under the preset (porosity in the spheres envelope): "
        + ("; ".join(verdicts) or "no build finished")
        + ". The study's porosities come from its choices: sparse sphere fillings (15–30 "
        "spheres per ash particle) and the hull of the sphere surfaces, which is smaller "
        "than the particles' own hull, so the aggregates look denser than they are. With "
        "300 spheres and the mesh envelope, and with exact geometry, the same aggregates "
        "are more porous: the real surfaces keep the particles apart and the envelope is "
        "the hull of what is there. Compare the exact rows with the measured aggregates, "
        "not with the study's curves."
    )
    section.elapsed_s = time.perf_counter() - started
    return section
