"""Tests of the wavefront propagation (roughnav.pathplan): oracles, modes, properties, failures."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest
import scipy.sparse
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from roughnav.cost.costmap import dilate_cost
from roughnav.errors import NoPathError
from roughnav.planning.path import Path, Portion, evaluate_path, plan_path, propagate
from roughnav.sensing.uncertainty import UncertaintyParams

NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


# ---------------------------------------------------------------------- problem builders


def random_cost(rng, shape, p_block=0.15):
    cost = 1.0 + 3.0 * rng.random(shape)
    cost[rng.random(shape) < p_block] = np.inf
    return cost


def random_regions(rng, shape, n, d_max):
    """n random discs of visibility with random sensor distances (NaN elsewhere)."""
    h, w = shape
    rr, cc = np.mgrid[0:h, 0:w]
    d = np.full((n, h, w), np.nan)
    for i in range(n):
        r0, c0 = rng.integers(0, h), rng.integers(0, w)
        rad = rng.uniform(1.5, 3.5)
        rho = np.hypot(rr - r0, cc - c0)
        inside = rho <= rad
        # distance grows away from the landmark's foot, as for a real landmark
        d[i][inside] = d_max * (0.3 + 0.7 * rho[inside] / rad)
    return d


def graph(cost, res):
    """The 8-connected graph with edge A->B weight d·Γ_B (finite cells only), as CSR."""
    h, w = cost.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr, dc in NEIGHBOURS:
        a = idx[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)]
        b = idx[max(0, dr) : h - max(0, -dr) or None, max(0, dc) : w - max(0, -dc) or None]
        b = idx[max(0, dr) : h + min(0, dr), max(0, dc) : w + min(0, dc)]
        ga = cost.reshape(-1)[a.reshape(-1)]
        gb = cost.reshape(-1)[b.reshape(-1)]
        ok = np.isfinite(ga) & np.isfinite(gb)
        d = res * (math.sqrt(2.0) if dr and dc else 1.0)
        rows.append(a.reshape(-1)[ok])
        cols.append(b.reshape(-1)[ok])
        vals.append(d * gb[ok])
    return scipy.sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w)
    )


def brute_clearance(visible, res):
    """Per landmark and cell: distance [m] to the nearest cell centre outside the region (-1 outside)."""
    n, h, w = visible.shape
    rr, cc = np.mgrid[0:h, 0:w]
    out = np.full(visible.shape, -1.0)
    for i in range(n):
        outside = ~visible[i]
        for r in range(h):
            for c in range(w):
                if visible[i, r, c]:
                    out[i, r, c] = (
                        res * float(np.hypot(rr[outside] - r, cc[outside] - c).min()) if outside.any() else np.inf
                    )
    return out


def oracle_step(u, i_a, d, g, cell, distances, d_max, clearance):
    """The step update written plainly from the model's definition (drift, then the fixes of the step)."""
    i_p = i_a + u.k * d * g
    r, c = cell
    f, fixed = 1.0, False
    for i in range(distances.shape[0]):
        x = distances[i, r, c]
        if math.isnan(x) or (u.conservative and not clearance[i, r, c] >= i_p):
            continue
        f *= 1.0 - math.sqrt(1.0 - min(x / d_max, 1.0))
        fixed = True
    if not fixed:
        return i_p
    n = 1.0 if u.localization == "per_cell" else d / u.fix_spacing
    return min(i_p, max(u.floor, f**n * i_p))


