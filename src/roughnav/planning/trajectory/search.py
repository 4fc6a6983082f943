"""The lattice A* of one portion of the path (paper §4.2).

A* over continuous configurations (x, y, θ) reached by the controls of
:mod:`~roughnav.planning.trajectory.lattice`, states merged by (cell,
heading bin), inside the portion's planning area and guided by its potential
(:mod:`~roughnav.planning.trajectory.area`). An arc counts only if every
sample along it (<= res/2 apart) lies in the area and has a valid placement
of the chassis (:class:`~roughnav.robot.chassis.Chassis`); the samples of a
batch of expanded states (the arcs into them and the arc ends out of them,
all controls) are checked in one call. In a landmark portion the landmark is
checked at every sample from the actual sensor position
(:meth:`~roughnav.sensing.sensor.SensorModel.sight`): in range, within the
pan/tilt limits and in line of sight; an arc hidden over a fraction f of its
samples costs ``(1 + w·f)`` times more, and an arc hidden all along is
dropped.

The search stops inside ``(dx, dy, dθ)`` of the portion's end; when the next
portion tracks a landmark, the last configuration must see it. In the last
portion an analytic final shot (turn on the spot, straight, turn on the spot
— checked like any arc) connects to q_goal exactly when it is valid.

Placements are evaluated **on demand**, lazily: a successor is created when
the end of its arc is valid, and the rest of the arc (inner samples,
landmark visibility) is checked only when the state is popped, so most arcs
are never sampled. Samples whose sensor pose is needed (landmark portions)
go through :meth:`Chassis.place <roughnav.robot.chassis.Chassis.place>`,
the others through :meth:`Chassis.is_valid
<roughnav.robot.chassis.Chassis.is_valid>` (for the three-axle rover:
conservative bounds, then the exact placement where they don't decide).
Precomputing the validity over every (cell, heading bin) of the planning
areas — the paper's preprocessing step (§4.1) — checks about a hundred
times more configurations and takes longer than the on-demand searches
(``benchmarks/bench_trajplan.py``, recorded in ``benchmarks/results-*.md``),
so on demand is kept. States are continuous, so a cache keyed by
configuration would never hit; none is kept.

Cost of an arc with signed length u, turn on the spot Δθ and samples j:
``(|u|·b + p·|Δθ|) · mean_j Γ̃_j · (1 + w·f)`` with b the backward
penalty (u < 0) or 1, p ``spot_turn_penalty``, Γ̃ the cost map at the
sample's cell (``forbidden_cost`` where the cost map says inf), w the
visibility weight and f the hidden fraction (landmark portions only).

References
----------
Paper §4.2 (graph search, visibility penalty).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav._kernels.clock import budget_cpu_clock
from roughnav._kernels.grid import cell_of
from roughnav._kernels.heap import heap_pop, heap_push
from roughnav.planning.trajectory.area import PlanningArea, _gamma_tilde
from roughnav.planning.trajectory.lattice import Controls, LatticeParams, arc_sample_count, heading_bin, wrap_angle
from roughnav.robot.chassis import Chassis, ChassisPlacement
from roughnav.sensing.sensor import SensorModel, Sight
from roughnav.sensing.visibility import SensorParams
from roughnav.terrain.grid import Terrain

__all__: list[str] = []

# Names this module held before trajectory planning was split (the layout commit's
# ``roughnav.planning.trajectory.search``); they live in ``api`` now and are read from
# there on first use (``api`` imports this module, so not at import time).
_MOVED_TO_API = frozenset(
    {"PortionStats", "Trajectory", "TrajectoryEvaluation", "evaluate_trajectory", "plan_trajectory"}
)


def __getattr__(name: str) -> Any:
    if name in _MOVED_TO_API:
        from roughnav.planning.trajectory import api

        return getattr(api, name)
    if name == "planning_area":
        from roughnav.planning.trajectory.area import planning_area

        return planning_area
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------- compiled kernels of the search
@njit(cache=True)
def _pop_batch(hf, hid, hsize, closed, best, nkey, k, out):  # pragma: no cover - compiled
    """Pop up to k open states (skipping stale heap entries); mark their keys closed."""
    size = hsize[0]
    n = 0
    while size > 0 and n < k:
        v = hid[0]
        heap_pop(hf, hid, size)
        size -= 1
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
        heap_push(hf, hid, size, g[ids[m]] + wh * h[m], ids[m])
        size += 1
    hsize[0] = size


@njit(cache=True)
def _relax(cand, closed, best, nodes, nsize, hf, hid, hsize, wh):  # pragma: no cover - compiled
    """Add the successors that improve on the best state of their (cell, heading bin).

    ``cand`` holds the candidates' keys, costs, heuristics, ok flags, parents, controls, x, y, θ,
    hidden fractions and sight flags; ``nodes`` the state table (x, y, θ, cost, parent, control,
    hidden fraction, sight flag, key) they are added to.
    """
    keys, g, h, ok, parent, ctrl, x, y, th, hidden, sees = cand
    nx, ny, nth, ng, npar, nctrl, nhid, nsees, nkey = nodes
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
        heap_push(hf, hid, size, g[m] + wh * h[m], n)
        size += 1
        n += 1
    nsize[0] = n
    hsize[0] = size


# ---------------------------------------------------------------------- chassis glue
@dataclass
class _Context:
    """What every arc evaluation of one trajectory plan needs."""

    terrain: Terrain
    gamma: NDArray[np.float64]  # Γ̃ over the whole grid (finite, >= 1)
    chassis: Chassis
    sensor: SensorModel
    params: LatticeParams
    landmarks: dict[str, NDArray[np.float64]]  # name -> (3,) position
    placements: int = 0
    checks: int = 0
    calls: int = 0

    @classmethod
    def of(
        cls,
        terrain: Terrain,
        cost: NDArray[np.float64],
        chassis: Chassis,
        sensor: SensorParams,
        params: LatticeParams,
        landmarks: dict[str, NDArray[np.float64]],
    ) -> _Context:
        """The context of a plan on ``terrain`` with the cost array ``cost`` (Γ >= 1, inf forbidden)."""
        gamma = _gamma_tilde(cost, params.forbidden_cost)
        return cls(terrain, gamma, chassis, SensorModel.of(sensor, chassis), params, landmarks)

    def place(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64]) -> ChassisPlacement:
        """Place the chassis exactly at flat configurations (counted in ``placements``)."""
        self.placements += int(x.size)
        self.calls += 1
        return self.chassis.place(self.terrain, x, y, th)


@dataclass
class _Placed:
    """Validity of flat samples, with the sensor pose where it was computed."""

    valid: NDArray[np.bool_]
    sensor: NDArray[np.float64]  # (n, 3), NaN where not placed
    axes: NDArray[np.float64]  # (n, 3, 3)


def _check_samples(ctx: _Context, x, y, th, need_sensor: NDArray[np.bool_]) -> _Placed:
    """Validity of flat samples, with the sensor pose of those marked in ``need_sensor``.

    Samples whose sensor pose is wanted (visibility) are placed exactly with
    the chassis' ``place``; the others go through its ``is_valid`` (with
    the conservative pre-check first when ``bounds_precheck``).
    """
    n = x.shape[0]
    valid = np.zeros(n, dtype=bool)
    sensor = np.full((n, 3), np.nan)
    axes = np.full((n, 3, 3), np.nan)
    if need_sensor.any():
        idx = np.flatnonzero(need_sensor)
        pl = ctx.place(x[idx], y[idx], th[idx])
        valid[idx] = np.asarray(pl.valid, dtype=bool).reshape(-1)
        axes[idx] = np.asarray(pl.sensor_axes, dtype=np.float64).reshape(-1, 3, 3)
        sensor[idx] = ctx.sensor.position(np.asarray(pl.origin).reshape(-1, 3), axes[idx])
    rest = ~need_sensor
    if rest.any():
        idx = np.flatnonzero(rest)
        ctx.checks += int(idx.size)
        ctx.calls += 1
        valid[idx] = np.asarray(
            ctx.chassis.is_valid(ctx.terrain, x[idx], y[idx], th[idx], use_bounds=ctx.params.bounds_precheck),
            dtype=bool,
        ).reshape(-1)
    return _Placed(valid, sensor, axes)


def _sight(
    ctx: _Context,
    sensor: NDArray[np.float64],
    axes: NDArray[np.float64],
    valid: NDArray[np.bool_],
    names: Sequence[str],
) -> Sight:
    """Which of the landmarks ``names`` each sensor pose sees (see :meth:`SensorModel.sight`)."""
    return ctx.sensor.sight(ctx.terrain, sensor, axes, valid, [ctx.landmarks[name] for name in names])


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
    settings = np.array(
        [
            float(t.origin[0]),
            float(t.origin[1]),
            float(t.resolution),
            int(r0),
            int(c0),
            1.0 if area is None else 0.0,
            float(p.backward_penalty),
            float(p.spot_turn_penalty),
        ]
    )
    _arc_kernel(
        np.ascontiguousarray(x0, dtype=np.float64),
        np.ascontiguousarray(y0, dtype=np.float64),
        np.ascontiguousarray(th0, dtype=np.float64),
        np.ascontiguousarray(kappa, dtype=np.float64),
        np.ascontiguousarray(length, dtype=np.float64),
        np.ascontiguousarray(turn, dtype=np.float64),
        np.ascontiguousarray(count, dtype=np.int64),
        settings,
        ctx.gamma,
        mask,
        xs,
        ys,
        ts,
        alive,
        base,
    )
    real = np.arange(nmax)[None, :] < count[:, None]
    return _Arcs(xs, ys, ts, real, alive, base, count)


_ALL = np.ones((1, 1), dtype=np.bool_)
# Scalar settings of the arc kernel, in one float64 vector: grid origin [m], resolution [m], the
# area's corner cell (row, column), 1 to ignore the area (whole map), the backward penalty and
# the spot-turn penalty [m/rad].
_A_OX, _A_OY, _A_RES, _A_R0, _A_C0, _A_WHOLE, _A_BACK, _A_SPOT = range(8)


@njit(cache=True)
def _arc_kernel(
    x0, y0, th0, kappa, length, turn, count, settings, gamma, mask, xs, ys, ts, alive, base
):  # pragma: no cover - compiled
    """The samples of :func:`~roughnav.planning.trajectory.lattice.arc_samples` (same formulas), their cells,
    the area test and the base cost; scalar settings in ``settings`` (``_A_*``)."""
    ox = settings[_A_OX]
    oy = settings[_A_OY]
    res = settings[_A_RES]
    r0 = int(settings[_A_R0])
    c0 = int(settings[_A_C0])
    whole_map = settings[_A_WHOLE] != 0.0
    back_pen = settings[_A_BACK]
    spot_pen = settings[_A_SPOT]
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
            r, c = cell_of(x, y, ox, oy, res)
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


#: The per-arc arrays of a portion, named as the :class:`~roughnav.planning.trajectory.api.Trajectory`
#: fields they are joined into.
ARC_FIELDS = ("control", "curvature", "length", "turn", "arc_cost", "hidden_fraction")


@dataclass
class _PortionResult:
    """A portion's states ``(x, y, th)`` (N,) and its arcs: one (N - 1,) array per name of :data:`ARC_FIELDS`."""

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    th: NDArray[np.float64]
    arcs: dict[str, NDArray[Any]]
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


