"""OpenSim StaticOptimization per frame next to ``allocate`` and ``allocate_batch`` (optional section).

Workload: the UPAT eye model (wrap objects as ``WrapSphere``), a 15° minimum-jerk saccade then fixation,
``FRAMES`` frames. OpenSim 4.6 runs ``StaticOptimization`` through its own API (``AnalyzeTool`` with the
states from the motion; activation exponent 2, ``use_muscle_physiology`` false, convergence 1e-10;
logging off so the console does not count): wall time of ``tool.run()`` / frames. The project solves
the same problems — the torque each frame's StaticOptimization balanced, at that frame's orientation —
one ``allocate(torque, gaze=…, model=upat)`` call per frame, and one ``allocate_batch`` over all frames.
Also reported: the largest activation difference between the two.

``run(quick=False, log=print) -> dict`` for :mod:`benchmarks.run`; ``markdown(section) -> str``; or
``python -m benchmarks.opensim_bench`` alone. Needs the ``opensim`` package (``pip install .[opensim]``);
``available()`` says whether it is there.
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .timing import best_of

__all__ = ["available", "markdown", "run"]

FRAMES = 201
_UPAT = Path(__file__).resolve().parents[1] / "tests" / "data" / "upat" / "UPAT_Eye_Model_Passive_Pulleys_v3.osim"


def available() -> bool:
    try:
        import opensim  # noqa: F401
    except ImportError:
        return False
    return True


def _sphere_model(d: Path) -> Path:
    from allocator.opensim import strip_plugins

    clean, out = d / "clean.osim", d / "spheres.osim"
    strip_plugins(_UPAT, clean)
    tree = ET.parse(clean)
    for w in tree.getroot().iter("WrapEllipsoid"):
        r = w.find("dimensions").text.split()[0]
        w.tag = "WrapSphere"
        w.remove(w.find("dimensions"))
        ET.SubElement(w, "radius").text = r
    tree.write(out, encoding="UTF-8", xml_declaration=True)
    return out


def _static_optimization(osim, model_path: Path, mot: Path, t_end: float, names: list[str]) -> tuple[np.ndarray, float]:
    """StaticOptimization's activations and the wall time of its run alone, s."""
    from allocator.opensim import static_optimization

    wall = []

    def timed(tool) -> None:
        t0 = time.perf_counter()
        tool.run()
        wall.append(time.perf_counter() - t0)

    act = static_optimization(osim.Model(str(model_path)), mot, t_end, names, run=timed)
    return act, wall[0]


def run(quick: bool = False, log=print) -> dict:
    """Measure (see the module docstring); returns the section's numbers."""
    import opensim as osim

    from allocator import EyeModel, allocate, allocate_batch
    from allocator.opensim import OsimPluginWarning, write_storage

    osim.Logger.setLevelString("off")
    frames = 51 if quick else FRAMES
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        spheres = _sphere_model(d)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OsimPluginWarning)
            model = EyeModel.from_osim(spheres)
        names = [model.joint.muscle_names[k] for k in model.muscles]
        t = np.linspace(0.0, 0.2, frames)
        s = np.clip(t / 0.05, 0.0, 1.0)
        q = np.zeros((frames, 3))
        q[:, 0] = np.radians(15.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        cols = {c: np.degrees(q[:, k]) for k, c in enumerate(model.joint.coordinates)}
        cols.update({"l" + c[1:]: v for c, v in list(cols.items())})  # UPAT couples the left eye to the right
        mot = write_storage(d / "saccade.mot", t, cols, in_degrees=True, name="saccade")
        reps = 1 if quick else 3
        so_walls = []
        for _ in range(reps):
            act, wall = _static_optimization(osim, spheres, mot, float(t[-1]), names)
            so_walls.append(wall)
        log(f"  StaticOptimization: {min(so_walls) / frames * 1e6:.0f} µs/frame over {frames} frames")
    R = model.joint.rotations(q)
    T = np.einsum("Nn,n,Nni->Ni", act, model.max_force, model.paths_at(R).moment)
    gazes = [{"matrix": r.tolist()} for r in R]

    def per_call():
        for k in range(frames):
            allocate(T[k], gaze=gazes[k], model=model)

    one = best_of(per_call, frames, min_reps=2, max_reps=20, budget_s=1.0 if not quick else 0.2)
    batch = best_of(lambda: allocate_batch(T, gazes=R, model=model), frames, min_reps=3, max_reps=200,
                    budget_s=1.0 if not quick else 0.2)
    res = allocate_batch(T, gazes=R, model=model)
    diff = float(np.abs(np.asarray(res.forces) / model.max_force[0] - act).max())
    so_best = min(so_walls)
    out = {
        "model": "UPAT v3 (WrapSphere)", "frames": frames, "opensim_version": osim.__version__,
        "static_optimization": {"best_s": so_best, "us_per_frame": so_best / frames * 1e6, "reps": reps},
        "allocate": one.to_dict(), "allocate_batch": batch.to_dict(),
        "max_activation_difference": diff, "status_counts": res.status_counts(),
        "speedup_allocate": so_best / one.best_s, "speedup_allocate_batch": so_best / batch.best_s,
    }
    log(f"  allocate: {one.us_per_request:.0f} µs/frame, allocate_batch: {batch.us_per_request:.1f} µs/frame; "
        f"max |Δa| = {diff:.2g}")
    return out


def markdown(section: dict) -> str:
    """The section as a Markdown table."""
    if "error" in section:
        return f"## OpenSim StaticOptimization\n\nnot measured: {section['error']}\n"
    so = section["static_optimization"]
    rows = [
        ("OpenSim StaticOptimization (AnalyzeTool.run)", so["us_per_frame"], 1.0),
        ("allocate, one call per frame", section["allocate"]["us_per_request"], section["speedup_allocate"]),
        ("allocate_batch, all frames", section["allocate_batch"]["us_per_request"], section["speedup_allocate_batch"]),
    ]
    lines = [
        "## OpenSim StaticOptimization",
        "",
        f"{section['model']}, {section['frames']} frames of a 15° saccade; OpenSim {section['opensim_version']}; "
        f"largest activation difference {section['max_activation_difference']:.2g}.",
        "",
        "| method | µs per frame | speed-up vs OpenSim |",
        "|---|---:|---:|",
    ]
    lines += [f"| {name} | {us:.1f} | {x:.1f}× |" for name, us, x in rows]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    if not available():
        print("the opensim package is not installed (pip install .[opensim])", file=sys.stderr)
        sys.exit(1)
    print(markdown(run(quick="--quick" in sys.argv, log=lambda m: print(m, file=sys.stderr))))


def section(ctx: dict) -> dict:
    """For ``python -m benchmarks``: OpenSim StaticOptimization per frame beside allocate/allocate_batch."""
    if not available():
        return {"skipped": "the opensim package is not installed (pip install .[opensim])"}
    return run(ctx["quick"], ctx["log"])


def section_markdown(res: dict) -> list[str]:
    return [f"skipped: {res['skipped']}"] if "skipped" in res else markdown(res).splitlines()
