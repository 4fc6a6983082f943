"""Results of simulated executions: one run, the statistics over many, and the Monte Carlo record.

:class:`RunResult` is one execution (its outcome, the checks of its true
poses, its trajectories); :func:`summarize` gives the :class:`Summary` of
many, with the Wilson score interval of the success rate
(:func:`wilson_interval`); :class:`MonteCarlo` holds the runs of one plan
with their :class:`~roughnav.sim.scenario.Scenario`; :func:`calibration`
compares the runs' true position errors with the realized I(s) of the plan
(:class:`Calibration`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from roughnav.sim import kernel as K

if TYPE_CHECKING:
    from roughnav.sim.scenario import Scenario

__all__ = [
    "Calibration",
    "MonteCarlo",
    "Outcome",
    "RunResult",
    "Summary",
    "calibration",
    "configuration_errors",
    "exceedance",
    "summarize",
    "wilson_interval",
]


class Outcome(str, enum.Enum):  # noqa: UP042 - StrEnum would change str(Outcome.DONE)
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
        OR of the :class:`~roughnav.robot.three_axle.placement.Reason` flags of those poses.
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
        Of those, the ones the sensor of the exact placement of the true pose
        sees too (range, head limits, line of sight: the planner's test).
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
    followed : ndarray of int, shape (n,)
        Index of the dense planned point the tracker follows at each step
        (:attr:`~roughnav.sim.scenario.Scenario.dense`).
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
    followed: NDArray[np.int64]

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


@dataclass(frozen=True, eq=False)
class Calibration:
    """How often the true position error of the runs exceeds the plan's realized uncertainty I(s).

    Measured: at configuration j of the trajectory, a run's *true position
    error* is the horizontal distance between its true and its estimated
    position at the first step where the tracker follows the plan at or past
    that configuration (the robot believes it is at configuration j; the
    goal's is the last step of a run that executed the plan to its end);
    configurations a run never reached (it left the map or ran out of steps)
    are not counted. It exceeds when it is larger than the realized I at
    configuration j (``trajectory.uncertainty``, the planner's q-quantile
    radius). An honest model exceeds in about ``1 - q`` of the (run,
    configuration) pairs; the fraction of runs that exceed at *any*
    configuration is naturally higher, since one run has hundreds of
    correlated chances.

    Attributes
    ----------
    quantile : float
        q of the planner's I (0.95).
    runs : int
        Runs with at least one configuration evaluated.
    configurations : int
        Configurations M of the trajectory.
    pairs : int
        (run, configuration) pairs evaluated.
    exceed_any : float
        Fraction of runs whose error exceeds I at one configuration or more.
    exceed_any_interval : (float, float)
        Its 95 % Wilson interval.
    exceed_pairs : float
        Fraction of the evaluated pairs whose error exceeds I.
    exceed_goal : float
        Fraction of the runs that reached the last configuration whose error exceeds I there.
    exceed_worst : float
        The largest fraction, over the configurations, of the runs exceeding I there.
    worst_distance : float
        Distance along the trajectory of that configuration [m].
    planned_goal, realized_goal, simulated_goal : float
        At the last configuration: planned I, realized I and the q-quantile
        of the runs' true error [m].
    profile : dict of str to ndarray of shape (M,)
        Along the trajectory, per configuration: ``distance`` [m], ``planned``
        and ``realized`` I [m], ``error_median`` and ``error_quantile`` of the
        runs' true error [m] (NaN where no run reached the configuration).
    """

    quantile: float
    runs: int
    configurations: int
    pairs: int
    exceed_any: float
    exceed_any_interval: tuple[float, float]
    exceed_pairs: float
    exceed_goal: float
    exceed_worst: float
    worst_distance: float
    planned_goal: float
    realized_goal: float
    simulated_goal: float
    profile: dict[str, NDArray[np.float64]]

    def to_dict(self) -> dict[str, Any]:
        """The scalar fields, JSON-ready (lengths in m)."""
        return {
            "quantile": self.quantile,
            "runs": self.runs,
            "configurations": self.configurations,
            "pairs": self.pairs,
            "exceed_any": self.exceed_any,
            "exceed_any_interval": list(self.exceed_any_interval),
            "exceed_pairs": self.exceed_pairs,
            "exceed_goal": self.exceed_goal,
            "exceed_worst": self.exceed_worst,
            "worst_distance_m": self.worst_distance,
            "planned_goal_uncertainty_m": self.planned_goal,
            "realized_goal_uncertainty_m": self.realized_goal,
            "simulated_goal_error_m": self.simulated_goal,
        }

    def line(self) -> str:
        """One line: the goal's planned, realized and simulated uncertainty, and the exceedance fractions."""
        q = 100 * self.quantile
        return (
            f"at the goal I planned {self.planned_goal:.2f} m, realized {self.realized_goal:.2f} m, "
            f"simulated {q:.0f} % error {self.simulated_goal:.2f} m; error > realized I in "
            f"{100 * self.exceed_pairs:.1f} % of (run, configuration) pairs, in "
            f"{100 * self.exceed_any:.1f} % of runs at some configuration, {100 * self.exceed_goal:.1f} % at the goal, "
            f"{100 * self.exceed_worst:.1f} % at the worst configuration ({self.worst_distance:.1f} m)"
        )


def exceedance(errors: NDArray[np.float64], bound: NDArray[np.float64]) -> tuple[float, float, int, int]:
    """How often errors exceed a bound: per run at any point, and per (run, point) pair.

    Parameters
    ----------
    errors : ndarray of shape (R, M)
        Error of run r at point j [m]; NaN where not evaluated.
    bound : ndarray of shape (M,)
        The bound at each point [m].

    Returns
    -------
    any_fraction : float
        Fraction of the runs with an evaluated point whose error exceeds the bound at one point or more.
    pair_fraction : float
        Fraction of the evaluated pairs whose error exceeds the bound.
    runs, pairs : int
        Runs with an evaluated point; evaluated pairs.

    Examples
    --------
    >>> e = np.array([[0.1, 0.3], [0.1, np.nan], [np.nan, np.nan]])
    >>> exceedance(e, np.array([0.2, 0.2]))
    (0.5, 0.3333333333333333, 2, 3)
    """
    e = np.asarray(errors, dtype=np.float64)
    b = np.asarray(bound, dtype=np.float64)
    if e.ndim != 2 or b.shape != e.shape[1:]:
        raise ValueError(f"errors of shape {e.shape} and bound of shape {b.shape} do not match (R, M) and (M,)")
    seen = np.isfinite(e)
    over = seen & (e > b[None, :])
    rows = np.asarray(seen.any(axis=1), dtype=bool)
    hit = np.asarray(over.any(axis=1), dtype=bool)
    runs = int(rows.sum())
    pairs = int(seen.sum())
    any_f = float(hit[rows].mean()) if runs else math.nan
    pair_f = float(over.sum() / pairs) if pairs else math.nan
    return any_f, pair_f, runs, pairs


def configuration_errors(runs: Sequence[RunResult], configuration_index: NDArray[np.int64]) -> NDArray[np.float64]:
    """The true position error of each run at each configuration of the trajectory.

    Parameters
    ----------
    runs : sequence of RunResult
    configuration_index : ndarray of int, shape (M,)
        Dense index of each configuration
        (:attr:`~roughnav.sim.scenario.Scenario.configuration_index`).

    Returns
    -------
    ndarray of shape (R, M)
        ``|true - estimate|`` [m] at the first step following the plan at or
        past configuration j (the last step of a run that executed the whole
        plan for the configurations its tracker ended short of, within its end
        tolerance); NaN where the run never got there.
    """
    cfg = np.asarray(configuration_index, dtype=np.int64)
    out = np.full((len(runs), cfg.size), np.nan)
    for r_i, r in enumerate(runs):  # one searchsorted per run
        reach = np.maximum.accumulate(r.followed)  # the tracker's index never goes back; be safe
        step = np.searchsorted(reach, cfg, side="left")
        if r.outcome is Outcome.DONE:  # every leg executed: the last step is at the end of the plan
            step = np.minimum(step, reach.size - 1)
        ok = step < reach.size
        out[r_i, ok] = r.error[step[ok]]
    return out


def calibration(mc: MonteCarlo) -> Calibration:
    """The calibration of a plan's realized I(s) against its simulated executions (see :class:`Calibration`).

    Parameters
    ----------
    mc : MonteCarlo
        Runs of one plan (its scenario carries the realized I per configuration).

    Returns
    -------
    Calibration
    """
    sc = mc.scenario
    q = float(sc.params.quantile)
    err = configuration_errors(mc.runs, sc.configuration_index)
    any_f, pair_f, runs, pairs = exceedance(err, sc.realized)
    n_any = int(round(any_f * runs)) if runs else 0
    seen = np.isfinite(err)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # configurations no run reached: NaN
        med = np.nanmedian(err, axis=0)
        qe = np.nanquantile(err, q, axis=0)
    goal = err[seen[:, -1], -1]
    lengths = np.abs(np.asarray(sc.trajectory.length, dtype=np.float64))
    distance = np.r_[0.0, np.cumsum(lengths)]
    reached = seen.sum(axis=0)
    per_cfg = np.where(reached > 0, (seen & (err > sc.realized[None, :])).sum(axis=0) / np.maximum(reached, 1), 0.0)
    worst = int(np.argmax(per_cfg))
    return Calibration(
        quantile=q,
        runs=runs,
        configurations=int(err.shape[1]),
        pairs=pairs,
        exceed_any=any_f,
        exceed_any_interval=wilson_interval(n_any, runs),
        exceed_pairs=pair_f,
        exceed_goal=float((goal > sc.realized[-1]).mean()) if goal.size else math.nan,
        exceed_worst=float(per_cfg[worst]),
        worst_distance=float(distance[worst]),
        planned_goal=float(sc.planned[-1]),
        realized_goal=float(sc.realized[-1]),
        simulated_goal=float(np.quantile(goal, q)) if goal.size else math.nan,
        profile={
            "distance": distance,
            "planned": np.asarray(sc.planned, dtype=np.float64),
            "realized": np.asarray(sc.realized, dtype=np.float64),
            "error_median": med,
            "error_quantile": qe,
        },
    )
