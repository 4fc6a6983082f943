"""The binary min-heap of the trajectory planner's searches (compiled).

Keys ``hf`` (float64) and values ``hid`` (int64) in two arrays of a fixed
capacity; ties are broken by the heap's sift order, which the potential
(:mod:`~roughnav.planning.trajectory.area`) and the lattice A*
(:mod:`~roughnav.planning.trajectory.search`) both rely on for their
reproducible results.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def _hpush(hf, hid, size, f, v):  # pragma: no cover - compiled
    i = size
    hf[i] = f
    hid[i] = v
    while i > 0:
        p = (i - 1) >> 1
        if hf[p] <= hf[i]:
            break
        hf[p], hf[i] = hf[i], hf[p]
        hid[p], hid[i] = hid[i], hid[p]
        i = p
    return size + 1


@njit(cache=True)
def _hpop(hf, hid, size):  # pragma: no cover - compiled
    """Remove the top; the caller reads hf[0], hid[0] first. Returns the new size."""
    size -= 1
    hf[0] = hf[size]
    hid[0] = hid[size]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= size:
            break
        b = a + 1
        c = a
        if b < size and hf[b] < hf[a]:
            c = b
        if hf[i] <= hf[c]:
            break
        hf[c], hf[i] = hf[i], hf[c]
        hid[c], hid[i] = hid[i], hid[c]
        i = c
    return size
