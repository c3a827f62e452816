"""The contract test suite every backend can run.

:class:`BackendContract` is a pytest test class: subclass it in a test module, set
:attr:`~BackendContract.backend_class` (and :attr:`~BackendContract.options`), and
pytest runs every check of the contract against that backend::

    from scarlet.testing import BackendContract
    from my_package.backend import MyBackend

    class TestMyBackend(BackendContract):
        backend_class = MyBackend
        options = {"resolution": 2}

A backend that is not installed through an entry point is registered for the test's
duration (:func:`scarlet.backend.registry.register_backend`), so the build checks can name it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from scarlet.backend.interface import Backend, ContactQuery, Scene, supports_overlapping
from scarlet.placements import Placement, ShapeSpec
from scarlet.shapes.shape import Shape, load_shape
from scarlet.testing.minimal_backend import backend_available


def _unit_sphere(subdivisions: int = 3) -> Shape:
    return load_shape(ShapeSpec.of("sphere", {"subdivisions": subdivisions}), Path.cwd())


_X = np.array([1.0, 0.0, 0.0])
_PREPARED: dict[tuple[type, type], Any] = {}


class BackendContract:
    """The backend contract as pytest tests (subclass it; see the module docstring).

    Class attributes
    ----------------
    backend_class
        The backend under test.
    options
        Its options for the tests (keep preprocessing cheap).
    contact_accuracy
        How far, as a fraction of the particle size, the backend's contact may lie from
        that of the true meshes (the sphere-composite backend's inscribed spheres touch
        later than the mesh does).
    """

    backend_class: ClassVar[type[Backend]]
    options: ClassVar[Mapping[str, Any]] = {}
    contact_accuracy: ClassVar[float] = 0.05

    def backend(self) -> Backend:
        """An instance with :attr:`options` (and the default preprocessing cache)."""
        return self.backend_class(self.options)

    def _two_spheres(self) -> tuple[Backend, Any, Scene]:
        """The backend, the body of a unit-diameter sphere, and a scene holding it at 0."""
        backend = self.backend()
        key = (type(self), self.backend_class)
        if key not in _PREPARED:  # prepared once per test class (packings can be slow)
            _PREPARED[key] = backend.prepare(_unit_sphere())
        body = _PREPARED[key]
        scene = backend.new_scene()
        core = Placement(body.shape.spec, 1.0, np.eye(3), np.zeros(3))
        assert scene.add(body, core) == 0
        return backend, body, scene

    def test_declares_a_name_and_options(self) -> None:
        """The backend registers under its name and documents every option and flag."""
        from scarlet.backend.registry import get_backend

        cls = self.backend_class
        assert get_backend(cls) is cls
        assert cls.option_table.title == f"[{cls.name}]"
        assert cls.defaults == cls.option_table.defaults()
        assert all(o.doc for o in cls.option_table), "every option needs a one-line doc"
        assert cls.validate_options({}) == cls.defaults
        for flag in cls.cli_flags():
            assert flag.option in cls.option_table, flag

    def test_unknown_option_is_a_config_error(self) -> None:
        """An option the backend does not declare is a config error naming its table."""
        import pytest

        from scarlet.errors import ConfigError

        with pytest.raises(ConfigError, match=rf"\[{self.backend_class.name}\]"):
            self.backend_class({"no_such_option_anywhere": 1})

    def test_head_on_contact_of_two_spheres(self) -> None:
        """A unit sphere shot at another stops one diameter from it, touching it."""
        _, body, scene = self._two_spheres()
        tolerance = 1e-4
        contact = scene.first_contact(
            ContactQuery.one(body, 1.0, np.eye(3), -5.0 * _X, _X, 10.0, tolerance)
        )
        assert contact is not None
        # Two unit-diameter spheres touch when their centres are one diameter apart.
        assert abs(contact.travel - 4.0) <= self.contact_accuracy
        assert contact.partners == (0,)

    def test_a_body_that_passes_by_misses(self) -> None:
        """A body whose path passes the scene by has no contact."""
        _, body, scene = self._two_spheres()
        start = np.array([-5.0, 3.0, 0.0])
        assert (
            scene.first_contact(ContactQuery.one(body, 1.0, np.eye(3), start, _X, 10.0, 1e-4))
            is None
        )

    def test_max_travel_stops_the_search(self) -> None:
        """No contact is reported beyond the query's ``max_travel``."""
        _, body, scene = self._two_spheres()
        assert (
            scene.first_contact(ContactQuery.one(body, 1.0, np.eye(3), -5.0 * _X, _X, 2.0, 1e-4))
            is None
        )

    def test_min_travel_may_cut_the_search_short(self) -> None:
        """A search may stop at a contact before ``min_travel`` (the caller discards it)."""
        _, body, scene = self._two_spheres()
        contact = scene.first_contact(
            ContactQuery.one(body, 1.0, np.eye(3), -5.0 * _X, _X, 10.0, 1e-4), min_travel=6.0
        )
        assert contact is not None and contact.travel < 6.0

    def test_scale_is_applied(self) -> None:
        """The moving body is scaled by the query's scale."""
        _, body, scene = self._two_spheres()
        contact = scene.first_contact(
            ContactQuery.one(body, 2.0, np.eye(3), -5.0 * _X, _X, 10.0, 1e-4)
        )
        assert contact is not None
        # Radii 0.5 and 1: centres 1.5 apart.
        assert abs(contact.travel - 3.5) <= 2 * self.contact_accuracy

    def test_scene_counts_its_bodies(self) -> None:
        """``Scene.add`` returns consecutive indices and ``len`` counts the bodies."""
        _, body, scene = self._two_spheres()
        second = Placement(body.shape.spec, 1.0, np.eye(3), 3.0 * _X)
        assert scene.add(body, second) == 1
        assert len(scene) == 2

    def test_overlapping_is_optional_and_correct_when_present(self) -> None:
        """``overlapping`` raises ``NotImplementedError`` or finds exactly the penetrated bodies."""
        _, body, scene = self._two_spheres()
        if not supports_overlapping(scene):
            import pytest

            with pytest.raises(NotImplementedError, match="overlapping"):
                scene.overlapping(body, Placement(body.shape.spec, 1.0, np.eye(3), _X), 1e-4)
            return
        inside = Placement(body.shape.spec, 1.0, np.eye(3), 0.2 * _X)
        apart = Placement(body.shape.spec, 1.0, np.eye(3), 3.0 * _X)
        assert scene.overlapping(body, inside, 1e-4) == (0,)
        assert scene.overlapping(body, apart, 1e-4) == ()

    def test_envelope_points_and_describe(self) -> None:
        """Envelope points are finite and within the bounding sphere; ``describe`` is JSON."""
        backend, body, _ = self._two_spheres()
        placement = Placement(body.shape.spec, 2.0, np.eye(3), np.array([1.0, 2.0, 3.0]))
        points = np.asarray(backend.envelope_points(body, placement))
        assert points.ndim == 2 and points.shape[1] == 3 and len(points) >= 4
        assert np.isfinite(points).all()
        # Points of a body at scale 2 (diameter 2) lie within its bounding sphere.
        assert np.linalg.norm(points - placement.translation, axis=1).max() <= 1.0 + 1e-6
        json.dumps(backend.describe(body))

    def test_builds_reproducibly_without_lonely_particles(self, tmp_path: Path) -> None:
        """A build is reproducible, every particle touches another, and the export writes."""
        from scarlet.config.build_config import BuildConfig
        from scarlet.growth.driver import grow

        with backend_available(self.backend_class) as name:
            doc = {
                "core": {"shape": "sphere", "size": 4.0, "subdivisions": 2},
                "coating": [{"shape": "sphere", "subdivisions": 2}],
                "sizes": {"values": [2.0, 1.5, 1.0, 1.0, 2.0, 1.5]},
                "placement": {"backend": name, "seed": 7, "n_rays": 2},
                "output": {"pictures": False},
                name: dict(self.options),
            }
            config = BuildConfig.from_dict(doc, tmp_path)
            first = grow(config, cache_root=tmp_path / "cache")
            again = grow(config, cache_root=tmp_path / "cache")
        assert first.aggregate.to_json() == again.aggregate.to_json()
        assert all(p.contacts for p in first.aggregate.particles)
        assert 0.0 <= first.metrics["porosity"] <= 1.0
        facts = first.backend.export(first.aggregate, first.bodies, tmp_path)
        json.dumps(facts)
        assert (tmp_path / "aggregate.stl").is_file()
