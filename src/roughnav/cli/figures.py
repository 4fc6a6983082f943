"""``roughnav figures DIR``: redraw the figures of a finished plan from its ``plan.json``.

Also what the other commands share about their outputs: the figure drawing
(:func:`plan_figures`) and the options of the optional outputs
(:func:`output_arguments`, :func:`output_options`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any

from roughnav.cli._shared import EXIT_OK, Command, Progress
from roughnav.errors import InputError
from roughnav.io.atomic import atomic_path
from roughnav.io.outputs import OutputOptions, PlanOutputs, write_figures
from roughnav.io.ros import DEFAULT_FRAME_ID, DEFAULT_SPEED, DEFAULT_TURN_RATE

__all__ = [
    "COMMAND",
    "arguments",
    "failure_figures",
    "figure",
    "output_arguments",
    "output_options",
    "plan_figures",
    "run",
]

_DESCRIPTION = (
    "Redraw the figures of a finished plan from DIR/plan.json (the terrain is "
    "re-read from its source and checked against the recorded sha256)."
)

_EPILOG = """example:
  roughnav figures results/two-landmarks
"""

#: ``roughnav figures``: name, help line, description and epilog of the subcommand.
COMMAND = Command("figures", "redraw the figures of a finished plan", _DESCRIPTION, _EPILOG)


def _agg() -> None:
    """The command line writes figures to files only: matplotlib's Agg backend, for this process."""
    import matplotlib

    matplotlib.use("Agg")


def figure(out: FsPath, name: str, written: list[str], draw: Callable[[FsPath], object]) -> None:
    """Draw one figure into ``out / name`` atomically (temporary PNG, then rename), recording it in ``written``."""
    _agg()
    with atomic_path(out / name) as tmp:
        draw(tmp)
    written.append(name)


def plan_figures(out: FsPath, problem: Any, cmap: Any, regions: Any, path: Any, trajectory: Any) -> list[str]:
    """The registered figures of a plan (:data:`roughnav.io.outputs.FORMATS`) into ``out``; the names written."""
    _agg()
    return write_figures(out, PlanOutputs(problem, None, cmap, regions, path, trajectory))


def failure_figures(out: FsPath, problem: Any, error: Any) -> list[str]:
    """The figures of a plan that found no path: the terrain and the wavefront with its closest approach.

    Parameters
    ----------
    out : path
        The output folder.
    problem : Problem
        The problem planned.
    error : NoPathError
        The failure (its ``wavefront``, when the path search ran).

    Returns
    -------
    list of str
        The names written.
    """
    _agg()
    return write_figures(out, PlanOutputs(problem, wavefront=getattr(error, "wavefront", None)))


def output_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the optional outputs (``--layers``, ``--nav2``) and of the pose lists."""
    g = p.add_argument_group("GIS and ROS outputs (docs/outputs.md)")
    g.add_argument(
        "--layers",
        action="store_true",
        help="also write layers.tif (elevation, slope, roughness, cost as float32 GeoTIFF bands) "
        "and visibility.tif (one uint8 band per landmark)",
    )
    g.add_argument(
        "--nav2", action="store_true", help="also write costmap.pgm and costmap.yaml, a Nav2 map_server map of the cost"
    )
    g.add_argument(
        "--frame-id",
        default=DEFAULT_FRAME_ID,
        metavar="NAME",
        help=f"frame_id of trajectory_poses.yaml/.json (default: {DEFAULT_FRAME_ID})",
    )
    g.add_argument(
        "--pose-speed",
        type=float,
        default=DEFAULT_SPEED,
        metavar="M_PER_S",
        help=f"speed along the arcs that times the poses [m/s] (default: {DEFAULT_SPEED:g})",
    )
    g.add_argument(
        "--pose-turn-rate",
        type=float,
        default=DEFAULT_TURN_RATE,
        metavar="RAD_PER_S",
        help=f"turn rate of a turn on the spot that times the poses [rad/s] (default: {DEFAULT_TURN_RATE:g})",
    )


def output_options(args: argparse.Namespace) -> OutputOptions:
    """The :class:`~roughnav.io.outputs.OutputOptions` of parsed :func:`output_arguments` (checked: InputError)."""
    extras = {name for name in ("layers", "nav2") if getattr(args, name)}
    return OutputOptions(frozenset(extras), args.frame_id, args.pose_speed, args.pose_turn_rate)


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav figures``: read the plan back, draw, print what was written."""
    from roughnav.io.plans import read_plan

    out = FsPath(args.dir)
    if not (out / "plan.json").exists() and (out / "simulate.json").is_file():
        raise InputError(
            f"{out}: a roughnav simulate folder (simulate.json, no plan.json); its figures are drawn by "
            "roughnav simulate (run it again, or give the folder of a roughnav plan)"
        )
    rec = read_plan(out, progress.stage)
    written = plan_figures(out, rec.problem, rec.costmap, rec.regions, rec.path, rec.trajectory)
    print(f"roughnav figures: redrew {out}/: {', '.join(written)}")
    return EXIT_OK


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav figures``."""
    p.add_argument("dir", metavar="DIR", help="output directory of roughnav plan (holding plan.json)")
