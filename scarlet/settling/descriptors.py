"""Shape descriptors of an aggregate as the drag literature defines them.

The principal extents follow Bagheri et al. (2015, Powder Technol. 270, 141-153) and
Bagheri & Bonadonna (2016): L is the longest caliper length of the body, I the longest
caliper length perpendicular to L, and S the caliper length perpendicular to both. From
them come the elongation e = I/L and the flatness f = S/I. The body the drag laws see is
the envelope (the convex hull whose volume gives the porosity): its volume-equivalent
diameter d_eq = (6V/π)^(1/3), surface area A and Wadell sphericity Ψ = π·d_eq²/A, and
its mean projected area over all orientations, which for a convex body is A/4 (Cauchy's
surface-area formula). For a non-convex solid the mean projected area has no closed
form and :func:`mean_projected_area` samples it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from scarlet.errors import ScarletError

#: Rows of the pairwise-distance blocks of the caliper search (memory ~ rows × points).
_BLOCK_ROWS = 1024


@dataclass(frozen=True)
class Descriptors:
    """Shape descriptors of one body (lengths in the body's unit).

    Attributes
    ----------
    length, width, thickness
        L ≥ I ≥ S: the longest caliper, the longest caliper perpendicular to it, and the
        caliper perpendicular to both.
    elongation, flatness
        e = I/L and f = S/I.
    volume
        Volume of the envelope (convex hull).
    equivalent_diameter
        d_eq = (6V/π)^(1/3), the diameter of the sphere of the envelope's volume.
    surface_area
        Surface area of the envelope.
    sphericity
        Wadell's sphericity Ψ = π·d_eq² / A (1 for a sphere).
    projected_area
        Mean projected area of the envelope over orientations (A/4, Cauchy).
    """

    length: float
    width: float
    thickness: float
    elongation: float
    flatness: float
    volume: float
    equivalent_diameter: float
    surface_area: float
    sphericity: float
    projected_area: float

    @classmethod
    def of(
        cls, length: float, width: float, thickness: float, volume: float, surface_area: float
    ) -> Descriptors:
        """The descriptors of a convex body from its extents, volume and surface area."""
        diameter = (6.0 * volume / math.pi) ** (1.0 / 3.0)
        return cls(
            length=length,
            width=width,
            thickness=thickness,
            elongation=width / length,
            flatness=thickness / width,
            volume=volume,
            equivalent_diameter=diameter,
            surface_area=surface_area,
            sphericity=math.pi * diameter**2 / surface_area,
            projected_area=surface_area / 4.0,
        )

    def scaled(self, factor: float) -> Descriptors:
        """The descriptors of the same body scaled by ``factor`` (lengths × factor)."""
        return Descriptors(
            self.length * factor,
            self.width * factor,
            self.thickness * factor,
            self.elongation,
            self.flatness,
            self.volume * factor**3,
            self.equivalent_diameter * factor,
            self.surface_area * factor**2,
            self.sphericity,
            self.projected_area * factor**2,
        )

    def to_dict(self) -> dict[str, float]:
        """Plain numbers by field name."""
        return asdict(self)

    @classmethod
    def from_dict(cls, values: Mapping[str, float]) -> Descriptors:
        """The descriptors of :meth:`to_dict` (extra keys are ignored)."""
        return cls(**{name: float(values[name]) for name in cls.__dataclass_fields__})


def _hull(points: np.ndarray) -> ConvexHull:
    try:
        return ConvexHull(points)
    except (QhullError, ValueError):
        raise ScarletError(
            f"the envelope of {len(points)} points has no volume (flat or degenerate): "
            "shape descriptors need a solid body"
        ) from None


def farthest_pair(points: np.ndarray) -> tuple[int, int, float]:
    """Indices and distance of the two points farthest apart (exact).

    A farthest-point sweep gives a lower bound D₀ on the diameter. With c the centre of
    the bounding box and R the largest distance from it, a point closer to c than
    D₀ − R cannot be an end of a pair longer than D₀, so only the points beyond are
    compared, pair by pair in blocks (matrix products).

    Parameters
    ----------
    points
        (N, d) points; pass hull vertices only (only they can realise the maximum).
    """
    pts = np.asarray(points, dtype=float)
    pts = pts - 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    reach = np.linalg.norm(pts, axis=1)
    i = int(np.argmax(reach))
    j = int(np.argmax(np.linalg.norm(pts - pts[i], axis=1)))
    bound = float(np.linalg.norm(pts[i] - pts[j]))
    candidates = np.flatnonzero(reach >= (bound - reach.max()) * (1.0 - 1e-12))
    sub = pts[candidates]
    norms = np.einsum("ij,ij->i", sub, sub)
    best = (i, j, bound * bound)
    for start in range(0, len(sub), _BLOCK_ROWS):
        block = sub[start : start + _BLOCK_ROWS]
        d2 = norms[start : start + len(block), None] + norms[None, :] - 2.0 * block @ sub.T
        a, b = np.unravel_index(np.argmax(d2), d2.shape)
        if d2[a, b] > best[2]:
            best = (int(candidates[start + a]), int(candidates[b]), float(d2[a, b]))
    i, j, _ = best
    return i, j, float(np.linalg.norm(pts[i] - pts[j]))


def _plane_basis(normal: np.ndarray) -> np.ndarray:
    """Two orthonormal vectors perpendicular to the unit vector ``normal`` (2, 3)."""
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    first = np.cross(normal, helper)
    first /= np.linalg.norm(first)
    return np.stack([first, np.cross(normal, first)])


def principal_extents(points: np.ndarray) -> tuple[float, float, float]:
    """L, I and S of the convex hull of ``points`` (see the module docstring).

    L is the exact diameter of the point set. I is the exact diameter of the points
    projected onto the plane perpendicular to L, and S the extent along the direction
    perpendicular to both.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    vertices = pts[_hull(pts).vertices]
    i, j, length = farthest_pair(vertices)
    along = (vertices[j] - vertices[i]) / length
    basis = _plane_basis(along)
    flat = vertices @ basis.T
    try:
        flat_vertices = flat[ConvexHull(flat).vertices]
    except QhullError:  # the projection is a segment: every point is a candidate
        flat_vertices = flat
    a, b, width = farthest_pair(flat_vertices)
    across = (flat_vertices[b] - flat_vertices[a]) / width
    third = np.cross(along, across @ basis)
    thickness = float(np.ptp(vertices @ third))
    return float(length), float(width), thickness


def envelope_descriptors(points: np.ndarray) -> Descriptors:
    """Shape descriptors of the convex hull of ``points`` (N, 3).

    Raises
    ------
    ScarletError
        If the points span no volume.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    hull = _hull(pts)
    length, width, thickness = principal_extents(pts[hull.vertices])
    return Descriptors.of(length, width, thickness, float(hull.volume), float(hull.area))


def fibonacci_directions(count: int) -> np.ndarray:
    """``count`` unit vectors spread evenly over the sphere (Fibonacci lattice), (count, 3)."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * k
    ring = np.sqrt(1.0 - z**2)
    return np.column_stack([ring * np.cos(azimuth), ring * np.sin(azimuth), z])


def mean_projected_area(
    meshes: Iterable[trimesh.Trimesh], n_directions: int = 64, resolution: int = 160
) -> tuple[float, float]:
    """Mean projected (shadow) area of a possibly non-convex solid over orientations.

    For each of ``n_directions`` Fibonacci directions, a square grid of
    ``resolution × resolution`` parallel rays covering the solid's bounding sphere is
    cast, and the shadow is the fraction of rays that hit a triangle times the grid's
    area. The mean over directions estimates the orientation average; the returned
    uncertainty is the grid's resolution error (one cell per boundary cell).

    Parameters
    ----------
    meshes
        The solid's surfaces (e.g. every placed particle); overlaps are counted once.

    Returns
    -------
    area, uncertainty
        In the meshes' unit squared.
    """
    mesh = trimesh.util.concatenate(list(meshes))
    centre = mesh.bounding_sphere.primitive.center
    radius = float(np.linalg.norm(mesh.vertices - centre, axis=1).max()) * (1.0 + 1e-6)
    cell = 2.0 * radius / resolution
    offsets = (np.arange(resolution) + 0.5) * cell - radius
    grid_u, grid_v = (g.ravel() for g in np.meshgrid(offsets, offsets))
    areas, edges = [], []
    for direction in fibonacci_directions(n_directions):
        basis = _plane_basis(direction)
        origins = centre - 2.0 * radius * direction + grid_u[:, None] * basis[0]
        origins = origins + grid_v[:, None] * basis[1]
        hits = mesh.ray.intersects_any(origins, np.broadcast_to(direction, origins.shape))
        mask = hits.reshape(resolution, resolution)
        areas.append(mask.sum() * cell**2)
        boundary = np.count_nonzero(np.diff(mask, axis=0)) + np.count_nonzero(np.diff(mask, axis=1))
        edges.append(0.5 * boundary * cell**2)
    return float(np.mean(areas)), float(np.mean(edges))
