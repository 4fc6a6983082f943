"""Planning areas and their potential (paper §4.1, Fig. 9-a).

The planning area of a portion of the path is the set of cells within
``r_robot + α·I(s)`` of the portion's path cells s (I(s) the planned
uncertainty there), joined to the neighbouring portions' ends and to the
configurations the portion starts from and must reach
(:func:`planning_area`). Its potential is the cost-weighted distance to the
portion's end over the area, by Dijkstra on the 8-connected grid; the
lattice A* (:mod:`~roughnav.planning.trajectory.search`) uses it as its
heuristic.

References
----------
Paper §4.1 (planning areas), Fig. 9-a (potential).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav._kernels.grid import neighbours
from roughnav._kernels.heap import heap_pop, heap_push
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.terrain.grid import Terrain

__all__ = ["PlanningArea", "planning_area"]


@dataclass(frozen=True, eq=False)
class PlanningArea:
    """The planning area of one portion and its potential (paper §4.1, Fig. 9-a).

    Attributes
    ----------
    row0, col0 : int
        Grid index of the area's bounding box corner (cell ``(0, 0)`` of
        ``mask``).
    mask : ndarray of bool, shape (h, w)
        Cells of the area inside the bounding box.
    potential : ndarray of shape (h, w)
        Cost-weighted distance [m] to ``end_cell`` over the area; ``inf``
        outside it or where unreachable.
    end_cell : tuple of int
        Grid ``(row, col)`` of the portion's end.
    radius : ndarray of shape (n,)
        Area radius [m] around each path cell used.
    """

    row0: int
    col0: int
    mask: NDArray[np.bool_]
    potential: NDArray[np.float64]
    end_cell: tuple[int, int]
    radius: NDArray[np.float64]

    def __repr__(self) -> str:
        h, w = self.mask.shape
        return f"PlanningArea({self.cells} cells in {w}x{h} at row {self.row0}, col {self.col0}, end {self.end_cell})"

    @property
    def cells(self) -> int:
        """Number of cells in the area."""
        return int(self.mask.sum())

    def full_mask(self, shape: tuple[int, int]) -> NDArray[np.bool_]:
        """The area as a mask over the whole grid of ``shape``."""
        out = np.zeros(shape, dtype=bool)
        h, w = self.mask.shape
        out[self.row0 : self.row0 + h, self.col0 : self.col0 + w] = self.mask
        return out

    def full_potential(self, shape: tuple[int, int]) -> NDArray[np.float64]:
        """The potential over the whole grid of ``shape`` (inf outside the area)."""
        out = np.full(shape, np.inf)
        h, w = self.mask.shape
        out[self.row0 : self.row0 + h, self.col0 : self.col0 + w] = self.potential
        return out


@njit(cache=True)
def _paint_discs(mask, rows, cols, radii):  # pragma: no cover - compiled
    """Set mask cells within ``radii[k]`` cells of ``(rows[k], cols[k])``."""
    h, w = mask.shape
    for k in range(rows.shape[0]):
        r = radii[k]
        ri = int(math.floor(r))
        r2 = r * r
        for di in range(-ri, ri + 1):
            i = rows[k] + di
            if i < 0 or i >= h:
                continue
            for dj in range(-ri, ri + 1):
                j = cols[k] + dj
                if j < 0 or j >= w:
                    continue
                if di * di + dj * dj <= r2:
                    mask[i, j] = True


@njit(cache=True)
def _dijkstra(gamma, mask, res, er, ec):  # pragma: no cover - compiled
    """Cost-weighted distance to (er, ec) over mask; edge A->B costs d·Γ_A (towards the end)."""
    h, w = gamma.shape
    pot = np.full((h, w), np.inf)
    done = np.zeros((h, w), dtype=np.bool_)
    cap = 8 * h * w + 8
    hf = np.empty(cap)
    hid = np.empty(cap, dtype=np.int64)
    size = 0
    pot[er, ec] = 0.0
    heap_push(hf, hid, size, 0.0, er * w + ec)
    size += 1
    dr, dc, dd = neighbours(res)
    while size > 0:
        f = hf[0]
        v = hid[0]
        heap_pop(hf, hid, size)
        size -= 1
        i = v // w
        j = v - i * w
        if done[i, j]:
            continue
        done[i, j] = True
        for q in range(8):  # the one neighbour order (roughnav._kernels.grid)
            a = i + dr[q]
            b = j + dc[q]
            if a < 0 or a >= h or b < 0 or b >= w or not mask[a, b] or done[a, b]:
                continue
            # the robot moving from (a, b) towards (i, j) pays the cost of the cell it enters
            nf = f + dd[q] * gamma[i, j]
            if nf < pot[a, b]:
                pot[a, b] = nf
                if size >= cap:
                    return pot
                heap_push(hf, hid, size, nf, a * w + b)
                size += 1
    return pot


def _gamma_tilde(cost: NDArray[np.float64], forbidden: float) -> NDArray[np.float64]:
    g = np.asarray(cost, dtype=np.float64)
    g = np.where(np.isfinite(g), g, forbidden)
    return np.clip(g, 1.0, forbidden)


def planning_area(
    terrain: Terrain,
    costmap: Any,
    path: Any,
    portion: int,
    robot_radius: float,
    *,
    params: LatticeParams = LatticeParams(),
    widen: float = 1.0,
    start_xy: tuple[float, float] | None = None,
    end_xy: tuple[float, float] | None = None,
) -> PlanningArea:
    """The planning area of one portion of a path, with its potential (paper §4.1).

    Parameters
    ----------
    terrain : Terrain
    costmap : CostMap or ndarray of shape (H, W)
        The cost map (its ``cost`` layer, Γ >= 1, inf forbidden) or the cost
        array itself.
    path : Path
        The path of :func:`roughnav.planning.path.plan_path`.
    portion : int
        Index into ``path.portions``.
    robot_radius : float
        r_robot [m] (the robot's bounding radius).
    params : LatticeParams
        ``area_alpha`` (α), ``join_length`` and ``forbidden_cost`` are used.
    widen : float
        Multiplier of every radius (the retry of a failed portion).
    start_xy, end_xy : tuple of float, optional
        Configurations [m] the portion starts from and must reach, when they
        are off the path (e.g. where the previous portion stopped, q_goal);
        a disc of ``robot_radius·widen`` around each is added.

    Returns
    -------
    PlanningArea
        The mask covers the cells within ``(r_robot + α·I(s))·widen`` of the
        portion's path cells s, of the path cells within ``join_length`` of
        its two ends in the neighbouring portions, and of the start/end
        points; unknown terrain is removed. The potential is the
        cost-weighted distance to the portion's end (the first cell of the
        next portion, or the goal cell), with cost ``min(Γ, forbidden_cost)``.
    """
    cost = np.asarray(getattr(costmap, "cost", costmap), dtype=np.float64)
    res = terrain.resolution
    por = path.portions[portion]
    n = len(path.cells)
    join = int(math.ceil(params.join_length / res))
    lo = max(0, por.start - join)
    hi = min(n, por.end + join + 1)
    cells = np.asarray(path.cells[lo:hi], dtype=np.int64)
    radius = (robot_radius + params.area_alpha * np.asarray(path.uncertainty[lo:hi], dtype=np.float64)) * widen
    end_idx = min(por.end, n - 1)
    end_cell = (int(path.cells[end_idx][0]), int(path.cells[end_idx][1]))
    extra_r, extra_c, extra_rad = [], [], []
    for pt in (start_xy, end_xy):
        if pt is not None:
            r, c = terrain.nearest_cell(pt[0], pt[1])
            extra_r.append(r)
            extra_c.append(c)
            extra_rad.append(robot_radius * widen)
    if end_xy is not None:
        end_cell = terrain.nearest_cell(end_xy[0], end_xy[1])
    rows = np.concatenate([cells[:, 0], np.asarray(extra_r, dtype=np.int64)])
    cols = np.concatenate([cells[:, 1], np.asarray(extra_c, dtype=np.int64)])
    rad_m = np.concatenate([radius, np.asarray(extra_rad, dtype=np.float64)])
    rad_c = rad_m / res
    hgt, wid = terrain.shape
    pad = np.ceil(rad_c).astype(np.int64)
    r0 = int(max(0, (rows - pad).min()))
    r1 = int(min(hgt, (rows + pad).max() + 1))
    c0 = int(max(0, (cols - pad).min()))
    c1 = int(min(wid, (cols + pad).max() + 1))
    mask = np.zeros((r1 - r0, c1 - c0), dtype=bool)
    _paint_discs(mask, rows - r0, cols - c0, rad_c)
    mask &= terrain.known[r0:r1, c0:c1]
    er, ec = int(end_cell[0]) - r0, int(end_cell[1]) - c0
    mask[er, ec] = True
    gam = _gamma_tilde(cost[r0:r1, c0:c1], params.forbidden_cost)
    pot = _dijkstra(gam, mask, res, er, ec)
    pot[~mask] = np.inf
    mask.setflags(write=False)
    pot.setflags(write=False)
    return PlanningArea(r0, c0, mask, pot, (int(end_cell[0]), int(end_cell[1])), rad_m)
