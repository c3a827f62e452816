"""Built-in shapes, so that nothing needs a mesh file.

Every built-in is a deterministic, closed, outward-wound triangle mesh:

* ``sphere`` — diameter 1, a subdivided icosahedron with its vertices on the sphere;
* ``ellipsoid`` — full axes L ≥ I ≥ S along x, y, z (``axes = [L, I, S]``, or ``L`` with
  elongation ``e = I/L`` and flatness ``f = S/I``), the sphere mesh scaled by the semi-axes;
* ``cube`` — edge 1;
* ``menger`` — Menger sponge of ``level`` n (0 to 4) in a cube of edge 1, volume (20/27)^n
  exactly, built as the boundary of its voxels (level 3: 36,096 triangles; level 4:
  672,768);
* ``fine_ash`` and ``coarse_ash`` — the ash ellipsoids of Rossi & Bonadonna (2021),
  L, I, S = 28.9, 24.0, 11.1 µm and 158.0, 138.7, 116.4 µm; ``mesh = "scarlet-1.0"``
  gives the study's own stored polyhedra instead (650 and 578 triangles,
  :mod:`scarlet.shapes.stored`).

Spheres and ellipsoids take ``subdivisions`` (default 4: 5,120 triangles, volume within
0.22 % of the smooth solid; each step up quadruples the triangles and divides the volume
error by four — 5 gives 0.05 %). The default keeps a 750-particle aggregate's STL and the
exact backend's convex parts light; porosity is a ratio of volumes of the same polyhedra,
so two touching spheres give 0.2004 at the default. The polyhedron is inscribed, and its
vertices include the six ends of the axes, so its maximum length and principal extents
are exactly L, I, S.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from scarlet.config.options import REQUIRED, Option, OptionTable
from scarlet.errors import ConfigError
from scarlet.shapes.stored import STORED_MESH, stored_mesh

if TYPE_CHECKING:
    import trimesh

DEFAULT_SUBDIVISIONS = 4
MAX_SUBDIVISIONS = 7
MAX_MENGER_LEVEL = 4
FINE_ASH_AXES = (28.9, 24.0, 11.1)
COARSE_ASH_AXES = (158.0, 138.7, 116.4)


def _ellipsoid_mesh(axes: tuple[float, float, float], subdivisions: int) -> trimesh.Trimesh:
    """Icosphere scaled by the semi-axes: L along x, I along y, S along z."""
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    vertices = np.asarray(mesh.vertices, dtype=float) * (0.5 * np.asarray(axes, dtype=float))
    return trimesh.Trimesh(vertices=vertices, faces=mesh.faces, process=False)


def ellipsoid_axes(params: Mapping[str, Any]) -> tuple[float, float, float]:
    """Full axes (L, I, S), L ≥ I ≥ S > 0, of the ``ellipsoid`` built-in from its parameters.

    Parameters
    ----------
    params
        Either ``axes = [L, I, S]`` (any order; sorted here) or ``L``, ``e = I/L`` and
        ``f = S/I`` with e, f in (0, 1].

    Raises
    ------
    ConfigError
        If both or neither forms are given, or a value is not a positive finite number.
    """
    given = {k: v for k, v in ELLIPSOID.resolve(params, fill=False).items() if v is not None}
    lef = [key for key in ("L", "e", "f") if key in given]
    if "axes" in given:
        if lef:
            raise ConfigError(
                f"shape 'ellipsoid': give either 'axes' or 'L', 'e', 'f', not both "
                f"(found 'axes' and {', '.join(map(repr, lef))})"
            )
        return given["axes"]
    if len(lef) != 3:
        missing = [key for key in ("L", "e", "f") if key not in given]
        raise ConfigError(
            "shape 'ellipsoid' needs 'axes' = [L, I, S], or 'L' with elongation 'e' = I/L and "
            f"flatness 'f' = S/I (missing: {', '.join(map(repr, missing))})"
        )
    intermediate = given["L"] * given["e"]
    return (given["L"], intermediate, intermediate * given["f"])


def menger_solid(level: int) -> np.ndarray:
    """Voxel occupancy (3^n, 3^n, 3^n) of the Menger sponge of level n.

    A voxel is removed when, at some base-3 digit position, at least two of its three
    coordinates have the digit 1.
    """
    side = 3**level
    digit_is_one = (np.arange(side)[:, None] // 3 ** np.arange(level) % 3 == 1).astype(np.int8)
    ones = digit_is_one[:, None, None, :] + digit_is_one[None, :, None, :]
    ones = ones + digit_is_one[None, None, :, :]
    return np.all(ones < 2, axis=-1)


def voxel_surface(solid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boundary of a voxel set as a closed, outward-wound triangle mesh.

    The mesh is edge-manifold unless two voxels meet only along an edge (never in a
    Menger sponge).

    Parameters
    ----------
    solid
        Boolean occupancy (nx, ny, nz) of unit voxels; voxel (i, j, k) spans
        [i, i+1] × [j, j+1] × [k, k+1].

    Returns
    -------
    vertices, faces
        Integer vertex coordinates (V, 3) and triangles (F, 3), two per exposed voxel face.
    """
    padded = np.pad(solid.astype(bool), 1)
    quads = []
    for axis in range(3):
        lower = np.take(padded, np.arange(padded.shape[axis] - 1), axis=axis)
        upper = np.take(padded, np.arange(1, padded.shape[axis]), axis=axis)
        b, c = (axis + 1) % 3, (axis + 2) % 3
        corners = np.zeros((4, 3), dtype=np.int64)
        corners[[1, 2], b] = 1
        corners[[2, 3], c] = 1
        for mask, winding in ((lower & ~upper, [0, 1, 2, 3]), (~lower & upper, [0, 3, 2, 1])):
            cells = np.argwhere(mask)
            # Plane index along ``axis`` and padded cell indices on the other axes.
            origin = cells - 1
            origin[:, axis] += 1
            quads.append(origin[:, None, :] + corners[winding][None, :, :])
    corners_all = np.concatenate(quads).reshape(-1, 3)
    # Merge coincident corners exactly through one integer code per lattice point.
    stride = np.asarray(solid.shape, dtype=np.int64) + 1
    codes = (corners_all[:, 0] * stride[1] + corners_all[:, 1]) * stride[2] + corners_all[:, 2]
    unique_codes, inverse = np.unique(codes, return_inverse=True)
    vertices = np.stack(
        [
            unique_codes // (stride[1] * stride[2]),
            unique_codes // stride[2] % stride[1],
            unique_codes % stride[2],
        ],
        axis=1,
    )
    quad_ids = inverse.reshape(-1, 4)
    faces = np.concatenate([quad_ids[:, [0, 1, 2]], quad_ids[:, [0, 2, 3]]])
    return vertices, faces


