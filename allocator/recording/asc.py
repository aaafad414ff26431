"""EyeLink ``.asc`` (the text export of an ``.edf`` by SR Research's ``edf2asc``): parsed here, no vendor
library needed.

Lines used (tab- or space-separated; times are the tracker's ms timestamps):

* samples ``<time> <x> <y> <pupil> [<xv> <yv>] [<rx> <ry>] [flags]`` (monocular) or ``<time> <xl> <yl>
  <pl> <xr> <yr> <pr> [<xvl> <yvl> <xvr> <yvr>] [<rx> <ry>] [flags]`` (binocular); ``.`` is a missing value
  (blink, track loss → NaN). Which optional columns are present is read from the block's ``SAMPLES``
  line (``VEL``, ``RES`` keywords; ``LEFT``/``RIGHT`` the eyes; ``RATE`` the sampling rate);
* ``START <time> LEFT|RIGHT ...`` opens a recording block, ``END <time> ... RES <xres> <yres>`` closes
  it with the block's resolution (px/deg);
* ``EBLINK <eye> <start> <end> <dur>`` blinks, ``ESACC <eye> <start> <end> <dur> <sx> <sy> <ex> <ey>
  <ampl> <pv>`` saccades (their peak velocity pv in deg/s is kept for comparison);
* ``MSG <time> GAZE_COORDS|DISPLAY_COORDS <left> <top> <right> <bottom>`` the screen in pixels.

Everything else (``**`` header, ``SFIX``/``EFIX``, ``INPUT``, ``BUTTON``, ``PRESCALER``, other ``MSG``)
is skipped. A line that should be a sample or an event but is malformed raises
:class:`~allocator._errors.RecordingError` naming the file and the line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._errors import OptionError, RecordingError
from .recording import EYES, Recording, file_sha256, pixels_to_degrees, resolution_to_degrees

__all__ = ["read_asc"]

_EYE_LETTER = {"right": "R", "left": "L"}


def _num(tok: str, where: str, line: int, what: str) -> float:
    if tok == ".":
        return np.nan
    try:
        return float(tok)
    except ValueError:
        raise RecordingError(where, f"{what} must be a number or '.', got {tok!r}", line=line) from None


class _Layout:
    """Column layout of a block's samples from its ``SAMPLES`` line."""

    def __init__(self, tokens: list[str] | None):
        toks = [t.upper() for t in (tokens or [])]
        left, right = "LEFT" in toks, "RIGHT" in toks
        self.eyes = tuple(e for e, on in (("left", left), ("right", right)) if on) or None
        self.binocular = left and right
        self.vel = "VEL" in toks
        self.res = "RES" in toks
        self.rate = None
        if "RATE" in toks:
            k = toks.index("RATE")
            try:
                self.rate = float(toks[k + 1])
            except (IndexError, ValueError):
                self.rate = None

    def columns(self, eye: str) -> tuple[int, int, int | None]:
        """(x, y, rx) token indices (after the time) for ``eye``; rx None without RES."""
        if self.binocular:
            x = 0 if eye == "left" else 3
            after = 6 + (4 if self.vel else 0)
        else:
            x = 0
            after = 3 + (2 if self.vel else 0)
        return x, x + 1, (after if self.res else None)


