"""``scarlet export``: a backend's export (e.g. the print files) of a saved aggregate."""

from __future__ import annotations

import argparse
from pathlib import Path

from scarlet.backend.cli_flags import add_backend_flags, backend_flag_values
from scarlet.cli.report_text import format_report
from scarlet.cli.values import key_values
from scarlet.errors import ScarletError

#: ``[print]`` fields that ``scarlet export`` takes as flags: field -> (dest, flag).
_PRINT_FLAGS = {
    "size_mm": ("print_size", "--print-size"),
    "min_feature_mm": ("min_feature", "--min-feature"),
    "bond": ("bond", "--bond"),
}


def configure_export(p: argparse.ArgumentParser) -> None:
    """Arguments of ``scarlet export``."""
    p.add_argument("folder", type=Path, help="a saved output folder")
    p.add_argument(
        "--backend", default="exact", help="backend whose export to run (default: exact)"
    )
    p.add_argument(
        "--out", type=Path, help="folder for the exported files (default: FOLDER/export-BACKEND)"
    )
    add_backend_flags(p, "export")
    from scarlet.config.build_config import PRINT

    for field, (dest, flag) in _PRINT_FLAGS.items():
        option = PRINT[field]
        p.add_argument(
            flag, dest=dest, type=float, metavar="MM" if option.unit == "mm" else field.upper(),
            help=f"[print] {field}: {option.doc} (default: the saved value, else "
            f"{option.default:g})".replace("%", "%%"),
        )  # fmt: skip
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="backend option")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


def run_export(args: argparse.Namespace) -> int:
    """Run ``scarlet export``; return the exit status."""
    from scarlet.output.saved import export_folder

    options = key_values(args.set, "--set")
    for dotted, value in backend_flag_values(args).items():
        backend, _, option = dotted.partition(".")
        if backend != args.backend:
            raise ScarletError(f"{dotted} is an option of the {backend} backend, not of "
                               f"--backend {args.backend}")  # fmt: skip
        options[option] = value
    settings = {field: getattr(args, dest) for field, (dest, _) in _PRINT_FLAGS.items()}
    out = args.out or args.folder / f"export-{args.backend}"
    report = export_folder(
        args.folder,
        args.backend,
        options,
        out,
        {key: value for key, value in settings.items() if value is not None},
        {field: flag for field, (_, flag) in _PRINT_FLAGS.items()},
    )
    from scarlet.cli.report_text import unit_of, with_units
    from scarlet.output.folder_state import read_metrics

    print(format_report(with_units(report, unit_of(read_metrics(args.folder) or {}))))
    print(f"files in {out}/")
    return 0
