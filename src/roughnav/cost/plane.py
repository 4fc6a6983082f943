"""The plane fitted over the disc CD of every cell (paper §3.1.1): slope, normal, roughness.

For every cell P, a least-squares plane is fitted to the cells whose centres
lie within the disc CD of radius ``r_cd`` around P. The plane gives the
slope σ, the unit normal and the ground height at P; the largest absolute
residual of the disc's cells to the plane is the roughness ρ (its root mean
square is kept as a second layer). These layers are what the cost terms
(:mod:`roughnav.cost.terms`) are functions of.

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
  One residual kernel serves both maps, but its masked and unmasked inner
  loops are kept apart on purpose: the multiplication by the mask would slow
  the common, fully known map.
* The layers are allocated by numpy, unfilled, and the kernel's threads write
  every cell of their rows; the FFT product is formed in place and each
  moment's inverse transform is read where it lies. numpy backs large arrays
  with huge pages where the system allows, so a 1024² map costs about 2k
  page faults a call instead of the 18k of layers allocated inside the
  kernel (``benchmarks/results-2026-12-20.md``).

References
----------
Paper §3.1.1 (cost bitmap: slope and roughness over the circular domain CD).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.fft
from numba import njit, prange
from numpy.typing import NDArray

from roughnav.terrain.grid import Terrain

__all__ = ["PlaneFit", "disc_offsets", "fit_planes", "fit_planes_and_cost"]

# Relative tolerance on the squared radius when deciding which cell centres
# lie within a disc: a centre at exactly r (up to rounding of r / resolution)
# counts as inside.
_RADIUS_TOL = 1e-9

# Threads of the FFTs (the machine this runs on is assumed small and shared).
_FFT_WORKERS = 2


class PlaneFit(NamedTuple):
    """The layers of the plane fitted over the disc CD of every cell.

    All layers have the grid's shape (H, W) (``normal``: (H, W, 3)). Where
    the plane cannot be fitted (fewer than three known cells in the disc, or
    all of them on one line) the float layers are NaN.

    Attributes
    ----------
    slope : ndarray of shape (H, W)
        Tilt σ of the fitted plane [rad].
    roughness : ndarray of shape (H, W)
        Largest absolute residual of the disc's known cells to the plane [m].
    roughness_rms : ndarray of shape (H, W)
        Root mean square of those residuals [m].
    base_cost : ndarray of shape (H, W)
        The cost before its terms: 1.0 where the plane was fitted and every
        cell of the disc lies inside the map on known terrain, inf elsewhere.
    normal : ndarray of shape (H, W, 3)
        Unit normal (n_x, n_y, n_z) of the fitted plane, n_z > 0.
    plane_height : ndarray of shape (H, W)
        Height of the fitted plane at the cell centre [m].
    rows : slice
        The rows of the map these layers are (``slice(None)``: all of
        them; a band from :meth:`band` holds fewer). A cost term that reads a
        layer of its own takes ``layer[plane.rows]``.
    """

    slope: NDArray[np.float64]
    roughness: NDArray[np.float64]
    roughness_rms: NDArray[np.float64]
    base_cost: NDArray[np.float64]
    normal: NDArray[np.float64]
    plane_height: NDArray[np.float64]
    rows: slice = slice(None)

    def band(self, start: int, stop: int) -> PlaneFit:
        """The layers of rows ``start`` to ``stop - 1`` (views, no copy) of a whole-map fit.

        Parameters
        ----------
        start, stop : int
            First row and one past the last row (cells).

        Returns
        -------
        PlaneFit
            With ``rows == slice(start, stop)``.
        """
        r = slice(start, stop)
        return PlaneFit(
            self.slope[r],
            self.roughness[r],
            self.roughness_rms[r],
            self.base_cost[r],
            self.normal[r],
            self.plane_height[r],
            r,
        )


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


def fit_planes(terrain: Terrain, r_cd: float) -> PlaneFit:
    """Fit the plane over the disc CD of every cell of a terrain.

    Same as ``fit_planes_and_cost(terrain, r_cd, None)[0]``.

    Parameters
    ----------
    terrain : Terrain
        Elevation grid [m]; NaN cells are unknown.
    r_cd : float
        Radius of the disc CD [m].

    Returns
    -------
    PlaneFit
        Slope [rad], roughness [m], roughness RMS [m], the base cost (1 or
        inf), normal and plane height [m] per cell (writable arrays).

    Raises
    ------
    ValueError
        If the disc CD holds fewer than the 5 cells of a radius of one cell
        (``r_cd`` below the resolution), so that no plane can be fitted.
    """
    return fit_planes_and_cost(terrain, r_cd, None)[0]


def fit_planes_and_cost(
    terrain: Terrain, r_cd: float, limited_ratios: tuple[float, float, float, float] | None
) -> tuple[PlaneFit, NDArray[np.float64] | None]:
    """:func:`fit_planes`, and with ``limited_ratios`` the paper's cost formed in the same compiled pass.

    Parameters
    ----------
    terrain, r_cd
        As for :func:`fit_planes` (elevation grid [m], radius of the disc CD [m]).
    limited_ratios : (w_slope, slope_max, w_roughness, roughness_max) or None
        Weights (dimensionless) and limits [rad, m] of the two built-in terms
        of :mod:`roughnav.cost.terms`; None: no cost.

    Returns
    -------
    plane : PlaneFit
    cost : ndarray of shape (H, W) or None
        ``base_cost + w_s·σ/σ_max + w_r·ρ/ρ_max`` where σ <= σ_max and
        ρ <= ρ_max, inf elsewhere: the same floating-point operations, in the
        same order, as :func:`roughnav.cost.terms.compose_cost` with
        :data:`~roughnav.cost.terms.DEFAULT_TERMS`, so the same bits, without
        the numpy passes over the layers.
    """
    res = terrain.resolution
    rho = r_cd / res
    di, dj = disc_offsets(rho)
    if len(di) < 5:
        raise ValueError(
            f"CostParams.r_cd = {r_cd} m is below the resolution {res} m: "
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
    #    (the product in place, one moment at a time, and the kernel reads the (h, w) corner of each
    #    transform where it lies: no copies of the three full-size arrays)
    spec_k *= spec_z[None]
    moments = tuple(scipy.fft.irfft2(spec, s=(hp, wp), workers=_FFT_WORKERS)[:h, :w] for spec in spec_k)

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
    #    (the layers are allocated here, unfilled, and every cell is written by the kernel's threads: numpy
    #    maps large arrays in huge pages, so the first touch of the layers costs far fewer page faults)
    compose = limited_ratios is not None
    ws, smax, wr, rmax_ = limited_ratios if limited_ratios is not None else (0.0, 1.0, 0.0, 1.0)
    slope, rough, rms, base_cost, height = (np.empty((h, w)) for _ in range(5))
    plane = PlaneFit(slope, rough, rms, base_cost, np.empty((h, w, 3)), height)
    cost = np.empty((h, w) if compose else (0, 0))
    out = (*plane[:6], cost)
    _fit_planes(
        zc, known, mask, complete, moments, di, dj, run_di, run_hw, res, zref, compose, ws, smax, wr, rmax_, out
    )
    return plane, cost if compose else None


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
def _residuals_row(zc, mask, masked, i, a, b, c, run_di, run_hw, j0, j1, mx, ssq, base):  # pragma: no cover - compiled
    """Largest |residual| and sum of squares for cells (i, j0..j1-1), discs inside the map.

    The disc is walked as horizontal runs (row offset d, half-width hw), the
    cells of the row in the innermost loop so that it runs over contiguous
    memory in SIMD lanes (slices let the compiler see that nothing aliases).
    With ``masked``, unknown cells (``mask`` 0) are left out of the disc.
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
            if masked:
                ms = mask[i + d, j0 + e : j1 + e]
                for k in range(n):
                    r = (zs[k] - bs[k] - bb[k] * e) * ms[k]
                    q[k] += r * r
                    m[k] = max(m[k], abs(r))
            else:
                for k in range(n):
                    r = zs[k] - bs[k] - bb[k] * e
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


