"""Sweeps: the sweep file, seeds, and real sweeps on local and external Dask clusters.

The builds are tiny (a sphere core of size 10, 30 small ellipsoids, 10 spheres per
shape, no pictures) so that a run takes a fraction of a second; what is tested is the
machinery around them: the same seeds give the same aggregates wherever they run, a
killed sweep resumes with nothing lost and nothing done twice, and a bad parameter set
fails alone.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scarlet.errors import ConfigError, ScarletError
from scarlet.files import atomic
from scarlet.output.lock import folder_lock
from scarlet.sweep.driver import configure_sweep_parser, run_sweep, run_sweep_command
from scarlet.sweep.run_folders import check_folder
from scarlet.sweep.spec import SweepSpec, load_sweep, run_seed
from tests.support.dask_cluster import external_cluster
from tests.support.paths import EXAMPLES

BUILD = """
[core]
shape = "sphere"
subdivisions = 3
size = 10.0

[[coating]]
shape = "ellipsoid"
axes = [3.0, 2.0, 1.5]
subdivisions = 3

[sizes]
values = [2.0, 2.5, 3.0, 3.5, 4.0, 4.5]
replicate = 5

[placement]
cone_aperture_deg = 10.0
seed = 1

[output]
pictures = false

[spheres]
n_spheres = 10
"""

GRID = """
[grid]
"placement.n_rays" = [1, 3]
"sizes.order" = ["random", "sequential"]
"""


#: ``scarlet sweep`` in a separate process (its parser alone, as the CLI registers it).
SWEEP_COMMAND = (
    "import argparse, sys\n"
    "from scarlet.sweep.driver import configure_sweep_parser, run_sweep_command\n"
    "parser = argparse.ArgumentParser(prog='scarlet sweep')\n"
    "configure_sweep_parser(parser)\n"
    "sys.exit(run_sweep_command(parser.parse_args(sys.argv[1:])))\n"
)


def sweep_command(argv: list[str]) -> int:
    """``scarlet sweep ARGV`` in this process; returns the exit status."""
    parser = argparse.ArgumentParser(prog="scarlet sweep")
    configure_sweep_parser(parser)
    return run_sweep_command(parser.parse_args(argv))


def write_sweep(folder: Path, body: str, name: str = "sweep.toml", build: str = BUILD) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "build.toml").write_text(build, encoding="utf-8")
    path = folder / name
    path.write_text(body, encoding="utf-8")
    return path


def read_results(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


def complete_runs(out: Path) -> set[str]:
    runs = out / "runs"
    if not runs.is_dir():
        return set()
    return {
        d.name
        for d in runs.iterdir()
        if (d / "metrics.json").is_file() and not (d / "checkpoint.json").is_file()
    }


def interrupted_runs(out: Path) -> dict[str, int]:
    """Runs with a checkpoint, and how many particles it holds."""
    found = {}
    for checkpoint in (out / "runs").glob("*/checkpoint.json"):
        with contextlib.suppress(OSError, ValueError):  # replaced or removed meanwhile
            doc = json.loads(checkpoint.read_text(encoding="utf-8"))
            found[checkpoint.parent.name] = len(doc["placements"]["particles"])
    return found


def placements(out: Path, run: str) -> dict:
    return json.loads((out / "runs" / run / "placements.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The 8-run reference sweep (4 parameter sets × 2 repetitions) on a LocalCluster."""
    folder = tmp_path_factory.mktemp("reference")
    sweep = write_sweep(folder, "base = 'build.toml'\nrepetitions = 2\nseed = 11\n" + GRID)
    out = folder / "out"
    rows = run_sweep(sweep, out, n_workers=2)
    return sweep, out, rows


