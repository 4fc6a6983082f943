"""What the exact search derives before it starts: cost-to-go bounds, feasibility, a first incumbent.

The label search of :mod:`roughnav.planning.path.wavefront` takes two lower
bounds of the potential still to pay to the goal and an upper bound of the
optimum. All are derived here, by :func:`_search_bounds`:

* ``hg``, the cost-to-go: the octile distance × the lowest Γ without
  landmarks (:func:`_octile_bound`, free to set up), else a reverse Dijkstra
  run on the undilated cost (:func:`_cost_bound`). It orders the queue (A*)
  and bounds a label in the branch and bound.
* ``hv``, the via-region bound (:func:`_via_bound`): the cost-to-go of a
  label that must localize again before the goal.
* feasibility and a first incumbent ``ub0``: the path of a cheap
  ``"paper"``-mode A* run (weighted by 1 + gap) meets both bounds; when it
  finds none, the lowest-uncertainty pass (:func:`_min_uncertainty_kernel`)
  decides: when no arrival at the goal is within ``I_goal_max`` nothing can
  be, and the search need not run; otherwise the path of the goal's lowest-I
  arrival meets both bounds and is the incumbent.

The via-region bound runs on a second thread beside the incumbent's search
(the kernels release the GIL; each result is independent of the timing).
The argument that makes the bounds safe is in :func:`_cost_bound`.

The paper's propagation has none of this: its list is sorted by potential
alone. ``hg`` as an A* key (``heuristic=True``, the default of ``plan``)
leaves the result of the exact mode unchanged but changes that of the
``"paper"`` mode, whose one node per cell depends on which arrival comes first
(:mod:`roughnav.planning.path.wavefront`, "A* term").

References
----------
Paper §3.2 (the propagation these bounds speed up; the bounds themselves go
beyond the paper).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav._kernels.grid import neighbour_cell, neighbours, row_col
from roughnav._kernels.heap import heap_add, heap_pop
from roughnav.planning.path.dijkstra import _cost_to_go, _one_label_search
from roughnav.planning.path.evaluate import _evaluate_kernel
from roughnav.planning.path.model import StepLayers, StepModel, _chain, _layer
from roughnav.planning.path.wavefront import PAPER, _propagate_kernel
from roughnav.sensing.uncertainty import _step_nb

__all__: list[str] = []

#: Bounds are scaled by this so that rounding never makes them exceed the potential summed
#: forward along a path.
_SHRINK = 1.0 - 1e-9


class LowestUncertainty(NamedTuple):
    """The result of the lowest-uncertainty pass (:func:`_min_uncertainty_kernel`), flat per cell."""

    unc: NDArray[np.float64]  # lowest reachable I [m]; inf where not reached
    pot: NDArray[np.float64]  # Π [m] of that arrival
    chain: NDArray[np.int64]  # the goal's chain of cells, root first (empty: none)
    pops: int
    pushes: int


class SearchBounds(NamedTuple):
    """What :func:`_search_bounds` gives the label search."""

    hg: NDArray[np.float64]  # cost-to-go per cell (zeros(1) when not needed)
    hv: NDArray[np.float64]  # via-region bound per cell (zeros(1) when not needed)
    ub0: float  # Π of a path known to meet both bounds (inf: none yet)
    prune: bool  # the branch and bound is on
    infeasible: LowestUncertainty | None  # set when the goal cannot be reached within I_goal_max
    incumbent: NDArray[np.int64] = np.empty(0, dtype=np.int64)  # the flat cells of the path of ub0 (empty: none)


def _search_bounds(
    cost: NDArray[np.float64],
    layers: StepLayers,
    m: StepModel,
    n_landmarks: int,
    heuristic: bool,
    pruning: bool,
    budget: int,
) -> SearchBounds:
    """The bounds of one label search (see the module docstring).

    ``pruning``: the branch and bound is wanted (``"exact"`` mode, ``k > 0``
    and a finite ``I_goal_max``); without landmarks it is never needed (one
    label per cell is the answer and nothing needs bounding).
    """
    none = np.zeros(1)
    if n_landmarks == 0:
        goal = divmod(m.goal, m.w)
        return SearchBounds(
            _octile_bound(cost, (m.h, m.w), m.resolution, goal) if heuristic else none, none, math.inf, False, None
        )
    if not pruning:
        return SearchBounds(
            _cost_bound(layers.radii, layers.stack, m) if heuristic else none, none, math.inf, False, None
        )
    return _branch_and_bound(layers, m, budget)


def _branch_and_bound(layers: StepLayers, m: StepModel, budget: int) -> SearchBounds:
    """The fixed passes of the branch and bound, two at a time on two threads.

    The reverse Dijkstra run for hg, then the one for hv beside the
    paper-mode A* run that gives the first incumbent (it needs hg only). Its
    key is Π + (1 + gap)·hg (weighted A*, hg alone without a gap): a path it
    finds meets both bounds, whatever its key, and the weight makes it run
    nearly straight to the goal instead of over every cell within the slack
    of hg. A path so found proves the problem feasible; otherwise the
    lowest-uncertainty pass decides, and the path of the goal's lowest-I
    arrival (when within ``I_goal_max``) is the incumbent.
    """
    stack, radii, fac, _, lfac, lclr = layers
    lb = _bound_layer(radii, stack, (m.h, m.w))
    hg_raw = _goal_cost_to_go(lb, m)
    hg = hg_raw * _SHRINK
    with ThreadPoolExecutor(max_workers=1) as pool:
        # 1) the via-region bound beside the paper mode's A* run: any path it finds meets
        # both bounds, so its Π bounds the optimum from above
        hv_job = pool.submit(_via_bound, lb, m, fac, hg_raw)
        h_inc = hg * (1.0 + m.gap) if m.gap > 0.0 else hg
        inc = _propagate_kernel(*layers, m, PAPER, h_inc, np.zeros(1), True, False, np.inf, min(budget, m.h * m.w))
        ub0 = np.inf
        cells = np.empty(0, dtype=np.int64)
        if inc[0] == 0:
            ub0, cells = float(inc[4][-1]), inc[6]
        else:
            # 2) feasibility: the lowest I reachable at the goal decides whether any path meets
            # the bounds, and the path of that arrival (when within I_goal_max) is an incumbent
            lowest = LowestUncertainty(*_min_uncertainty_kernel(stack, radii, fac, lfac, lclr, m))
            if not lowest.unc[m.goal] <= m.i_goal_max:
                hv_job.result()
                return SearchBounds(np.zeros(1), np.zeros(1), math.inf, True, lowest)
            if lowest.chain.size:
                _, pot, unc, neighbours_ok = _evaluate_kernel(stack, radii, m, lowest.chain, fac, lfac, lclr)
                if neighbours_ok and np.all(unc <= m.i_max) and unc[-1] <= m.i_goal_max and np.isfinite(pot[-1]):
                    ub0, cells = float(pot[-1]), lowest.chain
        hv = hv_job.result()
    return SearchBounds(hg, hv, ub0, True, None, cells)


def _octile_bound(
    cost: NDArray[np.float64], shape: tuple[int, int], res: float, goal: tuple[int, int]
) -> NDArray[np.float64]:
    """Octile distance to the goal × the lowest finite Γ × resolution, per cell (admissible, consistent)."""
    finite = cost[np.isfinite(cost)]
    scale = float(finite.min()) * res if finite.size else 0.0
    dr = np.abs(np.arange(shape[0], dtype=np.float64) - goal[0])[:, None]
    dc = np.abs(np.arange(shape[1], dtype=np.float64) - goal[1])[None, :]
    return (scale * (np.maximum(dr, dc) + (math.sqrt(2.0) - 1.0) * np.minimum(dr, dc))).reshape(-1)


def _cost_bound(radii: NDArray[np.float64], stack: NDArray[np.float64], m: StepModel) -> NDArray[np.float64]:
    """A lower bound ``hg`` of the potential still to pay to the goal (and why ``hv`` of the branch and bound is one).

    A reverse Dijkstra run (:func:`_cost_to_go`) on the undilated cost, the
    lowest layer of Γ(P, I) per cell (dilation never lowers Γ): for any path
    from a cell c to the goal, Σ d·Γ(B, I) >= hg(c), whatever the
    uncertainty along it. Hence

    * A*: Π + hg(c) never exceeds the Π of a path through c to the goal, and
      hg(a) <= d·Γ_b + hg(b) (consistent), so the labels of a cell still pop
      in non-decreasing Π and the first goal label popped within
      ``I_goal_max`` is optimal;
    * branch and bound: a label (Π, I) at c with Π + hb(c, I) above the Π of a
      path already known to meet both bounds leads to no better path and is
      not created. hb(c, I) = hg(c) when I + k·hg(c) <= I_goal_max, else
      hv(c): a path from c that does not localize after c reaches the goal
      with at least I + k·Σ d·Γ >= I + k·hg(c) (drift on Γ >= the undilated
      cost), so when that exceeds I_goal_max the path localizes at a first
      region cell r after c; the cell p before r is c or a cell next to a
      region (set A), and the path costs at least Σ_{c->p} d·Γ + hg(p) >=
      hv(c) = min over p in A of (cost-to-go from c to p + hg(p)), a second
      reverse Dijkstra run from A seeded with hg. hb is non-decreasing in I,
      so a label dominated by a pruned label is pruned as well.

    Both arguments hold under every localization rule: they use only that
    Γ(B, I) >= the undilated cost, that drift adds ``k·d·Γ`` outside the
    regions and that a fix happens only at a region cell (``fac <= 1``) and
    never raises I. Fixes per metre (F**(d/s)) or per cell, the floor and
    the conservative rule (which counts fewer fixes, only at region cells)
    change how much a fix lowers I, not where I may drop, so hg, hv and the
    set A are the same and stay lower bounds; the dominance and the
    lowest-uncertainty pass need I_B non-decreasing in I_A, which each rule
    keeps (:func:`_min_uncertainty_kernel`).

    Scaled by ``1 − 1e-9`` so that rounding never makes it exceed the
    potential summed forward along a path. :func:`_branch_and_bound` builds
    ``hv`` (:func:`_via_bound`) from the same layer.
    """
    return _goal_cost_to_go(_bound_layer(radii, stack, (m.h, m.w)), m) * _SHRINK


def _goal_cost_to_go(lb: NDArray[np.float64], m: StepModel) -> NDArray[np.float64]:
    """``hg`` of :func:`_cost_bound` before scaling: the cost-to-go to the goal on the lowest layer ``lb``."""
    return _cost_to_go(lb, m.h, m.w, m.resolution, np.array([m.goal], dtype=np.int64), np.zeros(1), np.inf)


def _bound_layer(radii: NDArray[np.float64], stack: NDArray[np.float64], shape: tuple[int, int]) -> NDArray[np.float64]:
    """The lowest layer of Γ(P, I) per cell, flat (dilation never lowers Γ)."""
    n = shape[0] * shape[1]
    return stack.reshape(radii.shape[0], n).min(axis=0) if radii.shape[0] > 1 else stack


def _via_bound(
    lb: NDArray[np.float64], m: StepModel, fac: NDArray[np.float64], hg: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``hv`` of :func:`_cost_bound` from the unscaled ``hg`` (scaled by ``1 − 1e-9`` as well)."""
    near = np.isfinite(lb) & _near_region(fac <= 1.0, (m.h, m.w))
    src = np.flatnonzero(near).astype(np.int64)
    return _cost_to_go(lb, m.h, m.w, m.resolution, src, hg[src], np.inf) * _SHRINK


