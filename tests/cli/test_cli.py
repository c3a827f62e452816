"""The command line: builds, user errors without tracebacks, and resume after a kill."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest
import trimesh

from scarlet.cli.main import main
from tests.support.paths import ROOT, TEST_DATA

SMALL = """
[core]
shape = "sphere"
size = 10.0

[[coating]]
shape = "ellipsoid"
axes = [3.0, 2.0, 1.0]

[sizes]
values = {values}

[placement]
seed = 5
cone_aperture_deg = 30.0
n_rays = 3
n_orientations = 3

[spheres]
n_spheres = 30

[output]
pictures = false
checkpoint_seconds = 0.0
"""


def scarlet(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "scarlet", *args],
        capture_output=True, text=True, timeout=timeout,
    )  # fmt: skip


def test_output_into_a_closed_pipe_ends_quietly():
    # `scarlet backends | head -1`: the reader has gone before scarlet writes.
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "scarlet", "backends"],
            stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120,
        )  # fmt: skip
    finally:
        os.close(write_end)
    assert "Traceback" not in done.stderr and "BrokenPipeError" not in done.stderr, done.stderr
    assert done.returncode == 128 + signal.SIGPIPE


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--print-size", "0"], "--print-size = 0.0: must be positive"),
        (["--print-size", "10", "--min-feature", "12"],
         "--min-feature = 12.0: must be smaller than --print-size = 10.0"),
        (["--min-feature", "80"], "--min-feature = 80.0: must be smaller than [print] size_mm"),
    ],
)  # fmt: skip
def test_export_print_flags_are_checked_with_clear_errors(tmp_path, capsys, flags, message):
    folder = TEST_DATA / "output-0.1.0"
    status = main(["export", str(folder), "--out", str(tmp_path / "x"), *flags])
    assert status == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_build_with_flags_overrides_the_file(tmp_path):
    config = tmp_path / "build.toml"
    config.write_text(SMALL.format(values=[2.0, 3.0] * 4))
    out = tmp_path / "out"
    assert main(["build", str(config), "--out", str(out), "--seed", "11", "--rays", "2",
                 "--no-progress"]) == 0  # fmt: skip
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["seed"] == 11
    assert saved["config"]["placement"]["n_rays"] == 2
    assert saved["n_particles"] == 8


@pytest.mark.parametrize(
    ("content", "args", "message"),
    [
        ("[core\n", [], "not valid TOML"),
        (SMALL.format(values=[2.0, -1.0]), [], "sizes must be positive"),
        (SMALL.format(values=[2.0]), ["--cone", "200"], "between 0 and 180"),
        (SMALL.format(values=[2.0]), ["--backend", "nope"], "unknown backend 'nope'"),
        (SMALL.format(values=[2.0]).replace('"sphere"', '"empty.stl"'), [], "empty.stl"),
    ],
)
def test_user_errors_print_one_line_and_exit_2(tmp_path, content, args, message):
    (tmp_path / "empty.stl").write_bytes(b"")
    config = tmp_path / "build.toml"
    config.write_text(content)
    run = scarlet("build", str(config), "--out", str(tmp_path / "out"), *args)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    assert run.stderr.startswith("scarlet: error:")
    assert message in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_inspect_reports_a_real_stl(l_shape_stl):
    run = scarlet("inspect", str(l_shape_stl), "--json",
                  "--set", "n_spheres=20")  # fmt: skip
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["closed"] is True
    assert 0 < report["spheres backend"]["packing_fraction"] < 1


def test_inspect_refuses_an_open_mesh_clearly(open_stl):
    run = scarlet("inspect", str(open_stl))
    assert run.returncode == 2
    assert open_stl.name in run.stderr and "open" in run.stderr
    assert "Traceback" not in run.stderr


def test_killed_build_resumes_to_the_uninterrupted_aggregate(tmp_path):
    config = tmp_path / "build.toml"
    config.write_text(SMALL.format(values=[2.0, 3.0, 2.5, 4.0] * 15))
    reference = tmp_path / "reference"
    assert scarlet("build", str(config), "--out", str(reference), "--no-progress").returncode == 0

    out = tmp_path / "killed"
    process = subprocess.Popen(
        [sys.executable, "-m", "scarlet", "build", str(config), "--out", str(out), "--no-progress"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    checkpoint = out / "checkpoint.json"
    deadline = time.monotonic() + 120
    placed = 0
    while time.monotonic() < deadline and process.poll() is None:
        if checkpoint.is_file():
            try:
                placed = len(json.loads(checkpoint.read_text())["placements"]["particles"])
            except (json.JSONDecodeError, KeyError, OSError):
                placed = 0
            if placed >= 10:
                break
        time.sleep(0.01)
    assert process.poll() is None, "the build finished before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert 10 <= placed < 60
    assert not (out / "metrics.json").exists()

    again = scarlet("build", str(config), "--out", str(out), "--no-progress")
    assert again.returncode == 2 and "--resume" in again.stderr
    resumed = scarlet("build", str(config), "--out", str(out), "--no-progress", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert (out / "placements.json").read_bytes() == (reference / "placements.json").read_bytes()
    assert not (out / "checkpoint.json").exists()


def test_demo_runs_without_files(tmp_path):
    run = scarlet("build", "--demo", "--out", str(tmp_path / "demo"), "--no-progress")
    assert run.returncode == 0, run.stderr
    saved = json.loads((tmp_path / "demo" / "metrics.json").read_text())
    assert saved["n_particles"] == 250
    assert 0.0 < saved["porosity"] < 1.0
    for name in ("aggregate.png", "porosity.png", "aggregate.stl", "spheres.csv"):
        assert (tmp_path / "demo" / name).stat().st_size > 0
    assert "porosity" in run.stdout
    # The demo's sizes are in µm, and the summary says so.
    assert re.search(r"size D_agg\s+[\d.]+ µm", run.stdout), run.stdout


def test_backends_lists_both():
    run = scarlet("backends")
    assert run.returncode == 0
    assert "spheres:" in run.stdout and "exact:" in run.stdout


def test_lint_is_clean():
    root = ROOT
    run = subprocess.run([sys.executable, "-m", "ruff", "check", str(root)],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 0, run.stdout + run.stderr


def test_export_makes_a_printable_stl_of_a_sphere_built_aggregate(tmp_path):
    config = tmp_path / "build.toml"
    config.write_text(SMALL.format(values=[3.0, 4.0] * 3))
    out = tmp_path / "out"
    assert scarlet("build", str(config), "--out", str(out), "--no-progress").returncode == 0
    run = scarlet(
        "export", str(out), "--bond", "0.02", "--print-size", "30", "--min-feature", "0.1"
    )
    assert run.returncode == 0, run.stderr
    report = json.loads((out / "export-exact" / "export.json").read_text())["printable"]
    assert report["watertight"] is True and report["self_intersections"] == 0
    assert report["n_bodies"] == 1 and report["printable"], report["reasons"]
    facts = report["print"]
    assert facts["size_mm"] == 30 and facts["min_feature_mm"] == 0.1
    assert facts["neck_diameter_mm"]["min"] >= 0.1
    assert report["volume"] == report["solid_volume"] + report["bond_volume"]
    printed = trimesh.load(out / "export-exact" / "aggregate_print.stl")
    assert max(printed.extents) == pytest.approx(30.0, rel=1e-5)
    assert printed.volume == pytest.approx(facts["volume_mm3"], rel=1e-4)
    # The sphere backend's meshes overlap where only their inscribed spheres touch.
    assert report["overlap_volume"] > 0

    mesh = trimesh.load(out / "export-exact" / "aggregate.stl")
    assert mesh.is_watertight
    assert mesh.body_count == 1


def test_examples_copies_every_shipped_file_and_its_configs_load(tmp_path):
    from scarlet.config.build_config import load_config
    from scarlet.files.examples import examples_dir

    target = tmp_path / "mine"
    assert main(["examples", str(target)]) == 0
    shipped = sorted(p.relative_to(examples_dir()) for p in examples_dir().rglob("*.*"))
    copied = sorted(p.relative_to(target) for p in target.rglob("*.*"))
    assert copied == shipped
    assert (target / "shapes" / "LICENSE-SCARLET.txt").is_file()
    for config in target.glob("*.toml"):
        assert load_config(config).base_dir == target.resolve()
    # Nothing is overwritten: a second copy into the same folder is a clear error.
    again = scarlet("examples", str(target))
    assert again.returncode == 2 and "not an empty folder" in again.stderr


def test_printed_lengths_and_volumes_carry_their_units(tmp_path, l_shape_stl):
    inspect = scarlet("inspect", str(l_shape_stl), "--set", "n_spheres=20")
    assert inspect.returncode == 0, inspect.stderr
    assert re.search(r"volume\s+[\d.e+-]+ mesh units³", inspect.stdout), inspect.stdout
    assert re.search(r"feret\s+[\d.e+-]+ mesh units\n", inspect.stdout)
    config = tmp_path / "build.toml"
    config.write_text(SMALL.format(values=[2.0, 3.0] * 3))
    out = tmp_path / "out"
    build = scarlet("build", str(config), "--out", str(out), "--no-progress")
    assert build.returncode == 0, build.stderr
    assert re.search(
        r"time\s+[\d.]+ s in all: start-up [\d.]+ s, preprocessing [\d.]+ s, placement",
        build.stdout,
    )
    evaluate = scarlet("evaluate", str(out), "--envelope", "mesh")
    assert evaluate.returncode == 0, evaluate.stderr
    assert re.search(r"V_ext [\d.e+-]+ µm³, D_agg [\d.]+ µm, density [\d.]+ kg/m³", evaluate.stdout)
