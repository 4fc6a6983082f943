"""Position uncertainty along a path: odometry drift and localization on landmarks.

The robot's position uncertainty is a disc of radius I around its position
(paper §3.1.3). Along a grid step A -> B of length d:

* drift: ``I'_B = I_A + k·d·Γ_B`` with ``Γ_B = Γ(B, I_A)`` the (dilated) cost;
* localization, where landmarks L_1..L_n are visible from B at sensor
  distances d_i, with ``F = Π_i (1 − sqrt(1 − d_i/d_max))`` the factor of
  one fix (paper §3.2.2); elsewhere ``I_B = I'_B``. Two rules
  (:attr:`UncertaintyParams.localization`):

  - ``"distance"`` (default): the sensor delivers one fix per
    ``fix_spacing`` metres of travel while a landmark is visible, so a step
    of d metres carries ``n = d / fix_spacing`` fixes:
    ``I_B = min(I'_B, max(I_floor, F**n · I'_B))``. The product of
    ``F**(d/s)`` over the steps of a stretch of length l is ``F**(l/s)``
    on any grid: the uncertainty after a region does not depend on the cell
    size (up to the discretisation of l);
  - ``"per_cell"``: the paper's rule, one fix per cell entered,
    ``I_B = min(I'_B, max(I_floor, F · I'_B))``; its effect compounds with
    the number of cells crossed, so it depends on the grid.

  Under both rules a fix never raises the uncertainty (the ``min``): a
  sensor of accuracy ``I_floor`` cannot make worse a position already known
  better than that. So ``initial < floor`` is allowed: it means the start is
  known better than the sensor measures, and fixes leave such an I as it is
  until drift has grown it above the floor;
* conservative localization (:attr:`UncertaintyParams.conservative`): the
  robot may be anywhere within I'_B of B, so a landmark's fix counts only
  where its visibility region covers that whole disc: ``e_i(B) >= I'_B``
  with ``e_i`` the distance from B to the nearest cell outside the region
  (:func:`region_clearance`). The factor is then the product over the
  landmarks whose fix counts, a non-increasing function of I'_B, so I_B
  stays a non-decreasing function of I_A (what the searches rely on).

The public functions are vectorised numpy; the path planner's compiled
kernels use the ``_nb`` twins beside them (one step update,
:func:`_step_nb`), which compute the same formulas; :func:`localize` and
:func:`step_uncertainty` are the numpy twins for callers outside the search.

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

__all__ = [
    "LOCALIZATION_RULES",
    "UncertaintyParams",
    "drift",
    "fixes_per_step",
    "localization_factor",
    "localize",
    "region_clearance",
    "step_uncertainty",
]

#: The localization rules of :attr:`UncertaintyParams.localization`.
LOCALIZATION_RULES = ("distance", "per_cell")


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
        (sensor accuracy), nor raises a radius already below it: ``initial``
        may be below ``floor`` (the start is known better than the sensor
        measures; fixes leave it until drift grows it past the floor).
    dilate_cost : bool
        True: the cost of a cell seen with uncertainty I is the max of Γ over
        the disc of radius I (Γ(P, I), paper §3.1.3). False: Γ(P, I) = Γ(P)
        (for tests and comparisons).
    epsilon : float
        Relative tolerance of the dominance test between search labels.
    localization : {"distance", "per_cell"}
        ``"distance"``: one fix per ``fix_spacing`` metres travelled while a
        landmark is visible (the same after a stretch of region on any grid);
        ``"per_cell"``: the paper's one fix per cell entered (grid-dependent).
    fix_spacing : float
        The sensor's fix rate over travel [m]: distance travelled between two
        independent fixes in ``"distance"`` mode (> 0; it belongs to the
        sensor, and lives here beside the rule that uses it). Default 0.25 m:
        a LAMA-like rover drives 0.1-0.2 m/s and a pan-tilt camera gives a
        usable fix about every 2 s, one per 0.2-0.4 m. Fixes closer than
        that see the landmark from nearly the same geometry, so their errors
        are correlated: counting each 0.1 m cell as an independent fix (the
        paper's rule on a 0.1 m grid) over-trusts the sensor. A spacing of
        the rover's length (~1 m) would be more cautious still. Not used by
        ``"per_cell"``.
    conservative : bool
        Count a landmark's fix at a cell only where its visibility region
        covers the whole uncertainty disc (radius I' after drift) around it.
    gap : float
        ε of the ``"exact"`` search's certified bound [-]: past its first
        ``exact_labels_per_cell`` labels per cell, the branch and bound drops a
        label that cannot beat the best known path by more than the factor
        1 + ε, so the path found has Π <= (1 + ε)·Π*, Π* the optimum
        (``Wavefront.lower_bound`` and ``Wavefront.certified_ratio`` report the
        ratio reached: 1.0 when the search ended within its exact labels).
        Default 0.05. 0: the optimum itself, whatever the labels it takes.
    exact_labels : float
        Labels the ``"exact"`` search creates with no gap, at least [-]: the
        gap applies only past ``max(exact_labels, exact_labels_per_cell ×
        cells)`` labels. The default, 131 072 (a second or two of search),
        lets a small problem end exact (the single-landmark example
        takes 0.1 M labels). ``inf``: the gap never applies (as ``gap = 0``).
    exact_labels_per_cell : float
        Labels per cell of the map [-] the exact phase may create beyond
        ``exact_labels``. The default, 0.02, keeps it to a small part of the
        time of one pass over the map at site scale (a label costs several
        times a cell of a Dijkstra pass). Both 0: the gap applies from the
        first label.

    Raises
    ------
    ValueError
        If a value is negative or not finite where it must be, or
        ``goal_max > max``, ``initial > max`` or ``floor > goal_max``, an
        unknown ``localization`` or a ``fix_spacing`` that is not > 0.

    Examples
    --------
    >>> UncertaintyParams(k=0.05, initial=0.1, max=2.0, goal_max=1.0).goal_max
    1.0
    """

    k: float = param(0.05, unit="m/m", doc="drift: uncertainty growth per metre on Γ = 1 terrain", ge=0, le=10)
    initial: float = param(0.1, unit="m", doc="uncertainty radius at the start", ge=0, le=1000)
    max: float = param(2.0, unit="m", doc="I_max: no search label with a larger uncertainty", ge=0, le=1000)
    goal_max: float = param(1.0, unit="m", doc="I_goal_max: largest admissible uncertainty at the goal", ge=0, le=1000)
    floor: float = param(
        0.0,
        unit="m",
        doc="I_floor: a localization never goes below this (nor lifts an I already below it)",
        ge=0,
        le=1000,
    )
    dilate_cost: bool = param(True, unit="", doc="Γ(P, I) = max of Γ within I of P (false: Γ(P))")
    epsilon: float = param(1e-9, unit="", doc="relative tolerance of the label dominance test", ge=0, le=1)
    localization: str = param(
        "distance",
        unit="",
        doc='fix rule: "distance" (one fix per fix_spacing of travel in a region) or "per_cell" (paper: one per cell)',
        choices=LOCALIZATION_RULES,
    )
    fix_spacing: float = param(
        0.25, unit="m", doc="the sensor's fix rate over travel: metres between two independent fixes", gt=0, le=5000
    )
    conservative: bool = param(
        False, unit="", doc="a fix counts only where the region covers the whole uncertainty disc"
    )
    gap: float = param(
        0.05,
        unit="",
        doc="ε of the certified bound Π <= (1 + ε)·Π* of the exact search past its exact labels (0: the optimum)",
        ge=0,
    )
    exact_labels: float = param(
        131072.0,
        unit="",
        doc="labels the exact search creates at least before the gap applies (inf: never)",
        ge=0,
    )
    exact_labels_per_cell: float = param(
        0.02,
        unit="",
        doc="labels per map cell the exact search creates before the gap applies, when more than exact_labels",
        ge=0,
    )

    def __post_init__(self) -> None:
        for name in ("k", "initial", "floor", "epsilon", "gap"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"UncertaintyParams.{name} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, name, v)
        for name in ("max", "goal_max", "exact_labels", "exact_labels_per_cell"):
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
        object.__setattr__(self, "conservative", bool(self.conservative))
        if self.localization not in LOCALIZATION_RULES:
            raise ValueError(
                f"UncertaintyParams.localization must be one of {LOCALIZATION_RULES}, got {self.localization!r}"
            )
        sp = float(self.fix_spacing)
        if not (math.isfinite(sp) and sp > 0.0):
            raise ValueError(f"UncertaintyParams.fix_spacing must be a finite distance > 0 in metres, got {sp!r}")
        object.__setattr__(self, "fix_spacing", sp)
        if self.dilate_cost and math.isinf(self.max):
            # Γ(P, I) needs a dilation stack up to I_max: an unbounded one cannot be built
            raise ValueError(
                "UncertaintyParams.max must be finite when dilate_cost is True (the dilated cost "
                "Γ(P, I) is precomputed up to I_max); set dilate_cost=False for an unbounded I_max"
            )

    def exact_label_count(self, cells: int) -> float:
        """Labels the exact search creates before the gap applies on a map of ``cells`` cells [-].

        ``max(exact_labels, exact_labels_per_cell × cells)``; inf when there is no gap.

        Examples
        --------
        >>> UncertaintyParams().exact_label_count(4096 * 4096)
        335544.32
        >>> UncertaintyParams(gap=0.0).exact_label_count(100)
        inf
        """
        if self.gap <= 0.0:
            return math.inf
        return max(self.exact_labels, self.exact_labels_per_cell * cells)

    @property
    def spacing(self) -> float:
        """The fix spacing the step update takes [m]: ``fix_spacing``, or 0 for ``"per_cell"``."""
        return self.fix_spacing if self.localization == "distance" else 0.0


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
    distances: ArrayLike | None,
    d_max: float,
    shape: tuple[int, ...] | None = None,
    *,
    clearance: ArrayLike | None = None,
    uncertainty_prime: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Localization factor ``F = Π_i (1 − sqrt(1 − d_i/d_max))`` of one fix per cell.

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
    clearance : array_like of shape (n, ...), optional
        Conservative localization: each landmark's :func:`region_clearance`
        [m]; landmark i counts at a cell only where ``clearance[i] >=
        uncertainty_prime`` (its region covers the whole uncertainty disc).
    uncertainty_prime : array_like, optional
        ``I'`` [m] per cell (broadcast), required with ``clearance``.

    Returns
    -------
    factor : ndarray of shape (...)
        F in [0, 1]; 1 where no landmark is visible (or counts).
    localized : ndarray of bool of shape (...)
        True where at least one landmark is visible (and counts): a
        localization happens.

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
    counts = np.isfinite(d)
    if clearance is not None:
        if uncertainty_prime is None:
            raise ValueError("localization_factor needs uncertainty_prime with a clearance")
        clr = np.asarray(clearance, dtype=np.float64)
        if clr.shape != d.shape:
            raise ValueError(f"clearance of shape {clr.shape} does not match the distances {d.shape}")
        counts &= clr >= np.asarray(uncertainty_prime, dtype=np.float64)
    factor = np.ones(d.shape[1:], dtype=np.float64)
    localized = np.zeros(d.shape[1:], dtype=bool)
    for i in range(d.shape[0]):  # one whole-array pass per landmark, on its counted cells only
        visible = counts[i]
        ratio = np.clip(d[i][visible] / d_max, 0.0, 1.0)
        factor[visible] *= 1.0 - np.sqrt(1.0 - ratio)
        localized |= visible
    return factor, localized


def region_clearance(visible: ArrayLike, resolution: float) -> NDArray[np.float64]:
    """Distance from each cell of a visibility region to the nearest cell outside it.

    The conservative localization counts a landmark's fix at a cell only
    where this clearance is at least the uncertainty radius I' there: every
    position the robot may be at (the disc of radius I') then sees the
    landmark. Cells beyond the grid's edge count as inside.

    Parameters
    ----------
    visible : array_like of bool of shape (..., H, W)
        The region's cells (one mask, or a stack of masks).
    resolution : float
        Cell size [m] (> 0).

    Returns
    -------
    ndarray of float of shape (..., H, W)
        Clearance [m] (>= resolution) in the region, -1 outside.

    Examples
    --------
    >>> region_clearance([[False, True, True, True]], 0.5).tolist()
    [[-1.0, 0.5, 1.0, 1.5]]
    """
    from scipy import ndimage

    v = np.asarray(visible, dtype=bool)
    res = float(resolution)
    if not (math.isfinite(res) and res > 0.0):
        raise ValueError(f"resolution must be a positive number of metres, got {resolution!r}")
    if v.ndim < 2:
        raise ValueError(f"visible must have at least 2 dimensions (H, W), got shape {v.shape}")
    out = np.full(v.shape, -1.0)
    flat_v = v.reshape(-1, *v.shape[-2:])
    flat_o = out.reshape(-1, *v.shape[-2:])
    for i in range(flat_v.shape[0]):  # one whole-array transform per region
        if flat_v[i].all():
            flat_o[i] = np.inf
        elif flat_v[i].any():
            edt = np.asarray(ndimage.distance_transform_edt(flat_v[i], sampling=res), dtype=np.float64)
            flat_o[i] = np.where(flat_v[i], edt, -1.0)
    return out


def fixes_per_step(step: ArrayLike, spacing: float) -> NDArray[np.float64]:
    """Number of fixes ``n`` a step of length d carries: ``d / spacing``, or 1 per cell when ``spacing <= 0``.

    Parameters
    ----------
    step : array_like
        Step length d [m].
    spacing : float
        Fix spacing [m] (:attr:`UncertaintyParams.spacing`; <= 0: per cell).

    Returns
    -------
    ndarray
        n [-] (fractional in distance mode).

    Examples
    --------
    >>> fixes_per_step([0.1, 0.2], 0.4).tolist(), fixes_per_step(0.1, 0.0).tolist()
    ([0.25, 0.5], 1.0)
    """
    d = np.asarray(step, dtype=np.float64)
    return d / spacing if spacing > 0.0 else np.ones_like(d)


def localize(
    uncertainty_prime: ArrayLike,
    factor: ArrayLike,
    localized: ArrayLike,
    floor: float = 0.0,
    *,
    step: ArrayLike = 1.0,
    spacing: float = 0.0,
) -> NDArray[np.float64]:
    """Uncertainty after the localization of one step (never above the incoming I').

    Parameters
    ----------
    uncertainty_prime : array_like
        ``I'_B`` [m], the radius after drift.
    factor : array_like
        Localization factor F of one fix at the cell (see
        :func:`localization_factor`).
    localized : array_like of bool
        Whether a landmark is visible at the cell.
    floor : float
        ``I_floor`` [m].
    step : array_like
        Step length d [m] (used when ``spacing > 0``).
    spacing : float
        Fix spacing [m]: ``d / spacing`` fixes in the step; <= 0 (default):
        one fix per cell, the paper's rule.

    Returns
    -------
    ndarray
        ``min(I', max(floor, F**n · I'))`` where localized (n from
        :func:`fixes_per_step`), ``I'`` elsewhere [m].

    Examples
    --------
    >>> localize([1.0, 1.0], [0.25, 0.25], [True, False], floor=0.0).tolist()
    [0.25, 1.0]
    >>> localize([1.0, 0.04], [0.25, 0.5], [True, True], floor=0.1, step=0.5, spacing=1.0).tolist()
    [0.5, 0.04]
    """
    ip = np.asarray(uncertainty_prime, dtype=np.float64)
    f = np.asarray(factor, dtype=np.float64)
    if spacing > 0.0:
        f = f ** fixes_per_step(step, spacing)
    fixed = np.minimum(ip, np.maximum(floor, f * ip))
    return np.where(np.asarray(localized, dtype=bool), fixed, ip)


def step_uncertainty(
    uncertainty: ArrayLike,
    step: ArrayLike,
    gamma: ArrayLike,
    factor: ArrayLike,
    localized: ArrayLike,
    params: UncertaintyParams,
) -> NDArray[np.float64]:
    """The whole step update ``I_A -> I_B`` of the model (drift, then the fixes of the step).

    The numpy twin of the path planner's compiled step: for a sequence of
    poses (e.g. a trajectory), with F and the visibility found there.

    Parameters
    ----------
    uncertainty : array_like
        ``I_A`` [m] before the step.
    step : array_like
        Step length d [m].
    gamma : array_like
        Cost Γ_B paid on the step [-].
    factor : array_like
        F of one fix at B (:func:`localization_factor`; for the conservative
        rule, computed with the clearance and ``I'`` of :func:`drift`).
    localized : array_like of bool
        Whether a fix happens at B.
    params : UncertaintyParams
        ``k``, ``floor`` and the rule (``localization``, ``fix_spacing``).

    Returns
    -------
    ndarray
        ``I_B`` [m].

    Examples
    --------
    >>> u = UncertaintyParams(k=0.1, initial=0.1, fix_spacing=0.5)
    >>> round(float(step_uncertainty(0.5, 0.25, 2.0, 0.25, True, u)), 6)
    0.275
    """
    ip = drift(uncertainty, step, gamma, params.k)
    return localize(ip, factor, localized, params.floor, step=step, spacing=params.spacing)


# ---------------------------------------------------------------------- compiled twins


@njit(cache=True, inline="always")
def _drift_nb(uncertainty: float, step: float, gamma: float, k: float) -> float:
    """Compiled twin of :func:`drift` for scalars."""
    return uncertainty + k * step * gamma


@njit(cache=True, inline="always")
def _fix_nb(
    uncertainty_prime: float, step: float, factor: float, localized: bool, floor: float, spacing: float
) -> float:
    """Compiled twin of :func:`localize` for scalars (``spacing <= 0``: one fix per cell)."""
    if not localized:
        return uncertainty_prime
    f = factor ** (step / spacing) if spacing > 0.0 else factor
    v = f * uncertainty_prime
    if v < floor:
        v = floor
    return v if v < uncertainty_prime else uncertainty_prime


@njit(cache=True, inline="always")
def _fix_factor_nb(fac, lfac, lclr, b: int, uncertainty_prime: float) -> float:
    """F of one fix at flat cell ``b`` for ``I'`` (> 1: no fix).

    ``fac``: F per cell (2.0 where no landmark is visible). Conservative
    rule: ``lfac`` (n, cells) the factor of each landmark alone (1 where not
    visible) and ``lclr`` (n, cells) its region's clearance [m] (-1 outside);
    landmark i counts where ``lclr[i, b] >= I'``. Without them (n = 0):
    ``fac[b]``.
    """
    n = lfac.shape[0]
    if n == 0:
        return fac[b]
    f = 1.0
    any_fix = False
    for i in range(n):
        if lclr[i, b] >= uncertainty_prime:
            f *= lfac[i, b]
            any_fix = True
    return f if any_fix else 2.0


@njit(cache=True, inline="always")
def _step_nb(i_a, d, gamma, k, b, fac, lfac, lclr, floor, spacing):
    """The step update of every path kernel: ``(I_B, a fix happened)`` after a step A -> B.

    Drift ``I' = I_A + k·d·Γ_B`` (:func:`_drift_nb`), the factor of a fix
    at B for that I' (:func:`_fix_factor_nb`), then the fixes of the step
    (:func:`_fix_nb`, ``d / spacing`` of them, or one when ``spacing <= 0``).
    Non-decreasing in ``I_A`` (for a Γ_B non-decreasing in I_A).
    """
    ip = _drift_nb(i_a, d, gamma, k)
    f = _fix_factor_nb(fac, lfac, lclr, b, ip)
    loc = f <= 1.0
    return _fix_nb(ip, d, f, loc, floor, spacing), loc
