"""Execution simulation timings on the built-in two-landmark plan.

One run: the compiled step loop (motion, EKF, tracker), beside the same loop
run as plain Python (numba's ``py_func``, the yardstick for compiling it);
the batched placement of the run's true poses; the whole run. Then a Monte
Carlo of the landmark-aware plan with one and two processes (spawned, each
receiving the scenario once; the pool start-up is included).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import interleaved, table
from roughnav import Robot, place, plan, two_landmarks
from roughnav.sim import kernel as K
from roughnav.sim import monte_carlo, scenario, simulate_run
from roughnav.sim.runs import kernel_args


def _kernel_case(sc, py: bool):
    """A callable running the step loop of one run (seed 0), compiled or as Python."""
    rng = np.random.default_rng(0)
    nl = len(sc.landmarks)
    noise = rng.standard_normal((sc.max_steps, 3 + 2 * nl))
    q = np.array([sc.dense[0, 0], sc.dense[0, 1], sc.dense[0, 2]])
    P0 = np.diag([0.04**2, 0.04**2, 0.0035**2])
    bias = np.array([0.01, -0.01])
    fn = K.run_kernel.py_func if py else K.run_kernel
    args, _ = kernel_args(sc, q + 0.02, q.copy(), P0, bias, noise)

    def run():
        return fn(*args)

    return run


def main(quick: bool = False) -> str:
    ex = two_landmarks()
    robot = Robot()
    p = plan(
        ex.terrain, robot, ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty
    )
    sc = scenario(p)
    r = simulate_run(sc, 0)
    steps = r.true.shape[0]
    poses = r.true
    repeats = 3 if quick else 9
    cases = {
        "step loop (numba)": _kernel_case(sc, py=False),
        "placement of the run's poses (one place call)": lambda: place(
            robot, ex.terrain, poses[:, 0], poses[:, 1], poses[:, 2]
        ),
        "whole run (simulate_run)": lambda: simulate_run(sc, 0),
    }
    med = interleaved(cases, repeats=repeats)
    py = _kernel_case(sc, py=True)
    t0 = time.perf_counter()
    py()
    t_py = time.perf_counter() - t0
    rows = [
        {"stage": k, "time [ms]": f"{1e3 * v:.2f}", "per step [µs]": f"{1e6 * v / steps:.2f}"} for k, v in med.items()
    ]
    rows.insert(
        1,
        {
            "stage": "step loop as plain Python (py_func, 1 run)",
            "time [ms]": f"{1e3 * t_py:.1f}",
            "per step [µs]": f"{1e6 * t_py / steps:.1f}",
        },
    )
    out = [
        table(
            f"One run on the two-landmark plan ({steps} steps, {r.distance:.1f} m, {r.fixes} fixes)",
            rows,
            ["stage", "time [ms]", "per step [µs]"],
        )
    ]

    runs = 20 if quick else 1000
    rows_mc = []
    base = None
    for workers in (1, 2):
        t0 = time.perf_counter()
        mc = monte_carlo(sc, runs=runs, seed=0, workers=workers)
        dt = time.perf_counter() - t0
        base = dt if base is None else base
        rows_mc.append(
            {
                "workers": workers,
                "runs": runs,
                "wall [s]": f"{dt:.2f}",
                "per run [ms]": f"{1e3 * dt / runs:.1f}",
                "speed-up": f"{base / dt:.2f}",
                "success": f"{100 * mc.summary.success_rate:.1f} %",
            }
        )
    out.append(
        table(
            "Monte Carlo of the landmark-aware plan (pool start-up included)",
            rows_mc,
            ["workers", "runs", "wall [s]", "per run [ms]", "speed-up", "success"],
        )
    )
    return "\n\n".join(out)


if __name__ == "__main__":
    print(main(quick="--quick" in sys.argv))
