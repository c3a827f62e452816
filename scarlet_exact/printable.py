"""One watertight, printable solid from the placed meshes of an aggregate.

One union, two files: ``aggregate.stl`` in model units and ``aggregate_print.stl`` (and
``aggregate_print.3mf``) in millimetres, scaled so that the longest side of the bounding
box is the print target's ``size_mm`` (:class:`scarlet.print_target.PrintTarget`).

Steps, all driven by the print scale s (mm per model unit) and the printer's minimum
feature f (mm):

1. **Detail.** Each particle mesh is simplified by manifold3d (a subset of its vertices,
   every surface moved by less than the tolerance) to ε = f / 10 at print scale: 0.04 mm
   for a 0.4 mm nozzle, a tenth of the narrowest printed line and a quarter of a 0.15 mm
   layer; 0.01 mm for a 0.1 mm resin printer, below its 0.035–0.05 mm pixel. No faceting
   a printer can reproduce shows, and the file is half that of ε = f / 20 (27Sk21 loose,
   750 particles at 50 mm: 0.29 M particle triangles instead of 0.64 M; 5,210: 1.0 M
   instead of 2.2 M; the union and the checks scale with them). A particle close to the
   minimum feature keeps about a hundred triangles. One simplified copy is kept per
   shape and tolerance level (levels a factor √2 apart, the finer one taken), shared by
   its placements.
2. **Necks.** Every recorded contact, and any pair closer than its neck, gets a capsule
   of diameter max(bond × smaller maximum length, f / s) (:mod:`scarlet_exact.necks`),
   with s taken as small as the necks could make it (they may widen the bounding box).
3. **Union** in spatial pieces of bounded size (:mod:`scarlet_exact.union`), with its
   memory estimated first (:func:`scarlet_exact.union.check_memory`: the union's own
   peak, or the solid held while the checks below run, whichever is larger); the
   particles first (the solid), then the necks (the bond volume is the difference).
4. **Slivers** (triangles with an angle < 1° or an area < (f/20)², left where necks cut
   particle faces) are collapsed or flipped away by :mod:`scarlet_exact.slivers` (no
   change moves the surface more than f / 10, every change re-checked for crossings).
   Before it, the surface is rounded to float32 as the STL stores it (so the clean-up
   sees what a slicer reads), and enclosed voids smaller than f on every side (trapped
   where particles nearly touch; a slicer would count each as a part) are filled.
   Where the clean-up is stuck (tangles at sharp folds where several particles and
   necks meet) or faces touch with no material between (:mod:`scarlet_exact.contacts`),
   the tangle is filled (:mod:`scarlet_exact.fills`: a convex fill grown by f / 4,
   below what the print shows) and the clean-up runs again, up to :data:`FILL_ROUNDS`
   times with twice the margin each. The fills' volume is part of the bond volume. Any
   sliver or contact still left is counted and noted (slicers accept them).
5. **Checks** of the file as written, as a slicer and a mesh checker see it
   (:mod:`scarlet_exact.mesh_checks`, float32 coordinates with equal positions merged):
   watertight, no pinch points, one body (faces joined by shared edges, the count
   admesh and PrusaSlicer report), no self-intersection (an independent
   triangle–triangle test over every face, :mod:`scarlet_exact.crossings`), and no
   faces touching (:mod:`scarlet_exact.contacts`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import manifold3d
import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from scarlet import progress
from scarlet.errors import ConfigError, ShapeError
from scarlet.placements import Aggregate, ShapeSpec
from scarlet.print_target import PrintTarget
from scarlet.shapes.shape import Shape, feret_diameter
from scarlet_exact import fills, mesh_checks
from scarlet_exact.necks import NECK_TRIANGLES, Neck, find_necks
from scarlet_exact.print_files import can_write_3mf, write_3mf, write_stl
from scarlet_exact.proximity import PlacedSurface, Surface
from scarlet_exact.slivers import remove_slivers
from scarlet_exact.union import check_memory, unite

#: Surface tolerance of the simplification, as a fraction of the minimum feature (see
#: the module doc).
DETAIL_FRACTION = 1.0 / 10.0
#: Sliver-area scale of the checks and the clean-up, as a fraction of the minimum
#: feature: a triangle with an area under (f / 20)² is a sliver.
TOLERANCE_FRACTION = 1.0 / 20.0
#: The most one change of the sliver clean-up may move the surface, as a fraction of the
#: minimum feature (:mod:`scarlet_exact.slivers`).
COLLAPSE_FRACTION = 1.0 / 10.0
#: Tolerance of the crossing checks (the clean-up's and the file's), as a fraction of the
#: minimum feature: 1e-9 mm at f = 0.4 mm. The checks work on the float32 coordinates
#: the STL stores, so no rounding is left to allow for; far above float64 rounding, far
#: below a float32 step at print scale (4e-6 mm at 50 mm). MeshLab's test, which has
#: no tolerance, then flags nothing (with 2e-5 mm the clean-up left 6 faces on 27Sk21
#: loose, 750 particles, that touched by less and MeshLab flagged).
CROSSING_FRACTION = 2.5e-9
#: Rounds of fills of the tangles the clean-up leaves (:mod:`scarlet_exact.fills`), each
#: with twice the margin of the last.
FILL_ROUNDS = 3
#: Margin of the first fills, as a fraction of the minimum feature: a quarter of the
#: narrowest printed line, so the material a fill adds is below what the print shows.
FILL_MARGIN_FRACTION = 0.25
#: Smallest angle of a printable triangle (degrees).
MIN_ANGLE_DEG = 1.0
#: Simplification tolerance levels per factor 2 (shared copies per shape).
_LEVELS_PER_OCTAVE = 2
#: Peak bytes per input triangle (as :func:`scarlet_exact.union.check_memory` counts
#: them) of the phases after the union (the mesh copied out, sliver removal, the checks,
#: the files), on top of the united solid they hold. Measured with the checks of this
#: version on 27Sk21 loose, 750 particles at 50 mm: the export's resident set grew by
#: 0.84 GB for 458,000 input triangles (1,830 B), 600 of them the solid's.
LATER_BYTES_PER_TRIANGLE = 1500

PRINT_STL = "aggregate_print.stl"
PRINT_3MF = "aggregate_print.3mf"
MODEL_STL = "aggregate.stl"


@dataclass(frozen=True)
class PrintReport:
    """What a printable export produced, and whether a printer can use it.

    Attributes
    ----------
    path
        ``aggregate.stl`` (model units).
    print_path, print_3mf
        ``aggregate_print.stl`` / ``.3mf`` in millimetres (``None`` if not written).
    printable
        True when the print surface is watertight, has no pinch points or
        self-intersections and is one body (slivers left are counted and noted).
    reasons
        Why it is not printable, in plain words (empty when it is).
    watertight
        Every edge of the print STL (merged at equal positions) bounds exactly two faces
        of opposite orientation.
    n_bodies
        Connected bodies of the print file (faces joined by shared edges, after merging
        equal float32 positions: what a slicer counts as parts).
    pinch_points
        Vertices where parts meet with zero thickness (one position, several vertices).
    self_intersections
        Faces crossing another face (independent triangle–triangle test).
    touching_faces
        Faces that touch another face beyond the corners and edges they share, with no
        material between (:mod:`scarlet_exact.contacts`): what a strict mesh checker
        flags besides crossings.
    slivers
        Triangles with an angle under 1° or an area under (f/20)² at print scale.
    volume
        Volume of the solid in model units³ (particles, overlaps counted once, necks,
        fills).
    solid_volume
        Volume of the union of the particles alone (model units³).
    bond_volume
        Volume the necks and the fills of tangles add: ``volume - solid_volume``.
    bond_volume_fraction
        ``bond_volume / solid_volume``.
    genus
        Number of handles (through-holes) of the print surface, summed over the bodies.
    n_triangles
        Triangles in the STL.
    n_particles
        Meshes united.
    n_bonds
        Necks added.
    bond
        Neck diameter as a fraction of the smaller particle's maximum length.
    particle_volume
        Sum of the (simplified) particle mesh volumes.
    overlap_volume
        Volume where the particle meshes interpenetrate: their volume sum minus the
        solid volume (zero for an exact-backend aggregate; positive for a sphere-backend
        one, where only the spheres touched).
    memory_estimate_bytes
        Peak memory the union was expected to need (estimated before it started).
    print
        The print facts: scale (mm per model unit), the target's settings, surface
        tolerance, printed volume (mm³) and mass (g), neck diameters at print scale
        (min, median, max), the particles smaller than the minimum feature and the
        enclosed voids filled.
    notes
        Remarks on the way.
    """

    path: str | None
    print_path: str | None
    print_3mf: str | None
    printable: bool
    reasons: tuple[str, ...]
    watertight: bool
    n_bodies: int
    pinch_points: int
    self_intersections: int
    touching_faces: int
    slivers: int
    volume: float
    solid_volume: float
    bond_volume: float
    bond_volume_fraction: float
    genus: int
    n_triangles: int
    n_particles: int
    n_bonds: int
    bond: float
    particle_volume: float
    overlap_volume: float
    memory_estimate_bytes: int
    print: dict[str, Any]
    notes: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON-friendly values (for ``metrics.json``)."""
        out = asdict(self)
        out["reasons"] = list(self.reasons)
        out["notes"] = list(self.notes)
        return out


