"""Tests of the Robot description: defaults, derived sizes and validation."""

from __future__ import annotations

import math

import pytest

from roughnav import Robot


def test_defaults_are_lama_like():
    r = Robot()
    assert r.wheelbase == pytest.approx(1.2)
    length = r.wheelbase + 2 * r.wheel_radius
    width = r.track + r.wheel_width
    assert 1.4 <= length <= 1.7
    assert 0.9 <= width <= 1.1
    assert r.body_width <= r.track - r.wheel_width


def test_bounding_radius_holds_every_wheel_corner():
    r = Robot()
    for long in (r.front_spacing + r.wheel_radius, -(r.rear_spacing + r.wheel_radius)):
        for lat in (r.track / 2 + r.wheel_width / 2, -(r.track / 2 + r.wheel_width / 2)):
            assert math.hypot(long, lat) <= r.bounding_radius + 1e-12
    assert r.bounding_radius == pytest.approx(math.hypot(0.8, 0.475))


def test_bounding_radius_follows_an_asymmetric_chassis():
    r = Robot(front_spacing=0.9, rear_spacing=0.5)
    assert r.bounding_radius == pytest.approx(math.hypot(0.9 + r.wheel_radius, r.track / 2 + r.wheel_width / 2))
    assert r.wheelbase == pytest.approx(1.4)


def test_robot_is_frozen():
    r = Robot()
    with pytest.raises(AttributeError):
        r.track = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"wheel_radius": 0.0}, "wheel_radius must be a positive length"),
        ({"track": -1.0}, "track must be a positive length"),
        ({"front_spacing": float("nan")}, "front_spacing must be finite"),
        ({"track": 0.3}, "body_width 0.5 m must not exceed track - wheel_width"),
        ({"body_clearance": -0.25}, "below the wheel bottoms"),
        ({"roll_joint_limit": 0.0}, r"roll_joint_limit must lie in \(0, pi/2\]"),
        ({"tilt_limit": 2.0}, r"tilt_limit must lie in \(0, pi/2\]"),
        ({"min_tipover_margin": -0.1}, r"min_tipover_margin must lie in \[0, pi/2\)"),
        ({"body_length": 3.0}, "longer than a link"),
        ({"mass_height": "high"}, "mass_height must be a number"),
    ],
)
def test_impossible_values_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Robot(**kwargs)


def test_values_are_stored_as_floats():
    r = Robot(track=1, body_width=0.6)
    assert isinstance(r.track, float) and r.track == 1.0
