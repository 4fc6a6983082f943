"""Placement and failure reasons are printed by name in every message, never as the flag's number."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from roughnav.cli.app import main
from test_problem import GOOD, _edit, _write_dem

#: A number in parentheses or after "reason": what a flag printed as an int looks like.
_NUMBERED = re.compile(r"(INVALID|invalid|reason[s]?)\W*\(?\d+\)?")

#: The start so near the western edge that the rear wheels are off the map (its cell is on it).
EDGE_START = ("x_m = 1.5\ny_m = 1.5", "x_m = 0.2\ny_m = 1.5")


@pytest.fixture
def edge_problem(tmp_path: Path) -> Path:
    _write_dem(tmp_path)
    f = tmp_path / "problem.toml"
    f.write_text(_edit(GOOD, EDGE_START))
    return f


def test_check_names_the_placement_reason(edge_problem: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(edge_problem)]) == 1
    out = capsys.readouterr().out
    start = next(line for line in out.splitlines() if line.startswith("start"))
    assert "placement INVALID (OUT_OF_MAP" in start, start
    assert not _NUMBERED.search(out), out


def test_plan_names_the_placement_reason(
    edge_problem: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", str(edge_problem), "--out", str(tmp_path / "out"), "--no-figures"]) == 1
    err = capsys.readouterr().err
    assert "OUT_OF_MAP" in err and not _NUMBERED.search(err), err
    doc = (tmp_path / "out" / "plan.json").read_text()
    assert "OUT_OF_MAP" in doc


def test_reason_flags_format_as_names() -> None:
    from roughnav import Robot
    from roughnav.robot.disc import DiscReason, DiscRobot
    from roughnav.robot.three_axle.placement import Reason

    both = Reason.TILT | Reason.BODY_COLLISION
    assert f"{both}" == str(both) == Robot().describe_reason(int(both)) == "TILT|BODY_COLLISION"
    assert f"placement INVALID ({Reason(16)})" == "placement INVALID (TILT)"
    assert DiscRobot().describe_reason(int(DiscReason.TILT)) == "TILT"
