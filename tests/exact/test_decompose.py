"""Exact backend: CoACD convex parts (seeded, cached, covering), options, envelope."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull, Delaunay

from scarlet.errors import ConfigError
from scarlet.files.cache import ArrayCache
from scarlet.placements import Placement, ShapeSpec
from scarlet.shapes.shape import centred_shape, load_shape
from scarlet_exact import decompose
from scarlet_exact.backend import ExactBackend
from scarlet_exact.decompose import convex_parts, run_coacd


def _two_box_l():
    """An L made of two boxes (volume 3): non-convex, and quick to decompose."""
    long_arm = trimesh.creation.box([2.0, 1.0, 1.0])
    short_arm = trimesh.creation.box([1.0, 2.0, 1.0])
    short_arm.apply_translation([-0.5, 0.5, 0.0])
    mesh = long_arm.union(short_arm, engine="manifold")
    return centred_shape(ShapeSpec.of("two-box L"), mesh, "two-box L")


def _covered(parts, points: np.ndarray) -> np.ndarray:
    """Which points lie inside at least one part."""
    inside = np.zeros(len(points), dtype=bool)
    for vertices in parts.vertices:
        inside |= Delaunay(vertices).find_simplex(points) >= 0
    return inside


def _assert_parts_are_outward_hulls(parts) -> None:
    for vertices, triangles, volume in zip(
        parts.vertices, parts.triangles, parts.volumes, strict=True
    ):
        a, b, c = (vertices[triangles[:, k]] for k in range(3))
        signed = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
        assert signed == pytest.approx(volume, rel=1e-9)
        assert ConvexHull(vertices).volume == pytest.approx(volume, rel=1e-9)


@pytest.fixture(scope="module")
def l_shape(l_shape_stl):
    return load_shape(ShapeSpec.of(str(l_shape_stl)))


def test_convex_shape_is_one_part_its_hull(tmp_path) -> None:
    shape = load_shape(ShapeSpec.of("ellipsoid", {"axes": [3.0, 2.0, 1.0], "subdivisions": 3}))
    parts = convex_parts(shape, 0.05, -1, 0, ArrayCache("coacd", tmp_path))
    assert len(parts) == 1 and parts.method == "hull"
    assert parts.volumes[0] == pytest.approx(shape.volume, rel=1e-9)
    _assert_parts_are_outward_hulls(parts)
    assert not list(tmp_path.rglob("*.npz")), "a convex shape needs no cache entry"


def test_decomposition_is_deterministic_and_covers_the_mesh() -> None:
    shape = _two_box_l()
    first = run_coacd(shape, 0.05, -1, seed=7)
    second = run_coacd(shape, 0.05, -1, seed=7)
    assert len(first) >= 2 and first.method == "coacd"
    for a, b in zip(first.vertices, second.vertices, strict=True):
        np.testing.assert_array_equal(a, b)
    _assert_parts_are_outward_hulls(first)
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    samples = np.vstack([vertices, vertices[faces].mean(axis=1)])
    assert _covered(first, samples).all()
    assert 1.0 <= first.union_volume / shape.volume < 1.01


def test_second_call_is_served_from_the_cache(tmp_path, monkeypatch) -> None:
    shape = _two_box_l()
    cache = ArrayCache("coacd", tmp_path)
    first = convex_parts(shape, 0.05, -1, 0, cache)
    assert len(list(tmp_path.rglob("*.npz"))) == 1

    def fail(*args, **kwargs):
        raise AssertionError("CoACD ran again despite a cached result")

    monkeypatch.setattr(decompose, "run_coacd", fail)
    second = convex_parts(shape, 0.05, -1, 0, cache)
    assert len(second) == len(first)
    for a, b in zip(first.triangles, second.triangles, strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(AssertionError, match="CoACD ran again"):
        convex_parts(shape, 0.1, -1, 0, cache)  # other options, other key


def test_l_shape_splits_into_parts_close_to_the_mesh(l_shape) -> None:
    backend = ExactBackend()
    body = backend.prepare(l_shape)
    facts = backend.describe(body)
    assert facts["decomposition"] == "coacd"
    assert facts["n_parts"] >= 2
    assert 1.0 <= facts["union_volume_ratio"] <= facts["hull_volume_ratio"] < 1.01
    assert _covered(body.parts, np.asarray(l_shape.mesh.vertices)).all()
    _assert_parts_are_outward_hulls(body.parts)


def test_part_cap_limits_the_number_of_parts() -> None:
    shape = _two_box_l()
    capped = run_coacd(shape, 0.05, max_parts=1, seed=0)
    assert len(capped) == 1
    # One part is the hull of the L: the 2 × 2 × 1 box less half the missing corner.
    assert capped.union_volume == pytest.approx(3.5, rel=0.01)


@pytest.mark.slow
def test_scanned_particle_decomposition(particle_stl) -> None:
    shape = load_shape(ShapeSpec.of(str(particle_stl)))
    backend = ExactBackend()
    body = backend.prepare(shape)
    facts = backend.describe(body)
    assert facts["n_parts"] > 5
    assert 1.0 <= facts["union_volume_ratio"] < 1.2
    assert _covered(body.parts, np.asarray(shape.mesh.vertices)).all()


def test_mesh_mode_keeps_the_mesh() -> None:
    shape = load_shape(ShapeSpec.of("cube"))
    backend = ExactBackend({"decomposition": "none"})
    body = backend.prepare(shape)
    assert body.parts is None
    assert backend.describe(body) == {
        "decomposition": "none",
        "n_parts": 1,
        "n_triangles": len(shape.mesh.faces),
    }
    (part,) = body.build(2.0)
    assert not part.convex
    np.testing.assert_allclose(part.vertices, 2.0 * shape.mesh.vertices)


@pytest.mark.parametrize("level", [1, 2, 3])
def test_menger_envelope_gives_the_analytic_porosity(level) -> None:
    shape = load_shape(ShapeSpec.of("menger", {"level": level}))
    body = ExactBackend({"decomposition": "none"}).prepare(shape)
    placement = Placement(shape.spec, 2.5, np.eye(3), [1.0, -2.0, 0.5])
    envelope = ConvexHull(ExactBackend().envelope_points(body, placement)).volume
    assert envelope == pytest.approx(2.5**3, rel=1e-12)
    porosity = 1.0 - shape.volume * 2.5**3 / envelope
    assert porosity == pytest.approx(1.0 - (20.0 / 27.0) ** level, abs=1e-12)


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"threshold": 0.0}, "threshold"),
        ({"threshold": 2}, "threshold"),
        ({"max_parts": 0}, "max_parts"),
        ({"seed": -1}, "seed"),
        ({"decomposition": "vhacd"}, "decomposition"),
        ({"threshold": "fine"}, "threshold"),
        ({"parts": 3}, "parts"),
    ],
)
def test_bad_options_name_the_field(options, field) -> None:
    with pytest.raises(ConfigError, match=rf"\[exact\].*{field}"):
        ExactBackend(options)


def test_defaults_are_complete() -> None:
    assert ExactBackend().options == {
        "decomposition": "coacd",
        "threshold": 0.05,
        "max_parts": -1,
        "seed": 0,
    }