def oracle(cost, res, start, goal, distances, d_max, u):
    """A plainly written Pareto label-correcting search (FIFO, exact comparisons, no dilation).

    Returns the minimum potential over all grid paths meeting I <= I_max at
    every cell and I <= I_goal_max at the goal, or None.
    """
    h, w = cost.shape
    clearance = brute_clearance(~np.isnan(distances), res)
    labels = {start: [(0.0, u.initial)]}
    queue = deque([(start, 0.0, u.initial)])
    while queue:
        (r, c), pi_a, i_a = queue.popleft()
        if (pi_a, i_a) not in labels[(r, c)]:
            continue  # removed since it was queued
        for dr, dc in NEIGHBOURS:
            rb, cb = r + dr, c + dc
            if not (0 <= rb < h and 0 <= cb < w) or not math.isfinite(cost[rb, cb]):
                continue
            d = res * (math.sqrt(2.0) if dr and dc else 1.0)
            g = cost[rb, cb]
            i_b = oracle_step(u, i_a, d, g, (rb, cb), distances, d_max, clearance)
            if i_b > u.max:
                continue
            pi_b = pi_a + d * g
            here = labels.setdefault((rb, cb), [])
            if any(p <= pi_b and q <= i_b for p, q in here):
                continue
            here[:] = [(p, q) for p, q in here if not (pi_b <= p and i_b <= q)]
            here.append((pi_b, i_b))
            queue.append(((rb, cb), pi_b, i_b))
    ok = [p for p, q in labels.get(goal, []) if q <= u.goal_max]
    return min(ok) if ok else None


def oracle_best_first(cost, res, start, goal, distances, d_max, u):
    """The same Pareto search, best-first by potential with heapq (label-setting).

    The first goal label popped within I_goal_max is optimal because no
    extension lowers Π; returns its Π or None.
    """
    import heapq

    h, w = cost.shape
    clearance = brute_clearance(~np.isnan(distances), res)
    settled = {}
    heap = [(0.0, u.initial, start)]
    while heap:
        pi_a, i_a, (r, c) = heapq.heappop(heap)
        here = settled.setdefault((r, c), [])
        if any(p <= pi_a and q <= i_a for p, q in here):
            continue
        here.append((pi_a, i_a))
        if (r, c) == goal and i_a <= u.goal_max:
            return pi_a
        for dr, dc in NEIGHBOURS:
            rb, cb = r + dr, c + dc
            if not (0 <= rb < h and 0 <= cb < w) or not math.isfinite(cost[rb, cb]):
                continue
            d = res * (math.sqrt(2.0) if dr and dc else 1.0)
            g = float(cost[rb, cb])
            i_b = oracle_step(u, i_a, d, g, (rb, cb), distances, d_max, clearance)
            pi_b = pi_a + d * g
            if i_b <= u.max and not any(p <= pi_b and q <= i_b for p, q in settled.get((rb, cb), ())):
                heapq.heappush(heap, (pi_b, i_b, (rb, cb)))
    return None


#: The localization rules the search is checked under: the paper's per-cell fixes, fixes per
#: distance (one per 0.2 m: two cells) and the conservative rule on top.
RULES = {
    "per_cell": dict(localization="per_cell"),
    "distance": dict(localization="distance", fix_spacing=0.2),
    "conservative": dict(localization="distance", fix_spacing=0.2, conservative=True),
}


def small_case(seed, rule="per_cell"):
    """A seeded ~12x12 case with 1-3 visibility regions and tight bounds, under a rule of :data:`RULES`."""
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(10, 13)), int(rng.integers(10, 13)))
    cost = random_cost(rng, shape, p_block=0.12)
    start = (0, 0)
    goal = (shape[0] - 1, shape[1] - 1)
    cost[start] = cost[goal] = 1.0
    d_max = 1.0
    distances = random_regions(rng, shape, int(rng.integers(1, 4)), d_max)
    # drift such that dead reckoning along the unconstrained shortest path overshoots I_goal_max
    goal_max = float(rng.uniform(0.1, 0.3))
    u = UncertaintyParams(
        k=float(rng.uniform(0.08, 0.2)),
        initial=0.05,
        max=goal_max * float(rng.uniform(1.0, 1.6)),
        goal_max=goal_max,
        floor=float(rng.choice([0.0, 0.02])),
        dilate_cost=False,
        gap=0.0,
        **RULES[rule],
    )
    return cost, 0.1, start, goal, distances, d_max, u


CASES = {rule: [small_case(seed, rule) for seed in range(220)] for rule in RULES}


