"""Output folders and checkpoints of scarlet 0.1.0 under this version."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from scarlet.build import start
from scarlet.config import BuildConfig
from scarlet.errors import ScarletError
from scarlet.evaluate import evaluate_folder, export_folder

#: placements.json and metrics.json of a 5-particle build made by scarlet 0.1.0.
OLD = Path(__file__).parent / "data" / "output-0.1.0"


def test_a_0_1_0_folder_still_evaluates_to_its_porosity(tmp_path):
    folder = tmp_path / "old"
    shutil.copytree(OLD, folder)
    saved = json.loads((OLD / "metrics.json").read_text(encoding="utf-8"))
    results = evaluate_folder(folder, ["mesh"])
    assert results["mesh"]["porosity"] == pytest.approx(saved["porosity"], rel=1e-12)
    assert results["mesh"]["size"] == pytest.approx(saved["size"], rel=1e-12)


def test_a_0_1_0_folder_still_exports(tmp_path):
    report = export_folder(OLD, "spheres", {}, tmp_path / "export")
    assert report["n_spheres_total"] > 0
    assert (tmp_path / "export" / "aggregate.stl").stat().st_size > 0


def test_a_0_1_0_checkpoint_is_refused_with_a_clear_message(tmp_path):
    saved = json.loads((OLD / "metrics.json").read_text(encoding="utf-8"))
    config = BuildConfig.from_dict(saved["config"], tmp_path)
    checkpoint = tmp_path / "checkpoint.json"
    placements = json.loads((OLD / "placements.json").read_text(encoding="utf-8"))
    checkpoint.write_text(
        json.dumps({"format": 1, "config": saved["config"], "placements": placements}),
        encoding="utf-8",
    )
    with pytest.raises(ScarletError, match=r"scarlet 0\.1.*--overwrite"):
        start(config, checkpoint, resume=True)
