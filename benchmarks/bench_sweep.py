"""Sweep benchmark (not a test): run `python benchmarks/bench_sweep.py`.

Runs the same 16-run sweep (4 parameter sets × 4 repetitions of a 400-particle sphere
backend build) on an embedded LocalCluster with 1 and with 2 worker processes, and
prints both wall times and their ratio. The wall time is what a user waits for: cluster
start-up, every build, results.csv and the summary plots. The preprocessing cache is
filled before timing, so both runs do the same work.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from figures import Figures

from scarlet.sweep.driver import run_sweep

BUILD = """
[core]
shape = "sphere"
subdivisions = 3
size = 10.0

[[coating]]
shape = "ellipsoid"
axes = [3.0, 2.0, 1.5]
subdivisions = 3

[sizes]
values = [2.0, 2.5, 3.0, 3.5]
replicate = {replicate}

[placement]
cone_aperture_deg = 20.0
seed = 1

[output]
pictures = false

[spheres]
n_spheres = 60
"""

SWEEP = """
base = "build.toml"
repetitions = 4
seed = 3

[grid]
"placement.n_rays" = [1, 5]
"sizes.order" = ["random", "sequential"]
"""


def timed_sweep(sweep: Path, out: Path, workers: int) -> float:
    start = time.perf_counter()
    rows = run_sweep(sweep, out, n_workers=workers)
    elapsed = time.perf_counter() - start
    failed = [row for row in rows if row["status"] != "ok"]
    if failed:
        raise SystemExit(f"{len(failed)} runs failed, e.g. {failed[0]['error']}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--replicate", type=int, default=100, help="size table repeats (4 sizes each; 100 → 400)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        os.environ["SCARLET_CACHE_DIR"] = str(folder / "cache")
        (folder / "build.toml").write_text(BUILD.format(replicate=args.replicate), "utf-8")
        sweep = folder / "sweep.toml"
        sweep.write_text(SWEEP, encoding="utf-8")
        warm = folder / "warm.toml"  # one run fills the cache of packed shapes
        warm.write_text('base = "build.toml"\n', encoding="utf-8")
        run_sweep(warm, folder / "warm", n_workers=1, plots=False)

        one = timed_sweep(sweep, folder / "one", 1)
        two = timed_sweep(sweep, folder / "two", 2)
    print(f"16-run sweep, {4 * args.replicate} particles per run, {os.cpu_count()} cores")
    print(f"  1 worker : {one:7.1f} s")
    print(f"  2 workers: {two:7.1f} s")
    print(f"  speed-up : {one / two:7.2f}x")
    figures = Figures(__file__)
    figures.update(one_worker_s=one, two_workers_s=two, speed_up=one / two)
    figures.save()


if __name__ == "__main__":
    main()
