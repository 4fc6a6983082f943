"""Trajectory planning along a path: planning areas, potential, lattice A* (paper §4).

For each portion of the path found by :func:`roughnav.pathplan.plan_path`:

1. **Planning area** — the cells within ``r_robot + α·I(s)`` of the
   portion's path cells s (I(s) the planned uncertainty there), joined to
   the neighbouring portions' ends and to the configuration the portion
   starts from (:func:`planning_area`).
2. **Potential** — the cost-weighted distance to the portion's end over the
   area, by Dijkstra on the 8-connected grid (paper Fig. 9-a); it is the
   A* heuristic.
3. **Search** — A* over continuous configurations (x, y, θ) reached by the
   controls of :mod:`roughnav.lattice`, states merged by (cell, heading
   bin). An arc counts only if every sample along it (<= res/2 apart) lies
   in the area and has a valid placement; the samples of a batch of
   expanded states (the arcs into them and the arc ends out of them, all
   controls) are checked in one call. In a
   landmark portion the landmark is checked at every sample from the actual
   sensor position: in range, within the pan/tilt limits and in line of
   sight; an arc hidden over a fraction f of its samples costs
   ``(1 + w·f)`` times more, and an arc hidden all along is dropped.
4. **Stop** — inside ``(dx, dy, dθ)`` of the portion's end; when the next
   portion tracks a landmark, the last configuration must see it. The last
   portion reaches q_goal within the goal tolerance; an analytic final
   shot (turn on the spot, straight, turn on the spot — checked like any
   arc) connects to q_goal exactly when it is valid. When the next portion
   tracks a landmark, the end aimed at is the cell of the next portion's
   first path cells (within twice the portion tolerance) nearest to that
   landmark: the region's edge is where the path planner's simplified
   sensor model just sees it, the actual sensor often not.

A failed portion is retried once with a wider area, then raises
:class:`~roughnav.errors.NoPathError` with ``reason="trajectory"``. Every
configuration of the result is placed again exactly before it is returned.

Placements are evaluated **on demand**, lazily: a successor is created when
the end of its arc is valid, and the rest of the arc (inner samples,
landmark visibility) is checked only when the state is popped, so most arcs
are never sampled. Samples whose sensor pose is needed (landmark portions)
go through :func:`~roughnav.placement.place`, the others through
:func:`~roughnav.placement.is_valid` (conservative bounds, then the exact
placement where they don't decide). Precomputing the validity over every
(cell, heading bin) of the planning areas — the paper's preprocessing step
(§4.1) — was measured on the built-in example
(``benchmarks/bench_trajplan.py``, 2026-12-14, 2 cores): over the five
planning areas it checks 1 119 528 configurations in 1.27 s, while the
five on-demand searches check 9 356 configurations and take 0.07 s
altogether (18x less), so on demand is kept. States are continuous, so a
cache keyed by configuration would never hit; none is kept.

Cost of an arc with signed length u, turn on the spot Δθ and samples j:
``(|u|·b + p·|Δθ|) · mean_j Γ̃_j · (1 + w·f)`` with b the backward
penalty (u < 0) or 1, p ``spot_turn_penalty``, Γ̃ the cost map at the
sample's cell (``forbidden_cost`` where the cost map says inf), w the
visibility weight and f the hidden fraction (landmark portions only).
:func:`evaluate_trajectory` recomputes it from a trajectory's
configurations and controls.

References
----------
Paper §4.1 (planning areas), §4.2 (graph search, visibility penalty),
§4.3 (complete trajectory).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav.errors import NoPathError
from roughnav.planning.trajectory.lattice import (
    Controls,
    LatticeParams,
    arc_sample_count,
    control_set,
    heading_bin,
    wrap_angle,
)
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import Landmark, SensorParams
from roughnav.terrain.grid import Terrain

__all__ = [
    "PlanningArea",
    "PortionStats",
    "Trajectory",
    "TrajectoryEvaluation",
    "evaluate_trajectory",
    "plan_trajectory",
    "planning_area",
]


# ---------------------------------------------------------------------- results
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


@dataclass(frozen=True)
class PortionStats:
    """What the search of one portion did.

    Attributes
    ----------
    landmarks : frozenset of str
        Landmarks of the portion (empty: dead reckoning).
    expansions : int
        States expanded (all attempts).
    time : float
        Wall time [s] (all attempts).
    area_cells : int
        Cells of the planning area of the successful attempt.
    retries : int
        0, or 1 when the first area was too narrow.
    cost : float
        Cost of the portion's arcs [m].
    hidden_fraction : float
        Fraction of the portion's arc samples from which its landmark was
        hidden (penalised); 0 in dead-reckoning portions.
    placements : int
        Configurations placed with :func:`~roughnav.placement.place` (those
        whose sensor pose was needed).
    validity_checks : int
        Configurations checked with :func:`~roughnav.placement.is_valid`.
    """

    landmarks: frozenset[str]
    expansions: int
    time: float
    area_cells: int
    retries: int
    cost: float
    hidden_fraction: float
    placements: int
    validity_checks: int = 0


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A planned trajectory of the chassis (paper §4.3).

    Configuration i (``M`` of them) follows arc i-1 (``M - 1`` arcs).

    Attributes
    ----------
    x, y, theta : ndarray of shape (M,)
        Configurations [m, m, rad]; ``theta`` wrapped to [-π, π).
    placement : Placement
        Exact placement of every configuration (all valid).
    landmark : ndarray of str, shape (M,)
        Landmark tracked at each configuration ("" for none: a dead-reckoning
        portion, or hidden there — the penalty was paid).
    pan, tilt : ndarray of shape (M,)
        Sensor pan and tilt [rad] towards the tracked landmark, relative to
        the body (pan from the body's forward axis, positive left; tilt
        positive up); NaN without one.
    distance : ndarray of shape (M,)
        Sensor-landmark distance [m]; NaN without one.
    portion : ndarray of int, shape (M,)
        Index of the path portion each configuration belongs to.
    control : ndarray of int, shape (M - 1,)
        Index of the lattice control of each arc in
        :func:`roughnav.lattice.control_set` order; -1 for arcs of the final
        shot.
    curvature, length, turn : ndarray of shape (M - 1,)
        Each arc: curvature [1/m], signed length [m] (negative: backward),
        heading change of a turn on the spot [rad].
    arc_cost : ndarray of shape (M - 1,)
        Cost of each arc [m] (see the module docstring).
    hidden_fraction : ndarray of shape (M - 1,)
        Fraction of each arc's samples from which its portion's landmark was
        hidden (0 in dead-reckoning portions).
    cost : float
        Total cost [m].
    portions : tuple of PortionStats
    areas : tuple of PlanningArea
        The planning area of each portion (successful attempt), for figures.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    placement: Any
    landmark: NDArray[np.str_]
    pan: NDArray[np.float64]
    tilt: NDArray[np.float64]
    distance: NDArray[np.float64]
    portion: NDArray[np.int64]
    control: NDArray[np.int64]
    curvature: NDArray[np.float64]
    length: NDArray[np.float64]
    turn: NDArray[np.float64]
    arc_cost: NDArray[np.float64]
    hidden_fraction: NDArray[np.float64]
    cost: float
    portions: tuple[PortionStats, ...]
    areas: tuple[PlanningArea, ...] = field(default=())

    def __len__(self) -> int:
        return int(self.x.shape[0])

    @property
    def distance_travelled(self) -> float:
        """Length driven along the arcs [m]."""
        return float(np.abs(self.length).sum())


@dataclass(frozen=True, eq=False)
class TrajectoryEvaluation:
    """A trajectory's arcs re-checked from its configurations and controls alone.

    Attributes
    ----------
    arc_cost : ndarray of shape (M - 1,)
        Recomputed cost of each arc [m].
    hidden_fraction : ndarray of shape (M - 1,)
        Recomputed hidden fraction of each arc.
    valid : ndarray of bool, shape (M - 1,)
        Whether every sample of the arc has a valid placement.
    end_error : ndarray of shape (M - 1,)
        Distance [m] between the arc's end and the next configuration.
    cost : float
        Sum of ``arc_cost`` [m].
    """

    arc_cost: NDArray[np.float64]
    hidden_fraction: NDArray[np.float64]
    valid: NDArray[np.bool_]
    end_error: NDArray[np.float64]
    cost: float


# ---------------------------------------------------------------------- compiled kernels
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
def _hpush(hf, hid, size, f, v):  # pragma: no cover - compiled
    i = size
    hf[i] = f
    hid[i] = v
    while i > 0:
        p = (i - 1) >> 1
        if hf[p] <= hf[i]:
            break
        hf[p], hf[i] = hf[i], hf[p]
        hid[p], hid[i] = hid[i], hid[p]
        i = p
    return size + 1


@njit(cache=True)
def _hpop(hf, hid, size):  # pragma: no cover - compiled
    """Remove the top; the caller reads hf[0], hid[0] first. Returns the new size."""
    size -= 1
    hf[0] = hf[size]
    hid[0] = hid[size]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= size:
            break
        b = a + 1
        c = a
        if b < size and hf[b] < hf[a]:
            c = b
        if hf[i] <= hf[c]:
            break
        hf[c], hf[i] = hf[i], hf[c]
        hid[c], hid[i] = hid[i], hid[c]
        i = c
    return size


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
    size = _hpush(hf, hid, size, 0.0, er * w + ec)
    d2 = math.sqrt(2.0) * res
    while size > 0:
        f = hf[0]
        v = hid[0]
        size = _hpop(hf, hid, size)
        i = v // w
        j = v - i * w
        if done[i, j]:
            continue
        done[i, j] = True
        for di in range(-1, 2):
            for dj in range(-1, 2):
                if di == 0 and dj == 0:
                    continue
                a = i + di
                b = j + dj
                if a < 0 or a >= h or b < 0 or b >= w or not mask[a, b] or done[a, b]:
                    continue
                d = d2 if (di != 0 and dj != 0) else res
                # the robot moving from (a, b) towards (i, j) pays the cost of the cell it enters
                nf = f + d * gamma[i, j]
                if nf < pot[a, b]:
                    pot[a, b] = nf
                    if size >= cap:
                        return pot
                    size = _hpush(hf, hid, size, nf, a * w + b)
    return pot


@njit(cache=True)
def _pop_batch(hf, hid, hsize, closed, best, nkey, k, out):  # pragma: no cover - compiled
    """Pop up to k open states (skipping stale heap entries); mark their keys closed."""
    size = hsize[0]
    n = 0
    while size > 0 and n < k:
        v = hid[0]
        size = _hpop(hf, hid, size)
        key = nkey[v]
        if closed[key] or best[key] != v:
            continue
        closed[key] = True
        out[n] = v
        n += 1
    hsize[0] = size
    return n


@njit(cache=True)
def _repush(ids, g, h, hf, hid, hsize, wh):  # pragma: no cover - compiled
    size = hsize[0]
    for m in range(ids.shape[0]):
        if size >= hf.shape[0]:
            break
        size = _hpush(hf, hid, size, g[ids[m]] + wh * h[m], ids[m])
    hsize[0] = size


@njit(cache=True)
def _relax(
    keys,
    g,
    h,
    ok,
    parent,
    ctrl,
    x,
    y,
    th,
    hidden,
    sees,
    closed,
    best,
    nx,
    ny,
    nth,
    ng,
    npar,
    nctrl,
    nhid,
    nsees,
    nkey,
    nsize,
    hf,
    hid,
    hsize,
    wh,
):  # pragma: no cover - compiled
    """Add the successors that improve on the best state of their (cell, heading bin)."""
    n = nsize[0]
    size = hsize[0]
    cap = nx.shape[0]
    for m in range(keys.shape[0]):
        if not ok[m]:
            continue
        key = keys[m]
        if closed[key]:
            continue
        b = best[key]
        if b >= 0 and ng[b] <= g[m] + 1e-12:
            continue
        if n >= cap or size >= hf.shape[0]:
            break
        nx[n] = x[m]
        ny[n] = y[m]
        nth[n] = th[m]
        ng[n] = g[m]
        npar[n] = parent[m]
        nctrl[n] = ctrl[m]
        nhid[n] = hidden[m]
        nsees[n] = sees[m]
        nkey[n] = key
        best[key] = n
        size = _hpush(hf, hid, size, g[m] + wh * h[m], n)
        n += 1
    nsize[0] = n
    hsize[0] = size


# ---------------------------------------------------------------------- robot / placement glue
def _placement_module() -> Any:
    from roughnav.robot.three_axle import placement

    return placement


def _sensor_limits(robot: Any) -> tuple[float, float, float, float]:
    """(pan_min, pan_max, tilt_min, tilt_max) [rad] of the robot's sensor head, relative to the body."""
    pan = float(robot.sensor_pan_limit)
    return -pan, pan, float(robot.sensor_tilt_min), float(robot.sensor_tilt_max)


