"""The placement driver: grow an aggregate by central collisions (specification §3).

For each coating particle, in arrival order:

1. draw a cone axis v̂ uniformly on the sphere (or take the fixed direction); the apex
   is the core's centre of mass, or the centre of a random member of the aggregate
   (by choice, or automatically when the core's centre of mass lies outside the core);
2. draw N_r rays uniformly on the cap of half-angle Ω about v̂;
3. for each ray draw N_o orientations (uniform on SO(3), or the paper's Z–X–Z angles,
   with the figure scripts' half-turn spin or a full one);
4. start the particle's reference point (its centre of mass, unless the backend names
   another: :meth:`~scarlet.backend.interface.Backend.reference_point`) on the ray
   outside the aggregate's bounding sphere and let the backend move it inward along the
   ray until it first touches; a ray whose straight path through the aggregate touches
   nothing is discarded;
5. keep the candidate closest to the aggregate's centre of mass (or the core's
   reference point).

All candidates of a cone go to the backend in one batch (:func:`scarlet.growth.cone.search_cone`,
with its candidate bound).

If every candidate of a cone misses, a new cone is drawn (up to ``max_attempts``).

Randomness comes from two streams derived from the seed: one plans the arrival order
and shapes, the other drives the placements. The placement stream's state is saved in
the checkpoint, so a resumed build ends with exactly the aggregate of an uninterrupted
one.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from scarlet.backend.interface import Scene
from scarlet.config.build_config import BuildConfig
from scarlet.errors import ScarletError
from scarlet.files.json_read import read_json
from scarlet.growth.cone import Cone, search_cone
from scarlet.growth.result import BuildResult, ProgressCallback
from scarlet.growth.sampling import uniform_direction
from scarlet.growth.setup import GrowthSetup
from scarlet.metrics.growth_metrics import GrowthMetrics, summary
from scarlet.placements import Aggregate, Placement
from scarlet.settling.aggregate import with_settling

if TYPE_CHECKING:
    from scarlet.growth.clusters.driver import ClusterGrower

#: 2 since 0.3.0: uniform orientations come from scipy's ``Rotation.random``, which
#: consumes the placement stream differently, so a format-1 checkpoint cannot be resumed.
#: 3 since 0.5.0: the exact backend's certified steps come from its own compiled GJK
#: (with numba), whose rounding differs from FCL's, so a resumed format-2 build would
#: continue with other contacts than it started with.
CHECKPOINT_FORMAT = 3

#: Older checkpoint formats: why this version cannot resume them.
_OLD_FORMATS = {
    1: "a checkpoint of scarlet 0.2 or older, which drew orientations from another random stream",
    2: "a checkpoint of scarlet 0.4 or older, whose exact-backend contacts rounded "
    "differently (FCL's distances; now a compiled GJK)",
}

#: What to do about a damaged checkpoint (its particles cannot be recovered).
CHECKPOINT_REMEDY = "start over with --overwrite (the particles it held are lost)"


class Grower(GrowthSetup):
    """Grows one aggregate from a validated config.

    Parameters
    ----------
    config
        The build configuration.
    cache_root
        Preprocessing cache root (``None``: default folder, ``False``: no cache).
    """

    def __init__(self, config: BuildConfig, cache_root: str | Path | bool | None = None) -> None:
        super().__init__(config, cache_root)
        started = time.perf_counter()
        core = self.core
        core_shape = self.shapes[config.core.shape]
        self.apex_mode = config.placement.apex
        self.apex_note = ""
        if self.apex_mode == "core_cm" and not bool(core_shape.mesh.contains([[0.0, 0.0, 0.0]])[0]):
            self.apex_mode = "random_member"
            self.apex_note = "core centre of mass lies outside the core: apex at random members"
        self.aggregate = Aggregate(core)
        self.scene: Scene = self.backend.new_scene()
        self.growth = GrowthMetrics(
            self.envelope, config.material.density, config.material.length_unit
        )
        self.history: list[dict[str, float]] = []
        self.bound_radius = 0.0
        self.misses = 0
        self._consistent: tuple[int, dict[str, Any], int] = (0, self.rng.bit_generator.state, 0)
        self._fix(core)
        #: The core's reference point: the apex ``core_cm`` and the target of ``select =
        #: "core_cm"`` (the core's centre of mass unless the backend says otherwise).
        self.core_reference = self._reference(core)
        self.timings["preprocessing"] += time.perf_counter() - started

    # ------------------------------------------------------------------ state
    def _fix(self, placement: Placement) -> None:
        shape = self.shapes[placement.shape]
        self.scene.add(self.bodies[placement.shape], placement)
        row = self.growth.add(shape, placement)
        if placement is not self.aggregate.core:
            self.aggregate.particles.append(placement)
            self.history.append(row)
        reach = float(np.linalg.norm(placement.translation)) + shape.radius * placement.scale
        self.bound_radius = max(self.bound_radius, reach)
        self._consistent = (self.n_placed, self.rng.bit_generator.state, self.misses)

    #: What the progress bar counts.
    step_label = ("placing particles", "particle")

    @property
    def n_placed(self) -> int:
        """Coating particles placed so far."""
        return len(self.aggregate.particles)

    @property
    def total_steps(self) -> int:
        """Particles to place in all."""
        return len(self.arrivals)

    @property
    def steps_done(self) -> int:
        """Particles placed so far (the progress bar's count)."""
        return self.n_placed

    # -------------------------------------------------------------- placement
    def _reference(self, placement: Placement) -> np.ndarray:
        """World position of a placed body's reference point (its centre of mass by default)."""
        local = self.backend.reference_point(self.bodies[placement.shape])
        return placement.apply(local[None])[0]

    def _apex(self) -> np.ndarray:
        if self.apex_mode == "core_cm":
            return self.core_reference
        member = int(self.rng.integers(len(self.aggregate)))
        return self.aggregate.placements[member].translation

    def place_next(self) -> Placement:
        """Place the next arriving particle and fix it in the aggregate.

        Raises
        ------
        ScarletError
            If ``max_attempts`` cones in a row all miss the aggregate.
        """
        p = self.config.placement
        arrival = self.arrivals[self.n_placed]
        shape = self.shapes[arrival.shape]
        body = self.bodies[arrival.shape]
        scale = self.arrival_scale(arrival)
        tolerance = p.contact_tolerance * shape.feret * scale
        reference = self.backend.reference_point(body)
        particle_radius = shape.radius * scale + scale * float(np.linalg.norm(reference))
        fixed = np.asarray(p.direction) if p.direction is not None else None
        for _ in range(p.max_attempts):
            axis = fixed if fixed is not None else uniform_direction(self.rng)
            apex = self._apex()
            target = (
                self.growth.centre_of_mass if p.select == "aggregate_cm" else self.core_reference
            )
            reach = float(np.linalg.norm(apex)) + self.bound_radius + particle_radius
            landing, misses = search_cone(
                self.scene, body, scale, Cone.of(p), self.rng,
                axis=axis, apex=apex, target=target, reach=1.01 * reach, tolerance=tolerance,
                reference=reference if reference.any() else None,
            )  # fmt: skip
            self.misses += misses
            if landing is not None:
                placement = Placement(
                    arrival.shape, scale, landing.rotation, landing.position, landing.partners
                )
                self._fix(placement)
                return placement
        raise ScarletError(
            f"particle {self.n_placed + 1} ({shape.spec.label}, size {arrival.size:g}) missed the "
            f"aggregate in {p.max_attempts} cones in a row; check the apex setting "
            "([placement] apex) or widen max_attempts"
        )

    # ------------------------------------------------------------- checkpoint
    def checkpoint_document(self) -> dict[str, Any]:
        """Everything needed to continue this build from the last fixed particle.

        It is taken from the state recorded when the last particle was fixed, so an
        interruption in the middle of a placement never saves a half-updated state.
        """
        count, rng_state, misses = self._consistent
        placed = Aggregate(self.aggregate.core, self.aggregate.particles[:count])
        return {
            "format": CHECKPOINT_FORMAT,
            "config": self.config.to_dict(),
            "placements": placed.to_json(),
            "rng": rng_state,
            "misses": misses,
            "timings_s": dict(self.timings),
        }

    def restore(self, doc: dict[str, Any], source: Path) -> None:
        """Continue from a checkpoint document made with the same config."""
        if doc.get("format") in _OLD_FORMATS:
            raise ScarletError(
                f"{source}: {_OLD_FORMATS[doc['format']]}; this version cannot resume it: "
                "start over with --overwrite"
            )
        if doc.get("format") != CHECKPOINT_FORMAT or "placements" not in doc:
            raise ScarletError(f"{source}: not a scarlet checkpoint (or from another version)")
        if json.loads(json.dumps(self.config.to_dict())) != doc.get("config"):
            raise ScarletError(
                f"{source}: the interrupted build used a different config; resume with the "
                "same config and flags, or remove the checkpoint to start over"
            )
        saved = Aggregate.from_json(doc["placements"])
        if self.n_placed:
            raise ScarletError("restore() needs a fresh grower")
        for placement in saved.particles:
            self._fix(placement)
        self.rng.bit_generator.state = doc["rng"]
        self.misses = int(doc.get("misses", 0))
        self._consistent = (self.n_placed, self.rng.bit_generator.state, self.misses)
        self.restore_timings(doc.get("timings_s", {}))

    # -------------------------------------------------------------------- run
    def run(
        self,
        checkpoint: Path | None = None,
        progress: ProgressCallback | None = None,
    ) -> BuildResult:
        """Place every remaining particle and return the result.

        Parameters
        ----------
        checkpoint
            File to save progress to every ``[output] checkpoint_seconds`` and once more
            when placement ends (so that nothing after it repeats a placement), or
            ``None``. The caller removes it once every output is written.
        progress
            Called after every particle with (placed, total, porosity).
        """
        self.run_steps(
            self.place_next,
            lambda: self.n_placed,
            len(self.arrivals),
            lambda: self.growth.porosity,
            self.checkpoint_document,
            checkpoint,
            progress,
        )
        return self.result()

    def result(self) -> BuildResult:
        """The build as it stands, with its final metrics."""
        metrics = summary(self.aggregate, self.shapes, self.growth, self.history)
        metrics.update(
            backend=self.backend.name,
            preset=self.config.preset,
            seed=self.config.placement.seed,
            apex=self.apex_mode,
            rays_missed=self.misses,
            timings_s=dict(self.timings),
        )
        if self.apex_note:
            metrics["apex_note"] = self.apex_note
        with_settling(metrics, self.config.settling, self.config.material.length_unit)
        return BuildResult(
            self.config, self.aggregate, self.history, metrics, self.shapes, self.bodies,
            self.backend, self.shape_reports(),
        )  # fmt: skip


def start(
    config: BuildConfig,
    checkpoint: str | Path | None = None,
    resume: bool = False,
    cache_root: str | Path | bool | None = None,
) -> Grower | ClusterGrower:
    """A grower for ``config``, continued from ``checkpoint`` when resuming.

    Particle–cluster growth (:class:`Grower`) or, with ``[growth] mode =
    "cluster-cluster"``, cluster–cluster growth
    (:class:`~scarlet.growth.clusters.driver.ClusterGrower`).
    """
    grower: Grower | ClusterGrower
    if config.growth.clusters:
        from scarlet.growth.clusters.driver import ClusterGrower

        grower = ClusterGrower(config, cache_root)
    else:
        grower = Grower(config, cache_root)
    path = Path(checkpoint) if checkpoint is not None else None
    if resume and path is not None and path.is_file():
        grower.restore(read_json(path, "the checkpoint", CHECKPOINT_REMEDY), path)
    return grower


def grow(
    config: BuildConfig,
    *,
    checkpoint: str | Path | None = None,
    resume: bool = False,
    progress: ProgressCallback | None = None,
    cache_root: str | Path | bool | None = None,
) -> BuildResult:
    """Grow an aggregate in memory (the Python API behind ``scarlet build``).

    Parameters
    ----------
    config
        Validated build config (:func:`scarlet.config.build_config.load_config`).
    checkpoint
        Checkpoint file for a long build (removed when the build completes); with
        ``resume=True`` an existing checkpoint is continued.
    resume
        Continue from ``checkpoint`` if it exists.
    progress
        Called after every particle (every merge of cluster–cluster growth) with
        (done, total, porosity).
    cache_root
        Preprocessing cache root (``None``: default, ``False``: off).

    Returns
    -------
    BuildResult
    """
    path = Path(checkpoint) if checkpoint is not None else None
    result = start(config, path, resume, cache_root).run(path, progress)
    if path is not None:
        path.unlink(missing_ok=True)
    return result
