"""Ensembles and parameter sweeps on all cores or on a Dask cluster, resumable.

``scarlet sweep SWEEP.toml --out DIR`` (and :func:`run_sweep` from Python) grows every
run of a sweep file (see :mod:`scarlet.sweep.spec` for the format) on dask.distributed:
an embedded LocalCluster with one single-threaded worker process per core, or an
existing cluster given by ``--scheduler tcp://HOST:PORT``. The output folder holds

* ``runs/pPPP-rRR/`` — the normal output folder of each run (``metrics.json``,
  ``placements.json``, ``history.csv``, ...) and its ``run.json``;
* ``results.csv`` — one row per run (see :mod:`scarlet.sweep.results`), rewritten
  atomically as runs finish;
* ``sweep.json`` — the resolved sweep: parameter sets, runs and their seeds;
* the summary plots ``porosity_vs_collisions.png`` and ``porosity_vs_<key>.png``.

A run that fails (a bad parameter set, or any error during its build) is recorded with
its error and the others go on. Running the same sweep again skips the complete runs,
resumes the interrupted ones from their checkpoints and builds the rest, so an
interrupted sweep loses nothing and does nothing twice.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from scarlet.errors import ConfigError, ScarletError, ScarletWarning
from scarlet.files import atomic
from scarlet.files.json_read import write_checked_json
from scarlet.output.lock import folder_lock
from scarlet.runtime.parallel import (
    add_overwrite_flag,
    add_runner_flags,
    check_workers,
    run_tasks,
)
from scarlet.sweep.results import RESULTS_NAME, check_results, write_plots, write_results
from scarlet.sweep.run_folders import (
    RUN_RECORD,
    check_folder,
    discard_damaged,
    execute_run,
    is_complete,
)
from scarlet.sweep.spec import RunPlan, SweepSpec, load_sweep

RUNS_DIR = "runs"
PLAN_NAME = "sweep.json"
#: results.csv is rewritten as runs finish, at most this often (and at the end).
SAVE_SECONDS = 1.0


def _base_row(spec: SweepSpec, run: RunPlan) -> dict[str, Any]:
    parameter_set = spec.sets[run.set_index]
    row: dict[str, Any] = {
        "run": run.name,
        "folder": f"{RUNS_DIR}/{run.name}",
        "set": run.set_index,
        "label": parameter_set.label,
        "repetition": run.repetition,
        "seed": run.seed,
    }
    row.update({key: spec.value(run.set_index, key) for key in spec.keys})
    return row


def _row(base: Mapping[str, Any], outcome: Mapping[str, Any]) -> dict[str, Any]:
    return {
        **base,
        "status": outcome["status"],
        "run_time_s": outcome.get("run_time_s"),
        **outcome.get("metrics", {}),
        "error": outcome.get("error", ""),
    }


def _plan_document(spec: SweepSpec, runs: list[RunPlan], invalid: Mapping[int, str]) -> dict:
    return {
        "sweep": str(spec.source) if spec.source else None,
        "base": str(spec.base),
        "seed": spec.seed,
        "repetitions": spec.repetitions,
        "keys": list(spec.keys),
        "set": dict(spec.fixed),
        "sets": [
            {
                "set": s.index,
                "label": s.label,
                "parameters": dict(s.values),
                **({"error": invalid[s.index]} if s.index in invalid else {}),
            }
            for s in spec.sets
        ],
        "runs": [
            {"run": r.name, "set": r.set_index, "repetition": r.repetition, "seed": r.seed}
            for r in runs
        ],
    }


def run_sweep(
    sweep: str | Path | SweepSpec,
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    n_workers: int | None = None,
    progress: bool = False,
    plots: bool = True,
    cache_root: str | Path | bool | None = None,
    overwrite: bool = False,
) -> list[dict[str, Any]]:
    """Run every run of a sweep that is not complete yet, and report them all.

    This is the Python entry point of ``scarlet sweep`` (and of any command that runs a
    sweep, such as a fit): it plans the runs, skips the complete ones, resumes the
    interrupted ones and builds the rest on :func:`scarlet.runtime.parallel.run_tasks`.

    Parameters
    ----------
    sweep
        A sweep file (TOML) or a :class:`~scarlet.sweep.spec.SweepSpec`.
    out_dir
        The sweep's output folder. Run again into the same folder to continue an
        interrupted sweep (complete runs are skipped, interrupted ones resumed).
    scheduler
        Address of an existing Dask scheduler (``tcp://HOST:PORT``); its workers need
        scarlet installed and must see ``out_dir`` and the input files at the same
        paths. ``None`` starts a LocalCluster.
    n_workers
        Worker processes of the LocalCluster (default: one per core).
    progress
        Show a progress bar over runs (on stderr).
    plots
        Write the summary plots at the end.
    cache_root
        Preprocessing cache root passed to every build (``None``: the default cache).
    overwrite
        Start over: remove the runs, results and plan of an earlier sweep in ``out_dir``
        first (by default they are resumed).

    Returns
    -------
    list of dict
        One row per run, in sweep order, as in ``results.csv``: ``run``, ``folder``,
        ``set``, ``label``, ``repetition``, ``seed``, the swept keys, ``status``,
        ``run_time_s``, the metrics and ``error``.

    Raises
    ------
    ConfigError
        If the sweep file is invalid, or every parameter set is.
    ScarletError
        If ``out_dir`` holds runs made with other settings, or another sweep is running
        in it, or the scheduler cannot be reached.
    """
    check_workers(scheduler, n_workers)
    spec = sweep if isinstance(sweep, SweepSpec) else load_sweep(sweep)
    out = Path(out_dir).resolve()
    if out.exists() and not out.is_dir():
        raise ScarletError(f"--out {out}: exists and is not a folder")
    runs = spec.runs()
    invalid = spec.validate()
    if len(invalid) == len(spec.sets):
        first = spec.sets[0]
        raise ConfigError(
            f"{spec.source or 'sweep'}: every parameter set is invalid; the first "
            f"({first.describe(spec.keys, spec.keys)}): {invalid[first.index]}"
        )
    with folder_lock(out):
        if overwrite:
            _remove_earlier_sweep(out)
        atomic.write_json(out / PLAN_NAME, _plan_document(spec, runs, invalid))
        rows: dict[str, dict[str, Any]] = {}
        planned = []
        for run in runs:
            if run.set_index in invalid:
                outcome = {"status": "failed", "error": invalid[run.set_index]}
                rows[run.name] = _row(_base_row(spec, run), outcome)
                continue
            folder = out / RUNS_DIR / run.name
            damage = discard_damaged(folder)
            if damage:
                warnings.warn(f"{damage}; building {run.name} again", ScarletWarning, 1)
            record = _record(spec, run)
            planned.append((run, folder, record, check_folder(folder, record)))
        pending: list[tuple[RunPlan, dict[str, Any]]] = []
        found_complete = []
        for run, folder, record, fresh in planned:  # every folder checked: now write
            if fresh:
                write_checked_json(folder / RUN_RECORD, record)
            task = {
                "folder": str(folder),
                "document": record["document"],
                "base_dir": record["base_dir"],
                "cache_root": str(cache_root) if isinstance(cache_root, Path) else cache_root,
            }
            if is_complete(folder):
                found_complete.append(run)
                rows[run.name] = _row(_base_row(spec, run), execute_run(task))
            else:
                pending.append((run, task))
        if progress:
            where = scheduler or f"{n_workers or os.cpu_count() or 1} local worker processes"
            print(
                f"sweep of {len(runs)} runs ({len(spec.sets)} parameter sets × "
                f"{spec.repetitions} repetitions): {len(found_complete)} complete, "
                f"{len(invalid) * spec.repetitions} invalid, {len(pending)} to run on {where}",
                file=sys.stderr,
            )

        damage = check_results(out / RESULTS_NAME, spec, rows)
        if damage:
            warnings.warn(f"{damage}; rewriting it from the run folders", ScarletWarning, 1)

        def save() -> None:
            write_results(out / RESULTS_NAME, spec, [rows[r.name] for r in runs if r.name in rows])

        save()
        try:
            if pending:
                _execute(spec, pending, len(runs), rows, scheduler, n_workers, progress, save)
        finally:
            save()
        table = [rows[r.name] for r in runs]
        if plots:
            write_plots(out, spec, table)
        return table


def _record(spec: SweepSpec, run: RunPlan) -> dict[str, Any]:
    """The ``run.json`` record of a run (what it is; its run time is added later)."""
    parameter_set = spec.sets[run.set_index]
    return {
        "run": run.name,
        "set": run.set_index,
        "label": parameter_set.label,
        "repetition": run.repetition,
        "parameters": dict(parameter_set.values),
        "seed": run.seed,
        "base_dir": str(spec.base_dir),
        "document": spec.document(run.set_index, run.seed),
    }


def _remove_earlier_sweep(out: Path) -> None:
    """Delete what an earlier sweep wrote into ``out`` (runs, results, plan, plots)."""
    shutil.rmtree(out / RUNS_DIR, ignore_errors=True)
    for name in (RESULTS_NAME, PLAN_NAME):
        (out / name).unlink(missing_ok=True)
    for plot in out.glob("porosity_vs_*.png"):
        plot.unlink()


def _execute(
    spec: SweepSpec,
    pending: list[tuple[RunPlan, dict[str, Any]]],
    total: int,
    rows: dict[str, dict[str, Any]],
    scheduler: str | None,
    n_workers: int | None,
    progress: bool,
    on_result: Callable[[], None],
) -> None:
    """Run the pending runs on :func:`~scarlet.runtime.parallel.run_tasks`; collect their rows.

    ``on_result`` (which rewrites results.csv) is called as runs finish, at most every
    :data:`SAVE_SECONDS`; the caller writes the table once more at the end.
    """
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=total - len(pending), unit="run", desc="runs",
                   file=sys.stderr, dynamic_ncols=True)  # fmt: skip
    failed = 0
    saved = time.monotonic()

    def finished(index: int, outcome: dict[str, Any]) -> None:
        nonlocal failed, saved
        run = pending[index][0]
        rows[run.name] = _row(_base_row(spec, run), outcome)
        failed += outcome["status"] != "ok"
        if time.monotonic() - saved >= SAVE_SECONDS:
            on_result()
            saved = time.monotonic()
        if bar is not None:
            bar.set_postfix_str(f"{failed} failed", refresh=False)
            bar.update(1)

    def lost(index: int, exc: BaseException) -> dict[str, Any]:
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}

    try:
        run_tasks(
            execute_run,
            [task for _, task in pending],
            scheduler=scheduler,
            n_workers=n_workers,
            on_result=finished,
            on_lost=lost,
            label="run",
        )
    finally:
        if bar is not None:
            bar.close()


# ---------------------------------------------------------------------------- command
def configure_sweep_parser(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``scarlet sweep`` to ``p``."""
    p.add_argument("sweep", type=Path, help="sweep file (TOML): base config, grid/runs, seeds")
    p.add_argument("--out", type=Path, required=True, help="output folder of the sweep")
    add_runner_flags(p)
    add_overwrite_flag(p, "delete the runs and results of an earlier sweep in --out")
    p.add_argument("--no-plots", action="store_true", help="skip the summary plots")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run ``scarlet sweep``; exit status 0 if every run succeeded, 1 if some failed."""
    try:
        rows = run_sweep(
            args.sweep,
            args.out,
            scheduler=args.scheduler,
            n_workers=args.workers,
            progress=not args.no_progress,
            plots=not args.no_plots,
            overwrite=args.overwrite,
        )
    except KeyboardInterrupt:
        print(
            f"scarlet: sweep interrupted; {args.out / RESULTS_NAME} holds the runs finished "
            "so far; run the same command again to continue",
            file=sys.stderr,
        )
        return 130
    failed = [row for row in rows if row["status"] != "ok"]
    print(f"sweep of {len(rows)} runs: {len(rows) - len(failed)} ok, {len(failed)} failed")
    for row in failed:
        print(f"  {row['run']} failed: {row['error']}")
    print(f"results in {args.out / RESULTS_NAME}")
    return 1 if failed else 0
