"""Tests of the uncertainty model (roughnav.sensing.uncertainty)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roughnav.planning.path import propagate
from roughnav.sensing.uncertainty import (
    UncertaintyParams,
    _fix_nb,
    _step_nb,
    drift,
    fixes_per_step,
    localization_factor,
    localize,
    region_clearance,
    step_uncertainty,
)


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
    out = localize(
        [1.0, 1.0, 0.05, 0.05, 0.2], [0.25, 0.25, 0.5, 1.0, 0.25], [True, False, True, True, True], floor=0.1
    )
    # the floor bounds a fix from below, but a fix never raises an I' already below it
    np.testing.assert_allclose(out, [0.25, 1.0, 0.05, 0.05, 0.1])
    # the issue's case: I' = 0.04, F = 0.5, floor = 0.1 used to give 0.10
    assert float(localize(0.04, 0.5, True, 0.1)) == 0.04
    assert float(localize(0.04, 0.5, True, 0.1, step=0.1, spacing=1.0)) == 0.04


def test_params_localization_rule():
    u = UncertaintyParams()
    assert u.localization == "distance" and u.fix_spacing == 0.25 and u.spacing == 0.25 and not u.conservative
    assert UncertaintyParams(localization="per_cell").spacing == 0.0
    with pytest.raises(ValueError, match="localization"):
        UncertaintyParams(localization="per_step")
    with pytest.raises(ValueError, match="fix_spacing"):
        UncertaintyParams(fix_spacing=0.0)
    with pytest.raises(ValueError, match="fix_spacing"):
        UncertaintyParams(fix_spacing=math.inf)
    # the start may be known better than the sensor measures
    assert UncertaintyParams(initial=0.01, floor=0.1).initial == 0.01


def test_initial_below_floor_is_kept_by_fixes():
    """initial < floor: fixes leave I alone until drift has grown it past the floor, then bound it there."""
    n = 30
    d = np.full((1, 1, n), 0.5)  # a landmark visible everywhere, F = 0.29 per fix
    for rule in ("per_cell", "distance"):
        u = UncertaintyParams(
            k=0.1, initial=0.01, max=1.0, goal_max=1.0, floor=0.05, dilate_cost=False, localization=rule
        )
        wf = propagate(np.ones((1, n)), 0.1, (0, 0), (0, n - 1), distances=d, d_max=1.0, uncertainty=u)
        i = wf.path.uncertainty
        assert i[0] == 0.01
        # below the floor only drift acts: +0.01 m per 0.1 m cell
        np.testing.assert_allclose(i[1:4], [0.02, 0.03, 0.04], rtol=1e-12)
        assert np.all(np.diff(i[:5]) > 0)
        # once above it, the fixes hold I at the floor (per cell) or slow its growth, never below the floor
        assert np.all(i[4:] >= 0.05 - 1e-15)
        if rule == "per_cell":
            np.testing.assert_allclose(i[4:], 0.05, rtol=1e-12)
        else:
            assert np.all(i[5:] < 0.01 * np.arange(6, n + 1))


@settings(max_examples=300, deadline=None)
@given(
    ip=st.floats(0, 5),
    f=st.floats(0, 1),
    floor=st.floats(0, 1),
    spacing=st.one_of(st.just(0.0), st.floats(0.01, 5.0)),
    d=st.floats(0.01, 2.0),
)
def test_a_fix_never_raises_the_uncertainty(ip, f, floor, spacing, d):
    """min(I', max(floor, F**n I')) <= I', >= min(I', floor), and the compiled twin agrees bit for bit."""
    out = float(localize(ip, f, True, floor, step=d, spacing=spacing))
    assert out <= ip
    assert out >= min(ip, floor)
    n = float(fixes_per_step(d, spacing))
    assert out == pytest.approx(min(ip, max(floor, f**n * ip)), rel=1e-12, abs=0.0)
    # the compiled twin: the same formula (its pow may differ from numpy's in the last bit)
    assert _fix_nb(ip, d, f, True, floor, spacing) == pytest.approx(out, rel=1e-14, abs=0.0)
    assert _fix_nb(ip, d, f, True, floor, spacing) <= ip
    assert _fix_nb(ip, d, f, False, floor, spacing) == ip


@settings(max_examples=100, deadline=None)
@given(
    i=st.floats(0, 2),
    d=st.floats(0.01, 1.0),
    g=st.floats(1, 10),
    dist=st.floats(0, 12),
    floor=st.floats(0, 0.5),
    rule=st.sampled_from(["per_cell", "distance"]),
)
def test_numpy_and_compiled_step_agree(i, d, g, dist, floor, rule):
    u = UncertaintyParams(k=0.05, floor=floor, max=3.0, goal_max=0.5 if floor <= 0.5 else floor, localization=rule)
    f, loc = localization_factor(np.array([[dist]]), 12.0)
    want = float(step_uncertainty(i, d, 1.0 * g, f[0], loc[0], u))
    fac = np.where(loc, f, 2.0)
    got, fixed = _step_nb(i, d, g, u.k, 0, fac, np.zeros((0, 1)), np.zeros((0, 1)), u.floor, u.spacing)
    assert got == pytest.approx(want, rel=1e-14, abs=0.0) and fixed == bool(loc[0])


def test_conservative_factor_and_clearance():
    vis = np.zeros((1, 1, 6), dtype=bool)
    vis[0, 0, 1:5] = True
    clr = region_clearance(vis, 0.5)
    np.testing.assert_allclose(clr[0, 0], [-1.0, 0.5, 1.0, 1.0, 0.5, -1.0])
    assert np.all(region_clearance(np.ones((2, 2), dtype=bool), 1.0) == np.inf)
    d = np.where(vis, 5.0, np.nan)
    f, loc = localization_factor(d, 10.0, clearance=clr, uncertainty_prime=0.75)
    assert loc[0].tolist() == [False, False, True, True, False, False]
    np.testing.assert_allclose(f[0, 2], 1.0 - math.sqrt(0.5))
    with pytest.raises(ValueError, match="uncertainty_prime"):
        localization_factor(d, 10.0, clearance=clr)
    with pytest.raises(ValueError, match="resolution"):
        region_clearance(vis, 0.0)


def _corridor_exit_uncertainty(res, rule, conservative=False):
    """A straight 10 m corridor that crosses 2 m of a region (x in [4, 6) m) at d = 0.9·D_max.

    floor 0, k = 0.03, initial 0.1 m: I at the first cell after the region.
    """
    d_max = 6.0
    n = int(round(10.0 / res)) + 1
    x = np.arange(n) * res
    inside = (x >= 4.0 - 1e-9) & (x < 6.0 - 1e-9)
    d = np.where(inside, 0.9 * d_max, np.nan)[None, None, :]
    u = UncertaintyParams(
        fix_spacing=1.0,
        k=0.03,
        initial=0.1,
        max=5.0,
        goal_max=5.0,
        floor=0.0,
        dilate_cost=False,
        localization=rule,
        conservative=conservative,
    )
    out = []
    for mode in ("exact", "paper"):
        wf = propagate(np.ones((1, n)), res, (0, 0), (0, n - 1), distances=d, d_max=d_max, uncertainty=u, mode=mode)
        out.append(float(wf.path.uncertainty[int(np.argmax(~inside & (x > 4.0)))]))
    assert out[0] == out[1]  # one row: both path modes follow the corridor
    return out[0]


def test_corridor_fixes_in_distance_do_not_depend_on_the_grid():
    grids = (0.2, 0.1, 0.05)
    dist = [_corridor_exit_uncertainty(r, "distance") for r in grids]
    assert max(dist) <= 1.10 * min(dist), dist
    # the model's limit for small cells, dI/dx = k − λ·I in the region (λ = −ln F per metre of one
    # fix per metre): I = I_0·e^(−2λ) + k/λ·(1 − e^(−2λ)) with I_0 = 0.1 + 0.03·4 m at the entry
    lam = -math.log(1.0 - math.sqrt(1.0 - 0.9))
    e = math.exp(-2.0 * lam)
    assert dist[-1] == pytest.approx((0.1 + 0.03 * 4.0) * e + 0.03 / lam * (1.0 - e), rel=0.01)
    # the paper's per-cell rule compounds with the number of cells: halving the cell halves I
    cell = [_corridor_exit_uncertainty(r, "per_cell") for r in grids]
    np.testing.assert_allclose(cell, [0.0235, 0.0096, 0.0047], atol=5e-4)
    assert cell[0] / cell[1] > 1.8 and cell[1] / cell[2] > 1.8


@settings(max_examples=100, deadline=None)
@given(
    i=st.floats(0, 5),
    d=st.sampled_from([0.1, 0.1 * math.sqrt(2)]),
    g=st.floats(1, 10),
    dist=st.floats(0, 12),
    floor=st.floats(0, 0.5),
    spacing=st.one_of(st.just(0.0), st.floats(0.05, 3.0)),
    clear=st.floats(0.0, 3.0),
)
def test_monotone_in_uncertainty(i, d, g, dist, floor, spacing, clear):
    """The step update never inverts the order of two uncertainties (needed for exact dominance).

    Under every rule: per cell, per distance, and conservative (a landmark
    counts only while its region's clearance ``clear`` is >= I').
    """
    f, loc = localization_factor(np.array([[dist]]), 12.0)
    a = localize(drift(i, d, g, 0.05), f, loc, floor, step=d, spacing=spacing)
    b = localize(drift(i + 0.1, d, g, 0.05), f, loc, floor, step=d, spacing=spacing)
    assert float(b[0]) >= float(a[0])
    ia, ib = drift(i, d, g, 0.05), drift(i + 0.1, d, g, 0.05)
    ca = localize(ia, *localization_factor(np.array([[dist]]), 12.0, clearance=[[clear]], uncertainty_prime=ia), floor)
    cb = localize(ib, *localization_factor(np.array([[dist]]), 12.0, clearance=[[clear]], uncertainty_prime=ib), floor)
    assert float(cb[0]) >= float(ca[0])
    assert float(b[0]) >= float(a[0])
    assert 0.0 <= float(f[0]) <= 1.0
