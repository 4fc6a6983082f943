"""Robot: a frozen description of the three-axle articulated chassis.

The rover is LAMA-like (the Marsokhod chassis of the paper, Fig. 1): three
axles of two wheels each, front, middle and rear. Two rigid *links* join
them: the front link from the middle axle to the front axle, the rear link
from the rear axle to the middle axle. The two links meet at the middle axle
through a passive *pitch joint*; each outer axle turns about its link through
a passive *roll joint*. The body frame is the middle axle's frame: its
heading is the robot's, its pitch bisects the two links and it rolls with the
middle axle. See :func:`roughnav.robot.three_axle.placement.place` for the
placement model.

:class:`Robot` implements the :class:`~roughnav.robot.chassis.Chassis`
protocol: :meth:`~Robot.place`, :meth:`~Robot.is_valid` and
:meth:`~Robot.describe_reason` delegate to
:mod:`roughnav.robot.three_axle.placement` with the default
:class:`~roughnav.robot.three_axle.placement.PlacementParams`. Methods rather
than an adapter: every caller (``plan()``, problem files, the tests, users)
already hands a ``Robot`` to the planner, and the fields stay plain numbers
(equality, hashing and the problem-file round trip are unchanged).

References
----------
Paper §2.1 (geometric model of the articulated robot) and §4 (validity
constraints: collision, mechanical limits, stability; Fig. 7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.params import param
from roughnav.robot.three_axle import placement as _placement
from roughnav.terrain.grid import Terrain

__all__ = ["Robot"]


@dataclass(frozen=True)
class Robot:
    """Geometry and limits of the articulated three-axle rover.

    All lengths are in metres, all angles in radians. The defaults describe a
    LAMA-like rover about 1.6 m long and 0.95 m wide.

    Parameters
    ----------
    wheel_radius : float
        Wheel radius [m].
    wheel_width : float
        Wheel width [m] (for the bounding radius, figures and physics models;
        the placement treats a wheel as a disc).
    track : float
        Distance between the two wheel centres of an axle [m].
    front_spacing : float
        Length of the front link: middle axle centre to front axle centre [m].
    rear_spacing : float
        Length of the rear link: rear axle centre to middle axle centre [m].
    body_length : float
        Length of each link's body footprint along the link [m], centred
        between the link's two axles.
    body_width : float
        Width of each link's body footprint [m]; the body sits between the
        wheels, so it may not exceed ``track - wheel_width``.
    body_clearance : float
        Height of each link's underside above the line joining its two axle
        centres [m] (negative: below it); the ground clearance on flat ground
        is ``wheel_radius + body_clearance``.
    mass_height : float
        Height of the mass centre above the middle axle centre, along the
        body's up axis [m].
    mass_offset : float
        Forward offset of the mass centre from the middle axle centre, along
        the body's forward axis [m].
    mass_lateral : float
        Leftward offset of the mass centre along the body's left axis [m].
    roll_joint_limit : float
        Largest roll of an outer axle relative to the middle axle [rad].
    pitch_joint_limit : float
        Largest pitch of the front link relative to the rear link [rad].
    tilt_limit : float
        Largest tilt of the body's up axis from the vertical [rad].
    min_tipover_margin : float
        Smallest admissible force-angle tip-over margin [rad]: the angle by
        which the chassis could still turn about the nearest edge of its
        support polygon before its mass centre passes over that edge.

    Raises
    ------
    ValueError
        If a length is not positive where it must be, the body does not fit
        between the wheels, the underside sits below the wheel bottoms, or an
        angle is out of its range.

    Examples
    --------
    >>> r = Robot()
    >>> round(r.wheelbase, 3)
    1.2
    >>> round(r.bounding_radius, 3)
    0.93
    >>> Robot(track=0.3)
    Traceback (most recent call last):
    ...
    ValueError: body_width 0.5 m must not exceed track - wheel_width = 0.15 m (the body sits between the wheels)
    """

    wheel_radius: float = param(0.2, unit="m", doc="wheel radius", gt=0, le=5)
    wheel_width: float = param(0.15, unit="m", doc="wheel width", gt=0, le=5)
    track: float = param(0.8, unit="m", doc="distance between the two wheel centres of an axle", gt=0, le=20)
    front_spacing: float = param(0.6, unit="m", doc="middle axle to front axle", gt=0, le=20)
    rear_spacing: float = param(0.6, unit="m", doc="rear axle to middle axle", gt=0, le=20)
    body_length: float = param(0.6, unit="m", doc="length of each link's body footprint", gt=0, le=20)
    body_width: float = param(0.5, unit="m", doc="width of each link's body footprint", gt=0, le=20)
    body_clearance: float = param(0.05, unit="m", doc="underside of a body above its axle line", ge=-10, le=10)
    mass_height: float = param(0.3, unit="m", doc="mass centre above the middle axle", ge=-10, le=10)
    mass_offset: float = param(0.0, unit="m", doc="mass centre forward of the middle axle", ge=-20, le=20)
    mass_lateral: float = param(0.0, unit="m", doc="mass centre left of the middle axle", ge=-20, le=20)
    roll_joint_limit: float = param(
        0.35, unit="rad", doc="largest roll of an outer axle relative to the middle one", gt=0, le=90
    )
    pitch_joint_limit: float = param(0.5, unit="rad", doc="largest pitch between the two links", gt=0, le=90)
    tilt_limit: float = param(0.52, unit="rad", doc="largest tilt of the body from the vertical", gt=0, le=90)
    min_tipover_margin: float = param(0.17, unit="rad", doc="smallest force-angle tip-over margin", ge=0, lt=90)

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            try:
                v = float(value)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{name} must be a number, got {value!r}") from exc
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, v)
        for name in (
            "wheel_radius",
            "wheel_width",
            "track",
            "front_spacing",
            "rear_spacing",
            "body_length",
            "body_width",
        ):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be a positive length in metres, got {getattr(self, name)!r}")
        if self.body_width > self.track - self.wheel_width + 1e-12:
            raise ValueError(
                f"body_width {self.body_width:g} m must not exceed track - wheel_width = "
                f"{self.track - self.wheel_width:g} m (the body sits between the wheels)"
            )
        if self.body_clearance <= -self.wheel_radius:
            raise ValueError(
                f"body_clearance {self.body_clearance:g} m puts the underside at or below the wheel bottoms "
                f"(wheel_radius {self.wheel_radius:g} m)"
            )
        for name in ("body_length",):
            spacing = min(self.front_spacing, self.rear_spacing)
            if getattr(self, name) > 2.0 * spacing + 2.0 * self.wheel_radius:
                raise ValueError(
                    f"{name} {getattr(self, name):g} m is longer than a link with its wheels "
                    f"({2 * spacing + 2 * self.wheel_radius:g} m)"
                )
        half_pi = math.pi / 2
        for name in ("roll_joint_limit", "pitch_joint_limit", "tilt_limit"):
            v = getattr(self, name)
            if not 0.0 < v <= half_pi:
                raise ValueError(f"{name} must lie in (0, pi/2] rad, got {v!r}")
        if not 0.0 <= self.min_tipover_margin < half_pi:
            raise ValueError(f"min_tipover_margin must lie in [0, pi/2) rad, got {self.min_tipover_margin!r}")

    @property
    def wheelbase(self) -> float:
        """Distance from the rear to the front axle centre on flat ground [m]."""
        return self.front_spacing + self.rear_spacing

    @property
    def bounding_radius(self) -> float:
        """Radius of the vertical cylinder about the middle axle centre that holds the chassis [m].

        It covers the wheels (front and rear, with their radius and width)
        and the bodies; the sensor mast is not counted.
        """
        long = max(self.front_spacing, self.rear_spacing) + self.wheel_radius
        lat = self.track / 2 + self.wheel_width / 2
        body_long = max(self.front_spacing, self.rear_spacing) / 2 + self.body_length / 2
        return max(math.hypot(long, lat), math.hypot(body_long, self.body_width / 2))

    @property
    def reference_height(self) -> float:
        """Height of the body frame's origin (the middle axle centre) over a plane it stands on [m]: the wheel radius.

        The sensor head is mounted relative to that origin
        (:class:`~roughnav.sensing.visibility.SensorParams`); the path step's
        sensor height over the fitted plane is this plus the mount height
        (:attr:`~roughnav.sensing.sensor.SensorModel.h_s`).
        """
        return float(self.wheel_radius)

    # ------------------------------------------------------------------ the Chassis protocol
    def place(self, terrain: Terrain, x: ArrayLike, y: ArrayLike, theta: ArrayLike) -> _placement.Placement:
        """The rover's :func:`~roughnav.robot.three_axle.placement.place` with the default knobs.

        Parameters
        ----------
        terrain, x, y, theta
            The elevation grid, the middle axle centre [m] and the heading
            [rad], as for :meth:`roughnav.robot.chassis.Chassis.place`.

        Returns
        -------
        Placement
        """
        return _placement.place(self, terrain, x, y, theta)

    def is_valid(
        self, terrain: Terrain, x: ArrayLike, y: ArrayLike, theta: ArrayLike, *, use_bounds: bool = True
    ) -> NDArray[np.bool_]:
        """The rover's :func:`~roughnav.robot.three_axle.placement.is_valid` with the default knobs.

        ``terrain``, ``x`` [m], ``y`` [m], ``theta`` [rad] and ``use_bounds`` (the
        :func:`~roughnav.robot.three_axle.placement.placement_bounds` pre-check) as for
        :meth:`roughnav.robot.chassis.Chassis.is_valid`; returns the verdicts, of the broadcast shape.
        """
        return _placement.is_valid(self, terrain, x, y, theta, use_bounds=use_bounds)

    def describe_reason(self, reason: int) -> str:
        """The names of the :class:`~roughnav.robot.three_axle.placement.Reason` flags set in ``reason`` (an int).

        E.g. ``"TILT|STABILITY"``; the number itself when it names no flag.
        """
        try:
            flag = _placement.Reason(int(reason))
            return flag.name or str(int(reason))
        except Exception:
            return f"reason flags {int(reason)}"
