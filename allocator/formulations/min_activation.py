"""Minimum-activation-count allocation.

Find the fewest muscles with Fᵢ > tolerance that produce T exactly within ``lower ≤ F ≤ upper``; among
all supports of that size, the least Σ wᵢFᵢ². For an unattainable T the target becomes the unique
least-residual torque τ* of the bounded problem (lexicographic, as ``nonnegative_qp``), and the same
search runs on τ*: the result has the least residual, then the fewest muscles, then the least effort.

Exact methods:

* ``enumerate`` — supports S by increasing size (muscles with ``lower > tolerance`` are in every S);
  for |S| ≤ 3 with independent columns F_S = G_S⁺ T is unique (exact feasibility check, vectorised);
  larger or dependent supports use the bounded QP engine restricted to S, rows it cannot certify
  going to the reference solver;
* ``milp`` — HiGHS through ``scipy.optimize.milp``: binaries zᵢ with ``lᵢzᵢ ≤ Fᵢ ≤ uᵢzᵢ``,
  ``G F = T``, minimise Σ zᵢ; every support of the minimal size is then listed with no-good cuts and
  the least-effort one kept. ``auto`` enumerates up to 10 muscles and uses the MILP beyond.
"""

from __future__ import annotations

import math
from itertools import combinations
from typing import Any

import numpy as np

from .._certify import safe_norm, torque_rounding, torque_tolerance
from .._model import EyeModel
from .._options import OptionSpec, parse_bool, parse_choice
from .._problem import AllocationProblem
from ._base import TOLERANCE_SPEC, FastAnswer, FastRequest, RawSolution, Strategy, torque_scale
from ._one_row import EPS, cross3, dot3, kernel_row, qp_row
from ._cost import FIXED_BYTES, FIXED_S, Cost, result_bytes
from ._qp_backends import DEFAULT_BACKEND
from ._qp_engine import solve_exact
from ._qp_problem import BoundedQP, Tolerances
from ._qp_reference import reference_row
from .nonnegative_qp import bounds_options, resolve_bounds, solve_qp_rows

__all__ = ["MinActivation"]

METHODS = ("auto", "enumerate", "milp")
ENUMERATE_MAX_MUSCLES = 10
#: Cost constants (benchmarks/costs.py, rounded up): enumeration per row at six muscles, per engine call
#: over one support, and the MILP per row, s.
ENUMERATE_ROW_S = 2.5e-4
ENUMERATE_CALL_S = 2.5e-3
MILP_ROW_S = 7e-2


