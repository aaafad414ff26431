"""Pseudo-inverse with null space and constraint augmentation (Kim, Imran & Yi 2020, Eqs. 6–9).

    F = B⁺ [T; α] + (I − B⁺B) ε,   B = [G; A]   (B = G and no α when nothing is augmented)

The constraint rows are kept exactly: when [G; A] F = [T; α] has no solution, A F = α still holds and
the torque is matched in least squares (the residual and status say so); when it has one, this is
exactly Eq. 9.

``A``'s rows come from ``group`` (the paper's Table 4, by muscle name), ``muscles_off`` (one row eᵢᵀ
per muscle, α = 0) and explicit ``A``/``alpha``, stacked in that order. F is returned exactly as
computed: a negative component is reported (status ``negative_tension``, the muscles named), never
clipped. ``redistribute=True`` runs the classical redistributed pseudo-inverse: switch off the most
negative muscle, solve again, until every force is ≥ −tolerance or no muscle is left.

Status precedence: ``negative_tension`` > ``unattainable`` (the augmented system cannot produce T:
residual > tolerance·(1 + ‖T‖)) > ``above_maximum`` (a force above ``upper``) > ``optimal``.
Shapes: G (N, 3, n), T (N, 3) N·mm, F (N, n) N.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._errors import OptionError
from .._groups import GROUPS, group_off_muscles
from .._bounds import UPPER_DEFAULT_DOC, upper_bounds
from .._model import EyeModel
from .._options import FORCE_LIMIT_N, PER_MUSCLE, OptionSpec, muscle_list, parse_bool, parse_choice, parse_float, per_muscle
from .._problem import AllocationProblem
from .._certify import torque_rounding, torque_tolerance
from .._sym3 import cofactors
from ._base import TOLERANCE_SPEC, FastAnswer, FastRequest, RawSolution, Strategy, torque_scale
from ._cost import FIXED_BYTES, FIXED_S, Cost, result_bytes

__all__ = ["PseudoInverse"]


def _check_consistent(A: np.ndarray, alpha: np.ndarray, off: np.ndarray, model: EyeModel) -> None:
    """Refuse constraint rows no force satisfies (A F = α with the switched-off muscles at 0): the
    least-squares answer to contradictory rows satisfies none of them (``LR = 1`` and ``LR = 0``
    gave LR = 0.5, status ``optimal``). Names the first row that contradicts the ones before it."""
    if A.shape[0] == 0:
        return
    Aon = np.where(off[None, :], 0.0, A)
    for k in range(1, A.shape[0] + 1):
        x, *_ = np.linalg.lstsq(Aon[:k], alpha[:k], rcond=None)
        resid = float(np.linalg.norm(Aon[:k] @ x - alpha[:k]))
        scale = float(np.abs(alpha[:k]).max(initial=0.0)) + float(np.abs(Aon[:k]).max(initial=0.0)) * float(np.abs(x).max(initial=0.0))
        if resid > 1e-9 * max(scale, 1e-300):
            why = " (with the muscles switched off by group/muscles_off at 0)" if off.any() else ""
            raise OptionError(
                "options.A",
                f"constraint rows are inconsistent: row {k - 1} (alpha {alpha[k - 1]:g} N) contradicts the rows "
                f"before it{why}; no force satisfies A F = alpha (least-squares residual {resid:.3g} N)")


class PseudoInverse(Strategy):
    name = "pseudo_inverse"
    description = (
        "Minimum-norm pseudo-inverse F = B⁺[T; α] + (I − B⁺B)ε with the paper's constraint augmentation "
        "(Table 4 groups, muscles switched off, or explicit A, α); negative forces are reported, not clipped."
    )
    options_spec = (
        OptionSpec("epsilon", PER_MUSCLE, 0.0,
                   "Null-space vector ε of Eq. 6/9, per muscle.", "N",
                   kind="per_muscle", ge=-FORCE_LIMIT_N, le=FORCE_LIMIT_N),
        OptionSpec("group", "string | null", None, "A Table 4 muscle group (switches its three other muscles off).",
                   choices=GROUPS, kind="choice", nullable=True),
        OptionSpec("muscles_off", "list of muscle names", [], "Muscles constrained to zero force (rows eᵢᵀ, α = 0).",
                   kind="muscles"),
        OptionSpec("A", "list of rows ({muscle: coefficient} or list in model.muscles order)", None,
                   "Extra constraint rows of Eq. 7, A F = α.", "", kind="muscle_rows", ge=-1000.0, le=1000.0,
                   nullable=True),
        OptionSpec("alpha", "list of numbers", None, "Right-hand side of A F = α, one per row of A (default zeros).",
                   "N", kind="numbers", ge=-FORCE_LIMIT_N, le=FORCE_LIMIT_N, nullable=True),
        OptionSpec("redistribute", "bool", False,
                   "Switch off the most negative muscle and solve again until all forces are ≥ −tolerance.",
                   kind="bool"),
        OptionSpec("upper", PER_MUSCLE, None,
                   f"Force above which the status is above_maximum ({UPPER_DEFAULT_DOC}).", "N",
                   kind="per_muscle", gt=0.0, le=FORCE_LIMIT_N, nullable=True),
        TOLERANCE_SPEC,
    )

    def cost(self, n_rows: int, n_muscles: int) -> Cost:
        """A closed form per row (a 3×3 or (3+k)×(3+k) solve, O(n²)); ``redistribute`` repeats it at most
        n times. Memory: the result's arrays (benchmarks/costs.py: 2 µs and 0.6 KB per row at six muscles)."""
        repeats = n_muscles if self.options.get("redistribute") is True else 1
        growth = max(1.0, (n_muscles / 6.0) ** 2)
        return Cost(FIXED_S + n_rows * 5e-6 * growth * repeats, FIXED_BYTES + 2 * result_bytes(n_rows, n_muscles))

    def resolve(self, model: EyeModel) -> dict[str, Any]:
        n = model.n_muscles
        # Group and muscles_off rows are unit rows with α = 0: they are applied by zeroing the muscle's
        # column, which is the same constraint and gives exact zeros.
        off0 = np.zeros(n, dtype=bool)
        group = self.option("group")
        if group is not None:
            parse_choice("options.group", group, GROUPS)
            for m in group_off_muscles(group):
                off0[model.index(m)] = True
        for m in muscle_list("options.muscles_off", self.option("muscles_off"), model):
            off0[model.index(m)] = True
        rows: list[np.ndarray] = []
        alphas: list[np.ndarray] = []
        A_user = self.option("A")
        alpha_user = self.option("alpha")
        if A_user is not None:
            A = _parse_A(A_user, model)
            if alpha_user is None:
                a = np.zeros(A.shape[0])
            else:
                if isinstance(alpha_user, (str, bytes)) or not isinstance(alpha_user, (Sequence, np.ndarray)):
                    raise OptionError("options.alpha", "must be a list of numbers, one per row of A")
                a = np.array([parse_float(f"options.alpha[{k}]", v) for k, v in enumerate(alpha_user)])
                if a.shape != (A.shape[0],):
                    raise OptionError("options.alpha", f"must have one value per row of A ({A.shape[0]}), got {a.size}")
            rows.append(A)
            alphas.append(a)
        elif alpha_user is not None:
            raise OptionError("options.alpha", "given without A")
        A_all = np.vstack(rows) if rows else np.zeros((0, n))
        alpha_all = np.concatenate(alphas) if alphas else np.zeros(0)
        _check_consistent(A_all, alpha_all, off0, model)
        return {
            "off": off0,
            "A": A_all,
            "alpha": alpha_all,
            "epsilon": per_muscle("options.epsilon", self.option("epsilon"), model, 0.0),
            "redistribute": parse_bool("options.redistribute", self.option("redistribute")),
            "lower": np.zeros(n),
            "upper": upper_bounds("options.upper", self.option("upper"), model, positive=True),
            "weights": np.ones(n),
        }

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        G, T = problem.G, problem.torques
        N, n = T.shape[0], problem.model.n_muscles
        A, alpha, eps = resolved["A"], resolved["alpha"], resolved["epsilon"]
        tol = self.tolerance()
        off = np.broadcast_to(resolved["off"], (N, n)).copy()
        F = _augmented_solve(G, T, A, alpha, eps, off)
        if resolved["redistribute"]:
            for _ in range(n):
                neg = (F < -tol) & ~off
                todo = neg.any(axis=1)
                if not todo.any():
                    break
                worst = np.argmin(np.where(neg, F, np.inf), axis=1)
                off[np.flatnonzero(todo), worst[todo]] = True
                idx = np.flatnonzero(todo)
                G_sub = G if problem.shared_G else G[idx]
                F[idx] = _augmented_solve(G_sub, T[idx], A, alpha, eps, off[idx])
        produced = np.einsum("Nik,Nk->Ni", np.broadcast_to(G, (N, 3, n)), F)
        res = np.linalg.norm(T - produced, axis=1)
        status = np.full(N, "optimal", dtype=object)
        status[(F > resolved["upper"][None, :] + tol).any(axis=1)] = "above_maximum"
        status[res > torque_tolerance(torque_scale(T), tol, torque_rounding(G, F))] = "unattainable"
        status[(F < -tol).any(axis=1)] = "negative_tension"
        constraint_res = np.abs(F @ A.T - alpha[None, :]).max(axis=1) if A.shape[0] else np.zeros(N)
        return RawSolution(
            forces=F,
            status=status,
            backend=np.full(N, "numpy_pinv", dtype=object),
            certificate=np.full(N, np.nan),
            switched_off=(off & ~resolved["off"]) if resolved["redistribute"] else None,
            extra={"constraint_residual": constraint_res},
        )

    def fast_scalars(self, resolved: dict[str, Any]) -> dict[str, Any]:
        out = super().fast_scalars(resolved)
        out["_on"] = [not x for x in resolved["off"]]
        out["_eps"] = [float(x) for x in resolved["epsilon"]]
        return out

    def fast_path(self, request: FastRequest, scalars: dict[str, Any]) -> FastAnswer | None:
        """Without constraint rows and redistribution: F = G⁺T + (I − G⁺G)ε with G⁺ = Gᵀ(GGᵀ)⁻¹ in
        closed form (switched-off muscles: their columns zeroed, exact zeros). Declined: constraint
        rows, ``redistribute``, an ill-conditioned GGᵀ (the batched path's SVD then)."""
        if scalars["A"].shape[0] or scalars["redistribute"]:
            return None
        F = _pinv_forces(request, scalars)
        if F is None:
            return None
        status = _status_one(request, F, scalars)
        return FastAnswer(F, status, "numpy_pinv", extra={"constraint_residual": 0.0})


