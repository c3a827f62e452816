"""The backend contract (scarlet.testing) run against all three backends, and the
registry's checks of plug-ins.
"""

from __future__ import annotations

import gc
import weakref
from importlib.metadata import EntryPoint
from typing import ClassVar

import pytest

from scarlet.backend import registry
from scarlet.backend.interface import Backend
from scarlet.config.build_config import BuildConfig
from scarlet.errors import BackendError, ConfigError
from scarlet.output.writing import build_to_folder
from scarlet.testing import BackendContract, MinimalBackend, backend_available
from scarlet_exact.backend import ExactBackend
from scarlet_spheres.backend import SphereBackend


class TestSphereBackend(BackendContract):
    backend_class = SphereBackend
    options: ClassVar = {"n_spheres": 40}


class TestExactBackend(BackendContract):
    backend_class = ExactBackend
    contact_accuracy: ClassVar = 0.01


class TestMinimalBackend(BackendContract):
    backend_class = MinimalBackend
    contact_accuracy: ClassVar = 1e-3


def _fake_entry_points(monkeypatch, *eps: EntryPoint) -> None:
    registry._entry_points.cache_clear()
    monkeypatch.setattr(registry, "entry_points", lambda group: list(eps))
    monkeypatch.setattr(registry, "_REGISTERED", {})


@pytest.fixture(autouse=True)
def _fresh_registry():
    yield
    registry._entry_points.cache_clear()


def test_entry_point_name_must_match_the_class_name(monkeypatch):
    ep = EntryPoint("other", "scarlet.testing:MinimalBackend", registry.GROUP)
    _fake_entry_points(monkeypatch, ep)
    with pytest.raises(BackendError, match="named 'minimal', not 'other'"):
        registry.get_backend("other")


def test_a_broken_plugin_reports_its_error(monkeypatch, tmp_path):
    (tmp_path / "broken_plugin.py").write_text("raise RuntimeError('needs a GPU')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    _fake_entry_points(monkeypatch, EntryPoint("broken", "broken_plugin:X", registry.GROUP))
    with pytest.raises(BackendError, match="cannot be imported: RuntimeError: needs a GPU"):
        registry.get_backend("broken")


def test_two_plugins_with_one_name_are_reported(monkeypatch):
    _fake_entry_points(
        monkeypatch,
        EntryPoint("minimal", "scarlet.testing:MinimalBackend", registry.GROUP),
        EntryPoint("minimal", "elsewhere.backend:Minimal", registry.GROUP),
    )
    with pytest.raises(BackendError, match="registered twice"):
        registry.get_backend("minimal")


def test_not_a_backend_is_refused(monkeypatch):
    _fake_entry_points(monkeypatch, EntryPoint("x", "scarlet.testing:BallScene", registry.GROUP))
    with pytest.raises(BackendError, match="not a scarlet Backend"):
        registry.get_backend("x")


def test_a_class_is_accepted_and_can_be_registered_by_name(tmp_path):
    assert registry.get_backend(MinimalBackend) is MinimalBackend
    assert "minimal" not in registry.available_backends()
    doc = {
        "core": {"shape": "sphere", "size": 2.0},
        "sizes": {"values": []},
        "placement": {"backend": "minimal"},
        "minimal": {"radius": "equivalent"},
    }
    with backend_available(MinimalBackend):
        config = BuildConfig.from_dict(doc, tmp_path)
        assert config.backend_options["minimal"] == {"radius": "equivalent"}
        with pytest.raises(ConfigError, match=r"\[minimal\] radius = 'huge': must be one of"):
            BuildConfig.from_dict({**doc, "minimal": {"radius": "huge"}}, tmp_path)
    assert "minimal" not in registry.available_backends()
    with pytest.raises(BackendError, match="already registered"):
        registry.register_backend(type("Spheres2", (MinimalBackend,), {"name": "spheres"}))


def test_a_backend_in_the_old_style_still_declares_its_options():
    class Legacy(MinimalBackend):
        name = "legacy"
        defaults: ClassVar = {"resolution": 3, "mode": "a"}
        choices: ClassVar = {"mode": ("a", "b")}

    assert issubclass(Legacy, Backend)
    assert Legacy.validate_options({"resolution": 5}) == {"resolution": 5, "mode": "a"}
    with pytest.raises(ConfigError, match=r"\[legacy\] mode = 'c'"):
        Legacy.validate_options({"mode": "c"})


def test_the_placement_scene_is_freed_before_the_export(tmp_path):
    """The export (the union, for the exact backend) gets the memory the scene held."""
    scenes: weakref.WeakSet = weakref.WeakSet()
    alive_at_export: list[int] = []

    class Watched(MinimalBackend):
        name = "watched"

        def new_scene(self):
            scene = super().new_scene()
            scenes.add(scene)
            return scene

        def export(self, aggregate, bodies, out_dir, target=None):
            gc.collect()
            alive_at_export.append(len(scenes))
            return super().export(aggregate, bodies, out_dir, target)

    doc = {
        "core": {"shape": "sphere", "size": 2.0},
        "coating": [{"shape": "sphere"}],
        "sizes": {"values": [1.0, 1.0, 1.0]},
        "placement": {"backend": "watched", "seed": 3},
        "output": {"pictures": False},
    }
    with backend_available(Watched):
        build_to_folder(BuildConfig.from_dict(doc, tmp_path), tmp_path / "out")
    assert alive_at_export == [0]
