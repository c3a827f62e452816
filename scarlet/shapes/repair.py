"""Turn a triangle soup into a closed, outward-wound mesh, or say why it cannot be one.

Real STL files are often *nearly* closed: every triangle stores its own corners, float
round-off leaves corners that should coincide a few ulps apart, triangles are repeated
or collapse to a line, and windings disagree. :func:`closed_mesh` repairs exactly these
and only then decides:

1. corners closer than :func:`merge_tolerance` (10⁻⁶ of the bounding-box diagonal) are
   merged, transitively;
2. triangles with a repeated corner are dropped, so are exact repeats; a triangle paired
   with its own reverse (a zero-thickness wall) is dropped with its twin;
3. a hole bounded by exactly three edges (a missing triangle, which mesh generators
   drop when it looks degenerate) has one possible filling, so it is filled;
4. every edge must now be shared by exactly two triangles; if not, and ``repair`` was
   asked for, holes are filled with trimesh's :func:`trimesh.repair.fill_holes` (fan
   triangulation of every boundary loop) and steps 2–4 run again;
5. windings are made consistent on each body and every body is turned outward;
6. a mesh of several bodies is accepted only if they neither overlap nor nest (the
   volume of their union, from manifold3d, equals the sum of their volumes).

Every step is vectorised (numpy, scipy.sparse.csgraph, the kd-tree); nothing loops over
triangles in Python.
"""

from __future__ import annotations

import manifold3d
import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from scarlet.errors import ShapeError

RELATIVE_MERGE_TOLERANCE = 1e-6
FLOAT32_ULPS = 8.0
REPAIR_ADVICE = (
    "close it in a mesh tool (MeshLab 'Close Holes', Blender 3D-Print Toolbox, Meshmixer), "
    "or let scarlet try: set `repair = true` in the shape's config table "
    '(ShapeSpec params {"repair": True})'
)
NONMANIFOLD_ADVICE = (
    "fix it in a mesh tool (MeshLab 'Repair non Manifold Edges', Blender 'Select All by "
    "Trait > Non Manifold'), or separate bodies that touch along an edge"
)


def merge_tolerance(vertices: np.ndarray) -> float:
    """Distance below which two corners are taken to be the same vertex.

    10⁻⁶ of the bounding-box diagonal, and never less than 8 float32 ulps of the
    largest coordinate (STL stores float32, so a mesh far from the origin has coarser
    round-off). Real round-off gaps in the SCARLET-1.0 STLs are below 2·10⁻⁷ of the size;
    the closest distinct vertices are 5·10⁻⁵ of it.
    """
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    largest = float(np.abs(vertices).max())
    return max(RELATIVE_MERGE_TOLERANCE * diagonal, FLOAT32_ULPS * np.spacing(np.float32(largest)))


def merge_close_vertices(
    vertices: np.ndarray, faces: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray, int]:
    """Merge vertices closer than ``tolerance`` (transitively).

    Returns
    -------
    vertices, faces, n_gaps
        The merged mesh and how many distinct positions were merged into others
        (round-off gaps closed; exact duplicates are not counted).
    """
    unique, inverse = np.unique(vertices, axis=0, return_inverse=True)
    faces = inverse.reshape(-1)[faces]
    pairs = cKDTree(unique).query_pairs(tolerance, output_type="ndarray")
    n = len(unique)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    n_groups, labels = connected_components(graph, directed=False)
    # Each group is represented by its lowest-index member.
    first = np.full(n_groups, n, dtype=np.int64)
    np.minimum.at(first, labels, np.arange(n))
    return unique[first], labels[faces], n - n_groups


