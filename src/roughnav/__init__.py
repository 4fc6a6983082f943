"""roughnav: uncertainty-aware motion planning for an articulated rover on rough terrain.

The two-step planner of "Robust motion planning for rough terrain
navigation" (path planning with landmark-aware uncertainty propagation, then
trajectory planning of a three-axle articulated chassis along the path),
with an exact search mode, a physics cross-check and an execution simulator.
"""

from roughnav.terrain.grid import Terrain
from roughnav.robot.three_axle.robot import Robot
from roughnav.robot.three_axle.placement import Bounds, Placement, PlacementParams, Reason, is_valid, place, placement_bounds
from roughnav.cost.costmap import CostMap, CostParams, DilatedCost, cost_map, dilate_cost
from roughnav.terrain.synthetic import Hill, Rock, Step, SyntheticTerrain, fractal_surface, synthetic_terrain
from roughnav.sensing.visibility import Landmark, SensorParams, VisibilityRegion, distance_stack, line_of_sight, sensor_positions, visibility_region, visibility_regions
from roughnav.errors import NoPathError
from roughnav.sensing.uncertainty import UncertaintyParams, drift, localization_factor, localize
from roughnav.planning.path.search import Path, PathEvaluation, Portion, Wavefront, evaluate_path, plan_path, plan_wavefront, propagate
from roughnav.planning.trajectory.lattice import Controls, LatticeParams, arc_sample_count, arc_samples, control_set, heading_bin, wrap_angle
from roughnav.planning.trajectory.search import PlanningArea, PortionStats, Trajectory, TrajectoryEvaluation, evaluate_trajectory, plan_trajectory, planning_area
from roughnav.planning.pipeline import Plan, plan
from roughnav.io.builtin import BUILTIN_NAMES, BuiltinExample, builtin, two_landmarks
from roughnav.io.problem import PlannerSettings, Problem, ProblemError, TerrainSpec
from roughnav.terrain.realdata import RealTerrain, jacksboro
from roughnav.sim.simulate import Comparison, MonteCarlo, Outcome, RunResult, SimParams, Summary, compare, monte_carlo, simulate_run
from roughnav.terrain.rasters import read_raster, write_asc, write_geotiff, write_npy, write_npz, write_pgm, write_png_heightmap
from roughnav.planning.budget import MemoryBudgetError, MemoryEstimate, check_memory, estimate_memory, estimate_problem_memory

__version__ = "0.1.0"

__all__ = [
    "Problem",
    "ProblemError",
    "PlannerSettings",
    "TerrainSpec",
    "RealTerrain",
    "jacksboro",
    "Terrain",
    "Robot",
    "Placement",
    "PlacementParams",
    "Reason",
    "place",
    "is_valid",
    "Bounds",
    "placement_bounds",
    "CostParams",
    "CostMap",
    "cost_map",
    "DilatedCost",
    "dilate_cost",
    "Hill",
    "Rock",
    "Step",
    "SyntheticTerrain",
    "fractal_surface",
    "synthetic_terrain",
    "Landmark",
    "SensorParams",
    "VisibilityRegion",
    "sensor_positions",
    "line_of_sight",
    "visibility_region",
    "visibility_regions",
    "distance_stack",
    "read_raster",
    "write_asc",
    "write_geotiff",
    "write_npy",
    "write_npz",
    "write_pgm",
    "write_png_heightmap",
    "NoPathError",
    "UncertaintyParams",
    "drift",
    "localization_factor",
    "localize",
    "Path",
    "PathEvaluation",
    "Portion",
    "Wavefront",
    "evaluate_path",
    "plan_path",
    "plan_wavefront",
    "propagate",
    "LatticeParams",
    "Controls",
    "control_set",
    "arc_samples",
    "arc_sample_count",
    "heading_bin",
    "wrap_angle",
    "PlanningArea",
    "PortionStats",
    "Trajectory",
    "TrajectoryEvaluation",
    "planning_area",
    "plan_trajectory",
    "evaluate_trajectory",
    "Plan",
    "plan",
    "BUILTIN_NAMES",
    "BuiltinExample",
    "builtin",
    "two_landmarks",
    "SimParams",
    "Outcome",
    "RunResult",
    "Summary",
    "MonteCarlo",
    "Comparison",
    "simulate_run",
    "monte_carlo",
    "compare",
    "MemoryBudgetError",
    "MemoryEstimate",
    "check_memory",
    "estimate_memory",
    "estimate_problem_memory",
]
