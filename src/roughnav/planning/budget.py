"""Memory estimate of a planning request, checked before any work starts.

The large allocations of :func:`roughnav.plan` are known from the problem
alone, before any of them is made. What is resident at the peak:

* the process itself (:data:`BASE_BYTES`: the interpreter, numpy, numba and
  the compiled kernels);
* the products every later stage keeps: the cost map
  (:func:`~roughnav.cost.costmap.cost_map`, about
  :data:`COSTMAP_BYTES_PER_CELL` bytes per cell) and the visibility regions
  (one float64 window per landmark, as far as the sensor reaches);
* then the larger of the two searches, which never run at the same time:

  - the propagation: the dilated cost stack Γ(P, I)
    (:func:`~roughnav.cost.costmap.dilate_cost`, R·H·W·8 bytes, R the
    dilation levels ``I_max`` / resolution + 1, at most 64), its per-cell
    layers (:data:`SEARCH_BYTES_PER_CELL` plus 1 byte per landmark: the
    fix layers, the visibility flags, the bounds, the per-cell summaries
    and the wavefront it returns) and its labels, :data:`LABEL_BYTES` each;
    before them, and not at the same time, the float64 distance layer of
    every landmark from which the fix layers are made (9 bytes per cell and
    landmark, with the flags); The label
    count is a measured rate, not a bound (``benchmarks/bench_site.py``):
    :data:`LABELS_PER_CELL_LEVEL` labels per cell and dilation level for the
    exact search, :data:`LABELS_PER_CELL_GAP` per cell with a gap
    (``UncertaintyParams.gap``), :data:`LABELS_PER_CELL_PAPER` per cell in
    ``"paper"`` mode and without landmarks; at most ``max_labels``;
  - the trajectory search of one portion: 9 bytes per (cell, heading bin)
    of the portion's planning area and about 100 bytes per possible state
    (``max_expansions`` × controls, ``max_expansions`` capped at 2 000 000
    like the search's own arrays), as documented in
    :func:`~roughnav.planning.trajectory.api.plan_trajectory`. A portion
    between two localizations is at most ``I_max / k`` long (I grows by at
    least k per metre, Γ >= 1), one inside a region spans its window: the
    area's box is taken as a square of the longer of the two, the map
    without landmarks (the searches of the site benchmark stay within it).

The estimate is meant to be within a factor 1.5 of the measured peak (the
benchmark records both), so that the guard refuses, up front and with the
numbers, what would exhaust the machine and nothing that fits:
:func:`check_memory` raises :class:`MemoryBudgetError` (a
:class:`~roughnav.errors.InputError`, so the command line exits 2 with one
line) naming the crop and the resolution that would fit.

Time: the stages whose work grows as cells·(radius/resolution)² are
estimated the same way, by counting their work from the problem
(:func:`estimate_work`, one :class:`StageWork` each):

* the plane fit of the cost map: cells × cells of the disc CD
  (``r_cd / resolution``), the residual pass that walks every disc (and, near
  the border, the moments pass), plus a cost per cell;
* the dilation Γ(P, I): cells × levels × rows of the largest disc
  (``I_max / resolution``), plus the row maxima of every half-width;
* the visibility regions: per landmark, the cells of the window the sensor
  range reaches (``(d_max + h_s) / resolution``), times the samples of a
  line of sight for the ``"exact"`` method.

The count becomes seconds at :data:`WORK_RATES`, operations per second
fitted by ``benchmarks/calibrate_budget.py`` to its runs on the machine of the
record (``benchmarks/results-2026-12-19.md``, 2 cores shared with other
work), times two: an estimate is about half the time that machine took, so
a refusal is a stage that would have run past twice the limit there. The
plane fit has three rates: a cost per cell (FFT moments, solve), the SIMD
pass over the row runs of the discs that lie inside the map, and the walk
of the disc cell by cell for the cells within ``r_cd`` of the border (about
5 times slower per disc cell).
:func:`check_work` refuses a stage above the time limit
(:func:`time_limit_s`: ``--time-limit-s``, ``ROUGHNAV_TIME_LIMIT_S``,
default :data:`DEFAULT_TIME_LIMIT_S`) with a :class:`WorkBudgetError` whose
one line gives the numbers and what would fit.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from roughnav.errors import InputError

__all__ = [
    "COSTMAP_BYTES_PER_CELL",
    "DEFAULT_MEMORY_LIMIT_MB",
    "DEFAULT_TIME_LIMIT_S",
    "LABEL_BYTES",
    "SIM_RUN_BYTES",
    "WORK_RATES",
    "MemoryBudgetError",
    "MemoryEstimate",
    "StageWork",
    "WorkBudgetError",
    "check_memory",
    "check_simulation_memory",
    "check_work",
    "estimate_area_work",
    "estimate_memory",
    "estimate_plan_memory",
    "estimate_plan_work",
    "estimate_problem_memory",
    "estimate_problem_work",
    "estimate_work",
    "memory_limit_mb",
    "time_limit_s",
    "what_fits",
]

#: Resident bytes of the process before any stage: the interpreter, numpy, scipy, numba and the kernels.
BASE_BYTES = 200 * 2**20
#: Bytes per cell of the cost map and its intermediate layers (146 measured at 2048²).
COSTMAP_BYTES_PER_CELL = 150
#: Bytes per cell of the propagation's layers other than Γ(P, I) (plus 1 per landmark: where it is visible);
#: with the labels of a search with a gap, 73 per cell were measured at 4096² (bench_site).
SEARCH_BYTES_PER_CELL = 100
#: Resident bytes per propagation label: Π and I, cell, parent (24) and its heap entry (12); the label
#: arrays double, but the pages beyond the last label are never touched.
LABEL_BYTES = 40
#: Labels per cell and dilation level of the exact search (measured on the site benchmark: 3.0 at 512²,
#: 4.8 at 1024²; the count grows with the number of (Π, I) trade-offs, not with a bound).
LABELS_PER_CELL_LEVEL = 3.5
#: Labels per cell of the ``"paper"`` mode (one node per cell and its replacements), and of either mode
#: without landmarks (I = I_0 + k·Π along every path: one trade-off per cell).
LABELS_PER_CELL_PAPER = 2.0
#: Labels per cell of the exact search with a gap (``UncertaintyParams.gap`` > 0): its largest label
#: arrays are those of the paper-mode run that gives the first incumbent, whose budget is one label
#: per cell (the gap drops the labels that cannot beat the incumbent by the factor 1 + gap: on the
#: site benchmark, all of them).
LABELS_PER_CELL_GAP = 1.0
#: Bytes per possible lattice state (max_expansions × controls) of the trajectory search.
STATE_BYTES = 100
#: Bytes per (cell, heading bin) of a portion's state tables.
STATE_TABLE_BYTES = 9
#: Default memory bound [MiB] when neither the caller nor ``ROUGHNAV_MEMORY_LIMIT_MB`` gives one.
DEFAULT_MEMORY_LIMIT_MB = 8192
_MAX_LEVELS = 64
_MAX_STATES_EXPANDED = 2_000_000


@dataclass(frozen=True)
class MemoryEstimate:
    """Estimated peak memory of a planning request, by stage [bytes].

    Attributes
    ----------
    costmap, dilation, visibility, labels, trajectory : int
        Bytes of each stage's large arrays (``dilation`` and ``labels``: of
        the propagation).
    levels : int
        Dilation levels R of the Γ(P, I) stack (1 without dilation).
    labels_bound : int
        Number of propagation labels assumed.
    base : int
        The process before any stage (:data:`BASE_BYTES`).
    search : int
        The propagation's per-cell layers besides Γ(P, I).
    fixes : int
        The landmarks' distance layers the fix layers are made from (freed before Γ(P, I) is made).
    """

    costmap: int
    dilation: int
    visibility: int
    labels: int
    trajectory: int
    levels: int
    labels_bound: int
    base: int = 0
    search: int = 0
    fixes: int = 0
    request: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def propagation(self) -> int:
        """Bytes of the propagation: Γ(P, I), its layers and its labels, or before them its distance layers."""
        return max(self.fixes, self.dilation + self.search + self.labels)

    @property
    def total(self) -> int:
        """The peak [bytes]: the process, the kept products, and the larger of the two searches."""
        return self.base + self.costmap + self.visibility + max(self.propagation, self.trajectory)

    @property
    def total_mb(self) -> float:
        """:attr:`total` in MiB."""
        return self.total / 2**20

    def describe(self) -> str:
        """One line: the total and its largest parts, in MiB."""
        parts = [
            ("process", self.base),
            ("cost map", self.costmap),
            ("visibility", self.visibility),
            (f"dilated cost ({self.levels} levels)", self.dilation),
            ("search layers", self.search),
            (f"labels ({self.labels_bound})", self.labels),
            ("trajectory search", self.trajectory),
        ]
        return f"{self.total_mb:.0f} MiB (" + ", ".join(f"{n} {b / 2**20:.0f}" for n, b in parts) + " MiB)"


class MemoryBudgetError(InputError):
    """A request whose estimated memory exceeds the bound (the message gives the estimate).

    Attributes
    ----------
    estimate : MemoryEstimate
    limit_mb : float
    fits : str
        What would fit (a crop or a resolution), or empty.
    """

    def __init__(self, estimate: MemoryEstimate, limit_mb: float, what: str = "planning", fits: str = "") -> None:
        self.estimate = estimate
        self.limit_mb = float(limit_mb)
        self.fits = fits
        super().__init__(
            f"{what} would need about {estimate.describe()}, more than the memory limit of {limit_mb:g} MiB; "
            + (f"{fits} would fit, or " if fits else "")
            + "crop or resample the terrain, lower I_max, set [planner] max_labels or [lattice] max_expansions, "
            "or raise the limit (--memory-limit-mb, ROUGHNAV_MEMORY_LIMIT_MB)"
        )


def estimate_memory(
    shape: tuple[int, int],
    resolution: float,
    *,
    i_max: float,
    dilate_cost: bool = True,
    n_landmarks: int = 0,
    mode: str = "exact",
    max_labels: int | None = None,
    max_expansions: int = 20000,
    controls: int = 12,
    heading_bins: int = 72,
    gap: float = 0.0,
    k: float = 0.05,
    sensor_reach: float = 13.0,
    exact_labels: float = 0.0,
) -> MemoryEstimate:
    """Estimate the peak memory of planning on a grid.

    Parameters
    ----------
    shape : (H, W)
        Grid shape [cells].
    resolution : float
        Cell size [m].
    i_max : float
        ``UncertaintyParams.max`` [m] (sets the dilation levels).
    dilate_cost : bool
        ``UncertaintyParams.dilate_cost``.
    n_landmarks : int
        Number of landmarks.
    mode : {"exact", "paper"}
        Path-planning mode.
    max_labels : int, optional
        Label budget of the propagation [labels].
    max_expansions : int
        ``LatticeParams.max_expansions`` [states].
    controls : int
        Number of lattice controls.
    heading_bins : int
        ``LatticeParams.heading_bins``.
    gap : float
        ``UncertaintyParams.gap`` [-].
    k : float
        ``UncertaintyParams.k`` [m/m] (bounds a portion's length).
    sensor_reach : float
        ``d_max + h_s`` [m], the half-width of a visibility window.
    exact_labels : float
        With a gap, the labels of the exact search before the gap applies
        (``UncertaintyParams.exact_label_count``; 0: the gap from the first label, inf: the exact search's estimate).

    Returns
    -------
    MemoryEstimate

    Examples
    --------
    >>> e = estimate_memory((1024, 1024), 0.1, i_max=6.3)
    >>> e.levels, round(e.dilation / 2**20)
    (64, 512)
    """
    h, w = int(shape[0]), int(shape[1])
    cells = h * w
    if dilate_cost and math.isfinite(i_max):
        levels = min(int(math.ceil(max(i_max, 0.0) / resolution - 1e-9)) + 1, _MAX_LEVELS)
    else:
        levels = 1
    dilation = levels * cells * 8 if levels > 1 else 0
    window = _window_cells(shape, resolution, sensor_reach)
    visibility = int(n_landmarks * window * 8 + (window * 3 * 8 if n_landmarks else 0))  # + one window's sensor poses
    if mode == "exact" and n_landmarks and gap > 0 and exact_labels < LABELS_PER_CELL_LEVEL * levels * cells:
        bound = int(math.ceil(max(LABELS_PER_CELL_GAP * cells, exact_labels)))
    elif mode == "exact" and n_landmarks:
        bound = int(math.ceil(LABELS_PER_CELL_LEVEL * cells * levels))
    else:
        bound = int(math.ceil(LABELS_PER_CELL_PAPER * cells))
    if max_labels is not None:
        bound = min(bound, int(max_labels))
    search = cells * (SEARCH_BYTES_PER_CELL + n_landmarks)
    # the search sizes its state arrays for at most _MAX_STATES_EXPANDED expansions (trajplan)
    states = min(int(max_expansions), _MAX_STATES_EXPANDED) * controls
    if n_landmarks and k > 0 and math.isfinite(i_max):
        side = max(2.0 * sensor_reach, i_max / k) / resolution  # the area box of the longest portion
        box = min(float(h), side) * min(float(w), side)
    else:
        box = float(cells)  # one portion from start to goal
    trajectory = int(box * heading_bins * STATE_TABLE_BYTES) + states * STATE_BYTES
    return MemoryEstimate(
        cells * COSTMAP_BYTES_PER_CELL,
        dilation,
        visibility,
        bound * LABEL_BYTES,
        trajectory,
        levels,
        bound,
        BASE_BYTES,
        search,
        cells * 9 * n_landmarks,
        {
            "shape": (h, w),
            "resolution": float(resolution),
            "i_max": i_max,
            "dilate_cost": dilate_cost,
            "n_landmarks": n_landmarks,
            "mode": mode,
            "max_labels": max_labels,
            "max_expansions": max_expansions,
            "controls": controls,
            "heading_bins": heading_bins,
            "gap": gap,
            "k": k,
            "sensor_reach": sensor_reach,
            "exact_labels": exact_labels,
        },
    )


def _window_cells(shape: tuple[int, int], resolution: float, reach: float) -> float:
    """Cells of a visibility window of half-width ``reach`` [m], bounded by the map."""
    side = 2.0 * math.ceil(reach / resolution) + 2.0
    return min(float(shape[0]), side) * min(float(shape[1]), side)


def what_fits(estimate: MemoryEstimate, limit_mb: float) -> str:
    """The square crop and the resolution of the same request whose estimate is within ``limit_mb`` [MiB].

    Empty when the estimate does not say what it was made of (built by hand).
    """
    req = estimate.request
    if not req:
        return ""
    h, w = req["shape"]
    res = req["resolution"]
    budget = limit_mb * 2**20

    def at(shape: tuple[int, int], r: float) -> float:
        return float(
            estimate_memory(shape, r, **{k: v for k, v in req.items() if k not in ("shape", "resolution")}).total
        )

    def cropped(side_m: float) -> float:  # a square crop of that side [m], at the same resolution
        n = max(1, int(side_m / res))
        return at((min(h, n), min(w, n)), res)

    def coarser(r: float) -> float:  # the same extent at resolution r
        return at((max(1, int(round(h * res / r))), max(1, int(round(w * res / r)))), r)

    return _either(
        ("a crop of side <=", _edge(cropped, budget, res, max(h, w) * res), " m"),
        ("a resolution >=", _edge(coarser, budget, res, max(h, w) * res), " m"),
    )


def estimate_plan_memory(
    terrain: Any,
    landmarks: Any,
    uncertainty: Any,
    lattice: Any,
    mode: str = "exact",
    max_labels: int | None = None,
    sensor: Any = None,
) -> MemoryEstimate:
    """:func:`estimate_memory` of the arguments of :func:`roughnav.plan`.

    Parameters
    ----------
    terrain : Terrain
    landmarks : sequence of Landmark
    uncertainty : UncertaintyParams
    lattice : LatticeParams
    mode : {"exact", "paper"}
    max_labels : int, optional
    sensor : SensorModel or SensorParams, optional
        The sensor (its reach sets the visibility windows; default ``SensorParams()`` on no chassis).

    Returns
    -------
    MemoryEstimate
    """
    from roughnav.planning.trajectory.lattice import control_set
    from roughnav.sensing.visibility import SensorParams, as_sensor_model

    try:
        n_controls = len(control_set(lattice, terrain.resolution, 1.0))
    except Exception:
        n_controls = 12
    model = as_sensor_model(SensorParams() if sensor is None else sensor)
    return estimate_memory(
        terrain.shape,
        terrain.resolution,
        i_max=uncertainty.max,
        dilate_cost=uncertainty.dilate_cost,
        n_landmarks=len(landmarks),
        mode=mode,
        max_labels=max_labels,
        max_expansions=lattice.max_expansions,
        controls=n_controls,
        heading_bins=lattice.heading_bins,
        gap=getattr(uncertainty, "gap", 0.0),
        k=uncertainty.k,
        sensor_reach=model.d_max + model.h_s,
        exact_labels=uncertainty.exact_label_count(terrain.shape[0] * terrain.shape[1]),
    )


def estimate_problem_memory(problem: Any) -> MemoryEstimate:
    """:func:`estimate_memory` of a :class:`~roughnav.io.problem.Problem`."""
    from roughnav.sensing.sensor import SensorModel

    return estimate_plan_memory(
        problem.terrain,
        problem.landmarks,
        problem.uncertainty,
        problem.lattice,
        problem.planner.mode,
        problem.planner.max_labels,
        SensorModel.of(problem.sensor, problem.robot),
    )


def memory_limit_mb(limit_mb: float | None = None) -> float:
    """The memory bound [MiB]: ``limit_mb``, else ``ROUGHNAV_MEMORY_LIMIT_MB``, else the default.

    Raises
    ------
    InputError
        If the bound is not a positive number.
    """
    return _limit(limit_mb, "limit_mb", "ROUGHNAV_MEMORY_LIMIT_MB", DEFAULT_MEMORY_LIMIT_MB, "MiB")


def _limit(value: float | None, name: str, env_name: str, default: float, unit: str) -> float:
    """A positive limit: ``value``, else the environment variable ``env_name``, else ``default``."""
    source = name
    if value is None:
        env = os.environ.get(env_name)
        if env is None:
            return float(default)
        source = env_name
        try:
            value = float(env)
        except ValueError:
            raise InputError(f"{source} = {env!r} is not a number of {unit}") from None
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{source} must be a positive number of {unit}, got {value!r}")
    return v


def check_memory(estimate: MemoryEstimate, limit_mb: float | None = None, what: str = "planning") -> MemoryEstimate:
    """Refuse an estimate above the memory bound.

    Parameters
    ----------
    estimate : MemoryEstimate
    limit_mb : float, optional
        Bound [MiB] (default: :func:`memory_limit_mb`).
    what : str
        What is refused, for the message.

    Returns
    -------
    MemoryEstimate
        ``estimate``, when within the bound.

    Raises
    ------
    MemoryBudgetError
        With the estimate and the bound in the message.
    """
    limit = memory_limit_mb(limit_mb)
    if estimate.total_mb > limit:
        raise MemoryBudgetError(estimate, limit, what, what_fits(estimate, limit))
    return estimate


#: Bytes one simulated run keeps at least (its result record, the per-run arrays of the summary),
#: before its per-configuration errors (8 bytes each).
SIM_RUN_BYTES = 4096


def check_simulation_memory(runs: int, configurations: int = 2, plans: int = 2, limit_mb: float | None = None) -> int:
    """Refuse a Monte Carlo simulation whose results alone would exceed the memory bound.

    Parameters
    ----------
    runs : int
        Runs per plan [runs].
    configurations : int
        Configurations of the largest plan (2 when not yet known: a lower bound).
    plans : int
        Plans simulated (``roughnav simulate``: the landmark-aware and the landmark-blind one).
    limit_mb : float, optional
        Memory bound [MiB] (default: :func:`memory_limit_mb`).

    Returns
    -------
    int
        The estimate [bytes], when the runs fit.

    Raises
    ------
    InputError
        Naming ``--runs``, the estimate and the most runs that would fit.

    Examples
    --------
    >>> check_simulation_memory(200) < 10 * 2**20
    True
    """
    limit = memory_limit_mb(limit_mb)
    per_run = plans * (SIM_RUN_BYTES + 8 * max(int(configurations), 2))
    est = int(runs) * per_run
    if est > limit * 2**20:
        fit = int(limit * 2**20 // per_run)
        raise InputError(
            f"--runs {runs}: the results of {runs} runs x {plans} plans would need about {est / 2**20:.0f} MiB, "
            f"more than the memory limit of {limit:g} MiB; --runs <= {fit} would fit (or raise the limit)"
        )
    return est


# ---------------------------------------------------------------------------- time

#: Default time limit of one stage [s] when neither the caller nor ``ROUGHNAV_TIME_LIMIT_S`` gives one.
DEFAULT_TIME_LIMIT_S = 60.0
#: Operations per second of the work counts (see the module docstring): the plane fit's cost per cell
#: (FFT moments, solve) and its two passes over the disc (cells whose disc lies inside the map, in SIMD
#: row runs; cells near the border, the disc walked cell by cell), the dilation and the visibility.
#: Twice the rates ``benchmarks/calibrate_budget.py`` fitted (plane fit) or measured (fastest run) on
#: the machine of ``benchmarks/results-2026-12-19.md``.
WORK_RATES: dict[str, float] = {
    "plane fit cells": 1.3e7,
    "plane fit inside": 4.4e9,
    "plane fit border": 8.1e8,
    "dilation": 5.3e9,
    "visibility": 8.7e7,
    "planning area": 1.0e9,
}
_RADIUS_TOL = 1e-9  # the tolerance of cost.plane.disc_offsets on the squared radius


@dataclass(frozen=True)
class StageWork:
    """The work of one stage, counted from the problem before it runs.

    Attributes
    ----------
    stage : str
        ``"plane fit"``, ``"dilation"`` or ``"visibility"``.
    operations : float
        The count (cell-disc operations for the plane fit, cell-row operations
        for the dilation, cell-sample operations for the visibility).
    seconds : float
        Estimated time [s]: the count at :data:`WORK_RATES`.
    what : str
        What was counted, in words and numbers.
    fits : callable
        ``fits(seconds) -> str``: the changes of the problem within which
        the stage takes at most that long (for the message).
    """

    stage: str
    operations: float
    seconds: float
    what: str
    fits: Callable[[float], str]


class WorkBudgetError(InputError):
    """A stage whose estimated time exceeds the limit (the message gives the numbers and what would fit).

    Attributes
    ----------
    work : StageWork
    limit_s : float
    """

    def __init__(self, work: StageWork, limit_s: float) -> None:
        self.work = work
        self.limit_s = float(limit_s)
        super().__init__(
            f"the {work.stage} stage would take about {work.seconds:.3g} s ({work.operations:.3g} operations: "
            f"{work.what}), more than the stage time limit of {limit_s:g} s; {work.fits(self.limit_s)} would fit, "
            "or raise the limit (--time-limit-s, ROUGHNAV_TIME_LIMIT_S)"
        )


def _disc_cells(rho: float) -> float:
    """Cells whose centres lie within ``rho`` cells of a centre (as ``cost.plane.disc_offsets`` counts them)."""
    r2 = rho * rho * (1.0 + _RADIUS_TOL)
    if not math.isfinite(r2):
        return math.inf
    rmax = int(math.floor(math.sqrt(r2)))
    if rmax > 1_000_000:  # the exact count would take long; the area is within 0.1 % there
        return math.pi * r2
    d = np.arange(-rmax, rmax + 1, dtype=np.float64)
    return float(np.sum(2.0 * np.floor(np.sqrt(np.maximum(r2 - d * d, 0.0))) + 1.0))


def _edge(work_of: Callable[[float], float], budget: float, lo: float, hi: float) -> float | None:
    """The value v in [lo, hi] where ``work_of`` (monotone) crosses ``budget``, by geometric bisection.

    None when no value of the interval is within the budget.
    """
    inside_lo = work_of(lo) <= budget
    if inside_lo == (work_of(hi) <= budget):
        return None if not inside_lo else (hi if work_of(hi) <= work_of(lo) else lo)
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if (work_of(mid) <= budget) == inside_lo:
            lo = mid
        else:
            hi = mid
    return lo if inside_lo else hi


def _either(*options: tuple[str, float | None, str]) -> str:
    """``"a <= x m or b >= y m"`` of the options ``(text, value, unit)`` that have a value.

    The value is rounded to 3 digits towards what fits: down after ``<=``, up after ``>=``.
    """

    def rounded(value: float, up: bool) -> float:
        q = 10.0 ** (math.floor(math.log10(abs(value))) - 2) if value else 1.0
        return (math.ceil(value / q) if up else math.floor(value / q)) * q

    parts = [
        f"{text} {rounded(value, text.endswith('>=')):.3g}{unit}" for text, value, unit in options if value is not None
    ]
    return " or ".join(parts) if parts else "no smaller problem of this kind"


def _plane_fit_ops(h: float, w: float, resolution: float, r_cd: float) -> tuple[float, float]:
    """Cell-disc operations of the plane fit: (cells whose disc lies inside the map, the others) x disc cells."""
    rho = r_cd / resolution
    disc = _disc_cells(rho)
    reach = math.floor(rho * math.sqrt(1.0 + _RADIUS_TOL))
    inside = max(0.0, h - 2.0 * reach) * max(0.0, w - 2.0 * reach)
    return inside * disc, (h * w - inside) * disc


def _plane_fit_seconds(h: float, w: float, resolution: float, r_cd: float) -> float:
    inside, border = _plane_fit_ops(h, w, resolution, r_cd)
    fixed = h * w / WORK_RATES["plane fit cells"]  # the FFT moments and the per-cell solve
    return fixed + inside / WORK_RATES["plane fit inside"] + border / WORK_RATES["plane fit border"]


def _dilation_ops(cells: float, resolution: float, i_max: float) -> float:
    """Cell-row operations of :func:`~roughnav.cost.dilation.dilate_cost` up to ``i_max`` (64 levels at most)."""
    reach = int(math.floor(i_max / resolution * (1.0 + _RADIUS_TOL)))  # radius of the largest disc [cells]
    levels = min(int(math.ceil(i_max / resolution - 1e-9)) + 1, _MAX_LEVELS)
    # each level takes the maxima of the disc's 2D+1 rows; first, the row maxima of every half-width
    return cells * (levels * (2.0 * reach + 1.0) + (reach + 1.0) * (1.0 + reach / 16.0))


def _visibility_ops(shape: tuple[int, int], resolution: float, n: int, reach: float, samples: bool) -> float:
    window = _window_cells(shape, resolution, reach)
    return n * window * (max(1.0, 2.0 * reach / resolution) if samples else 1.0)


def estimate_work(
    shape: tuple[int, int],
    resolution: float,
    *,
    r_cd: float,
    i_max: float = 0.0,
    dilate_cost: bool = False,
    n_landmarks: int = 0,
    sensor_reach: float = 0.0,
    method: str = "sweep",
) -> tuple[StageWork, ...]:
    """Count the work of the stages that grow as cells·(radius/resolution)².

    Parameters
    ----------
    shape, resolution
        Grid shape (H, W) [cells] and cell size [m], as for :func:`estimate_memory`.
    r_cd : float
        ``CostParams.r_cd`` [m], the radius of the plane-fit disc.
    i_max : float
        ``UncertaintyParams.max`` [m], the largest dilation radius.
    dilate_cost : bool
        ``UncertaintyParams.dilate_cost`` (no dilation stage without it).
    n_landmarks : int
        Number of landmarks (no visibility stage without one).
    sensor_reach : float
        ``SensorModel.d_max + SensorModel.h_s`` [m], the half-width of a visibility window.
    method : {"sweep", "exact"}
        Visibility method (``"exact"`` samples every line of sight).

    Returns
    -------
    tuple of StageWork
        The plane fit, then the dilation and the visibility when they run.

    Examples
    --------
    >>> w = estimate_work((1000, 1000), 0.01, r_cd=2.0)
    >>> w[0].stage, f"{w[0].operations:.3g}"
    ('plane fit', '1.26e+11')
    """
    h, w = float(shape[0]), float(shape[1])
    cells, res = h * w, float(resolution)
    dilation_rate, visibility_rate = WORK_RATES["dilation"], WORK_RATES["visibility"]

    def plane_fit(r: float, r_cd: float) -> float:  # seconds at resolution r, the same extent
        return _plane_fit_seconds(h * res / r, w * res / r, r, r_cd)

    def dilation(r: float, i: float) -> float:
        return _dilation_ops(cells * (res / r) ** 2, r, i) / dilation_rate

    out = [
        StageWork(
            "plane fit",
            sum(_plane_fit_ops(h, w, res, r_cd)),
            plane_fit(res, r_cd),
            f"{shape[1]} x {shape[0]} cells x {_disc_cells(r_cd / res):.0f} cells in the disc CD of "
            f"r_cd = {r_cd:g} m at {res:g} m",
            lambda t: _either(
                ("r_cd <=", _edge(lambda r: plane_fit(res, r), t, res, r_cd), " m"),
                ("a resolution >=", _edge(lambda r: plane_fit(r, r_cd), t, res, 1e6 * res), " m"),
            ),
        )
    ]
    if dilate_cost and math.isfinite(i_max) and i_max > 0:
        out.append(
            StageWork(
                "dilation",
                _dilation_ops(cells, res, i_max),
                dilation(res, i_max),
                f"Γ(P, I) on {shape[1]} x {shape[0]} cells up to I_max = {i_max:g} m at {res:g} m",
                lambda t: (
                    _either(
                        ("I_max <=", _edge(lambda i: dilation(res, i), t, res, i_max), " m"),
                        ("a resolution >=", _edge(lambda r: dilation(r, i_max), t, res, 1e6 * res), " m"),
                    )
                    + " or dilate_cost = false"
                ),
            )
        )
    if n_landmarks > 0:
        exact = method == "exact"

        def visibility(d: float) -> float:
            return _visibility_ops(shape, res, n_landmarks, d, exact) / visibility_rate

        out.append(
            StageWork(
                "visibility",
                _visibility_ops(shape, res, n_landmarks, sensor_reach, exact),
                visibility(sensor_reach),
                f"{n_landmarks} landmark window(s) of sensor reach {sensor_reach:g} m at {res:g} m"
                + (" sampled by line of sight" if exact else ""),
                lambda t: (
                    _either(("d_max + h_s <=", _edge(visibility, t, res, sensor_reach), " m")) + " or fewer landmarks"
                ),
            )
        )
    return tuple(out)


def estimate_plan_work(terrain: Any, landmarks: Any, cost: Any, sensor: Any, uncertainty: Any) -> tuple[StageWork, ...]:
    """:func:`estimate_work` of the arguments of :func:`roughnav.plan` (the ``"sweep"`` visibility it uses)."""
    from roughnav.sensing.visibility import as_sensor_model  # a SensorModel, or SensorParams on no chassis

    return estimate_work(
        terrain.shape,
        terrain.resolution,
        r_cd=cost.r_cd,
        i_max=uncertainty.max,
        dilate_cost=uncertainty.dilate_cost,
        n_landmarks=len(landmarks),
        sensor_reach=sensor.d_max + as_sensor_model(sensor).h_s,
    )


def _area_ops(n_cells: float, rho: float, h: float) -> float:
    """Cell tests of painting ``n_cells`` discs of ``rho`` cells into a map of ``h`` rows (rows off the map skipped)."""
    side = 2.0 * math.floor(rho) + 1.0
    return n_cells * min(side, h) * side


def estimate_area_work(
    shape: tuple[int, int], resolution: float, *, path_cells: float, radius: float, what: str = ""
) -> StageWork:
    """The work of painting the planning area of the trajectory step (a disc around every path cell).

    Parameters
    ----------
    shape, resolution
        Grid shape (H, W) [cells] and cell size [m].
    path_cells : float
        Path cells whose discs are painted [cells].
    radius : float
        Disc radius ``(r_robot + α·I)·widen`` [m].
    what : str
        Where the numbers come from (for the message).

    Returns
    -------
    StageWork
        The ``"planning area"`` stage.

    Examples
    --------
    >>> w = estimate_area_work((100, 100), 0.1, path_cells=50, radius=1.0)
    >>> w.stage, w.operations
    ('planning area', 22050.0)
    """
    h, res = float(shape[0]), float(resolution)

    def seconds(r: float) -> float:
        return _area_ops(path_cells, r / res, h) / WORK_RATES["planning area"]

    return StageWork(
        "planning area",
        _area_ops(path_cells, radius / res, h),
        seconds(radius),
        f"{path_cells:.0f} path cells x a disc of {radius:.3g} m at {res:g} m" + (f" ({what})" if what else ""),
        lambda t: _either(("a planning-area radius (r_robot + α·I) <=", _edge(seconds, t, res, radius), " m")),
    )


def estimate_problem_work(problem: Any) -> tuple[StageWork, ...]:
    """:func:`estimate_work` of a :class:`~roughnav.io.problem.Problem`, and its planning area.

    The planning area is counted at its least: the straight path from the
    start to the goal, each cell's disc of radius ``r_robot + α·I_0`` (the
    initial uncertainty, the first attempt): a problem refused for it would
    take longer still.
    """
    from roughnav.sensing.sensor import SensorModel

    sensor = SensorModel.of(problem.sensor, problem.robot)
    works = estimate_plan_work(problem.terrain, problem.landmarks, problem.cost, sensor, problem.uncertainty)
    t = problem.terrain
    (r0, c0), (r1, c1) = (t.nearest_cell(q[0], q[1]) for q in (problem.q_start, problem.q_goal))
    cells = float(max(abs(int(r1) - int(r0)), abs(int(c1) - int(c0))) + 1)
    i0 = min(problem.uncertainty.initial, problem.uncertainty.max)
    radius = float(problem.robot.bounding_radius) + problem.lattice.area_alpha * i0
    area = estimate_area_work(
        t.shape, t.resolution, path_cells=cells, radius=radius, what="the straight path, I_0, area_alpha"
    )
    return (*works, area)


def time_limit_s(limit_s: float | None = None) -> float:
    """The time limit of one stage [s]: ``limit_s``, else ``ROUGHNAV_TIME_LIMIT_S``, else the default.

    Like :func:`memory_limit_mb`, an :class:`~roughnav.errors.InputError` when it is not a positive number.
    """
    return _limit(limit_s, "limit_s", "ROUGHNAV_TIME_LIMIT_S", DEFAULT_TIME_LIMIT_S, "s")


def check_work(works: tuple[StageWork, ...], limit_s: float | None = None) -> tuple[StageWork, ...]:
    """Refuse the first stage whose estimated time exceeds the limit.

    Parameters
    ----------
    works : tuple of StageWork
        From :func:`estimate_work`.
    limit_s : float, optional
        Limit of one stage [s] (default: :func:`time_limit_s`).

    Returns
    -------
    tuple of StageWork
        ``works``, when every stage is within the limit.

    Raises
    ------
    WorkBudgetError
        Naming the stage, its count, its estimated time and what would fit.
    """
    limit = time_limit_s(limit_s)
    for work in works:
        if work.seconds > limit:
            raise WorkBudgetError(work, limit)
    return works