def drop_bad_faces(faces: np.ndarray) -> tuple[np.ndarray, dict[str, int]]:
    """Drop degenerate, repeated and self-cancelling triangles.

    A triangle with a repeated corner is degenerate. Triangles on the same three
    vertices are grouped; a group whose windings cancel (a triangle and its reverse: a
    zero-thickness wall) is dropped entirely, otherwise one triangle with the
    majority winding is kept.

    Returns
    -------
    faces, counts
        The kept triangles and the number dropped for each reason.
    """
    a, b, c = faces.T
    degenerate = (a == b) | (b == c) | (c == a)
    faces = faces[~degenerate]
    ordered = np.sort(faces, axis=1)
    # Winding of each triangle relative to its sorted corner order (+1 even, -1 odd).
    inversions = (faces[:, [0]] > faces[:, [1, 2]]).sum(axis=1) + (faces[:, 1] > faces[:, 2])
    sign = 1 - 2 * (inversions % 2)
    _, group, count = np.unique(ordered, axis=0, return_inverse=True, return_counts=True)
    group = group.reshape(-1)
    net = np.bincount(group, weights=sign).astype(np.int64)
    candidates = np.flatnonzero((net[group] != 0) & (sign == np.sign(net[group])))
    _, first = np.unique(group[candidates], return_index=True)
    keep = np.sort(candidates[first])
    cancelled = int(count[net == 0].sum())
    counts = {
        "degenerate": int(degenerate.sum()),
        "cancelled": cancelled,
        "repeated": len(faces) - len(keep) - cancelled,
    }
    return faces[keep], counts


def _edge_codes(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Directed edges (3F, 2), face by face, and one integer code per undirected edge."""
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    codes = edges.min(axis=1) * np.int64(n_vertices) + edges.max(axis=1)
    return edges, codes


def edge_defects(faces: np.ndarray, n_vertices: int) -> tuple[int, int]:
    """Number of open edges (one triangle) and non-manifold edges (more than two)."""
    _, codes = _edge_codes(faces, n_vertices)
    _, counts = np.unique(codes, return_counts=True)
    return int((counts == 1).sum()), int((counts > 2).sum())


def fill_triangle_holes(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, int]:
    """Add the missing triangle of every hole bounded by exactly three edges.

    Each new triangle runs against the boundary edge of its neighbour, so it continues
    the neighbour's winding.

    Returns
    -------
    faces, n_filled
        The triangles with the fillings appended, and how many were added.
    """
    edges, codes = _edge_codes(faces, n_vertices)
    unique, counts = np.unique(codes, return_counts=True)
    boundary = edges[np.isin(codes, unique[counts == 1])]
    if len(boundary) < 3:
        return faces, 0
    loop_vertices, local = np.unique(boundary.T, return_inverse=True)
    local = local.reshape(2, -1)
    size = len(loop_vertices)
    graph = coo_matrix((np.ones(local.shape[1]), (local[0], local[1])), shape=(size, size))
    n_loops, loop = connected_components(graph, directed=False)
    edge_loop = loop[local[0]]
    n_edges = np.bincount(edge_loop, minlength=n_loops)
    n_corners = np.bincount(loop, minlength=n_loops)
    corner_sum = np.bincount(loop, weights=loop_vertices, minlength=n_loops).astype(np.int64)
    triangular = np.flatnonzero((n_edges == 3) & (n_corners == 3))
    _, first_edge = np.unique(edge_loop, return_index=True)
    start, end = boundary[first_edge[triangular]].T
    third = corner_sum[triangular] - start - end
    new_faces = np.stack([end, start, third], axis=1)
    return np.concatenate([faces, new_faces]), len(new_faces)


def _describe_defects(n_open: int, n_nonmanifold: int) -> str:
    parts = []
    if n_open:
        parts.append(
            f"{n_open} open edge{'s' * (n_open != 1)} (holes or gaps: edges of one triangle)"
        )
    if n_nonmanifold:
        parts.append(
            f"{n_nonmanifold} non-manifold edge{'s' * (n_nonmanifold != 1)} "
            "(shared by more than two triangles)"
        )
    return " and ".join(parts)


def orient_bodies(
    vertices: np.ndarray, faces: np.ndarray, source: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Make windings consistent and every body outward, on a mesh whose edges all pair up.

    Orientation is propagated through a doubled face graph: node f keeps triangle f's
    winding, node f+F flips it; two triangles sharing an edge in the same direction link
    (f, g+F), in opposite directions (f, g). A body is orientable iff f and f+F fall in
    different components.

    Returns
    -------
    faces, body, volumes, n_flipped
        Re-wound triangles, the body index of each, each body's volume, and how many
        triangles were flipped.

    Raises
    ------
    ShapeError
        If a body is one-sided (non-orientable) or encloses no volume.
    """
    n_faces = len(faces)
    edges, codes = _edge_codes(faces, len(vertices))
    order = np.argsort(codes, kind="stable").reshape(-1, 2)
    first, second = order[:, 0], order[:, 1]
    same_direction = edges[first, 0] == edges[second, 0]
    face_a, face_b = first // 3, second // 3
    partner = np.where(same_direction, face_b + n_faces, face_b)
    rows = np.concatenate([face_a, face_a + n_faces])
    cols = np.concatenate([partner, (partner + n_faces) % (2 * n_faces)])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * n_faces, 2 * n_faces))
    _, labels = connected_components(graph, directed=False)
    kept, flipped = labels[:n_faces], labels[n_faces:]
    if np.any(kept == flipped):
        raise ShapeError(
            f"{source}: the surface is one-sided (non-orientable, like a Möbius strip), "
            "so it bounds no volume; fix it in a mesh tool"
        )
    lower = np.minimum(kept, flipped)
    flip = kept != lower
    _, body = np.unique(lower, return_inverse=True)
    faces = np.where(flip[:, None], faces[:, ::-1], faces)
    centred = vertices - vertices.mean(axis=0)
    corners = centred[faces]
    signed = np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])) / 6.0
    volumes = np.bincount(body, weights=signed)
    inward = volumes < 0
    faces = np.where(inward[body][:, None], faces[:, ::-1], faces)
    volumes = np.abs(volumes)
    flat = volumes <= 1e-12 * float(np.ptp(vertices, axis=0).max()) ** 3
    if flat.any():
        what = (
            "the mesh encloses"
            if len(volumes) == 1
            else f"{int(flat.sum())} of its {len(volumes)} bodies enclose"
        )
        raise ShapeError(f"{source}: {what} no volume (flat or degenerate)")
    return faces, body, volumes, int((flip ^ inward[body]).sum())


