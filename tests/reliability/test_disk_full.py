"""A full disk, a read-only folder: one clear line naming the file, every file already
there still whole, and the same command continues once space is freed.
"""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

from scarlet.cli.main import main
from scarlet.errors import FileWriteError, ScarletError
from scarlet.files import atomic
from scarlet.sweep.driver import run_sweep
from tests.support.faults import small_build


def build(config: Path, out: Path, *flags: str) -> int:
    return main(["build", str(config), "--out", str(out), "--no-progress", *flags])


def error_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("scarlet: error: "), lines
    assert "Traceback" not in lines[0]
    return lines[0]


def test_a_refused_write_names_the_file_and_leaves_the_old_version(tmp_path, monkeypatch):
    target = tmp_path / "metrics.json"
    atomic.write_json(target, {"old": True})
    document = {"values": list(range(5000))}
    size = len(json.dumps(document, indent=2)) + 1

    def full(fd: int, data: bytes) -> int:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "write", full)
    with pytest.raises(FileWriteError) as caught:
        atomic.write_json(target, document)
    message = str(caught.value)
    assert str(target) in message and "disk is full" in message
    assert f"needs {size / 1000:.1f} kB" in message and "free" in message
    assert caught.value.errno == errno.ENOSPC and isinstance(caught.value, ScarletError)
    assert json.loads(target.read_text()) == {"old": True}
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]  # no temporary left


def test_disk_full_during_placement_keeps_the_checkpoint_and_resumes(tmp_path, small_disk, capsys):
    config = small_build(tmp_path)
    reference = tmp_path / "reference"
    assert build(config, reference) == 0
    out = small_disk.path / "out"
    small_disk.fill(leave=24_000)  # the checkpoint outgrows it halfway through placement
    assert build(config, out) == 2
    line = error_line(capsys)
    assert f"{out / 'checkpoint.json'}: cannot write: the disk is full (needs " in line
    assert "run the same command again" in line
    saved = json.loads((out / "checkpoint.json").read_text())  # the last one, whole
    assert 5 <= len(saved["placements"]["particles"]) < 30
    assert not (out / "metrics.json").exists()

    small_disk.free_space()
    assert build(config, out, "--resume") == 0
    capsys.readouterr()
    assert (out / "placements.json").read_bytes() == (reference / "placements.json").read_bytes()
    assert not (out / "checkpoint.json").exists()


def test_disk_full_during_the_export_repeats_no_placement(tmp_path, small_disk, capsys):
    config = small_build(tmp_path, stl=True)
    reference = tmp_path / "reference"
    assert build(config, reference) == 0
    stl = (reference / "aggregate.stl").stat().st_size
    others = sum(p.stat().st_size for p in reference.iterdir() if p.name != "aggregate.stl")
    assert stl > 3 * others
    out = small_disk.path / "out"
    # Room for the placement, its checkpoint and the numbers, not for the mesh.
    small_disk.fill(leave=3 * others + 2 * 4096)
    assert build(config, out) == 2
    line = error_line(capsys)
    assert f"{out / 'aggregate.stl'}: cannot write: the disk is full" in line
    assert not (out / "aggregate.stl").exists()
    placed = (out / "placements.json").read_bytes()
    assert placed == (reference / "placements.json").read_bytes()
    assert json.loads((out / "metrics.json").read_text())["complete"] is False
    assert len(json.loads((out / "checkpoint.json").read_text())["placements"]["particles"]) == 30

    small_disk.free_space()
    assert build(config, out, "--resume") == 0
    capsys.readouterr()
    assert (out / "aggregate.stl").read_bytes() == (reference / "aggregate.stl").read_bytes()
    assert json.loads((out / "metrics.json").read_text())["complete"] is True


def test_disk_full_during_a_sweep_loses_no_finished_run(tmp_path, small_disk):
    small_build(tmp_path)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text("base = 'build.toml'\nrepetitions = 6\nseed = 5\n", encoding="utf-8")
    reference = run_sweep(sweep, tmp_path / "reference", n_workers=1, plots=False)
    out = small_disk.path / "out"
    small_disk.fill(leave=150_000)  # about two runs' worth
    try:
        rows = run_sweep(sweep, out, n_workers=1, plots=False)
    except FileWriteError as exc:  # results.csv or the plan itself could not be written
        assert "disk is full" in str(exc)
    else:
        failed = [row for row in rows if row["status"] != "ok"]
        assert failed and all("disk is full" in row["error"] for row in failed)
    if (out / "results.csv").exists():
        assert (out / "results.csv").read_text().startswith("run,folder,")
    finished = {
        p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/placements.json")
    }
    small_disk.free_space()
    rows = run_sweep(sweep, out, n_workers=1, plots=False)
    assert [row["run"] for row in rows] == [row["run"] for row in reference]
    assert all(row["status"] == "ok" for row in rows)
    for row, ref in zip(rows, reference, strict=True):
        assert row["porosity"] == ref["porosity"], row["run"]
    for name, mtime in finished.items():
        if json.loads((out / "runs" / name / "metrics.json").read_text())["complete"]:
            assert (out / "runs" / name / "placements.json").stat().st_mtime_ns == mtime


def test_a_read_only_output_folder_is_refused_in_one_line(tmp_path, small_disk, capsys):
    config = small_build(tmp_path)
    small_disk.read_only()
    assert build(config, small_disk.path / "out") == 2
    line = error_line(capsys)
    assert str(small_disk.path / "out") in line and "read-only file system" in line


def test_a_config_on_a_read_only_file_system_builds(tmp_path, small_disk, capsys):
    config = small_build(small_disk.path / "config folder")
    small_disk.read_only()
    out = tmp_path / "out"
    assert build(config, out) == 0, capsys.readouterr().err
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    assert os.listdir(config.parent) == ["build.toml"]
