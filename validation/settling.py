"""Settling: the drag laws on spheres and spheroids, and the real aggregates' velocities.

* **Spheres.** The terminal velocity solver against the analytic Stokes velocity
  Δρ·g·d²/(18μ) (every law), and the standard-sphere law against the ``fluids``
  library's own solver of the same curve (Clift, Grace & Weber 1978). Each shape law's
  sphere limit (e = f = 1, Ψ = 1) against the standard drag curve over Re = 0.01–10⁵: in
  creeping flow both are 24/Re; at intermediate Re the published constants put them
  below the curve (measured).
* **Spheroids in creeping flow.** The laws' Stokes shape factors (1/k_S of Bagheri &
  Bonadonna, K₁ of Ganser) against the exact orientation-averaged settling velocity of
  prolate and oblate spheroids (Oberbeck's resistances, `scarlet_validation.spheroid_stokes`), each
  relative to the volume-equivalent sphere. Measured, not checked: neither paper states
  an accuracy of its Stokes factor per shape, and the deviations at extreme aspect ratios
  (up to 18 %) are findings about the laws, reported here and in docs/settling.md.
* **Descriptors.** Elongation, flatness and sphericity of built-in ellipsoid meshes
  against the closed forms.
* **Real aggregates.** 27Sk21 and EJ15 (loose, random order, ash ellipsoids: the builds of
  the *Real aggregates* family, reused) grown by both backends: the predicted terminal
  velocity in air at 20 °C (Bagheri & Bonadonna, mesh envelope) with its spread over the
  seeds, the difference of the two backends with twice its standard error (measured:
  with a few seeds the verdict is weak either way), and a figure of velocity against
  size with the velocity 27Sk21's measured size and density imply
  (``examples/fits/27Sk21.toml``).
"""

from __future__ import annotations

import math
import time

from fluids.drag import Clift, v_terminal

from scarlet.placements import ShapeSpec
from scarlet.settling.descriptors import envelope_descriptors
from scarlet.settling.drag import LAWS, BagheriBonadonna, Ganser
from scarlet.settling.ellipsoid import ellipsoid_descriptors
from scarlet.settling.fluid import STANDARD_GRAVITY, air, named_fluid
from scarlet.settling.terminal import stokes_velocity, terminal_velocity
from scarlet.shapes.shape import load_shape
from scarlet_validation.compare import DEFAULT_SETTINGS, seeds_for, study_specs
from scarlet_validation.context import Context
from scarlet_validation.real_aggregates import TITLE as REAL_TITLE
from scarlet_validation.real_aggregates import configuration
from scarlet_validation.report import markdown_table, number
from scarlet_validation.results import Figure, Row, Section
from scarlet_validation.runs import mean_std
from scarlet_validation.spheroid_stokes import random_orientation_velocity_ratio

TITLE = "Settling"
SHAPE_LAWS = ("bagheri-bonadonna", "ganser")
#: Reynolds numbers at which the shape laws' sphere limits meet the standard curve.
SPHERE_REYNOLDS = (0.01, 0.1, 1.0, 10.0, 30.0, 100.0, 300.0, 1e3, 1e4, 1e5)
#: Creeping flow: both laws are 24/Re there, the curve within this (relative).
CREEPING_TOLERANCE = 0.02
#: Semi-axis ratios (axial / equatorial) of the spheroids: prolate above 1, oblate below.
SPHEROID_RATIOS = (2.0, 4.0, 10.0, 0.5, 0.25, 0.1)
#: Built-in ellipsoids [L, I, S] whose descriptors are checked (relative tolerance).
ELLIPSOIDS = ((10.0, 5.0, 2.5), (10.0, 7.5, 7.5), (10.0, 10.0, 2.5))
DESCRIPTOR_TOLERANCE = 0.01
#: 27Sk21 observed (Rossi & Bonadonna 2021, Table 1): size (µm) and implied velocity (m/s).
OBSERVED_27SK21 = {"size": (635.0, 50.0), "velocity": (1.21, 0.17)}


def _sphere(diameter: float):
    return ellipsoid_descriptors(diameter / 2, diameter / 2, diameter / 2)


