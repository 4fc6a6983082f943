"""The ``"sweep"`` visibility method: one horizon-height sweep outward from the landmark (paper §3.1.2).

One outward sweep from the landmark L computes, for every cell within reach,
the lowest height from which L is seen: the *horizon-height field* F (GDAL's
viewshed calls the same quantity the "visible height"). Cells are processed
ring by ring (Chebyshev rings around the cell nearest to L). The segment
from a cell c to L enters the previous ring at a point Q between two already
processed cells; F(Q) is interpolated linearly between them, the line from L
through (Q, F(Q)) is extended to c, and ``F(c) = max(z(c), that height)``
(Franklin & Ray; Wang et al.'s reference planes; the scheme of GDAL's
``ViewshedGenerate``). A sensor sees L when its height exceeds F interpolated
bilinearly at the sensor's own (x, y) -- which is offset from the cell
centre by ``h_s (n_x, n_y)``. Cost: O(cells in range).

The approximation: the horizon is carried along rays by linear interpolation
between two cells of the previous ring instead of sampling the bilinear
surface along each segment (the ``"exact"`` method of
:mod:`roughnav.sensing.los`). Interpolation cannot see a ridge narrower than
the spacing of two ring cells, so on its own it under-estimates F and claims
lines of sight that the terrain blocks. Four measures keep the default
method from claiming a line of sight that ``exact`` refuses:

1. The rings next to L (few cells, where the interpolation errs most and
   carries furthest) take F from the bilinear surface itself
   (:func:`_near_cell`).
2. An *error bound* E travels with F (:func:`_extend`): at each step the
   interpolation may miss up to ``4 u (1 - u) |F(b) - F(a)|`` (zero at the
   cells, largest half-way), extended outward like F, and reduced where a
   cell's own terrain is the horizon.
3. A sensor whose height lies above F by less than ``E + GRAZE x`` (E
   interpolated at the sensor, x the change of F across its cell;
   :data:`roughnav.sensing.los.GRAZE`) is *grazing*: the exact test decides (:func:`_recheck`: the closed-form
   patch test of :func:`~roughnav.sensing.los.segment_clear_exact`, walked
   from the sensor over blocks of COARSE x COARSE and FINE x FINE patches,
   skipping a block whose highest corner lies under the segment, and
   accepting the rest of the segment where it leaves a coarse block clear
   of F by more than the band, the sweep's own criterion there). A sensor below
   F is not re-checked: the region may be slightly smaller than exact's
   (the safe side: no false fix).
4. The margin: ``exact`` leaves out the last ``margin`` metres *along* the
   segment, the sweep a horizontal disc of radius ``MARGIN_COS x margin``
   around L; a line of sight steeper than ``acos(MARGIN_COS)`` also has the
   piece between the two tested exactly.

What this costs and buys, measured on real terrain (two tiles of
matplotlib's sample data at rover scale) and against GDAL's viewshed, is in
``benchmarks/results-2026-12-19-visibility.md`` and
``benchmarks/results-2026-12-20-visibility.md`` (the re-check's speed); the bound is tested in
``tests/test_visibility_real.py``.

Unknown terrain cannot be carried by a height field (an infinite height
mixed into the interpolation would widen its shadow by a cell at every
ring), so a second sweep, the *shadow field* (:func:`_shadow_field`), run
only when the window holds unknown cells, carries the directions from L
hidden by unknown terrain as angular intervals; a sensor whose direction
falls in one is not in the region.

References
----------
W. R. Franklin and C. Ray, "Higher isn't necessarily better: visibility
algorithms and experiments", 1994. J. Wang, G. J. Robinson and K. White,
"Generating viewsheds without using sightlines", PE&RS 66(1), 2000. GDAL
``gdal_viewshed``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from roughnav._kernels.angles import wrap
from roughnav._kernels.grid import bilinear, nearest_index
from roughnav.sensing.los import (
    V_GRAZE,
    _box_exit,
    _first_index,
    _inverses,
    _segment_grid,
    _walk_cells,
    segment_clear_exact,
    sensor_in_range,
    settings,
)

__all__: list[str] = []

#: The sweep's no-occlusion disc around L has radius ``MARGIN_COS * margin``; lines of sight steeper
#: than ``acos(MARGIN_COS)`` (18 deg) are decided by the exact test.
MARGIN_COS = 0.95


@njit(cache=True)
def _nearest_cell(rl, cl):  # pragma: no cover - compiled
    """The cell (ic, jc) nearest to L at fractional index (rl, cl), and L's offset (lr, lc) from its centre."""
    ic = nearest_index(rl)
    jc = nearest_index(cl)
    return ic, jc, rl - ic, cl - jc


@njit(cache=True)
def _lerp_horizon(fa, fb, u):  # pragma: no cover - compiled
    """Linear interpolation of two horizon heights; +inf (no data) wins, -inf (margin) yields."""
    if math.isfinite(fa) and math.isfinite(fb):
        return fa + u * (fb - fa)
    if u <= 0.0:
        return fa
    if u >= 1.0:
        return fb
    if fa == np.inf or fb == np.inf:
        return np.inf
    if fa == -np.inf:
        return fb
    return fa


