"""The model's tensions against measured human extraocular muscle tensions — verdicts, no tuning.

Measurements (total tension of a horizontal rectus, grams-force; 1 gf = 9.80665 mN):

* **fixation tension vs eccentricity** — Collins, O'Meara & Scott (J. Physiol. 245:351–369, 1975),
  transducers in series with the horizontal recti of strabismus patients under topical anaesthesia:
  a minimum of about 8–12 g at 15° out of the muscle's field of action, rising roughly parabolically to
  about 40 g at extreme gaze in its field;
* **extra agonist tension during saccades** — same study: 15–25 g above the fixation level;
* **primary-position tension** of a horizontal rectus near 10 g (Carpenter, *Movements of the Eyes*,
  1988, as cited by Dean, 1999).

Model side: fixation tensions are :func:`allocator.hold` at horizontal gazes (v = 0) with the run's
strategy, options, physiology and tissue (so the comparison states exactly the assumptions of the
processing: tissue model and coefficients, physiology curves, tonic floor or none); the saccade
comparison uses the recording's own detected saccades (amplitude ≥ 5°). "Extreme gaze" is taken as
45° (inside the library's ±50° limit); "out of the field" of the LR is adduction, of the MR abduction.

Verdicts (:data:`VERDICTS`, as in the paper audit): ``reproduced`` inside the measured range,
``partly`` within a factor of two of it, ``refuted`` otherwise, ``not_testable`` without data.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..dynamics.hold import hold
from ..dynamics.units import N_PER_GF

__all__ = ["VERDICTS", "validate", "verdict"]

#: Verdicts of a comparison with measurements (as the paper audit's).
VERDICTS = ("reproduced", "refuted", "partly", "not_testable")
EXTREME_DEG = 45.0
OUT_OF_FIELD_DEG = 15.0


def verdict(value_g: float, lo: float, hi: float) -> str:
    """``reproduced`` in [lo, hi], ``partly`` in [lo/2, 2 hi], else ``refuted``; NaN → ``not_testable``."""
    if value_g is None or not np.isfinite(value_g):
        return "not_testable"
    if lo <= value_g <= hi:
        return "reproduced"
    if lo / 2 <= value_g <= 2 * hi:
        return "partly"
    return "refuted"


def _hold_g(h: float, muscle: str, **kw: Any) -> float:
    r = hold({"horizontal_deg": h, "vertical_deg": 0.0}, **kw)
    return float(r.tensions[r.muscles.index(muscle)] / N_PER_GF)


def validate(result: Any, *, strategy: str, model: Any, physiology: Any, tissue: Any, options: dict) -> dict[str, Any]:
    """The claims (``{"id", "claim", "measured", "ours", "verdict", "assumptions"}``) and the fixation curve."""
    kw = dict(strategy=strategy, model=model, physiology=physiology, tissue=tissue, **options)
    assumptions = (f"strategy {strategy} {options or ''}; physiology {result.manifest['options']['physiology']}; "
                   f"tissue {result.manifest['options']['tissue']}; no tonic floor unless physiology.tonic_activation "
                   "is set; head-fixed; fixation tensions are hold's (static), the saccade tensions the recording's "
                   f"own allocation (temporal: {result.manifest['options'].get('temporal')})")
    gaze = np.arange(-45.0, 45.1, 5.0)  # + = adduction
    curve = {m: [_hold_g(float(h), m, **kw) for h in gaze] for m in ("LR", "MR") if m in model.muscles}
    claims = []
    if "LR" in curve and "MR" in curve:
        out_lr = _hold_g(OUT_OF_FIELD_DEG, "LR", **kw)
        out_mr = _hold_g(-OUT_OF_FIELD_DEG, "MR", **kw)
        ext_lr = _hold_g(-EXTREME_DEG, "LR", **kw)
        ext_mr = _hold_g(EXTREME_DEG, "MR", **kw)
        prim = 0.5 * (_hold_g(0.0, "LR", **kw) + _hold_g(0.0, "MR", **kw))
        lr = np.asarray(curve["LR"])
        in_field = lr[gaze <= 0][::-1]  # from primary towards abduction
        rising = bool(np.all(np.diff(in_field) >= -1e-9))
        claims += [
            {"id": "fixation_out_of_field", "claim": "fixation tension 15° out of a horizontal rectus' field",
             "measured": "8–12 g (Collins et al. 1975)", "ours": f"LR {out_lr:.2f} g, MR {out_mr:.2f} g",
             "verdict": _worst(verdict(out_lr, 8, 12), verdict(out_mr, 8, 12)), "assumptions": assumptions},
            {"id": "fixation_extreme_in_field", "claim": "fixation tension at extreme gaze in the muscle's field "
                                                         f"(taken as {EXTREME_DEG:g}°), rising with eccentricity",
             "measured": "≈ 40 g, roughly parabolic (Collins et al. 1975); range taken as 30–50 g",
             "ours": f"LR {ext_lr:.2f} g, MR {ext_mr:.2f} g; LR rising into its field: {rising}",
             "verdict": _worst(verdict(ext_lr, 30, 50), verdict(ext_mr, 30, 50), "reproduced" if rising else "partly"),
             "assumptions": assumptions},
            {"id": "primary_position", "claim": "horizontal rectus tension in primary position",
             "measured": "≈ 10 g (Carpenter 1988, cited by Dean 1999); range taken as 7–13 g",
             "ours": f"mean of LR and MR {prim:.2f} g", "verdict": verdict(prim, 7, 13), "assumptions": assumptions},
        ]
    big = [s for s in result.saccades if s.get("amplitude_deg", 0) >= 5.0 and np.isfinite(s.get("extra_agonist_tension_N", np.nan))]
    if big:
        extra = np.array([s["extra_agonist_tension_N"] for s in big]) / N_PER_GF
        med = float(np.median(extra))
        ours = f"median {med:.1f} g (IQR {np.percentile(extra, 25):.1f}–{np.percentile(extra, 75):.1f} g) over {len(big)} saccades ≥ 5°"
        v = verdict(med, 15, 25)
    else:
        med, ours, v = float("nan"), "no saccade ≥ 5° in the recording", "not_testable"
    claims.append({"id": "saccade_extra_agonist", "claim": "extra agonist tension during saccades",
                   "measured": "15–25 g (Collins et al. 1975)", "ours": ours, "verdict": v,
                   "assumptions": assumptions + "; agonist and extra tension as defined in saccades.py; the recording's "
                                                "own saccades (amplitude ≥ 5°)"})
    return {"claims": claims, "fixation_curve": {"adduction_deg": gaze.tolist(), "tension_g": curve}}


def _worst(*vs: str) -> str:
    order = ("refuted", "partly", "reproduced")
    return min(vs, key=order.index)