def _near_region(loc: NDArray[np.bool_], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """Cells within one step of a cell where a landmark is visible (those cells included), flat."""
    from scipy import ndimage

    return ndimage.binary_dilation(loc.reshape(shape), structure=np.ones((3, 3), dtype=bool)).reshape(-1)


@njit(cache=True, nogil=True)
def _min_uncertainty_kernel(stack, radii, fac, lfac, lclr, m):
    """Lowest reachable I per cell within I_max (label-correcting, queue ordered by I).

    The step's I_B is a non-decreasing function of I_A (drift with Γ(B, I)
    monotone in I, then ``min(I', max(floor, F**n·I'))`` with n = d / fix
    spacing or 1, monotone in I'; under the conservative rule F(I') is the
    product over the landmarks whose region clearance is >= I', which only
    loses factors <= 1 as I' grows, so F(I')·I' is monotone too), so the lowest I of a cell is
    the least fixed point of the step relations: a cell is queued again
    whenever its I improves (localization can lower I, so a cell may be
    settled more than once). Returns the fields of :class:`LowestUncertainty`.
    """
    h, w, k, i_max, i_floor, n, spacing = m.h, m.w, m.k, m.i_max, m.i_floor, m.h * m.w, m.spacing
    pot, unc, parent, hk, hv = _one_label_search(m, m.i_initial)
    dr, dc, dd = neighbours(m.resolution)
    hsize, pops, pushes = 1, 0, 1
    while hsize > 0:
        key = hk[0]
        a = heap_pop(hk, hv, hsize)
        hsize -= 1
        if key > unc[a]:
            continue
        pops += 1
        kk = _layer(radii, key)
        if kk < 0:
            continue
        base = kk * n
        ra, ca = row_col(a, w)
        pa = pot[a]
        for q in range(8):
            b = neighbour_cell(ra, ca, q, dr, dc, h, w)
            if b < 0:
                continue
            g = stack[base + b]
            if not g < np.inf:
                continue
            d = dd[q]
            ib = _step_nb(key, d, g, k, b, fac, lfac, lclr, i_floor, spacing)[0]
            if ib > i_max or ib >= unc[b]:
                continue
            unc[b] = ib
            pot[b] = pa + d * g
            parent[b] = a
            hk, hv, hsize = heap_add(hk, hv, hsize, ib, b)
            pushes += 1
    # the goal's chain, re-evaluated forward by the caller (parents may have improved after a
    # child was set, so the chain may even loop: then it is empty)
    chain = _chain(parent, m.goal, n) if unc[m.goal] < np.inf else np.empty(0, dtype=np.int64)
    return unc, pot, chain, pops, pushes
