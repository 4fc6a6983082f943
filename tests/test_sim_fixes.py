"""The simulator's fix model is the planner's (one fix per fix_spacing driven in view; the placed sensor's
sight test), and the calibration of the realized I(s) against the true error."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from roughnav import Landmark, Robot, SensorParams, Terrain, UncertaintyParams, plan
from roughnav.sensing.sensor import SensorModel
from roughnav.sim import SimParams, rayleigh_factor, scenario, simulate_run
from roughnav.sim import kernel as K
from roughnav.sim.results import exceedance

NOISELESS = SimParams(odometry_noise=0.0, measurement_noise=0.0, initial_noise=0.0)
SPACING = 0.5  # the plan's fix spacing [m]
SENSOR = SensorParams(mount_height=1.0, d_min=1.0, d_max=6.0, margin=0.3)
BEACON = Landmark(12.0, 2.5, name="beacon", height=1.2)  # at the sensor's height (1.2 m over flat ground)


@pytest.fixture(scope="module")
def straight_plan():
    """A straight 8 m run east on flat ground; the beacon ahead comes within range (6 m) half way."""
    t = Terrain(np.zeros((50, 150)), 0.1)
    unc = UncertaintyParams(k=0.05, initial=0.1, max=2.0, goal_max=1.5, floor=0.05, fix_spacing=SPACING)
    return plan(t, Robot(), (BEACON,), (2.0, 2.0, 0.0), (10.0, 2.0, 0.0), sensor=SENSOR, uncertainty=unc)


def _in_range_length(run, xyz, h_s, d_max):
    """Metres driven with the beacon within d_max of the sensor (straight up from the true pose on flat ground)."""
    d = np.sqrt((run.true[:, 0] - xyz[0]) ** 2 + (run.true[:, 1] - xyz[1]) ** 2 + (h_s - xyz[2]) ** 2)
    inside = d <= d_max
    return float(np.diff(run.travelled)[inside[1:]].sum())


def test_scenario_takes_the_plans_fix_model(straight_plan):
    sc = scenario(straight_plan)
    assert sc.fix_spacing == SPACING and sc.floor == 0.05
    np.testing.assert_array_equal(sc.realized, straight_plan.trajectory.uncertainty)
    assert sc.configuration_index.shape == (len(straight_plan.trajectory),)
    assert np.all(np.diff(sc.configuration_index) >= 0) and sc.configuration_index[-1] == sc.dense.shape[0] - 1
    # the measurement noise comes from the accuracy floor: one fix at d_max has a 95 % radius of I_floor
    cq = rayleigh_factor(0.95)
    assert sc.prm[K.P_RANGE_A] == pytest.approx(0.05 / cq)
    assert sc.prm[K.P_BEARING] * SENSOR.d_max == pytest.approx(0.05 / cq)
    assert sc.prm[K.P_RANGE_B] == 0.0
    # an explicit spacing wins
    assert scenario(straight_plan, SimParams(fix_spacing=0.2)).fix_spacing == 0.2


def test_fix_count_over_a_straight_stretch_is_length_over_spacing(straight_plan):
    r = simulate_run(straight_plan, seed=0, params=NOISELESS)
    sc = scenario(straight_plan)
    length = _in_range_length(r, sc.landmark_xyz[0], sc.sensor.h_s, SENSOR.d_max)
    assert 3.0 < length < 5.0  # the geometry: in range from x = 6.02 m on
    assert abs(r.fixes - length / SPACING) <= 1.0, (r.fixes, length)
    assert r.fixes_confirmed == r.fixes  # the exact placement's sensor sees every fix too
    # fixes happen only where the beacon is in range
    fixed = r.fix > 0
    d = np.hypot(r.true[fixed, 0] - BEACON.x, r.true[fixed, 1] - BEACON.y)
    assert np.all(d <= SENSOR.d_max)
    # a closer spacing gives proportionally more fixes
    r4 = simulate_run(straight_plan, seed=0, params=dataclasses.replace(NOISELESS, fix_spacing=0.25))
    assert abs(r4.fixes - length / 0.25) <= 1.0, (r4.fixes, length)


@pytest.mark.parametrize(
    "sensor",
    [
        SensorParams(mount_height=1.0, d_min=1.0, d_max=1.5, margin=0.3),  # out of range all the way
        SensorParams(mount_height=1.0, d_min=1.0, d_max=6.0, margin=0.3, tilt_min=0.2, tilt_max=0.5),  # below tilt
        SensorParams(mount_height=1.0, d_min=1.0, d_max=6.0, margin=0.3, pan_limit=0.05),  # off to the side
    ],
    ids=["range", "tilt", "pan"],
)
def test_no_fix_out_of_range_or_behind_a_head_limit(straight_plan, sensor):
    r = simulate_run(straight_plan, seed=0, params=NOISELESS, sensor=SensorModel.of(sensor, straight_plan.robot))
    assert r.fixes == 0


def test_no_fix_when_terrain_blocks_the_line_of_sight(straight_plan):
    # a wall between the route and the beacon: the same plan, executed on a terrain with the wall
    z = np.zeros((50, 150))
    z[:, 110:112] = 3.0  # x = 11.0-11.1 m, 3 m high
    walled = Terrain(z, 0.1)
    sc = scenario(straight_plan, NOISELESS)
    sc = dataclasses.replace(sc, elevation=np.ascontiguousarray(walled.elevation))
    assert simulate_run(sc, seed=0).fixes == 0


def test_exceedance_of_rayleigh_errors_at_their_quantile():
    # isotropic Gaussian position errors of unit spread: the 95 % radius is c_q, the median sqrt(2 ln 2)
    rng = np.random.default_rng(1)
    runs, points = 4000, 50
    err = np.hypot(*rng.standard_normal((2, runs, points)))
    any_f, pair_f, n_runs, n_pairs = exceedance(err, np.full(points, rayleigh_factor(0.95)))
    assert (n_runs, n_pairs) == (runs, runs * points)
    assert pair_f == pytest.approx(0.05, abs=0.003)
    assert any_f == pytest.approx(1.0 - 0.95**points, abs=0.02)  # independent points
    _, half, _, _ = exceedance(err, np.full(points, math.sqrt(2.0 * math.log(2.0))))
    assert half == pytest.approx(0.5, abs=0.01)
    # a bound twice as wide is exceeded 0.05**4 = 6e-6 of the time: about once in these 200 000 pairs
    assert exceedance(err, np.full(points, 2.0 * rayleigh_factor(0.95)))[1] <= 3e-5
    # points a run never reached are not counted
    err[:, 25:] = np.nan
    err[: runs // 2] = np.nan
    _, pair_f, n_runs, n_pairs = exceedance(err, np.full(points, rayleigh_factor(0.95)))
    assert (n_runs, n_pairs) == (runs // 2, runs // 2 * 25)
    assert pair_f == pytest.approx(0.05, abs=0.006)
    with pytest.raises(ValueError):
        exceedance(err, np.ones(3))


def test_configuration_errors_take_the_first_step_at_or_past_each_configuration():
    from types import SimpleNamespace

    from roughnav.sim.results import Outcome, configuration_errors

    err = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    followed = np.array([0, 0, 2, 5, 5, 8])  # dense index the tracker follows at each step
    cfg = np.array([0, 2, 4, 8, 10])  # dense index of each configuration
    done = SimpleNamespace(followed=followed, error=err, outcome=Outcome.DONE)
    cut = SimpleNamespace(followed=followed[:3], error=err[:3], outcome=Outcome.OFF_MAP)
    out = configuration_errors([done, cut], cfg)
    # configuration 4 is first passed at step 3; 10 is never followed, but a finished run ends at the goal
    np.testing.assert_array_equal(out[0], [0.0, 0.2, 0.3, 0.5, 0.5])
    # a run that left the map is not counted where it never got
    np.testing.assert_array_equal(out[1, :2], [0.0, 0.2])
    assert np.isnan(out[1, 2:]).all()
