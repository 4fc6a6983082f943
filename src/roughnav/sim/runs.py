"""Simulated executions of a plan: one run, and many over a pool of processes.

:func:`simulate_run` drives the compiled step loop (:mod:`roughnav.sim.kernel`)
once on a prepared :class:`~roughnav.sim.scenario.Scenario` and checks the
run: every true pose is placed (:func:`~roughnav.robot.three_axle.placement.place`,
one batched call) and every fix is re-checked from the exact sensor pose
(:meth:`~roughnav.sensing.sensor.SensorModel.sight`, the planner's test).
:func:`monte_carlo` repeats runs over the worker processes of a Dask
cluster (:mod:`roughnav.batch.engine`, the engine ``roughnav batch`` plans
on: the scenario sent once to every worker, chunks of runs as tasks), run i
seeded with child i of ``np.random.SeedSequence(seed)``, so results do not
depend on the number of processes.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import Landmark
from roughnav.sim import kernel as K
from roughnav.sim.results import _OUTCOMES, MonteCarlo, Outcome, RunResult, summarize
from roughnav.sim.scenario import Scenario, scenario
from roughnav.sim.simulate import SimParams, rayleigh_factor

__all__ = ["monte_carlo", "simulate_run"]


_Outputs = tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.float64],
]


def _draw(
    sc: Scenario, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The run's random inputs, in this order: the biases, the initial error, the step noise.

    Returns ``(q_true, q_est, P0, bias, noise)``: the true and estimated
    start pose, the filter's initial covariance, the slip and drift ratios
    and the standard normals of every step.
    """
    p = sc.params
    cq = rayleigh_factor(p.quantile)
    sig0 = float(p.initial_noise) * sc.initial / cq
    sth0 = float(p.initial_noise) * p.heading_initial
    bias = rng.standard_normal(2) * (float(p.odometry_noise) * sc.k / cq)
    e0 = rng.standard_normal(3) * np.array([sig0, sig0, sth0])
    noise = rng.standard_normal((sc.max_steps, 3 + 2 * len(sc.landmarks)))
    t0 = np.asarray(sc.trajectory.x[0]), np.asarray(sc.trajectory.y[0]), np.asarray(sc.trajectory.theta[0])
    q_est = np.array([float(t0[0]), float(t0[1]), float(t0[2])])
    q_true = q_est + e0
    P0 = np.diag([max(sig0, 1e-6) ** 2, max(sig0, 1e-6) ** 2, max(sth0, 1e-6) ** 2])
    return q_true, q_est, P0, bias, noise


def _execute(sc: Scenario, draw: tuple[NDArray[np.float64], ...]) -> tuple[int, int, _Outputs]:
    """The compiled step loop on the scenario with the random inputs of :func:`_draw`.

    Returns (steps recorded, outcome code, output arrays).
    """
    args, outs = kernel_args(sc, *draw)
    kernel: Callable[..., tuple[int, int]] = K.run_kernel  # numba's Dispatcher takes any arguments
    n, code = kernel(*args)
    return int(n), int(code), outs


def kernel_args(
    sc: Scenario,
    q_true: NDArray[np.float64],
    q_est: NDArray[np.float64],
    P0: NDArray[np.float64],
    bias: NDArray[np.float64],
    noise: NDArray[np.float64],
) -> tuple[tuple[Any, ...], _Outputs]:
    """The arguments of :func:`roughnav.sim.kernel.run_kernel` for one run, and its output arrays among them.

    ``q_true``, ``q_est``: true and estimated start poses (x [m], y [m], θ [rad]); ``P0``: the
    filter's initial covariance [m², rad²]; ``bias``: slip and lateral drift ratios; ``noise``:
    the standard normals of the run (see the kernel).
    """
    S = sc.max_steps
    outs: _Outputs = (
        np.empty((S, 3)),
        np.empty((S, 3)),
        np.empty(S, np.int64),
        np.empty(S),
        np.empty(S, np.int64),
        np.empty(S),
        np.empty(S),
    )
    layers = (sc.gamma, sc.elevation, sc.normal, sc.plane_height, sc.landmark_xyz)
    dense = tuple(np.ascontiguousarray(sc.dense[:, c]) for c in range(3))
    return (*layers, *dense, sc.mask, *sc.legs, q_true, q_est, P0, bias, noise, sc.prm, *outs), outs


