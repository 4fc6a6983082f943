"""Cost map and dilated cost timings, with skimage's MCP_Geometric as a yardstick.

The cost map runs at r_cd = 8 cells on synthetic terrains of 256², 512² and
1024² cells; ``MCP_Geometric(cost).find_costs([start])`` (a Dijkstra
wavefront over the same grid, in Cython) is timed beside it in the same
process, interleaved. The issue's target: the cost map on 1024² no slower
than that wavefront. A 1024² map with 1 % of its cells unknown, scattered, exercises the
masked path. The dilated cost is timed for I_max = 20 cells (2 m at
0.1 m, a typical bound of the path planner).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import interleaved, table
from roughnav import CostParams, cost_map, dilate_cost, synthetic_terrain


def _terrain(n: int):
    return synthetic_terrain((n, n), 0.1, seed=n, roughness=0.05, rocks=n // 8).terrain


def main(quick: bool = False) -> str:
    from skimage.graph import MCP_Geometric

    sizes = [256, 512] if quick else [256, 512, 1024]
    repeats = 2 if quick else 5
    params = CostParams(r_cd=0.8)  # 8 cells at 0.1 m
    rows_cost = []
    rows_dil = []
    cases = [(n, 0.0) for n in sizes] + ([] if quick else [(1024, 0.01)])
    for n, holes in cases:
        t = _terrain(n)
        if holes:
            z = t.elevation.copy()
            z[np.random.default_rng(0).random(z.shape) < holes] = np.nan
            t = t.with_elevation(z)
        cm = cost_map(t, params)  # compiles the kernels outside the timing
        mcp_cost = np.where(np.isfinite(cm.cost), cm.cost, 1e6)
        start = (n // 2, n // 2)
        times = interleaved(
            {
                "cost_map": lambda: cost_map(t, params),
                "mcp": lambda: MCP_Geometric(mcp_cost).find_costs([start]),
            },
            repeats=repeats,
        )
        rows_cost.append(
            {
                "grid": f"{n}²" + (f", {holes:.0%} unknown" if holes else ""),
                "roughnav cost_map [s]": times["cost_map"],
                "skimage MCP_Geometric.find_costs [s]": times["mcp"],
                "ratio": times["cost_map"] / times["mcp"],
            }
        )
        if holes:
            continue
        i_max = 2.0
        td = interleaved({"dilate": lambda: dilate_cost(cm, None, i_max)}, repeats=max(1, repeats - 2))
        d = dilate_cost(cm, None, i_max)
        rows_dil.append(
            {
                "grid": f"{n}²",
                "I_max [cells]": int(round(i_max / t.resolution)),
                "levels": len(d.radii),
                "stack [MiB]": d.nbytes / 2**20,
                "dilate_cost [s]": td["dilate"],
                "vs MCP": td["dilate"] / times["mcp"],
            }
        )
    out = table(
        "Cost map (r_cd = 8 cells) vs skimage MCP_Geometric.find_costs, median of interleaved runs",
        rows_cost,
        ["grid", "roughnav cost_map [s]", "skimage MCP_Geometric.find_costs [s]", "ratio"],
    )
    out += "\n" + table(
        "Dilated cost Γ(P, I), one level per cell of radius",
        rows_dil,
        ["grid", "I_max [cells]", "levels", "stack [MiB]", "dilate_cost [s]", "vs MCP"],
    )
    return out


if __name__ == "__main__":
    print(main("--quick" in sys.argv))
