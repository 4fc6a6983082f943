"""Compiled step loop of the execution simulation (see :mod:`roughnav.sim.simulate`).

One call runs one execution: true motion with odometry error, dead
reckoning and landmark range/bearing fixes fused by an EKF on (x, y, θ),
and a pure-pursuit tracker on the estimated pose. All random numbers are
drawn beforehand by the caller (one standard normal array per run), so the
kernel is a deterministic function of its inputs.

The sight test of a fix (:func:`_sees`) is the planner's
(:meth:`~roughnav.sensing.sensor.SensorModel.sight`, which the realized
uncertainty uses) on the chassis standing on the cell's fitted plane: the
head at the mount offsets on body axes built from the plane normal and the
heading, range within ``[d_min, d_max]``, pan/tilt within the head limits,
and the line of sight sampled exactly as
:func:`~roughnav.sensing.los.line_of_sight` does (same compiled segment test,
half-cell spacing, the last ``margin`` metres untested).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from roughnav._kernels.angles import wrap
from roughnav._kernels.grid import cell_of
from roughnav.sensing.los import _segment_clear

__all__: list[str] = []

# parameter vector layout (filled by roughnav.sim.scenario._param_vector)
(
    P_STEP,
    P_TURN_STEP,
    P_LOOKAHEAD,
    P_KAPPA_MAX,
    P_SPOT_ANGLE,
    P_SIG_BIAS,
    P_SIG_WHITE,
    P_SIG_HEAD,
    P_SIG_TURN,
    P_FILTER_LC,
    P_RANGE_A,
    P_RANGE_B,
    P_BEARING,
    P_FIX_SPACING,
    P_HS,
    P_DMIN,
    P_DMAX,
    P_PAN_MIN,
    P_PAN_MAX,
    P_TILT_MIN,
    P_TILT_MAX,
    P_GAMMA_CAP,
    P_END_TOL,
    P_X0,
    P_Y0,
    P_RES,
    P_MOUNT_X,
    P_MOUNT_Y,
    P_MARGIN,
    P_LOS_STEP,
) = range(30)
N_PARAMS = 30

# outcome codes of a run (mirrored by roughnav.sim.results.Outcome)
DONE, TIMEOUT, OFF_MAP = 0, 1, 2


@njit(cache=True, inline="always")
def _cell(x, y, x0, y0, res, h, w):  # pragma: no cover - compiled
    i, j = cell_of(x, y, x0, y0, res)
    if i < 0 or j < 0 or i >= h or j >= w:
        return -1, -1
    return i, j


@njit(cache=True, inline="always")
def _gamma_at(gamma, x, y, x0, y0, res, cap):  # pragma: no cover - compiled
    h, w = gamma.shape
    i, j = _cell(x, y, x0, y0, res, h, w)
    if i < 0:
        return cap
    g = gamma[i, j]
    if not (g < cap):  # inf, NaN or above the cap
        return cap
    return g


@njit(cache=True)
def _ekf_update(xe, P, zr, zb, lx, ly, sr, sb):  # pragma: no cover - compiled
    """Range/bearing update of (x, y, θ) on landmark (lx, ly); Joseph form."""
    dx = lx - xe[0]
    dy = ly - xe[1]
    q = dx * dx + dy * dy
    r = math.sqrt(q)
    if r < 1e-6:
        return
    H = np.zeros((2, 3))
    H[0, 0] = -dx / r
    H[0, 1] = -dy / r
    H[1, 0] = dy / q
    H[1, 1] = -dx / q
    H[1, 2] = -1.0
    nu0 = zr - r
    nu1 = wrap(zb - (math.atan2(dy, dx) - xe[2]))
    S = H @ P @ H.T
    S[0, 0] += sr * sr
    S[1, 1] += sb * sb
    det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    if det <= 0.0:
        return
    Si = np.empty((2, 2))
    Si[0, 0] = S[1, 1] / det
    Si[1, 1] = S[0, 0] / det
    Si[0, 1] = -S[0, 1] / det
    Si[1, 0] = -S[1, 0] / det
    K = P @ H.T @ Si
    xe[0] += K[0, 0] * nu0 + K[0, 1] * nu1
    xe[1] += K[1, 0] * nu0 + K[1, 1] * nu1
    xe[2] = wrap(xe[2] + K[2, 0] * nu0 + K[2, 1] * nu1)
    A = np.eye(3) - K @ H
    R = np.zeros((2, 2))
    R[0, 0] = sr * sr
    R[1, 1] = sb * sb
    Pn = A @ P @ A.T + K @ R @ K.T
    for a in range(3):
        for b in range(3):
            P[a, b] = 0.5 * (Pn[a, b] + Pn[b, a])


@njit(cache=True)
def _sees(z_elev, normal, plane_h, lm, xt, prm):  # pragma: no cover - compiled
    """Whether the sensor of the chassis at pose ``xt`` on its cell's fitted plane sees landmark ``lm``.

    The chassis' reference point stands on the plane, the body's up axis is
    the plane normal and its forward axis the heading projected on the
    plane; the head is ``mount_x`` forward, ``mount_y`` left and ``h_s``
    (reference height + mount height) up of the ground point. Seen: range in
    ``[d_min, d_max]``, pan and tilt within the head limits, line of sight
    clear (as :meth:`~roughnav.sensing.sensor.SensorModel.sight`).
    """
    h, w = plane_h.shape
    x0 = prm[P_X0]
    y0 = prm[P_Y0]
    res = prm[P_RES]
    ci, cj = _cell(xt[0], xt[1], x0, y0, res, h, w)
    if ci < 0:
        return False
    nx = normal[ci, cj, 0]
    ny = normal[ci, cj, 1]
    nz = normal[ci, cj, 2]
    zg = plane_h[ci, cj] - (nx * (xt[0] - (x0 + cj * res)) + ny * (xt[1] - (y0 + ci * res))) / nz
    # body axes: up = plane normal, forward = heading projected on the plane, left = up x forward
    hx = math.cos(xt[2])
    hy = math.sin(xt[2])
    hn = hx * nx + hy * ny
    fx = hx - hn * nx
    fy = hy - hn * ny
    fz = -hn * nz
    fl = math.sqrt(fx * fx + fy * fy + fz * fz)
    fx /= fl
    fy /= fl
    fz /= fl
    lx_ = ny * fz - nz * fy
    ly_ = nz * fx - nx * fz
    lz_ = nx * fy - ny * fx
    mx = prm[P_MOUNT_X]
    my = prm[P_MOUNT_Y]
    hs = prm[P_HS]
    sx = xt[0] + mx * fx + my * lx_ + hs * nx
    sy = xt[1] + mx * fy + my * ly_ + hs * ny
    sz = zg + mx * fz + my * lz_ + hs * nz
    vx = lm[0] - sx
    vy = lm[1] - sy
    vz = lm[2] - sz
    f_ = vx * fx + vy * fy + vz * fz
    l_ = vx * lx_ + vy * ly_ + vz * lz_
    u_ = vx * nx + vy * ny + vz * nz
    d3 = math.sqrt(f_ * f_ + l_ * l_ + u_ * u_)
    if not (prm[P_DMIN] <= d3 <= prm[P_DMAX]):  # NaN fails too
        return False
    pan = math.atan2(l_, f_)
    tilt = math.atan2(u_, math.sqrt(f_ * f_ + l_ * l_))
    if pan < prm[P_PAN_MIN] or pan > prm[P_PAN_MAX] or tilt < prm[P_TILT_MIN] or tilt > prm[P_TILT_MAX]:
        return False
    return _segment_clear(z_elev, x0, y0, res, sx, sy, sz, lm[0], lm[1], lm[2], prm[P_MARGIN], prm[P_LOS_STEP])


@njit(cache=True)
def _nees(xt, xe, P):  # pragma: no cover - compiled
    e = np.empty(3)
    e[0] = xt[0] - xe[0]
    e[1] = xt[1] - xe[1]
    e[2] = wrap(xt[2] - xe[2])
    return float(e @ np.linalg.solve(P, e))


@njit(cache=True)
def run_kernel(
    gamma,
    z_elev,
    normal,
    plane_h,
    lms,
    px,
    py,
    pth,
    pmask,
    leg_kind,
    leg_start,
    leg_end,
    q_true0,
    q_est0,
    P0,
    bias,
    noise,
    prm,
    out_true,
    out_est,
    out_idx,
    out_dist,
    out_fix,
    out_nees,
    out_pvar,
):  # pragma: no cover - compiled
    """Run one execution; returns (steps recorded, outcome code).

    gamma (H, W) cost map (inf allowed); z_elev (H, W) the elevation (line
    of sight); normal (H, W, 3), plane_h (H, W) fitted planes; lms (L, 3)
    landmark positions. Dense plan px, py, pth (N,) with
    pmask (N,) int64 bitmask of the landmarks the robot may fix on there.
    Fixes: one per ``fix_spacing`` metres driven while an allowed landmark
    is in view (a fix that falls due out of view waits for the first
    translation step in view), every allowed landmark in view fused.
    Legs: kind 1 forward, -1 backward, 0 spot turn, over dense indices
    [leg_start, leg_end]. bias (2,): per-run slip and lateral drift ratios.
    noise (S, 3 + 2 L) standard normals (motion: along, lateral, heading;
    then range and bearing per landmark). Outputs of length S (+1 for the start).
    """
    h, w = gamma.shape
    nl = lms.shape[0]
    smax = noise.shape[0]
    x0 = prm[P_X0]  # the grid: centre of cell (0, 0) [m] and cell size [m]
    y0 = prm[P_Y0]
    res = prm[P_RES]
    step = prm[P_STEP]
    cap = prm[P_GAMMA_CAP]
    sb2 = prm[P_SIG_BIAS] ** 2
    sw2 = prm[P_SIG_WHITE] ** 2
    sh2 = prm[P_SIG_HEAD] ** 2
    st2 = prm[P_SIG_TURN] ** 2
    lc = prm[P_FILTER_LC]
    xt = q_true0.copy()
    xe = q_est0.copy()
    P = P0.copy()
    dist = 0.0
    since_fix = prm[P_FIX_SPACING]  # a fix is tried at the very first step
    n = 0
    idx = 0

    out_true[0, :] = xt
    out_est[0, :] = xe
    out_idx[0] = 0
    out_dist[0] = 0.0
    out_fix[0] = 0
    out_nees[0] = _nees(xt, xe, P)
    out_pvar[0] = P[0, 0] + P[1, 1]
    outcome = DONE
    nlegs = leg_kind.shape[0]
    for leg in range(nlegs):
        kind = leg_kind[leg]
        a = leg_start[leg]
        b = leg_end[leg]
        if idx < a:
            idx = a
        while True:
            if n >= smax - 1:
                outcome = TIMEOUT
                break
            # 1) control from the estimated pose
            u = 0.0
            kappa = 0.0
            dth = 0.0
            done = False
            if kind == 0:
                rem = wrap(pth[b] - xe[2])
                if abs(rem) < 1e-9:
                    done = True
                else:
                    dth = min(abs(rem), prm[P_TURN_STEP])
                    if rem < 0.0:
                        dth = -dth
            else:
                # progress: nearest dense point ahead within a window
                best = idx
                bd = (px[idx] - xe[0]) ** 2 + (py[idx] - xe[1]) ** 2
                jmax = min(b, idx + 40)
                for j in range(idx + 1, jmax + 1):
                    d2 = (px[j] - xe[0]) ** 2 + (py[j] - xe[1]) ** 2
                    if d2 <= bd:
                        bd = d2
                        best = j
                idx = best
                ex = px[b] - xe[0]
                ey = py[b] - xe[1]
                dend = math.sqrt(ex * ex + ey * ey)
                # passed the end along the plan's final direction of travel
                hx = math.cos(pth[b]) * kind
                hy = math.sin(pth[b]) * kind
                along = -(ex * hx + ey * hy)
                if dend < prm[P_END_TOL] or (along >= 0.0 and dend < prm[P_LOOKAHEAD]):
                    done = True
                else:
                    la = prm[P_LOOKAHEAD]
                    j = idx
                    while j < b and (px[j] - xe[0]) ** 2 + (py[j] - xe[1]) ** 2 < la * la:
                        j += 1
                    tx = px[j] - xe[0]
                    ty = py[j] - xe[1]
                    L = math.sqrt(tx * tx + ty * ty)
                    heading = xe[2] if kind > 0 else xe[2] + math.pi
                    alpha = wrap(math.atan2(ty, tx) - heading)
                    if abs(alpha) > prm[P_SPOT_ANGLE]:
                        dth = min(abs(alpha), prm[P_TURN_STEP])
                        if alpha < 0.0:
                            dth = -dth
                    else:
                        kf = 2.0 * math.sin(alpha) / max(L, 1e-6)
                        kf = max(-prm[P_KAPPA_MAX], min(prm[P_KAPPA_MAX], kf))
                        ds = min(step, dend)
                        u = ds * kind
                        kappa = kf if kind > 0 else -kf
            if done:
                break
            z = noise[n]
            # 2) true motion: planned control with slip and drift growing with Γ under the true pose
            gt = _gamma_at(gamma, xt[0], xt[1], x0, y0, res, cap)
            ge = _gamma_at(gamma, xe[0], xe[1], x0, y0, res, cap)
            if u != 0.0:
                au = abs(u)
                sq = math.sqrt(au)
                along = u * (1.0 + gt * bias[0]) + gt * prm[P_SIG_WHITE] * sq * z[0]
                lat = au * gt * bias[1] + gt * prm[P_SIG_WHITE] * sq * z[1]
                mt = xt[2] + 0.5 * kappa * u
                xt[0] += along * math.cos(mt) - lat * math.sin(mt)
                xt[1] += along * math.sin(mt) + lat * math.cos(mt)
                xt[2] = wrap(xt[2] + kappa * u + gt * prm[P_SIG_HEAD] * sq * z[2])
                # 3) dead reckoning: the odometry reports the commanded motion
                me = xe[2] + 0.5 * kappa * u
                c = math.cos(me)
                s = math.sin(me)
                xe[0] += u * c
                xe[1] += u * s
                xe[2] = wrap(xe[2] + kappa * u)
                F = np.eye(3)
                F[0, 2] = -u * s
                F[1, 2] = u * c
                va = ge * ge * (sb2 * lc + sw2) * au
                vt = ge * ge * sh2 * au
                Q = np.zeros((3, 3))
                Q[0, 0] = va
                Q[1, 1] = va  # isotropic in the plane: rotation-invariant
                Q[2, 2] = vt
                P = F @ P @ F.T + Q
                dist += au
                since_fix += au
            else:
                adt = abs(dth)
                xt[2] = wrap(xt[2] + dth + prm[P_SIG_TURN] * math.sqrt(adt) * z[2])
                xe[2] = wrap(xe[2] + dth)
                P[2, 2] += st2 * adt
            n += 1
            # 4) landmark fixes from the true pose: one per fix_spacing driven while in view
            fixed = 0
            if u != 0.0 and since_fix >= prm[P_FIX_SPACING] and nl > 0:
                allowed = pmask[idx]
                for m in range(nl):
                    if not (allowed >> m) & 1 or not _sees(z_elev, normal, plane_h, lms[m], xt, prm):
                        continue
                    # range and bearing in the horizontal plane, from the robot's (x, y)
                    dx = lms[m, 0] - xt[0]
                    dy = lms[m, 1] - xt[1]
                    rr = math.sqrt(dx * dx + dy * dy)
                    sr = prm[P_RANGE_A] + prm[P_RANGE_B] * rr
                    sbe = prm[P_BEARING]
                    zr = rr + sr * z[3 + 2 * m]
                    zb = wrap(math.atan2(dy, dx) - xt[2] + sbe * z[4 + 2 * m])
                    _ekf_update(xe, P, zr, zb, lms[m, 0], lms[m, 1], max(sr, 1e-6), max(sbe, 1e-6))
                    fixed |= 1 << m
                if fixed:
                    since_fix = 0.0
            out_true[n, :] = xt
            out_est[n, :] = xe
            out_idx[n] = idx
            out_dist[n] = dist
            out_fix[n] = fixed
            out_nees[n] = _nees(xt, xe, P)
            out_pvar[n] = P[0, 0] + P[1, 1]
            if not (0 <= xt[0] - x0 + 0.5 * res < w * res and 0 <= xt[1] - y0 + 0.5 * res < h * res):
                outcome = OFF_MAP
                break
        if outcome != DONE:
            break
    return n + 1, outcome
