"""Command-line entry points: ``scarlet validate`` and ``scarlet compare``.

They are registered in the command table of :mod:`scarlet.cli.main`; ``python -m
validation`` runs the suite without it. Each holds the lock of its report folder
(``.validation.lock``), so two runs never share one.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from scarlet.errors import ScarletError
from scarlet.output.lock import folder_lock
from scarlet.runtime.parallel import add_overwrite_flag, add_runner_flags, check_workers


def configure_validate_parser(p: argparse.ArgumentParser) -> None:
    """Arguments of ``scarlet validate`` / ``python -m validation``."""
    from scarlet_validation.suite import CASES

    p.add_argument(
        "--out",
        type=Path,
        default=Path("validation-out"),
        help="report folder (default: validation-out)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="the reduced set (a few minutes; the analytic cases in full)",
    )
    add_runner_flags(p)
    p.add_argument(
        "--only",
        action="append",
        choices=list(CASES),
        default=None,
        help="run only this case family (repeatable)",
    )
    add_overwrite_flag(p, "rebuild everything instead of reusing the finished builds in --out")


def run_validate_command(args: argparse.Namespace) -> int:
    """Run the suite; exit status 0 when every check passed, 1 otherwise."""
    from scarlet_validation.suite import run_suite

    check_workers(args.scheduler, args.workers)
    with folder_lock(args.out, "validation"):
        result = run_suite(
            args.out, args.quick, args.workers, args.only, args.overwrite, args.scheduler
        )
    for section in result.sections:
        state = "ok" if section.n_failed == 0 else f"{section.n_failed} FAILED"
        if section.n_comparisons:
            agree = section.n_comparisons - section.n_differ
            state += f"; {agree} of {section.n_comparisons} comparisons agree"
        print(f"{section.title:<45} {len(section.rows):>5} rows  {state}")
    print(f"report: {result.report} ({result.elapsed_s / 60:.1f} min)")
    if result.n_failed:
        print(f"{result.n_failed} check(s) failed", file=sys.stderr)
        return 1
    return 0


def configure_compare_parser(p: argparse.ArgumentParser) -> None:
    """Arguments of ``scarlet compare``."""
    p.add_argument("config", type=Path, help="build config (TOML)")
    p.add_argument(
        "--out", type=Path, default=Path("compare-out"), help="report folder (default: compare-out)"
    )
    p.add_argument(
        "--repetitions",
        type=int,
        default=3,
        help="seeds per backend, starting at the config's seed (default: 3)",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="porosity difference accepted as agreement (default: twice the "
        "standard error of the difference over the repetitions)",
    )
    add_runner_flags(p)
    add_overwrite_flag(p, "rebuild everything instead of reusing the finished builds in --out")


def run_compare_command(args: argparse.Namespace) -> int:
    """Compare both backends on a config.

    Exit status 1 if a build failed or broke an
    invariant (porosity differences between backends are findings, not errors).
    """
    from scarlet_validation.compare import compare_config

    check_workers(args.scheduler, args.workers)
    if args.repetitions < 1:
        raise ScarletError(f"--repetitions {args.repetitions}: give at least 1")
    if args.tolerance is not None and not args.tolerance >= 0:
        raise ScarletError(f"--tolerance {args.tolerance}: must be a non-negative number")
    with folder_lock(args.out, "validation"):
        sections, report = compare_config(
            args.config,
            args.out,
            args.repetitions,
            args.tolerance,
            args.workers or os.cpu_count() or 1,
            args.overwrite,
            args.scheduler,
        )
    porosity, checks = sections
    for row in porosity.rows:
        print(
            f"{row.case:<40} {row.backend:<8} {row.envelope:<8} {row.setting:<28} "
            f"{row.value:.4f} (exact {row.expected:.4f}, error {row.error:+.4f})"
        )
    print(f"report: {report}")
    if checks.n_failed:
        print(f"{checks.n_failed} invariant check(s) failed: see {report}", file=sys.stderr)
        return 1
    return 0
