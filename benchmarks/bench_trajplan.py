"""Trajectory planning: the built-in example end to end, and per portion against OMPL.

1. End to end, warm (in process, numba compiled) and cold (a fresh process
   with a warm numba cache: the ``roughnav plan`` CLI, and ``python -c``
   calling :func:`roughnav.plan`). Targets: < 1 s warm, < 5 s cold.
2. Placements precomputed over every (cell, heading bin) of the planning
   areas (the paper's preprocessing, §4.1) against the on-demand search.
3. Per portion of the built-in example's path: roughnav's lattice search
   against OMPL's RRTConnect in a Reeds–Shepp space (turning radius
   1/κ_max) bounded by the planning area's box, with roughnav's validity as
   OMPL's state validity checker (inside the planning area and
   :func:`roughnav.is_valid`; in landmark portions also the landmark in
   sight, checked like the lattice does), from the configuration where
   roughnav's previous portion stopped to the configuration where roughnav
   stopped this one. Success over 20 runs (OMPL's RNG is seeded once per
   process, so the runs are reproducible), median time and median
   cost-weighted length ∫Γ ds of the results (both sampled at res/2).
   OMPL is shown after its solve (2 s budget) and after its path
   simplification (shortcutting, 2 s budget), with the cost of each. Its validity checker is a
   Python callback, one state per call: that overhead is part of what a Python user of OMPL pays.
   Goal: >= 5x faster at lower cost.

Run: ``.venv/bin/python benchmarks/bench_trajplan.py [--quick]``.
"""

from __future__ import annotations

import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path as FsPath

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _timing import interleaved, machine, table

ROOT = FsPath(__file__).resolve().parents[1]
SEED = 2026


def _ompl():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:  # pragma: no cover - the bench extra is missing
        return None
    if hasattr(ou, "setLogLevel"):
        ou.setLogLevel(ou.LogLevel.LOG_NONE if hasattr(ou, "LogLevel") else ou.LOG_NONE)
    if not getattr(_ompl, "_seeded", False):
        ou.RNG.setSeed(SEED)  # once per process, before any sampler exists
        _ompl._seeded = True
    return ob, og


def _problem():
    import roughnav

    ex = roughnav.two_landmarks()
    return ex, roughnav.Robot(), roughnav.LatticeParams()


def _plan(ex, robot, lattice):
    import roughnav

    return roughnav.plan(
        ex.terrain,
        robot,
        ex.landmarks,
        ex.start,
        ex.goal,
        cost=ex.cost,
        sensor=ex.sensor,
        uncertainty=ex.uncertainty,
        lattice=lattice,
    )


# ---------------------------------------------------------------------- 1) end to end
def end_to_end(quick: bool) -> str:
    ex, robot, lattice = _problem()
    p = _plan(ex, robot, lattice)  # compile / warm
    reps = 3 if quick else 9
    stages: dict[str, list[float]] = {k: [] for k in p.timings}
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        p = _plan(ex, robot, lattice)
        walls.append(time.perf_counter() - t0)
        for k, v in p.timings.items():
            stages[k].append(v)
    rows = [{"stage": k, "median [s]": statistics.median(v)} for k, v in stages.items()]
    rows.append({"stage": "plan() wall, warm", "median [s]": statistics.median(walls)})
    # cold: a fresh process, numba cache warm (the warm run above filled it)
    code = (
        "import roughnav; ex = roughnav.two_landmarks(); "
        "roughnav.plan(ex.terrain, roughnav.Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost, "
        "sensor=ex.sensor, uncertainty=ex.uncertainty)"
    )
    py = sys.executable
    cli = os.path.join(os.path.dirname(py), "roughnav")
    colds = {"python -c 'roughnav.plan(...)', cold": [py, "-c", code]}
    problem = ROOT / "examples" / "two-landmarks" / "problem.toml"
    if os.path.exists(cli) and problem.exists():
        out = tempfile.mkdtemp(prefix="roughnav-bench-")
        colds["roughnav plan two-landmarks --no-figures, cold"] = [
            cli,
            "plan",
            str(problem),
            "--out",
            out,
            "--no-figures",
            "--quiet",
        ]
    for name, cmd in colds.items():
        subprocess.run(cmd, check=True, capture_output=True)  # fill the cache for this entry point
        ts = []
        for _ in range(2 if quick else 5):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            ts.append(time.perf_counter() - t0)
        rows.append({"stage": name, "median [s]": statistics.median(ts)})
    for r in rows:
        if r["stage"].startswith("plan() wall"):
            r["target [s]"] = 1.0
        elif "cold" in r["stage"]:
            r["target [s]"] = 5.0
    tr = p.trajectory
    rows.append(
        {
            "stage": f"trajectory: {len(tr)} configurations, {len(tr.portions)} portions, "
            f"{sum(s.expansions for s in tr.portions)} expansions, "
            f"{sum(s.placements for s in tr.portions)} placements + "
            f"{sum(s.validity_checks for s in tr.portions)} validity checks",
            "median [s]": "",
        }
    )
    return table(
        "Built-in example end to end (two_landmarks, 300x300 at 0.1 m)", rows, ["stage", "median [s]", "target [s]"]
    )


