"""Cost map of the terrain for the rover, and the dilated cost Γ(P, I).

For every cell P, a least-squares plane is fitted to the cells whose centres
lie within the disc CD of radius ``r_cd`` around P (paper §3.1.1). The
plane gives the slope σ, the unit normal and the ground height at P; the
largest absolute residual of the disc's cells to the plane is the roughness
ρ (its root mean square is kept as a second layer). The cost is

    Γ = 1 + w_s·σ/σ_max + w_r·ρ/ρ_max,

and Γ = inf (forbidden) where σ > σ_max, ρ > ρ_max, any cell of the disc is
unknown, or the disc leaves the map.

The dilated cost Γ(P, I) — the largest Γ over the cells within distance I of
P (paper §3.1.3) — is precomputed for a ladder of radii by
:func:`dilate_cost` so that the path planner reads it in O(1).

Implementation
--------------
* The first moments of the elevation over the disc (Σz, Σz·u, Σz·v, with
  u, v the offsets from P) come from FFT correlations of the elevation with
  the disc kernels (unknown cells set to 0). The elevation is first shifted
  by the mean of the known cells, so the sums stay small.
* The moments of the mask (Σ1, Σu, Σv, Σu², Σuv, Σv²) are constants for a
  cell whose disc lies wholly inside the map on known terrain. On a map with
  unknown cells a compiled kernel forms them from prefix sums of the mask
  along each row run of the disc. Offsets are whole cell numbers centred on
  P, so these sums are whole numbers, exact in float64.
* A compiled kernel solves the 3x3 normal equations at every cell, then
  takes a second pass over the disc for the residuals (largest absolute value
  and root mean square), walking the disc as row runs with the cells of a
  grid row in the innermost loop (SIMD). The second pass uses the fitted
  plane, so the RMS is free of the cancellation that Σz² − (fit)² would
  suffer; that is why the RMS is not formed from second moments of z.
* Speed: on a 1024² map at r_cd = 8 cells the cost map takes about half the
  time of skimage's ``MCP_Geometric.find_costs`` on the same grid
  (``benchmarks/bench_costmap.py``).

References
----------
Paper §3.1.1 (cost bitmap: slope and roughness over the circular domain CD),
§3.1.3 (cost under position uncertainty: the maximum over a disc of radius I).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from roughnav.terrain.grid import Terrain

__all__ = ["CostMap", "CostParams", "DilatedCost", "cost_map", "dilate_cost", "disc_offsets"]

# Relative tolerance on the squared radius when deciding which cell centres
# lie within a disc: a centre at exactly r (up to rounding of r / resolution)
# counts as inside.
_RADIUS_TOL = 1e-9

# Threads of the FFTs (the machine this runs on is assumed small and shared).
_FFT_WORKERS = 2


@dataclass(frozen=True)
class CostParams:
    """Parameters of the cost map.

    Parameters
    ----------
    r_cd : float
        Radius of the disc CD over which the plane is fitted [m]. The default
        0.8 m is about the bounding radius of the LAMA rover (three axles,
        about 1.5 m long and 1 m wide), so the disc is the ground the
        chassis covers.
    slope_max : float
        Largest admissible slope σ_max [rad] (default 20°).
    roughness_max : float
        Largest admissible roughness ρ_max [m] (largest absolute residual to
        the fitted plane; default 0.25 m, about the LAMA wheel radius).
    w_slope, w_roughness : float
        Weights w_s, w_r of the slope and roughness terms of the cost.

    Raises
    ------
    ValueError
        If a field is not a positive finite number.

    Examples
    --------
    >>> p = CostParams(r_cd=0.5)
    >>> round(math.degrees(p.slope_max))
    20
    """

    r_cd: float = 0.8
    slope_max: float = math.radians(20.0)
    roughness_max: float = 0.25
    w_slope: float = 1.0
    w_roughness: float = 1.0

    def __post_init__(self) -> None:
        for name in ("r_cd", "slope_max", "roughness_max", "w_slope", "w_roughness"):
            value = getattr(self, name)
            try:
                v = float(value)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"CostParams.{name} must be a positive finite number, got {value!r}") from exc
            if not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"CostParams.{name} must be a positive finite number, got {value!r}")
            object.__setattr__(self, name, v)
        if self.slope_max >= math.pi / 2:
            raise ValueError(f"CostParams.slope_max must be below pi/2 rad, got {self.slope_max!r}")


@dataclass(frozen=True, eq=False)
class CostMap:
    """The cost map of a terrain and the layers it is made of.

    All layers have the grid's shape (H, W) and are read-only. Where the
    plane cannot be fitted (fewer than three known cells in the disc, or all
    of them on one line) the layers are NaN and the cost is inf.

    Attributes
    ----------
    slope : ndarray of shape (H, W)
        Tilt σ of the fitted plane [rad].
    roughness : ndarray of shape (H, W)
        Largest absolute residual of the disc's known cells to the fitted
        plane [m].
    roughness_rms : ndarray of shape (H, W)
        Root mean square of those residuals [m].
    cost : ndarray of shape (H, W)
        Γ = 1 + w_s·σ/σ_max + w_r·ρ/ρ_max (>= 1); inf where σ > σ_max,
        ρ > ρ_max, any cell of the disc is unknown, or the disc leaves the
        map (a disc that leaves the map is treated as touching unknown
        terrain: the rover would stand partly on ground the map says
        nothing about).
    normal : ndarray of shape (H, W, 3)
        Unit normal (n_x, n_y, n_z) of the fitted plane, n_z > 0.
    plane_height : ndarray of shape (H, W)
        Height of the fitted plane at the cell centre [m].
    params : CostParams
        The parameters used.
    resolution : float
        Cell size [m].
    origin : tuple of float
        World position (x, y) [m] of the centre of cell (0, 0).
    """

    slope: NDArray[np.float64]
    roughness: NDArray[np.float64]
    roughness_rms: NDArray[np.float64]
    cost: NDArray[np.float64]
    normal: NDArray[np.float64]
    plane_height: NDArray[np.float64]
    params: CostParams
    resolution: float
    origin: tuple[float, float]

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (H, W)."""
        return self.cost.shape  # type: ignore[return-value]

    @property
    def traversable(self) -> NDArray[np.bool_]:
        """Boolean mask (H, W) of the cells whose cost is finite."""
        return np.isfinite(self.cost)