class MinActivation(Strategy):
    name = "min_activation"
    box_optimal = True  # fewest muscles within lower ≤ F ≤ upper, then the least effort: box-only conditions
    sequence = "hysteresis"  # keep the previous minimal set while it still produces the torque
    description = (
        "Fewest active muscles that produce T within the bounds (exact: enumeration or MILP); "
        "ties broken by least Σ wᵢFᵢ²; unattainable T gets the least residual first."
    )
    options_spec = bounds_options() + (
        OptionSpec("all_sets", "bool", False, "Also return every minimal muscle set.", kind="bool"),
        OptionSpec("method", "string", "auto",
                   f"Exact search: enumeration, MILP (HiGHS), or auto (enumeration up to {ENUMERATE_MAX_MUSCLES} "
                   "muscles).", choices=METHODS, kind="choice"),
        TOLERANCE_SPEC,
    )

    def resolve(self, model: EyeModel) -> dict[str, Any]:
        out = resolve_bounds(self, model)
        out["all_sets"] = parse_bool("options.all_sets", self.option("all_sets"))
        method = parse_choice("options.method", self.option("method"), METHODS)
        if method == "auto":
            method = "enumerate" if model.n_muscles <= ENUMERATE_MAX_MUSCLES else "milp"
        out["method"] = method
        out["backend"] = DEFAULT_BACKEND
        return out

    def cost(self, n_rows: int, n_muscles: int) -> Cost:
        """``enumerate`` visits supports by increasing size: up to Σ C(n, k) = 2ⁿ of them for a torque whose
        least-residual face needs many muscles (an unattainable T), one vectorised engine call each, so
        the price has a per-call term 2.5 ms × 2ⁿ above six muscles and a per-row term that grows as 3ⁿ⁻⁶
        (benchmarks/costs.py: 0.19 ms per row at six muscles with a third of the rows unattainable;
        1.2 s for two unattainable rows and 6.3 ms per row at nine). ``milp``: HiGHS branch and bound,
        one MILP per row plus one per listed set (35 ms per row at six, measured under load), priced
        as (n/6)³. ``all_sets`` visits the whole minimal level: twice the work."""
        method = self.options.get("method", "auto")
        if method not in METHODS or method == "auto":
            method = "enumerate" if n_muscles <= ENUMERATE_MAX_MUSCLES else "milp"
        extra = max(0, n_muscles - 6)
        if method == "enumerate":
            per_call = ENUMERATE_CALL_S * 2.0 ** n_muscles if extra else 0.0
            cpu = per_call + n_rows * ENUMERATE_ROW_S * 3.0 ** extra
            peak = n_rows * 600 * 2 ** n_muscles
        else:
            cpu = n_rows * MILP_ROW_S * max(1.0, (n_muscles / 6.0) ** 3)
            peak = n_rows * 4096
        if self.options.get("all_sets") is True:
            cpu *= 2.0
        return Cost(FIXED_S + cpu, FIXED_BYTES + peak + 3 * result_bytes(n_rows, n_muscles))

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        tol = self.tolerance()
        G, T = problem.G, problem.torques
        N, n = T.shape[0], G.shape[2]
        full = solve_qp_rows(G, T, resolved, tol)
        Gb = np.broadcast_to(G, (N, 3, n))
        attainable = full.status == "optimal"
        target = np.where(attainable[:, None], T, np.einsum("Nik,Nk->Ni", Gb, full.forces))
        search = _enumerate if resolved["method"] == "enumerate" else _milp
        F, sets, n_ref = search(G, target, resolved, tol, problem.model)
        failed = np.isnan(F).any(axis=1) | (full.status == "solver_error")
        F[failed] = full.forces[failed]
        # The answer's own torque decides, as for every strategy: an "optimal" support must produce
        # T within the tolerance, an unattainable one the least-residual torque τ*.
        produced = np.einsum("Nik,Nk->Ni", Gb, F)
        off = safe_norm(produced - target, axis=1) > torque_tolerance(safe_norm(target, axis=1), tol, torque_rounding(Gb, F))
        failed |= off
        status = np.where(attainable, "optimal", "unattainable").astype(object)
        status[failed] = "solver_error"
        return RawSolution(
            forces=F,
            status=status,
            backend=np.full(N, f"min_activation:{resolved['method']}", dtype=object),
            certificate=np.full(N, np.nan),
            n_reference=n_ref + full.n_reference,
            minimal_sets=sets if resolved["all_sets"] else None,
        )


    def fast_path(self, request: FastRequest, scalars: dict[str, Any]) -> FastAnswer | None:
        """``enumerate`` for one attainable row: supports by increasing size, those of ≤ 3 muscles
        in closed form (the formulas of :func:`_small_support`), larger ones by the engine's row
        kernel on the restricted bounds. Declined: ``milp``, unattainable torques, dependent
        columns, rows the kernel hands back."""
        if scalars["method"] != "enumerate":
            return None
        out = _enumerate_one(request, scalars, scalars["_tol"])
        if out is None:
            return None
        F, sets = out
        return FastAnswer(F, "optimal", "min_activation:enumerate", minimal_sets=sets if scalars["all_sets"] else None)


def _restricted(resolved: dict[str, Any], S: tuple[int, ...], n: int) -> tuple[np.ndarray, np.ndarray]:
    l, u = resolved["lower"].copy(), resolved["upper"].copy()
    out = np.setdiff1d(np.arange(n), S)
    u[out] = l[out]  # muscles outside S sit at their lower bound (≤ tolerance: inactive)
    return l, u


