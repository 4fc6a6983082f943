"""Where a wavefront without a path came closest to the goal, for the failure message and figure."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from roughnav.planning.path.results import Wavefront
    from roughnav.terrain.grid import Terrain

__all__ = ["ClosestApproach", "closest_approach"]


@dataclass(frozen=True)
class ClosestApproach:
    """The reached cell nearest to the goal.

    Attributes
    ----------
    x, y : float
        Its centre [m].
    distance : float
        From it to the goal [m] (0 when the wavefront reached the goal's cell).
    uncertainty : float
        Lowest I [m] of a label created there (finite).
    """

    x: float
    y: float
    distance: float
    uncertainty: float

    def describe(self) -> str:
        """``"closest approach 12.3 m from the goal at (40.0, 52.5) m, with I = 1.84 m"``."""
        where = "at the goal" if self.distance == 0.0 else f"{self.distance:.1f} m from the goal"
        return f"closest approach {where} at ({self.x:.1f}, {self.y:.1f}) m, with I = {self.uncertainty:.3g} m"


def closest_approach(wf: Wavefront, terrain: Terrain, goal_xy: Sequence[float]) -> ClosestApproach | None:
    """The reached cell of ``wf`` nearest to the goal and its lowest uncertainty (ties: the lower I).

    Parameters
    ----------
    wf : Wavefront
        A propagation on ``terrain``'s grid.
    terrain : Terrain
        Its grid (origin [m], resolution [m]).
    goal_xy : sequence of float
        The goal [m] (a trailing heading is ignored).

    Returns
    -------
    ClosestApproach or None
        None when the wavefront reached no cell.
    """
    reached = np.asarray(wf.reached, dtype=bool) & np.isfinite(wf.min_uncertainty)
    if not reached.any():
        return None
    rows, cols = np.nonzero(reached)
    xs, ys = terrain.index_to_world(rows, cols)
    gr, gc = terrain.nearest_cell(float(goal_xy[0]), float(goal_xy[1]))
    d_cells = np.hypot(cols - gc, rows - gr)
    unc = wf.min_uncertainty[rows, cols]
    best = int(np.lexsort((unc, d_cells))[0])
    dist = 0.0 if d_cells[best] == 0 else float(np.hypot(xs[best] - goal_xy[0], ys[best] - goal_xy[1]))
    return ClosestApproach(float(xs[best]), float(ys[best]), dist, float(unc[best]))
