"""Problem files: reading, checking, error messages, the resolved dictionary."""

from __future__ import annotations

import dataclasses
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from roughnav.cost.costmap import CostParams
from roughnav.io.problem import MOVED_KEYS, TABLES, PlannerSettings, Problem, ProblemError
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.robot.three_axle.robot import Robot
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import SensorParams

GOOD = """
name = "small"
[terrain]
source = "dem.npy"
resolution_m = 0.1

[[landmarks]]
name = "mast"
x_m = 4.0
y_m = 3.0
height_m = 0.8

[sensor]
d_max_m = 4.0

[cost]
slope_max_deg = 25.0

[uncertainty]
k_m_per_m = 0.05
max_m = 1.0
goal_max_m = 0.6
floor_m = 0.1

[lattice]
spot_turn_angle_deg = 30.0

[robot]
track_m = 0.8

[start]
x_m = 1.5
y_m = 1.5
theta_deg = 0.0

[goal]
x_m = 6.5
y_m = 4.5
theta_deg = 90.0

[planner]
mode = "exact"
"""

#: (name, edit of GOOD (old, new) or a full replacement, the key the one-line error must name)
MISTAKES = [
    ("unknown key", ("slope_max_deg = 25.0", "slope_max = 25.0"), "slope_max"),
    ("angle out of range", ("slope_max_deg = 25.0", "slope_max_deg = 95.0"), "slope_max_deg"),
    ("wrong type", ("d_max_m = 4.0", 'd_max_m = "far"'), "d_max_m"),
    ("negative drift", ("k_m_per_m = 0.05", "k_m_per_m = -0.05"), "k_m_per_m"),
    ("goal_max > max", ("goal_max_m = 0.6", "goal_max_m = 1.5"), "goal_max_m"),
    ("d_min > d_max", ("d_max_m = 4.0", "d_max_m = 4.0\nd_min_m = 5.0"), "d_min_m"),
    ("robot inconsistency", ("track_m = 0.8", "track_m = 0.3"), "track_m"),
    ("start off the map", ("x_m = 1.5", "x_m = 100.0"), "x_m"),
    ("landmark off the map", ("x_m = 4.0", "x_m = -4.0"), "x_m"),
    ("unknown table", ("[lattice]", "[latice]"), "latice"),
    ("unknown mode", ('mode = "exact"', 'mode = "fast"'), "mode"),
    ("missing terrain file", ('source = "dem.npy"', 'source = "missing.npy"'), "source"),
    ("unknown builtin", ('source = "dem.npy"', 'source = "builtin:two_landmark"'), "source"),
    ("missing resolution", ("resolution_m = 0.1\n", ""), "resolution_m"),
    ("zero resolution", ("resolution_m = 0.1", "resolution_m = 0.0"), "resolution_m"),
    ("integer expected", ("spot_turn_angle_deg = 30.0", "heading_bins = 7.5"), "heading_bins"),
    ("bool expected", ("spot_turn_angle_deg = 30.0", 'backward = "yes"'), "backward"),
    ("start equals goal", ("x_m = 6.5\ny_m = 4.5", "x_m = 1.5\ny_m = 1.5"), "x_m"),
    ("z and height", ("height_m = 0.8", "height_m = 0.8\nz_m = 2.0"), "height_m"),
    (
        "duplicate landmark",
        (
            'name = "mast"\nx_m = 4.0\ny_m = 3.0\nheight_m = 0.8',
            'name = "mast"\nx_m = 4.0\ny_m = 3.0\n[[landmarks]]\nname = "mast"\nx_m = 5.0\ny_m = 3.0',
        ),
        "name",
    ),
    ("landmarks not an array", ("[[landmarks]]", "[landmarks]"), "landmarks"),
    ("nan value", ("k_m_per_m = 0.05", "k_m_per_m = nan"), "k_m_per_m"),
    ("inf value", ("track_m = 0.8", "track_m = inf"), "track_m"),
    ("crop outside", ("resolution_m = 0.1", "resolution_m = 0.1\ncrop_m = [50.0, 60.0, 50.0, 60.0]"), "crop_m"),
    ("crop wrong length", ("resolution_m = 0.1", "resolution_m = 0.1\ncrop_m = [0.0, 1.0]"), "crop_m"),
    ("pose missing x", ("[start]\nx_m = 1.5\n", "[start]\n"), "x_m"),
    ("theta in radians key", ("theta_deg = 90.0", "theta = 1.57"), "theta"),
    ("table key under another table", ('source = "dem.npy"', 'source = "dem.npy"\ngoal = 5'), "goal"),
]


