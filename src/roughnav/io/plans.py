"""Reading a finished plan back: ``plan.json`` into the objects it was written from.

:func:`read_plan` re-reads the problem recorded in a ``plan.json`` (its
terrain checked against the recorded sha256), recomputes the cost map and the
visibility regions, and rebuilds the :class:`~roughnav.planning.path.results.Path`
and the :class:`~roughnav.planning.trajectory.search.Trajectory` from the
document (each configuration placed again, exactly). ``roughnav figures``
draws from it.
"""

from __future__ import annotations

import copy
import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass
from os import PathLike
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from roughnav.errors import InputError

__all__ = ["PlanRecord", "read_plan", "rebuild_plan"]


@dataclass(frozen=True, eq=False)
class PlanRecord:
    """A plan read back from its ``plan.json``.

    Attributes
    ----------
    problem : Problem
        The problem as recorded (terrain re-read from its source).
    costmap : CostMap
        Recomputed from the problem.
    regions : tuple of VisibilityRegion
        Recomputed, one per landmark.
    path : Path or None
        None when the plan failed before a path was found.
    trajectory : Trajectory or None
        None when the plan failed before a trajectory was found; its
        planning areas are not stored (``areas`` is empty).
    """

    problem: Any
    costmap: Any
    regions: tuple[Any, ...]
    path: Any
    trajectory: Any


def read_plan(directory: str | PathLike[str], progress: Callable[[str], None] | None = None) -> PlanRecord:
    """Read ``DIRECTORY/plan.json`` back into a :class:`PlanRecord`.

    Parameters
    ----------
    directory : path-like
        Output directory of ``roughnav plan`` (holding ``plan.json``).
    progress : callable, optional
        Called with the name of each step (re-reading the terrain, cost map
        and visibility regions).

    Returns
    -------
    PlanRecord

    Raises
    ------
    InputError
        Naming ``plan.json``: missing, not JSON, not a ``roughnav.plan/1``
        document, incomplete or inconsistent; a
        :class:`~roughnav.io.problem.ProblemError` when the recorded problem
        no longer loads or its terrain changed (sha256 mismatch).
    """
    from roughnav.io import outputs

    out = FsPath(os.fspath(directory))
    try:
        doc = outputs.read_plan(out)
    except InputError:
        raise
    except ValueError as exc:  # outputs.read_plan documents ValueError for an unreadable document
        raise InputError(str(exc)) from None
    return rebuild_plan(doc, out, progress)


def rebuild_plan(
    doc: dict[str, Any], directory: str | PathLike[str], progress: Callable[[str], None] | None = None
) -> PlanRecord:
    """The :class:`PlanRecord` of a ``plan.json`` document already read.

    Parameters
    ----------
    doc : dict
        A ``roughnav.plan/1`` document.
    directory : path-like
        The directory it was read from (relative terrain paths are resolved from it).
    progress : callable, optional
        As in :func:`read_plan`.

    Returns
    -------
    PlanRecord
        As :func:`read_plan`, which raises what this raises (:class:`~roughnav.errors.InputError`).
    """
    out = FsPath(os.fspath(directory))
    try:
        return _rebuild(doc, out, progress or (lambda _step: None))
    except InputError:
        raise  # already names the file (problem table, terrain file)
    except (KeyError, IndexError, TypeError, AttributeError, ValueError, OverflowError) as exc:
        # a hand-edited or damaged document: bad input, not a bug of the planner
        what = f"missing {exc.args[0]!r}" if isinstance(exc, KeyError) and exc.args else f"{type(exc).__name__}: {exc}"
        raise InputError(
            f"{out / 'plan.json'}: incomplete or inconsistent document ({what}); expected a complete "
            "roughnav.plan/1 document as written by roughnav plan"
        ) from exc


def _rebuild(doc: dict[str, Any], out: FsPath, progress: Callable[[str], None]) -> PlanRecord:
    from roughnav.cost.costmap import cost_map
    from roughnav.io.problem import Problem, ProblemError
    from roughnav.sensing.visibility import visibility_regions

    # 1) the problem, its terrain unchanged
    d = copy.deepcopy(doc["problem"])
    info = doc["terrain"]
    if info.get("path"):
        d["terrain"]["source"] = info["path"]
    progress("re-reading the terrain")
    problem = Problem.from_dict(d, out, source=str(out / "plan.json"))
    got = problem.terrain_info()["sha256"]
    if info.get("sha256") and got != info["sha256"]:
        raise ProblemError(
            "the terrain differs from the one planned on (sha256 mismatch)",
            file=str(out / "plan.json"),
            table="terrain",
            key="source",
            value=d["terrain"]["source"],
            expected="the unchanged elevation file",
        )
    # 2) cost map and regions, recomputed
    progress("cost map and visibility regions")
    cmap = cost_map(problem.terrain, problem.cost)
    regions = visibility_regions(problem.terrain, cmap, problem.landmarks, problem.sensor) if problem.landmarks else ()
    # 3) path and trajectory from the document
    path = _path(doc, problem) if doc.get("path") else None
    trajectory = _trajectory(doc, problem) if doc.get("trajectory") else None
    _check_lengths(path, trajectory, problem.terrain.shape, problem.terrain.extent)
    return PlanRecord(problem, cmap, tuple(regions), path, trajectory)


