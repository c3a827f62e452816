"""One page per ``scarlet`` command, generated from the command's argument parser.

Every subcommand of the ``scarlet`` command's argument parser (``parser()`` in the
module of the ``scarlet`` console script, found through its entry point so that moving
the CLI needs no change here) gets ``commands/<name>.md``: a link to the guide page that
explains it in prose, and its purpose, usage and options as the parser declares them
(rendered by sphinx-argparse), so the reference cannot drift from the code.
``commands/index.md`` lists them. The folder is generated; nothing in it is edited by
hand.
"""

from __future__ import annotations

import argparse
from importlib import import_module
from importlib.metadata import entry_points
from pathlib import Path

from generated_pages import hidden_toctree, remove_stale, write_if_changed
from sphinx.application import Sphinx

#: The guide page (relative to docs/) that explains a command in prose, where there is one.
GUIDE_PAGES = {
    "build": ("guide/growing.md", "Growing an aggregate"),
    "inspect": ("guide/growing.md#shapes", "Shapes"),
    "evaluate": ("guide/outputs.md#porosity-and-envelopes", "Porosity and envelopes"),
    "export": ("guide/printing.md", "Printing an aggregate"),
    "backends": ("backends.md", "Writing a collision backend"),
    "config": ("guide/reproducing-and-fitting.md", "Reproducing SCARLET-1.0"),
    "fit": ("guide/reproducing-and-fitting.md#fitting-an-observed-aggregate", "Fitting"),
    "sweep": ("guide/sweeps.md", "Ensembles and sweeps"),
    "examples": ("gallery/index.md", "Gallery of the examples"),
    "validate": ("guide/validation.md", "Validation"),
    "compare": ("guide/validation.md#comparing-the-backends-on-your-own-config", "Validation"),
    "settle": ("settling.md", "Settling"),
}


def cli_module() -> str:
    """The module of the ``scarlet`` console script; its ``parser()`` is the command's."""
    (script,) = entry_points(group="console_scripts", name="scarlet")
    return script.module


def subcommands(top: argparse.ArgumentParser) -> dict[str, str]:
    """Name -> one-line help of every subcommand of ``top``, in the parser's order."""
    for action in top._actions:
        if isinstance(action, argparse._SubParsersAction):
            return {choice.dest: str(choice.help) for choice in action._choices_actions}
    return {}


def command_page(name: str, module: str) -> str:
    """The page of ``scarlet <name>``, whose parser is ``parser()`` of ``module``."""
    lines = [f"# `scarlet {name}`", ""]
    if name in GUIDE_PAGES:
        target, title = GUIDE_PAGES[name]
        lines += [f"Explained in the guide: [{title}](../{target}).", ""]
    lines += [
        "```{argparse}",
        f":module: {module}",
        ":func: parser",
        ":prog: scarlet",
        f":path: {name}",
        ":nodefaultconst:",
        "```",
        "",
    ]
    return "\n".join(lines)


def index_page(commands: dict[str, str]) -> str:
    """The Markdown source of ``commands/index.md``: every command and its purpose."""
    rows = [f"| [`scarlet {n}`]({n}.md) | {purpose} |" for n, purpose in commands.items()]
    return "\n".join(
        [
            "# Commands",
            "",
            "Every command of `scarlet`, generated from its argument parser (the same text",
            "as `scarlet COMMAND --help`). A user error (a bad file, a bad field) prints one",
            "line, `scarlet: error: …`, naming the file or field and what to do, and exits",
            "with status 2; an interrupted build exits with 130 after saving its checkpoint.",
            "",
            "| command | what it does |",
            "|---|---|",
            *rows,
            "",
            *hidden_toctree(commands),
        ]
    )


def write_command_pages(app: Sphinx) -> None:
    """Generate ``commands/`` in the source folder (connected to ``builder-inited``)."""
    module = cli_module()
    folder = Path(app.srcdir) / "commands"
    commands = subcommands(import_module(module).parser())
    for name in commands:
        write_if_changed(folder / f"{name}.md", command_page(name, module))
    write_if_changed(folder / "index.md", index_page(commands))
    remove_stale(folder, {f"{name}.md" for name in commands} | {"index.md"})


def setup(app: Sphinx) -> dict[str, object]:
    """Register the page generator with Sphinx."""
    app.connect("builder-inited", write_command_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