def _gram_inverse(cols, on):
    """(cofactors, det) of S = G_on G_onᵀ for one row, or None when S is far from well-conditioned."""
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
    """G_on⁺ t = G_onᵀ (G_on G_onᵀ)⁻¹ t for one row, switched-off columns exactly zero."""
    (c00, c01, c02, c11, c12, c22), det = inv
    yx = (c00 * tx + c01 * ty + c02 * tz) / det
    yy = (c01 * tx + c11 * ty + c12 * tz) / det
    yz = (c02 * tx + c12 * ty + c22 * tz) / det
    return [(x * yx + y * yy + z * yz) if o else 0.0 for (x, y, z), o in zip(cols, on)]


def _pinv_forces(request: FastRequest, scalars: dict[str, Any]) -> list[float] | None:
    """Eq. 6 for one row (no constraint rows): F (n,) N, or None (ill-conditioned GGᵀ)."""
    on = scalars["_on"]
    cols = request.columns
    n = len(cols)
    inv = _gram_inverse(cols, on)
    if inv is None:
        return None
    F = _pinv_apply(cols, on, inv, *request.torque)
    eps = scalars["_eps"]
    if any(eps):
        e_on = [eps[k] if on[k] else 0.0 for k in range(n)]
        ge = [sum(cols[k][a] * e_on[k] for k in range(n)) for a in range(3)]
        back = _pinv_apply(cols, on, inv, *ge)
        F = [(F[k] + e_on[k] - back[k]) if on[k] else 0.0 for k in range(n)]
    return F


