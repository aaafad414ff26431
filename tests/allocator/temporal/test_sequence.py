"""allocate_sequence: exactness of the causal and whole horizons against their definitions."""

from __future__ import annotations

import numpy as np
import pytest

import allocator as al
import allocator.geometry
from allocator.temporal import LIMIT_CODES, allocate_sequence, start_sequence

from . import cvxpy_reference as ref
from .sequences import pursuit, saccade

CASES = [("saccade", saccade, s) for s in (1, 2)] + [("pursuit", pursuit, s) for s in (3, 4)]
MODELS = [("miller_demer", "right"), ("miller_demer", "left"), ("upat", "right")]


def _model(name, eye):
    return al.EyeModel.named(name, eye=eye)


def _G(model, gazes):
    return model.moment_matrix_at(al.geometry.gaze_rotations(gazes, model.eye, "gazes")[0])


@pytest.mark.parametrize("model,eye", MODELS)
@pytest.mark.parametrize("kind,make,seed", CASES)
def test_no_smoothing_no_limits_is_the_batch_answer(kind, make, seed, model, eye):
    T, gz, t = make(seed)
    T = T * 2.5  # some samples unattainable: the statuses must agree too
    m = _model(model, eye)
    b = al.allocate_batch(T, gazes=gz, model=m)
    s = allocate_sequence(T, gazes=gz, times_s=t, model=m)
    np.testing.assert_allclose(s.forces, b.forces, rtol=0, atol=1e-12)
    assert s.status.tolist() == b.status.tolist()
    assert s.limit_code.max() <= LIMIT_CODES.index("upper")  # only static bounds can bind
    # a short sequence (the batch's small-request path) agrees too
    b5 = al.allocate_batch(T[:5], gazes=gz[:5], model=m)
    s5 = allocate_sequence(T[:5], gazes=gz[:5], model=m)
    np.testing.assert_allclose(s5.forces, b5.forces, rtol=0, atol=1e-12)
    assert s5.status.tolist() == b5.status.tolist()


@pytest.mark.parametrize("model,eye", MODELS)
@pytest.mark.parametrize("kind,make,seed", CASES)
def test_smoothing_without_active_bounds_is_the_closed_form(kind, make, seed, model, eye):
    T, gz, t = make(seed, N=40)
    T = 0.2 * T
    m = _model(model, eye)
    w = np.array([1.0, 2.0, 0.5, 1.5, 3.0, 1.0])
    rho = 25.0
    F0 = np.full(6, 0.6)
    s = allocate_sequence(T, gazes=gz, times_s=t, model=m, smoothing=rho, initial=F0, weights=w.tolist())
    assert (s.forces > 1e-6).all() and (s.forces < 1.0).all(), "the case must keep every bound inactive"
    G = _G(m, gz)
    Wt = (1 + rho) * w
    prev = F0
    for k in range(len(T)):
        Gi = G[k] / Wt[None, :]
        nu = np.linalg.solve(Gi @ G[k].T, T[k] - Gi @ (rho * w * prev))
        F = (rho * w * prev + G[k].T @ nu) / Wt  # W̃⁻¹(ρ W Fₜ₋₁ + Gᵀν)
        np.testing.assert_allclose(s.forces[k], F, rtol=1e-9, atol=1e-12)
        prev = s.forces[k]
    assert (s.status == "optimal").all()


def _limited_case(make, seed, m, rate=30.0):
    T, gz, t = make(seed, N=80)
    return dict(torques=T * 1.5, gazes=gz, times_s=t, model=m, smoothing=0.5, rate_limit_N_per_s={"MR": rate, "LR": rate,
                "SR": 2 * rate, "IR": 2 * rate, "SO": 2 * rate, "IO": 2 * rate}, activation_ms=[8.0, 20.0],
                upper=0.9, weights=[1.0, 1.0, 2.0, 2.0, 1.0, 1.0])


def _check_limits(s, m, rate, tau_ms):
    F = np.vstack([s.initial[None, :], s.forces])
    dt = s.dt_s
    fml = m.max_force / m.lam
    dF = np.diff(F, axis=0)
    assert (np.abs(dF) <= rate[None, :] * dt[:, None] + 1e-9).all()
    ad = np.exp(-dt / (tau_ms[1] / 1e3))[:, None]
    aa = np.exp(-dt / (tau_ms[0] / 1e3))[:, None]
    assert (F[1:] >= F[:-1] * ad - 1e-9).all()
    assert (F[1:] <= fml - (fml - F[:-1]) * aa + 1e-9).all()


RATE = np.array([30.0, 30.0, 60.0, 60.0, 60.0, 60.0])


