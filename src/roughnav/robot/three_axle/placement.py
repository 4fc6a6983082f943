"""Placement of the articulated chassis on the terrain, with validity and reasons.

``place(robot, terrain, x, y, theta)`` computes, for every configuration
``q = (x, y, theta)`` of a broadcast array, where the six wheels touch the
terrain, the heights and rolls of the three axles, the pitches of the two
links, the body attitude, the joint angles, the sensor pose, the tip-over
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
import math
import mmap
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.params import param
from roughnav.robot.three_axle.robot import Robot
from roughnav.terrain.grid import Terrain

__all__ = ["Bounds", "Placement", "PlacementParams", "Reason", "is_valid", "place", "placement_bounds"]


class Reason(enum.IntFlag):
    """Why a placement is invalid (flags combine; ``NONE``: valid)."""

    NONE = 0
    UNKNOWN_TERRAIN = 1
    OUT_OF_MAP = 2
    ROLL_JOINT_LIMIT = 4
    PITCH_JOINT_LIMIT = 8
    TILT = 16
    STABILITY = 32
    BODY_COLLISION = 64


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
    sensor : ndarray of shape (..., 3)
        Sensor head position in the world [m].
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
    sensor: NDArray[np.float64]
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


# --------------------------------------------------------------------------- geometry vector
# Robot numbers handed to the kernels, in this order.
_G_R, _G_HW, _G_LF, _G_LR, _G_BL, _G_BW, _G_BC, _G_MH, _G_MO, _G_ML, _G_SX, _G_SY, _G_SH = range(13)
_G_RJ, _G_PJ, _G_TL, _G_MM = range(13, 17)


def _geometry(robot: Robot) -> NDArray[np.float64]:
    return np.array(
        [
            robot.wheel_radius,
            robot.track / 2,
            robot.front_spacing,
            robot.rear_spacing,
            robot.body_length,
            robot.body_width,
            robot.body_clearance,
            robot.mass_height,
            robot.mass_offset,
            robot.mass_lateral,
            robot.sensor_x,
            robot.sensor_y,
            robot.sensor_height,
            robot.roll_joint_limit,
            robot.pitch_joint_limit,
            robot.tilt_limit,
            robot.min_tipover_margin,
        ],
        dtype=np.float64,
    )


def _samples(robot: Robot, terrain: Terrain, params: PlacementParams):
    """Sample offsets along a wheel footprint and the disc's rise above each."""
    r = robot.wheel_radius
    n = max(int(math.ceil(2 * r / (params.wheel_spacing * terrain.resolution) - 1e-9)) + 1, 3)
    s = np.linspace(-r, r, n)
    rise = np.sqrt(np.maximum(r * r - s * s, 0.0))
    return s, rise


# --------------------------------------------------------------------------- kernels
# Floating-point licences of the placement kernels: fused multiply-adds, reassociation,
# reciprocals and signed zeros (about 5 % faster, outputs move by rounding only). Not
# "nnan"/"ninf": the kernels test for NaN (unknown terrain) and use infinities.
_FASTMATH = {"contract", "reassoc", "arcp", "nsz"}


@nb.njit(cache=True, fastmath=_FASTMATH, inline="always")
def _height(z, x0, y0, inv_res, px, py):
    """Bilinear height and status (0 known, 1 unknown, 2 outside) at a world point."""
    h, w = z.shape
    c = (px - x0) * inv_res
    r = (py - y0) * inv_res
    if not (r >= 0.0 and r <= h - 1 and c >= 0.0 and c <= w - 1):
        return np.nan, 2
    r0 = np.uint64(min(int(r), h - 2))
    c0 = np.uint64(min(int(c), w - 2))
    fr = r - r0
    fc = c - c0
    r1 = r0 + np.uint64(1)
    c1 = c0 + np.uint64(1)
    a00 = z[r0, c0]
    a10 = z[r1, c0]
    top = a00 + fc * (z[r0, c1] - a00)
    bot = a10 + fc * (z[r1, c1] - a10)
    v = top + fr * (bot - top)
    if v != v:
        return np.nan, 1
    return v, 0


@nb.njit(cache=True, fastmath=_FASTMATH)
def _wheel(z, x0, y0, inv_res, wx, wy, fx, fy, soff, srise, refine):
    """Centre height of a wheel disc at horizontal (wx, wy), its contact offset and height, status bits.

    The disc rests on the highest of the samples along its footprint. Then the
    disc's tangency point with the chord from the best sample to a neighbour,
    when it falls between them, is tried on the terrain itself and kept when
    it lifts the disc (on a plane it is the exact contact).
    """
    best = -np.inf
    bs = 0.0
    bh = np.nan
    status = 0
    jb = -1
    hl = np.nan  # heights of the samples either side of the best one
    hr = np.nan
    hprev = np.nan
    n = soff.shape[0]
    hgt, wid = z.shape
    # fractional indices of the first sample and the step between samples
    ca = (wx + soff[0] * fx - x0) * inv_res
    ra = (wy + soff[0] * fy - y0) * inv_res
    dc = (soff[1] - soff[0]) * fx * inv_res
    dr = (soff[1] - soff[0]) * fy * inv_res
    cb = ca + (n - 1) * dc
    rb = ra + (n - 1) * dr
    # strictly inside, so that every sample's cell (r0, c0) has r0 <= hgt - 2 and c0 <= wid - 2
    inside = min(ca, cb) >= 0.0 and max(ca, cb) < wid - 1 and min(ra, rb) >= 0.0 and max(ra, rb) < hgt - 1
    one = np.uint64(1)
    for j in range(n):
        if inside:
            # the whole footprint is on the grid: bilinear without the bounds tests; unsigned
            # indices spare numba's negative-index wraparound on each of the four reads
            c = ca + j * dc
            r = ra + j * dr
            r0 = np.uint64(r)
            c0 = np.uint64(c)
            fr = r - r0
            fc = c - c0
            r1 = r0 + one
            c1 = c0 + one
            a00 = z[r0, c0]
            a10 = z[r1, c0]
            top = a00 + fc * (z[r0, c1] - a00)
            bot = a10 + fc * (z[r1, c1] - a10)
            hv = top + fr * (bot - top)
            st = 0 if hv == hv else 1
        else:
            hv, st = _height(z, x0, y0, inv_res, wx + soff[j] * fx, wy + soff[j] * fy)
        if j == jb + 1:
            hr = hv
        if st == 0:
            v = hv + srise[j]
            if v > best:
                best = v
                bs = soff[j]
                bh = hv
                jb = j
                hl = hprev
                hr = np.nan
        else:
            status |= st
        hprev = hv
    if jb < 0:
        return np.nan, 0.0, np.nan, status
    radius = -soff[0]
    # the chord's tangency point: try the interval before the best sample, then the one after
    for side in range(2 if refine else 0):
        if side == 0:
            if jb == 0 or hl != hl:
                continue
            sa = soff[jb - 1]
            ha = hl
            sb = soff[jb]
            hb = bh
        else:
            if jb == n - 1 or hr != hr:
                continue
            sa = soff[jb]
            ha = bh
            sb = soff[jb + 1]
            hb = hr
        m = (hb - ha) / (sb - sa)
        s_t = radius * m / math.sqrt(1.0 + m * m)
        if sa < s_t < sb:
            ht, st = _height(z, x0, y0, inv_res, wx + s_t * fx, wy + s_t * fy)
            if st == 0:
                v = ht + math.sqrt(max(radius * radius - s_t * s_t, 0.0))
                if v > best:
                    best = v
                    bs = s_t
                    bh = ht
            break
    return best, bs, bh, status


