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

    Unknown terrain cannot be carried by a height field (an infinite height
    mixed into the interpolation would widen its shadow by a cell at every
    ring), so a second sweep, run only when the window holds unknown cells,
    carries the directions from L hidden by unknown terrain as angular
    intervals; a sensor whose direction falls in one is not in the region.
    On random fractal terrains with hills and rocks the two methods agree on
    more than 99.5 % of the cells in range (tests/test_visibility.py), with
    scattered unknown cells on more than 99 %.

A region stores only the window of the grid that the range can reach;
``VisibilityRegion.mask`` and ``.distance`` expand it to the full grid on
first access, and :func:`distance_stack` builds the planner's (n, H, W)
input directly from the windows.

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
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav.params import param
from roughnav.terrain.grid import Terrain

if TYPE_CHECKING:  # any object with the two layers will do (tests pass stand-ins)
    from roughnav.cost.costmap import CostMap

__all__ = [
    "Landmark",
    "SensorParams",
    "VisibilityRegion",
    "distance_stack",
    "line_of_sight",
    "sensor_positions",
    "visibility_region",
    "visibility_regions",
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
        for key in ("x", "y", "height", "z"):
            v = getattr(self, key)
            if key == "z" and v is None:
                continue
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"landmark {self.name!r}: {key} must be a number [m], got {v!r}")
            if not np.isfinite(v):
                raise ValueError(
                    f"landmark {self.name!r}: {key} must be finite"
                    + (" or None" if key == "z" else "")
                    + f", got {v!r}"
                )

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

    h_s: float = param(
        1.2, unit="m", doc="sensor height above the fitted ground plane, along its normal", key="mast_height_m", ge=0
    )
    d_min: float = param(1.0, unit="m", doc="shortest detection range", ge=0)
    d_max: float = param(12.0, unit="m", doc="longest detection range (D_max of the localization factor)", gt=0)
    margin: float = param(0.3, unit="m", doc="occlusion margin next to the landmark", ge=0)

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

    Only the window of the grid that the sensor range can reach is stored;
    :attr:`mask` and :attr:`distance` give the full-grid layers (built on
    first access and kept).

    Attributes
    ----------
    landmark : Landmark
    method : str
        ``"sweep"`` or ``"exact"``.
    shape : (H, W)
        Grid shape.
    window : (row0, row1, col0, col1)
        Cells ``[row0:row1, col0:col1]`` hold every cell that can be in the
        region (half-open bounds).
    window_distance : ndarray of float, shape (row1 - row0, col1 - col0)
        Sensor-landmark distance ``|SL|`` [m] in the window; NaN where not
        visible.
    mask : ndarray of bool, shape (H, W)
        True where a robot standing on the cell detects the landmark.
    distance : ndarray of float, shape (H, W)
        Sensor-landmark distance ``|SL|`` [m]; NaN where not visible.
    """

    landmark: Landmark
    method: str
    shape: tuple[int, int]
    window: tuple[int, int, int, int]
    window_distance: NDArray[np.float64]

    @cached_property
    def distance(self) -> NDArray[np.float64]:
        """Sensor-landmark distance ``|SL|`` [m] on the full grid, shape (H, W); NaN where not visible."""
        out = np.full(self.shape, np.nan)
        r0, r1, c0, c1 = self.window
        out[r0:r1, c0:c1] = self.window_distance
        out.setflags(write=False)
        return out

    @cached_property
    def mask(self) -> NDArray[np.bool_]:
        """True where the landmark is visible, shape (H, W)."""
        out = np.zeros(self.shape, dtype=np.bool_)
        r0, r1, c0, c1 = self.window
        out[r0:r1, c0:c1] = np.isfinite(self.window_distance)
        out.setflags(write=False)
        return out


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


def sensor_positions(terrain: Terrain, costmap: CostMap, sensor: SensorParams = SensorParams()) -> NDArray[np.float64]:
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
def _region_exact(
    z, x0, y0, res, normal, ph, h_s, lx, ly, lz, d_min, d_max, margin, i0, j0, dist, step
):  # pragma: no cover
    """|SL| of the visible cells of the window starting at cell (i0, j0) into ``dist`` (NaN-filled)."""
    for i in range(i0, i0 + dist.shape[0]):
        for j in range(j0, j0 + dist.shape[1]):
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
                dist[i - i0, j - j0] = d


@njit(cache=True, inline="always")
def _lerp_horizon(fa, fb, u):  # pragma: no cover - compiled
    """Linear interpolation of two horizon heights; +inf (no data) wins, -inf (margin) yields."""
    if math.isfinite(fa) and math.isfinite(fb):
        return fa + u * (fb - fa)
    if u <= 0.0:
        return fa
    if u >= 1.0:
        return fb
    if fa == np.inf or fb == np.inf:
        return np.inf
    if fa == -np.inf:
        return fb
    return fa


@njit(cache=True, inline="always")
def _q_cells(kmax, di, dj, lr, lc):  # pragma: no cover - compiled
    """Where the segment from cell (di, dj) of ring k to L enters ring k - 1, general geometry.

    Returns the window indices of the two ring-(k-1) cells a, b on either
    side of the entry point Q, its fraction u from a to b, and the fraction
    t of the segment from the cell to Q.
    """
    k = max(abs(di), abs(dj))
    mk = k - 1
    er = di - lr
    ec = dj - lc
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
    if mk == 0:
        return kmax, kmax, kmax, kmax, 0.0, max(tr, tc)
    if tr >= tc:
        qc = dj - tr * ec
        c0 = min(max(int(math.floor(qc)), -mk), mk - 1)
        ai = kmax + (mk if di > 0 else -mk)
        return ai, kmax + c0, ai, kmax + c0 + 1, qc - c0, tr
    qr = di - tc * er
    r0 = min(max(int(math.floor(qr)), -mk), mk - 1)
    aj = kmax + (mk if dj > 0 else -mk)
    return kmax + r0, aj, kmax + r0 + 1, aj, qr - r0, tc


@njit(cache=True, inline="always")
def _extend(f, z, i, j, wi, wj, fa, fb, u, zl, s):  # pragma: no cover - compiled
    """F of cell (i, j) (window index (wi, wj)): F(Q) between fa and fb at u, extended by s, max'ed with z.

    Unknown terrain does not raise F (it is handled by _shadow_field).
    """
    hc = zl + (_lerp_horizon(fa, fb, u) - zl) * s  # +-inf stays +-inf (s > 0)
    zc = z[i, j]
    f[wi, wj] = zc if zc > hc else hc  # NaN (unknown) -> hc


@njit(cache=True, inline="always")
def _horizon_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, m2):  # pragma: no cover - compiled
    """F of cell (ic + di, jc + dj) in general geometry (small rings, corners)."""
    er = di - lr
    ec = dj - lc
    if er * er + ec * ec <= m2:
        f[kmax + di, kmax + dj] = -np.inf  # inside the margin: the terrain never occludes
        return
    ai, aj, bi, bj, u, t = _q_cells(kmax, di, dj, lr, lc)
    if t < 1.0 - 1e-9:
        _extend(f, z, ic + di, jc + dj, kmax + di, kmax + dj, f[ai, aj], f[bi, bj], u, zl, 1.0 / (1.0 - t))
    else:  # Q is L itself (L on a cell centre, no margin): nothing lies between L and the cell
        _extend(f, z, ic + di, jc + dj, kmax + di, kmax + dj, -np.inf, -np.inf, 0.0, zl, 1.0)


@njit(cache=True, inline="always")
def _side_span(lo, hi, base, centre, r2, offset, limit):  # pragma: no cover - compiled
    """Indices lo..hi of a ring side clipped to the disc (offset^2 + (s - centre)^2 <= r2) and the map."""
    rem = r2 - offset * offset
    if rem < 0.0:
        return 0, -1
    half = math.sqrt(rem)
    return max(lo, -base, int(math.ceil(centre - half))), min(hi, limit - 1 - base, int(math.floor(centre + half)))


@njit(cache=True)
def _horizon_field(z, rl, cl, zl, margin_cells, kmax, radius):  # pragma: no cover - compiled
    """Horizon-height field F around the landmark at fractional index (rl, cl), height zl.

    F is computed over the disc of ``radius`` cells around L, inside the
    window of half-size ``kmax`` around L's nearest cell (ic, jc):
    ``F[kmax + di, kmax + dj]`` belongs to cell ``(ic + di, jc + dj)``.
    F = -inf within the margin disc (no occlusion) and +inf outside the
    disc or the map. Unknown terrain does not enter F. Returns ``(F, ic, jc)``.

    Along one side of ring k the segments to L all enter ring k - 1 at the
    same fraction t of their length (the side is a straight line), so the
    entry point moves linearly with the cell and the extension factor
    1 / (1 - t) is a constant: the inner loops do no division.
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
    # rings that may touch the margin disc (or are too small for the side rule) take the general path
    k_general = int(margin_cells) + 2
    # 1) the centre cell: inside the margin, or the terrain itself
    zc = z[ic, jc]
    f[kmax, kmax] = zc if (lr * lr + lc * lc > m2 and math.isfinite(zc)) else -np.inf
    # 2) rings k = 1 .. kmax outward, each side clipped to the disc and the map
    for k in range(1, kmax + 1):
        mk = k - 1
        general = k <= k_general
        for side in range(4):
            if side < 2:  # rows di = -k, +k; dj = -k .. k
                di = -k if side == 0 else k
                i = ic + di
                if i < 0 or i >= h:
                    continue
                er = di - lr
                lo, hi = _side_span(-k, k, jc, lc, r2, er, w)
                if general:
                    for dj in range(lo, hi + 1):
                        _horizon_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, m2)
                    continue
                # corners (|dj| = k) in general; the rest by the side rule
                if lo == -k:
                    _horizon_cell(f, z, kmax, ic, jc, di, -k, lr, lc, zl, m2)
                    lo = -k + 1
                if hi == k:
                    _horizon_cell(f, z, kmax, ic, jc, di, k, lr, lc, zl, m2)
                    hi = k - 1
                t = (1.0 if di > 0 else -1.0) / er
                sc = 1.0 / (1.0 - t)
                qrow = kmax + (mk if di > 0 else -mk)
                for dj in range(lo, hi + 1):
                    qc = dj - t * (dj - lc)
                    c0 = min(max(int(math.floor(qc)), -mk), mk - 1)
                    _extend(
                        f,
                        z,
                        i,
                        jc + dj,
                        kmax + di,
                        kmax + dj,
                        f[qrow, kmax + c0],
                        f[qrow, kmax + c0 + 1],
                        qc - c0,
                        zl,
                        sc,
                    )
            else:  # columns dj = -k, +k; di = -k+1 .. k-1
                dj = -k if side == 2 else k
                j = jc + dj
                if j < 0 or j >= w:
                    continue
                ec = dj - lc
                lo, hi = _side_span(-k + 1, k - 1, ic, lr, r2, ec, h)
                if general:
                    for di in range(lo, hi + 1):
                        _horizon_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, m2)
                    continue
                t = (1.0 if dj > 0 else -1.0) / ec
                sc = 1.0 / (1.0 - t)
                qcol = kmax + (mk if dj > 0 else -mk)
                for di in range(lo, hi + 1):
                    qr = di - t * (di - lr)
                    r0 = min(max(int(math.floor(qr)), -mk), mk - 1)
                    _extend(
                        f,
                        z,
                        ic + di,
                        j,
                        kmax + di,
                        kmax + dj,
                        f[kmax + r0, qcol],
                        f[kmax + r0 + 1, qcol],
                        qr - r0,
                        zl,
                        sc,
                    )
    return f, ic, jc