def _bounding_radius(robot: Any) -> float:
    return float(robot.bounding_radius)


@dataclass
class _Context:
    """What every arc evaluation of one trajectory plan needs."""

    terrain: Terrain
    gamma: NDArray[np.float64]  # Γ̃ over the whole grid (finite, >= 1)
    robot: Any
    sensor: SensorParams
    params: LatticeParams
    limits: tuple[float, float, float, float]
    landmarks: dict[str, NDArray[np.float64]]  # name -> (3,) position
    placements: int = 0
    checks: int = 0
    calls: int = 0

    def place(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64]) -> Any:
        self.placements += int(x.size)
        self.calls += 1
        return _placement_module().place(self.robot, self.terrain, x, y, th)


@dataclass
class _Placed:
    """Validity of flat samples, with the sensor pose where it was computed."""

    valid: NDArray[np.bool_]
    sensor: NDArray[np.float64]  # (n, 3), NaN where not placed
    axes: NDArray[np.float64]  # (n, 3, 3)


def _check_samples(ctx: _Context, x, y, th, need_sensor: NDArray[np.bool_]) -> _Placed:
    """Validity of flat samples, with the sensor pose of those marked in ``need_sensor``.

    Samples whose sensor pose is wanted (visibility) are placed exactly with
    :func:`~roughnav.placement.place`; the others go through
    :func:`~roughnav.placement.is_valid` (the conservative bounds first when
    ``bounds_precheck``, the exact placement where they don't decide).
    """
    n = x.shape[0]
    valid = np.zeros(n, dtype=bool)
    sensor = np.full((n, 3), np.nan)
    axes = np.full((n, 3, 3), np.nan)
    pm = _placement_module()
    if need_sensor.any():
        idx = np.flatnonzero(need_sensor)
        pl = ctx.place(x[idx], y[idx], th[idx])
        valid[idx] = np.asarray(pl.valid, dtype=bool).reshape(-1)
        sensor[idx] = np.asarray(pl.sensor, dtype=np.float64).reshape(-1, 3)
        axes[idx] = np.asarray(pl.sensor_axes, dtype=np.float64).reshape(-1, 3, 3)
    rest = ~need_sensor
    if rest.any():
        idx = np.flatnonzero(rest)
        ctx.checks += int(idx.size)
        ctx.calls += 1
        valid[idx] = np.asarray(
            pm.is_valid(ctx.robot, ctx.terrain, x[idx], y[idx], th[idx], use_bounds=ctx.params.bounds_precheck),
            dtype=bool,
        ).reshape(-1)
    return _Placed(valid, sensor, axes)


