"""The small-problem fast path: one torque at one gaze, in plain Python floats.

For a single request every numpy call costs about a micro-second of fixed overhead, and the batched
engine makes hundreds of them (tables for a shared G, chunk bookkeeping, the vectorised diagnostics).
This module computes the same quantities for one row with scalar arithmetic on the n ≈ 6 muscles:

* G(gaze): the formulas of :mod:`._geometry` (wrap on the muscle's sphere or straight line, the
  moment ``(I × P)·r/|I × P|`` or ``(I × P)/|P − I|``, times λ), mm;
* ``nonnegative_qp`` (backend ``dual_newton``): the engine's compiled row kernel itself
  (:func:`.formulations._qp_kernel.newton_one`: the dual semi-smooth Newton iteration the batched
  engine runs on every row, called here for one row);
* ``pseudo_inverse`` without constraint rows: F = G⁺T + (I − G⁺G)ε with G⁺ = Gᵀ(GGᵀ)⁻¹ (switched-off
  muscles: their columns zeroed, exact zeros);
* ``min_activation`` (``enumerate``): supports of ≤ 3 muscles in closed form (the formulas of
  :func:`.formulations.min_activation._small_support`), larger ones by that kernel on the
  restricted bounds;
* the diagnostics of :func:`.formulations._base.finalise` for one row.

One code path of truth: whenever a row leaves the easy case — the torque is unattainable (the
Newton multiplier separates it), the kernel hands the row back (singular start, iteration limit),
GGᵀ is ill-conditioned, the options have constraint rows — the
function returns ``None`` and the caller runs the batched engine, which treats that row exactly as it
would in a batch. ``tests/allocator/test_small_path.py`` checks that both paths agree (forces to
1e-12 N, status, every diagnostic) on seeded sets.
"""

from __future__ import annotations

import math
import threading
import time
from itertools import combinations
from typing import Any

import numpy as np

from ._bounds import upper_source
from .formulations._qp_backends import DEFAULT_BACKEND
from ._gaze import MAX_FICK_DEG, listing_rotation_tuple, normalise_gaze
from ._model import EyeModel
from ._problem import TORQUE_LIMIT_NMM
from ._result import AllocationResult
from ._sym3 import cofactors
from ._result import BOUND_CODES

__all__ = ["allocate_one", "SMALL_STRATEGIES"]

SMALL_STRATEGIES = ("nonnegative_qp", "pseudo_inverse", "min_activation")
_EPS = np.finfo(float).eps

#: Wrap modes whose G this module computes (those of :func:`._geometry.muscle_paths`); a model with
#: another (``opensim_sphere``, :mod:`.._wrap_opensim`) always goes through the batched engine.
SMALL_WRAPS = ("virtual_globe", "globe")
_BOUND_LABELS = tuple(BOUND_CODES)


class _Geometry:
    """Plain-float copies of a model's wrap geometry (built once per model object)."""

    __slots__ = ("model", "n", "ins", "pul", "r", "r2", "lam", "lam_array", "left")

    def __init__(self, model: EyeModel):
        self.model = model
        self.n = model.n_muscles
        self.ins = [tuple(map(float, p)) for p in np.asarray(model.wrap_insertion)]
        self.pul = [tuple(map(float, p)) for p in np.asarray(model.pulley)]
        self.r = [float(x) for x in np.asarray(model.wrap_radius)]
        self.r2 = [x * x for x in self.r]
        self.lam = [float(x) for x in np.asarray(model.lam)]
        self.lam_array = np.array(self.lam)
        self.lam_array.flags.writeable = False
        self.left = model.eye == "left"


_GEO: dict[int, _Geometry] = {}
_GEO_LOCK = threading.Lock()


def _geometry(model: EyeModel) -> _Geometry:
    g = _GEO.get(id(model))
    if g is None or g.model is not model:
        g = _Geometry(model)
        with _GEO_LOCK:
            if len(_GEO) >= 64:
                _GEO.clear()
            _GEO[id(model)] = g
    return g


def _rotation(gaze: dict[str, Any] | None, left: bool) -> tuple[float, ...] | None:
    if gaze is None:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    if "horizontal_deg" in gaze:
        return listing_rotation_tuple(gaze["horizontal_deg"], gaze["vertical_deg"], left)
    if "matrix" in gaze:
        return tuple(float(x) for row in gaze["matrix"] for x in row)
    return None  # rotation vectors: the batched path (scipy)


