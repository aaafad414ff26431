"""pseudo_inverse: Eq. 6 and 9, Table 4 groups translated by name, negatives reported, redistribution."""

import numpy as np
import pytest

from allocator import GROUPS, allocate, allocate_batch
from allocator.groups import group_constraints, group_off_muscles
from allocator._groups import paper_table4

PRIMITIVES = {
    "elevation": [1, 0, 0],
    "depression": [-1, 0, 0],
    "adduction": [0, 0, 1],
    "abduction": [0, 0, -1],
    "extorsion": [0, 1, 0],
    "intorsion": [0, -1, 0],
}


def test_eq6_minimum_norm_and_null_space(model, rng):
    G = model.moment_matrix()
    T = rng.normal(size=3) * 5
    r = allocate(T, strategy="pseudo_inverse")
    np.testing.assert_allclose(r.forces, np.linalg.pinv(G) @ T, atol=1e-12)
    np.testing.assert_allclose(r.residual, 0, atol=1e-12)
    eps = rng.uniform(0, 1, 6)
    e = allocate(T, strategy="pseudo_inverse", epsilon=list(eps))
    np.testing.assert_allclose(G @ e.forces, T, atol=1e-12)
    P = np.eye(6) - np.linalg.pinv(G) @ G
    np.testing.assert_allclose(e.forces - r.forces, P @ eps, atol=1e-12)
    # epsilon by name equals epsilon as a list in model.muscles order
    named = allocate(T, strategy="pseudo_inverse", epsilon=dict(zip(model.muscles, eps)))
    np.testing.assert_array_equal(named.forces, e.forces)
    # The result's null-space part is the (I − G⁺G) F of the returned forces.
    np.testing.assert_allclose(e.null_space_forces, P @ e.forces, atol=1e-12)


def test_negative_forces_are_reported_not_clipped(model):
    r = allocate([0, 0, 10.0], strategy="pseudo_inverse")
    assert r.status == "negative_tension"
    assert set(r.negative) == {m for m, f in r.forces_by_muscle.items() if f < -1e-9}
    assert r.forces.min() < -0.1
    assert all(r.bound[m] == "below_lower" for m in r.negative)


def test_table4_translated_by_name(model):
    t = paper_table4()
    assert t["paper_muscle_order"] == ["SR", "SO", "LR", "MR", "IR", "IO"]
    # The paper's text for adduction: SO, LR and IO are nullified (Eq. 10).
    assert set(group_off_muscles("adduction")) == {"SO", "LR", "IO"}
    assert set(group_off_muscles("depression")) == {"SR", "LR", "IO"}
    for g in GROUPS:
        A, alpha = group_constraints(g, model)
        paper_A = np.asarray(t["groups"][g]["A"])
        for row_model, row_paper in zip(A, paper_A):
            name_model = model.muscles[int(np.flatnonzero(row_model)[0])]
            name_paper = t["paper_muscle_order"][int(np.flatnonzero(row_paper)[0])]
            assert name_model == name_paper
        np.testing.assert_array_equal(alpha, 0)
    # The translation does not depend on the file's muscle order.
    from allocator import EyeModel

    d = model.to_dict()
    d["muscles"] = list(reversed(d["muscles"]))
    rev = EyeModel.from_dict(d)
    for g in GROUPS:
        a = allocate(PRIMITIVES[g], strategy="pseudo_inverse", group=g)
        b = allocate(PRIMITIVES[g], strategy="pseudo_inverse", group=g, model=rev)
        assert a.forces_by_muscle == pytest.approx(b.forces_by_muscle, abs=1e-12)


@pytest.mark.parametrize("group", GROUPS)
def test_primitive_motions_with_their_table4_group(model, group):
    """What the numbers give (primary position, default model): the group's three muscles produce the
    primitive torque exactly (B = [G; A] is invertible); the status says whether a tension is negative."""
    T = 5.0 * np.asarray(PRIMITIVES[group], dtype=float)
    r = allocate(T, strategy="pseudo_inverse", group=group)
    off = set(group_off_muscles(group))
    for m in off:
        assert abs(r.forces_by_muscle[m]) < 1e-12
    assert r.residual_norm < 1e-12
    negative = {m for m, f in r.forces_by_muscle.items() if f < -1e-9}
    assert set(r.negative) == negative
    assert (r.status == "negative_tension") == bool(negative)


def test_which_table4_groups_need_a_negative_tension(model):
    """Regression record of the finding (see README): at primary position with the SEE++ Miller &
    Demer data, the elevation, abduction and intorsion groups need a pushing LR; depression,
    adduction and extorsion are produced with nonnegative tensions."""
    statuses = {g: allocate(PRIMITIVES[g], strategy="pseudo_inverse", group=g) for g in GROUPS}
    assert {g for g, r in statuses.items() if r.status == "negative_tension"} == {"elevation", "abduction", "intorsion"}
    for g in ("elevation", "abduction", "intorsion"):
        assert statuses[g].negative == ("LR",)


