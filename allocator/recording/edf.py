"""EyeLink ``.edf`` through ``eyelinkio`` (PyPI, BSD-3; an optional extra: ``pip install
eye-muscle-allocator[edf]``).

``eyelinkio`` wraps SR Research's ``libedfapi.so``, which it bundles under the vendor's own licence
("All Rights Reserved"), hence optional: the ``.asc`` text export carries the same samples and is read
without it (:mod:`.asc`). ``eyelinkio.read_edf`` renumbers the samples as index / rate (hiding gaps
between blocks) and keeps neither the per-sample resolution nor the tracker's timestamps, so this
module walks the file through ``eyelinkio``'s own bindings of the EDF API (``edf_get_next_data``,
``edf_get_float_data``) and keeps, per sample, the tracker's time (ms), gaze x/y (px) and resolution
rx/ry (px/deg); per event, blinks (``ENDBLINK``) and saccades (``ENDSACC``, with peak velocity);
the ``GAZE_COORDS`` message for the screen centre. EyeLink's MISSING_DATA (1e8) reads as NaN.
"""

from __future__ import annotations

import ctypes as ct
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import OptionError, RecordingError
from .recording import EYES, Recording, file_sha256, pixels_to_degrees, resolution_to_degrees

__all__ = ["read_edf", "edf_available"]

#: EyeLink's MISSING_DATA marker; anything at or above it is a missing value.
MISSING = 1e7
_EYE_INDEX = {"left": 0, "right": 1}


def _api() -> Any:
    try:
        from eyelinkio.edf import _defines, _edf2py  # the maintained bindings of the EDF API
    except (ImportError, OSError) as exc:
        raise OptionError("format", "reading .edf needs the optional package eyelinkio (pip install eyelinkio; it "
                                    f"bundles SR Research's libedfapi): {exc}; or export the file to .asc with "
                                    "edf2asc and read that") from None
    return _edf2py, _defines


def edf_available() -> bool:
    """Whether the optional ``.edf`` reader (``eyelinkio`` and its bundled EDF API) can be loaded."""
    try:
        _api()
    except OptionError:
        return False
    return True


