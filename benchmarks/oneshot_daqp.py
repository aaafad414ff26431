"""The cold-start baseline (:mod:`benchmarks.coldstart`): a script a lab would write for one answer —
import numpy and daqp, solve one bounded QP min ½ FᵀF s.t. G F = T, 0 ≤ F ≤ u through daqp's own
API, print the forces. ``python -m benchmarks.oneshot_daqp '{"G": [[...]] (3×n), "T": [x, y, z], "upper": u}'``
(G in mm, T in N·mm, u in N). Imports nothing of this project."""

import json
import sys
from ctypes import c_int

import daqp
import numpy as np

p = json.loads(sys.argv[1])
G, T = np.asarray(p["G"], dtype=float), np.asarray(p["T"], dtype=float)
n = G.shape[1]
# daqp's constraint rows: the n simple bounds first, then the general rows (here the 3 equalities).
sense = np.zeros(n + 3, dtype=c_int)
sense[n:] = 5  # equality
upper = np.concatenate([np.full(n, float(p["upper"])), T])
lower = np.concatenate([np.zeros(n), T])
x, _, flag, _ = daqp.solve(np.eye(n), np.zeros(n), G, upper, lower, sense)
print(json.dumps({"flag": int(flag), "forces_N": np.round(x, 6).tolist()}))
