"""What path planning returns: the path, its portions, the wavefront, a re-evaluation.

:class:`Path` is the chain of cells from the start to the goal with Γ, Π
and I at each cell, split into :class:`Portion` objects (maximal runs with
the same set of localizing landmarks; the trajectory planner takes them one
by one). :class:`Wavefront` is everything a propagation reached, with the
path when there is one and the :data:`FailureReason` when there is not.
:class:`PathEvaluation` is the step model re-applied along a given cell
sequence (:func:`roughnav.planning.path.evaluate_path`).

References
----------
Paper §3 (path planning), §3.2 (the propagation and its result), §4 (the
portions that the trajectory planning takes in turn).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["FailureReason", "Path", "PathEvaluation", "Portion", "Wavefront"]

#: Why a propagation found no path: ``"blocked"`` (the goal is not connected to the start through
#: finite-cost cells), ``"uncertainty"`` (it is, but no route meets ``I_max`` and ``I_goal_max``),
#: ``"budget"`` (the label budget ran out first).
FailureReason = Literal["blocked", "uncertainty", "budget"]


@dataclass(frozen=True)
class Portion:
    """A maximal run of path cells with the same set of visible landmarks.

    Attributes
    ----------
    start, end : int
        Half-open index range into the path's cells: ``cells[start:end]``.
    landmarks : frozenset of str
        Names of the landmarks the robot localizes on along the run; empty:
        dead reckoning.
    """

    start: int
    end: int
    landmarks: frozenset[str]

    @property
    def dead_reckoning(self) -> bool:
        """True when no landmark is visible along the portion."""
        return not self.landmarks


@dataclass(frozen=True, eq=False)
class Path:
    """A planned path on the grid, from the start cell to the goal cell.

    Attributes
    ----------
    cells : ndarray of int of shape (N, 2)
        ``(row, col)`` of each cell; consecutive cells are 8-neighbours.
    x, y : ndarray of shape (N,)
        World coordinates of the cell centres [m].
    gamma : ndarray of shape (N,)
        Cost Γ(P, I) paid on entering each cell (dilated by the uncertainty
        of the previous cell); ``gamma[0]`` is Γ(start, I_initial) [-].
    potential : ndarray of shape (N,)
        Potential Π [m], 0 at the start.
    uncertainty : ndarray of shape (N,)
        Uncertainty radius I [m] after each cell's localization.
    landmarks : tuple of tuple of str
        Names of the landmarks visible at each cell, in landmark order
        (localized on at every cell but the start, whose uncertainty is
        ``UncertaintyParams.initial``).
    portions : tuple of Portion
        Maximal runs of cells with the same landmark set, in path order.
    total_potential : float
        Π at the goal [m].
    goal_uncertainty : float
        I at the goal [m].
    resolution : float
        Cell size [m].
    """

    cells: NDArray[np.int64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    gamma: NDArray[np.float64]
    potential: NDArray[np.float64]
    uncertainty: NDArray[np.float64]
    landmarks: tuple[tuple[str, ...], ...]
    portions: tuple[Portion, ...]
    total_potential: float
    goal_uncertainty: float
    resolution: float

    def __len__(self) -> int:
        return int(self.cells.shape[0])

    def __repr__(self) -> str:
        return (
            f"Path({len(self)} cells, {self.length:.2f} m, Π={self.total_potential:.2f} m, "
            f"I_goal={self.goal_uncertainty:.3f} m, {len(self.portions)} portions)"
        )

    @property
    def length(self) -> float:
        """Path length along the cell centres [m]."""
        return float(np.hypot(np.diff(self.x), np.diff(self.y)).sum())


@dataclass(frozen=True, eq=False)
class Wavefront:
    """What the propagation reached, and the path when it found one.

    Attributes
    ----------
    potential : ndarray of shape (H, W)
        Π [m] of the cell's lowest-potential label (on path cells: of the
        label the path uses); ``inf`` where not reached.
    uncertainty : ndarray of shape (H, W)
        I [m] of that same label; NaN where not reached.
    min_uncertainty : ndarray of shape (H, W)
        Lowest I [m] of any label created at the cell; NaN where not reached.
    reached : ndarray of bool of shape (H, W)
        Cells where at least one label was created.
    expanded : int
        Labels expanded (popped and not discarded).
    labels : int
        Labels created.
    path : Path or None
        The solution, when found.
    reason : {None, "blocked", "uncertainty", "budget"}
        Why no path was found (:data:`FailureReason`): ``"blocked"``: the goal
        is not connected to the start through finite-cost cells at all;
        ``"uncertainty"``: it is, but no route meets ``I_max`` and
        ``I_goal_max``; ``"budget"``: the label budget ran out first.
    best_goal_uncertainty : float
        Lowest I [m] of any label created at the goal (``inf`` when none,
        i.e. the wavefront never reached it within ``I_max``).
    mode : str
        ``"exact"`` or ``"paper"``.
    gap : float
        ε of the certified bound ``Π <= (1 + ε)·Π*`` (``UncertaintyParams.gap``;
        0: the exact optimum; NaN in ``"paper"`` mode, which certifies nothing).
    lower_bound : float
        A proven lower bound [m] of the optimum Π* (``"exact"`` mode, a path
        found): Π itself without a gap or when the search ended within its
        exact labels (``UncertaintyParams.exact_label_count``); past them, the
        lowest Π + cost-to-go bound of a label the gap dropped or left in the
        queue, when below Π, so that ``Π / lower_bound <= 1 + gap`` is the
        bound this search certifies. NaN otherwise.
    """

    potential: NDArray[np.float64]
    uncertainty: NDArray[np.float64]
    min_uncertainty: NDArray[np.float64]
    reached: NDArray[np.bool_]
    expanded: int
    labels: int
    path: Path | None
    reason: FailureReason | None
    best_goal_uncertainty: float
    mode: str
    gap: float = 0.0
    lower_bound: float = float("nan")

    def __repr__(self) -> str:
        h, w = self.reached.shape
        found = f"path {len(self.path)} cells" if self.path is not None else f"no path ({self.reason})"
        return (
            f"Wavefront({self.mode}, {w}x{h} cells, {int(np.count_nonzero(self.reached))} reached, "
            f"{self.expanded} expanded, {self.labels} labels, {found}, "
            f"best I_goal={self.best_goal_uncertainty:.3f} m)"
        )

    @property
    def certified_ratio(self) -> float:
        """``Π / lower_bound`` [-]: the path's Π is within this factor of the optimum (NaN: not certified)."""
        if self.path is None or not self.lower_bound > 0:
            return float("nan")
        return self.path.total_potential / self.lower_bound


