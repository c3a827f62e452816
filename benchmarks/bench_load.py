"""Load benchmark (not a test): run `nice python benchmarks/bench_load.py`.

A sweep of 1,000 small builds (a sphere core and 8 spheres, the sphere backend) on the
embedded LocalCluster (2 worker processes) and through an external `dask scheduler` with
two `dask worker` processes. While each runs, the resident memory (RSS) of the
scheduler and of every worker (with their child processes) is sampled twice a second;
printed are the wall time, the runs per second and, per role, the peak RSS and the
median RSS while 10-30 % and while 70-90 % of the runs were finishing: their ratio is
the memory growth (1.0 = flat). On the embedded cluster the scheduler lives in the sweep's own
process, so its figure includes the client. Every run must end in results.csv exactly
once, ok.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import psutil
from figures import Figures

from scarlet.files.toml_write import dumps
from scarlet.sweep.driver import run_sweep

BUILD = {
    "core": {"shape": "sphere", "subdivisions": 2, "size": 10.0},
    "coating": [{"shape": "sphere", "subdivisions": 2}],
    "sizes": {"values": [3.0, 4.0], "replicate": 4},
    "output": {"pictures": False, "stl": False},
    "spheres": {"n_spheres": 1},
}


def tree_rss(process: psutil.Process) -> int:
    """RSS of a process and all its children, in bytes (0 once it is gone)."""
    total = 0
    try:
        for member in [process, *process.children(recursive=True)]:
            total += member.memory_info().rss
    except psutil.Error:
        pass
    return total


class Sampler(threading.Thread):
    """Samples memory and progress every ``interval`` s until stopped.

    ``roles()`` gives role -> processes (the largest one's RSS counts); the progress is
    the number of runs finished in ``out``.
    """

    def __init__(
        self, roles: Callable[[], dict[str, list[psutil.Process]]], out: Path, interval=0.5
    ):
        super().__init__(daemon=True)
        self.roles, self.out, self.interval = roles, out, interval
        self.samples: list[tuple[int, dict[str, int]]] = []
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(self.interval):
            found = self.roles()
            sizes = {role: max((tree_rss(p) for p in procs), default=0)
                     for role, procs in found.items()}  # fmt: skip
            self.samples.append((len(list(self.out.glob("runs/*/metrics.json"))), sizes))

    def summary(self, runs: int) -> dict[str, dict[str, float]]:
        """Per role: peak RSS and the median RSS at 10-30 % and 70-90 % (MB), their ratio.

        The percentages are of the ``runs`` finished.
        """
        out = {}
        for role in self.samples[-1][1]:
            series = [(done, s[role]) for done, s in self.samples if s.get(role)]
            early = [v for done, v in series if 0.1 * runs <= done <= 0.3 * runs]
            late = [v for done, v in series if 0.7 * runs <= done <= 0.9 * runs]
            out[role] = {
                "peak_mb": max(v for _, v in series) / 1e6,
                "early_mb": float(np.median(early)) / 1e6,
                "late_mb": float(np.median(late)) / 1e6,
                "growth": float(np.median(late) / np.median(early)),
            }
        return out


def local_roles() -> dict[str, list[psutil.Process]]:
    me = psutil.Process()
    workers = [c for c in me.children() if any("spawn_main" in a for a in c.cmdline())]
    return {"scheduler+client": [me], "worker": workers}


def check(out: Path, runs: int) -> None:
    with (out / "results.csv").open(encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    names = [row["run"] for row in rows]
    if len(names) != runs or len(set(names)) != runs or any(r["status"] != "ok" for r in rows):
        raise SystemExit(f"{out}: {len(names)} rows, {len(set(names))} distinct, not all ok")


def timed(sweep: Path, out: Path, sampler: Sampler, **where) -> float:
    sampler.start()
    started = time.perf_counter()
    run_sweep(sweep, out, plots=False, **where)
    elapsed = time.perf_counter() - started
    sampler.stop.set()
    sampler.join()
    return elapsed


def external(folder: Path, n_workers: int) -> tuple[str, list[subprocess.Popen]]:
    """Start `dask scheduler` and ``n_workers`` `dask worker` processes."""
    log = (folder / "dask.log").open("w")

    def start(module: str, *argv: str) -> subprocess.Popen:
        command = [sys.executable, "-m", f"distributed.cli.{module}", *argv, "--no-dashboard"]
        return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)  # fmt: skip

    file = folder / "scheduler.json"
    procs = [start("dask_scheduler", "--host", "127.0.0.1", "--scheduler-file", str(file))]
    while not file.is_file() or not file.read_text():
        time.sleep(0.1)
    time.sleep(0.3)
    address = json.loads(file.read_text())["address"]
    procs += [start("dask_worker", address, "--nthreads", "1") for _ in range(n_workers)]
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(n_workers, timeout=120)
    return address, procs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000, help="builds in the sweep")
    args = parser.parse_args()
    figures = Figures(__file__)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        os.environ["SCARLET_CACHE_DIR"] = str(folder / "cache")
        (folder / "build.toml").write_text(dumps(BUILD), encoding="utf-8")
        sweep = folder / "sweep.toml"
        sweep.write_text(f'base = "build.toml"\nrepetitions = {args.runs}\nseed = 1\n')
        (folder / "warm.toml").write_text('base = "build.toml"\n', encoding="utf-8")
        run_sweep(folder / "warm.toml", folder / "warm", n_workers=1, plots=False)

        sampler = Sampler(local_roles, folder / "local")
        local = timed(sweep, folder / "local", sampler, n_workers=2)
        check(folder / "local", args.runs)
        figures["embedded"] = {"wall_s": local, "runs_per_s": args.runs / local,
                               **sampler.summary(args.runs)}  # fmt: skip

        address, procs = external(folder, 2)
        try:
            handles = [psutil.Process(p.pid) for p in procs]
            roles = {"scheduler": handles[:1], "worker": handles[1:]}
            sampler = Sampler(lambda: roles, folder / "external")
            remote = timed(sweep, folder / "external", sampler, scheduler=address)
            check(folder / "external", args.runs)
            figures["external"] = {"wall_s": remote, "runs_per_s": args.runs / remote,
                                   **sampler.summary(args.runs)}  # fmt: skip
        finally:
            for proc in procs:
                os.killpg(proc.pid, signal.SIGTERM)
            for proc in procs:
                proc.wait()
    figures["external_vs_embedded_wall"] = figures["external"]["wall_s"] / local
    print(f"sweep of {args.runs} builds ({os.cpu_count()} cores, 2 workers each):")
    for name in ("embedded", "external"):
        found = figures[name]
        print(f"  {name:9s}: {found['wall_s']:7.1f} s, {found['runs_per_s']:.1f} runs/s")
        for role, m in found.items():
            if isinstance(m, dict):
                print(f"    {role:17s} peak {m['peak_mb']:6.0f} MB; median {m['early_mb']:6.0f}"
                      f" MB at 10-30 % of the runs, {m['late_mb']:6.0f} MB at 70-90 %"
                      f" (x{m['growth']:.2f})")  # fmt: skip
    print(f"  external / embedded wall time: {figures['external_vs_embedded_wall']:.2f}")
    figures.save()


if __name__ == "__main__":
    main()
