"""The scenario of a simulated execution: what every run of one plan shares.

:func:`scenario` prepares, once per plan, the inputs of the compiled step
loop (:mod:`roughnav.sim.kernel`): the planned trajectory densified along
its arcs (:func:`~roughnav.planning.trajectory.lattice.arc_samples`) and cut
into legs, the planner's I along it, the landmarks the plan tracks at each
point, the terrain layers (Γ, fitted planes, the ``"exact"`` visibility
region of each landmark) and the kernel's parameter vector. The model it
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
from roughnav.sensing.visibility import Landmark, visibility_region
from roughnav.sim import kernel as K
from roughnav.sim.simulate import SimParams, rayleigh_factor
from roughnav.terrain.grid import Terrain

__all__ = ["Scenario", "scenario"]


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
    vis: NDArray[np.uint8]
    normal: NDArray[np.float64]
    plane_height: NDArray[np.float64]
    max_steps: int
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
    traj: Trajectory, lms: Sequence[Landmark], arc_of: NDArray[np.int64], opportunistic: bool
) -> NDArray[np.int64]:
    """Bitmask of the landmarks a fix may use at each dense point: those the plan tracks in its portion."""
    names = [lm.name or f"L{i}" for i, lm in enumerate(lms)]
    portion_of_point = np.asarray(traj.portion, dtype=np.int64)[np.r_[0, arc_of + 1]]
    bits = np.zeros(len(traj.portions) + 1, dtype=np.int64)
    for p_i, st in enumerate(traj.portions):  # one entry per portion of the path
        for m, nm in enumerate(names):
            if nm in st.landmarks:
                bits[p_i] |= 1 << m
    if opportunistic:
        bits[:] = (1 << len(lms)) - 1
    return bits[np.clip(portion_of_point, 0, bits.size - 1)]


def _terrain_layers(
    terrain: Terrain, cmap: Any, lms: Sequence[Landmark], sensor: SensorModel
) -> tuple[NDArray[np.float64], NDArray[np.uint8], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Γ, the visibility of each landmark from each cell (range + line of sight), landmark positions, fitted planes.

    Returns ``(gamma, vis, landmark_xyz, normal, plane_height)``; unknown
    planes become horizontal planes at height 0 (the kernel reads them only
    under a pose on the map).
    """
    h, w = terrain.shape
    vis = np.zeros((len(lms), h, w), dtype=np.uint8)
    xyz = np.zeros((len(lms), 3))
    for m, lm in enumerate(lms):
        xyz[m] = lm.position(terrain)
        vis[m] = visibility_region(terrain, cmap, lm, sensor, method="exact").mask
    normal = np.nan_to_num(np.asarray(cmap.normal, dtype=np.float64), nan=0.0)
    normal[..., 2] = np.where(normal[..., 2] > 0, normal[..., 2], 1.0)
    plane_h = np.nan_to_num(np.asarray(cmap.plane_height, dtype=np.float64), nan=0.0)
    gamma = np.ascontiguousarray(cmap.cost, dtype=np.float64)
    return gamma, vis, xyz, normal, plane_h


def _param_vector(params: SimParams, sensor: SensorModel, k: float, terrain: Terrain) -> NDArray[np.float64]:
    """The kernel's parameter vector (``kernel.P_*``) of ``params``, the sensor, the drift k [m/m] and the grid."""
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
    prm[K.P_RANGE_A] = sm * params.range_sigma
    prm[K.P_RANGE_B] = sm * params.range_fraction
    prm[K.P_BEARING] = sm * params.bearing_sigma
    prm[K.P_FIX_SPACING] = params.fix_spacing
    prm[K.P_HS] = sensor.h_s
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

    # 1) the plan, densified; legs; predicted I and the landmarks allowed at each dense point
    dense, arc_of, ends = _densify(traj, float(params.step))
    kind, starts, stops = _legs(traj, ends)
    path = plan.path
    from scipy.spatial import cKDTree

    near = cKDTree(np.column_stack([path.x, path.y])).query(dense[:, :2])[1]
    predicted = np.asarray(path.uncertainty, dtype=np.float64)[near]
    mask = _landmark_masks(traj, lms, arc_of, params.opportunistic)

    # 2) terrain layers: Γ, fitted planes, visibility of each landmark from each cell (range + line of sight)
    gamma, vis, xyz, normal, plane_h = _terrain_layers(terrain, plan.costmap, lms, model)

    # 3) the parameter vector of the kernel, and the step budget
    prm = _param_vector(params, model, k, terrain)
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
        vis,
        normal,
        plane_h,
        max_steps,
        prm,
    )
