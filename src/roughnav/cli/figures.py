"""``roughnav figures DIR``: redraw the figures of a finished plan from its ``plan.json``.

Also the figure drawing the other commands share (:func:`plan_figures`).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any

from roughnav.cli._shared import EXIT_OK, Command, Progress

__all__ = ["COMMAND", "arguments", "figure", "plan_figures", "plotting", "run"]

_DESCRIPTION = (
    "Redraw the figures of a finished plan from DIR/plan.json (the terrain is "
    "re-read from its source and checked against the recorded sha256)."
)

_EPILOG = """example:
  roughnav figures results/two-landmarks
"""

#: ``roughnav figures``: name, help line, description and epilog of the subcommand.
COMMAND = Command("figures", "redraw the figures of a finished plan", _DESCRIPTION, _EPILOG)


def plotting() -> Any:
    """The plotting package (imported late: it loads matplotlib)."""
    from roughnav import plotting as package

    return package


def figure(out: FsPath, name: str, written: list[str], draw: Callable[[FsPath], None]) -> None:
    """Draw one figure into ``out / name`` atomically (temporary PNG, then rename), recording it in ``written``."""
    target = out / name
    tmp = out / f".{name}.{os.getpid()}.tmp.png"
    try:
        draw(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    written.append(name)


def plan_figures(out: FsPath, problem: Any, cmap: Any, regions: Any, path: Any, trajectory: Any) -> list[str]:
    """The figures of a plan (terrain, cost map, path, uncertainty, trajectory) into ``out``; the names written."""
    pl = plotting()
    terrain = problem.terrain
    written: list[str] = []
    title = problem.name or FsPath(problem.source).stem
    figure(out, "terrain.png", written, lambda p: pl.plot_terrain(terrain, p, title=f"{title}: terrain"))
    figure(out, "costmap.png", written, lambda p: pl.plot_cost_map(cmap, terrain, p))
    if hasattr(pl, "plot_visibility_regions") and regions:
        figure(out, "visibility.png", written, lambda p: pl.plot_visibility_regions(terrain, regions, p))
    if path is not None and hasattr(pl, "plot_path"):
        q0, q1 = problem.q_start, problem.q_goal
        figure(out, "path.png", written, lambda p: pl.plot_path(path, terrain, regions, p, start=q0, goal=q1))
    if path is not None and hasattr(pl, "plot_path_uncertainty"):
        names = [lm.name for lm in problem.landmarks]
        u = problem.uncertainty
        figure(
            out, "path_uncertainty.png", written, lambda p: pl.plot_path_uncertainty(path, u, p, landmark_names=names)
        )
    if trajectory is not None and hasattr(pl, "plot_trajectory"):
        figure(
            out,
            "trajectory.png",
            written,
            lambda p: pl.plot_trajectory(trajectory, terrain, p, path=path, regions=regions),
        )
    areas = None if trajectory is None else getattr(trajectory, "areas", None)
    if areas and hasattr(pl, "plot_planning_areas"):
        figure(out, "planning_areas.png", written, lambda p: pl.plot_planning_areas(trajectory, terrain, p, path=path))
    return written


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav figures``: read the plan back, draw, print what was written."""
    from roughnav.io.plans import read_plan

    out = FsPath(args.dir)
    rec = read_plan(out, progress.stage)
    written = plan_figures(out, rec.problem, rec.costmap, rec.regions, rec.path, rec.trajectory)
    print(f"roughnav figures: redrew {out}/: {', '.join(written)}")
    return EXIT_OK


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav figures``."""
    p.add_argument("dir", metavar="DIR", help="output directory of roughnav plan (holding plan.json)")