# ---------------------------------------------------------------------- oracles


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_landmark_free_matches_scipy_dijkstra(seed):
    rng = np.random.default_rng(seed)
    cost = random_cost(rng, (40, 37))
    cost[0, 0] = cost[-1, -1] = 1.0
    res = 0.1
    ref = dijkstra(graph(cost, res), indices=0).reshape(cost.shape)
    # initial > goal_max and no landmark: the goal is never accepted, so the whole component is propagated
    u = UncertaintyParams(k=0.05, initial=0.5, max=np.inf, goal_max=0.4, dilate_cost=False)
    wf = propagate(cost, res, (0, 0), (39, 36), uncertainty=u)
    assert wf.reason in ("uncertainty", "blocked")
    assert np.array_equal(wf.reached, np.isfinite(ref))
    np.testing.assert_allclose(wf.potential[wf.reached], ref[wf.reached], rtol=1e-9, atol=0)
    # the path to a reachable goal is a shortest path
    u = UncertaintyParams(k=0.05, initial=0.0, max=np.inf, goal_max=np.inf, dilate_cost=False)
    for mode in ("exact", "paper"):
        for heuristic in (False, True):
            wf = propagate(cost, res, (0, 0), (39, 36), uncertainty=u, mode=mode, heuristic=heuristic)
            if np.isfinite(ref[39, 36]):
                assert wf.path is not None
                assert wf.path.total_potential == pytest.approx(ref[39, 36], rel=1e-9)
                ev = evaluate_path(wf.path.cells, cost, res, None, None, u)
                assert ev.valid and ev.potential[-1] == pytest.approx(ref[39, 36], rel=1e-9)
            else:
                assert wf.reason == "blocked"


@pytest.mark.parametrize("rule", list(RULES))
def test_exact_matches_exhaustive_label_search(rule):
    n_feasible = n_infeasible = n_constraint_binds = 0
    for i, (cost, res, start, goal, distances, d_max, u) in enumerate(CASES[rule]):
        want = oracle_best_first(cost, res, start, goal, distances, d_max, u)
        if i < 25:
            # the order-free label-correcting search agrees (slower: run on a few)
            slow = oracle(cost, res, start, goal, distances, d_max, u)
            assert (slow is None) == (want is None) and (want is None or slow == pytest.approx(want, rel=1e-12))
        wf = propagate(cost, res, start, goal, distances=distances, d_max=d_max, uncertainty=u, mode="exact")
        if want is None:
            n_infeasible += 1
            assert wf.path is None and wf.reason in ("uncertainty", "blocked")
            continue
        n_feasible += 1
        assert wf.path is not None, "exact missed a feasible path"
        assert wf.path.total_potential == pytest.approx(want, rel=1e-9)
        # the same with the A* ordering
        wh = propagate(cost, res, start, goal, distances=distances, d_max=d_max, uncertainty=u, heuristic=True)
        assert wh.path is not None and wh.path.total_potential == pytest.approx(want, rel=1e-9)
        assert wh.expanded <= wf.expanded
        free = UncertaintyParams(
            k=u.k, initial=u.initial, max=np.inf, goal_max=np.inf, dilate_cost=False, **RULES[rule]
        )
        wfree = propagate(cost, res, start, goal, uncertainty=free)
        if want > wfree.path.total_potential * (1 + 1e-9):
            n_constraint_binds += 1
    assert len(CASES[rule]) >= 200
    # the set is informative: feasible and infeasible cases, and bounds that change the answer
    assert n_feasible >= 40 and n_infeasible >= 20 and n_constraint_binds >= 20, (
        n_feasible,
        n_infeasible,
        n_constraint_binds,
    )


