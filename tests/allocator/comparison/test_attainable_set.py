"""The attainable torque set: zonotope geometry, membership against an LP, margins against
independent solvers (LP feasibility, the bounded QP's residual), per-row gazes, degenerate bounds."""

from itertools import combinations

import numpy as np
import pytest
from scipy.optimize import linprog

from allocator import EyeModel, OptionError, UnknownMuscleError, allocate_batch
from allocator.comparison import attainable_margins, attainable_set

UPPER = 1.471


def lp_feasible(G, T, lower, upper):
    """Is there F with G F = T, lower ≤ F ≤ upper? (HiGHS LP with a zero objective.)"""
    r = linprog(np.zeros(G.shape[1]), A_eq=G, b_eq=T, bounds=list(zip(lower, upper)), method="highs")
    assert r.status in (0, 2), r.message
    return r.status == 0


@pytest.fixture(scope="module")
def primary():
    return attainable_set()


def test_zonotope_geometry(primary):
    S = primary
    # Six generators in general position: 2·C(6,2) = 30 parallelogram facets, 2·(1 + 5 + 10) = 32 vertices.
    assert S.vertices.shape == (32, 3)
    assert len(S.faces) == 30 and all(len(f) == 4 for f in S.faces)
    edges = {tuple(sorted((int(f[k]), int(f[(k + 1) % len(f)])))) for f in S.faces for k in range(len(f))}
    assert len(S.vertices) - len(edges) + len(S.faces) == 2  # Euler
    np.testing.assert_allclose(np.linalg.norm(S.normals, axis=1), 1.0)
    assert np.all(S.vertices @ S.normals.T <= S.offsets + 1e-9)
    for f, nu, off in zip(S.faces, S.normals, S.offsets):
        P = S.vertices[f]
        np.testing.assert_allclose(P @ nu, off, atol=1e-9)
        # Counter-clockwise seen from outside: consecutive edge cross products point along the normal.
        for k in range(len(f)):
            a, b, c = P[k], P[(k + 1) % len(f)], P[(k + 2) % len(f)]
            assert np.cross(b - a, c - b) @ nu > 0
    # Volume of a zonotope: Σ over generator triples of |det|.
    E = S.G * (S.upper - S.lower)
    vol = sum(abs(np.linalg.det(E[:, list(c)])) for c in combinations(range(6), 3))
    assert S.volume == pytest.approx(vol, rel=1e-10)
    # Support function equals the best vertex; the centre is the centre of symmetry.
    d = np.random.default_rng(0).normal(size=(20, 3))
    np.testing.assert_allclose(S.support(d), (d @ S.vertices.T).max(axis=1), rtol=1e-12)
    np.testing.assert_allclose(np.sort(S.vertices - S.centre, axis=0), np.sort(S.centre - S.vertices, axis=0), atol=1e-9)


@pytest.mark.parametrize("gaze", [None, {"horizontal_deg": 20.0, "vertical_deg": -10.0}])
def test_membership_agrees_with_lp(model, gaze):
    S = attainable_set(model, gaze)
    rng = np.random.default_rng(11)
    T = rng.uniform(S.vertices.min(axis=0) * 1.2, S.vertices.max(axis=0) * 1.2, size=(250, 3))
    margin = S.margin(T)
    inside = S.contains(T)
    assert 0.2 < inside.mean() < 0.8  # both sides are exercised
    checked = 0
    for t, m, ins in zip(T, margin, inside):
        if abs(m) < 1e-6:
            continue  # on the boundary: both answers are right within tolerance
        assert lp_feasible(S.G, t, S.lower, S.upper) == ins == (m > 0)
        checked += 1
    assert checked > 240


