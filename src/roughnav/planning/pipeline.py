"""The two planning steps end to end: cost map, visibility, path, trajectory (paper §2.2).

:func:`plan` checks the request (:func:`~roughnav.planning.endpoints.validate_endpoints`,
the memory and time estimates of :mod:`roughnav.planning.budget`), then composes the
stage functions, each of which is public and callable on its own:

1. :func:`roughnav.cost.costmap.cost_map` (paper §3.1.1);
2. :func:`roughnav.sensing.visibility.visibility_regions` (§3.1.2);
3. :func:`roughnav.planning.path.api.plan_wavefront` (§3.2);
4. :func:`roughnav.planning.trajectory.api.plan_trajectory` (§4);
5. :func:`roughnav.planning.trajectory.realized.realized_uncertainty`: the
   uncertainty the trajectory realizes with its placed sensor poses, put on
   the trajectory (``Trajectory.uncertainty``) and checked against I_max and
   I_goal_max (``Plan.realized``).

It keeps every intermediate product (cost map, visibility regions,
wavefront, path, trajectory) and the wall time of each stage, for figures,
outputs and benchmarks, and is a pure function of its arguments.
:func:`plan_problem` plans a :class:`~roughnav.io.problem.Problem` (what the
command line, the simulator and the README use); :func:`plan_path_stages`
runs stages 1–3 only and does not raise when no path exists (for figures of
a failed plan). :func:`site_layers` computes what every plan on one map with
one set of parameters shares (cost map, dilated cost, visibility regions),
once; ``plan(..., site=...)`` plans one start and goal on them (what
:func:`roughnav.batch.plan_many` runs per query), with the same result as
without.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from roughnav import progress as _progress
from roughnav._kernels.clock import compile_seconds
from roughnav.cost.costmap import CostMap, CostParams, cost_map
from roughnav.errors import InputError, NoPathError
from roughnav.planning.endpoints import Endpoints, validate_endpoints
from roughnav.planning.path import Path, Wavefront, no_path_error, plan_wavefront
from roughnav.planning.trajectory.api import Trajectory, plan_trajectory
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.planning.trajectory.realized import (
    RealizedUncertainty,
    failed_fixes,
    realized_uncertainty,
    without_fixes,
)
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams, VisibilityRegion, visibility_regions
from roughnav.terrain.grid import Terrain

__all__ = ["PathStages", "Plan", "SiteLayers", "plan", "plan_path_stages", "plan_problem", "site_layers"]

_T = TypeVar("_T")


@dataclass(frozen=True, eq=False)
class Plan:
    """A complete plan and what it was made of.

    Attributes
    ----------
    terrain : Terrain
        The map planned on.
    robot : Chassis
        The chassis planned for.
    landmarks : tuple of Landmark
        The landmarks it could localize on.
    q_start, q_goal : tuple of float
        The checked configurations ``(x [m], y [m], θ [rad])`` planned between.
    costmap : CostMap
        Stage 1.
    regions : tuple of VisibilityRegion
        Stage 2, one per landmark, in order.
    wavefront : Wavefront
        Stage 3: the path planner's propagation (for paper Fig. 6).
    path : Path
        Stage 3: ``wavefront.path``.
    trajectory : Trajectory
        Stage 4, with the realized uncertainty (``trajectory.uncertainty``).
    timings : dict of str to float
        Wall time [s] of each stage: ``"costmap"``, ``"visibility"``,
        ``"propagation"``, ``"trajectory"``, and ``"total"`` (kernel
        compilation included).
    cost, sensor, uncertainty, lattice : the parameters used
    mode : str
        Path-planning mode (``"exact"`` or ``"paper"``).
    realized : RealizedUncertainty or None
        Stage 5: the uncertainty the trajectory realizes and whether it holds
        within I_max and I_goal_max (it does in a returned plan).
    replanning : tuple of dict
        One entry per replanning round (empty when the first trajectory
        realized its uncertainty): ``round``, ``failed_fixes`` (landmark name
        to the ``(row, col)`` path cells whose fix the placed sensor did not
        get, removed from that landmark's region for the next round), and the
        realized ``realized_max_uncertainty_m``, ``realized_goal_uncertainty_m``.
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
    realized: RealizedUncertainty | None = None
    replanning: tuple[dict[str, Any], ...] = ()
    compile_timings: dict[str, float] = field(default_factory=dict)

    def __repr__(self) -> str:
        p, t = self.path, self.trajectory
        h, w = self.terrain.shape
        return (
            f"Plan({self.mode}, {w}x{h} cells, {len(self.landmarks)} landmarks, path {len(p)} cells "
            f"{p.length:.1f} m Π={p.total_potential:.1f} m I_goal={p.goal_uncertainty:.3f} m, "
            f"{len(p.portions)} portions, trajectory {len(t)} configurations cost {t.cost:.1f} m, "
            f"{len(self.replanning)} replanning rounds, total {self.timings.get('total', math.nan):.2f} s)"
        )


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
    time_limit_s: float | None = None,
    replan_rounds: int = 3,
    site: SiteLayers | None = None,
    progress: _progress.ProgressCallback | None = None,
) -> Plan:
    """Plan a robust motion from q_start to q_goal: path, then trajectory (paper §2.2).

    Stages, each timed: the cost map (§3.1.1), the landmarks' visibility
    regions (§3.1.2), the uncertainty-aware wavefront propagation (§3.2),
    and trajectory planning along the path (§4).

    Parameters
    ----------
    terrain : Terrain
        The elevation map (cell size and elevations in m).
    robot : Chassis
        The chassis.
    landmarks : sequence of Landmark
        Landmarks the robot can localize on (empty: dead reckoning only).
    q_start, q_goal : sequence of 3 float
        Configurations ``(x [m], y [m], θ [rad])``.
    cost : CostParams
        Cost map parameters (their units on the fields).
    sensor : SensorParams
        Landmark sensor: mount on the chassis, range (m), head limits (rad).
    uncertainty : UncertaintyParams
        Drift k [m/m] and the bounds I_max, I_goal_max [m].
    lattice : LatticeParams
        Trajectory search parameters.
    mode : {"exact", "paper"}
        Path-planning mode (see :func:`roughnav.planning.path.api.propagate`).
    heuristic : bool
        A* ordering of the propagation.
    max_labels : int, optional
        Label budget of the propagation [labels].
    memory_limit_mb : float, optional
        Memory bound [MiB] checked against :func:`~roughnav.planning.budget.estimate_plan_memory`
        before any work starts (default: :func:`~roughnav.planning.budget.memory_limit_mb`,
        i.e. ``ROUGHNAV_MEMORY_LIMIT_MB`` or 8192 MiB).
    time_limit_s : float, optional
        Time limit of one stage [s] checked against :func:`~roughnav.planning.budget.estimate_plan_work`
        (plane fit, dilation, visibility) before any work starts (default:
        :func:`~roughnav.planning.budget.time_limit_s`, i.e. ``ROUGHNAV_TIME_LIMIT_S`` or 60 s).
    replan_rounds : int
        Rounds of replanning [-] when the trajectory's realized uncertainty
        breaks I_max or I_goal_max: the path cells whose fix the placed
        sensor did not get stop localizing on that landmark, and the path and
        the trajectory are planned again (0: none).
    site : SiteLayers, optional
        Stages 1–2 and the dilated cost already computed by
        :func:`site_layers` for this terrain, landmarks and parameters (then
        ``timings`` has no ``"costmap"`` and ``"visibility"``); the plan is
        the same as without.
    progress : callable, optional
        Called with a :class:`~roughnav.progress.ProgressEvent` as each
        stage starts, advances (the trajectory's portions), compiles
        kernels and ends (:mod:`roughnav.progress`); from this thread.

    Returns
    -------
    Plan

    Raises
    ------
    TypeError
        If ``robot`` is not a :class:`~roughnav.robot.chassis.Chassis` (e.g. a
        :class:`~roughnav.robot.three_axle.robot.Robot`), ``terrain`` not a
        :class:`~roughnav.terrain.grid.Terrain`, or ``landmarks`` not a
        sequence of :class:`~roughnav.sensing.visibility.Landmark`.
    InputError
        (a ValueError) If q_start or q_goal is malformed, off the map, on
        unknown terrain, or both in the same cell; if ``mode`` is unknown or
        ``max_labels`` is not a positive whole number.
    MemoryBudgetError
        (an InputError) If the estimated memory exceeds ``memory_limit_mb``.
    WorkBudgetError
        (an InputError) If a stage's estimated time exceeds ``time_limit_s``.
    EndpointError
        (a NoPathError) ``reason="trajectory"`` when q_start or q_goal has
        no valid placement (``portion`` None); ``"blocked"`` when either lies
        on a forbidden cell of the cost map.
    NoPathError
        ``reason="trajectory"`` when a portion cannot be followed
        (``portion`` k); ``"blocked"`` when no traversable route joins
        q_start and q_goal;
        ``"uncertainty"`` or ``"budget"`` from the propagation;
        ``"localization"`` when no round's trajectory realizes an
        uncertainty within I_max and I_goal_max.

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
    from roughnav.planning.budget import check_memory, check_work, estimate_plan_memory, estimate_plan_work
    from roughnav.robot.chassis import Chassis

    if not isinstance(robot, Chassis):
        raise TypeError(f"robot must be a roughnav.Robot or another Chassis, got {type(robot).__name__}")
    if mode not in ("exact", "paper"):
        raise InputError(f"mode must be 'exact' or 'paper', got {mode!r}")
    if isinstance(replan_rounds, bool) or not isinstance(replan_rounds, (int, np.integer)) or replan_rounds < 0:
        raise InputError(f"replan_rounds must be a whole number of rounds >= 0, got {replan_rounds!r}")
    if max_labels is not None and (
        isinstance(max_labels, bool) or not isinstance(max_labels, (int, np.integer)) or max_labels < 1
    ):
        raise InputError(f"max_labels must be a positive whole number of labels or None, got {max_labels!r}")
    if not isinstance(terrain, Terrain):
        raise TypeError(
            f"terrain must be a roughnav.Terrain (e.g. Terrain(heights, resolution_m)), got {type(terrain).__name__}"
        )
    if isinstance(landmarks, (str, bytes, dict)):
        raise TypeError(f"landmarks must be a sequence of roughnav.Landmark, got a {type(landmarks).__name__}")
    landmarks = tuple(landmarks)
    for lm in landmarks:
        if not isinstance(lm, Landmark):
            raise TypeError(f"landmarks must be a sequence of roughnav.Landmark, got an item {type(lm).__name__}")
    ends = validate_endpoints(terrain, q_start, q_goal)
    model = SensorModel.of(sensor, robot)  # one sensor height for the path and trajectory steps
    check_memory(
        estimate_plan_memory(terrain, landmarks, uncertainty, lattice, mode, max_labels, model), memory_limit_mb
    )
    check_work(estimate_plan_work(terrain, landmarks, cost, model, uncertainty), time_limit_s)
    clock = _Clock({}, {}, progress)
    t_all, c_all = time.perf_counter(), compile_seconds()
    # 0) the chassis must stand at both ends
    ends.check_placement(robot)
    # 1)-3) cost map, visibility regions, path
    stages = _path_stages(ends, landmarks, cost, model, uncertainty, mode, heuristic, max_labels, clock, site)
    qs, qg = ends.start, ends.goal
    if stages.path is None:
        raise no_path_error(stages.wavefront, qs, qg, uncertainty, max_labels, terrain)
    # 4)-5) trajectory along the path and the uncertainty it realizes; replanned without the fixes
    # the placed sensor did not get, a bounded number of rounds
    search: dict[str, Any] = {"mode": mode, "heuristic": heuristic, "max_labels": max_labels}
    replanning: list[dict[str, Any]] = []
    for rnd in range(replan_rounds + 1):
        path = stages.path
        assert path is not None
        traj, real = _trajectory_stage(ends, robot, stages, landmarks, sensor, uncertainty, lattice, clock)
        if real.ok:
            break
        failed = failed_fixes(path, traj, real)
        replanning.append(
            {
                "round": rnd,
                "failed_fixes": {name: cells for name, cells in failed.items()},
                "realized_max_uncertainty_m": real.max_uncertainty,
                "realized_goal_uncertainty_m": real.goal_uncertainty,
            }
        )
        why = (
            f"the trajectory realizes I = {real.goal_uncertainty:.3f} m at the goal (largest "
            f"{real.max_uncertainty:.3f} m; bounds {uncertainty.goal_max:g} m, {uncertainty.max:g} m)"
        )
        if not failed or rnd == replan_rounds:
            raise _with_rounds(
                NoPathError(
                    f"no plan whose realized uncertainty holds after {rnd} replanning rounds: {why}"
                    + ("" if failed else "; no fix failed (drift alone)"),
                    reason="localization",
                    best_goal_uncertainty=real.goal_uncertainty,
                ),
                replanning,
            )
        regions = without_fixes(stages.regions, failed)
        wf = _propagate(ends, landmarks, model, uncertainty, stages.costmap, regions, search, site, clock)
        stages = PathStages(stages.costmap, regions, wf)
        if wf.path is None:
            raise _with_rounds(
                NoPathError(
                    f"no path without the fixes the trajectory could not realize (round {rnd + 1}): {why}",
                    reason="localization",
                    best_goal_uncertainty=wf.best_goal_uncertainty,
                    expanded=wf.expanded,
                    wavefront=wf,
                ),
                replanning,
            )
    clock.wall["total"] = time.perf_counter() - t_all
    clock.compiled["total"] = compile_seconds() - c_all
    q3 = (qs[0], qs[1], qs[2]), (qg[0], qg[1], qg[2])
    return Plan(
        terrain,
        robot,
        landmarks,
        *q3,
        stages.costmap,
        stages.regions,
        stages.wavefront,
        path,
        traj,
        clock.wall,
        cost,
        sensor,
        uncertainty,
        lattice,
        mode,
        real,
        tuple(replanning),
        clock.compiled,
    )


def _with_rounds(error: NoPathError, rounds: list[dict[str, Any]]) -> NoPathError:
    """``error`` with the replanning rounds made (its ``replanning`` attribute, for ``plan.json``)."""
    error.replanning = tuple(rounds)  # type: ignore[attr-defined]
    return error


def _trajectory_stage(
    ends: Endpoints,
    robot: Any,
    stages: PathStages,
    landmarks: tuple[Landmark, ...],
    sensor: SensorParams,
    uncertainty: UncertaintyParams,
    lattice: LatticeParams,
    clock: _Clock,
) -> tuple[Trajectory, RealizedUncertainty]:
    """Stage 4 along ``stages.path`` and the uncertainty it realizes (stage 5), timed together as ``"trajectory"``."""
    terrain, path = ends.terrain, stages.path
    assert path is not None
    n = len(path.portions)

    def run() -> tuple[Trajectory, RealizedUncertainty]:
        traj = plan_trajectory(
            terrain,
            stages.costmap,
            robot,
            path,
            ends.start,
            ends.goal,
            landmarks,
            sensor=sensor,
            params=lattice,
            progress=lambda k: _progress.advance(clock.progress, "trajectory", k, n),
        )
        real = realized_uncertainty(
            terrain,
            stages.costmap,
            robot,
            traj,
            landmarks,
            sensor=sensor,
            uncertainty=uncertainty,
            forbidden_cost=lattice.forbidden_cost,
        )
        return traj, real

    def note(out: tuple[Trajectory, RealizedUncertainty]) -> str:
        return f"{n} portion{'s' * (n != 1)}, {sum(p.expansions for p in out[0].portions):,} states expanded"

    traj, real = clock.run("trajectory", run, note, total=n)
    return dataclasses.replace(traj, uncertainty=real.uncertainty), real


@dataclass(frozen=True)
class _Clock:
    """Wall time [s] and kernel compile time [s] of each stage, and the callback its progress goes to."""

    wall: dict[str, float]
    compiled: dict[str, float]
    progress: _progress.ProgressCallback | None = None

    def run(
        self, stage: str, run: Callable[[], _T], note: Callable[[_T], str] | None = None, total: int | None = None
    ) -> _T:
        """``run()``, its wall and compile time added to ``wall[stage]`` and ``compiled[stage]``, reported."""
        t0, c0 = time.perf_counter(), compile_seconds()
        with _progress.stage(self.progress, stage, total) as say:
            result = run()
            if note is not None and self.progress is not None:
                say(note(result))
        self.wall[stage] = self.wall.get(stage, 0.0) + time.perf_counter() - t0
        self.compiled[stage] = self.compiled.get(stage, 0.0) + compile_seconds() - c0
        return result


def _path_stages(
    ends: Endpoints,
    landmarks: tuple[Landmark, ...],
    cost: CostParams,
    sensor: SensorModel,
    uncertainty: UncertaintyParams,
    mode: str,
    heuristic: bool,
    max_labels: int | None,
    clock: _Clock,
    site: SiteLayers | None = None,
) -> PathStages:
    """Stages 1–3 between checked endpoints, each timed on ``clock``; neither end on a forbidden cell.

    With ``site``, stages 1–2 (and the dilated cost) are its layers.
    """
    terrain = ends.terrain
    # 1) cost map; neither end on a forbidden cell
    cmap = site.costmap if site is not None else clock.run("costmap", lambda: cost_map(terrain, cost))
    ends.check_cost(cmap)
    # 2) visibility regions (none without landmarks)
    regions: tuple[VisibilityRegion, ...] = (
        site.regions
        if site is not None
        else clock.run("visibility", lambda: _regions(terrain, cmap, landmarks, sensor), _regions_note)
    )
    # 3) path: the uncertainty-aware propagation
    search: dict[str, Any] = {"mode": mode, "heuristic": heuristic, "max_labels": max_labels}
    wf = _propagate(ends, landmarks, sensor, uncertainty, cmap, regions, search, site, clock)
    return PathStages(cmap, regions, wf)


def _propagate(
    ends: Endpoints,
    landmarks: tuple[Landmark, ...],
    sensor: SensorModel,
    uncertainty: UncertaintyParams,
    cmap: CostMap,
    regions: tuple[VisibilityRegion, ...],
    search: dict[str, Any],
    site: SiteLayers | None,
    clock: _Clock,
) -> Wavefront:
    """Stage 3 on given regions (those of stage 2, or of a replanning round), timed as ``"propagation"``."""
    dilated = None if site is None else site.dilated
    return clock.run(
        "propagation",
        lambda: plan_wavefront(
            ends.terrain,
            ends.start,
            ends.goal,
            landmarks,
            sensor=sensor,
            uncertainty=uncertainty,
            costmap=cmap,
            regions=regions,
            dilated=dilated,
            **search,
        ),
        lambda wf: f"{wf.expanded:,} labels expanded",
    )


def _regions(
    terrain: Terrain, cmap: CostMap, landmarks: tuple[Landmark, ...], sensor: SensorModel
) -> tuple[VisibilityRegion, ...]:
    """Stage 2: the landmarks' visibility regions, in order (none without landmarks)."""
    return tuple(visibility_regions(terrain, cmap, landmarks, sensor)) if landmarks else ()


