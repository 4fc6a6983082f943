"""Execution simulation: the model, its parameters (:class:`SimParams`) and the link to the planner's k.

The paper argues that landmark-aware plans are more robust at execution but
shows no execution. The simulator measures it. One run
(:func:`~roughnav.sim.runs.simulate_run`) drives the robot along a
:class:`~roughnav.planning.trajectory.search.Trajectory`:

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
  horizontal range and bearing fixes on the landmarks (see the fix model
  below).
* **Control.** Pure pursuit on the estimated pose along the planned arcs
  (densified at ``step``), leg by leg: forward and backward legs with a
  lookahead, turns on the spot to the planned heading.
* **Checks, batched per run.** At the end every true pose is placed with
  :func:`~roughnav.robot.three_axle.placement.place` in one call; each fix
  is re-checked from the sensor of that exact placement with the planner's
  sight test (:meth:`~roughnav.sensing.sensor.SensorModel.sight`:
  ``fixes_confirmed``).

**The fix model is the planner's.** The realized uncertainty of a plan
(:func:`~roughnav.planning.trajectory.realized.realized_uncertainty`,
``trajectory.uncertainty``) and the simulator localize on the same events:

============================  =====================================  ======================================
                              planner (realized I)                   simulator
============================  =====================================  ======================================
when                          ``d / fix_spacing`` fixes per arc of   one fix per ``fix_spacing`` metres
                              d metres whose arriving configuration  driven while in view (a fix due out of
                              sees a landmark; none on a turn on     view waits for the first step in
                              the spot (``"per_cell"``: spacing =    view); none on a turn on the spot;
                              cell size)                             same spacing (``SimParams.fix_spacing``
                                                                     None: the plan's)
seen                          :meth:`SensorModel.sight` on the       the same test on the true pose's
                              configuration's exact placement:       chassis standing on its cell's fitted
                              head at the mount, range, pan/tilt,    plane (:func:`roughnav.sim.kernel._sees`:
                              line of sight                          mount offsets, h_s, range, pan/tilt,
                                                                     the same compiled line of sight)
which landmarks               every landmark of the plan it sees,    every landmark of the plan in view,
                              F the product over them                each fused (``opportunistic``: any
                                                                     landmark of the world)
effect                        ``I ← min(I', max(I_floor, F·I'))``    EKF range/bearing update; noise from
                              per fix, F = 1 − √(1 − d/d_max)        the floor: ``σ_r = I_floor / c_q``,
                                                                     ``σ_b = I_floor / (c_q·d_max)``
============================  =====================================  ======================================

The accuracy floor is the sensor's accuracy: with that noise one fix at the
longest range d_max gives an isotropic position error whose q-quantile
radius is I_floor (closer, the cross-range part shrinks with the range).
F is the paper's factor and is not derived from a noise model: the planner
shrinks I by F per fix whatever I is, and never below I_floor, while the
filter shrinks the error towards the measurement noise (one fix on a prior
much larger than σ brings it close to I_floor; repeated fixes average below
it). Where they disagree the calibration
(:func:`~roughnav.sim.results.calibration`) shows it. What the simulator
cannot share: the placement of every step (the chassis stands on the
fitted plane instead; the exact placement re-checks each fix afterwards),
and the true pose is not the planned one, so a fix the plan counts on at
the edge of a region is missed by the runs that drifted out of it.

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

After a localization the planner's I is the paper's model ``F·I'`` (see the
fix model above), and it assumes the fix happens at the planned pose: a
true pose that drifted out of the visibility region (short portions at the
edge of the range) gets no fix. The calibration figure shows both effects;
the simulation does not calibrate them away.

The filter knows the noise model except that the biases persist: it treats
them as white with a correlation length ``filter_correlation`` (variance
``σ_b²·L_c`` per metre, matching the bias growth at d = L_c).

:func:`~roughnav.sim.runs.monte_carlo` repeats runs over processes, each
run seeded from ``np.random.SeedSequence(seed).spawn(runs)``, so results do
not depend on the number of processes.
:func:`~roughnav.sim.comparison.compare` plans the landmark-aware and the
landmark-blind path on the same problem and runs both on the same seeds.

The modules of :mod:`roughnav.sim`: this one (the model and its
parameters), :mod:`~roughnav.sim.scenario` (the inputs of every run of a
plan, prepared once), :mod:`~roughnav.sim.kernel` (the compiled step loop),
:mod:`~roughnav.sim.runs` (one run, many runs over processes),
:mod:`~roughnav.sim.results` (run results, statistics and the calibration of the realized I(s)) and
:mod:`~roughnav.sim.comparison` (aware against blind, the JSON record). The
names of those modules stay importable from here.

References
----------
Paper §1 (odometry drift at execution), §3.1.3 (uncertainty model).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from dataclasses import dataclass
from typing import Any

from roughnav.params import param

__all__ = ["SimParams", "rayleigh_factor"]

# the simulator's other names, in the modules they live in; still importable from here
_MOVED = {
    "Scenario": "scenario",
    "scenario": "scenario",
    "simulate_run": "runs",
    "monte_carlo": "runs",
    "Outcome": "results",
    "RunResult": "results",
    "Summary": "results",
    "MonteCarlo": "results",
    "summarize": "results",
    "wilson_interval": "results",
    "Calibration": "results",
    "calibration": "results",
    "Comparison": "comparison",
    "compare": "comparison",
    "blind_uncertainty": "comparison",
}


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
    range_sigma : float, optional
        Range noise at zero range [m]; default ``I_floor / c_q`` (the plan's
        accuracy floor, see the module notes).
    range_fraction : float
        Range noise growth per metre of range [m/m].
    bearing_sigma : float, optional
        Bearing noise [rad]; default ``I_floor / (c_q·d_max)``.
    fix_spacing : float, optional
        Distance driven between two fixes [m]; default the plan's
        ``UncertaintyParams.fix_spacing`` (``"per_cell"``: the cell size).
    opportunistic : bool
        False: fix only on the plan's landmarks, the ones its realized
        uncertainty counts a fix on (a landmark-blind plan runs on dead
        reckoning). True: on any landmark of the world in view.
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

    quantile: float = param(
        0.95, unit="", doc="quantile q of the radial error that the radius I is", gt=0, lt=1, toml=False
    )
    k: float | None = param(None, unit="m/m", doc="drift per metre on Γ = 1 (None: the plan's)", ge=0, toml=False)
    initial: float | None = param(None, unit="m", doc="initial radius I_0 (None: the plan's)", ge=0, toml=False)
    heading_initial: float = param(0.0035, unit="rad", doc="spread of the initial heading error", ge=0, toml=False)
    white: float = param(0.01, unit="m/√m", doc="white slip per √metre on Γ = 1", ge=0, toml=False)
    heading_walk: float = param(0.001, unit="rad/√m", doc="heading random walk per √metre on Γ = 1", ge=0, toml=False)
    turn_sigma: float = param(0.01, unit="rad/√rad", doc="heading error of turns on the spot", ge=0, toml=False)
    odometry_noise: float = param(1.0, unit="", doc="scale of the odometry errors (0: off)", ge=0, toml=False)
    initial_noise: float = param(1.0, unit="", doc="scale of the initial pose error (0: off)", ge=0, toml=False)
    measurement_noise: float = param(1.0, unit="", doc="scale of the measurement noise (0: off)", ge=0, toml=False)
    range_sigma: float | None = param(
        None, unit="m", doc="range noise at zero range (None: floor / c_q)", ge=0, toml=False
    )
    range_fraction: float = param(0.0, unit="m/m", doc="range noise growth per metre of range", ge=0, toml=False)
    bearing_sigma: float | None = param(
        None, unit="rad", doc="bearing noise (None: floor / (c_q d_max))", ge=0, toml=False
    )
    fix_spacing: float | None = param(
        None, unit="m", doc="distance driven between two fixes (None: the plan's)", gt=0, toml=False
    )
    opportunistic: bool = param(False, unit="", doc="fix on any landmark in view (False: the plan's)", toml=False)
    filter_correlation: float = param(20.0, unit="m", doc="correlation length L_c of the biases", ge=0, toml=False)
    step: float = param(0.05, unit="m", doc="distance per simulation step", gt=0, toml=False)
    turn_step: float = param(0.05, unit="rad", doc="heading change per step of a turn on the spot", gt=0, toml=False)
    lookahead: float = param(0.6, unit="m", doc="pure-pursuit lookahead distance", gt=0, toml=False)
    kappa_max: float = param(2.0, unit="1/m", doc="largest curvature the tracker commands", gt=0, toml=False)
    spot_angle: float = param(math.radians(60.0), unit="rad", doc="turn on the spot beyond this", ge=0, toml=False)
    end_tolerance: float = param(0.02, unit="m", doc="a leg ends this close to its end", ge=0, toml=False)
    gamma_cap: float = param(3.0, unit="", doc="Γ of the odometry error on forbidden cells", ge=0, toml=False)
    goal_tolerance: float | None = param(
        None, unit="m", doc="reach radius (None: the plan's goal_max)", ge=0, toml=False
    )
    max_steps_factor: float = param(3.0, unit="", doc="step budget, in plan lengths", gt=0, toml=False)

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
            v = getattr(self, name)
            if v is not None and not float(v) > 0.0:
                raise ValueError(f"SimParams.{name} must be > 0, got {getattr(self, name)!r}")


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


def __getattr__(name: str) -> Any:
    """The names that moved to :mod:`roughnav.sim.scenario`, ``.runs``, ``.results`` and ``.comparison``."""
    if name in _MOVED:
        return getattr(importlib.import_module(f"roughnav.sim.{_MOVED[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