@nb.njit(cache=True, fastmath=_FASTMATH)
def _axle(z, x0, y0, inv_res, x, y, fx, fy, lx, ly, dlong, sp, sr, cr, hw, soff, srise, refine):
    """Evaluate the two wheels of an axle whose centre is ``dlong`` ahead of (x, y).

    ``sp`` is the sine of the axle's pitch, ``sr`` and ``cr`` the sine and cosine of its roll.
    """
    along = hw * sp * sr
    across = hw * cr
    ax = x + dlong * fx
    ay = y + dlong * fy
    lxw = ax + along * fx + across * lx
    lyw = ay + along * fy + across * ly
    rxw = ax - along * fx - across * lx
    ryw = ay - along * fy - across * ly
    zl, sl, hl, stl = _wheel(z, x0, y0, inv_res, lxw, lyw, fx, fy, soff, srise, refine)
    zr, sr, hr, str_ = _wheel(z, x0, y0, inv_res, rxw, ryw, fx, fy, soff, srise, refine)
    return lxw, lyw, zl, sl, hl, rxw, ryw, zr, sr, hr, stl | str_


@nb.njit(cache=True, fastmath=_FASTMATH)
def _roll(dz, track, tp_new, cp_new, sp_old, sr_old, cr_old):
    """Axle roll from the height difference ``dz`` of its wheels, with its sine and cosine.

    The wheels stood ``track (sin p_old sin r_old, cos r_old)`` apart (forward, left); the
    lateral slope that explains ``dz`` on a plane whose forward slope is ``-tan(p_new)``
    gives the roll ``atan(cos(p_new) * slope)``. Arguments are the tangent and cosine of
    p_new, the sines of p_old and r_old and the cosine of r_old.
    """
    q = cp_new * (dz / track + tp_new * sp_old * sr_old) / cr_old
    c = 1.0 / math.sqrt(1.0 + q * q)
    return math.atan(q), q * c, c


@nb.njit(cache=True, fastmath=_FASTMATH)
def _cross(hull, i, k, q):
    """z of (P_k - P_i) x (P_q - P_i), horizontal: > 0 when q is left of i -> k."""
    return (hull[k, 0] - hull[i, 0]) * (hull[q, 1] - hull[i, 1]) - (hull[k, 1] - hull[i, 1]) * (hull[q, 0] - hull[i, 0])


@nb.njit(cache=True, fastmath=_FASTMATH)
def _edge_margin(hull, i, k, gx, gy, gz):
    """Force-angle margin of the mass centre about the tip-over axis P_i -> P_k (inside on its left)."""
    ax = hull[k, 0] - hull[i, 0]
    ay = hull[k, 1] - hull[i, 1]
    az = hull[k, 2] - hull[i, 2]
    n = math.sqrt(ax * ax + ay * ay + az * az)
    a0 = ax / n
    a1 = ay / n
    a2 = az / n
    vx = gx - hull[i, 0]
    vy = gy - hull[i, 1]
    vz = gz - hull[i, 2]
    # inward horizontal normal (left of the axis) and the up direction perpendicular to the axis
    hn = math.sqrt(a0 * a0 + a1 * a1)
    din = (-a1 * vx + a0 * vy) / hn
    dup = (-a2 * a0 * vx - a2 * a1 * vy + (1.0 - a2 * a2) * vz) / hn
    return math.atan2(din, dup)


@nb.njit(cache=True, fastmath=_FASTMATH)
def _margin(hull, order, gx, gy, gz):
    """Smallest force-angle margin over the edges of the horizontal convex hull of six contacts.

    Rows of ``hull``: FL, FR, ML, MR, RL, RR. The usual hull runs counter-clockwise
    FR, FL, (ML), RL, RR, (MR), the middle contacts only where they bulge out; when
    that polygon is not convex every pair is tested.
    """
    n = 0
    order[n] = 1
    n += 1
    order[n] = 0
    n += 1
    if _cross(hull, 0, 4, 2) < 0.0:
        order[n] = 2
        n += 1
    order[n] = 4
    n += 1
    order[n] = 5
    n += 1
    if _cross(hull, 5, 1, 3) < 0.0:
        order[n] = 3
        n += 1
    convex = True
    for a in range(n):
        i = order[a]
        k = order[(a + 1) % n]
        q = order[(a + 2) % n]
        d2 = (hull[k, 0] - hull[i, 0]) ** 2 + (hull[k, 1] - hull[i, 1]) ** 2
        if d2 < 1e-18 or _cross(hull, i, k, q) < -1e-12:
            convex = False
            break
    margin = np.inf
    if convex:
        for a in range(n):
            m = _edge_margin(hull, order[a], order[(a + 1) % n], gx, gy, gz)
            if m < margin:
                margin = m
        return margin
    for i in range(6):
        for k in range(6):
            if k == i:
                continue
            hl = math.sqrt((hull[k, 0] - hull[i, 0]) ** 2 + (hull[k, 1] - hull[i, 1]) ** 2)
            if hl < 1e-9:
                continue
            edge = True
            for q in range(6):
                if q != i and q != k and _cross(hull, i, k, q) < -1e-12 * hl:
                    edge = False
                    break
            if edge:
                m = _edge_margin(hull, i, k, gx, gy, gz)
                if m < margin:
                    margin = m
    return margin