def _regions_note(regions: tuple[VisibilityRegion, ...]) -> str:
    """What stage 2 made, for its progress: the cells each landmark is visible from."""
    seen = (f"{r.landmark.name}: {int(np.count_nonzero(np.isfinite(r.window_distance))):,} cells" for r in regions)
    return ", ".join(seen) or "no landmarks"


@dataclass(frozen=True, eq=False)
class SiteLayers:
    """What every plan on one map with one set of parameters shares, computed once.

    Attributes
    ----------
    costmap : CostMap
        Stage 1: the cost map.
    dilated : DilatedCost or None
        The dilated cost Γ(P, I) of ``costmap`` up to I_max (None without
        dilation or without a finite I_max: the search then does as without
        a site).
    regions : tuple of VisibilityRegion
        Stage 2: the landmarks' visibility regions, in order.
    timings : dict of str to float
        Wall time [s] of ``"costmap"``, ``"dilation"`` and ``"visibility"``.
    """

    costmap: CostMap
    dilated: Any
    regions: tuple[VisibilityRegion, ...]
    timings: dict[str, float] = field(default_factory=dict)

    def __repr__(self) -> str:
        h, w = self.costmap.cost.shape
        levels = "no dilation" if self.dilated is None else f"{len(self.dilated.radii)} dilation levels"
        return f"SiteLayers({w}x{h} cells, {levels}, {len(self.regions)} visibility regions)"


