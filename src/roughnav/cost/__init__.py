"""The cost map (paper §3.1.1): plane fit over the disc CD, cost terms, dilation by the uncertainty.

Modules: :mod:`~roughnav.cost.plane` (the fitted-plane layers),
:mod:`~roughnav.cost.terms` (the cost terms and their composition),
:mod:`~roughnav.cost.dilation` (Γ(P, I)), :mod:`~roughnav.cost.costmap`
(:class:`CostMap`, :func:`cost_map`).
"""

from roughnav.cost.costmap import CostMap, CostParams, DilatedCost, cost_map, dilate_cost
from roughnav.cost.plane import PlaneFit, fit_planes
from roughnav.cost.terms import DEFAULT_TERMS, CostTerm, compose_cost

__all__ = [
    "DEFAULT_TERMS",
    "CostMap",
    "CostParams",
    "CostTerm",
    "DilatedCost",
    "PlaneFit",
    "compose_cost",
    "cost_map",
    "dilate_cost",
    "fit_planes",
]