@pytest.mark.parametrize("model,eye", MODELS)
@pytest.mark.parametrize("kind,make,seed", CASES)
def test_each_causal_step_is_the_independent_solve(kind, make, seed, model, eye):
    m = _model(model, eye)
    case = _limited_case(make, seed, m)
    s = allocate_sequence(**case)
    kinds = set(s.limits.ravel()) - {""}
    assert {"rate", "activation"} & kinds, f"limits must bind in this case, got {kinds}"
    _check_limits(s, m, RATE, (8.0, 20.0))
    G = _G(m, case["gazes"])
    w, l, u = np.array(case["weights"]), np.zeros(6), np.full(6, 0.9)
    fml = m.max_force / m.lam
    prev = s.initial
    for k in range(len(case["torques"])):
        F, attainable = ref.step(G[k], case["torques"][k], prev, s.dt_s[k], w, l, u, 0.5, RATE, fml, (8e-3, 20e-3))
        np.testing.assert_allclose(s.forces[k], F, rtol=0, atol=1e-7, err_msg=f"step {k}")
        assert (s.status[k] == "optimal") == attainable, k
        prev = s.forces[k]


@pytest.mark.parametrize("model,eye", MODELS[:2])
@pytest.mark.parametrize("kind,make,seed", CASES[::2])
def test_the_whole_horizon_is_the_whole_problem(kind, make, seed, model, eye):
    m = _model(model, eye)
    case = _limited_case(make, seed, m, rate=60.0)
    case["torques"] = case["torques"] / 3
    s = allocate_sequence(horizon="whole", **case)
    _check_limits(s, m, 2 * RATE, (8.0, 20.0))
    assert {"rate", "activation"} & set(s.limits.ravel()), "limits must bind in this case"
    G = _G(m, case["gazes"])
    F, attainable = ref.whole(G, case["torques"], s.initial, s.dt_s, np.array(case["weights"]), np.zeros(6),
                              np.full(6, 0.9), 0.5, 2 * RATE, m.max_force / m.lam, (8e-3, 20e-3))
    assert attainable
    np.testing.assert_allclose(s.forces, F, rtol=0, atol=1e-6)
    assert (s.status == "optimal").all()
    # the whole horizon sees ahead: never a higher total cost than the causal answer
    c = allocate_sequence(**case)

    def cost(F):
        P = np.vstack([s.initial[None, :], F])
        w = np.array(case["weights"])
        return 0.5 * np.sum(w * F**2) + 0.25 * np.sum(w * np.diff(P, axis=0) ** 2)

    assert cost(s.forces) <= cost(c.forces) + 1e-7


def test_whole_horizon_with_unattainable_steps_is_lexicographic():
    m = _model("miller_demer", "right")
    T, gz, t = saccade(7, N=40)
    case = dict(torques=T * 3, gazes=gz, times_s=t, model=m, smoothing=1.0, rate_limit_N_per_s=20.0)
    s = allocate_sequence(horizon="whole", **case)
    assert (s.status == "unattainable").any()
    G = _G(m, gz)
    F, attainable = ref.whole(G, case["torques"], s.initial, s.dt_s, np.ones(6), np.zeros(6), np.full(6, 1.471),
                              1.0, np.full(6, 20.0))
    assert not attainable
    # the torques produced (phase 1) are unique; forces agree to the solvers' accuracy
    np.testing.assert_allclose(s.batch.produced_torque, np.einsum("kij,kj->ki", G, F), atol=1e-5)


def test_a_continued_sequence_equals_one_call_across_boundaries():
    m = _model("miller_demer", "left")
    T, gz, t = saccade(11, N=90)
    opts = dict(smoothing=2.0, rate_limit_N_per_s=25.0, activation_ms="upat")
    one = allocate_sequence(T, gazes=gz, times_s=t, model=m, **opts)
    st = start_sequence(model=m, **opts)
    parts = [allocate_sequence(T[a:b], gazes=gz[a:b], times_s=t[a:b], state=st)
             for a, b in ((0, 1), (1, 30), (30, 31), (31, 90))]
    got = np.vstack([p.forces for p in parts])
    np.testing.assert_allclose(got, one.forces, rtol=0, atol=1e-12)
    assert sum(p.switches for p in parts) == one.switches
    st.reset()
    again = allocate_sequence(T[:30], gazes=gz[:30], times_s=t[:30], state=st)
    np.testing.assert_allclose(again.forces, one.forces[:30], rtol=0, atol=1e-12)


def test_limit_flags_name_the_binding_limit():
    m = _model("miller_demer", "right")
    T, gz, t = saccade(5, N=60)
    s = allocate_sequence(T, gazes=gz, times_s=t, model=m, rate_limit_N_per_s=10.0)
    F = np.vstack([s.initial[None, :], s.forces])
    at_rate = np.abs(np.abs(np.diff(F, axis=0)) - 10.0 * s.dt_s[:, None]) <= 1e-9
    inside = (s.forces > 1e-9) & (s.forces < 1.471 - 1e-9)
    assert ((s.limit_code == LIMIT_CODES.index("rate")) == (at_rate & inside)).all()
    assert s.limited["rate"].any() and s.limited_steps.any()
    assert s.limited["lower"].any()
    d = s.to_dict()
    assert d["switches"] == s.switches and len(d["limits"]) == len(T)


