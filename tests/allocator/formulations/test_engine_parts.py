"""Building blocks of the engine against direct computations (no timing).

Vectorised G(gaze) against the path formulas evaluated one gaze at a time; the zonotope margin
against LP attainability; general-position detection; the kernel's closed-form pseudo-inverse of J
on every rank against ``np.linalg.pinv``; its exact line search against a fine grid.
"""

import numpy as np
import pytest

from allocator.geometry import gaze_rotations
from allocator._compiled import component_major
from allocator.formulations._qp_kernel import _direction, _exact_step
from tests.allocator.formulations.zonotope_reference import Zonotope
from tests.allocator.kkt_reference import lp_attainable

UPPER = 1.471


def moment_one(R, ins0, pulley, radius):
    """Moment arm of each muscle for one rotation R, straight from the wrap rule (module docstring
    of allocator._geometry): wrapping → r (I × P)/|I × P|, else (I × P)/|P − I|."""
    out = []
    for I0, P, r in zip(ins0, pulley, radius):
        I = R @ I0
        c = np.cross(I, P)
        if np.linalg.norm(c) == 0:
            out.append(np.zeros(3))
        elif I @ P < r * r:
            out.append(r * c / np.linalg.norm(c))
        else:
            out.append(c / np.linalg.norm(P - I))
    return np.array(out)


@pytest.mark.parametrize("wrap", ["virtual_globe", "globe"])
def test_vectorised_G_equals_per_gaze_formula(model, wrap):
    m = model.with_wrap(wrap)
    rng = np.random.default_rng(41)
    gz = rng.uniform(-50, 50, size=(300, 2))
    gz[0] = [-50, 0]  # LR does not wrap in strong abduction (at the gaze limit)
    Gs = m.moment_matrix(gz)
    R, _ = gaze_rotations(gz, m.eye)
    for k in range(0, 300, 7):
        expect = (moment_one(R[k], m.wrap_insertion, m.pulley, m.wrap_radius) * m.lam[:, None]).T
        np.testing.assert_allclose(Gs[k], expect, atol=1e-12, rtol=0)
    paths = m.paths(gz)
    assert not paths.wraps[0, m.index("LR")]
    # The lazily computed parts stay consistent with the moment: the pull direction at the
    # tangent point, crossed with that point, is the moment of a unit pull.
    np.testing.assert_allclose(np.cross(paths.tangent, paths.direction), paths.moment, atol=1e-10)


def test_margin_is_an_exact_membership_test(model):
    rng = np.random.default_rng(42)
    G = model.moment_matrix()
    l, u, a = np.zeros(6), np.full(6, UPPER), np.ones(3)
    T = np.vstack([rng.uniform(0, UPPER, (60, 6)) @ G.T, rng.normal(size=(60, 3)) * 25])
    z = Zonotope(G, l, u, a)
    margin = z.margin(T.T)
    for i in range(len(T)):
        if abs(margin[i]) > 1e-9:
            assert (margin[i] <= 0) == lp_attainable(G, T[i], l, u), i
    # Per-row geometry: the same test with one G per request.
    gz = rng.uniform(-30, 30, size=(len(T), 2))
    Gs = model.moment_matrix(gz)
    zr = Zonotope(np.transpose(Gs, (1, 2, 0)), l, u, a)
    mr = zr.margin(T.T)
    for i in range(0, len(T), 3):
        if abs(mr[i]) > 1e-9:
            assert (mr[i] <= 0) == lp_attainable(Gs[i], T[i], l, u), i


def test_margin_bounds_the_distance(model):
    """margin ≤ distance to the attainable set (so margin > tolerance proves unattainable)."""
    rng = np.random.default_rng(43)
    G = model.moment_matrix()
    l, u, a = np.zeros(6), np.full(6, UPPER), np.ones(3)
    T = rng.normal(size=(40, 3)) * 30
    from scipy.optimize import lsq_linear

    z = Zonotope(G, l, u, a)
    dist = np.array([np.linalg.norm(G @ lsq_linear(G, t, bounds=(l, u), method="bvls", tol=1e-15).x - t) for t in T])
    assert np.all(z.margin(T.T) <= dist + 1e-9)


