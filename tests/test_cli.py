"""The roughnav command line: exit codes, one-line errors, help, plan/check/figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from roughnav.cli.app import main
from test_problem import GOOD, MISTAKES, _edit, _write_dem


@pytest.fixture
def problem_file(tmp_path: Path) -> Path:
    _write_dem(tmp_path)
    f = tmp_path / "problem.toml"
    f.write_text(GOOD)
    return f


@pytest.mark.parametrize("command", [[], ["demo"], ["plan"], ["check"], ["figures"], ["simulate"]])
def test_help_has_an_example(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(command + ["--help"]) == 0
    out = capsys.readouterr().out
    assert "example" in out and "roughnav" in out


def test_bad_arguments_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan"]) == 2
    assert main(["frobnicate"]) == 2
    assert main([]) == 2


def test_check_good_problem(problem_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(problem_file)]) == 0
    cap = capsys.readouterr()
    assert "80 x 60 cells at 0.1 m" in cap.out
    assert "'mast'" in cap.out and "placement valid" in cap.out
    assert cap.err == ""  # no progress when stderr is not a terminal


@pytest.mark.parametrize("name, edit, key", MISTAKES, ids=[m[0] for m in MISTAKES])
def test_check_mistake_exits_2_with_one_line(
    problem_file: Path, name: str, edit: tuple[str, str], key: str, capsys: pytest.CaptureFixture[str]
) -> None:
    problem_file.write_text(_edit(GOOD, edit))
    assert main(["check", str(problem_file)]) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("roughnav: error: ") and key in lines[0] and str(problem_file) in lines[0]
    assert "Traceback" not in cap.err and cap.out == ""


def test_plan_mistake_exits_2(problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    problem_file.write_text(_edit(GOOD, MISTAKES[0][1]))
    out = tmp_path / "out"
    assert main(["plan", str(problem_file), "--out", str(out)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (out / "plan.json").exists()


def test_debug_shows_traceback(problem_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    problem_file.write_text(_edit(GOOD, MISTAKES[0][1]))
    assert main(["--debug", "check", str(problem_file)]) == 2
    assert "Traceback" in capsys.readouterr().err
    assert main(["check", str(problem_file), "--debug"]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_missing_problem_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert "nope.toml" in err and "no such file" in err


def test_no_path_exits_1_with_reason(problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # no landmark and an uncertainty bound the drift exceeds long before the goal
    text = GOOD.replace('[[landmarks]]\nname = "mast"\nx_m = 4.0\ny_m = 3.0\nheight_m = 0.8\n', "")
    text = _edit(text, ("k_m_per_m = 0.05", "k_m_per_m = 0.2"))
    problem_file.write_text(text)
    out = tmp_path / "out"
    assert main(["plan", str(problem_file), "--out", str(out), "--no-figures"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("roughnav: no path: uncertainty")
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "no_path" and doc["reason"] == "uncertainty" and doc["path"] is None


def test_plan_and_figures(problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    code = main(["plan", str(problem_file), "--out", str(out), "--no-timings"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    for name in ("plan.json", "path.csv", "trajectory.csv", "plan.geojson", "terrain.png", "costmap.png"):
        assert (out / name).is_file(), name
    first = (out / "plan.json").read_bytes()
    doc = json.loads(first)
    assert doc["status"] == "planned" and "timings" not in doc
    # same input, same bytes
    assert main(["plan", str(problem_file), "--out", str(out), "--no-timings", "--no-figures"]) == 0
    assert (out / "plan.json").read_bytes() == first
    assert not (out / "terrain.png").exists()  # the folder holds what the last run wrote, no stale figure
    assert main(["figures", str(out)]) == 0
    assert (out / "terrain.png").is_file()
    capsys.readouterr()
    assert main(["plan", str(problem_file), "--out", str(out), "--json", "--no-figures"]) == 0
    assert json.loads(capsys.readouterr().out)["schema"] == "roughnav.plan/1"


def test_figures_needs_a_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["figures", str(tmp_path)]) == 2
    assert "plan.json" in capsys.readouterr().err


def test_figures_detects_a_changed_terrain(
    problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from roughnav.errors import NoPathError
    from roughnav.io import outputs as rio
    from roughnav.io.problem import Problem

    out = tmp_path / "out"
    out.mkdir()
    problem = Problem.load(problem_file)
    rio.write_json(out / "plan.json", rio.failure_document(problem, NoPathError("x", reason="blocked")))
    np.save(problem_file.parent / "dem.npy", np.zeros((60, 80)))
    assert main(["figures", str(out)]) == 2
    assert "sha256" in capsys.readouterr().err


def test_interrupt_exits_130_without_outputs(
    problem_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import roughnav.cli.plan as cli

    def interrupted(problem, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "plan_problem", interrupted)
    out = tmp_path / "out"
    assert main(["plan", str(problem_file), "--out", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert not out.exists() and not [p for p in tmp_path.iterdir() if ".roughnav-" in p.name]


def test_progress_only_on_a_terminal(
    problem_file: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import roughnav.cli._shared as cli

    monkeypatch.setattr(cli, "_isatty", lambda stream: True)
    assert main(["check", str(problem_file)]) == 0
    err = capsys.readouterr().err
    assert "✓ cost map" in err and err.rstrip("\n").endswith(" s")  # one row per stage, each ended with its time
    assert main(["check", str(problem_file), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_demo_writes_the_figures_and_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "no landmarks NO PATH (uncertainty)" in text and "portions" in text
    for name in (
        "plan.json",
        "path.csv",
        "trajectory.csv",
        "plan.geojson",
        "terrain.png",
        "costmap.png",
        "visibility.png",
        "wavefronts.png",
        "path.png",
        "path_uncertainty.png",
        "trajectory.png",
    ):
        assert (out / name).is_file(), name
    assert len(text.splitlines()) <= 24  # one screen
    # the demo's plan.json reads back: its landmarks are given by z_m only, so the figures redraw
    before = (out / "plan.json").read_bytes()
    assert main(["figures", str(out)]) == 0, capsys.readouterr().err
    assert (out / "plan.json").read_bytes() == before


def test_demo_keeps_the_path_figures_when_the_trajectory_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import roughnav.planning.pipeline as pipeline
    from roughnav.errors import NoPathError

    def no_trajectory(problem, **kwargs):
        raise NoPathError("trajectory planning failed on portion 1", reason="trajectory", portion=1)

    monkeypatch.setattr(pipeline, "plan_problem", no_trajectory)
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "plan         NO PATH: trajectory (portion 1)" in text and "landmarks    path of" in text
    assert json.loads((out / "plan.json").read_text())["status"] == "no_path"
    for name in ("path.png", "visibility.png", "wavefronts.png"):
        assert (out / name).is_file(), name
    assert not (out / "trajectory.png").exists()


def test_internal_error_exits_3_with_one_line(
    problem_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import roughnav.cli.plan as cli

    def broken(problem, **kwargs):
        raise RuntimeError("kernel exploded")

    monkeypatch.setattr(cli, "plan_problem", broken)
    assert main(["plan", str(problem_file), "--out", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "internal error (RuntimeError): kernel exploded" in err[0] and "--debug" in err[0]


def test_a_plain_value_error_is_a_bug_not_bad_input(
    problem_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # numpy raises a plain ValueError for mismatched shapes: that is roughnav's fault, not the user's
    import roughnav.planning.pipeline as pipeline

    def broken(terrain, params):
        raise ValueError("operands could not be broadcast together with shapes (60,80) (61,80)")

    monkeypatch.setattr(pipeline, "cost_map", broken)
    assert main(["plan", str(problem_file), "--out", str(tmp_path / "o"), "--no-figures"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "internal error (ValueError): operands could not be broadcast" in err[0]
    assert main(["--debug", "plan", str(problem_file), "--out", str(tmp_path / "o"), "--no-figures"]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_an_input_error_is_bad_input(
    problem_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import roughnav.cli.plan as cli
    from roughnav.errors import InputError

    def refused(problem, **kwargs):
        raise InputError("the request names a landmark twice")

    monkeypatch.setattr(cli, "plan_problem", refused)
    assert main(["plan", str(problem_file), "--out", str(tmp_path / "o"), "--no-figures"]) == 2
    assert capsys.readouterr().err.strip() == "roughnav: error: the request names a landmark twice"


def test_simulate_writes_both_success_rates(
    problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sim"
    code = main(["simulate", str(problem_file), "--runs", "3", "--out", str(out), "--no-figures"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    doc = json.loads((out / "simulate.json").read_text())
    assert doc["schema"] == "roughnav.simulate/1"
    assert "aware" in cap.out.lower() and "blind" in cap.out.lower()
    assert main(["simulate", str(problem_file), "--runs", "0", "--out", str(out)]) == 2
    assert "--runs" in capsys.readouterr().err


def test_check_prints_utm_coordinates_in_full(capsys: pytest.CaptureFixture[str]) -> None:
    problem = Path(__file__).resolve().parents[1] / "examples" / "srtm-geotiff" / "problem.toml"
    assert main(["check", str(problem), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "e+0" not in text and "(751486, 4049739) m" in text  # metres, as precise as 74.6 m cells allow
