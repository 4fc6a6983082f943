"""Landmarks, line of sight and landmark visibility regions (paper §3.1.2).

A cell P belongs to the visibility region of a landmark L when the sensor S
of a robot standing at P -- at height ``h_s`` along the normal of P's fitted
plane, above the fitted ground point -- satisfies ``d_min <= |SL| <= d_max``
and the segment SL stays above the terrain (DESIGN.md "Visibility region").

Line of sight is tested against the bilinear surface of the elevation grid.
Unknown terrain (NaN, or any bilinear query touching an unknown cell) blocks
a line of sight, and so does any sample of the segment that falls outside the
map (the terrain there cannot be checked). The last ``margin`` metres of the
segment next to L are not tested: a landmark sits on a terrain feature (a
rock, a peak) and a ray grazing it would otherwise always be blocked.

Two methods compute a region, both compiled with numba:

``"exact"``
    For every cell in range, the segment from its sensor to L is sampled at
    intervals of at most ``res/2`` (horizontal) and each sample is compared
    with the bilinear surface. Cost: O(cells in range x samples per segment).

``"sweep"``
    One outward sweep from L computes, for every cell within reach, the
    lowest height from which L is seen: the *horizon-height field* F (GDAL's
    viewshed calls the same quantity the "visible height"). Cells are
    processed ring by ring (Chebyshev rings around the cell nearest to L).
    The segment from a cell c to L enters the previous ring at a point Q
    between two already processed cells; F(Q) is interpolated linearly
    between them, the line from L through (Q, F(Q)) is extended to c, and
    ``F(c) = max(z(c), that height)`` (Franklin & Ray; Wang et al.'s
    reference planes; the scheme of GDAL's ``ViewshedGenerate``). A sensor
    sees L when its height exceeds F interpolated bilinearly at the sensor's
    own (x, y) -- which is offset from the cell centre by ``h_s (n_x, n_y)``.
    Cost: O(cells in range).

    The approximation: the horizon is carried along rays by linear
    interpolation between two cells of the previous ring instead of sampling
    the bilinear surface along each segment, so the sweep can differ from
    ``exact`` only where the line of sight grazes the terrain (clearance of
    the order of the height change over one cell). The margin is applied as a
    horizontal disc of radius ``margin`` around L (terrain there never
    occludes), where ``exact`` measures it along the segment; the two agree
    for the nearly horizontal lines of sight of a ground robot.

References
----------
Paper §3.1.2 "Landmark visibility". W. R. Franklin and C. Ray, "Higher isn't
necessarily better: visibility algorithms and experiments", 1994. J. Wang,
G. J. Robinson and K. White, "Generating viewsheds without using
sightlines", PE&RS 66(1), 2000. GDAL ``gdal_viewshed``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from .terrain import Terrain

__all__ = [
    "Landmark",
    "SensorParams",
    "VisibilityRegion",
    "sensor_positions",
    "line_of_sight",
    "visibility_region",
    "visibility_regions",
    "distance_stack",
]

Method = Literal["sweep", "exact"]
_METHODS = ("sweep", "exact")


# ---------------------------------------------------------------------- data
@dataclass(frozen=True)
class Landmark:
    """A point landmark the robot can localize on.

    Parameters
    ----------
    x, y : float
        Horizontal position [m].
    z : float or None
        Height [m]. None: the terrain height at (x, y) plus ``height``.
    name : str
        Name used in messages and figures.
    height : float
        Height above the terrain [m] when ``z`` is None (e.g. a beacon on a
        mast); ignored when ``z`` is given.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain
    >>> Landmark(1.0, 1.0, name="rock", height=0.5).position(Terrain(np.zeros((30, 30)), 0.1))
    (1.0, 1.0, 0.5)
    """

    x: float
    y: float
    z: float | None = None
    name: str = ""
    height: float = 0.0

    def __post_init__(self) -> None:
        for key in ("x", "y", "height"):
            v = getattr(self, key)
            if not np.isfinite(v):
                raise ValueError(f"landmark {self.name!r}: {key} must be finite, got {v!r}")
        if self.z is not None and not np.isfinite(self.z):
            raise ValueError(f"landmark {self.name!r}: z must be finite or None, got {self.z!r}")

    def position(self, terrain: Terrain) -> tuple[float, float, float]:
        """World position ``(x, y, z)`` [m] of the landmark on ``terrain``.

        Raises
        ------
        ValueError
            If ``z`` is None and (x, y) lies off the map or on unknown terrain.
        """
        if self.z is not None:
            return (float(self.x), float(self.y), float(self.z))
        h = terrain.height(self.x, self.y)
        if not np.isfinite(h):
            where = "off the map" if not terrain.contains(self.x, self.y) else "on unknown terrain"
            raise ValueError(
                f"landmark {self.name!r} at ({self.x:g}, {self.y:g}) m lies {where}; "
                "its height cannot be taken from the terrain (give z explicitly)"
            )
        return (float(self.x), float(self.y), float(h) + float(self.height))


@dataclass(frozen=True)
class SensorParams:
    """The landmark sensor of the robot.

    Parameters
    ----------
    h_s : float
        Mast height [m]: the sensor stands at the fitted ground point plus
        ``h_s`` along the fitted plane's unit normal.
    d_min, d_max : float
        Range [m]: the landmark is detected when ``d_min <= |SL| <= d_max``.
    margin : float
        Occlusion margin [m]: the last ``margin`` metres of the segment SL
        next to the landmark are not tested against the terrain.
    """

    h_s: float = 1.2
    d_min: float = 1.0
    d_max: float = 12.0
    margin: float = 0.3

    def __post_init__(self) -> None:
        for key in ("h_s", "d_min", "d_max", "margin"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v)):
                raise ValueError(f"SensorParams.{key} must be a finite number, got {v!r}")
            if v < 0:
                raise ValueError(f"SensorParams.{key} must be >= 0 m, got {v!r}")
        if not self.d_max > self.d_min:
            raise ValueError(f"SensorParams needs d_min < d_max, got d_min={self.d_min!r}, d_max={self.d_max!r}")


@dataclass(frozen=True, eq=False)
class VisibilityRegion:
    """The visibility region of one landmark.

    Attributes
    ----------
    landmark : Landmark
    mask : ndarray of bool, shape (H, W)
        True where a robot standing on the cell detects the landmark.
    distance : ndarray of float, shape (H, W)
        Sensor-landmark distance ``|SL|`` [m]; NaN where not visible.
    method : str
        ``"sweep"`` or ``"exact"``.
    """

    landmark: Landmark
    mask: NDArray[np.bool_]
    distance: NDArray[np.float64]
    method: str


# ---------------------------------------------------------------------- sensor positions
def _sensor_positions(
    terrain: Terrain, normal: NDArray[np.float64], plane_height: NDArray[np.float64], h_s: float
) -> NDArray[np.float64]:
    """S = (x_P, y_P, plane_height) + h_s * normal for every cell, shape (H, W, 3)."""
    h, w = terrain.shape
    x, y = terrain.index_to_world(np.arange(h)[:, None], np.arange(w)[None, :])
    s = np.empty((h, w, 3))
    s[..., 0] = x + h_s * normal[..., 0]
    s[..., 1] = y + h_s * normal[..., 1]
    s[..., 2] = plane_height + h_s * normal[..., 2]
    return s


def _costmap_fields(terrain: Terrain, costmap: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The ``normal`` (H, W, 3) and ``plane_height`` (H, W) layers of a cost map, checked."""
    try:
        normal = np.ascontiguousarray(costmap.normal, dtype=np.float64)
        plane_height = np.ascontiguousarray(costmap.plane_height, dtype=np.float64)
    except AttributeError as exc:
        raise TypeError("costmap must have the layers 'normal' (H, W, 3) and 'plane_height' (H, W)") from exc
    h, w = terrain.shape
    if normal.shape != (h, w, 3) or plane_height.shape != (h, w):
        raise ValueError(
            f"cost map layers do not match the terrain {terrain.shape}: "
            f"normal {normal.shape}, plane_height {plane_height.shape}"
        )
    return normal, plane_height


