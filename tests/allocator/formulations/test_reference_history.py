"""The cvxpy references answer a row the same whatever was solved before it in the process.

cvxpy keeps the Clarabel solver of a parametrised problem and, with ``warm_start`` (its default),
re-uses it for the next solve through ``update()``: the next row then depended on the rows solved
before it, and a row that passed alone came back ``solver_error`` after others (issue 21). Each
reference now builds a fresh solver per solve; these tests compare a row solved before and after
other rows, bit for bit, for every criterion and for the QP backend."""

import numpy as np
import pytest

from allocator import allocate_batch

pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


@pytest.fixture(scope="module")
def rows(model):
    rng = np.random.default_rng(14)
    gz = rng.uniform(-30, 30, size=(14, 2))
    c = model.lam / model.max_force
    H = model.moment_matrix(gz) / c[None, None, :]
    a = rng.uniform(0, 1, size=(14, 6)) * (rng.uniform(size=(14, 6)) < 0.75)
    return gz, np.einsum("Nij,Nj->Ni", H, a)


@pytest.mark.parametrize("strategy, opts", [
    ("recruitment", {"criterion": "polynomial"}),
    ("recruitment", {"criterion": "polynomial", "p": 4.0}),
    ("recruitment", {"criterion": "linear"}),
    ("recruitment", {"criterion": "min_max"}),
    ("nonnegative_qp", {}),
])
def test_a_reference_row_does_not_depend_on_the_rows_solved_before(rows, strategy, opts):
    gz, T = rows
    first = allocate_batch(T[:3], gazes=gz[:3], strategy=strategy, backend="cvxpy", **opts)
    allocate_batch(T[3:], gazes=gz[3:], strategy=strategy, backend="cvxpy", **opts)
    again = allocate_batch(T[:3], gazes=gz[:3], strategy=strategy, backend="cvxpy", **opts)
    np.testing.assert_array_equal(first.forces, again.forces)
    np.testing.assert_array_equal(first.status, again.status)
