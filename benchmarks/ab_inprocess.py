"""A/B of the cost map and the dilated cost of two source trees of roughnav in one process, interleaved.

Usage: ``python benchmarks/ab_inprocess.py SRC_A [SRC_B] [--pairs=N] [--clock=cpu|wall]``, where
each SRC is the ``src`` folder of a checkout (SRC_B defaults to this checkout's) and the
interpreter has the dependencies of both. Tree A is imported first, its kernels are compiled
(or loaded from their numba cache) on the benchmark's terrain, and its modules are renamed
out of the way; tree B is then imported as ``roughnav``. Each stage then runs as N pairs,
A then B, then B then A, alternating, timed with ``time.process_time`` (the CPU time of
every thread of the process) or the wall clock: both sides see the same load on a shared
machine at nearly the same moment, which ``benchmarks/ab.py`` (fresh processes in turn)
cannot give. The terrain and parameters are those of ``ab.py`` (1024² synthetic rover
terrain, default ``CostParams``, Γ(P, I) up to 2 m); the two cost maps are checked equal.

Only functions both trees export at the top level are called (``synthetic_terrain``,
``CostParams``, ``cost_map``, ``dilate_cost``), so A can be the commit before the
restructuring (a07ccb2) or any later one.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path


def main(argv: list[str]) -> int:
    args = [a for a in argv if not a.startswith("--")]
    opts = dict(a.lstrip("-").split("=") for a in argv if a.startswith("--"))
    if not 1 <= len(args) <= 2:
        print(__doc__)
        return 2
    src_a = args[0]
    src_b = args[1] if len(args) == 2 else str(Path(__file__).resolve().parent.parent / "src")
    pairs = int(opts.get("pairs", 40))
    clock = time.process_time if opts.get("clock", "cpu") == "cpu" else time.perf_counter

    def terrain(rn):  # either tree's module
        return rn.synthetic_terrain((1024, 1024), 0.1, seed=1024, roughness=0.05, rocks=128).terrain

    sys.path.insert(0, src_a)
    import roughnav as a  # the first tree

    ta, pa = terrain(a), a.CostParams()
    ca = a.cost_map(ta, pa)  # compiled (or loaded from the cache) before its modules are renamed
    a.dilate_cost(ca, None, 2.0)
    for name in [k for k in sys.modules if k == "roughnav" or k.startswith("roughnav.")]:
        sys.modules["_a_" + name] = sys.modules.pop(name)
    sys.path[0] = src_b
    import roughnav as b  # the second tree

    tb, pb = terrain(b), b.CostParams()
    cb = b.cost_map(tb, pb)
    if not (a.__file__.startswith(src_a) and b.__file__.startswith(src_b)):
        raise SystemExit(f"imported {a.__file__} and {b.__file__}")
    if not (ca.cost == cb.cost).all():
        raise SystemExit("the two cost maps differ")
    stages = {
        "cost_map 1024²": (lambda: a.cost_map(ta, pa), lambda: b.cost_map(tb, pb)),
        "dilate_cost 1024², I_max 2 m": (lambda: a.dilate_cost(ca, None, 2.0), lambda: b.dilate_cost(cb, None, 2.0)),
    }
    kind = "cpu" if clock is time.process_time else "wall"
    print(f"A = {src_a}\nB = {src_b}\n{pairs} interleaved pairs per stage, {kind} clock\n")
    print("| stage | A median [s] | B median [s] | B / A (medians) | A best [s] | B best [s] | B / A (best) |")
    print("|---|---|---|---|---|---|---|")
    for name, (fa, fb) in stages.items():
        fa()
        fb()
        ra: list[float] = []
        rb: list[float] = []
        for k in range(pairs):
            for fn, out in ((fa, ra), (fb, rb)) if k % 2 == 0 else ((fb, rb), (fa, ra)):
                t0 = clock()
                fn()
                out.append(clock() - t0)
        am, bm = statistics.median(ra), statistics.median(rb)
        best_a, best_b = min(ra), min(rb)
        print(f"| {name} | {am:.4g} | {bm:.4g} | {bm / am:.3f} | {best_a:.4g} | {best_b:.4g} | {best_b / best_a:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
