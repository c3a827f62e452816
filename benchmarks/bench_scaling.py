"""Scaling benchmark (not a test): run `nice python benchmarks/bench_scaling.py [--quick]`.

Grows 27Sk21 aggregates (``examples/27Sk21_loose.toml`` and ``27Sk21_tight.toml``) of N
particles with each backend, every build in its own subprocess, and records per build:

* placement time per particle (the placement loop alone, preprocessing cached first),
  as CPU time of the build process (which a machine shared with other jobs disturbs far
  less than wall time) and as wall time;
* export time (the backend's ``aggregate.stl`` and friends) and the output sizes;
* peak resident memory after placement and after the export (``ru_maxrss`` of the build
  process).

The N particles are the first N of the measured 27Sk21 size table (all classes, no cut)
replicated as often as needed, shuffled with a fixed seed: a fixed-count size list with
the real distribution. Each child runs under an address-space limit (``--memory-gb``),
so a phase that does not fit fails that build, not the machine. The figures go to a
JSON file and a log–log plot (time and memory against N) beside it; the flatness of the
per-particle cost is reported as the ratio of the largest N's time per particle to the
smallest N's, both measured in this run.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TABLE = EXAMPLES / "data" / "27Sk21_coating_counts.csv"


def size_list(n: int) -> list[float]:
    """The first ``n`` sizes of the replicated 27Sk21 table, shuffled with seed 0."""
    with TABLE.open(newline="") as handle:
        rows = list(csv.reader(handle))[1:]
    sizes = np.repeat([float(r[0]) for r in rows], [int(r[1]) for r in rows])
    sizes = np.tile(sizes, math.ceil(n / len(sizes)))
    return [float(s) for s in np.random.default_rng(0).permutation(sizes)[:n]]


def build_document(setup: str, backend: str, n: int, export: bool) -> dict[str, Any]:
    """The build config of one benchmark point."""
    from scarlet.config.build_config import apply_overrides, read_document

    doc = read_document(EXAMPLES / f"27Sk21_{setup}.toml")
    doc["sizes"] = {"values": size_list(n), "kind": "equivalent_diameter", "order": "random"}
    return apply_overrides(
        doc,
        {
            "placement.backend": backend,
            "output.pictures": False,
            "output.stl": export,
            "output.checkpoint_seconds": 1e9,
        },
    )


def peak_rss_mb() -> float:
    """Peak resident set of this process so far, MB (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(doc_path: Path, out_dir: Path) -> None:
    """One build: placement, then the export; print the figures as JSON."""
    from scarlet.config.build_config import BuildConfig
    from scarlet.growth.driver import Grower

    doc = json.loads(doc_path.read_text())
    config = BuildConfig.from_dict(doc, EXAMPLES)
    grower = Grower(config)  # preprocessing (cached by the parent's warm-up)
    rss_ready = peak_rss_mb()
    started, cpu = time.perf_counter(), time.process_time()
    result = grower.run()
    placement_cpu_s = time.process_time() - cpu
    placement_s = time.perf_counter() - started
    n = max(result.metrics["n_particles"], 1)
    figures: dict[str, Any] = {
        "n_particles": result.metrics["n_particles"],
        "porosity": result.metrics["porosity"],
        "placement_s": placement_s,
        "placement_per_particle_ms": 1e3 * placement_s / n,
        "placement_cpu_s": placement_cpu_s,
        "placement_cpu_per_particle_ms": 1e3 * placement_cpu_s / n,
        "rss_before_placement_mb": rss_ready,
        "rss_placement_mb": peak_rss_mb(),
    }
    print(json.dumps(figures), flush=True)  # kept if the export dies
    if config.output.stl:
        out_dir.mkdir(parents=True, exist_ok=True)
        started = time.perf_counter()
        facts = result.backend.export(result.aggregate, result.bodies, out_dir)
        figures["export_s"] = time.perf_counter() - started
        figures["rss_export_mb"] = peak_rss_mb()
        figures["output_mb"] = {p.name: p.stat().st_size / 1e6 for p in out_dir.iterdir()}
        figures["export_facts"] = {k: v for k, v in facts.items() if isinstance(v, int | float)}
    print(json.dumps(figures), flush=True)


def run_point(
    setup: str, backend: str, n: int, export: bool, work: Path, memory_gb: float
) -> dict[str, Any]:
    """Run one build in a subprocess under an address-space limit."""
    name = f"{setup}-{backend}-{n}"
    doc_path = work / f"{name}.json"
    doc_path.write_text(json.dumps(build_document(setup, backend, n, export)))
    limit = int(memory_gb * 2**30)

    def limit_memory() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    started = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, __file__, "--child", str(doc_path), str(work / name)],
        capture_output=True,
        text=True,
        preexec_fn=limit_memory,
    )
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    point: dict[str, Any] = json.loads(lines[-1]) if lines else {}
    point.update(setup=setup, backend=backend, n=n, wall_s=time.perf_counter() - started)
    if proc.returncode != 0:
        point["error"] = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
    return point


