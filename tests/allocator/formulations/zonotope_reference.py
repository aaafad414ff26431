"""The attainable zonotope, vectorised (numpy): the reference of the kernel's per-row facet margin
(``_qp_kernel._margin_outside``) and of its general-position assumptions, used by the tests only.

The attainable set of ``l ≤ F ≤ u`` is the zonotope Z = {G F} = b₀ + Σₖ hₖ [0, 1] with base
b₀ = G l and generators hₖ = gₖ (uₖ − lₖ) (N·mm; muscles pinned by lₖ = uₖ only shift b₀). For a
full-dimensional Z in R³ every facet is spanned by at least two non-parallel generators, so its
outward normal is ±cᵢⱼ with cᵢⱼ = gᵢ × gⱼ, and

    T ∈ Z  ⇔  max over pairs and signs of  (e·(T − b₀) − Σₖ max(0, e·hₖ)) / ‖e‖ ≤ 0,   e = ±cᵢⱼ.

(Production used this margin as a pre-test for one shared G until it was measured to cost more
than it saved: docs/numerics.md, "Tiers".)
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from allocator.formulations._qp_zonotope import GENERAL_POSITION_TOL

__all__ = ["Zonotope"]


class Zonotope:
    """Attainable set of G (3, n) shared, or G (3, n, m) one per row; ``l``, ``u`` (n,) N; ``a`` (3,)
    axis weights of the torque error (1/(N·mm)²).

    ``full_rank`` ((m,) or scalar-like (1,)): the varying columns span R³ (the margin is exact);
    ``general``: general position (the facet projection is exact).
    """

    def __init__(self, G: np.ndarray, l: np.ndarray, u: np.ndarray, a: np.ndarray):
        self.shared = G.ndim == 2
        G3 = G[:, :, None] if self.shared else G
        self.l, self.u, self.a = l, u, a
        self.n = G3.shape[1]
        self.var = np.flatnonzero(u - l > 0)
        self.span = (u - l)[self.var]
        k = self.k = self.var.size
        self.G = G3
        self.b0 = np.einsum("anm,n->am", G3, l)  # (3, m)
        Gv = self.Gv = G3[:, self.var]  # (3, k, m)
        self.h = Gv * self.span[None, :, None]  # (3, k, m)
        idx = _indices(k)
        self.pairs, triples, self._tidx, self._tsign = idx
        pi, pj = self.pairs[:, 0], self.pairs[:, 1]
        gi, gj = Gv[:, pi], Gv[:, pj]  # (3, p, m)
        self.c = np.stack([gi[1] * gj[2] - gi[2] * gj[1], gi[2] * gj[0] - gi[0] * gj[2], gi[0] * gj[1] - gi[1] * gj[0]])
        self.cn = np.sqrt(self.c[0] ** 2 + self.c[1] ** 2 + self.c[2] ** 2)  # (p, m)
        # Triple products D = det(gᵢ, gⱼ, g_q) (i < j < q): c·h_q = ± span_q D for every pair and q.
        ct, gq = self.c[:, triples[:, 3]], Gv[:, triples[:, 2]]
        self.D = ct[0] * gq[0] + ct[1] * gq[1] + ct[2] * gq[2]  # (t, m)
        gn = np.sqrt(Gv[0] ** 2 + Gv[1] ** 2 + Gv[2] ** 2)  # (k, m)
        self.gn = gn
        tnorm = gn[triples[:, 0]] * gn[triples[:, 1]] * gn[triples[:, 2]]
        self._Drel = np.abs(self.D) / np.where(tnorm > 0, tnorm, 1.0)
        self.full_rank = np.any(self._Drel > 1e-12, axis=0) if triples.shape[0] else np.zeros(G3.shape[2], bool)
        # Support of the facet normals: Σ_q max(0, ±c·h_q) = ½ (Σ_q |c·h_q| ± c·Σ_q h_q).
        if self.pairs.shape[0]:
            if k > 2:
                absD = np.abs(self.D)[self._tidx.ravel()].reshape(self._tidx.shape + (-1,))  # (p, k−2, m)
                A = np.einsum("pqm,pq->pm", absD, self.span[self._tq])
            else:
                A = np.zeros(self.cn.shape)
            hs = self.h.sum(axis=1)
            S = self.c[0] * hs[0] + self.c[1] * hs[1] + self.c[2] * hs[2]
            self.sup_pos, self.sup_neg = 0.5 * (A + S), 0.5 * (A - S)
        else:
            self.sup_pos = self.sup_neg = np.zeros((0, G3.shape[2]))
        self._general = None
        if self.shared and self.pairs.shape[0]:
            # Z is symmetric about its centre b_c = b₀ + ½Σh, so the two facets of a pair are at
            # ±(half-width) along the unit normal: margin = maxₚ |ĉₚ·T − ĉₚ·b_c| − wₚ, one (p, 3)
            # matrix product per chunk.
            cn = self.cn[:, 0]
            keep = cn > 0
            self._Cm = (self.c[:, keep, 0] / cn[keep]).T  # (p, 3)
            centre = self.b0[:, 0] + 0.5 * self.h[:, :, 0].sum(axis=1)
            self._ctr = (self._Cm @ centre)[:, None]
            self._halfw = (0.5 * (self.sup_pos[keep, 0] + self.sup_neg[keep, 0]) / cn[keep])[:, None]

    @property
    def _tq(self) -> np.ndarray:
        """(p, k−2) the generator q of each (pair, other generator) entry."""
        k = self.k
        return np.array([[q for q in range(k) if q not in (i, j)] for i, j in self.pairs], dtype=np.intp).reshape(-1, max(k - 2, 0))

    def _ch(self) -> np.ndarray:
        """c_p·h_q for every pair p and generator q: (p, k, m) (zero for q in the pair)."""
        p, k, m = self.pairs.shape[0], self.k, self.G.shape[2]
        out = np.zeros((p, k, m))
        if p and k > 2:
            vals = self.D[self._tidx.ravel()].reshape(self._tidx.shape + (m,)) * self._tsign[:, :, None]
            tq = self._tq
            out[np.arange(p)[:, None], tq] = vals * self.span[tq][:, :, None]
        return out

    # ------------------------------------------------------------------ margin (all rows)
    def margin(self, T: np.ndarray) -> np.ndarray:
        """Largest signed distance (N·mm) of T (3, m) beyond a facet plane; > 0 only outside Z.

        Exact as a membership test only where ``full_rank`` (a flat Z has no facets across its plane)."""
        if self.pairs.shape[0] == 0:
            return np.full(T.shape[1], np.inf)
        if self.shared:
            if self._Cm.shape[0] == 0:
                return np.full(T.shape[1], np.inf)
            s = self._Cm @ T
            s -= self._ctr
            np.abs(s, out=s)
            s -= self._halfw
            return s.max(axis=0)
        v = T - self.b0
        cv = self.c[0] * v[0] + self.c[1] * v[1] + self.c[2] * v[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.maximum(cv - self.sup_pos, -cv - self.sup_neg) / self.cn
        s = np.where(self.cn > 0, s, -np.inf)
        return s.max(axis=0)

    # ------------------------------------------------------------------ general position
    @property
    def general(self) -> np.ndarray:
        if self._general is None:
            self._general = self._general_position()
        return self._general

    def _general_position(self) -> np.ndarray:
        m = self.G.shape[2]
        if self.k < 3:
            return np.zeros(m, dtype=bool)
        pi, pj = self.pairs[:, 0], self.pairs[:, 1]
        ok = np.all(self.cn > GENERAL_POSITION_TOL * self.gn[pi] * self.gn[pj], axis=0) & self.full_rank
        return ok & np.all(self._Drel > GENERAL_POSITION_TOL, axis=0)

    def take(self, cols: np.ndarray) -> Zonotope:
        """The zonotopes of rows ``cols`` (per-row geometry); a shared zonotope is returned as is."""
        if self.shared:
            return self
        out = object.__new__(Zonotope)
        out.__dict__.update(self.__dict__)
        for name in ("G", "Gv", "b0", "h", "c", "D", "_Drel", "gn", "cn", "sup_pos", "sup_neg", "full_rank"):
            setattr(out, name, np.take(getattr(self, name), cols, axis=-1))
        out._general = None if self._general is None else self._general[cols]
        return out


_INDEX_CACHE: dict[int, tuple] = {}


def _indices(k: int):
    """Pairs (p, 2), triples (t, 4: i, j, q, pair index of (i, j)), and for each pair and each other
    generator q the triple index (p, k−2) and the sign of det(gᵢ, gⱼ, g_q) relative to it."""
    if k not in _INDEX_CACHE:
        pairs = list(combinations(range(k), 2))
        pidx = {pr: n for n, pr in enumerate(pairs)}
        triples = [(i, j, q, pidx[(i, j)]) for i, j, q in combinations(range(k), 3)]
        tpos = {t[:3]: n for n, t in enumerate(triples)}
        tidx = np.zeros((len(pairs), max(k - 2, 0)), dtype=np.intp)
        tsign = np.zeros((len(pairs), max(k - 2, 0)))
        for n, (i, j) in enumerate(pairs):
            for c, q in enumerate([q for q in range(k) if q not in (i, j)]):
                key = tuple(sorted((i, j, q)))
                tidx[n, c] = tpos[key]
                # det(gᵢ, gⱼ, g_q) = sign · det of the sorted triple (sign of the permutation).
                perm = [key.index(x) for x in (i, j, q)]
                inv = sum(1 for x in range(3) for y in range(x + 1, 3) if perm[x] > perm[y])
                tsign[n, c] = -1.0 if inv % 2 else 1.0
        _INDEX_CACHE[k] = (np.array(pairs, dtype=np.intp).reshape(-1, 2), np.array(triples, dtype=np.intp).reshape(-1, 4), tidx, tsign)
    return _INDEX_CACHE[k]


