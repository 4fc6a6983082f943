"""The one sensor model: its parameters, its mount on a chassis and its one height for every stage."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from roughnav import Robot, Terrain
from roughnav.robot.disc import DiscRobot
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import SensorParams, sensor_positions


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mount_height": -0.1}, "mount_height must be >= 0"),
        ({"mount_x": float("inf")}, "mount_x must be a finite number"),
        ({"pan_limit": 0.0}, r"pan_limit must lie in \(0, pi\]"),
        ({"pan_limit": 4.0}, r"pan_limit must lie in \(0, pi\]"),
        ({"tilt_min": 0.6}, "tilt range"),
        ({"tilt_max": 2.0}, "tilt range"),
        ({"d_min": True}, "d_min must be a finite number"),
    ],
)
def test_impossible_sensor_values_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SensorParams(**kwargs)


@pytest.mark.parametrize("old", ["sensor_height", "sensor_x", "sensor_y", "sensor_pan_limit", "sensor_tilt_min"])
def test_the_chassis_no_longer_describes_the_sensor(old):
    # the chassis gives the body frame; the mount and head limits are the sensor's
    with pytest.raises(TypeError):
        Robot(**{old: 0.5})
    with pytest.raises(TypeError):
        DiscRobot(**{old: 0.5})
    assert not hasattr(Robot(), old) and not hasattr(DiscRobot(), old)


def test_h_s_is_the_chassis_reference_height_plus_the_mount_height():
    params = SensorParams(mount_height=0.9)
    assert SensorModel(params).h_s == 0.9  # no chassis: the mount stands on the ground plane
    assert SensorModel.of(params, Robot(wheel_radius=0.25)).h_s == pytest.approx(1.15)
    assert SensorModel.of(params, DiscRobot()).h_s == pytest.approx(0.9)
    # the defaults: 1.0 m above the middle axle, 1.2 m over the ground (the paper rover's mast)
    assert SensorModel.of(SensorParams(), Robot()).h_s == pytest.approx(1.2)


@pytest.mark.parametrize("slope", [0.0, 0.15])
@pytest.mark.parametrize("theta", [0.0, 0.7, 2.0])
def test_path_and_trajectory_steps_put_the_sensor_at_one_height(slope, theta):
    """On a plane the placed rover's head stands h_s over the plane along its normal, as the path step's
    simplified sensor does (exactly when the plane slopes along the heading: the wheels' discs then hold the
    normal; across it a wheel disc touches the plane lower, by at most r (1 - cos slope))."""
    res = 0.05
    xx = np.mgrid[0:120, 0:120][1] * res
    t = Terrain(slope * xx + 1.0, res)
    robot = Robot()
    model = SensorModel.of(SensorParams(mount_height=0.9), robot)
    pl = robot.place(t, 3.0, 3.0, theta)
    assert bool(pl.valid)
    head = model.position(pl.origin, pl.sensor_axes)
    n = np.array([-slope, 0.0, 1.0]) / math.hypot(slope, 1.0)
    planes = SimpleNamespace(normal=np.broadcast_to(n, t.shape + (3,)).copy(), plane_height=t.elevation)
    path_sensor = sensor_positions(t, planes, model)[60, 60]  # the cell at (3.0, 3.0)
    ground = np.array([3.0, 3.0, 1.0 + slope * 3.0])
    np.testing.assert_allclose(path_sensor, ground + model.h_s * n, atol=1e-12)
    across = abs(math.sin(theta)) * robot.wheel_radius * (1.0 - 1.0 / math.hypot(slope, 1.0))
    assert float((head - ground) @ n) == pytest.approx(model.h_s, abs=abs(across) + 1e-9)


def test_the_mount_offsets_ride_on_the_body_axes():
    robot = Robot()
    t = Terrain(np.zeros((60, 60)), 0.1)
    pl = robot.place(t, 3.0, 3.0, math.pi / 2)
    head = SensorModel.of(SensorParams(mount_x=0.3, mount_y=0.1, mount_height=0.5), robot).position(
        pl.origin, pl.sensor_axes
    )
    # heading +y: forward is +y, left is -x; the middle axle is wheel_radius up
    np.testing.assert_allclose(head, [3.0 - 0.1, 3.0 + 0.3, robot.wheel_radius + 0.5], atol=1e-12)
