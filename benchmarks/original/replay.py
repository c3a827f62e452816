"""Replay original runs' placements through our search: ``python replay.py DUMP...``.

For each harness dump (Fig16/Fig17 scripts, loose or tight), prints how far from the
original's each particle lands when our search (stepping as coded, sphere reference
points) is given its inputs read back from the dump
(:func:`scarlet_validation.original_replay.replay_misses`).
"""

from __future__ import annotations

import sys

from scarlet.errors import ScarletError
from scarlet_validation.original_code import read_dump
from scarlet_validation.original_replay import replay_misses


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring)."""
    paths = sys.argv[1:] if argv is None else argv
    if not paths:
        print("usage: python replay.py DUMP.mat [DUMP.mat ...]", file=sys.stderr)
        return 2
    for path in paths:
        try:
            misses = replay_misses(read_dump(path))
        except ScarletError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        far = int((misses > 1e-6).sum())
        worst = misses.max()
        print(f"{path}: {len(misses)} particles, largest miss {worst:.2e}, {far} beyond 1e-6")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
