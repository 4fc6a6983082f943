"""What the output tests share: the file names write_outputs writes, and a small real plan."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from _plan_fixture import fake_plan, flat_hill, small_problem_dict
from roughnav.io.problem import Problem
from roughnav.planning.pipeline import Plan
from roughnav.terrain.grid import Terrain

#: What write_outputs writes without options, in order.
DEFAULT_FILES = [
    "path.csv",
    "trajectory.csv",
    "plan.geojson",
    "plan.gpkg",
    "trajectory_poses.yaml",
    "trajectory_poses.json",
    "plan.json",
]
#: What the output groups add (--layers, --nav2).
ON_REQUEST_FILES = ["layers.tif", "visibility.tif", "costmap.pgm", "costmap.yaml"]


def small_plan(folder: Path) -> tuple[Problem, Plan]:
    """The small problem of :mod:`_plan_fixture` on a hill saved in ``folder``, and its plan."""
    np.save(folder / "dem.npy", flat_hill())
    problem = Problem.from_dict(small_problem_dict("dem.npy"), folder)
    return problem, fake_plan(problem)


def rough_terrain(crs: str | None, origin: tuple[float, float] = (500_000.0, 4_649_776.0)) -> Terrain:
    """A 70 x 50 hill at 0.1 m with a steep wall (forbidden cells, x >= 5.5 m) and a hole of unknown cells."""
    z = flat_hill((50, 70))
    z[:, 55:] += np.linspace(0, 6.0, 15)[None, :]
    z[10:14, 20:25] = np.nan
    return Terrain(z, 0.1, origin, crs)
