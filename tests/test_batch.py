"""``roughnav batch`` and ``plan_many``: the same bytes serial and parallel, no-path queries, bad rows, an external
Dask cluster; the Dask engine's clean stop on SIGINT and SIGTERM (``roughnav simulate --workers``)."""

from __future__ import annotations

import csv
import dataclasses
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from roughnav.batch import Query, plan_many, read_queries
from roughnav.cli.app import main
from roughnav.errors import InputError
from test_problem import GOOD, _write_dem

HEADER = "name,start_x_m,start_y_m,start_theta_deg,goal_x_m,goal_y_m,goal_theta_deg\n"
#: Four queries on the 80 x 60 cell map of test_problem.GOOD (a hill with a mast at (4, 3) m).
ROWS = [
    "east,1.5,1.5,0,6.5,4.5,90",
    "back,6.5,4.5,-90,1.5,1.5,180",
    "cross,1.5,4.5,0,6.5,1.5,",
    "level,1.0,3.0,0,7.0,3.0,0",
]
#: A start at the map's edge: the chassis has no valid placement there, no path (reason "trajectory").
EDGE = "edge,0.05,3.0,0,6.5,4.5,90"


def _queries(d: Path, rows: list[str], name: str = "queries.csv") -> Path:
    f = d / name
    f.write_text(HEADER + "".join(r + "\n" for r in rows))
    return f


@pytest.fixture
def site(tmp_path: Path) -> Path:
    """A folder with dem.npy, problem.toml (test_problem.GOOD) and queries.csv (ROWS)."""
    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    _queries(tmp_path, ROWS)
    return tmp_path


def _files(d: Path) -> dict[str, bytes]:
    """Every file under ``d``, by relative path."""
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _batch(site: Path, out: Path, *extra: str) -> int:
    return main(["--quiet", "batch", str(site / "problem.toml"), str(site / "queries.csv"), "--out", str(out), *extra])


# ---------------------------------------------------------------------- same bytes, serial and parallel


