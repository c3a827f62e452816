"""Helpers shared by the exact-backend tests: grow a small aggregate by rays, check it."""

from __future__ import annotations

import fcl
import numpy as np

from scarlet.growth.shooting import RayGrowth
from scarlet.placements import Aggregate, ShapeSpec
from scarlet.shapes.fcl_geometry import mesh_geometry
from scarlet.shapes.placed_meshes import placed_mesh
from scarlet.shapes.shape import Shape
from scarlet_exact.body import ExactBody
from scarlet_exact.scene import ExactScene

#: Contact tolerance relative to the particle's maximum length.
TOLERANCE = 1e-4

#: The core and coating shapes of the exact-backend tests.
SPHERE = ShapeSpec.of("sphere", {"subdivisions": 4})
ELLIPSOID = ShapeSpec.of("ellipsoid", {"axes": [1.0, 0.7, 0.45], "subdivisions": 3})


def grow(
    scene: ExactScene,
    core: tuple[ExactBody, float],
    particle: ExactBody,
    count: int,
    seed: int,
    scales: tuple[float, float] = (1.0, 1.0),
) -> Aggregate:
    """Place ``count`` particles, each shot from far out straight at the centre along a
    random direction with a random orientation (misses are retried).
    """
    core_body, core_scale = core
    growth = RayGrowth(
        scene, core_body, core_scale, particle, np.random.default_rng(seed), scales=scales,
        tolerance=TOLERANCE, core_radius=core_body.radius, particle_radius=particle.radius,
    )  # fmt: skip
    return growth.grow_to(count)


def mesh_objects(aggregate: Aggregate, shapes: dict) -> list[fcl.CollisionObject]:
    """Every placed mesh as an FCL BVH (exact triangle geometry), in aggregate order."""
    objects = []
    for placement in aggregate.placements:
        mesh = placed_mesh(shapes[placement.shape], placement)
        geometry = mesh_geometry(mesh.vertices, mesh.faces, placement.shape.label)
        objects.append(fcl.CollisionObject(geometry, fcl.Transform()))
    return objects


def close_pairs(aggregate: Aggregate, shapes: dict[object, Shape]) -> list[tuple[int, int]]:
    """Every pair of placements whose bounding spheres meet (all others cannot touch)."""
    centres = np.array([p.translation for p in aggregate.placements])
    radii = np.array([p.scale * shapes[p.shape].radius for p in aggregate.placements])
    distance = np.linalg.norm(centres[:, None] - centres[None, :], axis=2)
    i, j = np.nonzero(np.triu(distance <= radii[:, None] + radii[None, :], k=1))
    return list(zip(i.tolist(), j.tolist(), strict=True))
