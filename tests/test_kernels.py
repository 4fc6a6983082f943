"""The shared compiled helpers (roughnav._kernels): heap, neighbour table, cell_of, bilinear, angle wrap.

Each test pins one edge of the semantics the kernels rely on: tie order of
the heap, scan order of the neighbours, the rounding of world -> cell, the
map edge and unknown cells of the bilinear surface, the ends of the wrap.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roughnav._kernels.angles import wrap
from roughnav._kernels.grid import (
    EDGE,
    NEIGHBOUR_DC,
    NEIGHBOUR_DR,
    OFF_GRID,
    bilinear,
    bilinear_many,
    cell_of,
    cells_of,
    nearest_index,
    neighbour_cell,
    neighbours,
    step_length,
)
from roughnav._kernels.heap import grow, heap_pop, heap_push
from roughnav.terrain.grid import Terrain

# ---------------------------------------------------------------------- heap


def _heap_sort(keys, vals_dtype=np.int32):
    """Push every key (value: its index), then pop all: the values in pop order."""
    n = len(keys)
    hk = np.empty(n)
    hv = np.empty(n, dtype=vals_dtype)
    for i, k in enumerate(keys):
        heap_push(hk, hv, i, float(k), i)
    return [int(heap_pop(hk, hv, n - j)) for j in range(n)]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=60))
def test_heap_pops_keys_in_order(keys):
    order = _heap_sort(keys)
    assert sorted(order) == list(range(len(keys)))
    popped = [keys[i] for i in order]
    assert popped == sorted(keys)


def test_heap_is_generic_over_value_dtypes():
    keys = np.random.default_rng(0).random(100)
    assert _heap_sort(keys, np.int64) == _heap_sort(keys, np.int32) == list(np.argsort(keys, kind="stable"))


def test_heap_ties_pop_in_an_order_fixed_by_the_push_history():
    # three equal keys pushed as 0, 1, 2: the first pop takes the root (0) and moves the last leaf (2)
    # to the root, which stays there, because a leaf moves down only past a strictly smaller child
    assert _heap_sort([1.0, 1.0, 1.0]) == [0, 2, 1]
    # a pushed key stops below an equal parent
    assert _heap_sort([2.0, 1.0, 1.0]) == [1, 2, 0]


def test_heap_pop_of_the_last_entry_and_key_read_first():
    hk = np.empty(4)
    hv = np.empty(4, dtype=np.int32)
    heap_push(hk, hv, 0, 3.5, 7)
    assert hk[0] == 3.5
    assert heap_pop(hk, hv, 1) == 7


def test_grow_keeps_rows_dtype_and_trailing_shape():
    a = np.arange(6, dtype=np.int32)
    b = grow(a, 10)
    assert b.dtype == np.int32 and b.shape == (10,)
    np.testing.assert_array_equal(b[:6], a)
    f = np.arange(8.0).reshape(4, 2)
    g = grow(f, 9)
    assert g.shape == (9, 2) and g.dtype == np.float64
    np.testing.assert_array_equal(g[:4], f)
    u = grow(np.ones(3, dtype=np.uint8), 3)
    assert u.dtype == np.uint8 and u.shape == (3,)


# ---------------------------------------------------------------------- neighbour table


def test_neighbour_table_is_row_major_without_the_centre():
    expected = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
    assert list(zip(NEIGHBOUR_DR.tolist(), NEIGHBOUR_DC.tolist())) == expected
    dr, dc, dd = neighbours(0.25)
    np.testing.assert_array_equal(dr, NEIGHBOUR_DR)
    np.testing.assert_array_equal(dc, NEIGHBOUR_DC)
    diagonal = (NEIGHBOUR_DR != 0) & (NEIGHBOUR_DC != 0)
    # the exact doubles the searches have always used: res·√2 and res
    assert np.all(dd[diagonal] == 0.25 * math.sqrt(2.0))
    assert np.all(dd[~diagonal] == 0.25)
    assert step_length(True, 0.1) == 0.1 * math.sqrt(2.0) and step_length(False, 0.1) == 0.1


def test_neighbour_cell_is_the_flat_offset_inside_and_minus_one_outside():
    h, w = 4, 5
    dr, dc, _ = neighbours(1.0)
    for q in range(8):
        assert neighbour_cell(2, 2, q, dr, dc, h, w) == (2 + dr[q]) * w + 2 + dc[q]
    # the corner (0, 0) keeps only the three neighbours towards the grid: right, below, below right
    kept = [q for q in range(8) if neighbour_cell(0, 0, q, dr, dc, h, w) >= 0]
    assert [(int(dr[q]), int(dc[q])) for q in kept] == [(0, 1), (1, 0), (1, 1)]
    assert neighbour_cell(h - 1, w - 1, 7, dr, dc, h, w) == -1


# ---------------------------------------------------------------------- world -> cell


def test_cell_of_rounds_half_way_points_up_and_does_not_clip():
    x0, y0, res = 1.0, -2.0, 0.5
    assert cell_of(x0, y0, x0, y0, res) == (0, 0)
    assert cell_of(x0 + 0.25, y0 + 0.25, x0, y0, res) == (1, 1)  # half-way: the higher index
    assert cell_of(x0 - 0.25, y0 - 0.25, x0, y0, res) == (0, 0)  # -0.5 cell rounds up to 0
    assert cell_of(x0 - 0.2501, y0 - 0.26, x0, y0, res) == (-1, -1)  # off the grid: negative indices
    assert cell_of(x0 + 1000.0, y0, x0, y0, res) == (0, 2000)  # no upper bound either
    assert [nearest_index(v) for v in (-0.5, -0.5000001, 0.4999999, 0.5, 2.5)] == [0, -1, 0, 1, 3]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e300])
def test_cell_of_a_non_finite_or_huge_coordinate_is_off_grid(bad):
    r, c = cell_of(bad, 0.0, 0.0, 0.0, 1.0)
    assert c == OFF_GRID and r == 0
    r, c = cell_of(0.0, bad, 0.0, 0.0, 1.0)
    assert r == OFF_GRID and c == 0


def test_cells_of_is_the_formula_of_nearest_cell():
    rng = np.random.default_rng(3)
    x = rng.uniform(-3, 30, 2000)
    y = rng.uniform(-3, 30, 2000)
    x0, y0, res = 0.3, -0.7, 0.1
    rows, cols = cells_of(x, y, x0, y0, res)
    np.testing.assert_array_equal(cols, np.floor((x - x0) / res + 0.5).astype(np.int64))
    np.testing.assert_array_equal(rows, np.floor((y - y0) / res + 0.5).astype(np.int64))
    assert [cell_of(a, b, x0, y0, res) for a, b in zip(x[:20], y[:20])] == list(zip(rows[:20], cols[:20]))
    # Terrain.nearest_cell is that formula, over arrays of any shape and on scalars
    t = Terrain(np.zeros((300, 300)), res, origin=(x0, y0))
    r2, c2 = t.nearest_cell(x.reshape(40, 50), y.reshape(40, 50))
    assert r2.shape == c2.shape == (40, 50)
    np.testing.assert_array_equal(r2.reshape(-1), rows)
    np.testing.assert_array_equal(c2.reshape(-1), cols)
    r1, c1 = t.nearest_cell(float(x[0]), float(y[0]))
    assert isinstance(r1, int) and isinstance(c1, int) and (r1, c1) == (rows[0], cols[0])


# ---------------------------------------------------------------------- bilinear


def _bilinear_reference(z, r, c):
    """The numpy formula Terrain.height used before the kernel (weights as products, edge tolerance)."""
    h, w = z.shape
    inside = (r >= -EDGE) & (r <= h - 1 + EDGE) & (c >= -EDGE) & (c <= w - 1 + EDGE)
    rc = np.clip(np.where(inside, r, 0.0), 0.0, h - 1)
    cc = np.clip(np.where(inside, c, 0.0), 0.0, w - 1)
    r0 = np.minimum(np.floor(rc).astype(np.int64), h - 2)
    c0 = np.minimum(np.floor(cc).astype(np.int64), w - 2)
    fr = rc - r0
    fc = cc - c0
    out = (
        z[r0, c0] * (1 - fr) * (1 - fc)
        + z[r0, c0 + 1] * (1 - fr) * fc
        + z[r0 + 1, c0] * fr * (1 - fc)
        + z[r0 + 1, c0 + 1] * fr * fc
    )
    return np.where(inside, out, np.nan)


def test_bilinear_matches_the_reference_formula_to_the_bit():
    rng = np.random.default_rng(4)
    z = rng.normal(size=(9, 13))
    z[rng.random(z.shape) < 0.1] = np.nan
    r = np.concatenate([rng.uniform(-0.5, 8.5, 5000), np.arange(9.0), [-EDGE / 2, 8 + EDGE / 2, -2 * EDGE]])
    c = np.concatenate([rng.uniform(-0.5, 12.5, 5000), np.arange(9.0), [0.0, 12.0, 3.0]])
    got = bilinear_many(z, r, c)
    ref = _bilinear_reference(z, r, c)
    assert got.tobytes() == ref.tobytes()
    assert [bilinear(z, a, b) for a, b in zip(r[:50], c[:50])] == pytest.approx(list(got[:50]), nan_ok=True)


def test_bilinear_is_exact_on_a_plane_and_on_the_nodes():
    rr, cc = np.mgrid[0:5, 0:6].astype(float)
    z = 1.0 + 0.5 * rr - 0.25 * cc
    assert bilinear(z, 2.3, 4.6) == pytest.approx(1.0 + 0.5 * 2.3 - 0.25 * 4.6, abs=1e-14)
    assert bilinear(z, 4.0, 5.0) == z[4, 5]
    assert bilinear(z, 0.0, 0.0) == z[0, 0]


def test_bilinear_at_the_map_edge():
    z = np.arange(12.0).reshape(3, 4)
    # within EDGE cells beyond the outer centres: the edge value; beyond: unknown
    assert bilinear(z, -EDGE / 2, 1.0) == z[0, 1]
    assert bilinear(z, 2 + EDGE / 2, 3 + EDGE / 2) == z[2, 3]
    assert math.isnan(bilinear(z, -2 * EDGE, 1.0))
    assert math.isnan(bilinear(z, 1.0, 3 + 2 * EDGE))
    assert math.isnan(bilinear(z, math.nan, 1.0))
    assert math.isnan(bilinear(z, 1.0, math.inf))


def test_bilinear_next_to_unknown_cells():
    z = np.zeros((5, 5))
    z[2, 2] = np.nan
    # any of the four cells of the square, even of weight 0, makes the value unknown
    assert math.isnan(bilinear(z, 1.5, 1.5))
    assert math.isnan(bilinear(z, 1.0, 1.0))  # node (1, 1): square (1..2, 1..2), z[2, 2] of weight 0
    assert math.isnan(bilinear(z, 2.0, 2.0))
    # on a node the square lies below and right of it: node (3, 3) does not touch z[2, 2]
    assert bilinear(z, 3.0, 3.0) == 0.0
    assert bilinear(z, 2.0, 3.0) == 0.0  # square (2..3, 3..4)
    # on the last row or column the square is the last one: node (4, 3) uses rows 3..4
    assert bilinear(z, 4.0, 3.0) == 0.0
    z[3, 4] = np.nan
    assert math.isnan(bilinear(z, 4.0, 4.0))  # square (3..4, 3..4)
    assert math.isnan(bilinear(z, 4.0, 3.0))


# ---------------------------------------------------------------------- angle wrap


def test_wrap_at_plus_and_minus_pi():
    assert wrap(math.pi) == -math.pi
    assert wrap(-math.pi) == -math.pi
    assert wrap(3 * math.pi) == -math.pi
    assert wrap(0.0) == 0.0
    # just below π: a + π rounds to 2π, so the result is −π (the same angle within one ulp)
    assert wrap(math.nextafter(math.pi, 0.0)) == -math.pi
    # just below −π: the plain formula gives +π, outside the range; wrap gives −π
    a = math.nextafter(-math.pi, -math.inf)
    assert (a + math.pi) % (2 * math.pi) - math.pi == math.pi
    assert wrap(a) == -math.pi


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_wrap_of_nan_and_inf_is_nan(bad):
    assert math.isnan(wrap(bad))


def test_wrap_is_the_floored_modulo_formula_in_range_on_arrays_and_scalars():
    rng = np.random.default_rng(5)
    a = np.concatenate([rng.uniform(-50, 50, 20000), rng.uniform(-1e9, 1e9, 2000), [-0.0, 2 * math.pi, -2 * math.pi]])
    w = wrap(a)
    formula = (a + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_array_equal(w, np.where(formula == np.pi, -np.pi, formula))
    assert np.all((w >= -np.pi) & (w < np.pi))
    # the same angle: w - a is a multiple of 2π up to the rounding of a + π
    k = np.round((w - a) / (2 * np.pi))
    assert np.all(np.abs(w - a - 2 * np.pi * k) <= 4 * np.spacing(np.abs(a) + np.pi))
    assert [wrap(float(v)) for v in a[:100]] == list(w[:100])
    assert w.dtype == np.float64
    np.testing.assert_array_equal(wrap(a[:20000].reshape(-1, 4)), w[:20000].reshape(-1, 4))


def test_budget_clock_leaves_out_kernel_compilation() -> None:
    """The trajectory budget's clock stops while numba compiles, so a cold cache cannot change a plan."""
    import time

    import numba

    from roughnav._kernels.clock import budget_cpu_clock, compile_seconds

    @numba.njit  # a new function: compiled on its first call, never cached
    def fresh(x: float) -> float:
        return x * 2.0 + 1.0

    c0, t0, b0 = compile_seconds(), time.thread_time(), budget_cpu_clock()
    assert fresh(1.0) == 3.0
    dc, dt, db = compile_seconds() - c0, time.thread_time() - t0, budget_cpu_clock() - b0
    assert dc > 0.0  # the compilation was seen
    assert db < dt  # and taken out of the budget clock
    # what was taken out is the thread's CPU time while it compiled: at most the compile's wall time
    assert 0.0 < dt - db <= dc + 1e-3
