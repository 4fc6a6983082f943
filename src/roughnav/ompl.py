"""roughnav's state validity for sampling planners: an OMPL ``StateValidityChecker`` adapter.

A user who brings their own sampling planner (OMPL's RRT*, PRM, ...) over
``(x, y, θ)`` states asks roughnav one thing: can the chassis stand there?
:class:`ValidityChecker` answers it from the chassis' exact placement on
the terrain (any :class:`~roughnav.robot.chassis.Chassis`, e.g. the
three-axle :class:`~roughnav.robot.three_axle.robot.Robot`), optionally
restricted to traversable cells of a cost map, to a mask of allowed cells
(a planning area, a visibility region), and to states from which the
sensor sees one of given landmarks. It is a plain callable
``checker(x, y, theta) -> bool`` (and a batched :meth:`ValidityChecker.valid`)
usable without OMPL.

With OMPL installed (``pip install "roughnav[ompl]"``),
:func:`state_validity_checker` wraps it in an ``ompl.base.StateValidityChecker``
subclass for a space of SE(2)-like states (``getX``, ``getY``, ``getYaw``:
``SE2StateSpace``, ``ReedsSheppStateSpace``, ``DubinsStateSpace``); the
subclass (:data:`StateValidityChecker`, built on first use) is made only when
asked for, so importing this module does not import OMPL::

    from ompl import base as ob, geometric as og
    import roughnav
    from roughnav.ompl import ValidityChecker, state_validity_checker

    ex = roughnav.two_landmarks()
    checker = ValidityChecker(ex.terrain, roughnav.Robot())
    space = ob.ReedsSheppStateSpace(2.0)
    ...                                   # bounds from the terrain's extent
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(state_validity_checker(ss.getSpaceInformation(), checker))
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.robot.chassis import Chassis
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import Landmark, SensorParams
from roughnav.terrain.grid import Terrain

# ``StateValidityChecker`` (built on first access) stays out of __all__: a star import must not import OMPL
__all__ = ["ValidityChecker", "state_validity_checker"]


class ValidityChecker:
    """Whether the chassis can stand at ``(x, y, θ)`` (and the optional conditions hold).

    Parameters
    ----------
    terrain : Terrain
        The elevation grid [m].
    robot : Chassis
        The chassis placed (its ``is_valid`` / ``place``).
    costmap : CostMap or None
        When given, the state's nearest cell must be traversable (finite Γ).
    allowed : array_like of bool, shape (H, W), or None
        When given, the state's nearest cell must be True (e.g. a planning
        area's cells, a visibility region's ``mask``).
    landmarks : sequence of Landmark
        When not empty, the sensor of the exact placement must see at least
        one of them (range, pan/tilt limits of the head, line of sight:
        :meth:`~roughnav.sensing.sensor.SensorModel.sight`).
    sensor : SensorParams
        Range [m], margin [m] and mast height [m] of that sight test.

    Raises
    ------
    ValueError
        If ``allowed`` does not have the terrain's shape.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Robot, Terrain
    >>> checker = ValidityChecker(Terrain(np.zeros((60, 60)), 0.1), Robot())
    >>> checker(3.0, 3.0, 0.0), checker(0.0, 0.0, 0.0)
    (True, False)
    """

    def __init__(
        self,
        terrain: Terrain,
        robot: Chassis,
        *,
        costmap: Any = None,
        allowed: ArrayLike | None = None,
        landmarks: Sequence[Landmark] = (),
        sensor: SensorParams = SensorParams(),
    ) -> None:
        self.terrain = terrain
        self.robot = robot
        self._cell_ok: NDArray[np.bool_] | None = None
        ok = np.ones(terrain.shape, dtype=bool)
        if costmap is not None:
            ok &= np.isfinite(np.asarray(costmap.cost))
        if allowed is not None:
            a = np.asarray(allowed, dtype=bool)
            if a.shape != terrain.shape:
                raise ValueError(f"allowed must have the terrain's shape {terrain.shape}, got {a.shape}")
            ok &= a
        if costmap is not None or allowed is not None:
            self._cell_ok = ok
        self.landmarks = tuple(landmarks)
        self._targets = [np.asarray(lm.position(terrain), dtype=np.float64) for lm in self.landmarks]
        self._sensor = SensorModel.of(sensor, robot)

    def valid(self, x: ArrayLike, y: ArrayLike, theta: ArrayLike) -> NDArray[np.bool_]:
        """The verdicts of a batch of states.

        Parameters
        ----------
        x, y : array_like
            Reference point of the chassis [m]; broadcast with ``theta``.
        theta : array_like
            Heading [rad] from +x, counter-clockwise.

        Returns
        -------
        ndarray of bool, of the broadcast shape
        """
        xa, ya, ta = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (x, y, theta)))
        shape = xa.shape
        xs, ys, ts = xa.ravel(), ya.ravel(), ta.ravel()
        ok = np.asarray(self.terrain.contains(xs, ys), dtype=bool).reshape(-1)
        if self._cell_ok is not None and ok.any():
            r, c = self.terrain.nearest_cell(xs[ok], ys[ok])
            h, w = self.terrain.shape
            r, c = np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)
            ok[np.flatnonzero(ok)] = self._cell_ok[r, c]
        idx = np.flatnonzero(ok)
        if idx.size:
            if self._targets:
                pl = self.robot.place(self.terrain, xs[idx], ys[idx], ts[idx])
                placed = np.asarray(pl.valid, dtype=bool)
                s = self._sensor.position(pl.origin, pl.sensor_axes)
                seen = self._sensor.sight(self.terrain, s, pl.sensor_axes, placed, self._targets)[0]
                ok[idx] = placed & seen
            else:
                ok[idx] = np.asarray(self.robot.is_valid(self.terrain, xs[idx], ys[idx], ts[idx]), dtype=bool)
        return ok.reshape(shape)

    def is_valid(self, x: float, y: float, theta: float) -> bool:
        """The verdict of one state ``x`` [m], ``y`` [m], ``theta`` [rad]."""
        return bool(self.valid(x, y, theta))

    __call__ = is_valid


@functools.cache
def _checker_class() -> type:
    """The ``ompl.base.StateValidityChecker`` subclass (imports OMPL; made once)."""
    try:
        from ompl import base as ob
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            'roughnav.ompl.StateValidityChecker needs OMPL: pip install "roughnav[ompl]" (ompl>=1.7)'
        ) from exc

    class _RoughnavStateValidityChecker(ob.StateValidityChecker):
        """An ``ompl.base.StateValidityChecker`` over a :class:`ValidityChecker` (SE(2)-like states)."""

        def __init__(self, space_information: Any, checker: ValidityChecker) -> None:
            super().__init__(space_information)
            self.checker = checker

        def isValid(self, state: Any) -> bool:
            return self.checker.is_valid(state.getX(), state.getY(), state.getYaw())

    _RoughnavStateValidityChecker.__name__ = "StateValidityChecker"
    _RoughnavStateValidityChecker.__qualname__ = "StateValidityChecker"
    return _RoughnavStateValidityChecker


def state_validity_checker(space_information: Any, checker: ValidityChecker) -> Any:
    """An ``ompl.base.StateValidityChecker`` that asks ``checker`` (OMPL must be installed).

    Parameters
    ----------
    space_information : ompl.base.SpaceInformation
        Of a space of SE(2)-like states (``getX``, ``getY`` [m], ``getYaw`` [rad]).
    checker : ValidityChecker

    Returns
    -------
    ompl.base.StateValidityChecker
        For ``SpaceInformation.setStateValidityChecker`` or
        ``SimpleSetup.setStateValidityChecker``; keep a reference to it as
        long as OMPL uses it.

    Raises
    ------
    ImportError
        When OMPL is not installed (``pip install "roughnav[ompl]"``).
    """
    return _checker_class()(space_information, checker)


def __getattr__(name: str) -> Any:
    """``StateValidityChecker``: the OMPL subclass, built (and OMPL imported) on first access."""
    if name == "StateValidityChecker":
        return _checker_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