def disc_offsets(radius_cells: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Offsets (di, dj) of the cell centres within a disc.

    Parameters
    ----------
    radius_cells : float
        Radius of the disc in cells (radius [m] / resolution [m]). A centre
        at exactly that distance, up to a relative 1e-9 on the squared
        radius, is inside.

    Returns
    -------
    di, dj : ndarray of int64
        Row and column offsets, in row-major order.

    Examples
    --------
    >>> di, dj = disc_offsets(1.0)
    >>> len(di)
    5
    """
    r2 = float(radius_cells) ** 2 * (1.0 + _RADIUS_TOL)
    if not np.isfinite(r2) or radius_cells < 0:
        raise ValueError(f"disc radius must be a non-negative finite number of cells, got {radius_cells!r}")
    rmax = int(math.floor(math.sqrt(r2)))
    di, dj = np.mgrid[-rmax : rmax + 1, -rmax : rmax + 1]
    inside = di * di + dj * dj <= r2
    return di[inside].astype(np.int64), dj[inside].astype(np.int64)


def cost_map(terrain: Terrain, params: CostParams = CostParams()) -> CostMap:
    """Compute the cost map of a terrain.

    Parameters
    ----------
    terrain : Terrain
        Elevation grid; NaN cells are unknown.
    params : CostParams
        Disc radius, limits and weights.

    Returns
    -------
    CostMap
        Slope [rad], roughness [m], roughness RMS [m], cost Γ, plane normal
        and plane height [m] per cell.

    Raises
    ------
    ValueError
        If the disc CD holds fewer than the 5 cells of a radius of one cell
        (``r_cd`` below the resolution), so that no plane can be fitted.

    References
    ----------
    Paper §3.1.1.

    Examples
    --------
    >>> import numpy as np
    >>> x = 0.1 * np.arange(40)
    >>> t = Terrain(0.1 * x[None, :] * np.ones((40, 1)), 0.1)
    >>> cm = cost_map(t, CostParams(r_cd=0.5))
    >>> round(float(np.degrees(cm.slope[20, 20])), 6)
    5.710593
    >>> bool(np.isinf(cm.cost[0, 0])), bool(np.isfinite(cm.cost[20, 20]))
    (True, True)
    """
    if not isinstance(terrain, Terrain):
        raise TypeError(f"cost_map expects a Terrain, got {type(terrain).__name__}")
    if not isinstance(params, CostParams):
        raise TypeError(f"cost_map expects CostParams, got {type(params).__name__}")
    res = terrain.resolution
    rho = params.r_cd / res
    di, dj = disc_offsets(rho)
    if len(di) < 5:
        raise ValueError(
            f"CostParams.r_cd = {params.r_cd} m is below the resolution {res} m: "
            "the disc CD must span at least one cell each side to fit a plane"
        )
    rmax = int(np.max(di))
    run_di = np.arange(-rmax, rmax + 1, dtype=np.int64)
    run_hw = np.array([np.max(np.abs(dj[di == d])) for d in run_di], dtype=np.int64)
    h, w = terrain.shape
    z = terrain.elevation
    known = terrain.known
    n_known = int(np.count_nonzero(known))

    # 1) centre the elevation on the mean of the known cells (unknown -> 0)
    zref = float(np.mean(z[known])) if n_known else 0.0
    zc = np.where(known, z - zref, 0.0)

    # 2) first moments of the elevation by FFT correlation with the disc kernels
    hp = scipy.fft.next_fast_len(h + rmax, real=True)
    wp = scipy.fft.next_fast_len(w + rmax, real=True)
    all_known = n_known == h * w
    weights = [np.ones(len(di)), dj.astype(np.float64), di.astype(np.float64)]
    spec_k = _kernel_spectra(di, dj, weights, hp, wp)
    spec_z = scipy.fft.rfft2(zc, s=(hp, wp), workers=_FFT_WORKERS)
    moments = scipy.fft.irfft2(spec_k * spec_z[None], s=(hp, wp), axes=(1, 2), workers=_FFT_WORKERS)
    moments = np.ascontiguousarray(moments[:, :h, :w])

    # 3) on a fully known map, the cells whose disc lies inside the map have constant
    #    mask moments; otherwise the kernel counts them (exact integer sums)
    complete = np.zeros((h, w), dtype=np.bool_)
    if all_known:
        if h > 2 * rmax and w > 2 * rmax:
            complete[rmax : h - rmax, rmax : w - rmax] = True
        mask = np.zeros((0, 0))
    else:
        mask = known.astype(np.float64)

    # 4) plane fit and residuals, cell by cell in a compiled kernel
    slope, rough, rms, cost, normal, height = _fit_planes(
        zc,
        known,
        mask,
        complete,
        moments,
        di,
        dj,
        run_di,
        run_hw,
        res,
        zref,
        params.slope_max,
        params.roughness_max,
        params.w_slope,
        params.w_roughness,
    )
    for a in (slope, rough, rms, cost, normal, height):
        a.setflags(write=False)
    return CostMap(
        slope=slope,
        roughness=rough,
        roughness_rms=rms,
        cost=cost,
        normal=normal,
        plane_height=height,
        params=params,
        resolution=res,
        origin=terrain.origin,
    )


def _kernel_spectra(di, dj, weights, hp: int, wp: int) -> NDArray[np.complex128]:
    """Real FFTs of the disc kernels, laid out so that a product with a grid's FFT correlates.

    Kernel m holds ``weights[m][k]`` at offset (-di[k], -dj[k]) (mod the FFT
    size): the inverse FFT of its product with the FFT of a grid g is then
    ``sum_k weights[m][k] * g[i + di[k], j + dj[k]]``, zero outside the grid.
    """
    kernels = np.zeros((len(weights), hp, wp))
    rows, cols = (-di) % hp, (-dj) % wp
    for m, wk in enumerate(weights):
        kernels[m, rows, cols] = wk
    return scipy.fft.rfft2(kernels, s=(hp, wp), axes=(1, 2), workers=_FFT_WORKERS)


@njit(cache=True, fastmath=True)
def _residuals_row(zc, i, a, b, c, run_di, run_hw, j0, j1, mx, ssq, base):  # pragma: no cover - compiled
    """Largest |residual| and sum of squares for cells (i, j0..j1-1), discs inside the map.

    The disc is walked as horizontal runs (row offset d, half-width hw), the
    cells of the row in the innermost loop so that it runs over contiguous
    memory in SIMD lanes (slices let the compiler see that nothing aliases).
    """
    n = j1 - j0
    m = mx[j0:j1]
    q = ssq[j0:j1]
    bs = base[j0:j1]
    bb = b[j0:j1]
    aa = a[j0:j1]
    cc = c[j0:j1]
    for k in range(n):
        m[k] = 0.0
        q[k] = 0.0
    for t in range(run_di.shape[0]):
        d = run_di[t]
        hw = run_hw[t]
        for k in range(n):
            bs[k] = aa[k] + cc[k] * d
        for e in range(-hw, hw + 1):
            zs = zc[i + d, j0 + e : j1 + e]
            for k in range(n):
                r = zs[k] - bs[k] - bb[k] * e
                q[k] += r * r
                m[k] = max(m[k], abs(r))


@njit(cache=True, fastmath=True)
def _residuals_row_masked(zc, mask, i, a, b, c, run_di, run_hw, j0, j1, mx, ssq, base):  # pragma: no cover - compiled
    """As :func:`_residuals_row`, unknown cells (mask 0) left out of the disc."""
    n = j1 - j0
    m = mx[j0:j1]
    q = ssq[j0:j1]
    bs = base[j0:j1]
    bb = b[j0:j1]
    aa = a[j0:j1]
    cc = c[j0:j1]
    for k in range(n):
        m[k] = 0.0
        q[k] = 0.0
    for t in range(run_di.shape[0]):
        d = run_di[t]
        hw = run_hw[t]
        for k in range(n):
            bs[k] = aa[k] + cc[k] * d
        for e in range(-hw, hw + 1):
            zs = zc[i + d, j0 + e : j1 + e]
            ms = mask[i + d, j0 + e : j1 + e]
            for k in range(n):
                r = (zs[k] - bs[k] - bb[k] * e) * ms[k]
                q[k] += r * r
                m[k] = max(m[k], abs(r))


@njit(cache=True)
def _mask_moments_row(mask, i, run_di, run_hw, s0, su, sv, suu, suv, svv):  # pragma: no cover - compiled
    """Moments (Σ1, Σu, Σv, Σu², Σuv, Σv²) of the known cells in the disc of each cell of row i.

    Each row run of the disc is a difference of prefix sums of the mask row
    (Σm, Σm·j, Σm·j²); every term is a whole number far below 2**53, so the
    moments are exact. Cells outside the map count as unknown.
    """
    h, w = mask.shape
    p0 = np.zeros(w + 1)
    p1 = np.zeros(w + 1)
    p2 = np.zeros(w + 1)
    for t in range(run_di.shape[0]):
        d = run_di[t]
        hw = run_hw[t]
        r = i + d
        if r < 0 or r >= h:
            continue
        row = mask[r]
        for j in range(w):
            mj = row[j]
            p0[j + 1] = p0[j] + mj
            p1[j + 1] = p1[j] + mj * j
            p2[j + 1] = p2[j] + mj * j * j
        fd = float(d)
        for j in range(w):
            lo = max(0, j - hw)
            hi = min(w, j + hw + 1)
            c0 = p0[hi] - p0[lo]
            c1 = p1[hi] - p1[lo]
            c2 = p2[hi] - p2[lo]
            fj = float(j)
            ru = c1 - fj * c0
            ruu = c2 - 2.0 * fj * c1 + fj * fj * c0
            s0[j] += c0
            su[j] += ru
            sv[j] += fd * c0
            suu[j] += ruu
            suv[j] += fd * ru
            svv[j] += fd * fd * c0


@njit(cache=True, parallel=True)
def _fit_planes(
    zc, known, mask, complete, zmom, di, dj, run_di, run_hw, res, zref, smax, rmax_, ws, wr
):  # pragma: no cover - compiled
    """Plane fit, residuals and layers of every cell.

    ``zmom``: (Σz, Σz·u, Σz·v) per cell. ``mask``: known cells as 1.0 / 0.0,
    or an empty array when every cell is known (the mask moments are then
    constants away from the map border and counted cell by cell near it).
    """
    h, w = zc.shape
    n = di.shape[0]
    rr = run_di.shape[0] // 2  # the disc spans rows and columns -rr..rr
    masked = mask.shape[0] > 0
    slope = np.full((h, w), np.nan)
    rough = np.full((h, w), np.nan)
    rms = np.full((h, w), np.nan)
    cost = np.full((h, w), np.inf)
    normal = np.full((h, w, 3), np.nan)
    height = np.full((h, w), np.nan)
    suu_full = 0.0
    svv_full = 0.0
    for k in range(n):
        suu_full += dj[k] * dj[k]
        svv_full += di[k] * di[k]
    for i in prange(h):
        a = np.zeros(w)
        b = np.zeros(w)
        c = np.zeros(w)
        s0s = np.zeros(w)
        valid = np.zeros(w, dtype=np.bool_)
        mx = np.zeros(w)
        ssq = np.zeros(w)
        base = np.empty(w)
        full = np.zeros(w, dtype=np.bool_)
        m0 = np.zeros(w)
        mu = np.zeros(w)
        mv = np.zeros(w)
        muu = np.zeros(w)
        muv = np.zeros(w)
        mvv = np.zeros(w)
        if masked:
            _mask_moments_row(mask, i, run_di, run_hw, m0, mu, mv, muu, muv, mvv)
        for j in range(w):
            # 1) moments of the mask over the disc
            if masked:
                full[j] = m0[j] == n
                s0 = m0[j]
                su = mu[j]
                sv = mv[j]
                suu = muu[j]
                suv = muv[j]
                svv = mvv[j]
            elif complete[i, j]:
                full[j] = True
                s0 = float(n)
                su = 0.0
                sv = 0.0
                suu = suu_full
                suv = 0.0
                svv = svv_full
            else:
                s0 = 0.0
                su = 0.0
                sv = 0.0
                suu = 0.0
                suv = 0.0
                svv = 0.0
                for k in range(n):
                    ii = i + di[k]
                    jj = j + dj[k]
                    if ii < 0 or ii >= h or jj < 0 or jj >= w or not known[ii, jj]:
                        continue
                    u = float(dj[k])
                    v = float(di[k])
                    s0 += 1.0
                    su += u
                    sv += v
                    suu += u * u
                    suv += u * v
                    svv += v * v
            if s0 < 3.0:
                continue
            # 2) normal equations, reduced on the mean (Schur complement)
            cuu = suu - su * su / s0
            cuv = suv - su * sv / s0
            cvv = svv - sv * sv / s0
            det = cuu * cvv - cuv * cuv
            if not (det > 1e-12 * cuu * cvv) or cuu <= 0.0 or cvv <= 0.0:
                continue  # known cells all on one line
            sz = zmom[0, i, j]
            czu = zmom[1, i, j] - su * sz / s0
            czv = zmom[2, i, j] - sv * sz / s0
            bj = (cvv * czu - cuv * czv) / det  # dz per cell along x
            cj = (cuu * czv - cuv * czu) / det  # dz per cell along y
            a[j] = (sz - bj * su - cj * sv) / s0
            b[j] = bj
            c[j] = cj
            s0s[j] = s0
            valid[j] = True
        # 3) residuals of the disc's cells to the plane: along the row where the discs
        #    lie inside the map ...
        j0 = rr
        j1 = w - rr
        row_inside = rr <= i < h - rr and j1 > j0
        if row_inside:
            if masked:
                _residuals_row_masked(zc, mask, i, a, b, c, run_di, run_hw, j0, j1, mx, ssq, base)
            else:
                _residuals_row(zc, i, a, b, c, run_di, run_hw, j0, j1, mx, ssq, base)
        for j in range(w):
            if not valid[j]:
                continue
            if not (row_inside and j0 <= j < j1):
                # ... and cell by cell, skipping unknown cells, near the border
                m = 0.0
                q = 0.0
                for k in range(n):
                    ii = i + di[k]
                    jj = j + dj[k]
                    if ii < 0 or ii >= h or jj < 0 or jj >= w or not known[ii, jj]:
                        continue
                    r = zc[ii, jj] - (a[j] + b[j] * dj[k] + c[j] * di[k])
                    q += r * r
                    if abs(r) > m:
                        m = abs(r)
                mx[j] = m
                ssq[j] = q
            # 4) layers
            gx = b[j] / res
            gy = c[j] / res
            g2 = gx * gx + gy * gy
            s = math.atan(math.sqrt(g2))
            inv = 1.0 / math.sqrt(1.0 + g2)
            slope[i, j] = s
            rough[i, j] = mx[j]
            rms[i, j] = math.sqrt(ssq[j] / s0s[j])
            normal[i, j, 0] = -gx * inv
            normal[i, j, 1] = -gy * inv
            normal[i, j, 2] = inv
            height[i, j] = a[j] + zref
            if full[j] and s <= smax and mx[j] <= rmax_:
                cost[i, j] = 1.0 + ws * s / smax + wr * mx[j] / rmax_
    return slope, rough, rms, cost, normal, height


# ---------------------------------------------------------------------------- dilated cost

#: Default largest number of radii of a :class:`DilatedCost`.
DEFAULT_MAX_LEVELS = 64


@dataclass(frozen=True, eq=False)
class DilatedCost:
    """The dilated cost Γ(P, I) for a ladder of radii.

    ``stack[k, i, j]`` is the largest cost over the cells whose centres lie
    within ``radii[k]`` of cell (i, j) (cells outside the map are ignored).
    A query for an uncertainty radius I uses the smallest level whose radius
    is at least I, so the answer is never below the exact Γ(P, I).

    Both arrays are plain C-contiguous float64 (read-only), so a compiled
    kernel can take them directly: ``k = searchsorted(radii, I)``, then
    ``stack[k, i, j]`` (inf when ``k == len(radii)``).

    Attributes
    ----------
    radii : ndarray of shape (R,)
        Ascending radii [m]; ``radii[0] == 0``.
    stack : ndarray of shape (R, H, W)
        ``stack[k]``: the cost map max-filtered over the disc of radius
        ``radii[k]``; ``stack[0]`` is the cost map itself. Memory:
        R·H·W·8 bytes.
    resolution : float
        Cell size [m].
    """

    radii: NDArray[np.float64]
    stack: NDArray[np.float64]
    resolution: float

    def __post_init__(self) -> None:
        radii = np.ascontiguousarray(self.radii, dtype=np.float64)
        stack = np.ascontiguousarray(self.stack, dtype=np.float64)
        if radii.ndim != 1 or len(radii) == 0 or radii[0] != 0.0 or np.any(np.diff(radii) <= 0):
            raise ValueError(f"DilatedCost.radii must be ascending from 0.0, got {radii!r}")
        if stack.ndim != 3 or stack.shape[0] != len(radii):
            raise ValueError(f"DilatedCost.stack must have shape (R, H, W) with R = {len(radii)}, got {stack.shape}")
        object.__setattr__(self, "radii", radii)
        object.__setattr__(self, "stack", stack)
        object.__setattr__(self, "resolution", float(self.resolution))

    @property
    def max_radius(self) -> float:
        """Largest radius answered with a finite level [m]."""
        return float(self.radii[-1])

    @property
    def nbytes(self) -> int:
        """Memory held by the stack [bytes]."""
        return int(self.stack.nbytes)

    def level(self, radius: ArrayLike) -> NDArray[np.int64] | int:
        """Index of the smallest level whose radius is at least ``radius``.

        Parameters
        ----------
        radius : float or array_like
            Uncertainty radius I [m].

        Returns
        -------
        int or ndarray of int
            Level index; ``len(radii)`` where I exceeds the largest radius.
        """
        k = np.searchsorted(self.radii, np.asarray(radius, dtype=np.float64), side="left")
        return int(k) if np.ndim(k) == 0 else k

    def at(self, row: ArrayLike, col: ArrayLike, radius: ArrayLike) -> NDArray[np.float64] | float:
        """Dilated cost Γ(P, I) at cells, rounded up to the next level.

        Parameters
        ----------
        row, col : int or array_like of int
            Cell indices (broadcast with ``radius``).
        radius : float or array_like
            Uncertainty radius I [m].

        Returns
        -------
        float or ndarray
            Γ(P, I'), I' the smallest level radius >= I; inf where I is above
            the largest radius.
        """
        r = np.asarray(row, dtype=np.int64)
        c = np.asarray(col, dtype=np.int64)
        k = np.searchsorted(self.radii, np.asarray(radius, dtype=np.float64), side="left")
        r, c, k = np.broadcast_arrays(r, c, k)
        n = len(self.radii)
        out = np.where(k < n, self.stack[np.minimum(k, n - 1), r, c], np.inf)
        return float(out) if out.ndim == 0 else out


def dilate_cost(
    costmap_or_cost_array: CostMap | ArrayLike,
    resolution: float | None,
    max_radius: float,
    *,
    step: float | None = None,
    max_levels: int = DEFAULT_MAX_LEVELS,
) -> DilatedCost:
    """Precompute the dilated cost Γ(P, I) for radii 0 .. ``max_radius``.

    Parameters
    ----------
    costmap_or_cost_array : CostMap or array_like of shape (H, W)
        The cost map (its ``cost`` layer is used) or a cost array (inf =
        forbidden, no NaN).
    resolution : float or None
        Cell size [m]; None takes the CostMap's.
    max_radius : float
        Largest uncertainty radius to answer [m] (the path planner's I_max).
    step : float, optional
        Spacing of the radii [m]. Default: the resolution (one level per
        cell of radius), widened to ``max_radius / (max_levels - 1)`` when
        that would exceed ``max_levels`` levels.
    max_levels : int
        Largest number of levels R when ``step`` is not given (default 64).
        The stack takes R·H·W·8 bytes: 64 levels of a 1024 x 1024 map are
        512 MiB, of the 300 x 300 built-in example 44 MiB.

    Returns
    -------
    DilatedCost
        radii = 0, step, 2·step, ... up to the first >= ``max_radius``.

    Raises
    ------
    ValueError
        On a bad array, a non-positive resolution or step, a negative
        ``max_radius``, or a resolution that contradicts the CostMap's.

    References
    ----------
    Paper §3.1.3: "Cost value Γ_P at P with uncertainty I is the maximal
    value of the cost bitmap on the domain centered at P and with a radius I".

    Examples
    --------
    >>> import numpy as np
    >>> cost = np.ones((5, 5)); cost[2, 4] = 3.0
    >>> d = dilate_cost(cost, 1.0, 2.0)
    >>> d.radii.tolist()
    [0.0, 1.0, 2.0]
    >>> float(d.at(2, 2, 1.5)), float(d.at(2, 2, 2.5))
    (3.0, inf)
    """
    if isinstance(costmap_or_cost_array, CostMap):
        cm = costmap_or_cost_array
        if resolution is not None and not math.isclose(float(resolution), cm.resolution, rel_tol=1e-12):
            raise ValueError(f"resolution {resolution} m contradicts the CostMap's {cm.resolution} m")
        resolution = cm.resolution
        cost = np.asarray(cm.cost, dtype=np.float64)
    else:
        cost = np.asarray(costmap_or_cost_array, dtype=np.float64)
        if resolution is None:
            raise ValueError("dilate_cost needs a resolution [m] for a plain cost array")
    if cost.ndim != 2:
        raise ValueError(f"cost must be a 2-D array, got shape {cost.shape}")
    if np.isnan(cost).any():
        raise ValueError("cost must not contain NaN (use inf for forbidden cells)")
    res = float(resolution)
    if not math.isfinite(res) or res <= 0.0:
        raise ValueError(f"resolution must be a positive finite number of metres, got {resolution!r}")
    imax = float(max_radius)
    if not math.isfinite(imax) or imax < 0.0:
        raise ValueError(f"max_radius must be a non-negative finite number of metres, got {max_radius!r}")
    if step is None:
        if int(max_levels) < 2:
            raise ValueError(f"max_levels must be at least 2, got {max_levels!r}")
        step_ = res
        if imax / step_ > max_levels - 1:
            step_ = imax / (max_levels - 1)
    else:
        step_ = float(step)
        if not math.isfinite(step_) or step_ <= 0.0:
            raise ValueError(f"step must be a positive finite number of metres, got {step!r}")
    nlev = int(math.ceil(imax / step_ - 1e-9)) + 1
    radii = step_ * np.arange(nlev, dtype=np.float64)
    if radii[-1] < imax:  # ceil() above forgave a rounding error, or imax is below one step
        if nlev == 1:
            radii = np.array([0.0, imax])
        else:
            radii[-1] = imax
    stack = _dilate_stack(np.ascontiguousarray(cost), radii / res)
    radii.setflags(write=False)
    stack.setflags(write=False)
    return DilatedCost(radii=radii, stack=stack, resolution=res)


def _half_widths(rho: NDArray[np.float64]) -> NDArray[np.int64]:
    """hw[k, di + D]: half-width of row di of the disc of radius rho[k] cells (-1: row outside)."""
    r2 = rho**2 * (1.0 + _RADIUS_TOL)
    dmax = int(math.floor(math.sqrt(r2[-1])))
    d = np.arange(-dmax, dmax + 1)
    rem = r2[:, None] - (d * d)[None, :]
    hw = np.where(rem >= 0, np.floor(np.sqrt(np.maximum(rem, 0.0))), -1).astype(np.int64)
    return hw


def _dilate_stack(cost: NDArray[np.float64], rho: NDArray[np.float64]) -> NDArray[np.float64]:
    """stack[k] = max of ``cost`` over the disc of radius rho[k] cells (cells outside the map ignored)."""
    h, w = cost.shape
    hw = _half_widths(rho)
    dd = (hw.shape[1] - 1) // 2
    # tiles of 32 rows, as wide as lets their row maxima (R x (32 + 2D) x cols) fit in ~2 MiB of cache
    tile_rows = 32
    per_col = (int(hw.max()) + 1) * (tile_rows + 2 * dd) * 8
    tile_cols = int(min(w, max(32, (2 << 20) // per_col)))
    return _dilate_kernel(cost, hw, tile_rows, tile_cols)


@njit(cache=True, parallel=True, fastmath={"nnan", "nsz"})
def _dilate_kernel(cost, hw, tile_rows, tile_cols):  # pragma: no cover - compiled
    """stack[k] = max of ``cost`` over the disc whose row d has half-width hw[k, d + D].

    The grid is cut into tiles handled in parallel. For its rows plus D above
    and below, a tile first builds the row maxima of every half-width 0..D
    (incrementally: half-width q is half-width q-1 and two more cells); each
    level is then the previous level and the rows of the disc whose
    half-width grew. Tiles are small enough for those row maxima to stay in
    the core's cache. ``fastmath`` only assumes no NaN (checked by the
    caller); inf is a regular value here.
    """
    h, w = cost.shape
    nlev = hw.shape[0]
    nt = hw.shape[1]
    dd = (nt - 1) // 2
    wmax = 0
    for k in range(nlev):
        for t in range(nt):
            if hw[k, t] > wmax:
                wmax = hw[k, t]
    stack = np.empty((nlev, h, w))
    nti = (h + tile_rows - 1) // tile_rows
    ntj = (w + tile_cols - 1) // tile_cols
    for tile in prange(nti * ntj):
        i0 = (tile // ntj) * tile_rows
        i1 = min(h, i0 + tile_rows)
        j0 = (tile % ntj) * tile_cols
        j1 = min(w, j0 + tile_cols)
        nj = j1 - j0
        r0 = max(0, i0 - dd)
        r1 = min(h, i1 + dd)
        rm = np.empty((wmax + 1, r1 - r0, nj))
        # 1) row maxima of half-width 0..wmax, rows r0..r1-1, columns j0..j1-1
        for r in range(r1 - r0):
            src = cost[r0 + r]
            for j in range(nj):
                rm[0, r, j] = src[j0 + j]
            for q in range(1, wmax + 1):
                prev = rm[q - 1, r]
                cur = rm[q, r]
                lo = min(nj, max(0, q - j0))  # cells with j0 + j - q >= 0 from here
                hi = max(lo, min(nj, w - q - j0))  # cells with j0 + j + q < w up to here
                for j in range(lo):
                    v = prev[j]
                    if j0 + j + q < w:
                        v = max(v, src[j0 + j + q])
                    cur[j] = v
                left = src[j0 + lo - q : j0 + hi - q]
                right = src[j0 + lo + q : j0 + hi + q]
                pv = prev[lo:hi]
                cv = cur[lo:hi]
                for j in range(hi - lo):
                    cv[j] = max(pv[j], max(left[j], right[j]))
                for j in range(hi, nj):
                    v = max(prev[j], src[j0 + j - q])
                    cur[j] = v
        # 2) each level from the previous one and the rows whose half-width grew
        for i in range(i0, i1):
            out0 = stack[0, i, j0:j1]
            src = cost[i, j0:j1]
            for j in range(nj):
                out0[j] = src[j]
            for k in range(1, nlev):
                out = stack[k, i, j0:j1]
                below = stack[k - 1, i, j0:j1]
                for j in range(nj):
                    out[j] = below[j]
                for t in range(nt):
                    q = hw[k, t]
                    if q < 0 or q == hw[k - 1, t]:
                        continue
                    r = i + t - dd
                    if r < 0 or r >= h:
                        continue
                    row = rm[q, r - r0]
                    for j in range(nj):
                        out[j] = max(out[j], row[j])
    return stack