def check_bodies_disjoint(
    vertices: np.ndarray, faces: np.ndarray, body: np.ndarray, volumes: np.ndarray, source: str
) -> None:
    """Refuse a multi-body mesh whose bodies overlap or nest (union volume < sum)."""
    if len(volumes) < 2:
        return
    # Give each body its own copy of shared vertices, so bodies touching at a corner stay
    # separate manifolds for manifold3d.
    keys, new_faces = np.unique(
        body[:, None] * np.int64(len(vertices)) + faces, return_inverse=True
    )
    mesh = manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(vertices[keys % len(vertices)], dtype=np.float64),
        tri_verts=np.ascontiguousarray(new_faces.reshape(-1, 3), dtype=np.uint64),
    )
    solid = manifold3d.Manifold(mesh)
    if solid.status() != manifold3d.Error.NoError:
        raise ShapeError(f"{source}: the mesh is not a valid closed manifold ({solid.status()})")
    union = manifold3d.Manifold.batch_boolean(solid.decompose(), manifold3d.OpType.Add).volume()
    total = float(volumes.sum())
    if union < total * (1.0 - 1e-6):
        raise ShapeError(
            f"{source}: the mesh has {len(volumes)} separate bodies that overlap or lie inside "
            f"one another (their volumes add up to {total:.6g}, their union is {union:.6g}); "
            "a shape must be one solid without inner shells: join the bodies with a boolean "
            "union in a mesh tool, or delete the inner ones"
        )


