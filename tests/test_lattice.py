"""Tests of the control lattice: arcs, sample spacing, heading bins."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roughnav.planning.trajectory.lattice import (
    LatticeParams,
    arc_sample_count,
    arc_samples,
    control_set,
    heading_bin,
    wrap_angle,
)

finite = st.floats(-50, 50, allow_nan=False)
angle = st.floats(-10, 10, allow_nan=False)


def test_default_controls():
    p = LatticeParams()
    c = control_set(p, 0.1, 0.9)
    assert len(c) == 5 + 5 + 2
    assert np.all(c.length[:5] == p.step) and np.all(c.length[5:10] == -p.step)
    assert np.all(c.cost_factor[5:10] == p.backward_penalty)
    assert np.allclose(c.turn[10:], [p.spot_turn_angle, -p.spot_turn_angle])
    assert len(control_set(LatticeParams(backward=False, spot_turn=False), 0.1, 0.9)) == 5


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(step=0),
        dict(heading_bins=3),
        dict(backward_penalty=0.5),
        dict(goal_tolerance=(0.1, 0.1)),
        dict(curvatures=()),
        dict(batch=0),
        dict(forbidden_cost=float("inf")),
    ],
)
def test_bad_params_rejected(kwargs):
    with pytest.raises(ValueError, match="LatticeParams"):
        LatticeParams(**kwargs)


@settings(max_examples=200, deadline=None)
@given(finite, finite, angle, st.floats(-2, 2), st.floats(-3, 3))
def test_arc_lies_on_its_circle(x, y, th, k, u):
    xs, ys, ts = arc_samples(x, y, th, k, u, 0.0, 16)
    # heading grows linearly with arc length
    assert np.allclose(ts, th + k * u * np.arange(1, 17) / 16, atol=1e-12)
    if abs(k) > 1e-3:
        # centre of the circle is at distance 1/|k| to the left (k > 0) of the heading
        cx, cy = x - math.sin(th) / k, y + math.cos(th) / k
        assert np.allclose(np.hypot(xs - cx, ys - cy), 1 / abs(k), atol=1e-9 * max(1.0, 1 / abs(k)))
    else:
        # nearly straight: within the sagitta of the straight line
        sag = abs(k) * u * u / 2 + 1e-12
        d = -(xs - x) * math.sin(th) + (ys - y) * math.cos(th)
        assert np.all(np.abs(d) <= sag * 1.01)


@settings(max_examples=200, deadline=None)
@given(angle, st.floats(-2, 2), st.floats(0.05, 2.0), st.floats(0.02, 0.5))
def test_samples_half_a_cell_apart(th, k, u, res):
    n = int(arc_sample_count(u, 0.0, res, 0.9))
    xs, ys, _ = arc_samples(0.0, 0.0, th, k, u, 0.0, n)
    px = np.concatenate([[0.0], xs])
    py = np.concatenate([[0.0], ys])
    assert np.all(np.hypot(np.diff(px), np.diff(py)) <= res / 2 + 1e-12)


def test_spot_turn_sweep_spacing():
    n = int(arc_sample_count(0.0, 0.5, 0.1, 0.9))
    assert 0.9 * 0.5 / n <= 0.05 + 1e-12
    xs, ys, ts = arc_samples(1.0, 2.0, 0.3, 0.0, 0.0, 0.5, n)
    assert np.all(xs == 1.0) and np.all(ys == 2.0)
    assert np.isclose(ts[-1], 0.8)


@settings(max_examples=100, deadline=None)
@given(finite, finite, angle, st.floats(-2, 2), st.floats(0.05, 2.0))
def test_backward_undoes_forward(x, y, th, k, u):
    xs, ys, ts = arc_samples(x, y, th, k, u, 0.0, 4)
    xb, yb, tb = arc_samples(xs[-1], ys[-1], ts[-1], k, -u, 0.0, 4)
    assert np.allclose([xb[-1], yb[-1], tb[-1]], [x, y, th], atol=1e-9)


def test_padded_controls_repeat_their_end():
    c = control_set(LatticeParams(), 0.1, 0.9)
    xs, _ys, ts = arc_samples(0.0, 0.0, 0.0, c.curvature, c.length, c.turn, c.max_samples, c.samples)
    assert xs.shape == (len(c), c.max_samples)
    for i in range(len(c)):
        own_x, _own_y, own_t = arc_samples(0.0, 0.0, 0.0, c.curvature[i], c.length[i], c.turn[i], int(c.samples[i]))
        n = int(c.samples[i])
        assert np.allclose(xs[i, :n], own_x) and np.allclose(ts[i, :n], own_t)
        assert np.all(xs[i, n:] == xs[i, n - 1]) and np.all(ts[i, n:] == ts[i, n - 1])


def test_broadcasting_many_states():
    c = control_set(LatticeParams(), 0.1, 0.9)
    rng = np.random.default_rng(0)
    x, y, t = rng.uniform(-5, 5, (3, 7))
    xs, _ys, ts = arc_samples(
        x[:, None], y[:, None], t[:, None], c.curvature, c.length, c.turn, c.max_samples, c.samples
    )
    assert xs.shape == (7, len(c), c.max_samples)
    one = arc_samples(x[3], y[3], t[3], c.curvature, c.length, c.turn, c.max_samples, c.samples)
    assert np.array_equal(xs[3], one[0]) and np.array_equal(ts[3], one[2])


@settings(max_examples=200, deadline=None)
@given(st.floats(-100, 100, allow_nan=False), st.sampled_from([4, 36, 72, 360]))
def test_heading_bin(th, bins):
    b = int(heading_bin(th, bins))
    assert 0 <= b < bins
    centre = b * 2 * math.pi / bins
    assert abs(float(wrap_angle(th - centre))) <= math.pi / bins + 1e-9
    w = float(wrap_angle(th))
    assert -math.pi <= w < math.pi and math.isclose(math.cos(w), math.cos(th), abs_tol=1e-9)
