"""Growable arrays and the binary min-heap of the compiled searches.

The heap is two parallel arrays, ``keys`` (the priorities) and ``vals``
(what is queued: a label, a cell), and a size the caller keeps: no object,
so that a kernel can keep it in registers and grow the arrays itself with
:func:`grow` when they are full (:func:`heap_add` pushes and grows in one
call). Sifting moves a hole instead of swapping (one write per level).
Ties: a pushed key stops below an equal parent, and a pop moves the last
leaf down only past strictly smaller children, so two equal keys leave
the heap in an order that depends on the push history, never on chance;
the searches rely on that for reproducible paths.

The functions are generic over the dtypes (numba compiles one version per
combination): the path kernels use float64 keys and int32 values, the
trajectory search float64 and int64.

Changing a function here does not invalidate the numba caches of the kernels
that inline it (numba keys a cache on the caller's file): delete their
``__pycache__`` folders after such a change.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["grow", "heap_add", "heap_pop", "heap_push"]


@njit(cache=True)
def grow(a: NDArray[Any], n: int) -> NDArray[Any]:
    """A copy of ``a`` with room for ``n`` rows (``n >= len(a)``); rows past ``len(a)`` are uninitialised."""
    b = np.empty((n,) + a.shape[1:], dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True, inline="always")
def _put(keys: NDArray[Any], vals: NDArray[Any], i: int, key: Any, val: Any) -> None:
    """Write one entry (both arrays) at slot ``i``: a step of the hole that sifting moves."""
    keys[i] = key
    vals[i] = val


@njit(cache=True, inline="always")
def heap_push(keys: NDArray[Any], vals: NDArray[Any], size: int, key: Any, val: Any) -> None:
    """Insert ``(key, val)`` into the heap of ``size`` entries; the caller makes room and adds 1 to its size."""
    # sift up from the new leaf
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= key:
            break
        _put(keys, vals, i, keys[p], vals[p])
        i = p
    _put(keys, vals, i, key, val)


@njit(cache=True, inline="always")
def heap_add(keys: NDArray[Any], vals: NDArray[Any], size: int, key: Any, val: Any) -> tuple[Any, Any, int]:
    """:func:`heap_push`, first doubling the arrays when they are full; returns ``(keys, vals, size + 1)``."""
    if size == keys.shape[0]:
        keys = grow(keys, 2 * size)
        vals = grow(vals, 2 * size)
    heap_push(keys, vals, size, key, val)
    return keys, vals, size + 1


@njit(cache=True, inline="always")
def heap_pop(keys: NDArray[Any], vals: NDArray[Any], size: int) -> Any:
    """Remove the entry of the lowest key from the heap of ``size >= 1`` entries and return its value.

    The caller reads ``keys[0]`` first when it needs the key, and subtracts 1 from its size.
    """
    top = vals[0]
    size -= 1
    key = keys[size]
    val = vals[size]
    # sift the last leaf down from the root
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and keys[c + 1] < keys[c]:
            c += 1
        if keys[c] >= key:
            break
        _put(keys, vals, i, keys[c], vals[c])
        i = c
    _put(keys, vals, i, key, val)
    return top
