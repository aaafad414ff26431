"""``print(result)`` of every result a newcomer meets is a short summary with units, not a dataclass
dump of its arrays; ``repr`` stays one line."""

from __future__ import annotations

import allocator as al
from allocator.dynamics import gaze_profile, primitive_motion, simulate


def test_simulation_summary_has_units_and_no_arrays():
    r = simulate(primitive_motion("adduction", angle_deg=10))
    text = str(r)
    lines = text.splitlines()
    assert lines[0] == ("simulation of adduction · nonnegative_qp · model miller_demer, right eye · "
                        "100 steps to t = 0.1 s · optimal 100")
    assert lines[1] == "final rotation from start [0, 0, 10] deg (head frame)"
    assert lines[2] == "off-axis 0 deg · tracking error 0 deg · largest residual < 1e-12 N·mm"
    assert lines[3] == "peak tension (N):" and len(lines) == 4 + len(r.muscles)
    for line, m, t in zip(lines[4:], r.muscles, r.tensions_N.max(axis=0)):
        assert line.split() == [m, f"{t:.6f}"]
    assert "array(" not in text and len(text) < 600
    assert repr(r) == ("SimulationResult(trajectory='adduction', strategy='nonnegative_qp', model='miller_demer', "
                       "eye='right', n_steps=100, status={'optimal': 100})")


def test_a_profile_without_an_axis_leaves_the_off_axis_angle_out():
    text = str(simulate(gaze_profile([0.0, 0.05], [[0.0, 0.0], [5.0, 0.0]])))
    assert "off-axis" not in text and "tracking error" in text


def test_comparison_summary_is_its_table():
    c = al.compare([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]], ["nonnegative_qp", "pseudo_inverse"])
    text = str(c)
    assert text.startswith("**2 requests · model miller_demer (right eye) · 0 outside the attainable set**")
    assert "`nonnegative_qp`" in text and "`pseudo_inverse`" in text and "N·mm" in text
    assert "array(" not in text
    assert repr(c) == ("Comparison(requests=2, strategies=['nonnegative_qp', 'pseudo_inverse'], "
                       "model='miller_demer', eye='right', outside_attainable=0)")
