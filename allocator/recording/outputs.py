"""Files of a processed recording: ``samples.parquet``/``samples.csv`` (every sample), ``tensions.sto``
(OpenSim storage of the in-segment samples: ``<muscle>`` total tension N and ``<muscle>.activation``),
``manifest.json``, ``validation.json``/``validation.md``, ``saccades.csv`` and the plots (:mod:`.plots`).

Columns (head frame; + adduction / elevation for h/v; torques N·mm; tensions N): ``t_s``,
``rightward_deg``/``upward_deg`` (as read, tracker convention), ``segment`` (−1 outside),
``excluded`` (reason, ``ok`` inside segments), ``adduction_deg``/``elevation_deg`` (smoothed Fick),
``omega_{x,y,z}_rad_s``, ``speed_deg_s``, ``alpha_{x,y,z}_rad_s2``, ``torque_<component>_{x,y,z}_n_mm``
(inertial, tissue_viscous, tissue_elastic, passive_muscle, net, active), ``tension_<m>_N``,
``active_tension_<m>_N``, ``passive_tension_<m>_N``, ``force_<m>_N`` (LR-equivalent F), ``status``,
``residual_{x,y,z}_n_mm``, ``residual_norm_n_mm``; with the temporal allocation ``limit_<m>`` (the limit
bounding the muscle at the sample: rate, activation, upper, lower, or "" — :data:`allocator.temporal.LIMITS`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import OptionError
from ..opensim import write_storage

__all__ = ["columns", "write_all", "OUTPUT_FORMATS"]

OUTPUT_FORMATS = ("parquet", "csv", "sto")


def columns(r: Any) -> dict[str, np.ndarray]:
    rec = r.recording
    cols: dict[str, np.ndarray] = {"t_s": rec.times_s, "rightward_deg": rec.rightward_deg, "upward_deg": rec.upward_deg,
                                   "segment": r.segment, "excluded": r.excluded,
                                   "adduction_deg": r.adduction_deg, "elevation_deg": r.elevation_deg}
    for j, a in enumerate("xyz"):
        cols[f"omega_{a}_rad_s"] = r.omega_rad_s[:, j]
    cols["speed_deg_s"] = r.speed_deg_s
    for j, a in enumerate("xyz"):
        cols[f"alpha_{a}_rad_s2"] = r.alpha_rad_s2[:, j]
    for name, arr in r.torques.items():
        for j, a in enumerate("xyz"):
            cols[f"torque_{name}_{a}_n_mm"] = arr[:, j]
    for label, arr in (("tension", r.tensions_N), ("active_tension", r.active_tensions_N),
                       ("passive_tension", r.passive_tensions_N), ("force", r.forces_N)):
        for i, m in enumerate(r.muscles):
            cols[f"{label}_{m}_N"] = arr[:, i]
    cols["status"] = r.status
    for j, a in enumerate("xyz"):
        cols[f"residual_{a}_n_mm"] = r.residual_n_mm[:, j]
    cols["residual_norm_n_mm"] = np.linalg.norm(r.residual_n_mm, axis=1)
    if getattr(r, "limits", None) is not None:
        for i, m in enumerate(r.muscles):
            cols[f"limit_{m}"] = r.limits[:, i]
    return cols


def _table(r: Any):
    import pyarrow as pa

    cols = columns(r)
    arrays = {k: pa.array(v.astype(str).tolist() if v.dtype == object else v) for k, v in cols.items()}
    meta = {"manifest": json.dumps(r.manifest, default=str),
            "units": "s, deg, rad/s, rad/s², N·mm, N; head frame, +x elevation, +y extorsion, +z adduction (right eye)"}
    return pa.table(arrays).replace_schema_metadata(meta)


def _json(obj: Any) -> str:
    def clean(o: Any) -> Any:
        if isinstance(o, dict):
            return {str(k): clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        if isinstance(o, np.ndarray):
            return clean(o.tolist())
        if isinstance(o, (np.floating, float)):
            return None if not np.isfinite(o) else float(o)
        if isinstance(o, np.integer):
            return int(o)
        return o

    return json.dumps(clean(obj), indent=2, ensure_ascii=False) + "\n"


def validation_markdown(validation: dict[str, Any]) -> str:
    lines = ["# Validation against measured tensions", "", "| claim | measured | ours | verdict |", "|---|---|---|---|"]
    for c in validation.get("claims", []):
        lines.append(f"| {c['claim']} | {c['measured']} | {c['ours']} | **{c['verdict']}** |")
    if validation.get("claims"):
        lines += ["", f"Assumptions: {validation['claims'][0]['assumptions']}."]
    return "\n".join(lines) + "\n"


def write_all(r: Any, out: Path, *, plots: bool = True, formats: tuple[str, ...] = OUTPUT_FORMATS) -> dict[str, Path]:
    unknown = [f for f in formats if f not in OUTPUT_FORMATS]
    if unknown:
        raise OptionError("formats", f"unknown output format {unknown[0]!r}", choices=OUTPUT_FORMATS)
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    table = _table(r) if ("parquet" in formats or "csv" in formats) else None
    if "parquet" in formats:
        pq.write_table(table, out / "samples.parquet")
        paths["samples.parquet"] = out / "samples.parquet"
    if "csv" in formats:
        pacsv.write_csv(table.replace_schema_metadata(None), out / "samples.csv")
        paths["samples.csv"] = out / "samples.csv"
    if "sto" in formats:
        ok = r.segment >= 0
        fmax = np.asarray(_model_max_force(r), dtype=float)
        cols = {m: r.tensions_N[ok, i] for i, m in enumerate(r.muscles)}
        cols.update({f"{m}.activation": r.active_tensions_N[ok, i] / fmax[i] for i, m in enumerate(r.muscles)})
        paths["tensions.sto"] = write_storage(out / "tensions.sto", r.times_s[ok], cols,
                                              name="eye-muscle-allocator recording",
                                              extra_header={"source": str(r.recording.source.get("name")),
                                                            "units": "N (tensions), activation = active tension / "
                                                                     "max isometric force"})
    (out / "manifest.json").write_text(_json(r.manifest))
    paths["manifest.json"] = out / "manifest.json"
    if r.validation:
        (out / "validation.json").write_text(_json(r.validation))
        (out / "validation.md").write_text(validation_markdown(r.validation))
        paths["validation.json"] = out / "validation.json"
        paths["validation.md"] = out / "validation.md"
    keys = ["start_s", "end_s", "amplitude_deg", "peak_speed_deg_s", "horizontal_deg", "vertical_deg", "agonist",
            "peak_agonist_tension_N", "extra_agonist_tension_N"]
    rows = [",".join(keys)] + [",".join(str(s.get(k, "")) for k in keys) for s in r.saccades]
    (out / "saccades.csv").write_text("\n".join(rows) + "\n")
    paths["saccades.csv"] = out / "saccades.csv"
    if plots:
        from .plots import plot_all

        paths.update(plot_all(r, out))
    return paths


def _model_max_force(r: Any) -> list[float]:
    return list(r.manifest["model_max_force_N"].values())
