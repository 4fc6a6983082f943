"""Tests of the Chassis protocol: the three-axle rover implements it, and a second chassis (the disc
robot) plans the built-in example through the same trajectory planner."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import roughnav
from roughnav import LatticeParams, Robot, Terrain
from roughnav.planning.trajectory import plan_trajectory
from roughnav.robot import Chassis
from roughnav.robot.disc import DiscReason, DiscRobot
from roughnav.sensing.sensor import SensorModel
from test_trajplan import sees


def test_both_robots_are_chassis():
    assert isinstance(Robot(), Chassis)
    assert isinstance(DiscRobot(), Chassis)
    # the chassis gives the body frame and its reference height; the sensor its mount and limits
    m = SensorModel.of(roughnav.SensorParams(pan_limit=1.0, mount_height=0.9), DiscRobot())
    assert m.limits == (-1.0, 1.0, -0.8, 0.5) and m.h_s == 0.9
    assert SensorModel.of(roughnav.SensorParams(mount_height=0.9), Robot(wheel_radius=0.25)).h_s == pytest.approx(1.15)


def test_robot_methods_delegate_to_its_placement():
    t = Terrain(np.zeros((40, 40)), 0.1)
    r = Robot()
    x, y, th = np.array([2.0, 0.1]), np.array([2.0, 2.0]), np.array([0.3, 0.0])
    a, b = r.place(t, x, y, th), roughnav.place(r, t, x, y, th)
    for name in ("valid", "reason", "origin", "sensor_axes"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert r.is_valid(t, x, y, th).tolist() == roughnav.is_valid(r, t, x, y, th).tolist() == [True, False]
    assert r.describe_reason(int(a.reason[1])) == roughnav.Reason(int(a.reason[1])).name


def test_disc_on_a_plane():
    res = 0.1
    yy, xx = np.mgrid[0:60, 0:60] * res
    slope = 0.2
    t = Terrain(slope * xx + 0.0 * yy, res)
    d = DiscRobot()
    p = d.place(t, [3.0, 3.0], [3.0, 3.0], [0.0, math.pi / 2])
    assert p.valid.all()
    np.testing.assert_allclose(p.z, slope * 3.0, atol=1e-9)
    np.testing.assert_allclose(p.tilt, math.atan(slope), atol=1e-9)
    np.testing.assert_allclose(p.deviation, 0.0, atol=1e-9)
    up = p.sensor_axes[:, 2]
    np.testing.assert_allclose(p.origin, np.stack([p.x, p.y, p.z], axis=1), atol=1e-12)
    head = SensorModel.of(roughnav.SensorParams(mount_height=0.7), d).position(p.origin, p.sensor_axes)
    np.testing.assert_allclose(head - p.origin, 0.7 * up, atol=1e-12)
    # orthonormal axes; heading up the slope the forward axis climbs, heading across it stays level
    ax = p.sensor_axes
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", ax, ax), np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-12)
    assert ax[0, 0, 2] > 0.0 and abs(ax[1, 0, 2]) < 1e-12
    # too steep, a rock, off the map, unknown terrain
    assert d.place(t, 3.0, 3.0, 0.0).valid
    steep = DiscRobot(tilt_limit=0.1).place(t, 3.0, 3.0, 0.0)
    assert int(steep.reason) == DiscReason.TILT
    z = slope * xx
    z[30, 31] += 0.5
    assert int(d.place(Terrain(z, res), 3.0, 3.0, 0.0).reason) & DiscReason.CLEARANCE
    assert int(d.place(t, 0.1, 3.0, 0.0).reason) == DiscReason.OUT_OF_MAP
    z = slope * xx
    z[30, 28] = np.nan
    q = d.place(Terrain(z, res), 3.0, 3.0, 0.0)
    assert int(q.reason) == DiscReason.UNKNOWN_TERRAIN and d.describe_reason(int(q.reason)) == "UNKNOWN_TERRAIN"
    np.testing.assert_array_equal(d.is_valid(t, [3.0, 0.1], 3.0, 0.0), [True, False])
    with pytest.raises(ValueError, match="radius"):
        DiscRobot(radius=0.1).place(t, 3.0, 3.0, 0.0)
    with pytest.raises(ValueError, match="tilt_limit"):
        DiscRobot(tilt_limit=2.0)


def test_disc_robot_plans_the_builtin_example():
    ex = roughnav.two_landmarks()
    cm = roughnav.cost_map(ex.terrain, ex.cost)
    path = roughnav.plan_path(
        ex.terrain,
        ex.start[:2],
        ex.goal[:2],
        ex.landmarks,
        cost=ex.cost,
        sensor=ex.sensor,
        uncertainty=ex.uncertainty,
        costmap=cm,
    )
    assert any(por.landmarks for por in path.portions)
    disc = DiscRobot()
    lattice = LatticeParams()
    tr = plan_trajectory(ex.terrain, cm, disc, path, ex.start, ex.goal, ex.landmarks, sensor=ex.sensor, params=lattice)
    # starts at q_start, ends within the goal tolerance
    assert np.allclose([tr.x[0], tr.y[0]], ex.start[:2], atol=1e-12)
    dx, dy, _ = lattice.goal_tolerance
    assert abs(tr.x[-1] - ex.goal[0]) <= dx + 1e-9 and abs(tr.y[-1] - ex.goal[1]) <= dy + 1e-9
    # every configuration valid for the disc (the placement returned is the disc's own)
    assert isinstance(tr.placement, roughnav.robot.disc.DiscPlacement)
    assert tr.placement.valid.all()
    assert disc.is_valid(ex.terrain, tr.x, tr.y, tr.theta).all()
    # the arcs re-checked from the configurations and controls: all valid, same costs
    ev = roughnav.evaluate_trajectory(ex.terrain, cm, disc, tr, ex.landmarks, path, sensor=ex.sensor, params=lattice)
    assert ev.valid.all()
    np.testing.assert_allclose(ev.arc_cost, tr.arc_cost, rtol=1e-9)
    # landmarks tracked where the path localizes: every landmark portion sees its landmark somewhere,
    # only its own, exactly where an independent sight test (test_trajplan.sees) on the disc
    # placed anew sees one of them
    again = disc.place(ex.terrain, tr.x, tr.y, tr.theta)
    by_name = {lm.name: lm for lm in ex.landmarks}
    for k, por in enumerate(path.portions):
        sel = np.flatnonzero(tr.portion == k)
        names = sorted(por.landmarks)
        seen = set(tr.landmark[sel]) - {""}
        if not names:
            assert not seen
            continue
        assert seen and seen <= set(names)
        vis = np.zeros(sel.size, dtype=bool)
        for n in names:
            vis |= sees(ex.terrain, ex.sensor, _rows(again, sel), by_name[n])
        np.testing.assert_array_equal(vis, tr.landmark[sel] != "")


def _rows(placement, sel):
    """The body frame of the configurations ``sel`` of a placement (what ``sees`` reads)."""
    return SimpleNamespace(origin=placement.origin[sel], sensor_axes=placement.sensor_axes[sel])


def test_plan_takes_any_chassis():
    """The whole pipeline (endpoint checks, memory estimate, both stages) plans with the second chassis."""
    ex = roughnav.two_landmarks()
    disc = DiscRobot()
    p = roughnav.plan(
        ex.terrain, disc, ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty
    )
    assert isinstance(p.trajectory.placement, roughnav.robot.disc.DiscPlacement)
    assert disc.is_valid(ex.terrain, p.trajectory.x, p.trajectory.y, p.trajectory.theta).all()
    assert p.path.goal_uncertainty <= ex.uncertainty.goal_max
    with pytest.raises(TypeError, match="Chassis"):
        roughnav.plan(ex.terrain, object(), ex.landmarks, ex.start, ex.goal)