def sensor_positions(terrain: Terrain, costmap: Any, sensor: SensorParams = SensorParams()) -> NDArray[np.float64]:
    """Sensor position of a robot standing on each cell.

    Parameters
    ----------
    terrain : Terrain
    costmap : CostMap
        Provides ``normal`` (H, W, 3), the unit normal of each cell's fitted
        plane, and ``plane_height`` (H, W) [m], that plane's height at the
        cell centre (NaN where unknown).
    sensor : SensorParams

    Returns
    -------
    ndarray of shape (H, W, 3)
        ``S = (x_P, y_P, plane_height) + h_s * normal`` [m]; NaN where the
        fitted plane is unknown.
    """
    normal, plane_height = _costmap_fields(terrain, costmap)
    return _sensor_positions(terrain, normal, plane_height, float(sensor.h_s))


# ---------------------------------------------------------------------- compiled kernels
@njit(cache=True)
def _bilinear(z, r, c):  # pragma: no cover - compiled
    """Bilinear value of grid ``z`` at fractional index (r, c); NaN outside or next to NaN."""
    h, w = z.shape
    if not (r >= 0.0 and r <= h - 1 and c >= 0.0 and c <= w - 1):
        return np.nan
    r0 = min(int(r), h - 2)
    c0 = min(int(c), w - 2)
    fr = r - r0
    fc = c - c0
    return (
        z[r0, c0] * (1 - fr) * (1 - fc)
        + z[r0, c0 + 1] * (1 - fr) * fc
        + z[r0 + 1, c0] * fr * (1 - fc)
        + z[r0 + 1, c0 + 1] * fr * fc
    )