def _sight(
    ctx: _Context,
    sensor: NDArray[np.float64],
    axes: NDArray[np.float64],
    valid: NDArray[np.bool_],
    names: Sequence[str],
) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Which of the landmarks ``names`` each sensor pose sees (see :meth:`SensorModel.sight`)."""
    _, pan, tmin, tmax = ctx.limits
    model = SensorModel(ctx.sensor, pan, tmin, tmax)
    return model.sight(ctx.terrain, sensor, axes, valid, [ctx.landmarks[name] for name in names])


@dataclass
class _Arcs:
    """Samples of a set of arcs and what does not need a placement."""

    xs: NDArray[np.float64]  # (m, n) samples
    ys: NDArray[np.float64]
    ts: NDArray[np.float64]
    real: NDArray[np.bool_]  # (m, n) sample j < count
    alive: NDArray[np.bool_]  # (m,) on the map and inside the area
    base: NDArray[np.float64]  # (m,) cost without the visibility penalty
    count: NDArray[np.int64]


def _arcs(ctx: _Context, area: PlanningArea | None, x0, y0, th0, kappa, length, turn, count) -> _Arcs:
    """Sample arcs from their start configurations (1-D inputs), test the area, cost them (compiled)."""
    t = ctx.terrain
    p = ctx.params
    m = x0.shape[0]
    nmax = int(count.max()) if m else 1
    if area is None:
        mask, r0, c0 = _ALL, 0, 0
    else:
        mask, r0, c0 = area.mask, area.row0, area.col0
    xs = np.empty((m, nmax))
    ys = np.empty((m, nmax))
    ts = np.empty((m, nmax))
    alive = np.empty(m, dtype=np.bool_)
    base = np.empty(m)
    _arc_kernel(
        np.ascontiguousarray(x0, dtype=np.float64),
        np.ascontiguousarray(y0, dtype=np.float64),
        np.ascontiguousarray(th0, dtype=np.float64),
        np.ascontiguousarray(kappa, dtype=np.float64),
        np.ascontiguousarray(length, dtype=np.float64),
        np.ascontiguousarray(turn, dtype=np.float64),
        np.ascontiguousarray(count, dtype=np.int64),
        float(t.origin[0]),
        float(t.origin[1]),
        float(t.resolution),
        ctx.gamma,
        mask,
        int(r0),
        int(c0),
        area is None,
        float(p.backward_penalty),
        float(p.spot_turn_penalty),
        xs,
        ys,
        ts,
        alive,
        base,
    )
    real = np.arange(nmax)[None, :] < count[:, None]
    return _Arcs(xs, ys, ts, real, alive, base, count)


_ALL = np.ones((1, 1), dtype=np.bool_)


@njit(cache=True)
def _arc_kernel(
    x0,
    y0,
    th0,
    kappa,
    length,
    turn,
    count,
    ox,
    oy,
    res,
    gamma,
    mask,
    r0,
    c0,
    whole_map,
    back_pen,
    spot_pen,
    xs,
    ys,
    ts,
    alive,
    base,
):  # pragma: no cover - compiled
    """The samples of :func:`roughnav.lattice.arc_samples` (same formulas), their cells, the area test, the base cost."""
    hgt, wid = gamma.shape
    ah, aw = mask.shape
    nmax = xs.shape[1]
    for a in range(x0.shape[0]):
        n = count[a]
        u = length[a]
        k = kappa[a]
        ok = True
        gsum = 0.0
        for j in range(nmax):
            frac = min(j + 1, n) / n
            s = u * frac
            ks = k * s
            if ks == 0.0:
                sinc = 1.0
            else:
                yv = np.pi * (ks / (2 * np.pi))
                sinc = math.sin(yv) / yv
            chord = s * sinc
            mid = th0[a] + 0.5 * ks
            x = x0[a] + chord * math.cos(mid)
            y = y0[a] + chord * math.sin(mid)
            xs[a, j] = x
            ys[a, j] = y
            ts[a, j] = th0[a] + (turn[a] * frac if u == 0.0 else ks)
            if j >= n:
                continue
            r = int(math.floor((y - oy) / res + 0.5))
            c = int(math.floor((x - ox) / res + 0.5))
            if r < 0 or r >= hgt or c < 0 or c >= wid:
                ok = False
                continue
            if not whole_map:
                lr = r - r0
                lc = c - c0
                if lr < 0 or lr >= ah or lc < 0 or lc >= aw or not mask[lr, lc]:
                    ok = False
            gsum += gamma[r, c]
        alive[a] = ok
        pen = back_pen if u < 0 else 1.0
        base[a] = (abs(u) * pen + spot_pen * abs(turn[a])) * (gsum / n)


def _arc_verdicts(
    ctx: _Context, arcs: _Arcs, sel: NDArray[np.bool_], placed: _Placed, names: Sequence[str]
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """(ok, cost, hidden fraction) of arcs from the checked samples ``sel`` (an (m, n) mask, flat order)."""
    m, n = arcs.xs.shape
    valid = np.zeros((m, n), dtype=bool)
    valid[sel] = placed.valid
    ok = arcs.alive & (valid | ~arcs.real).all(axis=1)
    hidden = np.zeros(m)
    if names:
        seen = np.zeros((m, n), dtype=bool)
        seen[sel] = _sight(ctx, placed.sensor, placed.axes, placed.valid, names)[0]
        nseen = np.where(arcs.real, seen, False).sum(axis=1)
        hidden = 1.0 - nseen / arcs.count
        ok &= nseen > 0
    return ok, arcs.base * (1.0 + ctx.params.visibility_weight * hidden), hidden


def _evaluate_arcs(
    ctx: _Context, area: PlanningArea | None, x0, y0, th0, kappa, length, turn, count, names: Sequence[str]
) -> tuple[_Arcs, NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Check and cost whole arcs, all samples of all arcs in one placement call."""
    arcs = _arcs(ctx, area, x0, y0, th0, kappa, length, turn, count)
    sel = arcs.alive[:, None] & arcs.real
    placed = _check_samples(ctx, arcs.xs[sel], arcs.ys[sel], arcs.ts[sel], np.full(int(sel.sum()), bool(names)))
    ok, cost, hidden = _arc_verdicts(ctx, arcs, sel, placed, names)
    return arcs, ok, cost, hidden


