"""A test-only strategy, registered by the extension tests to prove that one module plus one
registration is all the service needs (docs/extending.md).

``toy_min_norm`` is the unbounded weighted minimum-norm allocation

    minimise Σ wᵢFᵢ²  subject to  G F = T      ⇒   F = W⁻¹Gᵀ(G W⁻¹Gᵀ)⁻¹ T

(G (N|1, 3, n) mm, T (N, 3) N·mm, F (N, n) N; negative forces are reported by the shared
diagnostics, never clipped). Its options are the bounded QP's plus the three that the recruitment
strategy adds (``criterion``, ``p``, ``normalise``), so the tests exercise every kind of option a
real strategy declares; this toy validates them but its formula does not use them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from allocator.formulations import TOLERANCE_SPEC, OptionSpec, RawSolution, Strategy
from allocator.formulations.nonnegative_qp import bounds_options, resolve_bounds

CRITERIA = ("polynomial", "min_max", "linear")
NORMALISATIONS = ("max_force", "none")


class ToyMinNorm(Strategy):
    name = "toy_min_norm"
    description = "Test only: unbounded weighted minimum norm F = W⁻¹Gᵀ(GW⁻¹Gᵀ)⁻¹T (bounds only reported)."
    options_spec = bounds_options() + (
        OptionSpec("criterion", "string", "polynomial", "Recruitment criterion.", choices=CRITERIA, kind="choice"),
        OptionSpec("p", "float", 2.0, "Exponent of the polynomial criterion Σ (Fᵢ/Fmaxᵢ)^p.", kind="number",
                   gt=1.0, le=10.0),
        OptionSpec("normalise", "string", "max_force", "Normalisation of each force.", choices=NORMALISATIONS,
                   kind="choice"),
        TOLERANCE_SPEC,
    )

    def resolve(self, model: Any) -> dict[str, Any]:
        return resolve_bounds(self, model)

    def solve(self, problem: Any, resolved: dict[str, Any]) -> RawSolution:
        G, T = problem.G, problem.torques
        N = T.shape[0]
        winv = 1.0 / resolved["weights"]
        GW = G * winv[None, None, :]  # (N|1, 3, n)
        M = np.einsum("Nik,Njk->Nij", GW, G)  # G W⁻¹ Gᵀ, (N|1, 3, 3)
        y = np.linalg.solve(np.broadcast_to(M, (N, 3, 3)), T[..., None])[..., 0]
        F = np.einsum("Nik,Ni->Nk", np.broadcast_to(GW, (N,) + GW.shape[1:]), y)
        status = np.empty(N, dtype=object)
        status[:] = "optimal"
        status[(F < -self.tolerance()).any(axis=1)] = "negative_tension"  # reported, never clipped
        backend = np.empty(N, dtype=object)
        backend[:] = "numpy_solve"
        return RawSolution(forces=F, status=status, backend=backend, certificate=np.full(N, np.nan))
