"""Seeded requests shared by every method of the benchmark.

* ``feasible``: T = G F for F uniform in [0, 1.471] N with each muscle switched off with probability
  0.3 (N·mm, primary position, one G for all rows);
* ``unattainable10``: the same torques with every tenth row replaced by a torque outside the
  attainable set (a random direction d scaled to 1.2–3 × the support h(d) = Σᵢ max(0, gᵢ·d)·uᵢ);
* ``gazes``: per-request Fick gazes uniform in ±30° and T = G(gaze) F for the same kind of F.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from allocator import EyeModel

SEED = 20200410
UPPER = 1.471


@dataclass(frozen=True)
class Workload:
    name: str
    torques: np.ndarray  # (N, 3) N·mm
    gazes: np.ndarray | None  # (N, 2) Fick [horizontal_deg, vertical_deg] or None (primary)
    description: str


def _forces(rng: np.random.Generator, N: int, n: int) -> np.ndarray:
    return rng.uniform(0.0, UPPER, size=(N, n)) * (rng.uniform(size=(N, n)) < 0.7)


def workloads(model: EyeModel, N: int, cases: tuple[str, ...] = ("feasible", "unattainable10", "gazes")) -> dict[str, Workload]:
    """The three request sets with N rows each. The benchmark draws them once for its largest N and
    uses prefixes, so every batch size and every method sees the same requests."""
    rng = np.random.default_rng(SEED)
    G = model.moment_matrix()
    F = _forces(rng, N, model.n_muscles)
    T = F @ G.T
    out = {"feasible": Workload("feasible", T, None, "attainable torques, one G (primary position)")}
    Tu = T.copy()
    rows = np.arange(0, N, 10)
    d = rng.normal(size=(rows.size, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    support = np.maximum(d @ G, 0.0).sum(axis=1) * UPPER
    Tu[rows] = d * (support * rng.uniform(1.2, 3.0, size=rows.size))[:, None]
    out["unattainable10"] = Workload("unattainable10", Tu, None, "as feasible, every 10th torque outside the attainable set")
    if "gazes" not in cases:
        return {k: v for k, v in out.items() if k in cases}
    rng_g = np.random.default_rng(SEED + 1)
    gz = rng_g.uniform(-30.0, 30.0, size=(N, 2))
    Gs = model.moment_matrix(gz)
    Fg = _forces(rng_g, N, model.n_muscles)
    out["gazes"] = Workload("gazes", np.einsum("Nik,Nk->Ni", Gs, Fg), gz, "attainable torques, one Fick gaze per request (±30°)")
    return {k: v for k, v in out.items() if k in cases}
