"""Config reading: valid files, overrides, and a clear error for every bad field."""

from pathlib import Path

import numpy as np
import pytest

from scarlet.config.build_config import PRINT, apply_overrides, load_config, print_target
from scarlet.errors import BackendError, ConfigError, ScarletDeprecationWarning
from scarlet.growth.arrival_plan import plan_arrivals, read_size_table
from scarlet.printing.target import PrintTarget
from scarlet_exact.backend import ExactBackend
from tests.support.paths import EXAMPLES

DATA = EXAMPLES / "data"

BASE = """
[core]
shape = "sphere"
size = 10.0

[[coating]]
shape = "ellipsoid"
axes = [3.0, 2.0, 1.0]

[sizes]
values = [2.0, 3.0, 4.0]

[placement]
seed = 4
"""


def write(tmp_path: Path, text: str, name: str = "build.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_valid_config_resolves_defaults(tmp_path):
    config = load_config(write(tmp_path, BASE))
    assert config.core.size == 10.0
    assert config.coating[0].shape.param_dict == {"axes": [3.0, 2.0, 1.0]}
    assert config.placement.seed == 4
    assert config.placement.backend == "spheres"
    assert config.envelope == "mesh"
    assert "spheres" in config.backend_options
    doc = config.to_dict()
    assert doc["placement"]["cone_aperture_deg"] == 1.0


def test_overrides_set_dotted_fields(tmp_path):
    config = load_config(
        write(tmp_path, BASE),
        {"placement.n_rays": 7, "placement.backend": "exact", "coating.0.axes": [4, 2, 1]},
    )
    assert config.placement.n_rays == 7
    assert config.backend_name == "exact"
    assert config.coating[0].shape.param_dict["axes"] == [4, 2, 1]
    with pytest.raises(ConfigError, match=r"table\.field"):
        apply_overrides({}, {"seed": 1})


@pytest.mark.parametrize(
    ("replace", "by", "message"),
    [
        ("size = 10.0", "size = -10.0", r"\[core\] size"),
        ("values = [2.0, 3.0, 4.0]", "values = [2.0, -3.0]", r"\[sizes\] values.*positive"),
        ("seed = 4", "cone_aperture_deg = 200.0", r"Ω must be between 0 and 180"),
        ("seed = 4", "cone_aperture_deg = -1.0", r"Ω must be between 0 and 180"),
        ("seed = 4", "n_rays = 0", r"\[placement\] n_rays"),
        ("seed = 4", 'seed = "one"', r"\[placement\] seed = 'one': expected int"),
        ("seed = 4", "bogus = 1", r"\[placement\] unknown field\(s\): 'bogus'"),
        ("seed = 4", 'orientation = "random"', r"\[placement\] orientation"),
        ("seed = 4", "direction = [0, 0, 0]", r"\[placement\] direction"),
        (
            'shape = "sphere"',
            'shape = "no-such-shape.stl"',
            r"\[core\] shape = 'no-such-shape.stl'",
        ),
    ],
)
def test_bad_fields_name_the_field(tmp_path, replace, by, message):
    with pytest.raises(ConfigError, match=message):
        load_config(write(tmp_path, BASE.replace(replace, by)))


def test_unknown_backend_lists_installed(tmp_path):
    with pytest.raises(
        BackendError, match=r"unknown backend 'bogus' \(installed backends: .*spheres"
    ):
        load_config(write(tmp_path, BASE), {"placement.backend": "bogus"})


def test_unknown_backend_option_names_the_table(tmp_path):
    with pytest.raises(ConfigError, match=r"\[spheres\] has no option 'n_sphere'"):
        load_config(write(tmp_path, BASE + "\n[spheres]\nn_sphere = 3\n"))


def test_unknown_table(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown table \[sphere\]"):
        load_config(write(tmp_path, BASE + "\n[sphere]\nn_spheres = 3\n"))


def test_malformed_toml_names_the_file(tmp_path):
    path = write(tmp_path, "[core\nshape = ")
    with pytest.raises(ConfigError, match=r"build\.toml: not valid TOML"):
        load_config(path)


def test_missing_file():
    with pytest.raises(ConfigError, match="no such config file"):
        load_config("/nonexistent/build.toml")


def test_size_table_with_counts_replicate_and_cut(tmp_path):
    sizes = read_size_table(DATA / "27Sk21_coating_counts.csv")
    assert len(sizes) == 521
    config_text = f"""
[core]
shape = "coarse_ash"
size = 270.0
[[coating]]
shape = "fine_ash"
[sizes]
file = "{DATA / "27Sk21_coating_counts.csv"}"
replicate = 6
min = 32
kind = "equivalent_diameter"
"""
    config = load_config(write(tmp_path, config_text))
    arrivals = plan_arrivals(config.sizes, config.coating, np.random.default_rng(0))
    assert len(arrivals) == 750  # the paper's 27Sk21 setup
    assert min(a.size for a in arrivals) == 32.0


def test_size_list_from_a_single_column_file():
    sizes = read_size_table(DATA / "EJ15_coating_sizes.csv")
    assert len(sizes) == 207
    assert all(s > 0 for s in sizes)


def test_size_table_with_a_negative_size_names_the_line(tmp_path):
    path = write(tmp_path, "size,count\n10,2\n-3,1\n", "gsd.csv")
    with pytest.raises(ConfigError, match=r"gsd\.csv, line 3: size -3.0 must be positive"):
        read_size_table(path)


def test_size_table_with_text_names_the_line(tmp_path):
    path = write(tmp_path, "size\n10\nabc\n", "gsd.csv")
    with pytest.raises(ConfigError, match=r"line 3: not a number"):
        read_size_table(path)


def test_sequential_order_is_largest_first_and_size_classes_pick_shapes(tmp_path):
    text = BASE.replace(
        '[[coating]]\nshape = "ellipsoid"\naxes = [3.0, 2.0, 1.0]',
        '[[coating]]\nshape = "fine_ash"\nsize_range = [0, 3]\n'
        '[[coating]]\nshape = "coarse_ash"\nsize_range = [3, 100]',
    ).replace("[sizes]", '[sizes]\norder = "sequential"')
    config = load_config(write(tmp_path, text))
    arrivals = plan_arrivals(config.sizes, config.coating, np.random.default_rng(0))
    assert [a.size for a in arrivals] == [4.0, 3.0, 2.0]
    assert [a.shape.name for a in arrivals] == ["coarse_ash", "coarse_ash", "fine_ash"]


def test_size_outside_every_class_is_an_error(tmp_path):
    text = BASE.replace("axes = [3.0, 2.0, 1.0]", "axes = [3.0, 2.0, 1.0]\nsize_range = [0, 3]")
    config = load_config(write(tmp_path, text))
    with pytest.raises(ConfigError, match="no coating shape covers size 4"):
        plan_arrivals(config.sizes, config.coating, np.random.default_rng(0))


def test_print_table_defaults_and_checks(tmp_path):
    config = load_config(write(tmp_path, BASE))
    assert config.print == PrintTarget(50.0, 0.4, True, 1240.0, 0.01)
    assert config.to_dict()["print"]["size_mm"] == 50.0
    resin = load_config(write(tmp_path, BASE + "\n[print]\nsize_mm = 80\nmin_feature_mm = 0.1\n"))
    assert resin.print.size_mm == 80.0 and resin.print.min_feature_mm == 0.1
    for bad, field in [
        ("size_mm = -1", "size_mm"),
        ("min_feature_mm = 0", "min_feature_mm"),
        ("min_feature_mm = 60", "min_feature_mm"),
        ("enabled = 1", "enabled"),
        ("nozzle = 0.4", "unknown field"),
        ("bond = -0.1", "bond"),
        ("bond = 1.0", "bond"),
    ]:
        with pytest.raises(ConfigError, match=rf"\[print\].*{field}"):
            load_config(write(tmp_path, BASE + f"\n[print]\n{bad}\n"))


def test_the_bond_moved_from_exact_to_print_and_old_configs_still_work(tmp_path):
    written = load_config(write(tmp_path, BASE + "\n[print]\nbond = 0.02\n"))
    assert written.print.bond == 0.02
    assert load_config(write(tmp_path, BASE), {"print.bond": 0.03}).print.bond == 0.03
    old = BASE + "\n[exact]\nbond = 0.02\nthreshold = 0.1\n"
    with pytest.warns(ScarletDeprecationWarning, match=r"\[exact\] bond .*\[print\] bond = 0.02"):
        config = load_config(write(tmp_path, old))
    assert config.print.bond == 0.02
    assert config.backend_options["exact"] == {**ExactBackend.defaults, "threshold": 0.1}
    assert "bond" not in config.to_dict()["exact"] and config.to_dict()["print"]["bond"] == 0.02
    with pytest.warns(ScarletDeprecationWarning, match=r"\[exact\] bond"):
        assert load_config(write(tmp_path, BASE), {"exact.bond": 0.04}).print.bond == 0.04
    both = BASE + "\n[exact]\nbond = 0.02\n\n[print]\nbond = 0.05\n"
    with pytest.raises(ConfigError, match=r"give it once, as \[print\] bond"):
        load_config(write(tmp_path, both))
    with (
        pytest.warns(ScarletDeprecationWarning),
        pytest.raises(ConfigError, match=r"\[print\] bond"),
    ):
        load_config(write(tmp_path, BASE + "\n[exact]\nbond = 1.5\n"))


def test_print_values_are_checked_by_the_option_table_alone():
    # One place validates [print]: the option table (fields and the rule across them);
    # PrintTarget itself is plain data.
    assert PRINT.resolve({"size_mm": 80}) == {**PRINT.defaults(), "size_mm": 80.0}
    rule = r"\[print\] min_feature_mm = 60.0: must be smaller than \[print\] size_mm = 50.0"
    with pytest.raises(ConfigError, match=rule):
        PRINT.resolve({"min_feature_mm": 60})
    assert PrintTarget(size_mm=-1.0).size_mm == -1.0


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"size_mm": -1}, r"^--print-size = -1.0: must be positive \(the print's longest side"),
        ({"min_feature_mm": 0}, r"^--min-feature = 0.0: must be positive"),
        ({"size_mm": "big"}, r"^--print-size = 'big': expected float"),
        # One value from a flag, the other from the saved [print] table.
        ({"min_feature_mm": 60.0}, r"^--min-feature = 60.0: .* than \[print\] size_mm = 50.0"),
    ],
)
def test_print_target_names_the_flag_a_bad_value_came_from(table, message):
    labels = {k: v for k, v in FLAGS.items() if k in table}
    with pytest.raises(ConfigError, match=message):
        print_target(table, labels)


FLAGS = {"size_mm": "--print-size", "min_feature_mm": "--min-feature"}
