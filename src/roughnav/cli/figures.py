"""``roughnav figures DIR``: redraw the figures of a finished plan from its ``plan.json``.

Also the figure drawing the other commands share (:func:`plan_figures`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any

from roughnav.cli._shared import EXIT_OK, Command, Progress
from roughnav.io.atomic import atomic_path
from roughnav.io.outputs import PlanOutputs, write_figures

__all__ = ["COMMAND", "arguments", "figure", "plan_figures", "run"]

_DESCRIPTION = (
    "Redraw the figures of a finished plan from DIR/plan.json (the terrain is "
    "re-read from its source and checked against the recorded sha256)."
)

_EPILOG = """example:
  roughnav figures results/two-landmarks
"""

#: ``roughnav figures``: name, help line, description and epilog of the subcommand.
COMMAND = Command("figures", "redraw the figures of a finished plan", _DESCRIPTION, _EPILOG)


def figure(out: FsPath, name: str, written: list[str], draw: Callable[[FsPath], None]) -> None:
    """Draw one figure into ``out / name`` atomically (temporary PNG, then rename), recording it in ``written``."""
    with atomic_path(out / name) as tmp:
        draw(tmp)
    written.append(name)


def plan_figures(out: FsPath, problem: Any, cmap: Any, regions: Any, path: Any, trajectory: Any) -> list[str]:
    """The registered figures of a plan (:data:`roughnav.io.outputs.FORMATS`) into ``out``; the names written."""
    return write_figures(out, PlanOutputs(problem, None, cmap, regions, path, trajectory))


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
