"""Bonding necks that hold a printed aggregate together.

Particles that only touch (the exact backend leaves a gap between zero and the contact
tolerance) would print as loose grains. Every contact gets a neck: a capsule (the convex
hull of two balls) joining the exact closest points of the two surfaces
(:mod:`scarlet.printing.proximity`). Each ball is centred on a surface point, so it reaches
into both solids whatever the gap, and its cross-section where the surfaces meet is the
neck diameter. Where the surfaces cross (the simplified meshes of touching particles, or
the overlapping meshes of a sphere-grown aggregate) the neck is one ball centred on the
crossing, so a recorded contact is bonded whatever the gap or overlap of its meshes.
Contacts are the pairs recorded when the aggregate was built plus any pair of surfaces
closer than the neck diameter; each pair costs one FCL distance query between the two
placed trees.

The diameter is the larger of ``bond`` × (maximum length of the smaller particle) and
the smallest diameter the printer can make (given in model units by the caller): no
thinner than printable, no thicker than asked.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d
import numpy as np
import trimesh
from scipy.spatial import ConvexHull, cKDTree
from scipy.spatial.transform import Rotation

from scarlet.printing.checks.crossings import z_order
from scarlet.printing.proximity import PlacedSurface, TreeCache, closest_points

#: Rotation vector (radians) turning the neck's icosahedron off the axes (see
#: :func:`_unit_ball`): every face normal then lies at least 14° from the coordinate
#: axes and the cube diagonals (the best of a grid of rotation vectors).
BALL_TURN = (0.2, 0.8, 0.5)


def _unit_ball() -> np.ndarray:
    """Icosahedron corners whose hull contains the unit ball.

    Icosahedron corners scaled so that their hull contains the unit ball (its faces
    are at distance ≥ 1 from the centre): a capsule is never thinner than asked.

    Twenty faces, not a finer ball: the part of a neck left outside two nearly touching
    particles is a thin band around it, and every ball face the band crosses is cut into
    slivers. On 27Sk21 loose (750 particles) an 80-face ball left 48,402 slivers for the
    clean-up, the icosahedron 19,658 (and the clean-up takes half the time).

    Turned off the coordinate axes (:data:`BALL_TURN`): in its standard orientation eight
    faces of the icosahedron have normals along the cube diagonals, and the pieces the
    union cuts from such a face stayed exactly coplanar in the float32 file, where
    MeshLab's self-intersection test (no tolerance) flags faces that only share a corner
    (7 of the 9 faces it flagged on the full 27Sk21 coating, 5,210 particles).
    """
    points = np.asarray(trimesh.creation.icosphere(subdivisions=0).vertices, dtype=float)
    points = Rotation.from_rotvec(BALL_TURN).apply(points)
    inradius = float(-ConvexHull(points).equations[:, 3].max())
    return points / inradius


#: Corners of an icosahedron whose hull contains the unit ball.
UNIT_BALL = _unit_ball()
#: Triangles a neck adds to the union: its capsule (20 to 40) and the cuts it makes in
#: the particle faces (measured 89 and 93 in all on 27Sk21 loose, 750 and 5,210).
NECK_TRIANGLES = 100


@dataclass(frozen=True)
class Neck:
    """A neck between particles ``i`` and ``j``: a capsule between their surfaces.

    A neck between particles ``i`` and ``j``: a capsule of ``diameter`` from the
    closest point ``a`` on i's surface to the closest point ``b`` on j's.
    """

    i: int
    j: int
    a: np.ndarray
    b: np.ndarray
    diameter: float

    def solid(self) -> manifold3d.Manifold:
        """The capsule as a closed solid.

        A single ball about the midpoint when the gap is
        under half the diameter (it still reaches a quarter diameter into both solids,
        and a hull of two nearly coincident balls would be all sliver triangles).
        """
        ball = 0.5 * self.diameter * UNIT_BALL
        if np.linalg.norm(self.b - self.a) < 0.5 * self.diameter:
            return manifold3d.Manifold.hull_points(ball + 0.5 * (self.a + self.b))
        return manifold3d.Manifold.hull_points(np.vstack([ball + self.a, ball + self.b]))


def near_pairs(surfaces: Sequence[PlacedSurface], reach: np.ndarray) -> set[tuple[int, int]]:
    """Pairs (i < j) whose bounding spheres are within max(reach_i, reach_j) of each other."""
    if len(surfaces) < 2:
        return set()
    centres = np.array([s.centre for s in surfaces])
    radii = np.array([s.radius for s in surfaces])
    hits = cKDTree(centres).query_ball_point(centres, radii + radii.max() + reach.max())
    counts = np.array([len(h) for h in hits])
    i = np.repeat(np.arange(len(surfaces)), counts)
    j = np.fromiter(itertools.chain.from_iterable(hits), dtype=np.int64, count=int(counts.sum()))
    distance = np.linalg.norm(centres[i] - centres[j], axis=1)
    keep = (i < j) & (distance <= radii[i] + radii[j] + np.maximum(reach[i], reach[j]))
    return {(int(a), int(b)) for a, b in zip(i[keep], j[keep], strict=True)}


def find_necks(
    surfaces: Sequence[PlacedSurface],
    sizes: np.ndarray,
    labels: Sequence[str],
    contacts: set[tuple[int, int]],
    bond: float,
    min_diameter: float,
    trees: TreeCache | None = None,
) -> list[Neck]:
    """The necks of an aggregate: recorded contacts and every pair closer than its neck.

    Parameters
    ----------
    surfaces
        The placed particle surfaces (as they will be printed).
    sizes
        Maximum length of each particle.
    labels
        Names for error messages.
    contacts
        Index pairs (i < j) recorded as touching (they get a neck whatever their gap).
    bond
        Neck diameter as a fraction of the smaller particle's maximum length; 0 adds no
        necks at all.
    min_diameter
        Smallest neck diameter (the printer's minimum feature, in model units).
    trees
        Where the surfaces' FCL trees are kept (default: a new :class:`TreeCache`).

    Returns
    -------
    list of Neck
        Sorted by particle pair.
    """
    if bond <= 0.0:
        return []
    own = np.maximum(bond * np.asarray(sizes, dtype=float), min_diameter)
    pairs = sorted(contacts | near_pairs(surfaces, own))
    if not pairs:
        return []
    # Visit the pairs along a Z-order curve, so that the trees of neighbours are reused.
    rank = np.empty(len(surfaces), dtype=np.int64)
    rank[z_order(np.array([s.centre for s in surfaces]))] = np.arange(len(surfaces))
    index = np.array(pairs)
    visit = np.lexsort((rank[index].max(axis=1), rank[index].min(axis=1)))
    trees = TreeCache() if trees is None else trees
    necks = []
    for i, j in index[visit].tolist():
        gap, point_i, point_j = closest_points(
            surfaces[i], surfaces[j], trees, source=f"{labels[i]} / {labels[j]}"
        )
        diameter = float(min(own[i], own[j]))
        if (i, j) in contacts or gap <= diameter:
            necks.append(Neck(i, j, point_i, point_j, diameter))
    return sorted(necks, key=lambda neck: (neck.i, neck.j))
