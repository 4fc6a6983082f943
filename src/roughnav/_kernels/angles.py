"""The one angle wrap to [-π, π).

``wrap(a) = (a + π) mod 2π − π`` with the floored modulo (Python's and
numpy's ``%``: the result takes the sign of 2π). π and −π both give −π.
That formula alone gives +π for the few doubles just below −π (and their
translates by multiples of 2π), where ``a + π`` is a tiny negative number
and ``mod 2π`` rounds up to 2π; :func:`wrap` maps those to −π as well, so
the result is always in ``[-π, π)``. NaN and ±inf give NaN.

Works on a float and, element-wise, on an array (one numba version each).

Changing the function does not invalidate the numba caches of the kernels
that inline it (numba keys a cache on the caller's file): delete their
``__pycache__`` folders after such a change.
"""

from __future__ import annotations

import math
from typing import Any

from numba import njit

__all__ = ["wrap"]


@njit(cache=True, inline="always")
def wrap(a: Any) -> Any:
    """Angle(s) ``a`` [rad] wrapped to ``[-π, π)``."""
    t = (a + math.pi) % (2.0 * math.pi) - math.pi
    # 2π - π = π exactly: only there does the formula reach π; move it to −π (NaN stays NaN)
    return t - (t >= math.pi) * (2.0 * math.pi)
