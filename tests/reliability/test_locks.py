"""Two processes on one output folder: the second refuses at once, the first finishes
alone, nothing is mixed. The first is frozen (SIGSTOP) while it holds the folder, so the
test does not depend on timing.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from scarlet.cli.main import main
from scarlet.errors import ScarletError
from scarlet.output.lock import folder_lock
from scarlet.sweep.driver import run_sweep
from scarlet_validation.cli import configure_compare_parser, run_compare_command
from tests.support.faults import small_build


@contextlib.contextmanager
def frozen_once(argv: list[str], ready: Path) -> Iterator[subprocess.Popen]:
    """Run ``scarlet ARGV`` in a process; yield it stopped (SIGSTOP) once ``ready``
    exists; it is continued when the block ends, and always reaped.
    """
    proc = subprocess.Popen(
        [sys.executable, "-m", "scarlet", *argv],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not ready.exists():
            assert proc.poll() is None, proc.stdout.read().decode()
            assert time.monotonic() < deadline, f"{ready} never appeared"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGSTOP)
        yield proc
        os.kill(proc.pid, signal.SIGCONT)
        assert proc.wait(timeout=120) == 0, proc.stdout.read().decode()
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_a_second_build_on_the_same_folder_refuses(tmp_path, capsys):
    config = small_build(tmp_path)
    reference = tmp_path / "reference"
    assert main(["build", str(config), "--out", str(reference), "--no-progress"]) == 0
    out = tmp_path / "out"
    argv = ["build", str(config), "--out", str(out), "--no-progress"]
    with frozen_once(argv, out / "checkpoint.json"):
        for flags in ([], ["--overwrite"], ["--resume"]):
            assert main([*argv, *flags]) == 2
            line = capsys.readouterr().err.strip()
            assert line == (
                f"scarlet: error: {out}: another build is running in this folder; wait for "
                "it to finish or use another --out folder"
            )
    assert (out / "placements.json").read_bytes() == (reference / "placements.json").read_bytes()
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    assert not (out / "checkpoint.json").exists()


@pytest.mark.slow
def test_a_second_sweep_on_the_same_folder_refuses(tmp_path):
    small_build(tmp_path)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text("base = 'build.toml'\nrepetitions = 3\nseed = 8\n", encoding="utf-8")
    reference = run_sweep(sweep, tmp_path / "reference", n_workers=1, plots=False)
    out = tmp_path / "out"
    argv = ["sweep", str(sweep), "--out", str(out), "--workers", "1", "--no-plots"]
    with frozen_once(argv, out / "runs" / "p000-r00" / "checkpoint.json"):
        for overwrite in (False, True):
            with pytest.raises(ScarletError, match="another sweep is running in this folder"):
                run_sweep(sweep, out, n_workers=1, plots=False, overwrite=overwrite)
    rows = run_sweep(sweep, out, n_workers=1, plots=False)  # all found complete
    assert [row["porosity"] for row in rows] == [row["porosity"] for row in reference]
    assert all(row["run_time_s"] > 0 for row in rows)


def test_a_lock_held_elsewhere_refuses_a_build_and_is_freed_after(tmp_path, capsys):
    config = small_build(tmp_path)
    out = tmp_path / "out"
    argv = ["build", str(config), "--out", str(out), "--no-progress"]
    with folder_lock(out, "build"):
        assert main(argv) == 2
        assert "another build is running" in capsys.readouterr().err
        assert sorted(p.name for p in out.iterdir()) == [".build.lock"]
    assert main(argv) == 0


def test_a_second_validation_on_the_same_report_folder_refuses(tmp_path):
    config = small_build(tmp_path)
    out = tmp_path / "report"
    parser = argparse.ArgumentParser()
    configure_compare_parser(parser)
    args = parser.parse_args([str(config), "--out", str(out), "--jobs", "1"])
    with folder_lock(out, "validation"), pytest.raises(ScarletError, match="another validation"):
        run_compare_command(args)
    assert sorted(p.name for p in out.iterdir()) == [".validation.lock"]
