"""Trajectory planning along a path: the front door and the complete trajectory (paper §4.3).

:func:`plan_trajectory` follows the portions of a path found by
:func:`roughnav.planning.path.plan_path` one after the other:

1. **Planning area** of the portion, with its potential
   (:func:`~roughnav.planning.trajectory.area.planning_area`, §4.1).
2. **Lattice A*** inside it from where the previous portion stopped
   (:mod:`~roughnav.planning.trajectory.search`, §4.2), to within the
   portion tolerance of the portion's end; the last portion reaches q_goal
   within the goal tolerance. When the next portion tracks a landmark, the
   end aimed at is the cell of the next portion's first path cells (within
   twice the portion tolerance) nearest to that landmark: the region's edge
   is where the path planner's simplified sensor model just sees it, the
   actual sensor often not.
3. A failed portion is retried once with a wider area, then raises
   :class:`~roughnav.errors.NoPathError` with ``reason="trajectory"``.
4. The pieces are joined into one :class:`Trajectory`; every configuration
   is placed again exactly before it is returned.

The robot is any :class:`~roughnav.robot.chassis.Chassis` (the three-axle
:class:`~roughnav.robot.three_axle.robot.Robot`, a
:class:`~roughnav.robot.disc.DiscRobot`, ...). :func:`evaluate_trajectory`
recomputes the arcs' costs (see :mod:`~roughnav.planning.trajectory.search`
for the cost of an arc) from a trajectory's configurations and controls.

References
----------
Paper §4.1 (planning areas), §4.2 (graph search, visibility penalty),
§4.3 (complete trajectory).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from roughnav._kernels.clock import budget_cpu_clock
from roughnav.errors import NoPathError
from roughnav.planning.endpoints import validate_endpoints
from roughnav.planning.trajectory.area import PlanningArea, planning_area
from roughnav.planning.trajectory.lattice import Controls, LatticeParams, arc_sample_count, control_set, wrap_angle
from roughnav.planning.trajectory.search import (
    ARC_FIELDS,
    _Context,
    _evaluate_arcs,
    _PortionResult,
    _search_portion,
    _SearchFailed,
    _sight,
)
from roughnav.robot.chassis import Chassis, ChassisPlacement
from roughnav.sensing.visibility import Landmark, SensorParams
from roughnav.terrain.grid import Terrain

__all__ = [
    "PortionStats",
    "Trajectory",
    "TrajectoryEvaluation",
    "evaluate_trajectory",
    "plan_trajectory",
]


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
        Configurations placed with the chassis' ``place`` (those
        whose sensor pose was needed).
    validity_checks : int
        Configurations checked with the chassis' ``is_valid``.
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
    placement : ChassisPlacement
        Exact placement of every configuration (all valid), as the chassis'
        ``place`` returns it (a :class:`~roughnav.robot.three_axle.placement.Placement`
        for the three-axle rover).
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
        :func:`~roughnav.planning.trajectory.lattice.control_set` order; -1 for arcs of the final
        shot.
    curvature, length, turn : ndarray of shape (M - 1,)
        Each arc: curvature [1/m], signed length [m] (negative: backward),
        heading change of a turn on the spot [rad].
    arc_cost : ndarray of shape (M - 1,)
        Cost of each arc [m] (see :mod:`roughnav.planning.trajectory.search`).
    hidden_fraction : ndarray of shape (M - 1,)
        Fraction of each arc's samples from which its portion's landmark was
        hidden (0 in dead-reckoning portions).
    cost : float
        Total cost [m].
    portions : tuple of PortionStats
    areas : tuple of PlanningArea
        The planning area of each portion (successful attempt), for figures.
    uncertainty : ndarray of shape (M,) or None
        The uncertainty I [m] the trajectory realizes at each configuration
        (:func:`~roughnav.planning.trajectory.realized.realized_uncertainty`:
        drift along the arcs, fixes on the landmarks its placed sensor
        sees); None until computed (:func:`roughnav.planning.pipeline.plan`
        does).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    placement: ChassisPlacement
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
    uncertainty: NDArray[np.float64] | None = None

    def __len__(self) -> int:
        return int(self.x.shape[0])

    def __repr__(self) -> str:
        real = "" if self.uncertainty is None else f", realized I_goal={float(self.uncertainty[-1]):.3f} m"
        return (
            f"Trajectory({len(self)} configurations, {self.distance_travelled:.2f} m driven, cost {self.cost:.2f} m, "
            f"{len(self.portions)} portions{real})"
        )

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

    def __repr__(self) -> str:
        return (
            f"TrajectoryEvaluation({self.valid.shape[0]} arcs, {int(np.count_nonzero(self.valid))} valid, "
            f"cost {self.cost:.2f} m)"
        )


# ---------------------------------------------------------------------- front door
def plan_trajectory(
    terrain: Terrain,
    costmap: Any,
    robot: Chassis,
    path: Any,
    q_start: Sequence[float],
    q_goal: Sequence[float],
    landmarks: Sequence[Landmark] = (),
    *,
    sensor: SensorParams = SensorParams(),
    params: LatticeParams = LatticeParams(),
    progress: Callable[[int], None] | None = None,
) -> Trajectory:
    """Plan a trajectory of the chassis along a path (paper §4).

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m].
    costmap : CostMap or ndarray of shape (H, W)
        Cost map of the terrain (its ``cost`` layer is used; dimensionless,
        >= 1, inf forbidden).
    robot : Chassis
        The robot: the three-axle :class:`~roughnav.robot.three_axle.robot.Robot`
        or any other :class:`~roughnav.robot.chassis.Chassis`.
    path : Path
        The path of :func:`roughnav.planning.path.plan_path`, with its portions.
    q_start, q_goal : sequence of 3 float
        Start and goal configurations ``(x [m], y [m], θ [rad])``.
    landmarks : sequence of Landmark
        The landmarks named in the path's portions.
    sensor : SensorParams
        The landmark sensor: its mount on the chassis [m] (placed on the
        chassis' body frame), range [m], occlusion margin [m] and pan/tilt
        limits [rad].
    params : LatticeParams
        Controls, tolerances [m, m, rad], budgets and weights of the search.
    progress : callable, optional
        Called with the number of portions followed so far [-] after each
        portion (from this thread).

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
        numba.set_num_threads(min(int(params.search_threads), numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    try:
        return _plan_trajectory(terrain, costmap, robot, path, qs, qg, landmarks, sensor, params, progress)
    finally:
        numba.set_num_threads(threads)


def _landmark_positions(
    terrain: Terrain, landmarks: Sequence[Landmark], path: Any | None = None
) -> dict[str, NDArray[np.float64]]:
    """Positions [m] of the landmarks by name; with ``path``, check that its portions name only those."""
    by_name = {lm.name: np.asarray(lm.position(terrain), dtype=np.float64) for lm in landmarks}
    for k, por in enumerate(path.portions if path is not None else ()):
        missing = sorted(set(por.landmarks) - set(by_name))
        if missing:
            raise ValueError(f"portion {k} of the path tracks landmarks {missing} that are not given")
    return by_name


def _end_heading(path: Any, idx: int, res: float) -> float:
    """Heading [rad] of the path around its cell ``idx`` (over about 0.5 m either side)."""
    n = len(path.cells)
    m = max(1, int(math.ceil(0.5 / res)))
    a = max(0, idx - m)
    b = min(n - 1, idx + m)
    if b == a:
        return 0.0
    return float(math.atan2(path.y[b] - path.y[a], path.x[b] - path.x[a]))


def _portion_target(
    ctx: _Context, path: Any, k: int, qg: tuple[float, float, float], next_names: Sequence[str]
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float]]:
    """The configuration portion k aims at, its tolerance [m, m, rad] and the end point [m] of its area."""
    params = ctx.params
    terrain = ctx.terrain
    if k == len(path.portions) - 1:
        return qg, params.goal_tolerance, (qg[0], qg[1])
    por = path.portions[k]
    e = min(por.end, len(path.cells) - 1)
    if next_names:
        # aim inside the next landmark's region: its edge is where the path planner's simplified
        # sensor model just sees the landmark; take the cell nearest to the landmark among the
        # next portion's first cells (within the portion tolerance of its start)
        nxt = path.portions[k + 1]
        reach = int(math.ceil(2 * min(params.portion_tolerance[:2]) / terrain.resolution))
        cand = np.arange(e, min(e + reach, nxt.end - 1, len(path.cells) - 1) + 1)
        lpos = np.array([ctx.landmarks[nm][:2] for nm in next_names])
        dl = np.hypot(path.x[cand][:, None] - lpos[None, :, 0], path.y[cand][:, None] - lpos[None, :, 1])
        e = int(cand[np.argmin(dl.min(axis=1))])
    target = (float(path.x[e]), float(path.y[e]), _end_heading(path, e, terrain.resolution))
    return target, params.portion_tolerance, (target[0], target[1])


def _follow_portion(
    ctx: _Context,
    cost: NDArray[np.float64],
    path: Any,
    k: int,
    q: tuple[float, float, float],
    qg: tuple[float, float, float],
    controls: Controls,
    r_robot: float,
) -> tuple[_PortionResult, PortionStats, PlanningArea]:
    """Plan portion k from q: its area, its search, and once more with a wider area if that fails.

    Both attempts share one budget of ``time_budget`` seconds of this thread's CPU time, kernel
    compilation not counted (:func:`~roughnav._kernels.clock.budget_cpu_clock`).
    """
    params = ctx.params
    nport = len(path.portions)
    final = k == nport - 1
    names = tuple(sorted(path.portions[k].landmarks))
    next_names = () if final else tuple(sorted(path.portions[k + 1].landmarks))
    target, tol, end_xy = _portion_target(ctx, path, k, qg, next_names)
    t0 = time.perf_counter()
    deadline = budget_cpu_clock() + params.time_budget
    placed0, checked0 = ctx.placements, ctx.checks
    expansions = 0
    result = None
    why = ""
    out_of_budget = False
    for attempt in range(2):
        widen = 1.0 if attempt == 0 else params.area_retry_factor
        area = planning_area(
            ctx.terrain, cost, path, k, r_robot, params=params, widen=widen, start_xy=(q[0], q[1]), end_xy=end_xy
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
    hidden = result.arcs["hidden_fraction"]
    hid = float(hidden.mean()) if hidden.size else 0.0
    stats = PortionStats(
        frozenset(names),
        expansions,
        time.perf_counter() - t0,
        area.cells,
        attempt,
        float(result.arcs["arc_cost"].sum()),
        hid,
        ctx.placements - placed0,
        ctx.checks - checked0,
    )
    return result, stats, area


def _plan_trajectory(
    terrain: Terrain,
    costmap: Any,
    chassis: Chassis,
    path: Any,
    qs: tuple[float, float, float],
    qg: tuple[float, float, float],
    landmarks: Sequence[Landmark],
    sensor: SensorParams,
    params: LatticeParams,
    progress: Callable[[int], None] | None = None,
) -> Trajectory:
    """The portions followed one after the other from q_start, then joined (:func:`plan_trajectory`)."""
    by_name = _landmark_positions(terrain, landmarks, path)
    validate_endpoints(terrain, qs, qg, robot=chassis, known=False, portions=(0, len(path.portions) - 1))
    cost = np.asarray(getattr(costmap, "cost", costmap), dtype=np.float64)
    ctx = _Context.of(terrain, cost, chassis, sensor, params, by_name)
    r_robot = float(chassis.bounding_radius)
    controls = control_set(params, terrain.resolution, r_robot)
    pieces: list[_PortionResult] = []
    stats: list[PortionStats] = []
    areas: list[PlanningArea] = []
    q = qs
    for k in range(len(path.portions)):
        result, st, area = _follow_portion(ctx, cost, path, k, q, qg, controls, r_robot)
        areas.append(area)
        stats.append(st)
        pieces.append(result)
        q = (float(result.x[-1]), float(result.y[-1]), float(result.th[-1]))
        if progress is not None:
            progress(k + 1)
    return _assemble(ctx, pieces, stats, areas, path)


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
    arcs = {name: np.concatenate([p.arcs[name] for p in pieces]) for name in ARC_FIELDS}
    # every configuration placed again, exactly
    pl = ctx.place(x, y, th)
    valid = np.asarray(pl.valid, dtype=bool).reshape(-1)
    if not valid.all():
        bad = np.flatnonzero(~valid)
        raise RuntimeError(
            f"internal error: {bad.size} planned configurations fail their exact placement "
            f"(first at index {bad[0]}: ({x[bad[0]]:.3f}, {y[bad[0]]:.3f}, {th[bad[0]]:.3f}))"
        )
    axes = np.asarray(pl.sensor_axes)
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
            ctx, ctx.sensor.position(np.asarray(pl.origin)[sel], axes[sel]), axes[sel], valid[sel], names
        )
        nm = np.asarray(names, dtype=object)
        lm_name[sel[vis]] = nm[idx[vis]]
        pan[sel] = pa
        tilt[sel] = ti
        dist[sel] = d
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
        control=arcs["control"],
        curvature=arcs["curvature"],
        length=arcs["length"],
        turn=arcs["turn"],
        arc_cost=arcs["arc_cost"],
        hidden_fraction=arcs["hidden_fraction"],
        cost=float(arcs["arc_cost"].sum()),
        portions=tuple(stats),
        areas=tuple(areas),
    )


def evaluate_trajectory(
    terrain: Terrain,
    costmap: Any,
    robot: Chassis,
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
    ctx = _Context.of(terrain, cost, robot, sensor, params, _landmark_positions(terrain, landmarks))
    tr = trajectory
    na = tr.x.shape[0] - 1
    cnt = arc_sample_count(tr.length, tr.turn, terrain.resolution, float(robot.bounding_radius))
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
