"""Optimality certificates, public tier 2: check a bounded-QP answer independently of the solver.

:func:`kkt_violation` is the largest violation (N·mm-scaled) of the KKT conditions of the
lexicographic bounded QP (least weighted torque error, then least effort Σ wᵢFᵢ²) at forces F.
Every ``nonnegative_qp``/``min_activation`` result carries it as ``certificate``.
"""

from ._certify import kkt_violation

__all__ = ["kkt_violation"]
