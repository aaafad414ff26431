"""``min_activation`` along a sequence with hysteresis: keep the previous minimal muscle set while it
is still one of the step's minimal sets (it produces the torque within the bounds with the fewest
muscles), so the set does not chatter between equally small sets; count the switches.

Per step t with the minimal sets 𝓜ₜ of the static search (every set of the least size that produces
Tₜ within l ≤ F ≤ u): Sₜ = Sₜ₋₁ when Sₜ₋₁ ∈ 𝓜ₜ, else the static answer's set (the least-effort
minimal set). The forces on a kept set are its least effort Σ wᵢFᵢ² (the bounded QP on that support,
the engine's solve). Steps whose torque is unattainable keep the static answer (their minimal sets are
those of the least-residual torque τ*, not of Tₜ). The result stays exactly minimal at every step;
only the tie between equally small sets is broken towards the previous one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._problem import AllocationProblem
from ..formulations import Strategy
from ..formulations._base import RawSolution
from ..formulations.nonnegative_qp import solve_qp_rows

__all__ = ["hysteresis"]


def hysteresis(strat: Strategy, problem: AllocationProblem, resolved: dict[str, Any]
               ) -> tuple[RawSolution, np.ndarray]:
    """(the solution with hysteresis, switched (N,) bool: the set differs from the previous step's)."""
    model = problem.model
    names = model.muscles
    tol = strat.tolerance()
    r = dict(resolved, all_sets=True)
    raw = strat.solve(problem, r)
    N, n = raw.forces.shape
    F = raw.forces.copy()
    backend = raw.backend.copy()
    own = [tuple(m for m, f in zip(names, row) if f > tol) for row in F]
    chosen: list[tuple[str, ...]] = []
    cur: tuple[str, ...] | None = None
    for t in range(N):
        sets = [tuple(s) for s in (raw.minimal_sets[t] if raw.minimal_sets else [])]
        if cur is not None and raw.status[t] == "optimal" and tuple(sorted(cur)) in {tuple(sorted(s)) for s in sets}:
            chosen.append(cur)
        else:
            chosen.append(own[t])
            cur = own[t]
    # least effort on each kept set (grouped by set: a few QP batches)
    kept = [t for t in range(N) if chosen[t] != own[t]]
    groups: dict[tuple[str, ...], list[int]] = {}
    for t in kept:
        groups.setdefault(chosen[t], []).append(t)
    for S, rows in groups.items():
        idx = np.array(rows)
        u = resolved["upper"].copy()
        off = [k for k, m in enumerate(names) if m not in S]
        u[off] = resolved["lower"][off]
        G = problem.G if problem.shared_G else problem.G[idx]
        sol = solve_qp_rows(G, problem.torques[idx], dict(resolved, upper=u), tol)
        good = sol.status == "optimal"
        F[idx[good]] = sol.forces[good]
        backend[idx[good]] = [f"{b}+hysteresis" for b in raw.backend[idx[good]]]
    active = F > tol
    switched = np.zeros(N, dtype=bool)
    switched[1:] = (active[1:] != active[:-1]).any(axis=1)
    out = RawSolution(forces=F, status=raw.status, backend=backend, certificate=raw.certificate,
                      n_reference=raw.n_reference, minimal_sets=raw.minimal_sets if resolved.get("all_sets") else None,
                      extra=raw.extra)
    return out, switched
