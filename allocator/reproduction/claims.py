"""The paper's claims, each set against our numbers with a verdict.

A claim is ``{"id", "claim", "paper", "ours", "verdict"}``; verdict ∈ :data:`VERDICTS`. The rules are
stated where each verdict is decided; nothing here is adjusted to agree with the paper.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .experiments import PAPER
from .stable import small
from ..dynamics.trajectories import MOTIONS
from ..dynamics.units import n_mm_to_mg_mm2_s2

__all__ = ["VERDICTS", "TABLE1", "TABLE3", "build_claims"]

VERDICTS = ("reproduced", "refuted", "partly", "not_testable")

#: Table 1 of the paper (clinical roles, after Wright 2003); None = "-".
TABLE1 = {
    "MR": ("Adduction", None, None),
    "LR": ("Abduction", None, None),
    "SR": ("Elevation", "Intorsion", "Adduction"),
    "IR": ("Depression", "Extorsion", "Adduction"),
    "SO": ("Intorsion", "Depression", "Abduction"),
    "IO": ("Extorsion", "Elevation", "Abduction"),
}
#: Table 3: the paper's revision of the MR and LR rows.
TABLE3 = {"MR": ("Adduction", "Depression", "Intorsion"), "LR": ("Abduction", "Elevation", "Extorsion")}


def _f(x: float, p: int = 4) -> str:
    return f"{x:.{p}g}"


def _forces(d: dict[str, float], keep: list[str] | None = None) -> str:
    return ", ".join(f"{m} {_f(v)}" for m, v in d.items() if keep is None or m in keep)


def _role_verdict(listed: tuple[str, ...], ours: list[str]) -> str:
    """reproduced: every listed effect with our sign, in our order; partly: the first effect agrees and
    at least one more listed effect has our sign (or all do, in another order); refuted otherwise."""
    listed = tuple(e for e in listed if e is not None)
    if tuple(ours[: len(listed)]) == listed:
        return "reproduced"
    present = [e in ours for e in listed]
    if all(present):
        return "partly"
    if present[0] and any(present[1:]):
        return "partly"
    return "refuted"


def _role_claims(roles: dict[str, Any], table: dict[str, tuple], name: str) -> list[dict[str, Any]]:
    out = []
    for m, listed in table.items():
        r = roles[m]
        shown = [e for e in listed if e is not None]
        ours = ", ".join(f"{e} ({s:.0%})" for e, s in zip(r["effects"], r["shares"]))
        out.append({
            "id": f"{name.lower().replace(' ', '')}-{m}",
            "claim": f"{name}: the {m}'s effects in primary position are " + ", ".join(
                f"{k} {e}" for k, e in zip(("1st", "2nd", "3rd"), shown)),
            "paper": ", ".join(e or "-" for e in listed),
            "ours": f"{ours} (components of its moment column, ranked by magnitude, share of the column norm)",
            "verdict": _role_verdict(listed, r["effects"]),
        })
    return out


def _table4_claims(motions: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for mo in MOTIONS:
        t4 = motions[mo]["table4"]
        ex = motions[mo]["exhaustive"]
        group = "+".join(t4["muscles_on"])
        prod3 = ["+".join(g["muscles"]) for g in ex["producing"]["3"]]
        verdict = "reproduced" if t4["status"] == "optimal" else ("refuted" if t4["status"] == "negative_tension" else "partly")
        why = (f"Eq. 9 gives {_forces(t4['forces'], t4['muscles_on'])} N per N·mm, status {t4['status']}"
               + (f" ({', '.join(t4['negative'])} must push)" if t4["negative"] else "")
               + f", residual {small(t4['residual_norm_n_mm'])} N·mm. Three-muscle groups that do produce "
               f"{mo} with pulling muscles: {', '.join(prod3) or 'none'}.")
        out.append({
            "id": f"table4-{mo}",
            "claim": f"Table 4: {mo.capitalize()} is produced by the group {group} (the other three muscles switched "
                     f"off, Eq. 9) with nonnegative muscle forces and no residual torque",
            "paper": f"{group}, all forces ≥ 0, no motion about the other axes",
            "ours": why,
            "verdict": verdict,
        })
    return out


def _produces(motions: dict[str, Any], motion: str, group: set[str]) -> bool:
    return any(set(g["muscles"]) == group for g in motions[motion]["exhaustive"]["producing"]["3"])


def build_claims(exp: dict[str, Any]) -> list[dict[str, Any]]:
    """Every claim with its verdict, from :func:`.experiments.run_experiments`' output."""
    motions = exp["motions"]
    sims = exp["simulations"]
    claims: list[dict[str, Any]] = []
    claims += _role_claims(exp["roles"], TABLE1, "Table 1")
    claims += _role_claims(exp["roles"], TABLE3, "Table 3")
    claims += _table4_claims(motions)

    # Section IV-B text on torsion vs Table 4.
    into_text, exto_text = _produces(motions, "intorsion", {"SR", "SO", "MR"}), _produces(motions, "extorsion", {"IR", "IO", "LR"})
    into_t4, exto_t4 = motions["intorsion"]["table4"]["produces"], motions["extorsion"]["table4"]["produces"]
    n_ok = int(into_text) + int(exto_text)
    claims.append({
        "id": "text-torsion-third-muscle",
        "claim": "Section IV-B text: MR is the third muscle for Intorsion (SR+SO+MR) and LR for Extorsion (IR+IO+LR) "
                 "— the opposite of the appendix groups (SR+SO+LR, MR+IR+IO)",
        "paper": "Intorsion SR+SO+MR, Extorsion IR+IO+LR (text); the appendix swaps MR and LR",
        "ours": f"SR+SO+MR {'produces' if into_text else 'cannot produce'} Intorsion; IR+IO+LR "
                f"{'produces' if exto_text else 'cannot produce'} Extorsion; the appendix's SR+SO+LR "
                f"{'produces' if into_t4 else 'cannot produce'} Intorsion and MR+IR+IO "
                f"{'produces' if exto_t4 else 'cannot produce'} Extorsion",
        "verdict": "reproduced" if n_ok == 2 else ("partly" if n_ok == 1 else "refuted"),
    })

    sizes = {mo: motions[mo]["min_activation"]["size"] for mo in MOTIONS}
    pairs = {mo: motions[mo]["exhaustive"]["closest"]["2"] for mo in MOTIONS}
    any_pair = {mo: len(motions[mo]["exhaustive"]["producing"]["2"]) for mo in MOTIONS}
    claims.append({
        "id": "conclusion-three-muscles",
        "claim": "Conclusion: every primitive motion needs three muscles; two cannot balance the eye",
        "paper": "three independent muscles for each of the six primitive motions",
        "ours": "minimum number of pulling muscles (min_activation, exact): "
                + ", ".join(f"{mo} {k}" for mo, k in sizes.items())
                + f"; pairs producing a motion exactly: {sum(any_pair.values())}. Closest pairs: "
                + "; ".join(f"{mo} {'+'.join(p['muscles'])} {p['angle_deg']:.2g}° off axis" for mo, p in pairs.items())
                + ". Three is the generic minimum for an exact torque in 3-D; some pairs come within a fraction of a degree.",
        "verdict": "reproduced" if all(k == 3 for k in sizes.values()) else "refuted",
    })

    add = sims["adduction"]
    add_ok = set(add.status_counts()) == {"optimal"} and add.off_axis_angle_deg[-1] < 1e-9
    claims.append({
        "id": "adduction-balance",
        "claim": "Adduction (SR+MR+IR, Figs 7-8): the muscle torques about x and y sum to zero throughout the motion",
        "paper": "x and y sums zero; positive z sum",
        "ours": f"over {add.n_steps} steps: statuses {add.status_counts()}, largest |residual| "
                f"{small(np.abs(add.residual_n_mm).max())} N·mm, off-axis rotation after {add.times[-1]:g} s "
                f"{small(add.off_axis_angle_deg[-1])}°, on-axis {add.on_axis_deg[-1]:.6g}°",
        "verdict": "reproduced" if add_ok else "refuted",
    })

    tz = exp["adduction_tz_n_mm"]
    a_p = exp["alpha_paper_rad_s2"]
    claims.append({
        "id": "adduction-tz",
        "claim": "Adduction: the z torque is T_z = 4.8 × 10⁴ mg·mm²/s²",
        "paper": f"{PAPER['adduction_tz_mg_mm2_s2']:.3g} mg·mm²/s² = {PAPER['adduction_tz_mg_mm2_s2'] * 1e-9:.3g} N·mm",
        "ours": f"T_z = I α is set by the unstated acceleration. With ours ({exp['alpha_rad_s2']:.4g} rad/s², "
                f"{exp['setting']['angle_deg']:g}° in {exp['setting']['duration_s']:g} s): T_z = {tz:.4g} N·mm = "
                f"{n_mm_to_mg_mm2_s2(tz):.4g} mg·mm²/s². The paper's value with I = {exp['inertia_kg_mm2']:.4g} kg·mm² "
                f"implies α = {a_p:.4g} rad/s², i.e. {np.degrees(0.5 * a_p * 0.01):.3g}° after 0.1 s.",
        "verdict": "not_testable",
    })

    st = exp["two_muscle_static"]
    tw, xy, lit = st["two_muscle"], st["xy_exact"], st["eq9_printed"]
    z_sign_ok = tw["produced_torque"][2] < 0 and xy["produced_torque"][2] < 0
    claims.append({
        "id": "depression-two-muscle-residual",
        "claim": "Depression with SO+IR only (Fig. 10): the y torque sums to zero while a constant negative z torque remains",
        "paper": "y sum zero, z sum negative (clockwise about z)",
        "ours": f"per 1 N·mm of depression torque, SO+IR (others exactly off, least squares) produce "
                f"{np.round(tw['produced_torque'], 4).tolist()} N·mm: z negative, but y is not zero; solving x and y "
                f"exactly leaves z = {xy['produced_torque'][2]:.4g} N·mm. Eq. 9 as printed (switch-off rows inside one "
                f"least squares) lets the 'off' muscles carry {_forces({k: v for k, v in lit['forces'].items() if k not in ('SO', 'IR')})} N "
                f"and leaves only {np.round(lit['residual'], 5).tolist()} N·mm",
        "verdict": "partly" if z_sign_ok else "refuted",
    })

    two = sims["depression_two"]
    two_p = sims["depression_two_paper_alpha"]
    dz = float(two.off_axis_deg[-1, 2])
    main = float(two.on_axis_deg[-1])
    ratio = dz / main if main else float("nan")
    need = PAPER["two_muscle_depression_drift_deg"] / abs(ratio) if ratio else float("nan")
    xy_need = PAPER["two_muscle_depression_drift_deg"] / abs(xy["z_per_unit_x"])
    claims.append({
        "id": "depression-two-muscle-drift",
        "claim": "Depression with SO+IR only: the eye drifts 0.86° clockwise about z over the trajectory",
        "paper": "0.86° clockwise (negative) about z",
        "ours": f"after {two.times[-1]:g} s and {main:.4g}° of depression: {dz:.4g}° about z (ratio {ratio:.4g}); the paper's "
                f"0.86° would need about {need:.3g}° of depression ({xy_need:.3g}° with x, y exact). At the acceleration the "
                f"paper's T_z implies: {float(two_p.off_axis_deg[-1, 2]):.3g}°. Eq. 9 as printed (static, z per unit x "
                f"{lit['z_per_unit_x']:.2g}): about {lit['z_per_unit_x'] * main:.2g}°. Sign reproduced; the size depends on "
                f"the unstated acceleration",
        "verdict": "partly" if dz < 0 else "refuted",
    })

    three = sims["depression_three"]
    three_ok = set(three.status_counts()) == {"optimal"} and three.off_axis_angle_deg[-1] < 1e-9
    claims.append({
        "id": "depression-three-muscle",
        "claim": "Depression with SO+IR+MR (Figs 11-12): the y and z torque sums are zero, no residual motion",
        "paper": "y and z sums zero; no drift",
        "ours": f"statuses {three.status_counts()}, forces at t=0 {_forces(dict(zip(three.muscles, three.forces_N[0])), ['SO', 'IR', 'MR'])} N, "
                f"largest |residual| {small(np.abs(three.residual_n_mm).max())} N·mm, off-axis after {three.times[-1]:g} s "
                f"{small(three.off_axis_angle_deg[-1])}°",
        "verdict": "reproduced" if three_ok else "refuted",
    })

    loaded = sims["adduction_loaded_group"]
    claims.append({
        "id": "hill-model",
        "claim": "Section III-C: Hill's muscle model (active and passive tension versus length) was employed",
        "paper": "Hill model used; no curves or parameters given",
        "ours": "cannot be checked without the paper's curves. With Thelen 2003 curves and UPAT tissue, the Adduction "
                f"group must supply up to {np.abs(loaded.requested_torque_n_mm[:, 2]).max():.3g} N·mm about z (inertia alone: "
                f"{abs(exp['adduction_tz_n_mm']):.3g} N·mm); Eq. 9 statuses {loaded.status_counts()}",
        "verdict": "not_testable",
    })
    for c in claims:
        assert c["verdict"] in VERDICTS
    return claims
