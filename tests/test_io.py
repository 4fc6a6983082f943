"""Outputs: plan.json schema, CSV, GeoJSON, atomic writing, determinism, region outlines."""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from _outputs_fixture import DEFAULT_FILES
from _plan_fixture import fake_plan, flat_hill, small_problem_dict
from roughnav.errors import NoPathError
from roughnav.io import outputs as rio
from roughnav.io.problem import Problem

#: Every field docs/outputs.md documents at the top level of plan.json, and inside its objects.
PLAN_FIELDS = [
    "schema",
    "roughnav_version",
    "problem_file",
    "status",
    "reason",
    "message",
    "problem",
    "terrain",
    "landmarks",
    "path",
    "portions",
    "trajectory",
    "replanning",
    "search",
    "timings",
]
TERRAIN_FIELDS = ["path", "shape", "resolution_m", "origin_m", "extent_m", "crs", "known_fraction", "sha256"]
PATH_FIELDS = [
    "cells",
    "length_m",
    "total_potential_m",
    "goal_uncertainty_m",
    "row",
    "col",
    "x_m",
    "y_m",
    "gamma",
    "potential_m",
    "uncertainty_m",
    "portion",
    "landmarks",
]
PORTION_FIELDS = [
    "index",
    "start",
    "end",
    "landmarks",
    "dead_reckoning",
    "start_uncertainty_m",
    "end_uncertainty_m",
    "trajectory",
]
TRAJECTORY_FIELDS = [
    "configurations",
    "cost_m",
    "distance_travelled_m",
    "x_m",
    "y_m",
    "theta_rad",
    "z_m",
    "roll_rad",
    "pitch_rad",
    "roll_joint_front_rad",
    "roll_joint_rear_rad",
    "pitch_joint_rad",
    "tipover_margin_rad",
    "clearance_m",
    "portion",
    "landmark",
    "pan_rad",
    "tilt_rad",
    "distance_m",
    "uncertainty_m",
    "realized_ok",
    "realized_max_uncertainty_m",
    "realized_goal_uncertainty_m",
    "arcs",
]
ARC_FIELDS = ["control", "curvature_per_m", "length_m", "turn_rad", "cost_m", "hidden_fraction"]
SEARCH_FIELDS = ["mode", "expanded", "labels", "trajectory_expansions", "gap", "lower_bound_m", "certified_ratio"]
TIMING_FIELDS = ["costmap_s", "visibility_s", "propagation_s", "trajectory_s", "total_s"]


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory):
    d = tmp_path_factory.mktemp("plan")
    np.save(d / "dem.npy", flat_hill())
    problem = Problem.from_dict(small_problem_dict("dem.npy"), d)
    return d, problem, fake_plan(problem)


def test_plan_json_schema(planned, tmp_path: Path) -> None:
    _, problem, plan = planned
    names = rio.write_outputs(tmp_path, problem, plan)
    assert names == DEFAULT_FILES
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert list(doc) == PLAN_FIELDS
    assert doc["schema"] == "roughnav.plan/1" and doc["status"] == "planned" and doc["reason"] is None
    assert list(doc["terrain"]) == TERRAIN_FIELDS
    assert list(doc["path"]) == PATH_FIELDS
    assert all(list(p) == PORTION_FIELDS for p in doc["portions"])
    assert list(doc["trajectory"]) == TRAJECTORY_FIELDS
    assert list(doc["trajectory"]["arcs"]) == ARC_FIELDS
    assert list(doc["search"]) == SEARCH_FIELDS
    assert list(doc["timings"]) == TIMING_FIELDS
    assert doc["terrain"]["shape"] == [60, 80]
    n = doc["path"]["cells"]
    assert all(len(doc["path"][k]) == n for k in PATH_FIELDS[4:])
    m = doc["trajectory"]["configurations"]
    assert all(len(doc["trajectory"][k]) == m for k in TRAJECTORY_FIELDS[3:-1] if not k.startswith("realized_"))
    assert all(len(v) == m - 1 for v in doc["trajectory"]["arcs"].values())
    assert doc["path"]["x_m"][0] == pytest.approx(problem.q_start[0])
    assert rio.read_plan(tmp_path)["problem"] == doc["problem"]


def test_failure_document(planned) -> None:
    _, problem, _ = planned
    err = NoPathError("no route", reason="uncertainty", best_goal_uncertainty=1.25, expanded=77)
    doc = json.loads(rio.dumps_json(rio.failure_document(problem, err, elapsed=0.5)))
    assert doc["status"] == "no_path" and doc["reason"] == "uncertainty"
    assert doc["failure"] == {"best_goal_uncertainty_m": 1.25, "expanded": 77, "portion": None}
    assert doc["path"] is None and doc["trajectory"] is None
    inf = NoPathError("never", reason="uncertainty")
    assert json.loads(rio.dumps_json(rio.failure_document(problem, inf)))["failure"]["best_goal_uncertainty_m"] is None