def read_asc(
    path: str | Path,
    *,
    eye: str | None = None,
    screen: dict[str, Any] | None = None,
) -> Recording:
    """Read an EyeLink ``.asc`` file (module docstring) into a :class:`Recording`.

    ``eye``: ``"right"``/``"left"``; needed only for binocular files (a monocular file says its eye, and
    a different ``eye`` is an error). ``screen``: optional geometry ``{"width_cm", "height_cm",
    "distance_cm"}`` (pixels from ``GAZE_COORDS`` or ``width_px``/``height_px``) for the pymovements
    atan conversion; without it the tracker's resolution is used — per-sample ``rx``/``ry`` when the
    file has them, else each block's ``END ... RES``.
    """
    p = Path(path)
    name = p.name
    if eye is not None and eye not in EYES:
        raise OptionError("eye", f"unknown eye {eye!r}", choices=EYES)
    try:
        text = p.read_text(encoding="latin-1")
    except OSError as exc:
        raise RecordingError(name, f"cannot read the file ({exc.strerror or exc})") from None
    layout = _Layout(None)
    chosen: str | None = eye
    times: list[float] = []
    xs: list[float] = []
    ys: list[float] = []
    rxs: list[float] = []
    rys: list[float] = []
    sample_block: list[int] = []
    block_starts: list[float] = []
    block_ends: list[float] = []
    block_res: list[tuple[float, float]] = []
    blinks: list[tuple[float, float]] = []
    saccades: list[tuple[float, float, float]] = []
    coords: tuple[float, float, float, float] | None = None
    rate: float | None = None
    file_eyes: set[str] = set()
    last_t = -np.inf
    block = -1
    for ln, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        c = line[0]
        if c.isdigit():
            toks = line.split()
            if chosen is None:
                if layout.eyes is None:
                    raise RecordingError(f"{name}, line {ln}", "a sample before any SAMPLES line saying which eye "
                                         "was recorded; pass eye='right' or 'left'", line=ln)
                if layout.binocular:
                    raise RecordingError(f"{name}, line {ln}", "the file is binocular: choose the eye", EYES, line=ln)
                chosen = layout.eyes[0]
            if layout.eyes is not None and chosen not in layout.eyes:
                raise RecordingError(f"{name}, line {ln}", f"the block records the {'/'.join(layout.eyes)} eye, "
                                     f"not the {chosen} eye", choices=layout.eyes, line=ln)
            ix, iy, irx = layout.columns(chosen)
            need = 1 + (irx + 2 if irx is not None else iy + 2)
            if len(toks) < need:
                raise RecordingError(f"{name}, line {ln}", f"a sample needs at least {need} fields here "
                                     f"(time, gaze{', pupil' if irx is None else ', …, resolution'}), got {len(toks)}",
                                     line=ln)
            where = f"{name}, line {ln}"
            t = _num(toks[0], where, ln, "the sample time")
            if not np.isfinite(t):
                raise RecordingError(where, "the sample time is missing", line=ln)
            if t <= last_t:
                raise RecordingError(where, f"sample time {t:g} ms does not increase (previous {last_t:g} ms)",
                                     line=ln)
            last_t = t
            times.append(t)
            xs.append(_num(toks[1 + ix], where, ln, "gaze x"))
            ys.append(_num(toks[1 + iy], where, ln, "gaze y"))
            if irx is not None:
                rxs.append(_num(toks[1 + irx], where, ln, "resolution rx"))
                rys.append(_num(toks[2 + irx], where, ln, "resolution ry"))
            else:
                rxs.append(np.nan)
                rys.append(np.nan)
            sample_block.append(block)
            continue
        toks = line.split()
        key = toks[0].upper()
        where = f"{name}, line {ln}"
        if key == "SAMPLES":
            layout = _Layout(toks[1:])
            if layout.eyes:
                file_eyes.update(layout.eyes)
            if layout.rate:
                rate = layout.rate
        elif key == "START":
            if len(toks) < 2:
                raise RecordingError(where, "START needs a time", line=ln)
            block += 1
            block_starts.append(_num(toks[1], where, ln, "the START time"))
            block_ends.append(np.nan)
            block_res.append((np.nan, np.nan))
        elif key == "END":
            if len(toks) < 2:
                raise RecordingError(where, "END needs a time", line=ln)
            t_end = _num(toks[1], where, ln, "the END time")
            up = [x.upper() for x in toks]
            res = (np.nan, np.nan)
            if "RES" in up:
                k = up.index("RES")
                if len(toks) < k + 3:
                    raise RecordingError(where, "END ... RES needs two resolutions (px/deg)", line=ln)
                res = (_num(toks[k + 1], where, ln, "END RES x"), _num(toks[k + 2], where, ln, "END RES y"))
            if block < 0:
                raise RecordingError(where, "END without a START", line=ln)
            block_ends[block] = t_end
            block_res[block] = res
        elif key == "EBLINK":
            if len(toks) < 4:
                raise RecordingError(where, "EBLINK needs: eye, start, end", line=ln)
            if chosen is None or toks[1].upper() == _EYE_LETTER[chosen]:
                blinks.append((_num(toks[2], where, ln, "blink start"), _num(toks[3], where, ln, "blink end"), toks[1]))
        elif key == "ESACC":
            if len(toks) < 4:
                raise RecordingError(where, "ESACC needs: eye, start, end", line=ln)
            pv = _num(toks[10], where, ln, "saccade peak velocity") if len(toks) > 10 else np.nan
            saccades.append((_num(toks[2], where, ln, "saccade start"), _num(toks[3], where, ln, "saccade end"), pv,
                             toks[1]))
        elif key == "MSG" and len(toks) >= 7 and toks[2].upper() in ("GAZE_COORDS", "DISPLAY_COORDS"):
            if coords is None or toks[2].upper() == "GAZE_COORDS":
                coords = tuple(_num(v, where, ln, toks[2]) for v in toks[3:7])  # type: ignore[assignment]
    if not times:
        raise RecordingError(name, "no samples found (is this an EyeLink .asc export with samples?)")
    if chosen is None:
        raise RecordingError(name, "the eye is not stated in the file; pass eye='right' or 'left'", choices=EYES)
    letter = _EYE_LETTER[chosen]
    t_ms = np.asarray(times)
    t0 = t_ms[0]
    x, y = np.asarray(xs), np.asarray(ys)
    conversion = _convert(name, x, y, np.asarray(rxs), np.asarray(rys), np.asarray(sample_block), block_res, coords,
                          screen)
    right_deg, up_deg = conversion.pop("_angles")
    step = float(np.median(np.diff(t_ms))) if t_ms.size > 1 else 1.0
    hz = rate if rate else 1000.0 / step
    blk = np.array([[s, e if np.isfinite(e) else t_ms[-1]] for s, e in zip(block_starts, block_ends)]).reshape(-1, 2)
    if blk.size == 0:
        blk = np.array([[t_ms[0], t_ms[-1]]])
    bl = np.array([(s, e) for s, e, w in blinks if w.upper() == letter]).reshape(-1, 2)
    sc = [(s, e, pv) for s, e, pv, w in saccades if w.upper() == letter]
    sc_arr = np.array([(s, e) for s, e, _ in sc]).reshape(-1, 2)
    return Recording(
        times_s=(t_ms - t0) / 1000.0,
        rightward_deg=right_deg,
        upward_deg=up_deg,
        eye=chosen,
        sample_rate_hz=float(hz),
        blinks=(bl - t0) / 1000.0,
        blocks=(blk - t0) / 1000.0,
        saccades=(sc_arr - t0) / 1000.0,
        saccade_peak_deg_s=np.array([pv for _, _, pv in sc], dtype=float),
        conversion=conversion,
        source={"name": name, "format": "asc", "sha256": file_sha256(p), "first_sample_tracker_ms": float(t0),
                "eyes_in_file": sorted(file_eyes) or [chosen], "gaze_coords_px": None if coords is None else list(coords)},
    )


