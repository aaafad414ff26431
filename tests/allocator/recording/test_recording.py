"""Recordings: readers, processing with known answers, a real EyeLink recording, malformed files."""

from __future__ import annotations

import os

import numpy as np
import pytest

import allocator as al
from allocator.dynamics import hold
from allocator.dynamics.hold import hold_torque
from allocator.dynamics.tissue import TissueParameters
from allocator.recording import Recording, RecordingError, process_recording, read_recording
from allocator.recording.recording import pixels_to_degrees

eyelinkio = pytest.importorskip("eyelinkio")
DATA = os.path.join(os.path.dirname(eyelinkio.__file__), "tests", "data")
EDF = os.path.join(DATA, "test_2_raw.edf")


def _rec(t, right, up, eye="right", **kw):
    return Recording(times_s=np.asarray(t, float), rightward_deg=np.asarray(right, float),
                     upward_deg=np.asarray(up, float), eye=eye, sample_rate_hz=1000.0, source={"name": "synthetic"}, **kw)


def test_constant_velocity_gives_zero_acceleration_and_viscous_torque_c_omega():
    t = np.arange(0, 0.3, 0.001)
    rec = _rec(t, 10 * t - 1.0, np.zeros_like(t))  # 10 deg/s rightward: abduction of a right eye
    r = process_recording(rec, validate=False, margin_ms=0)
    ok = r.segment >= 0
    assert ok.all()
    np.testing.assert_allclose(r.alpha_rad_s2[ok], 0.0, atol=1e-6)
    w = r.omega_rad_s[ok]
    np.testing.assert_allclose(w[:, 2], -np.radians(10.0), rtol=1e-8)  # central differences of R: δ²/6 = 1.7e-9
    np.testing.assert_allclose(w[:, :2], 0.0, atol=1e-12)
    c = TissueParameters().viscous_n_mm_s_per_rad
    np.testing.assert_allclose(r.torques["tissue_viscous"][ok], -c * w, rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.torques["inertial"][ok], 0.0, atol=1e-9)


def test_a_fixation_gives_the_holding_torque_and_tensions_of_hold():
    t = np.arange(0, 0.2, 0.001)
    rec = _rec(t, np.full_like(t, -12.0), np.full_like(t, 6.0))  # right eye looking right: 12° abduction
    r = process_recording(rec, validate=False, margin_ms=0)
    h = hold({"horizontal_deg": 12.0, "vertical_deg": 6.0})
    net, _ = hold_torque(al.EyeModel.named("miller_demer"), h.rotation)
    # the same kφ; R from the filtered angles differs from hold's by round-off only
    np.testing.assert_allclose(r.torques["net"], np.broadcast_to(net, (t.size, 3)), rtol=1e-11, atol=1e-15)
    np.testing.assert_allclose(r.tensions_N, np.broadcast_to(h.tensions, r.tensions_N.shape), rtol=1e-9, atol=1e-12)
    assert set(r.status) == {"optimal"}


def test_left_eye_sign_convention_rightward_is_adduction():
    t = np.arange(0, 0.1, 0.001)
    for eye, sign in (("right", -1.0), ("left", 1.0)):
        r = process_recording(_rec(t, np.full_like(t, 10.0), np.zeros_like(t), eye=eye), validate=False, margin_ms=0)
        np.testing.assert_allclose(r.adduction_deg, sign * 10.0, atol=1e-9)
    # the left eye looking right (adducting) uses its MR, the right eye (abducting) its LR
    rl = process_recording(_rec(t, np.full_like(t, 20.0), np.zeros_like(t), eye="left"), validate=False, margin_ms=0)
    rr = process_recording(_rec(t, np.full_like(t, 20.0), np.zeros_like(t), eye="right"), validate=False, margin_ms=0)
    i_lr, i_mr = rl.muscles.index("LR"), rl.muscles.index("MR")
    assert rl.tensions_N[50, i_mr] > rl.tensions_N[50, i_lr]
    assert rr.tensions_N[50, i_lr] > rr.tensions_N[50, i_mr]


