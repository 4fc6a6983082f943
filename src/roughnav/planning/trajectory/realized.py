"""The uncertainty the trajectory really realizes, configuration by configuration.

The path planner counts a fix wherever a cell lies in a landmark's
visibility region, a simplified sensor model (the sensor on the cell's
fitted plane, heading unknown). The trajectory knows more: the exact
placement of every configuration, hence the sensor's pose, and
:meth:`~roughnav.sensing.sensor.SensorModel.sight` tells which landmarks
that placed sensor sees (range, pan/tilt limits of the head, line of sight).
:func:`realized_uncertainty` recomputes I along the trajectory with the
same model as the path (the compiled step update of the path kernels, `_step_nb`, whose numpy twin is
:func:`~roughnav.sensing.uncertainty.step_uncertainty`):

* drift ``k·d·Γ`` with d the arc length [m] between two configurations
  (0 for a turn on the spot) and Γ the cost of the cell under the arriving
  configuration (``forbidden_cost`` where the cost map says inf, as in the
  trajectory search). Not dilated by I: the dilation Γ(P, I) is the path step's
  margin for not knowing where within I the robot is, and it is inf within
  I of a forbidden cell, which the trajectory may pass closer than the path
  (it deviates from the path by up to the portion tolerance) while the
  chassis' placement there is valid;
* the fixes of the arc: F the product over the landmarks the placed sensor
  sees at the arriving configuration, ``d / fix_spacing`` fixes of it
  (``"distance"``) or, for ``"per_cell"``, one fix per cell crossed
  (``d / resolution``: an arc crosses several cells, the path one per step).

For the same reason the conservative rule (a fix only where the region
covers the uncertainty disc) is not applied: the sight test is made from the
planned pose itself. The result is compared with ``I_max`` (every configuration) and
``I_goal_max`` (the last one): :attr:`RealizedUncertainty.ok`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from roughnav.planning.trajectory.area import _gamma_tilde
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.uncertainty import UncertaintyParams, _step_nb, localization_factor
from roughnav.sensing.visibility import Landmark, SensorParams
from roughnav.terrain.grid import Terrain

__all__ = ["RealizedUncertainty", "failed_fixes", "realized_uncertainty", "without_fixes"]


@dataclass(frozen=True, eq=False)
class RealizedUncertainty:
    """The uncertainty realized along a trajectory (see :func:`realized_uncertainty`).

    Attributes
    ----------
    uncertainty : ndarray of shape (M,)
        I [m] after each configuration (``initial`` at the first).
    seen : ndarray of bool, shape (n, M)
        Whether the placed sensor of configuration j sees landmark i.
    distance : ndarray of shape (n, M)
        Sensor-landmark distance [m] where seen, NaN elsewhere.
    cells : ndarray of int, shape (M, 2)
        ``(row, col)`` of the cell under each configuration.
    names : tuple of str
        The landmarks, in the order of ``seen``.
    max_uncertainty : float
        Largest I [m] along the trajectory.
    goal_uncertainty : float
        I [m] at the last configuration.
    ok : bool
        ``max_uncertainty <= I_max`` and ``goal_uncertainty <= I_goal_max``.
    """

    uncertainty: NDArray[np.float64]
    seen: NDArray[np.bool_]
    distance: NDArray[np.float64]
    cells: NDArray[np.int64]
    names: tuple[str, ...]
    max_uncertainty: float
    goal_uncertainty: float
    ok: bool

    def __repr__(self) -> str:
        return (
            f"RealizedUncertainty({self.uncertainty.shape[0]} configurations, {len(self.names)} landmarks, "
            f"max I={self.max_uncertainty:.3f} m, I_goal={self.goal_uncertainty:.3f} m, "
            f"{'ok' if self.ok else 'over the bounds'})"
        )


def realized_uncertainty(
    terrain: Terrain,
    costmap: Any,
    robot: Any,
    trajectory: Any,
    landmarks: Sequence[Landmark] = (),
    *,
    sensor: SensorParams = SensorParams(),
    uncertainty: UncertaintyParams = UncertaintyParams(),
    forbidden_cost: float = LatticeParams().forbidden_cost,
) -> RealizedUncertainty:
    """Recompute the uncertainty I along a trajectory with its placed sensor poses.

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m].
    costmap : CostMap or ndarray of shape (H, W)
        The cost map (its ``cost`` layer, dimensionless, inf forbidden).
    robot : Chassis
        The chassis the trajectory was planned for (it gives the sensor's
        reference height).
    trajectory : Trajectory
        Its configurations, their exact placements (``placement.origin``,
        ``placement.sensor_axes``) and arc lengths [m].
    landmarks : sequence of Landmark
        Every landmark the robot may localize on.
    sensor : SensorParams
        Mount [m], range [m], margin [m] and head limits [rad].
    uncertainty : UncertaintyParams
        ``k`` [m/m], ``initial``, ``floor``, ``max``, ``goal_max`` [m], the
        localization rule and ``fix_spacing`` [m].
    forbidden_cost : float
        Γ [-] where the cost map says inf (a configuration may stand on such
        a cell: its placement, not the cost map, decides), as the trajectory
        search costs it (:attr:`~roughnav.planning.trajectory.lattice.LatticeParams.forbidden_cost`).

    Returns
    -------
    RealizedUncertainty

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot, cost_map, CostParams, plan_path
    >>> from roughnav.planning.trajectory.api import plan_trajectory
    >>> t = Terrain(np.zeros((40, 80)), 0.1)
    >>> cm = cost_map(t, CostParams())
    >>> path = plan_path(t, (1.5, 2.0), (6.5, 2.0), costmap=cm)
    >>> tr = plan_trajectory(t, cm, Robot(), path, (1.5, 2.0, 0.0), (6.5, 2.0, 0.0))
    >>> r = realized_uncertainty(t, cm, Robot(), tr)
    >>> r.ok, round(r.goal_uncertainty, 3)  # 0.1 m + 0.05 m/m * 5 m on flat ground (Γ = 1)
    (True, 0.35)
    """
    tr = trajectory
    pl = tr.placement
    model = SensorModel.of(sensor, robot)
    axes = np.asarray(pl.sensor_axes, dtype=np.float64)
    valid = np.asarray(pl.valid, dtype=bool).reshape(-1)
    pos = model.position(np.asarray(pl.origin, dtype=np.float64), axes)
    m = len(tr)
    names = tuple(lm.name for lm in landmarks)
    seen = np.zeros((len(names), m), dtype=bool)
    dist = np.full((len(names), m), np.nan)
    for i, lm in enumerate(landmarks):  # one vectorised sight test per landmark
        target = np.asarray(lm.position(terrain), dtype=np.float64)
        seen[i], _, dist[i], _, _ = model.sight(terrain, pos, axes, valid, [target])
    factor, localized = localization_factor(dist, model.d_max, (m,))
    rows, cols = terrain.nearest_cell(tr.x, tr.y)
    cells = np.column_stack([np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)])
    cost = np.asarray(getattr(costmap, "cost", costmap), dtype=np.float64)
    gam = _gamma_tilde(cost[cells[:, 0], cells[:, 1]], forbidden_cost)
    step = np.concatenate(([0.0], np.abs(np.asarray(tr.length, dtype=np.float64))))
    rule = uncertainty
    if uncertainty.localization == "per_cell":  # one fix per cell crossed by the arc
        rule = dataclasses.replace(uncertainty, localization="distance", fix_spacing=terrain.resolution)
    fac = np.where(localized, factor, 2.0)  # > 1: no fix (the path kernels' convention)
    unc = _realized_kernel(step, np.asarray(gam, dtype=np.float64), fac, rule.k, rule.floor, rule.spacing, rule.initial)
    imax = float(unc.max())
    igoal = float(unc[-1])
    ok = bool(imax <= uncertainty.max and igoal <= uncertainty.goal_max)
    return RealizedUncertainty(unc, seen, dist, cells, names, imax, igoal, ok)


def failed_fixes(path: Any, trajectory: Any, realized: RealizedUncertainty) -> dict[str, NDArray[np.int64]]:
    """The path cells that counted a fix on a landmark the trajectory's placed sensor did not see there.

    Each path cell (but the start) localizing on landmark L is matched with
    the trajectory configuration nearest to it; the fix failed when that
    configuration's sensor does not see L.

    Parameters
    ----------
    path : Path
        The path the trajectory followed (its ``x``, ``y`` [m], ``cells`` and
        ``landmarks`` per cell).
    trajectory : Trajectory
        Its configurations ``x``, ``y`` [m].
    realized : RealizedUncertainty
        :func:`realized_uncertainty` of the trajectory (``seen``, ``names``).

    Returns
    -------
    dict of str to ndarray of int, shape (k, 2)
        ``(row, col)`` of the failed cells per landmark name (only landmarks
        with at least one failed cell).
    """
    # the nearest configuration of each path cell (a k-d tree: no (cells x configurations) distance matrix)
    _, near = cKDTree(np.column_stack([trajectory.x, trajectory.y])).query(np.column_stack([path.x, path.y]))
    out: dict[str, NDArray[np.int64]] = {}
    for i, name in enumerate(realized.names):
        counted = np.array([j > 0 and name in names for j, names in enumerate(path.landmarks)], dtype=bool)
        bad = counted & ~realized.seen[i, near]
        if bad.any():
            out[name] = np.asarray(path.cells, dtype=np.int64)[bad]
    return out


def without_fixes(regions: Sequence[Any], failed: dict[str, NDArray[np.int64]]) -> tuple[Any, ...]:
    """The visibility regions with the failed cells removed (those cells stop localizing on that landmark).

    Parameters
    ----------
    regions : sequence of VisibilityRegion
        One per landmark.
    failed : dict of str to ndarray of int, shape (k, 2)
        :func:`failed_fixes`: ``(row, col)`` per landmark name.

    Returns
    -------
    tuple of VisibilityRegion
        The same regions, each without its failed cells.
    """
    out = []
    for reg in regions:
        cells = failed.get(reg.landmark.name)
        if cells is None or cells.size == 0:
            out.append(reg)
            continue
        r0, r1, c0, c1 = reg.window
        wd = np.array(reg.window_distance, dtype=np.float64)
        inside = (cells[:, 0] >= r0) & (cells[:, 0] < r1) & (cells[:, 1] >= c0) & (cells[:, 1] < c1)
        wd[cells[inside, 0] - r0, cells[inside, 1] - c0] = np.nan
        out.append(dataclasses.replace(reg, window_distance=wd))
    return tuple(out)


@njit(cache=True)
def _realized_kernel(step, gamma, fac, k, floor, spacing, initial):  # pragma: no cover - compiled
    """I per configuration: the path kernels' step update (:func:`~roughnav.sensing.uncertainty._step_nb`)
    applied in order (the floor and the "never raise" rule make it sequential)."""
    m = step.shape[0]
    unc = np.empty(m)
    unc[0] = initial
    none = np.empty((0, 0))
    for j in range(1, m):
        unc[j], _ = _step_nb(unc[j - 1], step[j], gamma[j], k, j, fac, none, none, floor, spacing)
    return unc
