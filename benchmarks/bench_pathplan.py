"""Path planning: the wavefront propagation beside skimage MCP_Geometric and scipy Dijkstra.

Cost grids of 256², 512², 1024², 2048² cells (quick: 256², 512²) at 0.1 m:
Γ = 1 + 2·|smooth fractal field| with about 8 % forbidden cells, start in
one corner, goal in the far corner.

* landmark-free full propagation, no heuristic, ``I_max = inf``, no
  dilation, against skimage ``MCP_Geometric`` (construction + find_costs to
  the goal + traceback) and ``scipy.sparse.csgraph.dijkstra`` (with and
  without building the CSR graph);
* ``exact`` and ``paper`` with 5 landmarks (disc-shaped visibility regions
  of the sensor's 12 m range along the diagonal, bounds such that dead
  reckoning alone fails), and ``exact`` with the A* heuristic; a budget of
  20 labels per cell stops runaway cases (reported as "budget").

The search is timed alone: no dilation (``dilate_cost=False``), landmark
distances prebuilt. Medians over interleaved repeats; ratios to
MCP_Geometric; the log-log slope of time against cell count.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path as FsPath

import numpy as np

sys.path.insert(0, str(FsPath(__file__).parent))
from _timing import interleaved, machine, table  # noqa: E402

from roughnav.pathplan import propagate  # noqa: E402
from roughnav.synthetic import fractal_surface  # noqa: E402
from roughnav.uncertainty import UncertaintyParams  # noqa: E402

RES = 0.1
LABELS_PER_CELL = 20  # label budget of the landmark cases (memory: ~40 bytes per label)


def cost_grid(n: int, seed: int = 0) -> np.ndarray:
    """Γ = 1 + 2·|field| with the highest ~8 % of a second field forbidden; corners free."""
    a = fractal_surface((n, n), RES, amplitude=1.0, beta=2.6, seed=seed)
    b = fractal_surface((n, n), RES, amplitude=1.0, beta=3.0, cutoff=n * RES / 8, seed=seed + 1)
    cost = 1.0 + 2.0 * np.minimum(np.abs(a), 2.0)
    cost[b > np.quantile(b, 0.92)] = np.inf
    for r, c in ((0, 0), (n - 1, n - 1)):
        cost[max(r - 2, 0): r + 3, max(c - 2, 0): c + 3] = 1.0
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


def landmark_distances(n: int, n_landmarks: int = 5, d_max: float = 12.0) -> tuple[np.ndarray, float]:
    """Disc-shaped visibility regions (the sensor's 12 m range) along the diagonal; distance grows outward."""
    rr, cc = np.mgrid[0:n, 0:n]
    d = np.full((n_landmarks, n, n), np.nan)
    for i in range(n_landmarks):
        t = (i + 1) / (n_landmarks + 1)
        r0, c0 = t * (n - 1), t * (n - 1) + (0.08 * n if i % 2 else -0.08 * n)
        rho = np.hypot(rr - r0, cc - c0) * RES
        inside = (rho <= d_max) & (rho >= 1.0)
        d[i][inside] = rho[inside]
    return d, d_max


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
            a = idx[max(0, -dr): h - max(0, dr), max(0, -dc): w - max(0, dc)].reshape(-1)
            b = idx[max(0, dr): h + min(0, dr), max(0, dc): w + min(0, dc)].reshape(-1)
            ok = np.isfinite(flat[a]) & np.isfinite(flat[b])
            rows.append(a[ok])
            cols.append(b[ok])
            vals.append(RES * (math.sqrt(2.0) if dr and dc else 1.0) * flat[b[ok]])
    return scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(h * w, h * w))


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
        cases = {
            "roughnav": lambda: propagate(cost, RES, (0, 0), goal, uncertainty=free),
            "MCP_Geometric": _mcp(cost),
            "dijkstra": lambda: dijkstra(g, indices=0),
            "dijkstra+graph": lambda: dijkstra(_graph(cost), indices=0),
        }
        t = interleaved(cases, repeats=repeats, warmup=1 if n <= 1024 else 0)
        wf = propagate(cost, RES, (0, 0), goal, uncertainty=free)
        rows_free.append({
            "cells": f"{n}²", "roughnav [s]": t["roughnav"], "MCP_Geometric [s]": t["MCP_Geometric"],
            "dijkstra [s]": t["dijkstra"], "dijkstra+graph [s]": t["dijkstra+graph"],
            "roughnav / MCP": t["roughnav"] / t["MCP_Geometric"], "expanded": wf.expanded,
        })
        t_ours.append(t["roughnav"])
        del g

        d, d_max = landmark_distances(n)
        # dead reckoning alone runs out before the goal; the regions relay it
        spacing = math.sqrt(2.0) * n * RES / 6
        u = UncertaintyParams(k=0.05, initial=0.05, max=0.05 * 2.5 * max(spacing, 12.0), floor=0.05,
                              goal_max=0.04 * 2.5 * max(spacing, 12.0), dilate_cost=False)
        kw = dict(distances=d, d_max=d_max, uncertainty=u, max_labels=LABELS_PER_CELL * n * n)
        res: dict[str, object] = {}

        def case(name: str, mode: str, heuristic: bool):
            def run():
                res[name] = propagate(cost, RES, (0, 0), goal, mode=mode, heuristic=heuristic, **kw)
            return run

        lm_cases = {
            "exact": case("exact", "exact", False),
            "paper": case("paper", "paper", False),
            "exact+A*": case("exact+A*", "exact", True),
        }
        # the kernel is compiled by then: no warm-up run on the large grids
        tl = interleaved(lm_cases, repeats=repeats, warmup=1 if n <= 512 else 0)
        row = {"cells": f"{n}²"}
        for k in lm_cases:
            wf = res[k]
            row[f"{k} [s]"] = tl[k]
            row[f"{k} / MCP"] = tl[k] / t["MCP_Geometric"]
            row[f"{k} labels"] = wf.labels
            row[f"{k} result"] = "path" if wf.path is not None else wf.reason
        rows_lm.append(row)
        t_exact.append(tl["exact"])

    cells = np.array([n * n for n in sizes], dtype=float)
    slope = float(np.polyfit(np.log(cells), np.log(t_ours), 1)[0])
    slope_exact = float(np.polyfit(np.log(cells), np.log(t_exact), 1)[0])
    out = [
        f"Machine: {machine()}\n",
        table("Path planning: landmark-free full propagation (goal in the far corner)", rows_free,
              ["cells", "roughnav [s]", "MCP_Geometric [s]", "dijkstra [s]", "dijkstra+graph [s]",
               "roughnav / MCP", "expanded"]),
        table("Path planning: 5 landmarks (no dilation, search only)", rows_lm,
              ["cells"] + [f"{k} {c}" for k in ("exact", "paper", "exact+A*")
                           for c in ("[s]", "/ MCP", "labels", "result")]),
        f"Log-log slope of time against cells: landmark-free {slope:.3f}, exact with 5 landmarks {slope_exact:.3f}\n",
    ]
    return "\n".join(out)


if __name__ == "__main__":
    print(main("--quick" in sys.argv))
