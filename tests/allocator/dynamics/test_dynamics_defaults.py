"""The load defaults of hold, simulate and allocate_with_physiology: as documented, one parameter set."""

import inspect

import allocator
from allocator.dynamics import HillParameters, TissueParameters


def _default(fn, name):
    return inspect.signature(fn).parameters[name].default


def test_documented_switch_defaults():
    # simulate: the paper's plain plant; hold: loaded (unloaded holding is F = 0); see allocator.dynamics.
    assert (_default(allocator.simulate, "physiology"), _default(allocator.simulate, "tissue")) == (False, False)
    assert (_default(allocator.hold, "physiology"), _default(allocator.hold, "tissue")) == (True, True)
    assert _default(allocator.allocate_with_physiology, "physiology") is True
    assert "tissue" not in inspect.signature(allocator.allocate_with_physiology).parameters


def test_switched_on_they_share_one_parameter_set():
    hill, upat = HillParameters().to_dict(), TissueParameters.upat().to_dict()
    h = allocator.hold({"horizontal_deg": 10.0, "vertical_deg": 0.0})
    a = allocator.allocate_with_physiology([0.0, 0.0, 1.0], gaze={"horizontal_deg": 10.0, "vertical_deg": 0.0})
    traj = allocator.primitive_motion("adduction", duration_s=0.01, dt_s=0.005)
    s = allocator.simulate(traj, physiology=True, tissue=True)
    assert h.physiology == a.physiology == s.physiology == hill
    assert h.tissue == s.tissue == upat


def test_unloaded_hold_is_trivial():
    """The reason hold defaults to loads on: without them the hold torque, hence every force, is zero."""
    r = allocator.hold({"horizontal_deg": 15.0, "vertical_deg": -5.0}, physiology=False, tissue=False)
    assert r.status == "optimal" and not r.torque.any() and not r.allocation.forces.any()