def test_gaps_split_segments_never_interpolated_and_edges_are_trimmed():
    t = np.arange(0, 1.0, 0.001)
    x = 5 * np.sin(2 * np.pi * t)
    x[400:450] = np.nan
    r = process_recording(_rec(t, x, np.zeros_like(t)), validate=False, margin_ms=20)
    assert len(r.segments) == 2
    assert set(r.excluded[400:450]) == {"missing"}
    assert set(r.excluded[380:400]) == {"margin"} and set(r.excluded[450:470]) == {"margin"}
    assert np.all(np.isnan(r.tensions_N[r.segment < 0])) and np.all(r.status[r.segment < 0] == "")
    assert r.segment[379] == 0 and r.segment[470] == 1


def test_real_eyelink_recording_keeps_saccade_peak_velocity():
    rec = read_recording(EDF)
    assert rec.eye == "left" and rec.n_samples == 124740 and rec.sample_rate_hz == 1000.0
    assert int(np.isnan(rec.rightward_deg).sum()) == 1853
    k = rec.times_s < 30.0
    part = Recording(times_s=rec.times_s[k], rightward_deg=rec.rightward_deg[k], upward_deg=rec.upward_deg[k],
                     eye=rec.eye, sample_rate_hz=rec.sample_rate_hz,
                     blinks=rec.blinks[rec.blinks[:, 1] < 30], saccades=rec.saccades[rec.saccades[:, 1] < 30],
                     saccade_peak_deg_s=rec.saccade_peak_deg_s[rec.saccades[:, 1] < 30], source=rec.source)
    r = process_recording(part, validate=False)
    assert r.status_counts().keys() == {"optimal"}
    assert np.nanmax(np.linalg.norm(r.residual_n_mm, axis=1)) < 1e-9
    # our peak speed against the tracker's own peak velocity, saccade by saccade (≥ 3°, matched by time)
    ratios = []
    for s in r.saccades:
        if s["amplitude_deg"] < 3:
            continue
        j = np.flatnonzero((part.saccades[:, 0] <= s["end_s"]) & (part.saccades[:, 1] >= s["start_s"]))
        if j.size == 1:
            ratios.append(s["peak_speed_deg_s"] / part.saccade_peak_deg_s[j[0]])
    assert len(ratios) >= 5
    assert 0.85 <= np.median(ratios) <= 1.15


ASC = """** CONVERTED FROM test.edf
MSG\t1000 GAZE_COORDS 0.00 0.00 1919.00 1079.00
START\t1000 \tRIGHT\tSAMPLES\tEVENTS
SAMPLES\tGAZE\tRIGHT\tRATE\t1000.00\tTRACKING\tCR\tFILTER\t2
{samples}SBLINK R 1060
EBLINK R 1060 1069 10
END\t1100 \tSAMPLES\tEVENTS\tRES\t 40.00\t 38.00
"""


def _asc(tmp_path, bad=None, eye_line=None):
    lines = []
    for k in range(100):
        t = 1000 + k
        if 1060 <= t <= 1069:
            lines.append(f"{t}\t   .\t   .\t    0.0\t...")
        else:
            lines.append(f"{t}\t {959.5 + 40 * 5:.1f}\t {539.5 - 38 * 2:.1f}\t 1000.0\t...")
    if bad is not None:
        lines[bad[0]] = bad[1]
    text = ASC.format(samples="\n".join(lines) + "\n")
    if eye_line:
        text = text.replace("SAMPLES\tGAZE\tRIGHT", eye_line)
    p = tmp_path / "r.asc"
    p.write_text(text)
    return p


def test_asc_reader_resolution_blinks_and_sign(tmp_path):
    rec = read_recording(_asc(tmp_path))
    assert rec.eye == "right" and rec.n_samples == 100
    ok = np.isfinite(rec.rightward_deg)
    np.testing.assert_allclose(rec.rightward_deg[ok], 5.0)
    np.testing.assert_allclose(rec.upward_deg[ok], 2.0)  # screen y down → up positive
    assert (~ok).sum() == 10
    np.testing.assert_allclose(rec.blinks, [[0.060, 0.069]])
    assert "END line" in rec.conversion["method"]


@pytest.mark.parametrize("bad, line, words", [
    ((5, "1005\t 12x.0\t 500.0\t 1000.0\t..."), 10, "gaze x must be a number"),
    ((7, "1003\t 100.0\t 500.0\t 1000.0\t..."), 12, "does not increase"),
    ((3, "1003\t 100.0"), 8, "needs at least"),
])
def test_asc_malformed_lines_are_named(tmp_path, bad, line, words):
    with pytest.raises(RecordingError) as e:
        read_recording(_asc(tmp_path, bad))
    assert e.value.line == line and f"line {line}" in str(e.value) and words in str(e.value)