@njit(cache=True)
def _q_cells(kmax, di, dj, lr, lc):  # pragma: no cover - compiled
    """Where the segment from cell (di, dj) of ring k to L enters ring k - 1, general geometry.

    Returns the window indices of the two ring-(k-1) cells a, b on either
    side of the entry point Q, its fraction u from a to b, and the fraction
    t of the segment from the cell to Q.
    """
    k = max(abs(di), abs(dj))
    mk = k - 1
    er = di - lr
    ec = dj - lc
    tr = 0.0
    if di > mk:
        tr = (di - mk) / er
    elif di < -mk:
        tr = (di + mk) / er
    tc = 0.0
    if dj > mk:
        tc = (dj - mk) / ec
    elif dj < -mk:
        tc = (dj + mk) / ec
    if mk == 0:
        return kmax, kmax, kmax, kmax, 0.0, max(tr, tc)
    if tr >= tc:
        qc = dj - tr * ec
        c0 = min(max(int(math.floor(qc)), -mk), mk - 1)
        ai = kmax + (mk if di > 0 else -mk)
        return ai, kmax + c0, ai, kmax + c0 + 1, qc - c0, tr
    qr = di - tc * er
    r0 = min(max(int(math.floor(qr)), -mk), mk - 1)
    aj = kmax + (mk if dj > 0 else -mk)
    return kmax + r0, aj, kmax + r0 + 1, aj, qr - r0, tc


@njit(cache=True)
def _extend(f, e, z, i, j, wi, wj, fa, fb, ea, eb, u, zl, s):  # pragma: no cover - compiled
    """F of cell (i, j) (window index (wi, wj)): F(Q) between fa and fb at u, extended by s, max'ed with z.

    Also its error bound ``e`` (how far the true horizon height may lie above
    F): linear interpolation cannot see a ridge narrower than the spacing
    of a and b, so the bound at Q is the larger of the interpolated bounds
    and ``4 u (1 - u) |fb - fa|``, extended by s like F; where the cell's own terrain is
    the horizon by more than that, the bound drops accordingly. Unknown
    terrain does not raise F (it is handled by _shadow_field).
    """
    hc = zl + (_lerp_horizon(fa, fb, u) - zl) * s  # +-inf stays +-inf (s > 0)
    eq = ea + u * (eb - ea)
    if math.isfinite(fa) and math.isfinite(fb):
        eq = max(eq, 4.0 * u * (1.0 - u) * abs(fb - fa))
    ec = eq * s
    zc = z[i, j]
    if zc > hc:
        f[wi, wj] = zc
        e[wi, wj] = max(hc + ec - zc, 0.0) if math.isfinite(hc) else 0.0
    else:  # NaN (unknown) -> hc
        f[wi, wj] = hc
        e[wi, wj] = ec if math.isfinite(ec) else 0.0


@njit(cache=True)
def _horizon_cell(f, e, z, kmax, ic, jc, di, dj, lr, lc, zl, m2):  # pragma: no cover - compiled
    """F of cell (ic + di, jc + dj) in general geometry (small rings, corners)."""
    er = di - lr
    ec = dj - lc
    if er * er + ec * ec <= m2:
        f[kmax + di, kmax + dj] = -np.inf  # inside the margin: the terrain never occludes
        return
    ai, aj, bi, bj, u, t = _q_cells(kmax, di, dj, lr, lc)
    if t < 1.0 - 1e-9:
        fa, fb, ea, eb = f[ai, aj], f[bi, bj], e[ai, aj], e[bi, bj]
        _extend(f, e, z, ic + di, jc + dj, kmax + di, kmax + dj, fa, fb, ea, eb, u, zl, 1.0 / (1.0 - t))
    else:  # Q is L itself (L on a cell centre, no margin): nothing lies between L and the cell
        _extend(f, e, z, ic + di, jc + dj, kmax + di, kmax + dj, -np.inf, -np.inf, 0.0, 0.0, 0.0, zl, 1.0)


