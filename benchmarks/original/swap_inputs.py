"""Which of the original's inputs carries its difference from ours: ``python swap_inputs.py``.

``python swap_inputs.py --dumps DIR [DIR ...] --ours DIR [--json FILE]``

Pairs the original's runs (harness dumps of Fig16's or Fig17's script, by seed) with our
builds of the same case under the preset (``seed*/`` folders of ``harness.py --ours``,
by seed), reads each run's inputs back — rays, orientations, sizes
(:mod:`scarlet_validation.original_replay`) — and grows every mix of the two runs'
inputs from scratch with the search as coded: 2³ aggregates per pair, from all the
original's inputs (``OOO``: its own aggregate again) to all ours (``UUU``: ours again).
It prints the mean envelope (hull of the spheres) of each mix, and for each input the
paired effect of taking it from the original: the change in V_ext, averaged over the
other two inputs' four mixes, mean ± standard error over the pairs.
"""

from __future__ import annotations

import argparse
import itertools
import math
import re
import sys
from pathlib import Path

import numpy as np

from scarlet.errors import ScarletError
from scarlet.files import atomic
from scarlet_spheres.sampled_envelope import sphere_hull_volume
from scarlet_validation.original_code import read_dump
from scarlet_validation.original_replay import (
    PARTICLE_INPUTS,
    RunInputs,
    build_inputs,
    dump_inputs,
    grow_from_inputs,
)

#: The mixes, as one letter per input of PARTICLE_INPUTS: O the original's, U ours.
MIXES = tuple("".join(letters) for letters in itertools.product("OU", repeat=len(PARTICLE_INPUTS)))


def seed_of(path: Path) -> int:
    """The seed in a dump's or build folder's name (``…seed12.mat``, ``seed12``)."""
    found = re.search(r"seed(\d+)", path.name)
    if found is None:
        raise ScarletError(f"{path}: no seed in its name")
    return int(found.group(1))


def mix(original: RunInputs, ours: RunInputs, letters: str) -> RunInputs:
    """The original's inputs with those marked ``U`` taken from ours."""
    return original.mixed(
        ours, [name for name, letter in zip(PARTICLE_INPUTS, letters, strict=True) if letter == "U"]
    )


def measure(pairs: list[tuple[Path, Path]]) -> dict[str, list[float]]:
    """V_ext of every mix for every pair (dump, build)."""
    volumes: dict[str, list[float]] = {letters: [] for letters in MIXES}
    for dump, build in pairs:
        original, ours = dump_inputs(read_dump(dump)), build_inputs(build)
        for letters in MIXES:
            centres, radii = grow_from_inputs(mix(original, ours, letters))
            volumes[letters].append(sphere_hull_volume(centres, radii))
        row = ", ".join(f"{k} {v[-1]:.4g}" for k, v in volumes.items())
        print(f"{dump.name} + {build.name}: {row}", flush=True)
    return volumes


def effects(volumes: dict[str, list[float]]) -> dict[str, tuple[float, float]]:
    """Per input: mean ± standard error over pairs of V_ext(original's) − V_ext(ours)."""
    out = {}
    for position, name in enumerate(PARTICLE_INPUTS):
        differences = []
        for letters in MIXES:
            if letters[position] == "O":
                other = letters[:position] + "U" + letters[position + 1 :]
                differences.append(np.subtract(volumes[letters], volumes[other]))
        paired = np.mean(differences, axis=0)
        out[name] = (float(paired.mean()), float(paired.std(ddof=1) / math.sqrt(len(paired))))
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dumps", type=Path, nargs="+", required=True,
                        help="harness dumps or folders of them")  # fmt: skip
    parser.add_argument("--ours", type=Path, required=True, help="folder of our seed*/ builds")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)
    try:
        dumps = sorted(
            (f for d in args.dumps for f in (sorted(d.glob("*.mat")) if d.is_dir() else [d])),
            key=seed_of,
        )
        builds = sorted((d for d in args.ours.glob("seed*") if d.is_dir()), key=seed_of)
        pairs = list(zip(dumps, builds, strict=False))
        if len(pairs) < 2:
            raise ScarletError("need at least two dumps and two of our builds to pair")
        volumes = measure(pairs)
    except ScarletError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"\n{len(pairs)} pairs; V_ext (hull of the spheres), mean ± s.e., by the source of")
    print(f"the {', '.join(PARTICLE_INPUTS)} (O: the original's, U: ours):")
    for letters, values in volumes.items():
        spread = np.std(values, ddof=1) / math.sqrt(len(values))
        print(f"  {letters}: {np.mean(values):.4g} ± {spread:.2g}")
    found = effects(volumes)
    print("Taking one input from the original (paired, averaged over the other two):")
    for name, (mean, error) in found.items():
        print(f"  {name}: V_ext {mean:+.3g} ± {error:.2g}")
    if args.json is not None:
        atomic.write_json(
            args.json,
            {
                "pairs": [[str(d), str(b)] for d, b in pairs],
                "v_ext": volumes,
                "effects": {k: {"mean": m, "se": e} for k, (m, e) in found.items()},
            },
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
