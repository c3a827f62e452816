"""The declarative option system: checks, generated documentation, the docs page block."""

from __future__ import annotations

import pytest

from scarlet.backend.registry import available_backends, get_backend
from scarlet.cli.main import main
from scarlet.config.build_config import TABLES, PlacementConfig
from scarlet.config.options import REQUIRED, Option, OptionTable
from scarlet.config.reference import BEGIN, END, PAGE, config_reference, with_reference
from scarlet.errors import ConfigError
from scarlet.shapes.builtin import builtin_names, builtin_parameters
from tests.support.paths import ROOT

CONFIG_PAGE = ROOT / PAGE

TABLE = OptionTable(
    "[t]",
    (
        Option("n", int, 1, "a count", low=1),
        Option("x", float, 0.5, "a fraction", low=0.0, high=1.0, low_open=True),
        Option("cap", int, -1, "a cap", low=1, also=(-1,), rule="must be -1 or at least 1"),
        Option("mode", str, "a", "a mode", choices=("a", "b")),
        Option("flag", bool, False, "a switch"),
        Option("need", str, REQUIRED, "must be given"),
    ),
)


def test_resolve_fills_defaults_and_converts_ints_to_floats():
    assert TABLE.resolve({"need": "y", "x": 1}) == {
        "n": 1, "x": 1.0, "cap": -1, "mode": "a", "flag": False, "need": "y"
    }  # fmt: skip
    assert isinstance(TABLE.resolve({"need": "y", "x": 1})["x"], float)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"need": "y", "n": 0}, r"\[t\] n = 0: must be at least 1"),
        ({"need": "y", "n": True}, r"\[t\] n = True: expected int"),
        ({"need": "y", "x": 0.0}, r"\[t\] x = 0.0: must be in \(0, 1\]"),
        ({"need": "y", "x": float("nan")}, r"must be a finite number"),
        ({"need": "y", "cap": 0}, r"\[t\] cap = 0: must be -1 or at least 1"),
        ({"need": "y", "mode": "c"}, r"\[t\] mode = 'c': must be one of \"a\", \"b\""),
        ({"need": "y", "flag": 1}, r"\[t\] flag = 1: expected bool"),
        ({}, r"\[t\] needs field 'need'"),
        ({"need": "y", "extra": 1}, r"\[t\] unknown field\(s\): 'extra' \(known fields: cap, "),
    ],
)
def test_bad_values_name_the_table_and_field(table, message):
    with pytest.raises(ConfigError, match=message):
        TABLE.resolve(table)


def test_sentinel_outside_the_bounds_is_accepted():
    assert TABLE.resolve({"need": "y", "cap": -1})["cap"] == -1
    assert TABLE.resolve({"need": "y", "cap": 5})["cap"] == 5


def test_config_tables_declare_every_dataclass_field_with_its_default():
    placement = next(t for t in TABLES if t.title == "[placement]")
    assert placement.names == list(PlacementConfig.__dataclass_fields__)
    assert placement.defaults() == {
        name: f.default for name, f in PlacementConfig.__dataclass_fields__.items()
    }
    for table in TABLES:
        assert all(o.doc for o in table), table.title


def test_every_builtin_shape_declares_its_parameters():
    tables = builtin_parameters()
    assert [t.title for t in tables] == [f"shape {n!r}" for n in builtin_names()]
    assert all(o.doc for t in tables for o in t)


def test_reference_covers_every_table_backend_and_shape():
    text = config_reference()
    for title in [t.title for t in TABLES] + [f"[{n}]" for n in available_backends()]:
        assert f"### `{title}`" in text
    for option in get_backend("spheres").option_table:
        assert f"| `{option.name}` |" in text
    assert "`shape 'menger'`" in text


def test_docs_config_reference_is_up_to_date():
    text = CONFIG_PAGE.read_text(encoding="utf-8")
    assert BEGIN in text and END in text
    assert with_reference(text) == text, f"run: python -m scarlet.config.reference {PAGE}"


def test_backends_command_prints_what_each_option_means(capsys):
    assert main(["backends"]) == 0
    out = capsys.readouterr().out
    assert "n_spheres = 300  (int; in [1, 1000000]) N_sp, spheres packed per shape" in out
    assert 'decomposition = "coacd"  (str; one of "coacd", "none")' in out
    assert "flags:" not in out  # --bond is [print] bond, a flag of the engine's
    for command in ("build", "export"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert "--bond BOND" in capsys.readouterr().out
