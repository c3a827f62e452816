"""How a run uses the machine: compiled kernels, memory, progress, parallel tasks.

Modules: :mod:`~scarlet.runtime.jit` (optional numba kernels),
:mod:`~scarlet.runtime.memory` (refuse up front what cannot fit),
:mod:`~scarlet.runtime.progress` (progress bars) and :mod:`~scarlet.runtime.parallel`
(the resumable parallel task runner).
"""