@njit(cache=True)
def _near_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, margin_cells):  # pragma: no cover - compiled
    """F of cell (ic + di, jc + dj) next to L from the bilinear surface itself (the rings near L).

    Near L a ring holds few cells and the surface changes most between them,
    so interpolating F there would carry the largest errors outward. Here F
    is the lowest height at the cell's centre from which the horizontal
    projection of the segment to L clears the surface outside the margin disc:
    a point at fraction u towards L clears the surface ``hz`` when
    ``H (1 - u) + u zl > hz``, so ``F = max(z, max_u (hz - u zl) / (1 - u))``,
    sampled every 1/16 cell. Unknown samples do not enter (the shadow field
    carries them).
    """
    er = di - lr
    ec = dj - lc
    rho = math.sqrt(er * er + ec * ec)
    if rho <= margin_cells:
        f[kmax + di, kmax + dj] = -np.inf  # inside the margin: the terrain never occludes
        return
    zc = z[ic + di, jc + dj]
    best = zc if math.isfinite(zc) else -np.inf
    u_end = 1.0 - margin_cells / rho
    n = int(math.ceil(rho * u_end * 16.0)) + 1
    for k in range(1, n + 1):
        u = u_end * k / n
        if u > 1.0 - 1e-9:
            break  # L itself (no margin)
        hz = bilinear(z, ic + di - u * er, jc + dj - u * ec)
        if math.isfinite(hz):
            cand = (hz - u * zl) / (1.0 - u)
            if cand > best:
                best = cand
    f[kmax + di, kmax + dj] = best


@njit(cache=True)
def _side_span(lo, hi, base, centre, r2, offset, limit):  # pragma: no cover - compiled
    """Indices lo..hi of a ring side clipped to the disc (offset^2 + (s - centre)^2 <= r2) and the map."""
    rem = r2 - offset * offset
    if rem < 0.0:
        return 0, -1
    half = math.sqrt(rem)
    return max(lo, -base, int(math.ceil(centre - half))), min(hi, limit - 1 - base, int(math.floor(centre + half)))


@njit(cache=True)
def _ring_side(k, side, ic, jc, lr, lc, r2, h, w):  # pragma: no cover - compiled
    """Side ``side`` of ring k: rows ``di = -k, +k`` (sides 0, 1), columns ``dj = -k, +k`` (sides 2, 3).

    Returns ``(on_map, fixed, lo, hi)``: whether the side's row or column is
    on the map, its fixed offset, and the offsets ``lo..hi`` along it clipped
    to the disc and the map (the columns leave the corners to the rows).
    """
    if side < 2:
        fixed = -k if side == 0 else k
        if ic + fixed < 0 or ic + fixed >= h:
            return False, fixed, 0, -1
        lo, hi = _side_span(-k, k, jc, lc, r2, fixed - lr, w)
    else:
        fixed = -k if side == 2 else k
        if jc + fixed < 0 or jc + fixed >= w:
            return False, fixed, 0, -1
        lo, hi = _side_span(-k + 1, k - 1, ic, lr, r2, fixed - lc, h)
    return True, fixed, lo, hi


@njit(cache=True)
def _side_rule(f, e, z, kmax, ic, jc, k, fixed, lo, hi, centre, ea, zl, rows):  # pragma: no cover - compiled
    """F of the cells lo..hi of one side of ring k (a row ``di = fixed`` or, ``rows`` False, a column ``dj = fixed``).

    Along a side the segments to L all enter ring k - 1 at the same fraction
    t of their length, so the entry point moves linearly with the cell and
    the extension factor 1 / (1 - t) is a constant. ``centre`` is L's
    fractional offset along the side and ``ea`` across it (cells).
    """
    mk = k - 1
    t = (1.0 if fixed > 0 else -1.0) / ea
    sc = 1.0 / (1.0 - t)
    q = kmax + (mk if fixed > 0 else -mk)
    for s in range(lo, hi + 1):
        qs = s - t * (s - centre)
        s0 = min(max(int(math.floor(qs)), -mk), mk - 1)
        if rows:
            a = (q, kmax + s0)
            b = (q, kmax + s0 + 1)
            w = (ic + fixed, jc + s, kmax + fixed, kmax + s)
        else:
            a = (kmax + s0, q)
            b = (kmax + s0 + 1, q)
            w = (ic + s, jc + fixed, kmax + s, kmax + fixed)
        _extend(f, e, z, w[0], w[1], w[2], w[3], f[a], f[b], e[a], e[b], qs - s0, zl, sc)