def test_serial_and_two_workers_write_the_same_bytes(site: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _batch(site, site / "serial", "--workers", "1", "--no-timings") == 0
    assert _batch(site, site / "parallel", "--workers", "2", "--no-timings") == 0
    out = capsys.readouterr().out
    assert "4 planned, 0 without a path" in out and "on 2 worker(s)" in out
    serial, parallel = _files(site / "serial"), _files(site / "parallel")
    assert serial == parallel
    names = {"plan.json", "path.csv", "trajectory.csv", "plan.geojson", "plan.gpkg", "trajectory_poses.yaml"}
    for q in ("east", "back", "cross", "level"):
        assert names <= {k.split("/")[1] for k in serial if k.startswith(q + "/")}, q
    rows = list(csv.DictReader((site / "serial" / "summary.csv").read_text().splitlines()))
    assert [r["name"] for r in rows] == ["east", "back", "cross", "level"]  # query order, whatever finished first
    assert all(r["status"] == "planned" and r["reason"] == "" and float(r["length_m"]) > 4.0 for r in rows)
    assert all(r["seconds"] == "" for r in rows)  # --no-timings


def test_a_query_plans_as_plan_problem_does(site: Path) -> None:
    # the shared site layers change nothing: the query's files are those of plan_problem on its start and goal
    from roughnav.io import outputs as rio
    from roughnav.io.problem import Problem
    from roughnav.planning.pipeline import plan_problem

    problem = Problem.load(site / "problem.toml")
    q = read_queries(site / "queries.csv")[1]
    batch = plan_many(problem, [q], workers=1, timings=False)
    alone = dataclasses.replace(problem, q_start=q.start, q_goal=q.goal, name=q.name)
    written = rio.write_outputs(site / "alone", alone, plan_problem(alone), timings=False)
    assert dict(batch.results[0].files) == {n: (site / "alone" / n).read_bytes() for n in written}
    assert batch.site_timings.keys() == {"costmap", "dilation", "visibility"}


# ---------------------------------------------------------------------- no path, bad rows


def test_no_path_query_exits_1_and_says_why(site: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _queries(site, [ROWS[0], EDGE])
    assert _batch(site, site / "out") == 1
    out = capsys.readouterr().out
    assert "1 planned, 1 without a path" in out and "edge: trajectory" in out
    rows = {r["name"]: r for r in csv.DictReader((site / "out" / "summary.csv").read_text().splitlines())}
    assert rows["edge"]["status"] == "no_path" and rows["edge"]["reason"] == "trajectory"
    assert rows["edge"]["length_m"] == "" and float(rows["edge"]["seconds"]) >= 0.0
    assert rows["east"]["status"] == "planned" and float(rows["east"]["seconds"]) > 0.0
    import json

    doc = json.loads((site / "out" / "edge" / "plan.json").read_text())
    assert doc["status"] == "no_path" and doc["reason"] == "trajectory"
    assert sorted(p.name for p in (site / "out" / "edge").iterdir()) == ["plan.json"]
    geo = json.loads((site / "out" / "summary.geojson").read_text())
    kinds = {f["properties"]["name"]: f["geometry"]["type"] for f in geo["features"]}
    assert kinds == {"east": "LineString", "edge": "MultiPoint"}


BAD_ROWS = [
    # (rows, what the one line must name)
    (["east,1.5,1.5,0,abc,4.5,90"], ["line 2", "column goal_x_m", "'abc'"]),
    ([ROWS[0], "next,1.5,1.5,0,6.5,nan,90"], ["line 3", "column goal_y_m"]),
    ([ROWS[0], ROWS[1], "gap,,1.5,0,6.5,4.5,90"], ["line 4", "column start_x_m", "empty"]),
    ([ROWS[0], "short,1.5,1.5,0,6.5"], ["line 3", "5 cells"]),
    ([ROWS[0], "East,1.5,1.5,0,6.5,4.5,90"], ["line 3", "column name", "line 2"]),
    (["../up,1.5,1.5,0,6.5,4.5,90"], ["line 2", "column name", "'../up'"]),
    (["summary.csv,1.5,1.5,0,6.5,4.5,90"], ["line 2", "column name"]),
    ([ROWS[0], ROWS[1], "off,1.5,1.5,0,60.0,4.5,90"], ["line 4", "columns goal_x_m,goal_y_m", "outside the map"]),
    (["same,1.5,1.5,0,1.52,1.5,90"], ["line 2", "same grid cell"]),
]


@pytest.mark.parametrize("rows, words", BAD_ROWS, ids=[w[0] + "-" + w[1] for _, w in BAD_ROWS])
def test_bad_row_exits_2_naming_the_line_before_planning(
    site: Path, rows: list[str], words: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    f = _queries(site, rows)
    assert _batch(site, site / "out") == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("roughnav: error: "), cap.err
    assert str(f) in lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not (site / "out").exists()  # refused before any planning: nothing written
    assert cap.out == ""


@pytest.mark.parametrize(
    "header, words",
    [
        ("name,start_x_m,start_y_m,goal_x_m,goal_y_m,speed\n", ["unknown column 'speed'"]),
        ("name,start_x_m,start_y_m,goal_x_m\n", ["missing column(s) goal_y_m"]),
        ("", ["empty"]),
    ],
)
def test_bad_header_exits_2(site: Path, header: str, words: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    (site / "queries.csv").write_text(header)
    assert _batch(site, site / "out") == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err


def test_queries_in_python_and_optional_thetas(site: Path) -> None:
    q = read_queries(_queries(site, ["a,1.5,1.5,,6.5,4.5,"]))
    assert q == (Query("a", (1.5, 1.5, 0.0), (6.5, 4.5, 0.0), 2),)
    (site / "q2.csv").write_text("goal_y_m,goal_x_m,name,start_y_m,start_x_m\n4.5,6.5,a,1.5,1.5\n")
    assert read_queries(site / "q2.csv") == q  # columns in any order, thetas optional
    with pytest.raises(InputError, match="item 2, column name"):
        plan_many(
            site / "problem.toml", [{"name": "a", "start_x_m": 1, "start_y_m": 1, "goal_x_m": 6, "goal_y_m": 4}] * 2
        )
    assert main(["batch", str(site / "problem.toml"), str(site / "queries.csv"), "--workers", "0"]) == 2
    assert main(["batch", str(site / "problem.toml"), str(site / "nope.csv")]) == 2


# ---------------------------------------------------------------------- an external scheduler


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(p: subprocess.Popen[bytes]) -> None:
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=20)


@pytest.fixture
def scheduler(tmp_path: Path) -> Iterator[str]:
    """A ``dask scheduler`` and one ``dask worker`` (one process, one thread) on loopback, as separate processes."""
    address = f"tcp://127.0.0.1:{_free_port()}"
    dask = [sys.executable, "-m", "dask"]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    sched = subprocess.Popen(
        [*dask, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], "--no-dashboard"], **quiet
    )
    worker = None
    try:
        worker = subprocess.Popen(
            [*dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"],
            **quiet,
        )
        yield address
    finally:
        for p in (worker, sched):
            if p is not None:
                _stop(p)


def test_external_scheduler(site: Path, scheduler: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert _batch(site, site / "serial", "--workers", "1", "--no-timings") == 0
    assert _batch(site, site / "remote", "--scheduler", scheduler, "--no-timings") == 0
    assert "on 1 worker(s)" in capsys.readouterr().out
    assert _files(site / "serial") == _files(site / "remote")
    # a client of that cluster, given to plan_many, is left open
    from distributed import Client

    with Client(scheduler) as client:
        batch = plan_many(site / "problem.toml", site / "queries.csv", client, timings=False)
        assert batch.all_planned and client.status == "running"
    assert [dict(r.files)["path.csv"] for r in batch.results] == [
        (site / "serial" / q / "path.csv").read_bytes() for q in ("east", "back", "cross", "level")
    ]
    assert (
        main(
            ["batch", str(site / "problem.toml"), str(site / "queries.csv"), "--workers", "2", "--scheduler", scheduler]
        )
        == 2
    )


def test_unreachable_scheduler_exits_2(site: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    from roughnav.batch import engine

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2.0)
    assert _batch(site, site / "out", "--scheduler", f"tcp://127.0.0.1:{_free_port()}") == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


# ---------------------------------------------------------------------- stopping the workers on SIGINT and SIGTERM


def _children(pid: int) -> list[int]:
    import psutil

    return [c.pid for c in psutil.Process(pid).children(recursive=True)]


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)], ids=["SIGTERM", "SIGINT"])
def test_simulate_workers_stop_on_signal(site: Path, signum: int, code: int) -> None:
    import psutil

    roughnav = str(Path(sys.executable).parent / "roughnav")
    cmd = [roughnav, "simulate", str(site / "problem.toml"), "--runs", "100000"]
    cmd += ["--workers", "2", "--no-figures", "--out", str(site / "sim")]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(_children(p.pid)) < 3 and time.monotonic() < deadline:  # two workers (and the resource tracker)
            time.sleep(0.2)
        kids = _children(p.pid)
        assert len(kids) >= 2, kids
        time.sleep(5.0)  # the workers started (a worker ignores SIGINT once it runs)
        if signum == signal.SIGINT:
            os.killpg(p.pid, signum)  # a Ctrl-C in a terminal: the whole process group
        else:
            p.send_signal(signum)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == code, err.decode()
    assert err.decode().strip().splitlines()[-1] == "roughnav: " + ("terminated" if code == 143 else "interrupted")
    time.sleep(1.0)
    alive = [k for k in kids if psutil.pid_exists(k) and psutil.Process(k).status() != psutil.STATUS_ZOMBIE]
    assert alive == []


# ---------------------------------------------------------------------- the output folder as a transaction


def test_a_second_batch_replaces_the_first_whole(site: Path) -> None:
    out = site / "out"
    assert _batch(site, out, "--workers", "1", "--no-timings") == 0
    first = _files(out)
    assert {"summary.csv", "summary.geojson", "east/plan.json"} <= set(first)
    _queries(site, ROWS[:1] + [EDGE])  # one query kept, one new without a path
    assert _batch(site, out, "--workers", "1", "--no-timings") == 1
    second = _files(out)
    assert sorted({k.split("/")[0] for k in second}) == ["east", "edge", "summary.csv", "summary.geojson"]
    assert second["east/plan.json"] == first["east/plan.json"]
    assert set(second) & {k for k in first if k.startswith(("back/", "cross/", "level/"))} == set()
    assert [p.name for p in site.iterdir() if ".roughnav-" in p.name] == []


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda out: (out / "notes.txt").write_text("mine"), ["notes.txt", "did not write"]),
        (lambda out: (out / "mine").mkdir(), ["mine", "did not write"]),
        (lambda out: (out / "summary.csv").write_text("a,b\n1,2\n"), ["no roughnav summary.csv"]),
    ],
    ids=["foreign file", "foreign folder", "foreign summary.csv"],
)
def test_a_folder_roughnav_did_not_write_is_refused(
    site: Path, make: object, words: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    out = site / "out"
    assert _batch(site, out, "--workers", "1", "--no-timings") == 0
    make(out)  # type: ignore[operator]
    before = _files(out)
    capsys.readouterr()
    assert _batch(site, out, "--workers", "1") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err and all(w in err for w in words), err
    assert _files(out) == before  # left as it was


def test_a_folder_holding_the_queries_is_refused(site: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _batch(site, site / "queries.csv" / "..", "--workers", "1") == 2
    assert "holds" in capsys.readouterr().err
    (site / "in").mkdir()
    (site / "queries.csv").rename(site / "in" / "queries.csv")
    code = main(
        ["--quiet", "batch", str(site / "problem.toml"), str(site / "in" / "queries.csv"), "--out", str(site / "in")]
    )
    assert code == 2
    assert "holds queries.csv, which this run reads" in capsys.readouterr().err
    assert sorted(p.name for p in (site / "in").iterdir()) == ["queries.csv"]


# ---------------------------------------------------------------------- the cluster's start and warm-up


def test_a_worker_warms_up_by_planning_a_small_query() -> None:
    from roughnav.batch._worker import warm_up

    assert warm_up() > 0.0  # 0.0: the warm-up failed (and a batch's first tasks would pay for the loading)


def test_an_unreachable_scheduler_is_reported_by_the_background_start(monkeypatch: pytest.MonkeyPatch) -> None:
    from roughnav.batch import engine

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2.0)
    with engine.opening_client(scheduler=f"tcp://127.0.0.1:{_free_port()}") as client, pytest.raises(InputError):
        client()
