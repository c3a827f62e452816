"""Descriptors and settling of built aggregates: metrics.json, [settling], scarlet settle."""

import json
import math

import pytest

from scarlet.cli.main import main
from scarlet.config.build_config import BuildConfig
from scarlet.errors import ConfigError
from scarlet.growth.driver import grow
from scarlet.output.saved import evaluate_aggregate
from scarlet.output.writing import build_to_folder
from scarlet.settling.descriptors import Descriptors
from scarlet.settling.ellipsoid import ellipsoid_descriptors
from scarlet.settling.fluid import named_fluid
from scarlet.settling.terminal import terminal_velocity

SMALL = {
    "core": {"shape": "ellipsoid", "axes": [3.0, 2.0, 1.0], "size": 100.0},
    "coating": [{"shape": "ellipsoid", "axes": [2.0, 1.5, 1.0], "subdivisions": 2}],
    "sizes": {"values": [30.0, 25.0, 20.0, 35.0]},
    "spheres": {"n_spheres": 60},
    "output": {"pictures": False},
    "print": {"size_mm": 40.0},
}


def _core_alone(shape: dict) -> dict:
    return {"core": shape, "sizes": {"values": []}, "placement": {"envelope": "mesh"},
            "spheres": {"n_spheres": 60}}  # fmt: skip


def test_a_cube_core_alone_has_the_cubes_exact_descriptors_in_the_mesh_envelope():
    result = grow(BuildConfig.from_dict(_core_alone({"shape": "cube", "size": 10.0})))
    side = 10.0 / math.sqrt(3)  # size is the maximum length: the cube's diagonal
    shape = result.metrics["shape"]
    assert shape["length"] == pytest.approx(10.0, rel=1e-9)
    assert shape["width"] == pytest.approx(2 * side * math.sqrt(2 / 3), rel=1e-9)
    assert shape["thickness"] == pytest.approx(side * math.sqrt(2), rel=1e-9)
    assert shape["surface_area"] == pytest.approx(6 * side**2, rel=1e-9)
    assert shape["solid_surface_area"] == pytest.approx(6 * side**2, rel=1e-9)


def test_an_ellipsoid_core_alone_matches_the_closed_forms_in_both_envelopes():
    doc = _core_alone({"shape": "ellipsoid", "axes": [3.0, 2.0, 1.0], "size": 6.0,
                       "subdivisions": 5})  # fmt: skip
    result = grow(BuildConfig.from_dict(doc))
    exact = ellipsoid_descriptors(3.0, 2.0, 1.0)
    both = evaluate_aggregate(result.aggregate, result.shapes, ["mesh", "spheres"],
                              result.config.to_dict())  # fmt: skip
    # The mesh is an inscribed polyhedron of 20,480 faces: within 0.5 %.
    mesh = both["mesh"]["shape"]
    for field in ("length", "width", "thickness", "volume", "surface_area", "sphericity"):
        assert mesh[field] == pytest.approx(getattr(exact, field), rel=5e-3), field
    # The sphere envelope is the hull of the 60 packed spheres: inside the mesh, close.
    spheres = both["spheres"]["shape"]
    assert spheres["volume"] < mesh["volume"]
    for field in ("length", "width", "thickness"):
        assert spheres[field] == pytest.approx(getattr(exact, field), rel=0.1), field
    assert spheres["length"] >= spheres["width"] >= spheres["thickness"]
    # Every envelope's metrics carry their own settling velocity.
    assert both["mesh"]["settling"]["velocity"] > 0
    assert both["spheres"]["settling"]["velocity"] > 0


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"viscosity": -1.0, "density": 1e3}, r"\[settling\] viscosity = -1.0: must be"),
        ({"density": 1000.0}, r"\[settling\] density is given without \[settling\] viscosity"),
        ({"fluid": "honey"}, r"\[settling\] fluid: unknown fluid 'honey'"),
        ({"fluid": "water", "temperature_K": 300.0}, r"temperature_K applies to air only"),
        ({"law": "stokes"}, r"\[settling\] law = 'stokes'"),
        ({"gravity": 0.0}, r"\[settling\] gravity = 0.0"),
        ({"colour": 1}, r"\[settling\] unknown field\(s\): 'colour'"),
    ],
)
def test_bad_settling_tables_are_refused_naming_the_field(table, message):
    with pytest.raises(ConfigError, match=message):
        BuildConfig.from_dict({**SMALL, "settling": table})


