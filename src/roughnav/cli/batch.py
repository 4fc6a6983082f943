"""``roughnav batch PROBLEM.toml QUERIES.csv --out DIR``: many starts and goals on one site, on Dask."""

from __future__ import annotations

import argparse
from pathlib import Path as FsPath
from typing import Any

from roughnav.cli._shared import EXIT_NO_PATH, EXIT_OK, Command, Progress, budget_arguments, load_problem
from roughnav.cli.figures import output_arguments, output_options
from roughnav.errors import InputError

__all__ = ["COMMAND", "arguments", "run"]

_DESCRIPTION = (
    "Plan every start and goal of QUERIES.csv on the site of PROBLEM.toml (its terrain, robot, landmarks and "
    "parameters; its own start and goal are not planned). The cost map, the dilated cost and the visibility "
    "regions are computed once and shared; each query is one task on Dask (a local cluster of one worker "
    "process per core, or the scheduler of --scheduler). Writes DIR/<name>/ (plan.json, path.csv, "
    "trajectory.csv, plan.geojson, ... as roughnav plan without figures), DIR/summary.csv and "
    "DIR/summary.geojson, all at once when every query is done (DIR is replaced whole; one that holds the "
    "inputs or files roughnav did not write is refused). QUERIES.csv columns: name,start_x_m,start_y_m,"
    "start_theta_deg,goal_x_m,goal_y_m,goal_theta_deg (thetas optional, default 0)."
)

_EPILOG = """example:
  roughnav batch examples/two-landmarks/problem.toml examples/two-landmarks/queries.csv --out results/batch
      plans the queries on two worker processes (one per core) and writes results/batch/<name>/ and the summary
  roughnav batch PROBLEM.toml QUERIES.csv --out DIR --scheduler tcp://127.0.0.1:8786
      plans on a running cluster (dask scheduler; dask worker tcp://127.0.0.1:8786 on each machine)

exit codes: 0 every query planned, 1 some had no path (summary.csv says why), 2 bad input (nothing planned)
"""

#: ``roughnav batch``: name, help line, description and epilog of the subcommand.
COMMAND = Command("batch", "plan many starts and goals on one site, in parallel (Dask)", _DESCRIPTION, _EPILOG)


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav batch``: check everything, plan every query, write the folders and the summary."""
    from roughnav.batch import plan_many

    options = output_options(args)  # bad output options: exit 2 before any work
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers and --scheduler exclude each other (the scheduler's cluster has its workers)")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be a positive number of processes, got {args.workers}")
    progress.stage(f"reading {args.problem}")
    problem = load_problem(args.problem)

    progress.stage("site layers: cost map, dilated cost, visibility regions")

    def report(done: int, total: int, result: Any) -> None:
        progress.count("queries", done, total, "queries")

    batch = plan_many(
        problem,
        args.queries,
        args.scheduler,
        workers=args.workers,
        out=args.out,
        timings=not args.no_timings,
        options=options,
        memory_limit_mb=args.memory_limit_mb,
        time_limit_s=args.time_limit_s,
        progress=report,
    )
    progress.close()
    print(summary(batch, FsPath(args.out)))
    return EXIT_OK if batch.all_planned else EXIT_NO_PATH


def summary(batch: Any, out: FsPath) -> str:
    """The few lines ``roughnav batch`` prints: counts, the queries without a path, timings, files."""
    failed = [r for r in batch.results if r.status != "planned"]
    n = len(batch.results)
    lines = [
        f"roughnav batch: {n} queries on {batch.problem.name or batch.problem.source}: "
        f"{n - len(failed)} planned, {len(failed)} without a path",
    ]
    lines += [f"  no path      {r.name}: {r.reason}" for r in failed]
    site = ", ".join(f"{k} {v:.2f} s" for k, v in batch.site_timings.items())
    lines.append(f"  site         {site} (once, shared)")
    lines.append(f"  planned      on {batch.workers} worker(s) in {batch.seconds:.1f} s")
    lines.append(f"  wrote        {out}/: summary.csv, summary.geojson and {n} query folders")
    return "\n".join(lines)


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav batch``."""
    p.add_argument("problem", metavar="PROBLEM.toml", help="the site: a problem file (see docs/problem-format.md)")
    p.add_argument("queries", metavar="QUERIES.csv", help="one start and goal a line (columns: see above)")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes of the local cluster, at most one per core (default: one per core; 1: plan in "
        "this process, without Dask)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="plan on the running Dask cluster of this scheduler (e.g. tcp://127.0.0.1:8786) instead",
    )
    p.add_argument(
        "--no-timings",
        action="store_true",
        help="leave the wall-clock timings out of plan.json and summary.csv (the same bytes for the same input, "
        "whatever the worker count)",
    )
    budget_arguments(p)
    output_arguments(p)
