"""Site scale: the default model end to end on a rover site, beside one MCP_Geometric pass.

Grids of 512², 1024², 2048², 4096² cells at 0.1 m (quick: 256², 512²): a
synthetic rover terrain (:func:`site_problem`: fractal relief σ = 5 cm, one
rock per 200 m², 2.5 m hills about every 30 m along the diagonal, 5 m to
alternate sides of it, whose tops carry the landmarks), start (3, 3) m and
goal 3 m from the far corner (clear of the map border, which the plane fit
leaves unknown), the rover ``Robot()`` and **every parameter at its
default** (``CostParams()``, ``SensorParams()``, ``UncertaintyParams()``
with the dilated cost Γ(P, I), ``LatticeParams()``, exact mode with the A*
heuristic, the default memory and time limits): what ``roughnav plan`` runs.

Each case runs in its own child process (``python bench_site.py --child N``):
it builds the terrain (timed: ``synthetic_terrain``), asks
:func:`roughnav.planning.budget.estimate_plan_memory` for the estimate,
runs :func:`roughnav.plan` (the stage times of ``Plan.timings``), reads its
own peak resident set (``resource.getrusage(RUSAGE_SELF).ru_maxrss``, the
peak of the whole process: terrain, plan and the interpreter, before MCP
runs), then times one ``skimage.graph.MCP_Geometric`` pass (construction,
``find_costs`` to the goal and traceback) on the same cost map (the
undilated Γ of the plan's cost map, forbidden cells impassable). The default
model (``UncertaintyParams()``: exact for its first
``max(exact_labels, exact_labels_per_cell × cells)`` labels, then the gap
0.05, certified Π <= 1.05·Π*; the column "Π / lower bound" is the ratio the
search certifies, 1.0 when it ended exact); ``--exact`` adds the exact
search (``gap = 0``), which the memory limit refuses from 2048² on. A
refused case reports the refusal's message. One run per case (a 4096² case takes
minutes); the child compiles nothing new after the first case (numba's
cache), and the first, smallest case is run once before to warm it.
"""

from __future__ import annotations

import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path as FsPath

import numpy as np

sys.path.insert(0, str(FsPath(__file__).parent))
from _timing import machine, table

RES = 0.1
HILL_SPACING = 30.0  # [m] along the diagonal
ROCK_DENSITY = 0.005  # rocks per m²
DEFAULT = -1.0  # the gap argument of a child that runs UncertaintyParams() as it is
HILL_OFFSET = 5.0  # [m] to alternate sides of the diagonal


def site_problem(n: int, seed: int = 0):
    """Terrain, landmarks, start and goal of the site benchmark on an n x n grid at 0.1 m."""
    from roughnav import Landmark
    from roughnav.terrain.synthetic import Hill, synthetic_terrain

    size = n * RES
    count = max(1, round(size * math.sqrt(2.0) / HILL_SPACING))
    hills = []
    for i in range(count):
        t = (i + 0.5) / count  # evenly along the diagonal, half a spacing from either corner
        off = (1 if i % 2 else -1) * HILL_OFFSET / math.sqrt(2.0)
        x = min(max(t * size + off, 3.0), size - 3.0)
        y = min(max(t * size - off, 3.0), size - 3.0)
        hills.append(Hill(x, y, 2.5, 1.5, f"hill {i + 1:02d}"))
    syn = synthetic_terrain(
        (n, n), RES, seed=seed, roughness=0.05, beta=2.4, hills=tuple(hills), rocks=int(ROCK_DENSITY * size * size)
    )
    landmarks = tuple(Landmark(px, py, z=pz + 0.3, name=name) for name, (px, py, pz) in sorted(syn.peaks.items()))
    return syn.terrain, landmarks, (3.0, 3.0, math.radians(45.0)), (size - 3.0, size - 3.0, math.radians(45.0))


