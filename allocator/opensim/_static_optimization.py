"""OpenSim's own StaticOptimization, set up as the cross-validation needs it (requires the ``opensim``
package: ``pip install .[opensim]``). Used by the tests and the benchmark as the field's reference.

Settings (docs/opensim.md): activation exponent 2 (Σ aᵢ², what ``nonnegative_qp`` minimises in
activation units), ``use_muscle_physiology`` off (forces = activation × maximum isometric force), the
tight convergence criterion 1e-10 (OpenSim's default 1e-4 stops ~5e-3 short in activation), no low-pass
filter on the motion, and every muscle's minimum control back at 0 (OpenSim 4.6 sets 0.01 when it
upgrades a 3.x file).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["static_optimization"]


def static_optimization(model: Any, motion: Path, t_end: float, muscle_names: list[str], *,
                        run: Any = None) -> np.ndarray:
    """Activations (frames, len(muscle_names)) that StaticOptimization finds for ``motion`` (a ``.mot``
    of the model's coordinates) on ``model`` (an ``opensim.Model``, modified: min controls, analysis),
    columns in the order of ``muscle_names`` (OpenSim names). ``run`` (optional) is called with the
    ready ``AnalyzeTool`` instead of ``tool.run()`` (the benchmark times it)."""
    import opensim as osim

    for i in range(model.getMuscles().getSize()):
        model.getMuscles().get(i).setMinControl(0.0)
    state = model.initSystem()
    tool = osim.AnalyzeTool(model)
    tool.setModel(model)
    tool.setName("static_optimization")
    tool.setResultsDir(str(Path(motion).parent))
    tool.setLowpassCutoffFrequency(-1)
    tool.setStatesFromMotion(state, osim.Storage(str(motion)), True)
    tool.setInitialTime(0.0)
    tool.setFinalTime(t_end)
    so = osim.StaticOptimization()
    so.setStartTime(0.0)
    so.setEndTime(t_end)
    so.setUseModelForceSet(True)
    so.setActivationExponent(2.0)
    so.setUseMusclePhysiology(False)
    so.setConvergenceCriterion(1e-10)
    so.setMaxIterations(1000)
    model.addAnalysis(so)
    (run or (lambda t: t.run()))(tool)
    store = so.getActivationStorage()
    labels = store.getColumnLabels()
    cols = [labels.get(i) for i in range(labels.getSize())]
    idx = [cols.index(n) - 1 for n in muscle_names]  # labels include "time", the data vector does not
    return np.array([[store.getStateVector(i).getData().get(j) for j in idx] for i in range(store.getSize())])
