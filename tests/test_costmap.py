"""Tests of the cost map (paper §3.1.1) and the dilated cost Γ(P, I) (§3.1.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import gaussian_hill, plane, step, twisted
from roughnav import Terrain, fractal_surface
from roughnav.cost.costmap import CostMap, CostParams, DilatedCost, cost_map, dilate_cost, disc_offsets


def _disc_cells(cm_shape, i, j, radius_cells):
    """Indices of the in-map cells whose centres lie within ``radius_cells`` of (i, j) (plain numpy)."""
    h, w = cm_shape
    ii, jj = np.mgrid[0:h, 0:w]
    d2 = (ii - i) ** 2 + (jj - j) ** 2
    return np.nonzero(d2 <= radius_cells**2 * (1 + 1e-9))


# ---------------------------------------------------------------------------- parameters


@pytest.mark.parametrize("name", ["r_cd", "slope_max", "roughness_max", "w_slope", "w_roughness"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x", None])
def test_params_reject_non_positive_or_non_finite(name, bad):
    with pytest.raises(ValueError, match=name):
        CostParams(**{name: bad})


def test_params_defaults_and_slope_limit():
    p = CostParams()
    assert p.r_cd == 0.8 and p.slope_max == pytest.approx(math.radians(20)) and p.roughness_max == 0.25
    with pytest.raises(ValueError, match="slope_max"):
        CostParams(slope_max=math.pi / 2)


def test_disc_smaller_than_a_cell_is_rejected():
    with pytest.raises(ValueError, match="r_cd"):
        cost_map(plane(), CostParams(r_cd=0.05))


# ---------------------------------------------------------------------------- analytic terrains


@pytest.mark.parametrize("gx,gy", [(0.0, 0.0), (0.2, 0.0), (0.0, -0.3), (0.15, 0.25), (-1.0, 2.0)])
def test_plane_slope_normal_height_exact(gx, gy):
    t = plane((48, 56), 0.1, gx=gx, gy=gy, z0=37.0, origin=(5.0, -3.0))
    cm = cost_map(t, CostParams(r_cd=0.6))
    # every cell, border cells (partial discs) included, fits the plane exactly
    assert np.all(np.isfinite(cm.slope))
    np.testing.assert_allclose(cm.slope, math.atan(math.hypot(gx, gy)), rtol=0, atol=1e-9)
    n = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)
    np.testing.assert_allclose(cm.normal, np.broadcast_to(n, cm.normal.shape), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(cm.normal, axis=2), 1.0, atol=1e-12)
    np.testing.assert_allclose(cm.plane_height, t.elevation, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cm.roughness, 0.0, atol=1e-9)
    np.testing.assert_allclose(cm.roughness_rms, 0.0, atol=1e-9)


def test_plane_cost_formula_and_border():
    p = CostParams(r_cd=0.5, slope_max=0.3, roughness_max=0.1, w_slope=2.0, w_roughness=0.5)
    t = plane((40, 40), 0.1, gx=0.1)
    cm = cost_map(t, p)
    inner = cm.cost[5:-5, 5:-5]
    s = math.atan(0.1)
    np.testing.assert_allclose(inner, 1 + 2.0 * s / 0.3, atol=1e-9)
    # a disc that leaves the map is treated as unknown terrain: inf on a 5-cell frame
    frame = np.ones((40, 40), bool)
    frame[5:-5, 5:-5] = False
    assert np.all(np.isinf(cm.cost[frame]))
    # too steep: forbidden everywhere, layers still there
    steep = cost_map(plane((40, 40), 0.1, gx=0.5), p)
    assert np.all(np.isinf(steep.cost))
    np.testing.assert_allclose(steep.slope, math.atan(0.5), atol=1e-9)


def test_twisted_saddle_matches_closed_form():
    a = 0.8
    t = twisted((50, 50), 0.1, a=a)
    cm = cost_map(t, CostParams(r_cd=0.7))
    cx = cy = 0.1 * 49 / 2
    di, dj = disc_offsets(7.0)
    max_uv = np.max(np.abs(di * dj)) * 0.01
    rms_uv = math.sqrt(np.mean((di * dj * 0.01) ** 2))
    for i, j in [(7, 7), (20, 31), (25, 25), (42, 10)]:
        x, y = t.index_to_world(i, j)
        gx, gy = a * (y - cy), a * (x - cx)
        assert cm.slope[i, j] == pytest.approx(math.atan(math.hypot(gx, gy)), abs=1e-9)
        assert cm.plane_height[i, j] == pytest.approx(a * (x - cx) * (y - cy), abs=1e-9)
        assert cm.roughness[i, j] == pytest.approx(a * max_uv, abs=1e-9)
        assert cm.roughness_rms[i, j] == pytest.approx(a * rms_uv, abs=1e-9)


@pytest.mark.parametrize("h", [0.05, 0.3, 2.0])
def test_single_cell_bump_height_is_the_roughness(h):
    z = np.full((41, 41), 3.0)
    z[20, 20] += h
    cm = cost_map(Terrain(z, 0.1), CostParams(r_cd=0.8))
    n = len(disc_offsets(8.0)[0])
    # on the bump the symmetric disc fits a flat plane at 3 + h/N: residual h (1 - 1/N)
    assert cm.roughness[20, 20] == pytest.approx(h * (1 - 1 / n), rel=1e-9)
    assert abs(cm.roughness[20, 20] - h) <= 0.01 * h
    assert np.nanmax(cm.roughness) <= h * (1 + 1e-12)
    # beyond r_cd the bump is not seen
    ii, jj = np.mgrid[0:41, 0:41]
    far = (ii - 20) ** 2 + (jj - 20) ** 2 > 64
    np.testing.assert_allclose(cm.roughness[far], 0.0, atol=1e-9)


def test_step_roughness_bounded_by_height_and_local():
    hgt = 0.2
    t = step((40, 60), 0.1, height=hgt, x_step=3.0)
    cm = cost_map(t, CostParams(r_cd=0.5))
    assert np.nanmax(cm.roughness) <= hgt
    assert np.nanmax(cm.roughness) > 0.5 * hgt
    x = t.x
    far = np.abs(x - 2.95) > 0.55
    np.testing.assert_allclose(cm.roughness[:, far], 0.0, atol=1e-9)
    np.testing.assert_allclose(cm.slope[:, far], 0.0, atol=1e-9)


def test_gaussian_hill_slope_follows_gradient():
    t = gaussian_hill((100, 100), 0.1, height=1.0, sigma=2.0)
    cm = cost_map(t, CostParams(r_cd=0.3))
    gy, gx = np.gradient(t.elevation, 0.1)
    inner = (slice(10, -10), slice(10, -10))
    np.testing.assert_allclose(cm.slope[inner], np.arctan(np.hypot(gx, gy))[inner], atol=5e-3)
    assert np.all(cm.normal[..., 2] > 0)


# ---------------------------------------------------------------------------- unknown cells


def test_unknown_cells_forbid_exactly_the_cells_within_r_cd():
    rng = np.random.default_rng(4)
    z = np.zeros((60, 70))
    holes = rng.random(z.shape) < 0.004
    holes[30, 35] = True
    z[holes] = np.nan
    cm = cost_map(Terrain(z, 0.1), CostParams(r_cd=0.8))
    hi, hj = np.nonzero(holes)
    ii, jj = np.mgrid[0:60, 0:70]
    d2 = (ii[..., None] - hi) ** 2 + (jj[..., None] - hj) ** 2
    near_hole = (d2 <= 64).any(axis=-1)
    leaves_map = (ii < 8) | (ii > 51) | (jj < 8) | (jj > 61)
    expected_inf = near_hole | leaves_map
    assert np.array_equal(np.isinf(cm.cost), expected_inf)
    np.testing.assert_allclose(cm.cost[~expected_inf], 1.0, atol=1e-12)
    # flat ground next to holes still fits (fewer cells): layers stay finite off the holes
    assert np.all(np.isfinite(cm.slope[~holes]))
    np.testing.assert_allclose(cm.slope[~holes], 0.0, atol=1e-9)


def test_no_fit_possible_gives_nan_layers():
    z = np.full((30, 30), np.nan)
    z[15, 5:25] = 1.0  # a single known row: every disc sees collinear cells
    cm = cost_map(Terrain(z, 0.1), CostParams(r_cd=0.3))
    assert np.all(np.isnan(cm.slope)) and np.all(np.isnan(cm.normal)) and np.all(np.isnan(cm.plane_height))
    assert np.all(np.isinf(cm.cost))


# ---------------------------------------------------------------------------- against lstsq


def _lstsq_reference(t: Terrain, i: int, j: int, r_cd: float):
    res = t.resolution
    ii, jj = _disc_cells(t.shape, i, j, r_cd / res)
    zk = t.elevation[ii, jj]
    ok = np.isfinite(zk)
    u = (jj[ok] - j) * res
    v = (ii[ok] - i) * res
    a_mat = np.column_stack([np.ones(ok.sum()), u, v])
    coef, *_ = np.linalg.lstsq(a_mat, zk[ok], rcond=None)
    resid = zk[ok] - a_mat @ coef
    return coef, np.max(np.abs(resid)), math.sqrt(np.mean(resid**2))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_moment_fit_equals_lstsq_on_random_fractal_terrain(seed):
    rng = np.random.default_rng(seed)
    shape = (70, 90)
    z = 250.0 + fractal_surface(shape, 0.1, amplitude=0.4, seed=seed)
    z[rng.random(shape) < 0.01] = np.nan
    t = Terrain(z, 0.1, origin=(1000.0, 2000.0))
    r_cd = float(rng.choice([0.3, 0.55, 0.8]))
    cm = cost_map(t, CostParams(r_cd=r_cd))
    cells = np.column_stack([rng.integers(0, shape[0], 60), rng.integers(0, shape[1], 60)])
    cells = np.vstack([cells, [[0, 0], [69, 89], [0, 45], [35, 0]]])
    for i, j in cells:
        coef, rmax, rrms = _lstsq_reference(t, int(i), int(j), r_cd)
        gx, gy = coef[1], coef[2]
        assert cm.plane_height[i, j] == pytest.approx(coef[0], abs=1e-9)
        assert cm.slope[i, j] == pytest.approx(math.atan(math.hypot(gx, gy)), abs=1e-9)
        n = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)
        np.testing.assert_allclose(cm.normal[i, j], n, atol=1e-9)
        assert cm.roughness[i, j] == pytest.approx(rmax, abs=1e-9)
        assert cm.roughness_rms[i, j] == pytest.approx(rrms, abs=1e-9)


def test_costmap_metadata_and_readonly():
    t = plane((30, 30), 0.2, gx=0.1, origin=(3.0, 4.0))
    cm = cost_map(t, CostParams(r_cd=0.6))
    assert isinstance(cm, CostMap)
    assert cm.resolution == 0.2 and cm.origin == (3.0, 4.0) and cm.shape == (30, 30)
    for layer in (cm.slope, cm.roughness, cm.roughness_rms, cm.cost, cm.plane_height):
        assert layer.shape == (30, 30) and layer.dtype == np.float64
    assert cm.normal.shape == (30, 30, 3)
    with pytest.raises(ValueError):
        cm.cost[0, 0] = 1.0
    assert np.nanmin(cm.cost) >= 1.0
    assert np.array_equal(cm.traversable, np.isfinite(cm.cost))


# ---------------------------------------------------------------------------- dilated cost


def _random_cost(rng, shape):
    cost = 1.0 + rng.random(shape) * 2.0
    cost[rng.random(shape) < 0.02] = np.inf
    return cost


def _brute_max(cost, i, j, radius_cells, tol=1e-9):
    h, w = cost.shape
    ii, jj = np.mgrid[0:h, 0:w]
    inside = (ii - i) ** 2 + (jj - j) ** 2 <= radius_cells**2 * (1 + tol)
    return cost[inside].max()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), res=st.sampled_from([0.05, 0.1, 0.25, 1.0]), n_cells=st.floats(0.0, 9.0))
def test_dilated_cost_equals_brute_force_and_rounds_up(seed, res, n_cells):
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(5, 30)), int(rng.integers(5, 30)))
    cost = _random_cost(rng, shape)
    d = dilate_cost(cost, res, n_cells * res)
    assert d.radii[0] == 0.0 and d.radii[-1] >= n_cells * res - 1e-12
    assert np.all(np.diff(d.radii) > 0)
    rows = rng.integers(0, shape[0], 20)
    cols = rng.integers(0, shape[1], 20)
    radii = rng.uniform(0.0, n_cells * res, 20)
    got = d.at(rows, cols, radii)
    for g, i, j, r in zip(got, rows, cols, radii):
        k = d.level(r)
        assert d.radii[k] >= r and (k == 0 or d.radii[k - 1] < r)
        assert g == _brute_max(cost, i, j, d.radii[k] / res)
        assert g >= _brute_max(cost, i, j, r / res, tol=0.0)
    # every level of the stack equals the brute-force max filter
    i0, j0 = int(rows[0]), int(cols[0])
    for k, r in enumerate(d.radii):
        assert d.stack[k, i0, j0] == _brute_max(cost, i0, j0, r / res)


def test_dilated_cost_monotone_in_radius_and_inf_beyond():
    rng = np.random.default_rng(7)
    cost = _random_cost(rng, (40, 50))
    d = dilate_cost(cost, 0.1, 1.2)
    assert np.all(d.stack[1:] >= d.stack[:-1])
    assert np.array_equal(d.stack[0], cost)
    radii = np.linspace(0, 1.2, 97)
    vals = d.at(np.full(97, 20), np.full(97, 25), radii)
    assert np.all(vals[1:] >= vals[:-1])
    assert d.at(20, 25, 1.2000001) == math.inf
    assert d.level(1.3) == len(d.radii)


def test_dilated_cost_layout_and_levels():
    cost = np.ones((20, 30))
    d = dilate_cost(cost, 0.1, 0.95)
    np.testing.assert_allclose(d.radii, 0.1 * np.arange(11))
    assert d.stack.flags.c_contiguous and d.stack.dtype == np.float64 and d.radii.dtype == np.float64
    assert d.stack.shape == (11, 20, 30) and d.nbytes == 11 * 20 * 30 * 8
    capped = dilate_cost(cost, 0.1, 10.0, max_levels=8)
    assert len(capped.radii) == 8 and capped.radii[-1] == pytest.approx(10.0)
    stepped = dilate_cost(cost, 0.1, 1.0, step=0.25)
    np.testing.assert_allclose(stepped.radii, [0, 0.25, 0.5, 0.75, 1.0])
    assert dilate_cost(cost, 0.1, 0.0).radii.tolist() == [0.0]


def test_dilated_cost_from_costmap_and_validation():
    t = gaussian_hill((40, 40), 0.1, height=0.5, sigma=1.0)
    cm = cost_map(t, CostParams(r_cd=0.3))
    a = dilate_cost(cm, None, 0.5)
    b = dilate_cost(cm.cost, 0.1, 0.5)
    assert isinstance(a, DilatedCost) and np.array_equal(a.stack, b.stack)
    with pytest.raises(ValueError, match="resolution"):
        dilate_cost(cm, 0.2, 0.5)
    with pytest.raises(ValueError, match="resolution"):
        dilate_cost(cm.cost, None, 0.5)
    with pytest.raises(ValueError, match="NaN"):
        dilate_cost(np.full((5, 5), np.nan), 0.1, 0.5)
    with pytest.raises(ValueError, match="max_radius"):
        dilate_cost(cm, None, -1.0)
    with pytest.raises(ValueError, match="step"):
        dilate_cost(cm, None, 1.0, step=0.0)
    with pytest.raises(ValueError, match="2-D"):
        dilate_cost(np.ones(5), 0.1, 0.5)


# ---------------------------------------------------------------------------- figures


def test_terrain_and_cost_map_figures_are_written(tmp_path):
    from roughnav.plotting import draw_terrain, hillshade, plot_cost_map, plot_terrain

    t = gaussian_hill((40, 50), 0.1, height=0.8, sigma=0.8)
    z = t.elevation.copy()
    z[5:8, 5:9] = np.nan
    t = t.with_elevation(z)
    cm = cost_map(t, CostParams(r_cd=0.3))
    plot_terrain(t, tmp_path / "terrain.png", title="hill")
    plot_cost_map(cm, t, tmp_path / "cost.png")
    for name in ("terrain.png", "cost.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    hs = hillshade(plane((10, 10), 0.1).elevation, 0.1)
    np.testing.assert_allclose(hs, math.sin(math.radians(45)), atol=1e-12)  # flat ground: sin(altitude)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    sm = draw_terrain(ax, t)
    assert sm.norm.vmin == pytest.approx(np.nanmin(z)) and ax.get_xlim()[0] == pytest.approx(-0.05)
    plt.close(fig)
    with pytest.raises(ValueError, match="grid"):
        plot_cost_map(cm, plane((10, 10), 0.1), tmp_path / "bad.png")


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 1000),
    offset=st.floats(-5000.0, 5000.0),
    gx=st.floats(-0.3, 0.3),
    gy=st.floats(-0.3, 0.3),
)
def test_adding_a_plane_tilts_the_fit_and_keeps_the_roughness(seed, offset, gx, gy):
    base = Terrain(fractal_surface((40, 48), 0.1, amplitude=0.1, seed=seed), 0.1)
    x, y = np.meshgrid(base.x, base.y)
    tilted = base.with_elevation(base.elevation + offset + gx * x + gy * y)
    p = CostParams(r_cd=0.4)
    a, b = cost_map(base, p), cost_map(tilted, p)
    np.testing.assert_allclose(b.roughness, a.roughness, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.roughness_rms, a.roughness_rms, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.plane_height, a.plane_height + offset + gx * x + gy * y, rtol=0, atol=1e-8)
    # the plane's gradient is the fitted one plus (gx, gy): compare through the normals
    ga = -a.normal[..., :2] / a.normal[..., 2:]
    gb = -b.normal[..., :2] / b.normal[..., 2:]
    np.testing.assert_allclose(gb - ga, np.broadcast_to([gx, gy], ga.shape), rtol=0, atol=1e-9)


def test_dilated_cost_rejects_inconsistent_arrays():
    with pytest.raises(ValueError, match="radii"):
        DilatedCost(np.array([0.5, 1.0]), np.ones((2, 3, 3)), 0.1)
    with pytest.raises(ValueError, match="stack"):
        DilatedCost(np.array([0.0, 1.0]), np.ones((3, 3, 3)), 0.1)


def test_map_smaller_than_the_disc_fits_but_forbids_everything():
    t = plane((12, 9), 0.1, gx=0.2, gy=0.1)
    cm = cost_map(t, CostParams(r_cd=0.8))
    np.testing.assert_allclose(cm.slope, math.atan(math.hypot(0.2, 0.1)), atol=1e-9)
    assert np.all(np.isinf(cm.cost))


# ---------------------------------------------------------------------------- cost terms


def test_cost_is_the_composition_of_its_terms_bit_for_bit():
    from roughnav.cost.plane import fit_planes
    from roughnav.cost.terms import DEFAULT_TERMS, compose_cost

    z = fractal_surface((60, 70), 0.1, seed=3, amplitude=0.02)
    z[20:23, 30:34] = np.nan
    t = Terrain(z, 0.1)
    params = CostParams(r_cd=0.5, w_slope=1.3, w_roughness=0.7)
    cm = cost_map(t, params)
    plane = fit_planes(t, params.r_cd)
    manual = np.where(
        (plane.base_cost == 1.0) & (plane.slope <= params.slope_max) & (plane.roughness <= params.roughness_max),
        1.0
        + params.w_slope * plane.slope / params.slope_max
        + params.w_roughness * plane.roughness / params.roughness_max,
        np.inf,
    )
    assert np.array_equal(cm.cost, manual)
    assert np.array_equal(compose_cost(plane, params, DEFAULT_TERMS), cm.cost)
    assert np.isfinite(cm.cost).any() and np.isinf(cm.cost).any()


def test_a_custom_term_shows_in_the_cost():
    from roughnav.cost.terms import DEFAULT_TERMS, CostTerm

    t = plane((300, 200), 0.1, 0.05, 0.02)  # composed in more than one band of rows
    params = CostParams(r_cd=0.5)
    penalty = np.zeros(t.shape)
    penalty[100:250, 25:35] = 0.75
    forbidden = np.zeros(t.shape, dtype=bool)
    forbidden[200, 30] = True
    bands = []

    def penalty_term(plane_fit, p):
        bands.append(plane_fit.rows)
        return penalty[plane_fit.rows], ~forbidden[plane_fit.rows]

    base = cost_map(t, params)
    with_term = cost_map(t, params, terms=DEFAULT_TERMS + (CostTerm("penalty", penalty_term),))
    assert len(bands) > 1
    finite = np.isfinite(base.cost) & ~forbidden
    np.testing.assert_allclose(with_term.cost[finite], base.cost[finite] + penalty[finite], rtol=0, atol=1e-12)
    assert np.isinf(with_term.cost[200, 30]) and np.isfinite(base.cost[200, 30])
    assert np.array_equal(with_term.slope, base.slope)
    from roughnav.cost.plane import fit_planes

    no_terms = cost_map(t, params, terms=()).cost
    assert np.array_equal(no_terms, fit_planes(t, params.r_cd).base_cost)
    assert set(np.unique(no_terms)) == {1.0, np.inf}


@pytest.mark.parametrize("holes", [False, True])
def test_the_fused_default_cost_is_the_numpy_composition_bit_for_bit(holes: bool) -> None:
    # cost_map forms the default terms inside the compiled plane fit; compose_cost is the numpy path every
    # other list of terms takes: both, on a fully known map and on one with unknown cells, several bands
    from roughnav.cost.plane import fit_planes, fit_planes_and_cost
    from roughnav.cost.terms import DEFAULT_TERMS, CostTerm, compose_cost

    z = fractal_surface((300, 180), 0.1, seed=11, amplitude=0.05)
    if holes:
        z[40:47, 100:109] = np.nan
    t = Terrain(z, 0.1)
    params = CostParams(r_cd=0.4, w_slope=0.9, w_roughness=2.1)
    fused = cost_map(t, params).cost
    plane = fit_planes(t, params.r_cd)
    numpy_path = compose_cost(plane, params, DEFAULT_TERMS)
    assert np.array_equal(fused, numpy_path)
    assert np.isfinite(fused).sum() > 1000 and np.isinf(fused).sum() > 100  # both kinds of cell are tested
    # the same terms in new objects: the numpy path, the same bits
    again = tuple(CostTerm(term.name, lambda p, q, f=term.function: f(p, q)) for term in DEFAULT_TERMS)
    assert np.array_equal(cost_map(t, params, terms=again).cost, fused)
    # without the limits the fit forms no cost, and its layers are the same
    plane2, none = fit_planes_and_cost(t, params.r_cd, None)
    assert none is None and np.array_equal(plane2.slope, plane.slope, equal_nan=True)
