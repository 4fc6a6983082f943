"""Tests of the chassis placement: analytic terrains with known answers, each validity flag, properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import plane, twisted
from roughnav import Reason, Robot, Terrain, is_valid, place, placement_bounds, synthetic_terrain
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import SensorParams

ROBOT = Robot()
RES = 0.1


def flat(shape=(64, 64), z0=0.0) -> Terrain:
    return Terrain(np.full(shape, z0), RES)


def heading_slopes(gx, gy, theta):
    """Slopes of the plane z = gx x + gy y along and across (to the left of) the heading."""
    sf = gx * math.cos(theta) + gy * math.sin(theta)
    sl = -gx * math.sin(theta) + gy * math.cos(theta)
    return sf, sl


# --------------------------------------------------------------------------- flat ground
@pytest.mark.parametrize("theta", [0.0, 0.4, math.pi / 2, 2.5, -1.0])
def test_flat_ground_is_level_and_valid(theta):
    p = place(ROBOT, flat(z0=1.5), 3.2, 3.1, theta)
    assert p.shape == ()
    assert bool(p.valid) and int(p.reason) == 0
    for a in (p.roll, p.pitch, p.pitch_joint, p.tilt):
        assert abs(float(a)) < 1e-12
    np.testing.assert_allclose(p.axle_roll, 0.0, atol=1e-12)
    np.testing.assert_allclose(p.link_pitch, 0.0, atol=1e-12)
    np.testing.assert_allclose(p.roll_joints, 0.0, atol=1e-12)
    assert float(p.z) == pytest.approx(1.5 + ROBOT.wheel_radius, abs=1e-12)
    assert float(p.yaw) == pytest.approx(theta)
    np.testing.assert_allclose(p.contacts[:, 2], 1.5, atol=1e-12)
    np.testing.assert_allclose(p.wheel_centres[:, 2], 1.5 + ROBOT.wheel_radius, atol=1e-12)
    f = np.array([math.cos(theta), math.sin(theta)])
    left = np.array([-math.sin(theta), math.cos(theta)])
    hw = ROBOT.track / 2
    expected = [
        ROBOT.front_spacing * f + hw * left,
        ROBOT.front_spacing * f - hw * left,
        hw * left,
        -hw * left,
        -ROBOT.rear_spacing * f + hw * left,
        -ROBOT.rear_spacing * f - hw * left,
    ]
    np.testing.assert_allclose(p.wheel_centres[:, :2], np.array([3.2, 3.1]) + np.array(expected), atol=1e-12)
    np.testing.assert_allclose(p.contacts[:, :2], p.wheel_centres[:, :2], atol=1e-12)
    assert float(p.clearance) == pytest.approx(ROBOT.wheel_radius + ROBOT.body_clearance, abs=1e-12)
    # the nearest tip-over axis is a side: half the track out, mass centre height above the contacts
    side = math.atan2(hw, ROBOT.wheel_radius + ROBOT.mass_height)
    assert float(p.tipover_margin) == pytest.approx(side, abs=1e-12)
    np.testing.assert_allclose(p.origin, [3.2, 3.1, 1.5 + ROBOT.wheel_radius], atol=1e-12)
    np.testing.assert_allclose(p.sensor_axes, [[*f, 0], [*left, 0], [0, 0, 1]], atol=1e-12)


def test_broadcasting_shapes():
    x = np.linspace(2.0, 4.0, 3)[:, None]
    theta = np.linspace(0, 3, 4)
    p = place(ROBOT, flat(), x, 3.0, theta)
    assert p.shape == (3, 4)
    assert p.contacts.shape == (3, 4, 6, 3)
    assert p.wheel_centres.shape == (3, 4, 6, 3)
    assert p.axle_z.shape == p.axle_roll.shape == (3, 4, 3)
    assert p.link_pitch.shape == p.roll_joints.shape == (3, 4, 2)
    assert p.origin.shape == p.mass_centre.shape == (3, 4, 3)
    assert p.sensor_axes.shape == (3, 4, 3, 3)
    for a in (p.z, p.roll, p.pitch, p.yaw, p.pitch_joint, p.tipover_margin, p.clearance, p.valid, p.reason):
        assert a.shape == (3, 4)
    assert p.valid.dtype == np.bool_
    np.testing.assert_allclose(p.x, np.broadcast_to(x, (3, 4)))
    assert place(ROBOT, flat(), np.empty((0, 2)), 1.0, 0.0).shape == (0, 2)


# --------------------------------------------------------------------------- planes
PLANES = [
    (0.2, 0.0, 0.0),  # along the heading, nose up
    (0.0, 0.25, 0.0),  # across, left side up
    (0.15, -0.2, 0.0),  # diagonal
    (0.3, 0.1, 2.2),  # diagonal, another heading
    (-0.1, 0.3, -2.7),
]


@pytest.mark.parametrize("gx, gy, theta", PLANES)
def test_planes_give_their_attitude_and_straight_joints(gx, gy, theta):
    t = plane((80, 80), RES, gx=gx, gy=gy, z0=1.0)
    p = place(ROBOT, t, 4.0, 4.1, theta)
    sf, sl = heading_slopes(gx, gy, theta)
    # the body frame of a plane: x along the slope in the heading's vertical plane, z the normal
    assert float(p.pitch) == pytest.approx(-math.atan(sf), abs=1e-6)
    assert float(p.roll) == pytest.approx(math.atan(sl / math.sqrt(1 + sf * sf)), abs=1e-6)
    np.testing.assert_allclose(p.link_pitch, float(p.pitch), atol=1e-6)
    np.testing.assert_allclose(p.axle_roll, float(p.roll), atol=1e-6)
    np.testing.assert_allclose(p.roll_joints, 0.0, atol=1e-6)
    assert abs(float(p.pitch_joint)) < 1e-6
    normal = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)
    np.testing.assert_allclose(p.sensor_axes[2], normal, atol=1e-6)
    # a disc in the heading's vertical plane sits R sqrt(1 + sf^2) above the plane
    assert float(p.z) == pytest.approx(
        float(t.height(4.0, 4.1)) + ROBOT.wheel_radius * math.sqrt(1 + sf * sf), abs=1e-9
    )
    np.testing.assert_allclose(p.contacts[:, 2], t.height(p.contacts[:, 0], p.contacts[:, 1]), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(p.wheel_centres - p.contacts, axis=-1), ROBOT.wheel_radius, atol=1e-9)
    axes = p.sensor_axes
    np.testing.assert_allclose(axes @ axes.T, np.eye(3), atol=1e-12)
    assert bool(p.valid)


TIP = Robot(min_tipover_margin=0.0, tilt_limit=math.pi / 2, roll_joint_limit=math.pi / 2)


@pytest.mark.parametrize("mass_lateral_side", [1.0, -1.0])
def test_stability_fails_just_past_the_sideways_tip_over_angle(mass_lateral_side):
    # cross slope alpha: the downhill contacts stay under their wheel centres, so the mass
    # centre (height h above the middle axle) passes over them at tan(alpha) = (track / 2) / h
    alpha_star = math.atan(TIP.track / 2 / TIP.mass_height)
    for delta, stable in ((-0.1, True), (0.1, False)):
        alpha = alpha_star + math.radians(delta)
        t = plane((80, 80), RES, gy=mass_lateral_side * math.tan(alpha))
        p = place(TIP, t, 4.0, 4.0, 0.0)
        assert float(p.roll) == pytest.approx(mass_lateral_side * alpha, abs=1e-9)
        if stable:
            assert bool(p.valid), Reason(int(p.reason))
            assert 0.0 < float(p.tipover_margin) < math.radians(0.2)
        else:
            assert int(p.reason) == Reason.STABILITY
            assert -math.radians(0.2) < float(p.tipover_margin) < 0.0


@pytest.mark.parametrize("mass_offset", [0.0, 0.15])
@pytest.mark.parametrize("uphill", [True, False])
def test_stability_fails_just_past_the_lengthwise_tip_over_angle(mass_offset, uphill):
    robot = Robot(min_tipover_margin=0.0, tilt_limit=math.pi / 2, mass_offset=mass_offset)
    # nose up by alpha, the rear contacts sit R sin(alpha) uphill of their wheel centres:
    # tan(alpha) = (rear_spacing + offset) / (h + R); nose down: (front_spacing - offset) / (h + R)
    lever = robot.rear_spacing + mass_offset if uphill else robot.front_spacing - mass_offset
    alpha_star = math.atan(lever / (robot.mass_height + robot.wheel_radius))
    for delta, stable in ((-0.1, True), (0.1, False)):
        alpha = alpha_star + math.radians(delta)
        t = plane((80, 80), RES, gx=math.tan(alpha) if uphill else -math.tan(alpha))
        p = place(robot, t, 4.0, 4.0, 0.0)
        assert float(p.pitch) == pytest.approx(-alpha if uphill else alpha, abs=1e-9)
        assert bool(p.valid) == stable, Reason(int(p.reason))
        if not stable:
            assert int(p.reason) == Reason.STABILITY


def test_twisted_surface_gives_the_analytic_roll_joints():
    a = 0.3
    t = twisted((81, 81), RES, a=a)
    p = place(ROBOT, t, 4.0, 4.0, 0.0)
    # at the saddle centre along x the outer axles sit on lines of lateral slope +-a L
    expected_front = math.atan(a * ROBOT.front_spacing)
    expected_rear = -math.atan(a * ROBOT.rear_spacing)
    assert float(p.roll) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(p.roll_joints, [expected_front, expected_rear], atol=1e-5)
    assert abs(float(p.pitch_joint)) < 1e-2
    assert bool(p.valid)


def test_ridge_bends_the_pitch_joint():
    # z = -k |x - 4|: the middle axle on the crest, both links down by atan(k)
    k = 0.2
    t = Terrain(-k * np.abs(np.arange(81) * RES - 4.0)[None, :] * np.ones((81, 1)), RES)
    p = place(ROBOT, t, 4.0, 4.0, 0.0)
    front, rear = p.link_pitch
    assert float(front) > 0 and float(rear) < 0  # front nose down, rear link nose up
    assert abs(float(p.pitch)) < 1e-9
    assert float(p.pitch_joint) == pytest.approx(float(front - rear))


# --------------------------------------------------------------------------- obstacles and flags
def test_rock_under_a_wheel_lifts_it_by_the_rock_height():
    z = np.zeros((64, 64))
    height = 0.12
    robot_x, robot_y = 3.0, 3.0
    # a flat-topped rock of 0.6 m x 0.6 m under the front-left wheel
    fl = (robot_x + ROBOT.front_spacing, robot_y + ROBOT.track / 2)
    cols = np.abs(np.arange(64) * RES - fl[0]) <= 0.3 + 1e-9
    rows = np.abs(np.arange(64) * RES - fl[1]) <= 0.3 + 1e-9
    z[np.ix_(rows, cols)] = height
    p = place(ROBOT, Terrain(z, RES), robot_x, robot_y, 0.0)
    lift = p.wheel_centres[:, 2] - ROBOT.wheel_radius
    assert lift[0] == pytest.approx(height, abs=RES / 2)
    np.testing.assert_allclose(lift[[1, 3, 5]], 0.0, atol=1e-9)  # the right side stays on the ground
    assert float(p.roll_joints[0]) > 0.0
    assert bool(p.valid)


def test_narrow_rock_under_a_wheel_lifts_it_within_half_a_cell():
    z = np.zeros((64, 64))
    z[30, 36] = 0.1  # one node at (3.6, 3.0): under the front-right wheel of a robot at (3.0, 3.4)
    p = place(ROBOT, Terrain(z, RES), 3.0, 3.4, 0.0)
    lift = float(p.wheel_centres[1, 2] - ROBOT.wheel_radius)
    assert lift == pytest.approx(0.1, abs=RES / 2)
    assert lift <= 0.1 + 1e-12


def test_rock_under_a_link_body_collides():
    z = np.zeros((64, 64))
    # a 0.3 m spike between the middle and front axles, on the centre line
    z[30, 33] = 0.3
    p = place(ROBOT, Terrain(z, RES), 3.0, 3.0, 0.0)
    assert int(p.reason) == Reason.BODY_COLLISION
    assert float(p.clearance) == pytest.approx(ROBOT.wheel_radius + ROBOT.body_clearance - 0.3, abs=1e-9)
    np.testing.assert_allclose(p.wheel_centres[:, 2], ROBOT.wheel_radius, atol=1e-12)
    # the same spike under the rear link
    z = np.zeros((64, 64))
    z[30, 27] = 0.3
    assert int(place(ROBOT, Terrain(z, RES), 3.0, 3.0, 0.0).reason) == Reason.BODY_COLLISION


def test_unknown_terrain_under_a_wheel_or_a_body():
    z = np.zeros((64, 64))
    z[34, 36] = np.nan  # under the front-left wheel of a robot at (3.0, 3.0)
    p = place(ROBOT, Terrain(z, RES), 3.0, 3.0, 0.0)
    assert Reason.UNKNOWN_TERRAIN in Reason(int(p.reason)) and not bool(p.valid)
    z = np.zeros((64, 64))
    z[30, 33] = np.nan  # under the front link's body only
    p = place(ROBOT, Terrain(z, RES), 3.0, 3.0, 0.0)
    assert int(p.reason) == Reason.UNKNOWN_TERRAIN
    # every wheel on unknown terrain: no geometry at all
    p = place(ROBOT, Terrain(np.full((64, 64), np.nan), RES), 3.0, 3.0, 0.0)
    assert int(p.reason) == Reason.UNKNOWN_TERRAIN and np.isnan(float(p.z))


def test_out_of_map():
    p = place(ROBOT, flat(), 6.0, 3.0, 0.0)  # the front axle is beyond x = 6.3 m
    assert Reason.OUT_OF_MAP in Reason(int(p.reason))
    p = place(ROBOT, flat(), 20.0, 3.0, 0.0)
    assert Reason(int(p.reason)) & Reason.OUT_OF_MAP and np.isnan(float(p.z))


def test_roll_joint_limit_on_a_strong_twist():
    p = place(ROBOT, twisted((81, 81), RES, a=0.8), 4.0, 4.0, 0.0)
    assert Reason(int(p.reason)) == Reason.ROLL_JOINT_LIMIT
    assert np.max(np.abs(p.roll_joints)) > ROBOT.roll_joint_limit


def test_pitch_joint_limit_on_a_sharp_ridge():
    k = 0.4
    t = Terrain(-k * np.abs(np.arange(81) * RES - 4.0)[None, :] * np.ones((81, 1)), RES)
    p = place(ROBOT, t, 4.0, 4.0, 0.0)
    assert Reason(int(p.reason)) == Reason.PITCH_JOINT_LIMIT
    assert abs(float(p.pitch_joint)) > ROBOT.pitch_joint_limit


def test_tilt_limit():
    alpha = ROBOT.tilt_limit + math.radians(2)
    p = place(ROBOT, plane((80, 80), RES, gy=math.tan(alpha)), 4.0, 4.0, 0.0)
    assert Reason(int(p.reason)) == Reason.TILT
    assert float(p.tilt) == pytest.approx(alpha, abs=1e-9)
    alpha = ROBOT.tilt_limit - math.radians(1)
    assert bool(place(ROBOT, plane((80, 80), RES, gy=math.tan(alpha)), 4.0, 4.0, 0.0).valid)


def test_reasons_combine():
    z = twisted((81, 81), RES, a=0.8).elevation.copy()
    z[40, 43] = 0.5  # a spike under the front link body as well
    p = place(ROBOT, Terrain(z, RES), 4.0, 4.0, 0.0)
    r = Reason(int(p.reason))
    assert Reason.BODY_COLLISION in r
    assert Reason.ROLL_JOINT_LIMIT in r  # the twist adds its own failure
    assert p.reasons() == r


# --------------------------------------------------------------------------- properties
ROUGH = synthetic_terrain((120, 120), RES, seed=3, rocks=25, roughness=0.05).terrain


def _random_configs(n, seed, terrain=ROUGH, margin=0.0):
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = terrain.extent
    x = rng.uniform(xmin - margin, xmax + margin, n)
    y = rng.uniform(ymin - margin, ymax + margin, n)
    theta = rng.uniform(-math.pi, math.pi, n)
    return x, y, theta


def test_contacts_lie_on_the_terrain_and_on_the_wheels():
    x, y, theta = _random_configs(2000, 1)
    p = place(ROBOT, ROUGH, x, y, theta)
    ok = (p.reason & (Reason.UNKNOWN_TERRAIN | Reason.OUT_OF_MAP)) == 0
    assert ok.mean() > 0.5
    c = p.contacts[ok]
    np.testing.assert_allclose(c[..., 2], ROUGH.height(c[..., 0], c[..., 1]), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(p.wheel_centres[ok] - c, axis=-1), ROBOT.wheel_radius, atol=1e-9)
    # no terrain along a wheel's footprint rises into its disc by more than sampling at res / 2
    # allows on this terrain (rock flanks up to a slope of about 2)
    s = np.linspace(-ROBOT.wheel_radius, ROBOT.wheel_radius, 41)
    f = np.stack([np.cos(p.theta[ok]), np.sin(p.theta[ok])], axis=-1)
    wc = p.wheel_centres[ok]
    px = wc[:, :, None, 0] + s * f[:, None, None, 0]
    py = wc[:, :, None, 1] + s * f[:, None, None, 1]
    bottom = wc[:, :, None, 2] - np.sqrt(ROBOT.wheel_radius**2 - s**2)
    penetration = np.nanmax(ROUGH.height(px, py) - bottom)
    assert penetration < 0.03
    assert np.median(np.nanmax(ROUGH.height(px, py) - bottom, axis=(1, 2))) < 0.005


def test_sensor_and_mass_centre_ride_on_the_body_axes():
    robot = Robot(mass_offset=0.05, mass_height=0.25)
    sensor = SensorModel.of(SensorParams(mount_x=0.2, mount_y=-0.1, mount_height=0.9), robot)
    x, y, theta = _random_configs(500, 2)
    p = place(robot, ROUGH, x, y, theta)
    ok = ~np.isnan(p.z)
    base = np.stack([p.x, p.y, p.z], axis=-1)[ok]
    ax = p.sensor_axes[ok]
    np.testing.assert_allclose(p.origin[ok], base, atol=1e-12)
    np.testing.assert_allclose(
        sensor.position(p.origin, p.sensor_axes)[ok], base + np.array([0.2, -0.1, 0.9]) @ ax, atol=1e-12
    )
    np.testing.assert_allclose(p.mass_centre[ok], base + np.array([0.05, 0.0, 0.25]) @ ax, atol=1e-12)
    np.testing.assert_allclose(ax @ np.swapaxes(ax, -1, -2), np.broadcast_to(np.eye(3), ax.shape), atol=1e-12)
    np.testing.assert_allclose(np.cos(p.tilt[ok]), ax[:, 2, 2], atol=1e-12)


def test_valid_means_no_reason_and_is_valid_agrees():
    x, y, theta = _random_configs(5000, 4, margin=1.0)
    p = place(ROBOT, ROUGH, x, y, theta)
    assert np.array_equal(p.valid, p.reason == 0)
    assert 0.05 < p.valid.mean() < 0.98
    assert np.array_equal(is_valid(ROBOT, ROUGH, x, y, theta), p.valid)
    # the reasons follow from the reported quantities
    known = ~np.isnan(p.z)
    r = p.reason[known]
    assert np.array_equal((r & Reason.TILT) != 0, p.tilt[known] > ROBOT.tilt_limit)
    assert np.array_equal((r & Reason.PITCH_JOINT_LIMIT) != 0, np.abs(p.pitch_joint[known]) > ROBOT.pitch_joint_limit)
    assert np.array_equal(
        (r & Reason.ROLL_JOINT_LIMIT) != 0, np.abs(p.roll_joints[known]).max(axis=-1) > ROBOT.roll_joint_limit
    )
    assert np.array_equal((r & Reason.STABILITY) != 0, p.tipover_margin[known] < ROBOT.min_tipover_margin)
    assert np.array_equal((r & Reason.BODY_COLLISION) != 0, p.clearance[known] < 0)


@settings(max_examples=25, deadline=None)
@given(x=st.floats(1.5, 10.5), y=st.floats(1.5, 10.5), theta=st.floats(-math.pi, math.pi))
def test_placement_is_a_pure_function_of_the_configuration(x, y, theta):
    one = place(ROBOT, ROUGH, x, y, theta)
    many = place(ROBOT, ROUGH, np.array([x, 2.0, x]), np.array([y, 2.0, y]), np.array([theta, 0.0, theta]))
    for name in ("z", "roll", "pitch", "tipover_margin", "clearance", "reason"):
        a = np.asarray(getattr(one, name))
        b = np.asarray(getattr(many, name))[0]
        c = np.asarray(getattr(many, name))[2]
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(b, c)


# --------------------------------------------------------------------------- conservative bounds
def test_bounds_certify_flat_ground_and_steep_slopes():
    b = placement_bounds(ROBOT, flat(), 3.0, 3.0, 0.7)
    assert bool(b.certain_valid) and not bool(b.certain_invalid)
    assert b.z.shape == (2,) and b.roll_joints.shape == (2, 2)
    assert b.z[0] <= ROBOT.wheel_radius <= b.z[1]
    robot = Robot(tilt_limit=0.25)
    b = placement_bounds(robot, plane((80, 80), RES, gy=math.tan(0.4)), 4.0, 4.0, 0.0)
    assert bool(b.certain_invalid) and not bool(b.certain_valid)
    assert b.tilt[0] > robot.tilt_limit
    # unknown terrain near a wheel: no verdict
    z = np.zeros((64, 64))
    z[34, 36] = np.nan
    b = placement_bounds(ROBOT, Terrain(z, RES), 3.0, 3.0, 0.0)
    assert not bool(b.decided) and np.isnan(b.z).all()


def test_bounds_enclose_the_placement():
    x, y, theta = _random_configs(4000, 5)
    b = placement_bounds(ROBOT, ROUGH, x, y, theta)
    p = place(ROBOT, ROUGH, x, y, theta)
    ok = ~np.isnan(b.z[:, 0])
    assert ok.mean() > 0.5
    for name in ("z", "roll", "pitch", "pitch_joint", "tilt"):
        lo, hi = getattr(b, name)[ok, 0], getattr(b, name)[ok, 1]
        v = getattr(p, name)[ok]
        assert np.all((lo <= v + 1e-12) & (v <= hi + 1e-12)), name
    rj = p.roll_joints[ok]
    assert np.all((b.roll_joints[ok, :, 0] <= rj + 1e-12) & (rj <= b.roll_joints[ok, :, 1] + 1e-12))
    m = ok & ~np.isnan(b.tipover_margin_min)
    assert np.all(b.tipover_margin_min[m] <= p.tipover_margin[m])
    c = ok & ~np.isnan(b.clearance_min)
    assert np.all(b.clearance_min[c] <= p.clearance[c])
    assert b.decided.mean() > 0.1


@st.composite
def terrains(draw):
    seed = draw(st.integers(0, 10_000))
    rough = draw(st.floats(0.0, 0.15))
    rocks = draw(st.integers(0, 12))
    gx = draw(st.floats(-0.9, 0.9))
    gy = draw(st.floats(-0.9, 0.9))
    twist = draw(st.floats(-0.6, 0.6))
    holes = draw(st.booleans())
    base = synthetic_terrain((48, 48), RES, seed=seed, rocks=rocks, roughness=rough).terrain
    xs = np.arange(48) * RES
    z = base.elevation + gx * xs[None, :] + gy * xs[:, None] + twist * (xs[None, :] - 2.4) * (xs[:, None] - 2.4)
    if holes:
        rng = np.random.default_rng(seed)
        z[rng.integers(0, 48, 6), rng.integers(0, 48, 6)] = np.nan
    return Terrain(z, RES)


ROBOTS = st.builds(
    Robot,
    mass_height=st.floats(0.1, 0.8),
    mass_offset=st.floats(-0.2, 0.2),
    body_clearance=st.floats(-0.1, 0.2),
    min_tipover_margin=st.floats(0.0, 0.6),
    roll_joint_limit=st.floats(0.05, 0.6),
    pitch_joint_limit=st.floats(0.05, 0.8),
    tilt_limit=st.floats(0.05, 0.9),
)


@settings(max_examples=60, deadline=None)
@given(terrain=terrains(), robot=ROBOTS, seed=st.integers(0, 10_000))
def test_bounds_never_certify_wrongly(terrain, robot, seed):
    x, y, theta = _random_configs(300, seed, terrain, margin=0.3)
    p = place(robot, terrain, x, y, theta)
    b = placement_bounds(robot, terrain, x, y, theta)
    assert not np.any(b.certain_valid & ~p.valid)
    assert not np.any(b.certain_invalid & p.valid)
    assert not np.any(b.certain_valid & b.certain_invalid)
    assert np.array_equal(is_valid(robot, terrain, x, y, theta), p.valid)


def test_placement_figure_is_written(tmp_path):
    from roughnav.plotting import plot_placement

    z = np.zeros((64, 64))
    z[30, 33] = 0.3
    terrain = Terrain(z, RES)
    p = place(ROBOT, terrain, np.array([3.0, 3.2]), 3.0, np.array([0.0, 0.5]))
    out = tmp_path / "placement.png"
    plot_placement(ROBOT, terrain, p, out, 0)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
