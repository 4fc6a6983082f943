"""A/B timing of two installations of roughnav, alternating fresh processes.

Usage: ``python benchmarks/ab.py PYTHON_A PYTHON_B [--rounds=N] [--repeats=N] [--clock=cpu]``, where each
PYTHON is the interpreter of a venv with roughnav installed (e.g. a checkout of an earlier
commit: ``git worktree add /tmp/base COMMIT && python3 -m venv /tmp/base/.venv &&
/tmp/base/.venv/bin/pip install -e /tmp/base``). Each round runs one process of A, then one
of B (then B, A in the next round); each process warms up, then times every stage
``--repeats`` times and prints its median and minimum. The table gives, per stage, the
median over rounds of both and their ratio B/A: a difference finer than the spread of one
``make bench`` run, because both sides share the machine's state round by round.
``--clock=cpu`` times with ``time.process_time`` (the CPU time of all the process's
threads) instead of the wall clock: on a machine other work shares, a process that waits
for a core is not charged for the wait (the compiled stages run on 2 threads, so a stage's
CPU time is about twice its wall time when both cores are free).

The stages are the ones users run, with the default parameters: the cost map and the
dilated cost on a 1024² synthetic rover terrain (as in ``bench_costmap.py``), and ``plan``
of the built-in two-landmark example end to end.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from collections.abc import Callable

_CHILD = r"""
import json, sys, time
import numpy as np
import roughnav as rn
repeats = int(sys.argv[1])
clock = time.process_time if sys.argv[2] == "cpu" else time.perf_counter
terrain = rn.synthetic_terrain((1024, 1024), 0.1, seed=1024, roughness=0.05, rocks=128).terrain
params = rn.CostParams()
ex = rn.two_landmarks()
stages = {
    "cost_map 1024²": lambda: rn.cost_map(terrain, params),
    "dilate_cost 1024², I_max 2 m": None,
    "plan two_landmarks": lambda: rn.plan(ex.terrain, rn.Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost,
                                         sensor=ex.sensor, uncertainty=ex.uncertainty),
}
cm = rn.cost_map(terrain, params)
stages["dilate_cost 1024², I_max 2 m"] = lambda: rn.dilate_cost(cm, None, 2.0)
out = {}
for name, fn in stages.items():
    fn()
    ts = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        ts.append(clock() - t0)
    out[name] = [float(np.median(ts)), min(ts)]
print(json.dumps(out))
"""


def child_result(cmd: list[str], env: dict[str, str] | None = None) -> dict[str, list[float]]:
    """The table ``{stage: [median, best]}`` a child process prints as JSON on its last line."""
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    result: dict[str, list[float]] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def _run(python: str, repeats: int, clock: str) -> dict[str, list[float]]:
    return child_result([python, "-c", _CHILD, str(repeats), clock])


def alternate(
    a: str, b: str, rounds: int, run: Callable[[str], dict[str, list[float]]]
) -> dict[str, list[dict[str, list[float]]]]:
    """``run(side)`` for the sides ``a`` and ``b`` in turn, ``rounds`` times (A, B, then B, A, ...)."""
    runs: dict[str, list[dict[str, list[float]]]] = {a: [], b: []}
    for k in range(rounds):
        for side in (a, b) if k % 2 == 0 else (b, a):
            runs[side].append(run(side))
    return runs


def report(a: str, b: str, runs: dict[str, list[dict[str, list[float]]]], note: str) -> None:
    """Print the table: per stage, the median over rounds of each side's median and its best, and B/A."""
    print(f"A = {a}\nB = {b}\n{note}\n")
    print("| stage | A median [s] | B median [s] | B / A (medians) | A best [s] | B best [s] | B / A (best) |")
    print("|---|---|---|---|---|---|---|")
    for stage in runs[a][0]:
        am = statistics.median(r[stage][0] for r in runs[a])
        bm = statistics.median(r[stage][0] for r in runs[b])
        ab = min(r[stage][1] for r in runs[a])
        bb = min(r[stage][1] for r in runs[b])
        print(f"| {stage} | {am:.4g} | {bm:.4g} | {bm / am:.3f} | {ab:.4g} | {bb:.4g} | {bb / ab:.3f} |")


def two_sides(argv: list[str], usage: str, repeats: int) -> tuple[str, str, int, int, dict[str, str]] | None:
    """``(A, B, rounds, repeats, options)`` of a command line ``A B [--name=value ...]``; None (usage printed) else."""
    args = [a for a in argv if not a.startswith("--")]
    opts = dict(a.lstrip("-").split("=") for a in argv if a.startswith("--"))
    if len(args) != 2:
        print(usage)
        return None
    return args[0], args[1], int(opts.get("rounds", 4)), int(opts.get("repeats", repeats)), opts


def main(argv: list[str]) -> int:
    parsed = two_sides(argv, __doc__ or "", 9)
    if parsed is None:
        return 2
    a, b, rounds, repeats, opts = parsed
    clock = opts.get("clock", "wall")
    runs = alternate(a, b, rounds, lambda python: _run(python, repeats, clock))
    report(a, b, runs, f"{rounds} rounds, {repeats} timed repeats per process, {clock} clock")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
