"""Tests of trajectory planning along a path (roughnav.trajplan, roughnav.planner)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.sparse
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from roughnav import Terrain
from roughnav.cost.costmap import CostParams, cost_map
from roughnav.errors import NoPathError
from roughnav.io.builtin import two_landmarks
from roughnav.planning.path import Path, Portion
from roughnav.planning.pipeline import plan
from roughnav.planning.trajectory.api import evaluate_trajectory, plan_trajectory
from roughnav.planning.trajectory.area import planning_area
from roughnav.planning.trajectory.lattice import LatticeParams, arc_sample_count, arc_samples, wrap_angle
from roughnav.robot.three_axle.placement import place
from roughnav.robot.three_axle.robot import Robot
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams, line_of_sight
from roughnav.terrain.synthetic import synthetic_terrain

ROBOT = Robot()
LATTICE = LatticeParams()


# ---------------------------------------------------------------------- problem builders
def polyline_path(terrain: Terrain, points, uncertainty: float, portions) -> Path:
    """A hand-made Path along a polyline of world points, 8-connected cells, constant uncertainty.

    ``portions``: (start, end or None, landmark names) half-open index ranges.
    """
    cells = []
    for (xa, ya), (xb, yb) in itertools.pairwise(points):
        ra, ca = terrain.nearest_cell(xa, ya)
        rb, cb = terrain.nearest_cell(xb, yb)
        n = max(abs(rb - ra), abs(cb - ca))
        cells += [(round(ra + (rb - ra) * k / n), round(ca + (cb - ca) * k / n)) for k in range(n)]
    cells.append(terrain.nearest_cell(*points[-1]))
    cells = np.array(cells, dtype=np.int64)
    x, y = terrain.index_to_world(cells[:, 0], cells[:, 1])
    n = len(cells)
    step = np.r_[0.0, np.hypot(np.diff(x), np.diff(y))]
    names = [()] * n
    por = []
    for a, b, lms in portions:
        b = n if b is None else b
        por.append(Portion(a, b, frozenset(lms)))
        names[a:b] = [tuple(sorted(lms))] * (b - a)
    return Path(
        cells,
        x,
        y,
        np.ones(n),
        np.cumsum(step),
        np.full(n, uncertainty),
        tuple(names),
        tuple(por),
        float(step.sum()),
        uncertainty,
        terrain.resolution,
    )


def flat(shape, res=0.1) -> Terrain:
    return Terrain(np.zeros(shape), res)


def ridge_problem():
    """Flat ground, a 0.87 m ridge along y = 7 m, a low post behind it at (6, 9.5, 0.5).

    From the rover's sensor (1.2 m up) the ridge hides the post when the rover
    stands south of y ≈ 4.75 m and not north of it. The path runs at y = 4.4 m,
    on the hidden side; its middle portion tracks the post.
    """
    z = np.zeros((100, 120))
    ys = 0.1 * np.arange(100)
    z[np.abs(ys - 7.0) <= 0.1, :] = 0.87
    t = Terrain(z, 0.1)
    post = Landmark(6.0, 9.5, z=0.5, name="post")
    sensor = SensorParams(d_min=0.5, d_max=10.0, margin=0.3)
    return t, post, sensor


def sees(terrain, sensor, pl, landmark) -> np.ndarray:
    """Independent visibility test from placements: the head on its mount, range, pan/tilt limits, line of sight."""
    target = np.asarray(landmark.position(terrain))
    mount = np.array([sensor.mount_x, sensor.mount_y, sensor.mount_height])
    head = pl.origin + np.einsum("k,...kj->...j", mount, pl.sensor_axes)
    v = target - head
    f = np.einsum("...k,...k", v, pl.sensor_axes[..., 0, :])
    left = np.einsum("...k,...k", v, pl.sensor_axes[..., 1, :])
    up = np.einsum("...k,...k", v, pl.sensor_axes[..., 2, :])
    d = np.linalg.norm(v, axis=-1)
    pan = np.arctan2(left, f)
    tilt = np.arctan2(up, np.hypot(f, left))
    ok = (
        (d >= sensor.d_min)
        & (d <= sensor.d_max)
        & (np.abs(pan) <= sensor.pan_limit)
        & (tilt >= sensor.tilt_min)
        & (tilt <= sensor.tilt_max)
    )
    return ok & line_of_sight(terrain, head, target, margin=sensor.margin)


# ---------------------------------------------------------------------- the contract suite
def check_contract(terrain, costmap, path, traj, q_start, q_goal, landmarks, sensor, params):
    res = terrain.resolution
    # starts at q_start
    assert np.allclose([traj.x[0], traj.y[0]], q_start[:2], atol=1e-12)
    assert abs(float(wrap_angle(traj.theta[0] - q_start[2]))) < 1e-12
    # ends within tolerance of q_goal
    dx, dy, dth = params.goal_tolerance
    assert abs(traj.x[-1] - q_goal[0]) <= dx + 1e-9 and abs(traj.y[-1] - q_goal[1]) <= dy + 1e-9
    assert abs(float(wrap_angle(traj.theta[-1] - q_goal[2]))) <= dth + 1e-9
    # every configuration valid when re-placed
    pl = place(ROBOT, terrain, traj.x, traj.y, traj.theta)
    assert pl.valid.all()
    assert np.array_equal(traj.placement.valid, pl.valid) and np.allclose(traj.placement.z, pl.z)
    # consecutive configurations at most one arc length apart
    assert np.all(np.hypot(np.diff(traj.x), np.diff(traj.y)) <= params.step + 1e-9)
    # portions in order, all of them
    assert np.all(np.diff(traj.portion) >= 0) and traj.portion[-1] == len(path.portions) - 1
    assert len(traj.portions) == len(path.portions)
    # landmark portions: the tracked landmark is visible, except where the penalty was paid
    by_name = {lm.name: lm for lm in landmarks}
    hidden_at = np.r_[0.0, traj.hidden_fraction]  # hidden fraction of the arc ending at each configuration
    for k, por in enumerate(path.portions):
        sel = np.flatnonzero(traj.portion == k)
        sel = sel[sel > 0]
        if por.landmarks:
            tracked = traj.landmark[sel]
            assert np.all((tracked != "") | (hidden_at[sel] > 0))
            for name in set(tracked) - {""}:
                idx = sel[tracked == name]
                assert set(tracked) <= set(por.landmarks) | {""}
                assert sees(terrain, sensor, pl, by_name[name])[idx].all()
                assert np.all(np.isfinite(traj.pan[idx]) & (np.abs(traj.pan[idx]) <= sensor.pan_limit))
                assert np.all(traj.distance[idx] <= sensor.d_max)
            stats = traj.portions[k]
            arcs = sel - 1
            assert np.isclose(stats.hidden_fraction, traj.hidden_fraction[arcs].mean() if arcs.size else 0.0)
        else:
            assert np.all(traj.landmark[sel] == "")
            assert np.all(traj.hidden_fraction[sel - 1] == 0.0)
        # the last configuration of a portion sees the next portion's landmark
        if k + 1 < len(path.portions) and path.portions[k + 1].landmarks:
            last = int(np.flatnonzero(traj.portion == k)[-1])
            seen = [sees(terrain, sensor, pl, by_name[n])[last] for n in path.portions[k + 1].landmarks]
            assert any(seen)
    # recomputed cost equals the reported cost (independently, from the arcs' samples and the cost map)
    cost = np.where(np.isfinite(costmap.cost), costmap.cost, params.forbidden_cost).clip(1.0, params.forbidden_cost)
    cnt = arc_sample_count(traj.length, traj.turn, res, ROBOT.bounding_radius)
    for i in range(len(traj) - 1):
        xs, ys, ts = arc_samples(
            traj.x[i], traj.y[i], traj.theta[i], traj.curvature[i], traj.length[i], traj.turn[i], int(cnt[i])
        )
        # the arc ends at the next configuration
        assert math.hypot(xs[-1] - traj.x[i + 1], ys[-1] - traj.y[i + 1]) < 1e-9
        assert abs(float(wrap_angle(ts[-1] - traj.theta[i + 1]))) < 1e-9
        r, c = terrain.nearest_cell(xs, ys)
        u, dt = traj.length[i], traj.turn[i]
        base = (abs(u) * (params.backward_penalty if u < 0 else 1.0) + params.spot_turn_penalty * abs(dt)) * cost[
            r, c
        ].mean()
        expect = base * (1 + params.visibility_weight * traj.hidden_fraction[i])
        assert math.isclose(traj.arc_cost[i], expect, rel_tol=1e-9, abs_tol=1e-12)
    assert math.isclose(traj.cost, traj.arc_cost.sum(), rel_tol=1e-12)
    ev = evaluate_trajectory(terrain, costmap, ROBOT, traj, landmarks, path, sensor=sensor, params=params)
    assert ev.valid.all() and ev.end_error.max() < 1e-9
    assert np.allclose(ev.hidden_fraction, traj.hidden_fraction, atol=1e-12)
    assert math.isclose(ev.cost, traj.cost, rel_tol=1e-9)


@pytest.fixture(scope="module")
def builtin():
    return two_landmarks()


@pytest.mark.parametrize("mode, unc", [("exact", {}), ("paper", {"max": 1.3, "goal_max": 1.0})])
def test_contract_builtin_example(builtin, mode, unc):
    ex = builtin
    u = UncertaintyParams(**{**ex.uncertainty.__dict__, **unc})
    p = plan(
        ex.terrain,
        ROBOT,
        ex.landmarks,
        ex.start,
        ex.goal,
        cost=ex.cost,
        sensor=ex.sensor,
        uncertainty=u,
        lattice=LATTICE,
        mode=mode,
    )
    assert any(por.landmarks for por in p.path.portions)
    check_contract(ex.terrain, p.costmap, p.path, p.trajectory, ex.start, ex.goal, ex.landmarks, ex.sensor, LATTICE)
    assert set(p.timings) == {"costmap", "visibility", "propagation", "trajectory", "total"}
    assert p.timings["total"] >= p.timings["trajectory"] > 0
    tracked = set(p.trajectory.landmark) - {""}
    assert tracked and tracked <= {lm.name for lm in ex.landmarks}


@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_contract_rough_terrain_dead_reckoning(mode):
    syn = synthetic_terrain((100, 140), 0.1, seed=7, roughness=0.04, rocks=6)
    q0, q1 = (1.5, 1.5, 0.0), (12.5, 8.5, math.pi / 2)
    p = plan(
        syn.terrain,
        ROBOT,
        (),
        q0,
        q1,
        uncertainty=UncertaintyParams(k=0.02, max=5.0, goal_max=5.0, dilate_cost=False),
        lattice=LATTICE,
        mode=mode,
    )
    check_contract(syn.terrain, p.costmap, p.path, p.trajectory, q0, q1, (), SensorParams(), LATTICE)


@pytest.mark.parametrize(
    "params", [LATTICE, LatticeParams(backward=False, spot_turn=False, goal_tolerance=(0.3, 0.3, 0.4))]
)
def test_contract_landmark_behind_a_ridge(params):
    t, post, sensor = ridge_problem()
    path = polyline_path(t, [(1.0, 4.4), (11.0, 4.4)], 0.8, [(0, 20, ()), (20, 80, ("post",)), (80, None, ())])
    q0, q1 = (1.0, 4.4, 0.0), (11.0, 4.4, 0.0)
    cm = cost_map(t, CostParams())
    traj = plan_trajectory(t, cm, ROBOT, path, q0, q1, (post,), sensor=sensor, params=params)
    check_contract(t, cm, path, traj, q0, q1, (post,), sensor, params)


# ---------------------------------------------------------------------- behaviour
def test_trajectory_keeps_to_the_side_that_sees_the_landmark():
    t, post, sensor = ridge_problem()
    cm = cost_map(t, CostParams())
    q0, q1 = (1.0, 4.4, 0.0), (11.0, 4.4, 0.0)
    pl = place(ROBOT, t, np.full(5, 6.0), np.array([4.4, 4.6, 4.9, 5.0, 5.2]), np.zeros(5))
    assert sees(t, sensor, pl, post).tolist() == [False, False, True, True, True]
    tracked = polyline_path(t, [(1.0, 4.4), (11.0, 4.4)], 0.8, [(0, 20, ()), (20, 80, ("post",)), (80, None, ())])
    blind = polyline_path(t, [(1.0, 4.4), (11.0, 4.4)], 0.8, [(0, None, ())])
    a = plan_trajectory(t, cm, ROBOT, tracked, q0, q1, (post,), sensor=sensor, params=LATTICE)
    b = plan_trajectory(t, cm, ROBOT, blind, q0, q1, (post,), sensor=sensor, params=LATTICE)
    mid = a.portion == 1
    # the landmark-aware trajectory leaves the path for the visible side and sees the post nearly all along
    assert a.y[mid].min() > 4.6 and np.mean(a.y[mid]) > 4.75
    assert np.mean(a.landmark[mid] == "post") >= 0.9
    assert a.portions[1].hidden_fraction <= 0.1
    # the landmark-blind one stays on the path, where the post is hidden
    assert np.all(np.abs(b.y - 4.4) < 0.15)
    assert not sees(t, sensor, b.placement, post)[np.abs(b.x - 6.0) < 2.0].any()


def test_narrow_passage_found_at_the_right_heading():
    # a 1.2 m thick wall across the map with a 1.2 m gap at y = 4: the chassis (0.95 m wide, 1.6 m long)
    # passes only nearly aligned with the gap, while the path crosses it at about 30 degrees
    z = np.zeros((80, 100))
    xs = 0.1 * np.arange(100)
    ys = 0.1 * np.arange(80)
    z[(np.abs(xs[None, :] - 5.0) <= 0.6) & (np.abs(ys[:, None] - 4.0) > 0.6)] = 0.6
    t = Terrain(z, 0.1)
    headings = np.array([0.0, 0.2, 0.3, 0.52, math.pi / 2])
    assert place(ROBOT, t, 5.0, 4.0, headings).valid.tolist() == [True, True, False, False, False]
    path = polyline_path(t, [(1.5, 2.0), (5.0, 4.0), (8.5, 6.0)], 0.3, [(0, None, ())])
    q0, q1 = (1.5, 2.0, math.pi / 2), (8.5, 6.0, math.pi / 2)
    cm = cost_map(t, CostParams())
    traj = plan_trajectory(t, cm, ROBOT, path, q0, q1, (), params=LATTICE)
    check_contract(t, cm, path, traj, q0, q1, (), SensorParams(), LATTICE)
    inside = np.abs(traj.x - 5.0) <= 0.6
    assert inside.sum() >= 2
    aligned = np.minimum(np.abs(wrap_angle(traj.theta[inside])), np.abs(wrap_angle(traj.theta[inside] - np.pi)))
    assert np.all(aligned < 0.3)
    assert np.all(np.abs(traj.y[inside] - 4.0) < 0.2)


def test_goal_on_a_too_steep_slope_raises_with_a_reason():
    # flat up to x = 6 m, then a 40 degree slope: the chassis cannot stand at the goal
    x = 0.1 * np.arange(100)
    z = np.where(x > 6.0, (x - 6.0) * math.tan(math.radians(40.0)), 0.0)[None, :] * np.ones((60, 1))
    t = Terrain(z, 0.1)
    q0, q1 = (1.5, 3.0, 0.0), (8.0, 3.0, 0.0)
    with pytest.raises(NoPathError, match="q_goal .* no valid placement .*(TILT|STABILITY)") as err:
        plan(t, ROBOT, (), q0, q1, lattice=LATTICE)
    assert err.value.reason == "trajectory"
    path = polyline_path(t, [q0[:2], q1[:2]], 0.3, [(0, None, ())])
    with pytest.raises(NoPathError, match="q_goal") as err:
        plan_trajectory(t, cost_map(t, CostParams()), ROBOT, path, q0, q1, (), params=LATTICE)
    assert err.value.reason == "trajectory" and err.value.portion == 0


def test_blocked_portion_is_retried_then_raises():
    z = np.zeros((60, 100))
    z[:, 45:56] = 0.6  # a wall with no gap
    t = Terrain(z, 0.1)
    path = polyline_path(t, [(1.5, 3.0), (5.0, 3.0), (8.5, 3.0)], 0.3, [(0, 35, ()), (35, None, ())])
    params = LatticeParams(max_expansions=300)
    with pytest.raises(NoPathError, match="portion 0 .* wider") as err:
        plan_trajectory(t, cost_map(t, CostParams()), ROBOT, path, (1.5, 3.0, 0.0), (8.5, 3.0, 0.0), (), params=params)
    # 300 expansions do not exhaust the wider area: the search stopped on its budget, and says so
    assert err.value.reason == "budget" and err.value.portion == 0 and err.value.expanded >= 300


def test_unknown_landmark_name_rejected():
    t = flat((40, 60))
    path = polyline_path(t, [(1.0, 2.0), (5.0, 2.0)], 0.2, [(0, None, ("ghost",))])
    with pytest.raises(ValueError, match="ghost"):
        plan_trajectory(t, cost_map(t, CostParams()), ROBOT, path, (1.0, 2.0, 0.0), (5.0, 2.0, 0.0), (), params=LATTICE)


# ---------------------------------------------------------------------- planning area and potential
def test_planning_area_and_potential_against_dijkstra():
    rng = np.random.default_rng(3)
    t = Terrain(rng.normal(0, 0.02, (60, 80)), 0.1)
    cost = 1.0 + 2.0 * rng.random(t.shape)
    cost[rng.random(t.shape) < 0.05] = np.inf
    unc = np.linspace(0.1, 0.6, 57)
    path = polyline_path(t, [(1.0, 1.0), (4.0, 4.0), (7.0, 4.0)], 0.0, [(0, 25, ()), (25, None, ())])
    path = Path(
        path.cells,
        path.x,
        path.y,
        path.gamma,
        path.potential,
        unc[: len(path)],
        path.landmarks,
        path.portions,
        path.total_potential,
        path.goal_uncertainty,
        path.resolution,
    )
    params = LatticeParams(area_alpha=1.5, join_length=0.5, forbidden_cost=8.0)
    area = planning_area(t, cost, path, 0, 0.5, params=params)
    full = area.full_mask(t.shape)
    rr, cc = np.mgrid[0 : t.shape[0], 0 : t.shape[1]]
    # cells within r + alpha*I of a portion cell (or a joined cell) are in; cells beyond every disc are out
    lo, hi = 0, 25 + 5 + 1
    d = np.full(t.shape, np.inf)
    inside = np.zeros(t.shape, dtype=bool)
    for k in range(lo, min(hi, len(path))):
        rk = (0.5 + 1.5 * unc[k]) / 0.1
        dist = np.hypot(rr - path.cells[k, 0], cc - path.cells[k, 1])
        inside |= dist <= rk
        d = np.minimum(d, dist - rk)
    assert np.array_equal(full, inside)
    # the potential is the cost-weighted distance to the end cell over the area (scipy as the oracle)
    gam = np.where(np.isfinite(cost), cost, 8.0).clip(1.0, 8.0)
    idx = -np.ones(t.shape, dtype=np.int64)
    idx[full] = np.arange(full.sum())
    rows, cols, vals = [], [], []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == dj == 0:
                continue
            ii, jj = np.nonzero(full)
            ni, nj = ii + di, jj + dj
            ok = (ni >= 0) & (ni < t.shape[0]) & (nj >= 0) & (nj < t.shape[1])
            ii, jj, ni, nj = ii[ok], jj[ok], ni[ok], nj[ok]
            ok = full[ni, nj]
            ii, jj, ni, nj = ii[ok], jj[ok], ni[ok], nj[ok]
            rows.append(idx[ii, jj])
            cols.append(idx[ni, nj])
            vals.append(0.1 * math.hypot(di, dj) * gam[ni, nj])  # moving (i,j) -> (ni,nj) pays the entered cell
    g = scipy.sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(full.sum(), full.sum())
    )
    end = idx[area.end_cell]
    oracle = dijkstra(g.T, indices=end)  # distances *to* the end
    pot = area.full_potential(t.shape)[full]
    assert area.end_cell == tuple(path.cells[25])
    assert np.allclose(pot, oracle, rtol=1e-12, atol=1e-12)


def test_figures_are_written(tmp_path):
    from roughnav.plotting import plot_fig9, plot_planning_areas, plot_trajectory

    t, post, sensor = ridge_problem()
    cm = cost_map(t, CostParams())
    path = polyline_path(t, [(1.0, 4.4), (11.0, 4.4)], 0.8, [(0, 20, ()), (20, 80, ("post",)), (80, None, ())])
    traj = plan_trajectory(
        t, cm, ROBOT, path, (1.0, 4.4, 0.0), (11.0, 4.4, 0.0), (post,), sensor=sensor, params=LATTICE
    )
    assert len(traj.areas) == 3 and all(a.cells > 0 for a in traj.areas)
    for name, fn in (
        ("traj.png", lambda p: plot_trajectory(traj, t, p, path=path)),
        ("areas.png", lambda p: plot_planning_areas(traj, t, p, path=path)),
        ("fig9.png", lambda p: plot_fig9(traj, t, p, path=path)),
    ):
        fn(tmp_path / name)
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000), st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_property_plan_or_reasoned_failure(seed, th0, th1):
    # random rough terrain with rocks, a straight path across it: a trajectory meeting the contract, or a
    # NoPathError naming the trajectory stage and the portion — never another exception
    syn = synthetic_terrain((60, 90), 0.1, seed=seed, roughness=0.03, rocks=4)
    t = syn.terrain
    q0, q1 = (1.2, 1.2, th0), (7.6, 4.6, th1)
    path = polyline_path(t, [q0[:2], q1[:2]], 0.3, [(0, 30, ()), (30, None, ())])
    cm = cost_map(t, CostParams())
    params = LatticeParams(max_expansions=3000)
    try:
        traj = plan_trajectory(t, cm, ROBOT, path, q0, q1, (), params=params)
    except NoPathError as err:
        assert err.reason in ("trajectory", "budget") and err.portion in (0, 1) and str(err)
        return
    check_contract(t, cm, path, traj, q0, q1, (), SensorParams(), params)