# ---------------------------------------------------------------------- 2) precomputed vs on demand
def precompute_vs_on_demand(quick: bool) -> str:
    import roughnav

    ex, robot, lattice = _problem()
    p = _plan(ex, robot, lattice)
    tr = p.trajectory
    t = ex.terrain
    bins = lattice.heading_bins
    areas = tr.areas[:1] if quick else tr.areas
    xs, ys = [], []
    for a in areas:
        rr, cc = np.nonzero(a.mask)
        x, y = t.index_to_world(rr + a.row0, cc + a.col0)
        xs.append(x)
        ys.append(y)
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    th = 2 * np.pi * np.arange(bins) / bins
    X = np.repeat(x, bins)
    Y = np.repeat(y, bins)
    TH = np.tile(th, x.size)
    n_cfg = X.size
    searched = sum(s.time for s in tr.portions[: len(areas)])
    res = interleaved(
        {
            "precompute is_valid": lambda: roughnav.is_valid(robot, t, X, Y, TH),
            "on-demand search": lambda: _plan(ex, robot, lattice),
        },
        repeats=1 if quick else 3,
    )
    rows = [
        {
            "variant": f"precompute: is_valid on every (cell, bin) of {len(areas)} area(s)",
            "configurations": n_cfg,
            "time [s]": res["precompute is_valid"],
        },
        {
            "variant": "on demand: the lattice searches of those portions (inside plan())",
            "configurations": sum(s.placements + s.validity_checks for s in tr.portions[: len(areas)]),
            "time [s]": searched,
        },
        {
            "variant": "ratio precompute / on demand",
            "configurations": "",
            "time [s]": res["precompute is_valid"] / max(searched, 1e-9),
        },
    ]
    return table(
        "Placements: precomputed over the planning areas vs on demand", rows, ["variant", "configurations", "time [s]"]
    )


# ---------------------------------------------------------------------- 3) OMPL per portion
def _weighted_length(t, gamma, x, y) -> float:
    """∫Γ ds along a densely sampled planar curve (Γ of the cell entered)."""
    r, c = t.nearest_cell(x[1:], y[1:])
    return float((np.hypot(np.diff(x), np.diff(y)) * gamma[r, c]).sum())


def _dense_roughnav(t, tr, sel_arcs):
    import roughnav

    r = roughnav.Robot().bounding_radius
    xs, ys = [tr.x[sel_arcs[0] : sel_arcs[0] + 1]], [tr.y[sel_arcs[0] : sel_arcs[0] + 1]]
    cnt = roughnav.arc_sample_count(tr.length[sel_arcs], tr.turn[sel_arcs], t.resolution, r)
    n = int(cnt.max())
    ax, ay, _ = roughnav.arc_samples(
        tr.x[sel_arcs],
        tr.y[sel_arcs],
        tr.theta[sel_arcs],
        tr.curvature[sel_arcs],
        tr.length[sel_arcs],
        tr.turn[sel_arcs],
        n,
        cnt,
    )
    xs.append(ax.reshape(-1))
    ys.append(ay.reshape(-1))
    return np.concatenate(xs), np.concatenate(ys)


