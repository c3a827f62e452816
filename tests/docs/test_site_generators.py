"""The documentation site's generated pages: one per command, one per example.

The full site is built by ``.ci/run`` (``sphinx-build -W``); these tests check in
seconds, without Sphinx, that the generators still find what they document (the CLI's
parser, the guide pages they link, the metrics a build writes) after code moves.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from importlib import import_module
from types import ModuleType

import pytest

from tests.support.paths import ROOT

DOCS = ROOT / "docs"

TINY = """\
# Three spheres on a sphere: the smallest example a gallery page can show.

[core]
shape = "sphere"
size = 10.0

[[coating]]
shape = "sphere"
subdivisions = 2

[sizes]
values = [4.0, 3.0, 2.0]

[spheres]
n_spheres = 10
"""


@pytest.fixture
def ext(monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, ModuleType]]:
    """The generator modules of ``docs/_ext``, imported as Sphinx imports them."""
    monkeypatch.syspath_prepend(str(DOCS / "_ext"))
    names = ("generated_pages", "command_pages", "example_gallery")
    yield {name: import_module(name) for name in names}
    for name in names:
        sys.modules.pop(name, None)


def test_every_command_has_a_page_that_names_its_parser(ext):
    pages = ext["command_pages"]
    module = pages.cli_module()
    commands = pages.subcommands(import_module(module).parser())
    assert {"build", "export", "sweep", "validate"} <= set(commands)
    assert all(purpose for purpose in commands.values())
    page = pages.command_page("build", module)
    assert f":module: {module}" in page and ":path: build" in page
    index = pages.index_page(commands)
    assert all(f"[`scarlet {name}`]({name}.md)" in index for name in commands)


def test_the_guide_pages_the_command_pages_link_exist(ext):
    for name, (target, _) in ext["command_pages"].GUIDE_PAGES.items():
        page = target.split("#")[0]
        if not page.startswith("gallery/"):  # the gallery is generated
            assert (DOCS / page).is_file(), (name, page)


def test_an_example_page_shows_its_build_and_the_second_build_is_cached(ext, tmp_path):
    gallery = ext["example_gallery"]
    config = tmp_path / "tiny.toml"
    config.write_text(TINY, encoding="utf-8")
    cache = tmp_path / "cache" / "tiny"
    doc = gallery.grown(config, cache, "key-1")
    assert doc["complete"] and doc["n_particles"] == 3
    assert (cache / "aggregate.png").is_file() and (cache / "porosity.png").is_file()
    assert "aggregate.stl" not in {p.name for p in cache.iterdir()}  # export skipped

    stamp = (cache / "metrics.json").stat().st_mtime_ns
    again = gallery.grown(config, cache, "key-1")
    assert (again["porosity"], again["seed"]) == (doc["porosity"], doc["seed"])
    assert (cache / "metrics.json").stat().st_mtime_ns == stamp  # reused, not grown
    gallery.grown(config, cache, "key-2")  # the examples changed: grown again
    assert (cache / "metrics.json").stat().st_mtime_ns != stamp

    page = gallery.example_page("tiny", TINY, doc)
    assert page.startswith("# `tiny.toml`\n\nThree spheres on a sphere")
    assert "| coating particles | 3 |" in page
    assert f"| porosity (mesh envelope) | {doc['porosity']:.3g} |" in page
    assert TINY.rstrip("\n") in page  # the config as shipped
    assert "images/tiny-aggregate.png" in page


def test_the_cache_key_follows_every_example_file(ext, tmp_path):
    gallery = ext["example_gallery"]
    (tmp_path / "data").mkdir()
    (tmp_path / "a.toml").write_text("x", encoding="utf-8")
    (tmp_path / "data" / "sizes.csv").write_text("1\n", encoding="utf-8")
    before = gallery.examples_key(tmp_path)
    assert gallery.examples_key(tmp_path) == before
    (tmp_path / "data" / "sizes.csv").write_text("2\n", encoding="utf-8")
    assert gallery.examples_key(tmp_path) != before