def site_layers(
    terrain: Terrain,
    robot: Any,
    landmarks: Sequence[Landmark],
    *,
    cost: CostParams = CostParams(),
    sensor: SensorParams = SensorParams(),
    uncertainty: UncertaintyParams = UncertaintyParams(),
    progress: _progress.ProgressCallback | None = None,
) -> SiteLayers:
    """The cost map, the dilated cost and the visibility regions that every plan on a site shares.

    Parameters
    ----------
    terrain : Terrain
        The elevation map (cell size and elevations in m).
    robot : Chassis
        The chassis (its reference height places the sensor).
    landmarks : sequence of Landmark
        The landmarks, in the order :func:`plan` gets them.
    cost, sensor, uncertainty : CostParams, SensorParams, UncertaintyParams
        The parameters :func:`plan` gets (units on their fields).
    progress : callable, optional
        The stages' :class:`~roughnav.progress.ProgressEvent` (see :func:`plan`).

    Returns
    -------
    SiteLayers
        For ``plan(terrain, robot, landmarks, ..., site=...)`` with the same
        terrain, robot, landmarks and parameters. No budget is checked
        (:func:`plan` checks its request).

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot
    >>> t = Terrain(np.zeros((40, 80)), 0.1)
    >>> site = site_layers(t, Robot(), ())
    >>> a = plan(t, Robot(), (), (1.5, 2.0, 0.0), (6.5, 2.0, 0.0), site=site)
    >>> b = plan(t, Robot(), (), (1.5, 2.0, 0.0), (6.5, 2.0, 0.0))
    >>> bool(np.array_equal(a.trajectory.x, b.trajectory.x)), sorted(a.timings)
    (True, ['propagation', 'total', 'trajectory'])
    """
    from roughnav.cost.costmap import dilate_cost

    clock = _Clock({}, {}, progress)
    lms = tuple(landmarks)
    cmap = clock.run("costmap", lambda: cost_map(terrain, cost))
    dilated = None
    if uncertainty.dilate_cost and math.isfinite(uncertainty.max):  # as the search builds it (path.model._dilation)
        dilated = clock.run("dilation", lambda: dilate_cost(cmap.cost, terrain.resolution, uncertainty.max))
    model = SensorModel.of(sensor, robot)
    regions = clock.run("visibility", lambda: _regions(terrain, cmap, lms, model), _regions_note)
    return SiteLayers(cmap, dilated, regions, clock.wall)


