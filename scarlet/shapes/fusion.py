"""One solid from a shape file made of several nearly touching bodies.

Some particle files are exported as separate bodies with hairline gaps between them (the
L-shape example: 8 bodies about 0.004 apart at a maximum length of 12). A particle must
be one solid: an aggregate of such particles prints as loose pieces. Bodies whose gaps
are all below :data:`FUSE_FRACTION` of the shape's maximum length are fused into one
solid: the gaps of a minimum spanning tree of the bodies are each bridged by a ball of
diameter :data:`NECK_FRACTION` of the maximum length about the bodies' closest points,
and everything is united (manifold3d). Farther bodies are
refused, with the gap, since no fusion would be faithful.
"""

from __future__ import annotations

import manifold3d
import numpy as np
import trimesh
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial import ConvexHull, cKDTree
from scipy.spatial.distance import pdist

from scarlet.errors import ShapeError

#: Bodies closer than this fraction of the maximum length are fused into one solid.
FUSE_FRACTION = 1e-3
#: Diameter of the neck that fuses two bodies, as a fraction of the maximum length.
NECK_FRACTION = 0.02


def _bodies(vertices: np.ndarray, faces: np.ndarray, body: np.ndarray) -> list[trimesh.Trimesh]:
    meshes = []
    for label in np.unique(body):
        used, local = np.unique(faces[body == label], return_inverse=True)
        meshes.append(trimesh.Trimesh(vertices[used], local.reshape(-1, 3), process=False))
    return meshes


def _closest(points: np.ndarray, mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """Closest points on the surface of ``mesh`` to ``points``, and their distances."""
    closest, distance, _ = trimesh.proximity.closest_point(mesh, points)
    return np.asarray(closest), np.asarray(distance)


def _surface_distance(points: np.ndarray, mesh: trimesh.Trimesh) -> np.ndarray:
    """Distance from each point to the surface of ``mesh``."""
    return _closest(points, mesh)[1]


def body_gaps(meshes: list[trimesh.Trimesh], limit: float) -> np.ndarray:
    """Surface gap between every pair of bodies (K, K), 0 on the diagonal.

    Gaps are measured from each body's vertices to the other's surface (both ways), for
    pairs whose vertex sets are within ``limit`` plus their longest edges (farther pairs
    get their vertex distance, which is then larger than ``limit`` anyway).
    """
    trees = [cKDTree(m.vertices) for m in meshes]
    edges = [float(m.edges_unique_length.max()) for m in meshes]
    gaps = np.zeros((len(meshes), len(meshes)))
    for a in range(len(meshes)):
        for b in range(a + 1, len(meshes)):
            distance = float(trees[b].query(meshes[a].vertices, k=1)[0].min())
            if distance < limit + edges[a] + edges[b]:
                distance = min(
                    float(_surface_distance(meshes[a].vertices, meshes[b]).min()),
                    float(_surface_distance(meshes[b].vertices, meshes[a]).min()),
                )
            gaps[a, b] = gaps[b, a] = distance
    return gaps


def _bridge(a: trimesh.Trimesh, b: trimesh.Trimesh, diameter: float) -> manifold3d.Manifold:
    """A ball of ``diameter`` joining two bodies where they are closest.

    A ball of ``diameter`` about the midpoint of the closest points of the two bodies
    (a vertex of one and its closest point on the other).
    """
    best = None
    for own, other in ((a, b), (b, a)):
        closest, distance = _closest(own.vertices, other)
        k = int(np.argmin(distance))
        if best is None or distance[k] < best[0]:
            best = (float(distance[k]), 0.5 * (own.vertices[k] + closest[k]))
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.5 * diameter)
    return manifold3d.Manifold.hull_points(np.asarray(ball.vertices) + best[1])


def fuse_bodies(
    vertices: np.ndarray, faces: np.ndarray, body: np.ndarray, source: str
) -> tuple[np.ndarray, np.ndarray, str]:
    """Fuse nearly touching bodies into one closed solid, or refuse.

    Parameters
    ----------
    vertices, faces
        The oriented closed mesh.
    body
        Body label of each face (two or more bodies).
    source
        File name for messages.

    Returns
    -------
    vertices, faces, note
        The fused solid and a note saying what was done.

    Raises
    ------
    ShapeError
        If the bodies cannot be joined by gaps below ``FUSE_FRACTION × size``.
    """
    hull = vertices[ConvexHull(vertices).vertices]
    size = float(pdist(hull).max())
    limit = FUSE_FRACTION * size
    meshes = _bodies(vertices, faces, body)
    gaps = body_gaps(meshes, limit)
    labels = np.unique(body)
    # The gaps that must be bridged to join all bodies: a minimum spanning tree.
    # (Zero weights mean "no edge" to scipy: touching bodies get a tiny positive one.)
    weights = np.where(gaps > 0, gaps, 1e-300)
    np.fill_diagonal(weights, 0.0)
    tree = minimum_spanning_tree(weights).tocoo()
    links = [(int(i), int(j), float(gaps[i, j])) for i, j in zip(tree.row, tree.col, strict=True)]
    widest = max(g for _, _, g in links)
    if widest >= limit:
        raise ShapeError(
            f"{source}: the mesh is {len(labels)} separate bodies and they do not all touch: "
            f"joining them needs a gap of {widest:.3g} ({widest / size:.2g} of the shape's "
            f"maximum length {size:.3g}; bodies closer than {FUSE_FRACTION:g} of it are fused). "
            "A particle must be one solid: join the bodies in a mesh tool, or use one body"
        )
    pieces = [
        manifold3d.Manifold(
            manifold3d.Mesh(
                vert_properties=np.ascontiguousarray(m.vertices, dtype=np.float32),
                tri_verts=np.ascontiguousarray(m.faces, dtype=np.uint32),
            )
        )
        for m in meshes
    ]
    pieces += [
        _bridge(meshes[i], meshes[j], max(NECK_FRACTION * size, 4.0 * gap)) for i, j, gap in links
    ]
    solid = manifold3d.Manifold.batch_boolean(pieces, manifold3d.OpType.Add)
    n_bodies = len(solid.decompose())
    if n_bodies != 1:
        raise ShapeError(
            f"{source}: the mesh is {len(labels)} separate bodies {widest:.3g} apart at most, "
            f"but fusing them left {n_bodies} bodies; join them in a mesh tool"
        )
    mesh = solid.to_mesh64()
    note = (
        f"fused {len(labels)} bodies into one solid (gaps up to {widest:.3g}, "
        f"{widest / size:.2g} of the maximum length; fused below {FUSE_FRACTION:g})"
    )
    return np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts, np.int64), note
