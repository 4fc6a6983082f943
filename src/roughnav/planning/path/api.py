"""The public entry points of path planning: propagate on a cost grid, plan on a terrain.

* :func:`propagate`: the search on a cost grid between two cells. Its
  steps: check the inputs, build the step model's layers
  (:mod:`~roughnav.planning.path.model`), derive the bounds
  (:mod:`~roughnav.planning.path.bounds`), run the label search
  (:mod:`~roughnav.planning.path.wavefront`, or the one-label Dijkstra of
  :mod:`~roughnav.planning.path.dijkstra` where that is the same search),
  and read the result back into a :class:`~roughnav.planning.path.Wavefront`.
* :func:`plan_wavefront`, :func:`plan_path`: the same between two world
  positions on a terrain, with the cost map and the visibility regions
  computed when not given; :func:`plan_path` returns the path or raises
  :func:`no_path_error`'s exception.

References
----------
Paper §3 (path planning), §3.2 (propagation), §3.2.2 (localization on landmarks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.errors import NoPathError
from roughnav.planning.endpoints import validate_endpoints
from roughnav.planning.path.approach import closest_approach
from roughnav.planning.path.bounds import LowestUncertainty, _search_bounds
from roughnav.planning.path.dijkstra import _dijkstra_kernel
from roughnav.planning.path.evaluate import _evaluate_kernel, _path_gamma
from roughnav.planning.path.model import StepLayers, StepModel, _dilation, _fix_layers, _region_ids
from roughnav.planning.path.results import FailureReason, Path, Wavefront, _make_path
from roughnav.planning.path.wavefront import MODES, _propagate_kernel
from roughnav.sensing.uncertainty import UncertaintyParams

if TYPE_CHECKING:  # pragma: no cover
    from roughnav.terrain.grid import Terrain

__all__ = ["no_path_error", "plan_path", "plan_wavefront", "propagate"]


def propagate(
    cost: ArrayLike,
    resolution: float,
    start: Sequence[int],
    goal: Sequence[int],
    *,
    distances: ArrayLike | None = None,
    d_max: float | None = None,
    uncertainty: UncertaintyParams = UncertaintyParams(),
    mode: str = "exact",
    heuristic: bool = False,
    max_labels: int | None = None,
    dilated: Any = None,
    origin: tuple[float, float] = (0.0, 0.0),
    landmark_names: Sequence[str] | None = None,
    prune: bool = True,
) -> Wavefront:
    """Uncertainty-aware wavefront propagation on a cost grid.

    Parameters
    ----------
    cost : array_like of shape (H, W)
        Cost Γ per cell (>= 1 where traversable, ``inf`` forbidden).
    resolution : float
        Cell size [m].
    start, goal : (row, col)
        Start and goal cells.
    distances : array_like of shape (n, H, W), optional
        Sensor–landmark distance [m] of each landmark at each cell, NaN where
        that landmark is not visible.
    d_max : float, optional
        Landmark detection range D_max [m] used in the localization factor;
        required with ``distances``.
    uncertainty : UncertaintyParams
        Drift, bounds, dilation and the localization rule (fixes per metre
        or per cell, conservative or not); its ``gap`` ε makes the exact
        mode's branch and bound drop every label that cannot beat the best
        known path by the factor 1 + ε, so that the path has Π <= (1 + ε)·Π*
        (``Wavefront.lower_bound`` <= Π* and ``certified_ratio`` <= 1 + ε
        report it; when the gap drops every label the incumbent of the
        bounds stage is the path).
    mode : {"exact", "paper"}
        Pareto labels per cell (optimal) or the paper's one node per cell.
    heuristic : bool
        Order the queue by Π + a lower bound of the cost to go (A*): with
        landmarks the landmark-free cost-to-go of the cell (one reverse
        Dijkstra run), without them the octile distance × the lowest Γ.
    max_labels : int, optional
        Budget on the number of labels created; when exceeded the search
        stops with ``reason="budget"``.
    dilated : object, optional
        A prebuilt dilated cost (``radii`` (R,) ascending [m] and ``stack``
        (R, H, W), as returned by :func:`roughnav.cost.costmap.dilate_cost`) for
        ``cost``; built from ``cost`` when omitted and
        ``uncertainty.dilate_cost`` is True. ``Γ(P, I)`` is the layer of the
        smallest radius >= I (I beyond the last radius: forbidden).
    origin : (x, y)
        World position of cell (0, 0) [m], for the path's x and y.
    landmark_names : sequence of str, optional
        Names of the landmarks of ``distances`` (default ``"L0"``, ``"L1"``...).
    prune : bool
        ``"exact"`` mode with ``k > 0`` and a finite ``I_goal_max``: branch and
        bound. A label whose Π plus the landmark-free cost-to-go of its cell
        exceeds the Π of a path already known to meet both bounds is not
        created (same optimum, far fewer labels). The first such path comes
        from a ``"paper"``-mode A* run (cheap; its key weighted by 1 + gap),
        later ones from goal labels. When that run finds none, a search for
        the lowest I reachable per cell decides feasibility: when no arrival
        at the goal is within ``I_goal_max`` the propagation stops there, and
        the Wavefront's maps are those of that search (``potential`` and
        ``uncertainty``: of each cell's lowest-I arrival; ``reached``,
        ``min_uncertainty`` and ``best_goal_uncertainty`` as for the full
        search); otherwise the path of the goal's lowest-I arrival is the
        first incumbent. The second reverse Dijkstra run (the via-region
        bound) runs on a second thread beside the incumbent's search; the
        result does not depend on their timing.

    Returns
    -------
    Wavefront
        With ``path`` set when the goal was reached within the bounds.

    Raises
    ------
    ValueError
        On bad shapes, a start or goal outside the grid or on a forbidden cell,
        or an unknown mode.

    References
    ----------
    Paper §3.2 (propagation), §3.2.2 (localization on landmarks).

    Examples
    --------
    >>> import numpy as np
    >>> wf = propagate(np.ones((5, 5)), 1.0, (0, 0), (4, 4),
    ...                uncertainty=UncertaintyParams(k=0.0, max=1.0, goal_max=1.0, dilate_cost=False))
    >>> round(wf.path.total_potential, 6), len(wf.path)
    (5.656854, 5)
    """
    c, res, shape, s, g = _checked_grid(cost, resolution, start, goal, mode)
    fac, lfac, lclr, d = _fix_layers(distances, d_max, shape, res, uncertainty)
    names = _landmark_names(landmark_names, d)
    budget = _label_budget(max_labels)
    m = StepModel.of(shape, res, s, g, uncertainty)
    # branch and bound pays only when the bounds can change the answer
    pruning = bool(prune) and mode == "exact" and m.k > 0.0 and math.isfinite(m.i_goal_max)
    region = _region_ids(d, shape) if mode == "paper" or pruning else np.zeros(1, dtype=np.int32)
    # the path needs only where each landmark is visible: the float64 distances (n, H, W) go before
    # the dilated stack and the search's arrays are made (freed when the caller kept no reference)
    vis = None if d is None else np.isfinite(d)
    del distances, d
    radii, stack = _dilation(c, res, uncertainty, dilated)
    layers = StepLayers(stack, radii, fac, region, lfac, lclr)
    b = _search_bounds(c, layers, m, len(names), bool(heuristic), pruning, budget)
    if b.infeasible is not None:
        return _infeasible(c, s, g, b.infeasible, mode)
    # without a path meeting both bounds there is no incumbent and nothing is pruned: the maps
    # and the best goal uncertainty of a failure describe everything reachable within I_max.
    # No landmark and no dilation: one label per cell is the answer (dijkstra.py, less work per label)
    if not names and radii.shape[0] == 1:
        out = _dijkstra_kernel(stack, m, b.hg, bool(heuristic), budget)
    else:
        out = _propagate_kernel(*layers, m, MODES[mode], b.hg, b.hv, bool(heuristic), b.prune, b.ub0, budget)
        if out[0] == 1 and b.incumbent.size:  # the gap dropped every label that could beat the incumbent
            _, pot, unc, _ = _evaluate_kernel(stack, radii, m, b.incumbent, fac, lfac, lclr)
            out = (0, *out[1:3], b.incumbent, pot, unc, b.incumbent, *out[7:])
    return _wavefront(out, c, s, g, stack, radii, m, origin, vis, names, mode)


def _checked_grid(
    cost: ArrayLike, resolution: float, start: Sequence[int], goal: Sequence[int], mode: str
) -> tuple[NDArray[np.float64], float, tuple[int, int], tuple[int, int], tuple[int, int]]:
    """``(cost, resolution, shape, start, goal)`` of :func:`propagate`, checked (ValueError otherwise)."""
    c = np.ascontiguousarray(cost, dtype=np.float64)
    if c.ndim != 2:
        raise ValueError(f"cost must be a 2-D array, got shape {c.shape}")
    res = float(resolution)
    if not (math.isfinite(res) and res > 0):
        raise ValueError(f"resolution must be a positive number of metres, got {resolution!r}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
    if np.any(np.isnan(c)) or np.any(c[np.isfinite(c)] < 0):
        raise ValueError("cost must be >= 0 where finite and never NaN (use inf for forbidden cells)")
    shape = (int(c.shape[0]), int(c.shape[1]))
    s = _as_cell(start, shape, "start")
    g = _as_cell(goal, shape, "goal")
    if not np.isfinite(c[s]):
        raise ValueError(f"start cell {s} is on a forbidden (infinite-cost) cell")
    if not np.isfinite(c[g]):
        raise ValueError(f"goal cell {g} is on a forbidden (infinite-cost) cell")
    return c, res, shape, s, g


def _as_cell(p: Sequence[int], shape: tuple[int, int], what: str) -> tuple[int, int]:
    if len(p) != 2:
        raise ValueError(f"{what} must be a (row, col) pair, got {p!r}")
    r, c = int(p[0]), int(p[1])
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise ValueError(f"{what} cell {(r, c)} is outside the {shape[0]}x{shape[1]} grid")
    return r, c


def _landmark_names(landmark_names: Sequence[str] | None, d: NDArray[np.float64] | None) -> tuple[str, ...]:
    """The names of the distance layers ``d`` (default ``"L0"``, ``"L1"``...)."""
    n_lm = 0 if d is None else d.shape[0]
    names = tuple(landmark_names) if landmark_names is not None else tuple(f"L{i}" for i in range(n_lm))
    if len(names) != n_lm:
        raise ValueError(f"{len(names)} landmark names for {n_lm} distance layers")
    return names


def _label_budget(max_labels: int | None) -> int:
    budget = np.iinfo(np.int32).max - 1 if max_labels is None else int(max_labels)
    if budget < 1:
        raise ValueError(f"max_labels must be >= 1, got {max_labels}")
    return budget


def _wavefront(
    out: tuple[Any, ...],
    cost: NDArray[np.float64],
    s: tuple[int, int],
    g: tuple[int, int],
    stack: NDArray[np.float64],
    radii: NDArray[np.float64],
    m: StepModel,
    origin: tuple[float, float],
    d: NDArray[np.bool_] | None,
    names: Sequence[str],
    mode: str,
) -> Wavefront:
    """The :class:`Wavefront` of a search kernel's outputs ``out``."""
    status, expanded, nl, _, ch_pi, ch_i, ch_cell, pot, low_i, min_i = out[:10]
    cut = float(out[10]) if len(out) > 10 else math.inf  # the lowest bound the gap dropped
    shape = (m.h, m.w)
    unc = np.where(np.isfinite(pot), low_i, np.nan)
    path = None
    reason: FailureReason | None = None
    if status == 0:
        gam = _path_gamma(stack, radii, m.h * m.w, ch_cell, ch_i, m.i_initial)
        pot[ch_cell] = ch_pi
        unc[ch_cell] = ch_i
        path = _make_path(ch_cell, gam, ch_pi, ch_i, shape, m.resolution, origin, d, names)
    elif status == 2:
        reason = "budget"
    else:
        reason = "uncertainty" if _connected(cost, s, g) else "blocked"
    return Wavefront(
        potential=pot.reshape(shape),
        uncertainty=unc.reshape(shape),
        min_uncertainty=np.where(np.isfinite(min_i), min_i, np.nan).reshape(shape),
        reached=np.isfinite(pot).reshape(shape),
        expanded=int(expanded),
        labels=int(nl),
        path=path,
        reason=reason,
        best_goal_uncertainty=float(min_i[m.goal]),
        mode=mode,
        gap=m.gap if mode == "exact" else math.nan,
        lower_bound=min(path.total_potential, cut) if path is not None and mode == "exact" else math.nan,
    )


