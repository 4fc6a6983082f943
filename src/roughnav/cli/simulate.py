"""The ``roughnav simulate`` command: landmark-aware against landmark-blind execution of a problem.

:func:`simulate_command` is what ``roughnav simulate PROBLEM.toml [--runs N]
[--out DIR] [--seed S] [--workers W]`` runs: it plans the problem twice (with
its landmarks; without them and with the uncertainty bounds lifted), runs the
same seeds on both plans, writes ``simulate.json`` and two figures into DIR
and prints both success rates.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from os import PathLike
from pathlib import Path as FsPath
from typing import Any

from roughnav.sim.simulate import Comparison, SimParams, compare

__all__ = ["simulate_command", "simulate_problem"]


def simulate_problem(
    problem: Any,
    *,
    runs: int = 200,
    seed: int = 0,
    workers: int = 1,
    params: SimParams = SimParams(),
    progress: bool | Callable[[int, int, str], None] = False,
) -> Comparison:
    """Compare landmark-aware and landmark-blind execution of a :class:`~roughnav.problem.Problem`.

    Parameters
    ----------
    problem : Problem
    runs, seed, workers, params, progress
        See :func:`roughnav.simulate.monte_carlo`.

    Returns
    -------
    Comparison

    Raises
    ------
    NoPathError
        When a plan fails.
    """
    kw = dict(cost=problem.cost, sensor=problem.sensor, uncertainty=problem.uncertainty, lattice=problem.lattice)
    planner = getattr(problem, "planner", None)
    if planner is not None:
        kw.update(mode=planner.mode, heuristic=planner.heuristic, max_labels=planner.max_labels)
    return compare(
        problem.terrain,
        problem.robot,
        problem.landmarks,
        problem.q_start,
        problem.q_goal,
        runs=runs,
        seed=seed,
        params=params,
        workers=workers,
        progress=progress,
        plan_kwargs=kw,
    )


def simulate_command(
    problem: Any,
    runs: int,
    out_dir: str | PathLike[str],
    seed: int = 0,
    workers: int = 1,
    progress: bool = True,
    figures: bool = True,
) -> int:
    """Run ``roughnav simulate``: both Monte Carlos, ``simulate.json``, figures, a summary on stdout.

    Parameters
    ----------
    problem : Problem
    runs : int
        Runs per plan.
    out_dir : path-like
        Output directory (created).
    seed : int
    workers : int
        Processes.
    progress : bool
        Progress on stderr.
    figures : bool
        Write ``simulate_fans.png`` and ``simulate_error.png``.

    Returns
    -------
    int
        Exit code: 0 (both plans simulated). A failed plan raises
        :class:`~roughnav.errors.NoPathError` (the CLI maps it to exit 1).
    """
    from roughnav.io import outputs as rio

    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if progress:
        print(
            f"roughnav: planning the landmark-aware and the landmark-blind plan, then {runs} runs each", file=sys.stderr
        )
    t0 = time.perf_counter()
    cmp = simulate_problem(problem, runs=runs, seed=seed, workers=workers, progress=progress)
    doc = cmp.to_dict()
    doc["problem"] = getattr(problem, "source", "")
    doc["runs"] = int(runs)
    rio.write_json(out / "simulate.json", doc)
    written = ["simulate.json"]
    if figures:
        from roughnav.plotting.simulate import plot_error_growth, plot_execution_fans

        pairs = [("landmark-aware", cmp.aware), ("landmark-blind", cmp.blind)]
        plot_execution_fans(pairs, out / "simulate_fans.png")
        plot_error_growth(pairs, out / "simulate_error.png")
        written += ["simulate_fans.png", "simulate_error.png"]
    print(f"landmark-aware: {cmp.aware.summary.line()}")
    print(f"landmark-blind: {cmp.blind.summary.line()}")
    print(
        f"goal tolerance {cmp.aware.summary.goal_tolerance:g} m, seed {seed}, "
        f"{time.perf_counter() - t0:.1f} s; wrote {', '.join(str(out / w) for w in written)}"
    )
    return 0