@dataclass(frozen=True, eq=False)
class PathEvaluation:
    """Γ, Π and I re-derived along a cell sequence (see :func:`roughnav.planning.path.evaluate_path`).

    Attributes
    ----------
    gamma, potential, uncertainty : ndarray of shape (N,)
        As in :class:`Path`.
    valid : bool
        Consecutive cells are 8-neighbours, every Γ is finite and every I is
        within ``I_max``.
    """

    gamma: NDArray[np.float64]
    potential: NDArray[np.float64]
    uncertainty: NDArray[np.float64]
    valid: bool

    def __repr__(self) -> str:
        n = int(self.gamma.shape[0])
        end = f", Π={self.potential[-1]:.2f} m, I_goal={self.uncertainty[-1]:.3f} m" if n else ""
        return f"PathEvaluation({n} cells{end}, {'valid' if self.valid else 'invalid'})"


def _make_path(
    flat: NDArray[np.int64],
    gam: NDArray[np.float64],
    pot: NDArray[np.float64],
    unc: NDArray[np.float64],
    shape: tuple[int, int],
    res: float,
    origin: tuple[float, float],
    d: NDArray[np.float64] | NDArray[np.bool_] | None,
    names: Sequence[str],
) -> Path:
    """The :class:`Path` of a chain of flat cell indices with Γ, Π and I along it.

    ``d`` is the (n, H, W) stack of sensor-landmark distances (NaN: not
    visible), or of visibility flags, or None; ``names`` the landmarks' names.
    """
    rows, cols = np.divmod(flat, shape[1])
    cells = np.stack([rows, cols], axis=1).astype(np.int64)
    per_cell, portions = _landmark_sets(d, flat, names)
    return Path(
        cells=cells,
        x=origin[0] + cols * res,
        y=origin[1] + rows * res,
        gamma=gam,
        potential=np.asarray(pot, dtype=np.float64),
        uncertainty=np.asarray(unc, dtype=np.float64),
        landmarks=per_cell,
        portions=portions,
        total_potential=float(pot[-1]),
        goal_uncertainty=float(unc[-1]),
        resolution=res,
    )


def _landmark_sets(
    d: NDArray[np.float64] | NDArray[np.bool_] | None, flat_cells: NDArray[np.int64], names: Sequence[str]
) -> tuple[tuple[tuple[str, ...], ...], tuple[Portion, ...]]:
    """Landmarks visible at each path cell and the maximal runs of equal sets."""
    m = flat_cells.shape[0]
    if d is None or d.shape[0] == 0:
        return ((),) * m, (Portion(0, m, frozenset()),)
    seen = d if d.dtype == np.bool_ else np.isfinite(d)  # the distances, or where they are finite
    vis = seen.reshape(d.shape[0], -1)[:, flat_cells].T  # (m, n_landmarks)
    uniq, inv = np.unique(vis, axis=0, return_inverse=True)
    inv = np.asarray(inv).reshape(-1)
    sets = [tuple(name for name, v in zip(names, row) if v) for row in uniq]  # one per distinct set
    table = np.empty(len(sets), dtype=object)
    table[:] = sets
    per_cell = tuple(table[inv])
    change = np.flatnonzero(np.diff(inv)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [m]))
    portions = tuple(Portion(int(s), int(e), frozenset(sets[inv[s]])) for s, e in zip(starts, ends))
    return per_cell, portions
