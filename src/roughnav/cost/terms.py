"""Cost terms: the cost Γ of a cell composed in numpy from the fitted-plane layers (paper §3.1.1).

The cost of a cell is

    Γ = 1 + Σ_t term_t(plane, params),

and Γ = inf (forbidden) where any term says the cell is not admissible, or
where the disc CD is not wholly inside the map on known terrain
(``PlaneFit.disc_full``). The built-in terms are the slope term
``w_s·σ/σ_max`` (admissible while σ <= σ_max) and the roughness term
``w_r·ρ/ρ_max`` (admissible while ρ <= ρ_max).

Adding a term
-------------
A term is one function ``term(plane, params) -> (value, admissible)``:
``plane`` is the :class:`~roughnav.cost.plane.PlaneFit` of the terrain,
``params`` the :class:`~roughnav.cost.costmap.CostParams`; ``value`` is an
(H, W) float array added to the cost, ``admissible`` an (H, W) boolean array
(or None: the term never forbids a cell). Give its parameter a field of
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

__all__ = ["DEFAULT_TERMS", "CostTerm", "TermFunction", "compose_cost", "roughness_term", "slope_term"]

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


def slope_term(plane: PlaneFit, params: CostParams) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The slope term ``w_s·σ/σ_max``, admissible where σ <= σ_max.

    Parameters
    ----------
    plane : PlaneFit
        The fitted-plane layers (slope in rad).
    params : CostParams
        ``w_slope`` (dimensionless) and ``slope_max`` [rad].

    Returns
    -------
    value : ndarray of shape (H, W)
        The term (dimensionless; NaN where no plane was fitted).
    admissible : ndarray of bool, shape (H, W)
        σ <= σ_max (False where no plane was fitted).
    """
    return params.w_slope * plane.slope / params.slope_max, plane.slope <= params.slope_max


def roughness_term(plane: PlaneFit, params: CostParams) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The roughness term ``w_r·ρ/ρ_max``, admissible where ρ <= ρ_max.

    Parameters
    ----------
    plane : PlaneFit
        The fitted-plane layers (roughness in m).
    params : CostParams
        ``w_roughness`` (dimensionless) and ``roughness_max`` [m].

    Returns
    -------
    value : ndarray of shape (H, W)
        The term (dimensionless; NaN where no plane was fitted).
    admissible : ndarray of bool, shape (H, W)
        ρ <= ρ_max (False where no plane was fitted).
    """
    return params.w_roughness * plane.roughness / params.roughness_max, plane.roughness <= params.roughness_max


#: The terms of the paper's cost, in the order they are added.
DEFAULT_TERMS: tuple[CostTerm, ...] = (
    CostTerm("slope", slope_term),
    CostTerm("roughness", roughness_term),
)


def compose_cost(plane: PlaneFit, params: CostParams, terms: Sequence[CostTerm] = DEFAULT_TERMS) -> NDArray[np.float64]:
    """The cost Γ = 1 + Σ terms, inf where a term forbids the cell or the disc is not full.

    Parameters
    ----------
    plane : PlaneFit
        The fitted-plane layers of the terrain.
    params : CostParams
        Limits [rad, m] and weights (dimensionless) the terms read.
    terms : sequence of CostTerm
        The terms, added in this order (default: :data:`DEFAULT_TERMS`).

    Returns
    -------
    ndarray of shape (H, W)
        Γ >= 1 where admissible, inf elsewhere.
    """
    total: NDArray[np.float64] = np.full(plane.slope.shape, 1.0)
    ok = plane.disc_full.copy()
    for term in terms:
        value, admissible = term.function(plane, params)
        total = total + value
        if admissible is not None:
            ok &= admissible
    return np.where(ok, total, np.inf)