def test_margins_are_distances(model, primary):
    S = primary
    rng = np.random.default_rng(5)
    T = rng.uniform(-30, 30, size=(120, 3))
    m = S.margin(T)
    out = m < 0
    # Outside: −margin is the least torque error of the bounded QP (an independent solver).
    r = allocate_batch(T[out])
    assert np.all(r.status == "unattainable")
    np.testing.assert_allclose(-m[out], r.residual_norm, rtol=1e-9, atol=1e-9)
    # Inside: the margin is the distance to the nearest facet plane — step just past it and you leave
    # the set, stay just short of it in any direction and you stay in.
    for t, mi in zip(T[~out][:15], m[~out][:15]):
        k = np.argmin(S.offsets - S.normals @ t)
        assert not lp_feasible(S.G, t + S.normals[k] * (mi * (1 + 1e-6) + 1e-9), S.lower, S.upper)
        for d in rng.normal(size=(4, 3)):
            assert lp_feasible(S.G, t + d / np.linalg.norm(d) * mi * (1 - 1e-6), S.lower, S.upper)


def test_per_row_gazes_match_the_set_at_each_gaze(model):
    rng = np.random.default_rng(2)
    gazes = np.array([[0.0, 0.0], [25.0, 10.0], [-15.0, -20.0]])
    T = rng.uniform(-20, 20, size=(3 * 40, 3))
    rows = np.repeat(gazes, 40, axis=0)
    margin, att = attainable_margins(T, model=model, gazes=rows)
    for k, (h, v) in enumerate(gazes):
        S = attainable_set(model, {"horizontal_deg": h, "vertical_deg": v})
        sl = slice(40 * k, 40 * (k + 1))
        np.testing.assert_allclose(margin[sl], S.margin(T[sl]), rtol=1e-12, atol=1e-12)
        assert np.array_equal(att[sl], S.contains(T[sl]))


def test_bounds_pinned_and_flat_sets(model):
    rng = np.random.default_rng(3)
    # SO pinned at 0.3 N (lower = upper), others 0.1 … 1.0 N.
    lower = {m: 0.1 for m in model.muscles} | {"SO": 0.3}
    upper = {m: 1.0 for m in model.muscles} | {"SO": 0.3}
    S = attainable_set(model, lower=lower, upper=upper)
    l = np.array([lower[m] for m in model.muscles])
    u = np.array([upper[m] for m in model.muscles])
    np.testing.assert_array_equal(S.lower, l)
    T = rng.uniform(-15, 15, size=(80, 3))
    for t, m in zip(T, S.margin(T)):
        if abs(m) > 1e-6:
            assert lp_feasible(S.G, t, l, u) == (m > 0)
    # Only two muscles free: a flat set (no interior), zero volume, every margin ≤ 0.
    flat = attainable_set(model, upper={"LR": UPPER, "MR": UPPER, "SR": 0, "IR": 0, "SO": 0, "IO": 0})
    assert flat.volume == 0.0 and flat.faces == ()
    mf = flat.margin(T[:10])
    assert np.all(mf <= 0)
    on = flat.G @ np.array([0.5, 0.2, 0, 0, 0, 0])
    assert flat.contains(on) and not flat.contains(on + [0, 1.0, 0])


def test_bad_bounds_name_the_field(model):
    with pytest.raises(OptionError, match=r"lower\.LR"):
        attainable_set(model, lower={"LR": 2.0}, upper=1.0)
    with pytest.raises(UnknownMuscleError) as e:
        attainable_set(model, upper={"XX": 1.0})
    assert e.value.field == "upper.XX" and "LR" in e.value.choices
    with pytest.raises(OptionError, match="gaze"):
        attainable_set(model, [{"horizontal_deg": 1.0}])


def test_left_eye_mirrors_the_set():
    right = attainable_set(EyeModel.default())
    left = attainable_set(EyeModel.default().mirrored())
    flip = np.array([1.0, -1.0, -1.0])  # mirroring x negates the y and z torque components
    assert left.volume == pytest.approx(right.volume, rel=1e-12)
    T = np.random.default_rng(4).uniform(-20, 20, size=(50, 3))
    np.testing.assert_allclose(left.margin(T * flip), right.margin(T), atol=1e-9)