def _three_lengths(values: list) -> tuple[float, float, float] | None:
    """Three positive finite lengths, sorted L ≥ I ≥ S (``None`` if they are not)."""
    ok = len(values) == 3 and all(
        isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0
        for v in values
    )
    return tuple(sorted((float(v) for v in values), reverse=True)) if ok else None  # type: ignore[return-value]


def _parameters(shape: str, doc: str, *options: Option) -> OptionTable:
    return OptionTable(f"shape {shape!r}", options, doc, noun="parameter")


_SUBDIVISIONS = Option(
    "subdivisions", int, DEFAULT_SUBDIVISIONS,
    "icosphere subdivisions (each step up: 4× the triangles, ¼ the volume error)",
    low=1, high=MAX_SUBDIVISIONS, rule=f"must be an integer from 1 to {MAX_SUBDIVISIONS}",
)  # fmt: skip
_RATIO = {"low": 0.0, "high": 1.0, "low_open": True}
#: The declared parameters of each built-in shape.
SPHERE = _parameters("sphere", "Diameter 1.", _SUBDIVISIONS)
ELLIPSOID = _parameters(
    "ellipsoid",
    "Full axes L ≥ I ≥ S along x, y, z: give `axes`, or `L`, `e` and `f`.",
    Option("axes", list, None, "full axes [L, I, S] (any order)", convert=_three_lengths,
           rule="must be three positive lengths [L, I, S]"),
    Option("L", float, None, "longest axis", low=0.0, low_open=True),
    Option("e", float, None, "elongation I/L", **_RATIO),
    Option("f", float, None, "flatness S/I", **_RATIO),
    _SUBDIVISIONS,
)  # fmt: skip
CUBE = _parameters("cube", "Edge 1.")
MENGER = _parameters(
    "menger",
    "Menger sponge in a cube of edge 1, volume (20/27)^level.",
    Option("level", int, REQUIRED, "recursion level", low=0, high=MAX_MENGER_LEVEL,
           rule=f"must be an integer from 0 to {MAX_MENGER_LEVEL}"),
)  # fmt: skip
_ASH_MESH = Option(
    "mesh", str, "icosphere",
    "the ellipsoid as an icosphere of `subdivisions`, or the study's own stored polyhedron "
    "(SCARLET-1.0's aggr_27_sk21.mat; `subdivisions` is then not used)",
    choices=("icosphere", STORED_MESH),
)  # fmt: skip
FINE_ASH = _parameters(
    "fine_ash", "Ellipsoid of L, I, S = 28.9, 24.0, 11.1 µm.", _SUBDIVISIONS, _ASH_MESH
)
COARSE_ASH = _parameters(
    "coarse_ash", "Ellipsoid of L, I, S = 158.0, 138.7, 116.4 µm.", _SUBDIVISIONS, _ASH_MESH
)