def _infeasible(
    cost: NDArray[np.float64], s: tuple[int, int], g: tuple[int, int], lowest: LowestUncertainty, mode: str
) -> Wavefront:
    """The Wavefront of a search proven infeasible by the lowest-uncertainty pass."""
    shape = (int(cost.shape[0]), int(cost.shape[1]))
    reached = np.isfinite(lowest.unc)
    return Wavefront(
        potential=np.where(reached, lowest.pot, np.inf).reshape(shape),
        uncertainty=np.where(reached, lowest.unc, np.nan).reshape(shape),
        min_uncertainty=np.where(reached, lowest.unc, np.nan).reshape(shape),
        reached=reached.reshape(shape),
        expanded=int(lowest.pops),
        labels=int(lowest.pushes),
        path=None,
        reason="uncertainty" if _connected(cost, s, g) else "blocked",
        best_goal_uncertainty=float(lowest.unc[g[0] * shape[1] + g[1]]),
        mode=mode,
    )


def _connected(cost: NDArray[np.float64], start: tuple[int, int], goal: tuple[int, int]) -> bool:
    """Whether start and goal are 8-connected through finite-cost cells."""
    from scipy import ndimage

    lab, _ = ndimage.label(np.isfinite(cost), structure=np.ones((3, 3), dtype=bool))
    return bool(lab[start] != 0 and lab[start] == lab[goal])


