"""Where the tests' files are: the checkout, its shipped examples and the test data.

Every file a test reads is in the repository: the shipped examples (``examples/``, whose
``shapes/`` hold the L-shape and the scanned particle of SCARLET-1.0, BSD-2 licence in
``LICENSE-SCARLET.txt``) and ``tests/data`` (the study's level-2 Menger sponge, saved
aggregates, an old output folder, a print fragment).
"""

from __future__ import annotations

from pathlib import Path

#: The repository checkout.
ROOT = Path(__file__).resolve().parents[2]
#: The shipped examples (configs, ``shapes/``, ``data/``, ``sweeps/``, ``fits/``).
EXAMPLES = ROOT / "examples"
#: The example shapes of SCARLET-1.0.
SHAPES = EXAMPLES / "shapes"
#: The tests' own data files.
TEST_DATA = ROOT / "tests" / "data"
