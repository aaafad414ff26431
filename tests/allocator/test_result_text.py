"""``print(result)`` is a short summary with units, ``repr`` a one-line one (issue 24); both for
one allocation and for a batch, for a QP result and one with negative forces."""

from __future__ import annotations

import re

from allocator import allocate, allocate_batch


def test_allocation_str_is_a_short_summary_with_units(model):
    r = allocate([0.0, 0.0, 10.0], gaze={"horizontal_deg": 10.0, "vertical_deg": 5.0}, model=model)
    text = str(r)
    lines = text.splitlines()
    assert len(lines) <= 4 + model.n_muscles
    assert lines[0].startswith("optimal: torque [0, 0, 10] N·mm at gaze 10° horizontal, 5° vertical")
    assert "tensions (N):" in text and "N·mm" in text
    for m, t in r.tensions_by_muscle.items():
        assert re.search(rf"^  {m}\s+{re.escape(f'{t:.6f}')}$", text, re.M), (m, t)
    assert r.residual_norm < 1e-12 and "residual < 1e-12 N·mm" in text and "active " + ", ".join(r.active) in text
    assert "array(" not in text and "null_space_forces" not in text


def test_an_unattainable_residual_is_shown_with_its_value(model):
    r = allocate([0.0, 0.0, 100.0], model=model)
    assert r.status == "unattainable" and f"residual {r.residual_norm:.3g} N·mm" in str(r)


def test_negative_forces_are_named_in_the_summary(model):
    r = allocate([0.0, 0.0, 3.0], strategy="pseudo_inverse", model=model)
    assert r.status == "negative_tension"
    assert str(r).splitlines()[-1] == "negative (pushing) forces: " + ", ".join(r.negative)


def test_repr_is_one_line_with_the_essentials(model):
    r = allocate([1.0, 0.0, 0.0], model=model)
    text = repr(r)
    assert "\n" not in text and text.startswith("AllocationResult(status='optimal'")
    assert "tensions_N={'LR': " in text and "residual_norm_Nmm=" in text and "array(" not in text


def test_batch_str_and_repr(model):
    b = allocate_batch([[0.0, 0.0, 10.0], [1.0, 0.0, 0.0], [0.0, 0.0, 500.0]], model=model)
    text = str(b)
    assert text.splitlines()[0] == (f"3 allocations · {b.strategy} · model {model.name}, right eye · "
                                    "optimal 2, unattainable 1")
    assert "largest residual" in text and "N·mm" in text and "tensions (N), mean [min … max]:" in text
    assert len(text.splitlines()) == 3 + model.n_muscles
    assert repr(b) == (f"BatchResult(rows=3, strategy={b.strategy!r}, model={model.name!r}, eye='right', "
                       f"status={{'optimal': 2, 'unattainable': 1}}, muscles={model.muscles!r})")