# --------------------------------------------------------------------------- sweep file
@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("repetitions = 2\n", "base is missing"),
        ("base = 'nothing.toml'\n", "no such build config file"),
        ("base = 'build.toml'\nrepeats = 3\n", "unknown key.*repeats"),
        ("base = 'build.toml'\nrepetitions = 0\n", "repetitions = 0"),
        ("base = 'build.toml'\nrepetitions = 1.5\n", "repetitions = 1.5"),
        ("base = 'build.toml'\nseed = -3\n", "seed = -3"),
        ("base = 'build.toml'\n[grid]\n'placement.n_rays' = 3\n", r"\[grid\] placement.n_rays"),
        ("base = 'build.toml'\n[grid]\n'placement.n_rays' = []\n", "non-empty list"),
        ("base = 'build.toml'\n[grid]\nn_rays = [1, 2]\n", "dotted config key"),
        ("base = 'build.toml'\n[grid]\n'placement.seed' = [1, 2]\n", "own seed"),
        (
            "base = 'build.toml'\n[set]\n'sizes.order' = 'random'\n[grid]\n"
            "'sizes.order' = ['random']\n",
            "sizes.order is set in \\[set\\] and swept",
        ),
        (
            "base = 'build.toml'\n[grid]\n'sizes.order' = ['random']\n[[runs]]\n"
            "'sizes.order' = 'random'\n",
            "both \\[grid\\] and \\[\\[runs\\]\\]",
        ),
        (
            "base = 'build.toml'\n[[runs]]\nlabel = 'a'\n[[runs]]\nlabel = 'a'\n",
            "labels must differ",
        ),
        ("base = 'build.toml'\ngrid = 3\n", r"\[grid\] must be a table"),
    ],
)
def test_bad_sweep_files_name_the_key(tmp_path, body, match):
    sweep = write_sweep(tmp_path, body)
    with pytest.raises(ConfigError, match=match) as info:
        load_sweep(sweep)
    assert str(sweep) in str(info.value)


def test_bad_toml_names_the_file(tmp_path):
    sweep = write_sweep(tmp_path, "base = 'build.toml\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_sweep(sweep)


def test_grid_is_the_product_of_its_lists_in_file_order(tmp_path):
    spec = load_sweep(write_sweep(tmp_path, "base = 'build.toml'\nrepetitions = 3\n" + GRID))
    assert spec.keys == ("placement.n_rays", "sizes.order")
    assert [dict(s.values) for s in spec.sets] == [
        {"placement.n_rays": 1, "sizes.order": "random"},
        {"placement.n_rays": 1, "sizes.order": "sequential"},
        {"placement.n_rays": 3, "sizes.order": "random"},
        {"placement.n_rays": 3, "sizes.order": "sequential"},
    ]
    runs = spec.runs()
    assert [r.name for r in runs[:4]] == ["p000-r00", "p000-r01", "p000-r02", "p001-r00"]
    assert len(runs) == 12
    doc = spec.document(3, 99)
    assert doc["placement"] == {"cone_aperture_deg": 10.0, "seed": 99, "n_rays": 3}
    assert doc["sizes"]["order"] == "sequential"
    assert doc["output"]["stl"] is False  # sweeps need numbers only, unless asked for STLs
    assert spec.seed == 1  # defaults to the base config's placement.seed


def test_nested_keys_equal_quoted_keys(tmp_path):
    quoted = load_sweep(write_sweep(tmp_path / "a", "base = 'build.toml'\n" + GRID))
    nested = load_sweep(
        write_sweep(
            tmp_path / "b",
            "base = 'build.toml'\n[grid]\nplacement.n_rays = [1, 3]\n"
            "sizes.order = ['random', 'sequential']\n",
        )
    )
    assert [s.values for s in quoted.sets] == [s.values for s in nested.sets]


def test_runs_list_combines_with_the_grid_and_resolves_paths(tmp_path):
    body = (
        "base = 'configs/build.toml'\n"
        "[[runs]]\nlabel = 'loose'\n'placement.cone_aperture_deg' = 1.0\n"
        "[[runs]]\nlabel = 'mesh'\n'coating.0.shape' = 'shapes/particle.stl'\n"
        "[grid]\n'placement.n_rays' = [1, 2]\n"
    )
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "build.toml").write_text(BUILD, encoding="utf-8")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(body, encoding="utf-8")
    spec = load_sweep(sweep)
    assert [(s.label, s.values.get("placement.n_rays")) for s in spec.sets] == [
        ("loose", 1), ("loose", 2), ("mesh", 1), ("mesh", 2),
    ]  # fmt: skip
    assert spec.base == (tmp_path / "configs" / "build.toml").resolve()
    # A path in the sweep file is relative to the sweep file; results show it as written.
    mesh = spec.sets[2]
    assert mesh.values["coating.0.shape"] == "shapes/particle.stl"
    assert mesh.overrides["coating.0.shape"] == str(tmp_path / "shapes" / "particle.stl")
    # A set that leaves a swept key alone reports the base config's value.
    assert spec.value(0, "coating.0.shape") == "ellipsoid"
    assert spec.value(2, "placement.cone_aperture_deg") == 10.0


