"""The compiled placement of the three-axle chassis: wheels, axles, links, stability, body clearance.

:func:`_place_kernel` places a flat batch of configurations in parallel;
:func:`_place_one` is one configuration, following the numbered steps of the
model in :mod:`roughnav.robot.three_axle.placement` (wheel discs on the
terrain, axle heights and rolls, link pitches, the fixed-point iteration on
the horizontal positions, then the joint limits, the tilt, the force-angle
tip-over margin and the clearance under the two body footprints). The
robot's numbers reach the kernels as one packed float64 vector
(:func:`_geometry`, indices ``_G_*``).

References
----------
Paper §2.1 (geometric model of the articulated robot) and §4 (validity
constraints); its ref. [9] (LAAS placement of LAMA); E. Papadopoulos and
D. Rey, ICRA 1996 (force-angle margin).
"""

from __future__ import annotations

import functools
import math
import mmap
from typing import TYPE_CHECKING

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.terrain.grid import Terrain

if TYPE_CHECKING:
    from roughnav.robot.three_axle.placement import PlacementParams
    from roughnav.robot.three_axle.robot import Robot


# --------------------------------------------------------------------------- settings vector
# The scalar settings of the kernels, in one float64 vector: the robot's numbers first ...
_G_R, _G_HW, _G_LF, _G_LR, _G_BL, _G_BW, _G_BC, _G_MH, _G_MO, _G_ML = range(10)
_G_RJ, _G_PJ, _G_TL, _G_MM = range(10, 14)
# ... then the terrain frame (origin [m], 1/resolution [1/m]), the iteration knobs (most wheel
# evaluations, angle tolerance [rad]), the output mode (1: full placement, 0: verdicts only) and
# the wheel samples the bounds read (largest rise, middle offset and its rise [m]).
_G_X0, _G_Y0, _G_IRES, _G_ITER, _G_TOL, _G_FULL, _G_RISE_MAX, _G_S_MID, _G_RISE_MID = range(14, 23)


def _geometry(robot: Robot) -> list[float]:
    """The robot's numbers, in ``_G_*`` order (the first 14 entries of the settings vector)."""
    return [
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
        robot.roll_joint_limit,
        robot.pitch_joint_limit,
        robot.tilt_limit,
        robot.min_tipover_margin,
    ]


