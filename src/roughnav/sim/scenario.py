"""The scenario of a simulated execution: what every run of one plan shares.

:func:`scenario` prepares, once per plan, the inputs of the compiled step
loop (:mod:`roughnav.sim.kernel`): the planned trajectory densified along
its arcs (:func:`~roughnav.planning.trajectory.lattice.arc_samples`) and cut
into legs, the planner's I along it (planned along the path, realized per
configuration of the trajectory), the landmarks the plan localizes on, the
terrain layers (Γ, fitted planes, elevation for the line of sight) and the
kernel's parameter vector (with the fix spacing and the measurement noise
taken from the plan's uncertainty model, see :mod:`roughnav.sim.simulate`). The model it
prepares is described in :mod:`roughnav.sim.simulate`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.planning.trajectory.lattice import arc_samples
from roughnav.planning.trajectory.search import Trajectory
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark
from roughnav.sim import kernel as K
from roughnav.sim.simulate import SimParams, rayleigh_factor
from roughnav.terrain.grid import Terrain

__all__ = ["Scenario", "measurement_noise", "scenario"]


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything a run needs, prepared once per plan (picklable, sent to each worker once).

    Build it with :func:`scenario`.

    Attributes
    ----------
    terrain : Terrain
    robot : Robot
    trajectory : Trajectory
    landmarks : tuple of Landmark
    landmark_xyz : ndarray of shape (L, 3)
    sensor : SensorModel
        The sensor on the chassis: mount, range, margin and head limits.
    params : SimParams
    q_goal : (float, float, float)
    goal_tolerance : float
    k, initial : float
        Drift per metre and initial radius used [m/m, m].
    dense : ndarray of shape (N, 3)
        Planned trajectory densified at ``params.step``.
    predicted : ndarray of shape (N,)
        Planner's I at the path cell nearest each dense point [m].
    mask : ndarray of int64, shape (N,)
        Bitmask of the landmarks a fix may use at each dense point.
    legs : (kind, first, last) of int64 arrays
        Runs of arcs of one kind (1 forward, -1 backward, 0 turn on the spot).
    gamma, elevation, normal, plane_height : ndarray
        Γ (inf forbidden), the elevation [m], the fitted planes' unit normals
        and heights [m] (NaN made harmless).
    max_steps : int
        Step budget of a run.
    configuration_index : ndarray of int64, shape (M,)
        Dense index of each configuration of the trajectory.
    planned : ndarray of shape (M,)
        The path's I at the path cell nearest each configuration [m].
    realized : ndarray of shape (M,)
        The realized I at each configuration (``trajectory.uncertainty``) [m].
    fix_spacing, floor : float
        The fix model used: metres driven between two fixes, and the accuracy
        floor the measurement noise is derived from [m].
    prm : ndarray
        The kernel's parameter vector (``kernel.P_*``).
    """

    terrain: Terrain
    robot: Any
    trajectory: Trajectory
    landmarks: tuple[Landmark, ...]
    landmark_xyz: NDArray[np.float64]
    sensor: SensorModel
    params: SimParams
    q_goal: tuple[float, float, float]
    goal_tolerance: float
    k: float
    initial: float
    dense: NDArray[np.float64]
    predicted: NDArray[np.float64]
    mask: NDArray[np.int64]
    legs: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]
    gamma: NDArray[np.float64]
    elevation: NDArray[np.float64]
    normal: NDArray[np.float64]
    plane_height: NDArray[np.float64]
    max_steps: int
    configuration_index: NDArray[np.int64]
    planned: NDArray[np.float64]
    realized: NDArray[np.float64]
    fix_spacing: float
    floor: float
    prm: NDArray[np.float64] = field(repr=False)


