"""Runs grown again from their inputs (:mod:`scarlet_validation.original_replay`).

The original's from its dump, ours from a saved build, and the two mixed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from scarlet.config.build_config import BuildConfig
from scarlet.errors import ScarletError
from scarlet.output.writing import build_to_folder
from scarlet_validation.original_code import read_dump, saved_body_spheres
from scarlet_validation.original_replay import build_inputs, dump_inputs, grow_from_inputs

DATA = Path(__file__).resolve().parents[1] / "data"
#: Ten sizes (µm, equivalent diameters) from the EJ15 table.
SIZES = [20.96, 31.73, 9.22, 7.88, 7.57, 14.57, 12.83, 13.96, 16.98, 18.71]


def _build(folder: Path, coating: str = "fine_ash") -> Path:
    config = BuildConfig.from_dict(
        {
            "preset": "scarlet-1.0",
            "core": {"shape": "coarse_ash", "size": 40.0},
            "coating": [{"shape": coating}],
            "sizes": {"values": SIZES, "kind": "equivalent_diameter"},
            "placement": {"backend": "spheres", "n_rays": 1, "n_orientations": 1, "seed": 4},
            "output": {"pictures": False, "stl": False},
        }
    )
    build_to_folder(config, folder)
    return folder


def test_the_originals_run_grows_again_from_its_inputs() -> None:
    # EJ15 loose seed 1 of the original: its rays, orientations and sizes, read back
    # from its dump and grown from scratch with our search as coded, give its aggregate.
    dump = read_dump(DATA / "original_ej15_loose_seed1.mat")
    inputs = dump_inputs(dump)
    assert len(inputs) == 207
    np.testing.assert_allclose(np.linalg.norm(inputs.directions, axis=1), 1.0, rtol=1e-12)
    centres, radii = grow_from_inputs(inputs)
    assert radii == pytest.approx(dump.radii, rel=1e-12)
    assert np.abs(centres - dump.centres).max() < 1e-6  # µm; steps are ≥ 1e-4 µm


def test_our_build_grows_again_from_its_inputs(tmp_path: Path) -> None:
    # A build under the preset (loose, one candidate) is the search as coded along its
    # rays: fed its own inputs, the search puts every particle's spheres where they were.
    folder = _build(tmp_path / "ours")
    inputs = build_inputs(folder)
    assert len(inputs) == len(SIZES)
    centres, radii = grow_from_inputs(inputs)
    _, spheres = saved_body_spheres(folder)
    shift = spheres[0][0][0] - inputs.core_centres[0]  # our core's sphere centre of mass
    start = len(inputs.core_radii)
    for saved_centres, saved_radii in spheres[1:]:
        count = len(saved_radii)
        grown = centres[start : start + count] + shift
        assert np.sort(radii[start : start + count]) == pytest.approx(np.sort(saved_radii))
        assert cdist(grown, saved_centres).min(axis=1).max() < 1e-6
        start += count
    assert start == len(radii)


def test_inputs_mix_by_name(tmp_path: Path) -> None:
    ours = build_inputs(_build(tmp_path / "ours"))
    theirs = dump_inputs(read_dump(DATA / "original_ej15_loose_seed1.mat"))
    with pytest.raises(ValueError, match="do not mix"):
        theirs.mixed(ours, ["directions"])
    same_count = build_inputs(_build(tmp_path / "again"))
    mixed = ours.mixed(same_count, ["directions", "scales"])
    assert mixed.directions is same_count.directions
    assert mixed.scales is same_count.scales
    assert mixed.rotations is ours.rotations
    assert mixed.core_centres is ours.core_centres
    with pytest.raises(ValueError, match="unknown inputs"):
        ours.mixed(same_count, ["sizes"])


def test_inputs_are_read_only_from_fine_ash_builds(tmp_path: Path) -> None:
    folder = _build(tmp_path / "coarse", coating="coarse_ash")
    with pytest.raises(ScarletError, match="particle 1 is not the stored fine ash"):
        build_inputs(folder)