# ---------------------------------------------------------------------- search of one portion
class _Search:
    """The tables of one lazy A*: the states, the heap, and per (cell, heading bin) key the best and closed.

    State n has configuration ``(nx, ny, nth)[n]``, cost ``ng[n]`` [m], parent ``npar[n]``,
    control ``nctrl[n]`` (into its parent), hidden fraction ``nhid[n]`` of that arc, whether
    it sees the next portion's landmark ``nsees[n]``, key ``nkey[n]`` and whether its arc
    has been checked ``nval[n]``.
    """

    def __init__(
        self,
        ctx: _Context,
        area: PlanningArea,
        controls: Controls,
        target: tuple[float, float, float],
        tol: tuple[float, float, float],
    ) -> None:
        p = ctx.params
        self.ctx = ctx
        self.area = area
        self.controls = controls
        self.target = target
        self.tol = tol
        self.bins = int(p.heading_bins)
        self.ah, self.aw = area.mask.shape
        nkeys = self.ah * self.aw * self.bins
        self.nctl = len(controls)
        cap = int(min(p.max_expansions, 2_000_000) * self.nctl + 16)
        self.nx = np.empty(cap)
        self.ny = np.empty(cap)
        self.nth = np.empty(cap)
        self.ng = np.empty(cap)
        self.npar = np.empty(cap, dtype=np.int64)
        self.nctrl = np.empty(cap, dtype=np.int64)
        self.nhid = np.zeros(cap)
        self.nsees = np.empty(cap, dtype=np.bool_)
        self.nkey = np.empty(cap, dtype=np.int64)
        self.nval = np.zeros(cap, dtype=np.bool_)
        self.nsize = np.zeros(1, dtype=np.int64)
        self.hf = np.empty(2 * cap)  # room for the lazy states pushed back with their penalty
        self.hid = np.empty(2 * cap, dtype=np.int64)
        self.hsize = np.zeros(1, dtype=np.int64)
        self.closed = np.zeros(nkeys, dtype=np.bool_)
        self.best = np.full(nkeys, -1, dtype=np.int64)
        self.out = np.empty(int(p.batch), dtype=np.int64)
        self.wh = p.heuristic_weight
        self.sweep = float(ctx.chassis.bounding_radius)

    def keys_of(self, x, y, th):
        """(cell, heading bin) keys of configurations, and the potential [m] at their cells."""
        area = self.area
        r, c = self.ctx.terrain.nearest_cell(x, y)
        lr = np.clip(r - area.row0, 0, self.ah - 1)
        lc = np.clip(c - area.col0, 0, self.aw - 1)
        return (lr * self.aw + lc) * self.bins + heading_bin(th, self.bins), area.potential[lr, lc]

    def in_box(self, x, y, th):
        """Whether configurations lie within the tolerance box of the target."""
        tx, ty, tth = self.target
        dxt, dyt, dtt = self.tol
        return (np.abs(x - tx) <= dxt) & (np.abs(y - ty) <= dyt) & (np.abs(wrap_angle(th - tth)) <= dtt)

    def relax(self, keys, g, h, ok, parent, ctrl, x, y, th, hidden, sees) -> None:
        """Add the candidate states that improve on the best state of their key (compiled)."""
        cand = (keys, g, h, ok, parent, ctrl, x, y, th, hidden, sees)
        nodes = (self.nx, self.ny, self.nth, self.ng, self.npar, self.nctrl, self.nhid, self.nsees, self.nkey)
        _relax(cand, self.closed, self.best, nodes, self.nsize, self.hf, self.hid, self.hsize, self.wh)


