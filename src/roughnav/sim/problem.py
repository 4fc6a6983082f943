"""Execution simulation of a :class:`~roughnav.io.problem.Problem`: landmark-aware against landmark-blind.

:func:`simulate_problem` plans the problem twice with
:func:`~roughnav.planning.pipeline.plan_problem` (with its landmarks; without
them and with the uncertainty bounds lifted, :func:`~roughnav.sim.simulate.blind_uncertainty`),
then runs the same seeds on both plans (:func:`~roughnav.sim.simulate.compare`).
``roughnav simulate`` prints and writes its result.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from roughnav.sim.comparison import Comparison, blind_uncertainty, compare
from roughnav.sim.simulate import SimParams

__all__ = ["simulate", "simulate_problem"]


def simulate_problem(
    problem: Any,
    *,
    runs: int = 200,
    seed: int = 0,
    workers: int = 1,
    params: SimParams = SimParams(),
    progress: bool | Callable[[int, int, str], None] = False,
) -> Comparison:
    """Compare landmark-aware and landmark-blind execution of a :class:`~roughnav.io.problem.Problem`.

    Parameters
    ----------
    problem : Problem
        The planning request (terrain, robot, landmarks, start and goal in m and rad, settings).
    runs : int
        Monte Carlo runs per plan [runs].
    seed : int
        Seed of the first run (run i uses the same seed on both plans).
    workers : int
        Processes [processes].
    params : SimParams
        Execution model (noise, controller, goal tolerance in m).
    progress : bool or callable
        Progress on stderr, or a callback ``(done, total, label)``.

    Returns
    -------
    Comparison
        Both Monte Carlos and both plans. A plan that fails raises its
        :class:`~roughnav.errors.NoPathError`.
    """
    from roughnav.planning.pipeline import plan_problem

    aware = plan_problem(problem)
    blind = plan_problem(dataclasses.replace(problem, landmarks=(), uncertainty=blind_uncertainty(problem.uncertainty)))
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
        plan_kwargs={"uncertainty": problem.uncertainty},
        aware_plan=aware,
        blind_plan=blind,
    )


#: ``roughnav.simulate(problem, runs=200, seed=0, ...)``: the library's name for :func:`simulate_problem`.
simulate = simulate_problem