@nb.njit(cache=True, fastmath=_FASTMATH)
def _body_clearance(z, x0, y0, inv_res, cx, cy, cz, fx, fy, lx, ly, xl0, xl2, yl0, yl1, yl2, hbl, hbw):
    """Smallest height of a link's underside above the terrain, and status bits.

    The underside is the parallelogram ``C + s x_l + t y_l``, ``|s| <= hbl``,
    ``|t| <= hbw`` (``C = (cx, cy, cz)`` in the world, the axes in the heading
    frame); tested at the grid nodes inside its horizontal projection and at its
    centre and corners.
    """
    hgt, wid = z.shape
    res = 1.0 / inv_res
    best = np.inf
    status = 0
    # centre and corners (bilinear), which also tell whether the footprint leaves the map
    for a in range(5):
        if a == 0:
            s = 0.0
            t = 0.0
        else:
            s = hbl if (a == 1 or a == 2) else -hbl
            t = hbw if (a == 1 or a == 3) else -hbw
        pf = s * xl0 + t * yl0
        plat = t * yl1
        hv, st = _height(z, x0, y0, inv_res, cx + pf * fx + plat * lx, cy + pf * fy + plat * ly)
        if st == 0:
            d = cz + s * xl2 + t * yl2 - hv
            if d < best:
                best = d
        else:
            status |= st
    # grid nodes inside the footprint: invert P - C = s x_l + t y_l in the heading frame
    ex = hbl * abs(xl0 * fx) + hbw * abs(yl0 * fx + yl1 * lx)
    ey = hbl * abs(xl0 * fy) + hbw * abs(yl0 * fy + yl1 * ly)
    c0 = max(int(math.ceil((cx - ex - x0) * inv_res)), 0)
    c1 = min(int(math.floor((cx + ex - x0) * inv_res)), wid - 1)
    r0 = max(int(math.ceil((cy - ey - y0) * inv_res)), 0)
    r1 = min(int(math.floor((cy + ey - y0) * inv_res)), hgt - 1)
    iy = 1.0 / yl1
    ix = 1.0 / xl0
    # t and s are linear in the node's offset (px, py) from C: stepped along each row, every
    # node of the box tested without branches (the terrain read is in the grid either way)
    at = lx * iy
    bt = ly * iy
    as_ = (fx - yl0 * at) * ix
    bs = (fy - yl0 * bt) * ix
    dt = at * res
    ds = as_ * res
    for r in range(r0, r1 + 1):
        py = y0 + r * res - cy
        px = x0 + c0 * res - cx
        t = at * px + bt * py
        s = as_ * px + bs * py
        ru = np.uint64(r)
        for c in range(c0, c1 + 1):
            hv = z[ru, np.uint64(c)]
            inside = (abs(t) <= hbw) & (abs(s) <= hbl)
            d = cz + s * xl2 + t * yl2 - hv
            status |= np.int64(inside & (hv != hv))
            best = d if (inside & (d < best)) else best
            t += dt
            s += ds
    return best, status