@njit(cache=True)
def _horizon_field(z, rl, cl, zl, margin_cells, kmax, radius):  # pragma: no cover - compiled
    """Horizon-height field F around the landmark at fractional index (rl, cl), height zl.

    F is computed over the disc of ``radius`` cells around L, inside the
    window of half-size ``kmax`` around L's nearest cell (ic, jc):
    ``F[kmax + di, kmax + dj]`` belongs to cell ``(ic + di, jc + dj)``.
    F = -inf within the margin disc (no occlusion) and +inf outside the
    disc or the map. Unknown terrain does not enter F. E bounds how far the
    true horizon height may lie above F (0 on the rings next to L, which
    :func:`_near_cell` computes from the surface). Returns ``(F, E, ic, jc)``.

    Along one side of ring k the segments to L all enter ring k - 1 at the
    same fraction t of their length (the side is a straight line), so the
    entry point moves linearly with the cell and the extension factor
    1 / (1 - t) is a constant: the inner loops do no division.
    """
    h, w = z.shape
    ic, jc, lr, lc = _nearest_cell(rl, cl)
    n = 2 * kmax + 1
    f = np.full((n, n), np.inf)
    e = np.zeros((n, n))
    m2 = margin_cells * margin_cells
    r2 = radius * radius
    # rings that may touch the margin disc (or are too small for the side rule) take the general path
    k_general = int(margin_cells) + 2
    # 1) the centre cell: inside the margin, or the terrain itself
    zc = z[ic, jc]
    f[kmax, kmax] = zc if (lr * lr + lc * lc > m2 and math.isfinite(zc)) else -np.inf
    # 2) rings k = 1 .. kmax outward, each side clipped to the disc and the map
    for k in range(1, kmax + 1):
        general = k <= k_general
        for side in range(4):
            on_map, fixed, lo, hi = _ring_side(k, side, ic, jc, lr, lc, r2, h, w)
            if not on_map:
                continue
            if general:
                for s in range(lo, hi + 1):
                    di = fixed if side < 2 else s
                    dj = s if side < 2 else fixed
                    _near_cell(f, z, kmax, ic, jc, di, dj, lr, lc, zl, margin_cells)
                continue
            if side < 2:  # corners (|dj| = k) in general; the rest by the side rule
                if lo == -k:
                    _horizon_cell(f, e, z, kmax, ic, jc, fixed, -k, lr, lc, zl, m2)
                    lo = -k + 1
                if hi == k:
                    _horizon_cell(f, e, z, kmax, ic, jc, fixed, k, lr, lc, zl, m2)
                    hi = k - 1
                _side_rule(f, e, z, kmax, ic, jc, k, fixed, lo, hi, lc, fixed - lr, zl, True)
            else:
                _side_rule(f, e, z, kmax, ic, jc, k, fixed, lo, hi, lr, fixed - lc, zl, False)
    return f, e, ic, jc


@njit(cache=True)
def _shadow_field(z, rl, cl, margin_cells, kmax, radius):  # pragma: no cover - compiled
    """Directions from L hidden by unknown terrain, on the window and disc of _horizon_field.

    A height field cannot carry unknown terrain: an infinitely high value
    mixed into the linear interpolation widens its shadow by a cell each
    ring. Instead each cell carries an angular interval of rays from L
    (centre ``th``, half-width ``dl`` [rad]; ``dl < 0``: none) hidden by
    unknown terrain. An unknown cell adds the angle that its 2 x 2-cell
    neighbourhood subtends (where the bilinear surface is unknown); a cell
    inherits the hull of the intervals of the two cells of the previous
    ring beside Q while it overlaps the cell's own angular footprint, so a
    shadow keeps its angle. Unknown terrain inside the margin is ignored.
    Returns ``(th, dl)``.
    """
    h, w = z.shape
    ic, jc, lr, lc = _nearest_cell(rl, cl)
    n = 2 * kmax + 1
    th = np.zeros((n, n))
    dl = np.full((n, n), -1.0)
    m2 = margin_cells * margin_cells
    r2 = radius * radius
    for k in range(1, kmax + 1):
        for side in range(4):
            on_map, fixed, lo, hi = _ring_side(k, side, ic, jc, lr, lc, r2, h, w)
            if not on_map:
                continue
            for s in range(lo, hi + 1):
                di = fixed if side < 2 else s
                dj = s if side < 2 else fixed
                er = di - lr
                ec = dj - lc
                r_2 = er * er + ec * ec
                if r_2 <= m2:
                    continue
                unknown = not math.isfinite(z[ic + di, jc + dj])
                ai, aj, bi, bj, u, _t = _q_cells(kmax, di, dj, lr, lc)
                if not (unknown or dl[ai, aj] >= 0.0 or dl[bi, bj] >= 0.0):
                    continue
                theta = math.atan2(er, ec)  # direction of the cell from L (row, column space)
                has = False
                lo_a = 0.0
                hi_a = 0.0
                for src in range(2):
                    si = ai if src == 0 else bi
                    sj = aj if src == 0 else bj
                    d = dl[si, sj]
                    if d < 0.0 or (src == 0 and u >= 1.0) or (src == 1 and u <= 0.0):
                        continue
                    m = wrap(th[si, sj] - theta)
                    lo_a = m - d if not has else min(lo_a, m - d)
                    hi_a = m + d if not has else max(hi_a, m + d)
                    has = True
                if has:
                    foot = 0.75 / math.sqrt(r_2)
                    if hi_a < -foot or lo_a > foot:
                        has = False  # the shadow no longer reaches this cell
                if unknown:
                    for corner in range(4):
                        m = wrap(
                            math.atan2(er + (1.0 if corner < 2 else -1.0), ec + (1.0 if corner % 2 == 0 else -1.0))
                            - theta
                        )
                        lo_a = m if not has else min(lo_a, m)
                        hi_a = m if not has else max(hi_a, m)
                        has = True
                if has:
                    th[kmax + di, kmax + dj] = theta + 0.5 * (lo_a + hi_a)
                    dl[kmax + di, kmax + dj] = 0.5 * (hi_a - lo_a)
    return th, dl


