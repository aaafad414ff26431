"""``eye-alloc compare --temporal SPEC``: the requests as a time series (issue 22) — the bounded QP
along the samples with smoothing, rate limits and activation dynamics, beside the per-sample answer.

SPEC is ``key=value`` pairs separated by commas: ``smoothing`` ρ, ``rate_limit_N_per_s`` (N/s, every
muscle) and/or ``rate_limit_N_per_s.<muscle>`` (by name, over the value for every muscle), ``activation_ms`` (ms, or the preset ``upat``) or
``activation_ms.activation`` / ``activation_ms.deactivation``, ``dt_s`` (s, when the requests carry no
times), ``horizon`` (causal | whole). The samples' times: a request file's ``time_s`` column, the
``.mot`` time column of ``--motion-file``, or ``dt_s``.

Writes ``sequence.csv`` (per sample: time_s, status, residual_norm_Nmm, switched, the forces ``<muscle>_N``
and the binding limit ``<muscle>_limit``: rate | activation | upper | lower | empty) and, unless
``--no-plots``, ``force-histories.png`` (per-sample dashed, temporal solid, limited steps marked).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from .. import AllocatorError, OptionError

__all__ = ["parse_temporal", "run_temporal", "write_temporal", "TEMPORAL_KEYS"]

TEMPORAL_KEYS = ("smoothing", "rate_limit_N_per_s", "activation_ms", "dt_s", "horizon")


def _value(key: str, v: str) -> Any:
    v = v.strip()
    if key == "horizon" or (key.startswith("activation_ms") and "." not in key and not _is_number(v)):
        return v
    if not _is_number(v):
        raise OptionError(f"--temporal {key}", f"must be a number, got {v!r}")
    return float(v)


def _is_number(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


def parse_temporal(spec: str) -> dict[str, Any]:
    """``"smoothing=4,rate_limit_N_per_s.MR=10,activation_ms=upat"`` → keyword arguments of
    :func:`allocator.temporal.allocate_sequence` (dotted keys become per-muscle / per-part mappings)."""
    out: dict[str, Any] = {}
    for part in (p for p in spec.split(",") if p.strip()):
        key, sep, val = part.partition("=")
        key = key.strip()
        if not sep or not key:
            raise OptionError("--temporal", f"expected key=value pairs separated by commas, got {part!r}",
                              choices=TEMPORAL_KEYS)
        head, dot, sub = key.partition(".")
        if head not in TEMPORAL_KEYS or (dot and head not in ("rate_limit_N_per_s", "activation_ms")):
            raise OptionError("--temporal", f"unknown key {key!r}", choices=TEMPORAL_KEYS)
        value = _value(key, val)
        if head == "rate_limit_N_per_s":  # every muscle ("*"), then by name over it
            out.setdefault(head, {})[sub if dot else "*"] = value
        elif dot:
            d = out.setdefault(head, {})
            if not isinstance(d, dict):
                raise OptionError(f"--temporal {key}", f"{head} was given as one value already")
            d[sub] = value
        else:
            if isinstance(out.get(head), dict):
                raise OptionError(f"--temporal {key}", f"{head} was given by part already")
            out[head] = value
    if not out:
        raise OptionError("--temporal", "is empty; e.g. smoothing=4,rate_limit_N_per_s=10,activation_ms=upat",
                          choices=TEMPORAL_KEYS)
    return out


def run_temporal(requests: Any, model: Any, settings: dict[str, Any], times_s: Any) -> tuple[Any, Any]:
    """(per-sample, temporal) :class:`~allocator.temporal.SequenceResult` of ``requests`` (a
    :class:`~allocator.comparison.RequestSet`) along its samples without and with ``settings`` (from
    :func:`parse_temporal`); errors name ``--temporal``."""
    from ..temporal import allocate_sequence

    s = dict(settings)
    dt = s.pop("dt_s", None)
    rate = s.get("rate_limit_N_per_s")
    if isinstance(rate, dict) and "*" in rate:
        every = rate.pop("*")
        s["rate_limit_N_per_s"] = {**{m: every for m in model.muscles}, **rate} if rate else every
    if times_s is not None and dt is not None:
        raise OptionError("--temporal dt_s", "the requests carry their times (time_s column or .mot); drop dt_s")
    try:
        seq = allocate_sequence(requests.torques, gazes=requests.gazes, times_s=times_s, dt_s=dt, model=model, **s)
        plain = allocate_sequence(requests.torques, gazes=requests.gazes, times_s=times_s, dt_s=dt, model=model)
    except AllocatorError as exc:
        if exc.field in ("times_s", "dt_s") and times_s is None:
            raise OptionError("--temporal", f"{exc.message} (a time_s column in the request file, a --motion-file, "
                                            "or dt_s=… in --temporal)") from None
        if exc.field in TEMPORAL_KEYS or str(exc.field).split(".")[0] in TEMPORAL_KEYS:
            raise OptionError(f"--temporal {exc.field}", exc.message, choices=exc.choices) from None
        raise
    return plain, seq


def write_temporal(plain: Any, seq: Any, out: Path, plots: bool) -> list[Path]:
    """Write the files of the module docstring from :func:`run_temporal`'s answers."""
    from ..temporal import plot_force_histories

    out.mkdir(parents=True, exist_ok=True)
    path = out / "sequence.csv"
    names = list(seq.muscles)
    limits = seq.limits
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["time_s", "status", "residual_norm_Nmm", "switched", *[f"{m}_N" for m in names],
                    *[f"{m}_limit" for m in names]])
        times = seq.times_s if seq.times_s is not None else np.full(len(seq), np.nan)
        for k in range(len(seq)):
            w.writerow(["" if not np.isfinite(times[k]) else repr(float(times[k])), seq.status[k],
                        repr(float(seq.batch.residual_norm[k])), "true" if seq.switched[k] else "false",
                        *[repr(float(x) + 0.0) for x in seq.forces[k]], *limits[k].tolist()])
    written = [path]
    if plots:
        written.append(plot_force_histories(plain, seq, out / "force-histories.png"))
    return written