def plan_wavefront(
    terrain: Terrain,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    landmarks: Sequence[Any] = (),
    *,
    cost: Any = None,
    sensor: Any = None,
    uncertainty: UncertaintyParams = UncertaintyParams(),
    mode: str = "exact",
    heuristic: bool = True,
    costmap: Any = None,
    regions: Sequence[Any] | None = None,
    max_labels: int | None = None,
    dilated: Any = None,
) -> Wavefront:
    """Like :func:`plan_path`, but return the :class:`Wavefront` whether or not a path was found.

    For figures of the propagation (paper Fig. 6-b, 6-c). Parameters as in
    :func:`plan_path`; ``dilated`` is a prebuilt dilated cost of ``costmap``
    (see :func:`propagate`), for many searches on one map.

    Returns
    -------
    Wavefront
        ``path`` is None and ``reason`` says why when the goal is not reached.

    Raises
    ------
    ValueError
        If the start or the goal is outside the map or on a forbidden cell.
    """
    from roughnav.cost.costmap import CostParams, cost_map
    from roughnav.sensing.visibility import SensorParams, distance_stack, visibility_regions

    sensor = SensorParams() if sensor is None else sensor
    if costmap is None:
        costmap = cost_map(terrain, CostParams() if cost is None else cost)
    ends = validate_endpoints(
        terrain, start_xy, goal_xy, costmap=costmap.cost, names=("start", "goal"), heading=False, known=False
    )
    cells = [ends.start_cell, ends.goal_cell]
    landmarks = tuple(landmarks)
    if regions is None:
        regions = visibility_regions(terrain, costmap, landmarks, sensor) if landmarks else ()
    regions = tuple(regions)
    if len(regions) != len(landmarks) and landmarks:
        raise ValueError(f"{len(regions)} visibility regions for {len(landmarks)} landmarks")
    return propagate(
        costmap.cost,
        terrain.resolution,
        cells[0],
        cells[1],
        distances=distance_stack(regions) if regions else None,
        d_max=sensor.d_max,
        uncertainty=uncertainty,
        mode=mode,
        heuristic=heuristic,
        max_labels=max_labels,
        dilated=dilated,
        origin=terrain.origin,
        landmark_names=_region_names(landmarks, regions),
    )