def sphere_rows() -> list[Row]:
    """The solver against Stokes and against fluids; the sphere limits against the curve."""
    rows = []
    water = named_fluid("water")
    for law in LAWS:
        result = terminal_velocity(_sphere(2e-6), 2500.0, water, STANDARD_GRAVITY, law)
        exact = stokes_velocity(2e-6, 2500.0 - water.density, water, STANDARD_GRAVITY)
        rows.append(Row("sphere 2 µm in water: v / v_Stokes", "given", "-", law, 1.0,
                        result.velocity / exact, 1e-4,
                        source="Stokes: Δρ·g·d²/(18μ)"))  # fmt: skip
    gas = air()
    for diameter in (5e-5, 5e-4, 5e-3):
        result = terminal_velocity(_sphere(diameter), 2500.0, gas, STANDARD_GRAVITY,
                                   "standard-sphere")  # fmt: skip
        expected = v_terminal(diameter, 2500.0, gas.density, gas.viscosity, Method="Clift")
        rows.append(Row(f"sphere {diameter * 1e6:g} µm in air: v (m/s)", "given", "-",
                        f"standard-sphere, Re {result.reynolds:.3g}", expected,
                        result.velocity, 1e-6 * expected,
                        source="fluids.drag.v_terminal, same curve"))  # fmt: skip
    sphere = _sphere(1.0)
    for law in SHAPE_LAWS:
        for reynolds in SPHERE_REYNOLDS:
            curve = Clift(reynolds)
            value = LAWS[law].coefficient(reynolds, sphere, 2.0) / curve
            creeping = reynolds <= 0.1
            rows.append(Row(f"sphere C_D / standard curve, Re = {reynolds:g}", "given", "-",
                            law, 1.0, value,
                            CREEPING_TOLERANCE if creeping else math.inf,
                            source="Clift, Grace & Weber 1978",
                            kind="check" if creeping else "comparison"))  # fmt: skip
    return rows


def spheroid_rows() -> list[Row]:
    """Stokes shape factors of the laws against the exact spheroid velocities."""
    rows = []
    for ratio in SPHEROID_RATIOS:
        body = ellipsoid_descriptors(ratio, 1.0, 1.0) if ratio > 1 else (
            ellipsoid_descriptors(1.0, 1.0, ratio))  # fmt: skip
        exact = random_orientation_velocity_ratio(ratio, 1.0)
        kind = "prolate" if ratio > 1 else "oblate"
        k_s, _ = BagheriBonadonna.corrections(body, 2.0)
        k1, _ = Ganser.factors(body)
        for law, value in (("bagheri-bonadonna", 1.0 / k_s), ("ganser", k1)):
            rows.append(Row(f"{kind} spheroid {ratio:g}:1, Stokes v / v_sphere", "given", "-",
                            law, exact, value, math.inf,
                            source="Oberbeck 1876 (Happel & Brenner §4-26), random "
                            "orientation", kind="comparison"))  # fmt: skip
    return rows


def descriptor_rows() -> list[Row]:
    """e, f and Ψ of built-in ellipsoid meshes against the closed forms."""
    rows = []
    for axes in ELLIPSOIDS:
        shape = load_shape(ShapeSpec.of("ellipsoid", {"axes": list(axes), "subdivisions": 5}))
        found = envelope_descriptors(shape.hull_vertices)
        exact = ellipsoid_descriptors(*(a / 2 for a in axes))
        label = "×".join(f"{a:g}" for a in axes)
        for field in ("elongation", "flatness", "sphericity"):
            expected = getattr(exact, field)
            rows.append(Row(f"ellipsoid {label} mesh: {field}", "given", "mesh",
                            "subdivisions 5", expected, getattr(found, field),
                            DESCRIPTOR_TOLERANCE * expected,
                            source="closed form (Legendre's area)"))  # fmt: skip
    return rows


def _aggregate_specs(ctx: Context):
    """The real-aggregate builds (those of the Real aggregates family, same keys)."""
    p = ctx.profile
    studies = []
    for name in p.real_aggregates:
        doc = configuration(ctx, name, "loose", "random", "ellipsoids")
        label = f"{name} loose, random order, ellipsoids"
        seeds = seeds_for(doc, p.real_repetitions)
        studies.append((name, label, study_specs(doc, ctx.examples, label, DEFAULT_SETTINGS,
                                                 seeds)))  # fmt: skip
    return studies


