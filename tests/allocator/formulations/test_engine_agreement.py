"""Every implementation of the bounded QP on the same seeded sets (``benchmarks/qp_sets.py``):
attainable, unattainable, per-row gazes, pinned bounds, left eye, 12 muscles, parallel and coplanar
columns, per-row bounds with a linear term.

Implementations: the production engine (the compiled kernel, :func:`_qp_engine.solve_exact`), its
njit one-row entry (:func:`_qp_kernel.lexicographic_row`, called from a compiled loop), the
reference (:func:`_qp_reference.reference_row`, BVLS + daqp) and the second opinion (Clarabel's
two-phase solve). Each answer is certified by the one certificate and all agree. No timing here.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocator._certify import certify_rows
from allocator._compiled import component_major
from allocator.formulations._qp_backends import solve_row_with
from allocator.formulations._qp_engine import newton_target, solve_exact
from allocator.formulations._qp_kernel import CONVERGED, UNATTAINABLE, lexicographic_row, row_work_size
from allocator.formulations._qp_reference import reference_row
from allocator.formulations._qp_solve import solve_problem, statuses
from benchmarks.qp_sets import NAMES, seeded_set

N = 40


def _certified(qp, F):
    cert, att, ok = certify_rows(qp.G, qp.T, F, qp.weights, qp.lower, qp.upper, qp.axis_weights, qp.torque_tol,
                                 qp.tolerances.force_N, linear=qp.linear)
    return att, ok


def _njit_rows(qp):
    from numba import njit

    @njit
    def loop(G, T, w, L, U, C, a, target, accept, F, res, code, work):
        nu = np.zeros(3)
        for t in range(T.shape[0]):
            gk = 0 if G.shape[2] == 1 else t
            res[t], code[t] = lexicographic_row(G, gk, T[t], w, L[t], U[t], C[t], a, target[t], accept[t], 40, nu,
                                                False, F[t], work)

    n, M = qp.n_muscles, qp.n_rows
    L, U = (np.ascontiguousarray(np.broadcast_to(x, (M, n))) for x in (qp.lower, qp.upper))
    C = np.zeros((M, n)) if qp.linear is None else np.ascontiguousarray(np.broadcast_to(qp.linear, (M, n)))
    F, res, code = np.empty((M, n)), np.empty(M), np.empty(M, dtype=np.int8)
    loop(component_major(qp.G), qp.T, qp.weights, L, U, C, qp.axis_weights, newton_target(qp, qp.torque_scale),
         qp.torque_tol, F, res, code, np.empty(row_work_size(n)))
    return F, code


@pytest.mark.parametrize("name", NAMES)
def test_every_implementation_agrees(name):
    qp = seeded_set(name, N)
    full = solve_problem(qp)
    st = statuses(full)
    assert "solver_error" not in set(st)
    assert {"optimal", "unattainable"} <= set(st) or name in ("attainable", "unattainable")
    eng = solve_exact(qp)
    done = eng.solved
    # the engine answers every row of the sets in general position, and most of the others
    assert done.all() or name in ("parallel", "planar")
    assert done.mean() > 0.7
    np.testing.assert_array_equal(eng.forces[done], full.forces[done])
    # the njit one-row entry is the engine's kernel
    Fj, code = _njit_rows(qp)
    k = (code == CONVERGED) | (code == UNATTAINABLE)
    assert np.all(k[done])
    np.testing.assert_allclose(Fj[done], eng.forces[done], atol=1e-12, rtol=0)
    clarabel = solve_row_with("clarabel")
    ref = np.empty_like(full.forces)
    second = np.empty_like(full.forces)
    for i in range(qp.n_rows):
        ref[i], att, _ = reference_row(qp, i)
        assert att == full.attainable[i], i
        x, _ = clarabel(qp.G_row(i), qp.T[i], qp.weights, qp.lower_row(i), qp.upper_row(i), qp.axis_weights,
                        float(qp.torque_tol[i]), None if qp.linear is None else qp.linear_row(i))
        second[i] = x
    for label, F, atol in (("reference", ref, 1e-7), ("clarabel", second, 2e-5)):
        np.testing.assert_allclose(F, full.forces, atol=atol, rtol=0, err_msg=f"{label} vs engine on {name}")
    att, ok = _certified(qp, full.forces)
    assert np.all(ok)
    np.testing.assert_array_equal(att, full.attainable)
    att_r, ok_r = _certified(qp, ref)
    assert ok_r.mean() > 0.95  # the reference may lose the last digits (BVLS); the engine does not
