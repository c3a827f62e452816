"""The original study's own ash polyhedra and their sphere fillings (package data).

SCARLET-1.0 ran its real-aggregate cases with two stored polyhedra and the sphere
fillings it had computed for them (``aggr_27_sk21.mat``; see ``data/README.md`` for the
source and licence): a coarse-ash ellipsoid of 578 triangles filled with 30 spheres and a
fine-ash one of 650 triangles filled with 15. The built-in shapes ``fine_ash`` and
``coarse_ash`` take them with ``mesh = "scarlet-1.0"``, and the sphere backend uses the
fillings with ``[spheres] filling = "stored"``; ``preset = "scarlet-1.0"`` sets both.
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from scarlet.placements import ShapeSpec

if TYPE_CHECKING:
    import trimesh

#: Value of the ash shapes' ``mesh`` parameter that selects the stored polyhedron.
STORED_MESH = "scarlet-1.0"
#: Built-in shapes with a stored polyhedron and filling.
STORED_SHAPES = ("fine_ash", "coarse_ash")


@cache
def _stored(name: str) -> dict[str, np.ndarray]:
    source = resources.files("scarlet.shapes") / "data" / f"scarlet-1.0_{name}.npz"
    with source.open("rb") as handle, np.load(handle) as data:
        return {key: np.array(data[key]) for key in data.files}


def stored_mesh(name: str) -> trimesh.Trimesh:
    """The study's polyhedron of built-in ``name`` (``fine_ash`` or ``coarse_ash``), µm."""
    import trimesh  # here: the config imports this module for its names only

    data = _stored(name)
    return trimesh.Trimesh(
        vertices=data["vertices"], faces=data["faces"].astype(np.int64), process=False
    )


def stored_filling(spec: ShapeSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """The study's sphere filling of the shape ``spec`` names.

    The filling is in the loaded shape's centred frame (``load_shape`` moves the
    polyhedron's centre of mass to the origin).

    Returns
    -------
    (centres, radii) or None
        (N, 3) centres and (N,) radii when ``spec`` is one of the stored polyhedra
        (built-in ``fine_ash`` / ``coarse_ash`` with ``mesh = "scarlet-1.0"``), else
        ``None``.
    """
    name = spec.name
    if name not in STORED_SHAPES or spec.param_dict.get("mesh") != STORED_MESH:
        return None
    data = _stored(name)
    # load_shape moved the polyhedron's centre of mass to the origin: move the spheres too.
    offset = np.asarray(stored_mesh(name).center_mass, dtype=float)
    return data["sphere_centres"] - offset, data["sphere_radii"].copy()
