"""The study's stored ash polyhedra and sphere fillings (scarlet.shapes.stored), the sphere
backend's filling = "stored" and the preset that selects both.
"""

from __future__ import annotations

import numpy as np
import pytest

from scarlet.config.build_config import BuildConfig
from scarlet.errors import ConfigError
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet.shapes.stored import stored_filling
from scarlet_spheres.backend import SphereBackend

STORED = {"fine_ash": (650, 3903.6996, 15, 0.4656), "coarse_ash": (578, 1292078.99, 30, 0.4411)}


@pytest.mark.parametrize("name", sorted(STORED))
def test_stored_polyhedron_and_filling(name: str) -> None:
    faces, volume, n_spheres, fraction = STORED[name]
    shape = load_shape(ShapeSpec(name, (("mesh", "scarlet-1.0"),)))
    assert len(shape.mesh.faces) == faces
    assert shape.mesh.is_watertight
    assert shape.volume == pytest.approx(volume, rel=1e-6)
    # The icosphere built-in has the study's nominal axes; the stored polyhedron is a
    # coarser inscribed one, a little smaller.
    icosphere = load_shape(ShapeSpec(name))
    assert 0.95 < shape.volume / icosphere.volume < 1.0
    centres, radii = stored_filling(shape.spec)
    assert len(radii) == n_spheres
    assert (4.0 / 3.0 * np.pi * radii**3).sum() / shape.volume == pytest.approx(fraction, abs=1e-4)
    # Every stored sphere has its centre inside the polyhedron (in the centred frame).
    assert shape.mesh.contains(centres).all()
    assert stored_filling(icosphere.spec) is None


def test_stored_filling_is_the_sphere_body() -> None:
    shape = load_shape(ShapeSpec("fine_ash", (("mesh", "scarlet-1.0"),)))
    body = SphereBackend({"filling": "stored"}, cache_root=False).prepare(shape)
    centres, radii = stored_filling(shape.spec)
    assert sorted(body.radii) == pytest.approx(sorted(radii))
    assert body.volume_fraction == pytest.approx(0.4656, abs=1e-4)
    assert np.sort(body.centres, axis=0) == pytest.approx(np.sort(centres, axis=0))


def test_stored_filling_of_another_shape_is_a_config_error() -> None:
    shape = load_shape(ShapeSpec("fine_ash"))
    with pytest.raises(ConfigError, match=r'filling = "stored".*fine_ash.*mesh = "scarlet-1.0"'):
        SphereBackend({"filling": "stored"}, cache_root=False).prepare(shape)


def test_preset_takes_the_stored_polyhedra_and_fillings_unless_the_file_says_otherwise() -> None:
    doc = {
        "preset": "scarlet-1.0",
        "core": {"shape": "coarse_ash", "size": 40.0},
        "coating": [{"shape": "fine_ash", "mesh": "icosphere"}],
        "sizes": {"values": [10.0]},
    }
    config = BuildConfig.from_dict(doc)
    assert config.core.shape.param_dict["mesh"] == "scarlet-1.0"
    assert config.coating[0].shape.param_dict["mesh"] == "icosphere"
    per_shape = config.shape_options()
    assert per_shape[config.core.shape]["spheres"]["filling"] == "stored"
    # The icosphere variant keeps the packing (it has no stored filling).
    assert "filling" not in per_shape.get(config.coating[0].shape, {}).get("spheres", {})