@pytest.mark.parametrize("exact_labels", [0, 40])
@pytest.mark.parametrize("gap", [0.02, 0.3])
@pytest.mark.parametrize("rule", list(RULES))
def test_gap_is_certified_against_the_exhaustive_search(rule, gap, exact_labels):
    """With a gap: a path iff one exists, valid, Π <= (1 + gap)·Π* and lower_bound <= Π* (the oracle's).

    The gap applies from the first label, or past the first 40 (exact before them).
    """
    n_feasible = n_worse = n_within = labels_gap = labels_exact = 0
    for cost, res, start, goal, distances, d_max, u in CASES[rule][:90]:
        want = oracle_best_first(cost, res, start, goal, distances, d_max, u)
        ug = UncertaintyParams(**{**u.__dict__, "gap": gap, "exact_labels": exact_labels, "exact_labels_per_cell": 0})
        kw = dict(distances=distances, d_max=d_max, uncertainty=ug)
        wf = propagate(cost, res, start, goal, heuristic=True, **kw)
        exact = propagate(cost, res, start, goal, heuristic=True, distances=distances, d_max=d_max, uncertainty=u)
        assert exact.gap == 0.0 and (want is None or exact.lower_bound == exact.path.total_potential)
        if want is None:
            assert wf.path is None and wf.reason in ("uncertainty", "blocked")
            continue
        n_feasible += 1
        assert wf.path is not None and wf.gap == gap
        pi = wf.path.total_potential
        assert want * (1 - 1e-9) <= pi <= (1 + gap) * want * (1 + 1e-9)
        assert wf.lower_bound <= want * (1 + 1e-9) and wf.certified_ratio <= 1 + gap + 1e-9
        ev = evaluate_path(wf.path.cells, cost, res, distances, d_max, ug)
        assert ev.valid and ev.uncertainty[-1] <= u.goal_max and ev.potential[-1] == pytest.approx(pi, rel=1e-9)
        labels_gap += wf.labels
        labels_exact += exact.labels
        n_worse += pi > want * (1 + 1e-9)
        if wf.labels < exact_labels:  # ended within its exact labels: the optimum, certified 1.0
            n_within += 1
            assert pi == pytest.approx(want, rel=1e-9) and wf.certified_ratio == 1.0
    assert n_feasible >= 15
    if exact_labels:
        assert n_within > 0
    else:
        # fewer labels in all (not on every case: the incumbent's search is weighted by 1 + gap,
        # so the first incumbent differs, and with it what the branch and bound drops)
        assert labels_gap <= labels_exact
    if gap > 0.1:
        assert n_worse > 0  # the gap is used: some answers are not the optimum


@pytest.mark.parametrize("rule", list(RULES))
def test_default_is_exact_within_its_exact_labels_and_certifies_it(rule):
    """The default parameters (gap 0.05 past max(131 072, 0.02 per cell) labels): exact on a small grid, ratio 1."""
    n_feasible = 0
    for cost, res, start, goal, distances, d_max, u in CASES[rule][:60]:
        want = oracle_best_first(cost, res, start, goal, distances, d_max, u)
        ud = UncertaintyParams(**{k: v for k, v in u.__dict__.items() if k not in ("gap",)})
        assert ud.gap == 0.05 and ud.exact_label_count(cost.size) == 131072
        wf = propagate(cost, res, start, goal, heuristic=True, distances=distances, d_max=d_max, uncertainty=ud)
        if want is None:
            assert wf.path is None
            continue
        n_feasible += 1
        assert wf.path.total_potential == pytest.approx(want, rel=1e-9)
        assert wf.gap == 0.05 and wf.lower_bound == wf.path.total_potential and wf.certified_ratio == 1.0
    assert n_feasible >= 10


@pytest.mark.parametrize("rule", list(RULES))
def test_branch_and_bound_keeps_the_optimum_and_prunes(rule):
    """prune=True (incumbent + cost-to-go bound) and prune=False agree on every case, with fewer labels."""
    fewer = 0
    for cost, res, start, goal, distances, d_max, u in CASES[rule]:
        kw = dict(distances=distances, d_max=d_max, uncertainty=u)
        for heuristic in (False, True):
            on = propagate(cost, res, start, goal, heuristic=heuristic, **kw)
            off = propagate(cost, res, start, goal, heuristic=heuristic, prune=False, **kw)
            assert (on.path is None) == (off.path is None) and on.reason == off.reason
            if on.path is None:
                # infeasibility proven by the lowest-I pass; the label search drops labels within
                # the relative epsilon (1e-9) of a dominating one, hence a few 1e-9 differences
                assert on.best_goal_uncertainty == pytest.approx(off.best_goal_uncertainty, rel=1e-6)
                assert np.array_equal(on.reached, off.reached)
                np.testing.assert_allclose(on.min_uncertainty, off.min_uncertainty, rtol=1e-6)
                continue
            assert on.path.total_potential == pytest.approx(off.path.total_potential, rel=1e-9)
            ev = evaluate_path(on.path.cells, cost, res, distances, d_max, u)
            assert ev.valid and ev.uncertainty[-1] <= u.goal_max
            assert on.labels <= off.labels
            fewer += on.labels < off.labels
    assert fewer >= 20