def _confirmed(sc: Scenario, placement: Any, fix: NDArray[np.int64]) -> int:
    """How many of the fixes the exact placements' sensors see: the planner's sight test (range, head limits,
    line of sight, :meth:`~roughnav.sensing.sensor.SensorModel.sight`), one landmark at a time."""
    valid = np.asarray(placement.valid, dtype=bool)
    axes = np.asarray(placement.sensor_axes, dtype=np.float64)
    sensor = sc.sensor.position(placement.origin, axes)
    confirmed = 0
    for m in range(len(sc.landmarks)):  # a few landmarks
        steps = np.flatnonzero((fix >> m) & 1)
        if steps.size:
            seen = sc.sensor.sight(sc.terrain, sensor[steps], axes[steps], valid[steps], [sc.landmark_xyz[m]])[0]
            confirmed += int(seen.sum())
    return confirmed


def _run(sc: Scenario, index: int, seed_seq: np.random.SeedSequence) -> RunResult:
    """Run ``index`` of the scenario, seeded with ``seed_seq``, and its checks."""
    from scipy.spatial import cKDTree

    from roughnav.robot.three_axle.placement import place

    # 1) the random inputs and the step loop
    n, code, (out_true, out_est, out_idx, out_dist, out_fix, out_nees, _) = _execute(
        sc, _draw(sc, np.random.default_rng(seed_seq))
    )
    tr = out_true[:n].copy()
    es = out_est[:n].copy()
    fix = out_fix[:n].copy()
    outcome = _OUTCOMES[code]

    # 2) batched checks on the whole run: placements of every true pose, fixes from the exact sensor pose
    pl = place(sc.robot, sc.terrain, tr[:, 0], tr[:, 1], tr[:, 2])
    valid = np.asarray(pl.valid, dtype=bool)
    reasons = np.asarray(pl.reason, dtype=np.int64)
    confirmed = _confirmed(sc, pl, fix)

    # 3) the result
    dev = cKDTree(sc.dense[:, :2]).query(tr[:, :2])[0]
    final_error = float(math.hypot(tr[-1, 0] - sc.q_goal[0], tr[-1, 1] - sc.q_goal[1]))
    err = np.hypot(tr[:, 0] - es[:, 0], tr[:, 1] - es[:, 1])
    reached = final_error <= sc.goal_tolerance
    all_valid = bool(valid.all())
    return RunResult(
        index=index,
        outcome=outcome,
        success=bool(reached and all_valid and outcome is Outcome.DONE),
        reached=bool(reached),
        all_valid=all_valid,
        invalid_poses=int((~valid).sum()),
        invalid_reasons=int(np.bitwise_or.reduce(reasons)) if reasons.size else 0,
        final_error=final_error,
        final_estimate_error=float(err[-1]),
        max_deviation=float(dev.max()),
        fixes=int(np.count_nonzero(fix)),
        fixes_confirmed=confirmed,
        distance=float(out_dist[n - 1]),
        true=tr,
        estimate=es,
        travelled=out_dist[:n].copy(),
        error=err,
        predicted=sc.predicted[out_idx[:n]],
        nees=out_nees[:n].copy(),
        fix=fix,
        followed=out_idx[:n].copy(),
    )


def _scenario_of(
    plan_or_scenario: Any,
    params: SimParams,
    landmarks: Sequence[Landmark] | None,
    goal_tolerance: float | None,
    sensor: SensorModel | None,
) -> Scenario:
    """A prepared scenario as it is, or the scenario of a plan."""
    if isinstance(plan_or_scenario, Scenario):
        return plan_or_scenario
    return scenario(plan_or_scenario, params, landmarks=landmarks, goal_tolerance=goal_tolerance, sensor=sensor)


def simulate_run(
    plan_or_scenario: Any,
    seed: int | np.random.SeedSequence = 0,
    params: SimParams = SimParams(),
    *,
    landmarks: Sequence[Landmark] | None = None,
    sensor: SensorModel | None = None,
) -> RunResult:
    """Simulate one execution of a plan's trajectory.

    Parameters
    ----------
    plan_or_scenario : Plan or Scenario
        A plan (prepared with ``params``, ``landmarks`` and ``sensor``) or a
        prepared :class:`~roughnav.sim.scenario.Scenario` (then those are
        ignored).
    seed : int or SeedSequence
        Seed of the run's random generator.
    params : SimParams
        The simulation's knobs (units on :class:`~roughnav.sim.simulate.SimParams`).
    landmarks : sequence of Landmark, optional
        Landmarks in the world (positions [m]); see
        :func:`~roughnav.sim.scenario.scenario`.
    sensor : SensorModel, optional
        Range [m], margin [m], mast height [m] and head limits [rad];
        default: the plan's sensor on the plan's robot.

    Returns
    -------
    RunResult

    Examples
    --------
    >>> from roughnav.io.builtin import two_landmarks  # doctest: +SKIP
    >>> from roughnav import plan, Robot  # doctest: +SKIP
    >>> ex = two_landmarks()  # doctest: +SKIP
    >>> p = plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, sensor=ex.sensor,
    ...          uncertainty=ex.uncertainty)  # doctest: +SKIP
    >>> simulate_run(p, seed=1).success  # doctest: +SKIP
    True
    """
    sc = _scenario_of(plan_or_scenario, params, landmarks, None, sensor)
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    return _run(sc, 0, ss)