@dataclass(frozen=True)
class _Base:
    """One simplified mesh shared by placements: the solid and its search surface."""

    solid: manifold3d.Manifold
    surface: Surface
    n_triangles: int


@dataclass(frozen=True)
class _Item:
    """One particle: its shape key, size (maximum length), and transform."""

    key: Any
    size: float
    scale: float
    rotation: np.ndarray
    translation: np.ndarray
    label: str


#: What manifold3d raises for a mesh it cannot use: ``ManifoldError`` since 4.0 (before,
#: the solid's status said so).
_MANIFOLD_ERRORS: tuple[type[Exception], ...] = tuple(
    error for error in (getattr(manifold3d, "ManifoldError", None),) if error is not None
)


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
    mesh = manifold3d.Mesh(
        vert_properties=np.ascontiguousarray(points, dtype=np.float32),
        tri_verts=np.ascontiguousarray(tri, dtype=np.uint32),
    )
    try:
        solid = manifold3d.Manifold(mesh)
        problem = None if solid.status() == manifold3d.Error.NoError else solid.status().name
    except _MANIFOLD_ERRORS as exc:
        problem = str(exc)
    if problem is not None:
        raise ShapeError(
            f"{label}: manifold3d cannot use this mesh ({problem}); it must be a closed, "
            "consistently wound surface without duplicate or degenerate triangles"
        )
    return solid


