"""Every example in examples/ checks, plans (exit 0) and writes every output; what each one shows holds."""

from __future__ import annotations

import json
import re
import shlex
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from roughnav.cli.app import main
from roughnav.io.problem import Problem

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NAMES = ["two-landmarks", "real-terrain", "narrow-passage", "srtm-geotiff"]
OUTPUTS = ["plan.json", "path.csv", "trajectory.csv", "plan.geojson"]


def test_every_example_is_listed() -> None:
    assert sorted(p.name for p in EXAMPLES.iterdir() if (p / "problem.toml").is_file()) == sorted(NAMES)


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = {}
    for name in NAMES:
        d = tmp_path_factory.mktemp(name)
        code = main(["--quiet", "plan", str(EXAMPLES / name / "problem.toml"), "--out", str(d), "--no-figures"])
        assert code == 0, name
        out[name] = d
    return out


@pytest.mark.parametrize("name", NAMES)
def test_example_checks(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(EXAMPLES / name / "problem.toml")]) == 0
    assert "result       ok" in capsys.readouterr().out


@pytest.mark.parametrize("name", NAMES)
def test_example_plans_and_writes_every_output(name: str, planned: dict[str, Path]) -> None:
    d = planned[name]
    for f in OUTPUTS:
        assert (d / f).is_file() and (d / f).stat().st_size > 0, f
    doc = json.loads((d / "plan.json").read_text())
    assert doc["status"] == "planned"
    placement_ok = doc["trajectory"]["configurations"] >= 2
    assert placement_ok
    assert doc["trajectory"]["x_m"][0] == pytest.approx(doc["problem"]["start"]["x_m"], abs=1e-6)


def test_figures_redraw(planned: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    d = planned["two-landmarks"]
    assert main(["figures", str(d)]) == 0
    for f in ("terrain.png", "costmap.png", "path.png", "trajectory.png"):
        assert (d / f).is_file(), f


def test_two_landmarks_localizes_on_both(planned: dict[str, Path]) -> None:
    doc = json.loads((planned["two-landmarks"] / "plan.json").read_text())
    used = {n for p in doc["portions"] for n in p["landmarks"]}
    assert used == {"west peak", "east peak"}
    assert doc["path"]["goal_uncertainty_m"] <= doc["problem"]["uncertainty"]["goal_max_m"]


def test_real_terrain_needs_its_landmarks(tmp_path: Path, planned: dict[str, Path]) -> None:
    doc = json.loads((planned["real-terrain"] / "plan.json").read_text())
    assert {n for p in doc["portions"] for n in p["landmarks"]}
    # without the beacons, dead reckoning cannot reach the goal
    text = (EXAMPLES / "real-terrain" / "problem.toml").read_text()
    blind = text[: text.index("[[landmarks]]")] + text[text.index("[sensor]") :]
    f = tmp_path / "blind.toml"
    f.write_text(blind)
    assert main(["--quiet", "plan", str(f), "--out", str(tmp_path / "out"), "--no-figures"]) == 1
    assert json.loads((tmp_path / "out" / "plan.json").read_text())["reason"] == "uncertainty"


def test_real_terrain_is_a_similarity_model() -> None:
    from roughnav.terrain.realdata import JACKSBORO_CROP, JACKSBORO_SCALE, jacksboro, jacksboro_source

    rt = jacksboro(peaks=4)
    z, meta = jacksboro_source()
    r0, c0, nr, nc = JACKSBORO_CROP
    src = z[r0 : r0 + nr, c0 : c0 + nc]
    # 1:scale in all three axes: the relief and the size shrink by the same factor
    assert float(rt.terrain.elevation.max()) == pytest.approx(float(src.max() - src.min()) / JACKSBORO_SCALE, rel=0.02)
    assert rt.terrain.size[0] == pytest.approx((nc - 1) * meta["dx"] / JACKSBORO_SCALE, abs=0.1)
    # the slopes are the real ones (up to the resampling)
    gy, gx = np.gradient(src, meta["dy"], meta["dx"])
    my, mx = np.gradient(rt.terrain.elevation, rt.terrain.resolution)
    assert float(np.median(np.hypot(mx, my))) == pytest.approx(float(np.median(np.hypot(gx, gy))), rel=0.15)
    # the landmarks of the example sit on the summits
    p = Problem.load(EXAMPLES / "real-terrain" / "problem.toml")
    for lm, (_, x, y, _) in zip(p.landmarks, rt.peaks):
        assert (lm.x, lm.y) == pytest.approx((x, y), abs=0.051)


def test_narrow_passage_trajectory_takes_the_gap(planned: dict[str, Path]) -> None:
    sys.path.insert(0, str(EXAMPLES / "narrow-passage"))
    try:
        import make_terrain as mt
    finally:
        sys.path.pop(0)
    doc = json.loads((planned["narrow-passage"] / "plan.json").read_text())
    px, py = np.array(doc["path"]["x_m"]), np.array(doc["path"]["y_m"])
    tx, ty = np.array(doc["trajectory"]["x_m"]), np.array(doc["trajectory"]["y_m"])
    # the path (cost map) goes over the wall, the trajectory (placement) through the gap
    at_wall = np.abs(px - mt.WALL_X) <= 0.2
    assert np.all(np.abs(py[at_wall] - mt.GAP_Y) > mt.GAP_HALF_WIDTH)
    i = int(np.argmin(np.abs(tx - mt.WALL_X)))
    assert abs(ty[i] - mt.GAP_Y) < mt.GAP_HALF_WIDTH - 0.2
    # the committed terrain file is what the script writes
    p = Problem.load(EXAMPLES / "narrow-passage" / "problem.toml")
    assert np.array_equal(p.terrain.elevation, mt.narrow_passage().elevation)


def _readme_bullet(title: str) -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(rf"^- \*\*{re.escape(title)}\*\*(.*?)(?=^- \*\*|^## )", text, re.S | re.M)
    assert m, f"README.md has no bullet '{title}'"
    return m.group(1)


def test_readme_paper_mode_numbers_are_what_the_code_prints(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    bullet = _readme_bullet("Paper mode.")
    (sh,) = re.findall(r"```sh\n(.*?)```", bullet, re.S)
    cmd_line, said = (line.strip() for line in sh.strip().splitlines())
    assert said.startswith("# ")
    cmd = shlex.split(cmd_line)
    assert cmd[:2] == ["roughnav", "plan"] and "--mode" in cmd
    monkeypatch.chdir(ROOT)
    args = [a.replace("results/", f"{tmp_path}/") for a in cmd[1:]]
    capsys.readouterr()
    assert main(["--quiet", *args]) == 1
    assert capsys.readouterr().err.strip() == said[2:]
    # the Python block prints the numbers its comment gives
    (py,) = (textwrap.dedent(b) for b in re.findall(r"```python\n(.*?)```", bullet, re.S))
    expect = re.findall(r"\d+\.\d+", py.split("#")[-1])
    exec(compile(py, "README.md", "exec"), {})
    assert capsys.readouterr().out.split() == expect
