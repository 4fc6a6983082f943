"""Line of sight over the bilinear terrain surface, and the ``"exact"`` visibility method (paper §3.1.2).

Line of sight is tested against the bilinear surface of the elevation grid.
Unknown terrain (NaN, or any bilinear query touching an unknown cell) blocks
a line of sight, and so does any sample of the segment that falls outside the
map (the terrain there cannot be checked). The last ``margin`` metres of the
segment next to the target are not tested: a landmark sits on a terrain
feature (a rock, a peak) and a ray grazing it would otherwise always be
blocked.

The ``"exact"`` method of :func:`~roughnav.sensing.visibility.visibility_region`
(:func:`region_exact`): for every cell in range, the segment from its sensor
to the landmark is walked cell by cell (:func:`segment_clear_exact`): over
one cell the bilinear surface along the segment is a quadratic, so its
clearance is tested in closed form and no ridge between samples can be
missed. Cost: O(cells in range x cells per segment). :func:`line_of_sight`
(the trajectory's and the simulator's sight checks) samples the segment at
a given spacing instead.

The kernels take the landmark and sensor settings packed in one float64
vector (``V_*`` indices, built by :func:`region_settings`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav._kernels.grid import EDGE, bilinear
from roughnav.terrain.grid import Terrain

__all__ = ["line_of_sight"]


@njit(cache=True, inline="always")
def _tested_part(sx, sy, sz, tx, ty, tz, margin):  # pragma: no cover - compiled
    """``(dx, dy, dz, d, t_end)`` of the segment S -> T: its vector, length and the end ``1 - margin / d``
    of the tested part (0 when ``d <= margin``)."""
    dx = tx - sx
    dy = ty - sy
    dz = tz - sz
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    return dx, dy, dz, d, (1.0 - margin / d) if d > margin else 0.0


@njit(cache=True)
def _segment_clear(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin, step):  # pragma: no cover - compiled
    """True when the segment S -> T stays strictly above the bilinear surface.

    Samples at ``t_end * k / n`` (k = 0 .. n-1) along the segment, where
    ``t_end = 1 - margin / |ST|`` and n is the smallest count giving a
    horizontal spacing <= ``step``; the target itself is never tested.
    """
    dx, dy, dz, d, t_end = _tested_part(sx, sy, sz, tx, ty, tz, margin)
    if not d > margin:
        return d <= margin  # NaN sensor -> False
    horiz = math.sqrt(dx * dx + dy * dy) * t_end
    n = int(math.ceil(horiz / step))
    if n < 1:
        n = 1
    inv = 1.0 / res
    for k in range(n):
        t = t_end * k / n
        hz = bilinear(z, (sy + t * dy - y0) * inv, (sx + t * dx - x0) * inv)
        if not (sz + t * dz > hz):
            return False
    return True


@njit(cache=True, inline="always")
def _cell_clear(z, r0, c0, rs, cs, hs, dr, dc, dz, ta, tb, last):  # pragma: no cover - compiled
    """True when the segment stays strictly above the bilinear patch of cell (r0, c0) for t in [ta, tb].

    Over one cell the bilinear surface along the segment is a quadratic in t
    and the segment is linear, so the clearance ``g(u)`` (``u = t - ta``) is
    ``C + B u + A u^2``: it is tested at both ends and at its minimum when
    that lies inside. ``last``: tb is the end of the tested part, where the
    segment may touch the surface (a landmark on the ground without margin)
    but not be below it. An unknown corner gives NaN, which blocks.
    """
    z00 = z[r0, c0]
    e1 = z[r0, c0 + 1] - z00
    e2 = z[r0 + 1, c0] - z00
    zq = z[r0 + 1, c0 + 1] - z[r0 + 1, c0] - e1
    fr = rs + ta * dr - r0
    fc = cs + ta * dc - c0
    c = hs + ta * dz - (z00 + e1 * fc + e2 * fr + zq * fr * fc)
    if not c > 0.0:
        return False
    b = dz - e1 * dc - e2 * dr - zq * (fr * dc + fc * dr)
    a = -zq * dr * dc
    span = tb - ta
    ce = c + span * (b + span * a)
    if not (ce > 0.0 or (last and ce >= 0.0)):  # the end of the tested part may touch, not cross
        return False
    if a > 0.0:
        um = -b / (2.0 * a)
        if 0.0 < um < span and not c - b * b / (4.0 * a) > 0.0:
            return False
    return True


@njit(cache=True, inline="always")
def _segment_grid(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin):  # pragma: no cover - compiled
    """The segment S -> T in cell units: ``(state, rs, cs, dr, dc, dz, t_end)``.

    ``state`` is 1 when nothing is to be tested (``|ST| <= margin``), 0 when
    the segment blocks outright (a NaN sensor, or the tested part leaving the
    map: the map is convex, so its ends tell), -1 when the part
    ``t in [0, t_end)`` is to be walked from the fractional index (rs, cs)
    with ``(dr, dc)`` cells and ``dz`` metres per unit of t.
    """
    dx, dy, dz, d, t_end = _tested_part(sx, sy, sz, tx, ty, tz, margin)
    inv = 1.0 / res
    rs = (sy - y0) * inv
    cs = (sx - x0) * inv
    dr = dy * inv
    dc = dx * inv
    if not d > margin:
        return (1 if d <= margin else 0), rs, cs, dr, dc, dz, t_end  # NaN sensor -> 0
    h, w = z.shape
    re = rs + t_end * dr
    ce = cs + t_end * dc
    lim_r = h - 1 + EDGE
    lim_c = w - 1 + EDGE
    if not (-EDGE <= rs <= lim_r and -EDGE <= cs <= lim_c and -EDGE <= re <= lim_r and -EDGE <= ce <= lim_c):
        return 0, rs, cs, dr, dc, dz, t_end
    return -1, rs, cs, dr, dc, dz, t_end


@njit(cache=True, inline="always")
def _first_index(p, dp, lo, hi):  # pragma: no cover - compiled
    """The cell index of fractional position p, on the side the segment goes to when p is on a grid line."""
    return min(max(int(math.floor(p)) if dp >= 0.0 else int(math.ceil(p)) - 1, lo), hi)


@njit(cache=True, inline="always")
def _inverses(dr, dc):  # pragma: no cover - compiled
    """``1 / dr`` and ``1 / dc``, 0 for a zero (unused then: the segment never crosses those grid lines)."""
    return (1.0 / dr if dr != 0.0 else 0.0), (1.0 / dc if dc != 0.0 else 0.0)


@njit(cache=True, inline="always")
def _next_crossing(p, dp, inv_dp, lo, hi):  # pragma: no cover - compiled
    """The t at which the segment at ``p + t dp``, between the grid lines lo and hi, crosses the next one."""
    if dp > 0.0:
        return (hi - p) * inv_dp
    if dp < 0.0:
        return (lo - p) * inv_dp
    return np.inf


@njit(cache=True, inline="always")
def _box_exit(rs, cs, dr, dc, ir, ic, r_a, r_b, c_a, c_b, t_stop):  # pragma: no cover - compiled
    """Where the segment leaves the box of grid lines ``r_a..r_b`` x ``c_a..c_b``: ``(tr, tc, tb, last)``, the t
    of its next row and column line, the smaller (at most t_stop) and whether that is t_stop."""
    tr = _next_crossing(rs, dr, ir, r_a, r_b)
    tc = _next_crossing(cs, dc, ic, c_a, c_b)
    tb = min(tr, tc)
    last = tb >= t_stop
    if last:
        tb = t_stop
    return tr, tc, tb, last


@njit(cache=True, inline="always")
def _walk_cells(z, rs, cs, sz, dr, dc, dz, ir, ic, ta, t_stop, stop_last, r_lo, r_hi, c_lo, c_hi):  # pragma: no cover
    """True when the segment clears the bilinear patches it crosses for t in [ta, t_stop], cell by cell.

    The patches are those of rows ``r_lo..r_hi`` and columns ``c_lo..c_hi``
    (indices clamped to them); ``ir``, ``ic``: ``1 / dr``, ``1 / dc``;
    ``stop_last``: t_stop is the end of the tested part (see
    :func:`_cell_clear`).
    """
    r0 = _first_index(rs + ta * dr, dr, r_lo, r_hi)
    c0 = _first_index(cs + ta * dc, dc, c_lo, c_hi)
    step_r = 1 if dr > 0.0 else -1
    step_c = 1 if dc > 0.0 else -1
    for _ in range(r_hi - r_lo + c_hi - c_lo + 4):  # a segment crosses at most that many grid lines
        tr, tc, tb, last = _box_exit(rs, cs, dr, dc, ir, ic, r0, r0 + 1, c0, c0 + 1, t_stop)
        if not _cell_clear(z, r0, c0, rs, cs, sz, dr, dc, dz, ta, tb, last and stop_last):
            return False
        if last:
            return True
        if tr <= tc:
            r0 = min(max(r0 + step_r, r_lo), r_hi)
        if tc <= tr:
            c0 = min(max(c0 + step_c, c_lo), c_hi)
        ta = tb
    return True


@njit(cache=True)
def segment_clear_exact(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin):  # pragma: no cover - compiled
    """True when the segment S -> T stays strictly above the bilinear surface, tested exactly.

    The part ``t in [0, t_end)``, ``t_end = 1 - margin / |ST|``, is walked
    cell by cell (the crossings of the segment with the grid lines through
    the cell centres); on each cell the clearance over the bilinear patch is
    a quadratic whose minimum is found in closed form (:func:`_cell_clear`),
    so no sample spacing can miss a ridge. A part off the map, or over a
    patch with an unknown corner, blocks.
    """
    state, rs, cs, dr, dc, dz, t_end = _segment_grid(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin)
    if state >= 0:
        return state == 1
    h, w = z.shape
    ir, ic = _inverses(dr, dc)
    return _walk_cells(z, rs, cs, sz, dr, dc, dz, ir, ic, 0.0, t_end, True, 0, h - 2, 0, w - 2)


@njit(cache=True)
def _los_points(z, x0, y0, res, pts, target, margin, step):  # pragma: no cover - compiled
    n = pts.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for k in range(n):
        out[k] = _segment_clear(
            z, x0, y0, res, pts[k, 0], pts[k, 1], pts[k, 2], target[0], target[1], target[2], margin, step
        )
    return out


# settings vector of the region kernels (filled by region_settings)
(V_X0, V_Y0, V_RES, V_HS, V_LX, V_LY, V_LZ, V_DMIN, V_DMAX, V_MARGIN, V_STEP, V_GRAZE) = range(12)
N_SETTINGS = 12
#: The sweep's grazing band beyond its error bound, in units of the horizon field's change across
#: the sensor's cell (see :mod:`roughnav.sensing.viewshed`). 0.5 (with the error bound interpolated at
#: the sensor rather than the largest of its cell's corners): 27 % fewer exact re-checks on the
#: Jacksboro 1 m tile than 0.75 with the largest corner, and 0.10 % false "visible" on the roughest
#: test tile, a fifth of the 0.5 % bound (``benchmarks/results-2026-12-20-visibility.md``, third round).
GRAZE = 0.5


def region_settings(
    terrain: Terrain, landmark: tuple[float, float, float], h_s: float, d_min: float, d_max: float, margin: float
) -> NDArray[np.float64]:
    """The settings vector of :func:`region_exact` and :func:`~roughnav.sensing.viewshed.region_sweep`.

    Parameters
    ----------
    terrain : Terrain
        Gives the grid origin [m] and resolution [m].
    landmark : (float, float, float)
        Landmark position [m].
    h_s : float
        Mast height [m] along the fitted plane's normal.
    d_min, d_max : float
        Detection range [m].
    margin : float
        Occlusion margin [m] next to the landmark.

    Returns
    -------
    ndarray of float64, shape (N_SETTINGS,)
        Indexed by the ``V_*`` constants; ``V_STEP`` is ``resolution / 2``
        [m] (unused by the region kernels), ``V_GRAZE`` the sweep's grazing
        band (:data:`GRAZE`).
    """
    prm = np.zeros(N_SETTINGS)
    prm[V_X0], prm[V_Y0] = terrain.origin
    prm[V_RES] = terrain.resolution
    prm[V_HS] = h_s
    prm[V_LX], prm[V_LY], prm[V_LZ] = landmark
    prm[V_DMIN] = d_min
    prm[V_DMAX] = d_max
    prm[V_MARGIN] = margin
    prm[V_STEP] = terrain.resolution / 2.0
    prm[V_GRAZE] = GRAZE
    return prm


@njit(cache=True, inline="always")
def settings(prm):  # pragma: no cover - compiled
    """The settings vector unpacked: (x0, y0, res, h_s, lx, ly, lz, d_min, d_max, margin, step)."""
    return (
        prm[V_X0], prm[V_Y0], prm[V_RES], prm[V_HS], prm[V_LX], prm[V_LY], prm[V_LZ],
        prm[V_DMIN], prm[V_DMAX], prm[V_MARGIN], prm[V_STEP],
    )  # fmt: skip


@njit(cache=True, inline="always")
def sensor_in_range(normal, ph, i, j, x0, y0, res, h_s, lx, ly, lz, d_min, d_max):  # pragma: no cover - compiled
    """Sensor (sx, sy, sz) of cell (i, j), its distance d to L, and whether d is within [d_min, d_max].

    The sensor stands ``h_s`` along the fitted plane's normal above the
    plane's point at the cell centre; a cell with an unknown plane is never
    in range (d is NaN then). The settings come as scalars, unpacked once by
    the caller (reading them from the vector in the cell loop is slower).
    """
    p = ph[i, j]
    nz = normal[i, j, 2]
    if not (math.isfinite(p) and math.isfinite(nz)):
        return 0.0, 0.0, 0.0, np.nan, False
    sx = x0 + j * res + h_s * normal[i, j, 0]
    sy = y0 + i * res + h_s * normal[i, j, 1]
    sz = p + h_s * nz
    d = math.sqrt((lx - sx) ** 2 + (ly - sy) ** 2 + (lz - sz) ** 2)
    return sx, sy, sz, d, not (d < d_min or d > d_max)


@njit(cache=True)
def region_exact(z, normal, ph, prm, i0, j0, dist):  # pragma: no cover - compiled
    """|SL| of the visible cells of the window starting at cell (i0, j0) into ``dist`` (NaN-filled).

    ``prm``: the settings vector (``V_*``). Every segment from a sensor in
    range to L is tested by :func:`segment_clear_exact`.
    """
    x0, y0, res, h_s, lx, ly, lz, d_min, d_max, margin, _ = settings(prm)
    for i in range(i0, i0 + dist.shape[0]):
        for j in range(j0, j0 + dist.shape[1]):
            sx, sy, sz, d, ok = sensor_in_range(normal, ph, i, j, x0, y0, res, h_s, lx, ly, lz, d_min, d_max)
            if not ok:
                continue
            if segment_clear_exact(z, x0, y0, res, sx, sy, sz, lx, ly, lz, margin):
                dist[i - i0, j - j0] = d


def line_of_sight(
    terrain: Terrain, points: ArrayLike, target: ArrayLike, *, margin: float = 0.0, step: float | None = None
) -> NDArray[np.bool_]:
    """Whether segments from ``points`` to ``target`` clear the terrain.

    Each segment is sampled at horizontal intervals of at most ``step``
    from the point towards the target; a sample blocks when it is not
    strictly above the bilinear surface, when the surface there is unknown,
    or when it lies outside the map. The last ``margin`` metres next to the
    target (measured along the segment) and the target itself are not tested.

    Parameters
    ----------
    terrain : Terrain
    points : array_like of shape (..., 3)
        Segment start points, e.g. sensor positions [m]. Points with a NaN
        coordinate give False.
    target : array_like of shape (3,)
        The common end point, e.g. a landmark [m].
    margin : float
        Untested length next to the target [m].
    step : float, optional
        Largest horizontal sample spacing [m] (default: ``resolution / 2``).

    Returns
    -------
    ndarray of bool, shape (...)
        True where the line of sight is clear.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain
    >>> t = Terrain(np.zeros((50, 50)), 0.1)
    >>> line_of_sight(t, [[0.5, 0.5, 1.0], [4.0, 4.0, -1.0]], [2.0, 2.0, 0.0], margin=0.2).tolist()
    [True, False]
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[-1:] != (3,):
        raise ValueError(f"points must have shape (..., 3), got {pts.shape}")
    tgt = np.asarray(target, dtype=np.float64).reshape(-1)
    if tgt.shape != (3,) or not np.all(np.isfinite(tgt)):
        raise ValueError(f"target must be 3 finite coordinates, got {target!r}")
    if not (np.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be a finite number >= 0 m, got {margin!r}")
    step = terrain.resolution / 2.0 if step is None else float(step)
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"step must be a positive number of metres, got {step!r}")
    flat = np.ascontiguousarray(pts.reshape(-1, 3))
    out = _los_points(
        terrain.elevation, terrain.origin[0], terrain.origin[1], terrain.resolution, flat, tgt, float(margin), step
    )
    return out.reshape(pts.shape[:-1])
