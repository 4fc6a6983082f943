"""The three-axle articulated rover (paper §2.1, like LAMA): geometry, placement and its bounds."""

from roughnav.robot.three_axle.bounds import Bounds
from roughnav.robot.three_axle.placement import (
    Placement,
    PlacementParams,
    Reason,
    is_valid,
    place,
    placement_bounds,
)
from roughnav.robot.three_axle.robot import Robot

__all__ = ["Bounds", "Placement", "PlacementParams", "Reason", "Robot", "is_valid", "place", "placement_bounds"]
