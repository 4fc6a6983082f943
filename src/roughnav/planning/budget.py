"""Memory estimate of a planning request, checked before any work starts.

The large allocations of :func:`roughnav.plan` are known from the problem
alone, before any of them is made:

* cost map (:func:`~roughnav.cost.costmap.cost_map`): about
  :data:`COSTMAP_BYTES_PER_CELL` bytes per cell (slope, roughness, normal,
  plane-fit sums and the cost itself);
* dilated cost stack Γ(P, I) (:func:`~roughnav.cost.costmap.dilate_cost`):
  R·H·W·8 bytes, R the number of dilation levels (``I_max`` / resolution + 1,
  at most 64);
* visibility: one distance layer per landmark, n·H·W·8 bytes, plus the
  sensor poses (12 floats per cell);
* propagation labels: :data:`LABEL_BYTES` per label (Π and I, cell, parent,
  liveness, wave id, heap entry) with the doubling growth of the label
  arrays; at most ``max_labels`` labels, otherwise estimated as one label
  per cell and dilation level in ``"exact"`` mode (one per cell in
  ``"paper"`` mode);
* trajectory search of one portion: 9 bytes per (cell, heading bin) of the
  planning area (bounded by the map) and about 100 bytes per possible state
  (``max_expansions`` × controls, ``max_expansions`` capped at 2 000 000
  like the search's own arrays), as documented in
  :func:`~roughnav.planning.trajectory.api.plan_trajectory`.

The estimate is an upper-bound style figure (to within a factor of about 2),
meant to refuse, up front and with the numbers, a request that would exhaust
the machine: :func:`check_memory` raises :class:`MemoryBudgetError` (a
:class:`~roughnav.errors.InputError`, so the command line exits 2 with one line).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from roughnav.errors import InputError

__all__ = [
    "COSTMAP_BYTES_PER_CELL",
    "DEFAULT_MEMORY_LIMIT_MB",
    "LABEL_BYTES",
    "MemoryBudgetError",
    "MemoryEstimate",
    "check_memory",
    "estimate_memory",
    "estimate_plan_memory",
    "estimate_problem_memory",
    "memory_limit_mb",
]

#: Bytes per cell of the cost map and its intermediate layers.
COSTMAP_BYTES_PER_CELL = 160
#: Bytes per propagation label, doubling growth of the label and heap arrays included.
LABEL_BYTES = 96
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
        Bytes of each stage's large arrays.
    levels : int
        Dilation levels R of the Γ(P, I) stack (1 without dilation).
    labels_bound : int
        Number of propagation labels assumed.
    """

    costmap: int
    dilation: int
    visibility: int
    labels: int
    trajectory: int
    levels: int
    labels_bound: int

    @property
    def total(self) -> int:
        """Sum of the stages [bytes] (the stages' arrays coexist in :class:`~roughnav.Plan`)."""
        return self.costmap + self.dilation + self.visibility + self.labels + self.trajectory

    @property
    def total_mb(self) -> float:
        """:attr:`total` in MiB."""
        return self.total / 2**20

    def describe(self) -> str:
        """One line: the total and its largest parts, in MiB."""
        parts = [
            ("cost map", self.costmap),
            (f"dilated cost ({self.levels} levels)", self.dilation),
            ("visibility", self.visibility),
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
    """

    def __init__(self, estimate: MemoryEstimate, limit_mb: float, what: str = "planning") -> None:
        self.estimate = estimate
        self.limit_mb = float(limit_mb)
        super().__init__(
            f"{what} would need about {estimate.describe()}, more than the memory limit of {limit_mb:g} MiB; "
            "crop or resample the terrain, lower I_max, set [planner] max_labels or [lattice] max_expansions, "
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
        Label budget of the propagation.
    max_expansions : int
        ``LatticeParams.max_expansions``.
    controls : int
        Number of lattice controls.
    heading_bins : int
        ``LatticeParams.heading_bins``.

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
    visibility = n_landmarks * cells * 8 + (cells * 12 * 8 if n_landmarks else 0)
    per_cell = levels if mode == "exact" else 1
    bound = cells * per_cell
    if max_labels is not None:
        bound = min(bound, int(max_labels))
    labels = bound * LABEL_BYTES + cells * 8 * 4  # + per-cell potential, uncertainty, reached, min I
    # the search sizes its state arrays for at most _MAX_STATES_EXPANDED expansions (trajplan)
    states = min(int(max_expansions), _MAX_STATES_EXPANDED) * controls
    trajectory = cells * heading_bins * STATE_TABLE_BYTES + states * STATE_BYTES
    return MemoryEstimate(cells * COSTMAP_BYTES_PER_CELL, dilation, visibility, labels, trajectory, levels, bound)


def estimate_plan_memory(
    terrain: Any, landmarks: Any, uncertainty: Any, lattice: Any, mode: str = "exact", max_labels: int | None = None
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

    Returns
    -------
    MemoryEstimate
    """
    from roughnav.planning.trajectory.lattice import control_set

    try:
        n_controls = len(control_set(lattice, terrain.resolution, 1.0))
    except Exception:
        n_controls = 12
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
    )


def estimate_problem_memory(problem: Any) -> MemoryEstimate:
    """:func:`estimate_memory` of a :class:`~roughnav.io.problem.Problem`."""
    return estimate_plan_memory(
        problem.terrain,
        problem.landmarks,
        problem.uncertainty,
        problem.lattice,
        problem.planner.mode,
        problem.planner.max_labels,
    )


def memory_limit_mb(limit_mb: float | None = None) -> float:
    """The memory bound [MiB]: ``limit_mb``, else ``ROUGHNAV_MEMORY_LIMIT_MB``, else the default.

    Raises
    ------
    InputError
        If the bound is not a positive number.
    """
    source = "limit_mb"
    if limit_mb is None:
        env = os.environ.get("ROUGHNAV_MEMORY_LIMIT_MB")
        if env is None:
            return float(DEFAULT_MEMORY_LIMIT_MB)
        source = "ROUGHNAV_MEMORY_LIMIT_MB"
        try:
            limit_mb = float(env)
        except ValueError:
            raise InputError(f"{source} = {env!r} is not a number of MiB") from None
    v = float(limit_mb)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{source} must be a positive number of MiB, got {limit_mb!r}")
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
        raise MemoryBudgetError(estimate, limit, what)
    return estimate
