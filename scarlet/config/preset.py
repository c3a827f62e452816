"""Presets: named sets of defaults, applied beneath a config file's own values.

``preset = "scarlet-1.0"`` (a top-level config key, or ``--preset scarlet-1.0``) makes
every default the choice of the original study (Rossi & Bonadonna 2021, its text and its
published scripts), so that its real-aggregate runs are reproduced by one switch. Fields
written in the file or given as flags still win. The preset's name is kept in the
resolved config (``metrics.json`` records it).

What ``scarlet-1.0`` sets, and why it is not our default:

``placement.envelope = "spheres"``
    Porosity from the hull of the outer sphere surfaces. With 15–30 spheres per ash
    particle that hull is much smaller than the particles' own hull, so porosities come
    out low (a flat ellipsoid's sphere hull can be smaller than its volume); our default
    is the hull of the meshes.
``placement.orientation = "paper_half_spin"``
    Z–X–Z Euler angles drawn uniformly, which is not uniform on SO(3) (ours is), as the
    figure scripts draw them: Goldstein's passive matrix of φ ~ U(0°, 180°),
    θ ~ U(0°, 180°), ψ ~ U(0°, 360°), so the body's own spin covers half a turn (every
    one of the 207 particles of the original's EJ15 seed 1 has it in (0°, 180°)).
``placement.select = "core_cm"``, ``placement.apex = "core_cm"``
    The candidate kept is the one closest to the core's centre of mass, cone apex there;
    our default keeps the one closest to the growing aggregate's centre of mass.
``spheres.reference = "spheres"``
    Those centres of mass are the spheres' (volume-weighted, ``findCenterOfMass2``):
    the rays start at the core's sphere centre of mass and carry each particle's along
    them, 3.8 µm from the mesh's in the 157 µm coarse filling. With it, and given the
    original's directions, orientations and sizes, our search lands every particle of
    its EJ15 seed 1 where it did, to 1e-11 µm (with the meshes' centres, up to 13 µm
    off); ours aims the meshes' centres.
``core.kind = "max_length"``, ``sizes.kind = "equivalent_diameter"``
    The core is given by its maximum length (270 µm for 27Sk21, 40 µm for EJ15), the
    coating by the measured equivalent diameters.
``spheres.radius_rule = "vertex"``
    A sphere's radius is the distance to the nearest mesh vertex, so spheres poke
    through large faces; ours is the distance to the surface.
``spheres.n_candidates = 11``
    The study's loop (``N_iter_max_per_sphere = 10``) evaluates 11 candidate points per
    sphere; ours tries 10.
``spheres.contact = "stepping"``, ``spheres.step = 0.01``, ``spheres.fine_step = 0.0005``
    The contact search as the figure scripts coded it (δ = 0.01, not the 0.05 of
    ``source_code/SCARLET_v1.m``), with
``spheres.stepping_start = "ray_exit"``, ``spheres.outward_steps = "growing"``
    its start and outward steps: the search starts one size beyond the point where the
    particle's centre line (from the core's centre of mass) leaves the outermost sphere
    of the aggregate, steps inward by n·δ·size until it overlaps, then outward by m·δ₂·size
    until it is free. That start can already overlap parts of the aggregate beside the
    line, and the outward search then stops at a free place that a particle arriving from
    far away could not reach: the particles sit deeper, which is what produced the
    study's numbers (27Sk21 loose seed 1: 0.806 at 729 µm with first contact; with the
    search as coded, and the shape defect emulated, 10 seeds give 0.773 at 660 µm against
    the original code's 0.765 at 652 µm run under Octave, in its envelope;
    docs/reproduction.md). Our default keeps true first contact (``contact = "analytic"``).
``mesh = "scarlet-1.0"`` and ``[spheres] filling = "stored"`` for the ash ellipsoids
    The built-in ``fine_ash`` and ``coarse_ash`` become the study's own stored polyhedra
    (650 and 578 triangles, from ``aggr_27_sk21.mat``) with the sphere fillings it
    computed for them (15 spheres covering 0.466 of the fine ash's volume, first sphere
    at its centre; 30 covering 0.441 of the coarse ash's, first sphere off the centre),
    instead of our icospheres and packings: the coarse filling decides where the coating
    sits on the core, and the polyhedra's volumes are the original's V_int. Our default
    is an icosphere of 5,120 triangles packed with 300 spheres.

Not copied either: the original's envelope, the hull of 10,000 random ray exits from
the spheres' centre of mass (random, and smaller than the hull of the spheres: porosity
0.006–0.008 lower; :mod:`scarlet_spheres.sampled_envelope` measures it), and its
overlap test, which misses a sphere lying inside another (``[spheres] overlap_test =
"surfaces_cross"`` emulates it; it decided none of the 25,703 overlap tests of a 27Sk21
run, and 27Sk21 and EJ15 come out bit for bit the same with it).

Not in the preset because it depends on the script: the original's one-sphere filling
(``fromStlToSpheres(…, 1, …)`` with ``barycenterMode = 1``, in its pair and packing-limit
scripts) is centred on the mean of a random third of the STL's face corners, radius to
the nearest, so it comes out 0.3–1.1 % smaller than the mesh's vertex sphere and is
drawn anew in every run. ``[spheres] first_sphere = "vertex_mean"`` makes the same draw
(``spheres.packing_variant = k`` another one for run k); ``examples/pair_spheres.toml``
and ``examples/packing_limit_spheres.toml`` set it. For the pair script's own two
spheres at size ratio 3 it moves the porosity from 0.076 (the vertex spheres) to
0.052 ± 0.009 over 10 seeds, against the original's 0.058 ± 0.007 (the exact two-ball
value is 0.074), with V_int equal and D_agg within 0.2 % (docs/reproduction.md).

Known defects of the original code that the preset does *not* copy: its shape-by-size
test (``if closet.vector_coat_sizes_mu > 63``, on the whole size vector, so always false)
made every 27Sk21 coating particle a fine-ash ellipsoid, the 54 of 63 µm and more at the
coarse-ash length (d·(1.14·1.35)^(1/3)) and so with about half their volume; emulate it
with ``shape = "fine_ash"`` and ``size_as = "coarse_ash"`` in the ≥ 63 µm ``[[coating]]``
entry (the ``paper`` validation family has that row), and its
particle-pair script runs with one sphere per particle, which cannot have produced the
published figure (the preset's pairs use 300).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from scarlet.config.documents import apply_overrides, lookup
from scarlet.errors import ConfigError

#: Preset name -> dotted config keys and the values the preset gives them.
PRESETS: dict[str, dict[str, Any]] = {
    "scarlet-1.0": {
        "placement.envelope": "spheres",
        "placement.orientation": "paper_half_spin",
        "placement.select": "core_cm",
        "placement.apex": "core_cm",
        "core.kind": "max_length",
        "sizes.kind": "equivalent_diameter",
        "spheres.radius_rule": "vertex",
        "spheres.n_candidates": 11,
        "spheres.contact": "stepping",
        "spheres.step": 0.01,
        "spheres.fine_step": 0.0005,
        "spheres.stepping_start": "ray_exit",
        "spheres.outward_steps": "growing",
        "spheres.reference": "spheres",
    },
}

#: Preset name -> built-in shape name -> "shape" (the shape's own parameters) or a backend
#: name -> the values filled in.
SHAPE_PRESETS: dict[str, dict[str, dict[str, dict[str, Any]]]] = {
    "scarlet-1.0": {
        "fine_ash": {"shape": {"mesh": "scarlet-1.0"}, "spheres": {"filling": "stored"}},
        "coarse_ash": {"shape": {"mesh": "scarlet-1.0"}, "spheres": {"filling": "stored"}},
    },
}


def preset_fills(doc: Mapping[str, Any]) -> dict[str, Any]:
    """The dotted keys the document's preset sets (those the document leaves unset).

    Parameters
    ----------
    doc
        A config document with an optional top-level ``preset`` key.

    Returns
    -------
    dict
        Dotted key -> value; empty without a preset. A shape parameter is filled only
        when the shape table does not set it; a per-shape backend option only when
        neither the shape's sub-table nor the backend's top-level table sets it. A shape
        table that sets one of the preset's shape parameters to another value (say
        ``mesh = "icosphere"``) gets none of the preset's per-shape values.

    Raises
    ------
    ConfigError
        For an unknown preset name.
    """
    name = doc.get("preset")
    if name is None:
        return {}
    if name not in PRESETS:
        raise ConfigError(
            f"preset = {name!r}: unknown preset (presets: {', '.join(sorted(PRESETS))})"
        )
    fills = {key: value for key, value in PRESETS[name].items() if lookup(doc, key) is None}
    coating = doc.get("coating", [])
    tables = [("core", doc.get("core", {}))]
    if isinstance(coating, list):
        tables += [(f"coating.{i}", table) for i, table in enumerate(coating)]
    for prefix, table in tables:
        if not isinstance(table, Mapping):
            continue
        presets = SHAPE_PRESETS[name].get(table.get("shape"), {})
        own = presets.get("shape", {})
        if any(field in table and table[field] != value for field, value in own.items()):
            continue  # another variant of the shape: the preset's per-shape values are its
        for backend, options in presets.items():
            for field, value in options.items():
                if backend == "shape":
                    if field not in table:
                        fills[f"{prefix}.{field}"] = value
                    continue
                general = f"{backend}.{field}"
                if lookup(table, general) is None and lookup(doc, general) is None:
                    fills[f"{prefix}.{general}"] = value
    return fills


def apply_preset(doc: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of ``doc`` with its preset's values filled in and the ``preset`` key removed."""
    out = copy.deepcopy(dict(doc))
    if isinstance(out.get("coating"), Mapping):
        out["coating"] = [out["coating"]]
    fills = preset_fills(out)
    out.pop("preset", None)
    return apply_overrides(out, fills)