def _write_dem(d: Path) -> None:
    h, w = 60, 80
    yy, xx = np.mgrid[0:h, 0:w] * 0.1
    np.save(d / "dem.npy", 0.3 * np.exp(-((xx - 4.0) ** 2 + (yy - 3.0) ** 2) / 0.72))


def _edit(text: str, edit: tuple[str, str]) -> str:
    old, new = edit
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.fixture
def problem_dir(tmp_path: Path) -> Path:
    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    return tmp_path


def test_good_problem_loads(problem_dir: Path) -> None:
    p = Problem.load(problem_dir / "problem.toml")
    assert p.terrain.shape == (60, 80)
    assert p.terrain.resolution == 0.1
    assert math.isclose(p.cost.slope_max, math.radians(25.0), rel_tol=1e-12)
    assert math.isclose(p.q_goal[2], math.pi / 2, rel_tol=1e-12)
    assert math.isclose(p.lattice.spot_turn_angle, math.radians(30.0), rel_tol=1e-12)
    assert p.uncertainty == UncertaintyParams(k=0.05, max=1.0, goal_max=0.6, floor=0.1)
    assert p.sensor == SensorParams(d_max=4.0)
    assert p.robot == Robot()
    assert [lm.name for lm in p.landmarks] == ["mast"]
    assert p.planner == PlannerSettings(mode="exact")
    assert p.terrain_spec.path == str((problem_dir / "dem.npy").resolve())


@pytest.mark.parametrize("name, edit, key", MISTAKES, ids=[m[0] for m in MISTAKES])
def test_mistakes_name_file_table_and_key(problem_dir: Path, name: str, edit: tuple[str, str], key: str) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_edit(GOOD, edit))
    with pytest.raises(ProblemError) as info:
        Problem.load(f)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.key == key
    text = str(err)
    assert str(f) in text and key in text
    assert "\n" not in text


def test_at_least_fifteen_distinct_mistakes() -> None:
    assert len({m[0] for m in MISTAKES}) >= 15


def test_unknown_key_suggests(problem_dir: Path) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_edit(GOOD, ("slope_max_deg = 25.0", "slope_max = 25.0")))
    with pytest.raises(ProblemError, match="did you mean 'slope_max_deg'"):
        Problem.load(f)


MOVED = [
    ("robot", "track_m = 0.8", "sensor_height_m = 1.0", "[sensor] mount_height_m"),
    ("robot", "track_m = 0.8", "sensor_x_m = 0.1", "[sensor] mount_x_m"),
    ("robot", "track_m = 0.8", "sensor_y_m = 0.1", "[sensor] mount_y_m"),
    ("robot", "track_m = 0.8", "sensor_pan_limit_deg = 90.0", "[sensor] pan_limit_deg"),
    ("robot", "track_m = 0.8", "sensor_tilt_min_deg = -30.0", "[sensor] tilt_min_deg"),
    ("robot", "track_m = 0.8", "sensor_tilt_max_deg = 30.0", "[sensor] tilt_max_deg"),
    ("sensor", "d_max_m = 4.0", "mast_height_m = 1.2", "[sensor] mount_height_m"),  # a second mast height
]


@pytest.mark.parametrize(("table", "anchor", "line", "new"), MOVED, ids=[m[2].split(" ")[0] for m in MOVED])
def test_a_moved_sensor_key_names_its_replacement(
    problem_dir: Path, table: str, anchor: str, line: str, new: str
) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_edit(GOOD, (anchor, f"{anchor}\n{line}")))
    with pytest.raises(ProblemError) as info:
        Problem.load(f)
    old = line.split(" ")[0]
    assert info.value.table == table and info.value.key == old
    text = str(info.value)
    assert f"[{table}] {old}" in text and f"moved; use {new}" in text and "\n" not in text
    assert (table, old) in MOVED_KEYS