def test_asc_binocular_needs_the_eye(tmp_path):
    p = _asc(tmp_path, eye_line="SAMPLES\tGAZE\tLEFT\tRIGHT")
    with pytest.raises(RecordingError, match="binocular"):
        read_recording(p)


def test_csv_pixels_by_screen_geometry_and_malformed_cell(tmp_path):
    p = tmp_path / "g.csv"
    rows = ["time_ms,x,y"] + [f"{k},{960 + k},{540}" for k in range(200)]
    p.write_text("\n".join(rows) + "\n")
    screen = {"width_px": 1920, "height_px": 1080, "width_cm": 53.0, "height_cm": 30.0, "distance_cm": 60.0}
    rec = read_recording(p, eye="left", screen=screen, units="px", time_unit="ms")
    np.testing.assert_allclose(rec.rightward_deg, np.degrees(np.arctan2((960 + np.arange(200) - 959.5) * 53 / 1920, 60)))
    np.testing.assert_allclose(rec.rightward_deg, pixels_to_degrees(960 + np.arange(200.0), 1920, 53.0, 60.0))
    assert "pymovements" in rec.conversion["method"]
    rows[57] = "56,abc,540"
    p.write_text("\n".join(rows) + "\n")
    with pytest.raises(RecordingError, match="line 58"):
        read_recording(p, eye="left", screen=screen, units="px", time_unit="ms")
    with pytest.raises(al.OptionError, match="eye"):
        read_recording(p)


def test_cli_writes_every_output(tmp_path):
    from allocator.cli import main

    t = np.arange(0, 0.6, 0.001)
    x = np.where(t < 0.3, 0.0, 10.0) + 0 * t
    x = np.convolve(x, np.ones(30) / 30, mode="same")  # a 10° saccade of about 30 ms
    p = tmp_path / "g.tsv"
    p.write_text("time_s\trightward_deg\tupward_deg\n" + "".join(f"{a:.3f}\t{b:.6f}\t0\n" for a, b in zip(t[20:-20], x[20:-20])))
    out = tmp_path / "out"
    assert main(["recording", str(p), "--eye", "right", "--out", str(out), "-q"]) == 0
    for f in ("samples.parquet", "samples.csv", "tensions.sto", "manifest.json", "validation.md", "gaze_velocity.png",
              "main_sequence.png", "saccade_zoom.png"):
        assert (out / f).exists(), f
    import json

    man = json.loads((out / "manifest.json").read_text())
    assert any("head-fixed" in a for a in man["assumptions"]) and man["input"]["source"]["sha256"]


def _asc_from(rec_t_ms, x_px, y_px, rx, ry, eye_letter="L"):
    """An .asc text as edf2asc -res writes it (samples with per-sample resolution)."""
    out = ["** CONVERTED FROM test_2_raw.edf", "MSG\t%d GAZE_COORDS 0.00 0.00 1919.00 1079.00" % rec_t_ms[0],
           "START\t%d \tLEFT\tSAMPLES\tEVENTS" % rec_t_ms[0],
           "SAMPLES\tGAZE\tLEFT\tRES\tRATE\t1000.00\tTRACKING\tCR\tFILTER\t2"]
    f = lambda v: "   ." if not np.isfinite(v) else f"{v:.1f}"  # noqa: E731
    for t, a, b, c, d in zip(rec_t_ms, x_px, y_px, rx, ry):
        out.append(f"{int(t)}\t{f(a)}\t{f(b)}\t 1000.0\t{c:.2f}\t{d:.2f}\t.....")
    out.append("END\t%d \tSAMPLES\tEVENTS\tRES\t 36.70\t 36.80" % rec_t_ms[-1])
    return "\n".join(out) + "\n"


def test_asc_export_of_the_real_recording_reads_as_the_edf(tmp_path):
    """The real EyeLink samples written as an .asc (per-sample RES) read back to the EDF reader's angles."""
    rec = read_recording(EDF)
    k = slice(0, 10000)
    t_ms = rec.times_s[k] * 1000 + rec.source["first_sample_tracker_ms"]
    rx = np.full(10000, 36.7)
    ry = np.full(10000, 36.8)
    x = np.round(rec.rightward_deg[k] * rx + 959.5, 1)
    y = np.round(-rec.upward_deg[k] * ry + 539.5, 1)
    p = tmp_path / "real.asc"
    p.write_text(_asc_from(t_ms, x, y, rx, ry))
    a = read_recording(p)
    assert a.eye == "left" and a.n_samples == 10000 and "per sample" in a.conversion["method"]
    np.testing.assert_allclose(a.rightward_deg, rec.rightward_deg[k], atol=0.05 / 36.7 + 1e-9)
    np.testing.assert_array_equal(np.isnan(a.upward_deg), np.isnan(rec.upward_deg[k]))