def plan_problem(
    problem: Any,
    *,
    memory_limit_mb: float | None = None,
    time_limit_s: float | None = None,
    site: SiteLayers | None = None,
    progress: _progress.ProgressCallback | None = None,
) -> Plan:
    """:func:`plan` of a :class:`~roughnav.io.problem.Problem`: its terrain, robot, landmarks and every setting.

    Parameters
    ----------
    problem : Problem
        The request (a :class:`~roughnav.io.problem.Problem`, or any object
        with its attributes; without ``planner`` the defaults of :func:`plan`).
    memory_limit_mb : float, optional
        Memory bound [MiB] (see :func:`plan`).
    time_limit_s : float, optional
        Time limit of one stage [s] (see :func:`plan`).
    site : SiteLayers, optional
        The problem's site layers (:func:`site_layers`), computed once for
        many plans on its terrain with its parameters (see :func:`plan`).
    progress : callable, optional
        The stages' :class:`~roughnav.progress.ProgressEvent` (see :func:`plan`).

    Returns
    -------
    Plan
        Every stage's product and wall time.

    Raises
    ------
    InputError, NoPathError
        As :func:`plan`.

    Examples
    --------
    >>> from roughnav import Problem, Robot, builtin
    >>> ex = builtin("two_landmarks")
    >>> pb = Problem(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor,
    ...              uncertainty=ex.uncertainty)
    >>> len(plan_problem(pb).path.portions) > 1
    True
    """
    params = {name: getattr(problem, name) for name in ("cost", "sensor", "uncertainty", "lattice")}
    settings = _planner_settings(problem)
    terrain, robot, landmarks = problem.terrain, problem.robot, problem.landmarks
    return plan(
        terrain,
        robot,
        landmarks,
        problem.q_start,
        problem.q_goal,
        memory_limit_mb=memory_limit_mb,
        time_limit_s=time_limit_s,
        site=site,
        progress=progress,
        **params,
        **settings,
    )


