"""Replay an original SCARLET-1.0 run's placements through our search, particle by particle.

A harness dump (:func:`scarlet_validation.original_code.read_dump`) holds every sphere of
the original's final aggregate in the order the particles arrived. From it each coating
particle's inputs can be read back (:func:`dump_inputs`): its scale and orientation (the
stored fine-ash filling fitted onto its spheres) and its ray (the original carries a
particle's sphere centre of mass along a line from the core's, which it puts at the
origin). Our search — the stepping search as coded, with sphere reference points — is
then run for every particle on the original's aggregate as it stood before it
(:func:`replay_misses`), and lands where the original's particle did if the two searches
are the same.

The same inputs can be read from one of our own saved builds (:func:`build_inputs`) and
grown again from scratch (:func:`grow_from_inputs`), alone or mixed with another run's
(:meth:`RunInputs.mixed`): which of the original's inputs — rays, orientations or
sizes — carries a difference between its aggregates and ours.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from scarlet.backend.interface import ContactQuery
from scarlet.errors import ScarletError
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet.shapes.stored import stored_filling
from scarlet_spheres.backend import SphereBackend
from scarlet_spheres.body import SphereBody, sphere_centre_of_mass
from scarlet_spheres.scene import SphereScene
from scarlet_validation.original_code import OriginalDump, saved_body_spheres

#: The coating shape of the figure scripts' runs as they ran (every particle fine ash).
FINE_ASH = ShapeSpec("fine_ash", (("mesh", "scarlet-1.0"),))
#: The per-particle inputs :meth:`RunInputs.mixed` can take from another run.
PARTICLE_INPUTS = ("directions", "rotations", "scales")


@dataclass(frozen=True)
class RunInputs:
    """One run's inputs: the core's spheres and, in arrival order, each particle's draw.

    Attributes
    ----------
    core_centres, core_radii
        (K, 3) and (K,) spheres of the core, its sphere centre of mass at the origin.
    directions
        (N, 3) unit rays from the origin; each particle's sphere centre of mass stops on
        its own.
    rotations
        (N, 3, 3) orientations of the stored fine-ash filling.
    scales
        (N,) its scales.
    """

    core_centres: np.ndarray
    core_radii: np.ndarray
    directions: np.ndarray
    rotations: np.ndarray
    scales: np.ndarray

    def __len__(self) -> int:
        """Number of coating particles."""
        return len(self.scales)

    def mixed(self, other: RunInputs, taken: Iterable[str]) -> RunInputs:
        """These inputs with the named per-particle ones taken from ``other``.

        ``taken``: any of ``"directions"``, ``"rotations"``, ``"scales"``. The core stays
        this run's.
        """
        names = tuple(taken)
        unknown = sorted(set(names) - set(PARTICLE_INPUTS))
        if unknown:
            raise ValueError(f"unknown inputs {unknown}; choose from {PARTICLE_INPUTS}")
        if len(other) != len(self):
            raise ValueError(f"runs of {len(self)} and {len(other)} particles do not mix")
        return replace(self, **{name: getattr(other, name) for name in names})


def fitted_pose(
    centres: np.ndarray, radii: np.ndarray, base: np.ndarray, base_radii: np.ndarray
) -> tuple[float, np.ndarray]:
    """Scale and rotation that put a stored filling (``base``) onto a particle's spheres.

    Both sets are taken about their sphere centres of mass; the scale is the radii's
    (median) ratio, the rotation the least-squares fit of the centres (Kabsch). The
    spheres must be in the filling's order (as the original's dumps hold them).
    """
    scale = float(np.median(radii / base_radii))
    own = centres - sphere_centre_of_mass(centres, radii)
    stored = base - sphere_centre_of_mass(base, base_radii)
    rotation, _ = Rotation.align_vectors(own, scale * stored)
    return scale, rotation.as_matrix()


def dump_inputs(dump: OriginalDump) -> RunInputs:
    """The inputs of an original run (Fig16's or Fig17's script), read back from its dump."""
    base, base_radii = stored_filling(FINE_ASH)
    core = dump.owner == 0
    count = int(dump.owner.max())
    directions = np.empty((count, 3))
    rotations = np.empty((count, 3, 3))
    scales = np.empty(count)
    for i in range(count):
        mine = dump.owner == i + 1
        centres, radii = dump.centres[mine], dump.radii[mine]
        scales[i], rotations[i] = fitted_pose(centres, radii, base, base_radii)
        landed = sphere_centre_of_mass(centres, radii)
        directions[i] = landed / np.linalg.norm(landed)
    return RunInputs(dump.centres[core], dump.radii[core], directions, rotations, scales)


def build_inputs(folder: str | Path) -> RunInputs:
    """The inputs of one of our saved builds grown as the figure scripts ran.

    The build must be a sphere-backend build with the preset's stored fillings and a
    fine-ash coating (``examples/EJ15_loose.toml`` and the like).

    Raises
    ------
    ScarletError
        If a coating particle is not the stored fine ash.
    """
    aggregate, spheres = saved_body_spheres(folder)
    base, _ = stored_filling(FINE_ASH)
    core_centres, core_radii = spheres[0]
    origin = sphere_centre_of_mass(core_centres, core_radii)
    directions, rotations, scales = [], [], []
    for number, (placement, (centres, radii)) in enumerate(
        zip(aggregate.particles, spheres[1:], strict=True), start=1
    ):
        if placement.shape != FINE_ASH or len(radii) != len(base):
            raise ScarletError(
                f"{folder}: particle {number} is not the stored fine ash "
                f"({placement.shape.label}, {len(radii)} spheres); inputs are read back "
                "only from builds grown as the figure scripts ran (preset scarlet-1.0, "
                "fine-ash coating)"
            )
        ray = sphere_centre_of_mass(centres, radii) - origin
        directions.append(ray / np.linalg.norm(ray))
        rotations.append(placement.rotation)
        scales.append(placement.scale)
    return RunInputs(
        core_centres - origin, core_radii, np.array(directions), np.array(rotations),
        np.array(scales),
    )  # fmt: skip


def _fine_ash_body() -> SphereBody:
    backend = SphereBackend(
        {"filling": "stored", "reference": "spheres", "contact": "stepping"}, cache_root=False
    )
    return backend.prepare(load_shape(FINE_ASH))


def _scene(
    core_centres: np.ndarray, core_radii: np.ndarray, step: float, fine_step: float
) -> SphereScene:
    scene = SphereScene("stepping", step, fine_step, "ray_exit", "growing")
    scene.spheres.add(core_centres, core_radii, np.array([0, len(core_radii)]))
    return scene


def _landing(
    scene: SphereScene, body: SphereBody, inputs: RunInputs, i: int, extent: float
) -> np.ndarray | None:
    """Where particle ``i``'s body origin stops on its ray (``None``: it misses)."""
    scale, rotation, ray = inputs.scales[i], inputs.rotations[i], inputs.directions[i]
    offset = scale * rotation @ body.reference
    far = extent + 4.0 * scale * body.shape.feret
    start = far * ray - offset
    query = ContactQuery.one(body, scale, rotation, start, -ray, 2.0 * far, 1e-9)
    contact = scene.first_contact(query)
    return None if contact is None else start - contact.travel * ray


