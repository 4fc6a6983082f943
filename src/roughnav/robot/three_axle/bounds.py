"""Conservative bounds on the placement of the three-axle chassis (paper §4, JPL's ACE).

The bounding argument of :func:`~roughnav.robot.three_axle.placement.placement_bounds`:
the terrain's lowest and highest heights under every footprint a wheel could
take bound the wheel heights, and interval arithmetic through the
placement's own update formulas bounds the rolls, pitches, joint angles,
tilt, tip-over margin and clearance. :func:`_bounds_kernel` writes one row
of the table (columns ``_B_*``) per configuration; :func:`_bounds_flat`
turns the table into certain-valid / certain-invalid verdicts.
:class:`Bounds` is the public view of the table.

References
----------
Paper §4 (validity constraints); P. Otten et al., "Approximate Clearance
Evaluation" (JPL, Mars 2020 AutoNav).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba as nb
import numpy as np
from numpy.typing import NDArray

from roughnav.robot.three_axle.kernels import (
    _G_BC,
    _G_BL,
    _G_BW,
    _G_IRES,
    _G_MH,
    _G_ML,
    _G_MO,
    _G_R,
    _G_RISE_MAX,
    _G_RISE_MID,
    _G_S_MID,
    _G_X0,
    _G_Y0,
    _heading_frame,
    _kernel_terrain,
    _output,
    _settings,
)
from roughnav.terrain.grid import Terrain

if TYPE_CHECKING:
    from roughnav.robot.three_axle.placement import PlacementParams
    from roughnav.robot.three_axle.robot import Robot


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

    def __repr__(self) -> str:
        ok, bad = np.asarray(self.certain_valid), np.asarray(self.certain_invalid)
        return (
            f"Bounds(shape {ok.shape}, {int(np.count_nonzero(ok))} certainly valid, "
            f"{int(np.count_nonzero(bad))} certainly invalid, {int(ok.size - np.count_nonzero(ok | bad))} undecided)"
        )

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


@nb.njit(cache=True, inline="always")
def _axle_reach(a, lf, lr, e_front, e_rear):
    """Range [m] of the forward offset of axle ``a`` (front, middle, rear) for link elevations up to ``e_*``."""
    if a == 0:
        return lf * math.cos(e_front), lf
    if a == 1:
        return 0.0, 0.0
    return -lr, -lr * math.cos(e_rear)


@nb.njit(cache=True)
def _bounds_one(z, g, x, y, th, cap_e, cap_r, out, i, sc):
    """Bounds for one configuration assuming link pitches within cap_e and rolls within cap_r.

    Writes ``out[i]`` and returns True when the bounds stay within the caps
    (so that the argument holds: every iterate of :func:`place` then samples
    the terrain inside the boxes used here), False otherwise.
    """
    eps = 1e-9
    x0, y0, inv_res = g[_G_X0], g[_G_Y0], g[_G_IRES]
    rise_max, s_mid, rise_mid = g[_G_RISE_MAX], g[_G_S_MID], g[_G_RISE_MID]
    R = g[_G_R]
    hw, lf, lr, fx, fy, lx, ly = _heading_frame(g, th)
    along = hw * math.sin(cap_e) * math.sin(cap_r)
    lat_in = hw * math.cos(cap_r)
    # 1) wheel-centre height ranges over every footprint the iteration could use
    zlo = sc[0:6]
    zhi = sc[6:12]
    hlo = sc[12:18]
    hhi = sc[18:24]
    for a in range(3):
        d_lo, d_hi = _axle_reach(a, lf, lr, cap_e, cap_e)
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
        c_lo, _ = _ival_cos(p_lo[a], p_hi[a])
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
        d_lo, d_hi = _axle_reach(a, lf, lr, e_abs[0], e_abs[2])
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
def _bounds_kernel(z, g, xs, ys, ths, caps_e, caps_r, out):
    """Rows of the bounds table for ``(xs[i], ys[i], ths[i])``, settings ``g`` (``_G_*``), caps tried in order."""
    n = xs.shape[0]
    nchunk = min(n, 256)
    for ch in nb.prange(nchunk):
        sc = np.empty(64)
        for i in range(ch * n // nchunk, (ch + 1) * n // nchunk):
            out[i, _B_STATE] = 0.0
            for c in range(1, _B_COLS):
                out[i, c] = np.nan
            for level in range(caps_e.shape[0]):
                if _bounds_one(z, g, xs[i], ys[i], ths[i], caps_e[level], caps_r[level], out, i, sc):
                    break


def _bounds_flat(robot: Robot, terrain: Terrain, xs, ys, ts, params: PlacementParams):
    """Bounds table (n, _B_COLS) and the certain-valid / certain-invalid masks for flat arrays."""
    n = xs.shape[0]
    z = _kernel_terrain(terrain)[0]
    g = _settings(robot, terrain, params, full=False)[0]
    # cap levels: moderate angles first (tight boxes), then what any valid configuration may reach
    e_full = min(robot.tilt_limit + robot.pitch_joint_limit / 2, 1.4)
    r_full = min(robot.tilt_limit + robot.roll_joint_limit, 1.4)
    caps_e = np.array([min(0.3, e_full), e_full])
    caps_r = np.array([min(0.3, r_full), r_full])
    out = _output((n, _B_COLS))
    if n:
        _bounds_kernel(z, g, xs, ys, ts, caps_e, caps_r, out)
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
