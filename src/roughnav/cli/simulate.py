"""``roughnav simulate PROBLEM.toml``: landmark-aware against landmark-blind execution of a problem.

:func:`simulate_command` is what ``roughnav simulate PROBLEM.toml [--runs N]
[--out DIR] [--seed S] [--workers W]`` runs: it calls
:func:`roughnav.sim.problem.simulate_problem` (both plans, the same seeds on
each), writes ``simulate.json`` and three figures into DIR and prints both
success rates and the calibration of each plan's realized uncertainty
(:func:`roughnav.sim.results.calibration`).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from os import PathLike
from pathlib import Path as FsPath
from typing import Any

from roughnav.cli._shared import EXIT_OK, Command, Progress, load_problem
from roughnav.errors import InputError
from roughnav.io.transaction import output_folder, problem_reads
from roughnav.planning.budget import check_simulation_memory
from roughnav.sim.problem import simulate_problem

__all__ = ["COMMAND", "arguments", "run", "simulate_command", "simulate_problem"]

_DESCRIPTION = (
    "Plan PROBLEM.toml with its landmarks and without them (uncertainty bounds lifted), "
    "execute each plan N times on the same seeds (odometry drift, landmark fixes, EKF, "
    "pure pursuit) and print both success rates and how often the true position "
    "error exceeds the realized uncertainty I(s). Writes simulate.json and figures "
    "into DIR."
)

_EPILOG = """example:
  roughnav simulate examples/two-landmarks/problem.toml --runs 200 --out results/simulate/two-landmarks
"""

#: ``roughnav simulate``: name, help line, description and epilog of the subcommand.
COMMAND = Command(
    "simulate", "simulate executions of the landmark-aware and landmark-blind plans", _DESCRIPTION, _EPILOG
)


def simulate_command(
    problem: Any,
    runs: int,
    out_dir: str | PathLike[str],
    seed: int = 0,
    workers: int = 1,
    progress: bool | Callable[[int, int, str], None] = True,
    figures: bool = True,
) -> int:
    """Run ``roughnav simulate``: both Monte Carlos, ``simulate.json``, figures, a summary on stdout.

    Parameters
    ----------
    problem : Problem
        The planning request.
    runs : int
        Runs per plan [runs].
    out_dir : path-like
        Output directory (created).
    seed : int
        Monte Carlo seed.
    workers : int
        Processes [processes].
    progress : bool or callable
        Progress on stderr, or a callback ``(done, total, label)`` of the runs
        (:func:`roughnav.sim.runs.monte_carlo`).
    figures : bool
        Write ``simulate_fans.png``, ``simulate_error.png`` and ``simulate_calibration.png``.

    Returns
    -------
    int
        Exit code: 0 (both plans simulated). A failed plan raises
        :class:`~roughnav.errors.NoPathError` (the CLI maps it to exit 1).
    """
    from roughnav.io import outputs as rio
    from roughnav.sim.results import calibration

    out = FsPath(out_dir)
    # every output goes to a staging folder, swapped in for --out when all are written (io/transaction.py)
    with output_folder(out, reads=problem_reads(problem), known=rio.output_names()) as stage:
        if progress is True:
            print(
                f"roughnav: planning the landmark-aware and the landmark-blind plan, then {runs} runs each",
                file=sys.stderr,
            )
        t0 = time.perf_counter()
        cmp = simulate_problem(problem, runs=runs, seed=seed, workers=workers, progress=progress)
        doc = cmp.to_dict()
        doc["problem"] = getattr(problem, "source", "")
        doc["runs"] = int(runs)
        rio.write_json(stage / "simulate.json", doc)
        written = ["simulate.json"]
        pairs = [("landmark-aware", cmp.aware), ("landmark-blind", cmp.blind)]
        calib = [(name, calibration(mc)) for name, mc in pairs]
        if figures:
            from roughnav.plotting.simulate import plot_calibration, plot_error_growth, plot_execution_fans

            plot_execution_fans(pairs, stage / "simulate_fans.png")
            plot_error_growth(pairs, stage / "simulate_error.png")
            plot_calibration(calib, stage / "simulate_calibration.png")
            written += ["simulate_fans.png", "simulate_error.png", "simulate_calibration.png"]
        if isinstance(progress, Progress):
            progress.close()
        for (name, mc), (_, cal) in zip(pairs, calib):
            print(f"{name}: {mc.summary.line()}")
            print(f"{name}: {cal.line()}")
        print(
            f"goal tolerance {cmp.aware.summary.goal_tolerance:g} m, seed {seed}, "
            f"{time.perf_counter() - t0:.1f} s; wrote {', '.join(str(out / w) for w in written)}"
        )
        return EXIT_OK


def run(args: argparse.Namespace, progress: Progress) -> int:
    """Run ``roughnav simulate`` from its arguments (``--workers`` > 1: one Dask cluster for both Monte Carlos)."""
    from contextlib import nullcontext

    from roughnav.batch.engine import open_client

    if args.runs < 1:
        raise InputError(f"--runs must be a positive number of runs, got {args.runs}")
    if args.workers < 1:
        raise InputError(f"--workers must be a positive number of processes, got {args.workers}")
    check_simulation_memory(args.runs)  # before planning: a run count whose results cannot fit is refused at once
    progress.stage(f"reading {args.problem}")
    problem = load_problem(args.problem)
    progress.stage("planning the landmark-aware and the landmark-blind plan")
    with open_client(args.workers) if args.workers > 1 else nullcontext():  # stopped on SIGINT and SIGTERM too
        return simulate_command(
            problem,
            args.runs,
            args.out,
            seed=args.seed,
            workers=args.workers,
            progress=progress if progress.enabled else False,
            figures=not args.no_figures,
        )


def arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``roughnav simulate``."""
    p.add_argument("problem", metavar="PROBLEM.toml", help="the problem file")
    p.add_argument("--runs", type=int, default=200, metavar="N", help="runs per plan (default: 200)")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (default: 0)")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="worker processes of a local Dask cluster, at most one per core (default: 1, in this process)",
    )
    p.add_argument("--no-figures", action="store_true", help="write simulate.json only")