@njit(cache=True, inline="always")
def _known_at(known, ii, jj):  # pragma: no cover - compiled
    """Whether cell (ii, jj) is on the map and known: the test of the cell-by-cell walks of the disc."""
    h, w = known.shape
    return 0 <= ii < h and 0 <= jj < w and known[ii, jj]


@njit(cache=True)
def _fit_planes(
    zc, known, mask, complete, zmom, di, dj, run_di, run_hw, res, zref, compose, ws, smax, wr, rmax_, out
):  # pragma: no cover - compiled
    """Plane fit, residuals and layers of every cell; with ``compose`` the paper's cost too.

    ``zmom``: the (H, W) layers Σz, Σz·u, Σz·v per cell (views, any strides). ``mask``: known cells as 1.0 / 0.0,
    or an empty array when every cell is known (the mask moments are then
    constants away from the map border and counted cell by cell near it).
    ``ws, smax, wr, rmax_``: weights and limits of the cost (see
    :func:`fit_planes_and_cost`). ``out``: the layers (slope, roughness, RMS,
    base cost, normal, height, cost), unfilled; every cell is written here
    (NaN, or inf for the costs, where no plane is fitted). The cost layer is
    (0, 0) without ``compose``.
    """
    slope, rough, rms, base_cost, normal, height, cost = out
    zs_, zu_, zv_ = zmom
    h, w = zc.shape
    n = di.shape[0]
    rr = run_di.shape[0] // 2  # the disc spans rows and columns -rr..rr
    masked = mask.shape[0] > 0
    suu_full = 0.0
    svv_full = 0.0
    for k in range(n):
        suu_full += dj[k] * dj[k]
        svv_full += di[k] * di[k]
    for i in prange(h):
        slope[i] = np.nan
        rough[i] = np.nan
        rms[i] = np.nan
        base_cost[i] = np.inf
        normal[i] = np.nan
        height[i] = np.nan
        if compose:
            cost[i] = np.inf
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
                    if not _known_at(known, i + di[k], j + dj[k]):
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
            sz = zs_[i, j]
            czu = zu_[i, j] - su * sz / s0
            czv = zv_[i, j] - sv * sz / s0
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
            _residuals_row(zc, mask, masked, i, a, b, c, run_di, run_hw, j0, j1, mx, ssq, base)
        for j in range(w):
            if not valid[j]:
                continue
            if not (row_inside and j0 <= j < j1):
                # ... and cell by cell, skipping unknown cells, near the border
                m = 0.0
                q = 0.0
                for k in range(n):
                    if not _known_at(known, i + di[k], j + dj[k]):
                        continue
                    r = zc[i + di[k], j + dj[k]] - (a[j] + b[j] * dj[k] + c[j] * di[k])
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
            if full[j]:
                base_cost[i, j] = 1.0
                if compose and s <= smax and mx[j] <= rmax_:
                    cost[i, j] = 1.0 + ws * s / smax + wr * mx[j] / rmax_
