"""Exact reference geometry: convex hulls of balls, and sphere arrangements.

The convex hull of equal balls of radius r centred on the points P is the Minkowski sum
of the polytope conv(P) with a ball, so its volume is given by Steiner's formula

    V = V_P + S_P·r + M_P·r² + (4/3)·π·r³,

with V_P, S_P the volume and surface area of conv(P) and M_P = ½·Σ_e ℓ_e·(π − θ_e) its
integral mean curvature (sum over the edges e of length ℓ_e and interior dihedral angle
θ_e). Degenerate polytopes follow from the same formula: a planar polygon of area A and
perimeter L has V_P = 0, S_P = 2A and M_P = (π/2)·L; a segment of length ℓ has
M_P = π·ℓ. :func:`ball_pair_hull_volume` gives the hull of two unequal balls (a truncated
cone capped by the two balls).

:func:`assemble` builds a fixed arrangement through a backend's own contact search, so
a backend can be checked on configurations whose answer is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from scarlet.backend.interface import Backend, ContactQuery
from scarlet.placements import Aggregate, Placement
from scarlet.shapes.shape import Shape

BALL = 4.0 / 3.0 * math.pi


def polytope_terms(points: np.ndarray) -> tuple[float, float, float]:
    """(V_P, S_P, M_P) of the convex hull of ``points`` (any dimension up to 3)."""
    centred = points - points.mean(axis=0)
    rank = int(np.linalg.matrix_rank(centred, tol=1e-9 * max(float(np.abs(centred).max()), 1.0)))
    if rank == 0:
        return 0.0, 0.0, 0.0
    _, _, axes = np.linalg.svd(centred)
    if rank == 1:
        coordinate = centred @ axes[0]
        return 0.0, 0.0, math.pi * float(np.ptp(coordinate))
    if rank == 2:
        planar = ConvexHull(centred @ axes[:2].T)
        # In 2-D, ConvexHull.volume is the area and .area the perimeter.
        return 0.0, 2.0 * float(planar.volume), 0.5 * math.pi * float(planar.area)
    hull = ConvexHull(points)
    normals = hull.equations[:, :3]
    edges: dict[tuple[int, int], list[int]] = {}
    for facet, simplex in enumerate(hull.simplices):
        for k in range(3):
            a, b = sorted((int(simplex[k]), int(simplex[(k + 1) % 3])))
            edges.setdefault((a, b), []).append(facet)
    curvature = 0.0
    for (a, b), facets in edges.items():
        cosine = float(np.clip(normals[facets[0]] @ normals[facets[1]], -1.0, 1.0))
        # The angle between the outward normals is the exterior angle π − θ.
        curvature += float(np.linalg.norm(points[a] - points[b])) * math.acos(cosine)
    return float(hull.volume), float(hull.area), 0.5 * curvature


def ball_hull_volume(centres: np.ndarray, radius: float) -> float:
    """Volume of the convex hull of equal balls (Steiner's formula, exact)."""
    v, s, m = polytope_terms(np.asarray(centres, dtype=float).reshape(-1, 3))
    return v + s * radius + m * radius**2 + BALL * radius**3


def sampled_ball_hull_volume(centres: np.ndarray, radius: float, subdivisions: int = 6) -> float:
    """Convex hull volume of equal balls from points on their surfaces (a numerical check).

    The points are the vertices of an icosphere of the given subdivision level on every
    ball, so the result approaches :func:`ball_hull_volume` from below.
    """
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius).vertices
    cloud = (np.asarray(centres, dtype=float)[:, None, :] + sphere[None, :, :]).reshape(-1, 3)
    return float(ConvexHull(cloud).volume)


def ball_pair_hull_volume(r1: float, r2: float, distance: float) -> float:
    """Volume of the convex hull of two balls of radii r1, r2 with centres ``distance`` apart.

    The hull is a truncated cone tangent to both balls, closed by the two balls' outer
    caps; with s = (r1 − r2)/d the sine of the cone's half-angle:
    V = π r1³ (2/3 + s − s³/3) + π r2³ (2/3 − s + s³/3) + (π/3)·d(1 − s²)·(1 − s²)·
    (r1² + r1 r2 + r2²). Requires distance ≥ abs(r1 − r2) (neither ball inside the other).
    """
    if distance < abs(r1 - r2):
        raise ValueError("one ball lies inside the other: the hull is the larger ball")
    if distance == 0.0:
        return BALL * max(r1, r2) ** 3
    s = (r1 - r2) / distance
    cos2 = 1.0 - s * s
    caps = math.pi * r1**3 * (2.0 / 3.0 + s - s**3 / 3.0)
    caps += math.pi * r2**3 * (2.0 / 3.0 - s + s**3 / 3.0)
    frustum = math.pi / 3.0 * distance * cos2 * cos2 * (r1 * r1 + r1 * r2 + r2 * r2)
    return caps + frustum


