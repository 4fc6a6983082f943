"""The one check of a planning request's start and goal, shared by every entry point.

:func:`validate_endpoints` parses the start and the goal and checks, in this
order, what every planner needs of them:

1. each is two or three finite numbers ``(x [m], y [m][, θ [rad]])``;
2. each lies on the map, on known terrain;
3. they lie in different grid cells;
4. with a cost map: neither lies on a forbidden cell (:meth:`Endpoints.check_cost`);
5. with a robot: the chassis has a valid placement at both
   (:meth:`Endpoints.check_placement`).

Steps 1–3 raise :class:`~roughnav.errors.InputError`. Steps 4 and 5 raise
:class:`~roughnav.errors.EndpointError`, which is both a
:class:`~roughnav.errors.NoPathError` (no plan exists: ``reason="blocked"``
or ``"trajectory"``) and an :class:`~roughnav.errors.InputError` (the start
or the goal is what to change). :class:`Endpoints` also reports steps 4 and 5
without raising (:meth:`Endpoints.costs`, :meth:`Endpoints.placement`), for
``roughnav check``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from roughnav.errors import EndpointError, InputError
from roughnav.terrain.grid import Terrain

__all__ = ["Endpoints", "validate_endpoints"]


@dataclass(frozen=True)
class Endpoints:
    """A start and a goal that are on the map, on known terrain and in different cells.

    Attributes
    ----------
    terrain : Terrain
        The map they were checked against.
    start, goal : tuple of float
        ``(x [m], y [m], θ [rad])``, or ``(x [m], y [m])`` when given without a heading.
    start_cell, goal_cell : tuple of int
        ``(row, col)`` of the cell nearest to each.
    names : tuple of str
        How messages name the start and the goal (e.g. ``("q_start", "q_goal")``).
    """

    terrain: Terrain
    start: tuple[float, ...]
    goal: tuple[float, ...]
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]
    names: tuple[str, str] = ("q_start", "q_goal")

    def _ends(self) -> tuple[tuple[str, tuple[float, ...], tuple[int, int]], ...]:
        return (self.names[0], self.start, self.start_cell), (self.names[1], self.goal, self.goal_cell)

    def costs(self, costmap: Any) -> tuple[float, float]:
        """The cost Γ of the start's and the goal's cell (``inf``: forbidden).

        Parameters
        ----------
        costmap : CostMap or ndarray of shape (H, W)
            Cost map of :attr:`terrain` (its ``cost`` layer is used).

        Returns
        -------
        tuple of float
            Γ at the start, Γ at the goal (dimensionless).
        """
        cost = getattr(costmap, "cost", costmap)
        return float(cost[self.start_cell]), float(cost[self.goal_cell])

    def check_cost(self, costmap: Any) -> None:
        """Refuse a start or goal on a forbidden cell of ``costmap``.

        Parameters
        ----------
        costmap : CostMap or ndarray of shape (H, W)
            Cost map of :attr:`terrain`.

        Raises
        ------
        EndpointError
            ``reason="blocked"``, naming the end and its cell.
        """
        for (what, q, cell), gamma in zip(self._ends(), self.costs(costmap)):
            if not math.isfinite(gamma):
                raise EndpointError(
                    f"{what} ({q[0]:g}, {q[1]:g}) m lies on a forbidden cell {cell} of the cost map "
                    "(too steep, too rough or unknown terrain within r_cd)",
                    reason="blocked",
                )

    def placement(self, robot: Any) -> Any:
        """The chassis placed at the start and at the goal (one batch of two).

        Parameters
        ----------
        robot : Chassis
            The chassis; both ends need a heading θ [rad].

        Returns
        -------
        Placement
            Index 0 the start, 1 the goal.
        """
        qs, qg = self._configurations()
        return robot.place(self.terrain, np.array([qs[0], qg[0]]), np.array([qs[1], qg[1]]), np.array([qs[2], qg[2]]))

    def check_placement(self, robot: Any, portions: tuple[int | None, int | None] = (None, None)) -> None:
        """Refuse a start or goal where the chassis has no valid placement.

        Parameters
        ----------
        robot : Chassis
            The chassis.
        portions : pair of int or None
            The path portion reported with a failure at the start and at the goal
            (None: before any path exists).

        Raises
        ------
        EndpointError
            ``reason="trajectory"``, naming the failed placement constraints.
        """
        pl = self.placement(robot)
        valid, reason = np.asarray(pl.valid).reshape(-1), np.asarray(pl.reason).reshape(-1)
        for i, (what, q, _cell) in enumerate(self._ends()):
            if not bool(valid[i]):
                why = robot.describe_reason(int(reason[i]))
                raise EndpointError(
                    f"{what} ({q[0]:g}, {q[1]:g} m, {math.degrees(q[2]):.1f} deg) has no valid placement of the "
                    f"chassis: {why}",
                    reason="trajectory",
                    portion=portions[i],
                )

    def _configurations(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if len(self.start) != 3 or len(self.goal) != 3:
            raise InputError(
                f"{self.names[0]} and {self.names[1]} must be (x [m], y [m], theta [rad]) to place a robot"
            )
        return self.start, self.goal


def _parse(q: Sequence[float], what: str, heading: bool) -> tuple[float, ...]:
    """Step 1: two or three finite numbers (three when ``heading``)."""
    if heading:
        form = "(x [m], y [m], theta [rad])"
        try:
            vals = tuple(float(v) for v in q)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{what} must be {form}, got {q!r}") from exc
        if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
            raise InputError(f"{what} must be three finite numbers {form}, got {q!r}")
        return vals
    try:
        vals = tuple(float(v) for v in q)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be (x [m], y [m]), got {q!r}") from exc
    if len(vals) not in (2, 3):  # (x, y) or a configuration (x, y, θ)
        raise InputError(f"{what} must be (x [m], y [m]) or (x [m], y [m], θ [rad]), got {q!r}")
    if not (math.isfinite(vals[0]) and math.isfinite(vals[1])):
        raise InputError(f"{what} must be finite (x [m], y [m]), got {q!r}")
    return vals


def _cell(terrain: Terrain, vals: tuple[float, ...], what: str, known: bool) -> tuple[int, int]:
    """Step 2: on the map (and on known terrain when ``known``); the nearest cell."""
    if not terrain.contains(vals[0], vals[1]):
        raise InputError(f"{what} ({vals[0]:g}, {vals[1]:g}) m is outside the map (extent {terrain.extent})")
    r, c = terrain.nearest_cell(vals[0], vals[1])
    if known and not terrain.known[r, c]:
        raise InputError(f"{what} ({vals[0]:g}, {vals[1]:g}) m lies on unknown terrain (cell {(r, c)})")
    return int(r), int(c)


def validate_endpoints(
    terrain: Terrain,
    start: Sequence[float],
    goal: Sequence[float],
    *,
    costmap: Any = None,
    robot: Any = None,
    names: tuple[str, str] = ("q_start", "q_goal"),
    heading: bool = True,
    known: bool = True,
    portions: tuple[int | None, int | None] = (None, None),
) -> Endpoints:
    """Check a start and a goal for planning on ``terrain`` (steps 1–5 of the module docstring).

    Parameters
    ----------
    terrain : Terrain
        The map.
    start, goal : sequence of float
        ``(x [m], y [m], θ [rad])``; with ``heading=False`` also ``(x [m], y [m])``.
    costmap : CostMap or ndarray of shape (H, W), optional
        Also refuse an end on a forbidden cell of this cost map of ``terrain``.
    robot : Robot, optional
        Also refuse an end where this chassis has no valid placement.
    names : pair of str
        How messages name the start and the goal.
    heading : bool
        Require the heading θ [rad] (a configuration) rather than a position.
    known : bool
        Refuse an end on an unknown cell of ``terrain`` (callers that check a
        cost map instead, whose unknown cells are forbidden, may skip it).
    portions : pair of int or None
        Path portion reported with a placement failure at each end.

    Returns
    -------
    Endpoints

    Raises
    ------
    InputError
        Malformed, off the map, on unknown terrain, or both in the same cell.
    EndpointError
        On a forbidden cell (``reason="blocked"``) or without a valid
        placement (``reason="trajectory"``).

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain
    >>> t = Terrain(np.zeros((40, 80)), 0.1)
    >>> validate_endpoints(t, (1.5, 2.0, 0.0), (6.5, 2.0, 0.0)).goal_cell
    (20, 65)
    >>> validate_endpoints(t, (1.5, 2.0, 0.0), (1.52, 2.0, 0.0))
    Traceback (most recent call last):
    ...
    roughnav.errors.InputError: q_goal (1.52, 2) m lies in the same grid cell as q_start (1.5, 2) m: nothing to plan
    """
    qs = _parse(start, names[0], heading)
    cs = _cell(terrain, qs, names[0], known)
    qg = _parse(goal, names[1], heading)
    cg = _cell(terrain, qg, names[1], known)
    if cs == cg:
        raise InputError(
            f"{names[1]} ({qg[0]:g}, {qg[1]:g}) m lies in the same grid cell as {names[0]} "
            f"({qs[0]:g}, {qs[1]:g}) m: nothing to plan"
        )
    ends = Endpoints(terrain, qs, qg, cs, cg, names)
    if robot is not None:
        ends.check_placement(robot, portions)
    if costmap is not None:
        ends.check_cost(costmap)
    return ends
