"""The validation suite: its reference geometry, its checks, ``scarlet compare`` and the
quick set end to end (CI fails when a validation case fails).
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scarlet.errors import ScarletError
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet_validation.cli import configure_compare_parser, run_compare_command
from scarlet_validation.geometry import (
    arrangements,
    ball_hull_volume,
    ball_pair_hull_volume,
    ball_pair_porosity,
    chain,
    cubic_block,
    facet_depth,
    fcc_cell,
    menger_porosity,
    tetrahedron,
)
from scarlet_validation.invariants import invariant_rows
from scarlet_validation.real_aggregates import SEED_SCATTER
from scarlet_validation.report import results_csv
from scarlet_validation.results import CSV_COLUMNS, Row
from scarlet_validation.run_types import RunRecord
from scarlet_validation.runs import placement_difference
from tests.support.dask_cluster import external_cluster

HEADER = "case,backend,envelope,setting,expected,value,error,tolerance,passed"


# ------------------------------------------------------------------ reference geometry
def test_steiner_formula_gives_the_quoted_reference_porosities():
    assert tetrahedron().porosity == pytest.approx(0.28773, abs=5e-6)
    assert cubic_block().porosity == pytest.approx(1 - 16 * math.pi / (48 + 11 * math.pi))
    assert cubic_block().porosity == pytest.approx(0.39115, abs=5e-6)
    assert chain().porosity == pytest.approx(2 / 7, abs=1e-12)
    assert ball_pair_porosity(1.0) == pytest.approx(0.2, abs=1e-12)
    assert menger_porosity(2) == pytest.approx(0.451303, abs=1e-6)
    # FCC unit cell, a = √2, r = ½: V = a³ + 6a²r + 3πar² + (4/3)πr³ against 14 balls.
    a = math.sqrt(2)
    hull = a**3 + 3 * a**2 + 0.75 * math.pi * a + math.pi / 6
    assert fcc_cell().porosity == pytest.approx(1 - 14 * math.pi / 6 / hull, abs=1e-12)
    assert fcc_cell().porosity == pytest.approx(0.422085, abs=1e-6)


def test_lattice_cell_porosities_are_the_quoted_packing_values():
    assert cubic_block().cell_porosity == pytest.approx(1 - math.pi / 6)
    assert fcc_cell().cell_porosity == pytest.approx(1 - math.pi / (3 * math.sqrt(2)))
    assert math.isnan(chain().cell_porosity)


def test_every_arrangement_ball_touches_an_earlier_one_and_none_overlap():
    for arrangement in arrangements():
        centres = arrangement.centres
        distance = np.linalg.norm(centres[:, None] - centres[None], axis=2)
        assert distance[np.triu_indices(len(centres), 1)].min() == pytest.approx(1.0)
        assert all(arrangement.contacts(i) for i in range(1, len(centres)))


def test_steiner_volume_matches_a_numerical_hull_of_points_on_the_balls():
    for arrangement in arrangements():
        assert arrangement.sampled_porosity(5) == pytest.approx(arrangement.porosity, abs=5e-4)


def test_degenerate_centre_sets_reduce_to_known_solids():
    r = 0.7
    assert ball_hull_volume(np.zeros((1, 3)), r) == pytest.approx(4 / 3 * math.pi * r**3)
    segment = np.array([[0.0, 0, 0], [2.0, 0, 0]])
    assert ball_hull_volume(segment, r) == pytest.approx(
        math.pi * r**2 * 2 + 4 / 3 * math.pi * r**3
    )
    square = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    expected = 2 * 1 * r + math.pi / 2 * 4 * r**2 + 4 / 3 * math.pi * r**3
    assert ball_hull_volume(square, r) == pytest.approx(expected)


def test_two_unequal_balls_hull_reduces_to_the_larger_ball_and_to_equal_balls():
    assert ball_pair_hull_volume(1.0, 1.0, 2.0) == pytest.approx(10 / 3 * math.pi)
    # A vanishing second ball touching the first: the hull is the first ball plus a cone
    # of no volume.
    assert ball_pair_hull_volume(1.0, 1e-9, 1.0) == pytest.approx(4 / 3 * math.pi, rel=1e-6)
    with pytest.raises(ValueError):
        ball_pair_hull_volume(2.0, 0.5, 1.0)


def test_facet_depth_of_the_builtin_sphere_is_small_and_positive():
    depth = facet_depth(load_shape(ShapeSpec.of("sphere")))
    assert 0 < depth < 1e-3


# ----------------------------------------------------------------------------- checks
def test_rows_pass_and_fail_by_their_check():
    assert Row("c", "b", "e", "s", 0.2, 0.2015, 0.002).passed
    assert not Row("c", "b", "e", "s", 0.2, 0.2025, 0.002).passed
    assert not Row("c", "b", "e", "s", 0.2, math.nan, 0.002).passed
    assert Row("c", "b", "e", "s", 0.0, -5.0, 0.1, check="upper").passed
    assert not Row("c", "b", "e", "s", 0.0, 0.2, 0.1, check="upper").passed
    assert not Row("c", "b", "e", "s", 0.0, -0.2, 0.1, check="lower").passed
    measured = Row("c", "b", "e", "s", 0.0, 123.0)
    assert measured.measured_only and measured.passed


def test_a_differing_comparison_is_reported_but_is_not_a_failure(tmp_path):
    from scarlet_validation.report import write_report
    from scarlet_validation.results import Section

    differ = Row(
        "agg: porosity", "spheres", "mesh", "N_sp=300", 0.50, 0.45, 0.01, kind="comparison"
    )
    agree = Row(
        "agg: porosity", "spheres", "spheres", "N_sp=300", 0.50, 0.505, 0.01, kind="comparison"
    )
    broken = Row("pair", "exact", "mesh", "x", 0.2, 0.25, 0.002)
    assert not differ.passed and not differ.failed and agree.passed
    assert broken.failed
    section = Section("s", "S", rows=[differ, agree])
    assert (section.n_failed, section.n_comparisons, section.n_differ, section.n_claims) == (
        0,
        2,
        1,
        0,
    )
    text = write_report(tmp_path, "t", [section]).read_text(encoding="utf-8")
    assert "every check passed; 1 of 2 backend comparisons agree" in text
    assert "**differs**" in text and "| agrees |" in text
    assert Section("t", "T", rows=[broken, differ]).n_failed == 1
    with pytest.raises(ValueError, match="unknown kind"):
        Row("c", "b", "e", "s", 0.0, 0.0, 1.0, kind="guess")


def test_results_csv_has_the_exact_header_and_full_precision():
    text = results_csv([Row("two, spheres", "exact", "mesh", "N=1", 0.2, 0.2000123, 0.002)])
    lines = text.splitlines()
    assert lines[0] == HEADER == ",".join(CSV_COLUMNS)
    record = next(csv.DictReader(text.splitlines()))
    assert record["case"] == "two, spheres"
    assert float(record["value"]) == 0.2000123
    assert record["passed"] == "True"


def _record(**changes) -> RunRecord:
    record = RunRecord("g", "N_sp=1", "spheres", 1, n_particles=3)
    record.coordination = record.expected_coordination = 1.5
    record.history = {"mesh": [0.2, 0.3, 0.4]}
    for key, value in changes.items():
        setattr(record, key, value)
    return record


def test_comparison_tolerance_uses_the_recorded_seed_to_seed_scatter():
    from scarlet_validation.compare import summarise

    def runs(backend: str, porosities: list[float]) -> list[RunRecord]:
        return [
            _record(backend=backend, setting=backend, seed=k, porosity={"mesh": p})
            for k, p in enumerate(porosities, start=1)
        ]

    # Two seeds that happen to lie close together (σ of the pair 0.0014): the σ of the
    # pair makes the bound 2·√(2·0.0014²/2) ≈ 0.004; the recorded σ (0.015) gives
    # 2·√(0.015²/2 + 0.02²/2) ≈ 0.035 — what two seeds can actually resolve.
    records = runs("spheres", [0.815, 0.817]) + runs("exact", [0.827, 0.829])
    (own,) = summarise("agg", records, envelopes=("mesh",))[0]
    (recorded,) = summarise(
        "agg", records, envelopes=("mesh",), scatter={"spheres": 0.015, "exact": 0.02}
    )[0]
    assert own.tolerance == pytest.approx(2 * 0.002 / math.sqrt(2), rel=1e-9)
    assert recorded.tolerance == pytest.approx(2 * math.sqrt((0.015**2 + 0.02**2) / 2))
    assert (own.passed, recorded.passed) == (False, True)
    # One seed: no σ of its own (∞), but a recorded σ still bounds the difference.
    single = runs("spheres", [0.815]) + runs("exact", [0.827])
    assert math.isinf(summarise("agg", single, envelopes=("mesh",))[0][0].tolerance)
    bound = summarise("agg", single, envelopes=("mesh",), scatter={"spheres": 0.01, "exact": 0.01})
    assert bound[0][0].tolerance == pytest.approx(2 * math.sqrt(2) * 0.01)


def test_invariant_rows_catch_each_violation():
    def failed(record: RunRecord) -> set[str]:
        return {r.case.split(": ", 1)[1] for r in invariant_rows([record]) if not r.passed}

    assert failed(_record()) == set()
    assert failed(_record(overlapping_pairs=1)) == {"no interpenetration (spheres geometry)"}
    assert failed(_record(lonely=1)) == {"every arrival touches an earlier body"}
    assert failed(_record(coordination=1.6)) == {"mean coordination 2(N−1)/N"}
    assert failed(_record(repeat_difference=1e-9)) == {"same seed → same aggregate"}
    assert failed(_record(error="BackendError: boom")) == {"every build finishes"}
    exact = _record(backend="exact", setting="CoACD parts", history={"mesh": [0.2, -0.01]})
    assert failed(exact) == {"porosity in [0, 1] after every collision"}
    # The sphere backend's meshes may overlap: a negative mesh porosity is reported only.
    assert failed(_record(history={"mesh": [0.2, -0.01]})) == set()


def test_placement_difference_sees_any_changed_coordinate():
    from scarlet.placements import Aggregate, Placement

    spec = ShapeSpec.of("sphere")
    core = Placement(spec, 1.0, np.eye(3), np.zeros(3))
    a = Aggregate(core, [Placement(spec, 1.0, np.eye(3), [1.0, 0, 0], (0,))])
    b = Aggregate(core, [Placement(spec, 1.0, np.eye(3), [1.0, 0, 1e-12], (0,))])
    assert placement_difference(a, a) == 0.0
    assert placement_difference(a, b) == pytest.approx(1e-12)
    assert placement_difference(a, Aggregate(core)) == math.inf


# ---------------------------------------------------------------------------- compare
def _figures_exist(report: Path) -> list[str]:
    text = report.read_text(encoding="utf-8")
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    for name in figures:
        assert (report.parent / name).is_file(), name
    return figures


def test_scarlet_compare_runs_both_backends_with_the_same_seeds(tmp_path):
    config = tmp_path / "pair.toml"
    config.write_text(
        '[core]\nshape = "ellipsoid"\naxes = [3.0, 2.5, 2.0]\nsize = 3.0\n\n'
        '[[coating]]\nshape = "ellipsoid"\naxes = [1.0, 0.6, 0.4]\n\n'
        "[sizes]\nvalues = [1.0, 1.0, 1.0, 1.0]\n\n"
        "[placement]\nseed = 4\n\n[spheres]\nn_spheres = 20\n",
        encoding="utf-8",
    )
    parser = argparse.ArgumentParser()
    configure_compare_parser(parser)
    out = tmp_path / "cmp"
    args = parser.parse_args([str(config), "--out", str(out), "--repetitions", "2", "--jobs", "1"])
    assert run_compare_command(args) == 0
    rows = list(csv.DictReader((out / "results.csv").read_text(encoding="utf-8").splitlines()))
    assert (out / "results.csv").read_text(encoding="utf-8").splitlines()[0] == HEADER
    porosity = [r for r in rows if r["case"].endswith("porosity")]
    assert {(r["backend"], r["envelope"]) for r in porosity} == {
        ("spheres", "mesh"),
        ("spheres", "spheres"),
        ("exact", "spheres"),
    }
    for r in porosity:
        assert 0.0 < float(r["expected"]) < 1.0 and math.isfinite(float(r["value"]))
        # A coarse sphere envelope may fall below the solid volume (negative porosity);
        # the mesh envelope of non-overlapping placements may not.
        if r["envelope"] == "mesh":
            assert 0.0 <= float(r["value"]) <= 1.0
    invariants = [r for r in rows if not r["case"].endswith(("porosity", "ΣV"))]
    assert invariants and all(r["passed"] == "True" for r in invariants)
    assert "porosity_bands.png" in _figures_exist(out / "report.md")
    runs = sorted(p.name for p in (out / "runs").glob("*/*"))
    assert runs == sorted(
        f"{b}-seed{s}" for b in ("exact-CoACDparts", "spheres-N_sp20") for s in (4, 5)
    )


def test_an_interrupted_comparison_resumes_from_its_finished_builds(tmp_path, monkeypatch):
    import scarlet_validation.runs
    from scarlet_validation.record_store import RecordStore

    config = tmp_path / "pair.toml"
    config.write_text(
        '[core]\nshape = "sphere"\nsize = 2.0\n\n[[coating]]\nshape = "sphere"\n\n'
        "[sizes]\nvalues = [1.0, 1.0]\n\n[spheres]\nn_spheres = 10\n",
        encoding="utf-8",
    )
    parser = argparse.ArgumentParser()
    configure_compare_parser(parser)
    out = tmp_path / "cmp"
    argv = [str(config), "--out", str(out), "--repetitions", "2", "--jobs", "1"]
    assert run_compare_command(parser.parse_args(argv)) == 0
    first = (out / "results.csv").read_text(encoding="utf-8")
    assert len(list((out / "records").glob("*.json"))) == 4  # 2 backends × 2 seeds

    # A second run into the same folder grows nothing: every build is reused.
    def no_build(spec):
        raise AssertionError(f"rebuilt {spec.group} seed {spec.seed}")

    monkeypatch.setattr(scarlet_validation.runs, "run_one", no_build)
    assert run_compare_command(parser.parse_args(argv)) == 0
    assert (out / "results.csv").read_text(encoding="utf-8") == first

    # --fresh forgets them; a failed build is never kept (it is retried next time).
    monkeypatch.setattr(
        scarlet_validation.runs,
        "run_one",
        lambda spec: RunRecord(spec.group, "s", spec.setting.backend, spec.seed, error="boom"),
    )
    assert run_compare_command(parser.parse_args([*argv, "--fresh"])) == 1
    assert not RecordStore(out / "records").folder.exists()


def test_scarlet_compare_refuses_a_missing_config(tmp_path):
    parser = argparse.ArgumentParser()
    configure_compare_parser(parser)
    args = parser.parse_args([str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")])
    from scarlet.errors import ConfigError

    with pytest.raises(ConfigError, match="no such config file"):
        run_compare_command(args)


# ------------------------------------------------------------------------- quick set
def test_quick_validation_suite_passes_every_check(tmp_path):
    out = tmp_path / "validation"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "validation",
            "--quick",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    text = (out / "results.csv").read_text(encoding="utf-8")
    assert text.splitlines()[0] == HEADER
    rows = list(csv.DictReader(text.splitlines()))
    # Backend comparisons are findings (the full report finds the sphere backend denser
    # than exact geometry on EJ15 ellipsoids); with the quick set's 2 seeds their verdict
    # is weak either way, so only a gross disagreement — beyond 4 standard errors
    # (twice the tolerance, from the recorded seed-to-seed σ) — fails here.
    comparisons = [r for r in rows if r["case"] == "EJ15 loose, random order, ellipsoids: porosity"]
    failed = [
        f"{r['case']} | {r['backend']} | {r['envelope']} | {r['setting']}: "
        f"{r['value']} vs {r['expected']} ± {r['tolerance']}"
        for r in rows
        if r["passed"] != "True"
        and not (r in comparisons and abs(float(r["error"])) <= 2 * float(r["tolerance"]))
    ]
    assert not failed, "\n".join(failed)
    assert len(comparisons) == 3
    sigma = SEED_SCATTER["EJ15 loose, random order, ellipsoids"]
    for r in comparisons:  # 2 seeds a side: 2·√(σ_b²/2 + σ_exact²/2)
        expected = 2 * math.sqrt(sigma[r["backend"]] ** 2 / 2 + sigma["exact"] ** 2 / 2)
        assert float(r["tolerance"]) == pytest.approx(expected), r
    assert result.returncode == 0, result.stderr[-2000:]
    cases = {r["case"] for r in rows}
    for expected in (
        "two equal spheres (grown)",
        "regular tetrahedron of 4 touching spheres",
        "2×2×2 simple-cubic block",
        "face-centred cubic cell of 14 touching spheres",
        "chain of 5 touching spheres",
        "Menger sponge n = 3 (built-in)",
    ):
        assert expected in cases
    claims = [r for r in rows if float(r["tolerance"]) != math.inf]
    assert len(claims) > 100
    figures = _figures_exist(out / "report.md")
    assert {"convergence_envelope.png", "fe_porosity_dense.png", "envelopes_scatter.png"} <= set(
        figures
    )


def test_compare_on_a_dask_cluster_gives_the_local_results(tmp_path):
    config = tmp_path / "pair.toml"
    config.write_text(
        '[core]\nshape = "sphere"\nsize = 2.0\n\n[[coating]]\nshape = "sphere"\n\n'
        "[sizes]\nvalues = [1.0, 1.0, 0.8]\n\n[spheres]\nn_spheres = 10\n",
        encoding="utf-8",
    )
    parser = argparse.ArgumentParser()
    configure_compare_parser(parser)
    local, remote = tmp_path / "local", tmp_path / "remote"
    argv = [str(config), "--repetitions", "2"]
    assert (
        run_compare_command(parser.parse_args([*argv, "--out", str(local), "--workers", "1"])) == 0
    )
    with external_cluster(tmp_path, n_workers=1) as address:
        args = parser.parse_args([*argv, "--out", str(remote), "--scheduler", address])
        assert run_compare_command(args) == 0
    assert (remote / "results.csv").read_text() == (local / "results.csv").read_text()
    with pytest.raises(ScarletError, match="--workers sets the size of the local cluster"):
        run_compare_command(parser.parse_args([*argv, "--workers", "2", "--scheduler", address]))


# ----------------------------------------------------------------------- figures
def test_report_figures_are_written_by_the_engine_at_its_dpi(tmp_path):
    from PIL import Image

    from scarlet.plotting.figure import DPI
    from scarlet_validation.figures import fe_maps, scatter

    scatter({"a": ([0.1, 0.5], [0.2, 0.4])}, tmp_path / "scatter.png", "x", "y", "t")
    fe_maps({"p": np.eye(2)}, [0.5, 1.0], [0.5, 1.0], tmp_path / "fe.png", "φ")
    with Image.open(tmp_path / "scatter.png") as image:
        assert image.size == (round(6.0 * DPI), round(5.4 * DPI))
    with Image.open(tmp_path / "fe.png") as image:
        assert image.size == (round((3.4 + 1.0) * DPI), round((3.1 + 0.6) * DPI))
    with pytest.raises(ScarletError, match="cannot write a figure"):
        scatter({"a": ([0.1], [0.2])}, tmp_path / "scatter.nope", "x", "y")
