"""Progress: the library's events, compile time apart in the timings, the live rows on a terminal (a pty)."""

from __future__ import annotations

import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from numba import njit

import test_problem
from roughnav import Robot, Terrain, progress
from roughnav.planning.pipeline import plan

ROUGHNAV = str(Path(sys.executable).parent / "roughnav")
problem_dir = test_problem.problem_dir  # the fixture: a problem file and its DEM in tmp_path


def _small_plan(callback: progress.ProgressCallback | None = None):
    t = Terrain(np.zeros((40, 80)), 0.1)
    return plan(t, Robot(), (), (1.5, 2.0, 0.0), (6.5, 2.0, 0.0), progress=callback)


def test_events_of_a_plan_in_order_and_the_plan_unchanged() -> None:
    events: list[progress.ProgressEvent] = []
    with_cb = _small_plan(events.append)
    without = _small_plan()
    assert np.array_equal(with_cb.trajectory.x, without.trajectory.x)
    starts = [e.stage for e in events if e.kind == "start"]
    ends = [e.stage for e in events if e.kind == "end"]
    assert starts == ends == ["costmap", "visibility", "propagation", "trajectory"]
    # every stage's events lie between its start and its end
    open_stage = None
    for e in events:
        if e.kind == "start":
            assert open_stage is None
            open_stage = e.stage
        else:
            assert e.stage == open_stage, e
        if e.kind == "end":
            open_stage = None
    n = len(with_cb.path.portions)
    assert [(e.done, e.total) for e in events if e.kind == "advance"] == [(k, n) for k in range(1, n + 1)]
    note = {e.stage: e.note for e in events if e.kind == "end"}
    assert note["propagation"].startswith(f"{with_cb.wavefront.expanded:,} labels expanded")
    assert note["trajectory"].startswith(f"{n} portion")


def test_a_compilation_is_reported_inside_its_stage() -> None:
    @njit  # a new dispatcher without a cache: its first call compiles
    def fresh(x: float) -> float:
        return x * 2.0 + 1.0

    events: list[progress.ProgressEvent] = []
    with progress.stage(events.append, "costmap"):
        assert fresh(1.0) == 3.0
        fresh(2.0)  # compiled already: no event
    assert [(e.stage, e.kind) for e in events] == [
        ("costmap", "start"),
        ("costmap", "compiling"),
        ("costmap", "compiled"),
        ("costmap", "end"),
    ]
    events.clear()
    with progress.stage(events.append, "visibility"):
        fresh(3.0)
    assert [e.kind for e in events] == ["start", "end"]


def test_compile_time_apart_in_the_timings() -> None:
    from roughnav.io.outputs import timings_dict

    p = _small_plan()
    assert set(p.compile_timings) == set(p.timings)
    assert all(0.0 <= p.compile_timings[k] <= p.timings[k] + 1e-9 for k in p.timings)
    d = timings_dict(p.timings, p.compile_timings)
    assert list(d)[: len(p.timings)] == [f"{k}_s" for k in p.timings]
    for k in p.timings:
        assert d["compile_s"][k] + d["run_s"][k] == pytest.approx(d[f"{k}_s"])
    assert "compile_s" not in timings_dict(p.timings)  # not measured: the wall times only


def test_plan_json_has_compile_and_run_parts(problem_dir: Path) -> None:
    from roughnav.cli.app import main

    out = problem_dir / "out"
    assert main(["--quiet", "plan", str(problem_dir / "problem.toml"), "--out", str(out), "--no-figures"]) == 0
    t = json.loads((out / "plan.json").read_text())["timings"]
    assert set(t["compile_s"]) == set(t["run_s"]) == {"costmap", "visibility", "propagation", "trajectory", "total"}
    assert t["compile_s"]["total"] + t["run_s"]["total"] == pytest.approx(t["total_s"])


def _on_a_terminal(args: list[str], cwd: Path, stop_after: str | None = None) -> tuple[int, bytes, bytes]:
    """``roughnav ARGS`` with stderr on a pty (80 columns) and stdout on a pipe: (status, stderr, stdout).

    With ``stop_after``, SIGINT is sent once that text has appeared on the terminal.
    """
    master, slave = pty.openpty()
    os.set_blocking(master, False)
    env = {**os.environ, "COLUMNS": "80", "LINES": "40", "TERM": "xterm-256color"}
    proc = subprocess.Popen(
        [ROUGHNAV, *args],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=slave,
        env=env,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    os.close(slave)
    err = b""
    sent = False
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.1)
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # EIO: the child closed the terminal
                chunk = b""
            if not chunk and proc.poll() is not None:
                break
            err += chunk
        elif proc.poll() is not None:
            break
        if stop_after is not None and not sent and stop_after.encode() in err:
            proc.send_signal(signal.SIGINT)
            sent = True
    out = proc.stdout.read() if proc.stdout is not None else b""
    proc.wait(timeout=30)
    os.close(master)
    return proc.returncode, err, out


def test_live_rows_on_a_terminal_and_stdout_unchanged(problem_dir: Path) -> None:
    args = ["plan", "problem.toml", "--no-figures", "--no-timings"]
    code, err, out = _on_a_terminal([*args, "--out", "a"], problem_dir)
    assert code == 0, err
    text = err.decode()
    for row in ("reading problem.toml", "cost map", "visibility regions", "labels expanded", "trajectory: "):
        assert row in text, text
    assert "portion 1/" in text and "✓" in text
    assert text.rfind("\x1b[?25h") > text.rfind("\x1b[?25l"), text  # the cursor shown again
    plain = subprocess.run([ROUGHNAV, *args, "--out", "b"], cwd=problem_dir, capture_output=True, check=True)
    assert plain.stderr == b""  # not a terminal: quiet

    def summary(text: bytes) -> list[bytes]:  # the summary but its wall times
        return [line for line in text.splitlines() if not line.startswith(b"  timings")]

    assert summary(out.replace(b"a/", b"b/")) == summary(plain.stdout) and out.startswith(b"roughnav plan: ")
    quiet_code, quiet_err, _ = _on_a_terminal(["--quiet", *args, "--out", "c"], problem_dir)
    assert quiet_code == 0 and quiet_err == b""
    assert (problem_dir / "a" / "plan.json").read_bytes() == (problem_dir / "b" / "plan.json").read_bytes()


@pytest.mark.parametrize("moment", ["reading", "planning on"])
def test_sigint_leaves_the_terminal_clean(problem_dir: Path, moment: str) -> None:
    code, err, _ = _on_a_terminal(["plan", "problem.toml", "--no-figures", "--out", "x"], problem_dir, moment)
    text = err.decode()
    assert code == 130, text
    assert text.endswith("roughnav: interrupted\r\n"), text[-300:]
    before = text[: -len("roughnav: interrupted\r\n")]
    # the cursor at the start of an empty line (the last row ended, or the live row erased), and shown again
    assert re.search(r"(\r\n|\r\x1b\[2K)\x1b\[\?25h$", before), before[-200:]
    assert not (problem_dir / "x").exists()