def _region_names(landmarks: Sequence[Any], regions: Sequence[Any]) -> list[str]:
    """A name per visibility region: its landmark's (the region's own without landmarks), else ``"L<i>"``."""
    names = []
    for i, reg in enumerate(regions):
        lm = landmarks[i] if landmarks else getattr(reg, "landmark", None)
        name = getattr(lm, "name", "") if lm is not None else ""
        names.append(name or f"L{i}")
    return names


def _approach_text(wf: Wavefront, terrain: Terrain | None, goal_xy: Sequence[float]) -> str:
    """How near the wavefront came: the lowest I at the goal, else its closest approach (with a grid)."""
    if np.isfinite(wf.best_goal_uncertainty):
        return f"best uncertainty at the goal: {wf.best_goal_uncertainty:g} m"
    near = closest_approach(wf, terrain, goal_xy) if terrain is not None else None
    return near.describe() if near is not None else "the wavefront never reached the goal within I_max"


def no_path_error(
    wf: Wavefront,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    uncertainty: UncertaintyParams,
    max_labels: int | None,
    terrain: Terrain | None = None,
) -> NoPathError:
    """The :class:`NoPathError` that explains a wavefront without a path.

    Parameters
    ----------
    wf : Wavefront
        A propagation whose ``path`` is None.
    start_xy, goal_xy : sequence of float
        The positions planned between [m] (a trailing heading is ignored).
    uncertainty : UncertaintyParams
        The bounds the propagation ran with.
    max_labels : int or None
        Its label budget.
    terrain : Terrain, optional
        The grid of ``wf``: with it, an uncertainty failure names the
        wavefront's closest approach to the goal (where, and its lowest I [m]).

    Returns
    -------
    NoPathError
        With ``reason``, ``best_goal_uncertainty``, ``expanded`` and the
        ``wavefront``; a message that says why in words.
    """
    reason = str(wf.reason or "uncertainty")
    msg = {
        "blocked": "the goal is not connected to the start through traversable cells",
        "uncertainty": (
            f"no route reaches the goal within I_max = {uncertainty.max:g} m and "
            f"I_goal_max = {uncertainty.goal_max:g} m ({_approach_text(wf, terrain, goal_xy)})"
        ),
        "budget": f"the search exhausted its budget of {max_labels} labels",
    }.get(reason, reason)
    return NoPathError(
        f"no path from {tuple(start_xy[:2])} to {tuple(goal_xy[:2])}: {msg}",
        reason=reason,
        best_goal_uncertainty=wf.best_goal_uncertainty,
        expanded=wf.expanded,
        wavefront=wf,
    )