def test_byte_identical_without_timings(planned, tmp_path: Path) -> None:
    d, problem, plan = planned
    again = fake_plan(Problem.from_dict(small_problem_dict("dem.npy"), d))
    a = rio.dumps_json(rio.plan_document(problem, plan, timings=False))
    b = rio.dumps_json(rio.plan_document(problem, again, timings=False))
    assert a == b and "timings" not in json.loads(a)
    assert rio.path_csv(plan.path) == rio.path_csv(again.path)
    assert rio.dumps_json(rio.plan_geojson(problem, plan)) == rio.dumps_json(rio.plan_geojson(problem, again))


def test_json_floats_rounded_and_no_nan() -> None:
    text = rio.dumps_json({"a": 0.1 + 0.2, "b": float("nan"), "c": [float("inf"), -0.0, 1], "d": np.float32(0.5)})
    assert json.loads(text) == {"a": 0.3, "b": None, "c": [None, 0.0, 1], "d": 0.5}
    assert "NaN" not in text and "Infinity" not in text


def test_csv_headers_and_rows(planned) -> None:
    _, _, plan = planned
    rows = list(csv.reader(io.StringIO(rio.path_csv(plan.path))))
    assert tuple(rows[0]) == rio.PATH_CSV_COLUMNS
    assert len(rows) == len(plan.path) + 1
    assert float(rows[-1][rio.PATH_CSV_COLUMNS.index("potential_m")]) == pytest.approx(
        plan.path.total_potential, rel=1e-9
    )
    rows = list(csv.reader(io.StringIO(rio.trajectory_csv(plan.trajectory))))
    assert tuple(rows[0]) == rio.TRAJECTORY_CSV_COLUMNS
    assert len(rows) == len(plan.trajectory) + 1
    assert rows[1][rio.TRAJECTORY_CSV_COLUMNS.index("arc_length_m")] == ""
    assert float(rows[2][rio.TRAJECTORY_CSV_COLUMNS.index("arc_length_m")]) == pytest.approx(
        plan.trajectory.length[0], rel=1e-9
    )


def test_geojson_features(planned, tmp_path: Path) -> None:
    _, problem, plan = planned
    rio.write_outputs(tmp_path, problem, plan)
    doc = json.loads((tmp_path / "plan.geojson").read_text())
    assert doc["type"] == "FeatureCollection" and "crs" not in doc
    kinds = {}
    for f in doc["features"]:
        assert f["type"] == "Feature"
        kinds.setdefault(f["properties"]["kind"], set()).add(f["geometry"]["type"])
    assert kinds == {
        "start": {"Point"},
        "goal": {"Point"},
        "landmark": {"Point"},
        "visibility_region": {"MultiPolygon"},
        "path": {"LineString"},
        "portion": {"LineString"},
        "trajectory": {"LineString"},
    }
    for f in doc["features"]:
        g = f["geometry"]
        if g["type"] == "MultiPolygon":
            for poly in g["coordinates"]:
                for ring in poly:
                    assert len(ring) >= 5 and ring[0] == ring[-1]
        if g["type"] == "LineString":
            assert len(g["coordinates"]) >= 2 and all(len(c) == 2 for c in g["coordinates"])


def test_geojson_says_a_local_frame_and_writes_no_crs(planned) -> None:
    _, problem, plan = planned
    doc = rio.plan_geojson(problem, plan)
    assert "crs" not in doc
    frame = doc["roughnav_frame"]
    assert frame["coordinates"] == "local" and frame["crs"] is None and frame["units"] == "m"
    # local coordinates are the terrain's metres, unchanged
    start = next(f for f in doc["features"] if f["properties"]["kind"] == "start")
    assert start["geometry"]["coordinates"] == [problem.q_start[0], problem.q_start[1]]


def test_atomic_write_leaves_no_partial_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "plan.json"
    rio.atomic_write(target, "old\n")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        rio.atomic_write(target, "new content\n")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_read_plan_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no such file"):
        rio.read_plan(tmp_path)
    (tmp_path / "plan.json").write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        rio.read_plan(tmp_path)
    (tmp_path / "plan.json").write_text('{"schema": "other/2"}')
    with pytest.raises(ValueError, match="roughnav.plan/1"):
        rio.read_plan(tmp_path)