def _worker_chunk(sc: Scenario, items: list[tuple[int, np.random.SeedSequence]]) -> list[RunResult]:
    """The runs ``items`` (index, seed) of the scenario: one task on a worker process."""
    try:  # one process per core: no nested threads in the placement kernel
        import numba

        numba.set_num_threads(1)
    except Exception:  # pragma: no cover - numba without threading layer
        pass
    return [_run(sc, i, ss) for i, ss in items]


def _default_progress(done: int, total: int, label: str) -> None:
    sys.stderr.write(f"\rsimulate{(' ' + label) if label else ''}: {done}/{total} runs")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def monte_carlo(
    plan_or_scenario: Any,
    runs: int = 200,
    seed: int = 0,
    params: SimParams = SimParams(),
    *,
    workers: int = 1,
    progress: bool | Callable[[int, int, str], None] = False,
    label: str = "",
    landmarks: Sequence[Landmark] | None = None,
    goal_tolerance: float | None = None,
    sensor: SensorModel | None = None,
) -> MonteCarlo:
    """Repeat simulated executions of a plan and summarise them.

    Parameters
    ----------
    plan_or_scenario : Plan or Scenario
    runs : int
        Number of runs (>= 1).
    seed : int
        Run i is seeded with child i of ``np.random.SeedSequence(seed)``:
        results do not depend on ``workers``.
    params : SimParams
    workers : int
        Worker processes [processes] of a local Dask cluster (capped at the
        cores; the client of an enclosing
        :func:`roughnav.batch.engine.open_client` block when one is open);
        1 runs in this process.
    progress : bool or callable
        True: a counter on stderr; a callable gets ``(done, total, label)``.
    label : str
        Name shown with the progress.
    landmarks, goal_tolerance, sensor
        Landmarks in the world (positions [m]), the goal tolerance [m] and
        the sensor model; see :func:`~roughnav.sim.scenario.scenario`.

    Returns
    -------
    MonteCarlo

    Raises
    ------
    TypeError
        If ``runs`` or ``workers`` is not a whole number (``runs=2.7`` is refused, not run twice).
    ValueError
        If ``runs`` or ``workers`` is below 1.
    """
    for key, v in (("runs", runs), ("workers", workers)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{key} must be a whole number, got {v!r}")
        if v < 1:
            raise ValueError(f"{key} must be >= 1, got {v!r}")
    t_start = time.perf_counter()
    sc = _scenario_of(plan_or_scenario, params, landmarks, goal_tolerance, sensor)
    seeds = np.random.SeedSequence(int(seed)).spawn(int(runs))
    items = list(enumerate(seeds))
    report: Callable[[int, int, str], None] | None
    report = _default_progress if progress is True else (progress if callable(progress) else None)
    results: list[RunResult] = []
    if int(workers) == 1:
        for i, ss in items:
            results.append(_run(sc, i, ss))
            if report is not None and ((i + 1) % 10 == 0 or i + 1 == len(items)):
                report(i + 1, len(items), label)
    else:
        from roughnav.batch.engine import client_for, map_tasks

        nchunks = min(len(items), 8 * int(workers))
        chunks = [items[j::nchunks] for j in range(nchunks)]
        # worker processes started by spawn, not fork: the compiled kernels may run OpenMP threads here
        with client_for(int(workers)) as client:
            done = 0
            for _, part in map_tasks(client, _worker_chunk, sc, chunks):
                results.extend(part)
                done += len(part)
                if report is not None:
                    report(done, len(items), label)
        results.sort(key=lambda r: r.index)
    return MonteCarlo(
        tuple(results), summarize(results, sc.goal_tolerance), sc, int(seed), time.perf_counter() - t_start
    )
