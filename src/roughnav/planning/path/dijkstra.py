"""Plain Dijkstra runs on the step graph: one label per cell, forward and in reverse.

* :func:`_dijkstra_kernel`: the propagation without landmarks and without
  dilation. There I = I_0 + k·Π along every path, so the lowest-Π label of
  a cell also has the lowest I and dominates every other: the label search
  of :mod:`roughnav.planning.path.wavefront` reduces to Dijkstra's
  algorithm (A* with a heuristic), with one array per quantity instead of
  label arrays. Same outputs as :func:`wavefront._propagate_kernel`.
* :func:`_cost_to_go`: the reverse run from a set of sources, the lowest
  ``Σ d·Γ_B`` from every cell to a source; the lower bounds of
  :mod:`roughnav.planning.path.bounds` are built from it.

An edge A -> B costs ``d·Γ_B`` (the cost of the cell entered), d the step
length of :func:`roughnav._kernels.grid.neighbours`.

References
----------
Paper §3.2 (without landmarks the propagation is a Dijkstra wavefront).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav._kernels.grid import neighbour_cell, neighbours, row_col
from roughnav._kernels.heap import heap_add, heap_pop, heap_push
from roughnav.planning.path.model import StepModel, _chain

__all__: list[str] = []


@njit(cache=True)
def _one_label_search(m: StepModel, key0: float):
    """The arrays of a search with one label per cell, the start's label set and on the heap with key ``key0``.

    Returns ``(Π, I, parent)`` per cell (inf, inf, -1 elsewhere) and the
    heap's keys and values (room for ``2·cells``, size 1).
    """
    n = m.h * m.w
    pot = np.full(n, np.inf)
    unc = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int32)
    hk = np.empty(max(16, 2 * n), dtype=np.float64)
    hv = np.empty(max(16, 2 * n), dtype=np.int32)
    pot[m.start] = 0.0
    unc[m.start] = m.i_initial
    hk[0] = key0
    hv[0] = m.start
    return pot, unc, parent, hk, hv


@njit(cache=True)
def _dijkstra_kernel(cost: NDArray[np.float64], m: StepModel, hg: NDArray[np.float64], order_h: bool, max_labels: int):
    """The search without landmarks and without dilation: one label per cell (Dijkstra / A*).

    ``cost``: flat Γ; ``hg``: the heuristic, used when ``order_h``. Lazy
    deletion: a cell is pushed again when its Π improves and stale entries
    are skipped at pop.
    """
    h, w, goal, k, i_max, n = m.h, m.w, m.goal, m.k, m.i_max, m.h * m.w
    pot, unc, parent, hk, hv = _one_label_search(m, hg[m.start] if order_h else 0.0)
    done = np.zeros(n, dtype=np.uint8)
    dr, dc, dd = neighbours(m.resolution)
    hsize, nl, expanded, status = 1, 1, 0, 1
    while hsize > 0:
        key = hk[0]
        a = heap_pop(hk, hv, hsize)
        hsize -= 1
        if done[a]:
            continue
        pa = pot[a]
        if key > (pa + hg[a] if order_h else pa):
            continue  # superseded
        done[a] = 1
        expanded += 1
        ia = unc[a]
        if a == goal and ia <= m.i_goal_max:
            status = 0
            break
        ra, ca = row_col(a, w)
        for q in range(8):
            b = neighbour_cell(ra, ca, q, dr, dc, h, w)
            if b < 0:
                continue
            if done[b]:
                continue
            g = cost[b]
            if not g < np.inf:
                continue
            d = dd[q]
            pb = pa + d * g
            if pb >= pot[b]:
                continue
            ib = ia + k * d * g
            if ib > i_max:
                continue
            if nl >= max_labels:
                status = 2
                break
            pot[b] = pb
            unc[b] = ib
            parent[b] = a
            hk, hv, hsize = heap_add(hk, hv, hsize, pb + hg[b] if order_h else pb, b)
            nl += 1
        if status == 2:
            break
    cells = _chain(parent, goal, n) if status == 0 else np.empty(0, dtype=np.int64)
    low = np.where(pot < np.inf, unc, np.inf)
    return status, expanded, nl, cells, pot[cells].copy(), unc[cells].copy(), cells, pot, low, low.copy()


@njit(cache=True, nogil=True)
def _cost_to_go(
    cost: NDArray[np.float64],
    h: int,
    w: int,
    resolution: float,
    sources: NDArray[np.int64],
    init: NDArray[np.float64],
    limit: float,
) -> NDArray[np.float64]:
    """Lowest ``init[s] + Σ d·Γ_B`` from every cell to a source s (reverse Dijkstra on the step graph).

    Edge A -> B costs d·Γ_B as in the search; the search stops once the
    popped value exceeds ``limit``, and every cell not settled by then gets
    ``limit`` (a lower bound of its true value). Unreachable cells: ``inf``
    (or ``limit`` when the search was cut).
    """
    n = h * w
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.uint8)
    hk = np.empty(max(16, 4 * n), dtype=np.float64)
    hv = np.empty(max(16, 4 * n), dtype=np.int32)
    hsize = 0
    for j in range(sources.shape[0]):
        s = sources[j]
        v0 = init[j]
        if cost[s] < np.inf and v0 < dist[s]:
            dist[s] = v0
            heap_push(hk, hv, hsize, v0, s)
            hsize += 1
    dr, dc, dd = neighbours(resolution)
    cut = False
    while hsize > 0:
        key = hk[0]
        b = heap_pop(hk, hv, hsize)
        hsize -= 1
        if done[b] or key > dist[b]:
            continue
        if key > limit:
            cut = True
            break
        done[b] = 1
        gb = cost[b]
        rb, cb = row_col(b, w)
        for q in range(8):
            a = neighbour_cell(rb, cb, q, dr, dc, h, w)
            if a < 0 or done[a] or not cost[a] < np.inf:
                continue
            v = key + dd[q] * gb
            if v < dist[a]:
                dist[a] = v
                hk, hv, hsize = heap_add(hk, hv, hsize, v, a)
    if cut:
        for c in range(n):
            if done[c] == 0 and cost[c] < np.inf:
                dist[c] = limit
    return dist