def test_metrics_settle_in_the_configured_fluid_and_agree_with_the_solver():
    doc = {**SMALL, "settling": {"fluid": "water", "law": "ganser"}}
    result = grow(BuildConfig.from_dict(doc))
    metrics = result.metrics
    block = metrics["settling"]
    assert block["fluid"]["name"] == "water" and block["law"] == "ganser"
    water = named_fluid("water")
    body = Descriptors.from_dict(metrics["shape"]).scaled(1e-6)
    density = metrics["particle_density"] * (1 - metrics["porosity"]) + water.density * (
        metrics["porosity"])  # fmt: skip
    expected = terminal_velocity(body, density, water, 9.80665, "ganser")
    assert block["velocity"] == pytest.approx(expected.velocity, rel=1e-12)
    assert set(block["velocity_by_law"]) == {"ganser", "bagheri-bonadonna", "standard-sphere"}
    assert result.config.to_dict()["settling"]["fluid"] == "water"


@pytest.fixture(scope="module")
def small_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("settle") / "agg"
    build_to_folder(BuildConfig.from_dict({**SMALL, "output": {"pictures": False, "stl": False}}),
                    out)  # fmt: skip
    return out


def test_scarlet_settle_reports_the_aggregate_the_print_and_the_matching_size(small_folder, capsys):
    assert main(["settle", str(small_folder), "--fluid", "silicone-oil-100cSt", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    saved = json.loads((small_folder / "metrics.json").read_text())
    assert report["aggregate"]["settling"]["velocity"] == pytest.approx(
        saved["settling"]["velocity"], rel=1e-12
    )
    printed = report["print"]
    assert printed["size_mm"] == 40.0
    assert "solid_projected_area" not in report["aggregate"]  # only with --shadow
    assert printed["settling"]["fluid"]["name"] == "silicone-oil-100cSt"
    # At the matching size the print's Re is the aggregate's (checked by a second run).
    size = printed["matching_size_mm"]
    assert main(["settle", str(small_folder), "--fluid", "silicone-oil-100cSt", "--json",
                 "--print-size", str(size)]) == 0  # fmt: skip
    again = json.loads(capsys.readouterr().out)
    assert again["print"]["settling"]["reynolds"] == pytest.approx(
        report["aggregate"]["settling"]["reynolds"], rel=1e-8
    )
    assert main(["settle", str(small_folder), "--fluid", "water", "--shadow"]) == 0
    text = capsys.readouterr().out
    assert "shadow" in text
    assert "in air" in text and "in water" in text and "would settle in water" in text
    # In water the matching print is millimetres: its particles are below a nozzle's width.
    assert "below [print] min_feature_mm" in text


def test_scarlet_settle_refuses_a_folder_without_mass_in_one_line(small_folder, tmp_path, capsys):
    folder = tmp_path / "nomass"
    folder.mkdir()
    metrics = json.loads((small_folder / "metrics.json").read_text())
    del metrics["mass"]
    metrics.pop("checksum", None)  # a metrics.json of an older version: no checksum
    (folder / "metrics.json").write_text(json.dumps(metrics))
    (folder / "placements.json").write_bytes((small_folder / "placements.json").read_bytes())
    assert main(["settle", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert "no mass" in err and len(err.splitlines()) == 1
    assert main(["settle", str(small_folder), "--fluid-viscosity", "-2"]) == 2
    assert "--fluid-viscosity = -2.0: must be positive" in capsys.readouterr().err
