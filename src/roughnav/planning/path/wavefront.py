"""The label search of path planning: the uncertainty-aware wavefront of both modes (paper §3.2).

A best-first wavefront grows from the start over the 8-connected grid,
ordered by the potential Π (the integral of the cost along the path). Each
search label carries Π and the position uncertainty I; the step model is in
:mod:`roughnav.planning.path.model`. Two modes:

``"paper"`` (:data:`PAPER`)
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
    mode can miss paths that ``"exact"`` finds. Where it reads the paper:

    * *Queue order.* §3.2.1 places each node "in a list sorted by cost and
      potential values"; the queue here is ordered by Π alone (Π integrates
      the cost, so the local Γ is in it). A key led by the local Γ would pop
      a cheap cell far from the start before a dear one next to it, and as
      the first node of a cell stays, a cell's node would not be its
      cheapest arrival: the wavefront would not grow in Π, and without
      landmarks the result would not be the minimum-Π path (with Π it is
      Dijkstra's algorithm, the "numerical potential" of [2]). Ties go by
      the heap's sift order.
    * *A* term.* The paper has none. With ``heuristic=True`` (the default
      of :func:`~roughnav.planning.pipeline.plan`, ``plan_path`` and
      ``[planner] heuristic``; :func:`~roughnav.planning.path.api.propagate`
      defaults to False) the key is Π plus the landmark-free cost-to-go of
      the cell (:mod:`~roughnav.planning.path.bounds`). In ``"exact"`` mode
      that changes the order, never the result; here it changes which
      arrival reaches a cell first, hence the result (the README's "Paper
      mode" bullet gives both numbers of the built-in example, and a test
      keeps them current). ``heuristic=False`` is the paper's order.
    * *Node replacement.* §3.2.2 allows a new node at an occupied cell
      "after a localization, [when] the uncertainty of the new node is
      lower": read as rule (a) above (a localization at the cell itself,
      the goal, or an arrival from another wavefront), plus rule (b), the
      sorted list's own update of a node not yet expanded.
``"exact"`` (:data:`EXACT`)
    Pareto labels per cell: a new label is pruned only when a label of the
    same cell has both Π and I no larger (within the relative ``epsilon``);
    labels it dominates are discarded. Γ(P, I) and the update of I are
    monotone in I, so dominance is kept along extensions and the first goal
    label popped with ``I <= I_goal_max`` is the minimum-Π grid path meeting
    both bounds. The queue may be ordered by Π plus a consistent lower bound
    of the cost to go (A*), and labels that cannot beat a known path may be
    left out (branch and bound): both from :mod:`roughnav.planning.path.bounds`.

Labels live in growable arrays (Π, I, cell, parent) and the queue is a
heap over label indices (:mod:`roughnav._kernels.heap`). In ``"exact"``
mode the labels of a cell are popped in non-decreasing Π (Dijkstra order,
or A* with a consistent heuristic), so the cell's settled Pareto set is
summarised by the lowest I settled there: a label is dominated by a settled
one iff its I is no lower (the bi-objective Dijkstra argument), an O(1)
test at creation and at pop. Labels still in the queue are compared with
the cell's lowest-Π and lowest-I labels.

References
----------
Paper §3.1.3 (uncertainty), §3.2 (propagation), §3.2.1 (out of the
visibility regions), §3.2.2 (localization on landmarks).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav._kernels.grid import neighbour_cell, neighbours
from roughnav._kernels.heap import grow, heap_pop, heap_push
from roughnav.planning.path.model import StepModel, _chain, _layer
from roughnav.sensing.uncertainty import _step_nb

__all__ = ["EXACT", "MODES", "PAPER"]

#: Mode numbers of :func:`_propagate_kernel`.
EXACT, PAPER = 0, 1
#: The modes by name.
MODES = {"exact": EXACT, "paper": PAPER}


@njit(cache=True, nogil=True)
def _propagate_kernel(
    stack: NDArray[np.float64],
    radii: NDArray[np.float64],
    fac: NDArray[np.float64],
    region: NDArray[np.int32],
    lfac: NDArray[np.float64],
    lclr: NDArray[np.float64],
    m: StepModel,
    mode: int,
    hg: NDArray[np.float64],
    hvia: NDArray[np.float64],
    order_h: bool,
    prune: bool,
    ub0: float,
    max_labels: int,
):
    """The label search of both modes; see the module docstring for the rules.

    ``stack``, ``radii``: Γ(P, I); ``fac``: F per cell (> 1: no fix);
    ``region``: the paper mode's landmark-set number per cell; ``lfac``,
    ``lclr``: the conservative rule's layers (:class:`StepLayers`); ``mode``:
    :data:`EXACT` or :data:`PAPER`; ``hg``: the cost-to-go (A* key when
    ``order_h``, bound when ``prune``), ``hvia``: the via-region bound;
    ``ub0``: the first incumbent. Returns ``(status, expanded, labels,
    chain, Π, I and cell along the chain, per cell: lowest Π created, its
    I, lowest I created, the lowest Π + bound of a label dropped by the gap
    m.gap (inf: none))``; status 0 found, 1 exhausted, 2 budget.

    The gap applies once ``m.exact_labels`` labels exist (before: the exact
    search): from then on a label is not created when it cannot beat the
    incumbent by the factor 1 + gap, and the search stops at the first pop
    whose key (a lower bound of every path through the queue) times
    1 + gap exceeds the incumbent: the best goal label created is then the
    path (chained as found), or, when none was, the caller's incumbent
    (status 1, the queue left as if exhausted).
    """
    h = m.h
    w = m.w
    start = m.start
    goal = m.goal
    k = m.k
    i_goal_max = m.i_goal_max
    i_max = m.i_max
    i_floor = m.i_floor
    spacing = m.spacing
    eps = m.epsilon
    gap = m.gap if mode == EXACT else 0.0
    exact_labels = m.exact_labels  # labels created before the gap applies
    n = h * w
    cap = max(1024, n + n // 2)
    lab_f = np.empty((cap, 2), dtype=np.float64)  # (Π, I) side by side: one cache line per label
    lab_cell = np.empty(cap, dtype=np.int32)
    lab_parent = np.empty(cap, dtype=np.int32)
    lab_alive = np.empty(cap if mode == PAPER else 1, dtype=np.uint8)
    lab_wave = np.empty(cap if mode == PAPER else 1, dtype=np.int32)  # paper: landmark set of the last fix
    hcap = cap
    hk = np.empty(hcap, dtype=np.float64)
    hv = np.empty(hcap, dtype=np.int32)
    head = np.full(n if mode == PAPER else 1, -1, dtype=np.int32)  # paper: the cell's node
    # per cell, the lowest-Π label created there (Π, its I) and the lowest-I one (I, its Π)
    # interleaved so that one cache line serves all the tests at a cell:
    # [lowest I settled (exact), lowest Π created, its I, lowest I created, its Π]
    cs = np.full((n, 5), np.inf)

    dr, dc, dd = neighbours(m.resolution)
    ub = ub0  # incumbent: lowest Π of a goal label created within I_goal_max
    ub_label = -1  # the goal label of ub when one was created (-1: ub0, the caller's)
    cut = np.inf  # lowest Π + bound of a label the gap dropped

    # 1) the start label
    lab_f[0, 0] = 0.0
    lab_f[0, 1] = m.i_initial
    lab_cell[0] = start
    lab_parent[0] = -1
    lab_alive[0] = 1
    lab_wave[0] = 0
    if mode == PAPER:
        head[start] = 0
    cs[start, 1] = 0.0
    cs[start, 2] = m.i_initial
    cs[start, 3] = m.i_initial
    cs[start, 4] = 0.0
    nl = 1
    hk[0] = hg[start] if order_h else 0.0
    hv[0] = 0
    hsize = 1
    expanded = 0
    found = -1
    status = 1  # 0 found, 1 exhausted, 2 budget

    while hsize > 0:
        # 2) pop the best label; skip discarded ones. Past the exact labels, stop once the
        # incumbent is within the gap of the lowest key (no queued label can beat it by more)
        key_a = hk[0]
        if prune and gap > 0.0 and nl >= exact_labels and key_a * (1.0 + gap) > ub:
            if key_a < cut:
                cut = key_a
            if ub_label >= 0:
                found = ub_label
                status = 0
            break
        a = heap_pop(hk, hv, hsize)
        hsize -= 1
        if mode == PAPER and lab_alive[a] == 0:
            continue
        ca = lab_cell[a]
        pa = lab_f[a, 0]
        ia = lab_f[a, 1]
        if mode == EXACT:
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
        # 3) expand to the 8 neighbours
        for q in range(8):
            b = neighbour_cell(ra, cca, q, dr, dc, h, w)
            if b < 0:
                continue
            # without a fix I only grows: a cell settled at no more than I_A is out of reach
            if mode == EXACT and not fac[b] <= 1.0 and cs[b, 0] <= ia + eps * ia:
                continue
            g = stack[base + b]
            if not g < np.inf:
                continue
            d = dd[q]
            ib, loc = _step_nb(ia, d, g, k, b, fac, lfac, lclr, i_floor, spacing)
            if ib > i_max:
                continue
            pb = pa + d * g
            # branch and bound (see _cost_bound): no better than a path already known
            # (with a gap: not better by more than the factor 1 + gap; the lowest
            # bound so dropped is a lower bound of the optimum)
            if prune:
                hb = hg[b]
                if ib + k * hb > i_goal_max:
                    hb = hvia[b]  # must localize again before the goal
                if gap > 0.0 and nl >= exact_labels:
                    if (pb + hb) * (1.0 + gap) > ub:
                        if pb + hb < cut:
                            cut = pb + hb
                        continue
                elif pb + hb > ub + eps * ub:
                    continue
            # 4) dominance against the labels already at b: labels pop in
            # non-decreasing Π at a cell (consistent ordering), so a settled label
            # dominates the new one iff its I is no larger; the lowest-Π and the
            # lowest-I labels created at b are checked as well
            if mode == EXACT:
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
                lab_f = grow(lab_f, cap2)
                lab_cell = grow(lab_cell, cap2)
                lab_parent = grow(lab_parent, cap2)
                if mode == PAPER:
                    lab_alive = grow(lab_alive, cap2)
                    lab_wave = grow(lab_wave, cap2)
                cap = cap2
            lab_f[nl, 0] = pb
            lab_f[nl, 1] = ib
            lab_cell[nl] = b
            lab_parent[nl] = a
            if mode == PAPER:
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
                ub_label = nl
            key = pb + hg[b] if order_h else pb
            if hsize == hcap:
                hcap2 = hcap * 2
                hk = grow(hk, hcap2)
                hv = grow(hv, hcap2)
                hcap = hcap2
            heap_push(hk, hv, hsize, key, nl)
            hsize += 1
            nl += 1
        if status == 2:
            break

    # 6) chain the solution back to the start
    chain = _chain(lab_parent, found, nl) if found >= 0 else np.empty(0, dtype=np.int64)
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
        cut,
    )