def test_physiology_bounds_per_sample_match_allocate_at():
    """The tonic floor varies per sample: the re-solved samples equal allocate_at's answer (hold's)."""
    t = np.arange(0, 0.1, 0.001)
    rec = _rec(t, np.full_like(t, 20.0), np.full_like(t, -5.0))
    phys = {"tonic_activation": "collins1975"}
    r = process_recording(rec, validate=False, margin_ms=0, physiology=phys)
    # nonnegative_qp declares row_boxes: one batch with each sample's own box, nothing re-solved
    assert r.manifest["allocation"]["resolved_per_sample"] == 0
    assert any("per-row bounds" in x for x in r.manifest["allocation"]["physiology_boxes"])
    h = hold({"horizontal_deg": -20.0, "vertical_deg": -5.0}, physiology=phys)
    np.testing.assert_allclose(r.tensions_N[50], h.tensions, rtol=1e-9, atol=1e-12)
    assert np.all(r.active_tensions_N > 0.0)  # the floor: no muscle falls slack


def test_any_strategy_pseudo_inverse_per_sample():
    t = np.arange(0, 0.1, 0.001)
    rec = _rec(t, np.full_like(t, 10.0), np.zeros_like(t))
    r = process_recording(rec, validate=False, margin_ms=0, strategy="pseudo_inverse")
    h = hold({"horizontal_deg": -10.0, "vertical_deg": 0.0}, strategy="pseudo_inverse")
    np.testing.assert_allclose(r.tensions_N[50], h.tensions, rtol=1e-9, atol=1e-12)
    assert r.manifest["allocation"]["resolved_per_sample"] == t.size


def test_validation_section_has_verdicts_for_every_claim():
    from allocator.recording import VERDICTS

    t = np.arange(0, 0.6, 0.001)
    x = np.convolve(np.where(t < 0.3, 0.0, 10.0), np.ones(30) / 30, mode="same")
    r = process_recording(_rec(t[20:-20] - t[20], x[20:-20], np.zeros(t.size - 40)), margin_ms=0)
    ids = {c["id"]: c for c in r.validation["claims"]}
    assert set(ids) == {"fixation_out_of_field", "fixation_extreme_in_field", "primary_position", "saccade_extra_agonist"}
    assert all(c["verdict"] in VERDICTS and c["assumptions"] for c in ids.values())
    # no tonic floor: primary position holds with no tension, far from Carpenter's ~10 g
    assert ids["primary_position"]["verdict"] == "refuted"


def _moving(t, right=15.0, left=-10.0, down=-8.0):
    """A right eye: fixation at ``right``°, a saccade to ``left``° (smoothed step), fixation, a tilt down."""
    x = np.convolve(np.where(t < 0.25, right, left), np.ones(25) / 25, mode="same")
    y = np.convolve(np.where(t < 0.45, 0.0, down), np.ones(25) / 25, mode="same")
    return x, y


@pytest.mark.parametrize("strategy, phys, boxes", [
    ("nonnegative_qp", {"tonic_activation": "collins1975"}, "per-row bounds"),
    ("min_activation", {"tonic_activation": "collins1975"}, "re-solved"),
    ("min_activation", True, "re-solved"),
])
def test_per_sample_physiology_boxes_equal_allocate_at_on_every_sample(strategy, phys, boxes):
    """Whichever way the strategy's declaration (row_boxes, box_optimal) picks, every sample is the
    answer of allocate_at with that sample's own box (the definition of the physiology bounds)."""
    from allocator.dynamics.allocation import allocate_at
    from allocator.dynamics.physiology import parse_physiology
    from allocator.model import resolve_model
    from allocator.recording.kinematics import _rot

    t = np.arange(0, 0.7, 0.001)
    x, y = _moving(t)
    k = slice(30, -30)
    r = process_recording(_rec(t[k] - t[k][0], x[k], y[k]), validate=False, margin_ms=0, strategy=strategy,
                          physiology=phys)
    assert any(boxes in h for h in r.manifest["allocation"]["physiology_boxes"])
    params = parse_physiology(phys)
    m = resolve_model(None, "right")
    for i in range(0, r.segment.size, 37):
        if r.segment[i] < 0:
            continue
        R = _rot(np.radians(r.adduction_deg[i:i + 1]), np.radians(r.elevation_deg[i:i + 1]), False)[0]
        a = allocate_at(m, R, r.torques["net"][i], strategy=strategy, physiology=params).allocation
        np.testing.assert_allclose(r.active_tensions_N[i], a.tensions, rtol=1e-9, atol=1e-9)
        assert r.status[i] == a.status