def read_edf(path: str | Path, *, eye: str | None = None, screen: dict[str, Any] | None = None) -> Recording:
    """Read an EyeLink ``.edf`` (module docstring). ``eye`` chooses in a binocular file (a monocular file
    says its eye). ``screen``: optional geometry for the atan conversion (:func:`.table.screen_geometry`);
    without it the per-sample resolution rx/ry is used."""
    api, defs = _api()
    p = Path(path)
    name = p.name
    if eye is not None and eye not in EYES:
        raise OptionError("eye", f"unknown eye {eye!r}", choices=EYES)
    if not p.is_file():
        raise RecordingError(name, "no such file")
    err = ct.c_int(1)
    edf = api.edf_open_file(str(p.resolve()).encode(), 2, 1, 1, ct.byref(err))
    if not edf or err.value != 0:
        raise RecordingError(name, f"not a readable EDF file (EDF API error {err.value})")
    ev = defs.event_constants
    codes = {k: ev.get(k) for k in ("SAMPLE_TYPE", "ENDBLINK", "ENDSACC", "MESSAGEEVENT", "RECORDING_INFO",
                                    "NO_PENDING_ITEMS")}
    samples: list[tuple[float, float, float, float, float, float, float, float, float]] = []
    blinks: list[tuple[int, float, float]] = []
    saccades: list[tuple[int, float, float, float]] = []
    blocks: list[list[float]] = []
    coords = None
    rec_eye = None
    rate = None
    try:
        while True:
            etype = api.edf_get_next_data(edf)
            if etype == codes["NO_PENDING_ITEMS"]:
                break
            if etype == codes["SAMPLE_TYPE"]:
                s = api.edf_get_float_data(edf).contents.fs
                samples.append((s.time, s.gx[0], s.gy[0], s.gx[1], s.gy[1], s.rx, s.ry, 0.0, 0.0))
            elif etype == codes["ENDBLINK"]:
                e = api.edf_get_float_data(edf).contents.fe
                blinks.append((e.eye, float(e.sttime), float(e.entime)))
            elif etype == codes["ENDSACC"]:
                e = api.edf_get_float_data(edf).contents.fe
                saccades.append((e.eye, float(e.sttime), float(e.entime), float(e.pvel)))
            elif etype == codes["RECORDING_INFO"]:
                r = api.edf_get_float_data(edf).contents.rec
                if r.state == 0:
                    if blocks:
                        blocks[-1][1] = float(r.time)
                else:
                    blocks.append([float(r.time), np.nan])
                    rate = float(r.sample_rate)
                    rec_eye = int(r.eye)  # 1 left, 2 right, 3 binocular
            elif etype == codes["MESSAGEEVENT"]:
                e = api.edf_get_float_data(edf).contents.fe
                msg = ct.string_at(ct.byref(e.message[0]), e.message.contents.len + 1)[2:].decode("latin-1", "replace")
                parts = msg.split()
                if len(parts) >= 5 and parts[0] in ("GAZE_COORDS", "DISPLAY_COORDS") and \
                        (coords is None or parts[0] == "GAZE_COORDS"):
                    try:
                        coords = tuple(float(v) for v in parts[1:5])
                    except ValueError:
                        pass
    finally:
        api.edf_close_file(edf)
    if not samples:
        raise RecordingError(name, "no samples in the file")
    eyes_in = {1: ("left",), 2: ("right",), 3: ("left", "right")}.get(rec_eye or 0, ())
    if eye is None:
        if len(eyes_in) != 1:
            raise RecordingError(name, "the file is binocular (or does not say its eye): choose the eye", EYES)
        eye = eyes_in[0]
    elif eyes_in and eye not in eyes_in:
        raise RecordingError(name, f"the file records the {'/'.join(eyes_in)} eye, not the {eye} eye", eyes_in)
    a = np.asarray(samples, dtype=float)
    k = _EYE_INDEX[eye]
    t_ms, x, y, rx, ry = a[:, 0], a[:, 1 + 2 * k], a[:, 2 + 2 * k], a[:, 5], a[:, 6]
    for v in (x, y, rx, ry):
        v[np.abs(v) >= MISSING] = np.nan
    t0 = t_ms[0]
    if screen:
        from .table import screen_geometry

        g = screen_geometry(screen, coords)
        right = pixels_to_degrees(x - g["left_px"], g["width_px"], g["width_cm"], g["distance_cm"])
        up = -pixels_to_degrees(y - g["top_px"], g["height_px"], g["height_cm"], g["distance_cm"])
        conversion: dict[str, Any] = {"method": "screen geometry, atan per axis (as pymovements pix2deg)", **g}
    else:
        if coords is None:
            raise RecordingError(name, "no GAZE_COORDS message: the screen centre is unknown; give the screen geometry")
        cx, cy = (coords[0] + coords[2]) / 2.0, (coords[1] + coords[3]) / 2.0
        right, up = resolution_to_degrees(x, cx, rx), -resolution_to_degrees(y, cy, ry)
        conversion = {"method": "tracker resolution per sample (rx, ry px/deg)", "centre_px": [cx, cy],
                      "median_resolution_px_per_deg": [float(np.nanmedian(rx)), float(np.nanmedian(ry))]}
    ei = k  # event eye index: 0 left, 1 right
    bl = np.array([(s, e) for w, s, e in blinks if w == ei], dtype=float).reshape(-1, 2)
    sc = [(s, e, pv) for w, s, e, pv in saccades if w == ei]
    blk = np.array([[s, e if np.isfinite(e) else t_ms[-1]] for s, e in blocks], dtype=float).reshape(-1, 2)
    return Recording(
        times_s=(t_ms - t0) / 1000.0, rightward_deg=right, upward_deg=up, eye=eye,
        sample_rate_hz=float(rate or 1000.0 / np.median(np.diff(t_ms))),
        blinks=(bl - t0) / 1000.0, blocks=(blk - t0) / 1000.0,
        saccades=(np.array([(s, e) for s, e, _ in sc]).reshape(-1, 2) - t0) / 1000.0,
        saccade_peak_deg_s=np.array([pv for *_, pv in sc], dtype=float),
        conversion=conversion,
        source={"name": name, "format": "edf", "sha256": file_sha256(p), "first_sample_tracker_ms": float(t0),
                "eyes_in_file": list(eyes_in), "gaze_coords_px": None if coords is None else list(coords),
                "reader": "eyelinkio (SR Research EDF API)"},
    )