@njit(cache=True)
def _segment_clear(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin, step):  # pragma: no cover - compiled
    """True when the segment S -> T stays strictly above the bilinear surface.

    Samples at ``t_end * k / n`` (k = 0 .. n-1) along the segment, where
    ``t_end = 1 - margin / |ST|`` and n is the smallest count giving a
    horizontal spacing <= ``step``; the target itself is never tested.
    """
    dx = tx - sx
    dy = ty - sy
    dz = tz - sz
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not d > margin:
        return d <= margin  # NaN sensor -> False
    t_end = 1.0 - margin / d
    horiz = math.sqrt(dx * dx + dy * dy) * t_end
    n = int(math.ceil(horiz / step))
    if n < 1:
        n = 1
    inv = 1.0 / res
    for k in range(n):
        t = t_end * k / n
        hz = _bilinear(z, (sy + t * dy - y0) * inv, (sx + t * dx - x0) * inv)
        if not (sz + t * dz > hz):
            return False
    return True


@njit(cache=True)
def _los_points(z, x0, y0, res, pts, target, margin, step):  # pragma: no cover - compiled
    n = pts.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for k in range(n):
        out[k] = _segment_clear(
            z, x0, y0, res, pts[k, 0], pts[k, 1], pts[k, 2], target[0], target[1], target[2], margin, step
        )
    return out


@njit(cache=True)
def _region_exact(z, x0, y0, res, normal, ph, h_s, lx, ly, lz, d_min, d_max, margin, step, mask, dist):  # pragma: no cover
    h, w = z.shape
    reach = d_max + h_s
    i0 = max(0, int(math.floor((ly - y0 - reach) / res)))
    i1 = min(h - 1, int(math.ceil((ly - y0 + reach) / res)))
    j0 = max(0, int(math.floor((lx - x0 - reach) / res)))
    j1 = min(w - 1, int(math.ceil((lx - x0 + reach) / res)))
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            p = ph[i, j]
            nz = normal[i, j, 2]
            if not (math.isfinite(p) and math.isfinite(nz)):
                continue
            sx = x0 + j * res + h_s * normal[i, j, 0]
            sy = y0 + i * res + h_s * normal[i, j, 1]
            sz = p + h_s * nz
            d = math.sqrt((lx - sx) ** 2 + (ly - sy) ** 2 + (lz - sz) ** 2)
            if d < d_min or d > d_max:
                continue
            if _segment_clear(z, x0, y0, res, sx, sy, sz, lx, ly, lz, margin, step):
                mask[i, j] = True
                dist[i, j] = d