def _ring_area(ring) -> float:
    a = np.asarray(ring, dtype=float)
    return 0.5 * float(np.sum(a[:-1, 0] * a[1:, 1] - a[1:, 0] * a[:-1, 1]))


def test_outlines_of_a_square_with_a_hole() -> None:
    m = np.ones((5, 5), dtype=bool)
    m[2, 2] = False
    polys = rio.region_outlines(m, (10.0, 20.0), 0.5)
    assert len(polys) == 1 and len(polys[0]) == 2
    outer, hole = polys[0]
    assert _ring_area(outer) == pytest.approx(25 * 0.25) and _ring_area(hole) == pytest.approx(-0.25)
    assert np.asarray(outer)[:, 0].min() == pytest.approx(10.0 - 0.25)


def test_outlines_split_diagonal_cells() -> None:
    polys = rio.region_outlines(np.array([[True, False], [False, True]]))
    assert len(polys) == 2 and all(len(p) == 1 and _ring_area(p[0]) == pytest.approx(1.0) for p in polys)


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_outline_areas_count_cells(mask: np.ndarray) -> None:
    from scipy import ndimage

    polys = rio.region_outlines(mask, (0.0, 0.0), 1.0)
    total = sum(_ring_area(r) for p in polys for r in p)
    assert total == pytest.approx(float(mask.sum()))
    assert len(polys) == ndimage.label(mask)[1]
    for p in polys:
        assert _ring_area(p[0]) > 0 and all(_ring_area(r) < 0 for r in p[1:])


def test_every_field_is_documented() -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    names = (
        PLAN_FIELDS
        + TERRAIN_FIELDS
        + PATH_FIELDS
        + PORTION_FIELDS
        + TRAJECTORY_FIELDS
        + SEARCH_FIELDS
        + TIMING_FIELDS
        + ["failure", "best_goal_uncertainty_m", "visible_cells"]
        + list(rio.PATH_CSV_COLUMNS)
        + list(rio.TRAJECTORY_CSV_COLUMNS)
    )
    for name in names:
        assert f"`{name}`" in doc or f"`{name}`," in doc or f", `{name}`" in doc, name
    for name in ARC_FIELDS:
        assert f"`arcs.{name}`" in doc, name
    assert '"roughnav.plan/1"' in doc


def test_interrupted_write_outputs_leaves_the_directory_unchanged(
    planned, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, problem, plan = planned
    (tmp_path / "plan.json").write_text("previous\n")
    real_fsync = os.fsync
    calls = []

    def interrupt(fd):
        calls.append(fd)
        if len(calls) == 3:  # while writing the third file
            raise KeyboardInterrupt
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", interrupt)
    with pytest.raises(KeyboardInterrupt):
        rio.write_outputs(tmp_path, problem, plan)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]
    assert (tmp_path / "plan.json").read_text() == "previous\n"


def test_a_new_output_format_is_one_function_and_one_registration(
    planned, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, problem, plan = planned
    monkeypatch.setattr(rio, "FORMATS", list(rio.FORMATS))

    @rio.register_output("summary.txt")
    def _summary(o: rio.PlanOutputs) -> str:
        return f"{len(o.plan.path)} cells\n"

    with pytest.raises(ValueError, match="already registered"):
        rio.register_output("summary.txt")(_summary)
    names = rio.write_outputs(tmp_path, problem, plan)
    assert names == DEFAULT_FILES[:-1] + ["summary.txt", "plan.json"]
    assert (tmp_path / "summary.txt").read_text() == f"{len(plan.path)} cells\n"
    figures = [f.name for f in rio.FORMATS if f.kind == "figure"]
    assert figures[:2] == ["terrain.png", "costmap.png"] and "trajectory.png" in figures


def test_write_figures_draws_the_registered_figures_atomically(
    planned, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import types

    _, problem, plan = planned
    drawn: list[str] = []

    def plot(name: str):
        def draw(*args, **kwargs) -> None:
            target = next(a for a in args if isinstance(a, Path))
            assert target.parent == tmp_path and target.name.startswith(".") and target.suffix == ".png"
            target.write_bytes(b"png")
            drawn.append(name)

        return draw

    names = ["terrain", "cost_map", "path", "path_uncertainty", "trajectory", "planning_areas"]
    fake = types.SimpleNamespace(**{f"plot_{n}": plot(n) for n in names})
    monkeypatch.setattr(rio, "_plotting", lambda: fake)
    outputs = rio.PlanOutputs(problem, None, plan.costmap, (), plan.path, None)
    written = rio.write_figures(tmp_path, outputs)
    assert written == ["terrain.png", "costmap.png", "path.png", "path_uncertainty.png"]
    assert drawn == ["terrain", "cost_map", "path", "path_uncertainty"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(written)
