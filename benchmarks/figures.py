"""The figures of one benchmark run, written to a JSON file beside the printout.

``figures = Figures(__file__)``; ``figures["ratio"] = 1.9`` as each figure is printed;
``figures.save()`` at the end writes ``benchmarks/<script>.json`` (atomically) with the
figures, the date and the machine's core count, and prints where it went.
"""

from __future__ import annotations

import datetime
import os
import platform
from pathlib import Path
from typing import Any

from scarlet import __version__
from scarlet.files import atomic


class Figures(dict[str, Any]):
    """Named figures of one benchmark run (a dict) and where they are saved."""

    def __init__(self, script: str) -> None:
        super().__init__()
        self.path = Path(script).with_suffix(".json")

    def save(self) -> Path:
        """Write the figures next to the script; return the file."""
        atomic.write_json(
            self.path,
            {
                "benchmark": self.path.stem,
                "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                "scarlet": __version__,
                "machine": {"cores": os.cpu_count(), "python": platform.python_version()},
                "figures": dict(self),
            },
        )
        print(f"figures in {self.path}")
        return self.path
