"""Landmark visibility regions and line of sight (paper §3.1.2)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _visibility_reference import gradient_planes, jacksboro_rover, landmarks_on, reference_clearance
from conftest import plane
from roughnav import Hill, Terrain, synthetic_terrain
from roughnav.sensing import viewshed
from roughnav.sensing.los import region_settings, segment_clear_exact
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import (
    Landmark,
    SensorParams,
    as_sensor_model,
    distance_stack,
    line_of_sight,
    sensor_positions,
    visibility_region,
    visibility_regions,
)

METHODS = ("exact", "sweep")
# a head that tilts freely: the geometric tests check range and line of sight alone
FREE = {"tilt_min": -math.pi / 2, "tilt_max": math.pi / 2}


# ---------------------------------------------------------------------- helpers
def vertical_planes(terrain: Terrain) -> SimpleNamespace:
    """Cost-map stand-in: vertical normals, fitted plane height = terrain height."""
    h, w = terrain.shape
    return SimpleNamespace(normal=np.broadcast_to([0.0, 0.0, 1.0], (h, w, 3)).copy(), plane_height=terrain.elevation)


def samples(s, l, margin, step):
    """The sample points of the segment s -> l (the documented sampling rule), plain numpy."""
    d = float(np.linalg.norm(l - s))
    t_end = 1.0 - margin / d
    n = max(1, math.ceil(float(np.linalg.norm((l - s)[:2])) * t_end / step))
    t = t_end * np.arange(n) / n
    return s + t[:, None] * (l - s)


def clearance(terrain, s, l, margin):
    """Smallest height of the sampled segment above the bilinear surface [m] and where it occurs."""
    p = samples(s, l, margin, terrain.resolution / 2)
    c = p[:, 2] - terrain.height(p[:, 0], p[:, 1])
    k = int(np.argmin(c))
    return float(c[k]), p[k]


# ---------------------------------------------------------------------- parameters and landmarks
def test_sensor_params_validation():
    with pytest.raises(ValueError, match="d_min < d_max"):
        SensorParams(d_min=5.0, d_max=5.0)
    with pytest.raises(ValueError, match="mount_height"):
        SensorParams(mount_height=-1.0)
    with pytest.raises(ValueError, match="margin"):
        SensorParams(margin=float("nan"))


def test_landmark_position():
    t = plane(gx=0.1, gy=0.0, z0=1.0)
    assert Landmark(2.0, 3.0, height=0.5).position(t) == pytest.approx((2.0, 3.0, 1.0 + 0.2 + 0.5), abs=1e-12)
    assert Landmark(2.0, 3.0, z=7.0).position(t) == (2.0, 3.0, 7.0)
    with pytest.raises(ValueError, match="'far'.*off the map"):
        Landmark(100.0, 3.0, name="far").position(t)
    z = t.elevation.copy()
    z[30, 20] = np.nan
    with pytest.raises(ValueError, match="'hole'.*unknown"):
        Landmark(2.0, 3.0, name="hole").position(t.with_elevation(z))


def test_region_rejects_bad_input():
    t = plane()
    with pytest.raises(ValueError, match="method"):
        visibility_region(t, vertical_planes(t), Landmark(3.0, 3.0), method="fast")
    with pytest.raises(ValueError, match="off the map"):
        visibility_region(t, vertical_planes(t), Landmark(30.0, 3.0, z=1.0))
    with pytest.raises(ValueError, match="do not match"):
        visibility_region(t, vertical_planes(plane(shape=(10, 10))), Landmark(0.5, 0.5))


def test_sensor_positions_on_tilted_plane():
    g = 0.3
    t = plane(gx=g)
    s = sensor_positions(t, gradient_planes(t), SensorParams(mount_height=1.5))
    n = np.array([-g, 0.0, 1.0]) / math.hypot(g, 1.0)
    x, y = t.index_to_world(10, 20)
    np.testing.assert_allclose(s[10, 20], np.array([x, y, g * x]) + 1.5 * n, atol=1e-12)


# ---------------------------------------------------------------------- line of sight
def test_line_of_sight_basics():
    t = Terrain(np.zeros((60, 60)), 0.1)
    target = np.array([3.0, 3.0, 0.0])
    pts = np.array(
        [
            [0.5, 0.5, 1.0],  # above flat ground: clear
            [0.5, 0.5, -0.1],  # below the ground: blocked
            [-1.0, 3.0, 1.0],  # starts off the map: blocked
            [np.nan, 1.0, 1.0],
        ]
    )
    assert line_of_sight(t, pts, target, margin=0.1).tolist() == [True, False, False, False]
    # the target sits on the ground: without a margin the grazing end still clears (target not tested)
    assert bool(line_of_sight(t, [1.0, 1.0, 1.0], target))
    # shape (..., 3) -> (...)
    assert line_of_sight(t, np.tile(pts[0], (2, 3, 1)), target).shape == (2, 3)
    # unknown terrain under the segment blocks
    z = np.zeros((60, 60))
    z[20, 20] = np.nan
    tn = t.with_elevation(z)
    assert not bool(line_of_sight(tn, [1.0, 1.0, 1.0], target))
    assert bool(line_of_sight(tn, [1.0, 5.0, 1.0], target))


def test_line_of_sight_margin_and_hill():
    t = Terrain(np.where(np.arange(60)[None, :] >= 40, 0.5, 0.0) * np.ones((60, 1)), 0.1)
    # a 0.5 m step; a landmark just behind its edge at ground level
    target = np.array([4.2, 3.0, 0.5])
    low = np.array([1.0, 3.0, 0.3])
    assert not bool(line_of_sight(t, low, target, margin=0.0))
    # with a margin longer than the part of the segment inside the step, the step no longer hides it
    assert bool(line_of_sight(t, low, target, margin=0.4))
    high = np.array([1.0, 3.0, 3.0])
    assert bool(line_of_sight(t, high, target, margin=0.0))


# ---------------------------------------------------------------------- regions on analytic terrains
@pytest.mark.parametrize("method", METHODS)
def test_flat_ground_region_is_the_annulus(method):
    t = Terrain(np.zeros((121, 121)), 0.1)
    sensor = SensorParams(mount_height=1.0, d_min=1.5, d_max=4.0, margin=0.3)
    lm = Landmark(6.03, 5.97, name="L")
    r = visibility_region(t, vertical_planes(t), lm, sensor, method)
    y, x = np.mgrid[0:121, 0:121] * 0.1
    d = np.sqrt((x - 6.03) ** 2 + (y - 5.97) ** 2 + 1.0)
    expected = (d >= 1.5) & (d <= 4.0)
    assert np.array_equal(r.mask, expected)
    np.testing.assert_allclose(r.distance[expected], d[expected], atol=1e-12)
    assert np.all(np.isnan(r.distance[~expected]))
    assert r.method == method and r.landmark is lm


@pytest.mark.parametrize("method", METHODS)
def test_tilted_plane_region_is_the_annulus(method):
    # on a plane every segment from a sensor above it to a point on it clears it
    t = plane(shape=(121, 121), gx=0.15, gy=-0.1, z0=2.0)
    cm = gradient_planes(t)
    sensor = SensorParams(mount_height=0.8, d_min=1.0, d_max=5.0, margin=0.2, **FREE)
    lm = Landmark(6.0, 6.0)
    r = visibility_region(t, cm, lm, sensor, method)
    d = np.linalg.norm(sensor_positions(t, cm, sensor) - np.array(lm.position(t)), axis=-1)
    assert np.array_equal(r.mask, (d >= 1.0) & (d <= 5.0))


@pytest.mark.parametrize("method", METHODS)
def test_wall_shadow_matches_geometry(method):
    # flat ground with a wall of height hw over columns ja..jb, spanning the map in y;
    # the landmark stands above the ground on the near side, the sensor is lower than the wall top.
    res, hw, zl, hs = 0.1, 1.0, 2.0, 0.5
    h, w = 81, 161
    ja, jb = 60, 64
    z = np.zeros((h, w))
    z[:, ja : jb + 1] = hw
    t = Terrain(z, res)
    xl, yl = 3.02, 4.0
    sensor = SensorParams(mount_height=hs, d_min=0.5, d_max=20.0, margin=0.3, **FREE)
    r = visibility_region(t, vertical_planes(t), Landmark(xl, yl, z=zl), sensor, method)
    x = res * np.arange(w)
    xb = jb * res
    # behind the wall the segment is lowest over the wall's far edge xb (the surface is
    # piecewise linear in x, the segment linear): blocked iff its height there is <= hw
    u = (xb - xl) / (x - xl)
    z_at_edge = zl + u * (hs - zl)
    shadow = z_at_edge <= hw
    behind = x >= xb + res  # sensors on flat ground beyond the wall's falling edge
    # samples are at most res/2 apart: lines grazing the edge within that are undecided
    slope = np.abs((hs - zl) / (x - xl))
    clear_cut = np.abs(z_at_edge - hw) > slope * res
    cols = behind & clear_cut
    assert np.count_nonzero(shadow & cols) > 10 and np.count_nonzero(~shadow & cols) > 10
    got = r.mask[:, cols]
    np.testing.assert_array_equal(got, np.broadcast_to(~shadow[cols], got.shape))
    # in front of the wall nothing hides the landmark
    front = x <= (ja - 1) * res
    y = res * np.arange(h)
    d = np.sqrt((x[None, :] - xl) ** 2 + (y[:, None] - yl) ** 2 + (zl - hs) ** 2)
    np.testing.assert_array_equal(r.mask[:, front], (d >= 0.5)[:, front])


# ---------------------------------------------------------------------- exact against a fine ray march
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_exact_matches_fine_ray_march(seed):
    # "exact" tests the segment against the bilinear surface cell by cell in closed form: it never
    # sees through terrain that a ray march at res/64 finds in the way, and it sees every landmark
    # that march clears by more than the height the surface can hide between two of its samples
    rng = np.random.default_rng(seed)
    t = synthetic_terrain((24, 28), 0.1, seed=seed, roughness=0.15, rocks=2).terrain
    z = t.elevation.copy()
    z[rng.integers(0, 24, 3), rng.integers(0, 28, 3)] = np.nan  # unknown cells block
    t = t.with_elevation(z)
    cm = gradient_planes(t)
    sensor = SensorParams(
        mount_height=float(rng.uniform(0.2, 0.8)),
        d_min=0.3,
        d_max=float(rng.uniform(1.0, 2.5)),
        margin=float(rng.uniform(0.0, 0.3)),
        **FREE,
    )
    lm = Landmark(float(rng.uniform(0.3, 2.4)), float(rng.uniform(0.3, 2.0)), z=float(rng.uniform(0.0, 0.6)))
    r = visibility_region(t, cm, lm, sensor, "exact")
    s = sensor_positions(t, cm, sensor)
    lxyz = np.array(lm.position(t))
    d = np.linalg.norm(s - lxyz, axis=-1)
    in_range = (d >= sensor.d_min) & (d <= sensor.d_max)
    gap = np.full(t.shape, -np.inf)
    gap[in_range] = reference_clearance(t, s[in_range], lxyz, sensor.margin, substeps=64)
    assert not np.any(r.mask & (gap <= 0)), "exact sees through terrain"
    # a sample spacing of res/64 hides at most (steepest gradient) x res/128 of the surface; a
    # segment that only clips the corner of a patch with an unknown cell between two samples is
    # marched again 64 times finer
    gz = np.nanmax(np.abs(np.diff(z, axis=0))) + np.nanmax(np.abs(np.diff(z, axis=1)))
    hides = ~r.mask & (gap > gz / 128)
    finer = reference_clearance(t, s[hides], lxyz, sensor.margin, substeps=4096)
    assert not np.any(finer > gz / 8192), "exact hides a clear landmark"
    assert np.array_equal(np.isfinite(r.distance), r.mask)


# ---------------------------------------------------------------------- sweep against exact
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sweep_agrees_with_exact_except_grazing(seed):
    hills = (Hill(8.0, 9.0, 1.5, 2.5), Hill(17.0, 15.0, 1.0, 1.5))
    t = synthetic_terrain((240, 240), 0.1, seed=seed, roughness=0.08, hills=hills, rocks=20).terrain
    cm = gradient_planes(t)
    sensor = SensorParams(mount_height=1.2, d_min=1.0, d_max=10.0, margin=0.3)
    lm = Landmark(12.13, 11.87, name="L", height=0.5)
    ex = visibility_region(t, cm, lm, sensor, "exact")
    sw = visibility_region(t, cm, lm, sensor, "sweep")
    s = sensor_positions(t, cm, sensor)
    lxyz = np.array(lm.position(t))
    d = np.linalg.norm(s - lxyz, axis=-1)
    in_range = (d >= sensor.d_min) & (d <= sensor.d_max)
    assert not np.any(sw.mask & ~in_range)
    assert 0.2 < np.count_nonzero(ex.mask) / np.count_nonzero(in_range) < 0.99  # terrain hides part of it
    differ = np.argwhere(ex.mask != sw.mask)
    assert len(differ) <= 0.005 * np.count_nonzero(in_range)
    # grazing: the exact segment's clearance at its critical sample is within one cell's height
    # error, the height range of the 3x3 cells around that sample
    z = t.elevation
    for i, j in differ:
        c, p = clearance(t, s[i, j], lxyz, sensor.margin)
        ri, ci = t.nearest_cell(p[0], p[1])
        patch = z[max(ri - 1, 0) : ri + 2, max(ci - 1, 0) : ci + 2]
        assert abs(c) <= np.nanmax(patch) - np.nanmin(patch), (i, j, c)
    both = ex.mask & sw.mask
    np.testing.assert_array_equal(ex.distance[both], sw.distance[both])


@pytest.mark.parametrize("seed", [3, 4])
def test_sweep_agrees_with_exact_on_unknown_terrain(seed):
    # scattered unknown cells: both methods hide the landmark behind them, and agree closely
    rng = np.random.default_rng(seed)
    t = synthetic_terrain((200, 220), 0.1, seed=seed, roughness=0.08, hills=(Hill(8.0, 9.0, 1.5, 2.5),)).terrain
    z = t.elevation.copy()
    z[rng.integers(0, 200, 12), rng.integers(0, 220, 12)] = np.nan
    t = t.with_elevation(z)
    cm = gradient_planes(t)
    sensor = SensorParams(mount_height=1.0, d_min=1.0, d_max=9.0, margin=0.2)
    lm = Landmark(11.04, 9.93, height=0.4)
    ex = visibility_region(t, cm, lm, sensor, "exact")
    sw = visibility_region(t, cm, lm, sensor, "sweep")
    d = np.linalg.norm(sensor_positions(t, cm, sensor) - np.array(lm.position(t)), axis=-1)
    in_range = (d >= sensor.d_min) & (d <= sensor.d_max)
    assert np.count_nonzero(ex.mask != sw.mask) <= 0.01 * np.count_nonzero(in_range)


def test_sweep_unknown_terrain_blocks():
    z = np.zeros((101, 101))
    z[40:45, 60:63] = np.nan
    t = Terrain(z, 0.1)
    cm = vertical_planes(t)
    sensor = SensorParams(mount_height=1.0, d_min=0.5, d_max=6.0)
    lm = Landmark(5.0, 5.0, z=1.0)
    for method in METHODS:
        r = visibility_region(t, cm, lm, sensor, method)
        # a sensor straight behind the hole (same ray from L) is blocked; one on the other side sees L
        assert not r.mask[26, 83] and not r.mask[42, 61]
        assert r.mask[58, 10]


def test_block_walk_answers_as_the_exact_segment_test():
    # the sweep's re-check walks blocks of patch maxima before the patches; without its early accept
    # (F = +inf: the sweep sees nothing) it must answer as segment_clear_exact, segment by segment
    t = synthetic_terrain((130, 140), 0.1, seed=5, roughness=0.08, hills=(Hill(6.0, 7.0, 1.0, 2.0),), rocks=12).terrain
    z = t.elevation
    r_lo, r_hi, c_lo, c_hi = 3, 121, 2, 136  # patch rows and columns (not multiples of the block sizes)
    fine, coarse = viewshed._block_maxima(z, r_lo, r_hi, c_lo, c_hi)
    # the maxima: the highest corner of each block's patches
    for size, blocks in ((viewshed.FINE, fine), (viewshed.COARSE, coarse)):
        for bi, bj in ((0, 0), (3, 5), (blocks.shape[0] - 1, blocks.shape[1] - 1)):
            r0, c0 = r_lo + bi * size, c_lo + bj * size
            corners = z[r0 : min(r0 + size, r_hi + 1) + 1, c0 : min(c0 + size, c_hi + 1) + 1]
            assert blocks[bi, bj] == corners.max()
    never = np.full((3, 3), np.inf)
    x0, y0 = t.origin
    rng = np.random.default_rng(1)
    answers = {True: 0, False: 0}
    for _ in range(3000):
        # ends inside and (a few) outside the blocks' patches, 0-1 m above the surface: many graze
        p = rng.uniform([x0, y0], [x0 + 13.9, y0 + 12.9], size=(2, 2))
        hz = t.height(p[:, 0], p[:, 1]) + rng.uniform(0.0, 1.0, 2)
        (sx, sy), (tx, ty) = p
        margin = float(rng.choice([0.0, 0.3]))
        want = segment_clear_exact(z, x0, y0, t.resolution, sx, sy, hz[0], tx, ty, hz[1], margin)
        got = viewshed._recheck(
            z, fine, coarse, r_lo, r_hi, c_lo, c_hi, never, never, 1, 0, 0, 1.0, x0, y0, t.resolution,
            (sx, sy, hz[0]), tx, ty, hz[1], margin,
        )  # fmt: skip
        assert got == want, (sx, sy, hz[0], tx, ty, hz[1], margin)
        answers[bool(want)] += 1
    assert min(answers.values()) > 300, answers  # both answers, often


def test_sweep_blocks_of_the_whole_grid_or_the_window_answer_alike():
    # the block maxima kept per terrain (whole grid) and those built over a region's window (from a multiple
    # of COARSE) are blocks of one grid: the re-checks, and so the regions, are the same (real terrain: grazing
    # lines of sight, re-checked)
    t = jacksboro_rover()
    planes = gradient_planes(t)
    free = {"tilt_min": -math.pi / 2, "tilt_max": math.pi / 2}
    sensor = SensorParams(mount_height=1.2, d_min=1.0, d_max=30.0, margin=0.3, **free)
    z = t.elevation
    whole = (*viewshed.terrain_blocks(z, 0, z.shape[0] - 2, 0, z.shape[1] - 2), True)
    window = (np.empty((0, 0)), np.empty((0, 0)), True)
    rechecked = 0
    for lm in landmarks_on(t, 3, 4, 0.3):
        r = visibility_region(t, planes, lm, sensor, "sweep")
        r0, r1, c0, c1 = r.window
        prm = region_settings(t, lm.position(t), sensor.mount_height, sensor.d_min, sensor.d_max, sensor.margin)
        out = []
        for blocks in (whole, window):
            dist = np.full((r1 - r0, c1 - c0), np.nan)
            rechecked += viewshed.region_sweep(z, planes.normal, planes.plane_height, prm, r0, c0, dist, blocks)
            out.append(dist)
        np.testing.assert_array_equal(out[0], out[1])
        np.testing.assert_array_equal(out[0], r.window_distance)  # the tilt limits do not bind here
    assert rechecked > 100


# ---------------------------------------------------------------------- several landmarks
def test_regions_and_distance_stack():
    t = Terrain(np.zeros((60, 80)), 0.1)
    lms = (Landmark(2.0, 3.0, name="a"), Landmark(5.0, 3.0, name="b"))
    regs = visibility_regions(t, vertical_planes(t), lms, SensorParams(mount_height=0.5, d_min=0.5, d_max=2.0))
    assert [r.landmark.name for r in regs] == ["a", "b"]
    stack = distance_stack(regs)
    assert stack.shape == (2, 60, 80)
    np.testing.assert_array_equal(stack[1], regs[1].distance)
    assert distance_stack((), shape=(60, 80)).shape == (0, 60, 80)
    with pytest.raises(ValueError):
        distance_stack(())


# ---------------------------------------------------------------------- the real cost map
def test_region_on_fitted_planes():
    costmap = pytest.importorskip("roughnav.cost.costmap")
    t = synthetic_terrain((120, 120), 0.1, seed=4, roughness=0.05, hills=(Hill(6.0, 6.0, 1.0, 2.0),)).terrain
    cm = costmap.cost_map(t, costmap.CostParams(r_cd=0.3))
    sensor = SensorParams(mount_height=1.0, d_min=1.0, d_max=5.0)
    ex = visibility_region(t, cm, Landmark(3.0, 3.0, height=0.3), sensor, "exact")
    sw = visibility_region(t, cm, Landmark(3.0, 3.0, height=0.3), sensor, "sweep")
    assert np.count_nonzero(ex.mask) > 1000
    assert np.count_nonzero(ex.mask != sw.mask) <= 0.005 * np.count_nonzero(ex.mask)
    # cells whose fitted plane is unknown (near the border) are never in a region
    assert not np.any(ex.mask & ~np.isfinite(cm.plane_height))


# ---------------------------------------------------------------------- GDAL cross-check
def test_agrees_with_gdal_viewshed():
    gdal = pytest.importorskip("osgeo.gdal")
    hills = (Hill(6.0, 12.0, 1.5, 2.0), Hill(14.0, 6.0, 1.2, 1.0), Hill(13.0, 14.0, -1.0, 1.5))
    t = synthetic_terrain((200, 200), 0.1, seed=7, roughness=0.1, hills=hills, rocks=40, rock_height=(0.2, 0.5)).terrain
    res = t.resolution
    h, w = t.shape
    li, lj, hl, hs, radius = 95, 104, 0.3, 0.6, 9.0
    xl, yl = t.index_to_world(li, lj)
    sensor = SensorParams(mount_height=hs, d_min=0.01, d_max=1e6, margin=0.0)
    r = visibility_region(t, vertical_planes(t), Landmark(xl, yl, height=hl), sensor, "sweep")
    # by reciprocity: GDAL's observer is the landmark (hl above its cell), its target our sensor (hs above ground)
    gdal.UseExceptions()
    src = gdal.GetDriverByName("MEM").Create("", w, h, 1, gdal.GDT_Float64)
    src.SetGeoTransform((t.origin[0] - res / 2, res, 0.0, t.origin[1] + (h - 0.5) * res, 0.0, -res))
    src.GetRasterBand(1).WriteArray(t.elevation[::-1])
    out = gdal.ViewshedGenerate(
        src.GetRasterBand(1), "MEM", "", [], xl, yl, hl, hs, 255, 0, 2, 3, 0.0, gdal.GVM_Edge, radius
    )
    # GDAL writes the window of the radius only; place it on our grid (row 0 = north there)
    gt = out.GetGeoTransform()
    j0 = round((gt[0] - (t.origin[0] - res / 2)) / res)
    i_top = round((t.origin[1] + (h - 0.5) * res - gt[3]) / res)
    win = out.GetRasterBand(1).ReadAsArray()
    full = np.zeros((h, w), dtype=bool)
    full[i_top : i_top + win.shape[0], j0 : j0 + win.shape[1]] = win == 255
    g = full[::-1]
    y, x = np.mgrid[0:h, 0:w] * res
    rho = np.hypot(x - xl, y - yl)
    ring = (rho >= 2 * res) & (rho <= radius - res)
    agree = np.count_nonzero(g[ring] == r.mask[ring]) / np.count_nonzero(ring)
    assert 0.3 < np.count_nonzero(g[ring]) / np.count_nonzero(ring) < 0.9  # the terrain hides a good part
    assert agree >= 0.975, agree
    # GDAL interpolates the horizon all the way (the sweep's scheme without the exact test of grazing
    # lines): where the two differ, a ray march at res/16 sides with the sweep
    differ = ring & (g != r.mask)
    s = sensor_positions(t, vertical_planes(t), sensor)[differ]
    ref = reference_clearance(t, s, np.array([xl, yl, t.height(xl, yl) + hl]), 0.0, substeps=16) > 0
    assert np.count_nonzero(ref == r.mask[differ]) >= 0.75 * np.count_nonzero(differ), np.count_nonzero(differ)


# ---------------------------------------------------------------------- figure
def test_plot_visibility_writes_png(tmp_path):
    from roughnav.plotting import plot_visibility

    t = synthetic_terrain((80, 100), 0.1, seed=2, roughness=0.05, hills=(Hill(4.0, 4.0, 1.0, 1.0),)).terrain
    lms = (Landmark(4.0, 4.0, name="top"), Landmark(8.0, 2.0, height=0.5))
    regs = visibility_regions(t, gradient_planes(t), lms, SensorParams(mount_height=1.0, d_min=0.5, d_max=4.0))
    out = tmp_path / "vis.png"
    plot_visibility(t, regs, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


# ---------------------------------------------------------------------- the sensor model
@pytest.mark.parametrize("method", METHODS)
def test_region_takes_the_sensor_model(method):
    # a SensorModel gives the region of its parameters at its height h_s = reference height + mount
    # height; the pan limit does not enter (any heading may be chosen on the cell)
    t = synthetic_terrain((60, 60), 0.1, seed=1, rocks=6).terrain
    planes = gradient_planes(t)
    params = SensorParams(mount_height=0.8, d_min=0.5, d_max=3.0, margin=0.2)
    panned = SensorParams(mount_height=0.6, d_min=0.5, d_max=3.0, margin=0.2, pan_limit=0.1)
    model = SensorModel(panned, reference_height=0.2)
    assert model.h_s == pytest.approx(0.8)
    lm = Landmark(3.0, 3.0, height=0.5)
    a = visibility_region(t, planes, lm, params, method)
    b = visibility_region(t, planes, lm, model, method)
    assert a.window == b.window
    np.testing.assert_array_equal(a.window_distance, b.window_distance)
    (c,) = visibility_regions(t, planes, [lm], model, method)
    np.testing.assert_array_equal(c.window_distance, a.window_distance)
    np.testing.assert_array_equal(sensor_positions(t, planes, model), sensor_positions(t, planes, params))
    assert as_sensor_model(params) == SensorModel(params) and as_sensor_model(model) is model


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("z_landmark", "limit"), [(3.0, {"tilt_max": 0.3}), (0.0, {"tilt_min": -0.2})])
def test_region_respects_the_tilt_limits(method, z_landmark, limit):
    # flat ground, sensor 1 m up: a landmark 2 m above the sensor is seen only where its elevation
    # atan(2 / r) <= tilt_max, one on the ground only where -atan(1 / r) >= tilt_min, whatever the heading
    t = Terrain(np.zeros((161, 161)), 0.1)
    lm = Landmark(8.03, 7.97, z=z_landmark)
    free = SensorParams(mount_height=1.0, d_min=0.5, d_max=7.5, margin=0.3, **FREE)
    limited = SensorParams(mount_height=1.0, d_min=0.5, d_max=7.5, margin=0.3, **{**FREE, **limit})
    a = visibility_region(t, vertical_planes(t), lm, free, method)
    b = visibility_region(t, vertical_planes(t), lm, limited, method)
    y, x = np.mgrid[0:161, 0:161] * 0.1
    r = np.hypot(x - 8.03, y - 7.97)
    elev = np.arctan2(z_landmark - 1.0, r)
    inside = (elev >= limited.tilt_min) & (elev <= limited.tilt_max)
    clear = np.abs(np.where(elev > 0, elev - limited.tilt_max, elev - limited.tilt_min)) > 1e-9
    assert np.count_nonzero(a.mask & ~inside) > 100 and np.count_nonzero(b.mask) > 100
    np.testing.assert_array_equal(b.mask[clear], (a.mask & inside)[clear])
    np.testing.assert_array_equal(b.distance[b.mask], a.distance[b.mask])
    if z_landmark > 1.0:  # a cell 1 m from the high landmark: in range and in sight, above the head's reach
        assert a.mask[80, 90] and not b.mask[80, 90]


def test_confirms_is_range_and_line_of_sight():
    t = Terrain(np.zeros((60, 60)), 0.1)
    model = SensorModel(SensorParams(d_min=1.0, d_max=3.0, margin=0.2, pan_limit=0.1))
    target = np.array([3.0, 3.0, 0.5])
    s = np.array([[1.0, 3.0, 0.5], [2.5, 3.0, 0.5], [3.0, 0.5, -0.5], [np.nan, 3.0, 0.5], [3.0, 5.0, 0.5]])
    valid = np.array([True, True, True, True, False])
    # in range and clear; too close; below ground; not placed; not valid (head limits do not enter)
    assert model.confirms(t, s, valid, target).tolist() == [True, False, False, False, False]