def _planner_settings(problem: Any) -> dict[str, Any]:
    """``mode``, ``heuristic`` and ``max_labels`` of a problem's ``[planner]`` table (none: the defaults)."""
    planner = getattr(problem, "planner", None)
    if planner is None:
        return {}
    return {
        "mode": planner.mode,
        "heuristic": planner.heuristic,
        "max_labels": planner.max_labels,
        "replan_rounds": int(getattr(planner, "replan_rounds", 3)),
    }


@dataclass(frozen=True, eq=False)
class PathStages:
    """Stages 1–3 of a plan: what path planning made, whether or not it found a path.

    Attributes
    ----------
    costmap : CostMap
        Stage 1: the cost map.
    regions : tuple of VisibilityRegion
        Stage 2: the landmarks' visibility regions, in order.
    wavefront : Wavefront
        Stage 3: the propagation; its ``path`` is None (and ``reason`` says
        why) when no path meets the bounds.
    """

    costmap: CostMap
    regions: tuple[VisibilityRegion, ...]
    wavefront: Wavefront

    @property
    def path(self) -> Path | None:
        """The path found, or None."""
        return self.wavefront.path

    def __repr__(self) -> str:
        return f"PathStages({len(self.regions)} visibility regions, {self.wavefront!r})"


def plan_path_stages(problem: Any) -> PathStages:
    """The cost map, the visibility regions and the wavefront of a problem (stages 1–3 of :func:`plan`).

    Unlike :func:`plan` it returns when no path exists (``wavefront.path``
    None), so that the figures of a failed plan can still be drawn; it
    neither places the chassis nor checks the memory bound.

    Parameters
    ----------
    problem : Problem
        The request (see :func:`plan_problem`).

    Returns
    -------
    PathStages

    Raises
    ------
    InputError
        If the start or the goal is malformed, off the map, on unknown
        terrain or in the goal's cell.
    EndpointError
        If either lies on a forbidden cell of the cost map.
    """
    s = {"mode": "exact", "heuristic": True, "max_labels": None, **_planner_settings(problem)}
    ends = validate_endpoints(problem.terrain, problem.q_start, problem.q_goal)
    unc = problem.uncertainty
    return _path_stages(
        ends,
        tuple(problem.landmarks),
        problem.cost,
        SensorModel.of(problem.sensor, problem.robot),
        unc,
        s["mode"],
        s["heuristic"],
        s["max_labels"],
        _Clock({}, {}),
    )