def test_seeds_are_deterministic_distinct_and_order_free(tmp_path):
    seeds = {run_seed(5, p, r) for p in range(200) for r in range(20)}
    assert len(seeds) == 4000
    assert all(0 <= s < 2**63 for s in seeds)
    assert run_seed(5, 3, 2) == run_seed(5, 3, 2) != run_seed(6, 3, 2)
    few = load_sweep(write_sweep(tmp_path, "base = 'build.toml'\nrepetitions = 2\n" + GRID))
    many = load_sweep(
        write_sweep(tmp_path, "base = 'build.toml'\nrepetitions = 5\n" + GRID, "more.toml")
    )
    # A run's seed depends only on (seed, set, repetition), not on the sweep's size.
    by_name = {r.name: r.seed for r in many.runs()}
    assert all(by_name[r.name] == r.seed for r in few.runs())


def test_folder_lock_refuses_a_second_sweep(tmp_path):
    with (
        folder_lock(tmp_path),
        pytest.raises(ScarletError, match="another sweep"),
        folder_lock(tmp_path),
    ):
        pass
    with folder_lock(tmp_path):  # released again
        pass


def test_run_folders_are_checked_before_reuse(tmp_path):
    record = {"seed": 1, "base_dir": "/data", "document": {"sizes": {"values": [1.0, 2.0]}}}
    folder = tmp_path / "p000-r00"
    assert check_folder(folder, record)  # new: needs its run.json
    atomic.write_json(folder / "run.json", record)
    assert not check_folder(folder, record)  # this very run
    other = {**record, "seed": 2}
    assert check_folder(folder, other)  # a record of a run that never started: replaceable
    (folder / "checkpoint.json").write_text("{}", encoding="utf-8")
    with pytest.raises(ScarletError, match=r"other settings \(seed changed"):
        check_folder(folder, other)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "metrics.json").write_text("{}", encoding="utf-8")
    with pytest.raises(ScarletError, match="did not make"):
        check_folder(foreign, record)


def test_every_set_invalid_is_an_error_before_anything_runs(tmp_path):
    sweep = write_sweep(tmp_path, "base = 'build.toml'\n[grid]\n'placment.n_rays' = [1, 2]\n")
    with pytest.raises(ConfigError, match=r"every parameter set is invalid.*placment"):
        run_sweep(sweep, tmp_path / "out")
    assert not (tmp_path / "out" / "runs").exists()


# ------------------------------------------------------------------------ real sweeps
def test_local_sweep_writes_every_run_and_the_table(reference):
    sweep, out, rows = reference
    spec = load_sweep(sweep)
    assert [row["run"] for row in rows] == [r.name for r in spec.runs()]
    assert [row["seed"] for row in rows] == [r.seed for r in spec.runs()]
    assert all(row["status"] == "ok" and row["error"] == "" for row in rows)
    table = read_results(out)
    assert [t["run"] for t in table] == [row["run"] for row in rows]
    for row, line in zip(rows, table, strict=True):
        folder = out / row["folder"]
        assert {"metrics.json", "placements.json", "history.csv", "run.json"} <= {
            p.name for p in folder.iterdir()
        }
        assert not (folder / "checkpoint.json").exists()
        metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
        assert metrics["seed"] == row["seed"]
        assert metrics["config"]["placement"]["n_rays"] == row["placement.n_rays"]
        assert metrics["config"]["sizes"]["order"] == row["sizes.order"]
        assert metrics["n_particles"] == 30
        assert 0.0 < row["porosity"] < 1.0
        assert float(line["porosity"]) == row["porosity"]
        assert int(line["seed"]) == row["seed"]
        assert line["placement.n_rays"] == str(row["placement.n_rays"])
        assert float(line["run_time_s"]) > 0
    # Different seeds grow different aggregates.
    assert placements(out, "p000-r00") != placements(out, "p000-r01")
    for plot in ("porosity_vs_collisions", "porosity_vs_placement.n_rays",
                 "porosity_vs_sizes.order"):  # fmt: skip
        assert (out / f"{plot}.png").stat().st_size > 1000
    plan = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
    assert [r["seed"] for r in plan["runs"]] == [row["seed"] for row in rows]