@dataclass
class _Batch:
    """The samples of one popped batch: arcs into its lazy states, arc ends out of all its states."""

    ids: NDArray[np.int64]  # popped states
    lazy: NDArray[np.bool_]  # (n,) whose arc is still unchecked
    pid: NDArray[np.int64]  # parents of the lazy states
    arcs_in: _Arcs
    sel_in: NDArray[np.bool_]  # (m, n) samples of arcs_in that were checked
    arcs_out: _Arcs
    ends: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]  # (n·nctl,) arc ends x, y, θ
    keys: NDArray[np.int64]
    hh: NDArray[np.float64]  # potential at the arc ends
    out_ok: NDArray[np.bool_]  # arc ends on the map, in the area, not closed
    box: NDArray[np.bool_]  # arc ends in the target box
    n_in: int  # placement rows of arcs_in (the rest are the arc ends)
    placed: _Placed


def _start(s: _Search, q0: tuple[float, float, float], next_names: Sequence[str]) -> None:
    """Put the start state into the queue (it sees the next landmark if it must and can)."""
    ctx = s.ctx
    x0 = np.array([q0[0]])
    y0 = np.array([q0[1]])
    th0 = np.array([q0[2]])
    k0, h0 = s.keys_of(x0, y0, th0)
    s0 = np.ones(1, dtype=bool)
    if next_names and bool(s.in_box(x0, y0, th0)[0]):
        pl = _check_samples(ctx, x0, y0, th0, np.ones(1, dtype=bool))
        s0 = _sight(ctx, pl.sensor, pl.axes, pl.valid, next_names)[0]
    elif next_names:
        s0 = np.zeros(1, dtype=bool)
    s.relax(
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
    )
    s.nval[0] = True


