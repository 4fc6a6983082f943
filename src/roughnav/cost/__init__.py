"""The cost map (paper §3.1.1): plane fit over the disc CD, cost terms, dilation by the uncertainty."""

from roughnav.cost.costmap import CostMap, CostParams, DilatedCost, cost_map, dilate_cost

__all__ = ["CostMap", "CostParams", "DilatedCost", "cost_map", "dilate_cost"]
