"""What a validation run needs: its profile (quick or full), data folders and outputs."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from scarlet.errors import ScarletError
from validation.record_store import RecordStore
from validation.runs import RunRecord, RunSpec, print_progress, run_all

#: The repository checkout this package lives in (examples/ is next to validation/).
REPOSITORY = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Profile:
    """How much of each case family to run.

    The quick profile keeps the analytic cases whole and trims the statistical ones
    (fewer shapes, size ratios, particles and repetitions); the full profile is the
    study the report's conclusions rest on.
    """

    name: str
    realistic_n_spheres: int = 300
    analytic_seeds: tuple[int, ...] = (1, 2, 3)
    analytic_ratios: tuple[float, ...] = (1.0, 3.0, 10.0)
    convergence_shapes: tuple[str, ...] = ("sphere", "ellipsoid", "L-shape", "particle.stl")
    convergence_n_spheres: tuple[int, ...] = (1, 10, 30, 100, 300, 1000)
    convergence_particles: int = 30
    convergence_seeds: tuple[int, ...] = (1, 2, 3)
    fe_elongations: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
    fe_flatnesses: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
    fe_ratios: tuple[float, ...] = tuple(float(r) for r in range(1, 11))
    fe_repetitions: int = 5
    real_aggregates: tuple[str, ...] = ("27Sk21", "EJ15")
    real_setups: tuple[str, ...] = ("loose", "tight")
    real_orders: tuple[str, ...] = ("random", "sequential")
    real_shapes: tuple[str, ...] = ("ellipsoids", "spheres")
    real_repetitions: int = 5


FULL = Profile("full")

QUICK = Profile(
    "quick",
    convergence_shapes=("sphere", "ellipsoid", "L-shape"),
    convergence_n_spheres=(1, 10, 100, 1000),
    convergence_particles=6,
    convergence_seeds=(1,),
    fe_elongations=(0.25, 1.0),
    fe_flatnesses=(0.25, 1.0),
    fe_ratios=(1.0, 10.0),
    fe_repetitions=2,
    real_aggregates=("EJ15",),
    real_setups=("loose",),
    real_orders=("random",),
    real_shapes=("ellipsoids",),
    real_repetitions=2,
)


def shared_data_dir(explicit: str | Path | None = None) -> Path:
    """The folder with the shared STL shapes (``stl/``) and size tables (``gsd/``).

    ``explicit`` if given, else ``$SCARLET_DATA_DIR`` if set, else ``../shared/data``
    beside the checkout.

    Raises
    ------
    ScarletError
        If that folder has no ``stl/particle_pairs``.
    """
    if explicit is not None:
        candidate, origin = Path(explicit), "--data"
    elif os.environ.get("SCARLET_DATA_DIR"):
        candidate, origin = Path(os.environ["SCARLET_DATA_DIR"]), "$SCARLET_DATA_DIR"
    else:
        candidate, origin = REPOSITORY.parent / "shared" / "data", "the default"
    if not (candidate / "stl" / "particle_pairs").is_dir():
        raise ScarletError(
            f"{candidate} ({origin}) is not the shared data folder: it needs stl/ with the "
            "particle_pairs/ ellipsoids and gsd/; pass --data DIR or set SCARLET_DATA_DIR"
        )
    return candidate.resolve()


@dataclass
class Context:
    """State shared by the case families of one validation run.

    Attributes
    ----------
    out
        Report folder (figures are written here).
    profile
        Quick or full.
    data
        Shared data folder (see :func:`shared_data_dir`).
    workers
        Local worker processes for the builds (ignored with ``scheduler``).
    scheduler
        Address of a Dask scheduler to run the builds on, or ``None`` (local workers).
    store
        Finished builds of earlier runs into the same folder (reused), or ``None``.
    built
        Every build made so far, by section title (the invariants and envelope sections
        read them).
    """

    out: Path
    profile: Profile
    data: Path
    workers: int = 1
    store: RecordStore | None = None
    scheduler: str | None = None
    built: dict[str, list[RunRecord]] = field(default_factory=dict)

    @property
    def examples(self) -> Path:
        """The checkout's ``examples/`` folder (configs, size tables, shapes)."""
        return REPOSITORY / "examples"

    def stl(self, name: str) -> Path:
        """A file of the shared ``stl/`` folder."""
        return self.data / "stl" / name

    def run(self, specs: Sequence[RunSpec], section: str) -> list[RunRecord]:
        """Run builds for ``section`` (reusing stored ones) and remember them."""
        records = run_all(specs, self.workers, print_progress(section), self.store, self.scheduler)
        self.built.setdefault(section, []).extend(records)
        return records