def _ompl_problem(ob, og, t, area, q0, q1, valid, max_curvature):
    ah, aw = area.mask.shape
    x0, x1 = t.index_to_world(0, area.col0)[0], t.index_to_world(0, area.col0 + aw - 1)[0]
    y0, y1 = t.index_to_world(area.row0, 0)[1], t.index_to_world(area.row0 + ah - 1, 0)[1]
    space = ob.ReedsSheppStateSpace(1.0 / max_curvature)
    b = ob.RealVectorBounds(2)
    b.setLow(0, x0)
    b.setHigh(0, x1)
    b.setLow(1, y0)
    b.setHigh(1, y1)
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.5 * t.resolution / space.getMaximumExtent())
    s = space.allocState()
    s.setX(q0[0])
    s.setY(q0[1])
    s.setYaw(q0[2])
    g = space.allocState()
    g.setX(q1[0])
    g.setY(q1[1])
    g.setYaw(q1[2])
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(si))
    return ss


def _ompl_cost(ss, t, gamma) -> float:
    path = ss.getSolutionPath()
    path.interpolate(max(2, int(math.ceil(path.length() / (0.5 * t.resolution))) + 1))
    st = [path.getState(i) for i in range(path.getStateCount())]
    return _weighted_length(t, gamma, np.array([q.getX() for q in st]), np.array([q.getY() for q in st]))


def ompl_per_portion(quick: bool) -> str:
    mods = _ompl()
    if mods is None:
        return "### OMPL comparison\n\nompl is not installed (pip install ompl: the bench extra); skipped.\n"
    ob, og = mods
    import roughnav
    from roughnav.sensing.sensor import SensorModel  # the same visibility rule as the lattice

    ex, robot, lattice = _problem()
    t = ex.terrain
    p = _plan(ex, robot, lattice)
    tr = p.trajectory
    gamma = np.where(np.isfinite(p.costmap.cost), p.costmap.cost, lattice.forbidden_cost).clip(
        1, lattice.forbidden_cost
    )
    lms = {lm.name: np.asarray(lm.position(t)) for lm in ex.landmarks}
    model = SensorModel.of(ex.sensor, robot)
    pmin, pmax, tmin, tmax = model.limits
    runs = 4 if quick else 20
    budget = 2.0
    portions = list(range(len(tr.portions)) if not quick else range(min(2, len(tr.portions))))
    problems = []
    for k in portions:
        area = tr.areas[k]
        idx = np.flatnonzero(tr.portion == k)
        first = int(idx[0]) - 1 if k > 0 else 0
        last = int(idx[-1])
        q0 = (tr.x[first], tr.y[first], tr.theta[first])
        q1 = (tr.x[last], tr.y[last], tr.theta[last])
        dx, dy = _dense_roughnav(t, tr, np.arange(first, last))
        names = sorted(p.path.portions[k].landmarks)
        ah, aw = area.mask.shape

        def valid(state, area=area, names=names, ah=ah, aw=aw):
            x, y, th = state.getX(), state.getY(), state.getYaw()
            r, c = t.nearest_cell(x, y)
            lr, lc = r - area.row0, c - area.col0
            if not (0 <= lr < ah and 0 <= lc < aw and area.mask[lr, lc]):
                return False
            if not names:
                return bool(roughnav.is_valid(robot, t, x, y, th))
            pl = roughnav.place(robot, t, x, y, th)
            if not bool(pl.valid):
                return False
            head = model.position(pl.origin, pl.sensor_axes)
            for n in names:
                v = lms[n] - head
                f, left, up = (float(v @ pl.sensor_axes[i]) for i in range(3))
                d = math.sqrt(f * f + left * left + up * up)
                pan, tilt = math.atan2(left, f), math.atan2(up, math.hypot(f, left))
                if (
                    ex.sensor.d_min <= d <= ex.sensor.d_max
                    and pmin <= pan <= pmax
                    and tmin <= tilt <= tmax
                    and bool(roughnav.line_of_sight(t, head[None], lms[n], margin=ex.sensor.margin)[0])
                ):
                    return True
            return False

        problems.append(
            dict(
                k=k,
                area=area,
                q0=q0,
                q1=q1,
                valid=valid,
                names=names,
                ours_cost=_weighted_length(t, gamma, dx, dy),
                ours=[],
                solve=[],
                total=[],
                raw=[],
                simp=[],
                ok=0,
            )
        )
    # interleaved: one roughnav plan, then one OMPL run per portion, repeated
    for _ in range(runs):
        pl = _plan(ex, robot, lattice)
        for pr in problems:
            pr["ours"].append(pl.trajectory.portions[pr["k"]].time)
            ss = _ompl_problem(ob, og, t, pr["area"], pr["q0"], pr["q1"], pr["valid"], lattice.max_curvature)
            t0 = time.perf_counter()
            solved = ss.solve(budget)
            exact = bool(solved) and ss.haveExactSolutionPath()
            pr["solve"].append(time.perf_counter() - t0)
            if exact:
                pr["raw"].append(_ompl_cost(ss, t, gamma))
                t1 = time.perf_counter()
                ss.simplifySolution(budget)
                t2 = time.perf_counter()
                pr["simp"].append(_ompl_cost(ss, t, gamma))
                pr["total"].append(pr["solve"][-1] + (t2 - t1))
                pr["ok"] += 1
            else:
                pr["total"].append(pr["solve"][-1])
    return _ompl_table(problems, runs, budget)


