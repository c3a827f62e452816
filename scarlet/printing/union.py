"""The boolean union of many placed solids, in spatial pieces of bounded size.

One ``batch_boolean`` over thousands of particles evaluates the whole CSG tree at once
and holds every particle's world mesh with all intermediate results (24 GB for 5,210
particles of 5,120 triangles). Here the particles are sorted along a Z-order (Morton)
curve of their centres, so that consecutive particles are neighbours in space, and cut
into pieces of at most ``budget`` triangles. Each piece is united and evaluated on its
own (its world meshes exist only while it is united); the pieces are then merged
pairwise along the same curve, neighbour with neighbour, so that every merge joins two
touching regions and the seam work stays small. Progress is shown per piece.
"""

from __future__ import annotations

from collections.abc import Sequence

import manifold3d
import numpy as np

from scarlet.printing.checks.crossings import z_order
from scarlet.runtime import memory, progress

#: Triangles per piece united in one go. The piece size hardly matters for time: CPU
#: seconds of the union with necks of 27Sk21 loose (750 particles, 50 mm), two runs each,
#: 6.7–7.5 at 50,000, 6.1–6.8 at 100,000, 6.0–6.1 at 200,000, 5.0–6.0 at 400,000 and
#: 5.4–5.7 at 800,000; smaller pieces bound the memory of each step.
PIECE_TRIANGLES = 200_000
#: Peak bytes per input triangle (particle and neck meshes) of the union phase: pieces,
#: their merges and the necks joined, manifold3d's working memory included. Measured on
#: 27Sk21 loose at 50 mm, peak resident set above the process's start: 900 B for 750
#: particles (0.73 M input triangles, 0.66 GB) and for 5,210 (2.96 M, 2.69 GB).
UNION_BYTES_PER_TRIANGLE = 1000
#: Bytes per input triangle of the united solid while the later phases hold it
#: (measured 440 to 570 B on the same two aggregates).
SOLID_BYTES_PER_TRIANGLE = 600


def estimated_bytes(n_triangles: int, later_bytes_per_triangle: float = 0.0) -> int:
    """Peak memory of the union of solids and of the phases after it.

    Peak memory of the union of solids with ``n_triangles`` in total, and of the
    phases after it that hold the solid and need ``later_bytes_per_triangle`` more.
    """
    later = SOLID_BYTES_PER_TRIANGLE + later_bytes_per_triangle
    return int(max(UNION_BYTES_PER_TRIANGLE, later) * n_triangles)


def check_memory(n_triangles: int, what: str, later_bytes_per_triangle: float = 0.0) -> int:
    """Estimate the union's memory; refuse clearly if the machine cannot give it.

    Estimate the union's memory (see :func:`estimated_bytes`); refuse clearly if the
    machine cannot give it.

    Returns
    -------
    int
        The estimate in bytes.

    Raises
    ------
    ScarletError
        If the estimate exceeds the available memory.
    """
    need = estimated_bytes(n_triangles, later_bytes_per_triangle)
    memory.require(
        f"{what}: the union of {n_triangles:,} triangles",
        need,
        "print smaller ([print] size_mm) or coarser ([print] min_feature_mm), or set "
        "[output] stl = false if only the numbers are needed",
    )
    return need


def _evaluated(solid: manifold3d.Manifold) -> manifold3d.Manifold:
    """Force manifold3d's lazy CSG tree to be computed now (and its inputs released)."""
    solid.num_tri()
    return solid


def unite(
    solids: Sequence[manifold3d.Manifold],
    centres: np.ndarray,
    triangles: np.ndarray,
    budget: int = PIECE_TRIANGLES,
    description: str = "uniting particles",
) -> manifold3d.Manifold:
    """The union of ``solids`` computed in spatial pieces of at most ``budget`` triangles.

    Parameters
    ----------
    solids
        The solids (transformed manifold3d objects are cheap until evaluated).
    centres
        A point of each solid (N, 3), for the spatial order.
    triangles
        Triangle count of each solid.
    budget
        Triangles per piece.
    description
        Progress bar label.
    """
    if len(solids) == 0:
        return manifold3d.Manifold()
    order = z_order(np.asarray(centres, dtype=float))
    cumulative = np.cumsum(np.asarray(triangles, dtype=np.int64)[order])
    cut = np.flatnonzero(np.diff(cumulative // max(budget, 1)) > 0) + 1
    chunks = np.split(order, cut)
    with progress.task(description, total=2 * len(chunks) - 1, unit="piece") as bar:
        pieces = []
        for chunk in chunks:
            pieces.append(
                _evaluated(
                    manifold3d.Manifold.batch_boolean(
                        [solids[k] for k in chunk], manifold3d.OpType.Add
                    )
                )
            )
            bar.advance()
        while len(pieces) > 1:
            merged = [_evaluated(pieces[k] + pieces[k + 1]) for k in range(0, len(pieces) - 1, 2)]
            bar.advance(len(merged))
            pieces = merged + pieces[len(merged) * 2 :]
    return pieces[0]
