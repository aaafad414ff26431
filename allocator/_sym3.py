"""Closed-form inverse pieces of symmetric 3×3 matrices, shared by the batched Newton solvers and the
one-request fast path (which calls it with plain floats: no array is made there).

A symmetric J is given by its 6 entries (j00, j01, j02, j11, j12, j22), each a float or an array of
any shape (elementwise for many matrices at once).
"""

from __future__ import annotations

from typing import Any

__all__ = ["cofactors"]


def cofactors(J6: Any) -> tuple[tuple[Any, Any, Any, Any, Any, Any], Any]:
    """((c00, c01, c02, c11, c12, c22), det) of J: the cofactors (the adjugate, symmetric) and the
    determinant, so that J⁻¹ = adj(J) / det where det ≠ 0."""
    j00, j01, j02, j11, j12, j22 = J6
    c00 = j11 * j22 - j12 * j12
    c01 = j02 * j12 - j01 * j22
    c02 = j01 * j12 - j02 * j11
    c11 = j00 * j22 - j02 * j02
    c12 = j01 * j02 - j00 * j12
    c22 = j00 * j11 - j01 * j01
    return (c00, c01, c02, c11, c12, c22), j00 * c00 + j01 * c01 + j02 * c02