# ---------------------------------------------------------------------- planning area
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
        The path of :func:`roughnav.pathplan.plan_path`.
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


# ---------------------------------------------------------------------- search of one portion
@dataclass
class _PortionResult:
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    th: NDArray[np.float64]
    control: NDArray[np.int64]
    curvature: NDArray[np.float64]
    length: NDArray[np.float64]
    turn: NDArray[np.float64]
    cost: NDArray[np.float64]
    hidden: NDArray[np.float64]
    expansions: int


class _SearchFailed(Exception):
    def __init__(self, why: str, expansions: int, budget: bool = False) -> None:
        super().__init__(why)
        self.why = why
        self.expansions = expansions
        self.budget = budget  # stopped by the expansion or time budget, not by exhausting the area


def _shot_pieces(p: LatticeParams, x, y, th, goal: tuple[float, float, float]):
    """Turn / straight / turn pieces from each (x, y, th) to goal; returns piece arrays and owner index."""
    gx, gy, gth = goal
    dx = gx - x
    dy = gy - y
    dist = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    d1 = wrap_angle(phi - th)
    direction = np.ones_like(x)
    if p.backward:
        back = np.abs(d1) > np.pi / 2
        d1 = np.where(back, wrap_angle(phi + np.pi - th), d1)
        direction = np.where(back, -1.0, 1.0)
    moving = dist > 1e-9
    d1 = np.where(moving, d1, 0.0)
    psi = th + d1
    d2 = wrap_angle(gth - psi)
    a = p.spot_turn_angle
    n1 = np.where(np.abs(d1) > 1e-12, np.ceil(np.abs(d1) / a - 1e-9), 0).astype(np.int64)
    n2 = np.where(moving, np.ceil(dist / p.step - 1e-9), 0).astype(np.int64)
    n3 = np.where(np.abs(d2) > 1e-12, np.ceil(np.abs(d2) / a - 1e-9), 0).astype(np.int64)
    tot = n1 + n2 + n3
    owner = np.repeat(np.arange(x.shape[0]), tot)
    first = np.concatenate([[0], np.cumsum(tot)[:-1]])
    k = np.arange(owner.shape[0]) - first[owner]
    o1, o2 = n1[owner], n2[owner]
    in1 = k < o1
    in2 = (k >= o1) & (k < o1 + o2)
    i1 = k.astype(np.float64)
    i2 = (k - o1).astype(np.float64)
    i3 = (k - o1 - o2).astype(np.float64)
    safe = lambda v: np.maximum(v, 1)  # noqa: E731
    step1 = d1[owner] / safe(n1[owner])
    step2 = direction[owner] * dist[owner] / safe(n2[owner])
    step3 = d2[owner] / safe(n3[owner])
    cx = np.where(in1, x[owner], np.where(in2, x[owner] + i2 * step2 * np.cos(psi[owner]), gx))
    cy = np.where(in1, y[owner], np.where(in2, y[owner] + i2 * step2 * np.sin(psi[owner]), gy))
    cth = np.where(in1, th[owner] + i1 * step1, np.where(in2, psi[owner], psi[owner] + i3 * step3))
    length = np.where(in2, step2, 0.0)
    turn = np.where(in1, step1, np.where(in2, 0.0, step3))
    return cx, cy, cth, length, turn, owner, tot


