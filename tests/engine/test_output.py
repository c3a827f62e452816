"""Output folders: the order of the build phases, the "complete" marker, resume and
overwrite (nothing is lost or replaced silently).
"""

from __future__ import annotations

import json

import pytest

from scarlet.config.build_config import BuildConfig
from scarlet.errors import ScarletError
from scarlet.growth.driver import Grower
from scarlet.output.folder_state import is_complete
from scarlet.output.writing import build_to_folder

DOC = {
    "core": {"shape": "sphere", "size": 10.0},
    "coating": [{"shape": "ellipsoid", "axes": [3.0, 2.0, 1.0]}],
    "sizes": {"values": [2.0, 3.0] * 6},
    "placement": {"seed": 3},
    "spheres": {"n_spheres": 20},
    "output": {"pictures": False},
}


@pytest.fixture
def config() -> BuildConfig:
    return BuildConfig.from_dict(DOC, ".")


def metrics(folder):
    return json.loads((folder / "metrics.json").read_text())


def test_a_finished_folder_is_never_replaced_without_overwrite(tmp_path, config):
    out = tmp_path / "out"
    first = build_to_folder(config, out)
    assert first["complete"] is True and is_complete(out)
    before = (out / "placements.json").read_bytes()
    other = BuildConfig.from_dict({**DOC, "placement": {"seed": 4}}, ".")
    for flags in ({}, {"resume": True}):
        with pytest.raises(ScarletError, match=r"finished aggregate.*--overwrite"):
            build_to_folder(other, out, **flags)
    assert (out / "placements.json").read_bytes() == before
    again = build_to_folder(other, out, overwrite=True)
    assert again["seed"] == 4 and (out / "placements.json").read_bytes() != before


def test_resume_without_a_checkpoint_is_an_error(tmp_path, config):
    with pytest.raises(ScarletError, match="no unfinished build"):
        build_to_folder(config, tmp_path / "empty", resume=True)
    with pytest.raises(ScarletError, match="exclude each other"):
        build_to_folder(config, tmp_path / "x", resume=True, overwrite=True)


def test_a_kill_during_export_repeats_no_placement(tmp_path, config, monkeypatch):
    reference = build_to_folder(config, tmp_path / "reference")
    out = tmp_path / "killed"
    backend = type(Grower(config).backend)
    original = backend.export

    def killed(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(backend, "export", killed)
    with pytest.raises(KeyboardInterrupt):
        build_to_folder(config, out)
    # Placement, checkpoint, history and metrics.json came first; the folder is unfinished.
    saved = metrics(out)
    assert saved["complete"] is False and not is_complete(out)
    checkpoint = json.loads((out / "checkpoint.json").read_text())
    assert len(checkpoint["placements"]["particles"]) == 12
    assert (out / "history.csv").read_text().count("\n") == 13
    with pytest.raises(ScarletError, match="--resume"):
        build_to_folder(config, out)

    monkeypatch.setattr(backend, "export", original)
    placed = []
    monkeypatch.setattr(Grower, "place_next", lambda self: placed.append(1))
    resumed = build_to_folder(config, out, resume=True)
    assert placed == []  # every particle came from the checkpoint
    assert resumed["complete"] is True and not (out / "checkpoint.json").exists()
    assert (out / "aggregate.stl").is_file()
    reference_file = tmp_path / "reference" / "placements.json"
    assert (out / "placements.json").read_bytes() == reference_file.read_bytes()
    # Times count every session: the placement time is the first session's.
    assert resumed["timings_s"]["placement"] == pytest.approx(
        checkpoint["timings_s"]["placement"], abs=1e-3
    )
    assert resumed["time_per_particle_s"] == pytest.approx(resumed["timings_s"]["placement"] / 12)
    assert resumed["porosity"] == reference["porosity"]


def test_metrics_json_gives_each_phase_time_and_the_total(tmp_path, config):
    doc = build_to_folder(config, tmp_path / "out")
    phases = doc["timings_s"]
    assert set(phases) == {"preprocessing", "placement", "outputs", "export", "total"}
    assert all(seconds >= 0 for seconds in phases.values())
    parts = sum(v for k, v in phases.items() if k != "total")
    assert phases["total"] == pytest.approx(parts)
    assert doc["wall_time_s"] == phases["total"]