def test_one_sensor_table_holds_the_mount_and_the_head_limits(problem_dir: Path) -> None:
    f = problem_dir / "problem.toml"
    mount = "d_max_m = 4.0\nmount_x_m = 0.1\nmount_height_m = 0.8\npan_limit_deg = 90.0\ntilt_max_deg = 20.0"
    f.write_text(_edit(GOOD, ("d_max_m = 4.0", mount)))
    p = Problem.load(f)
    assert p.sensor == SensorParams(
        d_max=4.0, mount_x=0.1, mount_height=0.8, pan_limit=math.pi / 2, tilt_max=math.radians(20.0)
    )
    assert {k.name for k in TABLES["sensor"]} >= {"mount_height_m", "pan_limit_deg", "tilt_min_deg", "tilt_max_deg"}
    assert not {k.name for k in TABLES["robot"]} & {"sensor_height_m", "sensor_pan_limit_deg"}


def test_value_and_expectation_in_message(problem_dir: Path) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_edit(GOOD, ("slope_max_deg = 25.0", "slope_max_deg = 95.0")))
    with pytest.raises(ProblemError) as info:
        Problem.load(f)
    assert info.value.table == "cost"
    assert info.value.value == 95.0
    assert "[cost] slope_max_deg = 95.0" in str(info.value)
    assert "expected an angle in (0, 90) degrees" in str(info.value)


def test_toml_syntax_error_and_missing_file(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text("[terrain\nsource = 1\n")
    with pytest.raises(ProblemError, match="TOML syntax error"):
        Problem.load(f)
    with pytest.raises(ProblemError, match="no such file"):
        Problem.load(tmp_path / "nope.toml")
    with pytest.raises(ProblemError, match="missing table \\[terrain\\]"):
        Problem.from_dict({"start": {"x_m": 0.0, "y_m": 0.0}}, tmp_path)


def test_error_pickles() -> None:
    e = ProblemError("bad", file="f.toml", table="cost", key="r_cd_m", value=-1.0, expected="a number > 0 m")
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e) and e2.key == "r_cd_m"


def test_to_dict_round_trip(problem_dir: Path) -> None:
    p = Problem.load(problem_dir / "problem.toml")
    d = p.to_dict()
    assert list(d) == [
        "name",
        "description",
        "terrain",
        "robot",
        "landmarks",
        "sensor",
        "cost",
        "uncertainty",
        "lattice",
        "start",
        "goal",
        "planner",
    ]
    # every parameter, defaults included; start and goal resolved to map coordinates (no lon_deg, lat_deg)
    for table, keys in TABLES.items():
        if table in ("", "landmarks", "terrain"):
            continue
        geographic = {"lon_deg", "lat_deg"} if table in ("start", "goal") else set()
        assert set(d[table]) == {k.name for k in keys} - geographic, table
    q = Problem.from_dict(d, problem_dir)
    assert q.robot == p.robot and q.sensor == p.sensor and q.uncertainty == p.uncertainty
    assert q.landmarks == p.landmarks and q.planner == p.planner
    for a, b in zip(dataclasses.astuple(q.cost), dataclasses.astuple(p.cost)):
        assert math.isclose(a, b, rel_tol=1e-12)
    assert np.allclose(q.q_goal, p.q_goal, rtol=0, atol=1e-12)
    assert np.array_equal(q.terrain.elevation, p.terrain.elevation)


@pytest.mark.parametrize(
    "cls, table",
    [
        (Robot, "robot"),
        (CostParams, "cost"),
        (SensorParams, "sensor"),
        (UncertaintyParams, "uncertainty"),
        (LatticeParams, "lattice"),
        (PlannerSettings, "planner"),
    ],
)
def test_tables_cover_every_field(cls: type, table: str) -> None:
    fields = {f.name for f in dataclasses.fields(cls)}
    mapped = {k.field.split("[")[0] for k in TABLES[table]}
    assert fields == mapped