@nb.njit(cache=True, fastmath=_FASTMATH)
def _place_one(
    z,
    x0,
    y0,
    inv_res,
    g,
    soff,
    srise,
    x,
    y,
    th,
    max_iter,
    tol,
    early,
    contacts,
    centres,
    axle_z,
    axle_roll,
    link_pitch,
    body,
    joints,
    sensor,
    axes,
    com,
    scal,
    hull,
    order,
    j,
):
    """Place one configuration; write the results at index ``j`` of the output arrays.

    ``body[j] = (z, roll, pitch)``, ``joints[j] = (roll_front, roll_rear, pitch)``,
    ``scal[j] = (tilt, margin, clearance, reason)``.
    """
    R = g[_G_R]
    hw = g[_G_HW]
    lf = g[_G_LF]
    lr = g[_G_LR]
    fx = math.cos(th)
    fy = math.sin(th)
    lx = -fy
    ly = fx
    # link elevations (= -pitch), front and rear, and axle rolls (front, middle, rear), each
    # with its sine and cosine (carried through the iteration rather than recomputed)
    ef = 0.0
    sef = 0.0
    cef = 1.0
    er = 0.0
    ser = 0.0
    cer = 1.0
    r0 = 0.0
    sr0 = 0.0
    cr0 = 1.0
    r1 = 0.0
    sr1 = 0.0
    cr1 = 1.0
    r2 = 0.0
    sr2 = 0.0
    cr2 = 1.0
    status = 0
    bad = False
    final = False
    for it in range(max_iter):
        # the contact refinement runs on the last evaluation only (on a plane the unrefined
        # heights are all off by the same amount, which leaves the angles exact)
        final = final or it == max_iter - 1
        # 1) middle axle, pitched like the body
        pm = -0.5 * (ef + er)
        spm = math.sin(pm)
        m = _axle(z, x0, y0, inv_res, x, y, fx, fy, lx, ly, 0.0, spm, sr1, cr1, hw, soff, srise, final)
        # 2) front and rear axles, relative to it
        hf = lf * cef  # horizontal spacings
        hr = lr * cer
        fa = _axle(z, x0, y0, inv_res, x, y, fx, fy, lx, ly, hf, -sef, sr0, cr0, hw, soff, srise, final)
        ra = _axle(z, x0, y0, inv_res, x, y, fx, fy, lx, ly, -hr, -ser, sr2, cr2, hw, soff, srise, final)
        status = m[10] | fa[10] | ra[10]
        zm = 0.5 * (m[2] + m[7])
        zf = 0.5 * (fa[2] + fa[7])
        zr = 0.5 * (ra[2] + ra[7])
        if not (zm == zm and zf == zf and zr == zr):
            bad = True
            break
        # 3) link elevations from the axle heights over the horizontal spacings just used, then
        #    rolls from the wheel pairs; both updates are exact on a plane and their fixed point
        #    is sin(e) = dz / spacing, sin(r) = dz / (track cos(p))
        dzf = zf - zm
        dzr = zm - zr
        nef = math.atan2(dzf, hf)
        ner = math.atan2(dzr, hr)
        qf = math.sqrt(dzf * dzf + hf * hf)
        qr = math.sqrt(dzr * dzr + hr * hr)
        pmn = -0.5 * (nef + ner)
        cpmn = math.cos(pmn)
        n1, nsr1, ncr1 = _roll(m[2] - m[7], 2 * hw, math.sin(pmn) / cpmn, cpmn, spm, sr1, cr1)
        n0, nsr0, ncr0 = _roll(fa[2] - fa[7], 2 * hw, -dzf / hf, hf / qf, -sef, sr0, cr0)
        n2, nsr2, ncr2 = _roll(ra[2] - ra[7], 2 * hw, -dzr / hr, hr / qr, -ser, sr2, cr2)
        change = max(abs(n0 - r0), abs(n1 - r1), abs(n2 - r2), abs(nef - ef), abs(ner - er))
        r0 = n0
        sr0 = nsr0
        cr0 = ncr0
        r1 = n1
        sr1 = nsr1
        cr1 = ncr1
        r2 = n2
        sr2 = nsr2
        cr2 = ncr2
        ef = nef
        sef = dzf / qf
        cef = hf / qf
        er = ner
        ser = dzr / qr
        cer = hr / qr
        if final:
            break
        if change <= tol:
            final = True

    reason = 0
    if status & 1:
        reason |= 1
    if status & 2:
        reason |= 2
    if bad:
        for k in range(6):
            for c in range(3):
                contacts[j, k, c] = np.nan
                centres[j, k, c] = np.nan
        for c in range(3):
            axle_z[j, c] = np.nan
            axle_roll[j, c] = np.nan
            body[j, c] = np.nan
            joints[j, c] = np.nan
            sensor[j, c] = np.nan
            com[j, c] = np.nan
            for d in range(3):
                axes[j, c, d] = np.nan
        link_pitch[j, 0] = np.nan
        link_pitch[j, 1] = np.nan
        scal[j, 0] = np.nan
        scal[j, 1] = np.nan
        scal[j, 2] = np.nan
        scal[j, 3] = reason
        return

    # 4) outputs of the last evaluation
    wh = (fa, m, ra)
    for a in range(3):
        e = wh[a]
        centres[j, 2 * a, 0] = e[0]
        centres[j, 2 * a, 1] = e[1]
        centres[j, 2 * a, 2] = e[2]
        contacts[j, 2 * a, 0] = e[0] + e[3] * fx
        contacts[j, 2 * a, 1] = e[1] + e[3] * fy
        contacts[j, 2 * a, 2] = e[4]
        centres[j, 2 * a + 1, 0] = e[5]
        centres[j, 2 * a + 1, 1] = e[6]
        centres[j, 2 * a + 1, 2] = e[7]
        contacts[j, 2 * a + 1, 0] = e[5] + e[8] * fx
        contacts[j, 2 * a + 1, 1] = e[6] + e[8] * fy
        contacts[j, 2 * a + 1, 2] = e[9]
    axle_z[j, 0] = zf
    axle_z[j, 1] = zm
    axle_z[j, 2] = zr
    axle_roll[j, 0] = r0
    axle_roll[j, 1] = r1
    axle_roll[j, 2] = r2
    link_pitch[j, 0] = -ef
    link_pitch[j, 1] = -er
    pm = -0.5 * (ef + er)
    body[j, 0] = zm
    body[j, 1] = r1
    body[j, 2] = pm
    joints[j, 0] = r0 - r1
    joints[j, 1] = r2 - r1
    joints[j, 2] = er - ef

    # body axes in the heading frame (f, l, up), then in the world
    cp = math.cos(pm)
    sp = math.sin(pm)
    cr = cr1
    sr = sr1
    xb0, xb1, xb2 = cp, 0.0, -sp
    yb0, yb1, yb2 = sp * sr, cr, cp * sr
    zb0, zb1, zb2 = cr * sp, -sr, cp * cr
    axes[j, 0, 0] = xb0 * fx + xb1 * lx
    axes[j, 0, 1] = xb0 * fy + xb1 * ly
    axes[j, 0, 2] = xb2
    axes[j, 1, 0] = yb0 * fx + yb1 * lx
    axes[j, 1, 1] = yb0 * fy + yb1 * ly
    axes[j, 1, 2] = yb2
    axes[j, 2, 0] = zb0 * fx + zb1 * lx
    axes[j, 2, 1] = zb0 * fy + zb1 * ly
    axes[j, 2, 2] = zb2
    for c in range(3):
        com[j, c] = g[_G_MO] * axes[j, 0, c] + g[_G_ML] * axes[j, 1, c] + g[_G_MH] * axes[j, 2, c]
        sensor[j, c] = g[_G_SX] * axes[j, 0, c] + g[_G_SY] * axes[j, 1, c] + g[_G_SH] * axes[j, 2, c]
    com[j, 0] += x
    com[j, 1] += y
    com[j, 2] += zm
    sensor[j, 0] += x
    sensor[j, 1] += y
    sensor[j, 2] += zm
    tilt = math.acos(min(1.0, max(-1.0, cp * cr)))

    # 5) joint limits and tilt; with ``early`` a failed configuration skips the rest
    if abs(r0 - r1) > g[_G_RJ] or abs(r2 - r1) > g[_G_RJ]:
        reason |= 4
    if abs(er - ef) > g[_G_PJ]:
        reason |= 8
    if tilt > g[_G_TL]:
        reason |= 16
    if early and reason != 0:
        scal[j, 0] = tilt
        scal[j, 1] = np.nan
        scal[j, 2] = np.nan
        scal[j, 3] = reason
        return

    # 6) force-angle margin about the edges of the horizontal hull of the contacts
    gx = com[j, 0]
    gy = com[j, 1]
    gz = com[j, 2]
    for i in range(6):
        hull[i, 0] = contacts[j, i, 0]
        hull[i, 1] = contacts[j, i, 1]
        hull[i, 2] = contacts[j, i, 2]
    margin = _margin(hull, order, gx, gy, gz)
    if early and margin < g[_G_MM]:
        scal[j, 0] = tilt
        scal[j, 1] = margin
        scal[j, 2] = np.nan
        scal[j, 3] = reason | 32
        return

    # 7) body clearance under both links (they roll with the middle axle): the terrain's grid
    #    nodes inside each footprint, plus its centre and corners, against the underside
    clear = np.inf
    bc = g[_G_BC]
    hbl = 0.5 * g[_G_BL]
    hbw = 0.5 * g[_G_BW]
    for link in range(2):
        e = ef if link == 0 else er
        sign = 1.0 if link == 0 else -1.0
        length = lf if link == 0 else lr
        ce = cef if link == 0 else cer
        se = sef if link == 0 else ser
        cpl = ce  # the link's pitch is -e
        spl = -se
        # link axes in the heading frame
        xl0, xl2 = ce, se
        yl0, yl1, yl2 = spl * sr, cr, cpl * sr
        zl0, zl1, zl2 = cr * spl, -sr, cpl * cr
        mf = sign * 0.5 * length * ce + bc * zl0  # underside centre, heading frame
        ml = bc * zl1
        mz = zm + sign * 0.5 * length * se + bc * zl2
        cx = x + mf * fx + ml * lx
        cy = y + mf * fy + ml * ly
        r_, st_ = _body_clearance(z, x0, y0, inv_res, cx, cy, mz, fx, fy, lx, ly, xl0, xl2, yl0, yl1, yl2, hbl, hbw)
        reason |= st_
        if r_ < clear:
            clear = r_

    # 8) constraints
    if margin < g[_G_MM]:
        reason |= 32
    if clear < 0.0:
        reason |= 64
    scal[j, 0] = tilt
    scal[j, 1] = margin
    scal[j, 2] = clear if clear != np.inf else np.nan
    scal[j, 3] = reason