def test_explicit_A_alpha_and_muscles_off(model, rng):
    T = rng.normal(size=3) * 3
    a = allocate(T, strategy="pseudo_inverse", A=[{"LR": 1.0}], alpha=[0.2])
    assert a.forces_by_muscle["LR"] == pytest.approx(0.2, abs=1e-12)
    b = allocate(T, strategy="pseudo_inverse", A=[[1, 0, 0, 0, 0, 0]], alpha=[0.2])
    np.testing.assert_allclose(a.forces, b.forces, atol=1e-14)
    c = allocate(T, strategy="pseudo_inverse", muscles_off=["SO", "IO"])
    assert c.forces_by_muscle["SO"] == pytest.approx(0, abs=1e-12) and c.forces_by_muscle["IO"] == pytest.approx(0, abs=1e-12)
    np.testing.assert_allclose(model.moment_matrix() @ c.forces, T, atol=1e-10)
    # Too many muscles off: the torque cannot be produced; that is a status with a residual.
    d = allocate([1.0, 2.0, 3.0], strategy="pseudo_inverse", muscles_off=["LR", "MR", "SR", "IR"])
    assert d.status in ("unattainable", "negative_tension") and d.residual_norm > 0.1
    # The group constraints hold exactly even then (the torque takes the least-squares error).
    assert all(d.forces_by_muscle[m] == 0.0 for m in ("LR", "MR", "SR", "IR"))
    G = model.moment_matrix()
    so_io = [model.index("SO"), model.index("IO")]
    best, *_ = np.linalg.lstsq(G[:, so_io], [1.0, 2.0, 3.0], rcond=None)
    np.testing.assert_allclose(d.forces[so_io], best, atol=1e-12)


def test_redistribute(model, rng):
    T = np.vstack([rng.normal(size=(20, 3)) * 4, [[0, 0, 10.0]]])
    r = allocate_batch(T, strategy="pseudo_inverse", redistribute=True)
    for i in range(len(r)):
        row = r.row(i)
        if row.status != "negative_tension":
            assert np.all(row.forces >= -1e-9)
        for m in row.switched_off:
            assert abs(row.forces_by_muscle[m]) < 1e-12
    last = r.row(len(r) - 1)
    assert last.switched_off and last.status in ("optimal", "unattainable", "above_maximum")
    # Without redistribution the same torque needs negative tensions.
    assert allocate([0, 0, 10.0], strategy="pseudo_inverse").status == "negative_tension"


def test_status_above_maximum(model):
    r = allocate([0, 0, 60.0], strategy="pseudo_inverse", group="adduction")
    assert r.status == "above_maximum"
    assert "above_upper" in r.bound.values()


def test_batch_equals_single(model, rng):
    T = rng.normal(size=(8, 3)) * 4
    gz = rng.uniform(-20, 20, size=(8, 2))
    b = allocate_batch(T, strategy="pseudo_inverse", gazes=gz, group="depression", redistribute=True)
    for i in range(8):
        s = allocate(T[i], strategy="pseudo_inverse", gaze={"horizontal_deg": gz[i, 0], "vertical_deg": gz[i, 1]},
                     group="depression", redistribute=True)
        np.testing.assert_allclose(s.forces, b.forces[i], atol=1e-12)
        assert s.status == b.status[i]


# ------------------------------------------------------------------ contradictory constraint rows (issue 21)
@pytest.mark.parametrize("opts, words", [
    ({"A": [{"LR": 1}, {"LR": 1}], "alpha": [0, 1]}, "row 1"),
    ({"A": [{"LR": 1, "MR": 1}, {"LR": 2, "MR": 2}], "alpha": [0.1, 0.3]}, "row 1"),
    ({"A": [{"SR": 1}, {"LR": 1}, {"SR": 1, "LR": 1}], "alpha": [0.1, 0.1, 0.5]}, "row 2"),
    ({"A": [{"IR": 1}], "alpha": [0.2], "group": "elevation"}, "switched off"),
    ({"A": [{"LR": 1}], "alpha": [0.2], "muscles_off": ["LR"]}, "switched off"),
])
def test_inconsistent_constraint_rows_are_refused_naming_the_row(opts, words):
    from allocator import OptionError, allocate

    with pytest.raises(OptionError) as e:
        allocate([0.0, 0.0, 1.0], strategy="pseudo_inverse", **opts)
    assert e.value.field == "options.A" and "inconsistent" in str(e.value) and words in str(e.value)


def test_consistent_repeated_rows_still_hold_exactly():
    from allocator import allocate

    r = allocate([0.0, 0.0, 1.0], strategy="pseudo_inverse", A=[{"LR": 1}, {"LR": 2}], alpha=[0.3, 0.6])
    assert abs(r.forces[0] - 0.3) < 1e-12  # A F = α holds exactly (F in N, LR-equivalent)