def test_units_in_key_names() -> None:
    for keys in TABLES.values():
        for k in keys:
            if k.unit == "m":
                assert k.name.endswith("_m"), k.name
            if k.unit == "deg":
                assert k.name.endswith("_deg") and math.isclose(k.scale, math.pi / 180), k.name


def test_crop_resample_origin(problem_dir: Path) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(
        _edit(
            GOOD,
            (
                "resolution_m = 0.1",
                "resolution_m = 0.1\norigin_m = [100.0, 200.0]\n"
                "crop_m = [100.5, 107.5, 200.5, 205.5]\nresample_m = 0.2",
            ),
        )
    )
    text = f.read_text()
    for old, new in (
        ("x_m = 1.5\ny_m = 1.5", "x_m = 101.5\ny_m = 201.5"),
        ("x_m = 6.5\ny_m = 4.5", "x_m = 106.5\ny_m = 204.5"),
        ("x_m = 4.0\ny_m = 3.0", "x_m = 104.0\ny_m = 203.0"),
    ):
        text = text.replace(old, new)
    f.write_text(text)
    p = Problem.load(f)
    assert p.terrain.resolution == 0.2
    assert p.terrain.origin == pytest.approx((100.5, 200.5))
    assert p.terrain.shape == (26, 36)


def test_builtin_terrain_and_example(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[1]
    p = Problem.load(root / "examples" / "two-landmarks" / "problem.toml")
    from roughnav.io.builtin import two_landmarks

    ex = two_landmarks()
    assert np.array_equal(p.terrain.elevation, ex.terrain.elevation)
    for a, b in zip(p.landmarks, ex.landmarks):
        assert a.name == b.name
        assert a.position(p.terrain) == pytest.approx(b.position(ex.terrain), abs=1e-9)
    assert p.sensor == ex.sensor and p.uncertainty == ex.uncertainty
    assert p.q_start == pytest.approx(ex.start) and p.q_goal == pytest.approx(ex.goal)


def test_documented_example_loads_and_every_key_is_documented(tmp_path: Path) -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "problem-format.md").read_text()
    block = doc.split("```toml\n", 1)[1].split("```", 1)[0]
    f = tmp_path / "doc.toml"
    f.write_text(block)
    p = Problem.load(f)
    assert [lm.name for lm in p.landmarks] == ["west peak", "east peak"]
    assert p.robot == Robot(
        roll_joint_limit=math.radians(20.05),
        pitch_joint_limit=math.radians(28.65),
        tilt_limit=math.radians(29.79),
        min_tipover_margin=math.radians(9.74),
    )
    for table, keys in TABLES.items():
        for k in keys:
            assert f"`{k.name}`" in doc, (table, k.name)


def test_key_tables_in_the_docs_are_current() -> None:
    from roughnav.io.problem import keys_markdown

    doc = (Path(__file__).resolve().parents[1] / "docs" / "problem-format.md").read_text()
    # regenerate with: python -m roughnav.io.docgen
    assert keys_markdown() in doc


def test_generated_key_tables_are_committed() -> None:
    from roughnav.io.docgen import main, problem_format

    path = Path(__file__).resolve().parents[1] / "docs" / "problem-format.md"
    doc = path.read_text()
    # regenerate with: python -m roughnav.io.docgen
    assert problem_format(doc) == doc
    assert main([str(path), "--check"]) == 0


