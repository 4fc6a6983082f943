"""Execution simulation: tracker, EKF consistency, calibration against the planner's I(s), determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

import roughnav.sim
from roughnav import Landmark, Robot, SensorParams, Terrain, UncertaintyParams, plan
from roughnav.sensing.sensor import SensorModel
from roughnav.sim import (
    Outcome,
    SimParams,
    blind_uncertainty,
    calibration,
    monte_carlo,
    rayleigh_factor,
    scenario,
    simulate_run,
    wilson_interval,
)

NOISELESS = SimParams(odometry_noise=0.0, measurement_noise=0.0, initial_noise=0.0)


@pytest.fixture(scope="module")
def flat_plan():
    """A straight 18 m run on flat ground, no landmark: I(s) = I_0 + k·s exactly (Γ = 1)."""
    t = Terrain(np.zeros((60, 240)), 0.1)
    unc = UncertaintyParams(k=0.05, initial=0.1, max=2.0, goal_max=1.5)
    return plan(t, Robot(), (), (2.0, 3.0, 0.0), (20.0, 3.0, 0.0), uncertainty=unc)


@pytest.fixture(scope="module")
def mast_plan():
    """Flat ground with a mast beside the route: the plan localizes on it."""
    t = Terrain(np.zeros((80, 200)), 0.1)
    mast = Landmark(10.0, 6.0, name="mast", height=1.5)
    unc = UncertaintyParams(k=0.05, initial=0.1, max=1.0, goal_max=0.6, floor=0.05)
    sensor = SensorParams(mount_height=1.0, d_min=1.0, d_max=7.0, margin=0.3)
    return plan(t, Robot(), (mast,), (2.0, 2.0, 0.0), (18.0, 2.0, 0.0), sensor=sensor, uncertainty=unc)


def test_flat_plan_predicts_linear_growth(flat_plan):
    p = flat_plan.path
    s = np.r_[0.0, np.cumsum(np.hypot(np.diff(p.x), np.diff(p.y)))]
    np.testing.assert_allclose(p.uncertainty, 0.1 + 0.05 * s, atol=1e-9)


def test_noiseless_tracker_reproduces_the_plan(flat_plan, mast_plan):
    for pl in (flat_plan, mast_plan):
        r = simulate_run(pl, seed=3, params=NOISELESS)
        res = pl.terrain.resolution
        assert r.outcome is Outcome.DONE
        assert r.final_error < res  # one cell
        assert r.max_deviation < res
        assert r.final_estimate_error == pytest.approx(0.0, abs=1e-9)
        assert r.all_valid and r.success
        # the tracker drove the plan's length within a cell
        assert r.distance == pytest.approx(pl.trajectory.distance_travelled, abs=res)


def test_measurement_noise_only_ekf_is_consistent(mast_plan):
    # NEES of (x, y, θ) at the last step, over runs: sum ~ chi2(3 N) when the filter is consistent
    params = SimParams(odometry_noise=0.0)
    mc = monte_carlo(mast_plan, runs=80, seed=11, params=params)
    assert all(r.fixes > 5 for r in mc.runs)
    nees = np.array([r.nees[-1] for r in mc.runs])
    n = nees.size
    lo, hi = stats.chi2.ppf([0.005, 0.995], 3 * n) / n
    assert lo <= nees.mean() <= hi, (nees.mean(), lo, hi)
    # and at a step in the middle of the run (after several fixes)
    mid = np.array([r.nees[r.nees.size // 2] for r in mc.runs])
    assert lo <= mid.mean() <= hi, (mid.mean(), lo, hi)


def test_flat_terrain_predicted_I_bounds_the_quantile(flat_plan):
    params = SimParams()
    mc = monte_carlo(flat_plan, runs=300, seed=5, params=params)
    q = params.quantile
    for d in (3.0, 6.0, 9.0, 12.0, 15.0, 17.5):
        err, pred = [], []
        for r in mc.runs:
            i = int(np.searchsorted(r.travelled, d))
            err.append(r.error[i])
            pred.append(r.predicted[i])
        observed = float(np.quantile(err, q))
        predicted = float(np.median(pred))
        # I(s) bounds the q-quantile of the radial error ...
        assert observed <= predicted, (d, observed, predicted)
        # ... tightly: the bias-driven part alone has the quantile sqrt(I_0² + (k s)²)
        assert observed >= 0.75 * math.sqrt(0.1**2 + (predicted - 0.1) ** 2), (d, observed, predicted)
    # the calibration of the realized I(s) (= I_0 + k s here): at most about 5 % of (run, configuration)
    # pairs exceed it, not far below (the bound is tight on a straight run), more runs at some configuration
    cal = calibration(mc)
    assert cal.runs == 300 and cal.pairs == 300 * len(flat_plan.trajectory)
    assert 0.005 <= cal.exceed_pairs <= 0.06, cal.exceed_pairs
    assert cal.exceed_pairs <= cal.exceed_any <= 0.5
    assert cal.exceed_pairs <= cal.exceed_worst <= cal.exceed_any
    assert 0.0 <= cal.worst_distance <= cal.profile["distance"][-1]
    assert np.all(cal.profile["error_quantile"] <= cal.profile["realized"] + 0.02)


def test_same_seed_same_results_and_seeds_differ(mast_plan):
    sc = scenario(mast_plan)
    a = monte_carlo(sc, runs=4, seed=2)
    b = monte_carlo(sc, runs=4, seed=2)
    c = monte_carlo(sc, runs=4, seed=3)
    for ra, rb in zip(a.runs, b.runs):
        np.testing.assert_array_equal(ra.true, rb.true)
        np.testing.assert_array_equal(ra.estimate, rb.estimate)
        assert ra.to_dict() == rb.to_dict()
    assert a.summary == b.summary
    assert not np.array_equal(a.runs[0].true, c.runs[0].true)


def test_process_count_does_not_change_results(mast_plan):
    sc = scenario(mast_plan)
    one = monte_carlo(sc, runs=6, seed=9, workers=1)
    two = monte_carlo(sc, runs=6, seed=9, workers=2)
    assert [r.index for r in two.runs] == list(range(6))
    for ra, rb in zip(one.runs, two.runs):
        np.testing.assert_array_equal(ra.true, rb.true)
        assert ra.to_dict() == rb.to_dict()
    assert one.summary == two.summary


def test_single_run_is_run_zero_of_its_seed(mast_plan):
    sc = scenario(mast_plan)
    mc = monte_carlo(sc, runs=2, seed=4)
    r = simulate_run(sc, np.random.SeedSequence(4).spawn(2)[1])
    np.testing.assert_array_equal(r.true, mc.runs[1].true)


def test_dead_reckoning_without_tracked_landmark(mast_plan):
    # a plan that tracks nothing runs on odometry alone, unless fixes are opportunistic
    blind = plan(
        mast_plan.terrain,
        Robot(),
        (),
        mast_plan.q_start,
        mast_plan.q_goal,
        sensor=mast_plan.sensor,
        uncertainty=blind_uncertainty(mast_plan.uncertainty),
    )
    lms = mast_plan.landmarks
    r = simulate_run(scenario(blind, landmarks=lms, goal_tolerance=0.6), seed=1)
    assert r.fixes == 0
    r2 = simulate_run(scenario(blind, SimParams(opportunistic=True), landmarks=lms, goal_tolerance=0.6), seed=1)
    assert r2.fixes > 0
    assert r2.fixes_confirmed == r2.fixes  # flat ground: the exact sensor pose sees it too


def test_blind_uncertainty_lifts_the_bounds():
    u = blind_uncertainty(UncertaintyParams(k=0.04, initial=0.1, max=1.0, goal_max=0.8))
    assert u.max == math.inf and u.goal_max == math.inf and not u.dilate_cost and u.k == 0.04


def test_wilson_interval_and_rayleigh_factor():
    lo, hi = wilson_interval(190, 200)
    assert lo == pytest.approx(0.91042, abs=1e-5) and hi == pytest.approx(0.9726, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    # c_q is the q-quantile radius of a unit 2-D Gaussian
    rng = np.random.default_rng(0)
    r = np.hypot(*rng.standard_normal((2, 200_000)))
    assert np.quantile(r, 0.95) == pytest.approx(rayleigh_factor(0.95), rel=0.01)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 5000).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_interval_contains_the_rate_and_narrows(case):
    k, n = case
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n + 1e-12 and k / n - 1e-12 <= hi <= 1.0
    lo4, hi4 = wilson_interval(4 * k, 4 * n)
    assert hi4 - lo4 <= hi - lo + 1e-12


@pytest.mark.parametrize("bad", [dict(quantile=1.0), dict(step=0.0), dict(range_sigma=-1.0), dict(lookahead=math.nan)])
def test_bad_params_raise(bad):
    with pytest.raises(ValueError):
        SimParams(**bad)


def test_bad_arguments_raise(mast_plan):
    with pytest.raises(ValueError, match="runs"):
        monte_carlo(mast_plan, runs=0)
    with pytest.raises(ValueError, match="goal tolerance"):
        blind = plan(
            mast_plan.terrain,
            Robot(),
            (),
            mast_plan.q_start,
            mast_plan.q_goal,
            uncertainty=blind_uncertainty(mast_plan.uncertainty),
        )
        scenario(blind)


def test_simulate_command_writes_json_and_figures(mast_plan, tmp_path, capsys):
    import json

    from roughnav.cli.simulate import simulate_command
    from roughnav.io.problem import Problem

    p = mast_plan
    problem = Problem(
        terrain=p.terrain,
        robot=p.robot,
        landmarks=p.landmarks,
        q_start=p.q_start,
        q_goal=p.q_goal,
        sensor=p.sensor,
        uncertainty=p.uncertainty,
    )
    code = simulate_command(problem, 3, tmp_path / "out", seed=1, workers=1, progress=False)
    assert code == 0
    doc = json.loads((tmp_path / "out" / "simulate.json").read_text())
    assert doc["schema"] == "roughnav.simulate/1"
    for name in ("aware", "blind"):
        s = doc[name]["summary"]
        assert s["runs"] == 3 and len(doc[name]["runs"]) == 3
        assert 0.0 <= s["success_interval"][0] <= s["success_rate"] <= s["success_interval"][1] <= 1.0
    assert doc["aware"]["landmarks_tracked"] == ["mast"] and doc["blind"]["landmarks_tracked"] == []
    for png in ("simulate_fans.png", "simulate_error.png", "simulate_calibration.png"):
        assert (tmp_path / "out" / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cal = doc["aware"]["calibration"]
    assert cal["runs"] == 3 and cal["configurations"] == len(p.trajectory)
    assert 0.0 <= cal["exceed_pairs"] <= cal["exceed_any"] <= 1.0
    assert cal["realized_goal_uncertainty_m"] == pytest.approx(float(p.trajectory.uncertainty[-1]))
    assert cal["planned_goal_uncertainty_m"] == pytest.approx(float(p.path.uncertainty[-1]), abs=1e-9)
    assert doc["aware"]["fix_spacing_m"] == p.uncertainty.fix_spacing
    out = capsys.readouterr().out
    assert "landmark-aware: success" in out and "landmark-blind: success" in out
    assert "landmark-aware: at the goal I planned" in out and "error > realized I in" in out


def test_sensor_model_of_the_plan_is_the_default(mast_plan):
    # the scenario's sensor is the plan's sensor on the plan's robot; passing it changes nothing
    model = SensorModel.of(mast_plan.sensor, mast_plan.robot)
    sc = scenario(mast_plan)
    assert sc.sensor == model
    a = simulate_run(sc, seed=2)
    b = simulate_run(mast_plan, seed=2, sensor=model)
    np.testing.assert_array_equal(a.true, b.true)
    assert a.fixes_confirmed == b.fixes_confirmed


def test_names_stay_importable_from_the_simulate_module():
    import roughnav.sim.simulate as old

    for name in ("Scenario", "scenario", "simulate_run", "monte_carlo", "RunResult", "Comparison", "compare"):
        assert getattr(old, name) is getattr(roughnav.sim, name)
    with pytest.raises(AttributeError):
        _ = old.no_such_name
