"""The grid as the compiled kernels see it: the 8-neighbour table, world -> cell, bilinear height.

Conventions of :class:`roughnav.terrain.grid.Terrain` (which calls these):
``z[i, j]``, row i is y, column j is x; the centre of cell ``(i, j)`` is
``(x0 + j*res, y0 + i*res)``.

* :data:`NEIGHBOUR_DR`, :data:`NEIGHBOUR_DC`: the 8 neighbours in the one
  order every grid search scans them, row-major from ``(-1, -1)`` to
  ``(1, 1)``. The order decides ties: it is the order in which arrivals
  of equal key enter the heap, so another order returns another of the
  equally short paths. :func:`neighbours` gives the table with the step
  lengths of a grid, :func:`step_length` one step's length,
  :func:`neighbour_cell` a neighbour's flat index (-1 off the grid),
  :func:`row_col` the row and column of a flat index.
* :func:`cell_of`: the cell whose centre is nearest to a world point,
  ``floor((x - x0)/res + 0.5)``: a point half-way between two centres goes
  to the higher index. No bounds test: points off the grid give indices
  outside ``[0, H) x [0, W)``, and a non-finite or huge coordinate gives
  :data:`OFF_GRID` (less than any index). :func:`nearest_index` is the same
  rounding of one fractional index.
* :func:`bilinear`: the bilinear surface at a fractional index, NaN off
  the grid (beyond :data:`EDGE` cells past the outer centres) and wherever
  any of the four cells of the interpolation square is unknown (NaN),
  even one of weight 0: on a grid node ``(i, j)`` the square is
  ``(i..i+1, j..j+1)``, on the last row or column it is the last square.

:func:`cells_of` and :func:`bilinear_many` apply the scalar functions to
arrays, for the Python side (the kernels call the scalar ones).

Changing a function here does not invalidate the numba caches of the
kernels that call it (numba keys a cache on the caller's file): delete their
``__pycache__`` folders after such a change.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "EDGE",
    "NEIGHBOUR_DC",
    "NEIGHBOUR_DR",
    "OFF_GRID",
    "SQRT2",
    "bilinear",
    "bilinear_many",
    "cell_of",
    "cells_of",
    "nearest_index",
    "neighbour_cell",
    "neighbours",
    "row_col",
    "step_length",
]

#: Row offsets of the 8 neighbours, in scan order (the order decides ties).
NEIGHBOUR_DR = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
#: Column offsets of the 8 neighbours, in scan order.
NEIGHBOUR_DC = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
#: Length of a diagonal step in cells (the double nearest to √2, ``math.sqrt(2.0)``).
SQRT2 = 1.4142135623730951
#: Tolerance [cells] at the map's edge: a point on the last cell centre, up to the rounding of
#: ``x0 + (W-1)*res``, is on the map.
EDGE = 1e-9
#: The index :func:`cell_of` gives for a non-finite or huge coordinate (below any grid index).
OFF_GRID = -(2**63)

_INDEX_MAX = 2.0**62  # beyond it a float index is too large to be a cell (and to convert to int64 safely)


@njit(cache=True, inline="always")
def step_length(diagonal: bool, resolution: float) -> float:
    """Length [m] of a grid step: ``resolution``, times √2 on a diagonal."""
    return resolution * (SQRT2 if diagonal else 1.0)


@njit(cache=True, inline="always")
def neighbours(resolution: float) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """The neighbour table: ``(dr, dc, dd)``, 8 entries each in scan order.

    ``dr``, ``dc``: row and column offsets; ``dd``: step length [m].
    """
    dr = NEIGHBOUR_DR.copy()
    dc = NEIGHBOUR_DC.copy()
    dd = np.empty(8)
    for q in range(8):
        dd[q] = step_length(dr[q] != 0 and dc[q] != 0, resolution)
    return dr, dc, dd


@njit(cache=True, inline="always")
def neighbour_cell(r: int, c: int, q: int, dr: NDArray[np.int64], dc: NDArray[np.int64], h: int, w: int) -> int:
    """Flat index of neighbour ``q`` (of the table ``dr``, ``dc``) of cell ``(r, c)`` in an h x w grid; -1 off it."""
    rb = r + dr[q]
    cb = c + dc[q]
    if rb < 0 or rb >= h or cb < 0 or cb >= w:
        return -1
    return rb * w + cb


@njit(cache=True, inline="always")
def row_col(a: int, w: int) -> tuple[int, int]:
    """``(row, column)`` of the flat index ``a = row*w + column`` (``a >= 0``) in a grid of ``w`` columns."""
    r = a // w
    return r, a - r * w


@njit(cache=True, inline="always")
def nearest_index(v: float) -> int:
    """The index nearest to the fractional index ``v``, ``floor(v + 0.5)``; :data:`OFF_GRID` when not finite or huge."""
    if not abs(v) < _INDEX_MAX:  # NaN, inf or beyond any grid
        return OFF_GRID
    return int(math.floor(v + 0.5))


@njit(cache=True, inline="always")
def cell_of(x: float, y: float, x0: float, y0: float, res: float) -> tuple[int, int]:
    """``(row, col)`` of the cell whose centre is nearest to the world point ``(x, y)`` [m] (no bounds test)."""
    return nearest_index((y - y0) / res), nearest_index((x - x0) / res)


@njit(cache=True)
def cells_of(
    x: NDArray[np.float64], y: NDArray[np.float64], x0: float, y0: float, res: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """:func:`cell_of` over 1-D arrays of equal length."""
    n = x.shape[0]
    rows = np.empty(n, dtype=np.int64)
    cols = np.empty(n, dtype=np.int64)
    for k in range(n):
        rows[k], cols[k] = cell_of(x[k], y[k], x0, y0, res)
    return rows, cols


@njit(cache=True, inline="always")
def bilinear(z: NDArray[np.float64], r: float, c: float) -> float:
    """Bilinear value of the grid ``z`` at the fractional index ``(r, c)``; NaN off the grid or next to NaN."""
    h, w = z.shape
    if not (r >= -EDGE and r <= h - 1 + EDGE and c >= -EDGE and c <= w - 1 + EDGE):
        return np.nan
    r = min(max(r, 0.0), h - 1.0)
    c = min(max(c, 0.0), w - 1.0)
    r0 = min(int(r), h - 2)  # r >= 0: int() is the floor
    c0 = min(int(c), w - 2)
    fr = r - r0
    fc = c - c0
    return (
        z[r0, c0] * (1 - fr) * (1 - fc)
        + z[r0, c0 + 1] * (1 - fr) * fc
        + z[r0 + 1, c0] * fr * (1 - fc)
        + z[r0 + 1, c0 + 1] * fr * fc
    )


@njit(cache=True)
def bilinear_many(z: NDArray[np.float64], r: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`bilinear` over 1-D arrays of equal length."""
    out = np.empty(r.shape[0])
    for k in range(r.shape[0]):
        out[k] = bilinear(z, r[k], c[k])
    return out
