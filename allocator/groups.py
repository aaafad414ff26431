"""The paper's Table 4 muscle groups, public tier 2 (by muscle name).

:data:`GROUPS` (also at the top level) names the primitive motions; :func:`group_off_muscles` the
three muscles a group switches off; :func:`group_constraints` the rows A F = α (α = 0) of Eq. 7 for
a model; :func:`paper_table4` the table as the paper prints it.
"""

from ._groups import GROUPS, group_constraints, group_off_muscles, paper_table4

__all__ = ["GROUPS", "group_constraints", "group_off_muscles", "paper_table4"]
