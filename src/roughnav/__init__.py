"""roughnav: uncertainty-aware motion planning for an articulated rover on rough terrain.

The two-step planner of "Robust motion planning for rough terrain
navigation" (path planning with landmark-aware uncertainty propagation, then
trajectory planning of a three-axle articulated chassis along the path),
with an exact search mode, a physics cross-check and an execution simulator.

The public names below are imported on first use (PEP 562): ``import
roughnav`` itself loads nothing heavy, so the command line starts (and
handles Ctrl-C) at once, and ``roughnav.plan`` loads the planning stages
when it is first touched. Each name lives in the stage that defines it
(docs/architecture.md); ``tests/test_public_names.py`` checks this table
against the stages' ``__all__``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: The module that exports each public name (the stage packages, and a few modules of io and planning).
_EXPORTS: dict[str, tuple[str, ...]] = {
    "roughnav.terrain": (
        "Hill",
        "MAX_CELLS",
        "ROW_ORDERS",
        "RasterError",
        "RasterInfo",
        "RealTerrain",
        "Rock",
        "Step",
        "SyntheticTerrain",
        "Terrain",
        "fractal_surface",
        "jacksboro",
        "read_raster",
        "read_raster_info",
        "synthetic_terrain",
        "terrain_from_array",
        "terrain_from_xarray",
        "terrain_to_xarray",
        "write_asc",
        "write_geotiff",
        "write_npy",
        "write_npz",
        "write_pgm",
        "write_png_heightmap",
    ),
    "roughnav.cost": (
        "CostMap",
        "CostParams",
        "CostTerm",
        "DEFAULT_TERMS",
        "DilatedCost",
        "PlaneFit",
        "compose_cost",
        "cost_map",
        "dilate_cost",
        "fit_planes",
    ),
    "roughnav.sensing": (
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
    ),
    "roughnav.robot": (
        "Chassis",
        "ChassisPlacement",
        "DiscPlacement",
        "DiscReason",
        "DiscRobot",
    ),
    "roughnav.robot.three_axle": (
        "Bounds",
        "Placement",
        "PlacementParams",
        "Reason",
        "Robot",
        "is_valid",
        "place",
        "placement_bounds",
    ),
    "roughnav.planning.path": (
        "FailureReason",
        "Path",
        "PathEvaluation",
        "Portion",
        "Wavefront",
        "evaluate_path",
        "no_path_error",
        "plan_path",
        "plan_wavefront",
        "propagate",
    ),
    "roughnav.planning.trajectory": (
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
    ),
    "roughnav.sim": (
        "Calibration",
        "Comparison",
        "MonteCarlo",
        "Outcome",
        "RunResult",
        "Scenario",
        "SimParams",
        "Summary",
        "blind_uncertainty",
        "calibration",
        "compare",
        "monte_carlo",
        "rayleigh_factor",
        "scenario",
        "simulate_run",
        "summarize",
        "wilson_interval",
    ),
    "roughnav.errors": (
        "EndpointError",
        "InputError",
        "NoPathError",
        "RoughnavError",
    ),
    "roughnav.io.builtin": (
        "BUILTIN_NAMES",
        "BuiltinExample",
        "builtin",
        "two_landmarks",
    ),
    "roughnav.io.problem": (
        "PlannerSettings",
        "Problem",
        "ProblemError",
        "TerrainSpec",
    ),
    "roughnav.planning.budget": (
        "MemoryBudgetError",
        "MemoryEstimate",
        "check_memory",
        "estimate_memory",
        "estimate_problem_memory",
    ),
    "roughnav.planning.endpoints": (
        "Endpoints",
        "validate_endpoints",
    ),
    "roughnav.planning.pipeline": (
        "PathStages",
        "Plan",
        "plan",
        "plan_path_stages",
        "plan_problem",
    ),
    "roughnav.sim.problem": ("simulate",),
}  # fmt: skip

_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}
#: The subpackages and modules reachable as attributes (``roughnav.terrain``...), imported on first use.
_SUBMODULES = frozenset(
    {"cost", "errors", "io", "ompl", "params", "planning", "plotting", "robot", "sensing", "sim", "terrain", "cli"}
)
__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBMODULES})


if TYPE_CHECKING:  # what type checkers and IDEs see: the same names, imported eagerly
    from roughnav.cost import *
    from roughnav.errors import *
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
    from roughnav.planning.path import *
    from roughnav.planning.pipeline import PathStages, Plan, plan, plan_path_stages, plan_problem
    from roughnav.planning.trajectory import *
    from roughnav.robot import *
    from roughnav.robot.three_axle import *
    from roughnav.sensing import *
    from roughnav.sim import *
    from roughnav.sim.problem import simulate
    from roughnav.terrain import *