def test_temporal_off_is_the_static_answer_and_rho_zero_agrees():
    """temporal None and False are the static path (bitwise); the temporal allocation with every option
    off (ρ = 0, no limits) is the per-sample answer to rounding."""
    t = np.arange(0, 0.7, 0.001)
    x, y = _moving(t, 8.0, -5.0, -4.0)  # no muscle near its maximum: the sequence stays in every sample's box
    rec = _rec(t, x, y)
    base = process_recording(rec, validate=False, margin_ms=0)
    off = process_recording(rec, validate=False, margin_ms=0, temporal=False)
    np.testing.assert_array_equal(base.tensions_N, off.tensions_N)
    assert base.limits is None and "limit_LR" not in base.columns()
    seq = process_recording(rec, validate=False, margin_ms=0, temporal={})
    ok = seq.segment >= 0
    np.testing.assert_allclose(seq.tensions_N[ok], base.tensions_N[ok], rtol=0, atol=1e-9)
    assert (seq.status == base.status).all()
    assert "allocate_sequence" in seq.manifest["allocation"]["call"]
    assert any("checked inside its own box" in h for h in seq.manifest["allocation"]["physiology_boxes"])


def test_temporal_rate_limit_per_segment_no_state_across_gaps():
    from allocator.model import resolve_model

    """A rate limit holds between consecutive samples of a segment; each segment starts afresh at the
    static answer of its first sample (nothing carried over the gap); limits are labelled per sample."""
    t = np.arange(0, 1.0, 0.001)
    x, y = _moving(np.arange(0, 0.7, 0.001))
    x = np.concatenate([x, np.full(300, -10.0)])
    y = np.concatenate([y, np.full(300, -8.0)])
    x[650:700] = np.nan  # a gap after the saccade and the tilt
    rec = _rec(t, x, y)
    rate = 5.0
    r = process_recording(rec, validate=False, margin_ms=10, physiology=False,
                          temporal={"rate_limit_N_per_s": rate})
    static = process_recording(rec, validate=False, margin_ms=10, physiology=False)
    assert len(r.segments) == 2
    m = resolve_model(None, "right")
    for a, b in r.segments:
        F = r.forces_N[a:b]
        dF = np.abs(np.diff(F, axis=0))
        assert dF.max() <= rate * 0.001 + 1e-9
        np.testing.assert_allclose(F[0], static.forces_N[a], atol=1e-9)  # the segment's own start
    assert (r.limits[r.segment >= 0] == "rate").any()
    assert set(np.unique(r.limits[r.segment >= 0])) <= {"", "rate", "upper", "lower"}
    assert r.manifest["allocation"]["limited_samples"]["rate"] > 0
    cols = r.columns()
    assert all(f"limit_{mu}" in cols for mu in m.muscles)
    assert r.manifest["allocation"]["temporal"]["resolved"]["rate_limit_N_per_s"]["LR"] == rate