@njit(cache=True)
def _lerp_horizon(fa, fb, u):  # pragma: no cover - compiled
    """Linear interpolation of two horizon heights; +inf (blocked) wins, -inf (margin) yields."""
    if u <= 0.0:
        return fa
    if u >= 1.0:
        return fb
    if fa == np.inf or fb == np.inf:
        return np.inf
    if fa == -np.inf:
        return fb
    if fb == -np.inf:
        return fa
    return fa + u * (fb - fa)


@njit(cache=True, inline="always")
def _horizon_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, m2):  # pragma: no cover - compiled
    """Set F of cell (ic + di, jc + dj) from two cells of the previous ring (see _horizon_field)."""
    k = max(abs(di), abs(dj))
    er = di - lr
    ec = dj - lc
    if er * er + ec * ec <= m2:
        f[kmax + di, kmax + dj] = -np.inf
        return
    zc = z[ic + di, jc + dj]
    if not math.isfinite(zc):
        return  # unknown terrain: F stays +inf
    mk = k - 1
    # a) where the segment c -> L enters the square of half-size k - 1 (the previous ring)
    tr = 0.0
    if di > mk:
        tr = (di - mk) / er
    elif di < -mk:
        tr = (di + mk) / er
    tc = 0.0
    if dj > mk:
        tc = (dj - mk) / ec
    elif dj < -mk:
        tc = (dj + mk) / ec
    # b) F at that point Q, linear between the two ring cells on either side of it
    if mk == 0:
        fq = f[kmax, kmax]
        t = max(tr, tc)
    elif tr >= tc:
        t = tr
        qc = dj - t * ec
        qr = mk if di > 0 else -mk
        c0 = int(math.floor(qc))
        if c0 >= mk:
            c0 = mk - 1
        fq = _lerp_horizon(f[kmax + qr, kmax + c0], f[kmax + qr, kmax + c0 + 1], qc - c0)
    else:
        t = tc
        qr = di - t * er
        qc = mk if dj > 0 else -mk
        r0 = int(math.floor(qr))
        if r0 >= mk:
            r0 = mk - 1
        fq = _lerp_horizon(f[kmax + r0, kmax + qc], f[kmax + r0 + 1, kmax + qc], qr - r0)
    # c) extend the line L -> (Q, F(Q)) to c; the terrain of c occludes the cells beyond
    if fq == -np.inf:
        fc = zc
    elif fq == np.inf:
        fc = np.inf
    else:
        hc = zl + (fq - zl) / (1.0 - t)
        fc = hc if hc > zc else zc
    f[kmax + di, kmax + dj] = fc


@njit(cache=True)
def _horizon_field(z, rl, cl, zl, margin_cells, kmax, radius):  # pragma: no cover - compiled
    """Horizon-height field F around the landmark at fractional index (rl, cl), height zl.

    F is computed over the disc of ``radius`` cells around L, inside the
    window of half-size ``kmax`` around L's nearest cell (ic, jc):
    ``F[kmax + di, kmax + dj]`` belongs to cell ``(ic + di, jc + dj)``.
    F = -inf within the margin disc (no occlusion), +inf where the terrain
    is unknown or hidden behind unknown terrain, and outside the disc or
    the map. Returns ``(F, ic, jc)``.
    """
    h, w = z.shape
    ic = int(math.floor(rl + 0.5))
    jc = int(math.floor(cl + 0.5))
    lr = rl - ic
    lc = cl - jc
    n = 2 * kmax + 1
    f = np.full((n, n), np.inf)
    m2 = margin_cells * margin_cells
    r2 = radius * radius
    # 1) the centre cell: inside the margin, or the terrain itself
    if lr * lr + lc * lc <= m2:
        f[kmax, kmax] = -np.inf
    else:
        zc = z[ic, jc]
        f[kmax, kmax] = zc if math.isfinite(zc) else np.inf
    # 2) rings k = 1 .. kmax outward, each side clipped to the disc and the map
    for k in range(1, kmax + 1):
        for side in range(4):
            if side < 2:  # rows di = -k, +k; dj = -k .. k
                di = -k if side == 0 else k
                if ic + di < 0 or ic + di >= h:
                    continue
                rem = r2 - (di - lr) ** 2
                if rem < 0.0:
                    continue
                half = math.sqrt(rem)
                lo = max(-k, -jc, int(math.ceil(lc - half)))
                hi = min(k, w - 1 - jc, int(math.floor(lc + half)))
                for dj in range(lo, hi + 1):
                    _horizon_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, m2)
            else:  # columns dj = -k, +k; di = -k+1 .. k-1
                dj = -k if side == 2 else k
                if jc + dj < 0 or jc + dj >= w:
                    continue
                rem = r2 - (dj - lc) ** 2
                if rem < 0.0:
                    continue
                half = math.sqrt(rem)
                lo = max(-k + 1, -ic, int(math.ceil(lr - half)))
                hi = min(k - 1, h - 1 - ic, int(math.floor(lr + half)))
                for di in range(lo, hi + 1):
                    _horizon_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, m2)
    return f, ic, jc


