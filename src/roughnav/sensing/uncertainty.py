"""Position uncertainty along a path: odometry drift and localization on landmarks.

The robot's position uncertainty is a disc of radius I around its position
(paper §3.1.3). Along a grid step A -> B of length d:

* drift: ``I'_B = I_A + k·d·Γ_B`` with ``Γ_B = Γ(B, I_A)`` the (dilated) cost;
* localization, where landmarks L_1..L_n are visible from B at sensor
  distances d_i: ``I_B = max(I_floor, F·I'_B)`` with
  ``F = Π_i (1 − sqrt(1 − d_i/d_max))``; elsewhere ``I_B = I'_B``.

The public functions are vectorised numpy; the path planner's compiled
kernel uses the ``_nb`` twins beside them, which compute the same formulas.

References
----------
Paper §3.1.3 "Position uncertainty" and §3.2.2 "Localization on landmarks".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav.params import param

__all__ = ["UncertaintyParams", "drift", "localization_factor", "localize"]


@dataclass(frozen=True)
class UncertaintyParams:
    """Knobs of the uncertainty model and of its bounds.

    Parameters
    ----------
    k : float
        Drift: growth of the uncertainty radius per metre travelled on
        Γ = 1 terrain [m/m]; on harder terrain the growth is ``k·Γ`` per metre.
    initial : float
        Uncertainty radius at the start [m].
    max : float
        ``I_max`` [m]: no search label is created with a larger uncertainty.
    goal_max : float
        ``I_goal_max`` [m] (<= ``max``): the goal counts as reached only with
        an uncertainty no larger than this.
    floor : float
        ``I_floor`` [m]: a localization never brings the radius below this
        (sensor accuracy).
    dilate_cost : bool
        True: the cost of a cell seen with uncertainty I is the max of Γ over
        the disc of radius I (Γ(P, I), paper §3.1.3). False: Γ(P, I) = Γ(P)
        (for tests and comparisons).
    epsilon : float
        Relative tolerance of the dominance test between search labels.

    Raises
    ------
    ValueError
        If a value is negative or not finite where it must be, or
        ``goal_max > max``, ``initial > max`` or ``floor > goal_max``.

    Examples
    --------
    >>> UncertaintyParams(k=0.05, initial=0.1, max=2.0, goal_max=1.0).goal_max
    1.0
    """

    k: float = param(0.05, unit="m/m", doc="drift: uncertainty growth per metre on Γ = 1 terrain", ge=0)
    initial: float = param(0.1, unit="m", doc="uncertainty radius at the start", ge=0)
    max: float = param(2.0, unit="m", doc="I_max: no search label with a larger uncertainty", ge=0)
    goal_max: float = param(1.0, unit="m", doc="I_goal_max: largest admissible uncertainty at the goal", ge=0)
    floor: float = param(0.0, unit="m", doc="I_floor: a localization never goes below this", ge=0)
    dilate_cost: bool = param(True, unit="", doc="Γ(P, I) = max of Γ within I of P (false: Γ(P))")
    epsilon: float = param(1e-9, unit="", doc="relative tolerance of the label dominance test", ge=0)

    def __post_init__(self) -> None:
        for name in ("k", "initial", "floor", "epsilon"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"UncertaintyParams.{name} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, name, v)
        for name in ("max", "goal_max"):
            v = float(getattr(self, name))
            if math.isnan(v) or v < 0.0:
                raise ValueError(f"UncertaintyParams.{name} must be >= 0 (inf allowed), got {v!r}")
            object.__setattr__(self, name, v)
        if self.goal_max > self.max:
            raise ValueError(f"UncertaintyParams.goal_max ({self.goal_max} m) must not exceed max ({self.max} m)")
        if self.initial > self.max:
            raise ValueError(f"UncertaintyParams.initial ({self.initial} m) must not exceed max ({self.max} m)")
        if self.floor > self.goal_max:
            raise ValueError(f"UncertaintyParams.floor ({self.floor} m) must not exceed goal_max ({self.goal_max} m)")
        if self.epsilon >= 1e-3:
            raise ValueError(
                f"UncertaintyParams.epsilon must be a small relative tolerance (< 1e-3), got {self.epsilon}"
            )
        object.__setattr__(self, "dilate_cost", bool(self.dilate_cost))
        if self.dilate_cost and math.isinf(self.max):
            # Γ(P, I) needs a dilation stack up to I_max: an unbounded one cannot be built
            raise ValueError(
                "UncertaintyParams.max must be finite when dilate_cost is True (the dilated cost "
                "Γ(P, I) is precomputed up to I_max); set dilate_cost=False for an unbounded I_max"
            )


def drift(uncertainty: ArrayLike, step: ArrayLike, gamma: ArrayLike, k: float) -> NDArray[np.float64]:
    """Uncertainty after a step without localization, ``I' = I + k·d·Γ``.

    Parameters
    ----------
    uncertainty : array_like
        Radius I_A before the step [m].
    step : array_like
        Step length d [m].
    gamma : array_like
        Cost Γ_B of the cell reached (>= 1) [-].
    k : float
        Drift per metre on Γ = 1 terrain [m/m].

    Returns
    -------
    ndarray
        ``I'_B`` [m], broadcast over the inputs.

    Examples
    --------
    >>> float(drift(0.1, 2.0, 1.5, 0.05))
    0.25
    """
    return np.asarray(uncertainty, dtype=np.float64) + k * np.asarray(step, dtype=np.float64) * np.asarray(
        gamma, dtype=np.float64
    )


def localization_factor(
    distances: ArrayLike | None, d_max: float, shape: tuple[int, ...] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Localization factor ``F = Π_i (1 − sqrt(1 − d_i/d_max))`` per cell.

    Parameters
    ----------
    distances : array_like of shape (n, ...) or None
        Sensor–landmark distance [m] of each landmark at each cell, NaN where
        the landmark is not visible. None or n = 0: no landmark.
    d_max : float
        Detection range D_max [m] of the sensor (> 0). Ratios ``d_i/d_max``
        are clipped to [0, 1].
    shape : tuple, optional
        Cell shape to use when ``distances`` is None or has no landmark.

    Returns
    -------
    factor : ndarray of shape (...)
        F in [0, 1]; 1 where no landmark is visible.
    localized : ndarray of bool of shape (...)
        True where at least one landmark is visible (a localization happens).

    Examples
    --------
    >>> f, loc = localization_factor([[[5.0, np.nan]], [[10.0, np.nan]]], 10.0)
    >>> np.round(f, 6).tolist(), loc.tolist()
    ([[0.292893, 1.0]], [[True, False]])
    """
    if distances is None:
        if shape is None:
            raise ValueError("localization_factor needs a shape when there are no distances")
        return np.ones(shape, dtype=np.float64), np.zeros(shape, dtype=bool)
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim < 1:
        raise ValueError("distances must have a leading landmark axis")
    if d.shape[0] == 0:
        cells = d.shape[1:] if shape is None else shape
        return np.ones(cells, dtype=np.float64), np.zeros(cells, dtype=bool)
    if not (math.isfinite(d_max) and d_max > 0.0):
        raise ValueError(f"d_max must be a positive finite distance in metres, got {d_max!r}")
    factor = np.ones(d.shape[1:], dtype=np.float64)
    localized = np.zeros(d.shape[1:], dtype=bool)
    for i in range(d.shape[0]):  # one whole-array pass per landmark, on its visible cells only
        visible = np.isfinite(d[i])
        ratio = np.clip(d[i][visible] / d_max, 0.0, 1.0)
        factor[visible] *= 1.0 - np.sqrt(1.0 - ratio)
        localized |= visible
    return factor, localized