def plan_path(
    terrain: Terrain,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    landmarks: Sequence[Any] = (),
    *,
    cost: Any = None,
    sensor: Any = None,
    uncertainty: UncertaintyParams = UncertaintyParams(),
    mode: str = "exact",
    heuristic: bool = True,
    costmap: Any = None,
    regions: Sequence[Any] | None = None,
    max_labels: int | None = None,
) -> Path:
    """Plan a path on a terrain from a start to a goal position.

    The cost map and the landmarks' visibility regions are computed (unless
    given), then :func:`propagate` runs between the cells nearest to the
    start and the goal.

    Parameters
    ----------
    terrain : Terrain
        The elevation map.
    start_xy, goal_xy : sequence of float
        World positions ``(x, y)`` [m]; a trailing heading is ignored.
    landmarks : sequence of Landmark
        Landmarks the robot can localize on (empty: dead reckoning only).
    cost : CostParams, optional
        Cost map parameters (default ``CostParams()``).
    sensor : SensorParams, optional
        Landmark sensor (default ``SensorParams()``); ``d_max`` is the
        detection range of the localization factor.
    uncertainty : UncertaintyParams
    mode : {"exact", "paper"}
    heuristic : bool
        A* ordering (same result in ``exact`` mode, fewer expansions).
    costmap : CostMap, optional
        A precomputed cost map of ``terrain`` (then ``cost`` is not used).
    regions : sequence of VisibilityRegion, optional
        Precomputed visibility regions of ``landmarks`` (same order).
    max_labels : int, optional
        Label budget of the search.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        If the start or the goal is outside the map or on a forbidden cell
        (the message says which).
    NoPathError
        With ``reason`` ``"blocked"``, ``"uncertainty"`` or ``"budget"``,
        ``best_goal_uncertainty``, ``expanded`` and the ``wavefront``.

    References
    ----------
    Paper §3 (path planning).
    """
    wf = plan_wavefront(
        terrain,
        start_xy,
        goal_xy,
        landmarks,
        cost=cost,
        sensor=sensor,
        uncertainty=uncertainty,
        mode=mode,
        heuristic=heuristic,
        costmap=costmap,
        regions=regions,
        max_labels=max_labels,
    )
    if wf.path is None:
        raise no_path_error(wf, start_xy, goal_xy, uncertainty, max_labels, terrain)
    return wf.path
