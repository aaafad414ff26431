"""The allocation problem, public tier 2: what a strategy is given, and the strategy-spec syntax.

An :class:`AllocationProblem` is N torques (N, 3) N·mm with their moment matrices G (N|1, 3, n) mm
for one model; :func:`build_problem` validates torques and gazes into one. :func:`parse_strategy_spec`
reads the CLI/compare syntax ``"name:key=value,key=value"``; :func:`parse_option_value` reads one
value (JSON when it parses, a comma list, else the string).
"""

from typing import Any

from ._api import _parse_value, parse_strategy_spec
from ._problem import AllocationProblem, as_torques, build_problem

__all__ = ["AllocationProblem", "as_torques", "build_problem", "parse_option_value", "parse_strategy_spec"]


def parse_option_value(text: str) -> Any:
    """One option value from text, as the CLI's ``-o key=value`` and strategy specs read it: JSON when
    it parses (``1.0``, ``{"SO": 2}``), a comma list of such values (``SO,IR``), ``true``/``false`` in
    any case, else the text itself."""
    return _parse_value(text)
