"""``roughnav batch``: the same queries serial (``--workers 1``) and on two Dask worker processes.

Usage: ``python benchmarks/bench_batch.py [--site=real-terrain|two-landmarks] [--queries=N] [--rounds=R]
[--quick] [--steady]`` (or ``benchmarks/run.py batch``); one command prints the table.

Sites (the default exact model with the dilated cost):

* ``real-terrain`` (default): ``examples/real-terrain/problem.toml`` (277 x 284 cells at 0.1 m, four
  landmarks); the N queries (default 20) run from the valley (around the problem's start, (3, 3) m) to
  a point 50-100 % of the way to the plateau goal ((25, 20) m), both ends jittered by up to 1.5 m
  (:func:`queries_real`, seeded): queries of a few CPU-seconds each, as a rover team's routes are;
* ``two-landmarks``: ``examples/two-landmarks/problem.toml`` (300 x 300 cells), corner to opposite
  corner (:func:`queries`): about 1 CPU-second a query, where the cluster's fixed cost weighs most.

Every start and goal is checked on the cost map and for the chassis' placement. Each round runs both
variants as fresh ``roughnav batch ... --no-timings`` processes, one after the other (end to end: imports,
the site's layers, the cluster's start, every query and its files); the table gives their wall times,
the speed-up of the medians and the CPU time of each run (the command and every process it started), and
the outputs of the two are compared byte for byte. ``--steady`` times ``plan_many`` in one process against
a started, warmed two-worker cluster instead. The machine's load average is printed with the table.
"""

from __future__ import annotations

import contextlib
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "examples" / "two-landmarks" / "problem.toml"
SITES = {"two-landmarks": PROBLEM, "real-terrain": ROOT / "examples" / "real-terrain" / "problem.toml"}
HEADER = "name,start_x_m,start_y_m,start_theta_deg,goal_x_m,goal_y_m,goal_theta_deg"


def _rows(problem: Path, n: int, seed: int, ends: Callable[[Any, Any], tuple[Any, Any]]) -> list[str]:
    """``n`` CSV rows of ``ends(rng, problem)`` (start and goal (x, y) [m]) passing the checks, heading along."""
    from roughnav.cost.costmap import cost_map
    from roughnav.io.problem import Problem
    from roughnav.planning.endpoints import validate_endpoints

    pr = Problem.load(problem)
    cmap = cost_map(pr.terrain, pr.cost)
    rng = np.random.default_rng(seed)
    rows: list[str] = []
    while len(rows) < n:
        (xa, ya), (xb, yb) = (np.asarray(e).round(1) for e in ends(rng, pr))
        th = round(math.degrees(math.atan2(yb - ya, xb - xa)))
        qs, qg = (xa, ya, math.radians(th)), (xb, yb, math.radians(th))
        try:
            validate_endpoints(pr.terrain, qs, qg, costmap=cmap, robot=pr.robot)
        except ValueError:  # InputError and EndpointError
            continue
        rows.append(f"q{len(rows):02d},{xa:g},{ya:g},{th},{xb:g},{yb:g},{th}")
    return rows


def queries(n: int, seed: int = 2026) -> list[str]:
    """``n`` CSV rows from a corner region of the two-landmark site to the opposite one (valid ends only)."""
    corners = [(2.0, 2.0), (28.0, 28.0), (2.0, 28.0), (28.0, 2.0)]

    def ends(rng: Any, pr: Any) -> tuple[Any, Any]:
        i = int(rng.integers(4))
        a, b = np.array(corners[i]), np.array(corners[i ^ 1])
        return a + rng.uniform(-2, 4, 2) * np.sign(15 - a), b + rng.uniform(-2, 4, 2) * np.sign(15 - b)

    return _rows(PROBLEM, n, seed, ends)


def queries_real(n: int, seed: int = 2026) -> list[str]:
    """``n`` CSV rows on the real-terrain site: from the valley to 50-100 % of the way to the plateau goal."""

    def ends(rng: Any, pr: Any) -> tuple[Any, Any]:
        start, goal = np.array(pr.q_start[:2]), np.array(pr.q_goal[:2])
        a = start + rng.uniform(-1.5, 1.5, 2)
        return a, start + rng.uniform(0.5, 1.0) * (goal - start) + rng.uniform(-1.5, 1.5, 2)

    return _rows(SITES["real-terrain"], n, seed, ends)


def _run(problem: Path, workers: int, csv: Path, out: Path) -> tuple[float, float]:
    """One ``roughnav batch`` process: (wall [s], CPU [s] of it and every process it started)."""
    import resource

    roughnav = str(Path(sys.executable).parent / "roughnav")
    cmd = [roughnav, "--quiet", "batch", str(problem), str(csv), "--out", str(out), "--no-timings"]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    code = subprocess.run([*cmd, "--workers", str(workers)], stdout=subprocess.DEVNULL, check=False).returncode
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if code not in (0, 1):
        raise SystemExit(f"roughnav batch --workers {workers} exited {code}")
    return dt, r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime


def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _cpu() -> tuple[float, float]:
    """CPU time [s] of this process and of its child processes (the local cluster's workers), so far."""
    import psutil

    me = psutil.Process()
    own = sum(me.cpu_times()[:2])
    kids = 0.0
    for c in me.children(recursive=True):
        with contextlib.suppress(psutil.NoSuchProcess):
            kids += sum(c.cpu_times()[:2])
    return own, kids


