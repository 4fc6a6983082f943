"""A/B of the cost map's CPU time split into user and system time, and its page faults, in fresh processes.

Usage: ``python benchmarks/ab_faults.py PYTHON_A PYTHON_B [--rounds=N] [--repeats=N]``, with the two
interpreters of ``benchmarks/ab.py`` (venvs with roughnav installed), alternated the same way. Each
process builds the terrain of ``ab.py`` (1024² synthetic rover terrain, default ``CostParams``),
calls ``cost_map`` twice (the second result kept, as ``ab.py`` keeps it for the dilation), then
times ``--repeats`` calls with ``resource.getrusage``: user and system CPU time of all the process's
threads [s] and minor page faults (first touches of memory). The fault count does not depend on the
machine's load; the system time is mostly what those faults cost (the kernel zeroes every new
page).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from ab import alternate, child_result, report, two_sides

_CHILD = r"""
import json, resource, sys
import numpy as np
import roughnav as rn
repeats = int(sys.argv[1])
terrain = rn.synthetic_terrain((1024, 1024), 0.1, seed=1024, roughness=0.05, rocks=128).terrain
params = rn.CostParams()
rn.cost_map(terrain, params)
cm = rn.cost_map(terrain, params)
rows = []
for _ in range(repeats):
    r0 = resource.getrusage(resource.RUSAGE_SELF)
    rn.cost_map(terrain, params)
    r1 = resource.getrusage(resource.RUSAGE_SELF)
    user, system = r1.ru_utime - r0.ru_utime, r1.ru_stime - r0.ru_stime
    rows.append((user, system, user + system, r1.ru_minflt - r0.ru_minflt))
names = ("cost_map user [s]", "cost_map system [s]", "cost_map user + system [s]", "cost_map page faults")
print(json.dumps({n: [float(np.median(c)), float(min(c))] for n, c in zip(names, zip(*rows))}))
"""


def main(argv: list[str]) -> int:
    parsed = two_sides(argv, __doc__ or "", 7)
    if parsed is None:
        return 2
    a, b, rounds, repeats, _ = parsed

    runs = alternate(a, b, rounds, lambda python: child_result([python, "-c", _CHILD, str(repeats)]))
    report(a, b, runs, f"{rounds} rounds, {repeats} timed repeats per process")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
