"""Run time of the four kernels that were ``parallel=True`` (plane fit, dilation, placement, bounds) against
their serial form, interleaved in one process, on synthetic terrains of 512² and 1024² cells.

A parallel kernel compiles 2-5x slower (benchmarks/results-2026-12-20-coldstart.md): the plane fit and the
dilation ship serial, the placement and the bounds parallel. Both forms are built here from the same Python
function and swapped in by module attribute, so they run the same code on the same input.

    .venv/bin/python benchmarks/bench_parallel.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import interleaved, machine, table
from roughnav import CostParams, Robot, cost_map, place, synthetic_terrain
from roughnav.cost import dilation, plane
from roughnav.robot.three_axle import bounds, kernels, placement

# (module whose global the caller reads, attribute), the kernel, its fastmath flags
_KERNELS = {
    "plane fit (cost_map)": ((plane, "_fit_planes"), plane._fit_planes, False),
    "dilation (cost_map)": ((dilation, "_dilate_kernel"), dilation._dilate_kernel, {"nnan", "nsz"}),
    "placement (place)": ((placement, "_place_kernel"), kernels._place_kernel, kernels._FASTMATH),
    "bounds (place)": ((bounds, "_bounds_kernel"), bounds._bounds_kernel, False),
}


def main() -> str:
    out = [f"machine: {machine()}, numba threads {numba.get_num_threads()}", ""]
    robot = Robot()
    for n in (512, 1024):
        t = synthetic_terrain((n, n), 0.1, seed=n, roughness=0.05, rocks=n // 8).terrain
        params = CostParams()
        rng = np.random.default_rng(0)
        m = 20_000
        xs = rng.uniform(2.0, n * 0.1 - 2.0, m)
        ys = rng.uniform(2.0, n * 0.1 - 2.0, m)
        ths = rng.uniform(-np.pi, np.pi, m)
        shipped = {(owner, name): getattr(owner, name) for (owner, name), _, _ in _KERNELS.values()}
        serial, par = {}, {}
        for (owner, name), disp, fm in _KERNELS.values():
            serial[(owner, name)] = numba.njit(cache=False, fastmath=fm)(disp.py_func)
            par[(owner, name)] = numba.njit(cache=False, parallel=True, fastmath=fm)(disp.py_func)

        def use(table_: dict) -> None:
            for (owner, name), fn in table_.items():
                setattr(owner, name, fn)

        def run_cost(which: dict) -> None:
            use(which)
            cost_map(t, params)

        def run_place(which: dict) -> None:
            use(which)
            place(robot, t, xs, ys, ths)

        cases = {
            "cost_map serial": lambda: run_cost(serial),
            "cost_map parallel": lambda: run_cost(par),
            "place serial": lambda: run_place(serial),
            "place parallel": lambda: run_place(par),
        }
        med = interleaved(cases, repeats=5, warmup=1)
        use(shipped)
        rows = [
            {
                "case": k,
                "median wall s": v,
                "serial / parallel": med[k] / med[k.replace("serial", "parallel")] if "serial" in k else "",
            }
            for k, v in med.items()
        ]
        out.append(
            table(f"{n}² cells, {m} configurations placed", rows, ["case", "median wall s", "serial / parallel"])
        )
    return "\n".join(out)


if __name__ == "__main__":
    print(main())