def _convert(name: str, x: np.ndarray, y: np.ndarray, rx: np.ndarray, ry: np.ndarray, sample_block: np.ndarray,
             block_res: list[tuple[float, float]], coords: Any, screen: dict[str, Any] | None) -> dict[str, Any]:
    """Pixels → (rightward, upward) degrees by the screen geometry, else the tracker's resolution."""
    if screen:
        from .table import screen_geometry

        g = screen_geometry(screen, coords)
        return {"_angles": (pixels_to_degrees(x - g["left_px"], g["width_px"], g["width_cm"], g["distance_cm"]),
                            -pixels_to_degrees(y - g["top_px"], g["height_px"], g["height_cm"], g["distance_cm"])),
                "method": "screen geometry, atan per axis (as pymovements pix2deg)", **{k: v for k, v in g.items()}}
    if coords is None:
        raise RecordingError(name, "no GAZE_COORDS/DISPLAY_COORDS message: the screen centre is unknown; give the "
                                   "screen geometry (width/height px and cm, distance cm)")
    cx, cy = (coords[0] + coords[2]) / 2.0, (coords[1] + coords[3]) / 2.0
    if np.any(np.isfinite(rx)):
        return {"_angles": (resolution_to_degrees(x, cx, rx), -resolution_to_degrees(y, cy, ry)),
                "method": "tracker resolution per sample (rx, ry px/deg)", "centre_px": [cx, cy],
                "median_resolution_px_per_deg": [float(np.nanmedian(rx)), float(np.nanmedian(ry))]}
    res = np.array(block_res, dtype=float).reshape(-1, 2)
    if res.size == 0 or not np.all(np.isfinite(res)):
        raise RecordingError(name, "pixels need a conversion to degrees: the file has no per-sample resolution and "
                                   "not every block's END line has RES; give the screen geometry (width/height px "
                                   "and cm, distance cm)")
    idx = np.clip(sample_block, 0, len(res) - 1)
    return {"_angles": (resolution_to_degrees(x, cx, res[idx, 0]), -resolution_to_degrees(y, cy, res[idx, 1])),
            "method": "tracker resolution of each block's END line (RES x y px/deg)", "centre_px": [cx, cy],
            "block_resolution_px_per_deg": res.tolist()}
