"""A command pays only for what it uses: which libraries each command loads, the CLI's
import time as a ratio to a bare Python start, and the summary's total as the process's
wall time.
"""

from __future__ import annotations

import json
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.support.paths import EXAMPLES

#: Libraries that cost a large part of a second each to import.
HEAVY = (
    "trimesh", "scipy", "scipy.stats", "numba", "matplotlib", "fcl", "manifold3d", "coacd", "dask"
)  # fmt: skip

#: Runs ``scarlet`` in this process (as the console script does) and prints, as JSON, the
#: heavy libraries it imported.
_PROBE = """
import json, sys
from scarlet.cli.main import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
heavy = {heavy!r}
print(json.dumps(sorted(m for m in heavy if m in sys.modules)))
"""


def _heavy_imports(*args: str) -> list[str]:
    run = subprocess.run(
        [sys.executable, "-c", _PROBE.format(heavy=HEAVY), *args],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "args",
    [
        ("--help",),
        ("--version",),
        ("config", str(EXAMPLES / "27Sk21_loose.toml")),
        ("config", str(EXAMPLES / "L_shape_exact.toml")),
        ("config", "--help"),
        ("build", "--help"),
        ("sweep", "--help"),
    ],
    ids=lambda args: " ".join(Path(a).name for a in args),
)
def test_commands_that_draw_and_grow_nothing_load_no_geometry_library(args) -> None:
    assert _heavy_imports(*args) == []


def test_a_build_without_pictures_loads_neither_matplotlib_nor_numba(tmp_path) -> None:
    # A small loose build: one candidate per particle, so no batched kernel runs, and
    # the hull tracker stays on numpy below its threshold.
    loaded = _heavy_imports(
        "build", str(EXAMPLES / "27Sk21_loose.toml"), "--out", str(tmp_path / "out"),
        "--no-progress", "--set", "output.pictures=false", "--set", "sizes.replicate=1",
    )  # fmt: skip
    assert "matplotlib" not in loaded and "numba" not in loaded
    assert "scipy.stats" not in loaded  # no fractal fit: too few collisions outweigh the core
    assert "trimesh" in loaded  # it did build (the shapes are meshes)


def test_a_build_with_pictures_loads_no_matplotlib(tmp_path) -> None:
    # Its pictures (aggregate.png, porosity.png) are drawn with Pillow.
    out = tmp_path / "out"
    loaded = _heavy_imports(
        "build", str(EXAMPLES / "27Sk21_loose.toml"), "--out", str(out),
        "--no-progress", "--set", "sizes.replicate=1", "--set", "output.stl=false",
    )  # fmt: skip
    assert "matplotlib" not in loaded
    assert (out / "aggregate.png").stat().st_size > 0 and (out / "porosity.png").stat().st_size > 0


def _cpu_seconds(command: list[str], repeats: int = 5) -> float:
    """Least CPU time (user + system) of ``command`` over ``repeats`` runs: CPU time,
    unlike wall time, hardly changes when other processes load the machine.
    """
    best = float("inf")
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(command, capture_output=True, check=True, timeout=120)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        best = min(best, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return best


def test_the_cli_imports_in_a_few_bare_python_starts() -> None:
    bare = _cpu_seconds([sys.executable, "-c", "pass"])
    cli = _cpu_seconds([sys.executable, "-c", "import scarlet.cli.main"])
    help_ = _cpu_seconds([sys.executable, "-m", "scarlet", "--help"])
    # Measured: 3-4 bare starts (plain install: bare 0.011 s, the CLI 0.035 s, --help
    # 0.045 s); importing numpy alone is 15, trimesh alone 90.
    assert cli < 8 * bare, (cli, bare)
    assert help_ < 8 * bare, (help_, bare)


def test_the_summary_total_is_the_process_wall_time(tmp_path) -> None:
    started = time.monotonic()
    run = subprocess.run(
        [sys.executable, "-m", "scarlet", "build", "--demo", "--out", str(tmp_path / "o"),
         "--no-progress", "--set", "output.pictures=false", "--set", "sizes.replicate=1"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    waited = time.monotonic() - started
    assert run.returncode == 0, run.stderr
    line = re.search(r"time\s+([\d.]+) s in all: start-up ([\d.]+) s, (.*) \(", run.stdout)
    assert line, run.stdout
    total, start_up = float(line[1]), float(line[2])
    phases = [float(s) for s in re.findall(r"([\d.]+) s", line[3])]
    # The phases and the start-up add up to the total (each printed to 0.1 s) ...
    assert abs(start_up + sum(phases) - total) <= 0.05 * (len(phases) + 2)
    # ... the start-up (interpreter, imports, config) is a real share of it ...
    assert start_up > 0.0
    # ... and the total is what the caller waited for, bar the exit (to the 0.1 s shown).
    assert total <= waited + 0.05
    assert total >= 0.7 * waited - 0.2, (total, waited)
