"""The step model as the compiled searches read it: scalar settings and per-cell layers.

Along a grid step A -> B of length d (paper §3.1.3; the formulas are in
:mod:`roughnav.sensing.uncertainty`): ``Γ_B = Γ(B, I_A)``,
``I'_B = I_A + k·d·Γ_B``, and in a visibility region ``I_B = F**n·I'_B``
bounded by the floor and by ``I'_B`` (n = d / fix spacing, or 1 per cell:
the one compiled update :func:`roughnav.sensing.uncertainty._step_nb`),
``Π_B = Π_A + d·Γ_B``. Every kernel of the path
planner takes this model in the same form:

* :class:`StepModel`: the scalar settings (grid, start, goal, k, the bounds
  on I), one NamedTuple;
* the dilated cost Γ(P, I) as ``radii`` (R,) ascending [m] and a flat
  ``stack`` (R·H·W,): ``Γ(P, I)`` is layer :func:`_layer` ``(radii, I)``,
  the smallest radius >= I (:func:`_dilation`);
* the localization factor F per cell (:func:`_factor_maps`), which the
  searches read as one flat array with 2.0 (> 1: no fix) where no landmark
  is visible, and, for the paper mode, a number per cell for the set of
  landmarks visible there (:func:`_region_ids`); for the conservative
  rule, each landmark's factor and region clearance (:func:`_fix_layers`).

Every search returns its solution as parent links; :func:`_chain` walks
them back from the last label to the start.

References
----------
Paper §3.1.2 (visibility regions), §3.1.3 (position uncertainty, dilated cost).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav.sensing.uncertainty import UncertaintyParams, localization_factor, region_clearance

__all__ = ["StepLayers", "StepModel"]


class StepModel(NamedTuple):
    """The scalar settings of one search, the one form in which the kernels take them.

    Build it with :meth:`of` (which fixes the types, so that numba compiles
    each kernel once).
    """

    h: int  # grid rows
    w: int  # grid columns
    resolution: float  # cell size [m]
    start: int  # flat index ``row*w + col`` of the start cell
    goal: int  # flat index of the goal cell
    k: float  # odometry drift per metre on easy terrain [-]
    i_initial: float  # I at the start [m]
    i_max: float  # largest I of any label [m]
    i_goal_max: float  # largest I at the goal [m]
    i_floor: float  # lowest I after a fix [m]
    epsilon: float  # relative tolerance of the dominance tests [-]
    spacing: float  # fix spacing [m]; <= 0: one fix per cell (the paper's rule)
    gap: float  # ε of the certified bound Π <= (1 + ε)·Π* of the exact search [-]; 0: exact
    exact_labels: float  # labels the exact search creates before the gap applies (UncertaintyParams.exact_label_count)

    @classmethod
    def of(
        cls,
        shape: tuple[int, int],
        resolution: float,
        start: tuple[int, int],
        goal: tuple[int, int],
        u: UncertaintyParams,
    ) -> StepModel:
        """The settings of a search on a grid of ``shape`` from cell ``start`` to cell ``goal``."""
        h, w = int(shape[0]), int(shape[1])
        return cls(
            h,
            w,
            float(resolution),
            int(start[0]) * w + int(start[1]),
            int(goal[0]) * w + int(goal[1]),
            float(u.k),
            float(u.initial),
            float(u.max),
            float(u.goal_max),
            float(u.floor),
            float(u.epsilon),
            float(u.spacing),
            float(u.gap),
            min(u.exact_label_count(h * w), float(np.iinfo(np.int32).max)),
        )


class StepLayers(NamedTuple):
    """The per-cell layers of one search, in the order the label search takes them first."""

    stack: NDArray[np.float64]  # Γ(P, I), flat (R·H·W,): layer kk of cell c at kk·H·W + c
    radii: NDArray[np.float64]  # the dilation radii (R,) ascending [m]
    fac: NDArray[np.float64]  # F per cell, flat; 2.0 (> 1: no fix) where no landmark is visible
    region: NDArray[np.int32]  # the paper mode's landmark-set number per cell (zeros(1) when unused)
    lfac: NDArray[np.float64]  # conservative rule: F of each landmark alone (n, cells); (0, 1) when unused
    lclr: NDArray[np.float64]  # conservative rule: region clearance [m] (n, cells), -1 outside; (0, 1) unused


@njit(cache=True, inline="always")
def _layer(radii: NDArray[np.float64], unc: float) -> int:
    """Index of the smallest dilation radius >= ``unc``; -1 beyond the last."""
    r = radii.shape[0]
    kk = 0
    while kk < r and radii[kk] < unc:
        kk += 1
    return kk if kk < r else -1


def _dilation(
    cost: NDArray[np.float64], resolution: float, uncertainty: UncertaintyParams, dilated: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(radii, flattened stack) of Γ(P, I); one layer of radius inf without dilation."""
    if not uncertainty.dilate_cost:
        return np.array([np.inf]), np.ascontiguousarray(cost, dtype=np.float64).reshape(-1)
    if dilated is None:
        from roughnav.cost.costmap import dilate_cost  # the dilated cost is the cost map's business

        if not math.isfinite(uncertainty.max):
            raise ValueError("a dilated cost needs a finite UncertaintyParams.max (or dilate_cost=False)")
        dilated = dilate_cost(cost, resolution, uncertainty.max)
    radii = np.ascontiguousarray(dilated.radii, dtype=np.float64)
    stack = np.ascontiguousarray(dilated.stack, dtype=np.float64)
    if stack.ndim != 3 or stack.shape[1:] != cost.shape or stack.shape[0] != radii.shape[0]:
        raise ValueError(
            f"dilated cost stack of shape {stack.shape} and radii {radii.shape} do not match the cost {cost.shape}"
        )
    return radii, stack.reshape(-1)


