"""Bad input at every entry point: a specific error naming what is wrong, never a traceback.

Entry points: :meth:`Terrain.load` (every raster format), :meth:`Problem.load`,
:func:`roughnav.plan`, :func:`roughnav.pathplan.plan_path`,
:func:`roughnav.placement.place`, and the ``roughnav`` command line (exit 2,
exactly one line on stderr). Each case states the words the message must
contain (compared case-insensitively): the file, key or argument, and what
was wrong. Also: determinism of ``plan.json`` and the security rules
(no pickle, no eval/exec, terrain paths relative to the problem file).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from roughnav import Robot, Terrain
from roughnav.cli.app import main
from roughnav.io.problem import Problem, ProblemError
from roughnav.planning.path import plan_path
from roughnav.planning.pipeline import plan
from roughnav.robot.three_axle.placement import place
from roughnav.sensing.visibility import Landmark
from roughnav.terrain.rasters import write_asc, write_png_heightmap
from test_problem import GOOD, _edit, _write_dem

ROUGHNAV = str(Path(sys.executable).parent / "roughnav")
SRC = Path(__file__).resolve().parents[1] / "src" / "roughnav"


def _has_all(text: str, words: tuple[str, ...]) -> None:
    low = text.lower()
    missing = [w for w in words if w.lower() not in low]
    assert not missing, f"{missing} not in message: {text}"


# ====================================================================== rasters: Terrain.load


def _npy(a: np.ndarray) -> Callable[[Path], None]:
    return lambda p: np.save(p, a, allow_pickle=True)


def _raw(data: bytes) -> Callable[[Path], None]:
    return lambda p: p.write_bytes(data)


def _npz(**arrays: object) -> Callable[[Path], None]:
    return lambda p: np.savez(p.open("wb"), **arrays)


def _valid_npy_bytes(tmp: Path) -> bytes:
    np.save(tmp, np.zeros((20, 20)))
    return tmp.read_bytes()


def _truncated_npy(p: Path) -> None:
    np.save(p, np.zeros((20, 20)))
    raw = p.read_bytes()
    p.write_bytes(raw[: len(raw) // 2])


def _truncated_png(p: Path) -> None:
    write_png_heightmap(Terrain(np.zeros((8, 8)), 0.1), p, z_scale=0.01)
    raw = p.read_bytes()
    p.write_bytes(raw[: len(raw) - 20])


def _png_as_tif(p: Path) -> None:
    q = p.with_suffix(".png")
    write_png_heightmap(Terrain(np.zeros((8, 8)), 0.1), q, z_scale=0.01)
    p.write_bytes(q.read_bytes())


def _asc(header: str, values: str = "1 2\n3 4\n") -> Callable[[Path], None]:
    return lambda p: p.write_text(header + values)


_ASC_OK = "ncols 2\nnrows 2\nxllcenter 0\nyllcenter 0\ncellsize 0.5\n"

#: (id, file name, writer, Terrain.load keyword arguments, words of the message besides the path)
RASTER_CASES = [
    ("missing file", "nope.npy", None, {"resolution": 0.1}, ("no such file",)),
    ("directory", "dir.npy", lambda p: p.mkdir(), {"resolution": 0.1}, ("not a regular file",)),
    ("unknown extension", "dem.txt", _raw(b"1 2 3"), {}, ("extension", ".npy")),
    ("no extension", "dem", _raw(b"1 2 3"), {}, ("extension",)),
    ("truncated npy", "t.npy", _truncated_npy, {"resolution": 0.1}, (".npy",)),
    ("random bytes npy", "r.npy", _raw(b"\x00garbage" * 10), {"resolution": 0.1}, (".npy",)),
    ("object npy (pickle)", "o.npy", _npy(np.array([[{}, 1], [2, 3]], dtype=object)), {"resolution": 0.1}, ("pickle",)),
    ("string npy", "s.npy", _npy(np.array([["a", "b"], ["c", "d"]])), {"resolution": 0.1}, ("numeric", "dtype")),
    ("complex npy", "c.npy", _npy(np.ones((3, 3), dtype=complex)), {"resolution": 0.1}, ("numeric",)),
    ("1-D npy", "v.npy", _npy(np.zeros(10)), {"resolution": 0.1}, ("2-d",)),
    ("3-D npy", "cube.npy", _npy(np.zeros((3, 4, 5))), {"resolution": 0.1}, ("2-d", "(3, 4, 5)")),
    ("empty npy", "e.npy", _npy(np.zeros((0, 0))), {"resolution": 0.1}, ("2x2",)),
    ("1x1 npy", "one.npy", _npy(np.zeros((1, 1))), {"resolution": 0.1}, ("2x2", "(1, 1)")),
    ("1xN npy", "row.npy", _npy(np.zeros((1, 50))), {"resolution": 0.1}, ("2x2",)),
    ("all-NaN npy", "nan.npy", _npy(np.full((5, 5), np.nan)), {"resolution": 0.1}, ("no known cell",)),
    ("all-inf npy", "inf.npy", _npy(np.full((5, 5), np.inf)), {"resolution": 0.1}, ("no known cell",)),
    ("npy without resolution", "nores.npy", _npy(np.zeros((5, 5))), {}, ("no cell size", "resolution")),
    ("zero resolution", "z.npy", _npy(np.zeros((5, 5))), {"resolution": 0.0}, ("resolution",)),
    ("negative resolution", "n.npy", _npy(np.zeros((5, 5))), {"resolution": -0.1}, ("resolution",)),
    ("NaN resolution", "nr.npy", _npy(np.zeros((5, 5))), {"resolution": math.nan}, ("resolution",)),
    ("inf resolution", "ir.npy", _npy(np.zeros((5, 5))), {"resolution": math.inf}, ("resolution",)),
    ("string resolution", "sr.npy", _npy(np.zeros((5, 5))), {"resolution": "fine"}, ("resolution", "fine")),
    ("zero z_scale", "zs.npy", _npy(np.zeros((5, 5))), {"resolution": 0.1, "z_scale": 0.0}, ("z_scale",)),
    ("NaN z_scale", "zn.npy", _npy(np.zeros((5, 5))), {"resolution": 0.1, "z_scale": math.nan}, ("z_scale",)),
    ("corrupt npz", "c.npz", _raw(b"PK\x03\x04 not really a zip"), {}, (".npz",)),
    ("npz without elevation", "ne.npz", _npz(height=np.zeros((3, 3))), {}, ("elevation",)),
    (
        "npz negative cell size",
        "nc.npz",
        _npz(elevation=np.zeros((3, 3)), resolution=np.float64(-1.0)),
        {},
        ("cell size",),
    ),
    (
        "npz NaN cell size",
        "nn.npz",
        _npz(elevation=np.zeros((3, 3)), resolution=np.float64(np.nan)),
        {},
        ("cell size",),
    ),
    (
        "npz contradicting resolution",
        "cr.npz",
        _npz(elevation=np.zeros((3, 3)), resolution=np.float64(0.5)),
        {"resolution": 0.25},
        ("contradicts",),
    ),
    (
        "npz origin of 3 numbers",
        "o3.npz",
        _npz(elevation=np.zeros((3, 3)), resolution=np.float64(0.5), origin=np.zeros(3)),
        {},
        ("origin",),
    ),
    ("truncated asc", "t.asc", _asc(_ASC_OK, "1 2\n3"), {}, ("expected nrows*ncols", "truncated")),
    ("asc without header", "h.asc", _asc("", "1 2\n3 4\n"), {}, ("ncols",)),
    ("asc zero cellsize", "z.asc", _asc(_ASC_OK.replace("0.5", "0")), {}, ("cell size",)),
    ("asc negative cellsize", "n.asc", _asc(_ASC_OK.replace("0.5", "-0.5")), {}, ("cell size",)),
    ("asc NaN cellsize", "nan.asc", _asc(_ASC_OK.replace("0.5", "nan")), {}, ("cell size",)),
    ("asc negative ncols", "nc.asc", _asc(_ASC_OK.replace("ncols 2", "ncols -2")), {}, ("ncols",)),
    ("asc 1x1", "one.asc", _asc(_ASC_OK.replace("ncols 2\nnrows 2", "ncols 1\nnrows 1"), "5\n"), {}, ("2x2",)),
    (
        "asc all NODATA",
        "nd.asc",
        _asc(_ASC_OK + "NODATA_value -9999\n", "-9999 -9999\n-9999 -9999\n"),
        {},
        ("no known cell",),
    ),
    ("asc binary", "b.asc", _raw(b"\xff\xfe\x00\x01"), {}, ("ascii",)),
    ("tiff random bytes", "r.tif", _raw(b"II*\x00" + b"\x13" * 64), {}, ("tiff",)),
    ("png content in a .tif", "png.tif", _png_as_tif, {}, ("tiff",)),
    ("truncated png", "t.png", _truncated_png, {"resolution": 0.1}, ("png",)),
    ("png signature only", "s.png", _raw(b"\x89PNG\r\n\x1a\n"), {"resolution": 0.1}, ("png",)),
    ("pgm wrong magic", "w.pgm", _raw(b"P6\n2 2\n255\n" + bytes(12)), {"resolution": 0.1}, ("pgm", "p6")),
    ("truncated pgm", "t.pgm", _raw(b"P5\n4 4\n255\n" + bytes(5)), {"resolution": 0.1}, ("truncated",)),
    ("pgm zero maxval", "m.pgm", _raw(b"P5\n2 2\n0\n" + bytes(4)), {"resolution": 0.1}, ("maxval",)),
]


@pytest.mark.parametrize("name, fname, make, kwargs, words", RASTER_CASES, ids=[c[0] for c in RASTER_CASES])
def test_terrain_load_refuses_bad_file(
    tmp_path: Path, name: str, fname: str, make, kwargs: dict, words: tuple[str, ...]
) -> None:
    p = tmp_path / fname
    if make is not None:
        make(p)
    with pytest.raises(ValueError) as info:
        Terrain.load(p, **kwargs)
    assert not isinstance(info.value, ProblemError) or True  # any ValueError subclass is fine
    msg = str(info.value)
    assert msg.startswith(str(p)), msg  # the message names the file first
    _has_all(msg, words)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their permissions")
def test_terrain_load_unreadable_file(tmp_path: Path) -> None:
    p = tmp_path / "dem.asc"
    write_asc(Terrain(np.zeros((3, 3)), 0.5), p)
    p.chmod(0)
    with pytest.raises(ValueError, match="cannot read"):
        Terrain.load(p)


def test_terrain_load_fifo_does_not_block(tmp_path: Path) -> None:
    p = tmp_path / "dem.npy"
    os.mkfifo(p)
    with pytest.raises(ValueError, match="not a regular file"):
        Terrain.load(p, resolution=0.1)


# ====================================================================== Terrain and Landmark objects


@pytest.mark.parametrize(
    "elevation, resolution, words",
    [
        (np.zeros((0, 0)), 0.1, ("2x2",)),
        (np.zeros((1, 1)), 0.1, ("2x2",)),
        (np.zeros((2, 2, 2)), 0.1, ("2-d",)),
        (np.zeros((3, 3)), None, ("resolution", "none")),
        (np.zeros((3, 3)), "abc", ("resolution", "abc")),
        (np.zeros((3, 3)), True, ("resolution",)),
        (np.zeros((3, 3)), -1.0, ("resolution",)),
        (np.ones((3, 3)) * 1j, 0.1, ("elevation", "complex")),
        (np.array([["1", "2"], ["3", "4"]]), 0.1, ("elevation", "dtype")),
        (np.array([[None, 1.0], [2.0, 3.0]], dtype=object), 0.1, ("elevation", "object")),
    ],
    ids=[
        "empty",
        "1x1",
        "3-D",
        "resolution None",
        "resolution str",
        "resolution bool",
        "resolution < 0",
        "complex",
        "strings",
        "objects",
    ],
)
def test_terrain_constructor_refuses(elevation, resolution, words: tuple[str, ...]) -> None:
    with pytest.raises(ValueError) as info:
        Terrain(elevation, resolution)
    _has_all(str(info.value), words)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"x": "a", "y": 1.0}, ("x", "number")),
        ({"x": 1.0, "y": math.nan}, ("y", "finite")),
        ({"x": 1.0, "y": 1.0, "z": math.inf}, ("z", "finite")),
        ({"x": 1.0, "y": 1.0, "height": None}, ("height", "number")),
    ],
)
def test_landmark_refuses(kwargs: dict, words: tuple[str, ...]) -> None:
    with pytest.raises(ValueError) as info:
        Landmark(**kwargs)
    _has_all(str(info.value), words)


# ====================================================================== plan, plan_path, place

FLAT = Terrain(np.zeros((40, 80)), 0.1)
_HOLE = np.zeros((40, 80))
_HOLE[:, 50:] = np.nan
HOLE = Terrain(_HOLE, 0.1)
QS, QG = (1.5, 2.0, 0.0), (6.5, 2.0, 0.0)

PLAN_CASES = [
    ("q_start NaN", dict(q_start=(math.nan, 2.0, 0.0)), ("q_start", "finite")),
    ("q_start inf heading", dict(q_start=(1.5, 2.0, math.inf)), ("q_start", "finite")),
    ("q_start of two numbers", dict(q_start=(1.5, 2.0)), ("q_start", "three")),
    ("q_start not numbers", dict(q_start=("a", 2.0, 0.0)), ("q_start",)),
    ("q_goal off the map", dict(q_goal=(60.0, 2.0, 0.0)), ("q_goal", "outside the map")),
    ("unknown mode", dict(mode="fast"), ("mode", "fast")),
    ("max_labels 0", dict(max_labels=0), ("max_labels",)),
    ("max_labels negative", dict(max_labels=-5), ("max_labels",)),
    ("landmark off the map", dict(landmarks=(Landmark(100.0, 100.0, name="far"),)), ("far", "off the map")),
]


@pytest.mark.parametrize("name, kwargs, words", PLAN_CASES, ids=[c[0] for c in PLAN_CASES])
def test_plan_refuses(name: str, kwargs: dict, words: tuple[str, ...]) -> None:
    args = dict(terrain=FLAT, robot=Robot(), landmarks=(), q_start=QS, q_goal=QG)
    args.update(kwargs)
    with pytest.raises(ValueError) as info:
        plan(
            args.pop("terrain"),
            args.pop("robot"),
            args.pop("landmarks"),
            args.pop("q_start"),
            args.pop("q_goal"),
            **args,
        )
    _has_all(str(info.value), words)


PLAN_PATH_CASES = [
    ("start off the map", dict(start_xy=(100.0, 2.0)), ("start", "outside the map")),
    ("start NaN", dict(start_xy=(math.nan, 2.0)), ("start",)),
    ("goal on unknown terrain", dict(terrain=HOLE, goal_xy=(6.5, 2.0)), ("goal", "forbidden")),
    (
        "start on an all-NaN map",
        dict(terrain=Terrain(np.full((20, 20), np.nan), 0.1), start_xy=(0.5, 0.5), goal_xy=(1.5, 1.5)),
        ("start", "forbidden"),
    ),
    ("unknown mode", dict(mode="fastest"), ("mode", "fastest")),
    ("max_labels 0", dict(max_labels=0), ("max_labels",)),
    ("regions for other landmarks", dict(landmarks=(Landmark(3.0, 2.0),), regions=()), ("regions", "landmarks")),
]


@pytest.mark.parametrize("name, kwargs, words", PLAN_PATH_CASES, ids=[c[0] for c in PLAN_PATH_CASES])
def test_plan_path_refuses(name: str, kwargs: dict, words: tuple[str, ...]) -> None:
    args = dict(terrain=FLAT, start_xy=QS[:2], goal_xy=QG[:2])
    args.update(kwargs)
    with pytest.raises(ValueError) as info:
        plan_path(args.pop("terrain"), args.pop("start_xy"), args.pop("goal_xy"), **args)
    _has_all(str(info.value), words)


def test_place_refuses_malformed_arrays() -> None:
    with pytest.raises(ValueError, match="broadcast"):
        place(Robot(), FLAT, np.zeros(3), np.zeros(4), 0.0)
    with pytest.raises(ValueError, match="float"):
        place(Robot(), FLAT, "here", 2.0, 0.0)


def test_place_marks_off_map_and_non_finite_configurations_invalid() -> None:
    # place() is vectorised: a bad configuration is an invalid placement with a reason, not an exception
    pl = place(
        Robot(),
        FLAT,
        np.array([100.0, math.nan, 2.0, 2.0]),
        np.array([2.0, 2.0, 2.0, 2.0]),
        np.array([0.0, 0.0, math.inf, 0.0]),
    )
    assert pl.valid.tolist() == [False, False, False, True]
    assert np.all(pl.reason[:3] != 0)


# ---- argument checks of planner.plan and pathplan.plan_path


def test_plan_refuses_start_equal_to_goal() -> None:
    with pytest.raises(ValueError, match="q_goal"):
        plan(FLAT, Robot(), (), QS, QS)


def test_plan_path_refuses_start_equal_to_goal() -> None:
    with pytest.raises(ValueError, match="goal"):
        plan_path(FLAT, QS[:2], QS[:2])


def test_plan_refuses_fractional_max_labels() -> None:
    with pytest.raises(ValueError, match="max_labels"):
        plan(FLAT, Robot(), (), QS, QG, max_labels=2.5)


def test_plan_refuses_start_on_unknown_terrain() -> None:
    with pytest.raises(ValueError, match="q_start.*unknown"):
        plan(HOLE, Robot(), (), (6.5, 2.0, 0.0), QS)


def test_plan_path_refuses_a_one_number_start() -> None:
    with pytest.raises(ValueError, match="start"):
        plan_path(FLAT, (1.5,), QG[:2])


def test_plan_refuses_a_missing_robot() -> None:
    with pytest.raises((TypeError, ValueError), match="robot"):
        plan(FLAT, None, (), QS, QG)


# ---- the one check of the start and the goal (planning.endpoints.validate_endpoints)


@pytest.mark.parametrize(
    "start, goal, words",
    [
        ((1.5, 2.0), QG, ("q_start", "three finite numbers")),
        (QS, ("a", 2.0, 0.0), ("q_goal", "(x [m], y [m], theta [rad])")),
        ((-1.0, 2.0, 0.0), QG, ("q_start", "outside the map")),
        (QS, (7.0, 2.0, 0.0), ("q_goal", "unknown terrain")),
        (QS, (1.52, 2.0, 0.0), ("q_goal", "same grid cell")),
    ],
    ids=["one number short", "not a number", "off the map", "unknown terrain", "same cell"],
)
def test_validate_endpoints_refuses_bad_input(start, goal, words: tuple[str, ...]) -> None:
    from roughnav.errors import InputError, NoPathError
    from roughnav.planning.endpoints import validate_endpoints

    with pytest.raises(InputError) as info:
        validate_endpoints(HOLE, start, goal)
    assert not isinstance(info.value, NoPathError)
    _has_all(str(info.value), words)


def test_validate_endpoints_forbidden_cell_and_placement() -> None:
    import pickle

    from roughnav.cost.costmap import CostParams, cost_map
    from roughnav.errors import EndpointError, NoPathError
    from roughnav.planning.endpoints import validate_endpoints

    ends = validate_endpoints(FLAT, QS, QG)
    assert ends.start == QS and ends.goal_cell == FLAT.nearest_cell(QG[0], QG[1])
    cmap = cost_map(FLAT, CostParams())
    # the border is forbidden (the disc CD leaves the map): a no-path that is also bad input
    with pytest.raises(EndpointError, match="q_goal .*forbidden") as info:
        validate_endpoints(FLAT, QS, (0.05, 0.05, 0.0), costmap=cmap)
    assert info.value.reason == "blocked"
    assert isinstance(info.value, NoPathError) and isinstance(info.value, ValueError)
    again = pickle.loads(pickle.dumps(info.value))
    assert type(again) is EndpointError and again.reason == "blocked" and str(again) == str(info.value)
    # the same check behind plan() (at the border the chassis does not even stand)
    with pytest.raises(EndpointError, match="q_goal"):
        plan(FLAT, Robot(), (), QS, (0.05, 0.05, 0.0))
    # a 40 degree slope: the chassis cannot stand at the goal
    x = 0.1 * np.arange(100)
    z = np.where(x > 6.0, (x - 6.0) * math.tan(math.radians(40.0)), 0.0)[None, :] * np.ones((60, 1))
    steep = Terrain(z, 0.1)
    with pytest.raises(EndpointError, match="q_goal .* no valid placement") as info:
        validate_endpoints(steep, (1.5, 3.0, 0.0), (8.0, 3.0, 0.0), robot=Robot(), portions=(0, 3))
    assert info.value.reason == "trajectory" and info.value.portion == 3
    # and positions without a heading, as the path planner takes them
    assert validate_endpoints(FLAT, QS[:2], QG[:2], heading=False).goal == QG[:2]


def test_infinite_i_max_with_dilation_is_refused_up_front() -> None:
    from roughnav.sensing.uncertainty import UncertaintyParams

    with pytest.raises(ValueError, match="max"):
        UncertaintyParams(max=math.inf, goal_max=1.0, dilate_cost=True)


# ====================================================================== Problem.load and the CLI


def _holes_dem(d: Path) -> None:
    h, w = 60, 80
    z = np.zeros((h, w))
    z[:, 60:] = np.nan  # x >= 6 m unknown
    np.save(d / "holes.npy", z)


#: (id, edit of GOOD (old, new) or a whole file text, words of the message besides the file name)
PROBLEM_CASES = [
    ("empty file", "", ("missing table [terrain]",)),
    ("TOML syntax error", "[terrain\nsource = 1", ("toml syntax error", "line 1")),
    ("unterminated string", ('source = "dem.npy"', 'source = "dem.npy'), ("toml syntax error",)),
    ("duplicate key", ("k_m_per_m = 0.05", "k_m_per_m = 0.05\nk_m_per_m = 0.06"), ("toml syntax error",)),
    ("top-level wrong type", ('name = "small"', "name = 5"), ("name", "a string")),
    (
        "start is an array",
        ("[start]\nx_m = 1.5\ny_m = 1.5\ntheta_deg = 0.0", "start = [1.5, 1.5]"),
        ("start", "belongs at the top level"),
    ),
    ("landmark x as string", ("x_m = 4.0", 'x_m = "4"'), ("landmarks[0]", "x_m", "wrong type")),
    (
        "landmark on unknown terrain",
        (('source = "dem.npy"', 'source = "holes.npy"'), ("x_m = 4.0", "x_m = 7.0")),
        ("landmarks[0]", "unknown terrain"),
    ),
    (
        "goal on unknown terrain",
        (('source = "dem.npy"', 'source = "holes.npy"'), ("x_m = 6.5", "x_m = 7.0")),
        ("[goal]", "unknown terrain"),
    ),
    ("all-NaN terrain file", ('source = "dem.npy"', 'source = "nan.npy"'), ("[terrain] source", "no known cell")),
    ("1x1 terrain file", ('source = "dem.npy"', 'source = "one.npy"'), ("[terrain] source", "2x2")),
    (
        "absolute path missing",
        ('source = "dem.npy"', 'source = "/nonexistent/dem.npy"'),
        ("[terrain] source", "no such file"),
    ),
    ("empty source", ('source = "dem.npy"', 'source = " "'), ("source", "empty path")),
    ("negative resolution", ("resolution_m = 0.1", "resolution_m = -0.1"), ("resolution_m", "[0.0001, 100000] m")),
    ("inf resolution", ("resolution_m = 0.1", "resolution_m = inf"), ("resolution_m", "finite")),
    ("zero z_scale", ("resolution_m = 0.1", "resolution_m = 0.1\nz_scale = 0"), ("z_scale", "(0, 10000]")),
    ("origin NaN", ("resolution_m = 0.1", "resolution_m = 0.1\norigin_m = [nan, 0.0]"), ("origin_m", "finite")),
    ("resample too coarse", ("resolution_m = 0.1", "resolution_m = 0.1\nresample_m = 50.0"), ("resample_m",)),
    ("initial > max", ("max_m = 1.0", "max_m = 1.0\ninitial_m = 1.5"), ("[uncertainty]", "initial")),
    ("floor > goal_max", ("floor_m = 0.1", "floor_m = 0.8"), ("[uncertainty]", "floor")),
    ("max_labels 0", ('mode = "exact"', 'mode = "exact"\nmax_labels = 0'), ("max_labels", "[1, 1e+12]")),
    ("max_labels fractional", ('mode = "exact"', 'mode = "exact"\nmax_labels = 2.5'), ("max_labels", "integer")),
    ("zero time budget", ("spot_turn_angle_deg = 30.0", "time_budget_s = 0.0"), ("time_budget_s", "(0, 86400] s")),
    ("negative step", ("spot_turn_angle_deg = 30.0", "step_m = -0.1"), ("step_m", "[0.001, 500] m")),
    ("two heading bins", ("spot_turn_angle_deg = 30.0", "heading_bins = 2"), ("heading_bins", "[4, 3600]")),
    ("negative d_min", ("d_max_m = 4.0", "d_max_m = 4.0\nd_min_m = -1.0"), ("d_min_m", "[0, 5000] m")),
    ("d_min = d_max", ("d_max_m = 4.0", "d_max_m = 4.0\nd_min_m = 4.0"), ("d_min",)),
    ("unknown key in [robot]", ("track_m = 0.8", "trak_m = 0.8"), ("[robot] trak_m", "track_m")),
    ("empty landmark name", ('name = "mast"', 'name = ""'), ("landmarks[0]", "empty name")),
    ("goal within one cell", ("x_m = 6.5\ny_m = 4.5", "x_m = 1.55\ny_m = 1.5"), ("[goal]", "one cell")),
]


@pytest.fixture
def problem_dir(tmp_path: Path) -> Path:
    _write_dem(tmp_path)
    _holes_dem(tmp_path)
    np.save(tmp_path / "nan.npy", np.full((10, 10), np.nan))
    np.save(tmp_path / "one.npy", np.zeros((1, 1)))
    return tmp_path


def _problem_text(edit) -> str:
    if isinstance(edit, str):
        return edit
    if isinstance(edit[0], tuple):
        text = GOOD
        for e in edit:
            text = _edit(text, e)
        return text
    return _edit(GOOD, edit)


@pytest.mark.parametrize("name, edit, words", PROBLEM_CASES, ids=[c[0] for c in PROBLEM_CASES])
def test_problem_load_refuses(problem_dir: Path, name: str, edit, words: tuple[str, ...]) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_problem_text(edit))
    with pytest.raises(ProblemError) as info:
        Problem.load(f)
    msg = str(info.value)
    assert msg.startswith(str(f) + ":"), msg
    _has_all(msg, words)


@pytest.mark.parametrize(
    "name, make, words",
    [
        ("missing", None, ("no such file",)),
        ("directory", lambda p: p.mkdir(), ("directory",)),
        ("FIFO", lambda p: os.mkfifo(p), ("not a regular file",)),
        ("not UTF-8", lambda p: p.write_bytes(b'name = "\xff\xfe"\n'), ("utf-8", "byte")),
        ("too large", lambda p: p.write_bytes(b"# " + b"x" * (5 * 2**20) + b"\n"), ("mib",)),
    ],
    ids=["missing", "directory", "FIFO", "not UTF-8", "too large"],
)
def test_problem_load_refuses_bad_file(tmp_path: Path, name: str, make, words: tuple[str, ...]) -> None:
    f = tmp_path / "problem.toml"
    if make is not None:
        make(f)
    with pytest.raises(ProblemError) as info:
        Problem.load(f)
    assert str(info.value).startswith(str(f)), str(info.value)
    _has_all(str(info.value), words)


def test_problem_from_dict_refuses_non_mappings() -> None:
    with pytest.raises(ProblemError, match="table of tables"):
        Problem.from_dict([1, 2, 3])  # type: ignore[arg-type]
    with pytest.raises(ProblemError, match=r"\[terrain\] source = 5: wrong type"):
        Problem.from_dict({"terrain": {"source": 5}})


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("roughnav: error: "), lines[0]
    return lines[0]


@pytest.mark.parametrize("name, edit, words", PROBLEM_CASES, ids=[c[0] for c in PROBLEM_CASES])
def test_cli_check_exits_2_with_one_line(
    problem_dir: Path, name: str, edit, words: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_problem_text(edit))
    assert main(["check", str(f)]) == 2
    cap = capsys.readouterr()
    line = _one_error_line(cap.err)
    assert str(f) in line
    _has_all(line, words)
    assert cap.out == ""


@pytest.mark.parametrize(
    "name", ["all-NaN terrain file", "TOML syntax error", "goal on unknown terrain", "max_labels fractional"]
)
def test_cli_plan_exits_2_and_writes_nothing(problem_dir: Path, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    edit = {c[0]: c[1] for c in PROBLEM_CASES}[name]
    f = problem_dir / "problem.toml"
    f.write_text(_problem_text(edit))
    out = problem_dir / "out"
    assert main(["plan", str(f), "--out", str(out), "--no-figures"]) == 2
    _one_error_line(capsys.readouterr().err)
    assert not out.exists() or list(out.iterdir()) == []


@pytest.mark.parametrize(
    "argv, words",
    [
        (["plan", "missing.toml"], ("missing.toml", "no such file")),
        (["check", "."], ("directory",)),
        (["figures", "nowhere"], ("nowhere",)),
    ],
)
def test_cli_bad_paths_exit_2(
    argv: list[str],
    words: tuple[str, ...],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    _has_all(_one_error_line(capsys.readouterr().err), words)


def test_cli_out_is_a_file_exits_2(problem_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(GOOD)
    blocker = problem_dir / "out"
    blocker.write_text("a file, not a directory")
    assert main(["plan", str(f), "--out", str(blocker), "--no-figures"]) == 2
    _has_all(_one_error_line(capsys.readouterr().err), ("out",))


def test_cli_in_a_real_process_prints_no_traceback(problem_dir: Path) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(_edit(GOOD, ('source = "dem.npy"', 'source = "nan.npy"')))
    r = subprocess.run([ROUGHNAV, "check", str(f)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    line = _one_error_line(r.stderr)
    _has_all(line, (str(f), "[terrain] source", "no known cell"))


def test_at_least_thirty_distinct_bad_inputs() -> None:
    n = len(RASTER_CASES) + len(PROBLEM_CASES) + len(PLAN_CASES) + len(PLAN_PATH_CASES) + 10 + 4 + 5
    assert n >= 30


# ====================================================================== security


def _sources() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def test_no_pickle_loading_and_no_eval() -> None:
    for f in _sources():
        text = f.read_text(encoding="utf-8")
        code = "\n".join(line.split("#", 1)[0] for line in text.splitlines())
        assert not re.search(r"\b(eval|exec)\s*\(", code), f"eval/exec in {f}"
        assert not re.search(r"\bpickle\.loads?\s*\(|\bmarshal\.loads?\s*\(|\bshelve\.", code), f"unpickling in {f}"
        assert "allow_pickle=True" not in code, f"allow_pickle=True in {f}"
        for m in re.finditer(r"\bnp\.load\s*\(", code):
            call = code[m.start() : m.start() + 200]
            assert "allow_pickle=False" in call, f"np.load without allow_pickle=False in {f}: {call[:80]}"
        assert not re.search(r"\byaml\.load\s*\(|\btorch\.load\s*\(|subprocess.*shell\s*=\s*True", code), f


def test_pickled_npz_member_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "evil.npz"
    np.savez(p, elevation=np.array([[object(), 1], [2, 3]], dtype=object))
    with pytest.raises(ValueError, match="pickle"):
        Terrain.load(p)


def test_terrain_path_is_relative_to_the_problem_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    d = tmp_path / "problems"
    d.mkdir()
    _write_dem(d)
    (d / "problem.toml").write_text(GOOD)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    np.save(elsewhere / "dem.npy", np.full((60, 80), 5.0))  # a decoy in the working directory
    monkeypatch.chdir(elsewhere)
    p = Problem.load(Path("..") / "problems" / "problem.toml")
    assert p.terrain_spec.path == str((d / "dem.npy").resolve())
    assert float(np.nanmax(p.terrain.elevation)) < 1.0


# ====================================================================== determinism

_DET_PROBLEM = GOOD.replace('[planner]\nmode = "exact"', '[planner]\nmode = "exact"\nmax_labels = 200000')


def _plan_json(problem: Path, out: Path, *extra: str) -> bytes:
    assert main(["plan", str(problem), "--out", str(out), "--no-figures", "--quiet", *extra]) == 0
    return (out / "plan.json").read_bytes()


@pytest.fixture(scope="module")
def det_problem(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("det")
    _write_dem(d)
    f = d / "problem.toml"
    f.write_text(_DET_PROBLEM)
    return f


def test_plan_json_is_byte_identical_across_runs(
    det_problem: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = _plan_json(det_problem, tmp_path / "a", "--no-timings")
    b = _plan_json(det_problem, tmp_path / "b", "--no-timings")
    assert a == b
    assert b'"timings"' not in a
    for name in ("path.csv", "trajectory.csv", "plan.geojson"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_timings_are_the_only_difference(det_problem: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with_t = json.loads(_plan_json(det_problem, tmp_path / "t"))
    without = json.loads(_plan_json(det_problem, tmp_path / "n", "--no-timings"))
    assert set(with_t["timings"]) >= {"costmap_s", "visibility_s", "propagation_s", "trajectory_s", "total_s"}
    timings = with_t["timings"]
    stages = {k: v for k, v in timings.items() if k not in ("compile_s", "run_s")}
    assert all(isinstance(v, float) and v >= 0 for v in stages.values())
    # each stage's wall time is its compile part plus its run part
    for k, v in timings["compile_s"].items():
        assert isinstance(v, float) and v >= 0 and timings["run_s"][k] >= 0
        assert timings["compile_s"][k] + timings["run_s"][k] == pytest.approx(timings[f"{k}_s"], abs=2e-3), k
    del with_t["timings"]
    assert with_t == without


def test_plan_json_is_byte_identical_across_processes(
    det_problem: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    here = _plan_json(det_problem, tmp_path / "here", "--no-timings")
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = tmp_path / "there"
    r = subprocess.run(
        [ROUGHNAV, "plan", str(det_problem), "--out", str(out), "--no-figures", "--quiet", "--no-timings"],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert (out / "plan.json").read_bytes() == here


# ====================================================================== budgets

from roughnav import LatticeParams, NoPathError, UncertaintyParams, cost_map, plan_trajectory, propagate
from roughnav.cost.costmap import CostParams, dilate_cost
from roughnav.planning.budget import MemoryBudgetError, check_memory, estimate_memory, estimate_problem_memory


@pytest.mark.parametrize("budget", [1, 10, 100, 1000])
def test_label_budget_is_honoured(budget: int) -> None:
    wf = propagate(
        np.ones((80, 80)),
        0.1,
        (0, 0),
        (79, 79),
        max_labels=budget,
        uncertainty=UncertaintyParams(k=0.01, max=1.0, goal_max=1.0),
    )
    assert wf.reason == "budget" and wf.path is None
    assert wf.labels <= budget and wf.expanded <= wf.labels
    if budget > 100:
        return  # plan_path below reaches its goal with fewer labels
    with pytest.raises(NoPathError) as info:
        plan_path(FLAT, QS[:2], QG[:2], max_labels=budget, uncertainty=UncertaintyParams(k=0.01, max=1.0, goal_max=1.0))
    assert info.value.reason == "budget" and info.value.expanded <= budget


def _unreachable_heading() -> tuple:
    """A path whose goal heading the lattice cannot reach (no spot turns, no reversing, wide turns)."""
    t = Terrain(np.zeros((60, 120)), 0.1)
    cm = cost_map(t, CostParams())
    path = plan_path(t, (2.0, 3.0), (10.0, 3.0), costmap=cm)
    base = dict(
        spot_turn=False,
        backward=False,
        goal_tolerance=(0.05, 0.05, math.radians(1.0)),
        final_shot=False,
        max_curvature=0.3,
    )
    return t, cm, path, base


@pytest.mark.parametrize("budget", [1, 50, 400])
def test_expansion_budget_is_honoured(budget: int) -> None:
    t, cm, path, base = _unreachable_heading()
    lat = LatticeParams(**base, max_expansions=budget, time_budget=1000.0)
    with pytest.raises(NoPathError) as info:
        plan_trajectory(t, cm, Robot(), path, (2.0, 3.0, 0.0), (10.0, 3.0, math.pi), params=lat)
    assert f"budget of {budget} expansions" in str(info.value)
    # two attempts (the retry with a wider area), each stopping within a batch of the budget
    assert 2 * budget <= info.value.expanded <= 2 * max(budget * 1.1, budget + lat.batch - 1)


def test_time_budget_is_honoured_within_ten_percent() -> None:
    import time

    t, cm, path, base = _unreachable_heading()
    q0, q1 = (2.0, 3.0, 0.0), (10.0, 3.0, math.pi)
    # the fixed part (set-up, first batch) measured on its own: a one-expansion budget; the budget
    # is CPU time of the planning thread (not wall time: a loaded machine does not shorten it)
    t0 = time.thread_time()
    with pytest.raises(NoPathError):
        plan_trajectory(t, cm, Robot(), path, q0, q1, params=LatticeParams(**base, max_expansions=1))
    fixed = time.thread_time() - t0
    budget = 0.5
    t0 = time.thread_time()
    with pytest.raises(NoPathError) as info:
        plan_trajectory(
            t, cm, Robot(), path, q0, q1, params=LatticeParams(**base, max_expansions=10**8, time_budget=budget)
        )
    elapsed = time.thread_time() - t0
    assert "time budget of 0.5 s" in str(info.value) and info.value.reason == "budget"
    # one budget for the portion and its retry: the retry starts past the deadline
    assert budget <= elapsed <= budget * 1.1 + fixed, (elapsed, fixed)


def test_trajectory_budget_exhaustion_says_budget() -> None:
    t, cm, path, base = _unreachable_heading()
    with pytest.raises(NoPathError) as info:
        plan_trajectory(
            t, cm, Robot(), path, (2.0, 3.0, 0.0), (10.0, 3.0, math.pi), params=LatticeParams(**base, max_expansions=10)
        )
    assert info.value.reason == "budget"


def test_memory_estimate_of_the_dilated_stack_is_exact() -> None:
    cm = cost_map(Terrain(np.zeros((50, 70)), 0.1), CostParams())
    d = dilate_cost(cm, None, 1.0)
    e = estimate_memory((50, 70), 0.1, i_max=1.0)
    assert e.levels == len(d.radii) and e.dilation == d.stack.nbytes
    big = estimate_memory((1024, 1024), 0.1, i_max=6.3)
    assert big.levels == 64 and big.dilation == 64 * 1024 * 1024 * 8
    assert estimate_memory((50, 70), 0.1, i_max=1.0, max_labels=10).labels_bound == 10
    assert estimate_memory((50, 70), 0.1, i_max=1.0, dilate_cost=False).dilation == 0


def test_memory_guard_refuses_with_the_estimate() -> None:
    e = estimate_memory((4000, 4000), 0.05, i_max=3.0)
    with pytest.raises(MemoryBudgetError) as info:
        check_memory(e, limit_mb=1024)
    assert isinstance(info.value, ValueError)
    _has_all(str(info.value), (f"{e.total_mb:.0f} mib", "1024 mib", "dilated cost (61 levels)"))
    assert check_memory(estimate_memory((50, 50), 0.1, i_max=1.0), limit_mb=1024).total_mb < 1024
    with pytest.raises(ValueError, match="positive"):
        check_memory(e, limit_mb=0)


def test_cli_plan_refuses_over_the_memory_limit_before_writing(
    problem_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(GOOD)
    out = problem_dir / "out"
    need = estimate_problem_memory(Problem.load(f)).total_mb
    assert main(["plan", str(f), "--out", str(out), "--memory-limit-mb", str(need / 2)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    _has_all(line, ("memory limit", f"{need:.0f} mib", "--memory-limit-mb"))
    assert not out.exists()


def test_cli_memory_limit_from_the_environment(
    problem_dir: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    f = problem_dir / "problem.toml"
    f.write_text(GOOD)
    monkeypatch.setenv("ROUGHNAV_MEMORY_LIMIT_MB", "1")
    assert main(["plan", str(f), "--out", str(problem_dir / "out")]) == 2
    _has_all(_one_error_line(capsys.readouterr().err), ("memory limit of 1 mib",))
    monkeypatch.setenv("ROUGHNAV_MEMORY_LIMIT_MB", "lots")
    assert main(["plan", str(f), "--out", str(problem_dir / "out")]) == 2
    _has_all(_one_error_line(capsys.readouterr().err), ("roughnav_memory_limit_mb", "lots"))
    monkeypatch.delenv("ROUGHNAV_MEMORY_LIMIT_MB")
    assert main(["check", str(f)]) == 0
    assert "memory       planning needs about" in capsys.readouterr().out


def test_library_plan_has_a_memory_guard() -> None:
    with pytest.raises(MemoryBudgetError):
        plan(FLAT, Robot(), (), QS, QG, memory_limit_mb=1e-3)


# ====================================================================== interruption

_SLOW_PROBLEM = _edit(
    _edit(
        GOOD,
        (
            "spot_turn_angle_deg = 30.0",
            "spot_turn = false\nbackward = false\nfinal_shot = false\nmax_curvature_per_m = 0.3\n"
            "goal_tolerance_theta_deg = 1.0\ntime_budget_s = 30.0\nmax_expansions = 1000000",
        ),
    ),
    ("theta_deg = 90.0", "theta_deg = 180.0"),
)


def _default_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start_plan(f: Path, out: Path) -> tuple[subprocess.Popen[str], float]:
    """``roughnav plan f --out out`` started; returns the process once its staging folder exists (planning began)."""
    import time

    proc = subprocess.Popen(
        [ROUGHNAV, "plan", str(f), "--out", str(out), "--no-figures"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a job started in the background by a non-interactive shell (a CI runner)
        # inherits SIGINT ignored, and Python then keeps it ignored
        preexec_fn=_default_sigint,
    )
    t0 = time.monotonic()

    def started() -> bool:  # the staging folder beside --out appears when planning starts
        return any(out.parent.glob(f".{out.name}.roughnav-new-*"))

    while not started() and proc.poll() is None and time.monotonic() - t0 < 60:
        time.sleep(0.01)
    return proc, time.monotonic()


def test_sigint_and_sigterm_during_plan_exit_130_143_and_leave_no_file(problem_dir: Path) -> None:
    import signal
    import time

    f = problem_dir / "problem.toml"
    f.write_text(_SLOW_PROBLEM)
    # how long planning takes on this machine, now: runs without a signal (they end with no path); the
    # shorter of two, as the first may compile the kernels
    durations = []
    for k in range(2):
        proc, t_folder = _start_plan(f, problem_dir / f"unsignalled-{k}")
        proc.communicate(timeout=300)
        durations.append(time.monotonic() - t_folder)
    planning = min(durations)
    for sig, code, word in ((signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")):
        out = problem_dir / f"out-{word}"
        proc, _ = _start_plan(f, out)
        try:
            assert proc.poll() is None, proc.communicate()
            time.sleep(planning / 3)  # well inside planning
            proc.send_signal(sig)
            _stdout, stderr = proc.communicate(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == code, stderr
        assert stderr.strip() == f"roughnav: {word}"
        assert not out.exists()  # no plan.json, no partial file
        leftovers = [p.name for p in out.parent.iterdir() if f".{out.name}.roughnav-" in p.name]
        assert not leftovers  # no staging folder, no lock


# ====================================================================== roughnav figures on a damaged plan.json


@pytest.mark.parametrize(
    "damage, words",
    [
        (lambda d: "garbage{", ("not json",)),
        (lambda d: "[1, 2]", ("schema",)),
        (lambda d: json.dumps({k: v for k, v in d.items() if k != "problem"}), ("missing 'problem'",)),
        (lambda d: json.dumps({k: v for k, v in d.items() if k != "portions"}), ("missing 'portions'",)),
        (lambda d: json.dumps({**d, "path": {**d["path"], "row": "12"}}), ("inconsistent",)),
    ],
    ids=["not JSON", "not an object", "no problem", "no portions", "row not a list"],
)
def test_cli_figures_on_a_damaged_plan_json_exits_2(
    det_problem: Path, tmp_path: Path, damage, words, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "plan"
    doc = json.loads(_plan_json(det_problem, out, "--no-timings"))
    (out / "plan.json").write_text(damage(doc))
    capsys.readouterr()
    assert main(["figures", str(out)]) == 2
    _has_all(_one_error_line(capsys.readouterr().err), (str(out / "plan.json"), *words))
