"""Path planning: the uncertainty-aware wavefront propagation (paper §3.2).

A best-first wavefront grows from the start over the 8-connected grid,
ordered by the potential Π (the integral of the cost along the path). Each
search label carries Π and the position uncertainty I; the step model is in
:mod:`roughnav.uncertainty`. Two modes:

``"paper"``
    One node per cell (paper §3.2.2). Each visibility region reached starts
    a new wavefront that overlaps the previous ones: a label belongs to the
    wavefront of its last localization (identified by the set of landmarks
    seen there; none: the initial dead-reckoning wavefront). An arrival at a
    cell that already has a node replaces it only (a) "after a
    localization", with a lower uncertainty: the cell lies in a visibility
    region, or is the goal, or the arrival belongs to another wavefront than
    the node; or (b) while the node is still waiting in the queue, when the
    arrival is cheaper at no higher uncertainty (the sorted wavefront list
    of §3.2.1; without landmarks this mode is Dijkstra's algorithm). A goal
    arrival with ``I > I_goal_max`` does not stop the propagation. Within
    one wavefront, outside the regions, the first node of a cell stays, so
    a better fix on the same landmarks that arrives later cannot pass: this
    mode can miss paths that ``"exact"`` finds.
``"exact"``
    Pareto labels per cell: a new label is pruned only when a label of the
    same cell has both Π and I no larger (within the relative ``epsilon``);
    labels it dominates are discarded. Γ(P, I) and the update of I are
    monotone in I, so dominance is kept along extensions and the first goal
    label popped with ``I <= I_goal_max`` is the minimum-Π grid path meeting
    both bounds. ``heuristic=True`` orders the queue by Π plus the
    landmark-free cost-to-go of the cell, computed by one reverse Dijkstra
    run on the undilated cost (admissible and consistent: same result, far
    fewer expansions); without landmarks (one label per cell suffices) by Π
    plus the octile distance × the lowest Γ, which costs nothing to set up. Branch and bound (``prune=True``, the default): a
    label whose Π plus that cost-to-go exceeds the Π of a path already
    known to meet both bounds is not created; the first such path comes
    from a cheap ``"paper"``-mode A* run when the queue is ordered by Π.

The search runs in one compiled (numba) kernel: labels live in growable
arrays (Π, I, cell, parent) and the queue is a heap over label
indices. In ``"exact"`` mode the labels of a cell are popped in
non-decreasing Π (Dijkstra order, or A* with a consistent heuristic), so the
cell's settled Pareto set is summarised by the lowest I settled there: a
label is dominated by a settled one iff its I is no lower (the bi-objective
Dijkstra argument), an O(1) test at creation and at pop. Labels still in
the queue are compared with the cell's lowest-Π and lowest-I labels.

References
----------
Paper §3.1.3 (uncertainty), §3.2 (propagation), §3.3 (example).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav.errors import NoPathError
from roughnav.sensing.uncertainty import UncertaintyParams, _drift_nb, _localize_nb, localization_factor

if TYPE_CHECKING:  # pragma: no cover
    from roughnav.terrain.grid import Terrain

__all__ = [
    "NoPathError",
    "Path",
    "PathEvaluation",
    "Portion",
    "Wavefront",
    "evaluate_path",
    "no_path_error",
    "plan_path",
    "plan_wavefront",
    "propagate",
]

Reason = Literal["blocked", "uncertainty", "budget"]

_SQRT2 = math.sqrt(2.0)
_MODES = {"exact": 0, "paper": 1}


# ---------------------------------------------------------------------- results


@dataclass(frozen=True)
class Portion:
    """A maximal run of path cells with the same set of visible landmarks.

    Attributes
    ----------
    start, end : int
        Half-open index range into the path's cells: ``cells[start:end]``.
    landmarks : frozenset of str
        Names of the landmarks the robot localizes on along the run; empty:
        dead reckoning.
    """

    start: int
    end: int
    landmarks: frozenset[str]

    @property
    def dead_reckoning(self) -> bool:
        """True when no landmark is visible along the portion."""
        return not self.landmarks


@dataclass(frozen=True, eq=False)
class Path:
    """A planned path on the grid, from the start cell to the goal cell.

    Attributes
    ----------
    cells : ndarray of int of shape (N, 2)
        ``(row, col)`` of each cell; consecutive cells are 8-neighbours.
    x, y : ndarray of shape (N,)
        World coordinates of the cell centres [m].
    gamma : ndarray of shape (N,)
        Cost Γ(P, I) paid on entering each cell (dilated by the uncertainty
        of the previous cell); ``gamma[0]`` is Γ(start, I_initial) [-].
    potential : ndarray of shape (N,)
        Potential Π [m], 0 at the start.
    uncertainty : ndarray of shape (N,)
        Uncertainty radius I [m] after each cell's localization.
    landmarks : tuple of tuple of str
        Names of the landmarks visible at each cell, in landmark order
        (localized on at every cell but the start, whose uncertainty is
        ``UncertaintyParams.initial``).
    portions : tuple of Portion
        Maximal runs of cells with the same landmark set, in path order.
    total_potential : float
        Π at the goal [m].
    goal_uncertainty : float
        I at the goal [m].
    resolution : float
        Cell size [m].
    """

    cells: NDArray[np.int64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    gamma: NDArray[np.float64]
    potential: NDArray[np.float64]
    uncertainty: NDArray[np.float64]
    landmarks: tuple[tuple[str, ...], ...]
    portions: tuple[Portion, ...]
    total_potential: float
    goal_uncertainty: float
    resolution: float

    def __len__(self) -> int:
        return int(self.cells.shape[0])

    @property
    def length(self) -> float:
        """Path length along the cell centres [m]."""
        return float(np.hypot(np.diff(self.x), np.diff(self.y)).sum())


@dataclass(frozen=True, eq=False)
class Wavefront:
    """What the propagation reached, and the path when it found one.

    Attributes
    ----------
    potential : ndarray of shape (H, W)
        Π [m] of the cell's lowest-potential label (on path cells: of the
        label the path uses); ``inf`` where not reached.
    uncertainty : ndarray of shape (H, W)
        I [m] of that same label; NaN where not reached.
    min_uncertainty : ndarray of shape (H, W)
        Lowest I [m] of any label created at the cell; NaN where not reached.
    reached : ndarray of bool of shape (H, W)
        Cells where at least one label was created.
    expanded : int
        Labels expanded (popped and not discarded).
    labels : int
        Labels created.
    path : Path or None
        The solution, when found.
    reason : {None, "blocked", "uncertainty", "budget"}
        Why no path was found: ``"blocked"``: the goal is not connected to the
        start through finite-cost cells at all; ``"uncertainty"``: it is, but
        no route meets ``I_max`` and ``I_goal_max``; ``"budget"``: the label
        budget ran out first.
    best_goal_uncertainty : float
        Lowest I [m] of any label created at the goal (``inf`` when none,
        i.e. the wavefront never reached it within ``I_max``).
    mode : str
        ``"exact"`` or ``"paper"``.
    """

    potential: NDArray[np.float64]
    uncertainty: NDArray[np.float64]
    min_uncertainty: NDArray[np.float64]
    reached: NDArray[np.bool_]
    expanded: int
    labels: int
    path: Path | None
    reason: Reason | None
    best_goal_uncertainty: float
    mode: str


@dataclass(frozen=True, eq=False)
class PathEvaluation:
    """Γ, Π and I re-derived along a cell sequence (see :func:`evaluate_path`).

    Attributes
    ----------
    gamma, potential, uncertainty : ndarray of shape (N,)
        As in :class:`Path`.
    valid : bool
        Consecutive cells are 8-neighbours, every Γ is finite and every I is
        within ``I_max``.
    """

    gamma: NDArray[np.float64]
    potential: NDArray[np.float64]
    uncertainty: NDArray[np.float64]
    valid: bool


# ---------------------------------------------------------------------- compiled kernel


@njit(cache=True, inline="always")
def _layer(radii: NDArray[np.float64], unc: float) -> int:
    """Index of the smallest dilation radius >= ``unc``; -1 beyond the last."""
    r = radii.shape[0]
    kk = 0
    while kk < r and radii[kk] < unc:
        kk += 1
    return kk if kk < r else -1


@njit(cache=True)
def _grow_f8(a: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    b = np.empty(n, dtype=np.float64)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def _grow_f8x2(a: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    b = np.empty((n, 2), dtype=np.float64)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def _grow_i4(a: NDArray[np.int32], n: int) -> NDArray[np.int32]:
    b = np.empty(n, dtype=np.int32)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def _grow_u1(a: NDArray[np.uint8], n: int) -> NDArray[np.uint8]:
    b = np.empty(n, dtype=np.uint8)
    b[: a.shape[0]] = a
    return b


@njit(cache=True, inline="always")
def _heap_push(hk: NDArray[np.float64], hv: NDArray[np.int32], size: int, key: float, val: int) -> None:
    # sift up from the new leaf (the caller made room for it)
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        hv[i] = hv[p]
        i = p
    hk[i] = key
    hv[i] = val


@njit(cache=True, inline="always")
def _heap_pop(hk: NDArray[np.float64], hv: NDArray[np.int32], size: int) -> int:
    # remove the root; ``size`` is the size before the pop
    top = hv[0]
    size -= 1
    key = hk[size]
    val = hv[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and hk[c + 1] < hk[c]:
            c += 1
        if hk[c] >= key:
            break
        hk[i] = hk[c]
        hv[i] = hv[c]
        i = c
    hk[i] = key
    hv[i] = val
    return top


@njit(cache=True, nogil=True)
def _propagate_kernel(
    stack: NDArray[np.float64],
    radii: NDArray[np.float64],
    fac: NDArray[np.float64],
    region: NDArray[np.int32],
    h: int,
    w: int,
    resolution: float,
    start: int,
    goal: int,
    k: float,
    i_initial: float,
    i_max: float,
    i_goal_max: float,
    i_floor: float,
    eps: float,
    mode: int,
    hg: NDArray[np.float64],
    hvia: NDArray[np.float64],
    order_h: bool,
    prune: bool,
    ub0: float,
    max_labels: int,
):
    n = h * w
    cap = max(1024, n + n // 2)
    lab_f = np.empty((cap, 2), dtype=np.float64)  # (Π, I) side by side: one cache line per label
    lab_cell = np.empty(cap, dtype=np.int32)
    lab_parent = np.empty(cap, dtype=np.int32)
    lab_alive = np.empty(cap if mode == 1 else 1, dtype=np.uint8)
    lab_wave = np.empty(cap if mode == 1 else 1, dtype=np.int32)  # paper: landmark set of the last fix
    hcap = cap
    hk = np.empty(hcap, dtype=np.float64)
    hv = np.empty(hcap, dtype=np.int32)
    head = np.full(n if mode == 1 else 1, -1, dtype=np.int32)  # paper: the cell's node
    # per cell, the lowest-Π label created there (Π, its I) and the lowest-I one (I, its Π)
    # interleaved so that one cache line serves all the tests at a cell:
    # [lowest I settled (exact), lowest Π created, its I, lowest I created, its Π]
    cs = np.full((n, 5), np.inf)

    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    dd = np.empty(8)
    off = np.empty(8, dtype=np.int64)
    for q in range(8):
        off[q] = dr[q] * w + dc[q]
        dd[q] = resolution * (1.4142135623730951 if dr[q] != 0 and dc[q] != 0 else 1.0)
    ub = ub0  # incumbent: lowest Π of a goal label created within I_goal_max

    # 1) the start label
    lab_f[0, 0] = 0.0
    lab_f[0, 1] = i_initial
    lab_cell[0] = start
    lab_parent[0] = -1
    lab_alive[0] = 1
    lab_wave[0] = 0
    if mode == 1:
        head[start] = 0
    cs[start, 1] = 0.0
    cs[start, 2] = i_initial
    cs[start, 3] = i_initial
    cs[start, 4] = 0.0
    nl = 1
    hk[0] = hg[start] if order_h else 0.0
    hv[0] = 0
    hsize = 1
    expanded = 0
    found = -1
    status = 1  # 0 found, 1 exhausted, 2 budget

    while hsize > 0:
        # 2) pop the best label; skip discarded ones
        a = _heap_pop(hk, hv, hsize)
        hsize -= 1
        if mode == 1 and lab_alive[a] == 0:
            continue
        ca = lab_cell[a]
        pa = lab_f[a, 0]
        ia = lab_f[a, 1]
        if mode == 0:
            si = cs[ca, 0]
            if si <= ia + eps * ia:
                continue  # dominated by a label settled at this cell
            cs[ca, 0] = ia
        else:
            lab_alive[a] = 2  # expanded
        expanded += 1
        if ca == goal and ia <= i_goal_max:
            found = a
            status = 0
            break
        kk = _layer(radii, ia)
        if kk < 0:
            continue
        base = kk * n
        ra = ca // w
        cca = ca - ra * w
        interior = ra > 0 and ra < h - 1 and cca > 0 and cca < w - 1
        # 3) expand to the 8 neighbours
        for q in range(8):
            rb = ra + dr[q]
            cb = cca + dc[q]
            if not interior and (rb < 0 or rb >= h or cb < 0 or cb >= w):
                continue
            b = ca + off[q]
            fb = fac[b]
            loc = fb <= 1.0
            # without a fix I only grows: a cell settled at no more than I_A is out of reach
            if mode == 0 and not loc and cs[b, 0] <= ia + eps * ia:
                continue
            g = stack[base + b]
            if not g < np.inf:
                continue
            d = dd[q]
            ib = _localize_nb(_drift_nb(ia, d, g, k), fb, loc, i_floor)
            if ib > i_max:
                continue
            pb = pa + d * g
            # branch and bound (see _cost_bound): no better than a path already known
            if prune:
                hb = hg[b]
                if ib + k * hb > i_goal_max:
                    hb = hvia[b]  # must localize again before the goal
                if pb + hb > ub + eps * ub:
                    continue
            # 4) dominance against the labels already at b: labels pop in
            # non-decreasing Π at a cell (consistent ordering), so a settled label
            # dominates the new one iff its I is no larger; the lowest-Π and the
            # lowest-I labels created at b are checked as well
            if mode == 0:
                si = cs[b, 0]
                if si <= ib + eps * ib:
                    continue
                if cs[b, 1] <= pb + eps * pb and cs[b, 2] <= ib + eps * ib:
                    continue
                if cs[b, 4] <= pb + eps * pb and cs[b, 3] <= ib + eps * ib:
                    continue
            else:
                wave = region[b] if loc else lab_wave[a]
                cur = head[b]
                if cur >= 0:
                    ic = lab_f[cur, 1]
                    lower_i = ib < ic - eps * ic and (loc or b == goal or wave != lab_wave[cur])
                    cheaper = lab_alive[cur] == 1 and ib <= ic and pb < lab_f[cur, 0] - eps * lab_f[cur, 0]
                    if not (lower_i or cheaper):
                        continue
                    lab_alive[cur] = 0
            # 5) create the label
            if nl >= max_labels:
                status = 2
                break
            if nl == cap:
                cap2 = cap * 2
                lab_f = _grow_f8x2(lab_f, cap2)
                lab_cell = _grow_i4(lab_cell, cap2)
                lab_parent = _grow_i4(lab_parent, cap2)
                if mode == 1:
                    lab_alive = _grow_u1(lab_alive, cap2)
                    lab_wave = _grow_i4(lab_wave, cap2)
                cap = cap2
            lab_f[nl, 0] = pb
            lab_f[nl, 1] = ib
            lab_cell[nl] = b
            lab_parent[nl] = a
            if mode == 1:
                lab_alive[nl] = 1
                lab_wave[nl] = wave
                head[b] = nl
            if pb < cs[b, 1]:
                cs[b, 1] = pb
                cs[b, 2] = ib
            if ib < cs[b, 3]:
                cs[b, 3] = ib
                cs[b, 4] = pb
            if b == goal and ib <= i_goal_max and pb < ub:
                ub = pb
            key = pb + hg[b] if order_h else pb
            if hsize == hcap:
                hcap2 = hcap * 2
                hk = _grow_f8(hk, hcap2)
                hv = _grow_i4(hv, hcap2)
                hcap = hcap2
            _heap_push(hk, hv, hsize, key, nl)
            hsize += 1
            nl += 1
        if status == 2:
            break

    # 6) chain the solution back to the start
    if found >= 0:
        m = 0
        l = found
        while l >= 0:
            m += 1
            l = lab_parent[l]
        chain = np.empty(m, dtype=np.int64)
        l = found
        for j in range(m - 1, -1, -1):
            chain[j] = l
            l = lab_parent[l]
    else:
        chain = np.empty(0, dtype=np.int64)
    return (
        status,
        expanded,
        nl,
        chain,
        lab_f[chain, 0].copy(),
        lab_f[chain, 1].copy(),
        lab_cell[chain].astype(np.int64),
        cs[:, 1].copy(),
        cs[:, 2].copy(),
        cs[:, 3].copy(),
    )


@njit(cache=True)
def _dijkstra_kernel(cost, h, w, resolution, start, goal, k, i_initial, i_max, i_goal_max, hg, order_h, max_labels):
    """The search without landmarks and without dilation: one label per cell (Dijkstra / A*).

    I = I_0 + k·Π along every path there, so the lowest-Π label of a cell
    also has the lowest I and dominates every other: the Pareto search
    reduces to Dijkstra's algorithm (lazy deletion, one array per
    quantity). Same outputs as :func:`_propagate_kernel`.
    """
    n = h * w
    pot = np.full(n, np.inf)
    unc = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int32)
    done = np.zeros(n, dtype=np.uint8)
    hk = np.empty(max(16, 2 * n), dtype=np.float64)
    hv = np.empty(max(16, 2 * n), dtype=np.int32)
    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    dd = np.empty(8)
    for q in range(8):
        dd[q] = resolution * (1.4142135623730951 if dr[q] != 0 and dc[q] != 0 else 1.0)
    pot[start] = 0.0
    unc[start] = i_initial
    hk[0] = hg[start] if order_h else 0.0
    hv[0] = start
    hsize = 1
    nl = 1
    expanded = 0
    status = 1
    while hsize > 0:
        key = hk[0]
        a = _heap_pop(hk, hv, hsize)
        hsize -= 1
        if done[a]:
            continue
        pa = pot[a]
        if key > (pa + hg[a] if order_h else pa):
            continue  # superseded
        done[a] = 1
        expanded += 1
        ia = unc[a]
        if a == goal and ia <= i_goal_max:
            status = 0
            break
        ra = a // w
        ca = a - ra * w
        for q in range(8):
            rb = ra + dr[q]
            cb = ca + dc[q]
            if rb < 0 or rb >= h or cb < 0 or cb >= w:
                continue
            b = rb * w + cb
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
            if hsize == hk.shape[0]:
                hk = _grow_f8(hk, 2 * hsize)
                hv = _grow_i4(hv, 2 * hsize)
            _heap_push(hk, hv, hsize, pb + hg[b] if order_h else pb, b)
            hsize += 1
            nl += 1
        if status == 2:
            break
    if status == 0:
        m = 0
        c = goal
        while c >= 0:
            m += 1
            c = parent[c]
        cells = np.empty(m, dtype=np.int64)
        c = goal
        for j in range(m - 1, -1, -1):
            cells[j] = c
            c = parent[c]
    else:
        cells = np.empty(0, dtype=np.int64)
    low = np.where(pot < np.inf, unc, np.inf)
    return status, expanded, nl, cells, pot[cells].copy(), unc[cells].copy(), cells, pot, low, low.copy()


@njit(cache=True, nogil=True)
def _min_uncertainty_kernel(stack, radii, fac, h, w, resolution, start, goal, k, i_initial, i_max, i_floor):
    """Lowest reachable I per cell within I_max (label-correcting, queue ordered by I).

    The step's I_B is a non-decreasing function of I_A (drift with Γ(B, I)
    monotone in I, then ``max(floor, F·I')``), so the lowest I of a cell is
    the least fixed point of the step relations: a cell is queued again
    whenever its I improves (localization can lower I, so a cell may be
    settled more than once). Also returns Π of each cell's lowest-I arrival,
    the parents, pops and pushes.
    """
    n = h * w
    unc = np.full(n, np.inf)
    pot = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int32)
    hk = np.empty(max(16, 2 * n), dtype=np.float64)
    hv = np.empty(max(16, 2 * n), dtype=np.int32)
    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    dd = np.empty(8)
    for q in range(8):
        dd[q] = resolution * (1.4142135623730951 if dr[q] != 0 and dc[q] != 0 else 1.0)
    unc[start] = i_initial
    pot[start] = 0.0
    hk[0] = i_initial
    hv[0] = start
    hsize = 1
    pops = 0
    pushes = 1
    while hsize > 0:
        key = hk[0]
        a = _heap_pop(hk, hv, hsize)
        hsize -= 1
        if key > unc[a]:
            continue
        pops += 1
        kk = _layer(radii, key)
        if kk < 0:
            continue
        base = kk * n
        ra = a // w
        ca = a - ra * w
        pa = pot[a]
        for q in range(8):
            rb = ra + dr[q]
            cb = ca + dc[q]
            if rb < 0 or rb >= h or cb < 0 or cb >= w:
                continue
            b = rb * w + cb
            g = stack[base + b]
            if not g < np.inf:
                continue
            d = dd[q]
            fb = fac[b]
            ib = _localize_nb(_drift_nb(key, d, g, k), fb, fb <= 1.0, i_floor)
            if ib > i_max or ib >= unc[b]:
                continue
            unc[b] = ib
            pot[b] = pa + d * g
            parent[b] = a
            if hsize == hk.shape[0]:
                hk = _grow_f8(hk, 2 * hsize)
                hv = _grow_i4(hv, 2 * hsize)
            _heap_push(hk, hv, hsize, ib, b)
            hsize += 1
            pushes += 1
    # the goal's chain, re-evaluated forward (parents may have improved after a child was set)
    m = 0
    c = goal
    while c >= 0 and m <= n:
        m += 1
        c = parent[c]
    ok = unc[goal] < np.inf and m <= n
    chain = np.empty(m if ok else 0, dtype=np.int64)
    if ok:
        c = goal
        for j in range(m - 1, -1, -1):
            chain[j] = c
            c = parent[c]
    return unc, pot, chain, pops, pushes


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
            _heap_push(hk, hv, hsize, v0, s)
            hsize += 1
    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    dd = np.empty(8)
    for q in range(8):
        dd[q] = resolution * (1.4142135623730951 if dr[q] != 0 and dc[q] != 0 else 1.0)
    cut = False
    while hsize > 0:
        key = hk[0]
        b = _heap_pop(hk, hv, hsize)
        hsize -= 1
        if done[b] or key > dist[b]:
            continue
        if key > limit:
            cut = True
            break
        done[b] = 1
        gb = cost[b]
        rb = b // w
        cb = b - rb * w
        for q in range(8):
            ra = rb + dr[q]
            ca = cb + dc[q]
            if ra < 0 or ra >= h or ca < 0 or ca >= w:
                continue
            a = ra * w + ca
            if done[a] or not cost[a] < np.inf:
                continue
            v = key + dd[q] * gb
            if v < dist[a]:
                dist[a] = v
                if hsize == hk.shape[0]:
                    hk = _grow_f8(hk, 2 * hsize)
                    hv = _grow_i4(hv, 2 * hsize)
                _heap_push(hk, hv, hsize, v, a)
                hsize += 1
    if cut:
        for c in range(n):
            if done[c] == 0 and cost[c] < np.inf:
                dist[c] = limit
    return dist


@njit(cache=True)
def _path_gamma(
    stack: NDArray[np.float64],
    radii: NDArray[np.float64],
    n: int,
    cells: NDArray[np.int64],
    unc: NDArray[np.float64],
    i_initial: float,
) -> NDArray[np.float64]:
    """Γ paid on entering each path cell: Γ(cell_j, I_{j-1})."""
    m = cells.shape[0]
    out = np.empty(m)
    for j in range(m):
        prev = i_initial if j == 0 else unc[j - 1]
        kk = _layer(radii, prev)
        out[j] = np.inf if kk < 0 else stack[kk * n + cells[j]]
    return out


@njit(cache=True)
def _evaluate_kernel(stack, radii, n, w, cells, resolution, factor, localized, k, i_initial, i_floor):
    """The step model applied along a given cell sequence (no search)."""
    m = cells.shape[0]
    gam = np.empty(m)
    pot = np.empty(m)
    unc = np.empty(m)
    kk = _layer(radii, i_initial)
    gam[0] = np.inf if kk < 0 else stack[kk * n + cells[0]]
    pot[0] = 0.0
    unc[0] = i_initial
    neighbours = True
    for j in range(1, m):
        a = cells[j - 1]
        b = cells[j]
        dr = abs(b // w - a // w)
        dc = abs(b % w - a % w)
        if max(dr, dc) != 1:
            neighbours = False
        d = resolution * (1.4142135623730951 if (dr == 1 and dc == 1) else 1.0)
        kk = _layer(radii, unc[j - 1])
        g = np.inf if kk < 0 else stack[kk * n + b]
        gam[j] = g
        pot[j] = pot[j - 1] + d * g
        unc[j] = _localize_nb(_drift_nb(unc[j - 1], d, g, k), factor[b], localized[b] != 0, i_floor)
    return gam, pot, unc, neighbours


# ---------------------------------------------------------------------- helpers


def _dilation(
    cost: NDArray[np.float64], resolution: float, uncertainty: UncertaintyParams, dilated: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(radii, flattened stack) of Γ(P, I); one layer of radius inf without dilation."""
    if not uncertainty.dilate_cost:
        return np.array([np.inf]), np.ascontiguousarray(cost, dtype=np.float64).reshape(-1)
    if dilated is None:
        from roughnav.cost.costmap import dilate_cost  # the dilated cost is the cost map's business

        if not math.isfinite(uncertainty.max):
            raise ValueError("a dilated cost needs a finite UncertaintyParams.max (or dilate_cost=False)")
        dilated = dilate_cost(cost, resolution, uncertainty.max)
    radii = np.ascontiguousarray(dilated.radii, dtype=np.float64)
    stack = np.ascontiguousarray(dilated.stack, dtype=np.float64)
    if stack.ndim != 3 or stack.shape[1:] != cost.shape or stack.shape[0] != radii.shape[0]:
        raise ValueError(
            f"dilated cost stack of shape {stack.shape} and radii {radii.shape} do not match the cost {cost.shape}"
        )
    return radii, stack.reshape(-1)


def _octile_bound(
    cost: NDArray[np.float64], shape: tuple[int, int], res: float, goal: tuple[int, int]
) -> NDArray[np.float64]:
    """Octile distance to the goal × the lowest finite Γ × resolution, per cell (admissible, consistent)."""
    finite = cost[np.isfinite(cost)]
    scale = float(finite.min()) * res if finite.size else 0.0
    dr = np.abs(np.arange(shape[0], dtype=np.float64) - goal[0])[:, None]
    dc = np.abs(np.arange(shape[1], dtype=np.float64) - goal[1])[None, :]
    return (scale * (np.maximum(dr, dc) + (math.sqrt(2.0) - 1.0) * np.minimum(dr, dc))).reshape(-1)


def _cost_bound(
    radii: NDArray[np.float64],
    stack: NDArray[np.float64],
    shape: tuple[int, int],
    res: float,
    goal: int,
    fac: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lower bounds of the potential still to pay to the goal: ``hg`` (any path) and ``hv`` (via a region).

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

    Scaled by ``1 − 1e-9`` so that rounding never makes it exceed the
    potential summed forward along a path.
    """
    lb = _bound_layer(radii, stack, shape)
    hg = _cost_to_go(lb, shape[0], shape[1], res, np.array([goal], dtype=np.int64), np.zeros(1), np.inf)
    if fac is None:
        return hg * (1.0 - 1e-9), np.zeros(1)
    return hg * (1.0 - 1e-9), _via_bound(lb, shape, res, fac, hg)


def _bound_layer(radii: NDArray[np.float64], stack: NDArray[np.float64], shape: tuple[int, int]) -> NDArray[np.float64]:
    """The lowest layer of Γ(P, I) per cell, flat (dilation never lowers Γ)."""
    n = shape[0] * shape[1]
    return stack.reshape(radii.shape[0], n).min(axis=0) if radii.shape[0] > 1 else stack


def _via_bound(
    lb: NDArray[np.float64], shape: tuple[int, int], res: float, fac: NDArray[np.float64], hg: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``hv`` of :func:`_cost_bound` from the unscaled ``hg`` (scaled by ``1 − 1e-9`` as well)."""
    near = np.isfinite(lb) & _near_region(fac <= 1.0, shape)
    src = np.flatnonzero(near).astype(np.int64)
    return _cost_to_go(lb, shape[0], shape[1], res, src, hg[src], np.inf) * (1.0 - 1e-9)


def _near_region(loc: NDArray[np.bool_], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """Cells within one step of a cell where a landmark is visible (those cells included), flat."""
    from scipy import ndimage

    return ndimage.binary_dilation(loc.reshape(shape), structure=np.ones((3, 3), dtype=bool)).reshape(-1)


def _factor_maps(
    distances: ArrayLike | None, d_max: float | None, shape: tuple[int, int]
) -> tuple[NDArray[np.float64], NDArray[np.uint8], NDArray[np.float64] | None]:
    if distances is None:
        f, loc = localization_factor(None, 1.0, shape)
        return f.reshape(-1), loc.reshape(-1).astype(np.uint8), None
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim == 2:
        d = d[None]
    if d.ndim != 3 or d.shape[1:] != shape:
        raise ValueError(f"distances must have shape (n_landmarks, {shape[0]}, {shape[1]}), got {d.shape}")
    if d.shape[0] > 0 and d_max is None:
        raise ValueError("d_max (the landmark detection range [m]) is required with distances")
    f, loc = localization_factor(d, 1.0 if d_max is None else float(d_max), shape)
    return f.reshape(-1), loc.reshape(-1).astype(np.uint8), d


def _region_ids(d: NDArray[np.float64] | None, shape: tuple[int, int]) -> NDArray[np.int32]:
    """Per cell, a number for the set of landmarks visible there (0: none)."""
    n = shape[0] * shape[1]
    if d is None or d.shape[0] == 0:
        return np.zeros(n, dtype=np.int32)
    if d.shape[0] <= 30:
        # the bit set itself (bit i: landmark i visible); only equality and 0 matter
        ids = np.zeros(n, dtype=np.int32)
        for i in range(d.shape[0]):  # loop over landmarks, whole-array per landmark
            ids |= np.isfinite(d[i].reshape(-1)).astype(np.int32) << i
        return ids
    packed = np.packbits(np.isfinite(d.reshape(d.shape[0], -1)), axis=0)  # (ceil(n/8), cells)
    _, ids = np.unique(packed.T, axis=0, return_inverse=True)
    ids = np.asarray(ids, dtype=np.int32).reshape(-1)
    none = ids[np.flatnonzero(~packed.any(axis=0))[:1]]
    if none.size:  # renumber so that 0 means "no landmark"
        ids = np.where(ids == none[0], -1, ids) + 1
    else:
        ids = ids + 1
    return ids.astype(np.int32)


def _connected(cost: NDArray[np.float64], start: tuple[int, int], goal: tuple[int, int]) -> bool:
    """Whether start and goal are 8-connected through finite-cost cells."""
    from scipy import ndimage

    lab, _ = ndimage.label(np.isfinite(cost), structure=np.ones((3, 3), dtype=bool))
    return bool(lab[start] != 0 and lab[start] == lab[goal])


def _landmark_sets(
    d: NDArray[np.float64] | None, flat_cells: NDArray[np.int64], names: Sequence[str]
) -> tuple[tuple[tuple[str, ...], ...], tuple[Portion, ...]]:
    """Landmarks visible at each path cell and the maximal runs of equal sets."""
    m = flat_cells.shape[0]
    if d is None or d.shape[0] == 0:
        return ((),) * m, (Portion(0, m, frozenset()),)
    vis = np.isfinite(d.reshape(d.shape[0], -1)[:, flat_cells]).T  # (m, n_landmarks)
    uniq, inv = np.unique(vis, axis=0, return_inverse=True)
    inv = np.asarray(inv).reshape(-1)
    sets = [tuple(name for name, v in zip(names, row) if v) for row in uniq]  # one per distinct set
    table = np.empty(len(sets), dtype=object)
    table[:] = sets
    per_cell = tuple(table[inv])
    change = np.flatnonzero(np.diff(inv)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [m]))
    portions = tuple(Portion(int(s), int(e), frozenset(sets[inv[s]])) for s, e in zip(starts, ends))
    return per_cell, portions


def _as_cell(p: Sequence[int], shape: tuple[int, int], what: str) -> tuple[int, int]:
    if len(p) != 2:
        raise ValueError(f"{what} must be a (row, col) pair, got {p!r}")
    r, c = int(p[0]), int(p[1])
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise ValueError(f"{what} cell {(r, c)} is outside the {shape[0]}x{shape[1]} grid")
    return r, c


# ---------------------------------------------------------------------- public API


def propagate(
    cost: ArrayLike,
    resolution: float,
    start: Sequence[int],
    goal: Sequence[int],
    *,
    distances: ArrayLike | None = None,
    d_max: float | None = None,
    uncertainty: UncertaintyParams = UncertaintyParams(),
    mode: str = "exact",
    heuristic: bool = False,
    max_labels: int | None = None,
    dilated: Any = None,
    origin: tuple[float, float] = (0.0, 0.0),
    landmark_names: Sequence[str] | None = None,
    prune: bool = True,
) -> Wavefront:
    """Uncertainty-aware wavefront propagation on a cost grid.

    Parameters
    ----------
    cost : array_like of shape (H, W)
        Cost Γ per cell (>= 1 where traversable, ``inf`` forbidden).
    resolution : float
        Cell size [m].
    start, goal : (row, col)
        Start and goal cells.
    distances : array_like of shape (n, H, W), optional
        Sensor–landmark distance [m] of each landmark at each cell, NaN where
        that landmark is not visible.
    d_max : float, optional
        Landmark detection range D_max [m] used in the localization factor;
        required with ``distances``.
    uncertainty : UncertaintyParams
        Drift, bounds and dilation.
    mode : {"exact", "paper"}
        Pareto labels per cell (optimal) or the paper's one node per cell.
    heuristic : bool
        Order the queue by Π + a lower bound of the cost to go (A*): with
        landmarks the landmark-free cost-to-go of the cell (one reverse
        Dijkstra run), without them the octile distance × the lowest Γ.
    max_labels : int, optional
        Budget on the number of labels created; when exceeded the search
        stops with ``reason="budget"``.
    dilated : object, optional
        A prebuilt dilated cost (``radii`` (R,) ascending [m] and ``stack``
        (R, H, W), as returned by :func:`roughnav.costmap.dilate_cost`) for
        ``cost``; built from ``cost`` when omitted and
        ``uncertainty.dilate_cost`` is True. ``Γ(P, I)`` is the layer of the
        smallest radius >= I (I beyond the last radius: forbidden).
    origin : (x, y)
        World position of cell (0, 0) [m], for the path's x and y.
    landmark_names : sequence of str, optional
        Names of the landmarks of ``distances`` (default ``"L0"``, ``"L1"``...).
    prune : bool
        ``"exact"`` mode with ``k > 0`` and a finite ``I_goal_max``: branch and
        bound. A label whose Π plus the landmark-free cost-to-go of its cell
        exceeds the Π of a path already known to meet both bounds is not
        created (same optimum, far fewer labels). The first such path comes
        from a ``"paper"``-mode A* run (cheap), later ones from goal labels.
        Before it, a search for the lowest I reachable per cell decides
        feasibility: when no arrival at the goal is within ``I_goal_max``
        the propagation stops there, and the Wavefront's maps are those of
        that search (``potential`` and ``uncertainty``: of each cell's
        lowest-I arrival; ``reached``, ``min_uncertainty`` and
        ``best_goal_uncertainty`` as for the full search); otherwise the
        path of the goal's lowest-I arrival is a first incumbent.
        These fixed passes run two at a time on two threads (the lowest-I
        search beside the reverse Dijkstra run for the cost-to-go, then the
        second reverse run beside the incumbent); the result does not depend
        on their timing.

    Returns
    -------
    Wavefront
        With ``path`` set when the goal was reached within the bounds.

    Raises
    ------
    ValueError
        On bad shapes, a start or goal outside the grid or on a forbidden cell,
        or an unknown mode.

    References
    ----------
    Paper §3.2 (propagation), §3.2.2 (localization on landmarks).

    Examples
    --------
    >>> import numpy as np
    >>> wf = propagate(np.ones((5, 5)), 1.0, (0, 0), (4, 4),
    ...                uncertainty=UncertaintyParams(k=0.0, max=1.0, goal_max=1.0, dilate_cost=False))
    >>> round(wf.path.total_potential, 6), len(wf.path)
    (5.656854, 5)
    """
    c = np.ascontiguousarray(cost, dtype=np.float64)
    if c.ndim != 2:
        raise ValueError(f"cost must be a 2-D array, got shape {c.shape}")
    res = float(resolution)
    if not (math.isfinite(res) and res > 0):
        raise ValueError(f"resolution must be a positive number of metres, got {resolution!r}")
    if mode not in _MODES:
        raise ValueError(f"mode must be one of {sorted(_MODES)}, got {mode!r}")
    if np.any(np.isnan(c)) or np.any(c[np.isfinite(c)] < 0):
        raise ValueError("cost must be >= 0 where finite and never NaN (use inf for forbidden cells)")
    shape = (int(c.shape[0]), int(c.shape[1]))
    s = _as_cell(start, shape, "start")
    g = _as_cell(goal, shape, "goal")
    if not np.isfinite(c[s]):
        raise ValueError(f"start cell {s} is on a forbidden (infinite-cost) cell")
    if not np.isfinite(c[g]):
        raise ValueError(f"goal cell {g} is on a forbidden (infinite-cost) cell")
    radii, stack = _dilation(c, res, uncertainty, dilated)
    factor, localized, d = _factor_maps(distances, d_max, shape)
    region = _region_ids(d, shape) if mode == "paper" or (prune and mode == "exact") else np.zeros(1, dtype=np.int32)
    n_lm = 0 if d is None else d.shape[0]
    names = tuple(landmark_names) if landmark_names is not None else tuple(f"L{i}" for i in range(n_lm))
    if len(names) != n_lm:
        raise ValueError(f"{len(names)} landmark names for {n_lm} distance layers")
    u = uncertainty
    fac = np.where(localized != 0, factor, 2.0)  # > 1: no landmark visible
    # branch and bound pays only when the bounds can change the answer
    pruning = bool(prune) and mode == "exact" and u.k > 0.0 and math.isfinite(u.goal_max)
    gidx = g[0] * shape[1] + g[1]
    n_cells = shape[0] * shape[1]
    if n_lm == 0:
        # no landmark: I grows with Π alone and one label per cell is the answer; the octile
        # distance × the lowest Γ is a cheap consistent heuristic and nothing needs bounding
        pruning = False
        hg = _octile_bound(c, shape, res, g) if heuristic else np.zeros(1)
        hv = np.zeros(1)
    elif not pruning:
        hg, hv = _cost_bound(radii, stack, shape, res, gidx, None) if heuristic else (np.zeros(1), np.zeros(1))
    budget = np.iinfo(np.int32).max - 1 if max_labels is None else int(max_labels)
    if budget < 1:
        raise ValueError(f"max_labels must be >= 1, got {max_labels}")
    ub0 = np.inf
    if pruning:
        # the fixed passes of the branch and bound (see _cost_bound), two at a time on two
        # threads (the kernels release the GIL; each result is independent of the timing):
        # the lowest-I search beside the reverse Dijkstra run for hg, then the one for hv
        # beside the paper-mode incumbent, which needs hg only
        lb = _bound_layer(radii, stack, shape)
        with ThreadPoolExecutor(max_workers=1) as pool:
            # feasibility first: the lowest I reachable at the goal decides whether any path meets
            # the bounds, and the path of that arrival (when within I_goal_max) is an incumbent
            mi_job = pool.submit(
                _min_uncertainty_kernel,
                stack,
                radii,
                fac,
                shape[0],
                shape[1],
                res,
                s[0] * shape[1] + s[1],
                gidx,
                u.k,
                u.initial,
                u.max,
                u.floor,
            )
            hg_raw = _cost_to_go(lb, shape[0], shape[1], res, np.array([gidx], dtype=np.int64), np.zeros(1), np.inf)
            mi_unc, mi_pot, mi_chain, mi_pops, mi_pushes = mi_job.result()
            if not mi_unc[gidx] <= u.goal_max:
                return _infeasible(c, s, g, shape, mi_unc, mi_pot, int(mi_pops), int(mi_pushes), mode)
            hv_job = pool.submit(_via_bound, lb, shape, res, fac, hg_raw)
            hg = hg_raw * (1.0 - 1e-9)
            # an incumbent for the branch and bound: the paper mode's A* run is cheap and any
            # path it finds meets both bounds, so its Π bounds the optimum from above
            inc = _propagate_kernel(
                stack,
                radii,
                fac,
                region,
                shape[0],
                shape[1],
                res,
                s[0] * shape[1] + s[1],
                gidx,
                u.k,
                u.initial,
                u.max,
                u.goal_max,
                u.floor,
                u.epsilon,
                _MODES["paper"],
                hg,
                np.zeros(1),
                True,
                False,
                np.inf,
                min(budget, n_cells),
            )
            hv = hv_job.result()
        if mi_chain.size:
            ev = _evaluate_kernel(
                stack,
                radii,
                n_cells,
                shape[1],
                mi_chain,
                res,
                fac,
                (fac <= 1.0).astype(np.uint8),
                u.k,
                u.initial,
                u.floor,
            )
            if ev[3] and np.all(ev[2] <= u.max) and ev[2][-1] <= u.goal_max and np.isfinite(ev[1][-1]):
                ub0 = float(ev[1][-1])
        if inc[0] == 0:
            ub0 = min(ub0, float(inc[4][-1]))
    args = (
        stack,
        radii,
        fac,
        region,
        shape[0],
        shape[1],
        res,
        s[0] * shape[1] + s[1],
        gidx,
        u.k,
        u.initial,
        u.max,
        u.goal_max,
        u.floor,
        u.epsilon,
        _MODES[mode],
        hg,
        hv,
        bool(heuristic),
    )
    # without a path meeting both bounds there is no incumbent and nothing is pruned: the maps
    # and the best goal uncertainty of a failure describe everything reachable within I_max
    if n_lm == 0 and radii.shape[0] == 1:
        out = _dijkstra_kernel(
            stack,
            shape[0],
            shape[1],
            res,
            s[0] * shape[1] + s[1],
            gidx,
            u.k,
            u.initial,
            u.max,
            u.goal_max,
            hg if heuristic else np.zeros(1),
            bool(heuristic),
            budget,
        )
    else:
        out = _propagate_kernel(*args, pruning, ub0, budget)
    status, expanded, nl, chain, ch_pi, ch_i, ch_cell, pot, low_i, min_i = out
    unc = np.where(np.isfinite(pot), low_i, np.nan)
    best_goal = float(min_i[g[0] * shape[1] + g[1]])
    path = None
    reason: Reason | None = None
    if status == 0:
        gam = _path_gamma(stack, radii, shape[0] * shape[1], ch_cell, ch_i, u.initial)
        pot[ch_cell] = ch_pi
        unc[ch_cell] = ch_i
        path = _make_path(ch_cell, gam, ch_pi, ch_i, shape, res, origin, d, names)
    elif status == 2:
        reason = "budget"
    else:
        reason = "uncertainty" if _connected(c, s, g) else "blocked"
    reached = np.isfinite(pot)
    min_i = np.where(np.isfinite(min_i), min_i, np.nan)
    return Wavefront(
        potential=pot.reshape(shape),
        uncertainty=unc.reshape(shape),
        min_uncertainty=min_i.reshape(shape),
        reached=reached.reshape(shape),
        expanded=int(expanded),
        labels=int(nl),
        path=path,
        reason=reason,
        best_goal_uncertainty=best_goal,
        mode=mode,
    )


def _infeasible(
    cost: NDArray[np.float64],
    s: tuple[int, int],
    g: tuple[int, int],
    shape: tuple[int, int],
    unc: NDArray[np.float64],
    pot: NDArray[np.float64],
    pops: int,
    pushes: int,
    mode: str,
) -> Wavefront:
    """The Wavefront of a search proven infeasible by the lowest-uncertainty pass."""
    reached = np.isfinite(unc)
    gi = g[0] * shape[1] + g[1]
    return Wavefront(
        potential=np.where(reached, pot, np.inf).reshape(shape),
        uncertainty=np.where(reached, unc, np.nan).reshape(shape),
        min_uncertainty=np.where(reached, unc, np.nan).reshape(shape),
        reached=reached.reshape(shape),
        expanded=pops,
        labels=pushes,
        path=None,
        reason="uncertainty" if _connected(cost, s, g) else "blocked",
        best_goal_uncertainty=float(unc[gi]),
        mode=mode,
    )


def _make_path(
    flat: NDArray[np.int64],
    gam: NDArray[np.float64],
    pot: NDArray[np.float64],
    unc: NDArray[np.float64],
    shape: tuple[int, int],
    res: float,
    origin: tuple[float, float],
    d: NDArray[np.float64] | None,
    names: Sequence[str],
) -> Path:
    rows, cols = np.divmod(flat, shape[1])
    cells = np.stack([rows, cols], axis=1).astype(np.int64)
    per_cell, portions = _landmark_sets(d, flat, names)
    return Path(
        cells=cells,
        x=origin[0] + cols * res,
        y=origin[1] + rows * res,
        gamma=gam,
        potential=np.asarray(pot, dtype=np.float64),
        uncertainty=np.asarray(unc, dtype=np.float64),
        landmarks=per_cell,
        portions=portions,
        total_potential=float(pot[-1]),
        goal_uncertainty=float(unc[-1]),
        resolution=res,
    )


def evaluate_path(
    cells: ArrayLike,
    cost: ArrayLike,
    resolution: float,
    distances: ArrayLike | None,
    d_max: float | None,
    uncertainty: UncertaintyParams,
    *,
    dilated: Any = None,
) -> PathEvaluation:
    """Re-derive Γ, Π and I along a cell sequence from the model alone.

    No search: the step model of :mod:`roughnav.uncertainty` is applied
    from the first cell (``I = initial``, ``Π = 0``) to the last.

    Parameters
    ----------
    cells : array_like of int of shape (N, 2)
        ``(row, col)`` of each cell.
    cost : array_like of shape (H, W)
        Cost Γ (``inf`` forbidden).
    resolution : float
        Cell size [m].
    distances : array_like of shape (n, H, W) or None
        Sensor–landmark distances [m], NaN where not visible.
    d_max : float or None
        Detection range [m] (required with distances).
    uncertainty : UncertaintyParams
    dilated : object, optional
        Prebuilt dilated cost, as in :func:`propagate`.

    Returns
    -------
    PathEvaluation

    Examples
    --------
    >>> import numpy as np
    >>> ev = evaluate_path([(0, 0), (1, 1)], np.full((2, 2), 2.0), 1.0, None, None,
    ...                    UncertaintyParams(k=0.1, initial=0.0, dilate_cost=False))
    >>> round(float(ev.potential[-1]), 6), round(float(ev.uncertainty[-1]), 6)
    (2.828427, 0.282843)
    """
    c = np.ascontiguousarray(cost, dtype=np.float64)
    shape = (int(c.shape[0]), int(c.shape[1]))
    cl = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    if cl.shape[0] == 0:
        raise ValueError("evaluate_path needs at least one cell")
    if np.any((cl < 0) | (cl >= np.array(shape))):
        raise ValueError(f"cells outside the {shape[0]}x{shape[1]} grid")
    radii, stack = _dilation(c, float(resolution), uncertainty, dilated)
    factor, localized, _ = _factor_maps(distances, d_max, shape)
    flat = cl[:, 0] * shape[1] + cl[:, 1]
    u = uncertainty
    gam, pot, unc, neighbours = _evaluate_kernel(
        stack,
        radii,
        shape[0] * shape[1],
        shape[1],
        flat,
        float(resolution),
        factor,
        localized,
        u.k,
        u.initial,
        u.floor,
    )
    valid = bool(neighbours and np.all(np.isfinite(gam[1:])) and np.all(unc <= u.max))
    return PathEvaluation(gamma=gam, potential=pot, uncertainty=unc, valid=valid)


def plan_wavefront(
    terrain: Terrain,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    landmarks: Sequence[Any] = (),
    *,
    cost: Any = None,
    sensor: Any = None,
    uncertainty: UncertaintyParams = UncertaintyParams(),
    mode: str = "exact",
    heuristic: bool = True,
    costmap: Any = None,
    regions: Sequence[Any] | None = None,
    max_labels: int | None = None,
) -> Wavefront:
    """Like :func:`plan_path`, but return the :class:`Wavefront` whether or not a path was found.

    For figures of the propagation (paper Fig. 6-b, 6-c). Parameters as in
    :func:`plan_path`.

    Returns
    -------
    Wavefront
        ``path`` is None and ``reason`` says why when the goal is not reached.

    Raises
    ------
    ValueError
        If the start or the goal is outside the map or on a forbidden cell.
    """
    from roughnav.cost.costmap import CostParams, cost_map
    from roughnav.sensing.visibility import SensorParams, distance_stack, visibility_regions

    sensor = SensorParams() if sensor is None else sensor
    if costmap is None:
        costmap = cost_map(terrain, CostParams() if cost is None else cost)
    cells = []
    for what, p in (("start", start_xy), ("goal", goal_xy)):
        try:
            vals = tuple(float(v) for v in p)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{what} must be (x [m], y [m]), got {p!r}") from exc
        if len(vals) not in (2, 3):  # (x, y) or a configuration (x, y, θ)
            raise ValueError(f"{what} must be (x [m], y [m]) or (x [m], y [m], θ [rad]), got {p!r}")
        x, y = vals[0], vals[1]
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"{what} must be finite (x [m], y [m]), got {p!r}")
        if not terrain.contains(x, y):
            raise ValueError(f"{what} ({x:g}, {y:g}) m is outside the map (extent {terrain.extent})")
        r, cidx = terrain.nearest_cell(x, y)
        if not np.isfinite(costmap.cost[r, cidx]):
            raise ValueError(
                f"{what} ({x:g}, {y:g}) m lies on a forbidden cell {(r, cidx)} of the cost map "
                "(too steep, too rough or unknown terrain nearby)"
            )
        cells.append((r, cidx))
    if cells[0] == cells[1]:
        raise ValueError(
            f"goal {tuple(goal_xy)!r} m lies in the same grid cell {cells[1]} as the start: nothing to plan"
        )
    landmarks = tuple(landmarks)
    if regions is None:
        regions = visibility_regions(terrain, costmap, landmarks, sensor) if landmarks else ()
    regions = tuple(regions)
    if len(regions) != len(landmarks) and landmarks:
        raise ValueError(f"{len(regions)} visibility regions for {len(landmarks)} landmarks")
    names = []
    for i, reg in enumerate(regions):
        lm = landmarks[i] if landmarks else getattr(reg, "landmark", None)
        name = getattr(lm, "name", "") if lm is not None else ""
        names.append(name or f"L{i}")
    distances = distance_stack(regions) if regions else None
    wf = propagate(
        costmap.cost,
        terrain.resolution,
        cells[0],
        cells[1],
        distances=distances,
        d_max=sensor.d_max,
        uncertainty=uncertainty,
        mode=mode,
        heuristic=heuristic,
        max_labels=max_labels,
        origin=terrain.origin,
        landmark_names=names,
    )
    return wf


def no_path_error(
    wf: Wavefront,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    uncertainty: UncertaintyParams,
    max_labels: int | None,
) -> NoPathError:
    """The :class:`NoPathError` that explains a wavefront without a path.

    Parameters
    ----------
    wf : Wavefront
        A propagation whose ``path`` is None.
    start_xy, goal_xy : sequence of float
        The positions planned between [m] (a trailing heading is ignored).
    uncertainty : UncertaintyParams
        The bounds the propagation ran with.
    max_labels : int or None
        Its label budget.

    Returns
    -------
    NoPathError
        With ``reason``, ``best_goal_uncertainty``, ``expanded`` and the
        ``wavefront``; a message that says why in words.
    """
    reason = str(wf.reason or "uncertainty")
    msg = {
        "blocked": "the goal is not connected to the start through traversable cells",
        "uncertainty": (
            f"no route reaches the goal within I_max = {uncertainty.max:g} m and "
            f"I_goal_max = {uncertainty.goal_max:g} m (best uncertainty at the goal: "
            f"{wf.best_goal_uncertainty:g} m)"
        ),
        "budget": f"the search exhausted its budget of {max_labels} labels",
    }.get(reason, reason)
    return NoPathError(
        f"no path from {tuple(start_xy[:2])} to {tuple(goal_xy[:2])}: {msg}",
        reason=reason,
        best_goal_uncertainty=wf.best_goal_uncertainty,
        expanded=wf.expanded,
        wavefront=wf,
    )


def plan_path(
    terrain: Terrain,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    landmarks: Sequence[Any] = (),
    *,
    cost: Any = None,
    sensor: Any = None,
    uncertainty: UncertaintyParams = UncertaintyParams(),
    mode: str = "exact",
    heuristic: bool = True,
    costmap: Any = None,
    regions: Sequence[Any] | None = None,
    max_labels: int | None = None,
) -> Path:
    """Plan a path on a terrain from a start to a goal position.

    The cost map and the landmarks' visibility regions are computed (unless
    given), then :func:`propagate` runs between the cells nearest to the
    start and the goal.

    Parameters
    ----------
    terrain : Terrain
        The elevation map.
    start_xy, goal_xy : sequence of float
        World positions ``(x, y)`` [m]; a trailing heading is ignored.
    landmarks : sequence of Landmark
        Landmarks the robot can localize on (empty: dead reckoning only).
    cost : CostParams, optional
        Cost map parameters (default ``CostParams()``).
    sensor : SensorParams, optional
        Landmark sensor (default ``SensorParams()``); ``d_max`` is the
        detection range of the localization factor.
    uncertainty : UncertaintyParams
    mode : {"exact", "paper"}
    heuristic : bool
        A* ordering (same result in ``exact`` mode, fewer expansions).
    costmap : CostMap, optional
        A precomputed cost map of ``terrain`` (then ``cost`` is not used).
    regions : sequence of VisibilityRegion, optional
        Precomputed visibility regions of ``landmarks`` (same order).
    max_labels : int, optional
        Label budget of the search.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        If the start or the goal is outside the map or on a forbidden cell
        (the message says which).
    NoPathError
        With ``reason`` ``"blocked"``, ``"uncertainty"`` or ``"budget"``,
        ``best_goal_uncertainty``, ``expanded`` and the ``wavefront``.

    References
    ----------
    Paper §3 (path planning).
    """
    wf = plan_wavefront(
        terrain,
        start_xy,
        goal_xy,
        landmarks,
        cost=cost,
        sensor=sensor,
        uncertainty=uncertainty,
        mode=mode,
        heuristic=heuristic,
        costmap=costmap,
        regions=regions,
        max_labels=max_labels,
    )
    if wf.path is None:
        raise no_path_error(wf, start_xy, goal_xy, uncertainty, max_labels)
    return wf.path
