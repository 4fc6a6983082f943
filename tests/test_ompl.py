"""roughnav.ompl: the plain validity callable always; the OMPL StateValidityChecker subclass when OMPL is installed."""

from __future__ import annotations

import numpy as np
import pytest

import roughnav
from roughnav.ompl import ValidityChecker, state_validity_checker
from roughnav.sensing.sensor import SensorModel


@pytest.fixture(scope="module")
def example():
    ex = roughnav.two_landmarks()
    robot = roughnav.Robot()
    return ex, robot, roughnav.cost_map(ex.terrain, ex.cost)


def _states(ex, n=400, seed=3):
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = ex.terrain.extent
    return rng.uniform(xmin - 1, xmax + 1, n), rng.uniform(ymin - 1, ymax + 1, n), rng.uniform(-np.pi, np.pi, n)


def test_the_callable_is_the_chassis_verdict(example) -> None:
    ex, robot, _ = example
    checker = ValidityChecker(ex.terrain, robot)
    x, y, th = _states(ex)
    got = checker.valid(x, y, th)
    inside = ex.terrain.contains(x, y)
    want = inside & np.asarray(robot.is_valid(ex.terrain, x, y, th))
    np.testing.assert_array_equal(got, want)
    assert got.any() and (~got).any() and (~inside).any()
    k = int(np.flatnonzero(got)[0])
    assert checker(x[k], y[k], th[k]) is True and checker.is_valid(x[k], y[k], th[k]) is True
    assert checker(float("nan"), 0.0, 0.0) is False


def test_costmap_allowed_cells_and_landmarks_narrow_it(example) -> None:
    ex, robot, cm = example
    t = ex.terrain
    x, y, th = _states(ex, seed=5)
    base = ValidityChecker(t, robot).valid(x, y, th)
    half = np.zeros(t.shape, dtype=bool)
    half[:, : t.shape[1] // 2] = True
    r, c = t.nearest_cell(x, y)
    on = t.contains(x, y)
    rc, cc = np.clip(r, 0, t.shape[0] - 1), np.clip(c, 0, t.shape[1] - 1)
    got = ValidityChecker(t, robot, costmap=cm, allowed=half).valid(x, y, th)
    np.testing.assert_array_equal(got, base & on & half[rc, cc] & np.isfinite(cm.cost)[rc, cc])
    seeing = ValidityChecker(t, robot, landmarks=ex.landmarks, sensor=ex.sensor).valid(x, y, th)
    pl = robot.place(t, x, y, th)
    targets = [np.asarray(lm.position(t)) for lm in ex.landmarks]
    model = SensorModel.of(ex.sensor, robot)
    head = model.position(pl.origin, pl.sensor_axes)
    seen = model.sight(t, head, pl.sensor_axes, np.asarray(pl.valid), targets)[0]
    np.testing.assert_array_equal(seeing, base & seen)
    assert seeing.any() and (base & ~seeing).any()
    with pytest.raises(ValueError, match="shape"):
        ValidityChecker(t, robot, allowed=np.ones((3, 3), dtype=bool))


def test_importing_the_module_does_not_import_ompl() -> None:
    import subprocess
    import sys

    code = "import sys, roughnav.ompl; print('ompl' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "False"


def test_the_ompl_subclass_plans_with_roughnav_validity(example) -> None:
    ob = pytest.importorskip("ompl.base")
    og = pytest.importorskip("ompl.geometric")
    ou = pytest.importorskip("ompl.util")
    ou.setLogLevel(ou.LogLevel.LOG_NONE if hasattr(ou, "LogLevel") else ou.LOG_NONE)
    ou.RNG.setSeed(12)  # a reproducible run (before any sampler exists in this process)
    import roughnav.ompl as rompl

    ex, robot, cm = example
    t = ex.terrain
    checker = ValidityChecker(t, robot, costmap=cm)
    space = ob.SE2StateSpace()
    bounds = ob.RealVectorBounds(2)
    xmin, xmax, ymin, ymax = t.extent
    for axis, (low, high) in enumerate(((xmin, xmax), (ymin, ymax))):
        bounds.setLow(axis, low)
        bounds.setHigh(axis, high)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    svc = state_validity_checker(si, checker)
    assert isinstance(svc, ob.StateValidityChecker) and isinstance(svc, rompl.StateValidityChecker)
    ss.setStateValidityChecker(svc)
    si.setStateValidityCheckingResolution(0.5 * t.resolution / space.getMaximumExtent())
    state = space.allocState()
    x, y, th = _states(ex, n=60, seed=9)
    for xi, yi, ti in zip(x, y, th):
        state.setX(float(xi))
        state.setY(float(yi))
        state.setYaw(float(ti))
        assert si.isValid(state) == checker(xi, yi, ti)
    start, goal = space.allocState(), space.allocState()
    for s, q in ((start, ex.start), (goal, ex.goal)):
        s.setX(q[0])
        s.setY(q[1])
        s.setYaw(q[2])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(si))
    assert ss.solve(20.0) and ss.haveExactSolutionPath()
    path = ss.getSolutionPath()  # its vertices, each checked by OMPL through the adapter
    xs = np.array([path.getState(i).getX() for i in range(path.getStateCount())])
    ys = np.array([path.getState(i).getY() for i in range(path.getStateCount())])
    ths = np.array([path.getState(i).getYaw() for i in range(path.getStateCount())])
    assert len(xs) >= 2 and checker.valid(xs, ys, ths).all()  # every state OMPL kept is valid for roughnav
    assert (xs[0], ys[0]) == pytest.approx(ex.start[:2]) and (xs[-1], ys[-1]) == pytest.approx(ex.goal[:2])