def steady(n: int, rounds: int, site: str = "real-terrain") -> str:
    """In one process: ``plan_many`` serial against a started, warmed two-worker cluster, interleaved."""
    from roughnav.batch import plan_many
    from roughnav.batch.engine import open_client
    from roughnav.io.problem import Problem

    pr = Problem.load(SITES[site])
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        csv = Path(tmp) / "queries.csv"
        rows = queries_real(n) if site == "real-terrain" else queries(n)
        csv.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
        times: dict[str, list[float]] = {"serial": [], "cluster": []}
        cpu: dict[str, list[float]] = {"serial": [], "cluster": []}
        t0 = time.perf_counter()
        with open_client(2) as client:
            start = time.perf_counter() - t0
            plan_many(pr, csv, workers=1, timings=False)  # warm-up: this process's kernels
            t0 = time.perf_counter()
            plan_many(pr, csv, client, timings=False)  # warm-up: the workers' imports and kernels
            first = time.perf_counter() - t0
            same = True
            for _ in range(rounds):
                t0, c0 = time.perf_counter(), _cpu()
                a = plan_many(pr, csv, workers=1, timings=False)
                times["serial"].append(time.perf_counter() - t0)
                cpu["serial"].append(_cpu()[0] - c0[0])
                t0, c0 = time.perf_counter(), _cpu()
                b = plan_many(pr, csv, client, timings=False)
                times["cluster"].append(time.perf_counter() - t0)
                c1 = _cpu()
                cpu["cluster"].append(c1[0] - c0[0] + c1[1] - c0[1])
                same &= [r.files for r in a.results] == [r.files for r in b.results]
    s, p = statistics.median(times["serial"]), statistics.median(times["cluster"])
    load = os.getloadavg()
    return "\n".join(
        [
            f"### plan_many in one process: {n} queries on examples/{site}, serial against a started 2-worker cluster, "
            f"{rounds} rounds",
            "",
            "| variant | wall per run [s] | median [s] | speed-up (medians) | CPU per run [s] (all processes) |",
            "|---|---|---|---|---|",
            f"| workers=1 (this process) | {', '.join(f'{t:.1f}' for t in times['serial'])} | {s:.1f} | 1 "
            f"| {', '.join(f'{t:.1f}' for t in cpu['serial'])} |",
            f"| client of a LocalCluster(2) | {', '.join(f'{t:.1f}' for t in times['cluster'])} | {p:.1f} "
            f"| {s / p:.2f} | {', '.join(f'{t:.1f}' for t in cpu['cluster'])} |",
            "",
            f"Cluster start {start:.1f} s, its first batch (the workers' imports and kernels) {first:.1f} s; "
            f"the same files: {same}; load average after {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f}.",
            "",
        ]
    )


def main(quick: bool = False, n: int | None = None, rounds: int | None = None, site: str = "real-terrain") -> str:
    """Time serial and two-worker batches, interleaved, as fresh processes; the Markdown table."""
    n = n if n is not None else 20
    rounds = rounds if rounds is not None else 1
    if quick:
        n, site = min(n, 20), "two-landmarks"
    problem = SITES[site]
    load0 = os.getloadavg()
    times: dict[int, list[float]] = {1: [], 2: []}
    cpu: dict[int, list[float]] = {1: [], 2: []}
    same = True
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        csv = Path(tmp) / "queries.csv"
        rows = queries_real(n) if site == "real-terrain" else queries(n)
        csv.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
        for r in range(rounds):
            for w in (1, 2):
                wall, used = _run(problem, w, csv, Path(tmp) / f"out{w}-{r}")
                times[w].append(wall)
                cpu[w].append(used)
            same &= _files(Path(tmp) / f"out1-{r}") == _files(Path(tmp) / f"out2-{r}")
        summary = (Path(tmp) / "out1-0" / "summary.csv").read_text().splitlines()[1:]
    planned = sum(1 for line in summary if line.split(",")[1] == "planned")
    load1 = os.getloadavg()
    s, p = statistics.median(times[1]), statistics.median(times[2])

    def walls(w: int) -> str:
        return ", ".join(f"{t:.1f}" for t in times[w])

    def cpus(w: int) -> str:
        return ", ".join(f"{t:.1f}" for t in cpu[w])

    lines = [
        f"### roughnav batch: {n} queries on examples/{site} ({planned} planned), {rounds} round(s), end to end",
        "",
        "| variant | wall per run [s] | median [s] | speed-up (medians) | CPU per run [s] (all processes) |",
        "|---|---|---|---|---|",
        f"| --workers 1 (in one process, no Dask) | {walls(1)} | {s:.1f} | 1 | {cpus(1)} |",
        f"| --workers 2 (local cluster, 2 processes) | {walls(2)} | {p:.1f} | {s / p:.2f} | {cpus(2)} |",
        "",
        f"Every file of the two outputs byte-identical: {same}. Load average (1, 5, 15 min) before "
        f"{load0[0]:.1f}, {load0[1]:.1f}, {load0[2]:.1f}; after {load1[0]:.1f}, {load1[1]:.1f}, {load1[2]:.1f}; "
        f"{os.cpu_count()} cores.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    args = dict(a.lstrip("-").split("=", 1) for a in sys.argv[1:] if "=" in a)
    if "--steady" in sys.argv:
        print(steady(int(args.get("queries", 20)), int(args.get("rounds", 2)), args.get("site", "real-terrain")))
        raise SystemExit(0)
    print(
        main(
            "--quick" in sys.argv,
            n=int(args["queries"]) if "queries" in args else None,
            rounds=int(args["rounds"]) if "rounds" in args else None,
            site=args.get("site", "real-terrain"),
        )
    )
