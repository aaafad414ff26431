"""recruitment's LP criteria on inline models of 7–16 muscles: HiGHS per row (polynomial in the muscle
count; the vertex enumeration took 10–25 s and gigabytes per row at 16 muscles, issue 21), each
answer against an independent solve (cvxpy + Clarabel: the LP, then the least Σa² on its optimal
face), and six muscles still on the enumeration."""

import warnings

import numpy as np
import pytest

from allocator import EyeModel, allocate, allocate_batch
from allocator.formulations._recruitment_highs import ENUMERATE_MAX

pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


def inline(k: int) -> EyeModel:
    """The six bundled muscles repeated, each copy's points moved by 0.3 mm (as the issue's attack)."""
    d = EyeModel.default().to_dict()
    out = []
    for j in range(k):
        m = dict(d["muscles"][j % 6])
        m["name"] = f"M{j}"
        shift = 0.3 * (j // 6)
        m["origin_mm"] = [c + shift for c in m["origin_mm"]]
        m["insertion_mm"] = [c + 0.5 * shift for c in m["insertion_mm"]]
        out.append(m)
    d.update(muscles=out, name=f"inline{k}", muscle_set="custom")
    return EyeModel.from_dict(d)


def reference(criterion, H, T, w):
    import cvxpy as cp

    n = H.shape[1]
    x = cp.Variable(n)
    cons = [H @ x == T, x >= 0, x <= 1]
    phi = w @ x if criterion == "linear" else cp.max(cp.multiply(w, x))
    kw = {"tol_feas": 1e-11, "tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "warm_start": False}
    p = cp.Problem(cp.Minimize(phi), cons)
    p.solve(solver=cp.CLARABEL, **kw)
    v = p.value
    extra = [w @ x <= v + 1e-9 * abs(v)] if criterion == "linear" else [cp.multiply(w, x) <= v + 1e-9 * abs(v)]
    cp.Problem(cp.Minimize(cp.sum_squares(x)), cons + extra).solve(solver=cp.CLARABEL, **kw)
    return v, np.asarray(x.value, dtype=float)


@pytest.mark.parametrize("k", [7, 12, 16])
@pytest.mark.parametrize("criterion", ["linear", "min_max"])
def test_many_muscles_agree_with_an_independent_solve(k, criterion):
    m = inline(k)
    rng = np.random.default_rng(k)
    gz = rng.uniform(-25, 25, size=(5, 2))
    c = m.lam / m.max_force
    H = m.moment_matrix(gz) / c[None, None, :]
    a = rng.uniform(0, 0.6, size=(5, k)) * (rng.uniform(size=(5, k)) < 0.5)
    T = np.einsum("Nij,Nj->Ni", H, a)
    w = np.linspace(0.8, 1.4, k)
    r = allocate_batch(T, gazes=gz, strategy="recruitment", model=m, criterion=criterion, weights=w.tolist())
    assert (r.status == "optimal").all() and r.n_reference == 0
    assert set(r.backend) == {f"exact:{criterion}+highs"}
    assert np.all(r.certificate <= 1e-7)
    A = r.extra["activation"]
    for i in range(5):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            v, x = reference(criterion, H[i], T[i], w)
        mine = A[i] @ w if criterion == "linear" else np.max(w * A[i])
        assert abs(mine - v) <= 1e-7 * (1 + abs(v))
        np.testing.assert_allclose(A[i], x, atol=1e-5)
    # One call gives the same answer.
    one = allocate(T[0], gaze={"horizontal_deg": gz[0, 0], "vertical_deg": gz[0, 1]}, strategy="recruitment", model=m,
                   criterion=criterion, weights=w.tolist())
    np.testing.assert_allclose(one.forces, r.forces[0], rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize("criterion", ["linear", "min_max"])
def test_unattainable_rows_of_a_many_muscle_model_are_results(criterion):
    m = inline(12)
    r = allocate_batch([[0.0, 0.0, 500.0], [0.0, 0.0, 3.0]], strategy="recruitment", model=m, criterion=criterion)
    assert list(r.status) == ["unattainable", "optimal"]


def test_six_muscles_keep_the_enumeration():
    assert ENUMERATE_MAX == 6
    r = allocate_batch([[0.0, 0.0, 3.0]], strategy="recruitment", criterion="min_max")
    assert r.backend[0] == "exact:min_max" and r.status[0] == "optimal"
