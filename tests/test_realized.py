"""The uncertainty a trajectory realizes with its placed sensor poses, and its outputs."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path

import numpy as np
import pytest

from _outputs_fixture import small_plan
from roughnav import Robot
from roughnav.io import outputs as rio
from roughnav.io.builtin import two_landmarks
from roughnav.io.plans import read_plan
from roughnav.planning.pipeline import Plan, plan
from roughnav.planning.trajectory.realized import realized_uncertainty
from roughnav.sensing.sensor import SensorModel


@pytest.fixture(scope="module")
def example_plan() -> Plan:
    ex = two_landmarks()
    return plan(
        ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty
    )


def test_example_realizes_its_uncertainty_within_both_bounds(example_plan: Plan) -> None:
    p = example_plan
    real, tr, u = p.realized, p.trajectory, p.uncertainty
    assert real is not None and tr.uncertainty is not None
    assert tr.uncertainty.shape == (len(tr),)
    np.testing.assert_array_equal(tr.uncertainty, real.uncertainty)
    assert np.isfinite(real.uncertainty).all()
    assert real.uncertainty[0] == u.initial
    assert real.ok
    assert real.max_uncertainty == pytest.approx(float(real.uncertainty.max()))
    assert real.max_uncertainty <= u.max
    assert real.goal_uncertainty == real.uncertainty[-1] <= u.goal_max
    # both landmarks are really seen somewhere, and the fixes lower I there
    assert real.seen.any(axis=1).all()
    assert (np.diff(real.uncertainty) < 0).any()


def test_realized_equals_a_hand_recomputation(example_plan: Plan) -> None:
    p = example_plan
    real, tr, u, t = p.realized, p.trajectory, p.uncertainty, p.terrain
    assert real is not None
    model = SensorModel.of(p.sensor, p.robot)
    axes = np.asarray(tr.placement.sensor_axes)
    head = model.position(np.asarray(tr.placement.origin), axes)
    targets = [np.asarray(lm.position(t)) for lm in p.landmarks]
    seen_any = real.seen.any(axis=0)
    picks = [1, 2, int(np.flatnonzero(seen_any)[0]), int(np.flatnonzero(seen_any)[-1]), len(tr) - 1]
    for j in picks:
        r, c = t.nearest_cell(tr.x[j], tr.y[j])
        gamma = min(float(p.costmap.cost[int(r), int(c)]), p.lattice.forbidden_cost)
        d = abs(float(tr.length[j - 1]))
        ip = real.uncertainty[j - 1] + u.k * d * gamma
        f = 1.0
        for i, target in enumerate(targets):
            seen, _, dist, _, _ = model.sight(t, head[j : j + 1], axes[j : j + 1], np.ones(1, bool), [target])
            assert bool(seen[0]) == bool(real.seen[i, j])
            if seen[0]:
                f *= 1.0 - math.sqrt(1.0 - min(float(dist[0]) / model.d_max, 1.0))
        expect = min(ip, max(u.floor, f ** (d / u.fix_spacing) * ip)) if f < 1.0 else ip
        assert real.uncertainty[j] == pytest.approx(expect, rel=1e-12, abs=1e-15), j


def test_per_cell_rule_counts_one_fix_per_cell_crossed(example_plan: Plan) -> None:
    p = example_plan
    per_cell = dataclasses.replace(p.uncertainty, localization="per_cell")
    args = (p.terrain, p.costmap, p.robot, p.trajectory, p.landmarks)
    a = realized_uncertainty(*args, sensor=p.sensor, uncertainty=per_cell)
    b = realized_uncertainty(
        *args,
        sensor=p.sensor,
        uncertainty=dataclasses.replace(p.uncertainty, fix_spacing=p.terrain.resolution),
    )
    np.testing.assert_array_equal(a.uncertainty, b.uncertainty)
    assert a.goal_uncertainty < p.realized.goal_uncertainty  # type: ignore[union-attr]  # more fixes than per 0.25 m


def test_realized_uncertainty_round_trips_through_plan_json_and_csv(tmp_path: Path) -> None:
    problem, pl = small_plan(tmp_path)  # its realized uncertainty computed on its trajectory
    real = pl.realized
    assert real is not None
    out = tmp_path / "out"
    rio.write_outputs(out, problem, pl, timings=False)
    doc = rio.read_plan(out)
    td = doc["trajectory"]
    assert td["uncertainty_m"] == pytest.approx(real.uncertainty.tolist(), rel=1e-9)
    assert td["realized_ok"] is real.ok
    assert td["realized_max_uncertainty_m"] == pytest.approx(real.max_uncertainty, rel=1e-9)
    assert td["realized_goal_uncertainty_m"] == pytest.approx(real.goal_uncertainty, rel=1e-9)
    rows = list(csv.DictReader(io.StringIO((out / "trajectory.csv").read_text())))
    got = np.array([float(r["uncertainty_m"]) for r in rows])
    np.testing.assert_allclose(got, real.uncertainty, rtol=1e-9)
    back = read_plan(out)
    np.testing.assert_allclose(back.trajectory.uncertainty, real.uncertainty, rtol=1e-9)
    # a trajectory without a realized uncertainty writes empty cells and reads back None
    out2 = tmp_path / "out2"
    bare = dataclasses.replace(pl, trajectory=dataclasses.replace(pl.trajectory, uncertainty=None), realized=None)
    rio.write_outputs(out2, problem, bare, timings=False)
    assert read_plan(out2).trajectory.uncertainty is None
    assert rio.read_plan(out2)["trajectory"]["realized_ok"] is None
    rows2 = list(csv.DictReader(io.StringIO((out2 / "trajectory.csv").read_text())))
    assert all(r["uncertainty_m"] == "" for r in rows2)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: A head that tilts up at most 0.18 rad (10.3°) above the body plane.
_TILT_MAX = 0.18


def test_a_tilt_limit_the_placed_chassis_breaks_is_replanned_to_another_route() -> None:
    """The single-landmark example with a head that cannot look up far: a real failed fix and a re-route.

    The regions test the tilt limit against the plane fitted over the disc CD
    of each cell (they cannot know the chassis' attitude there); near the
    hill, the beacon's elevation over that plane is just under the limit on
    a thin band of cells, the band the path crosses. The placed chassis rolls
    and pitches a few degrees about the fitted plane on the rough ground, and
    from some of its configurations the beacon is above the head's reach: the
    fixes the path counted there never come, and the realized I at the goal
    breaks I_goal_max. Replanning without those fixes finds another crossing
    of the band whose realized I holds.
    """
    from roughnav.errors import NoPathError
    from roughnav.io.problem import Problem
    from roughnav.planning.pipeline import plan_path_stages
    from roughnav.planning.trajectory.api import plan_trajectory

    base = Problem.load(EXAMPLES / "single-landmark" / "problem.toml")
    pb = dataclasses.replace(base, sensor=dataclasses.replace(base.sensor, tilt_max=_TILT_MAX))
    u = pb.uncertainty
    kw = {"cost": pb.cost, "sensor": pb.sensor, "uncertainty": u, "lattice": pb.lattice}
    args = (pb.terrain, pb.robot, pb.landmarks, pb.q_start, pb.q_goal)
    # the first path meets both bounds on paper ...
    first = plan_path_stages(pb).path
    assert first is not None and first.goal_uncertainty <= u.goal_max
    # ... but its trajectory does not realize it: without replanning, reason "localization"
    with pytest.raises(NoPathError) as err:
        plan(*args, replan_rounds=0, **kw)
    assert err.value.reason == "localization"
    assert err.value.best_goal_uncertainty > u.goal_max
    (round0,) = err.value.replanning  # type: ignore[attr-defined]
    failed = round0["failed_fixes"]["beacon hill"]
    assert len(failed) >= 3
    # the physical reason: at those fixes the placed sensor is in range and in line of sight, but the
    # beacon is above the head's tilt limit for the placed body (an unlimited head sees it there)
    cm = plan_path_stages(pb).costmap
    tr = plan_trajectory(pb.terrain, cm, pb.robot, first, *args[3:], pb.landmarks, sensor=pb.sensor, params=pb.lattice)
    model = SensorModel.of(pb.sensor, pb.robot)
    free = SensorModel.of(dataclasses.replace(pb.sensor, tilt_max=math.pi / 2), pb.robot)
    cells = np.asarray(first.cells)
    fx = pb.terrain.origin[0] + failed[:, 1] * pb.terrain.resolution
    fy = pb.terrain.origin[1] + failed[:, 0] * pb.terrain.resolution
    near = np.unique(np.argmin(np.hypot(fx[:, None] - tr.x[None, :], fy[:, None] - tr.y[None, :]), axis=1))
    axes = np.asarray(tr.placement.sensor_axes)[near]
    head = model.position(np.asarray(tr.placement.origin)[near], axes)
    target = [np.asarray(pb.landmarks[0].position(pb.terrain))]
    ok = np.asarray(tr.placement.valid)[near]
    seen, _, _, _, _ = model.sight(pb.terrain, head, axes, ok, target)
    seen_free, _, _, _, tilt = free.sight(pb.terrain, head, axes, ok, target)
    dist = np.linalg.norm(target[0][None, :] - head, axis=1)
    hidden_by_tilt = seen_free & ~seen  # in range and in line of sight, above the head's reach
    assert not seen.any() and hidden_by_tilt.any()
    assert (tilt[hidden_by_tilt] > _TILT_MAX).all()
    # the others lie just beyond the range: the band under the tilt limit is a few cells wide at d_max,
    # and the trajectory passes beside the path's cells
    assert (hidden_by_tilt | (dist > model.d_max)).all()
    assert len(cells) and set(map(tuple, failed.tolist())) <= set(map(tuple, cells.tolist()))
    # with replanning: another route, whose realized uncertainty holds
    p = plan(*args, replan_rounds=3, **kw)
    assert p.realized is not None and p.realized.ok
    assert p.realized.goal_uncertainty <= u.goal_max and p.realized.max_uncertainty <= u.max
    assert p.replanning and "beacon hill" in p.replanning[0]["failed_fixes"]
    np.testing.assert_array_equal(p.replanning[0]["failed_fixes"]["beacon hill"], failed)
    assert p.replanning[0]["realized_goal_uncertainty_m"] > u.goal_max
    assert not np.array_equal(p.path.cells, first.cells)  # the route changed
    # the failed cells no longer localize on the beacon
    new = {tuple(c): names for c, names in zip(np.asarray(p.path.cells).tolist(), p.path.landmarks)}
    assert all("beacon hill" not in new.get(tuple(c), ()) for c in failed.tolist())
