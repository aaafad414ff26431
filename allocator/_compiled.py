"""What the compiled (numba) kernels share: their compile options and input layout.

Kernels: the engine's row solve (:mod:`.formulations._qp_kernel`), the result's diagnostics
(:mod:`.formulations._diagnostics`) and G(gaze) (:mod:`._moment_kernel`). Each is compiled for one
signature — C-contiguous, read-only float64 inputs — so a machine compiles it once (numba's cache,
``NUMBA_CACHE_DIR``) whatever arrays the caller has.
"""

from __future__ import annotations

import numpy as np

__all__ = ["JIT", "INLINE", "component_major", "readonly"]


def _options() -> dict:
    """``cache``: compiled once per machine; ``nogil``: chunks may run on threads; ``error_model``
    numpy: a division by zero gives inf/nan (the kernels test for them), no exception check.

    ``_nrt=False``: the kernels allocate nothing — their callers pass every output and scratch array —
    so numba's reference counting of arrays is switched off. With it on, every array a row touches is
    reference-counted on every row (atomic updates the compiler cannot prune across the row loop):
    measured 2× the whole per-row solve. It is numba's own (underscored) target option; a numba
    without it compiles the same kernels with reference counting, only slower."""
    from numba.core.cpu import CPUTargetOptions

    opts = dict(cache=True, nogil=True, error_model="numpy")
    if hasattr(CPUTargetOptions, "_nrt"):
        opts["_nrt"] = False
    return opts


#: Options of every kernel entry point.
JIT = _options()
#: Options of the kernels' helpers, inlined into their callers' row loops.
INLINE = dict(JIT, inline="always")


def component_major(G: np.ndarray) -> np.ndarray:
    """G (M, 3, n) as the read-only (3, n, M) array the kernels index (``G[a, i, k]``): a view, with
    no copy, of the component-major block :meth:`allocator.EyeModel.moment_matrix` returns."""
    return readonly(np.transpose(G, (1, 2, 0)))


def readonly(x) -> np.ndarray:
    """x as a C-contiguous float64 array marked read-only (a view when it is one already, else a
    copy): every input of a kernel has that one type, so each kernel is compiled for one signature."""
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a
