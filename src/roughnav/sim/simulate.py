"""Execution simulation: follow a planned trajectory with odometry drift and landmark fixes.

The paper argues that landmark-aware plans are more robust at execution but
shows no execution. This module measures it. One run (:func:`simulate_run`)
drives the robot along a :class:`~roughnav.trajplan.Trajectory`:

* **True motion.** Each step executes the tracker's control (signed length
  u, curvature κ) perturbed by odometry error whose spread per metre is
  proportional to the cost Γ of the cell under the *true* pose (inf cells
  count as ``gamma_cap``). In the robot frame the displacement is
  ``u·(1 + Γ·s) + Γ·σ_w·√|u|·w₁`` forward and ``|u|·Γ·δ + Γ·σ_w·√|u|·w₂``
  sideways, the heading changes by ``κu + Γ·σ_h·√|u|·w₃``; s (slip) and δ
  (lateral drift, i.e. a crab angle) are drawn once per run, w are white.
  Turns on the spot add ``σ_t·√|Δθ|·w₃``.
* **Estimation.** Dead reckoning integrates the commanded motion (the
  wheels do not see slip); an extended Kalman filter on (x, y, θ) fuses
  horizontal range and bearing to a landmark whenever the true pose sees it
  (at most every ``fix_spacing`` metres): the landmark is tracked by the
  plan at that point (or any landmark with ``opportunistic``), the cell
  under the true pose is in its visibility region (range and line of sight
  from the cell's sensor, as in planning), and the landmark is within range
  and the pan/tilt limits from the true pose's sensor on the cell's fitted
  plane. Noise: ``σ_r = range_sigma + range_fraction·r``, ``bearing_sigma``.
* **Control.** Pure pursuit on the estimated pose along the planned arcs
  (densified at ``step``), leg by leg: forward and backward legs with a
  lookahead, turns on the spot to the planned heading.
* **Checks, batched per run.** At the end every true pose is placed with
  :func:`~roughnav.placement.place` in one call; each fix is re-checked
  with the exact sensor pose and :func:`~roughnav.visibility.line_of_sight`.

**Link to the planner's k, and the quantile.** s and δ are independent
``N(0, σ_b²)`` with ``σ_b = k / c_q``, ``c_q = sqrt(-2 ln(1 - q))``
(q = ``quantile``, default 0.95: c_q = 2.448). After a distance d the
bias-driven position error is ``M·(s, δ)`` with M the sum of Γ-weighted
rotations along the way; its norm is at most ``Σ Γ·Δ``, and the error is
isotropic Gaussian, so its radius is Rayleigh with scale at most
``σ_b·Σ Γ·Δ``: its q-quantile is at most ``k·Σ Γ·Δ`` — exactly the
planner's drift ``I' = I + k·d·Γ`` (with equality on a straight run on
uniform terrain). The initial position error is ``N(0, (I_0/c_q)²)`` per
axis, so its q-quantile radius is I_0. Hence **the planner's I(s) is the
q-quantile (95 % by default) of the radius of the dead-reckoning position
error**; the white terms and the heading walk are small additions the
planner's model does not have (defaults below keep them within the slack
``I_0 + k d - sqrt(I_0² + k² d²)``). The planner dilates Γ over the disc of
radius I, so its Γ bounds the cost under any true pose within I of the
path.

After a localization the planner's I is the paper's model ``F·I'``, which is
not derived from the sensor noise, and it assumes the fix happens at the
planned cell: a true pose that drifted out of the visibility region (short
portions at the edge of the range) gets no fix. The error-growth figure
shows both effects; the simulation does not calibrate them away.

The filter knows the noise model except that the biases persist: it treats
them as white with a correlation length ``filter_correlation`` (variance
``σ_b²·L_c`` per metre, matching the bias growth at d = L_c).

:func:`monte_carlo` repeats runs over processes, each run seeded from
``np.random.SeedSequence(seed).spawn(runs)``, so results do not depend on
the number of processes. :func:`compare` plans the landmark-aware and the
landmark-blind path on the same problem and runs both on the same seeds.

References
----------
Paper §1 (odometry drift at execution), §3.1.3 (uncertainty model).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import multiprocessing
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.planning.trajectory.api import Trajectory
from roughnav.planning.trajectory.lattice import arc_samples
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams, line_of_sight, visibility_region
from roughnav.sim import kernel as K
from roughnav.terrain.grid import Terrain

__all__ = [
    "Comparison",
    "MonteCarlo",
    "Outcome",
    "RunResult",
    "Scenario",
    "SimParams",
    "Summary",
    "blind_uncertainty",
    "compare",
    "monte_carlo",
    "rayleigh_factor",
    "scenario",
    "simulate_run",
    "summarize",
    "wilson_interval",
]


# ---------------------------------------------------------------------- parameters and results
@dataclass(frozen=True)
class SimParams:
    """Knobs of the execution simulation (odometry, sensor, filter, tracker).

    Parameters
    ----------
    quantile : float
        q: the planner's uncertainty radius I is the q-quantile of the radial
        dead-reckoning error; sets the bias spread ``σ_b = k / c_q`` and the
        initial spread ``I_0 / c_q`` (see the module notes).
    k : float, optional
        Drift per metre on Γ = 1 terrain [m/m]; default: the plan's
        ``UncertaintyParams.k``.
    initial : float, optional
        Initial uncertainty radius I_0 [m]; default: the plan's
        ``UncertaintyParams.initial``.
    heading_initial : float
        Standard deviation of the initial heading error [rad].
    white : float
        White slip, forward and sideways, per √metre on Γ = 1 [m/√m].
    heading_walk : float
        Heading random walk per √metre on Γ = 1 [rad/√m].
    turn_sigma : float
        Heading error of turns on the spot per √radian [rad/√rad].
    odometry_noise, initial_noise, measurement_noise : float
        Scales (>= 0) of the odometry errors, of the initial pose error and
        of the landmark measurement noise; 0 switches a source off (the
        filter is told the same).
    range_sigma : float
        Range noise at zero range [m].
    range_fraction : float
        Range noise growth per metre of range [m/m].
    bearing_sigma : float
        Bearing noise [rad].
    fix_spacing : float
        Distance travelled between two fixes [m].
    opportunistic : bool
        False: fix only on the landmarks the plan tracks in the current
        portion (the sensor is pointed by the plan; a landmark-blind plan
        runs on dead reckoning). True: on any landmark in view.
    filter_correlation : float
        Correlation length L_c the filter assumes for the slip and drift
        biases [m].
    step : float
        Distance per step of the simulation and spacing of the densified
        plan [m].
    turn_step : float
        Heading change per step of a turn on the spot [rad].
    lookahead : float
        Pure-pursuit lookahead distance [m].
    kappa_max : float
        Largest curvature the tracker commands [1/m].
    spot_angle : float
        The tracker turns on the spot when the lookahead point is more than
        this off its heading [rad].
    end_tolerance : float
        A leg ends when the estimate is this close to its end [m] (or has
        passed it within the lookahead).
    gamma_cap : float
        Γ used for the odometry error on cells the cost map forbids [-].
    goal_tolerance : float, optional
        A run reaches the goal when its true final position is within this
        of q_goal [m]; default: the plan's ``UncertaintyParams.goal_max``.
    max_steps_factor : float
        Step budget as a multiple of the plan's length in steps.

    Raises
    ------
    ValueError
        On a negative or non-finite value, or a quantile outside (0, 1).
    """

    quantile: float = 0.95
    k: float | None = None
    initial: float | None = None
    heading_initial: float = 0.0035
    white: float = 0.01
    heading_walk: float = 0.001
    turn_sigma: float = 0.01
    odometry_noise: float = 1.0
    initial_noise: float = 1.0
    measurement_noise: float = 1.0
    range_sigma: float = 0.05
    range_fraction: float = 0.01
    bearing_sigma: float = 0.01
    fix_spacing: float = 0.25
    opportunistic: bool = False
    filter_correlation: float = 20.0
    step: float = 0.05
    turn_step: float = 0.05
    lookahead: float = 0.6
    kappa_max: float = 2.0
    spot_angle: float = math.radians(60.0)
    end_tolerance: float = 0.02
    gamma_cap: float = 3.0
    goal_tolerance: float | None = None
    max_steps_factor: float = 3.0

    def __post_init__(self) -> None:
        if not 0.0 < float(self.quantile) < 1.0:
            raise ValueError(f"SimParams.quantile must lie in (0, 1), got {self.quantile!r}")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in ("quantile", "opportunistic") or v is None:
                continue
            if not (math.isfinite(float(v)) and float(v) >= 0.0):
                raise ValueError(f"SimParams.{f.name} must be a finite number >= 0, got {v!r}")
        for name in ("step", "turn_step", "lookahead", "kappa_max", "fix_spacing", "max_steps_factor"):
            if not float(getattr(self, name)) > 0.0:
                raise ValueError(f"SimParams.{name} must be > 0, got {getattr(self, name)!r}")


class Outcome(str, enum.Enum):
    """How a run ended."""

    DONE = "done"  # every leg of the plan executed
    TIMEOUT = "timeout"  # the step budget ran out
    OFF_MAP = "off_map"  # the true pose left the map


_OUTCOMES = {K.DONE: Outcome.DONE, K.TIMEOUT: Outcome.TIMEOUT, K.OFF_MAP: Outcome.OFF_MAP}


@dataclass(frozen=True, eq=False)
class RunResult:
    """One simulated execution.

    Attributes
    ----------
    index : int
        Run number (its seed is child ``index`` of the Monte Carlo seed).
    outcome : Outcome
    success : bool
        Reached (final error <= goal tolerance), every true placement valid,
        and the plan executed to its end.
    reached : bool
        ``final_error <= goal_tolerance``.
    all_valid : bool
        Every true pose has a valid placement.
    invalid_poses : int
        Number of true poses without a valid placement.
    invalid_reasons : int
        OR of the :class:`~roughnav.placement.Reason` flags of those poses.
    final_error : float
        Horizontal distance from the true final pose to q_goal [m].
    final_estimate_error : float
        Horizontal distance between the true and the estimated final pose [m].
    max_deviation : float
        Largest horizontal distance from a true pose to the planned
        trajectory (densified at ``step``) [m].
    fixes : int
        Landmark measurements fused.
    fixes_confirmed : int
        Of those, the ones the exact sensor pose (placement) confirms: in
        range and in line of sight.
    distance : float
        Distance driven [m].
    true, estimate : ndarray of shape (n, 3)
        Poses (x, y, θ) at every step [m, m, rad], start included.
    travelled : ndarray of shape (n,)
        Distance driven up to each step [m].
    error : ndarray of shape (n,)
        Horizontal estimation error ``|true - estimate|`` [m].
    predicted : ndarray of shape (n,)
        The planner's I at the path cell nearest to the planned point the
        tracker follows [m].
    nees : ndarray of shape (n,)
        Normalised estimation error squared of (x, y, θ) under the filter's
        covariance [-].
    fix : ndarray of int, shape (n,)
        Bitmask of the landmarks fused at each step.
    """

    index: int
    outcome: Outcome
    success: bool
    reached: bool
    all_valid: bool
    invalid_poses: int
    invalid_reasons: int
    final_error: float
    final_estimate_error: float
    max_deviation: float
    fixes: int
    fixes_confirmed: int
    distance: float
    true: NDArray[np.float64]
    estimate: NDArray[np.float64]
    travelled: NDArray[np.float64]
    error: NDArray[np.float64]
    predicted: NDArray[np.float64]
    nees: NDArray[np.float64]
    fix: NDArray[np.int64]

    def to_dict(self) -> dict[str, Any]:
        """The scalar fields, JSON-ready."""
        return {
            "index": self.index,
            "outcome": self.outcome.value,
            "success": self.success,
            "reached": self.reached,
            "all_valid": self.all_valid,
            "invalid_poses": self.invalid_poses,
            "invalid_reasons": self.invalid_reasons,
            "final_error_m": self.final_error,
            "final_estimate_error_m": self.final_estimate_error,
            "max_deviation_m": self.max_deviation,
            "fixes": self.fixes,
            "fixes_confirmed": self.fixes_confirmed,
            "distance_m": self.distance,
        }


@dataclass(frozen=True)
class Summary:
    """Statistics over the runs of a Monte Carlo.

    Attributes
    ----------
    runs, successes : int
    success_rate : float
    success_interval : (float, float)
        95 % Wilson score interval of the success rate.
    reached_rate, valid_rate : float
        Fraction of runs within the goal tolerance; with every placement valid.
    outcomes : dict of str to int
        Count of each :class:`Outcome`.
    final_error : dict of str to float
        ``mean``, ``median``, ``p95``, ``max`` of the final error to the goal [m].
    max_deviation : dict of str to float
        The same statistics of the largest deviation from the plan [m].
    fixes_mean : float
        Mean number of fixes per run.
    goal_tolerance : float
        [m].
    """

    runs: int
    successes: int
    success_rate: float
    success_interval: tuple[float, float]
    reached_rate: float
    valid_rate: float
    outcomes: dict[str, int]
    final_error: dict[str, float]
    max_deviation: dict[str, float]
    fixes_mean: float
    goal_tolerance: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        d = dataclasses.asdict(self)
        d["success_interval"] = list(self.success_interval)
        return d

    def line(self) -> str:
        """One line: success rate with its interval and the final error."""
        lo, hi = self.success_interval
        return (
            f"success {self.successes}/{self.runs} = {100 * self.success_rate:.1f} % "
            f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f} %), final error median "
            f"{self.final_error['median']:.2f} m, p95 {self.final_error['p95']:.2f} m, "
            f"placements valid {100 * self.valid_rate:.1f} %"
        )


@dataclass(frozen=True, eq=False)
class MonteCarlo:
    """Runs of one plan and their summary.

    Attributes
    ----------
    runs : tuple of RunResult
        In run order.
    summary : Summary
    scenario : Scenario
        What was simulated (plan, predicted I, params).
    seed : int
    elapsed : float
        Wall time [s].
    """

    runs: tuple[RunResult, ...]
    summary: Summary
    scenario: Scenario
    seed: int
    elapsed: float


@dataclass(frozen=True, eq=False)
class Comparison:
    """Landmark-aware against landmark-blind execution on the same seeds.

    Attributes
    ----------
    aware, blind : MonteCarlo
    aware_plan, blind_plan : Plan
    """

    aware: MonteCarlo
    blind: MonteCarlo
    aware_plan: Any
    blind_plan: Any

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summaries and per-run scalars (``roughnav.simulate/1``)."""
        out: dict[str, Any] = {"schema": "roughnav.simulate/1"}
        for name, mc, pl in (("aware", self.aware, self.aware_plan), ("blind", self.blind, self.blind_plan)):
            sc = mc.scenario
            out[name] = {
                "summary": mc.summary.to_dict(),
                "seed": mc.seed,
                "trajectory_length_m": float(sc.trajectory.distance_travelled),
                "predicted_goal_uncertainty_m": float(sc.predicted[-1]),
                "k_m_per_m": sc.k,
                "initial_m": sc.initial,
                "bias_sigma": float(sc.prm[K.P_SIG_BIAS]),
                "landmarks_tracked": sorted({n for n in np.asarray(sc.trajectory.landmark).tolist() if n}),
                "runs": [r.to_dict() for r in mc.runs],
            }
        out["params"] = {k: v for k, v in dataclasses.asdict(self.aware.scenario.params).items()}
        return out