def _sphere(params: Mapping[str, Any]) -> trimesh.Trimesh:
    return _ellipsoid_mesh((1.0, 1.0, 1.0), params["subdivisions"])


def _ellipsoid(params: Mapping[str, Any]) -> trimesh.Trimesh:
    return _ellipsoid_mesh(ellipsoid_axes(params), params["subdivisions"])


def _cube(params: Mapping[str, Any]) -> trimesh.Trimesh:
    import trimesh

    return trimesh.creation.box(extents=(1.0, 1.0, 1.0))


def _menger(params: Mapping[str, Any]) -> trimesh.Trimesh:
    import trimesh

    level = params["level"]
    vertices, faces = voxel_surface(menger_solid(level))
    return trimesh.Trimesh(vertices=vertices / 3.0**level - 0.5, faces=faces, process=False)


def _fine_ash(params: Mapping[str, Any]) -> trimesh.Trimesh:
    if params["mesh"] == STORED_MESH:
        return stored_mesh("fine_ash")
    return _ellipsoid_mesh(FINE_ASH_AXES, params["subdivisions"])


def _coarse_ash(params: Mapping[str, Any]) -> trimesh.Trimesh:
    if params["mesh"] == STORED_MESH:
        return stored_mesh("coarse_ash")
    return _ellipsoid_mesh(COARSE_ASH_AXES, params["subdivisions"])


_BUILDERS: dict[str, tuple[Callable[[Mapping[str, Any]], trimesh.Trimesh], OptionTable]] = {
    "sphere": (_sphere, SPHERE),
    "ellipsoid": (_ellipsoid, ELLIPSOID),
    "cube": (_cube, CUBE),
    "menger": (_menger, MENGER),
    "fine_ash": (_fine_ash, FINE_ASH),
    "coarse_ash": (_coarse_ash, COARSE_ASH),
}


def builtin_parameters() -> list[OptionTable]:
    """The declared parameters of every built-in shape, in name order of :func:`builtin_names`."""
    return [table for _, table in _BUILDERS.values()]


def builtin_names() -> list[str]:
    """Names of the built-in shapes."""
    return list(_BUILDERS)


def is_builtin(name: str) -> bool:
    """True when ``name`` is a built-in shape name."""
    return name in _BUILDERS


def builtin_mesh(name: str, params: Mapping[str, Any]) -> trimesh.Trimesh:
    """Build the mesh of built-in shape ``name`` with ``params``.

    Raises
    ------
    ConfigError
        If a parameter is unknown, missing or has a bad value (the message names it).
    """
    builder, parameters = _BUILDERS[name]
    return builder(parameters.resolve(params))
