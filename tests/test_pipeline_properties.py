"""Property tests across the whole pipeline: a plan that keeps every invariant, or NoPathError with a reason.

Random small seeded terrains (:func:`roughnav.synthetic_terrain`, 30–40
cells a side at 0.1–0.2 m), random landmarks and random uncertainty bounds.
Two properties:

* path level (:func:`roughnav.planning.path.api.plan_path`, cheap): 200 examples in
  ``make test``, 2000 in ``make test-long``;
* full pipeline (:func:`roughnav.plan`, path then trajectory with a small
  lattice budget of 1500 expansions): 200 examples in ``make test``, 2000
  in ``make test-long``.

Outcomes allowed: a result meeting every invariant below, or
:class:`NoPathError` whose reason is one of ``blocked``, ``uncertainty``,
``trajectory``, ``budget``; a :class:`ValueError` only when the start or goal
lies on a forbidden cell (a precondition the test states itself). Anything
else fails.

Path invariants: starts at the start cell and ends at the goal cell;
consecutive cells are 8-neighbours and distinct; every I <= I_max and the
goal I <= I_goal_max; :func:`evaluate_path` re-derives Γ, Π and I (relative
1e-9) and finds the path valid. Trajectory invariants: starts exactly at
q_start, ends within the lattice's goal tolerance (dx, dy, dθ) of q_goal,
and every configuration re-placed by :func:`place` is valid.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from roughnav import Robot, synthetic_terrain
from roughnav.cost.costmap import CostParams, cost_map
from roughnav.errors import NoPathError
from roughnav.planning.path import evaluate_path, plan_path
from roughnav.planning.pipeline import plan
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.robot.three_axle.placement import place
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams, distance_stack, visibility_regions

LONG = bool(os.environ.get("ROUGHNAV_LONG"))
PATH_EXAMPLES = 2000 if LONG else 200
PLAN_EXAMPLES = 2000 if LONG else 200
# "localization": the trajectory realizes an uncertainty over a bound (drift along a longer route, a missed fix)
# and no replanning round holds
REASONS = {"blocked", "uncertainty", "trajectory", "budget", "localization"}
_HC = [HealthCheck.too_slow, HealthCheck.data_too_large]


@st.composite
def problems(draw: st.DrawFn, min_cells: int = 30, max_cells: int = 40, res=(0.1, 0.2)) -> dict:
    h = draw(st.integers(min_cells, max_cells))
    w = draw(st.integers(min_cells, max_cells))
    resolution = draw(st.sampled_from(np.round(np.linspace(res[0], res[1], 5), 3).tolist()))
    seed = draw(st.integers(0, 2**16))
    roughness = draw(st.sampled_from([0.0, 0.02, 0.05, 0.1]))
    rocks = draw(st.integers(0, 3))
    t = synthetic_terrain((h, w), resolution, seed=seed, roughness=roughness, rocks=rocks).terrain
    lx, ly = t.size
    margin = 0.25
    xy = st.tuples(st.floats(margin * lx, (1 - margin) * lx), st.floats(margin * ly, (1 - margin) * ly))
    start = draw(xy)
    goal = draw(xy)
    n_lm = draw(st.integers(0, 2))
    landmarks = tuple(
        Landmark(
            draw(st.floats(0.0, lx)),
            draw(st.floats(0.0, ly)),
            name=f"L{i}",
            height=draw(st.sampled_from([0.0, 0.5, 1.5])),
        )
        for i in range(n_lm)
    )
    k = draw(st.sampled_from([0.0, 0.02, 0.05, 0.2]))
    initial = draw(st.sampled_from([0.0, 0.05, 0.1]))
    i_max = draw(st.sampled_from([0.2, 0.5, 1.0, math.inf]))
    goal_max = draw(st.sampled_from([g for g in (0.1, 0.2, 0.4, 1.0, math.inf) if g <= i_max]))
    floor = draw(st.sampled_from([f for f in (0.0, 0.05) if f <= goal_max]))
    if initial > i_max:
        initial = i_max
    # a dilated cost needs a finite I_max (propagate refuses inf; see test_reliability)
    dilate = draw(st.booleans()) and math.isfinite(i_max)
    unc = UncertaintyParams(k=k, initial=initial, max=i_max, goal_max=goal_max, floor=floor, dilate_cost=dilate)
    d_min = draw(st.sampled_from([0.0, 0.5]))
    sensor = SensorParams(d_min=d_min, d_max=draw(st.sampled_from([2.0, 4.0, 10.0])))
    cost = CostParams(slope_max=math.radians(draw(st.sampled_from([15.0, 25.0, 40.0]))))
    return dict(
        terrain=t,
        start=start,
        goal=goal,
        landmarks=landmarks,
        uncertainty=unc,
        sensor=sensor,
        cost=cost,
        mode=draw(st.sampled_from(["exact", "paper"])),
        heuristic=draw(st.booleans()),
        max_labels=draw(st.sampled_from([None, None, 50, 5000])),
    )


def _check_path(path, cmap, dist, pb: dict, start_cell, goal_cell) -> None:
    u: UncertaintyParams = pb["uncertainty"]
    cells = np.asarray(path.cells)
    assert tuple(cells[0]) == tuple(start_cell) and tuple(cells[-1]) == tuple(goal_cell)
    step = np.abs(np.diff(cells, axis=0))
    assert np.all(step.max(axis=1) == 1), "consecutive cells must be distinct 8-neighbours"
    assert np.all(np.isfinite(cmap.cost[cells[:, 0], cells[:, 1]]))
    assert np.all(path.uncertainty <= u.max * (1 + 1e-12) + 1e-12)
    assert path.goal_uncertainty <= u.goal_max * (1 + 1e-12) + 1e-12
    assert path.goal_uncertainty == pytest.approx(path.uncertainty[-1], rel=1e-12, abs=1e-12)
    assert path.total_potential == pytest.approx(path.potential[-1], rel=1e-12, abs=1e-12)
    assert np.all(np.diff(path.potential) >= 0)
    ev = evaluate_path(cells, cmap.cost, pb["terrain"].resolution, dist, pb["sensor"].d_max, u)
    assert ev.valid
    np.testing.assert_allclose(ev.gamma, path.gamma, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ev.potential, path.potential, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ev.uncertainty, path.uncertainty, rtol=1e-9, atol=1e-12)
    assert sum(p.end - p.start for p in path.portions) == len(path)


def _cells(t, pb):
    return t.nearest_cell(*pb["start"]), t.nearest_cell(*pb["goal"])


@settings(max_examples=PATH_EXAMPLES, deadline=None, suppress_health_check=_HC)
@given(pb=problems())
def test_path_is_valid_or_no_path_has_a_reason(pb: dict) -> None:
    t = pb["terrain"]
    cmap = cost_map(t, pb["cost"])
    regions = tuple(visibility_regions(t, cmap, pb["landmarks"], pb["sensor"])) if pb["landmarks"] else ()
    dist = distance_stack(regions) if regions else None
    sc, gc = _cells(t, pb)
    assume(sc != gc)  # start and goal in one cell is refused as bad input (test_reliability)
    forbidden = not (np.isfinite(cmap.cost[sc]) and np.isfinite(cmap.cost[gc]))
    kwargs = dict(
        sensor=pb["sensor"],
        uncertainty=pb["uncertainty"],
        mode=pb["mode"],
        heuristic=pb["heuristic"],
        costmap=cmap,
        regions=regions,
        max_labels=pb["max_labels"],
    )
    if forbidden:
        event("start or goal forbidden")
        with pytest.raises(ValueError, match="forbidden"):
            plan_path(t, pb["start"], pb["goal"], pb["landmarks"], **kwargs)
        return
    try:
        path = plan_path(t, pb["start"], pb["goal"], pb["landmarks"], **kwargs)
    except NoPathError as exc:
        event(f"no path: {exc.reason}")
        assert exc.reason in REASONS - {"trajectory"}, exc.reason
        if exc.reason == "budget":
            assert pb["max_labels"] is not None
        return
    event("path")
    _check_path(path, cmap, dist, pb, sc, gc)


_SMALL_LATTICE = LatticeParams(max_expansions=1500, time_budget=5.0, heading_bins=36, step=0.3)


@settings(max_examples=PLAN_EXAMPLES, deadline=None, suppress_health_check=_HC)
@given(
    pb=problems(min_cells=36, max_cells=40, res=(0.15, 0.2)),
    th=st.tuples(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi)),
)
def test_plan_is_valid_or_no_path_has_a_reason(pb: dict, th: tuple[float, float]) -> None:
    t = pb["terrain"]
    robot = Robot()
    qs = (*pb["start"], th[0])
    qg = (*pb["goal"], th[1])
    sc, gc = _cells(t, pb)
    assume(sc != gc)
    try:
        p = plan(
            t,
            robot,
            pb["landmarks"],
            qs,
            qg,
            cost=pb["cost"],
            sensor=pb["sensor"],
            uncertainty=pb["uncertainty"],
            lattice=_SMALL_LATTICE,
            mode=pb["mode"],
            heuristic=pb["heuristic"],
            max_labels=pb["max_labels"],
        )
    except NoPathError as exc:
        event(
            f"no path: {exc.reason}"
            + (" (start/goal placement)" if exc.reason == "trajectory" and exc.portion is None else "")
        )
        assert exc.reason in REASONS, exc.reason
        return
    event("plan")
    dist = distance_stack(p.regions) if p.regions else None
    _check_path(p.path, p.costmap, dist, pb, sc, gc)
    tr = p.trajectory
    assert (tr.x[0], tr.y[0]) == pytest.approx(qs[:2], abs=1e-9)
    assert math.remainder(tr.theta[0] - qs[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    tol = _SMALL_LATTICE.goal_tolerance
    assert abs(tr.x[-1] - qg[0]) <= tol[0] + 1e-9 and abs(tr.y[-1] - qg[1]) <= tol[1] + 1e-9
    assert abs(math.remainder(tr.theta[-1] - qg[2], 2 * math.pi)) <= tol[2] + 1e-9
    again = place(robot, t, tr.x, tr.y, tr.theta)
    assert np.all(again.valid), np.flatnonzero(~np.asarray(again.valid))
    assert np.all(np.asarray(tr.placement.valid))
    assert np.all(np.isfinite(tr.arc_cost)) and tr.cost == pytest.approx(float(np.sum(tr.arc_cost)), rel=1e-9)


# ---------------------------------------------------------------------- one orchestration path


def test_plan_problem_and_plan_path_stages_are_plan() -> None:
    """plan_problem and plan_path_stages pass every part of the problem on to plan: landmarks, sensor,
    cost, uncertainty and the planner's mode (the built-in example plans in exact mode, not in paper mode)."""
    import dataclasses

    from roughnav import PlannerSettings, Problem, builtin, plan, plan_path_stages, plan_problem

    ex = builtin("two_landmarks")
    parts = dict(cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty)
    pb = Problem(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, **parts)
    a = plan_problem(pb)
    b = plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, **parts)
    assert np.array_equal(a.path.cells, b.path.cells) and a.path.goal_uncertainty == b.path.goal_uncertainty
    assert np.array_equal(a.trajectory.x, b.trajectory.x) and np.array_equal(a.trajectory.theta, b.trajectory.theta)
    stages = plan_path_stages(pb)
    assert stages.path is not None and np.array_equal(stages.path.cells, a.path.cells)
    assert np.array_equal(stages.costmap.cost, a.costmap.cost) and len(stages.regions) == len(ex.landmarks)
    paper = dataclasses.replace(pb, planner=PlannerSettings(mode="paper"))
    with pytest.raises(NoPathError) as mine:
        plan_problem(paper)
    with pytest.raises(NoPathError) as direct:
        plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, mode="paper", **parts)
    assert mine.value.reason == direct.value.reason == "uncertainty"
    assert mine.value.best_goal_uncertainty == direct.value.best_goal_uncertainty > ex.uncertainty.goal_max
    assert plan_path_stages(paper).wavefront.reason == "uncertainty"


def test_plan_path_stages_return_the_wavefront_when_no_path_exists() -> None:
    from roughnav import Problem, Terrain, plan_path_stages, plan_problem
    from roughnav.sensing.uncertainty import UncertaintyParams

    t = Terrain(np.zeros((40, 80)), 0.1)
    u = UncertaintyParams(k=0.2, initial=0.1, max=0.5, goal_max=0.4)  # dead reckoning drifts past I_max
    pb = Problem(t, Robot(), (), (1.5, 2.0, 0.0), (6.5, 2.0, 0.0), uncertainty=u)
    with pytest.raises(NoPathError) as info:
        plan_problem(pb)
    stages = plan_path_stages(pb)
    assert stages.path is None and stages.wavefront.reason == info.value.reason == "uncertainty"
