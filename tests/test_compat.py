"""Output folders of scarlet 0.1.0 under this version."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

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