def ball_pair_porosity(diameter_ratio: float) -> float:
    """Porosity in the convex hull of two touching balls with diameters in ratio R : 1."""
    r1, r2 = 0.5 * diameter_ratio, 0.5
    solid = BALL * (r1**3 + r2**3)
    return 1.0 - solid / ball_pair_hull_volume(r1, r2, r1 + r2)


@dataclass(frozen=True)
class Arrangement:
    """Equal touching balls of diameter 1 at fixed centres, in the order they are placed.

    Attributes
    ----------
    name
        Label for the report.
    centres
        (N, 3) ball centres; consecutive contacts are at distance 1.
    lattice_cell
        For a block of a cubic lattice: the edge of its unit cell and the number of balls
        per cell.
    """

    name: str
    centres: np.ndarray
    lattice_cell: tuple[float, int] | None = None

    @property
    def cell_porosity(self) -> float:
        """Porosity of the lattice's unit cell (edge a, n balls per cell): 1 − n·(π/6)/a³.

        This is the infinite lattice's packing value, not the porosity in the hull of
        this finite block; NaN when the arrangement is not a lattice block.
        """
        if self.lattice_cell is None:
            return math.nan
        edge, balls = self.lattice_cell
        return 1.0 - balls * BALL * 0.125 / edge**3

    @property
    def porosity(self) -> float:
        """Exact porosity inside the convex hull of the balls (Steiner)."""
        solid = len(self.centres) * BALL * 0.125
        return 1.0 - solid / ball_hull_volume(self.centres, 0.5)

    def sampled_porosity(self, subdivisions: int = 6) -> float:
        """The same porosity from a numerical hull of points on the balls."""
        solid = len(self.centres) * BALL * 0.125
        return 1.0 - solid / sampled_ball_hull_volume(self.centres, 0.5, subdivisions)

    def contacts(self, index: int) -> tuple[int, ...]:
        """Earlier balls that ball ``index`` touches (centre distance 1)."""
        distance = np.linalg.norm(self.centres[:index] - self.centres[index], axis=1)
        return tuple(int(j) for j in np.flatnonzero(np.abs(distance - 1.0) < 1e-9))

    def aggregate(self, shape: Shape) -> Aggregate:
        """The arrangement as an aggregate of ``shape`` scaled to maximum length 1."""
        scale = shape.scale_for(1.0)
        placements = [
            Placement(shape.spec, scale, np.eye(3), c, self.contacts(i))
            for i, c in enumerate(self.centres)
        ]
        return Aggregate(placements[0], placements[1:])


def tetrahedron() -> Arrangement:
    """Four balls on the vertices of a regular tetrahedron of edge 1."""
    corners = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    return Arrangement("regular tetrahedron of 4 touching spheres", corners / (2.0 * math.sqrt(2)))


def cubic_block() -> Arrangement:
    """Eight balls on the corners of a unit cube (a 2×2×2 simple-cubic block)."""
    grid = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
    return Arrangement("2×2×2 simple-cubic block", grid - 0.5, lattice_cell=(1.0, 1))


def fcc_cell() -> Arrangement:
    """The 14 balls of a face-centred cubic unit cell (edge √2, nearest neighbours at 1).

    The six face centres come first (an octahedron, each touching four others), then
    the eight corners (each touching three face centres), so every ball touches one
    placed before it.
    """
    half = 0.5 * math.sqrt(2.0)
    faces = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    corners = np.array([[x, y, z] for z in (1, -1) for y in (1, -1) for x in (1, -1)])
    centres = half * np.vstack([faces, corners]).astype(float)
    return Arrangement(
        "face-centred cubic cell of 14 touching spheres",
        centres,
        lattice_cell=(math.sqrt(2.0), 4),
    )


