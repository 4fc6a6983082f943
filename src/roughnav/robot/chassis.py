"""The Chassis protocol: what trajectory planning needs of a robot (paper §4).

Trajectory planning (:mod:`roughnav.planning.trajectory`) treats the robot
as a black box that it can *place* on the terrain at a batch of
configurations ``q = (x, y, θ)`` — ``(x, y)`` the horizontal position of the
chassis' reference point [m], ``θ`` its heading [rad] from +x,
counter-clockwise — and that tells it

* whether each configuration is valid (and why not, as integer reason
  flags with a text for messages),
* where its body frame is: the reference point and the body axes (the
  sensor is mounted in that frame and placed on it by
  :meth:`~roughnav.sensing.sensor.SensorModel.position`),
* how far the chassis reaches from its reference point (the bounding radius:
  the planning areas and the arc sampling use it),
* how high its reference point stands over the ground plane (the path
  step's sensor height over the fitted plane is that plus the sensor's
  mount height, :attr:`~roughnav.sensing.sensor.SensorModel.h_s`).

The sensor's mount and its pan/tilt limits belong to the sensor
(:class:`~roughnav.sensing.visibility.SensorParams`), not to the chassis.

Any object with these members is a :class:`Chassis` (structural typing: no
base class to inherit). :class:`~roughnav.robot.three_axle.robot.Robot` (the
three-axle articulated rover) and :class:`~roughnav.robot.disc.DiscRobot`
implement it. To add a robot, implement these members, then pass it as
``robot`` to :func:`~roughnav.planning.trajectory.plan_trajectory`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.terrain.grid import Terrain

__all__ = ["Chassis", "ChassisPlacement"]


@runtime_checkable
class ChassisPlacement(Protocol):
    """What trajectory planning reads of the placements of a batch of configurations.

    ``...`` is the broadcast shape of the configurations.

    Attributes
    ----------
    valid : ndarray of bool, shape (...)
        Whether the chassis can stand there.
    reason : ndarray of int, shape (...)
        Reason flags of the failed constraints, 0 when valid (see
        :meth:`Chassis.describe_reason`).
    origin : ndarray of shape (..., 3)
        The body frame's origin (the chassis' reference point) in the world
        [m]; NaN where the chassis could not be placed.
    sensor_axes : ndarray of shape (..., 3, 3)
        Body axes in the world, ``[..., 0, :]`` forward, ``[..., 1, :]``
        left, ``[..., 2, :]`` up (unit vectors); the sensor's pan is
        measured about the up axis from the forward axis, its tilt from the
        forward-left plane.
    """

    @property
    def valid(self) -> NDArray[np.bool_]: ...

    @property
    def reason(self) -> NDArray[np.int64]: ...

    @property
    def origin(self) -> NDArray[np.float64]: ...

    @property
    def sensor_axes(self) -> NDArray[np.float64]: ...


@runtime_checkable
class Chassis(Protocol):
    """A robot that trajectory planning can move along a path.

    Attributes
    ----------
    bounding_radius : float
        Radius [m] of the vertical cylinder about the reference point
        ``(x, y)`` that holds the chassis at every heading.
    reference_height : float
        Height [m] of the body frame's origin above a plane the chassis
        stands on (the three-axle rover: its wheel radius).
    """

    @property
    def bounding_radius(self) -> float: ...

    @property
    def reference_height(self) -> float: ...

    def place(self, terrain: Terrain, x: ArrayLike, y: ArrayLike, theta: ArrayLike) -> ChassisPlacement:
        """Place the chassis at configurations of a broadcast shape.

        Parameters
        ----------
        terrain : Terrain
            The elevation grid [m].
        x, y : array_like
            Reference point [m]; broadcast with ``theta``.
        theta : array_like
            Heading [rad] from +x, counter-clockwise.

        Returns
        -------
        ChassisPlacement
            Arrays of the broadcast shape: validity, reasons, body frame.
        """
        ...

    def is_valid(
        self, terrain: Terrain, x: ArrayLike, y: ArrayLike, theta: ArrayLike, *, use_bounds: bool = True
    ) -> NDArray[np.bool_]:
        """Whether the chassis can stand at each configuration; the verdict of :meth:`place`, only cheaper.

        ``terrain``, ``x`` [m], ``y`` [m] and ``theta`` [rad] are as for :meth:`place`.
        With ``use_bounds`` a conservative pre-check may decide first where the
        chassis has one (the verdict must be the same either way). Returns an
        array of bool of the broadcast shape.
        """
        ...

    def describe_reason(self, reason: int) -> str:
        """The failed constraints named by the reason flags ``reason``, for messages (e.g. ``"TILT"``)."""
        ...
