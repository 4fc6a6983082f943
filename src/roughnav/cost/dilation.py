"""The dilated cost Γ(P, I): the largest cost within distance I of P (paper §3.1.3).

Precomputed for a ladder of radii by max-filtering the cost map over discs
(:func:`dilate_cost`), so that the path planner reads it in O(1).

References
----------
Paper §3.1.3 (cost under position uncertainty: the maximum over a disc of radius I).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from roughnav.cost.plane import _RADIUS_TOL

if TYPE_CHECKING:
    from roughnav.cost.costmap import CostMap

__all__ = ["DEFAULT_MAX_LEVELS", "DilatedCost", "dilate_cost"]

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
    from roughnav.cost.costmap import CostMap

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
    w = cost.shape[1]
    hw = _half_widths(rho)
    dd = (hw.shape[1] - 1) // 2
    # tiles of 32 rows, as wide as lets their row maxima (R x (32 + 2D) x cols) fit in ~2 MiB of cache
    tile_rows = 32
    per_col = (int(hw.max()) + 1) * (tile_rows + 2 * dd) * 8
    tile_cols = int(min(w, max(32, (2 << 20) // per_col)))
    return _dilate_kernel(cost, hw, tile_rows, tile_cols)


@njit(cache=True, fastmath={"nnan", "nsz"})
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