def test_general_position_detection(model):
    l, u, a = np.zeros(6), np.full(6, UPPER), np.ones(3)
    G = model.moment_matrix()
    z = Zonotope(G, l, u, a)
    assert z.general.all() and z.full_rank.all()
    twin = np.hstack([G, G[:, 1:2]])
    zt = Zonotope(twin, np.zeros(7), np.full(7, UPPER), a)
    assert zt.full_rank.all() and not zt.general.any()
    cop = G.copy()
    cop[:, 3] = 0.5 * G[:, 0] + 0.25 * G[:, 1]  # three coplanar columns
    assert not Zonotope(cop, l, u, a).general.any()
    flat = G.copy()
    flat[2] = 0.0  # every column in the x–y plane
    zf = Zonotope(flat, l, u, a)
    assert not zf.full_rank.any() and not zf.general.any()
    # Pinned muscles are not generators: two varying muscles give a flat set.
    lp, up = l.copy(), u.copy()
    up[2:] = 0.0
    assert not Zonotope(G, lp, up, a).full_rank.any()


def sym6(J):
    return np.stack([J[:, 0, 0], J[:, 0, 1], J[:, 0, 2], J[:, 1, 1], J[:, 1, 2], J[:, 2, 2]])


@pytest.mark.parametrize("rank", [3, 2, 1, 0])
def test_closed_form_direction_on_every_rank(rank):
    rng = np.random.default_rng(44 + rank)
    m = 30
    V = rng.normal(size=(m, 3, rank))
    J = np.einsum("mak,mbk->mab", V, V)
    r = rng.normal(size=(3, m))
    scale = 0.37
    got = [_direction(*sym6(J)[:, k], *r[:, k], scale) for k in range(m)]
    d = np.array([g[:3] for g in got]).T
    sing = np.array([g[3] for g in got])
    Jp = np.linalg.pinv(J, rcond=1e-10, hermitian=True)
    newton = -np.einsum("mab,bm->am", Jp, r)
    null = np.eye(3)[None] - np.einsum("mab,mbc->mac", Jp, J)
    nstep = -scale * np.einsum("mab,bm->am", null, r)
    if rank == 3:
        assert not sing.any()
        np.testing.assert_allclose(d, newton, rtol=1e-9, atol=1e-12)
    else:
        # r has a part in null(J) (random r): the step is the scaled null-space projection.
        assert sing.all()
        np.testing.assert_allclose(d, nstep, rtol=1e-8, atol=1e-12)


def test_exact_line_search_maximises_the_dual(model):
    rng = np.random.default_rng(45)
    G = model.moment_matrix()
    w, l, u = np.ones(6), np.zeros(6), np.full(6, UPPER)
    m = 12
    T = (rng.uniform(0, UPPER, (m, 6)) @ G.T).T
    nu = rng.normal(size=(3, m)) * 0.05
    z = G.T @ nu
    d = -(G @ np.clip(z, l[:, None], u[:, None]) - T) * 1e-3  # the dual gradient: an ascent direction
    d[:, ::3] += rng.normal(size=(3, len(range(0, m, 3)))) * 1e-3  # and some mixed directions
    Gc = component_major(G[None])
    t = np.array([_exact_step(Gc, 0, z[:, i].copy(), *d[:, i], T[:, i].copy(), w, l, u, np.empty(12), np.empty(12))
                  for i in range(m)])

    def dual(tt, i):
        v = nu[:, i] + tt * d[:, i]
        zz = G.T @ v
        F = np.clip(zz, l, u)
        return v @ T[:, i] - np.sum(w * (zz - 0.5 * F) * F)

    checked = 0
    for i in range(m):
        grid = np.linspace(0, 4 * t[i] + 1.0, 4001)
        vals = np.array([dual(g, i) for g in grid])
        if dual(0, i) >= vals.max() - 1e-12:
            continue  # not an ascent direction: any small step is fine
        assert dual(t[i], i) >= vals.max() - 1e-9, i
        checked += 1
    assert checked >= m // 2
