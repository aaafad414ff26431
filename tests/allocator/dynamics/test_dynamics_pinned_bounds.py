"""Pinned muscles (lower == upper, here upper = 0) with an unattainable torque: the forces are the
least-squares ones of the remaining muscles and the status is ``unattainable``, not ``solver_error``
(regression: the KKT certificate once counted a pinned muscle as "at its lower bound" and demanded a
sign of its multiplier that the upper bound legitimately prevents)."""

import numpy as np
from scipy.optimize import nnls

from allocator import allocate


def test_pinned_muscles_with_unattainable_torque_are_certified(model):
    T = np.array([-1.0, 0.0, 0.0])
    r = allocate(T, strategy="nonnegative_qp", upper={"LR": 0, "MR": 0, "SR": 0, "IO": 0})
    idx = [model.index("IR"), model.index("SO")]
    x, _ = nnls(model.moment_matrix()[:, idx], T)
    assert np.allclose(r.forces[idx], x, atol=1e-9)  # the forces are right ...
    assert r.status == "unattainable"  # ... the status is not
