"""Trajectory planning (paper §4): planning areas, the control lattice and the search along the path."""

from roughnav.planning.trajectory.lattice import (
    Controls,
    LatticeParams,
    arc_sample_count,
    arc_samples,
    control_set,
    heading_bin,
    wrap_angle,
)
from roughnav.planning.trajectory.search import (
    PlanningArea,
    PortionStats,
    Trajectory,
    TrajectoryEvaluation,
    evaluate_trajectory,
    plan_trajectory,
    planning_area,
)

__all__ = [
    "Controls",
    "LatticeParams",
    "PlanningArea",
    "PortionStats",
    "Trajectory",
    "TrajectoryEvaluation",
    "arc_sample_count",
    "arc_samples",
    "control_set",
    "evaluate_trajectory",
    "heading_bin",
    "plan_trajectory",
    "planning_area",
    "wrap_angle",
]
