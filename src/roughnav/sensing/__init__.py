"""Sensing: the sensor model, landmark visibility regions (paper §3.1.2) and position uncertainty (§3.1.3)."""

from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.uncertainty import UncertaintyParams, drift, localization_factor, localize
from roughnav.sensing.visibility import (
    Landmark,
    SensorParams,
    VisibilityRegion,
    distance_stack,
    line_of_sight,
    sensor_positions,
    visibility_region,
    visibility_regions,
)

__all__ = [
    "Landmark",
    "SensorModel",
    "SensorParams",
    "UncertaintyParams",
    "VisibilityRegion",
    "distance_stack",
    "drift",
    "line_of_sight",
    "localization_factor",
    "localize",
    "sensor_positions",
    "visibility_region",
    "visibility_regions",
]