def warm_up(setups: list[str], backends: list[str]) -> None:
    """Preprocess every shape once (fills the cache), so no build times it."""
    from scarlet.config.build_config import BuildConfig
    from scarlet.growth.driver import Grower

    for setup in setups:
        for backend in backends:
            Grower(BuildConfig.from_dict(build_document(setup, backend, 600, False), EXAMPLES))


def flatness(points: list[dict[str, Any]]) -> dict[str, float]:
    """CPU time per particle at the largest N over that at the smallest N, per series.

    Wall time stands in for points recorded without CPU time.
    """
    out = {}
    for key in sorted({(p["setup"], p["backend"]) for p in points}):
        series = sorted(
            (p for p in points if (p["setup"], p["backend"]) == key and "placement_s" in p),
            key=lambda p: p["n"],
        )
        if len(series) >= 2:
            ratio = _per_particle(series[-1]) / _per_particle(series[0])
            out[f"{key[0]}/{key[1]} N={series[-1]['n']} vs N={series[0]['n']}"] = ratio
    return out


def _per_particle(point: dict[str, Any]) -> float:
    """Placement milliseconds per particle: CPU time if recorded, else wall time."""
    return point.get("placement_cpu_per_particle_ms", point["placement_per_particle_ms"])


def plot(points: list[dict[str, Any]], path: Path) -> None:
    """Log–log plot: time per particle, export time and peak memory against N."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for key in sorted({(p["setup"], p["backend"]) for p in points}):
        series = sorted(
            (p for p in points if (p["setup"], p["backend"]) == key), key=lambda p: p["n"]
        )
        label = f"{key[1]}, {key[0]}"
        panels = (
            (axes[0], "placement_cpu_per_particle_ms", "o-", f"{label}: CPU"),
            (axes[0], "placement_per_particle_ms", "s--", f"{label}: wall"),
            (axes[1], "export_s", "o-", label),
            (axes[2], "rss_placement_mb", "o-", f"{label}: placement"),
            (axes[2], "rss_export_mb", "s--", f"{label}: with export"),
        )
        for ax, field, style, name in panels:
            have = [p for p in series if field in p]
            if have:
                ax.loglog([p["n"] for p in have], [p[field] for p in have], style, label=name)
    titles = ("placement time per particle (ms)", "export time (s)", "peak resident memory (MB)")
    for ax, title in zip(axes, titles, strict=True):
        ax.set_xlabel("N particles")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    axes[2].legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def parse_counts(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x.strip()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 100, 500 loose, 100 tight")
    parser.add_argument("--loose", type=parse_counts, default=[100, 500, 1000, 2000, 5000])
    parser.add_argument("--tight", type=parse_counts, default=[100, 500, 1000])
    parser.add_argument("--backends", default="spheres,exact")
    parser.add_argument(
        "--export-max",
        type=int,
        default=100_000,
        help="skip the export above this N (e.g. the exact union before bounded unions)",
    )
    parser.add_argument(
        "--memory-gb", type=float, default=6.0, help="address-space limit per build"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "scaling.json")
    parser.add_argument("--work", type=Path, default=Path("bench-scaling-work"))
    parser.add_argument(
        "--merge", nargs="+", type=Path, help="combine the JSON files of earlier runs into --out"
    )
    parser.add_argument("--child", nargs=2, type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    if args.merge:
        points = [p for path in args.merge for p in json.loads(path.read_text())["points"]]
        report_to(points, args.out)
        return
    if args.quick:
        args.loose, args.tight = [100, 500], [100]
    backends = args.backends.split(",")
    args.work.mkdir(parents=True, exist_ok=True)
    setups = [s for s, counts in (("loose", args.loose), ("tight", args.tight)) if counts]
    warm_up(setups, backends)
    points = []
    for setup, counts in (("loose", args.loose), ("tight", args.tight)):
        for backend in backends:
            for n in counts:
                point = run_point(
                    setup, backend, n, n <= args.export_max, args.work, args.memory_gb
                )
                points.append(point)
                shown = {k: v for k, v in point.items() if k not in ("export_facts", "output_mb")}
                print(json.dumps(shown), flush=True)
                args.out.write_text(json.dumps({"points": points}, indent=1))
    report_to(points, args.out)


def report_to(points: list[dict[str, Any]], out: Path) -> None:
    """Write the JSON report and its plot; print the flatness ratios."""
    report = {"points": points, "flatness": flatness(points)}
    out.write_text(json.dumps(report, indent=1))
    plot(points, out.with_suffix(".png"))
    for name, ratio in report["flatness"].items():
        print(f"time per particle, {name}: {ratio:.2f}x")
    print(f"figures in {out} and {out.with_suffix('.png')}")


if __name__ == "__main__":
    main()
