"""roughnav: uncertainty-aware motion planning for an articulated rover on rough terrain.

The two-step planner of "Robust motion planning for rough terrain
navigation" (path planning with landmark-aware uncertainty propagation, then
trajectory planning of a three-axle articulated chassis along the path),
with an exact search mode, a physics cross-check and an execution simulator.
"""

# The public names of each stage, as its package exports them (see docs/architecture.md).
from roughnav import cost as _cost
from roughnav import errors as _errors
from roughnav import robot as _robot
from roughnav import sensing as _sensing
from roughnav import sim as _sim
from roughnav import terrain as _terrain
from roughnav.batch import BatchResult, Query, QueryResult, plan_many
from roughnav.cost import *
from roughnav.errors import *
from roughnav.io.builtin import BUILTIN_NAMES, BuiltinExample, builtin, two_landmarks
from roughnav.io.problem import PlannerSettings, Problem, ProblemError, TerrainSpec
from roughnav.planning import path as _path
from roughnav.planning import trajectory as _trajectory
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
from roughnav.robot import three_axle as _three_axle
from roughnav.robot.three_axle import *
from roughnav.sensing import *
from roughnav.sim import *
from roughnav.terrain import *

__version__ = "0.1.0"

_OWN = {
    "BUILTIN_NAMES", "BuiltinExample", "builtin", "two_landmarks",
    "PlannerSettings", "Problem", "ProblemError", "TerrainSpec",
    "MemoryBudgetError", "MemoryEstimate", "check_memory", "estimate_memory", "estimate_problem_memory",
    "Endpoints", "validate_endpoints",
    "PathStages", "Plan", "plan", "plan_path_stages", "plan_problem",
    "BatchResult", "Query", "QueryResult", "plan_many",
}  # fmt: skip
_STAGES = (_terrain, _cost, _sensing, _robot, _three_axle, _path, _trajectory, _sim, _errors)
__all__ = sorted(_OWN.union(*(stage.__all__ for stage in _STAGES)))
