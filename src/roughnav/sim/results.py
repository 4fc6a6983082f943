"""Results of simulated executions: one run, the statistics over many, and the Monte Carlo record.

:class:`RunResult` is one execution (its outcome, the checks of its true
poses, its trajectories); :func:`summarize` gives the :class:`Summary` of
many, with the Wilson score interval of the success rate
(:func:`wilson_interval`); :class:`MonteCarlo` holds the runs of one plan
with their :class:`~roughnav.sim.scenario.Scenario`.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from roughnav.sim import kernel as K

if TYPE_CHECKING:
    from roughnav.sim.scenario import Scenario

__all__ = ["MonteCarlo", "Outcome", "RunResult", "Summary", "summarize", "wilson_interval"]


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
