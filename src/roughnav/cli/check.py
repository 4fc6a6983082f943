"""``roughnav check PROBLEM.toml``: validate and summarise a problem without planning."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from roughnav.cli import _shared
from roughnav.cli._shared import EXIT_NO_PATH, EXIT_OK, Command, Progress, budget_arguments, check_budgets, load_problem

__all__ = ["COMMAND", "arguments", "run"]

_DESCRIPTION = (
    "Validate a problem file and summarise it: map size and resolution, landmarks, "
    "the memory and time planning would take, start and goal placement validity. "
    "Exit 0 when usable, 1 when the start or the goal cannot be used, 2 on a mistake "
    "in the file or when planning would be refused (over the memory bound or the "
    "stage time limit: checked before the cost map is built)."
)

_EPILOG = """example:
  roughnav check examples/real-terrain/problem.toml
"""

#: ``roughnav check``: name, help line, description and epilog of the subcommand.
COMMAND = Command("check", "validate and summarise a problem file without planning", _DESCRIPTION, _EPILOG)


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav check``: the problem's summary, then whether its start and goal can be used."""
    from roughnav.cost.costmap import cost_map
    from roughnav.planning.endpoints import validate_endpoints

    problem = load_problem(args.problem)
    ends = validate_endpoints(problem.terrain, problem.q_start, problem.q_goal)
    lines = _summary(problem, args)
    # what plan would refuse, check refuses too, before the cost map (whose plane fit is one of the guarded stages)
    check_budgets(problem, args)
    progress.stage("cost map")
    cmap = cost_map(problem.terrain, problem.cost)
    end_lines, status = _endpoint_lines(ends, cmap, problem.robot)
    lines += end_lines
    lines.append(_drift_line(problem))
    lines.append("result       " + ("ok" if status == EXIT_OK else "the start or the goal cannot be used (exit 1)"))
    progress.close()
    print("\n".join(lines))
    return status


def _summary(problem: Any, args: argparse.Namespace) -> list[str]:
    """Problem, terrain, landmarks, memory and time lines."""
    from roughnav.planning.budget import estimate_problem_memory, estimate_problem_work, memory_limit_mb, time_limit_s

    t = problem.terrain
    spec = problem.terrain_spec
    xmin, xmax, ymin, ymax = (_shared.coord(v, t.resolution) for v in t.extent)
    lines = [
        f"problem      {problem.source}" + (f" ({problem.name})" if problem.name else ""),
        f"terrain      {spec.source}: {t.shape[1]} x {t.shape[0]} cells at {t.resolution:g} m "
        f"({t.size[0]:g} m x {t.size[1]:g} m; x in [{xmin}, {xmax}], y in [{ymin}, {ymax}] m), "
        f"{100.0 * float(t.known.mean()):.0f} % known, CRS {t.crs or 'none'}",
    ]
    for lm in problem.landmarks:
        x, y, z = lm.position(t)
        at = f"{_shared.coord(x, t.resolution)}, {_shared.coord(y, t.resolution)}"
        lines.append(f"landmark     {lm.name!r} at ({at}, {z:.2f}) m: on the map")
    if not problem.landmarks:
        lines.append("landmarks    none (dead reckoning only)")
    est = estimate_problem_memory(problem)
    limit = memory_limit_mb(args.memory_limit_mb)
    lines.append(f"memory       planning needs about {est.describe()}; limit {limit:g} MiB")
    works = estimate_problem_work(problem)
    lines.append(
        "time         "
        + ", ".join(f"{w.stage} about {w.seconds:.2g} s" for w in works)
        + f" (estimates at this machine's calibrated rates); limit {time_limit_s(args.time_limit_s):g} s per stage"
    )
    return lines


def _endpoint_lines(ends: Any, cmap: Any, robot: Any) -> tuple[list[str], int]:
    """One line each for the start and the goal (placement, cost); exit 1 when either cannot be used."""
    pl = ends.placement(robot)
    status = EXIT_OK
    lines = []
    for i, (what, q, gamma) in enumerate(zip(("start", "goal"), (ends.start, ends.goal), ends.costs(cmap))):
        at = f"{_shared.coord(q[0], ends.terrain.resolution)}, {_shared.coord(q[1], ends.terrain.resolution)}"
        where = f"{what:<12} ({at}) m, heading {math.degrees(q[2]):.1f} deg:"
        if bool(np.asarray(pl.valid)[i]):
            text = (
                f"placement valid (tilt {math.degrees(float(np.asarray(pl.tilt)[i])):.1f} deg, tip-over margin "
                f"{math.degrees(float(np.asarray(pl.tipover_margin)[i])):.1f} deg)"
            )
        else:
            text = f"placement INVALID ({robot.describe_reason(int(np.asarray(pl.reason)[i]))})"
            status = EXIT_NO_PATH
        if math.isfinite(gamma):
            text += f", cost Γ = {gamma:.2f}"
        else:
            text += ", on a FORBIDDEN cell of the cost map"
            status = EXIT_NO_PATH
        lines.append(f"{where} {text}")
    return lines, status


def _drift_line(problem: Any) -> str:
    """How far dead reckoning alone goes before I_max."""
    u = problem.uncertainty
    qs, qg = problem.q_start, problem.q_goal
    return (
        f"distance     {math.dist(qs[:2], qg[:2]):.1f} m start to goal; dead reckoning alone would reach "
        f"I_max = {u.max:g} m after about "
        + (f"{(u.max - u.initial) / u.k:.1f} m on Γ = 1 ground" if u.k > 0 else "never (k = 0)")
    )


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav check``."""
    p.add_argument("problem", metavar="PROBLEM.toml", help="the problem file")
    budget_arguments(p)
