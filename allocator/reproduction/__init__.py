"""The paper audit: Kim, Imran & Yi (2020) replayed claim by claim, with verdicts.

Not physics: this package *uses* :mod:`allocator.dynamics` and the allocator to test what the paper
says, and writes the report that ``eye-alloc reproduce`` produces.

* :mod:`.analysis` — static analyses at primary position (muscle roles, Table 4 groups, every 2- and
  3-muscle group);
* :mod:`.experiments` — the runs the report rests on (:class:`Setting`, :func:`run_experiments`);
* :mod:`.claims` — each claim of the paper against our numbers, with a verdict (:data:`VERDICTS`);
* :mod:`.report` — ``report.md``; :mod:`.figures` — its PNG figures;
* :mod:`.stable` — rounding that keeps the written files byte-stable (round-off noise is not news);
* :mod:`.run` — :func:`reproduce`: everything above into a directory.

Units: s, rad (deg where named), mm, N, N·mm, kg·mm²; head frame (+x elevation, +y extorsion, +z
adduction for a right eye).
"""

from .claims import VERDICTS
from .experiments import Setting
from .run import FIGURES, reproduce

__all__ = ["FIGURES", "Setting", "VERDICTS", "reproduce"]