def chain(count: int = 5) -> Arrangement:
    """``count`` balls in a straight line, each touching the next."""
    centres = np.zeros((count, 3))
    centres[:, 0] = np.arange(count) - 0.5 * (count - 1)
    return Arrangement(f"chain of {count} touching spheres", centres)


def arrangements() -> tuple[Arrangement, ...]:
    """Every fixed arrangement of the analytic cases, in report order."""
    return (tetrahedron(), cubic_block(), fcc_cell(), chain())


def facet_depth(shape: Shape) -> float:
    """How far the faces of a nearly spherical mesh lie inside its circumsphere.

    How far the faces of a (nearly spherical) mesh lie inside its circumscribed
    sphere: circumradius minus the distance of the nearest face plane from the centre.
    """
    mesh = shape.mesh
    planes = np.abs(np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles[:, 0, :]))
    return shape.radius - float(planes.min())


def spheres_envelope_bias(shape: Shape, points_per_sphere: int) -> float:
    """Known relative shortfall of the sphere backend's envelope volume for a ball-like shape.

    Two terms: the hull of the envelope's ``points_per_sphere`` lattice points falls short
    of its sphere's volume, and the packed (inscribed) sphere of a faceted ball is smaller
    than the mesh by its facet depth. For an aggregate whose hull is dominated by one
    ball the spheres-envelope porosity is low by up to about this fraction.
    """
    from scarlet_spheres.body import envelope_directions

    lattice = 1.0 - ConvexHull(envelope_directions(points_per_sphere)).volume / BALL
    inscribed = BALL * (shape.radius - facet_depth(shape)) ** 3
    return max(lattice, 0.0) + max(1.0 - inscribed / shape.volume, 0.0)


@dataclass(frozen=True)
class Assembly:
    """A fixed arrangement as a backend builds it with its own contact search.

    Attributes
    ----------
    aggregate
        The aggregate the backend produced (``None`` if a ball missed).
    contact_error
        Largest abs(centre distance − 1) over the touching pairs of the arrangement, in
        units of the diameter (1).
    partners
        For each placed ball, the earlier balls the backend reported touching.
    """

    aggregate: Aggregate | None
    contact_error: float
    partners: tuple[tuple[int, ...], ...]


def assemble(
    backend: Backend,
    shape: Shape,
    arrangement: Arrangement,
    contact_tolerance: float = 1e-4,
) -> Assembly:
    """Place the balls of ``arrangement`` one by one with ``backend``'s contact search.

    Ball i starts far out on the line from the centroid of the balls already placed
    through its target centre, and moves back along it until the backend finds the
    first contact; in each of the arrangements above that contact is the target itself,
    so the centre distances of the touching pairs measure the backend's contact error.
    """
    target = arrangement.aggregate(shape)
    body = backend.prepare(shape)
    scene = backend.new_scene()
    scene.add(body, target.core)
    placed = [target.core]
    partners: list[tuple[int, ...]] = []
    worst = 0.0
    tolerance = contact_tolerance * shape.feret * target.core.scale
    reach = 4.0 * (float(np.linalg.norm(arrangement.centres, axis=1).max()) + 1.0)
    for index, goal in enumerate(target.particles, start=1):
        previous = np.mean([p.translation for p in placed], axis=0)
        direction = goal.translation - previous
        direction /= np.linalg.norm(direction)
        start = goal.translation + reach * direction
        contact = scene.first_contact(
            ContactQuery.one(
                body, goal.scale, goal.rotation, start, -direction, 2.0 * reach, tolerance
            )
        )
        if contact is None:
            return Assembly(None, math.inf, tuple(partners))
        position = start - contact.travel * direction
        for j in arrangement.contacts(index):
            gap = float(np.linalg.norm(position - placed[j].translation)) - 1.0
            worst = max(worst, abs(gap))
        placement = Placement(goal.shape, goal.scale, goal.rotation, position, contact.partners)
        scene.add(body, placement)
        placed.append(placement)
        partners.append(tuple(sorted(contact.partners)))
    return Assembly(Aggregate(placed[0], placed[1:]), worst, tuple(partners))


def menger_porosity(level: int) -> float:
    """Porosity of a Menger sponge of ``level`` inside its cube: 1 − (20/27)^n."""
    return 1.0 - (20.0 / 27.0) ** level