#: Patches per side of the fine and the coarse blocks of :func:`_block_maxima` (the coarse a multiple of the fine).
FINE = 2
COARSE = 8


@njit(cache=True)
def _pair_max(a, rows, overlap):  # pragma: no cover - compiled
    """The maxima of pairs of columns of ``a`` (``rows``: of rows): 2q and 2q + 1 (the last alone when their
    count is odd), or, ``overlap``, q and q + 1 (one fewer)."""
    n = a.shape[0] if rows else a.shape[1]
    m = n - 1 if overlap else (n + 1) // 2
    out = np.empty((m, a.shape[1]) if rows else (a.shape[0], m))
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            q = i if rows else j
            p0 = q if overlap else 2 * q
            p1 = min(p0 + 1, n - 1)
            out[i, j] = max(a[p0, j], a[p1, j]) if rows else max(a[i, p0], a[i, p1])
    return out


@njit(cache=True)
def _block_maxima(z, r_lo, r_hi, c_lo, c_hi):  # pragma: no cover - compiled
    """The highest corner of each block of FINE x FINE and COARSE x COARSE patches of rows r_lo..r_hi, cols c_lo..c_hi.

    Block (I, J) of size b holds the patches ``(r_lo + I b + p, c_lo + J b + q)``,
    ``0 <= p, q < b`` (clipped to the given ranges); a bilinear patch lies
    between its lowest and highest corner, so a segment above a block's
    value over the block is above its surface. The heights must be known
    (the caller checks). Returns ``(fine, coarse)``.
    """
    corners = z[r_lo : r_hi + 2, c_lo : c_hi + 2]
    cols = _pair_max(_pair_max(corners, False, True), False, False)  # FINE = 2 patches across
    fine = _pair_max(_pair_max(cols, True, True), True, False)  # and down
    coarse = fine
    for _ in range(2):  # COARSE = 4 FINE
        coarse = _pair_max(_pair_max(coarse, False, False), True, False)
    return fine, coarse


@njit(cache=True)
def _block_span(seg, size, bi, bj, g_r, g_c, r_lo, r_hi, c_lo, c_hi, ta, t_stop):  # pragma: no cover - compiled
    """Block (bi, bj) of ``size`` patches (grid from patch (g_r, g_c)) clipped to rows r_lo..r_hi, columns
    c_lo..c_hi, entered at ta: ``(br_lo, br_hi, bc_lo, bc_hi, tr, tc, tb, last, low)``, its patch ranges, the t
    at which the segment crosses its next row and column line, where it leaves it (at most t_stop; ``last``:
    at t_stop) and the segment's lowest point over [ta, tb]."""
    rs, cs, sz, dr, dc, dz, ir, icc = seg
    br_lo = max(g_r + bi * size, r_lo)
    bc_lo = max(g_c + bj * size, c_lo)
    br_hi = min(g_r + bi * size + size - 1, r_hi)
    bc_hi = min(g_c + bj * size + size - 1, c_hi)
    tr, tc, tb, last = _box_exit(rs, cs, dr, dc, ir, icc, br_lo, br_hi + 1, bc_lo, bc_hi + 1, t_stop)
    return br_lo, br_hi, bc_lo, bc_hi, tr, tc, tb, last, sz + dz * (ta if dz >= 0.0 else tb)


