"""One watertight, printable solid from the placed meshes of an aggregate.

The solid is the manifold3d boolean union (``batch_boolean``, ``Add``) of every placed
mesh. Particles that only touch — the exact backend leaves a gap between zero and the
contact tolerance — would stay separate bodies or meet in zero-thickness pinch points,
which a slicer cannot print. With a bond b > 0 every contact gets a neck of real
thickness: a capsule (the convex hull of two balls) of diameter b × (maximum length of
the smaller particle), joining the exact closest points of the two surfaces
(:mod:`scarlet_exact.proximity`). Each ball is centred on a surface point, so it reaches
into both solids whatever the gap, and the capsule's surface crosses theirs rather than
running along it. Contacts are the pairs recorded when the aggregate was built plus any
pair of surfaces closer than the neck diameter.

The report checks the result as a slicer sees the STL (float32 coordinates, vertices at
the same position merged): every edge shared by exactly two faces with opposite
orientation (watertight), no vertex shared by parts that only touch (pinch points), one
connected body; it also gives volume, genus and triangle count, and says in plain words
why a result is not printable.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import manifold3d
import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, cKDTree

from scarlet import atomic
from scarlet.aggregate import Aggregate, ShapeSpec
from scarlet.errors import ConfigError, ShapeError
from scarlet.meshes import decimated
from scarlet.shapes import Shape, feret_diameter
from scarlet_exact.proximity import PlacedSurface, Surface, closest_points

#: Edges shorter than this many float32 steps (at the largest coordinate) are collapsed.
_STL_ULPS = 4.0
#: Unit-sphere points whose hull, shifted to both ends, makes a capsule.
_BALL = np.asarray(trimesh.creation.icosphere(subdivisions=2).vertices, dtype=float)


@dataclass(frozen=True)
class PrintReport:
    """What a printable export produced, and whether a printer can use it.

    Attributes
    ----------
    path
        The STL written (``None`` if nothing was written).
    printable
        True when the solid is watertight, has no pinch points and is one body.
    reasons
        Why it is not printable, in plain words (empty when it is).
    watertight
        Every edge of the STL (merged at equal positions) bounds exactly two faces of
        opposite orientation.
    n_bodies
        Connected bodies in the union.
    pinch_points
        Vertices where parts meet with zero thickness (one position, several vertices).
    volume
        Volume of the printed solid (particles, their overlaps counted once, and necks).
    genus
        Number of handles (through-holes), summed over the bodies.
    n_triangles
        Triangles in the STL.
    n_particles
        Meshes united.
    n_bonds
        Necks added at contacts.
    bond
        Neck diameter as a fraction of the smaller particle's maximum length.
    particle_volume
        Sum of the particle mesh volumes (after decimation).
    overlap_volume
        Volume where the particle meshes interpenetrate: their volume sum minus the
        volume of their union (zero for an exact-backend aggregate; positive for a
        sphere-backend one, where only the spheres touched).
    notes
        Changes made on the way (e.g. decimation skipped for a mesh it would break).
    """

    path: str | None
    printable: bool
    reasons: tuple[str, ...]
    watertight: bool
    n_bodies: int
    pinch_points: int
    volume: float
    genus: int
    n_triangles: int
    n_particles: int
    n_bonds: int
    bond: float
    particle_volume: float
    overlap_volume: float
    notes: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON-friendly values (for ``metrics.json``)."""
        out = asdict(self)
        out["reasons"] = list(self.reasons)
        out["notes"] = list(self.notes)
        return out


def _solid(vertices: np.ndarray, faces: np.ndarray, label: str) -> manifold3d.Manifold:
    """A manifold3d solid from a closed triangle mesh, or a ShapeError naming ``label``."""
    points = np.asarray(vertices, dtype=float)
    tri = np.asarray(faces)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise ShapeError(f"{label}: the mesh has no usable vertices (shape {points.shape})")
    if tri.ndim != 2 or tri.shape[1] != 3 or len(tri) < 4:
        raise ShapeError(f"{label}: the mesh needs an (M, 3) triangle array with M ≥ 4")
    if not np.issubdtype(tri.dtype, np.integer) or tri.min() < 0 or tri.max() >= len(points):
        raise ShapeError(f"{label}: triangle indices are not integers in [0, {len(points)})")
    if not np.isfinite(points).all():
        raise ShapeError(f"{label}: NaN or infinite vertex coordinates")
    solid = manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=np.ascontiguousarray(points, dtype=np.float32),
            tri_verts=np.ascontiguousarray(tri, dtype=np.uint32),
        )
    )
    status = solid.status()
    if status != manifold3d.Error.NoError:
        raise ShapeError(
            f"{label}: manifold3d cannot use this mesh ({status.name}); it must be a closed, "
            "consistently wound surface without duplicate or degenerate triangles"
        )
    return solid


