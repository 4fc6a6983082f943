"""Trajectory planning (paper §4): planning areas, the control lattice and the search along the path.

* :mod:`~roughnav.planning.trajectory.lattice` — controls, arcs, heading bins.
* :mod:`~roughnav.planning.trajectory.area` — planning areas and their potential (§4.1).
* :mod:`~roughnav.planning.trajectory.search` — the lattice A* of one portion (§4.2).
* :mod:`~roughnav.planning.trajectory.api` — :func:`plan_trajectory`, :func:`evaluate_trajectory`
  and the result types (§4.3).
"""

from roughnav.planning.trajectory.api import (
    PortionStats,
    Trajectory,
    TrajectoryEvaluation,
    evaluate_trajectory,
    plan_trajectory,
)
from roughnav.planning.trajectory.area import PlanningArea, planning_area
from roughnav.planning.trajectory.lattice import (
    Controls,
    LatticeParams,
    arc_sample_count,
    arc_samples,
    control_set,
    heading_bin,
    wrap_angle,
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