@pytest.mark.parametrize("rule", list(RULES))
def test_paper_never_beats_exact_and_sometimes_fails_where_exact_succeeds(rule):
    paper_fails_exact_succeeds = 0
    for cost, res, start, goal, distances, d_max, u in CASES[rule]:
        kw = dict(distances=distances, d_max=d_max, uncertainty=u)
        ex = propagate(cost, res, start, goal, mode="exact", **kw)
        pa = propagate(cost, res, start, goal, mode="paper", **kw)
        if pa.path is not None:
            assert ex.path is not None, "exact must succeed whenever paper does"
            assert pa.path.total_potential >= ex.path.total_potential * (1 - 1e-12)
            ev = evaluate_path(pa.path.cells, cost, res, distances, d_max, u)
            assert ev.valid and ev.uncertainty[-1] <= u.goal_max
        elif ex.path is not None:
            paper_fails_exact_succeeds += 1
    assert paper_fails_exact_succeeds >= 1


def test_paper_fails_where_exact_succeeds_shown():
    """A corridor with a pocket: a weak fix starts a wavefront that holds the cells around a strong fix.

    Row 0 is a free corridor from the start (0, 0) to the goal (0, 8). One
    landmark is seen from (0, 1), near the end of its range (F = 0.9), and
    from the pocket cell (2, 6), reached through row 1, close by (F = 0.106).
    Following the corridor reaches the goal with I = 0.79 m > I_goal_max =
    0.5 m; the only good route dives into the pocket and climbs back through
    (1, 7). In ``paper`` mode the pocket's label belongs to the same
    wavefront (same landmark) as the node that already holds (1, 7), and
    (1, 7) is outside the region, so it is not replaced and the strong fix is
    lost; ``exact`` keeps both labels and finds the route.
    """
    cost = np.full((3, 9), np.inf)
    cost[0, :] = 1.0
    cost[1, 5:8] = 1.0
    cost[2, 6] = 1.0
    distances = np.full((1, 3, 9), np.nan)
    distances[0, 0, 1] = 0.99
    distances[0, 2, 6] = 0.2
    u = UncertaintyParams(k=0.1, initial=0.0, max=1.0, goal_max=0.5, dilate_cost=False, localization="per_cell")
    kw = dict(distances=distances, d_max=1.0, uncertainty=u)
    ex = propagate(cost, 1.0, (0, 0), (0, 8), mode="exact", **kw)
    pa = propagate(cost, 1.0, (0, 0), (0, 8), mode="paper", **kw)
    assert ex.path is not None
    assert [tuple(c) for c in ex.path.cells[-4:]] == [(1, 5), (2, 6), (1, 7), (0, 8)]
    assert ex.path.total_potential == pytest.approx(4.0 + 4.0 * math.sqrt(2.0), rel=1e-12)
    f_weak, f_strong = 1.0 - math.sqrt(1.0 - 0.99), 1.0 - math.sqrt(1.0 - 0.2)
    i_pocket = f_strong * (f_weak * 0.1 + 0.3 + 0.2 * math.sqrt(2.0))
    assert ex.path.goal_uncertainty == pytest.approx(i_pocket + 0.2 * math.sqrt(2.0), rel=1e-12)
    assert pa.path is None and pa.reason == "uncertainty"
    assert pa.best_goal_uncertainty == pytest.approx(f_weak * 0.1 + 0.7, rel=1e-12)


# ---------------------------------------------------------------------- failures and API


def test_walled_off_goal_is_blocked():
    cost = np.ones((20, 20))
    cost[:, 10] = np.inf
    u = UncertaintyParams(k=0.01, max=10.0, goal_max=10.0, dilate_cost=False)
    for mode in ("exact", "paper"):
        wf = propagate(cost, 0.1, (5, 2), (5, 15), uncertainty=u, mode=mode)
        assert wf.path is None and wf.reason == "blocked"
        assert wf.best_goal_uncertainty == math.inf
        assert not wf.reached[:, 11:].any() and wf.reached[:, :10].all()


