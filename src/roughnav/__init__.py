"""roughnav: uncertainty-aware motion planning for an articulated rover on rough terrain.

The two-step planner of "Robust motion planning for rough terrain
navigation" (path planning with landmark-aware uncertainty propagation, then
trajectory planning of a three-axle articulated chassis along the path),
with an exact search mode, a physics cross-check and an execution simulator.
"""

from roughnav.cost.costmap import CostMap, CostParams, DilatedCost, cost_map, dilate_cost
from roughnav.errors import EndpointError, InputError, NoPathError, RoughnavError
from roughnav.io.builtin import BUILTIN_NAMES, BuiltinExample, builtin, two_landmarks
from roughnav.io.problem import PlannerSettings, Problem, ProblemError, TerrainSpec
from roughnav.planning.budget import (
    MemoryBudgetError,
    MemoryEstimate,
    check_memory,
    estimate_memory,
    estimate_problem_memory,
)
from roughnav.planning.endpoints import Endpoints, validate_endpoints
from roughnav.planning.path import (
    Path,
    PathEvaluation,
    Portion,
    Wavefront,
    evaluate_path,
    plan_path,
    plan_wavefront,
    propagate,
)
from roughnav.planning.pipeline import PathStages, Plan, plan, plan_path_stages, plan_problem
from roughnav.planning.trajectory import (
    Controls,
    LatticeParams,
    PlanningArea,
    PortionStats,
    Trajectory,
    TrajectoryEvaluation,
    arc_sample_count,
    arc_samples,
    control_set,
    evaluate_trajectory,
    heading_bin,
    plan_trajectory,
    planning_area,
    wrap_angle,
)
from roughnav.robot.chassis import Chassis
from roughnav.robot.disc import DiscRobot
from roughnav.robot.three_axle import (
    Bounds,
    Placement,
    PlacementParams,
    Reason,
    Robot,
    is_valid,
    place,
    placement_bounds,
)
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
from roughnav.sim import (
    Comparison,
    MonteCarlo,
    Outcome,
    RunResult,
    SimParams,
    Summary,
    compare,
    monte_carlo,
    simulate_run,
)
from roughnav.terrain.grid import Terrain
from roughnav.terrain.rasters import (
    read_raster,
    write_asc,
    write_geotiff,
    write_npy,
    write_npz,
    write_pgm,
    write_png_heightmap,
)
from roughnav.terrain.realdata import RealTerrain, jacksboro
from roughnav.terrain.synthetic import Hill, Rock, Step, SyntheticTerrain, fractal_surface, synthetic_terrain

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_NAMES",
    "Bounds",
    "BuiltinExample",
    "Chassis",
    "Comparison",
    "Controls",
    "EndpointError",
    "Endpoints",
    "CostMap",
    "CostParams",
    "DilatedCost",
    "DiscRobot",
    "Hill",
    "InputError",
    "Landmark",
    "LatticeParams",
    "MemoryBudgetError",
    "MemoryEstimate",
    "MonteCarlo",
    "NoPathError",
    "Outcome",
    "Path",
    "PathEvaluation",
    "PathStages",
    "Placement",
    "PlacementParams",
    "Plan",
    "PlannerSettings",
    "PlanningArea",
    "Portion",
    "PortionStats",
    "Problem",
    "ProblemError",
    "RealTerrain",
    "Reason",
    "Robot",
    "Rock",
    "RoughnavError",
    "RunResult",
    "SensorModel",
    "SensorParams",
    "SimParams",
    "Step",
    "Summary",
    "SyntheticTerrain",
    "Terrain",
    "TerrainSpec",
    "Trajectory",
    "TrajectoryEvaluation",
    "UncertaintyParams",
    "VisibilityRegion",
    "Wavefront",
    "arc_sample_count",
    "arc_samples",
    "builtin",
    "check_memory",
    "compare",
    "control_set",
    "cost_map",
    "dilate_cost",
    "distance_stack",
    "drift",
    "estimate_memory",
    "estimate_problem_memory",
    "evaluate_path",
    "evaluate_trajectory",
    "fractal_surface",
    "heading_bin",
    "is_valid",
    "jacksboro",
    "line_of_sight",
    "localization_factor",
    "localize",
    "monte_carlo",
    "place",
    "placement_bounds",
    "plan",
    "plan_path",
    "plan_path_stages",
    "plan_problem",
    "plan_trajectory",
    "plan_wavefront",
    "planning_area",
    "propagate",
    "read_raster",
    "sensor_positions",
    "simulate_run",
    "synthetic_terrain",
    "two_landmarks",
    "validate_endpoints",
    "visibility_region",
    "visibility_regions",
    "wrap_angle",
    "write_asc",
    "write_geotiff",
    "write_npy",
    "write_npz",
    "write_pgm",
    "write_png_heightmap",
]
