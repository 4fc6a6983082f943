"""The control lattice of the trajectory planner: controls, arcs and heading bins.

A configuration is ``q = (x, y, θ)`` (metres, radians). A *control* moves the
rover from q along an exact circular arc of curvature κ [1/m] over a signed
length u [m] (u < 0: backward), or turns it on the spot by an angle Δθ [rad]
(LAMA is skid-steered). The trajectory planner applies every control of the
set to a configuration and checks the placement at samples along the arc,
at most half a cell apart.

Everything here is whole-array numpy: the samples of all controls of many
configurations come out of one call.

References
----------
Paper §4.2: "The planning step incrementally builds a graph of discrete
configurations that can be reached from the initial configuration by applying
sequences of discrete controls during a short time interval."
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav._kernels.angles import wrap
from roughnav.params import param, part

__all__ = [
    "Controls",
    "LatticeParams",
    "arc_sample_count",
    "arc_samples",
    "control_set",
    "heading_bin",
    "wrap_angle",
]


def _tolerance(name: str, default: tuple[float, float, float], *, doc: str, x_doc: str) -> Any:
    """A ``(dx [m], dy [m], dθ [rad])`` tolerance field, written as ``<name>_x_m``, ``_y_m``, ``_theta_deg``."""
    return param(
        default,
        unit="m, m, rad",
        doc=doc,
        parts=(
            part(f"{name}_x_m", unit="m", doc=x_doc, gt=0, le=1000),
            part(f"{name}_y_m", unit="m", doc="... and dy", gt=0, le=1000),
            part(f"{name}_theta_deg", unit="rad", doc="... and dθ", gt=0, le=180),
        ),
    )


@dataclass(frozen=True)
class LatticeParams:
    """Tuning knobs of the trajectory planner (paper §4).

    Parameters
    ----------
    step : float
        Arc length δ of one control [m].
    max_curvature : float
        Largest curvature κ_max of an arc [1/m].
    curvatures : tuple of float or None
        Curvatures of the arcs [1/m]; None: ``(0, ±κ_max/2, ±κ_max)``.
    backward : bool
        Whether backward arcs are allowed.
    backward_penalty : float
        Cost multiplier (>= 1) of a backward arc.
    spot_turn : bool
        Whether turns on the spot are allowed (skid steering).
    spot_turn_angle : float
        Heading change of one turn on the spot [rad].
    spot_turn_penalty : float
        Cost of turning on the spot, as the equivalent distance driven per
        radian [m/rad], times the terrain cost Γ there.
    heading_bins : int
        Number of heading bins used to merge search states.
    portion_tolerance : tuple of float
        ``(dx [m], dy [m], dθ [rad])``: a portion stops when the configuration
        is within these of the portion's last path cell and heading.
    goal_tolerance : tuple of float
        ``(dx [m], dy [m], dθ [rad])`` around q_goal for the last portion.
    visibility_weight : float
        An arc of a landmark portion from which the landmark is hidden over a
        fraction f of its samples costs ``(1 + visibility_weight·f)`` times
        its base cost; f = 1 drops the arc.
    area_alpha : float
        Planning-area width factor α: a cell is in the area when it lies
        within ``r_robot + α·I(s)`` of a path cell s of uncertainty I(s).
    area_retry_factor : float
        A failed portion is retried once with every area radius multiplied by
        this factor.
    join_length : float
        Length [m] of the neighbouring portions' path joined to an area.
    forbidden_cost : float
        Γ used along arcs and in the potential where the cost map says
        ``inf`` (the cost map is a simplified model; the exact placement
        decides validity here).
    heuristic_weight : float
        Weight of the potential in the A* priority ``g + w·h``.
    batch : int
        Number of best states expanded together (their arcs placed in one
        call). 1 is textbook A*.
    final_shot : bool
        Whether to try an analytic connection (turn, straight, turn) to the
        end of the last portion from states near it.
    final_shot_radius : float
        Distance [m] from the goal within which the final shot is tried.
    bounds_precheck : bool
        Whether arc samples go through the conservative
        :func:`~roughnav.robot.three_axle.placement.placement_bounds` before the exact
        placement (only the undecided ones are placed).
    search_threads : int
        numba threads used by the placements of the search (0: numba's
        current setting). The search places a few hundred samples per call;
        on two shared cores the launch of a parallel kernel costs more than
        it saves, so one thread is the default.
    max_expansions : int
        Expansion budget per portion (each attempt).
    time_budget : float
        CPU-time budget [s] of one portion's search, its retry with a wider
        area included (checked once per expansion batch): the CPU time of
        the planning thread, not the wall time, so that a loaded machine
        does not make a search give up (the time waiting for a core is not
        counted), and per portion, so that a long path of easy portions is
        not refused for its length.

    Raises
    ------
    ValueError
        If a value is out of range.

    Examples
    --------
    >>> p = LatticeParams()
    >>> p.curvature_set
    (0.0, 0.4, -0.4, 0.8, -0.8)
    """

    step: float = param(0.4, unit="m", doc="arc length δ of one control", ge=0.001, le=500)
    max_curvature: float = param(0.8, unit="1/m", doc="largest arc curvature κ_max", gt=0, le=1000)
    curvatures: tuple[float, ...] | None = param(
        None, unit="1/m", doc="explicit arc curvatures (default 0, ±κ_max/2, ±κ_max)", kind="floats", ge=-1000, le=1000
    )
    backward: bool = param(True, unit="", doc="allow backward arcs")
    backward_penalty: float = param(2.0, unit="", doc="cost multiplier of a backward arc", ge=1, le=1e6)
    spot_turn: bool = param(True, unit="", doc="allow turns on the spot")
    spot_turn_angle: float = param(
        math.radians(15.0), unit="rad", doc="heading change of one turn on the spot", gt=0, le=180
    )
    spot_turn_penalty: float = param(0.5, unit="m/rad", doc="cost of turning on the spot per radian", ge=0, le=1e6)
    heading_bins: int = param(
        72, unit="", doc="heading bins merging search states", ge=4, le=3600, expected="an integer in [4, 3600]"
    )
    portion_tolerance: tuple[float, float, float] = _tolerance(
        "portion_tolerance",
        (0.5, 0.5, math.radians(45.0)),
        doc="tolerance (dx, dy, dθ) at the end of a portion",
        x_doc="a portion stops within dx of its end",
    )
    goal_tolerance: tuple[float, float, float] = _tolerance(
        "goal_tolerance",
        (0.2, 0.2, math.radians(10.0)),
        doc="tolerance (dx, dy, dθ) of the last portion at the goal",
        x_doc="the last portion stops within dx of the goal",
    )
    visibility_weight: float = param(2.0, unit="", doc="penalty weight of hidden landmark samples", ge=0, le=1e6)
    area_alpha: float = param(1.0, unit="", doc="planning-area width factor α", ge=0, le=100)
    area_retry_factor: float = param(2.0, unit="", doc="area growth of the retry of a failed portion", ge=1, le=100)
    join_length: float = param(1.0, unit="m", doc="neighbouring portions' path joined to an area", ge=0, le=1000)
    forbidden_cost: float = param(10.0, unit="", doc="Γ used where the cost map says inf", ge=1, le=1e6)
    heuristic_weight: float = param(1.0, unit="", doc="weight of the potential in the A* priority", ge=0, le=100)
    batch: int = param(4, unit="", doc="states expanded together", ge=1, le=4096)
    final_shot: bool = param(True, unit="", doc="try an analytic connection to the goal")
    final_shot_radius: float = param(
        2.0, unit="m", doc="distance from the goal within which it is tried", gt=0, le=1000
    )
    max_expansions: int = param(20000, unit="", doc="expansion budget per portion attempt", ge=1, le=100_000_000)
    time_budget: float = param(
        10.0,
        unit="s",
        doc="CPU-time budget of one portion's search (its retry included)",
        gt=0,
        le=86400,
    )
    bounds_precheck: bool = param(
        True, unit="", doc="certify placements with the conservative bounds first (same result, faster)"
    )
    search_threads: int = param(
        1, unit="", doc="numba threads of the search's placements (0: numba's current setting)", ge=0, le=1024
    )

    def __post_init__(self) -> None:
        def positive(name: str) -> None:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"LatticeParams.{name} must be a positive finite number, got {v!r}")

        for name in ("step", "max_curvature", "spot_turn_angle", "final_shot_radius", "time_budget"):
            positive(name)
        for name in ("spot_turn_penalty", "visibility_weight", "area_alpha", "join_length", "heuristic_weight"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"LatticeParams.{name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.backward_penalty) and self.backward_penalty >= 1.0):
            raise ValueError(f"LatticeParams.backward_penalty must be >= 1, got {self.backward_penalty!r}")
        if not (math.isfinite(self.area_retry_factor) and self.area_retry_factor >= 1.0):
            raise ValueError(f"LatticeParams.area_retry_factor must be >= 1, got {self.area_retry_factor!r}")
        if not (math.isfinite(self.forbidden_cost) and self.forbidden_cost >= 1.0):
            raise ValueError(f"LatticeParams.forbidden_cost must be a finite number >= 1, got {self.forbidden_cost!r}")
        if int(self.heading_bins) != self.heading_bins or self.heading_bins < 4:
            raise ValueError(f"LatticeParams.heading_bins must be an integer >= 4, got {self.heading_bins!r}")
        if int(self.batch) != self.batch or self.batch < 1:
            raise ValueError(f"LatticeParams.batch must be an integer >= 1, got {self.batch!r}")
        if int(self.search_threads) != self.search_threads or self.search_threads < 0:
            raise ValueError(f"LatticeParams.search_threads must be an integer >= 0, got {self.search_threads!r}")
        if int(self.max_expansions) != self.max_expansions or self.max_expansions < 1:
            raise ValueError(f"LatticeParams.max_expansions must be an integer >= 1, got {self.max_expansions!r}")
        for name in ("portion_tolerance", "goal_tolerance"):
            tol = tuple(getattr(self, name))
            if len(tol) != 3 or not all(math.isfinite(v) and v > 0 for v in tol):
                raise ValueError(f"LatticeParams.{name} must be three positive numbers (dx, dy, dθ), got {tol!r}")
            object.__setattr__(self, name, tuple(float(v) for v in tol))
        if self.curvatures is not None:
            ks = tuple(float(k) for k in self.curvatures)
            if not ks or not all(math.isfinite(k) for k in ks):
                raise ValueError(
                    f"LatticeParams.curvatures must be a non-empty tuple of finite numbers, got {self.curvatures!r}"
                )
            object.__setattr__(self, "curvatures", ks)

    @property
    def curvature_set(self) -> tuple[float, ...]:
        """The curvatures of the arcs [1/m]."""
        if self.curvatures is not None:
            return self.curvatures
        k = float(self.max_curvature)
        return (0.0, k / 2, -k / 2, k, -k)


@dataclass(frozen=True)
class Controls:
    """A set of discrete controls, one per row.

    Attributes
    ----------
    curvature : ndarray of shape (C,)
        Arc curvature κ [1/m] (0 for turns on the spot).
    length : ndarray of shape (C,)
        Signed arc length u [m] (negative: backward; 0: turn on the spot).
    turn : ndarray of shape (C,)
        Heading change of a turn on the spot [rad] (0 for arcs).
    cost_factor : ndarray of shape (C,)
        Multiplier of the base cost (the backward penalty).
    samples : ndarray of int, shape (C,)
        Number of samples along each control (<= res/2 apart).
    """

    curvature: NDArray[np.float64]
    length: NDArray[np.float64]
    turn: NDArray[np.float64]
    cost_factor: NDArray[np.float64]
    samples: NDArray[np.int64]

    def __len__(self) -> int:
        return int(self.curvature.shape[0])

    @property
    def max_samples(self) -> int:
        """Largest number of samples of a control."""
        return int(self.samples.max())


def wrap_angle(theta: ArrayLike) -> NDArray[np.float64]:
    """Angle(s) wrapped to ``[-π, π)`` [rad] (:func:`roughnav._kernels.angles.wrap`).

    Examples
    --------
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    t = np.asarray(theta, dtype=np.float64)
    out: NDArray[np.float64] = wrap(t.reshape(-1)).reshape(t.shape)  # the one wrap (roughnav._kernels.angles)
    return out