def _mesh_arrays(solid: manifold3d.Manifold) -> tuple[np.ndarray, np.ndarray]:
    mesh = solid.to_mesh64()
    return np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts, dtype=np.int64)


def _level(tolerance: float, size: float) -> int:
    """Tolerance level (tolerance ≈ size × 2^(-level / 2), rounded to the finer level)."""
    return int(np.ceil(-_LEVELS_PER_OCTAVE * np.log2(max(tolerance / size, 1e-12))))


class _Bases:
    """Simplified copies of each mesh, made on first use and shared by placements."""

    def __init__(self, meshes: Mapping[Any, tuple[manifold3d.Manifold, float]]) -> None:
        self._meshes = meshes
        self._made: dict[tuple[Any, int], _Base] = {}

    def get(self, key: Any, tolerance: float) -> _Base:
        """The mesh of ``key`` simplified to (at most) ``tolerance`` in its own frame."""
        solid, size = self._meshes[key]
        level = _level(tolerance, size)
        if (key, level) not in self._made:
            simple = solid.simplify(size * 2.0 ** (-level / _LEVELS_PER_OCTAVE))
            vertices, faces = _mesh_arrays(simple)
            self._made[key, level] = _Base(simple, Surface(vertices, faces), len(faces))
        return self._made[key, level]