# ---------------------------------------------------------------------- helpers
def rayleigh_factor(quantile: float) -> float:
    """``c_q = sqrt(-2 ln(1 - q))``: the q-quantile radius of a unit isotropic 2-D Gaussian.

    Parameters
    ----------
    quantile : float
        q in (0, 1).

    Returns
    -------
    float

    Examples
    --------
    >>> round(rayleigh_factor(0.95), 4)
    2.4477
    """
    q = float(quantile)
    if not 0.0 < q < 1.0:
        raise ValueError(f"quantile must lie in (0, 1), got {quantile!r}")
    return math.sqrt(-2.0 * math.log1p(-q))


def wilson_interval(successes: int, runs: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default).

    Parameters
    ----------
    successes, runs : int
    z : float
        Normal quantile (1.96: 95 %).

    Returns
    -------
    (float, float)
        Lower and upper bound in [0, 1]; (0, 1) when ``runs`` is 0.

    Examples
    --------
    >>> [round(v, 4) for v in wilson_interval(190, 200)]
    [0.9104, 0.9726]
    """
    n = int(runs)
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    z2 = z * z
    den = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def blind_uncertainty(uncertainty: UncertaintyParams) -> UncertaintyParams:
    """The uncertainty bounds lifted: the planner then returns the cheapest safe path.

    ``max`` and ``goal_max`` become inf and the cost is not dilated (a disc
    of unbounded radius means nothing); k and I_0 are kept, so the path still
    carries the planner's dead-reckoning I(s).

    Parameters
    ----------
    uncertainty : UncertaintyParams

    Returns
    -------
    UncertaintyParams
    """
    return dataclasses.replace(uncertainty, max=math.inf, goal_max=math.inf, dilate_cost=False)


# ---------------------------------------------------------------------- the scenario: what every run shares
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
    sensor : SensorParams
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
    sensor: SensorParams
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


def scenario(
    plan: Any,
    params: SimParams = SimParams(),
    *,
    landmarks: Sequence[Landmark] | None = None,
    goal_tolerance: float | None = None,
) -> Scenario:
    """Prepare the simulation of a plan's trajectory.

    Parameters
    ----------
    plan : Plan
        From :func:`roughnav.planner.plan` (terrain, robot, cost map, path,
        trajectory, sensor and uncertainty parameters are used).
    params : SimParams
    landmarks : sequence of Landmark, optional
        Landmarks present in the world (default: the plan's). A
        landmark-blind plan is run with the problem's landmarks so that
        ``opportunistic`` fixes are possible.
    goal_tolerance : float, optional
        Overrides ``params.goal_tolerance`` [m].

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

    # 1) the plan, densified; legs; predicted I and the landmarks allowed at each dense point
    dense, arc_of, ends = _densify(traj, float(params.step))
    kind, starts, stops = _legs(traj, ends)
    path = plan.path
    from scipy.spatial import cKDTree

    near = cKDTree(np.column_stack([path.x, path.y])).query(dense[:, :2])[1]
    predicted = np.asarray(path.uncertainty, dtype=np.float64)[near]
    names = [lm.name or f"L{i}" for i, lm in enumerate(lms)]
    portion_of_point = np.asarray(traj.portion, dtype=np.int64)[np.r_[0, arc_of + 1]]
    bits = np.zeros(len(traj.portions) + 1, dtype=np.int64)
    for p_i, st in enumerate(traj.portions):  # one entry per portion of the path
        for m, nm in enumerate(names):
            if nm in st.landmarks:
                bits[p_i] |= 1 << m
    if params.opportunistic:
        bits[:] = (1 << len(lms)) - 1
    mask = bits[np.clip(portion_of_point, 0, bits.size - 1)]

    # 2) terrain layers: Γ, fitted planes, visibility of each landmark from each cell (range + line of sight)
    cmap = plan.costmap
    sensor: SensorParams = plan.sensor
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

    # 3) the parameter vector of the kernel
    cq = rayleigh_factor(params.quantile)
    so = float(params.odometry_noise)
    sm = float(params.measurement_noise)
    robot = plan.robot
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
    pan = float(getattr(robot, "sensor_pan_limit", math.pi))
    prm[K.P_PAN_MIN], prm[K.P_PAN_MAX] = -pan, pan
    prm[K.P_TILT_MIN] = float(getattr(robot, "sensor_tilt_min", -math.pi / 2))
    prm[K.P_TILT_MAX] = float(getattr(robot, "sensor_tilt_max", math.pi / 2))
    prm[K.P_GAMMA_CAP] = params.gamma_cap
    prm[K.P_END_TOL] = params.end_tolerance
    budget = float(np.abs(traj.length).sum()) / params.step + float(np.abs(traj.turn).sum()) / params.turn_step
    max_steps = int(params.max_steps_factor * budget) + 400
    return Scenario(
        terrain,
        robot,
        traj,
        lms,
        xyz,
        sensor,
        params,
        tuple(float(v) for v in plan.q_goal),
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


# ---------------------------------------------------------------------- one run
def _run(sc: Scenario, index: int, seed_seq: np.random.SeedSequence) -> RunResult:
    from roughnav.robot.three_axle.placement import place

    p = sc.params
    rng = np.random.default_rng(seed_seq)
    cq = rayleigh_factor(p.quantile)
    sig0 = float(p.initial_noise) * sc.initial / cq
    sth0 = float(p.initial_noise) * p.heading_initial
    bias = rng.standard_normal(2) * (float(p.odometry_noise) * sc.k / cq)
    e0 = rng.standard_normal(3) * np.array([sig0, sig0, sth0])
    nl = len(sc.landmarks)
    noise = rng.standard_normal((sc.max_steps, 3 + 2 * nl))
    t0 = np.asarray(sc.trajectory.x[0]), np.asarray(sc.trajectory.y[0]), np.asarray(sc.trajectory.theta[0])
    q_est = np.array([float(t0[0]), float(t0[1]), float(t0[2])])
    q_true = q_est + e0
    P0 = np.diag([max(sig0, 1e-6) ** 2, max(sig0, 1e-6) ** 2, max(sth0, 1e-6) ** 2])
    S = sc.max_steps
    out_true = np.empty((S, 3))
    out_est = np.empty((S, 3))
    out_idx = np.empty(S, np.int64)
    out_dist = np.empty(S)
    out_fix = np.empty(S, np.int64)
    out_nees = np.empty(S)
    out_pvar = np.empty(S)
    t = sc.terrain
    kind, starts, stops = sc.legs
    n, code = K.run_kernel(
        sc.gamma,
        float(t.origin[0]),
        float(t.origin[1]),
        float(t.resolution),
        sc.vis,
        sc.normal,
        sc.plane_height,
        sc.landmark_xyz,
        np.ascontiguousarray(sc.dense[:, 0]),
        np.ascontiguousarray(sc.dense[:, 1]),
        np.ascontiguousarray(sc.dense[:, 2]),
        sc.mask,
        kind,
        starts,
        stops,
        q_true,
        q_est,
        P0,
        bias,
        noise,
        sc.prm,
        out_true,
        out_est,
        out_idx,
        out_dist,
        out_fix,
        out_nees,
        out_pvar,
    )
    tr = out_true[:n].copy()
    es = out_est[:n].copy()
    fix = out_fix[:n].copy()
    outcome = _OUTCOMES[int(code)]

    # batched checks on the whole run: placements of every true pose, fixes from the exact sensor pose
    pl = place(sc.robot, t, tr[:, 0], tr[:, 1], tr[:, 2])
    valid = np.asarray(pl.valid, dtype=bool)
    reasons = np.asarray(pl.reason, dtype=np.int64)
    confirmed = 0
    sensor = np.asarray(pl.sensor, dtype=np.float64)
    for m in range(nl):  # a few landmarks
        steps = np.flatnonzero((fix >> m) & 1)
        if steps.size:
            s = sensor[steps]
            d = np.linalg.norm(s - sc.landmark_xyz[m], axis=1)
            ok = valid[steps] & (d >= sc.sensor.d_min) & (d <= sc.sensor.d_max)
            ok &= line_of_sight(t, s, sc.landmark_xyz[m], margin=sc.sensor.margin)
            confirmed += int(ok.sum())
    from scipy.spatial import cKDTree

    dev = cKDTree(sc.dense[:, :2]).query(tr[:, :2])[0]
    final_error = float(math.hypot(tr[-1, 0] - sc.q_goal[0], tr[-1, 1] - sc.q_goal[1]))
    err = np.hypot(tr[:, 0] - es[:, 0], tr[:, 1] - es[:, 1])
    reached = final_error <= sc.goal_tolerance
    all_valid = bool(valid.all())
    return RunResult(
        index=index,
        outcome=outcome,
        success=bool(reached and all_valid and outcome is Outcome.DONE),
        reached=bool(reached),
        all_valid=all_valid,
        invalid_poses=int((~valid).sum()),
        invalid_reasons=int(np.bitwise_or.reduce(reasons)) if reasons.size else 0,
        final_error=final_error,
        final_estimate_error=float(err[-1]),
        max_deviation=float(dev.max()),
        fixes=int(np.count_nonzero(fix)),
        fixes_confirmed=confirmed,
        distance=float(out_dist[n - 1]),
        true=tr,
        estimate=es,
        travelled=out_dist[:n].copy(),
        error=err,
        predicted=sc.predicted[out_idx[:n]],
        nees=out_nees[:n].copy(),
        fix=fix,
    )


def simulate_run(
    plan_or_scenario: Any,
    seed: int | np.random.SeedSequence = 0,
    params: SimParams = SimParams(),
    *,
    landmarks: Sequence[Landmark] | None = None,
) -> RunResult:
    """Simulate one execution of a plan's trajectory.

    Parameters
    ----------
    plan_or_scenario : Plan or Scenario
        A plan (prepared with ``params`` and ``landmarks``) or a prepared
        :class:`Scenario` (then ``params`` and ``landmarks`` are ignored).
    seed : int or SeedSequence
        Seed of the run's random generator.
    params : SimParams
    landmarks : sequence of Landmark, optional
        See :func:`scenario`.

    Returns
    -------
    RunResult

    Examples
    --------
    >>> from roughnav.io.builtin import two_landmarks  # doctest: +SKIP
    >>> from roughnav import plan, Robot  # doctest: +SKIP
    >>> ex = two_landmarks()  # doctest: +SKIP
    >>> p = plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, sensor=ex.sensor,
    ...          uncertainty=ex.uncertainty)  # doctest: +SKIP
    >>> simulate_run(p, seed=1).success  # doctest: +SKIP
    True
    """
    sc = (
        plan_or_scenario
        if isinstance(plan_or_scenario, Scenario)
        else scenario(plan_or_scenario, params, landmarks=landmarks)
    )
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    return _run(sc, 0, ss)


# ---------------------------------------------------------------------- Monte Carlo
def _stats(v: NDArray[np.float64]) -> dict[str, float]:
    if v.size == 0:
        return {"mean": math.nan, "median": math.nan, "p95": math.nan, "max": math.nan}
    return {
        "mean": float(v.mean()),
        "median": float(np.median(v)),
        "p95": float(np.quantile(v, 0.95)),
        "max": float(v.max()),
    }


def summarize(runs: Sequence[RunResult], goal_tolerance: float) -> Summary:
    """Summary statistics of runs.

    Parameters
    ----------
    runs : sequence of RunResult
    goal_tolerance : float
        [m], recorded in the summary.

    Returns
    -------
    Summary
    """
    n = len(runs)
    succ = sum(r.success for r in runs)
    fe = np.array([r.final_error for r in runs])
    md = np.array([r.max_deviation for r in runs])
    outcomes = {o.value: sum(r.outcome is o for r in runs) for o in Outcome}
    return Summary(
        runs=n,
        successes=int(succ),
        success_rate=succ / n if n else math.nan,
        success_interval=wilson_interval(int(succ), n),
        reached_rate=sum(r.reached for r in runs) / n if n else math.nan,
        valid_rate=sum(r.all_valid for r in runs) / n if n else math.nan,
        outcomes=outcomes,
        final_error=_stats(fe),
        max_deviation=_stats(md),
        fixes_mean=float(np.mean([r.fixes for r in runs])) if n else math.nan,
        goal_tolerance=float(goal_tolerance),
    )


_WORKER_SCENARIO: Scenario | None = None


def _init_worker(sc: Scenario) -> None:
    global _WORKER_SCENARIO
    _WORKER_SCENARIO = sc
    try:  # one process per core: no nested threads in the placement kernel
        import numba

        numba.set_num_threads(1)
    except Exception:  # pragma: no cover - numba without threading layer
        pass


def _worker_chunk(items: list[tuple[int, np.random.SeedSequence]]) -> list[RunResult]:
    assert _WORKER_SCENARIO is not None
    return [_run(_WORKER_SCENARIO, i, ss) for i, ss in items]


def _default_progress(done: int, total: int, label: str) -> None:
    sys.stderr.write(f"\rsimulate{(' ' + label) if label else ''}: {done}/{total} runs")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def monte_carlo(
    plan_or_scenario: Any,
    runs: int = 200,
    seed: int = 0,
    params: SimParams = SimParams(),
    *,
    workers: int = 1,
    progress: bool | Callable[[int, int, str], None] = False,
    label: str = "",
    landmarks: Sequence[Landmark] | None = None,
    goal_tolerance: float | None = None,
) -> MonteCarlo:
    """Repeat simulated executions of a plan and summarise them.

    Parameters
    ----------
    plan_or_scenario : Plan or Scenario
    runs : int
        Number of runs (>= 1).
    seed : int
        Run i is seeded with child i of ``np.random.SeedSequence(seed)``:
        results do not depend on ``workers``.
    params : SimParams
    workers : int
        Processes (``concurrent.futures.ProcessPoolExecutor``); 1 runs in
        this process.
    progress : bool or callable
        True: a counter on stderr; a callable gets ``(done, total, label)``.
    label : str
        Name shown with the progress.
    landmarks, goal_tolerance
        See :func:`scenario`.

    Returns
    -------
    MonteCarlo

    Raises
    ------
    ValueError
        If ``runs`` or ``workers`` is below 1.
    """
    if int(runs) < 1:
        raise ValueError(f"runs must be >= 1, got {runs!r}")
    if int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    t_start = time.perf_counter()
    sc = (
        plan_or_scenario
        if isinstance(plan_or_scenario, Scenario)
        else scenario(plan_or_scenario, params, landmarks=landmarks, goal_tolerance=goal_tolerance)
    )
    seeds = np.random.SeedSequence(int(seed)).spawn(int(runs))
    items = list(enumerate(seeds))
    report: Callable[[int, int, str], None] | None
    report = _default_progress if progress is True else (progress if callable(progress) else None)
    results: list[RunResult] = []
    if int(workers) == 1:
        for i, ss in items:
            results.append(_run(sc, i, ss))
            if report is not None and ((i + 1) % 10 == 0 or i + 1 == len(items)):
                report(i + 1, len(items), label)
    else:
        nchunks = min(len(items), 8 * int(workers))
        chunks = [items[j::nchunks] for j in range(nchunks)]
        # spawn, not fork: the compiled kernels may already run OpenMP threads in this process
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(
            max_workers=int(workers), mp_context=ctx, initializer=_init_worker, initargs=(sc,)
        ) as pool:
            futures = [pool.submit(_worker_chunk, c) for c in chunks]
            done = 0
            for fut in as_completed(futures):
                part = fut.result()
                results.extend(part)
                done += len(part)
                if report is not None:
                    report(done, len(items), label)
        results.sort(key=lambda r: r.index)
    return MonteCarlo(
        tuple(results), summarize(results, sc.goal_tolerance), sc, int(seed), time.perf_counter() - t_start
    )


# ---------------------------------------------------------------------- the comparison
def compare(
    terrain: Terrain,
    robot: Any,
    landmarks: Sequence[Landmark],
    q_start: Sequence[float],
    q_goal: Sequence[float],
    *,
    runs: int = 200,
    seed: int = 0,
    params: SimParams = SimParams(),
    workers: int = 1,
    progress: bool | Callable[[int, int, str], None] = False,
    plan_kwargs: dict[str, Any] | None = None,
    aware_plan: Any = None,
    blind_plan: Any = None,
) -> Comparison:
    """Execute the landmark-aware and the landmark-blind plan of one problem on the same seeds.

    The landmark-blind plan is the same planner with no landmarks and the
    uncertainty bounds lifted (:func:`blind_uncertainty`): the cheapest safe
    path. Both are judged against the same goal tolerance (``params``'s, or
    the problem's ``I_goal_max``) and run in a world with the same landmarks.

    Parameters
    ----------
    terrain, robot, landmarks, q_start, q_goal
        The problem (see :func:`roughnav.planner.plan`).
    runs, seed, params, workers, progress
        See :func:`monte_carlo`.
    plan_kwargs : dict, optional
        Keyword arguments of :func:`~roughnav.planner.plan` (cost, sensor,
        uncertainty, lattice, mode, ...), shared by both plans.
    aware_plan, blind_plan : Plan, optional
        Plans already made (skips planning).

    Returns
    -------
    Comparison

    Raises
    ------
    NoPathError
        When either plan fails.
    """
    from roughnav.planning.pipeline import plan

    kw = dict(plan_kwargs or {})
    unc = kw.get("uncertainty", UncertaintyParams())
    if aware_plan is None:
        aware_plan = plan(terrain, robot, landmarks, q_start, q_goal, **kw)
    if blind_plan is None:
        kb = dict(kw, uncertainty=blind_uncertainty(unc))
        blind_plan = plan(terrain, robot, (), q_start, q_goal, **kb)
    tol = params.goal_tolerance if params.goal_tolerance is not None else unc.goal_max
    a = monte_carlo(
        aware_plan, runs, seed, params, workers=workers, progress=progress, label="landmark-aware", goal_tolerance=tol
    )
    b = monte_carlo(
        blind_plan,
        runs,
        seed,
        params,
        workers=workers,
        progress=progress,
        label="landmark-blind",
        landmarks=tuple(landmarks),
        goal_tolerance=tol,
    )
    return Comparison(a, b, aware_plan, blind_plan)