def _reach(centres: np.ndarray, radii: np.ndarray) -> float:
    return float((np.linalg.norm(centres, axis=1) + radii).max())


def replay_misses(dump: OriginalDump, step: float = 0.01, fine_step: float = 0.0005) -> np.ndarray:
    """Distance between our landing and the original's, for every coating particle.

    Parameters
    ----------
    dump
        A run of Fig16's or Fig17's script (fine-ash coating on the study's stored core),
        loose or tight: in a tight run the particle dumped is its cone's winner, whose
        sphere centre of mass also lies on its own ray.
    step, fine_step
        δ and δ₂ of the run (the figure scripts': 0.01 and 0.0005).

    Returns
    -------
    numpy.ndarray
        (N,) distances (the dump's length unit) between the sphere centre of mass where our
        search stops each particle and where the original's stopped. The search's steps
        are relative to the particle's maximum length, taken here as its mesh's; the
        original's is the requested one, the same when its 1,000-vertex sample of the mesh
        held the longest pair (as in the runs checked).
    """
    inputs = dump_inputs(dump)
    body = _fine_ash_body()
    scene = _scene(inputs.core_centres, inputs.core_radii, step, fine_step)
    extent = _reach(inputs.core_centres, inputs.core_radii)
    misses = np.empty(len(inputs))
    for i in range(len(inputs)):
        mine = dump.owner == i + 1
        centres, radii = dump.centres[mine], dump.radii[mine]
        landing = _landing(scene, body, inputs, i, extent)
        if landing is None:
            misses[i] = np.inf
        else:
            reached = landing + inputs.scales[i] * inputs.rotations[i] @ body.reference
            misses[i] = np.linalg.norm(reached - sphere_centre_of_mass(centres, radii))
        scene.spheres.add(centres, radii, np.array([0, len(radii)]))
        extent = max(extent, _reach(centres, radii))
    return misses


def grow_from_inputs(
    inputs: RunInputs, step: float = 0.01, fine_step: float = 0.0005
) -> tuple[np.ndarray, np.ndarray]:
    """Grow an aggregate from scratch with the search as coded, fed ``inputs``.

    Each particle in turn goes down its ray onto the aggregate grown so far and stays
    where the search stops it; ``step`` and ``fine_step`` as in :func:`replay_misses`.

    Returns
    -------
    (centres, radii)
        (M, 3) and (M,) every sphere of the aggregate, the core's first.

    Raises
    ------
    ScarletError
        If a particle's ray misses the aggregate (inputs not from such a run).
    """
    body = _fine_ash_body()
    base, base_radii = stored_filling(FINE_ASH)
    scene = _scene(inputs.core_centres, inputs.core_radii, step, fine_step)
    extent = _reach(inputs.core_centres, inputs.core_radii)
    centres, radii = [inputs.core_centres], [inputs.core_radii]
    for i in range(len(inputs)):
        landing = _landing(scene, body, inputs, i, extent)
        if landing is None:
            raise ScarletError(f"particle {i + 1}: its ray misses the aggregate")
        placed = inputs.scales[i] * base @ inputs.rotations[i].T + landing
        placed_radii = inputs.scales[i] * base_radii
        scene.spheres.add(placed, placed_radii, np.array([0, len(placed_radii)]))
        extent = max(extent, _reach(placed, placed_radii))
        centres.append(placed)
        radii.append(placed_radii)
    return np.concatenate(centres), np.concatenate(radii)
