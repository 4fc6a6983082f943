"""A small real plan for the output tests, independent of the trajectory planner's search.

The path comes from the real path planner on a small terrain; the
"trajectory" is the path's cells re-placed with the real placement (one
configuration per path cell), which is all the writers need.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roughnav.io.problem import Problem
from roughnav.planning.pipeline import Plan, plan_path_stages
from roughnav.planning.trajectory.api import PortionStats, Trajectory
from roughnav.planning.trajectory.realized import realized_uncertainty
from roughnav.robot.three_axle.placement import place


def small_problem_dict(terrain_file: str) -> dict:
    return {
        "name": "small",
        "terrain": {"source": terrain_file, "resolution_m": 0.1},
        "landmarks": [{"name": "mast", "x_m": 4.0, "y_m": 3.0, "height_m": 0.8}],
        "sensor": {"d_max_m": 4.0},
        "uncertainty": {"k_m_per_m": 0.05, "initial_m": 0.1, "max_m": 1.0, "goal_max_m": 0.6, "floor_m": 0.1},
        "start": {"x_m": 1.5, "y_m": 1.5, "theta_deg": 0.0},
        "goal": {"x_m": 6.5, "y_m": 4.5, "theta_deg": 30.0},
    }


def fake_plan(problem: Problem) -> Plan:
    t = problem.terrain
    stages = plan_path_stages(problem)  # the real cost map, visibility regions and propagation
    cm, regions, wf = stages.costmap, stages.regions, stages.wavefront
    path = wf.path
    assert path is not None
    x, y = path.x, path.y
    th = np.arctan2(np.gradient(y), np.gradient(x))
    pl = place(problem.robot, t, x, y, th)
    m = len(x)
    portion = np.zeros(m, dtype=np.int64)
    for k, p in enumerate(path.portions):
        portion[p.start : p.end] = k
    landmark = np.array([names[0] if names else "" for names in path.landmarks])
    nan = np.full(m, np.nan)
    steps = np.hypot(np.diff(x), np.diff(y))
    tr = Trajectory(
        x=x,
        y=y,
        theta=th,
        placement=pl,
        landmark=landmark,
        pan=np.where(landmark != "", 0.1, nan),
        tilt=np.where(landmark != "", 0.05, nan),
        distance=np.where(landmark != "", 2.0, nan),
        portion=portion,
        control=np.zeros(m - 1, dtype=np.int64),
        curvature=np.zeros(m - 1),
        length=steps,
        turn=np.zeros(m - 1),
        arc_cost=steps,
        hidden_fraction=np.zeros(m - 1),
        cost=float(steps.sum()),
        portions=tuple(PortionStats(p.landmarks, 10, 0.01, 100, 0, 1.0, 0.0, 50) for p in path.portions),
    )
    real = realized_uncertainty(
        t, cm, problem.robot, tr, problem.landmarks, sensor=problem.sensor, uncertainty=problem.uncertainty
    )
    tr = dataclasses.replace(tr, uncertainty=real.uncertainty)
    timings = {"costmap": 0.1, "visibility": 0.01, "propagation": 0.02, "trajectory": 0.3, "total": 0.5}
    return Plan(
        t,
        problem.robot,
        problem.landmarks,
        problem.q_start,
        problem.q_goal,
        cm,
        regions,
        wf,
        path,
        tr,
        timings,
        problem.cost,
        problem.sensor,
        problem.uncertainty,
        problem.lattice,
        "exact",
        real,
    )


def flat_hill(shape=(60, 80), res=0.1) -> np.ndarray:
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w] * res
    return 0.3 * np.exp(-((xx - 4.0) ** 2 + (yy - 3.0) ** 2) / (2 * 0.6**2))