def _sample_batch(s: _Search, ids: NDArray[np.int64], names: Sequence[str], next_names: Sequence[str]) -> _Batch:
    """Step 2: one sample set, the whole arcs into the lazy states and every arc end out of every popped state."""
    ctx, area, controls, nctl = s.ctx, s.area, s.controls, s.nctl
    n = ids.shape[0]
    bx, by, bth = s.nx[ids], s.ny[ids], s.nth[ids]
    lazy = ~s.nval[ids]
    pid = s.npar[ids[lazy]]
    ctl_in = s.nctrl[ids[lazy]]
    arcs_in = _arcs(
        ctx,
        area,
        s.nx[pid],
        s.ny[pid],
        s.nth[pid],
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
    keys, hh = s.keys_of(ex, ey, eth)
    out_ok = arcs_out.alive & np.isfinite(hh) & ~s.closed[keys]
    box = s.in_box(ex, ey, eth) & out_ok
    n_in = int(sel_in.sum())
    placed = _check_samples(
        ctx,
        np.concatenate([arcs_in.xs[sel_in], ex[out_ok]]),
        np.concatenate([arcs_in.ys[sel_in], ey[out_ok]]),
        np.concatenate([arcs_in.ts[sel_in], eth[out_ok]]),
        np.concatenate([np.full(n_in, bool(names)), box[out_ok] & bool(next_names)]),
    )
    return _Batch(ids, lazy, pid, arcs_in, sel_in, arcs_out, (ex, ey, eth), keys, hh, out_ok, box, n_in, placed)


def _lazy_verdicts(s: _Search, b: _Batch, names: Sequence[str]) -> NDArray[np.bool_]:
    """Step 3: the lazy states dropped, penalised (back into the queue) or confirmed; the confirmed mask."""
    n = b.ids.shape[0]
    keep = np.ones(n, dtype=bool)
    if b.lazy.any():
        pl = b.placed
        n_in = b.n_in
        ok, cost, hidden = _arc_verdicts(
            s.ctx, b.arcs_in, b.sel_in, _Placed(pl.valid[:n_in], pl.sensor[:n_in], pl.axes[:n_in]), names
        )
        lz = b.ids[b.lazy]
        keep_lz = ok.copy()
        g_new = s.ng[b.pid] + cost
        raised = ok & (g_new > s.ng[lz] + 1e-12)
        s.nval[lz] = True
        s.nhid[lz] = hidden
        s.ng[lz] = np.where(ok, g_new, s.ng[lz])
        drop = lz[~ok]
        s.best[s.nkey[drop]] = -1
        s.closed[s.nkey[drop]] = False
        back = lz[raised]
        s.closed[s.nkey[back]] = False
        _repush(back, s.ng, s.area.potential.reshape(-1)[(s.nkey[back] // s.bins)], s.hf, s.hid, s.hsize, s.wh)
        keep_lz &= ~raised
        keep[b.lazy] = keep_lz
    return keep


def _final_shot(s: _Search, ids: NDArray[np.int64], keep: NDArray[np.bool_], names: Sequence[str]) -> Any:
    """Step 5: the cheapest valid analytic shot to q_goal from the confirmed states near it.

    Returns ``(state, pieces)`` with the pieces ``(length, turn, cost, hidden, x, y, θ)`` of
    the shot's arcs, or None.
    """
    ctx, p = s.ctx, s.ctx.params
    tx, ty, _ = s.target
    bx, by, bth = s.nx[ids], s.ny[ids], s.nth[ids]
    near = keep & (np.hypot(bx - tx, by - ty) <= p.final_shot_radius)
    if not near.any():
        return None
    cand = np.flatnonzero(near)
    cx, cy, cth, cl, ct, owner, tot = _shot_pieces(p, bx[cand], by[cand], bth[cand], s.target)
    if not owner.size:
        return None
    cnt = arc_sample_count(cl, ct, ctx.terrain.resolution, s.sweep)
    arcs, ok, cost, hidden = _evaluate_arcs(ctx, s.area, cx, cy, cth, np.zeros_like(cl), cl, ct, cnt, names)
    okshot = np.ones(cand.shape[0], dtype=bool)
    np.logical_and.at(okshot, owner, ok)
    okshot &= tot > 0
    if not okshot.any():
        return None
    total = np.zeros(cand.shape[0])
    np.add.at(total, owner, cost)
    total = np.where(okshot, s.ng[ids[cand]] + total, np.inf)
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
    return int(ids[cand[w]]), shot


def _successors(s: _Search, b: _Batch, keep: NDArray[np.bool_], next_names: Sequence[str]) -> None:
    """Step 6: successors of the confirmed states whose arc end is valid."""
    n = b.ids.shape[0]
    nctl = s.nctl
    n_in = b.n_in
    placed = b.placed
    end_valid = np.zeros(n * nctl, dtype=bool)
    end_valid[b.out_ok] = placed.valid[n_in:]
    seen = np.ones(n * nctl, dtype=bool)
    if next_names:
        seen[:] = False
        idx = np.flatnonzero(b.out_ok)
        sub = b.box[b.out_ok]
        if sub.any():
            s_ok = _sight(
                s.ctx, placed.sensor[n_in:][sub], placed.axes[n_in:][sub], placed.valid[n_in:][sub], next_names
            )[0]
            seen[idx[sub]] = s_ok
    succ_ok = end_valid & np.repeat(keep, nctl)
    g = np.repeat(s.ng[b.ids], nctl) + b.arcs_out.base
    s.relax(
        b.keys,
        g,
        b.hh,
        succ_ok,
        np.repeat(b.ids, nctl),
        np.tile(np.arange(nctl, dtype=np.int64), n),
        *b.ends,
        np.zeros(n * nctl),
        seen,
    )


def _chain(s: _Search, sol: int, shot: Any, expansions: int) -> _PortionResult:
    """Step 7: the states from the start to ``sol``, then the pieces of the final shot if any."""
    controls = s.controls
    chain_list = []
    v = sol
    while v >= 0:
        chain_list.append(v)
        v = int(s.npar[v])
    chain = np.asarray(chain_list[::-1], dtype=np.int64)
    arcs_idx = chain[1:]
    ctl = s.nctrl[arcs_idx]
    xs, ys, ths = s.nx[chain], s.ny[chain], s.nth[chain]
    arcs = dict(
        zip(
            ARC_FIELDS,
            (
                ctl.copy(),
                controls.curvature[ctl],
                controls.length[ctl],
                controls.turn[ctl],
                np.diff(s.ng[chain]),
                s.nhid[arcs_idx],
            ),
            strict=True,
        )
    )
    if shot is None:
        return _PortionResult(xs, ys, ths, arcs, expansions)
    cl, ct, sc, sh, ex, ey, eth = shot  # the shot's arcs have no lattice control and no curvature
    tail = (np.full(cl.shape, -1, dtype=np.int64), np.zeros_like(cl), cl, ct, sc, sh)
    arcs = {name: np.concatenate([arcs[name], t]) for name, t in zip(ARC_FIELDS, tail, strict=True)}
    return _PortionResult(
        np.concatenate([xs, ex]), np.concatenate([ys, ey]), np.concatenate([ths, eth]), arcs, expansions
    )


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
    """Lazy A* over (x, y, θ) merged by (cell, heading bin), until ``deadline`` (on ``budget_cpu_clock``).

    A successor is created when the end of its arc is valid; the rest of
    the arc (inner samples, landmark visibility) is checked when the state
    is popped — an invalid arc is dropped then, a partly hidden one goes
    back into the queue with its penalty (lazy A*: most successors are never
    popped, so most arcs are never sampled). The arcs to validate and the
    arc ends of the next successors share one placement call per batch.

    Raises
    ------
    _SearchFailed
        When the area is exhausted or the expansion or time budget is spent.
    """
    p = ctx.params
    s = _Search(ctx, area, controls, target, tol)
    _start(s, q0, next_names)
    expansions = 0
    shot = None
    sol = -1
    while True:
        # 1) pop the best open states
        n = _pop_batch(s.hf, s.hid, s.hsize, s.closed, s.best, s.nkey, int(p.batch), s.out)
        if n == 0:
            raise _SearchFailed("the lattice search exhausted the planning area", expansions)
        ids = s.out[:n].copy()
        # 2) one sample set; 3) verdicts on the lazy states
        batch = _sample_batch(s, ids, names, next_names)
        keep = _lazy_verdicts(s, batch, names)
        expansions += int(keep.sum())
        # 4) goal test on the confirmed states, in priority order
        at = keep & s.in_box(s.nx[ids], s.ny[ids], s.nth[ids]) & s.nsees[ids]
        if at.any():
            sol = int(ids[np.argmax(at)])
            break
        # 5) analytic final shot from the confirmed states near q_goal
        if final and p.final_shot and p.spot_turn:
            found = _final_shot(s, ids, keep, names)
            if found is not None:
                sol, shot = found
                break
        if expansions >= p.max_expansions:
            raise _SearchFailed(
                f"the lattice search hit its budget of {p.max_expansions} expansions", expansions, budget=True
            )
        if budget_cpu_clock() > deadline:
            raise _SearchFailed(
                f"the portion's search hit its time budget of {p.time_budget:g} s of CPU", expansions, budget=True
            )
        # 6) successors of the confirmed states whose arc end is valid
        _successors(s, batch, keep, next_names)
    # 7) chain back
    return _chain(s, sol, shot, expansions)