def _extent(items: Sequence[_Item], hulls: Mapping[Any, np.ndarray]) -> tuple[float, np.ndarray]:
    """Longest bounding-box side of the placed particles, and the box's lower corner."""
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for item in items:
        world = (item.scale * hulls[item.key]) @ item.rotation.T + item.translation
        low, high = np.minimum(low, world.min(axis=0)), np.maximum(high, world.max(axis=0))
    return float((high - low).max()), low


def _stats(values: np.ndarray) -> dict[str, float | int]:
    if len(values) == 0:
        return {"count": 0, "min": None, "median": None, "max": None}
    return {
        "count": len(values),
        "min": float(values.min()),
        "median": float(np.median(values)),
        "max": float(values.max()),
    }


def _bonded(
    meshes: Mapping[Any, tuple[manifold3d.Manifold, float]],
    hulls: Mapping[Any, np.ndarray],
    items: Sequence[_Item],
    contacts: set[tuple[int, int]],
    bond: float,
    target: PrintTarget,
) -> tuple[list[_Base], list[PlacedSurface], list[Neck]]:
    """Steps 1 and 2 of the module doc: each particle's simplified mesh, its placed
    surface, and the necks."""
    extent, _ = _extent(items, hulls)
    first_scale = target.scale(extent)
    tolerance = DETAIL_FRACTION * target.min_feature_mm / first_scale
    sizes = np.array([item.size for item in items])
    # The necks may widen the box a little; size them for the scale it can shrink to.
    widest = max(target.min_feature_mm / first_scale, bond * float(sizes.max()))
    min_neck = target.min_feature_mm / target.scale(extent + widest)

    bases = _Bases(meshes)
    with progress.task("simplifying meshes", total=1, unit="step") as bar:
        placed = [bases.get(item.key, tolerance / item.scale) for item in items]
        bar.advance()
    surfaces = [
        PlacedSurface(base.surface, item.scale, item.rotation, item.translation)
        for base, item in zip(placed, items, strict=True)
    ]
    labels = [item.label for item in items]
    with progress.task("finding necks", total=None, unit="neck"):
        necks = find_necks(surfaces, sizes, labels, contacts, bond, min_neck)
    return placed, surfaces, necks


def _export(
    meshes: Mapping[Any, tuple[manifold3d.Manifold, float]],
    hulls: Mapping[Any, np.ndarray],
    items: Sequence[_Item],
    contacts: set[tuple[int, int]],
    out_dir: Path,
    bond: float,
    target: PrintTarget,
) -> PrintReport:
    """Simplify, bond, unite, clean, check and write (the steps of the module doc)."""
    placed, surfaces, necks = _bonded(meshes, hulls, items, contacts, bond, target)
    sizes = np.array([item.size for item in items])
    centres = np.array([s.centre for s in surfaces])
    del surfaces
    n_triangles = np.array([base.n_triangles for base in placed])
    estimate = check_memory(
        int(n_triangles.sum()) + NECK_TRIANGLES * len(necks),
        str(out_dir / MODEL_STL),
        LATER_BYTES_PER_TRIANGLE,
    )
    solids = [
        base.solid.transform(
            np.column_stack([item.scale * np.asarray(item.rotation, float), item.translation])
        )
        for base, item in zip(placed, items, strict=True)
    ]
    particle_volume = float(
        sum(base.solid.volume() * item.scale**3 for base, item in zip(placed, items, strict=True))
    )
    solid = unite(solids, centres, n_triangles)
    del solids
    solid_volume = float(solid.volume())
    union = _with_necks(solid, necks)
    del solid
    return _write_and_check(
        union,
        necks,
        out_dir,
        bond,
        target,
        sizes,
        particle_volume=particle_volume,
        solid_volume=solid_volume,
        estimate=estimate,
        n_particles=len(items),
    )