def _affine(scale: float, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """The 3×4 matrix of ``p -> rotation @ (scale * p) + translation``."""
    return np.column_stack([scale * np.asarray(rotation, dtype=float), translation])


def _capsule(a: np.ndarray, b: np.ndarray, radius: float) -> manifold3d.Manifold:
    """Convex hull of the balls of ``radius`` about ``a`` and ``b``."""
    ball = radius * _BALL
    return manifold3d.Manifold.hull_points(np.vstack([ball + a, ball + b]))


def _near_pairs(surfaces: Sequence[PlacedSurface], reach: np.ndarray) -> set[tuple[int, int]]:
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


def _bridges(
    surfaces: Sequence[PlacedSurface],
    sizes: np.ndarray,
    labels: Sequence[str],
    contacts: set[tuple[int, int]],
    bond: float,
) -> list[manifold3d.Manifold]:
    """Necks for the recorded contacts and for every pair closer than the neck width."""
    if bond <= 0.0:
        return []
    necks = bond * sizes
    wanted = {pair: np.inf for pair in contacts}
    for i, j in _near_pairs(surfaces, necks):
        wanted.setdefault((i, j), float(min(necks[i], necks[j])))
    solids = []
    for (i, j), search in sorted(wanted.items()):
        found = closest_points(
            surfaces[i], surfaces[j], search, source=f"{labels[i]} / {labels[j]}"
        )
        if found is None:
            continue
        _, point_i, point_j = found
        solids.append(_capsule(point_i, point_j, 0.5 * float(min(necks[i], necks[j]))))
    return solids


def stl_surface(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh as an STL stores it: float32 coordinates, vertices at equal positions
    merged, and the triangles that rounding collapsed (two equal corners) dropped.

    A boolean union has sliver edges far shorter than float32 resolution where surfaces
    cross; rounding collapses them, and the triangles around a collapsed edge vanish.

    Returns
    -------
    vertices, faces, merged
        The float32 vertices, the triangles indexing them, and the indices of the
        vertices that several input vertices were merged into (the only places where a
        surface that was a 2-manifold can have become pinched).
    """
    rounded = np.ascontiguousarray(vertices, dtype=np.float32)
    # Rows compared as 12-byte strings: exact float32 equality, faster than axis=0.
    _, first, inverse, counts = np.unique(
        rounded.view(np.dtype((np.void, 12))).ravel(),
        return_index=True,
        return_inverse=True,
        return_counts=True,
    )
    tri = inverse.reshape(-1)[np.asarray(faces, dtype=np.int64)]
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])
    return rounded[first], _cancel_fins(tri[keep]), np.flatnonzero(counts > 1)


def _cancel_fins(tri: np.ndarray) -> np.ndarray:
    """Drop pairs of triangles on the same three vertices with opposite orientation.

    Such a pair encloses no volume: it is what remains of a sliver flattened by rounding.
    """
    ordered = np.sort(tri, axis=1)
    _, group, size = np.unique(ordered, axis=0, return_inverse=True, return_counts=True)
    group = group.reshape(-1)
    twins = np.flatnonzero(size[group] > 1)
    if len(twins) == 0:
        return tri
    # Orientation: +1 if the triangle is an even permutation of its sorted corners.
    low = np.argmin(tri[twins], axis=1)
    sign = np.where(tri[twins, (low + 1) % 3] == ordered[twins, 1], 1, -1)
    drop = np.zeros(len(tri), dtype=bool)
    for g in np.unique(group[twins]):  # a handful of groups, not a loop over triangles
        mine = group[twins] == g
        members, signs = twins[mine], sign[mine]
        surplus = int(signs.sum())
        drop[members] = True
        drop[members[signs == np.sign(surplus)][: abs(surplus)]] = False
    return tri[~drop]


def surface_defects(
    faces: np.ndarray, n_vertices: int, suspects: np.ndarray | None = None
) -> tuple[int, int]:
    """Defects of a closed surface that a slicer cannot repair unambiguously.

    Parameters
    ----------
    faces
        (M, 3) triangles.
    n_vertices
        Number of vertices they index.
    suspects
        Vertices to test for pinches (default: all).

    Returns
    -------
    bad_edges, pinch_vertices
        Directed edges without exactly one opposite partner (0 when every edge bounds
        exactly two faces of opposite orientation: watertight), and vertices whose
        faces form more than one fan (parts meeting at a point).
    """
    tri = np.asarray(faces, dtype=np.int64)
    n = np.int64(max(n_vertices, 1))
    start, end = tri.reshape(-1), np.roll(tri, -1, axis=1).reshape(-1)
    directed = np.sort(start * n + end)
    repeated = int((directed[1:] == directed[:-1]).sum())
    reverse = end * n + start
    found = np.searchsorted(directed, reverse).clip(max=len(directed) - 1)
    bad_edges = repeated + int((directed[found] != reverse).sum())
    # The faces around a vertex v form one fan iff its link is connected: join, for every
    # corner at v, the nodes (v, next corner) and (v, previous corner).
    previous = np.roll(tri, 1, axis=1).reshape(-1)
    corners = (
        np.arange(len(start)) if suspects is None else np.flatnonzero(np.isin(start, suspects))
    )
    if len(corners) == 0:
        return bad_edges, 0
    keys, node = np.unique(
        np.concatenate([start[corners] * n + end[corners], start[corners] * n + previous[corners]]),
        return_inverse=True,
    )
    m = len(corners)
    link = coo_matrix((np.ones(m), (node[:m], node[m:])), shape=(len(keys), len(keys)))
    _, label = connected_components(link, directed=False)
    fans = np.unique(np.column_stack([keys // n, label]), axis=0)[:, 0]
    pinches = int((np.bincount(fans) > 1).sum())
    return bad_edges, pinches


def _unite(
    particles: Sequence[manifold3d.Manifold],
    bridges: Sequence[manifold3d.Manifold],
    path: Path,
    bond: float,
    notes: Sequence[str],
) -> PrintReport:
    """Union, check, write the STL atomically, and report."""
    particle_volume = float(sum(p.volume() for p in particles))
    union = manifold3d.Manifold.batch_boolean(list(particles), manifold3d.OpType.Add)
    overlap = max(particle_volume - float(union.volume()), 0.0)
    if bridges:
        union = manifold3d.Manifold.batch_boolean([union, *bridges], manifold3d.OpType.Add)
    # Collapse the union's sliver edges below float32 resolution in double precision,
    # where manifold3d keeps the surface consistent, before rounding for the STL.
    reach = max(float(np.abs(np.asarray(union.bounding_box())).max()), 1e-30)
    union = union.simplify(_STL_ULPS * reach * float(np.finfo(np.float32).eps))
    mesh = union.to_mesh64()
    vertices, faces, merged = stl_surface(
        np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)
    )
    bodies = union.decompose()
    bad_edges, pinches = surface_defects(faces, len(vertices), merged)
    volume = float(union.volume())
    reasons = []
    if len(bodies) > 1:
        why = (
            "contacts are not bonded (bond = 0)"
            if bond == 0.0
            else "some particles are joined to nothing"
        )
        reasons.append(f"{len(bodies)} separate bodies: {why}")
    if bad_edges:
        reasons.append(f"not watertight: {bad_edges} edges not shared by exactly two faces")
    if pinches:
        reasons.append(
            f"{pinches} pinch points where parts meet with zero thickness (use a bond > 0)"
        )
    if not volume > 0.0:
        reasons.append("the solid is empty")
    with atomic.atomic_path(path) as tmp:
        trimesh.Trimesh(vertices, faces, process=False).export(tmp, file_type="stl")
    return PrintReport(
        path=str(path),
        printable=not reasons,
        reasons=tuple(reasons),
        watertight=bad_edges == 0,
        n_bodies=len(bodies),
        pinch_points=pinches,
        volume=volume,
        genus=int(sum(body.genus() for body in bodies)),
        n_triangles=len(faces),
        n_particles=len(particles),
        n_bonds=len(bridges),
        bond=float(bond),
        particle_volume=particle_volume,
        overlap_volume=overlap,
        notes=tuple(notes),
    )


def _check_bond(bond: float) -> float:
    if not 0.0 <= bond < 1.0:
        raise ConfigError(f"[exact] bond = {bond!r}: must be in [0, 1) (0: no bonding necks)")
    return float(bond)


def export_printable(
    meshes: Sequence[trimesh.Trimesh],
    path: str | Path,
    bond: float = 0.01,
    decimate: int = 0,
    contacts: Sequence[tuple[int, int]] = (),
) -> PrintReport:
    """Unite placed meshes into one STL solid and report whether it is printable.

    Parameters
    ----------
    meshes
        Closed meshes in world position (e.g. :func:`scarlet.meshes.placed_meshes`).
    path
        The STL file to write (atomically).
    bond
        Neck diameter at each contact, as a fraction of the smaller particle's maximum
        length; 0 adds no necks.
    decimate
        Target triangle count per mesh before the union (0: keep every triangle).
    contacts
        Index pairs of meshes known to touch (they get a neck whatever their gap).

    Raises
    ------
    ShapeError
        If a mesh is malformed or manifold3d rejects it (the message names it).
    """
    bond = _check_bond(bond)
    labels = [f"mesh {k}" for k in range(len(meshes))]
    solids, surfaces, notes = [], [], []
    for label, mesh in zip(labels, meshes, strict=True):
        vertices, faces, note = decimated(
            np.asarray(mesh.vertices, dtype=float),
            np.asarray(mesh.faces),
            decimate,
            label,
            "[exact] decimate",
        )
        if note:
            notes.append(note)
        solids.append(_solid(vertices, faces, label))
        surfaces.append(PlacedSurface(Surface(vertices, faces), 1.0, np.eye(3), np.zeros(3)))
    sizes = np.array(
        [feret_diameter(s.vertices[ConvexHull(s.vertices).vertices]) for s in surfaces]
    )
    pairs = {(min(i, j), max(i, j)) for i, j in contacts if i != j}
    bridges = _bridges(surfaces, sizes, labels, pairs, bond)
    return _unite(solids, bridges, Path(path), bond, notes)


def export_aggregate(
    aggregate: Aggregate,
    shapes: Mapping[ShapeSpec, Shape],
    path: str | Path,
    bond: float = 0.01,
    decimate: int = 0,
) -> PrintReport:
    """Write the printable STL of an aggregate (from any backend) and report on it.

    Each distinct shape is converted (and decimated) once and placed by its transform;
    the contacts recorded in the placements get necks (see :func:`export_printable`).

    Parameters
    ----------
    aggregate
        The placements (e.g. :meth:`Aggregate.load` of a saved output folder).
    shapes
        The loaded shape of every spec used.
    path, bond, decimate
        As in :func:`export_printable`.
    """
    bond = _check_bond(bond)
    base: dict[ShapeSpec, tuple[manifold3d.Manifold, Surface]] = {}
    notes = []
    for spec in aggregate.shapes():
        shape = shapes[spec]
        vertices, faces, note = decimated(
            np.asarray(shape.mesh.vertices, dtype=float),
            np.asarray(shape.mesh.faces),
            decimate,
            spec.label,
            "[exact] decimate",
        )
        if note:
            notes.append(note)
        base[spec] = (_solid(vertices, faces, shape.source), Surface(vertices, faces))
    solids, surfaces, labels = [], [], []
    for k, placement in enumerate(aggregate.placements):
        solid, surface = base[placement.shape]
        matrix = _affine(placement.scale, placement.rotation, placement.translation)
        solids.append(solid.transform(matrix))
        surfaces.append(
            PlacedSurface(surface, placement.scale, placement.rotation, placement.translation)
        )
        labels.append("core" if k == 0 else f"particle {k} ({placement.shape.label})")
    sizes = np.array([p.scale * shapes[p.shape].feret for p in aggregate.placements])
    contacts = {
        (min(k, c), max(k, c))
        for k, placement in enumerate(aggregate.placements)
        for c in placement.contacts
        if c != k and 0 <= c < len(aggregate)
    }
    bridges = _bridges(surfaces, sizes, labels, contacts, bond)
    return _unite(solids, bridges, Path(path), bond, notes)


def overlap_volume(meshes: Sequence[trimesh.Trimesh]) -> float:
    """Total volume where placed meshes interpenetrate: Σ volumes − volume of the union.

    Raises
    ------
    ShapeError
        If a mesh is malformed or manifold3d rejects it.
    """
    solids = [
        _solid(np.asarray(m.vertices, dtype=float), np.asarray(m.faces), f"mesh {k}")
        for k, m in enumerate(meshes)
    ]
    if not solids:
        return 0.0
    union = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    return max(float(sum(s.volume() for s in solids)) - float(union.volume()), 0.0)