def _settings(
    robot: Robot, terrain: Terrain, params: PlacementParams, *, full: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The settings vector of the kernels (``_G_*``), with the wheel sample offsets and rises [m]."""
    soff, srise, rise_max, s_mid, rise_mid = _wheel_samples(
        float(robot.wheel_radius), float(params.wheel_spacing), float(terrain.resolution)
    )
    g = _geometry(robot)
    g += [
        float(terrain.origin[0]),
        float(terrain.origin[1]),
        1.0 / terrain.resolution,
        int(params.max_iterations),
        float(params.tolerance),
        1.0 if full else 0.0,
        rise_max,
        s_mid,
        rise_mid,
    ]
    return np.array(g, dtype=np.float64), soff, srise


@functools.lru_cache(maxsize=32)
def _wheel_samples(r: float, spacing: float, resolution: float):
    """Sample offsets [m] along a wheel footprint of radius ``r`` [m], the disc's rise [m] above each,
    the largest rise, the middle offset and its rise (kept: the planner places the same robot on the
    same grid again and again; the arrays are never written)."""
    n = max(int(math.ceil(2 * r / (spacing * resolution) - 1e-9)) + 1, 3)
    s = np.linspace(-r, r, n)
    rise = np.sqrt(np.maximum(r * r - s * s, 0.0))
    mid = n // 2
    return s, rise, float(rise.max()), float(s[mid]), float(rise[mid])


# --------------------------------------------------------------------------- kernels
# Floating-point licences of the placement kernels: fused multiply-adds, reassociation,
# reciprocals and signed zeros (faster; outputs move by rounding only). Not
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
    order[0] = 1
    order[1] = 0
    n = 2
    if _cross(hull, 0, 4, 2) < 0.0:
        order[n] = 2
        n += 1
    order[n] = 4
    order[n + 1] = 5
    n += 2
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
            status |= int(inside & (hv != hv))
            best = d if (inside & (d < best)) else best
            t += dt
            s += ds
    return best, status


@nb.njit(cache=True, inline="always")
def _heading_frame(g, th):
    """Half track, link lengths [m] of ``g`` and the heading frame at ``th`` (forward fx, fy; left lx, ly)."""
    fx = math.cos(th)
    fy = math.sin(th)
    return g[_G_HW], g[_G_LF], g[_G_LR], fx, fy, -fy, fx


@nb.njit(cache=True, fastmath=_FASTMATH)
def _place_one(z, g, soff, srise, x, y, th, early, geo, scal, hull, order, j, row):
    """Place one configuration; write the geometry at index ``j`` and the scalars at index ``row``.

    ``geo`` holds the geometry outputs (contacts, wheel centres, axle heights, axle rolls,
    link pitches, body, joints, origin, axes, mass centre); ``body[j] = (z, roll, pitch)``,
    ``joints[j] = (roll_front, roll_rear, pitch)``, ``scal[row] = (tilt, margin, clearance,
    reason)``. With ``early`` a failed configuration stops at its first failed constraint.
    """
    x0 = g[_G_X0]
    y0 = g[_G_Y0]
    inv_res = g[_G_IRES]
    max_iter = int(g[_G_ITER])
    tol = g[_G_TOL]
    contacts, centres, axle_z, axle_roll, link_pitch, body, joints, origin, axes, com = geo
    hw, lf, lr, fx, fy, lx, ly = _heading_frame(g, th)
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
            origin[j, c] = np.nan
            com[j, c] = np.nan
            for d in range(3):
                axes[j, c, d] = np.nan
        link_pitch[j, 0] = np.nan
        link_pitch[j, 1] = np.nan
        scal[row, 0] = np.nan
        scal[row, 1] = np.nan
        scal[row, 2] = np.nan
        scal[row, 3] = reason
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
    com[j, 0] += x
    com[j, 1] += y
    com[j, 2] += zm
    origin[j, 0] = x
    origin[j, 1] = y
    origin[j, 2] = zm
    tilt = math.acos(min(1.0, max(-1.0, cp * cr)))

    # 5) joint limits and tilt; with ``early`` a failed configuration skips the rest
    if abs(r0 - r1) > g[_G_RJ] or abs(r2 - r1) > g[_G_RJ]:
        reason |= 4
    if abs(er - ef) > g[_G_PJ]:
        reason |= 8
    if tilt > g[_G_TL]:
        reason |= 16
    if early and reason != 0:
        scal[row, 0] = tilt
        scal[row, 1] = np.nan
        scal[row, 2] = np.nan
        scal[row, 3] = reason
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
        scal[row, 0] = tilt
        scal[row, 1] = margin
        scal[row, 2] = np.nan
        scal[row, 3] = reason | 32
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
    scal[row, 0] = tilt
    scal[row, 1] = margin
    scal[row, 2] = clear if clear != np.inf else np.nan
    scal[row, 3] = reason


@nb.njit(cache=True, fastmath=_FASTMATH, parallel=True)
def _place_kernel(
    z,
    g,
    soff,
    srise,
    xs,
    ys,
    ths,
    contacts,
    centres,
    axle_z,
    axle_roll,
    link_pitch,
    body,
    joints,
    origin,
    axes,
    com,
    scal,
    reason_out,
):
    """Place ``(xs[i], ys[i], ths[i])`` on the grid ``z`` with the settings ``g`` (``_G_*``).

    Full mode (``g[_G_FULL] == 1``) writes every output at row i; verdict mode
    keeps only ``scal`` and ``reason_out``, places the geometry in per-thread
    scratch rows and stops a configuration at its first failed constraint.
    """
    full = g[_G_FULL] != 0.0
    n = xs.shape[0]
    nchunk = min(n, 256)
    for c in nb.prange(nchunk):
        start = c * n // nchunk
        stop = (c + 1) * n // nchunk
        hull = np.empty((6, 3))
        order = np.empty(6, dtype=np.int64)
        if full:
            geo = (contacts, centres, axle_z, axle_roll, link_pitch, body, joints, origin, axes, com)
        else:
            geo = (
                np.empty((1, 6, 3)),
                np.empty((1, 6, 3)),
                np.empty((1, 3)),
                np.empty((1, 3)),
                np.empty((1, 2)),
                np.empty((1, 3)),
                np.empty((1, 3)),
                np.empty((1, 3)),
                np.empty((1, 3, 3)),
                np.empty((1, 3)),
            )
        for i in range(start, stop):
            _place_one(z, g, soff, srise, xs[i], ys[i], ths[i], not full, geo, scal, hull, order, i if full else 0, i)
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
    when the kernels first write the outputs, which costs several times the
    system time of ordinary pages at 10^6 configurations (a large share of
    the whole placement). An anonymous ``mmap`` gets ordinary pages; the
    array keeps it alive.
    """
    dt = np.dtype(dtype)
    nbytes = math.prod(shape) * dt.itemsize
    if nbytes < _PLAIN_PAGES_FROM:
        return np.empty(shape, dtype=dt)
    return np.frombuffer(mmap.mmap(-1, nbytes), dtype=dt).reshape(shape)
