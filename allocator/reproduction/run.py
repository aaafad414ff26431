"""``eye-alloc reproduce``: replay the paper and write ``report.md``, PNG figures and ``reproduction.json``.

``reproduction.json`` is a JSON list of claims ``{"id", "claim", "paper", "ours", "verdict"}`` (verdict one
of ``reproduced``, ``refuted``, ``partly``, ``not_testable``), one per Table 4 group among them; the
report's tables and figures show the numbers behind each verdict. ``details.json`` holds the static
analyses and per-simulation summaries for programs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .._api import resolve_model
from .._model import EyeModel
from .claims import build_claims
from .experiments import Setting, run_experiments
from .figures import plot_curves, plot_drift, plot_groups, plot_hold
from ..dynamics.plots import plot_simulation
from .report import render_report
from .stable import stable_json

__all__ = ["reproduce", "FIGURES"]

#: Figure key → PNG file name written into the output directory.
FIGURES = {
    "groups": "table4_groups.png",
    "adduction": "adduction.png",
    "depression_two": "depression_two_muscles.png",
    "depression_three": "depression_three_muscles.png",
    "drift": "depression_drift.png",
    "adduction_loaded": "adduction_tissue_physiology.png",
    "curves": "force_length_curves.png",
    "hold": "gaze_holding.png",
}


def reproduce(
    out_dir: str | Path,
    *,
    model: EyeModel | str | None = None,
    eye: str | None = None,
    setting: Setting | None = None,
    command: str = "eye-alloc reproduce --out DIR",
) -> dict[str, Any]:
    """Run the reproduction into ``out_dir`` (created). Returns ``{"claims", "files", "summary"}``."""
    from .. import __version__

    m = resolve_model(model, eye)
    s = setting or Setting()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    exp = run_experiments(m, s)
    claims = build_claims(exp)
    sims = exp["simulations"]
    plot_groups(exp["motions"], m.muscles, out / FIGURES["groups"])
    plot_simulation(sims["adduction"], out / FIGURES["adduction"], "Adduction, SR+MR+IR (Table 4), Eq. 9")
    plot_simulation(sims["depression_two"], out / FIGURES["depression_two"], "Depression, SO+IR only (least squares)")
    plot_simulation(sims["depression_three"], out / FIGURES["depression_three"], "Depression, SO+IR+MR (Table 4), Eq. 9")
    plot_drift({"SO+IR only (least squares)": sims["depression_two"],
                "SO+IR+MR (Table 4)": sims["depression_three"]}, out / FIGURES["drift"])
    plot_simulation(sims["adduction_loaded_qp"], out / FIGURES["adduction_loaded"],
                    "Adduction against orbital tissue, Thelen 2003 muscles, nonnegative QP")
    plot_curves(out / FIGURES["curves"])
    plot_hold(exp["hold_gazes_deg"], exp["holds"], out / FIGURES["hold"])
    meta = {"command": command, "version": __version__}
    (out / "report.md").write_text(render_report(exp, claims, FIGURES, meta))
    (out / "reproduction.json").write_text(json.dumps(stable_json(claims), indent=2, ensure_ascii=False) + "\n")
    details = {
        "setting": exp["setting"],
        "model": {"name": m.name, "eye": m.eye, "wrap": m.wrap, "content_hash": m.content_hash},
        "alpha_rad_s2": exp["alpha_rad_s2"],
        "alpha_paper_rad_s2": exp["alpha_paper_rad_s2"],
        "inertia_kg_mm2": exp["inertia_kg_mm2"],
        "roles": exp["roles"],
        "motions": exp["motions"],
        "two_muscle_static": exp["two_muscle_static"],
        "simulations": {k: r.summary() for k, r in sims.items()},
        "holds": [h.to_dict() for h in exp["holds"]],
        "sensitivity": exp["sensitivity"],
        "version": __version__,
    }
    (out / "details.json").write_text(json.dumps(stable_json(details), indent=1, ensure_ascii=False) + "\n")
    files = sorted(p.name for p in out.iterdir() if p.is_file())
    return {"claims": claims, "files": files, "summary": {k: sum(c["verdict"] == k for c in claims)
                                                          for k in ("reproduced", "partly", "refuted", "not_testable")}}