def _check_lengths(
    path: Any, trajectory: Any, shape: tuple[int, int], extent: tuple[float, float, float, float]
) -> None:
    """Raise ValueError when the path's or the trajectory's columns disagree in length or leave the map."""
    if path is not None:
        n = len(path.cells)
        cols = (path.x, path.y, path.gamma, path.potential, path.uncertainty, path.landmarks)
        if any(len(c) != n for c in cols) or n == 0:
            raise ValueError("the path's columns differ in length")
        if ((path.cells < 0) | (path.cells >= np.asarray(shape))).any():
            raise ValueError("a path cell lies off the map")
        if not (_on_map(path.x, path.y, extent)):
            raise ValueError("a path position lies off the map")
        if not all(np.isfinite(c).all() for c in (path.gamma, path.potential, path.uncertainty)):
            raise ValueError("a path cost, potential or uncertainty is not a finite number")
        if any(not (_index(p.start) and _index(p.end) and 0 <= p.start <= p.end <= n) for p in path.portions):
            raise ValueError("a portion's start or end is not a path index")
        names = [n for p in path.portions for n in p.landmarks] + [n for c in path.landmarks for n in c]
        if not all(isinstance(n, str) for n in names):
            raise ValueError("a landmark name is not a string")
    if trajectory is not None:
        n = len(trajectory.x)
        tcols = [trajectory.y, trajectory.theta, trajectory.landmark, trajectory.pan, trajectory.tilt]
        tcols += [trajectory.distance, trajectory.portion] + [u for u in (trajectory.uncertainty,) if u is not None]
        arcs = (trajectory.curvature, trajectory.length, trajectory.turn, trajectory.arc_cost)
        if any(len(c) != n for c in tcols) or n == 0:
            raise ValueError("the trajectory's columns differ in length")
        if any(len(c) != len(trajectory.control) for c in (*arcs, trajectory.hidden_fraction)):
            raise ValueError("the trajectory's arc columns differ in length")
        if not (_on_map(trajectory.x, trajectory.y, extent) and np.isfinite(trajectory.theta).all()):
            raise ValueError("a trajectory pose is off the map or not a finite number")
        if trajectory.uncertainty is not None and not np.isfinite(trajectory.uncertainty).all():
            raise ValueError("a trajectory uncertainty is not a finite number")


def _on_map(x: np.ndarray, y: np.ndarray, extent: tuple[float, float, float, float]) -> bool:
    """Whether every (x, y) [m] is finite and within the extent, widened by a tenth of its size."""
    xmin, xmax, ymin, ymax = extent
    mx, my = 0.1 * (xmax - xmin) + 1.0, 0.1 * (ymax - ymin) + 1.0
    return bool(((x >= xmin - mx) & (x <= xmax + mx) & (y >= ymin - my) & (y <= ymax + my)).all())


def _index(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _floats(values: list[Any]) -> np.ndarray:
    """A float64 array of a JSON list (null: NaN)."""
    return np.array([np.nan if v is None else v for v in values], dtype=np.float64)


def _path(doc: dict[str, Any], problem: Any) -> Any:
    from roughnav.planning.path import Path, Portion

    pd = doc["path"]
    portions = tuple(Portion(p["start"], p["end"], frozenset(p["landmarks"])) for p in doc["portions"])
    return Path(
        cells=np.column_stack([np.asarray(pd["row"], dtype=np.int64), np.asarray(pd["col"], dtype=np.int64)]),
        x=_floats(pd["x_m"]),
        y=_floats(pd["y_m"]),
        gamma=_floats(pd["gamma"]),
        potential=_floats(pd["potential_m"]),
        uncertainty=_floats(pd["uncertainty_m"]),
        landmarks=tuple(tuple(n) for n in pd["landmarks"]),
        portions=portions,
        total_potential=float(pd["total_potential_m"]),
        goal_uncertainty=float(pd["goal_uncertainty_m"]),
        resolution=problem.terrain.resolution,
    )


def _trajectory(doc: dict[str, Any], problem: Any) -> Any:
    from roughnav.planning.trajectory.search import PortionStats, Trajectory
    from roughnav.robot.three_axle.placement import place

    td = doc["trajectory"]
    arcs = td["arcs"]
    x, y, th = _floats(td["x_m"]), _floats(td["y_m"]), _floats(td["theta_rad"])
    stats = tuple(_portion_stats(PortionStats, p) for p in doc["portions"] if p.get("trajectory"))
    return Trajectory(
        x=x,
        y=y,
        theta=th,
        placement=place(problem.robot, problem.terrain, x, y, th),
        landmark=np.array(td["landmark"], dtype=str),
        pan=_floats(td["pan_rad"]),
        tilt=_floats(td["tilt_rad"]),
        distance=_floats(td["distance_m"]),
        portion=np.asarray(td["portion"], dtype=np.int64),
        control=np.asarray(arcs["control"], dtype=np.int64),
        curvature=_floats(arcs["curvature_per_m"]),
        length=_floats(arcs["length_m"]),
        turn=_floats(arcs["turn_rad"]),
        arc_cost=_floats(arcs["cost_m"]),
        hidden_fraction=_floats(arcs["hidden_fraction"]),
        cost=float(td["cost_m"]),
        portions=stats,
        uncertainty=None if td.get("uncertainty_m") is None else _floats(td["uncertainty_m"]),
    )


def _portion_stats(cls: Any, portion: dict[str, Any]) -> Any:
    """A PortionStats from a plan.json portion (wall time 0: timings are not kept per portion)."""
    t = portion["trajectory"]
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name == "landmarks":
            kwargs[f.name] = frozenset(portion["landmarks"])
        elif f.name == "time":
            kwargs[f.name] = 0.0
        elif f.name in t or f"{f.name}_m" in t:
            v = t.get(f.name, t.get(f"{f.name}_m"))
            kwargs[f.name] = 0.0 if v is None else v
        elif f.default is dataclasses.MISSING:
            kwargs[f.name] = 0
    return cls(**kwargs)