def _with_necks(solid: manifold3d.Manifold, necks: Sequence[Neck]) -> manifold3d.Manifold:
    """``solid`` joined with every neck (the necks united among themselves first)."""
    if not necks:
        return solid
    with progress.task("joining necks", total=1, unit="step") as bar:
        joined = manifold3d.Manifold.batch_boolean(
            [
                solid,
                manifold3d.Manifold.batch_boolean(
                    [n.solid() for n in necks], manifold3d.OpType.Add
                ),
            ],
            manifold3d.OpType.Add,
        )
        joined.num_tri()
        bar.advance()
    return joined


def _write_and_check(
    union: manifold3d.Manifold,
    necks: Sequence[Neck],
    out_dir: Path,
    bond: float,
    target: PrintTarget,
    sizes: np.ndarray,
    *,
    particle_volume: float,
    solid_volume: float,
    estimate: int,
    n_particles: int,
) -> PrintReport:
    """Write both files from the one union, check the print file, and report."""
    mesh = union.to_mesh64()
    model_vertices = np.asarray(mesh.vert_properties)[:, :3]
    model_faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    volume = float(union.volume())
    del mesh, union
    low, high = model_vertices.min(axis=0), model_vertices.max(axis=0)
    scale = target.scale(float((high - low).max()))
    # One solid: the print file is the model file shifted to the origin and scaled,
    # rounded to float32 first, so that the clean-up works on what the STL stores.
    feature = target.min_feature_mm
    surface = _print_surface((model_vertices - low) * scale, model_faces, feature, bond > 0.0)
    del model_vertices, model_faces
    vertices, faces = surface.vertices, surface.faces
    merged = np.flatnonzero(_rows_in(vertices, surface.pinch_suspects))
    volume += surface.fill_volume / scale**3
    model_vertices, model_faces = vertices.astype(np.float64) / scale + low, faces
    with progress.task("checking the print file", total=1, unit="step") as bar:
        checks = _check_surface(vertices, faces, merged, feature, surface.touching)
        bar.advance()
    reasons = _reasons(checks, bond, volume)
    out_dir.mkdir(parents=True, exist_ok=True)
    header = f"scarlet aggregate, model units, {len(faces)} triangles"
    model_path = out_dir / MODEL_STL
    model_v, model_f, _ = mesh_checks.stl_surface(model_vertices, model_faces)
    write_stl(model_path, model_v, model_f, header)
    print_path = print_3mf = None
    if target.enabled:
        print_path = out_dir / PRINT_STL
        write_stl(
            print_path,
            vertices,
            faces,
            f"scarlet print, millimetres, {scale:.6g} mm per model unit, "
            f"longest side {target.size_mm:g} mm",
        )
        if can_write_3mf():
            print_3mf = out_dir / PRINT_3MF
            write_3mf(print_3mf, vertices, faces)
    neck_mm = np.array([n.diameter for n in necks]) * scale
    particle_mm = sizes * scale
    small = np.sort(particle_mm[particle_mm < feature])
    volume_mm3 = volume * scale**3
    bond_volume = volume - solid_volume
    facts = {
        "file": PRINT_STL if print_path else None,
        "file_3mf": PRINT_3MF if print_3mf else None,
        "scale_mm_per_unit": scale,
        "size_mm": target.size_mm,
        "min_feature_mm": feature,
        "surface_tolerance_mm": DETAIL_FRACTION * feature,
        "density_kg_m3": target.density,
        "volume_mm3": volume_mm3,
        "mass_g": volume_mm3 * 1e-9 * target.density * 1e3,
        "neck_diameter_mm": _stats(neck_mm),
        "too_small": {
            "count": len(small),
            "sizes_mm": [float(v) for v in small],
            "rule": "maximum length below min_feature_mm at print scale (kept, reported)",
        },
        "voids_filled": {
            "count": surface.voids,
            "volume_mm3": surface.void_volume,
            "rule": "enclosed voids (where particles nearly touch) smaller than "
            "min_feature_mm on every side: a printer fills them",
        },
        "tangles_filled": {
            "count": surface.fills,
            "volume_mm3": surface.fill_volume,
            "rule": "convex fills (grown by min_feature_mm / 4, twice that in each later "
            "round) of the slivers the clean-up could not remove and of faces touching "
            "with no material between, where particles and necks meet; counted in "
            "bond_volume",
        },
    }
    return PrintReport(
        path=str(model_path),
        print_path=str(print_path) if print_path else None,
        print_3mf=str(print_3mf) if print_3mf else None,
        printable=not reasons,
        reasons=tuple(reasons),
        watertight=checks.bad_edges == 0,
        n_bodies=checks.n_bodies,
        pinch_points=checks.pinches,
        self_intersections=checks.crossing,
        touching_faces=checks.touching,
        slivers=checks.slivers,
        volume=volume,
        solid_volume=solid_volume,
        bond_volume=bond_volume,
        bond_volume_fraction=bond_volume / solid_volume if solid_volume > 0 else 0.0,
        genus=checks.genus,
        n_triangles=len(faces),
        n_particles=n_particles,
        n_bonds=len(necks),
        bond=float(bond),
        particle_volume=particle_volume,
        overlap_volume=max(particle_volume - solid_volume, 0.0),
        memory_estimate_bytes=estimate,
        print=facts,
        notes=tuple(_notes(checks, feature)),
    )


