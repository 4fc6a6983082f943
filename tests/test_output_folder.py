"""Output folders as a transaction (io/transaction.py): no input lost, no stale or mixed files."""

from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from roughnav.cli.app import main
from roughnav.io import transaction
from roughnav.io.transaction import output_folder
from test_problem import GOOD, _edit, _write_dem

NO_PATH = _edit(
    GOOD.replace('[[landmarks]]\nname = "mast"\nx_m = 4.0\ny_m = 3.0\nheight_m = 0.8\n', ""),
    ("k_m_per_m = 0.05", "k_m_per_m = 0.2"),
)


@pytest.fixture
def problem_file(tmp_path: Path) -> Path:
    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    return tmp_path / "problem.toml"


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".roughnav-" in p.name)


def test_an_input_heightmap_named_like_a_figure_is_never_overwritten(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # the heightmap terrain.png and problem.toml in the folder, `--out .` from it (and --out naming that folder)
    z = (np.add.outer(np.arange(60), np.arange(80)) % 7 * 3).astype(np.uint8)
    Image.fromarray(z).save(tmp_path / "terrain.png")
    text = GOOD.replace('source = "dem.npy"', 'source = "terrain.png"')
    (tmp_path / "problem.toml").write_text(text)
    before = _tree(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "problem.toml", "--out", ".", "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out ." in err[0] and "current folder" in err[0]
    monkeypatch.chdir("/")  # elsewhere, --out naming the folder of the inputs
    assert main(["plan", str(tmp_path / "problem.toml"), "--out", str(tmp_path), "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "which this run reads" in err[0]
    assert _tree(tmp_path) == before


def test_a_folder_with_other_files_is_refused_and_kept(problem_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = problem_file.parent / "out"
    out.mkdir()
    (out / "notes.txt").write_text("field notes")
    (out / "plan.json").write_text(json.dumps({"schema": "roughnav.plan/1"}))
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0]
    assert (out / "notes.txt").read_text() == "field notes"
    # a folder of roughnav's file names but no roughnav plan.json is not recognised either
    (out / "notes.txt").unlink()
    (out / "plan.json").write_text('{"schema": "someone-else/1"}')
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 2
    assert "no roughnav plan.json" in capsys.readouterr().err
    # and a file where the folder should be
    assert main(["plan", str(problem_file), "--out", str(problem_file), "--no-figures"]) == 2
    assert "which this run reads" in capsys.readouterr().err


def test_a_no_path_run_leaves_exactly_what_its_plan_json_describes(
    problem_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = problem_file.parent / "out"
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 0
    assert (out / "path.csv").is_file() and (out / "trajectory.csv").is_file()
    problem_file.write_text(NO_PATH)
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]
    assert json.loads((out / "plan.json").read_text())["status"] == "no_path"
    assert _leftovers(problem_file.parent) == []


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two renames"])
def test_a_failure_while_writing_leaves_the_previous_set(
    problem_file: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], exchange: bool
) -> None:
    out = problem_file.parent / "out"
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 0
    before = _tree(out)
    from roughnav.io import outputs as rio

    def half_then_fail(stage: Path, *args: object, **kw: object) -> list[str]:
        (Path(stage) / "path.csv").write_text("new, half-written")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(rio, "write_outputs", half_then_fail)
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 2
    assert _tree(out) == before
    assert _leftovers(problem_file.parent) == []
    monkeypatch.undo()
    if not exchange:
        monkeypatch.setattr(transaction, "_exchange", lambda a, b: False)
    problem_file.write_text(NO_PATH)
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]
    assert _leftovers(problem_file.parent) == []


def test_a_second_run_into_the_same_folder_is_refused_while_the_first_writes(
    problem_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = problem_file.parent / "out"
    lock = problem_file.parent / ".out.roughnav-lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # what a running `roughnav plan --out out` holds
        assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "another roughnav run is writing it" in err[0]
        assert not out.exists()
    finally:
        os.close(fd)
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 0
    assert not lock.exists() and _leftovers(problem_file.parent) == []


def test_the_staging_folder_is_swapped_in_whole(tmp_path: Path) -> None:
    out = tmp_path / "results"
    with output_folder(out, known=["a.txt", "b.txt"]) as stage:
        (stage / "plan.json").write_text('{"schema": "roughnav.plan/1"}')
        (stage / "a.txt").write_text("1")
        assert not out.exists()  # nothing visible before the block ends
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "plan.json"]
    assert (out.stat().st_mode & 0o777) == 0o777 & ~_umask()
    with pytest.raises(KeyboardInterrupt), output_folder(out, known=["a.txt", "b.txt"]) as stage:
        (stage / "b.txt").write_text("2")
        raise KeyboardInterrupt  # Ctrl-C while writing
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "plan.json"] and _leftovers(tmp_path) == []
    # a staging folder that a killed run left is cleared by the next run
    (tmp_path / ".results.roughnav-new-abc").mkdir()
    with output_folder(out, known=["a.txt"]) as stage:
        (stage / "plan.json").write_text('{"schema": "roughnav.plan/1"}')
    assert _leftovers(tmp_path) == [] and sorted(p.name for p in out.iterdir()) == ["plan.json"]


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m
