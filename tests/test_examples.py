"""Every example in examples/ checks, plans (exit 0) and writes every output; what each one shows holds."""

from __future__ import annotations

import importlib.util
import json
import math
import re
import shlex
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from roughnav.cli.app import main
from roughnav.io.problem import Problem

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NAMES = ["two-landmarks", "real-terrain", "narrow-passage", "srtm-geotiff", "single-landmark", "line-of-sight"]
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
    # the uncertainty the trajectory's placed sensor realizes stays within both bounds
    td, u = doc["trajectory"], doc["problem"]["uncertainty"]
    assert td["realized_ok"] is True
    assert len(td["uncertainty_m"]) == td["configurations"]
    assert max(td["uncertainty_m"]) == pytest.approx(td["realized_max_uncertainty_m"])
    assert td["realized_max_uncertainty_m"] <= u["max_m"]
    assert td["uncertainty_m"][-1] == td["realized_goal_uncertainty_m"] <= u["goal_max_m"]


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


def _example_module(name: str, module: str) -> Any:
    """The example's script ``module`` (e.g. its make_terrain.py), loaded under a name of its own."""
    spec = importlib.util.spec_from_file_location(
        f"_{name.replace('-', '_')}_{module}", EXAMPLES / name / f"{module}.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _used(doc: dict[str, Any]) -> list[tuple[str, ...]]:
    return [tuple(p["landmarks"]) for p in doc["portions"]]


def test_single_landmark_bends_the_path_through_the_region(tmp_path: Path, planned: dict[str, Path]) -> None:
    doc = json.loads((planned["single-landmark"] / "plan.json").read_text())
    assert _used(doc) == [(), ("beacon hill",), ()]
    # the straight line from start to goal stays out of the beacon's range: the path bends to it
    mt = _example_module("single-landmark", "make_terrain")
    p = Problem.load(EXAMPLES / "single-landmark" / "problem.toml")
    (sx, sy, _), (gx, gy, _) = p.q_start, p.q_goal
    off_line = abs((gx - sx) * (mt.HILL.y - sy) - (gy - sy) * (mt.HILL.x - sx)) / math.hypot(gx - sx, gy - sy)
    assert off_line > p.sensor.d_max
    px, py = np.array(doc["path"]["x_m"]), np.array(doc["path"]["y_m"])
    assert float(np.hypot(px - mt.HILL.x, py - mt.HILL.y).min()) < p.sensor.d_max
    assert np.array_equal(p.terrain.elevation, mt.single_landmark().elevation)
    # by dead reckoning the goal is out of reach
    text = (EXAMPLES / "single-landmark" / "problem.toml").read_text()
    blind = text[: text.index("[[landmarks]]")] + text[text.index("[sensor]") :]
    f = tmp_path / "blind.toml"
    f.write_text(blind.replace('source = "terrain.npz"', f'source = "{EXAMPLES / "single-landmark" / "terrain.npz"}"'))
    assert main(["--quiet", "plan", str(f), "--out", str(tmp_path / "out"), "--no-figures"]) == 1
    assert json.loads((tmp_path / "out" / "plan.json").read_text())["reason"] == "uncertainty"


def test_line_of_sight_shapes_the_region_not_range(planned: dict[str, Path]) -> None:
    from roughnav.cost.costmap import cost_map
    from roughnav.sensing.sensor import SensorModel
    from roughnav.sensing.visibility import visibility_regions

    mt = _example_module("line-of-sight", "make_terrain")
    p = Problem.load(EXAMPLES / "line-of-sight" / "problem.toml")
    assert np.array_equal(p.terrain.elevation, mt.line_of_sight().elevation)
    model = SensorModel.of(p.sensor, p.robot)

    def region(terrain: Any) -> tuple[np.ndarray, np.ndarray]:
        cm = cost_map(terrain, p.cost)
        (reg,) = visibility_regions(terrain, cm, p.landmarks, model)
        return np.asarray(reg.mask, dtype=bool), np.isfinite(cm.cost)

    mask, free = region(p.terrain)
    bare, bare_free = region(mt.line_of_sight(relief=False))
    t = p.terrain
    x, y = np.meshgrid(t.x, t.y)
    lx, ly = mt.BEACON
    d = np.hypot(x - lx, y - ly)
    # well inside the range annulus (the range is measured from the head, 1.2 m up, to the beacon)
    in_range = (d >= p.sensor.d_min + 0.5) & (d <= p.sensor.d_max - 0.5) & free & bare_free
    # without the ridge and the boulders, range alone: every such cell sees the beacon
    assert bare[in_range].mean() > 0.99
    # with them, a shadow east of the ridge covers a large part of the disc: a hole range cannot make
    xc, half, y0, y1, _ = mt.RIDGE
    behind = in_range & (x > xc + half + 1.0) & (y > y0 + 0.5) & (y < y1 - 0.5)
    assert behind.sum() > 300
    assert not mask[behind].any()
    # and each boulder casts a narrow shadow behind it, seen from the beacon
    for b in mt.BOULDERS:
        ux, uy = (b.x - lx, b.y - ly) / np.hypot(b.x - lx, b.y - ly)
        along = (x - lx) * ux + (y - ly) * uy
        across = np.abs(-(x - lx) * uy + (y - ly) * ux)
        cone = in_range & (along > np.hypot(b.x - lx, b.y - ly) + b.radius + 0.8) & (across < 0.2)
        assert cone.sum() >= 5 and not mask[cone].any(), b
    assert (in_range & ~mask).sum() > 0.15 * in_range.sum()
    # the path crosses a boulder's shadow: its localization on the post is cut in two
    doc = json.loads((planned["line-of-sight"] / "plan.json").read_text())
    used = _used(doc)
    assert any(used[i : i + 3] == [("post",), (), ("post",)] for i in range(len(used) - 2))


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


def test_single_landmark_figures_and_the_placement_panel(tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    from roughnav import place
    from roughnav.plotting import draw_placement_3d

    mf = _example_module("single-landmark", "make_figures")
    files = mf.main(tmp_path)
    assert [f.name for f in files] == ["wavefronts.png", "path_uncertainty.png", "placement.png"]
    assert all(f.stat().st_size > 10_000 for f in files)
    # the Fig. 7 panel draws on a given 3-D Axes and returns its Figure, with the angles in the title
    p = Problem.load(EXAMPLES / "single-landmark" / "problem.toml")
    (x, y, th), _ = mf.PLACEMENTS[0]
    pl = place(p.robot, p.terrain, np.array([x]), np.array([y]), np.array([th]))
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    assert draw_placement_3d(p.robot, p.terrain, pl, 0, ax=ax) is fig
    title = ax.get_title()
    assert "ROLL_JOINT_LIMIT" in title and f"roll {math.degrees(float(pl.roll[0])):.1f}°" in title
    assert "pitch joint" in title and len(ax.lines) >= 6 + 3 + 1 + 1  # wheels, axles, links, support polygon
    flat = plt.figure().add_subplot()
    with pytest.raises(ValueError, match="3-D axes"):
        draw_placement_3d(p.robot, p.terrain, pl, 0, ax=flat)
    plt.close("all")