def _ompl_table(problems: list[dict], runs: int, budget: float) -> str:
    """The per-portion table of :func:`ompl_per_portion` (medians over the interleaved runs)."""
    med = lambda v: statistics.median(v) if v else float("nan")  # noqa: E731
    rows = []
    for pr in problems:
        ours = med(pr["ours"])
        rows.append(
            {
                "portion": pr["k"],
                "landmarks": ", ".join(pr["names"]) or "-",
                "area cells": pr["area"].cells,
                "roughnav [s]": ours,
                "roughnav ∫Γds [m]": pr["ours_cost"],
                f"OMPL ok /{runs}": pr["ok"],
                "OMPL solve [s]": med(pr["solve"]),
                "OMPL raw ∫Γds [m]": med(pr["raw"]),
                "OMPL solve+simplify [s]": med(pr["total"]),
                "OMPL simplified ∫Γds [m]": med(pr["simp"]),
                "speed-up vs solve": med(pr["solve"]) / max(ours, 1e-9),
                "speed-up vs solve+simplify": med(pr["total"]) / max(ours, 1e-9),
            }
        )
    cols = [
        "portion",
        "landmarks",
        "area cells",
        "roughnav [s]",
        "roughnav ∫Γds [m]",
        f"OMPL ok /{runs}",
        "OMPL solve [s]",
        "OMPL raw ∫Γds [m]",
        "OMPL solve+simplify [s]",
        "OMPL simplified ∫Γds [m]",
        "speed-up vs solve",
        "speed-up vs solve+simplify",
    ]
    return table(
        f"Per portion: roughnav lattice A* vs OMPL RRTConnect (Reeds-Shepp, {budget:g} s budget), interleaved runs",
        rows,
        cols,
    )


SECTIONS = {"end-to-end": end_to_end, "precompute": precompute_vs_on_demand, "ompl": ompl_per_portion}


def main(quick: bool = False, sections: tuple[str, ...] = tuple(SECTIONS)) -> str:
    """Run the trajectory-planning benchmarks; Markdown tables."""
    parts = [f"Machine: {machine()}", ""] + [SECTIONS[name](quick) for name in sections]
    return "\n".join(parts)


if __name__ == "__main__":
    chosen = tuple(a for a in sys.argv[1:] if a in SECTIONS) or tuple(SECTIONS)
    print(main(quick="--quick" in sys.argv, sections=chosen))
    sys.stdout.flush()
    os._exit(0)  # skip the OMPL bindings' reference-leak report at interpreter exit
