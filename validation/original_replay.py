"""Replay an original SCARLET-1.0 run's placements through our search, particle by particle.

A harness dump (:func:`scarlet_validation.original_code.read_dump`) holds every sphere of
the original's final aggregate in the order the particles arrived. From it each coating
particle's inputs can be read back: its scale and orientation (the stored fine-ash
filling fitted onto its spheres) and its ray (the original carries a particle's sphere
centre of mass along a line from the core's, which it puts at the origin). Our search —
the stepping search as coded, with sphere reference points — is then run for every
particle on the original's aggregate as it stood before it, and lands where the
original's particle did if the two searches are the same.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from scarlet.backend.interface import ContactQuery
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet.shapes.stored import stored_filling
from scarlet_spheres.backend import SphereBackend
from scarlet_spheres.body import sphere_centre_of_mass
from scarlet_spheres.scene import SphereScene
from scarlet_validation.original_code import OriginalDump

#: The coating shape of the figure scripts' runs as they ran (every particle fine ash).
FINE_ASH = ShapeSpec("fine_ash", (("mesh", "scarlet-1.0"),))


def fitted_pose(
    centres: np.ndarray, radii: np.ndarray, base: np.ndarray, base_radii: np.ndarray
) -> tuple[float, np.ndarray]:
    """Scale and rotation that put a stored filling (``base``) onto a particle's spheres.

    Both sets are taken about their sphere centres of mass; the scale is the radii's
    (median) ratio, the rotation the least-squares fit of the centres (Kabsch).
    """
    scale = float(np.median(radii / base_radii))
    own = centres - sphere_centre_of_mass(centres, radii)
    stored = base - sphere_centre_of_mass(base, base_radii)
    rotation, _ = Rotation.align_vectors(own, scale * stored)
    return scale, rotation.as_matrix()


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
    backend = SphereBackend(
        {"filling": "stored", "reference": "spheres", "contact": "stepping"}, cache_root=False
    )
    body = backend.prepare(load_shape(FINE_ASH))
    base, base_radii = stored_filling(FINE_ASH)
    scene = SphereScene("stepping", step, fine_step, "ray_exit", "growing")
    core = dump.owner == 0
    scene.spheres.add(dump.centres[core], dump.radii[core], np.array([0, core.sum()]))
    count = int(dump.owner.max())
    misses = np.empty(count)
    for i in range(1, count + 1):
        mine = dump.owner == i
        centres, radii = dump.centres[mine], dump.radii[mine]
        scale, rotation = fitted_pose(centres, radii, base, base_radii)
        landed = sphere_centre_of_mass(centres, radii)
        distance = float(np.linalg.norm(landed))
        ray = landed / distance
        offset = scale * rotation @ body.reference
        far = distance + 4.0 * scale * body.shape.feret
        start = far * ray - offset
        query = ContactQuery.one(body, scale, rotation, start, -ray, 2.0 * far, 1e-9)
        contact = scene.first_contact(query)
        if contact is None:
            misses[i - 1] = np.inf
        else:
            misses[i - 1] = np.linalg.norm(start - contact.travel * ray + offset - landed)
        scene.spheres.add(centres, radii, np.array([0, len(radii)]))
    return misses
