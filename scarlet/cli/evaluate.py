"""``scarlet evaluate``: the metrics of a saved aggregate with any envelope."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def configure_evaluate(p: argparse.ArgumentParser) -> None:
    """Arguments of ``scarlet evaluate``."""
    p.add_argument("folder", type=Path, help="an output folder (or its placements.json)")
    p.add_argument(
        "--envelope", action="append", default=None,
        help="envelope(s) to evaluate: mesh, or a backend name (default: all)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")


def run_evaluate(args: argparse.Namespace) -> int:
    """Run ``scarlet evaluate``; return the exit status."""
    from scarlet.cli.report_text import length, unit_of, volume
    from scarlet.cli.settling_text import settling_lines, shape_line
    from scarlet.output.folder_state import read_metrics
    from scarlet.output.saved import evaluate_folder

    results = evaluate_folder(args.folder, args.envelope)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        unit = unit_of(read_metrics(_folder_of(args.folder)) or {})
        for name, metrics in results.items():
            print(
                f"{name:>8} envelope: porosity {metrics['porosity']:.4f}, "
                f"V_ext {volume(metrics['volume_envelope'], unit)}, "
                f"D_agg {length(metrics['size'], unit)}, "
                f"density {metrics['density']:.4g} kg/m³"
            )
            print("\n".join([*shape_line(metrics.get("shape"), unit),
                             *settling_lines(metrics.get("settling"))]))  # fmt: skip
    return 0


def _folder_of(path: Path) -> Path:
    """The output folder of a folder or of its ``placements.json``."""
    return path if path.is_dir() else path.parent
