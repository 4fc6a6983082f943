"""Tests of the uncertainty model (roughnav.sensing.uncertainty)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roughnav.sensing.uncertainty import UncertaintyParams, drift, localization_factor, localize


def test_params_defaults_and_validation():
    u = UncertaintyParams()
    assert u.goal_max <= u.max and u.dilate_cost and u.floor == 0.0
    with pytest.raises(ValueError, match="goal_max"):
        UncertaintyParams(max=1.0, goal_max=2.0)
    with pytest.raises(ValueError, match="initial"):
        UncertaintyParams(initial=3.0, max=2.0, goal_max=1.0)
    with pytest.raises(ValueError, match="k"):
        UncertaintyParams(k=-0.1)
    with pytest.raises(ValueError, match="floor"):
        UncertaintyParams(floor=1.5, goal_max=1.0)
    with pytest.raises(ValueError, match="epsilon"):
        UncertaintyParams(epsilon=0.1)
    assert UncertaintyParams(max=math.inf, goal_max=math.inf, dilate_cost=False).max == math.inf
    with pytest.raises(ValueError, match="max must be finite when dilate_cost"):
        UncertaintyParams(max=math.inf, goal_max=math.inf)


def test_drift():
    assert float(drift(0.1, 2.0, 1.5, 0.05)) == pytest.approx(0.25, abs=1e-15)
    np.testing.assert_allclose(
        drift([0.0, 1.0], [0.1, 0.1 * math.sqrt(2)], [1.0, 2.0], 0.1), [0.01, 1.0 + 0.02 * math.sqrt(2)], rtol=1e-15
    )


def test_localization_factor_formula():
    d_max = 10.0
    d = np.array([[[0.0, 5.0, 10.0, np.nan]], [[np.nan, 10.0, 2.5, np.nan]]])
    f, loc = localization_factor(d, d_max)
    assert loc.tolist() == [[True, True, True, False]]
    want = [
        1.0 - math.sqrt(1.0),  # d = 0: a perfect fix
        (1.0 - math.sqrt(0.5)) * 1.0,  # d = d_max gives factor 1
        1.0 * (1.0 - math.sqrt(0.75)),
        1.0,  # nothing visible
    ]
    np.testing.assert_allclose(f[0], want, rtol=1e-15, atol=1e-15)
    # beyond d_max the ratio is clipped: no information, not a negative root
    f2, _ = localization_factor(np.array([[12.0]]), d_max)
    assert f2[0] == 1.0
    f3, loc3 = localization_factor(None, 1.0, (2, 3))
    assert f3.shape == (2, 3) and not loc3.any() and np.all(f3 == 1.0)
    with pytest.raises(ValueError, match="d_max"):
        localization_factor(np.ones((1, 2, 2)), 0.0)


def test_localize_floor():
    out = localize([1.0, 1.0, 0.05, 0.05], [0.25, 0.25, 0.5, 1.0], [True, False, True, True], floor=0.1)
    np.testing.assert_allclose(out, [0.25, 1.0, 0.1, 0.1])


@settings(max_examples=100, deadline=None)
@given(
    i=st.floats(0, 5),
    d=st.sampled_from([0.1, 0.1 * math.sqrt(2)]),
    g=st.floats(1, 10),
    dist=st.floats(0, 12),
    floor=st.floats(0, 0.5),
)
def test_monotone_in_uncertainty(i, d, g, dist, floor):
    """The step update never inverts the order of two uncertainties (needed for exact dominance)."""
    f, loc = localization_factor(np.array([[dist]]), 12.0)
    a = localize(drift(i, d, g, 0.05), f, loc, floor)
    b = localize(drift(i + 0.1, d, g, 0.05), f, loc, floor)
    assert float(b[0]) >= float(a[0])
    assert 0.0 <= float(f[0]) <= 1.0
