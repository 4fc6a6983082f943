"""SIGINT and SIGTERM at random moments: exit 130/143 promptly, no temporary file, no process left."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_problem import GOOD, _write_dem

ROUGHNAV = str(Path(sys.executable).parent / "roughnav")
TRIALS = 20


def _session_processes(sid: int) -> list[int]:
    """Processes still alive in the session the command was started in (its workers included)."""
    alive = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":  # fields[3]: the session id
            alive.append(int(entry))
    return alive


def _start(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [ROUGHNAV, *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own session: every process it starts can be found afterwards
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as from a terminal
    )


def _run_time(args: list[str], cwd: Path) -> float:
    t0 = time.monotonic()
    proc = _start(args, cwd)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return time.monotonic() - t0


def _signal_trials(tmp_path: Path, command: list[str], seed: int, trials: int = TRIALS) -> None:
    """``trials`` runs of ``roughnav COMMAND --out ...`` per signal, each stopped at a random moment."""
    args = [*command, "--out", "out"]
    _run_time(args, tmp_path)  # compiles the kernels into the cache
    duration = min(_run_time(args, tmp_path) for _ in range(2))  # start-up included
    rng = random.Random(seed)
    for sig, code, word in ((signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")):
        for trial in range(trials):
            out = f"out-{word}-{trial}"
            started = time.monotonic()
            proc = _start([*command, "--out", out], tmp_path)
            time.sleep(rng.uniform(0.0, 0.9 * duration))  # from start-up to the writing of the outputs
            sent = time.monotonic()
            proc.send_signal(sig)
            try:
                _, err = proc.communicate(timeout=10)
            finally:
                if proc.poll() is None:
                    proc.kill()
            waited = time.monotonic() - sent
            where = f"{command[0]} {word} trial {trial}, signal {sent - started:.2f} s after the start"
            if proc.returncode == 0:  # finished before the signal arrived: the outputs are complete
                assert (tmp_path / out).is_dir(), where
            elif proc.returncode == -sig:
                # killed by the signal itself (the shell shows 130/143): only while the interpreter starts,
                # before the console script's first line can install the handlers (~30 ms on a quiet
                # machine; 0.31 s seen on two loaded cores)
                assert sent - started < 1.0, (where, err)
                assert not (tmp_path / out).exists(), where
            else:
                assert proc.returncode == code, (where, proc.returncode, err)
                assert err.strip().splitlines()[-1:] == [f"roughnav: {word}"], (where, err)
                if (tmp_path / out).exists():  # stopped after its outputs were swapped in (workers closing)
                    assert {"plan.json", "simulate.json", "summary.csv"} & {
                        p.name for p in (tmp_path / out).iterdir()
                    }, where
            assert waited < 2.0, (where, waited)
            assert not [p.name for p in tmp_path.iterdir() if ".roughnav-" in p.name], where
            time.sleep(0.2)  # a killed worker's exit is reaped by init
            assert _session_processes(proc.pid) == [], where


@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc")
def test_signals_at_random_moments_of_plan(tmp_path: Path) -> None:
    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    _signal_trials(tmp_path, ["plan", "problem.toml", "--no-figures"], seed=16)


@pytest.mark.slow  # about 40 x 10 s: make test-long
@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc")
def test_signals_at_random_moments_of_simulate_on_two_workers(tmp_path: Path) -> None:
    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    _signal_trials(tmp_path, ["simulate", "problem.toml", "--runs", "8", "--workers", "2", "--no-figures"], seed=17)


@pytest.mark.slow  # about 10 x 15 s: make test-long
@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc")
def test_signals_at_random_moments_of_batch_on_two_workers(tmp_path: Path) -> None:
    from test_batch import ROWS, _queries

    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    _queries(tmp_path, ROWS)
    command = ["batch", "problem.toml", "queries.csv", "--workers", "2"]
    _signal_trials(tmp_path, command, seed=18, trials=4)  # Dask's scheduler, nanny and workers: none left


_LATE_WRITER = """
import os, signal, sys, threading, time
from pathlib import Path
from roughnav._abort import make_folder, on_abort
from roughnav.cli import in_worker
from roughnav.io.transaction import output_folder

calls = [0]
def slow_tail():  # the end of the abort made slow (a loaded machine): after both passes of the actions
    calls[0] += 1
    if calls[0] == 2:
        time.sleep(0.4)

def run():
    with on_abort(slow_tail), output_folder(Path(sys.argv[1]) / "out") as stage:
        aborting = threading.Event()
        with on_abort(aborting.set):
            os.kill(os.getpid(), signal.SIGTERM)
            aborting.wait()
            time.sleep(0.15)  # a kernel of this thread returns after the clean-up has run twice
            make_folder(stage)  # as write_outputs makes sure of its folder
            (stage / "plan.json").write_text("{}")
    return 0

in_worker(run)
"""


def test_a_writer_running_late_cannot_bring_back_the_staging_folder(tmp_path: Path) -> None:
    # the flake of the full suite: a kernel of the command's thread returned after the abort's clean-up,
    # and write_outputs' mkdir(exist_ok=True) made the removed staging folder again before os._exit
    proc = subprocess.run([sys.executable, "-c", _LATE_WRITER, str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 143, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []


_WRITER = """
import sys, time
from pathlib import Path
from roughnav.cli import in_worker
from roughnav.io.atomic import atomic_path, write_files

def run():
    out = Path(sys.argv[1])
    def slow(f):
        f.write(b"x")
        time.sleep(60)
    if sys.argv[2] == "path":
        with atomic_path(out / "figure.png") as tmp:
            tmp.write_bytes(b"x")  # a writer that chooses its file by name (matplotlib's savefig)
            print("writing", flush=True)
            time.sleep(60)
    else:
        print("writing", flush=True)
        write_files([(out / "a.json", b"{}"), (out / "b.csv", slow)])
    return 0

sys.exit(in_worker(run))
"""


@pytest.mark.parametrize("kind", ["path", "files"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_a_file_is_written_leaves_no_temporary_file(tmp_path: Path, kind: str, sig: int) -> None:
    # `roughnav figures` writes into the plan's folder file by file (no staging folder): a signal
    # while a figure is written must not leave its temporary file (".plan.html.XXXX.tmp.html")
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(tmp_path), kind],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "writing"
    time.sleep(0.3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == (130 if sig == signal.SIGINT else 143), err
    assert sorted(p.name for p in tmp_path.iterdir()) == [], err
