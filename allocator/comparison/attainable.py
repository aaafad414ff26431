"""The attainable torque set: the zonotope of torques the muscles can produce at one gaze.

With moment matrix G (3, n) (λ-scaled, mm) and force bounds l ≤ F ≤ u (N, LR-equivalent), the set

    Z = { G F : l ≤ F ≤ u } = G l + Σᵢ [0, 1] · eᵢ,    eᵢ = (uᵢ − lᵢ) gᵢ   (N·mm, head frame)

is a zonotope: a Minkowski sum of n segments. Every facet of a 3-D zonotope is parallel to two
non-parallel generators, so its outward normals are ±(eᵢ × eⱼ)/‖eᵢ × eⱼ‖ over the pairs i < j, with
offsets given by the support function h(ν) = ν·G l + Σₖ max(0, ν·eₖ). That H-representation is exact
and vectorises over many gazes; vertices, face polygons and volume come from
:class:`scipy.spatial.ConvexHull` of the 2ⁿ corner torques G F, F ∈ {l, u}ⁿ.

The *margin* of a torque T is its signed distance to the boundary of Z (N·mm): positive inside (the
distance to the nearest facet plane, which for a convex polytope is the distance to its boundary),
negative outside (minus the Euclidean distance to Z, the least-squares problem
min ‖G F − T‖ over l ≤ F ≤ u solved by :func:`scipy.optimize.lsq_linear`, BVLS). A torque is
*attainable* when its margin is ≥ −1e-9·(1 + ‖T‖), the core's relative torque tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations, product
from typing import Any

import numpy as np

from .._api import resolve_model
from .._errors import OptionError
from .._model import EyeModel
from .._options import parse_float, per_muscle
from .._problem import build_problem
from .._bounds import upper_bounds

__all__ = [
    "AttainableSet",
    "attainable_set",
    "attainable_margins",
    "force_bounds",
    "ATTAINABLE_TOLERANCE",
    "MAX_VERTEX_MUSCLES",
]

#: Relative tolerance (× (1 + ‖T‖) N·mm) under which a torque on the boundary counts as attainable.
ATTAINABLE_TOLERANCE = 1e-9
#: Vertex enumeration goes through 2ⁿ corners; beyond this many muscles it is refused.
MAX_VERTEX_MUSCLES = 16
_PARALLEL = 1e-12


def force_bounds(model: EyeModel, lower: Any = None, upper: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Force bounds (n,) N, LR-equivalent like F. Defaults: those of the bounded strategies
    (``nonnegative_qp``, ``min_activation``): ``lower`` 0 and ``upper`` the model's reference maximum force (:func:`allocator._bounds.default_upper`; the LR's 1.471 N in the bundled models),
    i.e. 0–100 % activation of every muscle (λᵢ is each muscle's maximum force over the LR's).

    ``lower``/``upper`` take a number, a ``{muscle: number}`` mapping or a list in ``model.muscles`` order.
    """
    nonneg = lambda f, v: parse_float(f, v, minimum=0.0)  # noqa: E731
    l = per_muscle("lower", lower, model, 0.0, nonneg)
    u = upper_bounds("upper", upper, model)
    bad = np.flatnonzero(l > u)
    if bad.size:
        m = model.muscles[bad[0]]
        raise OptionError(f"lower.{m}", f"lower bound {l[bad[0]]:g} N exceeds upper bound {u[bad[0]]:g} N")
    return l, u


