"""The gallery: every shipped example config grown, pictured and shown with its config.

For each ``examples/*.toml`` (the build configs that ``scarlet examples`` copies) the
docs build grows the aggregate in-process with the config exactly as shipped, except
that the backend's export (``aggregate.stl``, the print files) is skipped
(``output.stl = false``): the pictures and numbers do not depend on it. It then writes
``gallery/<name>.md`` with the pictures, the main metrics and the config file, and
``gallery/index.md`` with every example.

A grown example is cached in ``<build dir>/gallery-cache/<name>/``, keyed by the
example folder's content and scarlet's version, so a second docs build reuses it;
delete the build folder (or change an example) to grow it again. CI grows them all
(about two minutes on 2 cores). The ``gallery/`` folder is generated; nothing in it is
edited by hand.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
from pathlib import Path
from typing import Any

from generated_pages import hidden_toctree, remove_stale, write_if_changed
from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)

#: The override that skips the export in the gallery's builds.
OVERRIDES = {"output.stl": False}


def examples_key(examples: Path) -> str:
    """A digest of every file of the examples folder and of scarlet's version."""
    import scarlet

    digest = hashlib.sha256(scarlet.__version__.encode())
    for path in sorted(p for p in examples.rglob("*") if p.is_file()):
        digest.update(path.relative_to(examples).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def description(config_text: str) -> str:
    """The example's leading comment block as a paragraph (the ``# `` prefixes removed)."""
    lines = []
    for line in config_text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def grown(config_path: Path, cache: Path, key: str) -> dict[str, Any]:
    """The metrics of the example grown into ``cache``, growing it unless cached."""
    import scarlet

    key_file = cache / "gallery-key.txt"
    metrics_file = cache / "metrics.json"
    if key_file.is_file() and key_file.read_text() == key and metrics_file.is_file():
        doc = json.loads(metrics_file.read_text(encoding="utf-8"))
        if doc.get("complete"):
            return doc
    logger.info("gallery: growing %s", config_path.name)
    started = time.perf_counter()
    config = scarlet.load_config(config_path, OVERRIDES)
    doc = scarlet.build_to_folder(config, cache, overwrite=True)
    logger.info("gallery: %s grown in %.1f s", config_path.name, time.perf_counter() - started)
    key_file.write_text(key)
    return doc


def _number(value: float | None, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}g}"


def metrics_table(doc: dict[str, Any]) -> str:
    """The example's main numbers as a Markdown table."""
    from scarlet.plotting.figure import length_unit_label

    unit = length_unit_label(doc["config"]["material"]["length_unit"])
    fractal = doc.get("fractal_dimension")
    fractal_text = (
        _number(fractal) if fractal is not None else f"— ({doc['fractal_dimension_note']})"
    )
    rows = [
        ("coating particles", f"{doc['n_particles']}"),
        ("backend, seed", f"`{doc['backend']}`, {doc['seed']}"),
        (f"porosity ({doc['envelope']} envelope)", _number(doc["porosity"])),
        ("density", f"{_number(doc['density'])} kg/m³"),
        ("size D_agg", f"{_number(doc['size'])} {unit}".strip()),
        ("mean coordination number", _number(doc["coordination_number"])),
        ("fractal dimension D_f", fractal_text),
        ("build time (docs build, no export)", f"{doc['wall_time_s']:.1f} s"),
    ]
    return "\n".join(["| quantity | value |", "|---|---|", *(f"| {k} | {v} |" for k, v in rows)])


def example_page(name: str, config_text: str, doc: dict[str, Any]) -> str:
    """The Markdown source of ``gallery/<name>.md``."""
    return "\n".join(
        [
            f"# `{name}.toml`",
            "",
            description(config_text),
            "",
            "```{image} " + f"images/{name}-aggregate.png",
            f":alt: the aggregate grown by {name}.toml, seen from two opposite sides",
            "```",
            "",
            metrics_table(doc),
            "",
            "```{image} " + f"images/{name}-porosity.png",
            f":alt: porosity against the number of collisions for {name}.toml",
            "```",
            "",
            "## Grow it",
            "",
            "```bash",
            "scarlet examples examples   # copy the shipped examples (once)",
            f"scarlet build examples/{name}.toml --out out/{name}",
            "```",
            "",
            "The gallery grew it without the export (`--set output.stl=false`); the command",
            "above also writes `aggregate.stl` (and, with the exact backend, the print files).",
            "",
            f"## The config, `examples/{name}.toml`",
            "",
            "```toml",
            config_text.rstrip("\n"),
            "```",
            "",
        ]
    )


def index_page(entries: list[tuple[str, str, dict[str, Any]]]) -> str:
    """The Markdown source of ``gallery/index.md``: every example with its picture."""
    lines = [
        "# Gallery of the examples",
        "",
        "Every build config shipped in `examples/` (copy them with `scarlet examples`),",
        "grown during the docs build with the config exactly as shipped (same seed, same",
        "aggregate), without the STL export. Each page shows the pictures `scarlet build`",
        "writes, the main numbers of `metrics.json` and the config that made them.",
        "The sweeps (`examples/sweeps/`) and fits (`examples/fits/`) are explained in",
        "[Ensembles and sweeps](../guide/sweeps.md) and",
        "[Reproducing and fitting](../guide/reproducing-and-fitting.md).",
        "",
    ]
    total = 0.0
    lines += ["::::{container} gallery-grid", ""]
    for name, _, doc in entries:
        total += doc["wall_time_s"]
        lines += [
            ":::{container} gallery-card",
            "```{image} " + f"images/{name}-aggregate.png",
            f":alt: the aggregate grown by {name}.toml",
            f":target: {name}.html",
            "```",
            "",
            f"[`{name}.toml`]({name}.md): {doc['n_particles']} particles, "
            f"`{doc['backend']}` backend, porosity {_number(doc['porosity'])}",
            ":::",
            "",
        ]
    lines += ["::::", ""]
    lines += [
        f"All {len(entries)} examples together took {total:.0f} s to grow and picture.",
        "",
        *hidden_toctree(name for name, _, _ in entries),
    ]
    return "\n".join(lines)


def write_gallery(app: Sphinx) -> None:
    """Grow the examples and generate ``gallery/`` (connected to ``builder-inited``)."""
    source = Path(app.srcdir)
    examples = source.parent / "examples"
    folder = source / "gallery"
    images = folder / "images"
    cache_root = Path(app.outdir).parent / "gallery-cache"
    key = examples_key(examples)
    entries = []
    for config_path in sorted(examples.glob("*.toml")):
        name = config_path.stem
        config_text = config_path.read_text(encoding="utf-8")
        doc = grown(config_path, cache_root / name, key)
        images.mkdir(parents=True, exist_ok=True)
        for picture in ("aggregate", "porosity"):
            target = images / f"{name}-{picture}.png"
            produced = cache_root / name / f"{picture}.png"
            if not target.is_file() or target.read_bytes() != produced.read_bytes():
                shutil.copyfile(produced, target)
        write_if_changed(folder / f"{name}.md", example_page(name, config_text, doc))
        entries.append((name, config_text, doc))
    write_if_changed(folder / "index.md", index_page(entries))
    names = [name for name, _, _ in entries]
    remove_stale(folder, {f"{n}.md" for n in names} | {"index.md", "images"})
    remove_stale(images, {f"{n}-{p}.png" for n in names for p in ("aggregate", "porosity")})


def setup(app: Sphinx) -> dict[str, object]:
    """Register the gallery generator with Sphinx."""
    app.connect("builder-inited", write_gallery)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
