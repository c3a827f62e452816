"""Pictures benchmark (not a test): ``python benchmarks/bench_pictures.py [--repeat N]``.

Times the pictures phase of the demo build (``scarlet build --demo``: 250 particles,
``aggregate.png`` with two 700-pixel views and ``porosity.png``), with numba and without
(``SCARLET_NO_JIT=1``). Each repetition runs in a fresh process that grows the demo
aggregate, then writes the pictures, so that the phase pays for importing matplotlib as
a build does. Reports the phase's CPU time (less sensitive than the wall time to a
shared machine's load) and wall time, median and least over the repetitions, and the
ratio of its CPU time to the growth's (preprocessing, cached after the first run, and
placement) in the same process: the issue's "pictures 5.2 s of 6.9 s, placement 1.2 s"
was a ratio of 4.3. The load average is printed beside them. Writes
``bench_pictures.json`` beside this script.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _child(out: Path) -> None:
    """Grow the demo, write its pictures; print the CPU and wall seconds as JSON."""
    from scarlet.config.build_config import load_config
    from scarlet.growth.driver import grow
    from scarlet.output.writing import write_pictures

    started = time.process_time()
    result = grow(load_config(None, {}, None))
    growth = time.process_time() - started
    cpu, wall = time.process_time(), time.perf_counter()
    write_pictures(result, out)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    print(json.dumps({"pictures_cpu": cpu, "pictures_wall": wall, "growth_cpu": growth}))


def _run(no_jit: bool) -> dict[str, float]:
    env = dict(os.environ)
    env.pop("SCARLET_NO_JIT", None)
    if no_jit:
        env["SCARLET_NO_JIT"] = "1"
    with tempfile.TemporaryDirectory() as out:
        done = subprocess.run(
            [sys.executable, __file__, "--child", out],
            env=env,
            check=True,
            capture_output=True,
            text=True,
        )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="fresh processes per case")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(args.child)
        return
    report = {}
    for name, no_jit in (("numba", False), ("no numba", True)):
        runs = [_run(no_jit) for _ in range(args.repeat)]
        cpu = [r["pictures_cpu"] for r in runs]
        ratio = [r["pictures_cpu"] / r["growth_cpu"] for r in runs]
        report[name] = {
            "pictures_cpu_median_s": statistics.median(cpu),
            "pictures_cpu_min_s": min(cpu),
            "pictures_wall_median_s": statistics.median(r["pictures_wall"] for r in runs),
            "pictures_over_growth_cpu": statistics.median(ratio),
            "load_average_1min": os.getloadavg()[0],
            "runs": runs,
        }
        print(
            f"{name:9s} pictures CPU median {statistics.median(cpu):.2f} s "
            f"(least {min(cpu):.2f} s), wall median "
            f"{report[name]['pictures_wall_median_s']:.2f} s; "
            f"pictures / growth CPU {statistics.median(ratio):.2f}; "
            f"load {os.getloadavg()[0]:.1f}"
        )
    (HERE / "bench_pictures.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