def localize(
    uncertainty_prime: ArrayLike, factor: ArrayLike, localized: ArrayLike, floor: float = 0.0
) -> NDArray[np.float64]:
    """Uncertainty after the localization step of a cell.

    Parameters
    ----------
    uncertainty_prime : array_like
        ``I'_B`` [m], the radius after drift.
    factor : array_like
        Localization factor F at the cell (see :func:`localization_factor`).
    localized : array_like of bool
        Whether a landmark is visible at the cell.
    floor : float
        ``I_floor`` [m].

    Returns
    -------
    ndarray
        ``max(floor, F·I')`` where localized, ``I'`` elsewhere [m].

    Examples
    --------
    >>> localize([1.0, 1.0], [0.25, 0.25], [True, False], floor=0.0).tolist()
    [0.25, 1.0]
    """
    ip = np.asarray(uncertainty_prime, dtype=np.float64)
    f = np.asarray(factor, dtype=np.float64)
    return np.where(np.asarray(localized, dtype=bool), np.maximum(floor, f * ip), ip)


# ---------------------------------------------------------------------- compiled twins


@njit(cache=True, inline="always")
def _drift_nb(uncertainty: float, step: float, gamma: float, k: float) -> float:
    """Compiled twin of :func:`drift` for scalars."""
    return uncertainty + k * step * gamma


@njit(cache=True, inline="always")
def _localize_nb(uncertainty_prime: float, factor: float, localized: bool, floor: float) -> float:
    """Compiled twin of :func:`localize` for scalars."""
    if localized:
        v = factor * uncertainty_prime
        return v if v > floor else floor
    return uncertainty_prime
