"""``scarlet examples``: copy the shipped example configs, shapes and size tables."""

from __future__ import annotations

import argparse
from pathlib import Path

from scarlet.files.examples import copy_examples


def configure_examples_parser(p: argparse.ArgumentParser) -> None:
    """Arguments of ``scarlet examples``."""
    p.add_argument(
        "folder",
        nargs="?",
        type=Path,
        default=Path("examples"),
        help="new folder to copy the examples into (default: examples)",
    )


def run_examples_command(args: argparse.Namespace) -> int:
    """Copy the examples and say what to run next."""
    files = copy_examples(args.folder)
    configs = [f for f in files if f.suffix == ".toml" and f.parent == Path(".")]
    print(f"copied {len(files)} files into {args.folder}/ (licence: shapes/LICENSE-SCARLET.txt)")
    for config in configs:
        print(f"  scarlet build {args.folder / config} --out out/{config.stem}")
    return 0