def heading_bin(theta: ArrayLike, bins: int) -> NDArray[np.int64]:
    """Index of the heading bin (centred on ``k·2π/bins``) of each angle.

    Parameters
    ----------
    theta : array_like
        Headings [rad], any range.
    bins : int
        Number of bins over a full turn.

    Returns
    -------
    ndarray of int in ``[0, bins)``

    Examples
    --------
    >>> int(heading_bin(-np.pi / 2, 4)), int(heading_bin(0.1, 72))
    (3, 1)
    """
    t = np.asarray(theta, dtype=np.float64)
    return np.floor(np.mod(t, 2 * np.pi) / (2 * np.pi / bins) + 0.5).astype(np.int64) % bins


def arc_sample_count(length: ArrayLike, turn: ArrayLike, resolution: float, sweep_radius: float) -> NDArray[np.int64]:
    """Number of samples that keeps them at most half a cell apart.

    Along an arc the centre moves |u|; during a turn on the spot the chassis
    corners (at ``sweep_radius`` from the centre) move ``sweep_radius·|Δθ|``.

    Parameters
    ----------
    length : array_like
        Signed arc length u [m].
    turn : array_like
        Heading change of a turn on the spot [rad].
    resolution : float
        Cell size [m].
    sweep_radius : float
        Radius swept by a turn on the spot [m] (the robot's bounding radius).

    Returns
    -------
    ndarray of int (>= 1)
    """
    half = 0.5 * float(resolution)
    travel = np.maximum(
        np.abs(np.asarray(length, dtype=np.float64)), float(sweep_radius) * np.abs(np.asarray(turn, dtype=np.float64))
    )
    return np.maximum(1, np.ceil(travel / half - 1e-9)).astype(np.int64)


