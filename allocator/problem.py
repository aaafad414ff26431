"""The allocation problem, public tier 2: what a strategy is given, and the strategy-spec syntax.

An :class:`AllocationProblem` is N torques (N, 3) N·mm with their moment matrices G (N|1, 3, n) mm
for one model; :func:`build_problem` validates torques and gazes into one. :func:`parse_strategy_spec`
reads the CLI/compare syntax ``"name:key=value,key=value"``; :func:`parse_option_value` reads one
value (JSON when it parses, a comma list, else the string).
"""

from ._api import _parse_value as parse_option_value
from ._api import parse_strategy_spec
from ._problem import AllocationProblem, as_torques, build_problem

__all__ = ["AllocationProblem", "as_torques", "build_problem", "parse_option_value", "parse_strategy_spec"]