@njit(cache=True, inline="always")
def _wrap(a):  # pragma: no cover - compiled
    """Angle difference wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _shadow_field(z, rl, cl, margin_cells, kmax, radius):  # pragma: no cover - compiled
    """Directions from L hidden by unknown terrain, on the window and disc of _horizon_field.

    A height field cannot carry unknown terrain: an infinitely high value
    mixed into the linear interpolation widens its shadow by a cell each
    ring. Instead each cell carries an angular interval of rays from L
    (centre ``th``, half-width ``dl`` [rad]; ``dl < 0``: none) hidden by
    unknown terrain. An unknown cell adds the angle that its 2 x 2-cell
    neighbourhood subtends (where the bilinear surface is unknown); a cell
    inherits the hull of the intervals of the two cells of the previous
    ring beside Q while it overlaps the cell's own angular footprint, so a
    shadow keeps its angle. Unknown terrain inside the margin is ignored.
    Returns ``(th, dl)``.
    """
    h, w = z.shape
    ic = int(math.floor(rl + 0.5))
    jc = int(math.floor(cl + 0.5))
    lr = rl - ic
    lc = cl - jc
    n = 2 * kmax + 1
    th = np.zeros((n, n))
    dl = np.full((n, n), -1.0)
    m2 = margin_cells * margin_cells
    r2 = radius * radius
    for k in range(1, kmax + 1):
        for side in range(4):
            if side < 2:
                di0 = -k if side == 0 else k
                if ic + di0 < 0 or ic + di0 >= h:
                    continue
                lo, hi = _side_span(-k, k, jc, lc, r2, di0 - lr, w)
            else:
                dj0 = -k if side == 2 else k
                if jc + dj0 < 0 or jc + dj0 >= w:
                    continue
                lo, hi = _side_span(-k + 1, k - 1, ic, lr, r2, dj0 - lc, h)
            for s in range(lo, hi + 1):
                di = di0 if side < 2 else s
                dj = s if side < 2 else dj0
                er = di - lr
                ec = dj - lc
                r_2 = er * er + ec * ec
                if r_2 <= m2:
                    continue
                unknown = not math.isfinite(z[ic + di, jc + dj])
                ai, aj, bi, bj, u, t = _q_cells(kmax, di, dj, lr, lc)
                if not (unknown or dl[ai, aj] >= 0.0 or dl[bi, bj] >= 0.0):
                    continue
                theta = math.atan2(er, ec)  # direction of the cell from L (row, column space)
                has = False
                lo_a = 0.0
                hi_a = 0.0
                for src in range(2):
                    si = ai if src == 0 else bi
                    sj = aj if src == 0 else bj
                    d = dl[si, sj]
                    if d < 0.0 or (src == 0 and u >= 1.0) or (src == 1 and u <= 0.0):
                        continue
                    m = _wrap(th[si, sj] - theta)
                    lo_a = m - d if not has else min(lo_a, m - d)
                    hi_a = m + d if not has else max(hi_a, m + d)
                    has = True
                if has:
                    foot = 0.75 / math.sqrt(r_2)
                    if hi_a < -foot or lo_a > foot:
                        has = False  # the shadow no longer reaches this cell
                if unknown:
                    for corner in range(4):
                        m = _wrap(
                            math.atan2(er + (1.0 if corner < 2 else -1.0), ec + (1.0 if corner % 2 == 0 else -1.0))
                            - theta
                        )
                        lo_a = m if not has else min(lo_a, m)
                        hi_a = m if not has else max(hi_a, m)
                        has = True
                if has:
                    th[kmax + di, kmax + dj] = theta + 0.5 * (lo_a + hi_a)
                    dl[kmax + di, kmax + dj] = 0.5 * (hi_a - lo_a)
    return th, dl


@njit(cache=True)
def _region_sweep(z, x0, y0, res, normal, ph, h_s, lx, ly, lz, d_min, d_max, margin, i0, j0, dist):  # pragma: no cover
    """|SL| of the visible cells of the window starting at cell (i0, j0) into ``dist`` (NaN-filled)."""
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
    # 1) unknown terrain in the window: its shadow as hidden directions
    unknown = False
    for i in range(max(0, ic - kmax), min(h, ic + kmax + 1)):
        for j in range(max(0, jc - kmax), min(w, jc + kmax + 1)):
            if not math.isfinite(z[i, j]):
                unknown = True
    if unknown:
        th, dl = _shadow_field(z, rl, cl, margin / res, kmax, radius)
    else:
        th = np.zeros((1, 1))
        dl = np.full((1, 1), -1.0)
    # 2) a sensor next to the margin disc compares with the terrain there (F = -inf inside it)
    km = min(int(math.ceil(margin / res)) + 1, kmax)
    for a in range(-km, km + 1):
        for b in range(-km, km + 1):
            if f[kmax + a, kmax + b] == -np.inf and 0 <= ic + a < h and 0 <= jc + b < w:
                f[kmax + a, kmax + b] = z[ic + a, jc + b]
    nf = 2 * kmax + 1
    inv = 1.0 / res
    # 3) the cells whose sensor may be in range: centre within d_max + h_s of L
    reach = (d_max + h_s) / res
    kr = int(math.ceil(reach))
    for di in range(max(-kr, i0 - ic), min(kr, i0 + dist.shape[0] - 1 - ic) + 1):
        i = ic + di
        rem = reach * reach - (di - (rl - ic)) ** 2
        if rem < 0.0:
            continue
        half = math.sqrt(rem)
        lo = max(j0 - jc, int(math.ceil(cl - jc - half)))
        hi = min(j0 + dist.shape[1] - 1 - jc, int(math.floor(cl - jc + half)))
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
                dist[i - i0, j - j0] = d
                continue
            # bilinear F at the sensor's own (x, y); like the bilinear surface, touching an
            # unknown cell blocks (NaN terrain, or +inf beyond F's disc: 0 * inf = NaN)
            rs = (sy - y0) * inv
            cs = (sx - x0) * inv
            if not (rs >= 0.0 and rs <= h - 1 and cs >= 0.0 and cs <= w - 1):
                continue
            r0 = min(int(rs), h - 2)
            c0 = min(int(cs), w - 2)
            a0 = kmax + r0 - ic
            b0 = kmax + c0 - jc
            if a0 < 0 or a0 >= nf - 1 or b0 < 0 or b0 >= nf - 1:
                continue  # beyond F's window (only when the map is smaller than the range)
            fr = rs - r0
            fc = cs - c0
            acc = (f[a0, b0] * (1.0 - fc) + f[a0, b0 + 1] * fc) * (1.0 - fr) + (
                f[a0 + 1, b0] * (1.0 - fc) + f[a0 + 1, b0 + 1] * fc
            ) * fr
            if not sz > acc:
                continue
            if unknown:
                if not math.isfinite(z[r0, c0] + z[r0, c0 + 1] + z[r0 + 1, c0] + z[r0 + 1, c0 + 1]):
                    continue
                # the sensor's direction from L in a hidden interval of one of its 4 cells
                theta = math.atan2(rs - rl, cs - cl)
                hidden = False
                for a in range(2):
                    for b in range(2):
                        dd = dl[a0 + a, b0 + b]
                        if dd >= 0.0 and abs(_wrap(theta - th[a0 + a, b0 + b])) <= dd:
                            hidden = True
                if hidden:
                    continue
            dist[i - i0, j - j0] = d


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
    out = _los_points(
        terrain.elevation, terrain.origin[0], terrain.origin[1], terrain.resolution, flat, tgt, float(margin), step
    )
    return out.reshape(pts.shape[:-1])


def visibility_region(
    terrain: Terrain,
    costmap: CostMap,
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
    # 1) the window of cells whose sensor can be within d_max of L (offset <= h_s from the centre)
    h, w = terrain.shape
    res = terrain.resolution
    x0, y0 = terrain.origin
    reach = float(sensor.d_max + sensor.h_s)
    r0 = max(0, int(np.floor((ly - y0 - reach) / res)))
    r1 = min(h, int(np.ceil((ly - y0 + reach) / res)) + 1)
    c0 = max(0, int(np.floor((lx - x0 - reach) / res)))
    c1 = min(w, int(np.ceil((lx - x0 + reach) / res)) + 1)
    dist = np.full((r1 - r0, c1 - c0), np.nan)
    # 2) the compiled method writes |SL| of the visible cells
    args = (
        terrain.elevation,
        x0,
        y0,
        res,
        normal,
        plane_height,
        float(sensor.h_s),
        lx,
        ly,
        lz,
        float(sensor.d_min),
        float(sensor.d_max),
        float(sensor.margin),
        r0,
        c0,
        dist,
    )
    if method == "exact":
        _region_exact(*args, res / 2.0)
    else:
        _region_sweep(*args)
    dist.setflags(write=False)
    return VisibilityRegion(
        landmark=landmark, method=method, shape=(h, w), window=(r0, r1, c0, c1), window_distance=dist
    )


def visibility_regions(
    terrain: Terrain,
    costmap: CostMap,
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
    shapes = {r.shape for r in regions}
    if len(shapes) != 1 or (shape is not None and shapes != {tuple(shape)}):
        raise ValueError(f"regions on different grids: {sorted(shapes)}")
    out = np.full((len(regions), *regions[0].shape), np.nan)
    for k, r in enumerate(regions):  # one slice per landmark
        r0, r1, c0, c1 = r.window
        out[k, r0:r1, c0:c1] = r.window_distance
    return out
