"""Printing an aggregate: one watertight, printable solid from its placed meshes.

Backend-neutral: it needs only an aggregate and the meshes of its shapes, whichever
backend grew it. :func:`export_print` is the entry point (the exact backend's export and
``scarlet export`` call it). One union, two files: ``aggregate.stl`` in model units and
``aggregate_print.stl`` (and ``aggregate_print.3mf``) in millimetres, scaled so that the
longest side of the bounding box is the print target's ``size_mm``
(:class:`~scarlet.printing.target.PrintTarget`, the ``[print]`` table).

Steps, all driven by the print scale s (mm per model unit) and the printer's minimum
feature f (mm; the fractions are in :mod:`scarlet.printing.tolerances`):

1. **Detail** (:mod:`scarlet.printing.detail`). Each particle mesh is simplified by
   manifold3d (a subset of its vertices, every surface moved by less than the tolerance)
   to ε = f / 10 at print scale: 0.04 mm for a 0.4 mm nozzle, a tenth of the narrowest
   printed line and a quarter of a 0.15 mm layer; 0.01 mm for a 0.1 mm resin printer,
   below its 0.035–0.05 mm pixel. No faceting a printer can reproduce shows, and the
   file is half that of ε = f / 20 (27Sk21 loose, 750 particles at 50 mm: 0.29 M particle
   triangles instead of 0.64 M; 5,210: 1.0 M instead of 2.2 M; the union and the checks
   scale with them). A particle close to the minimum feature keeps about a hundred
   triangles. One simplified copy is kept per shape and tolerance level (levels a factor
   √2 apart, the finer one taken), shared by its placements.
2. **Necks** (:mod:`scarlet.printing.necks`). Every recorded contact, and any pair closer
   than its neck, gets a capsule of diameter max(bond × smaller maximum length, f / s),
   with s taken as small as the necks could make it (they may widen the bounding box).
3. **Union** in spatial pieces of bounded size (:mod:`scarlet.printing.union`), with its
   memory estimated first (:func:`scarlet.printing.union.check_memory`: the union's own
   peak, or the solid held while the checks below run, whichever is larger); the
   particles first (the solid), then the necks (the bond volume is the difference).
4. **Clean-up** (:mod:`scarlet.printing.cleanup`). Slivers (triangles with an angle < 1°
   or an area < (f/20)², left where necks cut particle faces) are collapsed or flipped
   away (no change moves the surface more than f / 10, every change re-checked for
   crossings). Before it, the surface is rounded to float32 as the STL stores it (so the
   clean-up sees what a slicer reads), and enclosed voids smaller than f on every side
   (trapped where particles nearly touch; a slicer would count each as a part) are
   filled. Where the clean-up is stuck (tangles at sharp folds where several particles
   and necks meet) or faces touch with no material between
   (:mod:`scarlet.printing.checks.contacts`), the tangle is filled
   (:mod:`scarlet.printing.cleanup.fills`: a convex fill grown by f / 4, below what the
   print shows) and the clean-up runs again, up to
   :data:`~scarlet.printing.tolerances.FILL_ROUNDS` times with twice the margin each.
   The fills' volume is part of the bond volume. Any sliver or contact still left is
   counted and noted (slicers accept them).
5. **Checks** of the file as written, as a slicer and a mesh checker see it
   (:mod:`scarlet.printing.checks`, float32 coordinates with equal positions merged):
   watertight, no pinch points, one body (faces joined by shared edges, the count
   admesh and PrusaSlicer report), no self-intersection (an independent
   triangle–triangle test over every face, :mod:`scarlet.printing.checks.crossings`),
   and no faces touching (:mod:`scarlet.printing.checks.contacts`); the verdict and its
   reasons (:mod:`scarlet.printing.checks.verdict`) go into the
   :class:`~scarlet.printing.report.PrintReport`.
"""

from typing import TYPE_CHECKING

from scarlet.runtime.lazy import lazy_exports

if TYPE_CHECKING:  # the names below, for type checkers and editors
    from scarlet.printing.export import aggregate_necks, export_print, export_printable
    from scarlet.printing.report import PrintReport
    from scarlet.printing.solids import overlap_volume
    from scarlet.printing.target import PrintTarget

#: Public name -> its module, imported on first use: the config needs only the target,
#: and must not load trimesh, manifold3d and the compiled checks with it.
_EXPORTS = {
    "PrintReport": "scarlet.printing.report",
    "PrintTarget": "scarlet.printing.target",
    "aggregate_necks": "scarlet.printing.export",
    "export_print": "scarlet.printing.export",
    "export_printable": "scarlet.printing.export",
    "overlap_volume": "scarlet.printing.solids",
}
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)

__all__ = [
    "PrintReport",
    "PrintTarget",
    "aggregate_necks",
    "export_print",
    "export_printable",
    "overlap_volume",
]