def aggregate_rows(ctx: Context, section: Section) -> None:
    """Velocities of the real aggregates over seeds, both backends; the figure."""
    studies = _aggregate_specs(ctx)
    records = ctx.run([s for _, _, specs in studies for s in specs], REAL_TITLE)
    table, points = [], {}
    for name, label, _ in studies:
        by_backend = {}
        for setting in DEFAULT_SETTINGS:
            runs = [r for r in records if r.group == label and r.backend == setting.backend
                    and r.ok and "mesh" in r.settling_velocity]  # fmt: skip
            velocities = [r.settling_velocity["mesh"] for r in runs]
            by_backend[setting.backend] = velocities
            mean, sd = mean_std(velocities)
            reynolds = mean_std([r.settling_reynolds["mesh"] for r in runs])[0]
            sizes = mean_std([r.size for r in runs])[0]
            section.rows.append(Row(f"{name}: terminal velocity in air (m/s)", setting.backend,
                                    "mesh", f"{len(runs)} seeds, s.d. {number(sd, 2)}", mean,
                                    mean, source="bagheri-bonadonna"))  # fmt: skip
            table.append([name, setting.backend, str(len(runs)), number(sizes, 4),
                          f"{number(mean, 4)} ± {number(sd, 2)}", number(reynolds, 3)])  # fmt: skip
            points[f"{name}, {setting.backend}"] = ([r.size for r in runs], velocities)
        spheres, exact = by_backend["spheres"], by_backend["exact"]
        if spheres and exact:
            bound = 2.0 * math.sqrt(sum(
                (mean_std(v)[1] ** 2 / len(v)) if len(v) > 1 else math.inf
                for v in (spheres, exact)))  # fmt: skip
            section.rows.append(Row(f"{name}: velocity, sphere backend vs exact", "spheres",
                                    "mesh", f"2·SE of the difference: {number(bound, 2)}",
                                    mean_std(exact)[0], mean_std(spheres)[0], math.inf,
                                    source="exact backend, same seeds",
                                    kind="comparison"))  # fmt: skip
    header = ["aggregate", "backend", "seeds", "D_agg (µm)", "velocity (m/s)", "Re"]
    section.tables.append(markdown_table(header, table))
    if points:
        path = ctx.out / "settling_velocity_size.png"
        velocity_figure(points, path)
        section.figures.append(Figure(path.name, "Terminal velocity in air against size "
                                      "of every real-aggregate build (Bagheri & Bonadonna, "
                                      "mesh envelope), spheres of constant density for "
                                      "reference, and the velocity 27Sk21's observed size and "
                                      "density imply."))  # fmt: skip


def velocity_figure(points, path) -> None:
    """Velocity against size: the builds, constant-density curves and 27Sk21 observed."""
    import numpy as np

    from scarlet.plotting.figure import new_figure, save_figure

    fig = new_figure(6.4, 4.8)
    ax = fig.add_subplot()
    sizes = np.geomspace(100.0, 2000.0, 60)
    shape = ellipsoid_descriptors(1.0, 1.0, 1.0)
    gas = air()
    for density, style in ((300.0, ":"), (500.0, "--"), (1000.0, "-.")):
        curve = [terminal_velocity(shape.scaled(d * 1e-6 / 2.0), density, gas).velocity
                 for d in sizes]  # fmt: skip
        ax.plot(sizes, curve, style, color="0.5", lw=1, label=f"sphere, {density:g} kg/m³")
    for label, (x, y) in points.items():
        ax.plot(x, y, "o", ms=5, alpha=0.8, label=label)
    (size, size_sd), (v, v_sd) = OBSERVED_27SK21["size"], OBSERVED_27SK21["velocity"]
    ax.errorbar([size], [v], xerr=[size_sd], yerr=[v_sd], fmt="s", color="k", ms=6,
                label="27Sk21 observed (implied)")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("size D_agg (µm)")
    ax.set_ylabel("terminal velocity in air (m/s)")
    ax.legend(fontsize="small")
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """The settling family (see the module docstring)."""
    started = time.perf_counter()
    section = Section("settling", TITLE, intro=__doc__.split("\n\n", 1)[1].strip())
    section.rows += sphere_rows() + spheroid_rows() + descriptor_rows()
    aggregate_rows(ctx, section)
    section.advice = (
        "Use Bagheri & Bonadonna (the default) for aggregates: its shape factors follow e, f "
        "and the envelope's d_eq³/(L·I·S). Where a velocity must be compared with a sphere "
        "measurement, note that both laws' sphere limits fall below the standard drag curve "
        "at intermediate Re (the rows above): a law's own sphere is faster than a real one."
    )
    section.elapsed_s = time.perf_counter() - started
    return section
