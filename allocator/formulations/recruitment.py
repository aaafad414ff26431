"""Muscle-recruitment criteria (static optimisation) as one strategy.

Per request, with G (3, n) the λ-scaled moment matrix (mm), T the torque (N·mm, head frame) and
F the activation forces (LR-equivalent N, as every strategy):

    minimise φ(a)   subject to   G F = T,   lower ≤ a ≤ upper,   a = c ⊙ F

* ``normalise="max_force"`` (default): cᵢ = λᵢ / F_maxᵢ (1/N, from the model's ``lambda`` and
  ``max_force_N``), so aᵢ = λᵢFᵢ / F_maxᵢ is the activation 0…1 of muscle i (tension over its own
  maximum force); ``"none"``: c = 1, aᵢ = Fᵢ (N).
* ``criterion="polynomial"``: φ = Σ wᵢ aᵢᵖ, 1 < p ≤ 10 (OpenSim Static Optimization; p = 3 after
  Crowninshield & Brand 1981, AnyBody's default);
  ``"min_max"``: φ = maxᵢ wᵢaᵢ (Rasmussen, Damsgaard & Voigt 2001: maximal endurance), ties broken
  by the least Σ aᵢ² among the min–max solutions; ``"linear"``: φ = Σ wᵢaᵢ (CASPR's 1-norm tension
  distribution), ties broken the same way.

With ``criterion="polynomial", p=2`` this is ``nonnegative_qp`` with weights wᵢcᵢ² and force bounds
lower/c … upper/c. An unattainable torque is a result: the least weighted torque error
Σ aₖ(G F − T)ₖ² (``axis_weights``) first, then the criterion among those forces; status
``unattainable``.

Backends: ``exact`` (default) — batched exact paths, every row certified by its optimality
conditions: the polynomial criterion by Newton's method on its smooth 3-D dual
(:mod:`._recruitment_poly`; p = 2 by the bounded-QP engine, :mod:`._qp_engine`, which it is), ``linear``/``min_max`` by vertex enumeration over the muscles
(:mod:`._recruitment_lp`); unattainable rows by the QP engine's exact lexicographic phase 1 when
its least-residual face fixes the forces uniquely (then every criterion agrees). Rows none of this
certifies are re-solved by the cvxpy reference (:mod:`._recruitment_reference`) and counted in
``n_reference``. ``cvxpy``: the reference for every row. (``exact`` was called ``active_set``
before that name was given one meaning, ``nonnegative_qp``'s ``dual_newton``; here it is refused
with the valid choices.)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._errors import OptionError, UnknownBackendError
from .._model import EyeModel
from .._options import PER_MUSCLE, WEIGHT_MAX, WEIGHT_MIN, OptionSpec, axis_vector, parse_choice, parse_float, per_muscle
from .._problem import AllocationProblem
from ._base import TOLERANCE_SPEC, RawSolution, Strategy
from ._qp_engine import solve_exact
from ._qp_problem import BoundedQP, Tolerances
from ._cost import FIXED_BYTES, FIXED_S, Cost
from ._recruitment_highs import ENUMERATE_MAX, highs_rows
from ._recruitment_lp import lp_candidates, lp_rows
from ._recruitment_poly import polynomial_kkt, polynomial_kkt_with, polynomial_rows, primal_polish
from ._recruitment_reference import cvxpy_available, reference_row

__all__ = ["Recruitment", "CRITERIA", "NORMALISATIONS", "BACKENDS"]

CRITERIA = ("polynomial", "min_max", "linear")
NORMALISATIONS = ("max_force", "none")
BACKENDS = ("exact", "cvxpy")
P_MIN, P_MAX = 1.0, 10.0
#: Upper bound on the activation per unit of torque (:func:`torque_units`) while solving a row in
#: those units; a row that reaches it is solved again without it (see :func:`solve_recruitment`).
UNIT_CAP = 1e3
#: Relative optimality-condition violation up to which a row is certified.
CERTIFY_TOL = 1e-7
#: Rows per chunk (the LP enumeration holds every candidate of a chunk in memory).
_CHUNK = {"polynomial": 8192, "linear": 2048, "min_max": 1024}
#: At most this many rows per chunk get the per-row primal polish (the rest go to the reference).
_MAX_POLISH = 256
#: Cost constants (:meth:`Recruitment.cost`; benchmarks/costs.py, under load, rounded up), s: the polynomial
#: criterion per row and unit of p at six muscles; one cvxpy reference row; the LP criteria's dual-driven
#: candidates per row and basis/pair; the enumeration's overhead per basis/pair and per candidate and row.
POLY_ROW_S = 4e-4
REFERENCE_ROW_S = 1e-2
LP_FAST_S = 1.2e-5
LP_GROUP_S = 1e-3
LP_CANDIDATE_S = 2e-6
#: One HiGHS LP and its tie-break per row (more than six muscles), s. Measured (issue 21 audit, 2-core
#: machine at load average 8): 3.1–3.5 ms CPU and 9–11 ms wall per row for 7, 12 and 16 muscles on
#: benchmarks.recruitment's attainable rows, 5.5 ms CPU with half the rows unattainable (two LPs);
#: priced at 3× the worst wall time. The former 0.3 s came from the benchmark's timing under
#: tracemalloc, which slows the Python around the LPs by tens of times.
HIGHS_ROW_S = 0.03

OPTIONS = (
    OptionSpec("criterion", "string", "polynomial",
          "Recruitment criterion: polynomial Σ wᵢaᵢᵖ; min_max maxᵢ wᵢaᵢ (then least Σ aᵢ²); "
          "linear Σ wᵢaᵢ (then least Σ aᵢ²).", choices=CRITERIA, kind="choice"),
    OptionSpec("p", "number", 3.0, "Exponent of the polynomial criterion, 1 < p ≤ 10 (ignored by the others).",
          kind="number", gt=P_MIN, le=P_MAX),
    OptionSpec("normalise", "string", "max_force",
          "max_force: aᵢ = λᵢFᵢ/F_maxᵢ, the activation 0…1 from the model's λ and maximum forces; "
          "none: aᵢ = Fᵢ (N).", choices=NORMALISATIONS, kind="choice"),
    OptionSpec("weights", PER_MUSCLE, 1.0, "Criterion weights wᵢ per muscle (relative).", "dimensionless",
          kind="per_muscle", ge=WEIGHT_MIN, le=WEIGHT_MAX),
    OptionSpec("lower", PER_MUSCLE, 0.0,
          "Lower bound per muscle on aᵢ (≥ 0): activation when normalised, N when normalise=none.",
          "activation (N when normalise=none)", kind="per_muscle", ge=0.0),
    OptionSpec("upper", PER_MUSCLE, None,
          "Upper bound per muscle on aᵢ (≥ lower). Default: each muscle's own maximum — activation 1 "
          "when normalised, F_maxᵢ/λᵢ N (LR-equivalent) when normalise=none.",
          "activation (N when normalise=none)", kind="per_muscle", ge=0.0, nullable=True),
    OptionSpec("axis_weights", "number | {x, y, z} | [x, y, z]", 1.0,
          "Weights aₖ of the torque error Σ aₖ(GF − T)ₖ² minimised first when T is unattainable (> 0).",
          "1/(N·mm)²", kind="axes", gt=0.0),
    OptionSpec("backend", "string", "exact",
          "exact: batched exact paths with certification (reference fallback); cvxpy: the cvxpy + "
          "Clarabel reference for every row.", choices=BACKENDS, kind="choice"),
    TOLERANCE_SPEC,
)


class Recruitment(Strategy):
    name = "recruitment"
    description = (
        "Muscle-recruitment criteria of static optimisation: polynomial Σ wᵢaᵢᵖ (default p = 3), "
        "min_max maxᵢ wᵢaᵢ or linear Σ wᵢaᵢ (ties: least Σ aᵢ²), over activations aᵢ = λᵢFᵢ/F_maxᵢ; "
        "unattainable torques get the least torque error first (status 'unattainable')."
    )
    options_spec = OPTIONS

    def resolve(self, model: EyeModel) -> dict[str, Any]:
        criterion = parse_choice("options.criterion", self.option("criterion"), CRITERIA)
        p = parse_float("options.p", self.option("p"))
        if not (P_MIN < p <= P_MAX):
            raise OptionError("options.p", f"must be > {P_MIN:g} and ≤ {P_MAX:g}, got {p:g}")
        normalise = parse_choice("options.normalise", self.option("normalise"), NORMALISATIONS)
        backend = self.option("backend")
        if backend not in BACKENDS:
            raise UnknownBackendError("options.backend", f"unknown backend {backend!r}", choices=self.available_backends())
        if backend not in self.available_backends():
            raise UnknownBackendError("options.backend", f"backend {backend!r} is not installed", choices=self.available_backends())
        # c (1/N): a = c F. Default upper bound: every muscle's own maximum (a = 1 when normalised).
        c = np.asarray(model.lam, dtype=float) / np.asarray(model.max_force, dtype=float)
        if normalise == "none":
            c = np.ones(model.n_muscles)
        own_max = np.asarray(model.max_force, dtype=float) / np.asarray(model.lam, dtype=float) * c
        nonneg = lambda f, v: parse_float(f, v, minimum=0.0)  # noqa: E731
        pos = lambda f, v: parse_float(f, v, minimum=0.0, strict=True)  # noqa: E731
        lower = per_muscle("options.lower", self.option("lower"), model, 0.0, nonneg)
        upper_opt = self.option("upper")
        upper = own_max.copy() if upper_opt is None else per_muscle("options.upper", upper_opt, model, np.nan, nonneg)
        upper = np.where(np.isnan(upper), own_max, upper)  # muscles a mapping leaves out: their own maximum
        bad = np.flatnonzero(lower > upper)
        if bad.size:
            m = model.muscles[bad[0]]
            raise OptionError(f"options.lower.{m}", f"lower bound {lower[bad[0]]:g} exceeds upper bound {upper[bad[0]]:g}")
        weights = per_muscle("options.weights", self.option("weights"), model, 1.0, pos)
        return {
            "criterion": criterion,
            "p": p,
            "normalise": normalise,
            "c": c,
            "a_lower": lower,
            "a_upper": upper,
            "criterion_weights": weights,
            # In force units, for the shared diagnostics (bounds, objective Σ wF² of the p = 2 case).
            "lower": lower / c,
            "upper": upper / c,
            "weights": weights * c * c,
            "axis_weights": axis_vector("options.axis_weights", self.option("axis_weights")),
            "backend": backend,
        }

    @classmethod
    def installed_backends(cls) -> tuple[str, ...]:
        return cls.available_backends()

    @staticmethod
    def available_backends() -> tuple[str, ...]:
        return BACKENDS if cvxpy_available() else ("exact",)

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        return solve_recruitment(problem.G, problem.torques, resolved, self.tolerance())

    def cost(self, n_rows: int, n_muscles: int) -> Cost:
        """The price of today's algorithms, worst case (every row left to the slowest path):

        * polynomial: Newton on the 3-D dual per row, a cvxpy reference solve for the rows it leaves
          open (more of them at large p and tiny torques): 0.4 ms × p per row at six muscles, × (n/6)²;
        * linear / min_max up to ``ENUMERATE_MAX`` muscles: the dual-driven candidates, then the full
          vertex enumeration of :mod:`._recruitment_lp` for the rows they leave open (unattainable
          torques): C(n, 3)·2ⁿ⁻³ or C(n, 2)·(3ⁿ⁻² − 2ⁿ⁻²) candidates per row, every one kept until the
          tie-break (``lp_candidates``): 2 µs and (n + 3) floats per candidate and row, per chunk of rows;
        * linear / min_max beyond ``ENUMERATE_MAX`` muscles: HiGHS per row plus the daqp tie-break
          (:mod:`._recruitment_highs`), 3–6 ms CPU per row measured under load for 7–16 muscles,
          priced at ``HIGHS_ROW_S``; under 1 MB;
        * backend cvxpy: one reference solve per row (10 ms at six muscles).

        Constants from benchmarks/costs.py (measured under load, rounded up)."""
        n = n_muscles
        growth = max(1.0, (n / 6.0) ** 2)
        opts = self.options
        work = FIXED_BYTES + n_rows * (2000 + 120 * n * n)
        if opts.get("backend", "exact") == "cvxpy":
            return Cost(FIXED_S + n_rows * REFERENCE_ROW_S * growth, work)
        criterion = opts.get("criterion", "polynomial")
        if criterion not in _CHUNK or criterion == "polynomial":
            p = opts.get("p", 3.0)
            p = float(p) if isinstance(p, (int, float)) and P_MIN < p <= P_MAX else P_MAX
            return Cost(FIXED_S + n_rows * POLY_ROW_S * p * growth, work)
        if n > ENUMERATE_MAX:
            return Cost(FIXED_S + n_rows * HIGHS_ROW_S, work + (1 << 20))
        groups, cand = lp_candidates(criterion, n)
        chunk = max(1, min(n_rows, _CHUNK[criterion]))
        chunks = -(-n_rows // chunk)
        cpu = FIXED_S + n_rows * LP_FAST_S * groups + chunks * (groups * LP_GROUP_S + cand * chunk * LP_CANDIDATE_S)
        peak = work + int(cand * (n + 3) * chunk * 8 * 1.5)
        return Cost(cpu, peak)


def _filled(N: int, value: str) -> np.ndarray:
    out = np.empty(N, dtype=object)
    out.fill(value)
    return out


def torque_units(T: np.ndarray) -> np.ndarray:
    """(N,) the unit s (N·mm) each row is solved in: the power of two at or below ‖T‖ when
    0 < ‖T‖ < 1, else 1. Every criterion is homogeneous — with a = s a', T = s T', l = s l',
    u = s u', the problem in a' is the same problem and φ(s a') = sᵖ φ(a') (p = 1 for linear and
    min_max) has the same minimisers — so solving in units of s is exact (a power of two scales
    without rounding), and the solvers' absolute floors (1e-14, the references' 1e-11) cannot
    decide a row of 1e-9 N·mm: before this, such rows came back all-zero or 10⁴× off, ``optimal``."""
    nT = np.linalg.norm(T, axis=1)
    small = (nT > 0) & (nT < 1.0)
    s = np.ones_like(nT)
    s[small] = np.exp2(np.floor(np.log2(nT[small])))
    return s


def solve_recruitment(G: np.ndarray, T: np.ndarray, r: dict[str, Any], tol: float) -> RawSolution:
    """All rows: G (N|1, 3, n) mm, T (N, 3) N·mm. Returns forces F = a / c (N).

    Rows are solved in units of :func:`torque_units` (grouped by unit; one group for torques of
    1 N·mm or more), then scaled back: the answer to a torque is its direction's answer at unit
    scale, whatever its magnitude."""
    N, n = T.shape[0], G.shape[2]
    crit, p, c = r["criterion"], r["p"], r["c"]
    H = G / c[None, None, :]  # activation units: H a = G F
    A = np.full((N, n), np.nan)
    cert = np.full(N, np.nan)
    status = _filled(N, "optimal")
    labels = _filled(N, f"exact:{crit}")
    n_ref = 0
    s = torque_units(T)
    for unit in np.unique(s):
        rows = np.flatnonzero(s == unit)
        Hr = H if H.shape[0] == 1 else H[rows]
        Ar, cr, sr, lr, nr = _solve_rows(Hr, T[rows] / unit, r, tol, unit, cap=UNIT_CAP)
        # A row that reaches the cap (an activation of UNIT_CAP per unit of torque: no eye model
        # needs that) is solved again without it; below it, the cap is inactive and the answer exact.
        capped = np.flatnonzero(np.any(Ar >= UNIT_CAP * (1.0 - 1e-9), axis=1))
        if capped.size and np.any(r["a_upper"] / unit > UNIT_CAP):
            Hc = Hr if Hr.shape[0] == 1 else Hr[capped]
            Ar[capped], cr[capped], sr[capped], lr[capped], nc = _solve_rows(Hc, T[rows[capped]] / unit, r, tol, unit)
            nr += nc
        A[rows], cert[rows], status[rows], labels[rows] = Ar * unit, cr, sr, lr
        n_ref += nr
    F = A / c[None, :]
    value = _criterion_value(crit, p, A, r["criterion_weights"])
    return RawSolution(forces=F, status=status, backend=labels, certificate=cert, n_reference=n_ref,
                       extra={"activation": A, "criterion_value": value, "criterion": crit})


def _solve_rows(H: np.ndarray, T: np.ndarray, r: dict[str, Any], tol: float, unit: float, cap: float = np.inf):
    """Rows in units of ``unit`` (H (N|1, 3, n), T (N, 3) already divided by it; the bounds are
    divided here, the upper ones capped at ``cap`` — the solvers' own tolerances are relative to
    the box, which a unit of 1e-9 N·mm would make 1e9 wide). Returns (a (N, n) in those units,
    certificate, status, backend, n_reference)."""
    N, n = T.shape[0], H.shape[2]
    crit, p = r["criterion"], r["p"]
    w, axw = r["criterion_weights"], r["axis_weights"]
    l, u = r["a_lower"] / unit, np.minimum(r["a_upper"] / unit, np.maximum(cap, r["a_lower"] / unit))
    scale = 1.0 + np.linalg.norm(T, axis=1)
    tol_abs = tol * scale
    A = np.full((N, n), np.nan)
    cert = np.full(N, np.nan)
    status = _filled(N, "optimal")
    labels = _filled(N, f"exact:{crit}" + ("+highs" if crit != "polynomial" and n > ENUMERATE_MAX else ""))
    open_rows = np.ones(N, dtype=bool)
    polished: list[int] = []
    if r["backend"] == "exact":
        solved = _batched(crit, p, H, T, w, l, u, tol, tol_abs, A, cert, polished)
        labels[polished] = "exact:polynomial+primal_newton"
        open_rows = ~solved
        rows = np.flatnonzero(open_rows)
        if rows.size:
            done = _unattainable(H, T, rows, w, l, u, axw, tol, tol_abs, A, cert)
            status[done] = "unattainable"
            labels[done] = "exact:lexicographic"
            open_rows[done] = False
    # Rows finished one at a time (the primal polish) count with the reference rows.
    n_ref = int(open_rows.sum()) + len(polished)
    for i in np.flatnonzero(open_rows):
        Hi = H[0] if H.shape[0] == 1 else H[i]
        x, att, how = reference_row(crit, p, Hi, T[i], w, l, u, axw, float(tol_abs[i]))
        labels[i] = how if r["backend"] == "exact" else how.replace("reference:", "")
        if x is None:
            status[i] = "solver_error"
            A[i] = np.clip(np.nan_to_num(A[i]), l, u)
            continue
        A[i] = x
        cert[i] = _row_certificate(crit, p, Hi, T[i], x, w, l, u, axw, att, tol)
        if crit == "polynomial" and att and cert[i] > CERTIFY_TOL:
            # An interior-point answer is accurate to its own tolerance only (activations of 1e-8
            # that should be 0): Newton on the KKT equations of its support finishes the job.
            ap = primal_polish(Hi, T[i], x, w, l, u, p)
            if ap is not None:
                c2 = _row_certificate(crit, p, Hi, T[i], ap, w, l, u, axw, att, tol)
                if c2 < cert[i]:
                    A[i], cert[i] = ap, c2
                    labels[i] = labels[i] + "+newton"
        status[i] = ("optimal" if att else "unattainable") if cert[i] <= CERTIFY_TOL * 100 else "solver_error"
    return A, cert, status, labels, n_ref


def _criterion_value(crit: str, p: float, A: np.ndarray, w: np.ndarray) -> np.ndarray:
    if crit == "polynomial":
        return np.sum(w * np.power(np.maximum(A, 0.0), p), axis=1)
    if crit == "linear":
        return A @ w
    return np.max(w * A, axis=1)


def _batched(crit, p, H, T, w, l, u, tol, tol_abs, A, cert, polished: list) -> np.ndarray:
    """The batched exact path on every row; fills A, cert for certified rows, returns that mask
    (``polished`` collects the rows finished by the per-row primal polish)."""
    N, n = T.shape[0], H.shape[2]
    shared = H.shape[0] == 1
    ok = np.zeros(N, dtype=bool)
    step = _CHUNK[crit]
    for s in range(0, N, step):
        e = min(N, s + step)
        Tc = np.ascontiguousarray(T[s:e].T)
        Hc = H[0] if shared else np.ascontiguousarray(np.transpose(H[s:e], (1, 2, 0)))
        if crit == "polynomial" and p == 2.0:
            # p = 2 is the bounded QP (½ Σ (2wᵢ) aᵢ² = Σ wᵢ aᵢ²): the one engine answers its attainable
            # rows (its certificate is the torque term; the KKT conditions hold by construction).
            sub = BoundedQP(H if shared else H[s:e], T[s:e], 2.0 * w, l, u, np.ones(3), Tolerances.from_strategy(tol))
            eng = solve_exact(sub)
            good = eng.solved & eng.attainable
            a = eng.forces
            cert[s:e][good] = eng.certificate[good]
        elif crit == "polynomial":
            # Newton aims at tol·‖T‖ (scale-free) and accepts tol·(1 + ‖T‖) at its iteration limit.
            target = tol * np.linalg.norm(T[s:e], axis=1) + 1e-14 * (1.0 + np.linalg.norm(T[s:e], axis=1))
            a, _res, conv, _out, nu = polynomial_rows(Hc, Tc, w, l, u, p, target, tol_abs[s:e])
            good = conv
            if good.any():
                g = np.flatnonzero(good)
                kc = polynomial_kkt_with(Hc if shared else Hc[:, :, g], Tc[:, g], a[:, g], nu[:, g], w, l, u, p,
                                         tol=max(tol, 1e-9))
                good[g] = kc <= CERTIFY_TOL
                cert[s + g] = kc
            a = a.T
            # Rare rows Newton left open (large p, an activation near 0 where the dual is steep) and
            # did not prove unattainable: Newton on the KKT equations of the iterate's support.
            for j in np.flatnonzero(~good & ~_out)[:_MAX_POLISH]:
                Hj = H[0] if shared else H[s + j]
                ap = primal_polish(Hj, T[s + j], a[j], w, l, u, p)
                if ap is None:
                    continue
                kc = float(polynomial_kkt(Hj[None], T[s + j][None], ap[None], w, l, u, p, tol=max(tol, 1e-9))[0])
                if kc <= CERTIFY_TOL:
                    a[j], good[j], cert[s + j] = ap, True, kc
                    polished.append(s + j)
        elif n > ENUMERATE_MAX:
            # Polynomial in the muscle count: HiGHS per row, certified by LP duality.
            Hh = H if shared else H[s:e]
            a, val, cr, good = highs_rows(crit, Hh, T[s:e], w, l, u, tol_abs[s:e])
            good &= cr <= CERTIFY_TOL
            cert[s:e][good] = cr[good]
        else:
            a, val, cr, amb = lp_rows(crit, Hc, Tc, w, l, u)
            a = a.T
            good = np.isfinite(val) & ~amb & (cr <= CERTIFY_TOL)
            if good.any():
                g = np.flatnonzero(good)
                a[g] = np.clip(a[g], l, u)  # rounding of the exact vertex solve only (ftol 1e-10)
                Hg = H if shared else H[s:e][g]
                res = np.linalg.norm(np.einsum("Nik,Nk->Ni", np.broadcast_to(Hg, (g.size,) + H.shape[1:]), a[g]) - T[s:e][g], axis=1)
                good[g] = res <= tol_abs[s:e][g]
                cert[s + g] = np.maximum(cr[g], res / (1.0 + np.linalg.norm(T[s:e][g], axis=1)))
        A[s:e][good] = a[good]
        ok[s:e] = good
    cert[~ok] = np.nan
    return ok


def _unattainable(H, T, rows, w, l, u, axw, tol, tol_abs, A, cert) -> np.ndarray:
    """Rows the batched path left open: the QP engine's exact lexicographic phase 1 (through
    ``solve_exact``: forces, attainable, solved). A row it proves unattainable whose least-residual
    face leaves at most two undetermined muscles with independent columns has one least-residual
    force vector, the answer for every criterion. Returns the rows accepted (indices)."""
    Hr = H if H.shape[0] == 1 else H[rows]
    eng = solve_exact(BoundedQP(Hr, T[rows], np.ones(w.size), l, u, axw, Tolerances.from_strategy(tol)))
    cand = np.flatnonzero(eng.solved & ~eng.attainable)
    if cand.size == 0:
        return rows[:0]
    X = eng.forces[cand]
    Hc = np.broadcast_to(Hr, (rows.size,) + Hr.shape[1:])[cand]
    Tc = T[rows[cand]]
    d = axw * (np.einsum("Nik,Nk->Ni", Hc, X) - Tc)
    g = np.einsum("Nik,Ni->Nk", Hc, d)
    gscale = np.linalg.norm(Hc, axis=1) * np.linalg.norm(d, axis=1)[:, None]
    span = u - l
    inside = (X > l + 1e-9 * (1 + np.minimum(span, 1.0))) & (X < u - 1e-9 * (1 + np.minimum(span, 1.0)))
    und = (span > 0) & ((np.abs(g) <= 1e-9 * np.maximum(gscale, 1e-300)) | inside)
    k = und.sum(axis=1)
    # At most two undetermined columns, independent: the Gram determinant test.
    HR = np.where(und[:, None, :], Hc, 0.0)
    gram = np.einsum("Nai,Naj->Nij", HR, HR)
    ev = np.linalg.eigvalsh(gram)  # ascending; the k largest must be clearly nonzero
    top = np.maximum(ev[:, -1], 1e-300)
    kth = np.take_along_axis(ev, np.clip(ev.shape[1] - k, 0, ev.shape[1] - 1)[:, None], axis=1)[:, 0]
    unique = (k <= 2) & ((k == 0) | (kth > 1e-12 * top))
    # Phase-1 optimality: gᵢ = 0 on undetermined muscles, ≥ 0 at lower, ≤ 0 at upper.
    at_l = ~und & (np.abs(X - l) <= np.abs(X - u)) & (span > 0)
    at_u = ~und & ~at_l & (span > 0)
    gs = 1.0 + np.max(np.linalg.norm(Hc, axis=1), axis=1) * np.linalg.norm(d, axis=1)
    v = np.maximum.reduce([np.max(np.where(und, np.abs(g), 0.0), axis=1), np.max(np.where(at_l, -g, 0.0), axis=1),
                           np.max(np.where(at_u, g, 0.0), axis=1)]) / gs
    box = np.max(np.maximum(l - X, 0) + np.maximum(X - u, 0), axis=1) / (1.0 + min(float(np.max(u)), 1.0))
    good = unique & (v <= CERTIFY_TOL) & (box <= CERTIFY_TOL)
    acc = rows[cand[good]]
    A[acc] = X[good]
    cert[acc] = np.maximum(v[good], box[good])
    return acc


def _row_certificate(crit, p, H, T, x, w, l, u, axw, attainable, tol) -> float:
    """Certificate of a reference row: KKT (polynomial), primal feasibility and torque (others;
    their optimality rests on the solver's own certificate), or phase-1 conditions (unattainable)."""
    resid = float(np.linalg.norm(H @ x - T)) / (1.0 + float(np.linalg.norm(T)))
    box = float(np.max(np.maximum(l - x, 0) + np.maximum(x - u, 0))) / (1.0 + float(np.max(u)))
    if not attainable:
        d = axw * (H @ x - T)
        g = H.T @ d
        gs = 1.0 + float(np.linalg.norm(H, axis=0).max() * np.linalg.norm(d))
        span = u - l
        at_l = (x - l <= 1e-9 * (1 + np.minimum(span, 1.0))) & (span > 0)
        at_u = (u - x <= 1e-9 * (1 + np.minimum(span, 1.0))) & ~at_l & (span > 0)
        free = ~at_l & ~at_u & (span > 0)
        v = max(float(np.max(np.abs(g[free]), initial=0.0)), float(np.max(-g[at_l], initial=0.0)),
                float(np.max(g[at_u], initial=0.0))) / gs
        return max(v, box)
    if crit == "polynomial":
        return float(polynomial_kkt(H[None], T[None], x[None], w, l, u, p, tol=max(tol, 1e-9))[0])
    return max(resid, box)