def moment_columns(geo: _Geometry, R: tuple[float, ...]) -> tuple[list[float], list[float], list[float]]:
    """G (3, n) as three lists (x, y, z components, mm), the formulas of ``_geometry._moment_core``."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
    gx, gy, gz = [], [], []
    for (ix, iy, iz), (px, py, pz), r, rr, lam in zip(geo.ins, geo.pul, geo.r, geo.r2, geo.lam):
        x = r0 * ix + r1 * iy + r2 * iz
        y = r3 * ix + r4 * iy + r5 * iz
        z = r6 * ix + r7 * iy + r8 * iz
        cx, cy, cz = y * pz - z * py, z * px - x * pz, x * py - y * px
        cn = math.sqrt(cx * cx + cy * cy + cz * cz)
        if cn <= 0.0:
            f = 0.0
        elif x * px + y * py + z * pz < rr:
            f = r / cn * lam
        else:
            pl = math.sqrt((px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2)
            f = (1.0 / pl if pl > 0 else 1.0) * lam
        gx.append(cx * f)
        gy.append(cy * f)
        gz.append(cz * f)
    return gx, gy, gz


_KERNELS: tuple | None = None


def _kernels() -> tuple:
    """(the row kernel's ``newton_one``, its ``CONVERGED`` and ``OUTSIDE`` codes, the diagnostics'
    ``one_row``), imported on first use rather than with the package: they bring numba (0.2 s of
    ``import allocator``). Bound once: an import statement per call would cost microseconds here."""
    global _KERNELS
    if _KERNELS is None:
        from .formulations import _diagnostics, _qp_kernel

        _KERNELS = (_qp_kernel.newton_one, _qp_kernel.CONVERGED, _qp_kernel.OUTSIDE, _diagnostics.one_row)
    return _KERNELS


def _sym(C, rx, ry, rz):
    c00, c01, c02, c11, c12, c22 = C
    return (c00 * rx + c01 * ry + c02 * rz, c01 * rx + c11 * ry + c12 * rz, c02 * rx + c12 * ry + c22 * rz)


def newton_one(gx, gy, gz, T, res: dict, l, u, target: float, accept: float):
    """The engine's compiled row kernel (:func:`.formulations._qp_kernel.newton_one`, the very code the
    batched engine runs per row) for one row with G given as three component lists. Returns (F list,
    ‖r‖) when ‖GF − T‖ ≤ ``target`` (N·mm); False when T is proven farther than ``accept`` from the
    attainable set; None when the row needs the batched engine (a singular start, the iteration
    limit). ``l``, ``u`` (n,) N float arrays; the weights are ``res``'s."""
    _kernel_one, CONVERGED, OUTSIDE, _ = _kernels()
    G = np.array((gx, gy, gz))[:, :, None]  # (3, n, 1), the kernels' component-major layout
    G.flags.writeable = False  # the kernel's one compiled signature takes read-only inputs
    F, rn, code = _kernel_one(G, T, res["_w_array"], l, u, target, accept)
    if code == CONVERGED:
        return F.tolist(), rn
    return False if code == OUTSIDE else None


def _qp_forces(gx, gy, gz, T, res: dict, tol: float):
    """nonnegative_qp for one attainable row: (F, certificate) or None."""
    w, l, u = res["_w"], res["_l"], res["_u"]
    tn = math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    scale = 1.0 + tn
    target = tol * tn
    if res["_any_l"]:
        gl = sum(abs(l[k]) * math.sqrt(gx[k] ** 2 + gy[k] ** 2 + gz[k] ** 2) for k in range(len(gx)))
        target += 100 * _EPS * gl
    out = newton_one(gx, gy, gz, T, res, res["_l_array"], res["_u_array"], target, tol * scale)
    if not out:
        return None
    F, rn = out
    return F, rn / scale


def _gram_inverse(cols, on):
    """(cofactors, det) of S = G_on G_onᵀ, or None when S is far from well-conditioned (the
    batched path's SVD then)."""
    a = b = c = d = e = f = 0.0
    for (x, y, z), o in zip(cols, on):
        if o:
            a += x * x
            b += x * y
            c += x * z
            d += y * y
            e += y * z
            f += z * z
    C, det = cofactors((a, b, c, d, e, f))
    # A stricter test than the batched one (1e-3): the normal equations then lose < 1e-14 relative.
    if not det > 1e-2 * max((a + d + f) / 3.0, 1e-300) ** 3:
        return None
    return C, det


def _pinv_apply(cols, on, inv, tx, ty, tz):
    """G_on⁺ t = G_onᵀ (G_on G_onᵀ)⁻¹ t, switched-off columns exactly zero."""
    C, det = inv
    yx, yy, yz = _sym(C, tx, ty, tz)
    yx, yy, yz = yx / det, yy / det, yz / det
    return [(x * yx + y * yy + z * yz) if o else 0.0 for (x, y, z), o in zip(cols, on)]