def test_uncertainty_failure_reports_best_goal_uncertainty():
    cost = np.ones((5, 30))
    u = UncertaintyParams(k=0.1, initial=0.0, max=10.0, goal_max=0.2, dilate_cost=False)
    wf = propagate(cost, 0.1, (2, 0), (2, 29), uncertainty=u)
    assert wf.reason == "uncertainty"
    assert wf.best_goal_uncertainty == pytest.approx(0.1 * 2.9, rel=1e-9)


def test_budget():
    cost = np.ones((50, 50))
    u = UncertaintyParams(k=0.0, max=1.0, goal_max=1.0, dilate_cost=False)
    wf = propagate(cost, 0.1, (0, 0), (49, 49), uncertainty=u, max_labels=100)
    assert wf.reason == "budget" and wf.path is None and wf.labels <= 100


def test_start_and_goal_checks():
    cost = np.ones((5, 5))
    cost[4, 4] = np.inf
    u = UncertaintyParams(dilate_cost=False)
    with pytest.raises(ValueError, match="start"):
        propagate(cost, 0.1, (5, 0), (0, 0), uncertainty=u)
    with pytest.raises(ValueError, match="goal"):
        propagate(cost, 0.1, (0, 0), (4, 4), uncertainty=u)
    with pytest.raises(ValueError, match="mode"):
        propagate(cost, 0.1, (0, 0), (1, 1), uncertainty=u, mode="fast")
    with pytest.raises(ValueError, match="d_max"):
        propagate(cost, 0.1, (0, 0), (1, 1), uncertainty=u, distances=np.full((1, 5, 5), 1.0))


def test_start_is_goal():
    wf = propagate(np.ones((3, 3)), 0.1, (1, 1), (1, 1), uncertainty=UncertaintyParams(dilate_cost=False))
    assert len(wf.path) == 1 and wf.path.total_potential == 0.0


def test_portions_and_landmark_names():
    cost = np.ones((1, 12))
    d = np.full((2, 1, 12), np.nan)
    d[0, 0, 3:6] = 0.5
    d[1, 0, 5:8] = 0.5
    u = UncertaintyParams(k=0.1, initial=0.0, max=1.0, goal_max=1.0, dilate_cost=False, localization="per_cell")
    wf = propagate(cost, 0.1, (0, 0), (0, 11), distances=d, d_max=1.0, uncertainty=u, landmark_names=("a", "b"))
    p = wf.path
    assert p.landmarks[4] == ("a",) and p.landmarks[5] == ("a", "b") and p.landmarks[0] == ()
    assert p.portions == (
        Portion(0, 3, frozenset()),
        Portion(3, 5, frozenset({"a"})),
        Portion(5, 6, frozenset({"a", "b"})),
        Portion(6, 8, frozenset({"b"})),
        Portion(8, 12, frozenset()),
    )
    assert p.portions[0].dead_reckoning and not p.portions[1].dead_reckoning
    np.testing.assert_allclose(p.x, 0.1 * np.arange(12))
    # localization on two landmarks at once multiplies both factors
    f = 1 - math.sqrt(0.5)
    assert p.uncertainty[5] == pytest.approx(f * f * (p.uncertainty[4] + 0.1 * 0.1), rel=1e-12)
    # fixes per distance: a 0.1 m step with one fix per 0.4 m applies F**0.25
    u4 = UncertaintyParams(k=0.1, initial=0.0, max=1.0, goal_max=1.0, dilate_cost=False, fix_spacing=0.4)
    p4 = propagate(cost, 0.1, (0, 0), (0, 11), distances=d, d_max=1.0, uncertainty=u4).path
    assert p4.uncertainty[5] == pytest.approx((f * f) ** 0.25 * (p4.uncertainty[4] + 0.1 * 0.1), rel=1e-12)