def _factor_maps(
    distances: ArrayLike | None, d_max: float | None, shape: tuple[int, int]
) -> tuple[NDArray[np.float64], NDArray[np.uint8], NDArray[np.float64] | None]:
    """Flat localization factor F, flat "a landmark is visible" flags, and the (n, H, W) distances (or None)."""
    if distances is None:
        f, loc = localization_factor(None, 1.0, shape)
        return f.reshape(-1), loc.reshape(-1).astype(np.uint8), None
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim == 2:
        d = d[None]
    if d.ndim != 3 or d.shape[1:] != shape:
        raise ValueError(f"distances must have shape (n_landmarks, {shape[0]}, {shape[1]}), got {d.shape}")
    if d.shape[0] > 0 and d_max is None:
        raise ValueError("d_max (the landmark detection range [m]) is required with distances")
    f, loc = localization_factor(d, 1.0 if d_max is None else float(d_max), shape)
    return f.reshape(-1), loc.reshape(-1).astype(np.uint8), d


def _fix_layers(
    distances: ArrayLike | None,
    d_max: float | None,
    shape: tuple[int, int],
    resolution: float,
    uncertainty: UncertaintyParams,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """``(fac, lfac, lclr, d)``: the fix layers of the searches (see :class:`StepLayers`).

    ``fac`` is F per cell with 2.0 where no landmark is visible; ``lfac`` and
    ``lclr`` are filled only for the conservative rule (else shape (0, 1));
    ``d`` the (n, H, W) distances or None.
    """
    factor, localized, d = _factor_maps(distances, d_max, shape)
    fac = np.where(localized != 0, factor, 2.0)  # > 1: no landmark visible
    lfac = np.zeros((0, 1))
    lclr = np.zeros((0, 1))
    if uncertainty.conservative and d is not None and d.shape[0] > 0:
        n = shape[0] * shape[1]
        dmax = 1.0 if d_max is None else float(d_max)
        lfac = np.stack([localization_factor(d[i : i + 1], dmax, shape)[0].reshape(-1) for i in range(d.shape[0])])
        lclr = np.ascontiguousarray(region_clearance(np.isfinite(d), resolution).reshape(d.shape[0], n))
    return fac, lfac, lclr, d


def _region_ids(d: NDArray[np.float64] | None, shape: tuple[int, int]) -> NDArray[np.int32]:
    """Per cell, a number for the set of landmarks visible there (0: none)."""
    n = shape[0] * shape[1]
    if d is None or d.shape[0] == 0:
        return np.zeros(n, dtype=np.int32)
    if d.shape[0] <= 30:
        # the bit set itself (bit i: landmark i visible); only equality and 0 matter
        bits = np.zeros(n, dtype=np.int32)
        for i in range(d.shape[0]):  # loop over landmarks, whole-array per landmark
            bits |= np.isfinite(d[i].reshape(-1)).astype(np.int32) << i
        return bits
    packed = np.packbits(np.isfinite(d.reshape(d.shape[0], -1)), axis=0)  # (ceil(n/8), cells)
    _, inverse = np.unique(packed.T, axis=0, return_inverse=True)
    ids = np.asarray(inverse, dtype=np.int32).reshape(-1)
    none = ids[np.flatnonzero(~packed.any(axis=0))[:1]]
    if none.size:  # renumber so that 0 means "no landmark"
        ids = np.where(ids == none[0], -1, ids) + 1
    else:
        ids = ids + 1
    return ids.astype(np.int32)


@njit(cache=True)
def _chain(parent: NDArray[np.int32], last: int, limit: int) -> NDArray[np.int64]:
    """The indices from a root (parent -1) to ``last`` along ``parent``, root first.

    Empty when the walk takes more than ``limit`` steps (parent links that
    were overwritten after a child was set can form a cycle).
    """
    m = 0
    node = last
    while node >= 0 and m <= limit:
        m += 1
        node = parent[node]
    if m > limit:
        return np.empty(0, dtype=np.int64)
    chain = np.empty(m, dtype=np.int64)
    node = last
    for j in range(m - 1, -1, -1):
        chain[j] = node
        node = parent[node]
    return chain
