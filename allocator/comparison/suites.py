"""Built-in request suites: the paper's primitive motions, seeded random torques, gaze-holding grid.

* ``primitives`` — the six primitive motions of Kim, Imran & Yi 2020 (Fig. 2; Table 4's torque
  directions: elevation +x, depression −x, adduction +z, abduction −z, extorsion +y, intorsion −y) as
  torques of one magnitude (N·mm), labelled by motion.
* ``random`` — ``n`` torques, seeded: a fraction ``outside_fraction`` strictly outside the attainable set
  (a uniform random direction ν at 1.02–1.5 × the support h(ν)), the rest uniform inside it (rejection
  sampling from its bounding box), shuffled; labels ``inside``/``outside``.
* ``gaze-grid`` — the torque that holds the eye at each gaze of a Fick grid (±``limit_deg`` by
  ``step_deg``) against the passive orbital tissues, modelled as a linear rotational spring:
  T = K θ with θ the rotation vector of the Listing's-law globe rotation (rad, head frame) and K in
  N·mm/rad (default 2.225 N·mm/rad = 2.225e-3 N·m/rad, the elastic coefficient of the UPAT OpenSim eye
  model, Filip et al. arXiv 1807.07332, as in docs/model-and-frame.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._api import resolve_model
from .._errors import OptionError
from .._gaze import gaze_rotations
from .._groups import GROUPS, paper_table4
from .._model import EyeModel
from .._options import parse_float
from .attainable import attainable_set
from .requests import RequestSet

__all__ = ["SUITES", "primitive_requests", "random_requests", "gaze_grid_requests", "suite_requests",
           "ORBITAL_STIFFNESS_NMM_PER_RAD"]

#: Built-in request suites (:func:`suite_requests`).
SUITES = ("primitives", "random", "gaze-grid")
#: Passive orbital elastic coefficient, N·mm/rad (UPAT eye model: 2.225e-3 N·m/rad).
ORBITAL_STIFFNESS_NMM_PER_RAD = 2.225


def _gaze_pair(gaze: Any) -> tuple[float, float] | None:
    if gaze is None:
        return None
    if isinstance(gaze, dict):
        return float(gaze.get("horizontal_deg", 0.0)), float(gaze.get("vertical_deg", 0.0))
    h, v = gaze
    return float(h), float(v)


def primitive_requests(
    magnitude: float = 1.0, gaze: Any = None, *, model: EyeModel | str | None = None, eye: str | None = None
) -> RequestSet:
    """The six primitive motions as torques of ``magnitude`` N·mm along the paper's directions,
    optionally at one Fick ``gaze`` ``(horizontal_deg, vertical_deg)``. The directions are anatomical:
    for a left eye the head-frame y and z components change sign (+z is abduction there)."""
    mag = parse_float("magnitude", magnitude, minimum=0.0, strict=True)
    table = paper_table4()["groups"]
    T = np.array([table[g]["torque_direction"] for g in GROUPS], dtype=float) * mag
    if resolve_model(model, eye).eye == "left":
        T = T * np.array([1.0, -1.0, -1.0]) + 0.0  # + 0.0 turns -0.0 into 0.0
    gp = _gaze_pair(gaze)
    gazes = None if gp is None else np.tile(gp, (len(GROUPS), 1))
    return RequestSet(T, gazes, GROUPS, {"kind": "suite", "suite": "primitives",
                                         "params": {"magnitude_Nmm": mag, "gaze_deg": None if gp is None else list(gp)}})


def random_requests(
    n: int = 1000,
    *,
    seed: int = 0,
    outside_fraction: float = 0.1,
    model: EyeModel | str | None = None,
    eye: str | None = None,
    gaze: Any = None,
    upper: Any = None,
) -> RequestSet:
    """``n`` seeded torques (N·mm) at one gaze: ``round(outside_fraction · n)`` outside the attainable set
    (force bounds 0 … ``upper``, default the model's reference maximum force), the rest uniform inside it; order shuffled."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise OptionError("n", f"must be an integer ≥ 1, got {n!r}")
    frac = parse_float("outside_fraction", outside_fraction, minimum=0.0)
    if frac > 1:
        raise OptionError("outside_fraction", f"must lie in [0, 1], got {frac:g}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError("seed", f"must be an integer ≥ 0, got {seed!r}")
    m = resolve_model(model, eye)
    gp = _gaze_pair(gaze)
    gdict = None if gp is None else {"horizontal_deg": gp[0], "vertical_deg": gp[1]}
    S = attainable_set(m, gdict, upper=upper)
    rng = np.random.default_rng(seed)
    n_out = int(round(frac * n))
    n_in = n - n_out
    lo, hi = S.vertices.min(axis=0), S.vertices.max(axis=0)
    inside = np.empty((0, 3))
    while inside.shape[0] < n_in:
        cand = rng.uniform(lo, hi, size=(max(64, 4 * (n_in - inside.shape[0])), 3))
        ok = np.all(cand @ S.normals.T <= S.offsets, axis=1)
        inside = np.vstack([inside, cand[ok]])
    inside = inside[:n_in]
    d = rng.normal(size=(n_out, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    outside = d * (S.support(d) * rng.uniform(1.02, 1.5, size=n_out))[:, None] if n_out else np.empty((0, 3))
    T = np.vstack([inside, outside])
    labels = np.array(["inside"] * n_in + ["outside"] * n_out)
    order = rng.permutation(n)
    gazes = None if gp is None else np.tile(gp, (n, 1))
    return RequestSet(T[order], gazes, tuple(labels[order].tolist()), {
        "kind": "suite", "suite": "random",
        "params": {"n": int(n), "seed": int(seed), "outside_fraction": frac,
                   "gaze_deg": None if gp is None else list(gp), "upper_N": S.upper.tolist()},
    })


def gaze_grid_requests(
    limit_deg: float = 30.0,
    step_deg: float = 5.0,
    *,
    stiffness: float = ORBITAL_STIFFNESS_NMM_PER_RAD,
    model: EyeModel | str | None = None,
    eye: str | None = None,
) -> RequestSet:
    """Holding torques T = K θ (N·mm) over Fick gazes h, v ∈ {−limit, …, +limit} by ``step_deg``
    (degrees; rows ordered by h then v); θ is the Listing rotation vector for the model's eye, rad."""
    lim = parse_float("limit_deg", limit_deg, minimum=0.0)
    step = parse_float("step_deg", step_deg, minimum=0.0, strict=True)
    K = parse_float("stiffness", stiffness, minimum=0.0)
    m = resolve_model(model, eye)
    k = int(np.floor(lim / step + 1e-9))
    axis = step * np.arange(-k, k + 1)
    H, V = np.meshgrid(axis, axis, indexing="ij")
    gazes = np.column_stack([H.ravel(), V.ravel()])
    R, _ = gaze_rotations(gazes, m.eye, "gazes")
    from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

    T = K * Rotation.from_matrix(R).as_rotvec()
    labels = tuple(f"h={h:+g},v={v:+g}" for h, v in gazes)
    return RequestSet(T, gazes, labels, {
        "kind": "suite", "suite": "gaze-grid",
        "params": {"limit_deg": lim, "step_deg": step, "stiffness_Nmm_per_rad": K, "eye": m.eye},
    })


def suite_requests(name: str, *, model: EyeModel | str | None = None, eye: str | None = None, **params: Any) -> RequestSet:
    """A suite by name (:data:`SUITES`) with its parameters (see each function)."""
    if name == "primitives":
        return primitive_requests(model=model, eye=eye, **params)
    if name == "random":
        return random_requests(model=model, eye=eye, **params)
    if name == "gaze-grid":
        return gaze_grid_requests(model=model, eye=eye, **params)
    raise OptionError("suite", f"unknown suite {name!r}", choices=SUITES)
