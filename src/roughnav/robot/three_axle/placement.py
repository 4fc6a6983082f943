"""Placement of the articulated chassis on the terrain, with validity and reasons.

``place(robot, terrain, x, y, theta)`` computes, for every configuration
``q = (x, y, theta)`` of a broadcast array, where the six wheels touch the
terrain, the heights and rolls of the three axles, the pitches of the two
links, the body attitude, the joint angles, the body frame (where the sensor is mounted), the tip-over
margin and the body clearance, and whether the configuration is valid (with
every reason when it is not).

Model
-----
``(x, y)`` is the horizontal position of the middle axle centre and
``theta`` the heading (from +x, counter-clockwise). The heading frame has
``f = (cos theta, sin theta, 0)`` forward, ``l = (-sin theta, cos theta, 0)``
left and ``up = (0, 0, 1)``.

Attitudes are yaw-pitch-roll (Z-Y-X) Euler angles of a right-handed frame
(x forward, y left, z up) as in ROS REP 103: **pitch > 0 is nose down**,
**roll > 0 is left side up**. An axle's frame has the pitch of the link that
carries it (the body's for the middle axle) and its own roll.

1. A wheel is a disc of radius ``R`` in the vertical plane of the heading. It
   rests on the highest terrain under it: its centre height is
   ``max_s h(X + s f) + sqrt(R^2 - s^2)`` over ``s`` in ``[-R, R]``, sampled
   at most ``res / 2`` apart; the contact is the maximising sample.
2. An axle's centre is the mean of its two wheel centres; its roll ``r``
   follows from the height difference of its left and right wheel centres,
   ``z_L - z_R = track cos(p) sin(r)``, ``p`` the axle's pitch.
3. A link's pitch follows from its two axle heights:
   ``sin(-p_front) = (z_front - z_middle) / front_spacing``.
4. The horizontal positions depend on the pitches and rolls (links shorten
   horizontally when they pitch, axles narrow when they roll), so steps 1-3
   are iterated: the middle axle first, then the front and rear ones relative
   to it, as LAAS placed LAMA; starting from a level chassis.

The body frame is the middle axle's: heading ``theta``, pitch the mean of the
two link pitches, roll the middle axle's. Both links roll with the middle
axle (they hang on it through the pitch joint); the outer axles roll
relative to their links. Joint angles: ``roll_joints = (roll_front -
roll_middle, roll_rear - roll_middle)``, ``pitch_joint = pitch_front_link -
pitch_rear_link``.

Validity
--------
* ``UNKNOWN_TERRAIN`` / ``OUT_OF_MAP``: a sample under a wheel or a body is
  unknown (NaN) / outside the grid.
* ``ROLL_JOINT_LIMIT``, ``PITCH_JOINT_LIMIT``: ``|roll_joints|`` or
  ``|pitch_joint|`` beyond the robot's limit.
* ``TILT``: the body's up axis further than ``tilt_limit`` from the vertical.
* ``STABILITY``: the force-angle margin (Papadopoulos & Rey) of the mass
  centre about the edges of the support polygon (horizontal convex hull of the
  six contacts) is below ``min_tipover_margin``.
* ``BODY_COLLISION``: the terrain under a link's body footprint rises above
  its underside; the terrain is read at every grid node inside the footprint
  (``res`` apart) and, bilinearly, at the footprint's centre and corners.

References
----------
Paper §2.1, §4 and its ref. [9] (LAAS placement of LAMA); E. Papadopoulos and
D. Rey, "A new measure of tipover stability margin for mobile manipulators",
ICRA 1996; JPL's Approximate Clearance Evaluation (Mars 2020) for
:func:`placement_bounds`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.params import param
from roughnav.robot.three_axle.bounds import (
    _B_CLEAR,
    _B_MARGIN,
    _B_PHI,
    _B_PJHI,
    _B_PJLO,
    _B_PLO,
    _B_RHI,
    _B_RJ0HI,
    _B_RJ0LO,
    _B_RJ1HI,
    _B_RJ1LO,
    _B_RLO,
    _B_THI,
    _B_TLO,
    _B_ZHI,
    _B_ZLO,
    Bounds,
    _bounds_flat,
)
from roughnav.robot.three_axle.kernels import (
    _flat_configs,
    _kernel_terrain,
    _output,
    _place_kernel,
    _settings,
)
from roughnav.terrain.grid import Terrain

if TYPE_CHECKING:
    from roughnav.robot.three_axle.robot import Robot

__all__ = ["Bounds", "Placement", "PlacementParams", "Reason", "is_valid", "place", "placement_bounds"]


class Reason(enum.IntFlag):
    """Why a placement is invalid (flags combine; ``NONE``: valid).

    Printed by name, also inside f-strings: ``f"{Reason(48)}"`` is ``"TILT|STABILITY"``
    (Python's own ``str`` of an ``IntFlag`` is the number).

    Examples
    --------
    >>> f"{Reason.TILT | Reason.STABILITY}, {Reason(0)}, {Reason(128)}"
    'TILT|STABILITY, NONE, 128'
    """

    NONE = 0
    UNKNOWN_TERRAIN = 1
    OUT_OF_MAP = 2
    ROLL_JOINT_LIMIT = 4
    PITCH_JOINT_LIMIT = 8
    TILT = 16
    STABILITY = 32
    BODY_COLLISION = 64

    def __str__(self) -> str:
        return self.name or str(int(self))

    def __format__(self, spec: str) -> str:
        return format(str(self), spec)


@dataclass(frozen=True)
class PlacementParams:
    """Numerical knobs of the placement.

    Parameters
    ----------
    max_iterations : int
        Most evaluations of the wheels in the fixed-point iteration on the
        horizontal axle positions.
    tolerance : float
        When no pitch or roll changes by more than this [rad], one last
        evaluation (with the refined contacts) ends the iteration.
    wheel_spacing : float
        Distance between samples along a wheel's footprint, as a fraction of
        the terrain resolution (at most 0.5).
    """

    max_iterations: int = param(3, unit="", doc="most wheel evaluations of the fixed-point iteration", ge=1, toml=False)
    tolerance: float = param(
        1e-7, unit="rad", doc="the iteration ends below this pitch or roll change", ge=0, toml=False
    )
    wheel_spacing: float = param(0.5, unit="", doc="wheel sample spacing / resolution", gt=0, le=0.5, toml=False)

    def __post_init__(self) -> None:
        if int(self.max_iterations) < 1:
            raise ValueError(f"max_iterations must be at least 1, got {self.max_iterations!r}")
        if not self.tolerance >= 0.0:
            raise ValueError(f"tolerance must be a non-negative angle in radians, got {self.tolerance!r}")
        if not 0.0 < self.wheel_spacing <= 0.5:
            raise ValueError(
                f"wheel_spacing must lie in (0, 0.5] (fraction of the resolution), got {self.wheel_spacing!r}"
            )


@dataclass(frozen=True, eq=False)
class Placement:
    """Placements of the chassis for a broadcast array of configurations.

    ``...`` below is the broadcast shape of ``(x, y, theta)``. Wheels are
    ordered front-left, front-right, middle-left, middle-right, rear-left,
    rear-right; axles front, middle, rear; links front (middle to front
    axle), rear (rear to middle axle). Angles follow REP 103 (pitch > 0 nose
    down, roll > 0 left side up). Where a wheel has no known terrain under it
    the geometric fields are NaN.

    Attributes
    ----------
    x, y, theta : ndarray of shape (...)
        The configurations [m, m, rad].
    contacts : ndarray of shape (..., 6, 3)
        Wheel contact points in the world [m].
    wheel_centres : ndarray of shape (..., 6, 3)
        Wheel centres in the world [m].
    axle_z : ndarray of shape (..., 3)
        Axle centre heights [m].
    axle_roll : ndarray of shape (..., 3)
        Axle rolls [rad].
    link_pitch : ndarray of shape (..., 2)
        Link pitches [rad].
    z, roll, pitch, yaw : ndarray of shape (...)
        Body (middle axle frame) height [m] and attitude [rad];
        ``yaw == theta``.
    roll_joints : ndarray of shape (..., 2)
        Front and rear roll joint angles, relative to the middle axle [rad].
    pitch_joint : ndarray of shape (...)
        Front link pitch minus rear link pitch [rad].
    tilt : ndarray of shape (...)
        Angle of the body's up axis from the vertical [rad].
    mass_centre : ndarray of shape (..., 3)
        Mass centre in the world [m].
    origin : ndarray of shape (..., 3)
        The body frame's origin in the world [m]: the middle axle centre
        (the sensor head is mounted relative to it:
        :meth:`~roughnav.sensing.sensor.SensorModel.position`).
    sensor_axes : ndarray of shape (..., 3, 3)
        Body axes in the world: ``sensor_axes[..., 0, :]`` forward,
        ``[..., 1, :]`` left, ``[..., 2, :]`` up (unit vectors).
    tipover_margin : ndarray of shape (...)
        Smallest force-angle margin over the support polygon's edges [rad];
        negative when the mass centre is outside.
    clearance : ndarray of shape (...)
        Smallest vertical distance from a body underside down to the terrain
        [m]; negative in collision.
    valid : ndarray of bool, shape (...)
    reason : ndarray of int, shape (...)
        :class:`Reason` flags of every failed constraint (0 when valid).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    contacts: NDArray[np.float64]
    wheel_centres: NDArray[np.float64]
    axle_z: NDArray[np.float64]
    axle_roll: NDArray[np.float64]
    link_pitch: NDArray[np.float64]
    z: NDArray[np.float64]
    roll: NDArray[np.float64]
    pitch: NDArray[np.float64]
    yaw: NDArray[np.float64]
    roll_joints: NDArray[np.float64]
    pitch_joint: NDArray[np.float64]
    tilt: NDArray[np.float64]
    mass_centre: NDArray[np.float64]
    origin: NDArray[np.float64]
    sensor_axes: NDArray[np.float64]
    tipover_margin: NDArray[np.float64]
    clearance: NDArray[np.float64]
    valid: NDArray[np.bool_]
    reason: NDArray[np.int64]

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of the configurations."""
        return self.x.shape

    def reasons(self, index: tuple[int, ...] | int = ()) -> Reason:
        """The :class:`Reason` flags of one configuration (``()`` for 0-d)."""
        return Reason(int(np.asarray(self.reason)[index]))

    def __repr__(self) -> str:
        valid = np.asarray(self.valid)
        every = Reason(int(np.bitwise_or.reduce(np.asarray(self.reason), axis=None)))
        if valid.ndim == 0:
            where = f"x={float(self.x):.2f} m, y={float(self.y):.2f} m, θ={float(self.theta):.3f} rad"
            return f"Placement({where}, " + (f"tilt {float(self.tilt):.3f} rad, valid)" if valid else f"{every})")
        bad = int(valid.size - np.count_nonzero(valid))
        why = f": {every}" if bad else ""
        return f"Placement(shape {valid.shape}, {valid.size - bad} valid, {bad} invalid{why})"


def place(
    robot: Robot,
    terrain: Terrain,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    params: PlacementParams = PlacementParams(),
) -> Placement:
    """Place the chassis at configurations ``(x, y, theta)`` and check its validity.

    Parameters
    ----------
    robot : Robot
        The chassis.
    terrain : Terrain
        The elevation grid.
    x, y : array_like
        Horizontal position of the middle axle centre [m]; broadcast with
        ``theta``.
    theta : array_like
        Heading [rad] from +x, counter-clockwise.
    params : PlacementParams
        Iteration and sampling knobs.

    Returns
    -------
    Placement
        Arrays of the broadcast shape (scalars give 0-d arrays); see the
        module docstring for the model and :class:`Placement` for the fields.

    Raises
    ------
    TypeError
        If ``robot`` is not a :class:`~roughnav.robot.three_axle.robot.Robot`
        or ``terrain`` not a :class:`~roughnav.terrain.grid.Terrain`.

    References
    ----------
    Paper §2.1 (placement ``r(q)`` of the articulations), §4 (Fig. 7).

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot
    >>> t = Terrain(np.zeros((40, 40)), 0.1)
    >>> p = place(Robot(), t, 2.0, 2.0, 0.0)
    >>> bool(p.valid), float(p.z), abs(float(p.pitch))
    (True, 0.2, 0.0)
    """
    from roughnav.robot.three_axle.robot import Robot

    if not isinstance(robot, Robot):
        raise TypeError(f"robot must be a roughnav.Robot, got {type(robot).__name__}")
    if not isinstance(terrain, Terrain):
        raise TypeError(f"terrain must be a roughnav.Terrain, got {type(terrain).__name__}")
    shape, xs, ys, ts, xa, ya, ta = _flat_configs(x, y, theta)
    contacts, centres, axle_z, axle_roll, link_pitch, body, joints, origin, axes, com, scal, reason = _run(
        robot, terrain, xs, ys, ts, params, full=True
    )

    def s(a: NDArray, tail: tuple[int, ...] = ()) -> NDArray:
        return a.reshape(shape + tail)

    return Placement(
        x=xa.copy(),
        y=ya.copy(),
        theta=ta.copy(),
        contacts=s(contacts, (6, 3)),
        wheel_centres=s(centres, (6, 3)),
        axle_z=s(axle_z, (3,)),
        axle_roll=s(axle_roll, (3,)),
        link_pitch=s(link_pitch, (2,)),
        z=s(body[:, 0].copy()),
        roll=s(body[:, 1].copy()),
        pitch=s(body[:, 2].copy()),
        yaw=ta.copy(),
        roll_joints=s(joints[:, :2].copy(), (2,)),
        pitch_joint=s(joints[:, 2].copy()),
        tilt=s(scal[:, 0].copy()),
        mass_centre=s(com, (3,)),
        origin=s(origin, (3,)),
        sensor_axes=s(axes, (3, 3)),
        tipover_margin=s(scal[:, 1].copy()),
        clearance=s(scal[:, 2].copy()),
        valid=s(reason == 0),
        reason=s(reason),
    )


# Trailing shapes of the kernel's geometry outputs (contacts ... mass centre, see _run), and the
# outputs handed to it in verdict mode (one row each, never written).
_GEOMETRY_TAILS = ((6, 3), (6, 3), (3,), (3,), (2,), (3,), (3,), (3,), (3, 3), (3,))
_NO_GEOMETRY = tuple(np.empty((1, *tail)) for tail in _GEOMETRY_TAILS)


def _run(
    robot: Robot, terrain: Terrain, xs: NDArray, ys: NDArray, ts: NDArray, params: PlacementParams, *, full: bool
) -> tuple[NDArray, ...]:
    """Run the placement kernel on flat configurations.

    Returns contacts, wheel centres, axle heights, axle rolls, link pitches,
    body ``(z, roll, pitch)``, joints, origin, axes, mass centre (each with
    one row per configuration when ``full``, else one scratch row), then the
    scalars ``(tilt, margin, clearance, reason)`` and the reason flags.
    """
    n = xs.shape[0]
    z = _kernel_terrain(terrain)[0]
    g, soff, srise = _settings(robot, terrain, params, full=full)
    # in verdict mode the kernel keeps the geometry in scratch rows of its own
    geometry = tuple(_output((n, *tail)) for tail in _GEOMETRY_TAILS) if full else _NO_GEOMETRY
    scal = _output((n, 4))
    reason = _output((n,), np.int64)
    if n:
        cnt, ctr, az, ar, lp, bd, jt, sn, ax, cm = geometry
        _place_kernel(z, g, soff, srise, xs, ys, ts, cnt, ctr, az, ar, lp, bd, jt, sn, ax, cm, scal, reason)
    return (*geometry, scal, reason)


def _verdicts(
    robot: Robot, terrain: Terrain, xs: NDArray, ys: NDArray, ts: NDArray, params: PlacementParams
) -> tuple[NDArray, NDArray]:
    """Reason flags only (no geometry kept) for flat configuration arrays."""
    *_, scal, reason = _run(robot, terrain, xs, ys, ts, params, full=False)
    return reason, scal


def placement_bounds(
    robot: Robot,
    terrain: Terrain,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    params: PlacementParams = PlacementParams(),
) -> Bounds:
    """Conservative bounds on the placement, certifying verdicts without placing the chassis.

    In the manner of JPL's Approximate Clearance Evaluation (Mars 2020): the
    terrain's lowest and highest grid heights under every footprint a wheel
    could take (for link pitches and axle rolls within a cap) bound the wheel
    heights; interval arithmetic through the placement's own update formulas
    bounds the rolls, pitches, joint angles and tilt; a rectangle inside the
    support polygon and the mass centre's box bound the tip-over margin; the
    highest terrain under every possible body footprint bounds the clearance.
    When the bounds stay within the cap they hold for every iterate of
    :func:`place`, so a configuration they certify valid (invalid) is valid
    (invalid) for :func:`place`. Caps are tried from small (tight) to large.

    Parameters
    ----------
    robot, terrain, x, y, theta, params
        As for :func:`place`.

    Returns
    -------
    Bounds

    References
    ----------
    Paper §4 (validity constraints); P. Otten et al., "Approximate Clearance
    Evaluation" (JPL, Mars 2020 AutoNav).

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot
    >>> t = Terrain(np.zeros((40, 40)), 0.1)
    >>> b = placement_bounds(Robot(), t, 2.0, 2.0, 0.3)
    >>> bool(b.certain_valid), bool(b.certain_invalid)
    (True, False)
    """
    shape, xs, ys, ts, *_ = _flat_configs(x, y, theta)
    out, cv, ci = _bounds_flat(robot, terrain, xs, ys, ts, params)

    def pair(lo: int, hi: int) -> NDArray:
        return np.stack([out[:, lo], out[:, hi]], axis=-1).reshape(shape + (2,))

    return Bounds(
        certain_valid=cv.reshape(shape),
        certain_invalid=ci.reshape(shape),
        z=pair(_B_ZLO, _B_ZHI),
        roll=pair(_B_RLO, _B_RHI),
        pitch=pair(_B_PLO, _B_PHI),
        roll_joints=np.stack([pair(_B_RJ0LO, _B_RJ0HI), pair(_B_RJ1LO, _B_RJ1HI)], axis=-2),
        pitch_joint=pair(_B_PJLO, _B_PJHI),
        tilt=pair(_B_TLO, _B_THI),
        tipover_margin_min=out[:, _B_MARGIN].reshape(shape).copy(),
        clearance_min=out[:, _B_CLEAR].reshape(shape).copy(),
    )


def is_valid(
    robot: Robot,
    terrain: Terrain,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    params: PlacementParams = PlacementParams(),
    *,
    use_bounds: bool = True,
) -> NDArray[np.bool_]:
    """Whether the chassis is validly placed at each configuration (same verdict as :func:`place`).

    The conservative :func:`placement_bounds` decide first; the exact
    placement runs only where they do not, keeping no geometry and stopping
    at the first failed constraint.

    Parameters
    ----------
    robot, terrain, x, y, theta, params
        As for :func:`place`.
    use_bounds : bool
        Run the bounds pre-check (the verdict is the same either way).

    Returns
    -------
    ndarray of bool
        Of the broadcast shape of ``(x, y, theta)``.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain, Robot
    >>> t = Terrain(np.zeros((40, 40)), 0.1)
    >>> is_valid(Robot(), t, [2.0, 0.1], 2.0, 0.0).tolist()
    [True, False]
    """
    shape, xs, ys, ts, *_ = _flat_configs(x, y, theta)
    if not use_bounds:
        reason, _ = _verdicts(robot, terrain, xs, ys, ts, params)
        return (reason == 0).reshape(shape)
    _, cv, ci = _bounds_flat(robot, terrain, xs, ys, ts, params)
    verdict = cv.copy()
    rest = np.flatnonzero(~(cv | ci))
    if rest.size:
        reason, _ = _verdicts(robot, terrain, xs[rest], ys[rest], ts[rest], params)
        verdict[rest] = reason == 0
    return verdict.reshape(shape)