@dataclass(frozen=True)
class _Surface:
    """The print surface after clean-up and fills (step 4 of the module doc).

    ``vertices`` are float32 (millimetres), ``pinch_suspects`` the positions where
    rounding merged vertices, ``voids``/``void_volume`` the enclosed voids filled,
    ``fills``/``fill_volume`` the tangles filled (mm³), ``touching`` the faces left that
    touch another face."""

    vertices: np.ndarray
    faces: np.ndarray
    pinch_suspects: np.ndarray
    voids: int
    void_volume: float
    fills: int
    fill_volume: float
    touching: np.ndarray


def _print_surface(
    vertices: np.ndarray, faces: np.ndarray, feature: float, fill: bool = True
) -> _Surface:
    """Round to float32, fill small voids, remove slivers; then fill the tangles left
    (:mod:`scarlet_exact.fills`) and clean again, up to :data:`FILL_ROUNDS` times
    (none without ``fill``: with ``bond = 0`` parts that touch stay unjoined, and a fill
    would join them).

    After the first round only the faces that are new (or touched before) are tested
    for contacts: the pairs of the others were tested already."""
    suspects, voids, void_volume, n_fills, fill_volume = [], 0, 0.0, 0, 0.0
    min_area = (TOLERANCE_FRACTION * feature) ** 2
    tested = None  # the surface last tested for contacts, without its touching faces
    for attempt in range(FILL_ROUNDS + 1):
        vertices, faces, merged = mesh_checks.stl_surface(vertices, faces)
        suspects.append(vertices[merged])
        cavities = mesh_checks.small_cavities(vertices, faces, feature)
        faces = faces[~cavities.faces]
        voids, void_volume = voids + cavities.count, void_volume + cavities.volume
        with progress.task("removing slivers", total=1, unit="step") as bar:
            vertices, faces = remove_slivers(
                vertices.astype(np.float64),
                faces,
                MIN_ANGLE_DEG,
                min_area,
                COLLAPSE_FRACTION * feature,
                CROSSING_FRACTION * feature,
            )
            bar.advance()
        vertices = vertices.astype(np.float32)
        with progress.task("finding touching faces", total=1, unit="step") as bar:
            subset = None if tested is None else mesh_checks.new_faces(*tested, vertices, faces)
            touching = mesh_checks.touching_faces(
                vertices, faces, CROSSING_FRACTION * feature, subset
            )
            bar.advance()
        slivers = mesh_checks.sliver_faces(vertices, faces, MIN_ANGLE_DEG, min_area)
        stuck = np.union1d(slivers, touching)
        if len(stuck) == 0 or attempt == FILL_ROUNDS or not fill:
            break
        margin = FILL_MARGIN_FRACTION * feature * 2.0**attempt
        with progress.task("filling tangles", total=1, unit="step") as bar:
            solids = fills.fill_solids(vertices, faces[stuck], feature, margin)
            united, added = fills.filled(_solid(vertices, faces, "the print surface"), solids)
            bar.advance()
        n_fills, fill_volume = n_fills + len(solids), fill_volume + added
        tested = vertices, np.delete(faces, touching, axis=0)
        vertices, faces = _mesh_arrays(united)
        del united
    return _Surface(
        vertices, faces, np.vstack(suspects), voids, void_volume, n_fills, fill_volume, touching
    )


