"""The scarlet-1.0 preset, per-shape backend options and ``scarlet config``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scarlet.config.build_config import BuildConfig
from scarlet.config.preset import PRESETS
from scarlet.config.report import resolved_sources
from scarlet.errors import ConfigError
from scarlet.growth.driver import Grower
from scarlet_spheres.packing import pack_spheres
from tests.support.paths import EXAMPLES


def ash_doc(**extra):
    doc = {
        "core": {"shape": "coarse_ash", "size": 270.0},
        "coating": [{"shape": "fine_ash"}],
        "sizes": {"values": [30.0]},
    }
    doc.update(extra)
    return doc


def test_preset_sets_the_study_defaults_and_explicit_fields_win():
    config = BuildConfig.from_dict(
        ash_doc(preset="scarlet-1.0", placement={"select": "aggregate_cm"})
    )
    assert config.preset == "scarlet-1.0"
    assert config.placement.envelope == "spheres"
    assert config.placement.orientation == "paper_half_spin"
    assert config.backend_options["spheres"]["reference"] == "spheres"
    assert config.placement.select == "aggregate_cm"  # written in the file: it wins
    assert config.sizes.kind == "equivalent_diameter"
    assert config.backend_options["spheres"]["radius_rule"] == "vertex"
    assert config.backend_options["spheres"]["step"] == PRESETS["scarlet-1.0"]["spheres.step"]
    # The ash shapes are the study's stored polyhedra with their stored fillings.
    assert config.core.options["spheres"]["filling"] == "stored"
    assert config.coating[0].options["spheres"]["filling"] == "stored"
    assert config.core.shape.param_dict["mesh"] == "scarlet-1.0"
    assert config.to_dict()["preset"] == "scarlet-1.0"
    # A top-level filling is explicit too: the preset's per-shape fillings give way.
    config = BuildConfig.from_dict(ash_doc(preset="scarlet-1.0", spheres={"filling": "packed"}))
    assert "filling" not in config.core.options.get("spheres", {})
    plain = BuildConfig.from_dict(ash_doc())
    assert plain.placement.envelope == "mesh" and plain.core.options == {}


def test_unknown_preset_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown preset"):
        BuildConfig.from_dict(ash_doc(preset="scarlet-9"))


def test_per_shape_options_give_each_shape_its_own_body():
    doc = ash_doc(spheres={"n_spheres": 40})
    doc["coating"][0]["spheres"] = {"n_spheres": 12}
    grower = Grower(BuildConfig.from_dict(doc))
    counts = {spec.name: len(body.radii) for spec, body in grower.bodies.items()}
    assert counts == {"coarse_ash": 40, "fine_ash": 12}


def test_per_shape_options_are_checked():
    doc = ash_doc()
    doc["coating"][0]["spheres"] = {"n_sphere": 12}
    with pytest.raises(ConfigError, match=r"\[coating 1\] per-shape \[spheres\].*n_sphere"):
        BuildConfig.from_dict(doc)
    doc = ash_doc(coating=[{"shape": "coarse_ash", "spheres": {"n_spheres": 5}}])
    with pytest.raises(ConfigError, match="other per-shape backend options"):
        BuildConfig.from_dict(doc)


def test_preset_ash_fillings_cover_the_original_fractions():
    grower = Grower(BuildConfig.from_dict(ash_doc(preset="scarlet-1.0")))
    bodies = {s.name: b for s, b in grower.bodies.items()}
    assert len(bodies["fine_ash"].radii) == 15 and len(bodies["coarse_ash"].radii) == 30
    # The study's stored fillings (aggr_27_sk21.mat) cover 0.466 and 0.441 of the volumes.
    assert bodies["fine_ash"].volume_fraction == pytest.approx(0.4656, abs=1e-4)
    assert bodies["coarse_ash"].volume_fraction == pytest.approx(0.4411, abs=1e-4)
    coarse = bodies["coarse_ash"]
    assert np.linalg.norm(coarse.centres, axis=1).min() > 1e-6 * coarse.shape.feret  # off-centre


def test_random_first_sphere_leaves_the_centre_free():
    grower = Grower(BuildConfig.from_dict(ash_doc()))
    mesh = next(s for s in grower.shapes.values() if s.spec.name == "fine_ash").mesh
    centred, _ = pack_spheres(mesh, 5, 10, "surface", np.random.default_rng(3))
    assert np.allclose(centred[0], 0.0)
    random_first, radii = pack_spheres(mesh, 5, 10, "surface", np.random.default_rng(3), "random")
    assert not np.allclose(random_first[0], 0.0)
    gaps = np.linalg.norm(random_first[:, None] - random_first[None], axis=2)
    gaps -= radii[:, None] + radii[None]
    assert (gaps[~np.eye(5, dtype=bool)] >= -1e-9).all()  # still non-overlapping


def test_config_report_names_the_source_of_each_value(tmp_path: Path):
    path = tmp_path / "c.toml"
    path.write_text(
        'preset = "scarlet-1.0"\n[core]\nshape = "coarse_ash"\nsize = 40.0\n'
        '[[coating]]\nshape = "fine_ash"\n[sizes]\nvalues = [10.0]\n'
        "[placement]\nn_rays = 2\n",
        encoding="utf-8",
    )
    rows = {k: (v, s) for k, v, s in resolved_sources(path, {"placement.seed": 9})}
    assert rows["placement.seed"] == (9, "flag")
    assert rows["placement.n_rays"] == (2, "file")
    assert rows["placement.envelope"] == ("spheres", "preset")
    assert rows["coating.0.spheres.filling"] == ("stored", "preset")
    assert rows["placement.cone_aperture_deg"] == (1.0, "default")
    assert rows["preset"] == ("scarlet-1.0", "file")


def test_evaluate_uses_the_per_shape_options_of_the_build(tmp_path: Path):
    from scarlet.growth.driver import grow
    from scarlet.output.saved import evaluate_folder
    from scarlet.output.writing import write_outputs

    doc = ash_doc(preset="scarlet-1.0", output={"pictures": False})
    doc["core"]["size"] = 40.0
    doc["sizes"]["values"] = [12.0, 10.0, 8.0]
    result = grow(BuildConfig.from_dict(doc), cache_root=False)
    write_outputs(result, tmp_path)
    again = evaluate_folder(tmp_path, ["spheres"])["spheres"]["porosity"]
    assert again == pytest.approx(result.metrics["porosity"], abs=1e-9)


def test_examples_say_what_they_mean():
    from scarlet.config.build_config import load_config
    from scarlet.fit.spec import load_fit
    from scarlet.sweep.spec import load_sweep

    examples = EXAMPLES
    for name in ("27Sk21_loose", "27Sk21_tight", "EJ15_loose", "EJ15_tight"):
        config = load_config(examples / f"{name}.toml")
        assert config.preset == "scarlet-1.0" and config.core.kind == "max_length"
        assert config.core.size == (270.0 if name.startswith("27Sk21") else 40.0)
        assert config.sizes.kind == "equivalent_diameter"
    for name in ("recommended_27Sk21_loose", "recommended_EJ15_tight"):
        config = load_config(examples / f"{name}.toml")
        assert config.preset is None and config.envelope == "mesh"
    dense = load_sweep(examples / "sweeps" / "particle_pairs_dense.toml")
    assert dense.fixed["placement.cone_aperture_deg"] == 90.0
    real = load_sweep(examples / "sweeps" / "27Sk21.toml")
    assert {s.label for s in real.sets} == {"ellipsoids", "spheres"} and real.repetitions == 5
    assert load_fit(examples / "fits" / "27Sk21.toml").max_points >= 10