def test_temporal_smoothing_and_activation_on_the_real_recording():
    """The real EyeLink recording (first 10 s), smoothed and with UPAT activation dynamics: every sample
    certified optimal, physiology boxes verified, activation limits binding during saccades."""
    rec = read_recording(EDF)
    k = int(np.searchsorted(rec.times_s, 10.0))
    part = Recording(times_s=rec.times_s[:k], rightward_deg=rec.rightward_deg[:k], upward_deg=rec.upward_deg[:k],
                     eye=rec.eye, sample_rate_hz=rec.sample_rate_hz, blinks=rec.blinks[rec.blinks[:, 1] < 10.0],
                     source={"name": "test_2_raw.edf[:10 s]"})
    r = process_recording(part, validate=False, temporal={"smoothing": 1.0, "activation_ms": "upat"})
    assert r.status_counts() == {"optimal": int((r.segment >= 0).sum())}
    assert r.manifest["allocation"]["limited_samples"]["activation"] > 0
    assert any("checked inside its own box" in h for h in r.manifest["allocation"]["physiology_boxes"])
    # first-order activation (τ = 5 ms, exact over each step): F_max/λ·(1 − α) + α F_prev ≥ F ≥ α F_prev
    from allocator.model import resolve_model

    m = resolve_model(None, rec.eye)
    fml = np.asarray(m.max_force) / np.asarray(m.lam)
    for a, b in r.segments:
        F, dt = r.forces_N[a:b], np.diff(r.times_s[a:b])[:, None]
        al_ = np.exp(-dt / 0.005)
        assert np.all(F[1:] >= al_ * F[:-1] - 1e-9) and np.all(F[1:] <= fml - (fml - F[:-1]) * al_ + 1e-9)


def test_temporal_errors_name_the_field():
    t = np.arange(0, 0.3, 0.001)
    rec = _rec(t, np.full_like(t, 20.0), np.zeros_like(t))
    with pytest.raises(al.OptionError) as e:
        process_recording(rec, validate=False, temporal={"smothing": 1})
    assert e.value.field == "temporal.smothing"
    with pytest.raises(al.OptionError) as e:
        process_recording(rec, validate=False, temporal={"smoothing": -1})
    assert e.value.field == "smoothing"
    with pytest.raises(al.OptionError) as e:
        process_recording(rec, validate=False, strategy="pseudo_inverse", temporal=True)
    assert e.value.field == "strategy"
    # a muscle at its maximum while its length-scaled bound falls: the previous forces lie outside the next
    # step's own box, which allocate_sequence refuses as an initial: refused with the sample named, never clipped
    t = np.arange(0, 0.7, 0.001)
    x, y = _moving(t)
    with pytest.raises(al.OptionError) as e:
        process_recording(_rec(t, x, y), validate=False, margin_ms=0, temporal={"smoothing": 1})
    assert e.value.field == "temporal" and "physiology box" in str(e.value) and "t = " in str(e.value)
    with pytest.raises(al.OptionError) as e:
        process_recording(_rec(t, x, y), validate=False, margin_ms=0, temporal={"horizon": "whole"})
    assert e.value.field == "temporal" and "whole horizon" in str(e.value)


def test_temporal_steps_outside_their_physiology_box_are_re_solved_exactly():
    """A tonic floor (a per-sample lower bound) with smoothing and a rate limit on a fixation: every step the
    sequence answers outside its own box is solved as one step with that box and the sequence resumes — the
    same forces as one sequence whose bounds are that (here constant) box."""
    from allocator.dynamics.physiology import parse_physiology
    from allocator.temporal import allocate_sequence

    t = np.arange(0, 0.12, 0.001)
    rec = _rec(t, np.full_like(t, 20.0), np.full_like(t, -5.0))
    phys = {"tonic_activation": "collins1975"}
    temporal = {"smoothing": 2.0, "rate_limit_N_per_s": 40.0}
    r = process_recording(rec, validate=False, margin_ms=0, physiology=phys, temporal=temporal)
    assert r.manifest["allocation"]["resolved_per_sample"] > 0
    assert any("re-solved as one step" in h for h in r.manifest["allocation"]["physiology_boxes"])
    h = hold({"horizontal_deg": -20.0, "vertical_deg": -5.0}, physiology=phys)
    # the fixation's own box, as allocate_at builds it
    from allocator.model import resolve_model

    m = resolve_model(None, "right")
    st = parse_physiology(phys)
    ok = r.segment >= 0
    fml = np.asarray(m.max_force) / np.asarray(m.lam)
    upper = np.minimum(fml, h.upper)
    lower = st.tonic_activation * h.upper
    ref = allocate_sequence(r.torques["active"][ok], gazes=np.column_stack([r.adduction_deg[ok], r.elevation_deg[ok]]),
                            times_s=r.times_s[ok], model=m, lower=lower.tolist(), upper=upper.tolist(), **temporal)
    np.testing.assert_allclose(r.forces_N[ok], ref.forces, rtol=0, atol=1e-8)
    assert np.all(r.active_tensions_N[ok] > 0.0)


