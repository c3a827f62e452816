"""Paths with spaces and non-ASCII characters: configs, shape files and output folders."""

from __future__ import annotations

import json

import trimesh

from scarlet.cli.main import main
from scarlet.placements import Aggregate
from scarlet.sweep.driver import run_sweep
from tests.support.faults import small_build


def test_spaces_and_non_ascii_in_every_path(tmp_path, capsys):
    folder = tmp_path / "données de terrain" / "Ætna 2021 – cendre ü"
    folder.mkdir(parents=True)
    grain = folder / "grain n°1 élancé.stl"
    trimesh.creation.icosphere(subdivisions=2).apply_scale([3.0, 2.0, 1.5]).export(grain)
    config = small_build(
        folder, stl=True, name="agrégat à tester.toml", coating={"shape": grain.name}
    )
    out = tmp_path / "sortie finale" / "résultat № 1"
    assert main(["build", str(config), "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["complete"] is True and metrics["n_particles"] == 30
    assert grain.name in metrics["shapes"]
    placed = Aggregate.load(out)
    assert {p.shape.name for p in placed.particles} == {str(grain)}
    assert (out / "aggregate.stl").stat().st_size > 10_000

    sweep = folder / "balayage à deux.toml"
    sweep.write_text(f"base = {config.name!r}\nrepetitions = 2\n", encoding="utf-8")
    rows = run_sweep(sweep, tmp_path / "sortie du balayage", n_workers=1, plots=False)
    assert [row["status"] for row in rows] == ["ok", "ok"]