def control_set(params: LatticeParams, resolution: float, sweep_radius: float) -> Controls:
    """The discrete controls of the lattice.

    Order: forward arcs (in ``params.curvature_set`` order), then backward
    arcs, then turns on the spot (left, right).

    Parameters
    ----------
    params : LatticeParams
    resolution : float
        Cell size of the terrain [m] (fixes the sample spacing).
    sweep_radius : float
        Robot bounding radius [m] (sample spacing of turns on the spot).

    Returns
    -------
    Controls

    Examples
    --------
    >>> c = control_set(LatticeParams(), 0.1, 0.9)
    >>> len(c), c.max_samples
    (12, 8)
    """
    ks = np.asarray(params.curvature_set, dtype=np.float64)
    curv: list[NDArray[np.float64]] = [ks]
    length: list[NDArray[np.float64]] = [np.full(ks.shape, params.step)]
    turn: list[NDArray[np.float64]] = [np.zeros(ks.shape)]
    factor: list[NDArray[np.float64]] = [np.ones(ks.shape)]
    if params.backward:
        curv.append(ks)
        length.append(np.full(ks.shape, -params.step))
        turn.append(np.zeros(ks.shape))
        factor.append(np.full(ks.shape, params.backward_penalty))
    if params.spot_turn:
        curv.append(np.zeros(2))
        length.append(np.zeros(2))
        turn.append(np.array([params.spot_turn_angle, -params.spot_turn_angle]))
        factor.append(np.ones(2))
    c = np.concatenate(curv)
    u = np.concatenate(length)
    dt = np.concatenate(turn)
    return Controls(c, u, dt, np.concatenate(factor), arc_sample_count(u, dt, resolution, sweep_radius))


