"""The package exports what it claims, and the strategy catalogue is complete."""

import allocator


def test_all_exports_exist_and_are_public():
    assert len(set(allocator.__all__)) == len(allocator.__all__)
    for name in allocator.__all__:
        assert hasattr(allocator, name), name
        assert not name.startswith("_") or name == "__version__"


def test_strategy_catalogue():
    cat = {s["name"]: s for s in allocator.strategies()}
    assert set(cat) == {"pseudo_inverse", "nonnegative_qp", "min_activation"}
    for s in cat.values():
        assert s["description"]
        for o in s["options"]:
            assert {"name", "type", "default", "unit", "doc"} <= set(o)
    backend = next(o for o in cat["nonnegative_qp"]["options"] if o["name"] == "backend")
    # The default first; its former name "active_set" stays accepted (an alias, listed last).
    assert backend["choices"][0] == "dual_newton" and backend["choices"][-1] == "active_set"
    assert set(backend["choices"]) <= {"dual_newton", "active_set", "clarabel", "osqp", "daqp", "quadprog", "cvxpy"}
    assert set(allocator.backends()) >= {"dual_newton", "clarabel", "osqp", "daqp", "cvxpy"}


def test_result_to_dict_is_keyed_by_muscle_name():
    r = allocator.allocate([0, 0, 5.0])
    d = r.to_dict()
    assert set(d["forces"]) == set(allocator.HUMAN_MUSCLES) == set(d["tensions"])
    assert d["status"] == "optimal" and len(d["residual_torque"]) == 3
    import json

    json.dumps(d)
    b = allocator.allocate_batch([[0, 0, 5.0], [1, 0, 0]]).to_dict()
    json.dumps(b)
    assert len(b["tensions"]) == 2 and len(b["tensions"][0]) == 6
