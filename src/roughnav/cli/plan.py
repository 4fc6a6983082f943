"""``roughnav plan PROBLEM.toml``: plan a problem file and write the outputs and figures."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path as FsPath
from typing import Any

from roughnav._kernels.clock import compile_seconds
from roughnav.cli._shared import (
    EXIT_NO_PATH,
    EXIT_OK,
    Command,
    Progress,
    budget_arguments,
    check_budgets,
    load_problem,
    no_path_text,
    one_line,
)
from roughnav.cli.figures import failure_figures, output_arguments, output_options, plan_figures
from roughnav.errors import NoPathError
from roughnav.io.transaction import output_folder, problem_reads
from roughnav.planning.pipeline import plan_problem

__all__ = ["COMMAND", "arguments", "run"]

_DESCRIPTION = (
    "Plan a problem file: path, then trajectory. Writes plan.json, path.csv, "
    "trajectory.csv, plan.geojson, plan.gpkg, trajectory_poses.yaml/.json and the figures into DIR "
    "(--layers: the GeoTIFF layers too; --nav2: a Nav2 map of the cost)."
)

_EPILOG = """example:
  roughnav plan examples/two-landmarks/problem.toml --out results/two-landmarks
      plans the example and writes plan.json, path.csv, trajectory.csv, plan.geojson, plan.gpkg,
      trajectory_poses.yaml/.json and PNGs
  roughnav plan examples/two-landmarks/problem.toml --out results/two-landmarks --layers --nav2
      adds layers.tif, visibility.tif (QGIS) and costmap.pgm/.yaml (ros2 run nav2_map_server map_server)

exit codes: 0 planned, 1 no path (reason printed; plan.json records it), 2 bad input
"""

#: ``roughnav plan``: name, help line, description and epilog of the subcommand.
COMMAND = Command("plan", "plan a problem file and write the outputs", _DESCRIPTION, _EPILOG)


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav plan``: refuse over the memory bound or the time limit, plan, write, draw, summarise."""
    from roughnav.io import outputs as rio

    options = output_options(args)  # bad output options: exit 2 before any work
    progress.stage(f"reading {args.problem}")
    problem = load_problem(args.problem, args.mode)
    if problem.terrain_spec.reprojected:
        progress.stage(f"terrain: {problem.terrain_spec.reprojected}")
    # refuse up front (nothing written) a problem whose planning would exceed the memory bound or the time limit
    est = check_budgets(problem, args)
    progress.stage(f"memory estimate {est.describe()}")
    out = FsPath(args.out)
    # every output goes to a staging folder, swapped in for --out when all are written (io/transaction.py)
    with output_folder(out, reads=problem_reads(problem), known=rio.output_names()) as stage:
        return _plan_into(args, progress, problem, options, out, stage)


def _plan_into(
    args: argparse.Namespace, progress: Progress, problem: Any, options: Any, out: FsPath, stage: FsPath
) -> int:
    """Plan ``problem`` and write every output into ``stage`` (which becomes ``out``); the exit code."""
    from roughnav.io import outputs as rio

    t = problem.terrain
    progress.stage(f"planning on {t.shape[1]} x {t.shape[0]} cells ({problem.planner.mode} mode)")
    t0, c0 = time.perf_counter(), compile_seconds()
    try:
        result = plan_problem(
            problem, memory_limit_mb=args.memory_limit_mb, time_limit_s=args.time_limit_s, progress=progress.event
        )
    except NoPathError as exc:
        elapsed, compiled = time.perf_counter() - t0, compile_seconds() - c0
        doc = rio.failure_document(problem, exc, timings=not args.no_timings, elapsed=elapsed, compiled=compiled)
        rio.write_json(stage / "plan.json", doc)
        if not args.no_figures:
            failure_figures(stage, problem, exc)
        progress.close()
        if args.json:
            sys.stdout.write(rio.dumps_json(doc))
        print(f"roughnav: no path: {no_path_text(exc)}: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_NO_PATH
    progress.stage(f"writing {out}/")
    written = rio.write_outputs(stage, problem, result, timings=not args.no_timings, options=options)
    if not args.no_figures:
        progress.stage("figures")
        written += plan_figures(stage, problem, result.costmap, result.regions, result.path, result.trajectory)
    progress.close()
    if args.json:
        sys.stdout.write((stage / "plan.json").read_text(encoding="utf-8"))
    else:
        print(summary(problem, result, out, written))
    return EXIT_OK


def summary(problem: Any, result: Any, out: FsPath, written: list[str]) -> str:
    """The few lines ``roughnav plan`` prints: path, portions, trajectory, timings, files."""
    path, tr = result.path, result.trajectory
    kinds = " | ".join(", ".join(sorted(p.landmarks)) or "dead reckoning" for p in path.portions)
    lines = [
        f"roughnav plan: {problem.name or problem.source}",
        f"  path         {len(path)} cells, {path.length:.1f} m, Π = {path.total_potential:.1f} m, "
        f"goal uncertainty {path.goal_uncertainty:.3f} m ({problem.planner.mode} mode)",
        f"  portions     {kinds}",
        f"  trajectory   {len(tr)} configurations, {tr.distance_travelled:.1f} m driven, cost {tr.cost:.1f} m",
        "  timings      " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items()),
        f"  wrote        {out}/: {', '.join(written)}",
    ]
    if problem.terrain_spec.reprojected:  # the CRS roughnav chose (or was told) for a file not in metres
        lines.insert(1, f"  terrain      {problem.terrain_spec.reprojected}")
    return "\n".join(lines)


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav plan``."""
    p.add_argument("problem", metavar="PROBLEM.toml", help="the problem file (see docs/problem-format.md)")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.add_argument(
        "--mode", choices=("exact", "paper"), default=None, help="path-planning mode (overrides [planner] mode)"
    )
    p.add_argument("--no-figures", action="store_true", help="write the data files only")
    p.add_argument("--json", action="store_true", help="print plan.json on stdout instead of the summary")
    p.add_argument(
        "--no-timings",
        action="store_true",
        help="leave the wall-clock timings out of plan.json (byte-identical output for the same input)",
    )
    budget_arguments(p)
    output_arguments(p)