def _status_one(request: FastRequest, F: list[float], scalars: dict[str, Any]) -> str:
    """The status rule of :meth:`PseudoInverse.solve` for one row (same precedence)."""
    tol = scalars["_tol"]
    T = request.torque
    px = py = pz = 0.0
    for x, y, z, f in zip(request.gx, request.gy, request.gz, F):  # G F in the diagnostics' order
        px += x * f
        py += y * f
        pz += z * f
    resid = math.sqrt((T[0] - px) ** 2 + (T[1] - py) ** 2 + (T[2] - pz) ** 2)
    scale = 1.0 + math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    if any(f < -tol for f in F):
        return "negative_tension"
    if resid > tol * scale:
        return "unattainable"
    if any(f > hi + tol for f, hi in zip(F, scalars["_u"])):
        return "above_maximum"
    return "optimal"


def _augmented_solve(
    G: np.ndarray, T: np.ndarray, A: np.ndarray, alpha: np.ndarray, eps: np.ndarray, off: np.ndarray
) -> np.ndarray:
    """Eq. 9 with the constraint rows kept exactly, per row (shapes: G (N|1, 3, n), T (N, 3)).

    With Aₘ = A restricted to the muscles that are on (switched-off columns zeroed), P_A = I − Aₘ⁺Aₘ:

        F = Aₘ⁺α + (G P_A)⁺ (T − G Aₘ⁺α) + (P_A − (G P_A)⁺ G P_A)(ε ⊙ on)

    When [G; A] has a solution this is exactly B⁺[T; α] + (I − B⁺B)ε (the minimum-norm solution, and
    the projector onto null(G) ∩ null(A)); when it has none, the constraints (the muscle group) hold
    and the torque is matched in least squares, where B⁺ would trade the two against each other.
    Switched-off muscles get exactly zero: their columns are zeroed and the minimum norm keeps them 0.

    With one G for all rows the matrices depend only on the switched-off pattern, so they are
    computed once per distinct pattern (at most 2ⁿ, usually one or a few) and gathered.
    """
    N, n = off.shape
    if G.shape[0] == 1 and off.any():
        codes = np.packbits(off, axis=1, bitorder="little")
        uniq, first, inv = np.unique(codes, axis=0, return_index=True, return_inverse=True)
        inv = inv.reshape(-1)
        if uniq.shape[0] < N:
            parts = _augmented_matrices(G, A, alpha, eps, off[first])
            return _apply(G, T, off, *(None if p is None else p[inv] for p in parts))
    return _apply(G, T, off, *_augmented_matrices(G, A, alpha, eps, off))