def _small_support(Gs: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares forces on a support of k ≤ 3 muscles, closed form and vectorised.

    Gs (N|1, 3, k) columns, rhs (N, 3) N·mm. x = (G_SᵀG_S)⁻¹ G_Sᵀ rhs (the unique solution of
    G_S x = rhs when rhs is in the span); ``unique`` (N|1,) when the columns are independent
    (smallest/largest singular value above 1e-10, tested through the Gram determinant)."""
    k = Gs.shape[2]
    gram = np.einsum("Nai,Naj->Nij", Gs, Gs)  # (N|1, k, k)
    b = np.einsum("Nai,Na->Ni", np.broadcast_to(Gs, (rhs.shape[0],) + Gs.shape[1:]), rhs)  # (N, k)
    diag = np.einsum("Nii->Ni", gram)
    if k == 1:
        unique = diag[:, 0] > 0
        return b / np.where(unique, diag[:, 0], 1.0)[:, None], unique
    if k == 2:
        g00, g01, g11 = gram[:, 0, 0], gram[:, 0, 1], gram[:, 1, 1]
        det = g00 * g11 - g01 * g01
        # σ_min/σ_max > 1e-10 ⇔ det / (trace²) ≳ 1e-20
        unique = det > 1e-20 * (g00 + g11) ** 2
        inv = 1.0 / np.where(unique, det, 1.0)
        x = np.stack([g11 * b[:, 0] - g01 * b[:, 1], g00 * b[:, 1] - g01 * b[:, 0]], axis=1)
        return x * inv[:, None], unique
    # k == 3: G_S is square; Cramer's rule through cross products.
    c0, c1, c2 = Gs[:, :, 0], Gs[:, :, 1], Gs[:, :, 2]
    x12, x20, x01 = np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)
    det = np.sum(c0 * x12, axis=1)
    scale = np.linalg.norm(c0, axis=1) * np.linalg.norm(c1, axis=1) * np.linalg.norm(c2, axis=1)
    unique = np.abs(det) > 1e-10 * scale  # |det| / Π‖cᵢ‖: a product of sines
    inv = 1.0 / np.where(unique, det, 1.0)
    x = np.stack([np.sum(x12 * rhs, axis=1), np.sum(x20 * rhs, axis=1), np.sum(x01 * rhs, axis=1)], axis=1)
    return x * inv[:, None], unique


def _enumerate(G, target, resolved, tol, model: EyeModel):
    N, n = target.shape[0], G.shape[2]
    w = resolved["weights"]
    mandatory = tuple(int(i) for i in np.flatnonzero(resolved["lower"] > tol))
    optional = [i for i in range(n) if i not in mandatory]
    tol_abs = tol * torque_scale(target)
    best_F = np.full((N, n), np.nan)
    best_obj = np.full(N, np.inf)
    found_k = np.full(N, -1)
    sets: list[list[tuple[str, ...]]] = [[] for _ in range(N)]
    n_ref = 0
    Gb = np.broadcast_to(G, (N, 3, n))
    for extra in range(len(optional) + 1):
        rows = np.flatnonzero(found_k < 0)
        if rows.size == 0:
            break
        k = len(mandatory) + extra
        for combo in combinations(optional, extra):
            S = tuple(sorted(mandatory + combo))
            l, u = _restricted(resolved, S, n)
            Sl = list(S)
            off_torque = np.einsum("Nik,k->Ni", Gb[rows], np.where(np.isin(np.arange(n), S), 0.0, l))
            F = np.broadcast_to(l, (rows.size, n)).copy()
            ok = np.zeros(rows.size, dtype=bool)
            unique = np.zeros(rows.size, dtype=bool)
            if len(S) == 0:
                unique[:] = True
                res = np.linalg.norm(np.einsum("Nik,Nk->Ni", Gb[rows], F) - target[rows], axis=1)
                ok = res <= tol_abs[rows] + torque_rounding(Gb[rows], F)
            elif len(S) <= 3:
                Gs = (G if G.shape[0] == 1 else G[rows])[..., Sl]
                x, uq = _small_support(Gs, target[rows] - off_torque)
                unique = np.broadcast_to(uq, (rows.size,)).copy()
                F[:, Sl] = x
                inside = np.all(F >= l - tol, axis=1) & np.all(F <= u + tol, axis=1)
                # Round onto the box first, then judge the torque of the forces actually returned: a
                # support whose forces are within the force tolerance of zero (e.g. −5e-7 N with
                # tolerance 1e-6) would otherwise be accepted and returned as all zeros.
                F = np.clip(F, l, u)
                res = np.linalg.norm(np.einsum("Nik,Nk->Ni", Gb[rows], F) - target[rows], axis=1)
                ok = unique & inside & (res <= tol_abs[rows] + torque_rounding(Gb[rows], F))
            general = np.flatnonzero(~unique)
            if general.size:
                sub = rows[general]
                Gr = G if G.shape[0] == 1 else G[sub]
                # The batched exact engine on the restricted problem: it certifies attainable rows
                # and proves the others unattainable; only rows it cannot certify go to the reference.
                qp = BoundedQP(Gr, target[sub], w, l, u, resolved["axis_weights"], Tolerances.from_strategy(tol))
                eng = solve_exact(qp)
                Fg, okg = eng.forces, eng.solved & eng.attainable
                for j in np.flatnonzero(~eng.solved):
                    x, att, _ = reference_row(qp, int(j))
                    n_ref += 1
                    if att:
                        Fg[j], okg[j] = x, True
                F[general], ok[general] = Fg, okg
            obj = np.einsum("Nk,k,Nk->N", F, w, F)
            better = ok & (obj < best_obj[rows])
            best_F[rows[better]] = F[better]
            best_obj[rows[better]] = obj[better]
            names = tuple(model.muscles[i] for i in S)
            for j in np.flatnonzero(ok):
                sets[rows[j]].append(names)
        found_k[rows[np.isfinite(best_obj[rows])]] = k
    return best_F, sets, n_ref


def _milp(G, target, resolved, tol, model: EyeModel):
    from scipy.optimize import Bounds, LinearConstraint, milp

    N, n = target.shape[0], G.shape[2]
    l, u, w = resolved["lower"], resolved["upper"], resolved["weights"]
    tol_abs = tol * torque_scale(target)
    best_F = np.full((N, n), np.nan)
    sets: list[list[tuple[str, ...]]] = [[] for _ in range(N)]
    n_ref = 0
    Gb = np.broadcast_to(G, (N, 3, n))
    c = np.concatenate([np.zeros(n), np.ones(n)])
    link_hi = np.hstack([np.eye(n), -np.diag(u)])  # F − u z ≤ 0
    link_lo = np.hstack([np.eye(n), -np.diag(l)])  # F − l z ≥ 0
    integrality = np.concatenate([np.zeros(n), np.ones(n)])
    zlo = (l > tol).astype(float)  # a muscle forced above tolerance is always in the support
    bounds = Bounds(np.concatenate([np.zeros(n), zlo]), np.concatenate([u, np.ones(n)]))
    for i in range(N):
        Gi = Gb[i]
        cons = [
            LinearConstraint(np.hstack([Gi, np.zeros((3, n))]), target[i] - tol_abs[i] / 10, target[i] + tol_abs[i] / 10),
            LinearConstraint(link_hi, -np.inf, 0.0),
            LinearConstraint(link_lo, 0.0, np.inf),
        ]
        first = milp(c, constraints=cons, integrality=integrality, bounds=bounds)
        if first.x is None:
            continue
        k = int(round(first.fun))
        cons.append(LinearConstraint(np.concatenate([np.zeros(n), np.ones(n)])[None], k, k))
        best_obj = np.inf
        while True:
            sol = milp(c, constraints=cons, integrality=integrality, bounds=bounds)
            if sol.x is None:
                break
            S = tuple(int(j) for j in np.flatnonzero(sol.x[n:] > 0.5))
            lr, ur = _restricted(resolved, S, n)
            x, att, _ = reference_row(BoundedQP(Gi[None], target[i][None], w, lr, ur, resolved["axis_weights"],
                                                Tolerances.from_strategy(tol)))
            n_ref += 1
            if att:
                sets[i].append(tuple(model.muscles[j] for j in S))
                obj = float(x @ (w * x))
                if obj < best_obj:
                    best_obj, best_F[i] = obj, x
            cut = np.zeros(2 * n)
            cut[n + np.array(S, dtype=int)] = 1.0
            cons.append(LinearConstraint(cut[None], -np.inf, len(S) - 1))
    return best_F, sets, n_ref


class _Supports:
    """Closed-form least squares on supports of ≤ 3 muscles for one row — the formulas of
    :func:`_small_support` with the pair products (Gram entries, cross products) computed once for
    all supports. ``cols``: G's columns (mm)."""

    def __init__(self, cols):
        n = len(cols)
        self.cols = cols
        self.gram = [[dot3(cols[i], cols[j]) for j in range(n)] for i in range(n)]
        self.norm = [math.sqrt(self.gram[i][i]) for i in range(n)]
        self.crs = {(i, j): cross3(cols[i], cols[j]) for i in range(n) for j in range(i + 1, n)}

    def solve(self, S, rhs):
        """(x, unique) for the sorted support S and right-hand side rhs (N·mm)."""
        cols, gram = self.cols, self.gram
        k = len(S)
        if k == 1:
            (i,) = S
            diag = gram[i][i]
            unique = diag > 0
            return [dot3(cols[i], rhs) / (diag if unique else 1.0)], unique
        if k == 2:
            i, j = S
            g00, g01, g11 = gram[i][i], gram[i][j], gram[j][j]
            b0, b1 = dot3(cols[i], rhs), dot3(cols[j], rhs)
            det = g00 * g11 - g01 * g01
            unique = det > 1e-20 * (g00 + g11) ** 2
            inv = 1.0 / (det if unique else 1.0)
            return [(g11 * b0 - g01 * b1) * inv, (g00 * b1 - g01 * b0) * inv], unique
        i, j, q = S
        x12, x01 = self.crs[(j, q)], self.crs[(i, j)]
        x20 = tuple(-c for c in self.crs[(i, q)])
        det = dot3(cols[i], x12)
        unique = abs(det) > 1e-10 * self.norm[i] * self.norm[j] * self.norm[q]
        inv = 1.0 / (det if unique else 1.0)
        return [dot3(x12, rhs) * inv, dot3(x20, rhs) * inv, dot3(x01, rhs) * inv], unique


def _enumerate_one(request: FastRequest, scalars: dict[str, Any], tol: float):
    """:func:`_enumerate` for one attainable row: (F (n,) N, minimal sets) or None (the batched path)."""
    cols = request.columns
    n = len(cols)
    w, l, u = scalars["_w"], scalars["_l"], scalars["_u"]
    if qp_row(request, scalars, tol) is None:
        return None  # unattainable (least-residual target) or hard: the batched path
    target = request.torque
    muscles = request.muscles
    mandatory = tuple(i for i in range(n) if l[i] > tol)
    optional = [i for i in range(n) if i not in mandatory]
    tn = math.sqrt(dot3(target, target))
    tol_abs = tol * tn  # scale-aware, as allocator._certify.torque_tolerance (rounding added below)
    best_F, best_obj, sets = None, math.inf, []
    sup = _Supports(cols)
    any_l = scalars["_any_l"]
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
                rnd = 8 * (n + 3) * EPS * sum(abs(F[i]) * sup.norm[i] for i in range(n))
                ok = resid <= tol_abs + rnd and all(l[i] - tol <= F[i] <= u[i] + tol for i in S)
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
                    tgt += 100 * EPS * sum(abs(l[k]) * sup.norm[k] for k in range(n))
                ua = np.array(ur)
                ua.flags.writeable = False
                out = kernel_row(request, scalars, scalars["_l_array"], ua, tgt, tol_abs)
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
            return best_F, sets
    return None