def test_documented_example_states_the_real_defaults() -> None:
    """A value of the annotated example equals the default, or its comment says the default (which is real)."""
    import re
    import tomllib

    doc = (Path(__file__).resolve().parents[1] / "docs" / "problem-format.md").read_text()
    block = doc.split("```toml\n", 1)[1].split("```", 1)[0]
    defaults = {
        "robot": Robot(),
        "sensor": SensorParams(),
        "cost": CostParams(),
        "uncertainty": UncertaintyParams(),
        "lattice": LatticeParams(),
        "planner": PlannerSettings(),
    }
    by_key = {t: {k.name: k for k in TABLES[t]} for t in defaults}
    table = ""
    checked = 0
    for line in block.splitlines():
        m = re.match(r"^\[\[?(\w+)\]", line)
        if m:
            table = m.group(1)
            continue
        m = re.match(r"^(\w+) = ([^#]+?)\s*(?:#\s*(.*))?$", line)
        if not m or table not in defaults:
            continue
        key, value, comment = m.group(1), tomllib.loads(f"v = {m.group(2)}")["v"], m.group(3) or ""
        k = by_key[table][key]
        name, _, idx = k.field.partition("[")
        d = getattr(defaults[table], name)
        if idx:
            d = d[int(idx[:-1])]
        if isinstance(d, float):
            d = f"{d / k.scale:.6g}"
            value = f"{float(value):.6g}"
        stated = re.search(r"default ([^;( ]+)", comment)
        if stated:
            assert stated.group(1) == str(d).lower(), (table, key, stated.group(1), d)
        else:
            assert value == d, (table, key, value, d)
        checked += 1
    assert checked >= 30


def test_every_parameter_field_has_unit_doc_and_range() -> None:
    from roughnav.params import info
    from roughnav.robot.three_axle.placement import PlacementParams
    from roughnav.sim.simulate import SimParams

    classes = (Robot, SensorParams, CostParams, UncertaintyParams, LatticeParams, PlannerSettings)
    for cls in classes + (PlacementParams, SimParams):
        for f in dataclasses.fields(cls):
            meta = info(f)
            assert meta is not None and meta.doc, (cls.__name__, f.name)
            for m in meta.parts or (meta,):
                d = f.default if not meta.parts else f.default[meta.parts.index(m)]
                if isinstance(d, (int, float)) and not isinstance(d, bool):
                    assert m.admits(d / m.scale if cls in classes else d), (cls.__name__, f.name, d)
            if cls not in classes:
                assert meta.key == "", (cls.__name__, f.name)


_PERTURBED_TABLES = ("robot", "sensor", "cost", "uncertainty", "lattice", "planner")


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much],
)
@given(data=st.data())
def test_to_dict_from_dict_round_trips_exactly(problem_dir: Path, data: st.DataObject) -> None:
    """Any problem that loads writes a dictionary that reads back to the same problem, to the bit.

    Every float key of the parameter tables is scaled by a random factor (kept only when the result
    loads), and landmarks are given by z_m or by height_m.
    """
    d = Problem.load(problem_dir / "problem.toml").to_dict()
    for table in _PERTURBED_TABLES:
        ranges = {k.name: k.info for k in TABLES[table]}
        for key, v in d[table].items():
            if isinstance(v, float) and math.isfinite(v):
                w = v * data.draw(st.floats(0.5, 2.0), label=f"{table}.{key}")
                r = ranges[key]
                inside = (r.gt is None or w > r.gt) and (r.ge is None or w >= r.ge)
                inside = inside and (r.lt is None or w < r.lt) and (r.le is None or w <= r.le)
                d[table][key] = w if inside else v  # within the key's own range; cross-checks may still refuse
    by_z = data.draw(st.booleans(), label="landmark by z_m")
    lm = d["landmarks"][0]
    if by_z:
        lm["z_m"], lm["height_m"] = data.draw(st.floats(-5.0, 5.0), label="z_m"), None
    else:
        lm["z_m"], lm["height_m"] = None, data.draw(st.floats(0.0, 2.0), label="height_m")
    try:
        p = Problem.from_dict(d, problem_dir)
    except ProblemError:
        assume(False)  # a combination the cross-checks refuse (e.g. goal_max above max)
        raise
    once = p.to_dict()
    q = Problem.from_dict(once, problem_dir)
    assert q.to_dict() == once
    assert q.landmarks == p.landmarks and q.robot == p.robot and q.sensor == p.sensor
    assert q.cost == p.cost and q.uncertainty == p.uncertainty and q.lattice == p.lattice
    assert (q.landmarks[0].z is None) is (not by_z)