@njit(cache=True)
def _region_sweep(z, x0, y0, res, normal, ph, h_s, lx, ly, lz, d_min, d_max, margin, mask, dist):  # pragma: no cover
    h, w = z.shape
    rl = (ly - y0) / res
    cl = (lx - x0) / res
    # F is needed at sensor positions (within d_max of L horizontally) and their 4 cells;
    # 3 cells of slack keep the +inf outside F's disc from reaching them
    ic = int(math.floor(rl + 0.5))
    jc = int(math.floor(cl + 0.5))
    radius = d_max / res + 3.0
    kmax = min(int(math.ceil(radius)), max(ic, h - 1 - ic, jc, w - 1 - jc))  # no ring beyond the map
    f, ic, jc = _horizon_field(z, rl, cl, lz, margin / res, kmax, radius)
    # the cells whose sensor may be in range: centre within d_max + h_s of L
    reach = (d_max + h_s) / res
    kr = int(math.ceil(reach))
    for di in range(max(-kr, -ic), min(kr, h - 1 - ic) + 1):
        i = ic + di
        rem = reach * reach - (di - (rl - ic)) ** 2
        if rem < 0.0:
            continue
        half = math.sqrt(rem)
        lo = max(-jc, int(math.ceil(cl - jc - half)))
        hi = min(w - 1 - jc, int(math.floor(cl - jc + half)))
        for dj in range(lo, hi + 1):
            j = jc + dj
            p = ph[i, j]
            nz = normal[i, j, 2]
            if not (math.isfinite(p) and math.isfinite(nz)):
                continue
            sx = x0 + j * res + h_s * normal[i, j, 0]
            sy = y0 + i * res + h_s * normal[i, j, 1]
            sz = p + h_s * nz
            d = math.sqrt((lx - sx) ** 2 + (ly - sy) ** 2 + (lz - sz) ** 2)
            if d < d_min or d > d_max:
                continue
            if d <= margin:
                mask[i, j] = True
                dist[i, j] = d
                continue
            # bilinear F at the sensor's own (x, y); margin cells (-inf) count as their terrain
            rs = (sy - y0) / res
            cs = (sx - x0) / res
            if not (rs >= 0.0 and rs <= h - 1 and cs >= 0.0 and cs <= w - 1):
                continue
            r0 = min(int(rs), h - 2)
            c0 = min(int(cs), w - 2)
            if abs(r0 - ic) >= kmax or abs(c0 - jc) >= kmax:
                continue  # beyond F's window (only when the map is smaller than the range)
            fr = rs - r0
            fc = cs - c0
            acc = 0.0
            for a in range(2):
                for b in range(2):
                    v = f[kmax + r0 + a - ic, kmax + c0 + b - jc]
                    if v == -np.inf:
                        v = z[r0 + a, c0 + b]
                    # like the bilinear surface: touching an unknown (+inf / NaN) value blocks
                    acc += ((fr if a == 1 else 1.0 - fr) * (fc if b == 1 else 1.0 - fc)) * v
            if sz > acc:
                mask[i, j] = True
                dist[i, j] = d


# ---------------------------------------------------------------------- public API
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
    out = _los_points(terrain.elevation, terrain.origin[0], terrain.origin[1], terrain.resolution, flat, tgt, float(margin), step)
    return out.reshape(pts.shape[:-1])