@njit(cache=True)
def _first_block(seg, ta, size, g_r, g_c, r_lo, r_hi, c_lo, c_hi):  # pragma: no cover - compiled
    """The block of ``size`` patches (grid from patch (g_r, g_c)) holding the segment at ta, within the patch
    rows r_lo..r_hi and columns c_lo..c_hi."""
    rs, cs, _, dr, dc, _, _, _ = seg
    bi = _first_index((rs + ta * dr - g_r) / size, dr, (r_lo - g_r) // size, (r_hi - g_r) // size)
    bj = _first_index((cs + ta * dc - g_c) / size, dc, (c_lo - g_c) // size, (c_hi - g_c) // size)
    return bi, bj


@njit(cache=True)
def _walk_fine(z, fine, seg, ta, t_stop, stop_last, r_lo, r_hi, c_lo, c_hi, g_r, g_c):  # pragma: no cover - compiled
    """Whether the segment clears the surface over t in [ta, t_stop] in the patch rows r_lo..r_hi, columns
    c_lo..c_hi (one coarse block): fine block by fine block, those it does not clear at once patch by patch."""
    rs, cs, sz, dr, dc, dz, ir, icc = seg
    bi, bj = _first_block(seg, ta, FINE, g_r, g_c, r_lo, r_hi, c_lo, c_hi)
    for _ in range(r_hi - r_lo + c_hi - c_lo + 4):
        br_lo, br_hi, bc_lo, bc_hi, tr, tc, tb, last, low = _block_span(
            seg, FINE, bi, bj, g_r, g_c, r_lo, r_hi, c_lo, c_hi, ta, t_stop
        )
        if not (
            low > fine[bi, bj]
            or _walk_cells(z, rs, cs, sz, dr, dc, dz, ir, icc, ta, tb, last and stop_last, br_lo, br_hi, bc_lo, bc_hi)
        ):
            return False
        if last:
            return True
        bi, bj = _next_block(bi, bj, tr, tc, dr, dc)
        ta = tb
    return True


@njit(cache=True)
def _next_block(bi, bj, tr, tc, dr, dc):  # pragma: no cover - compiled
    """The block after (bi, bj) along the segment (the row, the column or both crossed first)."""
    if tr <= tc:
        bi += 1 if dr > 0.0 else -1
    if tc <= tr:
        bj += 1 if dc > 0.0 else -1
    return bi, bj


@njit(cache=True)
def _field_at(f, kmax, ic, jc, r0, c0, fr, fc):  # pragma: no cover - compiled
    """F interpolated bilinearly at the fractional index (r0 + fr, c0 + fc) of cell (r0, c0)'s patch.

    Returns ``(acc, a0, b0)``: acc, +inf off F's window (when the map is
    smaller than the range) and beyond F's disc, NaN next to unknown
    terrain (like the bilinear surface, touching an unknown cell blocks:
    NaN terrain, or +inf beyond the disc, 0 * inf = NaN); and the window
    index (a0, b0) of the patch's first corner.
    """
    nf = f.shape[0]
    a0 = kmax + r0 - ic
    b0 = kmax + c0 - jc
    if a0 < 0 or a0 >= nf - 1 or b0 < 0 or b0 >= nf - 1:
        return np.inf, a0, b0
    return _bilerp(f, a0, b0, fr, fc), a0, b0


@njit(cache=True)
def _bilerp(a, a0, b0, fr, fc):  # pragma: no cover - compiled
    """``a`` interpolated bilinearly at (a0 + fr, b0 + fc), 0 <= fr, fc <= 1."""
    return (a[a0, b0] * (1.0 - fc) + a[a0, b0 + 1] * fc) * (1.0 - fr) + (
        a[a0 + 1, b0] * (1.0 - fc) + a[a0 + 1, b0 + 1] * fc
    ) * fr


@njit(cache=True)
def _band_at(f, e, a0, b0, graze, fr, fc):  # pragma: no cover - compiled
    """The grazing band above F at the fractional position (fr, fc) of the patch at window index (a0, b0):
    F's error bound there (bilinear between the patch's corners) plus ``graze`` times F's change across
    the patch."""
    f00 = f[a0, b0]
    f01 = f[a0, b0 + 1]
    f10 = f[a0 + 1, b0]
    f11 = f[a0 + 1, b0 + 1]
    return graze * (max(f00, f01, f10, f11) - min(f00, f01, f10, f11)) + _bilerp(e, a0, b0, fr, fc)


@njit(cache=True)
def _recheck(
    z, fine, coarse, r_lo, r_hi, c_lo, c_hi, f, e, kmax, ic, jc, graze, x0, y0, res, s, tx, ty, tz, margin
):  # pragma: no cover
    """The exact test of a grazing sensor's segment S -> T, walked from S, with a block skip and an early accept.

    The segment is walked block by block (``fine``, ``coarse``:
    :func:`_block_maxima` of the patch rows r_lo..r_hi and columns
    c_lo..c_hi; ``s``: the sensor (sx, sy, sz)): over a block whose highest corner lies below the
    segment's lowest point in it the surface is cleared at once, otherwise
    its fine blocks, and their patches, with the closed-form test of
    :func:`~roughnav.sensing.los.segment_clear_exact` (same crossings, same
    test). Where the segment leaves a block clear of the sweep's own
    criterion -- above F by more than the grazing band -- the rest of it, to
    T, is accepted as the sweep accepts any sensor there: that point sees T
    by the same F. A segment reaching outside the blocks' patches is left
    to :func:`~roughnav.sensing.los.segment_clear_exact`.
    """
    sx, sy, sz = s
    state, rs, cs, dr, dc, dz, t_end = _segment_grid(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin)
    if state >= 0:
        return state == 1
    re = rs + t_end * dr
    ce = cs + t_end * dc
    if not (r_lo <= min(rs, re) and max(rs, re) <= r_hi + 1 and c_lo <= min(cs, ce) and max(cs, ce) <= c_hi + 1):
        return segment_clear_exact(z, x0, y0, res, sx, sy, sz, tx, ty, tz, margin)
    h, w = z.shape
    ir, icc = _inverses(dr, dc)
    seg = (rs, cs, sz, dr, dc, dz, ir, icc)
    bi, bj = _first_block(seg, 0.0, COARSE, r_lo, c_lo, r_lo, r_hi, c_lo, c_hi)
    ta = 0.0
    for _ in range(coarse.shape[0] + coarse.shape[1] + 4):
        br_lo, br_hi, bc_lo, bc_hi, tr, tc, tb, last, low = _block_span(
            seg, COARSE, bi, bj, r_lo, c_lo, r_lo, r_hi, c_lo, c_hi, ta, t_end
        )
        if not (low > coarse[bi, bj] or _walk_fine(z, fine, seg, ta, tb, last, br_lo, br_hi, bc_lo, bc_hi, r_lo, c_lo)):
            return False
        if last:
            return True
        rp = rs + tb * dr
        cp = cs + tb * dc
        rp0 = min(max(int(math.floor(rp)), 0), h - 2)
        cp0 = min(max(int(math.floor(cp)), 0), w - 2)
        zp = sz + tb * dz
        acc, a0, b0 = _field_at(f, kmax, ic, jc, rp0, cp0, rp - rp0, cp - cp0)
        if zp > acc and zp > acc + _band_at(f, e, a0, b0, graze, rp - rp0, cp - cp0):
            return True  # clear of the grazing band: the sweep sees T from here
        bi, bj = _next_block(bi, bj, tr, tc, dr, dc)
        ta = tb
    return True


@njit(cache=True)
def terrain_blocks(z, r_lo, r_hi, c_lo, c_hi):  # pragma: no cover - compiled
    """The block maxima of the patch rows r_lo..r_hi, columns c_lo..c_hi for :func:`region_sweep`: ``(fine, coarse)``.

    :func:`_block_maxima` with unknown heights taken as +inf (a block holding
    one is never cleared at once: its patches are tested, and an unknown
    corner blocks there). ``r_lo``, ``c_lo``: multiples of :data:`COARSE`,
    so that the blocks are those of the whole terrain's grid of blocks
    (counted from patch (0, 0)), whatever the window: a re-check walks the
    same blocks, and answers the same, with any window that holds its
    segment.
    """
    zk = z[r_lo : r_hi + 2, c_lo : c_hi + 2].copy()
    for i in range(zk.shape[0]):
        for j in range(zk.shape[1]):
            if not math.isfinite(zk[i, j]):
                zk[i, j] = np.inf
    return _block_maxima(zk, 0, r_hi - r_lo, 0, c_hi - c_lo)


@njit(cache=True)
def region_sweep(z, normal, ph, prm, i0, j0, dist, blocks):  # pragma: no cover - compiled
    """|SL| of the visible cells of the window starting at cell (i0, j0) into ``dist`` (NaN-filled).

    ``prm``: the settings vector of :func:`~roughnav.sensing.los.region_settings`
    (``V_*``; the sample step is not used); ``blocks``: ``(fine, coarse,
    known)``, :func:`terrain_blocks` of the whole of ``z`` (or empty arrays:
    built over the region's window at its first re-check) and whether every
    height of ``z`` is known. Returns the number of grazing sensors
    re-checked by the exact test (:func:`_recheck`).
    """
    fine, coarse, known = blocks
    x0, y0, res, h_s, lx, ly, lz, d_min, d_max, margin, _ = settings(prm)
    graze = prm[V_GRAZE]
    n_band = 0
    h, w = z.shape
    rl = (ly - y0) / res
    cl = (lx - x0) / res
    # F is needed at sensor positions (within d_max of L horizontally) and their 4 cells;
    # 3 cells of slack keep the +inf outside F's disc from reaching them
    ic, jc, _, _ = _nearest_cell(rl, cl)
    radius = d_max / res + 3.0
    kmax = min(int(math.ceil(radius)), max(ic, h - 1 - ic, jc, w - 1 - jc))  # no ring beyond the map
    # the disc where the terrain never occludes: exact leaves out the last ``margin`` metres along
    # the segment, ``margin * horizontal / d`` horizontally; up to MARGIN_COS of it the sweep is
    # the more careful, steeper lines of sight are tested exactly below
    margin_h = MARGIN_COS * margin
    steep2 = 1.0 - MARGIN_COS * MARGIN_COS
    f, e, ic, jc = _horizon_field(z, rl, cl, lz, margin_h / res, kmax, radius)
    # the cells whose sensor may be in range: centre within d_max + h_s of L; the patches of the block
    # maxima: the whole terrain's, or those their segments to L can cross (from a multiple of COARSE)
    reach = (d_max + h_s) / res
    kr = int(math.ceil(reach))
    pr_lo, pr_hi, pc_lo, pc_hi = 0, h - 2, 0, w - 2
    if fine.shape[0] == 0:
        pr_lo = max(0, ic - kr - 2) // COARSE * COARSE
        pr_hi = min(h - 2, ic + kr + 2)
        pc_lo = max(0, jc - kr - 2) // COARSE * COARSE
        pc_hi = min(w - 2, jc + kr + 2)
    # 1) unknown terrain in the window (and the patches its segments can cross): its shadow as hidden
    # directions (unknown terrain beyond F's disc casts none); none to look for on a known terrain
    unknown = False
    if not known:
        kb = max(kmax, kr + 3)
        j_a = max(0, jc - kb)
        bad = np.zeros(min(w, jc + kb + 1) - j_a)
        for i in range(max(0, ic - kb), min(h, ic + kb + 1)):
            for j in range(bad.size):  # a sum per column: no chain of dependent additions, vectorized
                bad[j] += z[i, j_a + j] * 0.0  # NaN once a height is NaN or infinite
        unknown = bad.sum() != 0.0
    if unknown:
        th, dl = _shadow_field(z, rl, cl, margin_h / res, kmax, radius)
    else:
        th = np.zeros((1, 1))
        dl = np.full((1, 1), -1.0)
    # 2) a sensor next to the margin disc compares with the terrain there (F = -inf inside it)
    km = min(int(math.ceil(margin_h / res)) + 1, kmax)
    for a in range(-km, km + 1):
        for b in range(-km, km + 1):
            if f[kmax + a, kmax + b] == -np.inf and 0 <= ic + a < h and 0 <= jc + b < w:
                f[kmax + a, kmax + b] = z[ic + a, jc + b]
    inv = 1.0 / res
    # 3) the cells whose sensor may be in range
    for di in range(max(-kr, i0 - ic), min(kr, i0 + dist.shape[0] - 1 - ic) + 1):
        i = ic + di
        rem = reach * reach - (di - (rl - ic)) ** 2
        if rem < 0.0:
            continue
        half = math.sqrt(rem)
        lo = max(j0 - jc, int(math.ceil(cl - jc - half)))
        hi = min(j0 + dist.shape[1] - 1 - jc, int(math.floor(cl - jc + half)))
        for dj in range(lo, hi + 1):
            j = jc + dj
            sx, sy, sz, d, ok = sensor_in_range(normal, ph, i, j, x0, y0, res, h_s, lx, ly, lz, d_min, d_max)
            if not ok:
                continue
            if d <= margin:
                dist[i - i0, j - j0] = d
                continue
            if (lz - sz) * (lz - sz) > steep2 * (d * d):  # horizontal / d below MARGIN_COS
                horiz = math.sqrt((lx - sx) * (lx - sx) + (ly - sy) * (ly - sy))
                if horiz <= margin_h:  # the sensor stands over the disc: the exact test decides
                    if segment_clear_exact(z, x0, y0, res, sx, sy, sz, lx, ly, lz, margin):
                        dist[i - i0, j - j0] = d
                    continue
                # steep: exact tests the segment closer to L than the sweep's disc; that piece, from
                # the disc's edge to the end of the tested part, is tested here (the rest is in F)
                u = margin_h / horiz
                px = lx + u * (sx - lx)
                py = ly + u * (sy - ly)
                pz = lz + u * (sz - lz)
                if not segment_clear_exact(z, x0, y0, res, px, py, pz, lx, ly, lz, margin):
                    continue
            # bilinear F at the sensor's own (x, y); like the bilinear surface, touching an
            # unknown cell blocks (NaN terrain, or +inf beyond F's disc: 0 * inf = NaN)
            rs = (sy - y0) * inv
            cs = (sx - x0) * inv
            if not (rs >= 0.0 and rs <= h - 1 and cs >= 0.0 and cs <= w - 1):
                continue
            r0 = min(int(rs), h - 2)
            c0 = min(int(cs), w - 2)
            acc, a0, b0 = _field_at(f, kmax, ic, jc, r0, c0, rs - r0, cs - c0)
            if not (acc < np.inf and sz > acc):
                continue  # below F (the safe side), beyond F's window or disc, or next to unknown terrain
            # grazing: within F's error bound plus its change across the cell above F, the exact
            # test decides
            if sz <= acc + _band_at(f, e, a0, b0, graze, rs - r0, cs - c0):
                n_band += 1
                if unknown:
                    clear = segment_clear_exact(z, x0, y0, res, sx, sy, sz, lx, ly, lz, margin)
                else:
                    if fine.shape[0] == 0:
                        fine, coarse = terrain_blocks(z, pr_lo, pr_hi, pc_lo, pc_hi)
                    clear = _recheck(
                        z, fine, coarse, pr_lo, pr_hi, pc_lo, pc_hi, f, e, kmax, ic, jc, graze, x0, y0, res,
                        (sx, sy, sz), lx, ly, lz, margin,
                    )  # fmt: skip
                if clear:
                    dist[i - i0, j - j0] = d
                continue
            if unknown:
                if not math.isfinite(z[r0, c0] + z[r0, c0 + 1] + z[r0 + 1, c0] + z[r0 + 1, c0 + 1]):
                    continue
                # the sensor's direction from L in a hidden interval of one of its 4 cells
                theta = math.atan2(rs - rl, cs - cl)
                hidden = False
                for a in range(2):
                    for b in range(2):
                        dd = dl[a0 + a, b0 + b]
                        if dd >= 0.0 and abs(wrap(theta - th[a0 + a, b0 + b])) <= dd:
                            hidden = True
                if hidden:
                    continue
            dist[i - i0, j - j0] = d
    return n_band
