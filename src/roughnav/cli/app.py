"""The ``roughnav`` command line: thin over the planner, the outputs and the figures.

Commands
--------
``roughnav demo [--out DIR]``
    The built-in two-landmark example (paper §5) end to end, with figures and
    a one-screen summary.
``roughnav plan PROBLEM.toml [--out DIR] [--mode exact|paper] [--no-figures] [--json] [--no-timings]``
    Plan a problem file; writes ``plan.json``, ``path.csv``,
    ``trajectory.csv``, ``plan.geojson`` and the figures into DIR.
``roughnav check PROBLEM.toml``
    Validate and summarise a problem without planning.
``roughnav figures DIR``
    Redraw the figures of a finished plan from its ``plan.json``.

Exit codes: 0 success; 1 no path (the reason is printed); 2 bad input;
3 internal error; 130 interrupted.
Errors are one line on stderr (``roughnav: error: ...``); ``--debug`` shows
the traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path as FsPath
from typing import Any

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_NO_PATH", "EXIT_OK", "main"]

#: Exit status: a plan was made (or the check passed, or the figures were drawn).
EXIT_OK = 0
#: Exit status: the problem is well formed but has no plan (the reason is printed).
EXIT_NO_PATH = 1
#: Exit status: bad input (problem file, terrain file, arguments).
EXIT_BAD_INPUT = 2
#: Exit status: an internal error (a bug: please report it with the ``--debug`` traceback).
EXIT_INTERNAL = 3
#: Exit status: interrupted (SIGINT), as the shell reports it.
EXIT_INTERRUPTED = 130


# ---------------------------------------------------------------------- progress


class _Progress:
    """Stage messages on stderr, only when stderr is a terminal and not ``--quiet``."""

    def __init__(self, quiet: bool) -> None:
        self.enabled = (not quiet) and _isatty(sys.stderr)
        self._t0 = time.perf_counter()

    def stage(self, name: str) -> None:
        if self.enabled:
            print(f"roughnav: [{time.perf_counter() - self._t0:6.1f} s] {name}", file=sys.stderr, flush=True)


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


# ---------------------------------------------------------------------- figures


def _figure(out: FsPath, name: str, written: list[str], draw: Callable[[FsPath], None]) -> None:
    """Draw one figure into ``out / name`` atomically (temporary PNG, then rename), recording it in ``written``."""
    target = out / name
    tmp = out / f".{name}.{os.getpid()}.tmp.png"
    try:
        draw(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    written.append(name)


def _plotting() -> Any:
    """The plotting package (imported late: it loads matplotlib)."""
    from roughnav import plotting

    return plotting


# ---------------------------------------------------------------------- demo


def _demo_problem() -> tuple[Any, Any]:
    """The built-in example as a :class:`~roughnav.problem.Problem` (same as examples/two-landmarks)."""
    from roughnav.io.builtin import two_landmarks
    from roughnav.io.problem import PlannerSettings, Problem, TerrainSpec
    from roughnav.robot.three_axle.robot import Robot

    ex = two_landmarks()
    problem = Problem(
        ex.terrain,
        getattr(ex, "robot", None) or Robot(),
        ex.landmarks,
        ex.start,
        ex.goal,
        cost=ex.cost,
        sensor=ex.sensor,
        uncertainty=ex.uncertainty,
        planner=PlannerSettings(),
        terrain_spec=TerrainSpec("builtin:two_landmarks"),
        source="builtin:two_landmarks",
        name="two-landmarks (roughnav demo)",
        description=ex.description,
    )
    return ex, problem


def _cmd_demo(args: argparse.Namespace, progress: _Progress) -> int:
    import numpy as np

    from roughnav.errors import NoPathError
    from roughnav.io import outputs as rio
    from roughnav.planning.path import plan_path

    out = FsPath(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[str] = []

    progress.stage("building the built-in example two_landmarks")
    ex, problem = _demo_problem()
    terrain = problem.terrain

    progress.stage("planning with the landmarks: cost map, visibility regions, path, trajectory")
    result = None
    failure: NoPathError | None = None
    try:
        result = _run_plan(problem)
    except NoPathError as exc:
        failure = exc
    if result is not None:
        cmap, regions, path, aware = result.costmap, result.regions, result.path, result.wavefront
    else:  # the trajectory failed (or worse): keep the path-planning figures
        from roughnav.cost.costmap import cost_map
        from roughnav.sensing.visibility import visibility_regions

        cmap = cost_map(terrain, problem.cost)
        regions = tuple(visibility_regions(terrain, cmap, problem.landmarks, problem.sensor))
        try:
            path = plan_path(
                terrain,
                ex.start,
                ex.goal,
                ex.landmarks,
                costmap=cmap,
                regions=regions,
                sensor=ex.sensor,
                uncertainty=ex.uncertainty,
            )
        except NoPathError:
            path = None
        aware = _aware_wavefront(terrain, cmap, regions, ex)

    progress.stage("path planning without the landmarks (dead reckoning only, paper Fig. 6-b)")
    t0 = time.perf_counter()
    blind_error: NoPathError | None = None
    blind_path = None
    try:
        blind_path = plan_path(
            terrain, ex.start, ex.goal, (), costmap=cmap, sensor=ex.sensor, uncertainty=ex.uncertainty
        )
    except NoPathError as exc:
        blind_error = exc
    t_blind = time.perf_counter() - t0

    if result is not None:
        progress.stage(f"writing {out}/")
        written += rio.write_outputs(out, problem, result, timings=True)
    elif failure is not None:
        rio.write_json(out / "plan.json", rio.failure_document(problem, failure))
        written.append("plan.json")
    progress.stage("figures")
    plotting = _plotting()
    written += _plan_figures(out, problem, cmap, regions, path, result.trajectory if result is not None else None)
    blind_wf = getattr(blind_error, "wavefront", None)
    if blind_wf is not None and aware is not None and hasattr(plotting, "plot_wavefronts"):
        _figure(
            out,
            "wavefronts.png",
            written,
            lambda p: plotting.plot_wavefronts(
                blind_wf, aware, terrain, p, regions=regions, start=ex.start, goal=ex.goal, uncertainty=ex.uncertainty
            ),
        )

    u = problem.uncertainty
    lines = [
        f"roughnav demo: {ex.description}",
        f"  terrain      {terrain.shape[1]} x {terrain.shape[0]} cells at {terrain.resolution:g} m "
        f"({terrain.size[0]:g} m x {terrain.size[1]:g} m)",
        f"  start/goal   ({ex.start[0]:g}, {ex.start[1]:g}) -> ({ex.goal[0]:g}, {ex.goal[1]:g}) m, "
        f"{math.dist(ex.start[:2], ex.goal[:2]):.1f} m apart",
        f"  uncertainty  k = {u.k:g} m/m, I_max = {u.max:g} m, I_goal_max = {u.goal_max:g} m",
        f"  cost map     {100.0 * float(cmap.traversable.mean()):.0f} % of the cells traversable",
    ]
    for lm, reg in zip(problem.landmarks, regions):
        lines.append(
            f"  landmark     {lm.name!r} at ({lm.x:.1f}, {lm.y:.1f}) m: visible from {int(reg.mask.sum())} cells"
        )
    if blind_error is not None:
        best = blind_error.best_goal_uncertainty
        lines.append(
            f"  no landmarks NO PATH ({blind_error.reason}): "
            + (
                f"best goal uncertainty {best:.3f} m"
                if math.isfinite(best)
                else "the wavefront never reaches the goal within I_max"
            )
            + f", {blind_error.expanded} labels expanded ({t_blind:.2f} s)"
        )
    elif blind_path is not None:
        lines.append(f"  no landmarks path found, goal uncertainty {blind_path.goal_uncertainty:.3f} m")
    if path is not None:
        kinds = " | ".join(", ".join(sorted(p.landmarks)) or "dead reckoning" for p in path.portions)
        lines.append(
            f"  landmarks    path of {len(path)} cells, {path.length:.1f} m, Π = {path.total_potential:.1f} m, "
            f"goal uncertainty {path.goal_uncertainty:.3f} m"
        )
        lines.append(f"  portions     {kinds}")
    if result is not None:
        tr = result.trajectory
        n_valid = int(np.count_nonzero(np.asarray(tr.placement.valid)))
        lines.append(
            f"  trajectory   {len(tr)} configurations, {tr.distance_travelled:.1f} m driven, "
            f"cost {tr.cost:.1f} m, {n_valid} of {len(tr)} placements valid"
        )
        lines.append("  timings      " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items()))
    elif failure is not None:
        lines.append(f"  plan         NO PATH: {_no_path_text(failure)}: {_one_line(str(failure))}")
    lines.append(f"  wrote        {out}/: {', '.join(written)}")
    print("\n".join(lines))
    return EXIT_OK if result is not None else EXIT_NO_PATH


def _aware_wavefront(terrain: Any, cmap: Any, regions: Any, ex: Any) -> Any:
    """The landmark-aware wavefront of the built-in example (for paper Fig. 6-c)."""
    from roughnav.planning.path import propagate
    from roughnav.sensing.visibility import distance_stack

    cells = [terrain.nearest_cell(q[0], q[1]) for q in (ex.start, ex.goal)]
    return propagate(
        cmap.cost,
        terrain.resolution,
        cells[0],
        cells[1],
        distances=distance_stack(regions),
        d_max=ex.sensor.d_max,
        uncertainty=ex.uncertainty,
        mode="exact",
        heuristic=True,
        origin=terrain.origin,
        landmark_names=[lm.name for lm in ex.landmarks],
    )


# ---------------------------------------------------------------------- plan / check / figures


def _load_problem(path: str, mode: str | None = None) -> Any:
    import dataclasses

    from roughnav.io.problem import Problem

    problem = Problem.load(path)
    if mode is not None:
        problem = dataclasses.replace(problem, planner=dataclasses.replace(problem.planner, mode=mode))
    return problem


def _run_plan(problem: Any) -> Any:
    from roughnav.planning.pipeline import plan

    return plan(
        problem.terrain,
        problem.robot,
        problem.landmarks,
        problem.q_start,
        problem.q_goal,
        cost=problem.cost,
        sensor=problem.sensor,
        uncertainty=problem.uncertainty,
        lattice=problem.lattice,
        mode=problem.planner.mode,
        heuristic=problem.planner.heuristic,
        max_labels=problem.planner.max_labels,
    )


def _no_path_text(exc: Any) -> str:
    """The reason of a NoPathError, for the one line on stderr."""
    reason = exc.reason
    if reason == "uncertainty":
        best = exc.best_goal_uncertainty
        extra = (
            f"best reachable goal uncertainty {best:.3g} m"
            if math.isfinite(best)
            else "the wavefront never reached the goal within I_max"
        )
        return f"uncertainty ({extra})"
    if reason == "trajectory":
        return "trajectory" + (f" (portion {exc.portion})" if exc.portion is not None else " (start or goal placement)")
    if reason == "budget":
        return f"budget ({exc.expanded} expansions)"
    return str(reason)


def _cmd_plan(args: argparse.Namespace, progress: _Progress) -> int:
    from roughnav.errors import NoPathError
    from roughnav.io import outputs as rio
    from roughnav.planning.budget import check_memory, estimate_problem_memory

    progress.stage(f"reading {args.problem}")
    problem = _load_problem(args.problem, args.mode)
    # refuse up front (nothing written) a problem whose planning would exceed the memory bound
    est = check_memory(estimate_problem_memory(problem), args.memory_limit_mb)
    progress.stage(f"memory estimate {est.describe()}")
    out = FsPath(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t = problem.terrain
    progress.stage(
        f"planning on {t.shape[1]} x {t.shape[0]} cells ({problem.planner.mode} mode): cost map, "
        "visibility regions, path, trajectory"
    )
    t0 = time.perf_counter()
    try:
        result = _run_plan(problem)
    except NoPathError as exc:
        elapsed = time.perf_counter() - t0
        doc = rio.failure_document(problem, exc, timings=not args.no_timings, elapsed=elapsed)
        rio.write_json(out / "plan.json", doc)
        if args.json:
            sys.stdout.write(rio.dumps_json(doc))
        print(f"roughnav: no path: {_no_path_text(exc)}: {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_NO_PATH
    for stage in ("costmap", "visibility", "propagation", "trajectory"):
        if stage in result.timings:
            extra = ""
            if stage == "propagation":
                extra = f", {result.wavefront.expanded} labels expanded"
            elif stage == "trajectory":
                extra = f", {sum(p.expansions for p in result.trajectory.portions)} states expanded"
            progress.stage(f"{stage}: {result.timings[stage]:.2f} s{extra}")
    progress.stage(f"writing {out}/")
    written = rio.write_outputs(out, problem, result, timings=not args.no_timings)
    if not args.no_figures:
        progress.stage("figures")
        written += _plan_figures(out, problem, result.costmap, result.regions, result.path, result.trajectory)
    if args.json:
        sys.stdout.write((out / "plan.json").read_text(encoding="utf-8"))
    else:
        print(_plan_summary(problem, result, out, written))
    return EXIT_OK


def _plan_summary(problem: Any, result: Any, out: FsPath, written: list[str]) -> str:
    path, tr = result.path, result.trajectory
    kinds = " | ".join(", ".join(sorted(p.landmarks)) or "dead reckoning" for p in path.portions)
    lines = [
        f"roughnav plan: {problem.name or problem.source}",
        f"  path         {len(path)} cells, {path.length:.1f} m, Π = {path.total_potential:.1f} m, "
        f"goal uncertainty {path.goal_uncertainty:.3f} m ({problem.planner.mode} mode)",
        f"  portions     {kinds}",
        f"  trajectory   {len(tr)} configurations, {tr.distance_travelled:.1f} m driven, cost {tr.cost:.1f} m",
        "  timings      " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items()),
        f"  wrote        {out}/: {', '.join(written)}",
    ]
    return "\n".join(lines)


def _plan_figures(out: FsPath, problem: Any, cmap: Any, regions: Any, path: Any, trajectory: Any) -> list[str]:
    """The figures of a plan (terrain, cost map, path, uncertainty, trajectory) into ``out``."""
    plotting = _plotting()
    terrain = problem.terrain
    written: list[str] = []
    title = problem.name or FsPath(problem.source).stem
    _figure(out, "terrain.png", written, lambda p: plotting.plot_terrain(terrain, p, title=f"{title}: terrain"))
    _figure(out, "costmap.png", written, lambda p: plotting.plot_cost_map(cmap, terrain, p))
    if hasattr(plotting, "plot_visibility_regions") and regions:
        _figure(out, "visibility.png", written, lambda p: plotting.plot_visibility_regions(terrain, regions, p))
    if path is not None and hasattr(plotting, "plot_path"):
        _figure(
            out,
            "path.png",
            written,
            lambda p: plotting.plot_path(path, terrain, regions, p, start=problem.q_start, goal=problem.q_goal),
        )
    if path is not None and hasattr(plotting, "plot_path_uncertainty"):
        names = [lm.name for lm in problem.landmarks]
        _figure(
            out,
            "path_uncertainty.png",
            written,
            lambda p: plotting.plot_path_uncertainty(path, problem.uncertainty, p, landmark_names=names),
        )
    if trajectory is not None and hasattr(plotting, "plot_trajectory"):
        _figure(
            out,
            "trajectory.png",
            written,
            lambda p: plotting.plot_trajectory(trajectory, terrain, p, path=path, regions=regions),
        )
    if trajectory is not None and getattr(trajectory, "areas", ()) and hasattr(plotting, "plot_planning_areas"):
        _figure(
            out,
            "planning_areas.png",
            written,
            lambda p: plotting.plot_planning_areas(trajectory, terrain, p, path=path),
        )
    return written


def _cmd_check(args: argparse.Namespace, progress: _Progress) -> int:
    import numpy as np

    from roughnav.cost.costmap import cost_map
    from roughnav.robot.three_axle.placement import Reason, place

    problem = _load_problem(args.problem)
    t = problem.terrain
    spec = problem.terrain_spec
    xmin, xmax, ymin, ymax = t.extent
    lines = [
        f"problem      {problem.source}" + (f" ({problem.name})" if problem.name else ""),
        f"terrain      {spec.source}: {t.shape[1]} x {t.shape[0]} cells at {t.resolution:g} m "
        f"({t.size[0]:g} m x {t.size[1]:g} m; x in [{xmin:g}, {xmax:g}], y in [{ymin:g}, {ymax:g}] m), "
        f"{100.0 * float(t.known.mean()):.0f} % known, CRS {t.crs or 'none'}",
    ]
    for lm in problem.landmarks:
        x, y, z = lm.position(t)
        lines.append(f"landmark     {lm.name!r} at ({x:g}, {y:g}, {z:.2f}) m: on the map")
    if not problem.landmarks:
        lines.append("landmarks    none (dead reckoning only)")
    from roughnav.planning.budget import estimate_problem_memory, memory_limit_mb

    est = estimate_problem_memory(problem)
    limit = memory_limit_mb()
    lines.append(
        f"memory       planning needs about {est.describe()}; limit {limit:g} MiB"
        + ("" if est.total_mb <= limit else " (roughnav plan would REFUSE it)")
    )
    progress.stage("cost map")
    cmap = cost_map(t, problem.cost)
    qs, qg = problem.q_start, problem.q_goal
    pl = place(problem.robot, t, np.array([qs[0], qg[0]]), np.array([qs[1], qg[1]]), np.array([qs[2], qg[2]]))
    status = EXIT_OK
    for i, (what, q) in enumerate((("start", qs), ("goal", qg))):
        r, c = t.nearest_cell(q[0], q[1])
        gamma = float(cmap.cost[r, c])
        valid = bool(np.asarray(pl.valid)[i])
        where = f"{what:<12} ({q[0]:g}, {q[1]:g}) m, heading {math.degrees(q[2]):.1f} deg:"
        if valid:
            text = (
                f"placement valid (tilt {math.degrees(float(np.asarray(pl.tilt)[i])):.1f} deg, tip-over margin "
                f"{math.degrees(float(np.asarray(pl.tipover_margin)[i])):.1f} deg)"
            )
        else:
            text = f"placement INVALID ({Reason(int(np.asarray(pl.reason)[i]))})"
            status = EXIT_NO_PATH
        if math.isfinite(gamma):
            text += f", cost Γ = {gamma:.2f}"
        else:
            text += ", on a FORBIDDEN cell of the cost map"
            status = EXIT_NO_PATH
        lines.append(f"{where} {text}")
    lines.append(
        f"distance     {math.dist(qs[:2], qg[:2]):.1f} m start to goal; dead reckoning alone would reach "
        f"I_max = {problem.uncertainty.max:g} m after about "
        + (
            f"{(problem.uncertainty.max - problem.uncertainty.initial) / problem.uncertainty.k:.1f} m on Γ = 1 ground"
            if problem.uncertainty.k > 0
            else "never (k = 0)"
        )
    )
    lines.append("result       " + ("ok" if status == EXIT_OK else "the start or the goal cannot be used (exit 1)"))
    print("\n".join(lines))
    return status


def _cmd_figures(args: argparse.Namespace, progress: _Progress) -> int:
    from roughnav.io import outputs as rio

    out = FsPath(args.dir)
    doc = rio.read_plan(out)
    try:
        problem, cmap, regions, path, trajectory = _rebuild(doc, out, progress)
    except (KeyError, IndexError, TypeError, AttributeError, ValueError) as exc:
        # a hand-edited or damaged document: bad input, not a bug of the planner
        if isinstance(exc, ValueError) and str(exc).startswith(str(out)):
            raise  # already names the file (ProblemError of the problem table, terrain file errors)
        what = f"missing {exc.args[0]!r}" if isinstance(exc, KeyError) and exc.args else f"{type(exc).__name__}: {exc}"
        raise ValueError(
            f"{out / 'plan.json'}: incomplete or inconsistent document ({what}); expected a complete "
            "roughnav.plan/1 document as written by roughnav plan"
        ) from exc
    written = _plan_figures(out, problem, cmap, regions, path, trajectory)
    print(f"roughnav figures: redrew {out}/: {', '.join(written)}")
    return EXIT_OK


def _portion_stats(cls: Any, portion: dict[str, Any]) -> Any:
    """A PortionStats from a plan.json portion (wall time 0: timings are not kept per portion)."""
    import dataclasses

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


def _rebuild(doc: dict[str, Any], out: FsPath, progress: _Progress) -> tuple[Any, Any, Any, Any, Any]:
    """The problem, cost map, regions, path and trajectory of a ``plan.json`` document.

    The trajectory's configurations are re-placed exactly (its planning
    areas are not stored, so that figure is not redrawn).
    """
    import copy

    import numpy as np

    from roughnav.cost.costmap import cost_map
    from roughnav.io.problem import Problem, ProblemError
    from roughnav.planning.path import Path, Portion
    from roughnav.sensing.visibility import visibility_regions

    d = copy.deepcopy(doc["problem"])
    info = doc["terrain"]
    if info.get("path"):
        d["terrain"]["source"] = info["path"]
    progress.stage("re-reading the terrain")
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
    progress.stage("cost map and visibility regions")
    cmap = cost_map(problem.terrain, problem.cost)
    regions = visibility_regions(problem.terrain, cmap, problem.landmarks, problem.sensor) if problem.landmarks else ()
    path = None
    pd = doc.get("path")
    if pd:
        f = lambda key: np.array([np.nan if v is None else v for v in pd[key]], dtype=np.float64)  # noqa: E731
        portions = tuple(Portion(p["start"], p["end"], frozenset(p["landmarks"])) for p in doc["portions"])
        path = Path(
            cells=np.column_stack([np.asarray(pd["row"], dtype=np.int64), np.asarray(pd["col"], dtype=np.int64)]),
            x=f("x_m"),
            y=f("y_m"),
            gamma=f("gamma"),
            potential=f("potential_m"),
            uncertainty=f("uncertainty_m"),
            landmarks=tuple(tuple(n) for n in pd["landmarks"]),
            portions=portions,
            total_potential=float(pd["total_potential_m"]),
            goal_uncertainty=float(pd["goal_uncertainty_m"]),
            resolution=problem.terrain.resolution,
        )
    trajectory = None
    td = doc.get("trajectory")
    if td:
        from roughnav.planning.trajectory.search import PortionStats, Trajectory
        from roughnav.robot.three_axle.placement import place

        g = lambda key, src=td: np.array([np.nan if v is None else v for v in src[key]], dtype=np.float64)  # noqa: E731
        arcs = td["arcs"]
        x, y, th = g("x_m"), g("y_m"), g("theta_rad")
        stats = tuple(_portion_stats(PortionStats, p) for p in doc["portions"] if p.get("trajectory"))
        trajectory = Trajectory(
            x=x,
            y=y,
            theta=th,
            placement=place(problem.robot, problem.terrain, x, y, th),
            landmark=np.array(td["landmark"], dtype=str),
            pan=g("pan_rad"),
            tilt=g("tilt_rad"),
            distance=g("distance_m"),
            portion=np.asarray(td["portion"], dtype=np.int64),
            control=np.asarray(arcs["control"], dtype=np.int64),
            curvature=g("curvature_per_m", arcs),
            length=g("length_m", arcs),
            turn=g("turn_rad", arcs),
            arc_cost=g("cost_m", arcs),
            hidden_fraction=g("hidden_fraction", arcs),
            cost=float(td["cost_m"]),
            portions=stats,
        )
    return problem, cmap, regions, path, trajectory


# ---------------------------------------------------------------------- parser


_DESCRIPTION = "Uncertainty-aware motion planning for an articulated rover on rough terrain."

_DEMO_EPILOG = """example:
  roughnav demo --out results
      plans the built-in two-landmark example and writes its figures into results/