def _rows_in(rows: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Mask of the float32 rows (N, 3) of ``rows`` equal to a row of ``table``."""

    def key(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=np.float32).view(np.dtype((np.void, 12))).ravel()

    return np.isin(key(rows), key(table))


@dataclass(frozen=True)
class _Checks:
    """What the checks of the print surface found (see :class:`PrintReport`)."""

    bad_edges: int
    pinches: int
    n_bodies: int
    genus: int
    slivers: int
    crossing: int
    touching: int


def _check_surface(
    vertices: np.ndarray,
    faces: np.ndarray,
    merged: np.ndarray,
    feature: float,
    touching: np.ndarray,
) -> _Checks:
    """Check the surface as the print STL stores it (float32, equal positions merged);
    ``touching`` are its faces that touch another (:mod:`scarlet_exact.contacts`)."""
    bad_edges, pinches = mesh_checks.surface_defects(faces, len(vertices), merged)
    label, genus = mesh_checks.bodies(faces)
    slivers = mesh_checks.sliver_faces(
        vertices, faces, MIN_ANGLE_DEG, (TOLERANCE_FRACTION * feature) ** 2
    )
    crossing = mesh_checks.self_intersections(vertices, faces, CROSSING_FRACTION * feature)
    n_bodies = int(label.max()) + 1 if len(label) else 0
    return _Checks(bad_edges, pinches, n_bodies, genus, len(slivers), len(crossing), len(touching))


def _reasons(checks: _Checks, bond: float, volume: float) -> list[str]:
    """Why a print file is not printable, in plain words."""
    reasons = []
    if checks.n_bodies > 1:
        why = (
            "contacts are not bonded (bond = 0)"
            if bond == 0.0
            else "some particles touch nothing (no contact closer than the neck diameter)"
        )
        reasons.append(f"{checks.n_bodies} separate bodies: {why}")
    if checks.bad_edges:
        reasons.append(f"not watertight: {checks.bad_edges} edges not shared by exactly two faces")
    if checks.pinches:
        reasons.append(
            f"{checks.pinches} pinch points where parts meet with zero thickness (use a bond > 0)"
        )
    if checks.crossing:
        reasons.append(f"{checks.crossing} self-intersecting faces")
    if not volume > 0.0:
        reasons.append("the solid is empty")
    return reasons


def _notes(checks: _Checks, feature: float) -> list[str]:
    """Remarks on a print file that do not stop a print."""
    notes = []
    if checks.slivers:
        notes.append(
            f"{checks.slivers} sliver triangles (an angle under {MIN_ANGLE_DEG:g}° or an area "
            f"under ({TOLERANCE_FRACTION * feature:g} mm)²) that neither the clean-up nor "
            f"{FILL_ROUNDS} rounds of fills removed; slicers accept them"
        )
    if checks.touching:
        notes.append(
            f"{checks.touching} faces touch another face with no material between (left "
            f"after {FILL_ROUNDS} rounds of fills); slicers accept them, strict mesh "
            "checkers flag them"
        )
    return notes


def _check_bond(bond: float) -> float:
    if not 0.0 <= bond < 1.0:
        raise ConfigError(f"[exact] bond = {bond!r}: must be in [0, 1) (0: no bonding necks)")
    return float(bond)


def export_printable(
    meshes: Sequence[trimesh.Trimesh],
    out_dir: str | Path,
    bond: float = 0.01,
    contacts: Sequence[tuple[int, int]] = (),
    target: PrintTarget | None = None,
) -> PrintReport:
    """Unite placed meshes into one solid, write it, and report whether it is printable.

    Parameters
    ----------
    meshes
        Closed meshes in world position (e.g. :func:`scarlet.shapes.placed_meshes.placed_meshes`).
    out_dir
        Folder for ``aggregate.stl`` and the print files (written atomically).
    bond
        Neck diameter at each contact, as a fraction of the smaller particle's maximum
        length; 0 adds no necks.
    contacts
        Index pairs of meshes known to touch (they get a neck whatever their gap).
    target
        The print target (default: :class:`~scarlet.print_target.PrintTarget`).

    Raises
    ------
    ShapeError
        If a mesh is malformed or manifold3d rejects it (the message names it).
    """
    bond = _check_bond(bond)
    solids, hulls, items = {}, {}, []
    for k, mesh in enumerate(meshes):
        vertices = np.asarray(mesh.vertices, dtype=float)
        solid = _solid(vertices, np.asarray(mesh.faces), f"mesh {k}")
        hull = vertices[ConvexHull(vertices).vertices]
        size = feret_diameter(hull)
        solids[k], hulls[k] = (solid, size), hull
        items.append(_Item(k, size, 1.0, np.eye(3), np.zeros(3), f"mesh {k}"))
    pairs = {(min(i, j), max(i, j)) for i, j in contacts if i != j}
    return _export(solids, hulls, items, pairs, Path(out_dir), bond, target or PrintTarget())


def _aggregate_inputs(
    aggregate: Aggregate, shapes: Mapping[ShapeSpec, Shape]
) -> tuple[dict, dict, list[_Item], set[tuple[int, int]]]:
    """Each shape's solid and hull, each placement as an item, the recorded contacts."""
    solids, hulls = {}, {}
    for spec in aggregate.shapes():
        shape = shapes[spec]
        vertices = np.asarray(shape.mesh.vertices, dtype=float)
        solids[spec] = (_solid(vertices, np.asarray(shape.mesh.faces), shape.source), shape.feret)
        hulls[spec] = shape.hull_vertices
    items = [
        _Item(
            p.shape,
            p.scale * shapes[p.shape].feret,
            p.scale,
            p.rotation,
            p.translation,
            "core" if k == 0 else f"particle {k} ({p.shape.label})",
        )
        for k, p in enumerate(aggregate.placements)
    ]
    contacts = {
        (min(k, c), max(k, c))
        for k, placement in enumerate(aggregate.placements)
        for c in placement.contacts
        if c != k and 0 <= c < len(aggregate)
    }
    return solids, hulls, items, contacts


def export_aggregate(
    aggregate: Aggregate,
    shapes: Mapping[ShapeSpec, Shape],
    out_dir: str | Path,
    bond: float = 0.01,
    target: PrintTarget | None = None,
) -> PrintReport:
    """Write the printable files of an aggregate (from any backend) and report on them.

    Each distinct shape is converted once, simplified once per tolerance level, and
    placed by its transform; the contacts recorded in the placements get necks (see
    :func:`export_printable` and the module doc).

    Parameters
    ----------
    aggregate
        The placements (e.g. :meth:`Aggregate.load` of a saved output folder).
    shapes
        The loaded shape of every spec used.
    out_dir, bond, target
        As in :func:`export_printable`.
    """
    bond = _check_bond(bond)
    solids, hulls, items, contacts = _aggregate_inputs(aggregate, shapes)
    return _export(solids, hulls, items, contacts, Path(out_dir), bond, target or PrintTarget())


def aggregate_necks(
    aggregate: Aggregate,
    shapes: Mapping[ShapeSpec, Shape],
    bond: float = 0.01,
    target: PrintTarget | None = None,
) -> list[Neck]:
    """The necks :func:`export_aggregate` would add, without uniting anything.

    Parameters
    ----------
    aggregate, shapes, bond, target
        As in :func:`export_aggregate`.

    Returns
    -------
    list of Neck
        Sorted by particle pair (indices into ``aggregate.placements``), in model units.
    """
    bond = _check_bond(bond)
    solids, hulls, items, contacts = _aggregate_inputs(aggregate, shapes)
    return _bonded(solids, hulls, items, contacts, bond, target or PrintTarget())[2]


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