def _pinv_forces(gx, gy, gz, T, res: dict):
    n = len(gx)
    on = res["_on"]
    cols = list(zip(gx, gy, gz))
    inv = _gram_inverse(cols, on)
    if inv is None:
        return None
    F = _pinv_apply(cols, on, inv, *T)
    eps = res["_eps"]
    if any(eps):
        e_on = [eps[k] if on[k] else 0.0 for k in range(n)]
        ge = [sum(cols[k][a] * e_on[k] for k in range(n)) for a in range(3)]
        back = _pinv_apply(cols, on, inv, *ge)
        F = [(F[k] + e_on[k] - back[k]) if on[k] else 0.0 for k in range(n)]
    return F


def _pinv_status(T, F, produced, res, tol) -> str:
    resid = math.sqrt((T[0] - produced[0]) ** 2 + (T[1] - produced[1]) ** 2 + (T[2] - produced[2]) ** 2)
    scale = 1.0 + math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    if any(f < -tol for f in F):
        return "negative_tension"
    if resid > tol * scale:
        return "unattainable"
    if any(f > hi + tol for f, hi in zip(F, res["_u"])):
        return "above_maximum"
    return "optimal"


def _dot3(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class _Supports:
    """Closed-form least squares on supports of ≤ 3 muscles for one row — the formulas of
    ``min_activation._small_support`` with the pair products (Gram entries, cross products) computed
    once for all supports."""

    def __init__(self, cols):
        n = len(cols)
        self.cols = cols
        self.gram = [[_dot3(cols[i], cols[j]) for j in range(n)] for i in range(n)]
        self.norm = [math.sqrt(self.gram[i][i]) for i in range(n)]
        self.crs = {(i, j): _cross(cols[i], cols[j]) for i in range(n) for j in range(i + 1, n)}

    def solve(self, S, rhs):
        """(x, unique) for the sorted support S and right-hand side rhs (N·mm)."""
        cols, gram = self.cols, self.gram
        k = len(S)
        if k == 1:
            (i,) = S
            diag = gram[i][i]
            unique = diag > 0
            return [_dot3(cols[i], rhs) / (diag if unique else 1.0)], unique
        if k == 2:
            i, j = S
            g00, g01, g11 = gram[i][i], gram[i][j], gram[j][j]
            b0, b1 = _dot3(cols[i], rhs), _dot3(cols[j], rhs)
            det = g00 * g11 - g01 * g01
            unique = det > 1e-20 * (g00 + g11) ** 2
            inv = 1.0 / (det if unique else 1.0)
            return [(g11 * b0 - g01 * b1) * inv, (g00 * b1 - g01 * b0) * inv], unique
        i, j, q = S
        x12, x01 = self.crs[(j, q)], self.crs[(i, j)]
        x20 = tuple(-c for c in self.crs[(i, q)])
        det = _dot3(cols[i], x12)
        unique = abs(det) > 1e-10 * self.norm[i] * self.norm[j] * self.norm[q]
        inv = 1.0 / (det if unique else 1.0)
        return [_dot3(x12, rhs) * inv, _dot3(x20, rhs) * inv, _dot3(x01, rhs) * inv], unique


def _min_activation(gx, gy, gz, T, res: dict, tol: float, muscles):
    """``min_activation._enumerate`` for one attainable row: (F, attainable, minimal sets) or None."""
    n = len(gx)
    w, l, u = res["_w"], res["_l"], res["_u"]
    full = _qp_forces(gx, gy, gz, T, res, tol)
    if full is None:
        return None  # unattainable (least-residual target) or hard: the batched path
    target = T
    mandatory = tuple(i for i in range(n) if l[i] > tol)
    optional = [i for i in range(n) if i not in mandatory]
    tn = math.sqrt(_dot3(target, target))
    tol_abs = tol * (1.0 + tn)
    best_F, best_obj, sets = None, math.inf, []
    cols = list(zip(gx, gy, gz))
    sup = _Supports(cols)
    any_l = res["_any_l"]
    b0 = [sum(cols[i][a] * l[i] for i in range(n)) for a in range(3)] if any_l else [0.0, 0.0, 0.0]
    for extra in range(len(optional) + 1):
        for combo in combinations(optional, extra):
            S = tuple(sorted(mandatory + combo))
            if len(S) <= 3:
                # F = l outside S, F_S the least-squares solution of G_S F_S = target − G l (outside S).
                if any_l:
                    rhs = [target[a] - b0[a] + sum(cols[i][a] * l[i] for i in S) for a in range(3)]
                else:
                    rhs = target
                p = [b0[a] - sum(cols[i][a] * l[i] for i in S) for a in range(3)] if any_l else [0.0, 0.0, 0.0]
                F = list(l)
                if S:
                    x, unique = sup.solve(S, rhs)
                    if not unique:
                        return None  # dependent columns: the engine on the restricted problem
                    for xi, i in zip(x, S):
                        F[i] = xi
                        c = cols[i]
                        p[0] += c[0] * xi
                        p[1] += c[1] * xi
                        p[2] += c[2] * xi
                resid = math.sqrt((p[0] - target[0]) ** 2 + (p[1] - target[1]) ** 2 + (p[2] - target[2]) ** 2)
                # Outside S, F = l = the restricted upper bound: within the bounds by construction.
                ok = resid <= tol_abs and all(l[i] - tol <= F[i] <= u[i] + tol for i in S)
                if not ok:
                    continue
                for i in S:
                    F[i] = min(max(F[i], l[i]), u[i])
            else:
                # The engine on the restricted bounds (target tol·‖T‖ as in the batched engine).
                ur = list(l)
                for i in S:
                    ur[i] = u[i]
                tgt = tol * tn
                if any_l:
                    tgt += 100 * _EPS * sum(abs(l[k]) * sup.norm[k] for k in range(n))
                ua = np.array(ur)
                ua.flags.writeable = False
                out = newton_one(gx, gy, gz, target, res, res["_l_array"], ua, tgt, tol_abs)
                if out is None:
                    return None
                if out is False:
                    continue  # proven unattainable on this support (the engine certifies the same)
                F = out[0]
            obj = sum(F[i] * w[i] * F[i] for i in range(n))
            if obj < best_obj:
                best_obj, best_F = obj, F
            sets.append(tuple(muscles[i] for i in S))
        if best_F is not None:
            return best_F, True, sets
    return None


def _result(strategy, model, geo, gaze, cols, T, F, status, backend, certificate, tol, res, elapsed,
            minimal_sets=None) -> AllocationResult:
    """The diagnostics of ``_base.finalise`` for one row, by the same compiled per-row code
    (:func:`.formulations._diagnostics.one_row`; ``status`` None: pseudo_inverse's rule)."""
    names = model.muscles
    Gc = np.array(cols).T.copy()[:, :, None]  # (3, n, 1) component-major, C-contiguous
    Fa = np.array([F], dtype=np.float64)
    Ta = np.array([T], dtype=np.float64)
    for arr in (Gc, Fa, Ta):
        arr.flags.writeable = False  # the kernel's one compiled signature takes read-only inputs
    d = _kernels()[3](Gc, Fa, Ta, geo.lam_array, res["_w_array"], res["_l_array"], res["_u_array"], tol)
    produced = d.produced
    if status is None:
        status = _pinv_status(T, F, tuple(produced.tolist()), res, tol)
    bound = {name: _BOUND_LABELS[c] for name, c in zip(names, d.bound.tolist())}
    active = tuple(name for name, on in zip(names, d.active.tolist()) if on)
    negative = tuple(name for name, on in zip(names, d.negative.tolist()) if on)
    rnorm, internal, co, co_idx, objective = d.scalars.tolist()
    for arr in (d.tensions, d.null, d.produced, d.residual):
        arr.flags.writeable = False
    return AllocationResult._trusted(
        muscles=names,
        forces=Fa[0],
        tensions=d.tensions,
        torque=Ta[0],
        produced_torque=produced,
        residual=d.residual,
        residual_norm=rnorm,
        status=status,
        active=active,
        negative=negative,
        bound=bound,
        null_space_forces=d.null,
        internal_load=internal,
        co_contraction=co,
        co_contraction_index=co_idx,
        objective=objective,
        certificate=certificate,
        backend=backend,
        strategy=strategy.name,
        options=dict(strategy.options),
        model=model.name,
        eye=model.eye,
        wrap=model.wrap,
        gaze=gaze,
        tolerance=tol,
        solve_time_s=elapsed,
        switched_off=(),
        minimal_sets=minimal_sets,
        upper=_upper_array(res),
        upper_source=_upper_source(strategy, model, res),
    )


def _upper_array(res: dict[str, Any]) -> np.ndarray:
    """The resolved upper bounds (n,) N as a read-only array, made once per cached resolution."""
    u = res.get("_u_array")
    if u is None:
        u = np.array(res["_u"], dtype=float)
        u.setflags(write=False)
        res["_u_array"] = u  # idempotent: every thread would store the same value
    return u


def _upper_source(strategy: Any, model: Any, res: dict[str, Any]) -> str:
    src = res.get("_upper_source")
    if src is None:
        src = res["_upper_source"] = upper_source(strategy.options, model)
    return src


def parse_torque(torque: Any) -> tuple[float, float, float] | None:
    """A plain [x, y, z] of finite numbers as floats; None for anything else (the full validation)."""
    if type(torque) not in (list, tuple) or len(torque) != 3:
        if isinstance(torque, np.ndarray) and torque.shape == (3,) and torque.dtype.kind in "fi":
            torque = torque.tolist()
        else:
            return None
    out = []
    for v in torque:
        if isinstance(v, bool) or not isinstance(v, (float, int)):
            return None
        f = float(v)
        if not math.isfinite(f) or abs(f) > TORQUE_LIMIT_NMM:
            return None
        out.append(f)
    return out[0], out[1], out[2]


def parse_gaze(gaze: Any) -> dict[str, Any] | None | bool:
    """The canonical form of :func:`normalise_gaze` for the common cases, without numpy; ``False``
    when the full validation should run (it also raises the errors)."""
    if gaze is None:
        return None
    if type(gaze) is dict and len(gaze) <= 2 and gaze.keys() <= {"horizontal_deg", "vertical_deg"} and gaze:
        h, v = gaze.get("horizontal_deg", 0.0), gaze.get("vertical_deg", 0.0)
        if (isinstance(h, (float, int)) and isinstance(v, (float, int)) and not isinstance(h, bool)
                and not isinstance(v, bool)):
            h, v = float(h), float(v)
            if abs(h) <= MAX_FICK_DEG and abs(v) <= MAX_FICK_DEG:  # NaN fails both: full validation
                return {"horizontal_deg": h, "vertical_deg": v}
        return False
    if hasattr(gaze, "to_dict") or isinstance(gaze, dict):
        try:
            return normalise_gaze(gaze)
        except Exception:  # noqa: BLE001 - the full path raises the typed error
            return False
    return False


def allocate_one(strategy, resolved: dict, model: EyeModel, T: tuple[float, float, float], gaze) -> AllocationResult | None:
    """One request through the fast path, or None when the batched engine must answer it."""
    if model.wrap not in SMALL_WRAPS:  # its G formulas are those of muscle_paths, not of other wrap modes
        return None
    geo = _geometry(model)
    R = _rotation(gaze, geo.left)
    if R is None:
        return None
    tol = resolved["_tol"]
    t0 = time.perf_counter()
    gx, gy, gz = moment_columns(geo, R)
    name = strategy.name
    minimal_sets = None
    if name == "nonnegative_qp":
        if resolved["backend"] != DEFAULT_BACKEND:
            return None
        out = _qp_forces(gx, gy, gz, T, resolved, tol)
        if out is None:
            return None
        F, cert = out
        status, backend = "optimal", DEFAULT_BACKEND
    elif name == "pseudo_inverse":
        if resolved["A"].shape[0] or resolved["redistribute"]:
            return None
        F = _pinv_forces(gx, gy, gz, T, resolved)
        if F is None:
            return None
        status, backend, cert = None, "numpy_pinv", math.nan
    elif name == "min_activation":
        if resolved["method"] != "enumerate":
            return None
        out = _min_activation(gx, gy, gz, T, resolved, tol, model.muscles)
        if out is None:
            return None
        F, _, sets = out
        status, backend, cert = "optimal", "min_activation:enumerate", math.nan
        minimal_sets = sets if resolved["all_sets"] else None
    else:
        return None
    elapsed = time.perf_counter() - t0
    return _result(strategy, model, geo, gaze, list(zip(gx, gy, gz)), T, F, status, backend, cert, tol, resolved,
                   elapsed, minimal_sets)


def scalar_options(resolved: dict[str, Any], tol: float) -> dict[str, Any]:
    """The resolved arrays as plain floats for this module (stored next to them in the cache)."""
    out = dict(resolved)
    out["_tol"] = tol
    for key, src in (("_w", "weights"), ("_l", "lower"), ("_u", "upper")):
        out[key] = [float(x) for x in np.asarray(resolved[src])]
        # float64 arrays for the compiled kernel, read-only as the result's ``upper`` is
        arr = np.array(out[key], dtype=np.float64)
        arr.setflags(write=False)
        out[key + "_array"] = arr
    out["_any_l"] = any(out["_l"])
    if "off" in resolved:
        out["_on"] = [not x for x in resolved["off"]]
        out["_eps"] = [float(x) for x in resolved["epsilon"]]
    return out
