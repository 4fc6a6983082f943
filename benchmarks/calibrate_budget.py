"""Calibrate the work rates of ``roughnav.planning.budget``: operations per second of each guarded stage.

Usage: ``python benchmarks/calibrate_budget.py [--quick]``. For each stage whose work
grows as cells·(radius/resolution)² (the plane fit of the cost map, the dilation
Γ(P, I), the visibility regions) it times the stage on a few problems of
different sizes and radii, counts the stage's work as the guard does
(:func:`roughnav.planning.budget.estimate_work`), and prints each run with its
rate. The plane fit has two counts, the cells whose disc lies inside the map
(a SIMD pass over row runs) and the cells near the border (the disc walked
cell by cell), beside a cost per cell (the FFT moments, the solve); the three
rates are fitted to the runs by non-negative least squares on the relative
error (``t = cells / c + inside / a + border / b``). The last
table gives the rates measured or fitted here (the fastest run for the other
stages) beside :data:`~roughnav.planning.budget.WORK_RATES` and the ratio of
the two, and the estimate over the time of each run under ``WORK_RATES``.

Each stage is run once to compile, then timed as the minimum of 3 runs. The
terrains are synthetic (``synthetic_terrain``), fully known.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import numpy as np
from scipy.optimize import nnls

import roughnav as rn
from _timing import machine, table
from roughnav.planning.budget import WORK_RATES, _plane_fit_ops, estimate_work

#: (cells per side, resolution [m], r_cd [m]) of the plane-fit runs.
PLANE = ((1024, 0.1, 0.8), (1000, 0.01, 0.1), (1000, 0.01, 0.3), (600, 0.01, 0.6), (300, 0.01, 0.6))
#: (cells per side, resolution [m], I_max [m]) of the dilation runs.
DILATION = ((1024, 0.1, 2.0), (1000, 0.01, 0.3), (600, 0.01, 1.0))
#: (cells per side, resolution [m], d_max [m]) of the visibility runs (one landmark at the centre, sweep).
VISIBILITY = ((1024, 0.1, 12.0), (1024, 0.1, 60.0), (2000, 0.05, 60.0))


def _time(fn, repeats: int) -> float:
    fn()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _terrain(n: int, res: float):
    return rn.synthetic_terrain((n, n), res, seed=n, roughness=0.05, rocks=16).terrain


def main(quick: bool = False) -> str:
    repeats = 1 if quick else 3
    rows: list[dict[str, object]] = []
    runs: list[tuple[str, object, float]] = []  # (stage, its StageWork, measured seconds)
    fastest: dict[str, float] = {}
    parts: list[tuple[float, float, float, float]] = []  # plane fit: (cells, inside, border, seconds)

    def record(stage: str, problem: str, work: object, seconds: float, ops: float) -> None:
        runs.append((problem, work, seconds))
        fastest[stage] = max(fastest.get(stage, 0.0), ops / seconds)
        rows.append(
            {"stage": stage, "problem": problem, "operations": ops, "time [s]": seconds, "rate [1/s]": ops / seconds}
        )

    for n, res, r_cd in PLANE[:2] if quick else PLANE:
        t = _terrain(n, res)
        params = rn.CostParams(r_cd=r_cd)
        work = estimate_work(t.shape, res, r_cd=r_cd)[0]
        seconds = _time(lambda: rn.cost_map(t, params), repeats)
        parts.append((n * n, *_plane_fit_ops(n, n, res, r_cd), seconds))
        record("plane fit", f"{n}² at {res:g} m, r_cd {r_cd:g} m", work, seconds, work.operations)
    for n, res, i_max in DILATION[:1] if quick else DILATION:
        cm = rn.cost_map(_terrain(n, res), rn.CostParams(r_cd=max(0.3, 3 * res)))
        work = estimate_work(cm.shape, res, r_cd=1.0, i_max=i_max, dilate_cost=True)[1]
        seconds = _time(lambda: rn.dilate_cost(cm, None, i_max), repeats)
        record("dilation", f"{n}² at {res:g} m, I_max {i_max:g} m", work, seconds, work.operations)
    for n, res, d_max in VISIBILITY[:1] if quick else VISIBILITY:
        t = _terrain(n, res)
        cm = rn.cost_map(t, rn.CostParams(r_cd=max(0.3, 3 * res)))
        x0, y0 = t.origin
        lm = (rn.Landmark(x0 + n * res / 2, y0 + n * res / 2, name="centre"),)
        sensor = rn.SensorParams(d_max=d_max)
        work = estimate_work(t.shape, res, r_cd=1.0, n_landmarks=1, sensor_reach=sensor.d_max + sensor.h_s)[1]
        seconds = _time(lambda: rn.visibility_regions(t, cm, lm, sensor), repeats)
        record("visibility", f"{n}² at {res:g} m, d_max {d_max:g} m", work, seconds, work.operations)
    # the plane fit's three rates: t = cells / c + inside / a + border / b, least squares on the relative error
    a = np.array([[c / s, i / s, b / s] for c, i, b, s in parts])
    inv, _ = nnls(a, np.ones(len(parts)))
    measured = {
        "plane fit cells": 1.0 / inv[0] if inv[0] > 0 else float("inf"),
        "plane fit inside": 1.0 / inv[1] if inv[1] > 0 else float("inf"),
        "plane fit border": 1.0 / inv[2] if inv[2] > 0 else float("inf"),
        "dilation": fastest["dilation"],
        "visibility": fastest["visibility"],
    }
    summary = [
        {"rate": k, "here [1/s]": v, "WORK_RATES [1/s]": WORK_RATES[k], "WORK_RATES / here": WORK_RATES[k] / v}
        for k, v in measured.items()
    ]
    checks = [
        {"problem": p, "stage": w.stage, "estimate [s]": w.seconds, "time [s]": s, "estimate / time": w.seconds / s}
        for p, w, s in runs
    ]
    return (
        table(
            "Work rates of the guarded stages (benchmarks/calibrate_budget.py)",
            rows,
            ["stage", "problem", "operations", "time [s]", "rate [1/s]"],
        )
        + table(
            "Rates measured here (plane fit: fitted; others: fastest run) and the rates the guard uses",
            summary,
            ["rate", "here [1/s]", "WORK_RATES [1/s]", "WORK_RATES / here"],
        )
        + table(
            "The guard's estimate of each run",
            checks,
            ["problem", "stage", "estimate [s]", "time [s]", "estimate / time"],
        )
    )


if __name__ == "__main__":
    print(f"Machine: {machine()}\n")
    print(main("--quick" in sys.argv[1:]))
