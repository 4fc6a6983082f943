"""``roughnav demo``: the built-in two-landmark example (paper §5) end to end, with figures and a summary."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from roughnav.cli._shared import EXIT_NO_PATH, EXIT_OK, Command, Progress, no_path_text, one_line
from roughnav.cli.figures import figure, output_arguments, output_options, plan_figures
from roughnav.errors import NoPathError
from roughnav.io.transaction import output_folder

__all__ = ["COMMAND", "arguments", "demo_problem", "run"]

_DESCRIPTION = "Plan the built-in two-landmark example (paper §5) and draw its figures."

_EPILOG = """example:
  roughnav demo --out results
      plans the built-in two-landmark example and writes its figures into results/
"""

#: ``roughnav demo``: name, help line, description and epilog of the subcommand.
COMMAND = Command("demo", "plan the built-in example and draw its figures", _DESCRIPTION, _EPILOG)


def demo_problem() -> tuple[Any, Any]:
    """The built-in example and its :class:`~roughnav.io.problem.Problem` (same as examples/two-landmarks)."""
    from roughnav.io.builtin import two_landmarks
    from roughnav.io.problem import PlannerSettings, Problem, TerrainSpec
    from roughnav.robot.three_axle.robot import Robot

    ex = two_landmarks()
    problem = Problem(
        ex.terrain,
        getattr(ex, "robot", None) or Robot(),
        ex.landmarks,
        ex.start,
        ex.goal,
        cost=ex.cost,
        sensor=ex.sensor,
        uncertainty=ex.uncertainty,
        planner=PlannerSettings(),
        terrain_spec=TerrainSpec("builtin:two_landmarks"),
        source="builtin:two_landmarks",
        name="two-landmarks (roughnav demo)",
        description=ex.description,
    )
    return ex, problem


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav demo``: plan with and without the landmarks, write, draw, summarise."""
    from roughnav.io import outputs as rio

    options = output_options(args)
    out = FsPath(args.out)
    # every output goes to a staging folder, swapped in for --out when all are written (io/transaction.py)
    with output_folder(out, known=rio.output_names()) as stage:
        return _demo_into(progress, options, out, stage)


def _demo_into(progress: Progress, options: Any, out: FsPath, stage: FsPath) -> int:
    """Plan the built-in example with and without its landmarks into ``stage`` (which becomes ``out``)."""
    from roughnav.io import outputs as rio
    from roughnav.planning.path import plan_path
    from roughnav.planning.pipeline import plan_path_stages, plan_problem

    written: list[str] = []

    progress.stage("building the built-in example two_landmarks")
    ex, problem = demo_problem()
    progress.stage("planning with the landmarks")
    result = failure = None
    try:
        result = plan_problem(problem, progress=progress.event)
        stages: Any = result
    except NoPathError as exc:  # the trajectory failed (or worse): keep the path-planning figures
        failure = exc
        stages = plan_path_stages(problem)
    cmap, regions, path, aware = stages.costmap, stages.regions, stages.path, stages.wavefront

    progress.stage("path planning without the landmarks (dead reckoning only, paper Fig. 6-b)")
    t0 = time.perf_counter()
    blind: Any = None
    try:
        blind = plan_path(
            problem.terrain, ex.start, ex.goal, (), costmap=cmap, sensor=ex.sensor, uncertainty=ex.uncertainty
        )
    except NoPathError as exc:
        blind = exc
    t_blind = time.perf_counter() - t0

    if result is not None:
        progress.stage(f"writing {out}/")
        written += rio.write_outputs(stage, problem, result, timings=True, options=options)
    elif failure is not None:
        rio.write_json(stage / "plan.json", rio.failure_document(problem, failure))
        written.append("plan.json")
    progress.stage("figures")
    written += plan_figures(stage, problem, cmap, regions, path, result.trajectory if result is not None else None)
    blind_wf = getattr(blind, "wavefront", None) if isinstance(blind, NoPathError) else None
    from roughnav import plotting as pl  # late: it loads matplotlib

    if blind_wf is not None and aware is not None:
        figure(
            stage,
            "wavefronts.png",
            written,
            lambda p: pl.plot_wavefronts(
                blind_wf,
                aware,
                problem.terrain,
                p,
                regions=regions,
                start=ex.start,
                goal=ex.goal,
                uncertainty=ex.uncertainty,
            ),
        )
    progress.close()
    lines = _summary(ex, problem, cmap, regions, blind, t_blind, path)
    lines += _outcome(result, failure)
    lines.append(f"  wrote        {out}/: {', '.join(written)}")
    print("\n".join(lines))
    return EXIT_OK if result is not None else EXIT_NO_PATH


def _summary(ex: Any, problem: Any, cmap: Any, regions: Any, blind: Any, t_blind: float, path: Any) -> list[str]:
    """The example, its cost map and landmarks, the landmark-blind outcome and the landmark-aware path."""
    terrain, u = problem.terrain, problem.uncertainty
    lines = [
        f"roughnav demo: {ex.description}",
        f"  terrain      {terrain.shape[1]} x {terrain.shape[0]} cells at {terrain.resolution:g} m "
        f"({terrain.size[0]:g} m x {terrain.size[1]:g} m)",
        f"  start/goal   ({ex.start[0]:g}, {ex.start[1]:g}) -> ({ex.goal[0]:g}, {ex.goal[1]:g}) m, "
        f"{math.dist(ex.start[:2], ex.goal[:2]):.1f} m apart",
        f"  uncertainty  k = {u.k:g} m/m, I_max = {u.max:g} m, I_goal_max = {u.goal_max:g} m",
        f"  cost map     {100.0 * float(cmap.traversable.mean()):.0f} % of the cells traversable",
    ]
    for lm, reg in zip(problem.landmarks, regions):
        lines.append(
            f"  landmark     {lm.name!r} at ({lm.x:.1f}, {lm.y:.1f}) m: visible from {int(reg.mask.sum())} cells"
        )
    if isinstance(blind, NoPathError):
        best = blind.best_goal_uncertainty
        lines.append(
            f"  no landmarks NO PATH ({blind.reason}): "
            + (
                f"best goal uncertainty {best:.3f} m"
                if math.isfinite(best)
                else "the wavefront never reaches the goal within I_max"
            )
            + f", {blind.expanded} labels expanded ({t_blind:.2f} s)"
        )
    elif blind is not None:
        lines.append(f"  no landmarks path found, goal uncertainty {blind.goal_uncertainty:.3f} m")
    if path is not None:
        kinds = " | ".join(", ".join(sorted(p.landmarks)) or "dead reckoning" for p in path.portions)
        lines.append(
            f"  landmarks    path of {len(path)} cells, {path.length:.1f} m, Π = {path.total_potential:.1f} m, "
            f"goal uncertainty {path.goal_uncertainty:.3f} m"
        )
        lines.append(f"  portions     {kinds}")
    return lines


def _outcome(result: Any, failure: NoPathError | None) -> list[str]:
    """The trajectory and timings of the plan, or why it failed."""
    if result is not None:
        tr = result.trajectory
        n_valid = int(np.count_nonzero(np.asarray(tr.placement.valid)))
        return [
            f"  trajectory   {len(tr)} configurations, {tr.distance_travelled:.1f} m driven, "
            f"cost {tr.cost:.1f} m, {n_valid} of {len(tr)} placements valid",
            "  timings      " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items()),
        ]
    if failure is not None:
        return [f"  plan         NO PATH: {no_path_text(failure)}: {one_line(str(failure))}"]
    return []


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav demo``."""
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    output_arguments(p)
