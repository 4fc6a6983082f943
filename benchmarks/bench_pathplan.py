"""Path planning: the wavefront propagation beside skimage MCP_Geometric and scipy Dijkstra.

Grids of 256², 512², 1024², 2048² cells (quick: 256², 512²) at 0.1 m, start
in one corner, goal in the far corner.

* Landmark-free full propagation, no heuristic, ``I_max = inf``, no
  dilation, against skimage ``MCP_Geometric`` (construction + find_costs to
  the goal + traceback) and ``scipy.sparse.csgraph.dijkstra`` (with and
  without building the CSR graph), on Γ = 1 + 2·|smooth fractal field| with
  about 8 % forbidden cells.
* 5 landmarks, on a rover's problem (:func:`rover_problem`): a synthetic
  terrain (fractal relief σ = 5 cm, one rock per 100 m², five 2.5 m hills
  whose tops carry the landmarks, 15 m to alternate sides of the diagonal),
  its real cost map (``CostParams()``: Γ about 1.1–2, rocks and hill flanks
  forbidden), the landmarks' real visibility regions (``SensorParams``
  with ``d_max = 12 m``), start (1, 1) m and goal 1 m from the far corner.
  Two parameter sets, as a rover engineer would choose them:

  ``rover``: k = 0.03 m/m, I_0 = 0.1 m, I_max = 3 m, I_goal_max = 1.5 m,
  floor 0.1 m (localization accuracy);
  ``harsh``: k = 0.05 m/m, I_max = 2 m, I_goal_max = 1 m, same I_0 and
  floor (more drift, tighter bounds; up to 1024²).

  ``exact`` (Π order), ``paper`` and ``exact`` with the A* heuristic; a
  budget of 20 labels per cell stops runaway cases (reported as "budget").
  "Π/Π_free" is the optimum over the landmark-free shortest path: above 1
  when the bounds force a detour through the visibility regions.

The search is timed alone: no dilation (``dilate_cost=False``), landmark
distances prebuilt. Medians over interleaved repeats; ratios to
MCP_Geometric on the same cost grid in the same run; the log-log slope of
time against cell count.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path as FsPath

import numpy as np

sys.path.insert(0, str(FsPath(__file__).parent))
from _timing import interleaved, machine, table
from roughnav.cost.costmap import CostParams, cost_map
from roughnav.planning.path import propagate
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams, distance_stack, visibility_regions
from roughnav.terrain.synthetic import Hill, fractal_surface, synthetic_terrain

RES = 0.1
LABELS_PER_CELL = 20  # label budget of the landmark cases (memory: ~40 bytes per label)


def cost_grid(n: int, seed: int = 0) -> np.ndarray:
    """Γ = 1 + 2·|field| with the highest ~8 % of a second field forbidden; corners free."""
    a = fractal_surface((n, n), RES, amplitude=1.0, beta=2.6, seed=seed)
    b = fractal_surface((n, n), RES, amplitude=1.0, beta=3.0, cutoff=n * RES / 8, seed=seed + 1)
    cost = 1.0 + 2.0 * np.minimum(np.abs(a), 2.0)
    cost[b > np.quantile(b, 0.92)] = np.inf
    for r, c in ((0, 0), (n - 1, n - 1)):
        cost[max(r - 2, 0) : r + 3, max(c - 2, 0) : c + 3] = 1.0
    # forbid what the start corner cannot reach, so that every search sees the same graph
    from scipy import ndimage

    lab, _ = ndimage.label(np.isfinite(cost), structure=np.ones((3, 3), dtype=bool))
    cost[lab != lab[0, 0]] = np.inf
    if not np.isfinite(cost[n - 1, n - 1]):
        # carve a diagonal corridor to the far corner
        i = np.arange(n)
        cost[i, i] = np.where(np.isfinite(cost[i, i]), cost[i, i], 3.0)
        cost[i[1:], i[:-1]] = np.where(np.isfinite(cost[i[1:], i[:-1]]), cost[i[1:], i[:-1]], 3.0)
    return cost


PARAMS = {
    "rover": UncertaintyParams(k=0.03, initial=0.1, max=3.0, goal_max=1.5, floor=0.1, dilate_cost=False),
    "harsh": UncertaintyParams(k=0.05, initial=0.1, max=2.0, goal_max=1.0, floor=0.1, dilate_cost=False),
}


def rover_problem(n: int, seed: int = 0):
    """Cost map, landmark distances (5, n, n), d_max, start and goal cells of the landmark benchmark."""
    size = n * RES
    hills = []
    for i in range(5):
        t = (i + 1) / 6
        off = (1 if i % 2 else -1) * 15.0 / math.sqrt(2.0)  # 15 m off the diagonal, alternate sides
        x = min(max(t * size + off, 2.0), size - 2.0)
        y = min(max(t * size - off, 2.0), size - 2.0)
        hills.append(Hill(x, y, 2.5, 1.5, f"hill {i + 1}"))
    syn = synthetic_terrain(
        (n, n), RES, seed=seed, roughness=0.05, beta=2.4, hills=tuple(hills), rocks=int(0.01 * size * size)
    )
    cm = cost_map(syn.terrain, CostParams())
    landmarks = tuple(Landmark(px, py, z=pz + 0.3, name=name) for name, (px, py, pz) in sorted(syn.peaks.items()))
    sensor = SensorParams(d_max=12.0)
    d = distance_stack(visibility_regions(syn.terrain, cm, landmarks, sensor))
    start = syn.terrain.nearest_cell(1.0, 1.0)
    goal = syn.terrain.nearest_cell(size - 1.0, size - 1.0)
    return cm.cost, d, sensor.d_max, start, goal


def _mcp_cells(cost: np.ndarray, start, goal):
    from skimage.graph import MCP_Geometric

    c = np.where(np.isfinite(cost), cost, -1.0)  # skimage: negative = impassable

    def run():
        m = MCP_Geometric(c, fully_connected=True)
        m.find_costs([start], [goal])
        return m.traceback(goal)

    return run


def _mcp(cost: np.ndarray):
    from skimage.graph import MCP_Geometric

    n = cost.shape[0]
    c = np.where(np.isfinite(cost), cost, -1.0)  # skimage: negative = impassable

    def run():
        m = MCP_Geometric(c, fully_connected=True)
        m.find_costs([(0, 0)], [(n - 1, n - 1)])
        return m.traceback((n - 1, n - 1))

    return run


def _graph(cost: np.ndarray):
    import scipy.sparse

    h, w = cost.shape
    idx = np.arange(h * w).reshape(h, w)
    flat = cost.reshape(-1)
    rows, cols, vals = [], [], []
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            a = idx[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)].reshape(-1)
            b = idx[max(0, dr) : h + min(0, dr), max(0, dc) : w + min(0, dc)].reshape(-1)
            ok = np.isfinite(flat[a]) & np.isfinite(flat[b])
            rows.append(a[ok])
            cols.append(b[ok])
            vals.append(RES * (math.sqrt(2.0) if dr and dc else 1.0) * flat[b[ok]])
    return scipy.sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w)
    )


def main(quick: bool = False) -> str:
    from scipy.sparse.csgraph import dijkstra

    sizes = (256, 512) if quick else (256, 512, 1024, 2048)
    free = UncertaintyParams(k=0.0, initial=0.0, max=math.inf, goal_max=math.inf, dilate_cost=False)
    rows_free, rows_lm = [], []
    t_ours, t_exact = [], []
    for n in sizes:
        cost = cost_grid(n)
        goal = (n - 1, n - 1)
        repeats = 5 if n <= 512 else 3 if n <= 1024 else 1
        g = _graph(cost)
        # the same search through the label kernel of the landmark searches (a landmark seen nowhere): what
        # the one-label Dijkstra kernel that propagate uses without landmarks saves (docs/architecture.md)
        nowhere = np.full((1, n, n), np.nan)
        cases = {
            "roughnav": lambda cost=cost, goal=goal: propagate(cost, RES, (0, 0), goal, uncertainty=free),
            "label kernel": lambda cost=cost, goal=goal, nowhere=nowhere: propagate(
                cost, RES, (0, 0), goal, distances=nowhere, d_max=1.0, uncertainty=free
            ),
            "MCP_Geometric": _mcp(cost),
            "dijkstra": lambda g=g: dijkstra(g, indices=0),
            "dijkstra+graph": lambda cost=cost: dijkstra(_graph(cost), indices=0),
        }
        t = interleaved(cases, repeats=repeats, warmup=1 if n <= 1024 else 0)
        wf = propagate(cost, RES, (0, 0), goal, uncertainty=free)
        rows_free.append(
            {
                "cells": f"{n}²",
                "roughnav [s]": t["roughnav"],
                "MCP_Geometric [s]": t["MCP_Geometric"],
                "dijkstra [s]": t["dijkstra"],
                "dijkstra+graph [s]": t["dijkstra+graph"],
                "roughnav / MCP": t["roughnav"] / t["MCP_Geometric"],
                "label kernel [s]": t["label kernel"],
                "label kernel / roughnav": t["label kernel"] / t["roughnav"],
                "expanded": wf.expanded,
            }
        )
        t_ours.append(t["roughnav"])
        del g, nowhere

        del cost
        lm_cost, d, d_max, start, goal = rover_problem(n)
        free_pi = propagate(lm_cost, RES, start, goal, uncertainty=free).path.total_potential
        for variant, u in PARAMS.items():
            if variant == "harsh" and n > 1024:
                continue  # an infeasible harsh case exhausts the budget: minutes at 2048²
            kw = dict(distances=d, d_max=d_max, uncertainty=u, max_labels=LABELS_PER_CELL * n * n)
            res: dict[str, object] = {}

            def case(name: str, mode: str, heuristic: bool):
                def run():
                    res[name] = propagate(lm_cost, RES, start, goal, mode=mode, heuristic=heuristic, **kw)

                return run

            lm_cases = {
                "MCP_Geometric": _mcp_cells(lm_cost, start, goal),
                "exact": case("exact", "exact", False),
                "paper": case("paper", "paper", False),
                "exact+A*": case("exact+A*", "exact", True),
            }
            # the kernel is compiled by then: no warm-up run on the large grids
            tl = interleaved(lm_cases, repeats=repeats, warmup=1 if n <= 512 else 0)
            row = {"cells": f"{n}²", "params": variant, "MCP_Geometric [s]": tl["MCP_Geometric"]}
            for k in ("exact", "paper", "exact+A*"):
                wf = res[k]
                row[f"{k} [s]"] = tl[k]
                row[f"{k} / MCP"] = tl[k] / tl["MCP_Geometric"]
                row[f"{k} labels"] = wf.labels
                row[f"{k} result"] = "path" if wf.path is not None else wf.reason
            best = res["exact"].path
            row["Π/Π_free"] = best.total_potential / free_pi if best is not None else math.nan
            rows_lm.append(row)
            if variant == "rover":
                t_exact.append(tl["exact"])

    cells = np.array([n * n for n in sizes], dtype=float)
    slope = float(np.polyfit(np.log(cells), np.log(t_ours), 1)[0])
    slope_exact = float(np.polyfit(np.log(cells), np.log(t_exact), 1)[0])
    out = [
        f"Machine: {machine()}\n",
        table(
            "Path planning: landmark-free full propagation (goal in the far corner)",
            rows_free,
            [
                "cells",
                "roughnav [s]",
                "MCP_Geometric [s]",
                "dijkstra [s]",
                "dijkstra+graph [s]",
                "roughnav / MCP",
                "label kernel [s]",
                "label kernel / roughnav",
                "expanded",
            ],
        ),
        table(
            "Path planning: 5 landmarks on a rover's cost map (no dilation, search only)",
            rows_lm,
            ["cells", "params", "MCP_Geometric [s]"]
            + [f"{k} {c}" for k in ("exact", "paper", "exact+A*") for c in ("[s]", "/ MCP", "labels", "result")]
            + ["Π/Π_free"],
        ),
        f"Log-log slope of time against cells: landmark-free {slope:.3f}, "
        f"exact with 5 landmarks (rover) {slope_exact:.3f}\n",
    ]
    return "\n".join(out)


if __name__ == "__main__":
    print(main("--quick" in sys.argv))
