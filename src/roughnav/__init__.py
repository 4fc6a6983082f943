"""roughnav: uncertainty-aware motion planning for an articulated rover on rough terrain.

The two-step planner of "Robust motion planning for rough terrain
navigation" (path planning with landmark-aware uncertainty propagation, then
trajectory planning of a three-axle articulated chassis along the path),
with an exact search mode, a physics cross-check and an execution simulator.

The public names below are imported on first use (PEP 562): ``import
roughnav`` itself loads nothing heavy, so the command line starts (and
handles Ctrl-C) at once, and ``roughnav.plan`` loads the planning stages
when it is first touched. Each name lives in the stage that exports it
(docs/architecture.md); ``tests/test_public_names.py`` checks that every
stage name resolves to the stage's object.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: The stages whose ``__all__`` is public here (docs/architecture.md), searched in this order.
_STAGES = (
    "roughnav.terrain",
    "roughnav.cost",
    "roughnav.sensing",
    "roughnav.robot",
    "roughnav.robot.three_axle",
    "roughnav.planning.path",
    "roughnav.planning.trajectory",
    "roughnav.sim",
    "roughnav.errors",
)
#: Public names of modules that are not a stage's package.
_OWN = {
    "BUILTIN_NAMES": "roughnav.io.builtin",
    "BuiltinExample": "roughnav.io.builtin",
    "builtin": "roughnav.io.builtin",
    "two_landmarks": "roughnav.io.builtin",
    "PlannerSettings": "roughnav.io.problem",
    "Problem": "roughnav.io.problem",
    "ProblemError": "roughnav.io.problem",
    "TerrainSpec": "roughnav.io.problem",
    "MemoryBudgetError": "roughnav.planning.budget",
    "MemoryEstimate": "roughnav.planning.budget",
    "check_memory": "roughnav.planning.budget",
    "estimate_memory": "roughnav.planning.budget",
    "estimate_problem_memory": "roughnav.planning.budget",
    "Endpoints": "roughnav.planning.endpoints",
    "validate_endpoints": "roughnav.planning.endpoints",
    "PathStages": "roughnav.planning.pipeline",
    "Plan": "roughnav.planning.pipeline",
    "plan": "roughnav.planning.pipeline",
    "plan_path_stages": "roughnav.planning.pipeline",
    "plan_problem": "roughnav.planning.pipeline",
    "simulate": "roughnav.sim.problem",
    "BatchResult": "roughnav.batch",
    "Query": "roughnav.batch",
    "QueryResult": "roughnav.batch",
    "plan_many": "roughnav.batch",
}  # fmt: skip
#: The subpackages and modules reachable as attributes (``roughnav.terrain``...), imported on first use.
_SUBMODULES = frozenset(
    {
        "batch",
        "cost",
        "errors",
        "io",
        "ompl",
        "params",
        "planning",
        "plotting",
        "robot",
        "sensing",
        "sim",
        "terrain",
        "cli",
    }
)


def _where(name: str) -> str | None:
    """The module that exports ``name`` (importing the stages, in order, until one lists it)."""
    if name in _OWN:
        return _OWN[name]
    for stage in _STAGES:
        if name in importlib.import_module(stage).__all__:
            return stage
    return None


def __getattr__(name: str) -> Any:
    if name == "__all__":  # ``from roughnav import *``: every stage's names, which imports them all
        value: Any = sorted({*_OWN, *(n for stage in _STAGES for n in importlib.import_module(stage).__all__)})
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    elif name.startswith("__") or (module := _where(name)) is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    else:
        value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__getattr__("__all__"), *_SUBMODULES})


if TYPE_CHECKING:  # what type checkers and IDEs see: the same names, imported eagerly
    from roughnav.batch import BatchResult, Query, QueryResult, plan_many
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