def _densify(traj: Trajectory, step: float) -> tuple[NDArray, NDArray, NDArray]:
    """Dense configurations along the arcs, the arc of each, and each arc's end index."""
    x = np.asarray(traj.x, dtype=np.float64)
    u = np.asarray(traj.length, dtype=np.float64)
    dt = np.asarray(traj.turn, dtype=np.float64)
    m = u.shape[0]
    if m == 0:
        return np.array([[x[0], traj.y[0], traj.theta[0]]]), np.zeros(0, np.int64), np.zeros(0, np.int64)
    count = np.maximum(1, np.ceil(np.abs(u) / step - 1e-9)).astype(np.int64)
    n = int(count.max())
    xs, ys, ts = arc_samples(x[:-1], traj.y[:-1], traj.theta[:-1], traj.curvature, u, dt, n, count=count)
    keep = np.arange(n)[None, :] < count[:, None]
    pts = np.stack([xs[keep], ys[keep], ts[keep]], axis=1)
    dense = np.vstack([[x[0], traj.y[0], traj.theta[0]], pts])
    ends = np.cumsum(count)
    return dense, np.repeat(np.arange(m), count), ends


def _legs(traj: Trajectory, ends: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Runs of arcs of one kind (1 forward, -1 backward, 0 turn on the spot): kind, first and last dense index."""
    u = np.asarray(traj.length, dtype=np.float64)
    kind = np.where(u > 0, 1, np.where(u < 0, -1, 0)).astype(np.int64)
    if kind.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    first = np.flatnonzero(np.r_[True, kind[1:] != kind[:-1]])
    last = np.r_[first[1:] - 1, kind.size - 1]
    starts = np.r_[0, ends][first]
    return kind[first], starts.astype(np.int64), ends[last].astype(np.int64)


def _landmark_masks(
    plan_landmarks: Sequence[Landmark], lms: Sequence[Landmark], n: int, opportunistic: bool
) -> NDArray[np.int64]:
    """Bitmask of the landmarks a fix may use at each of ``n`` dense points.

    Those the plan localizes on (its landmarks: the realized uncertainty
    counts a fix on any of them the placed sensor sees), or every landmark of
    the world with ``opportunistic``.
    """
    names = {lm.name for lm in plan_landmarks}
    bits = 0
    for m, lm in enumerate(lms):
        if opportunistic or lm.name in names:
            bits |= 1 << m
    return np.full(n, bits, dtype=np.int64)


def _terrain_layers(
    terrain: Terrain, cmap: Any, lms: Sequence[Landmark]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Γ, the elevation, landmark positions and the fitted planes.

    Returns ``(gamma, elevation, landmark_xyz, normal, plane_height)``;
    unknown planes become horizontal planes at height 0 (the kernel reads
    them only under a pose on the map); unknown elevation stays NaN (it
    blocks a line of sight).
    """
    xyz = np.zeros((len(lms), 3))
    for m, lm in enumerate(lms):
        xyz[m] = lm.position(terrain)
    normal = np.nan_to_num(np.asarray(cmap.normal, dtype=np.float64), nan=0.0)
    normal[..., 2] = np.where(normal[..., 2] > 0, normal[..., 2], 1.0)
    plane_h = np.nan_to_num(np.asarray(cmap.plane_height, dtype=np.float64), nan=0.0)
    gamma = np.ascontiguousarray(cmap.cost, dtype=np.float64)
    return gamma, np.ascontiguousarray(terrain.elevation, dtype=np.float64), xyz, normal, plane_h


def measurement_noise(params: SimParams, sensor: SensorModel, floor: float) -> tuple[float, float, float]:
    """The fix's noise: ``(range σ at 0 m [m], range σ growth [m/m], bearing σ [rad])``, before scaling.

    ``range_sigma`` and ``bearing_sigma`` default to the planner's accuracy
    floor I_floor: ``σ_r = I_floor / c_q`` and ``σ_b = I_floor / (c_q·d_max)``,
    so one fix at the sensor's longest range has an isotropic position error
    whose q-quantile radius is I_floor (closer, the cross-range part is
    smaller).

    Parameters
    ----------
    params : SimParams
        ``quantile``, ``range_sigma`` [m], ``range_fraction`` [m/m], ``bearing_sigma`` [rad].
    sensor : SensorModel
        Its ``d_max`` [m].
    floor : float
        I_floor [m] of the plan's uncertainty model.

    Returns
    -------
    (float, float, float)

    Examples
    --------
    >>> from roughnav.sensing.visibility import SensorParams
    >>> s = SensorModel(SensorParams(d_max=6.0))
    >>> [round(v, 5) for v in measurement_noise(SimParams(), s, 0.1)]
    [0.04085, 0.0, 0.00681]
    """
    cq = rayleigh_factor(params.quantile)
    sr = float(floor) / cq if params.range_sigma is None else float(params.range_sigma)
    sb = float(floor) / (cq * sensor.d_max) if params.bearing_sigma is None else float(params.bearing_sigma)
    return sr, float(params.range_fraction), sb


def _param_vector(
    params: SimParams, sensor: SensorModel, k: float, terrain: Terrain, spacing: float, floor: float
) -> NDArray[np.float64]:
    """The kernel's parameter vector (``kernel.P_*``) of ``params``, the sensor, the drift k [m/m], the grid,
    the fix spacing [m] and the accuracy floor [m]."""
    cq = rayleigh_factor(params.quantile)
    so = float(params.odometry_noise)
    sm = float(params.measurement_noise)
    prm = np.zeros(K.N_PARAMS)
    prm[K.P_STEP] = params.step
    prm[K.P_TURN_STEP] = params.turn_step
    prm[K.P_LOOKAHEAD] = params.lookahead
    prm[K.P_KAPPA_MAX] = params.kappa_max
    prm[K.P_SPOT_ANGLE] = params.spot_angle
    prm[K.P_SIG_BIAS] = so * k / cq
    prm[K.P_SIG_WHITE] = so * params.white
    prm[K.P_SIG_HEAD] = so * params.heading_walk
    prm[K.P_SIG_TURN] = so * params.turn_sigma
    prm[K.P_FILTER_LC] = params.filter_correlation
    sr, sf, sb = measurement_noise(params, sensor, floor)
    prm[K.P_RANGE_A] = sm * sr
    prm[K.P_RANGE_B] = sm * sf
    prm[K.P_BEARING] = sm * sb
    prm[K.P_FIX_SPACING] = spacing
    prm[K.P_HS] = sensor.h_s
    prm[K.P_MOUNT_X] = float(sensor.params.mount_x)
    prm[K.P_MOUNT_Y] = float(sensor.params.mount_y)
    prm[K.P_MARGIN] = sensor.margin
    prm[K.P_LOS_STEP] = float(terrain.resolution) / 2.0  # line_of_sight's default sampling
    prm[K.P_DMIN] = sensor.d_min
    prm[K.P_DMAX] = sensor.d_max
    prm[K.P_PAN_MIN], prm[K.P_PAN_MAX], prm[K.P_TILT_MIN], prm[K.P_TILT_MAX] = sensor.limits
    prm[K.P_GAMMA_CAP] = params.gamma_cap
    prm[K.P_END_TOL] = params.end_tolerance
    prm[K.P_X0], prm[K.P_Y0] = float(terrain.origin[0]), float(terrain.origin[1])
    prm[K.P_RES] = float(terrain.resolution)
    return prm


def scenario(
    plan: Any,
    params: SimParams = SimParams(),
    *,
    landmarks: Sequence[Landmark] | None = None,
    goal_tolerance: float | None = None,
    sensor: SensorModel | None = None,
) -> Scenario:
    """Prepare the simulation of a plan's trajectory.

    Parameters
    ----------
    plan : Plan
        From :func:`roughnav.planning.pipeline.plan` (terrain, robot, cost
        map, path, trajectory, sensor and uncertainty parameters are used).
    params : SimParams
        The simulation's knobs (units on :class:`~roughnav.sim.simulate.SimParams`).
    landmarks : sequence of Landmark, optional
        Landmarks present in the world (default: the plan's). A
        landmark-blind plan is run with the problem's landmarks so that
        ``opportunistic`` fixes are possible.
    goal_tolerance : float, optional
        Overrides ``params.goal_tolerance`` [m].
    sensor : SensorModel, optional
        The sensor on the chassis (mount [m], range [m], margin [m], head limits
        [rad]); default ``SensorModel.of(plan.sensor, plan.robot)``.

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        If no finite goal tolerance is given or implied, or the trajectory is
        empty.
    """
    traj: Trajectory = plan.trajectory
    if len(traj) < 1:
        raise ValueError("the trajectory has no configuration")
    terrain: Terrain = plan.terrain
    unc: UncertaintyParams = plan.uncertainty
    lms = tuple(plan.landmarks if landmarks is None else landmarks)
    tol = goal_tolerance if goal_tolerance is not None else params.goal_tolerance
    tol = float(unc.goal_max if tol is None else tol)
    if not math.isfinite(tol):
        raise ValueError(
            "the goal tolerance is not finite: give SimParams.goal_tolerance (the plan's "
            "UncertaintyParams.goal_max is inf)"
        )
    k = float(unc.k if params.k is None else params.k)
    i0 = float(unc.initial if params.initial is None else params.initial)
    model = SensorModel.of(plan.sensor, plan.robot) if sensor is None else sensor

    # the planner's fix model: its spacing (per_cell: one fix per cell driven), its accuracy floor
    spacing = float(params.fix_spacing) if params.fix_spacing is not None else (unc.spacing or terrain.resolution)
    floor = float(unc.floor)

    # 1) the plan, densified; legs; planned and realized I; the landmarks a fix may use
    dense, _, ends = _densify(traj, float(params.step))
    kind, starts, stops = _legs(traj, ends)
    path = plan.path
    from scipy.spatial import cKDTree

    tree = cKDTree(np.column_stack([path.x, path.y]))
    path_unc = np.asarray(path.uncertainty, dtype=np.float64)
    predicted = path_unc[tree.query(dense[:, :2])[1]]
    cfg_index = np.r_[0, ends].astype(np.int64)
    planned = path_unc[tree.query(np.column_stack([traj.x, traj.y]))[1]]
    realized = _realized(plan, traj, unc)
    mask = _landmark_masks(plan.landmarks, lms, dense.shape[0], params.opportunistic)

    # 2) terrain layers: Γ, elevation (line of sight), fitted planes
    gamma, elev, xyz, normal, plane_h = _terrain_layers(terrain, plan.costmap, lms)

    # 3) the parameter vector of the kernel, and the step budget
    prm = _param_vector(params, model, k, terrain, spacing, floor)
    budget = float(np.abs(traj.length).sum()) / params.step + float(np.abs(traj.turn).sum()) / params.turn_step
    max_steps = int(params.max_steps_factor * budget) + 400
    return Scenario(
        terrain,
        plan.robot,
        traj,
        lms,
        xyz,
        model,
        params,
        (float(plan.q_goal[0]), float(plan.q_goal[1]), float(plan.q_goal[2])),
        tol,
        k,
        i0,
        dense,
        predicted,
        mask,
        (kind, starts, stops),
        gamma,
        elev,
        normal,
        plane_h,
        max_steps,
        cfg_index,
        planned,
        realized,
        spacing,
        floor,
        prm,
    )


def _realized(plan: Any, traj: Trajectory, unc: UncertaintyParams) -> NDArray[np.float64]:
    """The realized I per configuration [m]: ``trajectory.uncertainty``, computed when the trajectory has none."""
    if traj.uncertainty is not None:
        return np.asarray(traj.uncertainty, dtype=np.float64)
    from roughnav.planning.trajectory.realized import realized_uncertainty

    return realized_uncertainty(
        plan.terrain,
        plan.costmap,
        plan.robot,
        traj,
        plan.landmarks,
        sensor=plan.sensor,
        uncertainty=unc,
        forbidden_cost=plan.lattice.forbidden_cost,
    ).uncertainty
