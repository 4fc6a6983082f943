"""Cost terms: the cost Γ of a cell composed in numpy from the fitted-plane layers (paper §3.1.1).

The cost of a cell is

    Γ = 1 + Σ_t term_t(plane, params),

and Γ = inf (forbidden) where any term says the cell is not admissible, or
where the disc CD is not wholly inside the map on known terrain (the sum
starts from ``PlaneFit.base_cost``: 1 there, inf elsewhere). The built-in terms are the slope term
``w_s·σ/σ_max`` (admissible while σ <= σ_max) and the roughness term
``w_r·ρ/ρ_max`` (admissible while ρ <= ρ_max).

Adding a term
-------------
A term is one function ``term(plane, params) -> (value, admissible)``:
``plane`` is the :class:`~roughnav.cost.plane.PlaneFit` of the terrain,
``params`` the :class:`~roughnav.cost.costmap.CostParams`; ``value`` is a
float array of the layers' shape added to the cost, ``admissible`` a boolean
array of that shape (or None: the term never forbids a cell). The cost is
composed band of rows by band of rows, so ``plane`` may hold only the rows
``plane.rows`` of the map: a term with a layer of its own returns
``layer[plane.rows]``. Give its parameter a field of
``CostParams`` (declared with :func:`roughnav.params.param`, so that the
problem-file key and its documentation follow), and list the term in
:data:`DEFAULT_TERMS`; or pass ``terms=DEFAULT_TERMS + (CostTerm("mine",
fn),)`` to :func:`~roughnav.cost.costmap.cost_map`.

The terms are added in their order, starting from 1.0, with the same
floating-point operations as the formula above, so the cost is reproducible
to the last bit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from roughnav.cost.plane import PlaneFit

if TYPE_CHECKING:
    from roughnav.cost.costmap import CostParams

__all__ = ["DEFAULT_TERMS", "CostTerm", "TermFunction", "compose_cost", "limited_ratio", "roughness_term", "slope_term"]

#: A cost term: ``(plane, params) -> (value, admissible or None)``, arrays of shape (H, W).
TermFunction = Callable[[PlaneFit, "CostParams"], tuple[NDArray[np.float64], NDArray[np.bool_] | None]]


class CostTerm(NamedTuple):
    """One named term of the cost.

    Attributes
    ----------
    name : str
        Short name (for messages and listings).
    function : TermFunction
        ``(plane, params) -> (value, admissible)``; see the module docstring.
    """

    name: str
    function: TermFunction


def limited_ratio(
    layer: NDArray[np.float64], weight: float, limit: float
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The term ``weight·layer/limit``, admissible where ``layer <= limit`` (the shape of both paper terms).

    Parameters
    ----------
    layer : ndarray of shape (H, W)
        A fitted-plane layer (in the unit of ``limit``; NaN where no plane).
    weight : float
        Weight of the term (dimensionless).
    limit : float
        Largest admissible value of the layer (same unit as ``layer``).

    Returns
    -------
    value : ndarray of shape (H, W)
        ``weight * layer / limit`` (dimensionless).
    admissible : ndarray of bool, shape (H, W)
        ``layer <= limit`` (False where the layer is NaN).
    """
    value = np.multiply(layer, weight)  # weight·layer (the product is exact-commutative), then / limit in place
    np.divide(value, limit, out=value)
    return value, np.less_equal(layer, limit)


def slope_term(plane: PlaneFit, params: CostParams) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The slope term ``w_s·σ/σ_max`` (σ [rad], weight ``w_slope``), admissible where σ <= σ_max [rad]."""
    return limited_ratio(plane.slope, params.w_slope, params.slope_max)


def roughness_term(plane: PlaneFit, params: CostParams) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The roughness term ``w_r·ρ/ρ_max`` (ρ [m], weight ``w_roughness``), admissible where ρ <= ρ_max [m]."""
    return limited_ratio(plane.roughness, params.w_roughness, params.roughness_max)


#: The terms of the paper's cost, in the order they are added.
DEFAULT_TERMS: tuple[CostTerm, ...] = (
    CostTerm("slope", slope_term),
    CostTerm("roughness", roughness_term),
)


#: Cells per band of rows composed together (the band's layers stay in the processor's cache).
_BAND_CELLS = 1 << 15


def compose_cost(plane: PlaneFit, params: CostParams, terms: Sequence[CostTerm] = DEFAULT_TERMS) -> NDArray[np.float64]:
    """The cost Γ = 1 + Σ terms, inf where a term forbids the cell or the disc is not full.

    The map is composed band of rows by band of rows (each term is called
    with :meth:`PlaneFit.band` views, ``plane.rows`` telling which rows), so
    that the terms' intermediate arrays stay in cache.

    Parameters
    ----------
    plane : PlaneFit
        The fitted-plane layers of the whole terrain.
    params : CostParams
        Limits [rad, m] and weights (dimensionless) the terms read.
    terms : sequence of CostTerm
        The terms, added in this order (default: :data:`DEFAULT_TERMS`).

    Returns
    -------
    ndarray of shape (H, W)
        Γ >= 1 where admissible, inf elsewhere.
    """
    h, w = plane.slope.shape
    cost = np.empty((h, w))
    step = max(1, _BAND_CELLS // max(w, 1))
    for r0 in range(0, h, step):
        r1 = min(h, r0 + step)
        _compose_band(plane.band(r0, r1), params, terms, cost[r0:r1])
    return cost


def _compose_band(band: PlaneFit, params: CostParams, terms: Sequence[CostTerm], out: NDArray[np.float64]) -> None:
    """Γ of one band of rows into ``out``: the base cost (1 or inf) + the terms in order, inf where not admissible."""
    ok: NDArray[np.bool_] | None = None
    if not terms:
        np.copyto(out, band.base_cost)
    for k, term in enumerate(terms):
        value, admissible = term.function(band, params)
        if k == 0:
            np.add(band.base_cost, value, out=out)  # 1 + the first term (the sum is commutative to the bit) ...
        else:
            np.add(out, value, out=out)  # ... + the next ones, in order
        if admissible is not None:
            ok = np.array(admissible, dtype=np.bool_) if ok is None else np.logical_and(ok, admissible, out=ok)
    if ok is not None:
        np.copyto(out, np.inf, where=~ok)