def closed_mesh(
    vertices: np.ndarray, faces: np.ndarray, source: str, repair: bool = False
) -> tuple[trimesh.Trimesh, tuple[str, ...]]:
    """Clean a triangle soup into a closed, outward-wound mesh (see the module docstring).

    Parameters
    ----------
    vertices, faces
        The mesh as read, (V, 3) floats and (F, 3) vertex indices.
    source
        Name of the file, for messages.
    repair
        Fill holes if the cleaned mesh is still open.

    Returns
    -------
    mesh, notes
        The closed mesh and a human-readable list of what was changed.

    Raises
    ------
    ShapeError
        If the mesh is empty, has non-finite coordinates or bad indices, stays open or
        non-manifold, is one-sided, flat, or made of overlapping bodies.
    """
    vertices = np.asarray(vertices, dtype=float).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        raise ShapeError(f"{source}: the mesh has no triangles")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise ShapeError(
            f"{source}: {int(bad.sum())} of {len(vertices)} vertices have NaN or infinite "
            "coordinates; re-export the mesh"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ShapeError(f"{source}: triangles refer to vertices that do not exist")
    notes = []
    tolerance = merge_tolerance(vertices[np.unique(faces)])
    vertices, faces, n_gaps = merge_close_vertices(vertices, faces, tolerance)
    if n_gaps:
        notes.append(f"merged {n_gaps} vertices closer than {tolerance:.3g} (round-off gaps)")
    faces = _drop_faces(faces, notes, source)
    n_open, n_nonmanifold = edge_defects(faces, len(vertices))
    if n_open or n_nonmanifold:
        defects = _describe_defects(n_open, n_nonmanifold)
        n_before = len(faces)
        faces, _ = fill_triangle_holes(faces, len(vertices))
        if repair:
            patched = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
            trimesh.repair.fill_holes(patched, use_fan=True)
            faces = np.asarray(patched.faces, dtype=np.int64)
        n_added = len(faces) - n_before
        faces = _drop_faces(faces, notes, source)
        remaining = edge_defects(faces, len(vertices))
        if remaining != (0, 0) and repair:
            raise ShapeError(
                f"{source}: the mesh had {defects}; after filling holes it still has "
                f"{_describe_defects(*remaining)}, so it is not a closed volume. "
                "Repair it in a mesh tool (MeshLab, Blender 3D-Print Toolbox, Meshmixer)"
            )
        if remaining != (0, 0):
            advice = REPAIR_ADVICE if n_open else NONMANIFOLD_ADVICE
            raise ShapeError(
                f"{source}: the mesh is not a closed volume: it has {defects} after merging "
                f"vertices closer than {tolerance:.3g}; {advice}"
            )
        if repair:
            notes.append(f"repair: closed {n_open} open edges with {n_added} new triangles")
        else:
            notes.append(f"filled {n_added} missing triangles (holes bounded by three edges)")
    used, faces = np.unique(faces, return_inverse=True)
    vertices, faces = vertices[used], faces.reshape(-1, 3)
    faces, body, volumes, n_flipped = orient_bodies(vertices, faces, source)
    if n_flipped:
        notes.append(f"re-wound {n_flipped} triangles so that all normals point outward")
    check_bodies_disjoint(vertices, faces, body, volumes, source)
    if len(volumes) > 1:
        from scarlet.shapes.fusion import fuse_bodies

        vertices, faces, note = fuse_bodies(vertices, faces, body, source)
        notes.append(note)
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False), tuple(notes)


def _drop_faces(faces: np.ndarray, notes: list[str], source: str) -> np.ndarray:
    """:func:`drop_bad_faces`, recording what went in ``notes``; refuse if none are left."""
    faces, counts = drop_bad_faces(faces)
    if len(faces) == 0:
        raise ShapeError(
            f"{source}: no triangles are left after merging coincident vertices and removing "
            "degenerate and back-to-back triangles: the mesh is flat or degenerate"
        )
    labels = {
        "degenerate": "degenerate triangles",
        "repeated": "repeated triangles",
        "cancelled": "triangles in back-to-back pairs (zero-thickness walls)",
    }
    for key, n in counts.items():
        if n:
            notes.append(f"removed {n} {labels[key]}")
    return faces