def _augmented_matrices(G, A, alpha, eps, off):
    """(F0 (M, n), (G P_A)⁺ (M, n, 3), null-space term (M, n) or None) for M = len(off) patterns,
    or M = 1 when nothing is switched off (G (N|1, 3, n) with N = M or 1)."""
    M, n = off.shape
    h = A.shape[0]
    on = ~off
    if off.any():
        Gm = np.broadcast_to(G, (M, 3, n)) * on[:, None, :]
        Am = A[None] * on[:, None, :]
    else:
        Gm, Am = G, np.broadcast_to(A, (1, h, n))
    K = Gm.shape[0]
    eye = np.eye(n)[None]
    if h:
        Ap = np.linalg.pinv(Am)  # (K, n, h)
        PA = eye - Ap @ Am
        F0 = np.einsum("Mkh,h->Mk", Ap, alpha)
    else:
        PA = None
        F0 = np.zeros((K, n))
    GP = Gm if PA is None else Gm @ PA
    GPp = _pinv_rows(GP)  # (K, n, 3)
    Gm_F0 = np.einsum("Mik,Mk->Mi", np.broadcast_to(Gm, (K, 3, n)), F0)
    null = None
    if np.any(eps):
        P = (np.broadcast_to(eye, (K, n, n)) if PA is None else PA) - GPp @ GP
        E = eps[None, :] * on  # (M, n): ε with switched-off muscles zeroed, per pattern
        # One projector for every row (K = 1) when nothing is switched off and G is shared.
        null = np.einsum("kj,Mj->Mk", P[0], E) if K == 1 else np.einsum("Mkj,Mj->Mk", P, E)
    return F0, GPp, Gm_F0, null