@nb.njit(cache=True, fastmath=_FASTMATH, parallel=True)
def _place_kernel(
    z,
    x0,
    y0,
    inv_res,
    g,
    soff,
    srise,
    xs,
    ys,
    ths,
    max_iter,
    tol,
    full,
    contacts,
    centres,
    axle_z,
    axle_roll,
    link_pitch,
    body,
    joints,
    sensor,
    axes,
    com,
    scal,
    reason_out,
):
    n = xs.shape[0]
    nchunk = min(n, 256)
    for c in nb.prange(nchunk):
        start = c * n // nchunk
        stop = (c + 1) * n // nchunk
        hull = np.empty((6, 3))
        order = np.empty(6, dtype=np.int64)
        if full:
            for i in range(start, stop):
                _place_one(
                    z,
                    x0,
                    y0,
                    inv_res,
                    g,
                    soff,
                    srise,
                    xs[i],
                    ys[i],
                    ths[i],
                    max_iter,
                    tol,
                    False,
                    contacts,
                    centres,
                    axle_z,
                    axle_roll,
                    link_pitch,
                    body,
                    joints,
                    sensor,
                    axes,
                    com,
                    scal,
                    hull,
                    order,
                    i,
                )
                reason_out[i] = np.int64(scal[i, 3])
        else:
            s_contacts = np.empty((1, 6, 3))
            s_centres = np.empty((1, 6, 3))
            s_axle_z = np.empty((1, 3))
            s_axle_roll = np.empty((1, 3))
            s_link = np.empty((1, 2))
            s_body = np.empty((1, 3))
            s_joints = np.empty((1, 3))
            s_sensor = np.empty((1, 3))
            s_axes = np.empty((1, 3, 3))
            s_com = np.empty((1, 3))
            for i in range(start, stop):
                _place_one(
                    z,
                    x0,
                    y0,
                    inv_res,
                    g,
                    soff,
                    srise,
                    xs[i],
                    ys[i],
                    ths[i],
                    max_iter,
                    tol,
                    True,
                    s_contacts,
                    s_centres,
                    s_axle_z,
                    s_axle_roll,
                    s_link,
                    s_body,
                    s_joints,
                    s_sensor,
                    s_axes,
                    s_com,
                    scal[i : i + 1],
                    hull,
                    order,
                    0,
                )
                reason_out[i] = np.int64(scal[i, 3])


def _flat_configs(x: ArrayLike, y: ArrayLike, theta: ArrayLike):
    xa, ya, ta = np.broadcast_arrays(
        np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), np.asarray(theta, dtype=np.float64)
    )
    shape = xa.shape
    return (
        shape,
        np.ascontiguousarray(xa).ravel(),
        np.ascontiguousarray(ya).ravel(),
        np.ascontiguousarray(ta).ravel(),
        xa,
        ya,
        ta,
    )


def _kernel_terrain(terrain: Terrain):
    z = np.ascontiguousarray(terrain.elevation, dtype=np.float64)
    return z, float(terrain.origin[0]), float(terrain.origin[1]), 1.0 / terrain.resolution


# Output arrays of at least this many bytes live on ordinary anonymous pages (see _output).
_PLAIN_PAGES_FROM = 4 << 20


def _output(shape: tuple[int, ...], dtype=np.float64) -> NDArray:
    """An uninitialised output array; a large one on ordinary (not huge) pages.

    numpy asks the kernel for transparent huge pages on allocations of 4 MiB
    and more; on a long-running, busy host the kernel then compacts memory
    when the kernels first write the outputs. At 10^6 configurations that
    cost 1.2 us of system time per configuration, against 0.2 us on ordinary
    pages (interleaved, the same process), a third of the whole placement.
    An anonymous ``mmap`` gets ordinary pages; the array keeps it alive.
    """
    dt = np.dtype(dtype)
    nbytes = math.prod(shape) * dt.itemsize
    if nbytes < _PLAIN_PAGES_FROM:
        return np.empty(shape, dtype=dt)
    return np.frombuffer(mmap.mmap(-1, nbytes), dtype=dt).reshape(shape)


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
    shape, xs, ys, ts, xa, ya, ta = _flat_configs(x, y, theta)
    n = xs.shape[0]
    z, x0, y0, inv_res = _kernel_terrain(terrain)
    g = _geometry(robot)
    soff, srise = _samples(robot, terrain, params)
    contacts = _output((n, 6, 3))
    centres = _output((n, 6, 3))
    axle_z = _output((n, 3))
    axle_roll = _output((n, 3))
    link_pitch = _output((n, 2))
    body = _output((n, 3))
    joints = _output((n, 3))
    sensor = _output((n, 3))
    axes = _output((n, 3, 3))
    com = _output((n, 3))
    scal = _output((n, 4))
    reason = _output((n,), np.int64)
    if n:
        _place_kernel(
            z,
            x0,
            y0,
            inv_res,
            g,
            soff,
            srise,
            xs,
            ys,
            ts,
            int(params.max_iterations),
            float(params.tolerance),
            True,
            contacts,
            centres,
            axle_z,
            axle_roll,
            link_pitch,
            body,
            joints,
            sensor,
            axes,
            com,
            scal,
            reason,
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
        sensor=s(sensor, (3,)),
        sensor_axes=s(axes, (3, 3)),
        tipover_margin=s(scal[:, 1].copy()),
        clearance=s(scal[:, 2].copy()),
        valid=s(reason == 0),
        reason=s(reason),
    )


def _verdicts(robot: Robot, terrain: Terrain, xs, ys, ts, params: PlacementParams):
    """Reason flags only (no geometry kept) for flat configuration arrays."""
    n = xs.shape[0]
    z, x0, y0, inv_res = _kernel_terrain(terrain)
    g = _geometry(robot)
    soff, srise = _samples(robot, terrain, params)
    scal = _output((n, 4))
    reason = _output((n,), np.int64)
    d3 = np.empty((1, 6, 3))
    d1 = np.empty((1, 3))
    if n:
        _place_kernel(
            z,
            x0,
            y0,
            inv_res,
            g,
            soff,
            srise,
            xs,
            ys,
            ts,
            int(params.max_iterations),
            float(params.tolerance),
            False,
            d3,
            d3,
            d1,
            d1,
            np.empty((1, 2)),
            d1,
            d1,
            d1,
            np.empty((1, 3, 3)),
            d1,
            scal,
            reason,
        )
    return reason, scal


# --------------------------------------------------------------------------- conservative bounds
# Columns of the bounds kernel's output.
(
    _B_STATE,
    _B_ZLO,
    _B_ZHI,
    _B_RLO,
    _B_RHI,
    _B_PLO,
    _B_PHI,
    _B_RJ0LO,
    _B_RJ0HI,
    _B_RJ1LO,
    _B_RJ1HI,
    _B_PJLO,
    _B_PJHI,
    _B_TLO,
    _B_THI,
    _B_MARGIN,
    _B_CLEAR,
) = range(17)
_B_COLS = 17