def arc_samples(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    curvature: ArrayLike,
    length: ArrayLike,
    turn: ArrayLike,
    samples: int,
    count: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Configurations along exact circular arcs (or turns on the spot).

    Sample ``j`` (``j = 1..n``) lies at the fraction ``j/n`` of the control,
    so the last sample is the arc's end; the start is not repeated. From
    ``q = (x, y, θ)`` with signed length u and curvature κ, at ``s = u·j/n``:
    ``θ_j = θ + κ s``, and the chord ``s·sinc(κ s/2)`` along ``θ + κ s/2``
    (exact and stable as κ -> 0). A turn on the spot keeps (x, y) and adds
    ``Δθ·j/n`` to the heading.

    Parameters
    ----------
    x, y, theta : array_like
        Start configurations [m, m, rad]; broadcast with the control arrays.
    curvature, length, turn : array_like
        Control: curvature κ [1/m], signed length u [m], heading change of a
        turn on the spot Δθ [rad] (used when u = 0).
    samples : int
        Number of samples n along each control (the last axis of the output).
    count : array_like of int, optional
        Per-control number of samples (<= ``samples``): samples beyond it
        repeat the control's end, so that controls of different lengths
        share one array. Default: ``samples`` for all.

    Returns
    -------
    xs, ys, thetas : ndarray of shape broadcast + (n,)
        Sample configurations [m, m, rad]; headings are not wrapped.

    Examples
    --------
    >>> xs, ys, ts = arc_samples(0.0, 0.0, 0.0, 1.0, np.pi / 2, 0.0, 2)
    >>> np.round([xs[-1], ys[-1], ts[-1]], 9).tolist()
    [1.0, 1.0, 1.570796327]
    """
    x, y, theta, k, u, dt = np.broadcast_arrays(
        *(np.asarray(a, dtype=np.float64) for a in (x, y, theta, curvature, length, turn))
    )
    n = int(samples)
    j = np.arange(1, n + 1, dtype=np.float64)
    if count is None:
        frac = j / n
        frac = np.broadcast_to(frac, x.shape + (n,))
    else:
        cnt = np.broadcast_to(np.asarray(count, dtype=np.float64), x.shape)[..., None]
        frac = np.minimum(j, cnt) / cnt
    s = u[..., None] * frac
    ks = k[..., None] * s
    chord = s * np.sinc(ks / (2 * np.pi))
    mid = theta[..., None] + 0.5 * ks
    xs = x[..., None] + chord * np.cos(mid)
    ys = y[..., None] + chord * np.sin(mid)
    spot = (u == 0.0)[..., None]
    ts = theta[..., None] + np.where(spot, dt[..., None] * frac, ks)
    return xs, ys, ts