def _apply(G, T, off, F0, GPp, Gm_F0, null):
    N, n = off.shape
    rhs = T - np.broadcast_to(Gm_F0, (N, 3))
    F = np.broadcast_to(F0, (N, n)) + np.einsum("Nki,Ni->Nk", np.broadcast_to(GPp, (N, n, 3)), rhs)
    if null is not None:
        F = F + null
    # The SVD inside pinv leaves ~1e-16 on zeroed columns; a switched-off muscle is exactly zero.
    return np.where(off, 0.0, F)


def _pinv_rows(X: np.ndarray) -> np.ndarray:
    """Pseudo-inverses of (K, 3, n) matrices. For many rows the well-conditioned ones (cond(XXᵀ)
    ≲ 3e3, so the normal equations lose at most ~1e-13 relative) use X⁺ = Xᵀ(XXᵀ)⁻¹ with a
    closed-form 3×3 inverse; the rest (rank-deficient, ill-conditioned) use the SVD (``np.linalg.pinv``)."""
    K = X.shape[0]
    if K < 64:
        return np.linalg.pinv(X)
    S = np.einsum("Kik,Kjk->Kij", X, X)
    a, b, c, d, e, f = S[:, 0, 0], S[:, 0, 1], S[:, 0, 2], S[:, 1, 1], S[:, 1, 2], S[:, 2, 2]
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    tr = a + d + f
    good = det > 1e-3 * np.maximum(tr / 3.0, 1e-300) ** 3
    inv = np.stack([np.stack([c00, c01, c02], -1), np.stack([c01, c11, c12], -1), np.stack([c02, c12, c22], -1)], -2)
    inv /= np.where(good, det, 1.0)[:, None, None]
    out = np.einsum("Kik,Kij->Kkj", X, inv)
    if not good.all():
        bad = np.flatnonzero(~good)
        out[bad] = np.linalg.pinv(X[bad])
    return out


def _parse_A(value: Any, model: EyeModel) -> np.ndarray:
    n = model.n_muscles
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) or len(value) == 0:
        raise OptionError("options.A", f"must be a non-empty list of rows, each {{muscle: coefficient}} or {n} numbers")
    out = np.zeros((len(value), n))
    for k, row in enumerate(value):
        field = f"options.A[{k}]"
        if isinstance(row, Mapping):
            if not row:
                raise OptionError(field, "is an empty row")
            for m, v in row.items():
                out[k, model.index(m, f"{field}.{m}")] = parse_float(f"{field}.{m}", v)
        elif isinstance(row, (Sequence, np.ndarray)) and not isinstance(row, (str, bytes)):
            if len(row) != n:
                raise OptionError(field, f"must have {n} coefficients (model.muscles order: {', '.join(model.muscles)}), got {len(row)}")
            out[k] = [parse_float(f"{field}[{j}]", v) for j, v in enumerate(row)]
        else:
            raise OptionError(field, "must be a {muscle: coefficient} mapping or a list of numbers")
    if len(out) > n:
        raise OptionError("options.A", f"has {len(out)} rows; at most {n} (one per muscle) make sense")
    return out