@dataclass(frozen=True, eq=False)
class Bounds:
    """Conservative bounds on the placement, and the verdicts they certify.

    ``...`` is the broadcast shape of the configurations. Interval fields
    hold ``[..., 0]`` the lower and ``[..., 1]`` the upper bound; they are
    NaN where no bound could be established (unknown terrain or the map edge
    near a wheel, or angles too large for the bounding argument).

    Attributes
    ----------
    certain_valid : ndarray of bool, shape (...)
        :func:`place` is certain to find the configuration valid.
    certain_invalid : ndarray of bool, shape (...)
        :func:`place` is certain to find it invalid.
    z : ndarray of shape (..., 2)
        Body (middle axle centre) height [m].
    roll, pitch : ndarray of shape (..., 2)
        Body roll and pitch [rad].
    roll_joints : ndarray of shape (..., 2, 2)
        Front and rear roll joint angles [rad].
    pitch_joint : ndarray of shape (..., 2)
        Pitch joint angle [rad].
    tilt : ndarray of shape (..., 2)
        Body tilt from the vertical [rad].
    tipover_margin_min : ndarray of shape (...)
        Lower bound of the tip-over margin [rad] (NaN where none was found).
    clearance_min : ndarray of shape (...)
        Lower bound of the body clearance [m] (NaN where none was found).
    """

    certain_valid: NDArray[np.bool_]
    certain_invalid: NDArray[np.bool_]
    z: NDArray[np.float64]
    roll: NDArray[np.float64]
    pitch: NDArray[np.float64]
    roll_joints: NDArray[np.float64]
    pitch_joint: NDArray[np.float64]
    tilt: NDArray[np.float64]
    tipover_margin_min: NDArray[np.float64]
    clearance_min: NDArray[np.float64]

    @property
    def decided(self) -> NDArray[np.bool_]:
        """Where the bounds certify a verdict."""
        return self.certain_valid | self.certain_invalid


@nb.njit(cache=True)
def _ival_cos(lo, hi):
    """Range of cos over [lo, hi] within (-pi/2, pi/2)."""
    a = math.cos(lo)
    b = math.cos(hi)
    top = 1.0 if lo <= 0.0 <= hi else max(a, b)
    return min(a, b), top


@nb.njit(cache=True)
def _abs_max(lo, hi):
    return max(abs(lo), abs(hi))


@nb.njit(cache=True)
def _abs_min(lo, hi):
    if lo <= 0.0 <= hi:
        return 0.0
    return min(abs(lo), abs(hi))


@nb.njit(cache=True)
def _imul(alo, ahi, blo, bhi):
    p0 = alo * blo
    p1 = alo * bhi
    p2 = ahi * blo
    p3 = ahi * bhi
    return min(min(p0, p1), min(p2, p3)), max(max(p0, p1), max(p2, p3))


@nb.njit(cache=True)
def _region(z, x0, y0, inv_res, x, y, fx, fy, lx, ly, f_lo, f_hi, l_lo, l_hi):
    """Min and max of the grid nodes of every cell touching a heading-frame box; ok=False if unknown or off-map."""
    hgt, wid = z.shape
    xmin = np.inf
    xmax = -np.inf
    ymin = np.inf
    ymax = -np.inf
    for a in range(4):
        u = f_lo if a < 2 else f_hi
        v = l_lo if a % 2 == 0 else l_hi
        px = x + u * fx + v * lx
        py = y + u * fy + v * ly
        xmin = min(xmin, px)
        xmax = max(xmax, px)
        ymin = min(ymin, py)
        ymax = max(ymax, py)
    c0 = int(math.floor((xmin - x0) * inv_res))
    c1 = int(math.ceil((xmax - x0) * inv_res))
    r0 = int(math.floor((ymin - y0) * inv_res))
    r1 = int(math.ceil((ymax - y0) * inv_res))
    if c0 < 0 or r0 < 0 or c1 > wid - 1 or r1 > hgt - 1:
        return 0.0, 0.0, False
    lo = np.inf
    hi = -np.inf
    for r in range(r0, r1 + 1):
        for c in range(c0, c1 + 1):
            v = z[np.uint64(r), np.uint64(c)]
            if v != v:
                return 0.0, 0.0, False
            if v < lo:
                lo = v
            if v > hi:
                hi = v
    return lo, hi, True