# ---------------------------------------------------------------------- properties


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    mode=st.sampled_from(["exact", "paper"]),
    heuristic=st.booleans(),
    dilate=st.booleans(),
    rule=st.sampled_from(list(RULES)),
)
def test_path_properties(seed, mode, heuristic, dilate, rule):
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(8, 20)), int(rng.integers(8, 20)))
    cost = random_cost(rng, shape, p_block=0.1)
    start = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
    goal = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
    cost[start] = cost[goal] = 1.0
    res = 0.1
    d_max = 1.0
    distances = random_regions(rng, shape, int(rng.integers(0, 3)), d_max)
    u = UncertaintyParams(k=0.1, initial=0.02, max=0.5, goal_max=0.3, floor=0.01, dilate_cost=dilate, **RULES[rule])
    dil = dilate_cost(cost, res, u.max) if dilate else None
    wf = propagate(
        cost,
        res,
        start,
        goal,
        distances=distances,
        d_max=d_max,
        uncertainty=u,
        mode=mode,
        heuristic=heuristic,
        dilated=dil,
    )
    if wf.path is None:
        assert wf.reason in ("blocked", "uncertainty")
        return
    p = wf.path
    assert isinstance(p, Path)
    assert tuple(p.cells[0]) == start and tuple(p.cells[-1]) == goal
    steps = np.abs(np.diff(p.cells, axis=0))
    assert np.all(steps.max(axis=1) == 1)
    assert np.all(p.uncertainty <= u.max) and p.goal_uncertainty <= u.goal_max
    ev = evaluate_path(p.cells, cost, res, distances, d_max, u, dilated=dil)
    assert ev.valid
    np.testing.assert_allclose(ev.gamma, p.gamma, rtol=1e-12)
    np.testing.assert_allclose(ev.potential, p.potential, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ev.uncertainty, p.uncertainty, rtol=1e-9, atol=1e-12)
    # the wavefront maps show the path's labels (a cell visited twice: its last visit)
    flat = p.cells[:, 0] * shape[1] + p.cells[:, 1]
    last = len(flat) - 1 - np.unique(flat[::-1], return_index=True)[1]
    np.testing.assert_allclose(wf.potential.reshape(-1)[flat[last]], p.potential[last])
    np.testing.assert_allclose(wf.uncertainty.reshape(-1)[flat[last]], p.uncertainty[last])
    # portions cover the path in order
    assert p.portions[0].start == 0 and p.portions[-1].end == len(p)
    assert all(a.end == b.start and a.landmarks != b.landmarks for a, b in zip(p.portions, p.portions[1:]))
    if mode == "exact" and dilate:
        # dilation never lowers the potential (Γ(P, I) >= Γ(P))
        off = UncertaintyParams(
            k=0.1, initial=0.02, max=0.5, goal_max=0.3, floor=0.01, dilate_cost=False, **RULES[rule]
        )
        wo = propagate(cost, res, start, goal, distances=distances, d_max=d_max, uncertainty=off)
        assert wo.path is not None
        assert p.total_potential >= wo.path.total_potential * (1 - 1e-12)


# ---------------------------------------------------------------------- terrain front door


def test_plan_path_errors():
    from roughnav import Terrain

    t = Terrain(np.zeros((40, 40)), 0.1)
    u = UncertaintyParams(k=0.01, max=1.0, goal_max=1.0)
    with pytest.raises(ValueError, match="start .*outside"):
        plan_path(t, (-1.0, 2.0), (2.0, 2.0), uncertainty=u)
    with pytest.raises(ValueError, match="goal .*outside"):
        plan_path(t, (2.0, 2.0), (2.0, 9.0), uncertainty=u)
    # the cost map forbids cells whose disc CD leaves the map: the border
    with pytest.raises(ValueError, match="goal .*forbidden"):
        plan_path(t, (2.0, 2.0), (0.1, 0.1), uncertainty=u)
    p = plan_path(t, (1.2, 1.2), (2.5, 2.0), uncertainty=u)
    assert p.x[0] == pytest.approx(1.2) and p.y[-1] == pytest.approx(2.0)
    assert p.portions == (Portion(0, len(p), frozenset()),)
    tight = UncertaintyParams(k=0.1, initial=0.0, max=0.1, goal_max=0.1)
    with pytest.raises(NoPathError) as err:
        plan_path(t, (1.2, 1.2), (2.5, 2.0), uncertainty=tight)
    assert err.value.reason == "uncertainty" and err.value.wavefront is not None and err.value.expanded > 0
