"""``roughnav plan --layers --nav2``: every GIS and ROS file of a real plan, the same bytes twice, bad options."""

from __future__ import annotations

from pathlib import Path

import pytest

from _outputs_fixture import DEFAULT_FILES, ON_REQUEST_FILES
from roughnav.cli.app import main

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "examples" / "two-landmarks" / "problem.toml"
DEFAULT, ON_REQUEST = DEFAULT_FILES, ON_REQUEST_FILES


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    out = []
    for k in range(2):
        d = tmp_path_factory.mktemp(f"run{k}")
        args = ["--quiet", "plan", str(PROBLEM), "--out", str(d), "--no-figures", "--no-timings", "--layers", "--nav2"]
        assert main(args) == 0
        out.append(d)
    return out


def test_plan_writes_the_gis_and_ros_files_on_request(runs: list[Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert sorted(p.name for p in runs[0].iterdir()) == sorted(DEFAULT + ON_REQUEST)
    d = runs[0].parent / "plain"
    assert main(["--quiet", "plan", str(PROBLEM), "--out", str(d), "--no-figures"]) == 0
    assert sorted(p.name for p in d.iterdir()) == sorted(DEFAULT)
    assert "plan.gpkg" in capsys.readouterr().out  # the summary lists what was written


def test_every_file_has_the_same_bytes_for_the_same_input(runs: list[Path]) -> None:
    for name in DEFAULT + ON_REQUEST:
        assert (runs[0] / name).read_bytes() == (runs[1] / name).read_bytes(), name


@pytest.mark.parametrize(("option", "value"), [("--pose-speed", "0"), ("--pose-turn-rate", "-1"), ("--frame-id", " ")])
def test_bad_pose_options_exit_2_before_planning(
    tmp_path: Path, option: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    assert main(["plan", str(PROBLEM), "--out", str(out), option, value]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and option.lstrip("-").replace("-", "_").split("_")[-1] in err
    assert not out.exists()  # refused before any work