@nb.njit(cache=True)
def _bounds_one(z, x0, y0, inv_res, g, rise_max, s_mid, rise_mid, x, y, th, cap_e, cap_r, out, i, sc):
    """Bounds for one configuration assuming link pitches within cap_e and rolls within cap_r.

    Writes ``out[i]`` and returns True when the bounds stay within the caps
    (so that the argument holds: every iterate of :func:`place` then samples
    the terrain inside the boxes used here), False otherwise.
    """
    eps = 1e-9
    R = g[_G_R]
    hw = g[_G_HW]
    lf = g[_G_LF]
    lr = g[_G_LR]
    fx = math.cos(th)
    fy = math.sin(th)
    lx = -fy
    ly = fx
    along = hw * math.sin(cap_e) * math.sin(cap_r)
    lat_in = hw * math.cos(cap_r)
    # 1) wheel-centre height ranges over every footprint the iteration could use
    zlo = sc[0:6]
    zhi = sc[6:12]
    hlo = sc[12:18]
    hhi = sc[18:24]
    for a in range(3):
        if a == 0:
            d_lo = lf * math.cos(cap_e)
            d_hi = lf
        elif a == 1:
            d_lo = 0.0
            d_hi = 0.0
        else:
            d_lo = -lr
            d_hi = -lr * math.cos(cap_e)
        for side in range(2):
            k = 2 * a + side
            if side == 0:
                l_lo = lat_in
                l_hi = hw
            else:
                l_lo = -hw
                l_hi = -lat_in
            lo, hi, ok = _region(
                z, x0, y0, inv_res, x, y, fx, fy, lx, ly, d_lo - along - R, d_hi + along + R, l_lo, l_hi
            )
            if not ok:
                out[i, _B_STATE] = -1.0
                return True
            # the disc rests at least as high as on its middle sample, which stays in a small box
            lo_m, _, ok = _region(
                z, x0, y0, inv_res, x, y, fx, fy, lx, ly, d_lo - along + s_mid, d_hi + along + s_mid, l_lo, l_hi
            )
            if not ok:
                lo_m = lo
            hlo[k] = lo - eps
            hhi[k] = hi + eps
            zlo[k] = max(lo + rise_max, lo_m + rise_mid) - eps
            zhi[k] = hi + R + eps
    # 2) axle heights, link elevations (atan2 of the height step over a spacing in [L cos(cap), L])
    zf_lo = 0.5 * (zlo[0] + zlo[1])
    zf_hi = 0.5 * (zhi[0] + zhi[1])
    zm_lo = 0.5 * (zlo[2] + zlo[3])
    zm_hi = 0.5 * (zhi[2] + zhi[3])
    zr_lo = 0.5 * (zlo[4] + zlo[5])
    zr_hi = 0.5 * (zhi[4] + zhi[5])
    ce = math.cos(cap_e)
    dz = zf_lo - zm_hi
    ef_lo = math.atan(dz / (lf if dz >= 0 else lf * ce))
    dz = zf_hi - zm_lo
    ef_hi = math.atan(dz / (lf * ce if dz >= 0 else lf))
    dz = zm_lo - zr_hi
    er_lo = math.atan(dz / (lr if dz >= 0 else lr * ce))
    dz = zm_hi - zr_lo
    er_hi = math.atan(dz / (lr * ce if dz >= 0 else lr))
    if max(_abs_max(ef_lo, ef_hi), _abs_max(er_lo, er_hi)) > cap_e:
        return False
    # pitches (REP 103 sign) of the front axle, middle axle (body) and rear axle
    p_lo = sc[24:27]
    p_hi = sc[27:30]
    p_lo[0] = -ef_hi
    p_hi[0] = -ef_lo
    p_lo[1] = -0.5 * (ef_hi + er_hi)
    p_hi[1] = -0.5 * (ef_lo + er_lo)
    p_lo[2] = -er_hi
    p_hi[2] = -er_lo
    # 3) rolls: tan(r) = cos(p_new) (dz / track + tan(p_new) sin(p_old) sin(r_old)) / cos(r_old)
    r_lo = sc[30:33]
    r_hi = sc[33:36]
    cr_cap = math.cos(cap_r)
    for a in range(3):
        pabs = _abs_max(p_lo[a], p_hi[a])
        corr = math.tan(pabs) * math.sin(pabs) * math.sin(cap_r)
        n_lo = (zlo[2 * a] - zhi[2 * a + 1]) / (2 * hw) - corr
        n_hi = (zhi[2 * a] - zlo[2 * a + 1]) / (2 * hw) + corr
        c_lo, c_hi = _ival_cos(p_lo[a], p_hi[a])
        t_lo, t_hi = _imul(n_lo, n_hi, c_lo, 1.0 / cr_cap)
        r_lo[a] = math.atan(t_lo) - eps
        r_hi[a] = math.atan(t_hi) + eps
        if _abs_max(r_lo[a], r_hi[a]) > cap_r:
            return False
    # 4) joints and tilt
    rj0_lo = r_lo[0] - r_hi[1]
    rj0_hi = r_hi[0] - r_lo[1]
    rj1_lo = r_lo[2] - r_hi[1]
    rj1_hi = r_hi[2] - r_lo[1]
    pj_lo = er_lo - ef_hi
    pj_hi = er_hi - ef_lo
    pm_abs_max = _abs_max(p_lo[1], p_hi[1])
    rm_abs_max = _abs_max(r_lo[1], r_hi[1])
    t_hi = math.acos(min(1.0, math.cos(pm_abs_max) * math.cos(rm_abs_max))) + eps
    t_lo = math.acos(min(1.0, math.cos(_abs_min(p_lo[1], p_hi[1])) * math.cos(_abs_min(r_lo[1], r_hi[1])))) - eps
    out[i, _B_STATE] = 1.0
    out[i, _B_ZLO] = zm_lo
    out[i, _B_ZHI] = zm_hi
    out[i, _B_RLO] = r_lo[1]
    out[i, _B_RHI] = r_hi[1]
    out[i, _B_PLO] = p_lo[1]
    out[i, _B_PHI] = p_hi[1]
    out[i, _B_RJ0LO] = rj0_lo
    out[i, _B_RJ0HI] = rj0_hi
    out[i, _B_RJ1LO] = rj1_lo
    out[i, _B_RJ1HI] = rj1_hi
    out[i, _B_PJLO] = pj_lo
    out[i, _B_PJHI] = pj_hi
    out[i, _B_TLO] = max(t_lo, 0.0)
    out[i, _B_THI] = t_hi

    # 5) tip-over margin: the support hull holds the rectangle inside the four corner contacts'
    #    boxes; over a hull edge the margin is atan2(horizontal distance of the mass centre
    #    inside, its distance from the edge's line), the latter at most its distance from the
    #    nearer endpoint, so at most the second-largest mass-centre-to-contact distance
    e_abs = sc[36:39]
    e_abs[0] = _abs_max(ef_lo, ef_hi)
    e_abs[1] = 0.0
    e_abs[2] = _abs_max(er_lo, er_hi)
    c_lo_ = sc[39:45]  # contact boxes, heading frame
    c_hi_ = sc[45:51]
    l_lo_ = sc[51:57]
    l_hi_ = sc[57:63]
    for a in range(3):
        pa = max(_abs_max(p_lo[a], p_hi[a]), 0.0)
        ra = _abs_max(r_lo[a], r_hi[a])
        al = hw * math.sin(pa) * math.sin(ra)
        if a == 0:
            d_lo = lf * math.cos(e_abs[0])
            d_hi = lf
        elif a == 1:
            d_lo = 0.0
            d_hi = 0.0
        else:
            d_lo = -lr
            d_hi = -lr * math.cos(e_abs[2])
        for side in range(2):
            k = 2 * a + side
            c_lo_[k] = d_lo - al - R
            c_hi_[k] = d_hi + al + R
            if side == 0:
                l_lo_[k] = hw * math.cos(ra)
                l_hi_[k] = hw
            else:
                l_lo_[k] = -hw
                l_hi_[k] = -hw * math.cos(ra)
    x_front = min(c_lo_[0], c_lo_[1])
    x_rear = max(c_hi_[4], c_hi_[5])
    y_left = min(l_lo_[0], l_lo_[4])
    y_right = max(l_hi_[1], l_hi_[5])
    # mass centre, heading frame: a x_b + b y_b + h z_b with the body's p, r intervals
    ma = g[_G_MO]
    mb = g[_G_ML]
    mh = g[_G_MH]
    pl_, ph_ = p_lo[1], p_hi[1]
    rl_, rh_ = r_lo[1], r_hi[1]
    cp_lo, cp_hi = _ival_cos(pl_, ph_)
    cr_lo, cr_hi = _ival_cos(rl_, rh_)
    sp_lo, sp_hi = math.sin(pl_), math.sin(ph_)
    sr_lo, sr_hi = math.sin(rl_), math.sin(rh_)
    # long = a cos p + sin p (b sin r + h cos r)
    u_lo, u_hi = _imul(mb, mb, sr_lo, sr_hi)
    v_lo, v_hi = _imul(mh, mh, cr_lo, cr_hi)
    w_lo, w_hi = _imul(sp_lo, sp_hi, u_lo + v_lo, u_hi + v_hi)
    a_lo, a_hi = _imul(ma, ma, cp_lo, cp_hi)
    g_lo = a_lo + w_lo
    g_hi = a_hi + w_hi
    # lat = b cos r - h sin r
    u_lo, u_hi = _imul(mb, mb, cr_lo, cr_hi)
    v_lo, v_hi = _imul(mh, mh, sr_lo, sr_hi)
    gl_lo = u_lo - v_hi
    gl_hi = u_hi - v_lo
    # z = zm - a sin p + cos p (b sin r + h cos r)
    u_lo, u_hi = _imul(mb, mb, sr_lo, sr_hi)
    v_lo, v_hi = _imul(mh, mh, cr_lo, cr_hi)
    w_lo, w_hi = _imul(cp_lo, cp_hi, u_lo + v_lo, u_hi + v_hi)
    a_lo, a_hi = _imul(ma, ma, sp_lo, sp_hi)
    gz_lo = zm_lo - a_hi + w_lo
    gz_hi = zm_hi - a_lo + w_hi
    d_in = min(x_front - g_hi, g_lo - x_rear, y_left - gl_hi, gl_lo - y_right)
    margin = np.nan
    if d_in > 0.0:
        first = 0.0
        second = 0.0
        for k in range(6):
            dl = max(abs(c_hi_[k] - g_lo), abs(g_hi - c_lo_[k]))
            dt = max(abs(l_hi_[k] - gl_lo), abs(gl_hi - l_lo_[k]))
            dv = max(abs(hhi[k] - gz_lo), abs(gz_hi - hlo[k]))
            dist = math.sqrt(dl * dl + dt * dt + dv * dv)
            if dist > first:
                second = first
                first = dist
            elif dist > second:
                second = dist
        margin = math.atan2(d_in, second) - eps
    out[i, _B_MARGIN] = margin

    # 6) body clearance: the lowest underside point over the highest terrain any footprint covers
    bc = g[_G_BC]
    hbl = 0.5 * g[_G_BL]
    hbw = 0.5 * g[_G_BW]
    cpl_lo = 1.0
    clear = np.inf
    rm_abs = _abs_max(r_lo[1], r_hi[1])
    for link in range(2):
        e_lo_ = ef_lo if link == 0 else er_lo
        e_hi_ = ef_hi if link == 0 else er_hi
        length = lf if link == 0 else lr
        sign = 1.0 if link == 0 else -1.0
        eab = _abs_max(e_lo_, e_hi_)
        sl_, sh_ = math.sin(e_lo_), math.sin(e_hi_)
        cpl_lo = math.cos(eab)
        # horizontal box of every footprint (centre, then half-extents), heading frame
        mid_lo = 0.5 * length * math.cos(eab)
        mid_hi = 0.5 * length
        ext_f = hbl + hbw * math.sin(eab) * math.sin(rm_abs) + abs(bc) * math.sin(eab)
        ext_l = hbw + abs(bc) * math.sin(rm_abs)
        if link == 0:
            f_lo = mid_lo - ext_f
            f_hi = mid_hi + ext_f
        else:
            f_lo = -mid_hi - ext_f
            f_hi = -mid_lo + ext_f
        lo, hi, ok = _region(z, x0, y0, inv_res, x, y, fx, fy, lx, ly, f_lo, f_hi, -ext_l, ext_l)
        if not ok:
            clear = np.nan
            break
        # underside height: zm + sign L/2 sin e + s sin e + t cos p sin r + c cos p cos r
        s_lo = sign * 0.5 * length * (sl_ if sign > 0 else sh_)
        low = (
            zm_lo
            + s_lo
            - hbl * max(abs(sl_), abs(sh_))
            - hbw * math.sin(rm_abs)
            + (bc * cpl_lo * math.cos(rm_abs) if bc >= 0 else bc)
        )
        c = low - hi - eps
        if c < clear:
            clear = c
    out[i, _B_CLEAR] = clear
    return True