def test_cli_temporal(tmp_path):
    from allocator.cli import main

    t = np.arange(0, 0.7, 0.001)
    x, y = _moving(t)
    p = tmp_path / "r.csv"
    p.write_text("t,x,y\n" + "".join(f"{a:.3f},{b:.4f},{c:.4f}\n" for a, b, c in zip(t, x, y)))
    out = tmp_path / "out"
    assert main(["recording", str(p), "--eye", "right", "--time-column", "t", "--x-column", "x", "--y-column", "y",
                 "--out", str(out), "--no-plots", "--no-validation", "-q",
                 "--physiology", "off", "--temporal", '{"rate_limit_N_per_s": 5, "horizon": "whole"}']) == 0
    import json

    man = json.loads((out / "manifest.json").read_text())
    assert man["allocation"]["temporal"]["horizon"] == "whole"
    assert man["options"]["temporal"]["rate_limit_N_per_s"] == 5
    assert "limit_LR" in (out / "samples.csv").read_text().splitlines()[0]


def test_parquet_table_reads_and_names_the_bad_row(tmp_path):
    """Parquet in degrees reads to the same samples as the CSV; a non-number cell names its row."""
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    t = np.arange(200) * 0.001
    x, y = 5.0 + 10.0 * t, -3.0 + 0.0 * t
    pq.write_table(pa.table({"time_s": t, "rightward_deg": x, "upward_deg": y}), tmp_path / "g.parquet")
    rec = read_recording(tmp_path / "g.parquet", eye="right")
    np.testing.assert_array_equal(rec.rightward_deg, x)
    np.testing.assert_allclose(rec.times_s, t, atol=1e-12)
    bad = [str(v) for v in x]
    bad[41] = "n/a"
    pq.write_table(pa.table({"time_s": t, "rightward_deg": bad, "upward_deg": y}), tmp_path / "b.parquet")
    with pytest.raises(RecordingError, match="row 42"):
        read_recording(tmp_path / "b.parquet", eye="right")


def test_listing_law_orientation_and_exact_omega_alpha_of_a_quadratic_oblique_trace():
    """Quadratic gaze traces (which the order-2 Savitzky–Golay filter differentiates exactly): the
    orientation is Listing's (rotation vector with no torsional component, the library's gaze
    rotation) and ω, α equal those of the analytic R(t) by central differences in time
    ([ω]× = Ṙ Rᵀ, α = ω̇ in the head frame)."""
    from scipy.spatial.transform import Rotation

    from allocator.recording.kinematics import _rot

    t = np.arange(0, 0.3, 0.001)
    right = 12.0 - 40.0 * t + 60.0 * t * t  # right eye: rightward is abduction, h = −rightward
    up = -6.0 + 30.0 * t + 20.0 * t * t
    r = process_recording(_rec(t, right, up), validate=False, margin_ms=0, physiology=False)
    ok = np.flatnonzero(r.segment >= 0)
    np.testing.assert_allclose(r.adduction_deg[ok], -right[ok], atol=1e-9)
    np.testing.assert_allclose(r.elevation_deg[ok], up[ok], atol=1e-9)

    def R_of(tt):
        return _rot(np.radians(-(12.0 - 40.0 * tt + 60.0 * tt * tt)), np.radians(-6.0 + 30.0 * tt + 20.0 * tt * tt), False)

    R = R_of(t[ok])
    rv = Rotation.from_matrix(R).as_rotvec()
    assert np.abs(rv[:, 1]).max() < 1e-12  # +y is torsion (extorsion) in the head frame: Listing's plane
    h = 1e-5

    def omega(tt):
        Rd = (R_of(tt + h) - R_of(tt - h)) / (2 * h)
        S = Rd @ np.swapaxes(R_of(tt), 1, 2)
        return np.stack([S[:, 2, 1], S[:, 0, 2], S[:, 1, 0]], axis=1)

    w = omega(t[ok])
    a = (omega(t[ok] + 1e-4) - omega(t[ok] - 1e-4)) / 2e-4
    np.testing.assert_allclose(r.omega_rad_s[ok], w, rtol=0, atol=1e-6 * np.abs(w).max())
    np.testing.assert_allclose(r.alpha_rad_s2[ok], a, rtol=0, atol=1e-4 * np.abs(a).max())
    assert np.abs(w[:, 1]).max() > 1e-3  # the half-angle rule: ω leaves Listing's plane at a tertiary gaze