def _mcp_seconds(cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    from skimage.graph import MCP_Geometric

    c = np.where(np.isfinite(cost), cost, -1.0)  # skimage: negative = impassable
    t0 = time.perf_counter()
    m = MCP_Geometric(c, fully_connected=True)
    m.find_costs([start], [goal])
    m.traceback(goal)
    return time.perf_counter() - t0


def child(n: int, gap: float = DEFAULT) -> dict[str, object]:
    """One case, in this process: the numbers of one row (see the module docstring).

    ``gap``: ``UncertaintyParams.gap`` (0: the exact search; :data:`DEFAULT`: the default model).
    """
    from roughnav import Robot, plan
    from roughnav.errors import InputError, NoPathError
    from roughnav.planning.budget import estimate_plan_memory
    from roughnav.planning.trajectory.lattice import LatticeParams
    from roughnav.sensing.uncertainty import UncertaintyParams

    t0 = time.perf_counter()
    terrain, landmarks, qs, qg = site_problem(n)
    row: dict[str, object] = {"n": n, "gap": gap, "landmarks": len(landmarks), "synthetic_s": time.perf_counter() - t0}
    unc = UncertaintyParams() if gap == DEFAULT else UncertaintyParams(gap=gap)
    est = estimate_plan_memory(terrain, landmarks, unc, LatticeParams())
    row["estimate_mb"] = est.total_mb
    row["estimate"] = est.describe()
    try:
        p = plan(terrain, Robot(), landmarks, qs, qg, uncertainty=unc)
    except InputError as e:
        row["result"] = f"refused: {e}"
        row["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        return row
    except NoPathError as e:
        row["result"] = f"no path ({e.reason}): {e}"
        row["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        return row
    row["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    row["result"] = "path"
    row.update({f"{k}_s": v for k, v in p.timings.items()})
    row["labels"] = p.wavefront.labels
    row["potential_m"] = p.path.total_potential
    row["certified_ratio"] = p.wavefront.certified_ratio
    cost = p.costmap.cost
    start = terrain.nearest_cell(qs[0], qs[1])
    goal = terrain.nearest_cell(qg[0], qg[1])
    del p
    row["mcp_s"] = _mcp_seconds(cost, start, goal)
    return row


def _run_child(n: int, gap: float = DEFAULT) -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, __file__, "--child", str(n), str(gap)], capture_output=True, text=True, check=False
    )
    for line in reversed(out.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    return {"n": n, "result": f"child failed (exit {out.returncode}): {out.stderr.strip().splitlines()[-1:]}"}


def main(quick: bool = False, exact: bool = False) -> str:
    sizes = (256, 512) if quick else (512, 1024, 2048, 4096)
    _run_child(128)  # compile every kernel once (numba's cache), so that no case times a compilation
    out = [] if __name__ != "__main__" else [f"Machine: {machine()}\n"]  # run.py names the machine
    for gap in (DEFAULT, 0.0) if exact else (DEFAULT,):
        rows = []
        for n in sizes:
            r = _run_child(n, gap)
            rows.append(r)
            print(f"# {n}², gap {gap:g}: {json.dumps(r)}", file=sys.stderr, flush=True)
        out.append(_report(rows, gap))
    return "\n".join(out)


def _report(rows: list[dict[str, object]], gap: float) -> str:
    table_rows = []
    ok_n, ok_t = [], []
    for r in rows:
        planned = r.get("result") == "path"
        total = float(r["total_s"]) if planned else math.nan  # type: ignore[arg-type]
        mcp = float(r["mcp_s"]) if planned else math.nan  # type: ignore[arg-type]
        peak = float(r.get("peak_mb", math.nan))  # type: ignore[arg-type]
        est = float(r.get("estimate_mb", math.nan))  # type: ignore[arg-type]
        if planned:
            ok_n.append(float(r["n"]) ** 2)  # type: ignore[arg-type]
            ok_t.append(total)
        table_rows.append(
            {
                "grid (0.1 m)": f"{r['n']}²",
                "landmarks": r.get("landmarks", ""),
                "synthetic [s]": r.get("synthetic_s", math.nan),
                "plan() [s]": total,
                "cost map [s]": r.get("costmap_s", ""),
                "visibility [s]": r.get("visibility_s", ""),
                "propagation [s]": r.get("propagation_s", ""),
                "trajectory [s]": r.get("trajectory_s", ""),
                "labels": r.get("labels", ""),
                "peak RSS [MiB]": peak,
                "estimate [MiB]": est,
                "estimate / peak": est / peak if peak > 0 else math.nan,
                "MCP [s]": mcp,
                "plan / MCP": total / mcp if planned else "",
                "Π [m]": r.get("potential_m", ""),
                "Π / lower bound": r.get("certified_ratio", ""),
                "result": str(r.get("result", ""))[:160],
            }
        )
    cols = list(table_rows[0])
    slope = float(np.polyfit(np.log(ok_n), np.log(ok_t), 1)[0]) if len(ok_n) >= 2 else math.nan
    title = "default model" if gap == DEFAULT else f"exact search, UncertaintyParams(gap={gap:g})"
    return "\n".join(
        [
            table(f"Site scale: {title} end to end (plan()) beside one MCP_Geometric pass", table_rows, cols),
            "Peak RSS: ru_maxrss of the case's child process (terrain + plan, before MCP).",
            f"Log-log slope of plan() time against cells over the planned cases: {slope:.3f}\n",
            "Estimates: " + "; ".join(f"{r['n']}²: {r.get('estimate', '')}" for r in rows) + "\n",
        ]
    )


if __name__ == "__main__":
    if "--child" in sys.argv:
        i = sys.argv.index("--child")
        print(json.dumps(child(int(sys.argv[i + 1]), float(sys.argv[i + 2]) if len(sys.argv) > i + 2 else DEFAULT)))
    else:
        print(main("--quick" in sys.argv, "--exact" in sys.argv))