def test_min_activation_hysteresis_keeps_a_minimal_set():
    m = _model("miller_demer", "right")
    T, gz, t = pursuit(9, N=100)
    static = al.allocate_batch(T, gazes=gz, model=m, strategy="min_activation", all_sets=True)
    s = allocate_sequence(T, gazes=gz, model=m, strategy="min_activation")
    size = (static.forces > 1e-9).sum(axis=1)
    assert ((s.forces > 1e-9).sum(axis=1) == size).all()  # still minimal at every step
    ok = s.status == "optimal"
    assert np.abs(s.batch.residual[ok]).max() <= 1e-8 * (1 + np.abs(T).max())
    static_switches = int(((static.forces[1:] > 1e-9) != (static.forces[:-1] > 1e-9)).any(axis=1).sum())
    assert s.switches <= static_switches
    for k in np.flatnonzero(ok):
        kept = tuple(mm for mm, f in zip(m.muscles, s.forces[k]) if f > 1e-9)
        assert sorted(kept) in [sorted(x) for x in static.minimal_sets[k]]


@pytest.mark.parametrize("kwargs,field", [
    (dict(strategy="pseudo_inverse"), "strategy"),
    (dict(horizon="later"), "horizon"),
    (dict(times_s=[0.0, 0.0, 0.1]), "times_s[1]"),
    (dict(rate_limit_N_per_s=5.0), "times_s"),
    (dict(activation_ms="thelen"), "activation_ms"),
    (dict(activation_ms=-1, dt_s=1e-3), "activation_ms"),
    (dict(smoothing=-1), "smoothing"),
    (dict(rate_limit_N_per_s={"XX": 1.0}, dt_s=1e-3), "rate_limit_N_per_s.XX"),
    (dict(initial={"LR": 5.0}), "initial.LR"),
    (dict(dt_s=[1e-3]), "dt_s"),
    (dict(times_s=[0, 1e-3, 2e-3], dt_s=1e-3), "times_s"),
])
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(al.AllocatorError) as e:
        allocate_sequence([[0, 0, 1.0]] * 3, **kwargs)
    assert e.value.field == field


def test_whole_horizon_phase1_falls_back_to_the_ordinary_tolerances(monkeypatch):
    """When the round-off gap of phase 1 is not reached (long sequences: Clarabel stops "almost
    solved"), phase 1 is solved again at the ordinary tolerances: an answer, not an error."""
    import allocator.temporal._whole as whole

    monkeypatch.setitem(whole.PHASE1, "clarabel", dict(whole._CLARABEL, max_iter=1))
    m = _model("miller_demer", "right")
    T, gz, t = saccade(7, N=40)
    s = allocate_sequence(T * 3, gazes=gz, times_s=t, model=m, smoothing=1.0, rate_limit_N_per_s=20.0, horizon="whole")
    assert (s.status == "unattainable").any()
    G = _G(m, gz)
    F, _ = ref.whole(G, T * 3, s.initial, s.dt_s, np.ones(6), np.zeros(6), np.full(6, 1.471), 1.0, np.full(6, 20.0))
    # the ordinary gap: τ* to the square root of its accuracy
    np.testing.assert_allclose(s.batch.produced_torque, np.einsum("kij,kj->ki", G, F), atol=1e-2)


def test_a_plug_in_strategy_is_sequenced_by_its_own_declaration():
    """allocate_sequence asks the strategy how it runs along a series (Strategy.sequence) instead of
    naming strategies: a registered copy of min_activation under another name gets its hysteresis, and
    a strategy that declares nothing is refused with the declared ones as choices."""
    from allocator.formulations import STRATEGIES, register_strategy, unregister_strategy
    from allocator.temporal import sequence_strategies

    class Sticky(STRATEGIES["min_activation"]):
        name = "sticky_min_activation"

    class Plain(STRATEGIES["min_activation"]):
        name = "plain_min_activation"
        sequence = None

    register_strategy(Sticky)
    register_strategy(Plain)
    try:
        assert "sticky_min_activation" in sequence_strategies("hysteresis")
        assert "plain_min_activation" not in sequence_strategies()
        T, gz, _ = pursuit(9, N=40)
        a = allocate_sequence(T, gazes=gz, strategy="sticky_min_activation")
        b = allocate_sequence(T, gazes=gz, strategy="min_activation")
        np.testing.assert_array_equal(a.forces, b.forces)
        assert a.switches == b.switches
        with pytest.raises(al.UnknownStrategyError) as e:
            allocate_sequence(T, gazes=gz, strategy="plain_min_activation")
        assert set(e.value.choices) == set(sequence_strategies())
        with pytest.raises(al.UnknownStrategyError):
            start_sequence(strategy="sticky_min_activation")  # a stream continues a QP only
    finally:
        unregister_strategy("sticky_min_activation")
        unregister_strategy("plain_min_activation")