"""


_PLAN_EPILOG = """example:
  roughnav plan examples/two-landmarks/problem.toml --out results/two-landmarks
      plans the example and writes plan.json, path.csv, trajectory.csv, plan.geojson and PNGs

exit codes: 0 planned, 1 no path (reason printed; plan.json records it), 2 bad input
"""

_CHECK_EPILOG = """example:
  roughnav check examples/real-terrain/problem.toml
"""

_FIGURES_EPILOG = """example:
  roughnav figures results/two-landmarks
"""


_SIMULATE_EPILOG = """example:
  roughnav simulate examples/two-landmarks/problem.toml --runs 200 --out results/simulate/two-landmarks
"""


def _cmd_simulate(args: argparse.Namespace, progress: _Progress) -> int:
    from roughnav.cli.simulate import simulate_command

    if args.runs < 1:
        raise ValueError(f"--runs must be a positive number of runs, got {args.runs}")
    if args.workers < 1:
        raise ValueError(f"--workers must be a positive number of processes, got {args.workers}")
    progress.stage(f"reading {args.problem}")
    problem = _load_problem(args.problem)
    return simulate_command(
        problem,
        args.runs,
        args.out,
        seed=args.seed,
        workers=args.workers,
        progress=progress.enabled,
        figures=not args.no_figures,
    )


def _parser() -> argparse.ArgumentParser:
    # the options are accepted before and after the command; SUPPRESS keeps a subcommand from resetting them
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an error"
    )
    common.add_argument(
        "--quiet", "-q", action="store_true", default=argparse.SUPPRESS, help="no progress messages on stderr"
    )

    parser = argparse.ArgumentParser(
        prog="roughnav",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n  roughnav demo --out results\n"
            "  roughnav check examples/two-landmarks/problem.toml\n"
            "  roughnav plan examples/two-landmarks/problem.toml --out results/two-landmarks\n"
            "  roughnav figures results/two-landmarks\n"
            "  roughnav simulate examples/two-landmarks/problem.toml --runs 200\n\n"
            "exit codes: 0 planned, 1 no path, 2 bad input, 3 internal error, 130 interrupted"
        ),
    )
    from roughnav import __version__

    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress messages on stderr")
    parser.add_argument("--version", action="version", version=f"roughnav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser(
        "demo",
        parents=[common],
        help="plan the built-in example and draw its figures",
        description="Plan the built-in two-landmark example (paper §5) and draw its figures.",
        epilog=_DEMO_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.set_defaults(run=_cmd_demo)

    p = sub.add_parser(
        "plan",
        parents=[common],
        help="plan a problem file and write the outputs",
        description="Plan a problem file: path, then trajectory. Writes plan.json, path.csv, "
        "trajectory.csv, plan.geojson and the figures into DIR.",
        epilog=_PLAN_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("problem", metavar="PROBLEM.toml", help="the problem file (see docs/problem-format.md)")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.add_argument(
        "--mode", choices=("exact", "paper"), default=None, help="path-planning mode (overrides [planner] mode)"
    )
    p.add_argument("--no-figures", action="store_true", help="write the data files only")
    p.add_argument("--json", action="store_true", help="print plan.json on stdout instead of the summary")
    p.add_argument(
        "--no-timings",
        action="store_true",
        help="leave the wall-clock timings out of plan.json (byte-identical output for the same input)",
    )
    p.add_argument(
        "--memory-limit-mb",
        type=float,
        default=None,
        metavar="MB",
        help="refuse (exit 2, before planning) a problem estimated to need more memory "
        "(default: $ROUGHNAV_MEMORY_LIMIT_MB or 8192)",
    )
    p.set_defaults(run=_cmd_plan)

    p = sub.add_parser(
        "check",
        parents=[common],
        help="validate and summarise a problem file without planning",
        description="Validate a problem file and summarise it: map size and resolution, landmarks, "
        "start and goal placement validity. Exit 0 when usable, 1 when the start or "
        "the goal cannot be used, 2 on a mistake in the file.",
        epilog=_CHECK_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("problem", metavar="PROBLEM.toml", help="the problem file")
    p.set_defaults(run=_cmd_check)

    p = sub.add_parser(
        "figures",
        parents=[common],
        help="redraw the figures of a finished plan",
        description="Redraw the figures of a finished plan from DIR/plan.json (the terrain is "
        "re-read from its source and checked against the recorded sha256).",
        epilog=_FIGURES_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dir", metavar="DIR", help="output directory of roughnav plan (holding plan.json)")
    p.set_defaults(run=_cmd_figures)

    p = sub.add_parser(
        "simulate",
        parents=[common],
        help="simulate executions of the landmark-aware and landmark-blind plans",
        description="Plan PROBLEM.toml with its landmarks and without them (uncertainty bounds lifted), "
        "execute each plan N times on the same seeds (odometry drift, landmark fixes, EKF, "
        "pure pursuit) and print both success rates. Writes simulate.json and figures "
        "into DIR.",
        epilog=_SIMULATE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("problem", metavar="PROBLEM.toml", help="the problem file")
    p.add_argument("--runs", type=int, default=200, metavar="N", help="runs per plan (default: 200)")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (default: 0)")
    p.add_argument("--workers", type=int, default=1, help="processes (default: 1)")
    p.add_argument("--no-figures", action="store_true", help="write simulate.json only")
    p.set_defaults(run=_cmd_simulate)
    return parser


# ---------------------------------------------------------------------- entry point


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``roughnav`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 planned, 1 no path, 2 bad input, 130 interrupted.
    """
    parser = _parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # argparse: --help / --version (0) or bad arguments (2)
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if getattr(args, "run", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    progress = _Progress(args.quiet)
    try:
        return int(args.run(args, progress))
    except KeyboardInterrupt:
        print("roughnav: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:
        return _report(exc, args.debug)


def _report(exc: BaseException, debug: bool) -> int:
    """Print one line for ``exc`` on stderr (and the traceback with ``debug``); return the exit code."""
    from roughnav.errors import NoPathError

    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    if isinstance(exc, NoPathError):
        print(f"roughnav: no path ({exc.reason}): {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_NO_PATH
    if isinstance(exc, (ValueError, OSError)):
        print(f"roughnav: error: {_one_line(str(exc) or type(exc).__name__)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(
        f"roughnav: internal error ({type(exc).__name__}): {_one_line(str(exc))} (run with --debug for the traceback)",
        file=sys.stderr,
    )
    return EXIT_INTERNAL


def _one_line(text: str) -> str:
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
