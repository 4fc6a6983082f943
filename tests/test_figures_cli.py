"""``roughnav figures`` redraws every output folder a command writes: each example's plan, the demo's, a failed
plan's (the wavefront and its closest approach) and what it cannot redraw is refused in one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from roughnav.cli.app import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(p.parent.name for p in (ROOT / "examples").glob("*/problem.toml"))


@pytest.mark.parametrize("example", EXAMPLES)
def test_figures_redraws_every_example(example: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / example
    problem = ROOT / "examples" / example / "problem.toml"
    assert main(["plan", str(problem), "--out", str(out), "--no-figures", "--no-timings"]) == 0
    assert not list(out.glob("*.png"))
    assert main(["figures", str(out)]) == 0, capsys.readouterr().err
    drawn = {p.name for p in out.glob("*.png")}
    assert {"terrain.png", "costmap.png", "path.png", "path_uncertainty.png", "trajectory.png"} <= drawn


def test_demo_then_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    assert (out / "wavefronts.png").is_file()
    assert main(["figures", str(out)]) == 0, capsys.readouterr().err
    assert main(["demo", "--out", str(out)]) == 0, capsys.readouterr().err  # its own folder again


def test_a_failed_plan_draws_its_wavefront(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "examples" / "two-landmarks" / "problem.toml").read_text(encoding="utf-8")
    blind = text.split("[[landmarks]]")[0] + "[sensor]" + text.split("[sensor]", 1)[1]  # no landmark: no path
    problem = tmp_path / "blind.toml"
    problem.write_text(blind, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["plan", str(problem), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "closest approach" in err and "inf m" not in err
    assert (out / "wavefront.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "terrain.png").is_file() and not (out / "path.png").exists()


def test_figures_of_a_simulation_folder_say_what_to_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sim"
    problem = ROOT / "examples" / "two-landmarks" / "problem.toml"
    assert main(["simulate", str(problem), "--runs", "2", "--out", str(out)]) == 0
    assert {"simulate_fans.png", "simulate_error.png", "simulate_calibration.png"} <= {p.name for p in out.iterdir()}
    capsys.readouterr()
    code = main(["figures", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "simulate" in err
