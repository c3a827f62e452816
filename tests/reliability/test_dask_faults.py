"""Dask misbehaving: a worker SIGKILLed in the middle of a sweep, a validation run and a
fit, and the scheduler lost. The job finishes with every run in its results exactly
once (the same as an undisturbed run), or, without a scheduler, stops with one clear
line and continues when the same command runs again.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from scarlet.errors import ScarletError
from scarlet.files.toml_write import dumps
from scarlet.fit.search import run_fit
from scarlet.output.folder_state import is_complete
from scarlet.sweep.driver import run_sweep
from scarlet_validation.record_store import RecordStore
from scarlet_validation.run_types import RunSpec, Setting
from scarlet_validation.runs import run_all
from tests.support.dask_cluster import ExternalCluster
from tests.support.faults import (
    checkpoint_with,
    kill_when,
    local_workers,
    small_build,
    small_document,
)


def sweep_file(folder: Path, repetitions: int) -> Path:
    small_build(folder)
    path = folder / "sweep.toml"
    path.write_text(f"base = 'build.toml'\nrepetitions = {repetitions}\nseed = 9\n")
    return path


def complete(out: Path) -> list[str]:
    """The runs of the sweep in ``out`` that are finished on disk."""
    return [folder.name for folder in out.glob("runs/*") if is_complete(folder)]


def placements(out: Path, run: str) -> bytes:
    return (out / "runs" / run / "placements.json").read_bytes()


def check_exactly_once(out: Path, rows: list[dict], reference: list[dict]) -> None:
    """Every run once, finished, and the very aggregate of the undisturbed sweep."""
    assert [row["run"] for row in rows] == [row["run"] for row in reference]
    assert all(row["status"] == "ok" for row in rows), [row["error"] for row in rows]
    lines = (out / "results.csv").read_text().splitlines()[1:]
    assert [line.split(",")[0] for line in lines] == [row["run"] for row in reference]
    for row, ref in zip(rows, reference, strict=True):
        assert row["porosity"] == ref["porosity"], row["run"]
        assert not (out / "runs" / row["run"] / "checkpoint.json").exists()


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path, list[dict]]:
    """A 6-run sweep, undisturbed, in this process."""
    folder = tmp_path_factory.mktemp("reference")
    sweep = sweep_file(folder, 6)
    return sweep, folder / "out", run_sweep(sweep, folder / "out", n_workers=1, plots=False)


def test_a_worker_killed_mid_sweep_loses_no_run_and_repeats_none(reference, tmp_path):
    sweep, ref_out, ref_rows = reference
    out = tmp_path / "out"
    killer = kill_when(lambda: checkpoint_with(out, 8), local_workers)
    rows = run_sweep(sweep, out, n_workers=2, plots=False)
    killer.join(timeout=1)
    assert killer.killed is not None, "no worker was killed"
    check_exactly_once(out, rows, ref_rows)
    for row in rows:
        assert placements(out, row["run"]) == placements(ref_out, row["run"])


@pytest.mark.slow
def test_a_worker_killed_mid_validation_keeps_every_record_once(tmp_path):
    specs = [
        RunSpec("pairs", Setting("spheres"), seed, small_document(), str(tmp_path))
        for seed in range(8)
    ]
    undisturbed = run_all(specs, workers=1)
    store = RecordStore(tmp_path / "records")
    killer = kill_when(lambda: len(list(store.folder.glob("*.json"))) >= 2, local_workers)
    records = run_all(specs, workers=2, store=store)
    killer.join(timeout=1)
    assert killer.killed is not None, "no worker was killed"
    assert [r.seed for r in records] == list(range(8)) and all(r.ok for r in records)
    assert [r.porosity for r in records] == [r.porosity for r in undisturbed]
    assert len(list(store.folder.glob("*.json"))) == len(specs)


@pytest.mark.slow
def test_a_worker_killed_mid_fit_keeps_its_budget(tmp_path):
    document = small_document(coating={"shape": "sphere", "subdivisions": 2})
    (tmp_path / "base.toml").write_text(dumps(document))
    fit = tmp_path / "fit.toml"
    fit.write_text(
        'base = "base.toml"\nrepetitions = 2\nbudget = 12\nseed = 3\n[observed]\n'
        'porosity = 0.6\nporosity_sd = 0.02\n[search]\n"sizes.replicate" = { lo = 2, hi = 9 }\n'
    )
    out = tmp_path / "out"
    killer = kill_when(lambda: checkpoint_with(out, 10), local_workers)
    ranked = run_fit(fit, out, n_workers=2)
    killer.join(timeout=1)
    assert killer.killed is not None, "no worker was killed"
    assert len(list((out / "runs").iterdir())) <= 12
    assert all(s.stats["porosity"][2] == 2 for s in ranked)  # every build of every setting


@pytest.mark.slow
def test_external_cluster_worker_and_scheduler_lost(reference, tmp_path):
    sweep, _, ref_rows = reference
    out = tmp_path / "out"
    with ExternalCluster(tmp_path) as cluster:  # a worker killed: the other one finishes
        killer = kill_when(lambda: checkpoint_with(out, 8), lambda: cluster.workers[:1])
        rows = run_sweep(sweep, out, scheduler=cluster.address, plots=False)
        assert killer.killed is not None
    check_exactly_once(out, rows, ref_rows)

    out = tmp_path / "lost"
    with ExternalCluster(tmp_path) as cluster:  # the scheduler killed: one clear error
        killer = kill_when(lambda: len(complete(out)) >= 2, lambda: [cluster.scheduler])
        with pytest.raises(ScarletError, match=r"lost the Dask scheduler tcp://.*run the same"):
            run_sweep(sweep, out, scheduler=cluster.address, plots=False)
        assert killer.killed is not None
    finished = {run: (out / "runs" / run / "metrics.json").stat().st_mtime_ns
                for run in complete(out)}  # fmt: skip
    kept = (out / "results.csv").read_text().splitlines()[1:]
    assert {line.split(",")[0] for line in kept} <= set(finished)
    assert 2 <= len(finished) < len(ref_rows)
    with ExternalCluster(tmp_path) as cluster:  # the same command, on a new scheduler
        rows = run_sweep(sweep, out, scheduler=cluster.address, plots=False)
    check_exactly_once(out, rows, ref_rows)
    for run, mtime in finished.items():  # what was finished before is not built again
        assert (out / "runs" / run / "metrics.json").stat().st_mtime_ns == mtime
