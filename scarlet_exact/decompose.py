"""Convex decomposition of shapes with CoACD, cached on disk.

FCL's fast, exact distance queries work on convex geometry, so a non-convex shape is
split into convex parts by CoACD (approximate convex decomposition driven by a concavity
threshold). Each part is then replaced by its own convex hull, wound outward. A convex
shape skips CoACD: its single part is the shape's hull, which is the mesh itself.

CoACD's preprocessing (a voxel remesh meant for open or self-intersecting input) is
always off: every :class:`~scarlet.shapes.shape.Shape` is already a closed volume, and the
remesh inflates it by about 4 %.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from importlib.metadata import version

import coacd
import manifold3d
import numpy as np

from scarlet.errors import ShapeError
from scarlet.files.cache import ArrayCache, cache_key
from scarlet.runtime import progress
from scarlet.shapes.fcl_geometry import oriented_hull
from scarlet.shapes.shape import Shape

#: Bump when the stored layout or the post-processing changes (invalidates old entries).
_FORMAT = "convex-parts-v4"


@dataclass(frozen=True, eq=False)
class ConvexParts:
    """Convex parts of a shape, in the shape's frame (centre of mass at the origin).

    Attributes
    ----------
    vertices
        One (V_k, 3) array of hull vertices per part.
    triangles
        One (F_k, 3) array per part: outward-wound hull triangles indexing its vertices.
    volumes
        Hull volume of each part, (K,).
    method
        ``"hull"`` (convex shape, one part) or ``"coacd"``.
    """

    vertices: tuple[np.ndarray, ...]
    triangles: tuple[np.ndarray, ...]
    volumes: np.ndarray
    method: str

    def __len__(self) -> int:
        return len(self.vertices)

    @cached_property
    def radius(self) -> float:
        """Largest distance of a part vertex from the origin (the centre of mass)."""
        return float(max(np.linalg.norm(v, axis=1).max() for v in self.vertices))

    @cached_property
    def union_volume(self) -> float:
        """Volume of the union of the parts (they may overlap one another)."""
        solids = [
            manifold3d.Manifold(
                manifold3d.Mesh(
                    vert_properties=np.ascontiguousarray(v, dtype=np.float32),
                    tri_verts=np.ascontiguousarray(t, dtype=np.uint32),
                )
            )
            for v, t in zip(self.vertices, self.triangles, strict=True)
        ]
        return float(manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add).volume())

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Flatten into the arrays stored in the cache."""
        return {
            "vertices": np.concatenate(self.vertices),
            "vertex_counts": np.array([len(v) for v in self.vertices], dtype=np.int64),
            "triangles": np.concatenate(self.triangles),
            "triangle_counts": np.array([len(t) for t in self.triangles], dtype=np.int64),
            "volumes": np.asarray(self.volumes, dtype=float),
            "method": np.array(self.method),
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> ConvexParts:
        """Rebuild from :meth:`to_arrays` output."""
        split_v = np.cumsum(arrays["vertex_counts"])[:-1]
        split_t = np.cumsum(arrays["triangle_counts"])[:-1]
        return cls(
            vertices=tuple(np.split(arrays["vertices"].astype(float), split_v)),
            triangles=tuple(np.split(arrays["triangles"].astype(np.int64), split_t)),
            volumes=arrays["volumes"].astype(float),
            method=str(arrays["method"]),
        )


def _hulls(pieces: list[np.ndarray], source: str) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Outward-wound hull of each point set; pieces with no volume are dropped.

    CoACD can emit slivers whose points are coplanar; they have no volume and cannot
    take part in a contact, so they are left out.
    """
    hulls = []
    for k, points in enumerate(pieces):
        try:
            hulls.append(oriented_hull(points, f"{source} (convex part {k})"))
        except ShapeError:
            continue
    if not hulls:
        raise ShapeError(f"{source}: the convex decomposition produced no part with volume")
    return hulls


def _violations(
    hulls: list[tuple[np.ndarray, np.ndarray, float]], points: np.ndarray, block: int = 4096
) -> np.ndarray:
    """(K, N): how far each point lies outside each part.

    The distance is the point's largest signed distance to the part's facet planes
    (≤ 0 inside).
    """
    out = np.empty((len(hulls), len(points)))
    for k, (v, t, _) in enumerate(hulls):
        normals = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        offsets = np.einsum("ij,ij->i", normals, v[t[:, 0]])
        for lo in range(0, len(points), block):
            out[k, lo : lo + block] = (points[lo : lo + block] @ normals.T - offsets).max(axis=1)
    return out


#: Directions whose hull, the octahedron, holds the unit ball once scaled by √3.
_OCTAHEDRON = np.sqrt(3.0) * np.vstack([np.eye(3), -np.eye(3)])


def covering_parts(pieces: list[np.ndarray], shape: Shape) -> ConvexParts:
    """Convex parts from CoACD's pieces, grown just enough to cover the mesh.

    CoACD returns its pieces with coordinates perturbed by about 1e-4 of the shape's
    size, so their hulls fall short of the surface in places and a particle could touch
    a part yet dent the real mesh. The shortfall δ is measured on every vertex, edge
    midpoint and triangle centroid of the mesh (how far it lies outside the nearest part,
    from the parts' facet planes), and every part is replaced by its Minkowski sum with
    an octahedron that holds the ball of radius 2δ. The parts then cover the mesh with
    a margin of twice the measured shortfall.
    """
    hulls = _hulls(pieces, shape.source)
    vertices = np.asarray(shape.mesh.vertices, dtype=float)
    faces = np.asarray(shape.mesh.faces, dtype=np.int64)
    corners = vertices[faces]
    samples = np.vstack(
        [
            vertices,
            0.5 * (corners + np.roll(corners, 1, axis=1)).reshape(-1, 3),
            corners.mean(axis=1),
        ]
    )
    shortfall = float(_violations(hulls, samples).min(axis=0).max())
    if shortfall > 0.0:
        offsets = 2.0 * shortfall * _OCTAHEDRON
        grown = [(v[:, None, :] + offsets[None, :, :]).reshape(-1, 3) for v, _, _ in hulls]
        hulls = _hulls(grown, shape.source)
    return ConvexParts(
        tuple(v for v, _, _ in hulls),
        tuple(t for _, t, _ in hulls),
        np.array([vol for _, _, vol in hulls]),
        "coacd",
    )


def run_coacd(shape: Shape, threshold: float, max_parts: int, seed: int) -> ConvexParts:
    """Decompose ``shape`` with CoACD (no cache).

    Parameters
    ----------
    shape
        A closed shape (preprocessing is therefore off).
    threshold
        CoACD concavity threshold (smaller: more parts, closer fit).
    max_parts
        Cap on the number of parts (CoACD's ``max_convex_hull``); -1 for no cap.
    seed
        Random seed of CoACD's tree search (same seed, same parts).
    """
    coacd.set_log_level("error")
    mesh = coacd.Mesh(
        np.asarray(shape.mesh.vertices, dtype=float), np.asarray(shape.mesh.faces, dtype=np.int64)
    )
    pieces = coacd.run_coacd(
        mesh,
        threshold=threshold,
        max_convex_hull=max_parts,
        preprocess_mode="off",
        seed=seed,
    )
    return covering_parts([np.asarray(points, dtype=float) for points, _ in pieces], shape)


def convex_parts(
    shape: Shape,
    threshold: float,
    max_parts: int,
    seed: int,
    cache: ArrayCache,
) -> ConvexParts:
    """Convex parts of ``shape``: its hull if it is convex, else CoACD's (cached).

    Parameters
    ----------
    shape
        The shape to decompose.
    threshold, max_parts, seed
        CoACD options (see :func:`run_coacd`); ignored for a convex shape.
    cache
        On-disk cache, keyed by the shape's content digest and the options.
    """
    if shape.convex:
        v, t, vol = oriented_hull(shape.hull_vertices, shape.source)
        return ConvexParts((v,), (t,), np.array([vol]), "hull")
    key = cache_key(
        _FORMAT, version("coacd"), shape.digest, float(threshold), int(max_parts), int(seed)
    )
    stored = cache.load(key)
    if stored is not None:
        return ConvexParts.from_arrays(stored)
    with progress.task(f"convex decomposition of {shape.spec.label}", total=1, unit="shape") as bar:
        parts = run_coacd(shape, threshold, max_parts, seed)
        bar.advance()
    cache.save(key, parts.to_arrays())
    return parts
