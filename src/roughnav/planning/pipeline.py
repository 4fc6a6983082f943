"""The two planning steps end to end: cost map, visibility, path, trajectory (paper §2.2).

:func:`plan` runs the stages in order on plain inputs and keeps every
intermediate product (cost map, visibility regions, wavefront, path,
trajectory) and the wall time of each stage, for figures, outputs and
benchmarks. It is a pure function of its arguments.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from roughnav.cost.costmap import CostMap, CostParams, cost_map
from roughnav.errors import NoPathError
from roughnav.planning.path import Path, Wavefront, no_path_error, propagate
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.planning.trajectory.search import Trajectory, plan_trajectory
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams, VisibilityRegion, distance_stack, visibility_regions
from roughnav.terrain.grid import Terrain

__all__ = ["Plan", "plan"]


@dataclass(frozen=True, eq=False)
class Plan:
    """A complete plan and what it was made of.

    Attributes
    ----------
    terrain : Terrain
    robot : Robot
    landmarks : tuple of Landmark
    q_start, q_goal : tuple of float
        ``(x [m], y [m], θ [rad])``.
    costmap : CostMap
    regions : tuple of VisibilityRegion
        One per landmark, in order.
    wavefront : Wavefront
        The path planner's propagation (for paper Fig. 6).
    path : Path
    trajectory : Trajectory
    timings : dict of str to float
        Wall time [s] of each stage: ``"costmap"``, ``"visibility"``,
        ``"propagation"``, ``"trajectory"``, and ``"total"``.
    cost, sensor, uncertainty, lattice : the parameters used
    mode : str
        Path-planning mode (``"exact"`` or ``"paper"``).
    """

    terrain: Terrain
    robot: Any
    landmarks: tuple[Landmark, ...]
    q_start: tuple[float, float, float]
    q_goal: tuple[float, float, float]
    costmap: CostMap
    regions: tuple[VisibilityRegion, ...]
    wavefront: Wavefront
    path: Path
    trajectory: Trajectory
    timings: dict[str, float] = field(default_factory=dict)
    cost: CostParams = CostParams()
    sensor: SensorParams = SensorParams()
    uncertainty: UncertaintyParams = UncertaintyParams()
    lattice: LatticeParams = LatticeParams()
    mode: str = "exact"


def _configuration(q: Sequence[float], what: str, terrain: Terrain) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in q)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} must be (x [m], y [m], theta [rad]), got {q!r}") from exc
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{what} must be three finite numbers (x [m], y [m], theta [rad]), got {q!r}")
    if not terrain.contains(vals[0], vals[1]):
        raise ValueError(f"{what} ({vals[0]:g}, {vals[1]:g}) m is outside the map (extent {terrain.extent})")
    r, c = terrain.nearest_cell(vals[0], vals[1])
    if not terrain.known[r, c]:
        raise ValueError(f"{what} ({vals[0]:g}, {vals[1]:g}) m lies on unknown terrain (cell {(r, c)})")
    return vals  # type: ignore[return-value]


def plan(
    terrain: Terrain,
    robot: Any,
    landmarks: Sequence[Landmark],
    q_start: Sequence[float],
    q_goal: Sequence[float],
    *,
    cost: CostParams = CostParams(),
    sensor: SensorParams = SensorParams(),
    uncertainty: UncertaintyParams = UncertaintyParams(),
    lattice: LatticeParams = LatticeParams(),
    mode: str = "exact",
    heuristic: bool = True,
    max_labels: int | None = None,
    memory_limit_mb: float | None = None,
) -> Plan:
    """Plan a robust motion from q_start to q_goal: path, then trajectory (paper §2.2).

    Stages, each timed: the cost map (§3.1.1), the landmarks' visibility
    regions (§3.1.2), the uncertainty-aware wavefront propagation (§3.2),
    and trajectory planning along the path (§4).

    Parameters
    ----------
    terrain : Terrain
    robot : Robot
    landmarks : sequence of Landmark
        Landmarks the robot can localize on (empty: dead reckoning only).
    q_start, q_goal : sequence of 3 float
        Configurations ``(x [m], y [m], θ [rad])``.
    cost : CostParams
    sensor : SensorParams
    uncertainty : UncertaintyParams
    lattice : LatticeParams
    mode : {"exact", "paper"}
        Path-planning mode (see :func:`roughnav.pathplan.propagate`).
    heuristic : bool
        A* ordering of the propagation.
    max_labels : int, optional
        Label budget of the propagation.
    memory_limit_mb : float, optional
        Memory bound [MiB] checked against :func:`roughnav.budget.estimate_plan_memory`
        before any work starts (default: :func:`roughnav.budget.memory_limit_mb`,
        i.e. ``ROUGHNAV_MEMORY_LIMIT_MB`` or 8192 MiB).

    Returns
    -------
    Plan

    Raises
    ------
    TypeError
        If ``robot`` is not a :class:`~roughnav.robot.Robot`.
    ValueError
        If q_start or q_goal is malformed, off the map, on unknown terrain,
        or both in the same cell; if ``max_labels`` is not a positive whole
        number.
    MemoryBudgetError
        (a ValueError) If the estimated memory exceeds ``memory_limit_mb``.
    NoPathError
        ``reason="trajectory"`` when q_start or q_goal has no valid
        placement (``portion`` None) or a portion cannot be followed
        (``portion`` k); ``"blocked"`` when either lies on a forbidden cell
        of the cost map or no traversable route joins them;
        ``"uncertainty"`` or ``"budget"`` from the propagation.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot
    >>> t = Terrain(np.zeros((40, 80)), 0.1)
    >>> p = plan(t, Robot(), (), (1.5, 2.0, 0.0), (6.5, 2.0, 0.0))
    >>> sorted(p.timings)
    ['costmap', 'propagation', 'total', 'trajectory', 'visibility']
    >>> len(p.path.portions), bool(p.trajectory.placement.valid.all())
    (1, True)

    The built-in example of paper §5:

    >>> from roughnav.io.builtin import two_landmarks
    >>> ex = two_landmarks()
    >>> p = plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor,
    ...          uncertainty=ex.uncertainty)
    >>> sorted(str(n) for n in set(p.trajectory.landmark) - {""})
    ['east peak', 'west peak']
    """
    from roughnav.planning.budget import check_memory, estimate_plan_memory
    from roughnav.robot.three_axle.placement import Reason, place
    from roughnav.robot.three_axle.robot import Robot

    if not isinstance(robot, Robot):
        raise TypeError(f"robot must be a roughnav.Robot, got {type(robot).__name__}")
    if mode not in ("exact", "paper"):
        raise ValueError(f"mode must be 'exact' or 'paper', got {mode!r}")
    if max_labels is not None and (
        isinstance(max_labels, bool) or not isinstance(max_labels, (int, np.integer)) or max_labels < 1
    ):
        raise ValueError(f"max_labels must be a positive whole number of labels or None, got {max_labels!r}")
    qs = _configuration(q_start, "q_start", terrain)
    qg = _configuration(q_goal, "q_goal", terrain)
    if terrain.nearest_cell(qs[0], qs[1]) == terrain.nearest_cell(qg[0], qg[1]):
        raise ValueError(
            f"q_goal ({qg[0]:g}, {qg[1]:g}) m lies in the same grid cell as q_start "
            f"({qs[0]:g}, {qs[1]:g}) m: nothing to plan"
        )
    landmarks = tuple(landmarks)
    check_memory(estimate_plan_memory(terrain, landmarks, uncertainty, lattice, mode, max_labels), memory_limit_mb)
    timings: dict[str, float] = {}
    t_all = time.perf_counter()

    # 0) the chassis must stand at both ends
    pl = place(robot, terrain, np.array([qs[0], qg[0]]), np.array([qs[1], qg[1]]), np.array([qs[2], qg[2]]))
    for i, (what, q) in enumerate((("q_start", qs), ("q_goal", qg))):
        if not bool(np.asarray(pl.valid)[i]):
            flag = Reason(int(np.asarray(pl.reason)[i]))
            why = flag.name or str(int(flag))
            raise NoPathError(
                f"{what} ({q[0]:g}, {q[1]:g} m, {math.degrees(q[2]):.1f} deg) has no valid placement of the "
                f"chassis: {why}",
                reason="trajectory",
                portion=None,
            )

    # 1) cost map
    t0 = time.perf_counter()
    cmap = cost_map(terrain, cost)
    timings["costmap"] = time.perf_counter() - t0

    cells = []
    for what, q in (("q_start", qs), ("q_goal", qg)):
        r, c = terrain.nearest_cell(q[0], q[1])
        if not np.isfinite(cmap.cost[r, c]):
            raise NoPathError(
                f"{what} ({q[0]:g}, {q[1]:g}) m lies on a forbidden cell {(r, c)} of the cost map "
                "(too steep, too rough or unknown terrain within r_cd)",
                reason="blocked",
            )
        cells.append((r, c))

    # 2) visibility regions
    t0 = time.perf_counter()
    regions = visibility_regions(terrain, cmap, landmarks, sensor) if landmarks else ()
    timings["visibility"] = time.perf_counter() - t0

    # 3) path: the uncertainty-aware propagation
    t0 = time.perf_counter()
    names = [lm.name or f"L{i}" for i, lm in enumerate(landmarks)]
    wf = propagate(
        cmap.cost,
        terrain.resolution,
        cells[0],
        cells[1],
        distances=distance_stack(regions) if regions else None,
        d_max=sensor.d_max,
        uncertainty=uncertainty,
        mode=mode,
        heuristic=heuristic,
        max_labels=max_labels,
        origin=terrain.origin,
        landmark_names=names,
    )
    timings["propagation"] = time.perf_counter() - t0
    if wf.path is None:
        raise no_path_error(wf, qs, qg, uncertainty, max_labels)

    # 4) trajectory along the path
    t0 = time.perf_counter()
    traj = plan_trajectory(terrain, cmap, robot, wf.path, qs, qg, landmarks, sensor=sensor, params=lattice)
    timings["trajectory"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_all
    return Plan(
        terrain,
        robot,
        landmarks,
        qs,
        qg,
        cmap,
        tuple(regions),
        wf,
        wf.path,
        traj,
        timings,
        cost,
        sensor,
        uncertainty,
        lattice,
        mode,
    )