def test_external_cluster_gives_the_local_results(reference, tmp_path):
    sweep, local_out, local_rows = reference
    out = tmp_path / "out"
    with external_cluster(tmp_path) as address:
        rows = run_sweep(sweep, out, scheduler=address, plots=False)
    assert [row["run"] for row in rows] == [row["run"] for row in local_rows]
    assert all(row["status"] == "ok" for row in rows)
    for row, local in zip(rows, local_rows, strict=True):
        name = row["run"]
        remote_file = out / "runs" / name / "placements.json"
        local_file = local_out / "runs" / name / "placements.json"
        assert remote_file.read_bytes() == local_file.read_bytes(), name
        for key in ("seed", "porosity", "density", "size", "volume_envelope", "n_contacts"):
            assert row[key] == local[key], (name, key)


def test_killed_sweep_resumes_with_nothing_lost_or_redone(reference, tmp_path):
    sweep_ref, ref_out, ref_rows = reference
    # The reference sweep, saving a checkpoint after every particle so that a kill
    # leaves interrupted runs to resume (the checkpoint interval does not change results).
    body = sweep_ref.read_text(encoding="utf-8").replace(
        "[grid]", "[set]\n'output.checkpoint_seconds' = 0.0\n\n[grid]"
    )
    sweep = write_sweep(tmp_path, body)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-c", SWEEP_COMMAND, str(sweep), "--out", str(out),
         "--workers", "1", "--no-progress", "--no-plots"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    try:
        # Kill once two runs are complete and another is well short of its 30 particles.
        deadline = time.monotonic() + 120
        while len(complete_runs(out)) < 2 or not any(
            n <= 20 for n in interrupted_runs(out).values()
        ):
            assert proc.poll() is None, proc.stdout.read().decode()
            assert time.monotonic() < deadline, "the sweep made no progress"
            time.sleep(0.01)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker processes
        proc.wait()
    done_before = complete_runs(out)
    mtimes = {n: (out / "runs" / n / "metrics.json").stat().st_mtime_ns for n in done_before}
    assert 2 <= len(done_before) < len(ref_rows), "kill the sweep midway"
    assert interrupted_runs(out), "a run was interrupted, leaving its checkpoint to resume"
    partial = read_results(out)  # a valid table of the runs finished before the kill
    assert {row["run"] for row in partial} <= done_before
    assert all(row["status"] == "ok" for row in partial)

    rows = run_sweep(sweep, out, n_workers=2, plots=False)
    names = [row["run"] for row in rows]
    assert names == [row["run"] for row in ref_rows]  # no run missing, none twice
    assert [row["run"] for row in read_results(out)] == names
    assert all(row["status"] == "ok" for row in rows)
    assert complete_runs(out) == set(names)
    for name, mtime in mtimes.items():  # runs complete before the kill were not redone
        assert (out / "runs" / name / "metrics.json").stat().st_mtime_ns == mtime, name
    for name in names:  # and every run, resumed or not, is the reference aggregate
        assert placements(out, name) == placements(ref_out, name), name


def test_bad_parameter_set_fails_alone(tmp_path, capsys):
    body = (
        "base = 'build.toml'\nrepetitions = 2\n"
        "[[runs]]\nlabel = 'good'\n"
        "[[runs]]\nlabel = 'no rays'\n'placement.n_rays' = 0\n"
        "[[runs]]\nlabel = 'negative axis'\n'coating.0.axes' = [3.0, -2.0, 1.5]\n"
    )
    sweep = write_sweep(tmp_path, body)
    out = tmp_path / "out"
    assert sweep_command([str(sweep), "--out", str(out), "--workers", "1", "--no-progress"]) == 1
    table = {row["run"]: row for row in read_results(out)}
    assert len(table) == 6
    good = [table["p000-r00"], table["p000-r01"]]
    assert all(row["status"] == "ok" and float(row["porosity"]) > 0 for row in good)
    for name in ("p001-r00", "p001-r01"):  # rejected up front: never built
        assert table[name]["status"] == "failed"
        assert "n_rays" in table[name]["error"] and "ConfigError" in table[name]["error"]
        assert table[name]["porosity"] == ""
        assert not (out / "runs" / name).exists()
    for name in ("p002-r00", "p002-r01"):  # fails in its build, on the worker
        assert table[name]["status"] == "failed"
        assert "axes" in table[name]["error"]
    printed = capsys.readouterr().out
    assert "6 runs: 2 ok, 4 failed" in printed
    assert "p001-r00 failed: ConfigError" in printed