def _search_portion(
    ctx: _Context,
    area: PlanningArea,
    controls: Controls,
    q0: tuple[float, float, float],
    target: tuple[float, float, float],
    tol: tuple[float, float, float],
    names: Sequence[str],
    next_names: Sequence[str],
    final: bool,
    deadline: float = math.inf,
) -> _PortionResult:
    """Lazy A* over (x, y, θ) merged by (cell, heading bin), until ``deadline`` (``time.perf_counter()``).

    A successor is created when the end of its arc is valid; the rest of
    the arc (inner samples, landmark visibility) is checked when the state
    is popped — an invalid arc is dropped then, a partly hidden one goes
    back into the queue with its penalty (lazy A*: most successors are never
    popped, so most arcs are never sampled). The arcs to validate and the
    arc ends of the next successors share one placement call per batch.
    """
    t = ctx.terrain
    p = ctx.params
    bins = int(p.heading_bins)
    ah, aw = area.mask.shape
    nkeys = ah * aw * bins
    nctl = len(controls)
    cap = int(min(p.max_expansions, 2_000_000) * nctl + 16)
    nx = np.empty(cap)
    ny = np.empty(cap)
    nth = np.empty(cap)
    ng = np.empty(cap)
    npar = np.empty(cap, dtype=np.int64)
    nctrl = np.empty(cap, dtype=np.int64)
    nhid = np.zeros(cap)
    nsees = np.empty(cap, dtype=np.bool_)
    nkey = np.empty(cap, dtype=np.int64)
    nval = np.zeros(cap, dtype=np.bool_)
    nsize = np.zeros(1, dtype=np.int64)
    hf = np.empty(2 * cap)  # room for the lazy states pushed back with their penalty
    hid = np.empty(2 * cap, dtype=np.int64)
    hsize = np.zeros(1, dtype=np.int64)
    closed = np.zeros(nkeys, dtype=np.bool_)
    best = np.full(nkeys, -1, dtype=np.int64)
    out = np.empty(int(p.batch), dtype=np.int64)
    tx, ty, tth = target
    dxt, dyt, dtt = tol
    wh = p.heuristic_weight
    sweep = _bounding_radius(ctx.robot)

    def keys_of(x, y, th):
        r, c = t.nearest_cell(x, y)
        lr = np.clip(r - area.row0, 0, ah - 1)
        lc = np.clip(c - area.col0, 0, aw - 1)
        return (lr * aw + lc) * bins + heading_bin(th, bins), area.potential[lr, lc]

    def in_box(x, y, th):
        return (np.abs(x - tx) <= dxt) & (np.abs(y - ty) <= dyt) & (np.abs(wrap_angle(th - tth)) <= dtt)

    # the start state
    x0 = np.array([q0[0]])
    y0 = np.array([q0[1]])
    th0 = np.array([q0[2]])
    k0, h0 = keys_of(x0, y0, th0)
    s0 = np.ones(1, dtype=bool)
    if next_names and bool(in_box(x0, y0, th0)[0]):
        pl = _check_samples(ctx, x0, y0, th0, np.ones(1, dtype=bool))
        s0 = _sight(ctx, pl.sensor, pl.axes, pl.valid, next_names)[0]
    elif next_names:
        s0 = np.zeros(1, dtype=bool)
    _relax(
        k0,
        np.zeros(1),
        h0,
        np.ones(1, dtype=bool),
        np.full(1, -1, dtype=np.int64),
        np.full(1, -1, dtype=np.int64),
        x0,
        y0,
        th0,
        np.zeros(1),
        s0,
        closed,
        best,
        nx,
        ny,
        nth,
        ng,
        npar,
        nctrl,
        nhid,
        nsees,
        nkey,
        nsize,
        hf,
        hid,
        hsize,
        wh,
    )
    nval[0] = True
    expansions = 0
    t0 = time.perf_counter()
    shot = None
    sol = -1
    while True:
        # 1) pop the best open states
        n = _pop_batch(hf, hid, hsize, closed, best, nkey, int(p.batch), out)
        if n == 0:
            raise _SearchFailed("the lattice search exhausted the planning area", expansions)
        ids = out[:n].copy()
        bx, by, bth = nx[ids], ny[ids], nth[ids]
        lazy = ~nval[ids]
        # 2) one sample set: the whole arcs into the lazy states, and every arc end out of every popped state
        pid = npar[ids[lazy]]
        ctl_in = nctrl[ids[lazy]]
        arcs_in = _arcs(
            ctx,
            area,
            nx[pid],
            ny[pid],
            nth[pid],
            controls.curvature[ctl_in],
            controls.length[ctl_in],
            controls.turn[ctl_in],
            controls.samples[ctl_in],
        )
        sel_in = arcs_in.alive[:, None] & arcs_in.real
        arcs_out = _arcs(
            ctx,
            area,
            np.repeat(bx, nctl),
            np.repeat(by, nctl),
            np.repeat(bth, nctl),
            np.tile(controls.curvature, n),
            np.tile(controls.length, n),
            np.tile(controls.turn, n),
            np.tile(controls.samples, n),
        )
        ex = arcs_out.xs[np.arange(n * nctl), arcs_out.count - 1]
        ey = arcs_out.ys[np.arange(n * nctl), arcs_out.count - 1]
        eth = arcs_out.ts[np.arange(n * nctl), arcs_out.count - 1]
        keys, hh = keys_of(ex, ey, eth)
        out_ok = arcs_out.alive & np.isfinite(hh) & ~closed[keys]
        box = in_box(ex, ey, eth) & out_ok
        n_in = int(sel_in.sum())
        placed = _check_samples(
            ctx,
            np.concatenate([arcs_in.xs[sel_in], ex[out_ok]]),
            np.concatenate([arcs_in.ys[sel_in], ey[out_ok]]),
            np.concatenate([arcs_in.ts[sel_in], eth[out_ok]]),
            np.concatenate([np.full(n_in, bool(names)), box[out_ok] & bool(next_names)]),
        )
        # 3) verdicts on the lazy states: dropped, penalised (back into the queue) or confirmed
        keep = np.ones(n, dtype=bool)
        if lazy.any():
            ok, cost, hidden = _arc_verdicts(
                ctx, arcs_in, sel_in, _Placed(placed.valid[:n_in], placed.sensor[:n_in], placed.axes[:n_in]), names
            )
            lz = ids[lazy]
            keep_lz = ok.copy()
            g_new = ng[pid] + cost
            raised = ok & (g_new > ng[lz] + 1e-12)
            nval[lz] = True
            nhid[lz] = hidden
            ng[lz] = np.where(ok, g_new, ng[lz])
            drop = lz[~ok]
            best[nkey[drop]] = -1
            closed[nkey[drop]] = False
            back = lz[raised]
            closed[nkey[back]] = False
            _repush(back, ng, area.potential.reshape(-1)[(nkey[back] // bins)], hf, hid, hsize, wh)
            keep_lz &= ~raised
            keep[lazy] = keep_lz
        expansions += int(keep.sum())
        # 4) goal test on the confirmed states, in priority order
        at = keep & in_box(bx, by, bth) & nsees[ids]
        if at.any():
            sol = int(ids[np.argmax(at)])
            break
        # 5) analytic final shot from the confirmed states near q_goal
        if final and p.final_shot and p.spot_turn:
            near = keep & (np.hypot(bx - tx, by - ty) <= p.final_shot_radius)
            if near.any():
                cand = np.flatnonzero(near)
                cx, cy, cth, cl, ct, owner, tot = _shot_pieces(p, bx[cand], by[cand], bth[cand], target)
                if owner.size:
                    cnt = arc_sample_count(cl, ct, t.resolution, sweep)
                    arcs, ok, cost, hidden = _evaluate_arcs(
                        ctx, area, cx, cy, cth, np.zeros_like(cl), cl, ct, cnt, names
                    )
                    okshot = np.ones(cand.shape[0], dtype=bool)
                    np.logical_and.at(okshot, owner, ok)
                    okshot &= tot > 0
                    if okshot.any():
                        total = np.zeros(cand.shape[0])
                        np.add.at(total, owner, cost)
                        total = np.where(okshot, ng[ids[cand]] + total, np.inf)
                        w = int(np.argmin(total))
                        sel = owner == w
                        last = arcs.count[sel] - 1
                        rows = np.flatnonzero(sel)
                        shot = (
                            cl[sel],
                            ct[sel],
                            cost[sel],
                            hidden[sel],
                            arcs.xs[rows, last],
                            arcs.ys[rows, last],
                            arcs.ts[rows, last],
                        )
                        sol = int(ids[cand[w]])
                        break
        if expansions >= p.max_expansions:
            raise _SearchFailed(
                f"the lattice search hit its budget of {p.max_expansions} expansions", expansions, budget=True
            )
        if time.perf_counter() > deadline:
            raise _SearchFailed(
                f"trajectory planning hit its time budget of {p.time_budget:g} s", expansions, budget=True
            )
        # 6) successors of the confirmed states whose arc end is valid
        end_valid = np.zeros(n * nctl, dtype=bool)
        end_valid[out_ok] = placed.valid[n_in:]
        seen = np.ones(n * nctl, dtype=bool)
        if next_names:
            seen[:] = False
            idx = np.flatnonzero(out_ok)
            sub = box[out_ok]
            if sub.any():
                s_ok = _sight(
                    ctx, placed.sensor[n_in:][sub], placed.axes[n_in:][sub], placed.valid[n_in:][sub], next_names
                )[0]
                seen[idx[sub]] = s_ok
        succ_ok = end_valid & np.repeat(keep, nctl)
        g = np.repeat(ng[ids], nctl) + arcs_out.base
        _relax(
            keys,
            g,
            hh,
            succ_ok,
            np.repeat(ids, nctl),
            np.tile(np.arange(nctl, dtype=np.int64), n),
            ex,
            ey,
            eth,
            np.zeros(n * nctl),
            seen,
            closed,
            best,
            nx,
            ny,
            nth,
            ng,
            npar,
            nctrl,
            nhid,
            nsees,
            nkey,
            nsize,
            hf,
            hid,
            hsize,
            wh,
        )
    # 7) chain back
    chain = []
    v = sol
    while v >= 0:
        chain.append(v)
        v = int(npar[v])
    chain = np.asarray(chain[::-1], dtype=np.int64)
    arcs_idx = chain[1:]
    ctl = nctrl[arcs_idx]
    xs, ys, ths = nx[chain], ny[chain], nth[chain]
    cost = np.diff(ng[chain])
    hidden = nhid[arcs_idx]
    res = _PortionResult(
        xs,
        ys,
        ths,
        ctl.copy(),
        controls.curvature[ctl],
        controls.length[ctl],
        controls.turn[ctl],
        cost,
        hidden,
        expansions,
    )
    if shot is not None:
        cl, ct, sc, sh, ex, ey, eth = shot
        res = _PortionResult(
            np.concatenate([xs, ex]),
            np.concatenate([ys, ey]),
            np.concatenate([ths, eth]),
            np.concatenate([res.control, np.full(cl.shape, -1, dtype=np.int64)]),
            np.concatenate([res.curvature, np.zeros_like(cl)]),
            np.concatenate([res.length, cl]),
            np.concatenate([res.turn, ct]),
            np.concatenate([cost, sc]),
            np.concatenate([hidden, sh]),
            expansions,
        )
    return res


def _end_heading(path: Any, idx: int, res: float) -> float:
    n = len(path.cells)
    m = max(1, int(math.ceil(0.5 / res)))
    a = max(0, idx - m)
    b = min(n - 1, idx + m)
    if b == a:
        return 0.0
    return float(math.atan2(path.y[b] - path.y[a], path.x[b] - path.x[a]))


# ---------------------------------------------------------------------- front door
def plan_trajectory(
    terrain: Terrain,
    costmap: Any,
    robot: Any,
    path: Any,
    q_start: Sequence[float],
    q_goal: Sequence[float],
    landmarks: Sequence[Landmark] = (),
    *,
    sensor: SensorParams = SensorParams(),
    params: LatticeParams = LatticeParams(),
) -> Trajectory:
    """Plan a trajectory of the chassis along a path (paper §4).

    Parameters
    ----------
    terrain : Terrain
    costmap : CostMap or ndarray of shape (H, W)
        Cost map of the terrain (its ``cost`` layer is used).
    robot : Robot
    path : Path
        The path of :func:`roughnav.pathplan.plan_path`, with its portions.
    q_start, q_goal : sequence of 3 float
        Start and goal configurations ``(x [m], y [m], θ [rad])``.
    landmarks : sequence of Landmark
        The landmarks named in the path's portions.
    sensor : SensorParams
        Range and occlusion margin of the landmark sensor (its position and
        pan/tilt limits come from the robot's placement).
    params : LatticeParams

    Returns
    -------
    Trajectory

    Raises
    ------
    NoPathError
        ``reason="trajectory"`` with ``portion=k`` when portion k cannot be
        followed even with a wider area, or when q_start or q_goal has no
        valid placement; ``reason="budget"`` with ``portion=k`` when the
        search of the wider area ran out of its expansion or time budget.
    ValueError
        If a portion names a landmark that is not given.
    RuntimeError
        If a returned configuration fails its exact re-placement (a bug).

    Notes
    -----
    Memory per portion: 9 bytes per (cell of the area's bounding box,
    heading bin) for the state tables, and about 100 bytes per possible
    state (``max_expansions`` × number of controls), e.g. 6 MB + 24 MB for a
    100 x 100-cell box with the defaults. The search runs on
    ``params.search_threads`` numba threads (restored afterwards).

    References
    ----------
    Paper §4.1–4.3.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot, cost_map, CostParams, plan_path
    >>> t = Terrain(np.zeros((40, 80)), 0.1)
    >>> cm = cost_map(t, CostParams())
    >>> path = plan_path(t, (1.5, 2.0), (6.5, 2.0), costmap=cm)
    >>> tr = plan_trajectory(t, cm, Robot(), path, (1.5, 2.0, 0.0), (6.5, 2.0, 0.0))
    >>> bool(tr.placement.valid.all()), round(float(tr.x[-1]), 3), round(float(tr.y[-1]), 3)
    (True, 6.5, 2.0)
    """
    qs = tuple(float(v) for v in q_start)
    qg = tuple(float(v) for v in q_goal)
    if len(qs) != 3 or len(qg) != 3:
        raise ValueError("q_start and q_goal must be (x, y, theta)")
    threads = numba.get_num_threads()
    if params.search_threads:
        numba.set_num_threads(min(int(params.search_threads), numba.config.NUMBA_NUM_THREADS))
    try:
        return _plan_trajectory(terrain, costmap, robot, path, qs, qg, landmarks, sensor, params)
    finally:
        numba.set_num_threads(threads)


def _plan_trajectory(
    terrain: Terrain,
    costmap: Any,
    robot: Any,
    path: Any,
    qs: tuple[float, float, float],
    qg: tuple[float, float, float],
    landmarks: Sequence[Landmark],
    sensor: SensorParams,
    params: LatticeParams,
) -> Trajectory:
    pm = _placement_module()
    by_name = {lm.name: np.asarray(lm.position(terrain), dtype=np.float64) for lm in landmarks}
    for k, por in enumerate(path.portions):
        missing = sorted(set(por.landmarks) - set(by_name))
        if missing:
            raise ValueError(f"portion {k} of the path tracks landmarks {missing} that are not given")
    nport = len(path.portions)
    for which, q, k in (("q_start", qs, 0), ("q_goal", qg, nport - 1)):
        pl = pm.place(robot, terrain, np.array([q[0]]), np.array([q[1]]), np.array([q[2]]))
        if not bool(np.asarray(pl.valid).reshape(-1)[0]):
            why = _reason_text(np.asarray(pl.reason).reshape(-1)[0], pm)
            raise NoPathError(
                f"{which} ({q[0]:g}, {q[1]:g}, {math.degrees(q[2]):.1f} deg) has no valid placement: {why}",
                reason="trajectory",
                portion=k,
            )
    cost = np.asarray(getattr(costmap, "cost", costmap), dtype=np.float64)
    # one wall-time budget for every portion and retry of this trajectory
    deadline = time.perf_counter() + params.time_budget
    ctx = _Context(
        terrain, _gamma_tilde(cost, params.forbidden_cost), robot, sensor, params, _sensor_limits(robot), by_name
    )
    r_robot = _bounding_radius(robot)
    controls = control_set(params, terrain.resolution, r_robot)
    pieces: list[_PortionResult] = []
    stats: list[PortionStats] = []
    areas: list[PlanningArea] = []
    q = qs
    for k, por in enumerate(path.portions):
        final = k == nport - 1
        names = tuple(sorted(por.landmarks))
        next_names = () if final else tuple(sorted(path.portions[k + 1].landmarks))
        if final:
            target, tol, end_xy = qg, params.goal_tolerance, (qg[0], qg[1])
        else:
            e = min(por.end, len(path.cells) - 1)
            if next_names:
                # aim inside the next landmark's region: its edge is where the path planner's simplified
                # sensor model just sees the landmark; take the cell nearest to the landmark among the
                # next portion's first cells (within the portion tolerance of its start)
                nxt = path.portions[k + 1]
                reach = int(math.ceil(2 * min(params.portion_tolerance[:2]) / terrain.resolution))
                cand = np.arange(e, min(e + reach, nxt.end - 1, len(path.cells) - 1) + 1)
                lpos = np.array([by_name[nm][:2] for nm in next_names])
                dl = np.hypot(path.x[cand][:, None] - lpos[None, :, 0], path.y[cand][:, None] - lpos[None, :, 1])
                e = int(cand[np.argmin(dl.min(axis=1))])
            target = (float(path.x[e]), float(path.y[e]), _end_heading(path, e, terrain.resolution))
            tol, end_xy = params.portion_tolerance, (target[0], target[1])
        t0 = time.perf_counter()
        placed0, checked0 = ctx.placements, ctx.checks
        expansions = 0
        result = None
        why = ""
        out_of_budget = False
        for attempt in range(2):
            widen = 1.0 if attempt == 0 else params.area_retry_factor
            area = planning_area(
                terrain, cost, path, k, r_robot, params=params, widen=widen, start_xy=(q[0], q[1]), end_xy=end_xy
            )
            try:
                result = _search_portion(ctx, area, controls, q, target, tol, names, next_names, final, deadline)
                expansions += result.expansions
                break
            except _SearchFailed as exc:
                expansions += exc.expansions
                why = exc.why
                out_of_budget = exc.budget
        if result is None:
            # the wider attempt decides: out of budget there is "budget", an exhausted area "trajectory"
            raise NoPathError(
                f"trajectory planning failed on portion {k} of {nport} "
                f"({'landmarks ' + ', '.join(names) if names else 'dead reckoning'}): {why}, "
                f"also with an area {params.area_retry_factor:g}x wider",
                reason="budget" if out_of_budget else "trajectory",
                portion=k,
                expanded=expansions,
            )
        areas.append(area)
        hid = float(result.hidden.mean()) if result.hidden.size else 0.0
        stats.append(
            PortionStats(
                frozenset(names),
                expansions,
                time.perf_counter() - t0,
                area.cells,
                attempt,
                float(result.cost.sum()),
                hid,
                ctx.placements - placed0,
                ctx.checks - checked0,
            )
        )
        pieces.append(result)
        q = (float(result.x[-1]), float(result.y[-1]), float(result.th[-1]))
    return _assemble(ctx, pieces, stats, areas, path)


def _reason_text(reason: Any, pm: Any) -> str:
    """The names of the failed placement constraints, e.g. ``"TILT|STABILITY"``."""
    try:
        flag = pm.Reason(int(reason))
        return flag.name or str(int(reason))
    except Exception:
        return f"reason flags {int(reason)}"


def _assemble(
    ctx: _Context, pieces: list[_PortionResult], stats: list[PortionStats], areas: list[PlanningArea], path: Any
) -> Trajectory:
    xs = [pieces[0].x[:1]]
    ys = [pieces[0].y[:1]]
    ths = [pieces[0].th[:1]]
    portion = [np.zeros(1, dtype=np.int64)]
    for k, pr in enumerate(pieces):
        xs.append(pr.x[1:])
        ys.append(pr.y[1:])
        ths.append(pr.th[1:])
        portion.append(np.full(pr.x.shape[0] - 1, k, dtype=np.int64))
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    th = wrap_angle(np.concatenate(ths))
    por = np.concatenate(portion)
    cat = lambda name: np.concatenate([getattr(p, name) for p in pieces])  # noqa: E731
    # every configuration placed again, exactly
    pl = ctx.place(x, y, th)
    valid = np.asarray(pl.valid, dtype=bool).reshape(-1)
    if not valid.all():
        bad = np.flatnonzero(~valid)
        raise RuntimeError(
            f"internal error: {bad.size} planned configurations fail their exact placement "
            f"(first at index {bad[0]}: ({x[bad[0]]:.3f}, {y[bad[0]]:.3f}, {th[bad[0]]:.3f}))"
        )
    m = x.shape[0]
    lm_name = np.full(m, "", dtype=object)
    pan = np.full(m, np.nan)
    tilt = np.full(m, np.nan)
    dist = np.full(m, np.nan)
    for k, p in enumerate(path.portions):  # one vectorised sight test per portion
        names = tuple(sorted(p.landmarks))
        sel = np.flatnonzero(por == k)
        if not names or sel.size == 0:
            continue
        vis, idx, d, pa, ti = _sight(
            ctx, np.asarray(pl.sensor)[sel], np.asarray(pl.sensor_axes)[sel], valid[sel], names
        )
        nm = np.asarray(names, dtype=object)
        lm_name[sel[vis]] = nm[idx[vis]]
        pan[sel] = pa
        tilt[sel] = ti
        dist[sel] = d
    arc_cost = cat("cost")
    return Trajectory(
        x=x,
        y=y,
        theta=th,
        placement=pl,
        landmark=lm_name.astype(str),
        pan=pan,
        tilt=tilt,
        distance=dist,
        portion=por,
        control=cat("control"),
        curvature=cat("curvature"),
        length=cat("length"),
        turn=cat("turn"),
        arc_cost=arc_cost,
        hidden_fraction=cat("hidden"),
        cost=float(arc_cost.sum()),
        portions=tuple(stats),
        areas=tuple(areas),
    )


def evaluate_trajectory(
    terrain: Terrain,
    costmap: Any,
    robot: Any,
    trajectory: Trajectory,
    landmarks: Sequence[Landmark],
    path: Any,
    *,
    sensor: SensorParams = SensorParams(),
    params: LatticeParams = LatticeParams(),
) -> TrajectoryEvaluation:
    """Re-check a trajectory's arcs from its configurations and controls alone.

    Each arc is sampled again from configuration i with its curvature,
    length and turn, placed exactly, checked for visibility of its
    portion's landmarks and costed as in the search (without the planning
    area restriction).

    Parameters
    ----------
    terrain, costmap, robot, landmarks, sensor, params
        As given to :func:`plan_trajectory`.
    trajectory : Trajectory
    path : Path
        The path whose portions name the landmarks.

    Returns
    -------
    TrajectoryEvaluation
    """
    cost = np.asarray(getattr(costmap, "cost", costmap), dtype=np.float64)
    by_name = {lm.name: np.asarray(lm.position(terrain), dtype=np.float64) for lm in landmarks}
    ctx = _Context(
        terrain, _gamma_tilde(cost, params.forbidden_cost), robot, sensor, params, _sensor_limits(robot), by_name
    )
    tr = trajectory
    na = tr.x.shape[0] - 1
    cnt = arc_sample_count(tr.length, tr.turn, terrain.resolution, _bounding_radius(robot))
    arc_cost = np.zeros(na)
    hidden = np.zeros(na)
    valid = np.zeros(na, dtype=bool)
    ex = np.zeros(na)
    ey = np.zeros(na)
    for k, p in enumerate(path.portions):  # arcs grouped by portion: one evaluation each
        sel = np.flatnonzero(tr.portion[1:] == k)
        if sel.size == 0:
            continue
        arcs, ok, c, hid = _evaluate_arcs(
            ctx,
            None,
            tr.x[sel],
            tr.y[sel],
            tr.theta[sel],
            tr.curvature[sel],
            tr.length[sel],
            tr.turn[sel],
            cnt[sel],
            tuple(sorted(p.landmarks)),
        )
        arc_cost[sel] = c
        hidden[sel] = hid
        valid[sel] = ok
        ex[sel] = arcs.xs[np.arange(sel.size), arcs.count - 1]
        ey[sel] = arcs.ys[np.arange(sel.size), arcs.count - 1]
    err = np.hypot(ex - tr.x[1:], ey - tr.y[1:])
    return TrajectoryEvaluation(arc_cost, hidden, valid, err, float(arc_cost.sum()))