def _facets(G: np.ndarray, l: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H-representation for G (M, 3, n): unit normals (M, 2P, 3), offsets (M, 2P) N·mm and a validity
    mask (M, 2P) (False where the generator pair is parallel or empty). Inside: ν·T ≤ offset."""
    n = G.shape[2]
    E = G * (u - l)[None, None, :]  # generators (M, 3, n) N·mm
    c0 = np.einsum("Mik,k->Mi", G, l)
    pairs = np.array(list(combinations(range(n), 2)), dtype=int).reshape(-1, 2)
    cr = np.cross(E[:, :, pairs[:, 0]], E[:, :, pairs[:, 1]], axis=1)  # (M, 3, P)
    size = np.linalg.norm(cr, axis=1)  # (M, P)
    scale = np.linalg.norm(E[:, :, pairs[:, 0]], axis=1) * np.linalg.norm(E[:, :, pairs[:, 1]], axis=1)
    valid = size > _PARALLEL * np.maximum(scale, 1e-300)
    nu = np.swapaxes(cr / np.where(valid, size, 1.0)[:, None, :], 1, 2)  # (M, P, 3)
    nu = np.concatenate([nu, -nu], axis=1)
    valid = np.concatenate([valid, valid], axis=1)
    proj = np.einsum("Mpi,Mik->Mpk", nu, E)
    offset = np.einsum("Mpi,Mi->Mp", nu, c0) + np.maximum(proj, 0.0).sum(axis=2)
    return nu, offset, valid


def _full_rank(G: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(M,) True where the generators span all three torque axes (the set has an interior)."""
    s = np.linalg.svd(G * (u - l)[None, None, :], compute_uv=False)
    return s[:, 2] > 1e-12 * np.maximum(s[:, 0], 1e-300)


def _distance_outside(G: np.ndarray, T: np.ndarray, l: np.ndarray, u: np.ndarray) -> float:
    """Euclidean distance (N·mm) from T (3,) to {G F : l ≤ F ≤ u} (bounded least squares, BVLS).
    Muscles pinned by l = u are moved to the right-hand side (lsq_linear needs l < u)."""
    from scipy.optimize import lsq_linear  # here: scipy.optimize costs 0.1 s at import

    free = u > l
    rhs = T - G[:, ~free] @ l[~free]
    if not free.any():
        return float(np.linalg.norm(rhs))
    Gf = G[:, free]
    sol = lsq_linear(Gf, rhs, bounds=(l[free], u[free]), method="bvls")
    return float(np.linalg.norm(Gf @ np.clip(sol.x, l[free], u[free]) - rhs))


def _margins(G: np.ndarray, T: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Signed margins (N,) N·mm for torques T (N, 3) with G (1 or N, 3, n)."""
    N = T.shape[0]
    nu, off, valid = _facets(G, l, u)
    full = np.broadcast_to(_full_rank(G, l, u), (N,))
    nu_b = np.broadcast_to(nu, (N,) + nu.shape[1:])
    slack = np.where(valid, off - np.einsum("Npi,Ni->Np", nu_b, T), np.inf)
    inner = np.min(slack, axis=1)
    margin = np.where(full, inner, 0.0)
    # Outside (or a set without interior): the exact distance to the set, negated.
    todo = np.flatnonzero(~full | (inner < 0))
    Gb = np.broadcast_to(G, (N,) + G.shape[1:])
    for i in todo:
        margin[i] = -_distance_outside(Gb[i], T[i], l, u)
    return margin


def attainable_margins(
    torques: Any,
    *,
    model: EyeModel | str | None = None,
    gazes: Any = None,
    eye: str | None = None,
    lower: Any = None,
    upper: Any = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Margins and membership of N torques (N, 3) N·mm, each at its own gaze.

    ``gazes`` takes every form of :func:`allocator.allocate_batch` (None, one mapping, N mappings, an
    (N, 2) array of Fick [horizontal_deg, vertical_deg]). Returns ``(margin (N,) N·mm, attainable (N,)
    bool)`` — see the module docstring for the definitions.
    """
    m = resolve_model(model, eye)
    l, u = force_bounds(m, lower, upper)
    problem = build_problem(m, torques, gazes)
    T = problem.torques
    margin = _margins(problem.G, T, l, u)
    attainable = margin >= -ATTAINABLE_TOLERANCE * (1.0 + np.linalg.norm(T, axis=1))
    return margin, attainable


@dataclass(frozen=True, eq=False)
class AttainableSet:
    """The attainable torque set at one gaze (head frame, N·mm).

    Attributes: ``G`` (3, n) mm; ``lower``/``upper`` (n,) N; ``vertices`` (V, 3) N·mm; ``faces`` one
    index array into ``vertices`` per facet, counter-clockwise seen from outside; ``normals`` (K, 3)
    unit outward facet normals with ``offsets`` (K,) N·mm (inside: normals @ T ≤ offsets);
    ``volume`` (N·mm)³; ``centre`` G (l + u)/2, N·mm (the centre of symmetry).
    """

    muscles: tuple[str, ...]
    G: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    vertices: np.ndarray
    faces: tuple[np.ndarray, ...]
    normals: np.ndarray
    offsets: np.ndarray
    volume: float
    centre: np.ndarray

    def support(self, direction: Any) -> np.ndarray:
        """Support function h(ν) = max over the set of ν·T (N·mm) for directions (3,) or (K, 3)."""
        d = np.atleast_2d(np.asarray(direction, dtype=float))
        proj = d @ self.G
        h = np.where(proj > 0, proj * self.upper, proj * self.lower).sum(axis=1)
        return h if np.ndim(direction) > 1 else h[0]

    def margin(self, torques: Any) -> np.ndarray:
        """Signed distance to the boundary (N·mm) for torques (3,) or (N, 3): + inside, − outside."""
        T = np.atleast_2d(np.asarray(torques, dtype=float))
        out = _margins(self.G[None], T, self.lower, self.upper)
        return out if np.ndim(torques) > 1 else out[0]

    def contains(self, torques: Any) -> np.ndarray:
        """Whether each torque (3,) or (N, 3) N·mm is attainable (margin ≥ −1e-9·(1 + ‖T‖))."""
        T = np.atleast_2d(np.asarray(torques, dtype=float))
        ok = _margins(self.G[None], T, self.lower, self.upper) >= -ATTAINABLE_TOLERANCE * (1 + np.linalg.norm(T, axis=1))
        return ok if np.ndim(torques) > 1 else bool(ok[0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready geometry (N·mm)."""
        return {
            "muscles": list(self.muscles),
            "lower_N": self.lower.tolist(),
            "upper_N": self.upper.tolist(),
            "vertices_Nmm": self.vertices.tolist(),
            "faces": [f.tolist() for f in self.faces],
            "normals": self.normals.tolist(),
            "offsets_Nmm": self.offsets.tolist(),
            "volume_Nmm3": self.volume,
            "centre_Nmm": self.centre.tolist(),
        }


def attainable_set(
    model: EyeModel | str | None = None,
    gaze: Any = None,
    *,
    eye: str | None = None,
    lower: Any = None,
    upper: Any = None,
) -> AttainableSet:
    """The attainable torque set of ``model`` at one ``gaze`` (any single gaze form of :func:`allocator.allocate`)
    with force bounds from :func:`force_bounds`."""
    m = resolve_model(model, eye)
    if isinstance(gaze, (list, tuple)):
        raise OptionError("gaze", "must be one gaze mapping (the set is computed at one gaze)")
    l, u = force_bounds(m, lower, upper)
    n = m.n_muscles
    if n > MAX_VERTEX_MUSCLES:
        raise OptionError("model", f"vertex enumeration needs 2^n corners; at most {MAX_VERTEX_MUSCLES} muscles, got {n}")
    G = np.asarray(build_problem(m, np.zeros(3), gaze, field="torque").G[0], dtype=float)
    corners = np.array(list(product((0.0, 1.0), repeat=n))) * (u - l) + l
    P = corners @ G.T  # (2ⁿ, 3) corner torques
    nu, off, valid = _facets(G[None], l, u)
    nu, off = nu[0][valid[0]], off[0][valid[0]]
    if not _full_rank(G[None], l, u)[0]:
        # No interior (e.g. most muscles pinned): report the extreme corners, no faces, zero volume.
        verts = np.unique(np.round(P, 12), axis=0)
        return AttainableSet(m.muscles, G, l, u, verts, (), nu, off, 0.0, G @ ((l + u) / 2))
    from scipy.spatial import ConvexHull  # here: scipy.spatial costs 0.3 s at import

    hull = ConvexHull(P)
    verts = P[hull.vertices]
    # One facet per distinct normal (several generator pairs can share a plane).
    key = np.round(nu, 9) + 0.0
    _, first = np.unique(key, axis=0, return_index=True)
    first = np.sort(first)
    nu, off = nu[first], off[first]
    scale = 1.0 + np.abs(verts).max()
    faces = []
    for k in range(nu.shape[0]):
        on = np.flatnonzero(np.abs(verts @ nu[k] - off[k]) <= 1e-9 * scale)
        # Order counter-clockwise seen from outside: angle in a right-handed basis (b1, b2, ν).
        b1 = np.cross(nu[k], [1.0, 0.0, 0.0] if abs(nu[k][0]) < 0.9 else [0.0, 1.0, 0.0])
        b1 /= np.linalg.norm(b1)
        b2 = np.cross(nu[k], b1)
        rel = verts[on] - verts[on].mean(axis=0)
        faces.append(on[np.argsort(np.arctan2(rel @ b2, rel @ b1))])
    return AttainableSet(m.muscles, G, l, u, verts, tuple(faces), nu, off, float(hull.volume), G @ ((l + u) / 2))
