"""The static analyses of the reproduction, checked against independent computations."""

import numpy as np
import pytest

from allocator import EyeModel
from allocator.groups import group_off_muscles
from allocator.reproduction.analysis import exhaustive_groups, muscle_roles, table4_group
from allocator.reproduction.claims import _role_verdict
from allocator.dynamics.trajectories import MOTIONS, motion_axis


@pytest.mark.parametrize("motion", MOTIONS)
def test_table4_verdict_matches_direct_solve(model, motion):
    on = [m for m in model.muscles if m not in group_off_muscles(motion)]
    G = model.moment_matrix()[:, [model.index(m) for m in on]]
    F = np.linalg.solve(G, motion_axis(motion))  # three muscles, three equations: unique
    t4 = table4_group(model, motion)
    assert np.allclose([t4["forces"][m] for m in on], F, atol=1e-12)
    assert t4["produces"] == bool(np.all(F > 0))


def test_exhaustive_groups_agree_with_direct_solves(model):
    for motion in MOTIONS:
        ex = exhaustive_groups(model, motion)
        assert ex["n_groups"] == {"2": 15, "3": 20}
        found = {tuple(g["muscles"]) for g in ex["producing"]["3"]}
        d = motion_axis(motion)
        from itertools import combinations

        direct = set()
        for S in combinations(model.muscles, 3):
            G = model.moment_matrix()[:, [model.index(m) for m in S]]
            F = np.linalg.solve(G, d)
            if np.all(F > 1e-9):
                direct.add(S)
        assert found == direct
        assert ex["producing"]["2"] == []  # a pair hitting an exact axis would be a coincidence


def test_roles_name_components_by_anatomy(model):
    roles = muscle_roles(model)
    assert roles["SR"]["effects"][0] == "Elevation"
    assert roles["IR"]["effects"][0] == "Depression"
    assert roles["MR"]["effects"][0] == "Adduction"
    assert roles["LR"]["effects"][0] == "Abduction"
    left = muscle_roles(EyeModel.default().mirrored())
    for m in model.muscles:
        assert left[m]["effects"] == roles[m]["effects"]


def test_role_verdict_rules():
    assert _role_verdict(("A", "B", "C"), ["A", "B", "C"]) == "reproduced"
    assert _role_verdict(("A", None, None), ["A", "X", "Y"]) == "reproduced"
    assert _role_verdict(("A", "B", "C"), ["B", "A", "C"]) == "partly"
    assert _role_verdict(("A", "B", "C"), ["A", "X", "B"]) == "partly"
    assert _role_verdict(("A", "B", "C"), ["A", "X", "Y"]) == "refuted"
