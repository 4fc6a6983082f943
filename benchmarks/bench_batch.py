"""``roughnav batch``: the same queries serial (``--workers 1``) and on two Dask worker processes.

Usage: ``python benchmarks/bench_batch.py [--queries=N] [--rounds=R] [--quick]`` (or
``benchmarks/run.py batch``). The site is ``examples/two-landmarks/problem.toml`` (300 x 300 cells at
0.1 m, two landmarks, the default exact model with the dilated cost); the N queries (default 48) run
from one corner region of the site to the opposite one (:func:`queries`, seeded, each start and goal
checked on the cost map and for the chassis' placement). Each round runs both variants as fresh
``roughnav batch ... --no-timings`` processes, one after the other (end to end: imports, the site's
layers, the cluster's start, every query and its files), and the outputs of the two are compared
byte for byte. The machine's load average is printed with the table: the two cores are shared.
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
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "examples" / "two-landmarks" / "problem.toml"
HEADER = "name,start_x_m,start_y_m,start_theta_deg,goal_x_m,goal_y_m,goal_theta_deg"


def queries(n: int, seed: int = 2026) -> list[str]:
    """``n`` CSV rows from a corner region of the two-landmark site to the opposite one (valid ends only)."""
    from roughnav.cost.costmap import cost_map
    from roughnav.io.problem import Problem
    from roughnav.planning.endpoints import validate_endpoints

    pr = Problem.load(PROBLEM)
    cmap = cost_map(pr.terrain, pr.cost)
    rng = np.random.default_rng(seed)
    corners = [(2.0, 2.0), (28.0, 28.0), (2.0, 28.0), (28.0, 2.0)]
    rows: list[str] = []
    while len(rows) < n:
        i = int(rng.integers(4))
        a, b = np.array(corners[i]), np.array(corners[i ^ 1])
        (xa, ya), (xb, yb) = (
            (a + rng.uniform(-2, 4, 2) * np.sign(15 - a)).round(1),
            (b + rng.uniform(-2, 4, 2) * np.sign(15 - b)).round(1),
        )
        th = round(math.degrees(math.atan2(yb - ya, xb - xa)))
        qs, qg = (xa, ya, math.radians(th)), (xb, yb, math.radians(th))
        try:
            validate_endpoints(pr.terrain, qs, qg, costmap=cmap, robot=pr.robot)
        except ValueError:  # InputError and EndpointError
            continue
        rows.append(f"q{len(rows):02d},{xa:g},{ya:g},{th},{xb:g},{yb:g},{th}")
    return rows


def _run(workers: int, csv: Path, out: Path) -> float:
    roughnav = str(Path(sys.executable).parent / "roughnav")
    cmd = [roughnav, "--quiet", "batch", str(PROBLEM), str(csv), "--out", str(out), "--no-timings"]
    t0 = time.perf_counter()
    code = subprocess.run([*cmd, "--workers", str(workers)], stdout=subprocess.DEVNULL, check=False).returncode
    dt = time.perf_counter() - t0
    if code not in (0, 1):
        raise SystemExit(f"roughnav batch --workers {workers} exited {code}")
    return dt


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


def steady(n: int, rounds: int) -> str:
    """In one process: ``plan_many`` serial against a started, warmed two-worker cluster, interleaved."""
    from roughnav.batch import plan_many
    from roughnav.batch.engine import open_client
    from roughnav.io.problem import Problem

    pr = Problem.load(PROBLEM)
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        csv = Path(tmp) / "queries.csv"
        csv.write_text(HEADER + "\n" + "\n".join(queries(n)) + "\n")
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
            f"### plan_many in one process: {n} queries, serial against a started 2-worker cluster, {rounds} rounds",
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


def main(quick: bool = False, n: int | None = None, rounds: int | None = None) -> str:
    """Time serial and two-worker batches, interleaved; the Markdown table."""
    n = n if n is not None else (20 if quick else 48)
    rounds = rounds if rounds is not None else (1 if quick else 2)
    load0 = os.getloadavg()
    times: dict[int, list[float]] = {1: [], 2: []}
    same = True
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        csv = Path(tmp) / "queries.csv"
        csv.write_text(HEADER + "\n" + "\n".join(queries(n)) + "\n")
        for r in range(rounds):
            for w in (1, 2):
                times[w].append(_run(w, csv, Path(tmp) / f"out{w}-{r}"))
            same &= _files(Path(tmp) / f"out1-{r}") == _files(Path(tmp) / f"out2-{r}")
        summary = (Path(tmp) / "out1-0" / "summary.csv").read_text().splitlines()[1:]
    planned = sum(1 for line in summary if line.split(",")[1] == "planned")
    load1 = os.getloadavg()
    s, p = statistics.median(times[1]), statistics.median(times[2])
    lines = [
        f"### roughnav batch: {n} queries on examples/two-landmarks ({planned} planned), {rounds} round(s)",
        "",
        "| variant | wall per run [s] | median [s] | speed-up (medians) |",
        "|---|---|---|---|",
        f"| --workers 1 (in one process, no Dask) | {', '.join(f'{t:.1f}' for t in times[1])} | {s:.1f} | 1 |",
        f"| --workers 2 (local cluster, 2 processes) | {', '.join(f'{t:.1f}' for t in times[2])} | {p:.1f} "
        f"| {s / p:.2f} |",
        "",
        f"Every file of the two outputs byte-identical: {same}. Load average (1, 5, 15 min) before "
        f"{load0[0]:.1f}, {load0[1]:.1f}, {load0[2]:.1f}; after {load1[0]:.1f}, {load1[1]:.1f}, {load1[2]:.1f}.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    args = dict(a.lstrip("-").split("=", 1) for a in sys.argv[1:] if "=" in a)
    if "--steady" in sys.argv:
        print(steady(int(args.get("queries", 24)), int(args.get("rounds", 2))))
        raise SystemExit(0)
    print(
        main(
            "--quick" in sys.argv,
            n=int(args["queries"]) if "queries" in args else None,
            rounds=int(args["rounds"]) if "rounds" in args else None,
        )
    )
