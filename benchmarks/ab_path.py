"""A/B of the path-planning kernels of two source trees of roughnav, alternating fresh processes.

Usage: ``python benchmarks/ab_path.py SRC_A SRC_B [--rounds=N] [--repeats=N]``, where each SRC is
the ``src`` folder of a checkout of the restructured layout (``roughnav.planning.path``); both run
with this interpreter (``PYTHONPATH=SRC``). Each round runs one process of A, then one of B (then
B, A); each process builds the problems of ``bench_pathplan.py`` at 512², warms up, times every
stage ``--repeats`` times and prints its median and minimum. The stages: the landmark-free
propagation through the one-label Dijkstra kernel and through the label kernel (a landmark seen
nowhere), and the 5-landmark ``harsh`` problem in ``exact`` mode with A* (the bounds: the
lowest-uncertainty pass, the reverse Dijkstra runs) and in ``paper`` mode.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from ab import alternate, child_result, report, two_sides

_CHILD = r"""
import json, math, sys, time
import numpy as np
sys.path.insert(0, sys.argv[2])
from bench_pathplan import LABELS_PER_CELL, PARAMS, RES, cost_grid, rover_problem
from roughnav.planning.path import propagate
from roughnav.sensing.uncertainty import UncertaintyParams
free = UncertaintyParams(k=0.0, initial=0.0, max=math.inf, goal_max=math.inf, dilate_cost=False)
n = 512
cost = cost_grid(n)
goal = (n - 1, n - 1)
nowhere = np.full((1, n, n), np.nan)
lm_cost, d, d_max, start, lgoal = rover_problem(n)
kw = dict(distances=d, d_max=d_max, uncertainty=PARAMS["harsh"], max_labels=LABELS_PER_CELL * n * n)
stages = {
    "dijkstra kernel 512²": lambda: propagate(cost, RES, (0, 0), goal, uncertainty=free),
    "label kernel 512²": lambda: propagate(cost, RES, (0, 0), goal, distances=nowhere, d_max=1.0, uncertainty=free),
    "exact+A* harsh 512² (bounds)": lambda: propagate(lm_cost, RES, start, lgoal, mode="exact", **kw),
    "paper harsh 512²": lambda: propagate(lm_cost, RES, start, lgoal, mode="paper", heuristic=False, **kw),
}
out = {}
for name, fn in stages.items():
    fn()
    ts = []
    for _ in range(int(sys.argv[1])):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    out[name] = [float(np.median(ts)), min(ts)]
print(json.dumps(out))
"""


def main(argv: list[str]) -> int:
    parsed = two_sides(argv, __doc__ or "", 5)
    if parsed is None:
        return 2
    a, b, rounds, repeats, _ = parsed
    here = str(Path(__file__).resolve().parent)

    def run(src: str) -> dict[str, list[float]]:
        return child_result([sys.executable, "-c", _CHILD, str(repeats), here], env=dict(os.environ, PYTHONPATH=src))

    report(a, b, alternate(a, b, rounds, run), f"{rounds} rounds, {repeats} timed repeats per process")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
