"""plan.html, the interactive viewer, without a browser: self-contained, deterministic, its traces, its size."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from _outputs_fixture import small_plan
from roughnav.cli import main
from roughnav.io.outputs import PlanOutputs, write_figures
from roughnav.plotting.viewer import DIV_ID, outputs_html, plan_figure, plan_html
from roughnav.plotting.visibility import REGION_COLOURS
from roughnav.terrain.grid import Terrain


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory):
    return small_plan(tmp_path_factory.mktemp("viewer"))


def _html(problem, plan) -> str:
    return outputs_html(PlanOutputs.of_plan(problem, plan), title="small")


def test_the_file_is_self_contained_and_deterministic(small) -> None:
    problem, plan = small
    text = _html(problem, plan)
    assert text.lower().startswith("<!doctype html>") and text.rstrip().endswith("</html>")
    assert "<title>small - roughnav</title>" in text
    # no script, style or image fetched from anywhere: plotly.js is inlined
    assert not re.search(r"<script[^>]*\bsrc=", text)
    scripts = re.findall(r"<script[^>]*>(.*?)</script>", text, flags=re.S)
    page = re.sub(r"<script[^>]*>.*?</script>", "", text, flags=re.S)
    assert not re.search(r"(https?:)?//", page)
    assert len(scripts) >= 2 and "Plotly.newPlot" in scripts[-1] and "//" not in scripts[-1].replace("\\/", "")
    assert any(len(s) > 3_000_000 and "plotly.js" in s[:1000] for s in scripts)  # the library itself
    # the same bytes again: the plot's div has a fixed id, not plotly's random one
    assert f'id="{DIV_ID}"' in text
    assert _html(problem, plan) == text


def test_the_figure_holds_every_part_of_the_plan(small) -> None:
    problem, plan = small
    kw = {"path": plan.path, "regions": plan.regions, "landmarks": problem.landmarks, "robot": problem.robot}
    fig = plan_figure(problem.terrain, plan.trajectory, uncertainty=problem.uncertainty, **kw)
    by_name = {t.name: t for t in fig.data}
    assert fig.data[0].type == "surface" and fig.data[0].name == "terrain"
    for name in (
        "visible from mast",
        "path (colour: planned I)",
        "landmarks",
        "start, goal",
        "pose (slider)",
        "line of sight",
    ):
        assert name in by_name, name
    tracked = {str(n) for n in plan.trajectory.landmark}
    assert ("mast" in tracked) == ("trajectory tracking mast" in by_name)
    assert ("" in tracked) == ("trajectory, no landmark" in by_name)
    # the landmark's colour is the PNG figures' (first of the palette: the first region)
    assert by_name["visible from mast"].line.color == REGION_COLOURS[0]
    assert by_name["landmarks"].marker.color == (REGION_COLOURS[0],)
    if "trajectory tracking mast" in by_name:
        assert by_name["trajectory tracking mast"].line.color == REGION_COLOURS[0]
    # the path is coloured by its planned uncertainty
    path = by_name["path"]
    assert np.allclose(path.line.color, plan.path.uncertainty, atol=1e-3)
    # one slider position per configuration (the small trajectory has fewer than MAX_STEPS), each a new pose
    (slider,) = fig.layout.sliders
    steps = slider.steps
    assert len(steps) == len(plan.trajectory.x)
    poses = {str((s.args[0]["x"][0], s.args[0]["y"][0])) for s in steps}
    texts = [s.args[1]["annotations[0].text"] for s in steps]
    assert len(poses) == len(steps) and len(set(texts)) == len(steps)
    assert fig.layout.annotations[0].text == texts[0]
    for word in ("roll", "pitch", "joints", "planned", "realized"):
        assert word in texts[0], word
    # the readout's realized I is the trajectory's
    last = texts[-1]
    assert f"realized {plan.trajectory.uncertainty[-1]:.3f} m" in last


def test_size_is_bounded_on_a_2048_map(small) -> None:
    problem, plan = small
    small_size = len(_html(problem, plan).encode())
    t = problem.terrain
    rng = np.random.default_rng(0)
    big = Terrain(rng.normal(0.0, 0.2, (2048, 2048)), t.resolution, t.origin)
    masks = [SimpleNamespace(landmark=r.landmark, mask=rng.random((2048, 2048)) < 0.5) for r in plan.regions]
    text = plan_html(big, plan.trajectory, path=plan.path, regions=masks, landmarks=problem.landmarks)
    # the mesh is decimated to MAX_MESH a side: the random map (the worst case for the region outlines)
    # adds under 2.5 MB to the 4.7 MB of plotly.js
    assert len(text.encode()) < small_size + 2_500_000, len(text.encode())


def test_plan_html_is_a_figure_of_a_plan_with_a_trajectory_only(small, tmp_path: Path) -> None:
    problem, plan = small
    full = PlanOutputs.of_plan(problem, plan)
    assert "plan.html" in write_figures(tmp_path, full)
    assert (tmp_path / "plan.html").read_text(encoding="utf-8").lower().startswith("<!doctype html>")
    none = tmp_path / "none"
    none.mkdir()
    assert "plan.html" not in write_figures(none, dataclasses.replace(full, plan=None, trajectory=None))
    assert not (none / "plan.html").exists()


def test_roughnav_view_opens_or_prints_the_page(
    small, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import webbrowser

    problem, plan = small
    write_figures(tmp_path, PlanOutputs.of_plan(problem, plan))
    page = (tmp_path / "plan.html").resolve()
    opened: list[str] = []
    monkeypatch.setattr(webbrowser, "open", lambda uri: opened.append(uri) or True)
    assert main(["view", str(tmp_path)]) == 0
    assert opened == [page.as_uri()] and page.as_uri() in capsys.readouterr().out
    monkeypatch.setattr(webbrowser, "open", lambda uri: False)  # no browser: the path is printed
    assert main(["view", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == str(page)
    assert main(["view", str(tmp_path / "plan.html"), "--no-browser"]) == 0
    assert capsys.readouterr().out.strip() == str(page)
    # no plan.html: bad input, one line naming the file
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert "nowhere/plan.html" in err and len(err.strip().splitlines()) == 1


def test_roughnav_plan_writes_plan_html_with_the_figures_only(tmp_path: Path, capsys) -> None:
    from test_problem import GOOD, _edit, _write_dem

    _write_dem(tmp_path)
    problem_file = tmp_path / "problem.toml"
    problem_file.write_text(GOOD)
    a, b, bare = tmp_path / "a", tmp_path / "b", tmp_path / "bare"
    assert main(["plan", str(problem_file), "--out", str(a), "--no-timings"]) == 0
    assert "plan.html" in capsys.readouterr().out  # listed with the files written
    assert main(["plan", str(problem_file), "--out", str(b), "--no-timings"]) == 0
    assert (a / "plan.html").read_bytes() == (b / "plan.html").read_bytes()  # same plan, same bytes
    assert main(["plan", str(problem_file), "--out", str(bare), "--no-figures"]) == 0
    assert not (bare / "plan.html").exists()
    # no path: no viewer; plan.json and the failure's figures (the terrain, the wavefront and its closest approach)
    text = GOOD.replace('[[landmarks]]\nname = "mast"\nx_m = 4.0\ny_m = 3.0\nheight_m = 0.8\n', "")
    problem_file.write_text(_edit(text, ("k_m_per_m = 0.05", "k_m_per_m = 0.2")))
    none = tmp_path / "none"
    assert main(["plan", str(problem_file), "--out", str(none)]) == 1
    assert sorted(p.name for p in none.iterdir()) == ["plan.json", "terrain.png", "wavefront.png"]


def test_view_help_has_an_example(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", "--help"]) == 0
    out = capsys.readouterr().out
    assert "example" in out and "roughnav view" in out