def test_changed_sweep_is_refused_and_more_repetitions_extend_it(reference, tmp_path):
    sweep_ref, ref_out, ref_rows = reference
    out = tmp_path / "out"
    shutil.copytree(ref_out, out)
    changed = write_sweep(
        tmp_path / "changed",
        sweep_ref.read_text(encoding="utf-8"),
        build=BUILD.replace("n_spheres = 10", "n_spheres = 12"),
    )
    with pytest.raises(ScarletError, match=r"other settings.*document"):
        run_sweep(changed, out)

    more = sweep_ref.parent / "more.toml"  # same base config, one more repetition
    more.write_text(
        sweep_ref.read_text(encoding="utf-8").replace("repetitions = 2", "repetitions = 3"),
        encoding="utf-8",
    )
    spec = load_sweep(more)
    assert isinstance(spec, SweepSpec)
    mtimes = {
        row["run"]: (out / row["folder"] / "metrics.json").stat().st_mtime_ns for row in ref_rows
    }
    rows = run_sweep(spec, out, n_workers=1, plots=False)
    assert [row["run"] for row in rows] == [r.name for r in spec.runs()]
    assert len(rows) == 12 and all(row["status"] == "ok" for row in rows)
    for name, mtime in mtimes.items():
        assert (out / "runs" / name / "metrics.json").stat().st_mtime_ns == mtime


SWEEPS = EXAMPLES / "sweeps"


@pytest.mark.parametrize("path", sorted(SWEEPS.glob("*.toml")), ids=lambda p: p.name)
def test_example_sweeps_are_valid(path):
    spec = load_sweep(path)
    assert spec.validate() == {}
    assert len(spec.runs()) == len(spec.sets) * spec.repetitions


def test_particle_pair_sweeps_use_the_16_ellipsoids_of_the_study():
    # ParticleParticleK of SCARLET-1.0: e = GRID[(K-1) % 4], f = GRID[(K-1) // 4]
    # (measured on the study's STL files, L = 10).
    grid = (0.25, 0.5, 0.75, 1.0)
    for setup in ("loose", "dense"):
        spec = load_sweep(SWEEPS / f"particle_pairs_{setup}.toml")
        shapes = {s.label: s.values for s in spec.sets}
        assert len(shapes) == 16
        sizes = sorted({s.values["core.size"] for s in spec.sets})
        assert [size / 10.0 for size in sizes] == list(range(1, 11))  # size ratios 1–10
        for k in range(1, 17):
            (values,) = [v for label, v in shapes.items() if label.startswith(f"K{k:02d} ")]
            e, f = values["core.e"], values["core.f"]
            assert (values["coating.0.e"], values["coating.0.f"]) == (e, f)
            assert (e, f) == (grid[(k - 1) % 4], grid[(k - 1) // 4])


def test_overwrite_starts_a_changed_sweep_over(tmp_path):
    body = "base = 'build.toml'\nrepetitions = 1\n"
    out = tmp_path / "out"
    assert sweep_command([str(write_sweep(tmp_path, body)), "--out", str(out),
                          "--workers", "1", "--no-progress", "--no-plots"]) == 0  # fmt: skip
    changed = write_sweep(tmp_path, body, build=BUILD.replace("n_spheres = 10", "n_spheres = 12"))
    with pytest.raises(ScarletError, match="other settings"):
        run_sweep(changed, out, n_workers=1, plots=False)
    argv = [str(changed), "--out", str(out), "--jobs", "1", "--no-progress", "--no-plots"]
    assert sweep_command([*argv, "--fresh"]) == 0
    record = json.loads((out / "runs" / "p000-r00" / "run.json").read_text(encoding="utf-8"))
    assert record["document"]["spheres"]["n_spheres"] == 12
    assert [row["status"] for row in read_results(out)] == ["ok"]