def visibility_region(
    terrain: Terrain,
    costmap: Any,
    landmark: Landmark,
    sensor: SensorParams = SensorParams(),
    method: Method = "sweep",
) -> VisibilityRegion:
    """The cells from which a robot's sensor detects a landmark.

    Parameters
    ----------
    terrain : Terrain
    costmap : CostMap
        Provides the fitted planes: ``normal`` (H, W, 3) and
        ``plane_height`` (H, W) [m]; cells where they are NaN are never in
        the region.
    landmark : Landmark
        Must lie on the map.
    sensor : SensorParams
        Mast height, range and occlusion margin.
    method : {"sweep", "exact"}
        ``"sweep"``: one horizon-height sweep outward from the landmark,
        O(cells in range); ``"exact"``: every segment sampled at <= res/2
        against the bilinear surface. See the module notes for how they
        differ (only on grazing lines of sight).

    Returns
    -------
    VisibilityRegion

    Raises
    ------
    ValueError
        Unknown method, landmark off the map (or, with ``z`` None, on
        unknown terrain), or cost-map layers of the wrong shape.

    References
    ----------
    Paper §3.1.2; DESIGN.md "Visibility region".

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from roughnav import Terrain
    >>> t = Terrain(np.zeros((101, 101)), 0.1)
    >>> planes = SimpleNamespace(normal=np.broadcast_to([0.0, 0.0, 1.0], (101, 101, 3)), plane_height=t.elevation)
    >>> r = visibility_region(t, planes, Landmark(5.0, 5.0), SensorParams(h_s=1.0, d_min=1.5, d_max=3.0))
    >>> bool(r.mask[50, 70]), bool(r.mask[50, 51]), round(float(r.distance[50, 70]), 3)
    (True, False, 2.236)
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    normal, plane_height = _costmap_fields(terrain, costmap)
    lx, ly, lz = landmark.position(terrain)
    if not terrain.contains(lx, ly):
        raise ValueError(f"landmark {landmark.name!r} at ({lx:g}, {ly:g}) m lies off the map")
    h, w = terrain.shape
    mask = np.zeros((h, w), dtype=np.bool_)
    dist = np.full((h, w), np.nan)
    args = (terrain.elevation, terrain.origin[0], terrain.origin[1], terrain.resolution, normal, plane_height, float(sensor.h_s), lx, ly, lz,
            float(sensor.d_min), float(sensor.d_max), float(sensor.margin))
    if method == "exact":
        _region_exact(*args, terrain.resolution / 2.0, mask, dist)
    else:
        _region_sweep(*args, mask, dist)
    mask.setflags(write=False)
    dist.setflags(write=False)
    return VisibilityRegion(landmark=landmark, mask=mask, distance=dist, method=method)


def visibility_regions(
    terrain: Terrain,
    costmap: Any,
    landmarks: Iterable[Landmark],
    sensor: SensorParams = SensorParams(),
    method: Method = "sweep",
) -> tuple[VisibilityRegion, ...]:
    """The visibility region of each landmark, in the order given.

    Parameters and errors as :func:`visibility_region`.

    Returns
    -------
    tuple of VisibilityRegion
    """
    return tuple(visibility_region(terrain, costmap, lm, sensor, method) for lm in landmarks)


def distance_stack(regions: Sequence[VisibilityRegion], shape: tuple[int, int] | None = None) -> NDArray[np.float64]:
    """Stack the sensor-landmark distances of several regions.

    Parameters
    ----------
    regions : sequence of VisibilityRegion
        All on the same grid.
    shape : (H, W), optional
        Grid shape, needed only when ``regions`` is empty.

    Returns
    -------
    ndarray of shape (n, H, W)
        ``|SL|`` [m] of landmark k at each cell, NaN where it is not visible
        (the path planner's ``distances`` input).

    Raises
    ------
    ValueError
        If the regions have different shapes, or none is given without ``shape``.
    """
    regions = tuple(regions)
    if not regions:
        if shape is None:
            raise ValueError("distance_stack needs at least one region, or the grid shape")
        return np.empty((0, int(shape[0]), int(shape[1])))
    shapes = {r.distance.shape for r in regions}
    if len(shapes) != 1 or (shape is not None and shapes != {tuple(shape)}):
        raise ValueError(f"regions on different grids: {sorted(shapes)}")
    return np.stack([r.distance for r in regions])