@nb.njit(cache=True, parallel=True)
def _bounds_kernel(z, x0, y0, inv_res, g, rise_max, s_mid, rise_mid, xs, ys, ths, caps_e, caps_r, out):
    n = xs.shape[0]
    nchunk = min(n, 256)
    for ch in nb.prange(nchunk):
        sc = np.empty(64)
        for i in range(ch * n // nchunk, (ch + 1) * n // nchunk):
            out[i, _B_STATE] = 0.0
            for c in range(1, _B_COLS):
                out[i, c] = np.nan
            for level in range(caps_e.shape[0]):
                if _bounds_one(
                    z,
                    x0,
                    y0,
                    inv_res,
                    g,
                    rise_max,
                    s_mid,
                    rise_mid,
                    xs[i],
                    ys[i],
                    ths[i],
                    caps_e[level],
                    caps_r[level],
                    out,
                    i,
                    sc,
                ):
                    break


def _bounds_flat(robot: Robot, terrain: Terrain, xs, ys, ts, params: PlacementParams):
    """Bounds table (n, _B_COLS) and the certain-valid / certain-invalid masks for flat arrays."""
    n = xs.shape[0]
    z, x0, y0, inv_res = _kernel_terrain(terrain)
    g = _geometry(robot)
    soff, srise = _samples(robot, terrain, params)
    mid = soff.shape[0] // 2
    # cap levels: moderate angles first (tight boxes), then what any valid configuration may reach
    e_full = min(robot.tilt_limit + robot.pitch_joint_limit / 2, 1.4)
    r_full = min(robot.tilt_limit + robot.roll_joint_limit, 1.4)
    caps_e = np.array([min(0.3, e_full), e_full])
    caps_r = np.array([min(0.3, r_full), r_full])
    out = _output((n, _B_COLS))
    if n:
        _bounds_kernel(
            z,
            x0,
            y0,
            inv_res,
            g,
            float(srise.max()),
            float(soff[mid]),
            float(srise[mid]),
            xs,
            ys,
            ts,
            caps_e,
            caps_r,
            out,
        )
    ok = out[:, _B_STATE] == 1.0
    eps = 1e-9
    with np.errstate(invalid="ignore"):
        rj_max = np.maximum.reduce([np.abs(out[:, c]) for c in (_B_RJ0LO, _B_RJ0HI, _B_RJ1LO, _B_RJ1HI)])
        rj_min = np.maximum(
            _abs_min_np(out[:, _B_RJ0LO], out[:, _B_RJ0HI]), _abs_min_np(out[:, _B_RJ1LO], out[:, _B_RJ1HI])
        )
        pj_max = np.maximum(np.abs(out[:, _B_PJLO]), np.abs(out[:, _B_PJHI]))
        pj_min = _abs_min_np(out[:, _B_PJLO], out[:, _B_PJHI])
        certain_invalid = ok & (
            (rj_min > robot.roll_joint_limit + eps)
            | (pj_min > robot.pitch_joint_limit + eps)
            | (out[:, _B_TLO] > robot.tilt_limit + eps)
        )
        certain_valid = (
            ok
            & (rj_max < robot.roll_joint_limit - eps)
            & (pj_max < robot.pitch_joint_limit - eps)
            & (out[:, _B_THI] < robot.tilt_limit - eps)
            & (out[:, _B_MARGIN] > robot.min_tipover_margin + eps)
            & (out[:, _B_CLEAR] > eps)
        )
    return out, certain_valid, certain_invalid


def _abs_min_np(lo: NDArray, hi: NDArray) -> NDArray:
    return np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))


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
