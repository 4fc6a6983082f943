"""Placement throughput: place(), is_valid() with and without the bounds pre-check, and a MuJoCo settle.

Random configurations on the built-in example terrain (30 m x 30 m at
0.1 m; a 300 x 300 synthetic terrain if the example is missing) are placed
in one call at 10^4, 10^5 and 10^6 configurations (10^6 skipped in quick
mode). The same configuration is then settled once in MuJoCo (the chassis
of ``tests/mujoco_chassis.py`` dropped on the same heightfield, 2 s of
simulated time) to give the per-configuration ratio the issue asks for
(done when >= 10^4, goal 10^5). The fraction of configurations that the
conservative bounds decide is printed as well.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from _timing import interleaved, table
from roughnav import Robot, is_valid, place, placement_bounds, synthetic_terrain


def _terrain():
    try:
        from roughnav.io.builtin import builtin

        return builtin("two_landmarks").terrain, "built-in two_landmarks"
    except Exception:  # the example is optional for this benchmark
        return synthetic_terrain((300, 300), 0.1, seed=7, rocks=60, roughness=0.05).terrain, "synthetic 300x300"


def _configs(terrain, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = terrain.extent
    return (rng.uniform(xmin + 1, xmax - 1, n), rng.uniform(ymin + 1, ymax - 1, n), rng.uniform(-math.pi, math.pi, n))


def main(quick: bool = False) -> str:
    robot = Robot()
    terrain, label = _terrain()
    sizes = [10**4, 10**5] if quick else [10**4, 10**5, 10**6]
    repeats = 3 if quick else 5
    x, y, t = _configs(terrain, 1000)
    place(robot, terrain, x, y, t)  # compile / load the kernels
    is_valid(robot, terrain, x, y, t)
    rows = []
    per_config = {}
    for n in sizes:
        x, y, t = _configs(terrain, n, seed=n)
        cases = {
            "place": lambda: place(robot, terrain, x, y, t),
            "is_valid, no bounds": lambda: is_valid(robot, terrain, x, y, t, use_bounds=False),
            "is_valid, bounds first": lambda: is_valid(robot, terrain, x, y, t),
            "placement_bounds": lambda: placement_bounds(robot, terrain, x, y, t),
        }
        cpu0 = time.process_time()
        wall0 = time.perf_counter()
        med = interleaved(cases, repeats=repeats if n < 10**6 else 2)
        cpu_share = (time.process_time() - cpu0) / max(time.perf_counter() - wall0, 1e-9)
        for name, sec in med.items():
            rows.append(
                {
                    "configurations": n,
                    "call": name,
                    "median [s]": sec,
                    "placements/s": n / sec,
                    "CPU cores used": cpu_share,
                }
            )
            per_config[name] = sec / n
    out = [
        table(
            f"Placement throughput ({label}, one call per batch, {numba.get_num_threads()} numba threads; "
            f"CPU cores used: process CPU time over wall time, below the thread count when the host is busy)",
            rows,
            ["configurations", "call", "median [s]", "placements/s", "CPU cores used"],
        )
    ]

    x, y, t = _configs(terrain, 100_000, seed=1)
    b = placement_bounds(robot, terrain, x, y, t)
    p = place(robot, terrain, x, y, t)
    out.append(
        table(
            "Bounds pre-check on 10^5 random configurations",
            [
                {
                    "decided by bounds": float(b.decided.mean()),
                    "certified valid": float(b.certain_valid.mean()),
                    "certified invalid": float(b.certain_invalid.mean()),
                    "valid (place)": float(p.valid.mean()),
                    "wrong verdicts": int(np.sum(b.certain_valid & ~p.valid) + np.sum(b.certain_invalid & p.valid)),
                }
            ],
            ["decided by bounds", "certified valid", "certified invalid", "valid (place)", "wrong verdicts"],
        )
    )

    try:
        from mujoco_chassis import build, settle
    except ImportError:
        out.append("MuJoCo is not installed: no settle timing.\n")
        return "\n".join(out)
    # one MuJoCo settle of a configuration that place() finds valid
    x, y, t = _configs(terrain, 1000, seed=3)
    ok = place(robot, terrain, x, y, t).valid
    i = int(np.flatnonzero(ok)[0])
    ch = build(robot, terrain)
    settle(ch, x[i], y[i], t[i], seconds=0.1)
    t0 = time.perf_counter()
    s = settle(ch, x[i], y[i], t[i])
    mj = time.perf_counter() - t0
    pi = place(robot, terrain, s.x, s.y, s.yaw)
    mrows = [
        {"call": name, "per configuration [s]": sec, "MuJoCo settle / this": mj / sec}
        for name, sec in per_config.items()
    ]
    mrows.insert(
        0,
        {"call": "MuJoCo settle (2 s simulated, 1000 steps)", "per configuration [s]": mj, "MuJoCo settle / this": 1.0},
    )
    out.append(
        table(
            f"Per configuration, largest batch vs one MuJoCo settle "
            f"(settled |dz| = {abs(s.z - float(pi.z)):.3f} m, |d roll| = "
            f"{math.degrees(abs(s.roll - float(pi.roll))):.2f} deg, |d pitch| = "
            f"{math.degrees(abs(s.pitch - float(pi.pitch))):.2f} deg)",
            mrows,
            ["call", "per configuration [s]", "MuJoCo settle / this"],
        )
    )
    return "\n".join(out)


if __name__ == "__main__":
    print(main("--quick" in sys.argv))
