"""The step model applied along a given cell sequence, without search.

:func:`evaluate_path` re-derives Γ, Π and I along any cell sequence (a
planned path, one read back from a file, one drawn by hand), so that a test
or a caller can check a path against the model alone. The kernels:
:func:`_evaluate_kernel` (the forward pass; the branch and bound also uses
it to check its first incumbent) and :func:`_path_gamma` (Γ paid on entering
each cell of a found path).

References
----------
Paper §3.1.3 (the uncertainty update along a step).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav._kernels.grid import step_length
from roughnav.planning.path.model import StepModel, _dilation, _fix_layers, _layer
from roughnav.planning.path.results import PathEvaluation
from roughnav.sensing.uncertainty import UncertaintyParams, _step_nb

__all__ = ["evaluate_path"]


def evaluate_path(
    cells: ArrayLike,
    cost: ArrayLike,
    resolution: float,
    distances: ArrayLike | None,
    d_max: float | None,
    uncertainty: UncertaintyParams,
    *,
    dilated: Any = None,
) -> PathEvaluation:
    """Re-derive Γ, Π and I along a cell sequence from the model alone.

    No search: the step model of :mod:`roughnav.sensing.uncertainty` is
    applied from the first cell (``I = initial``, ``Π = 0``) to the last.

    Parameters
    ----------
    cells : array_like of int of shape (N, 2)
        ``(row, col)`` of each cell.
    cost : array_like of shape (H, W)
        Cost Γ (``inf`` forbidden).
    resolution : float
        Cell size [m].
    distances : array_like of shape (n, H, W) or None
        Sensor–landmark distances [m], NaN where not visible.
    d_max : float or None
        Detection range [m] (required with distances).
    uncertainty : UncertaintyParams
    dilated : object, optional
        Prebuilt dilated cost, as in :func:`roughnav.planning.path.propagate`.

    Returns
    -------
    PathEvaluation

    Raises
    ------
    ValueError
        Without cells, with cells outside the grid, or on bad distances or a
        bad dilated cost.

    References
    ----------
    Paper §3.1.3.

    Examples
    --------
    >>> import numpy as np
    >>> ev = evaluate_path([(0, 0), (1, 1)], np.full((2, 2), 2.0), 1.0, None, None,
    ...                    UncertaintyParams(k=0.1, initial=0.0, dilate_cost=False))
    >>> round(float(ev.potential[-1]), 6), round(float(ev.uncertainty[-1]), 6)
    (2.828427, 0.282843)
    """
    c = np.ascontiguousarray(cost, dtype=np.float64)
    shape = (int(c.shape[0]), int(c.shape[1]))
    cl = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    if cl.shape[0] == 0:
        raise ValueError("evaluate_path needs at least one cell")
    if np.any((cl < 0) | (cl >= np.array(shape))):
        raise ValueError(f"cells outside the {shape[0]}x{shape[1]} grid")
    radii, stack = _dilation(c, float(resolution), uncertainty, dilated)
    fac, lfac, lclr, _ = _fix_layers(distances, d_max, shape, float(resolution), uncertainty)
    flat = cl[:, 0] * shape[1] + cl[:, 1]
    m = StepModel.of(shape, resolution, tuple(cl[0]), tuple(cl[-1]), uncertainty)
    gam, pot, unc, neighbours = _evaluate_kernel(stack, radii, m, flat, fac, lfac, lclr)
    valid = bool(neighbours and np.all(np.isfinite(gam[1:])) and np.all(unc <= uncertainty.max))
    return PathEvaluation(gamma=gam, potential=pot, uncertainty=unc, valid=valid)


@njit(cache=True)
def _evaluate_kernel(stack, radii, m, cells, fac, lfac, lclr):
    """The step model along the flat cell sequence ``cells``: ``(Γ, Π, I, all steps are 8-neighbour steps)``.

    ``fac``, ``lfac``, ``lclr``: the fix layers of :class:`~roughnav.planning.path.model.StepLayers`.
    """
    n = m.h * m.w
    w = m.w
    k = m.k
    i_floor = m.i_floor
    ncells = cells.shape[0]
    gam = np.empty(ncells)
    pot = np.empty(ncells)
    unc = np.empty(ncells)
    kk = _layer(radii, m.i_initial)
    gam[0] = np.inf if kk < 0 else stack[kk * n + cells[0]]
    pot[0] = 0.0
    unc[0] = m.i_initial
    neighbours = True
    for j in range(1, ncells):
        a = cells[j - 1]
        b = cells[j]
        dr = abs(b // w - a // w)
        dc = abs(b % w - a % w)
        if max(dr, dc) != 1:
            neighbours = False
        d = step_length(dr == 1 and dc == 1, m.resolution)
        kk = _layer(radii, unc[j - 1])
        g = np.inf if kk < 0 else stack[kk * n + b]
        gam[j] = g
        pot[j] = pot[j - 1] + d * g
        unc[j] = _step_nb(unc[j - 1], d, g, k, b, fac, lfac, lclr, i_floor, m.spacing)[0]
    return gam, pot, unc, neighbours


@njit(cache=True)
def _path_gamma(
    stack: NDArray[np.float64],
    radii: NDArray[np.float64],
    n: int,
    cells: NDArray[np.int64],
    unc: NDArray[np.float64],
    i_initial: float,
) -> NDArray[np.float64]:
    """Γ paid on entering each path cell: Γ(cell_j, I_{j-1}) (``n`` cells per layer of ``stack``)."""
    m = cells.shape[0]
    out = np.empty(m)
    for j in range(m):
        prev = i_initial if j == 0 else unc[j - 1]
        kk = _layer(radii, prev)
        out[j] = np.inf if kk < 0 else stack[kk * n + cells[j]]
    return out
