"""Path planning of the examples under each localization rule: Π, goal I, feasibility, time.

Usage: ``python benchmarks/localization.py PROBLEM.toml [RULE ...]`` where a
RULE is ``per_cell``, ``distance:SPACING`` or ``conservative:SPACING``
(SPACING in metres; ``conservative:0`` is per cell and conservative). The
cost map and the visibility regions are computed once; each rule then runs
the path search alone (``propagation`` is its wall time on this machine).
"""

from __future__ import annotations

import dataclasses
import sys
import time

from roughnav.cost.costmap import cost_map
from roughnav.errors import NoPathError
from roughnav.io.problem import Problem
from roughnav.planning.path import plan_wavefront
from roughnav.sensing.visibility import visibility_regions


def rule_params(rule: str) -> dict[str, object]:
    """The UncertaintyParams fields of a RULE argument."""
    name, _, spacing = rule.partition(":")
    if name == "per_cell":
        return {"localization": "per_cell", "conservative": False}
    s = float(spacing or 1.0)
    base = {"localization": "distance", "fix_spacing": s} if s > 0 else {"localization": "per_cell"}
    return {**base, "conservative": name == "conservative"}


def main(argv: list[str]) -> None:
    pb = Problem.load(argv[0])
    rules = argv[1:] or ["per_cell", "distance:1.0"]
    cmap = cost_map(pb.terrain, pb.cost)
    regions = tuple(visibility_regions(pb.terrain, cmap, pb.landmarks, pb.sensor)) if pb.landmarks else ()
    print(f"{argv[0]}: {len(regions)} regions")
    for rule in rules:
        u = dataclasses.replace(pb.uncertainty, **rule_params(rule))
        t0 = time.perf_counter()
        try:
            wf = plan_wavefront(
                pb.terrain,
                pb.q_start,
                pb.q_goal,
                pb.landmarks,
                sensor=pb.sensor,
                uncertainty=u,
                costmap=cmap,
                regions=regions,
                mode=pb.planner.mode,
                max_labels=pb.planner.max_labels,
            )
        except NoPathError as e:  # pragma: no cover - reported, not raised
            print(rule, "error", e)
            continue
        dt = time.perf_counter() - t0
        if wf.path is None:
            print(f"{rule:18s} infeasible ({wf.reason}), best goal I {wf.best_goal_uncertainty:.3f} m, {dt:.1f} s")
        else:
            p = wf.path
            print(
                f"{rule:18s} Π {p.total_potential:.2f} m, length {p.length:.2f} m, goal I "
                f"{p.goal_uncertainty:.3f} m, max I {float(p.uncertainty.max()):.3f} m, labels {wf.labels}, {dt:.1f} s"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
