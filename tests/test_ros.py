"""ROS outputs: the Nav2 map_server map (PGM + YAML) and the nav_msgs/Path pose lists."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image
from scipy.spatial.transform import Rotation

from _outputs_fixture import rough_terrain, small_plan
from conftest import plane
from roughnav.cost.costmap import cost_map
from roughnav.io import outputs as rio
from roughnav.io import ros
from roughnav.robot.three_axle.robot import Robot

#: The keys nav2_map_server's loadMapYaml reads (all but ``mode`` are required there).
NAV2_KEYS = {"image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"}


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory):
    return small_plan(tmp_path_factory.mktemp("ros"))


def nav2_raw_load(pgm: Path, meta: dict) -> np.ndarray:
    """What nav2_map_server's loadMapFromFile does in raw mode: OccupancyGrid data, row 0 = the image's bottom."""
    img = np.asarray(Image.open(pgm))
    assert img.dtype == np.uint8 and img.ndim == 2
    h, w = img.shape
    occ = np.where(img <= 100, img.astype(np.int16), -1)  # values above 100 are unknown (-1)
    data = np.empty(h * w, dtype=np.int16)
    for y in range(h):  # data[width * (height - y - 1) + x] = pixel(x, y)
        data[w * (h - y - 1) : w * (h - y)] = occ[y]
    return data.reshape(h, w)


def test_nav2_map_reads_back_at_the_right_cells(tmp_path: Path) -> None:
    t = rough_terrain("EPSG:32631")  # forbidden and unknown cells
    cm = cost_map(t)
    (tmp_path / "costmap.pgm").write_bytes(ros.costmap_pgm(t, cm))
    (tmp_path / "costmap.yaml").write_text(ros.costmap_yaml(t, cm, "costmap.pgm"))
    meta = yaml.safe_load((tmp_path / "costmap.yaml").read_text())
    assert set(meta) == NAV2_KEYS
    assert meta["image"] == "costmap.pgm" and meta["mode"] == "raw" and meta["negate"] == 0
    assert meta["resolution"] == 0.1 and 0 <= meta["free_thresh"] < meta["occupied_thresh"] <= 1
    # origin: the lower-left corner of the lower-left cell, yaw 0
    assert meta["origin"] == pytest.approx([t.origin[0] - 0.05, t.origin[1] - 0.05, 0.0])
    grid = nav2_raw_load(tmp_path / "costmap.pgm", meta)
    assert grid.shape == t.shape
    # OccupancyGrid cell (i, j) has its centre at origin + (j + 1/2, i + 1/2) * resolution: the terrain's cell (i, j)
    i, j = 33, 12
    ox, oy, _ = meta["origin"]
    assert (ox + (j + 0.5) * meta["resolution"], oy + (i + 0.5) * meta["resolution"]) == pytest.approx(
        t.index_to_world(i, j)
    )
    gamma = cm.cost
    free = np.isfinite(gamma)
    np.testing.assert_array_equal(grid[free], np.rint(99 * (gamma[free] - 1) / 2.0))  # w_slope + w_roughness = 2
    assert grid[free].max() <= 99 and grid[free].min() >= 0
    assert (grid[~free & t.known] == 100).all() and (~free & t.known).any()
    assert (grid[~t.known] == -1).all()
    # and the image's top row is the north edge of the map
    img = np.asarray(Image.open(tmp_path / "costmap.pgm"))
    assert img[0, j] == ros.occupancy(t, cm)[-1, j]


def test_nav2_files_are_written_on_request(planned, tmp_path: Path) -> None:
    problem, plan = planned
    names = rio.write_outputs(tmp_path, problem, plan)
    assert "costmap.pgm" not in names and "layers.tif" not in names
    names = rio.write_outputs(tmp_path, problem, plan, options=rio.OutputOptions(frozenset({"nav2"})))
    assert {"costmap.pgm", "costmap.yaml"} <= set(names) and "layers.tif" not in names
    with pytest.raises(ValueError, match="unknown output group"):
        rio.OutputOptions(frozenset({"lidar"}))


# ---------------------------------------------------------------------- the pose list


def test_pose_orientations_give_back_yaw_pitch_roll(planned) -> None:
    _, plan = planned
    tr = plan.trajectory
    msg = ros.path_message(tr)
    q = np.array([[p["pose"]["orientation"][k] for k in "xyzw"] for p in msg["poses"]])
    assert abs(tr.placement.pitch).max() > 1e-3 and abs(tr.placement.roll).max() > 1e-3  # on the hill's flanks
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    yaw, pitch, roll = Rotation.from_quat(q).as_euler("ZYX").T
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - tr.theta))), 0.0, atol=1e-9)
    np.testing.assert_allclose(pitch, tr.placement.pitch, atol=1e-9)
    np.testing.assert_allclose(roll, tr.placement.roll, atol=1e-9)
    # the rotation's columns are the body's forward, left and up axes (REP 103) the placement reports
    mats = Rotation.from_quat(q).as_matrix()
    np.testing.assert_allclose(np.swapaxes(mats, 1, 2), tr.placement.sensor_axes, atol=1e-9)
    pos = np.array([[p["pose"]["position"][k] for k in "xyz"] for p in msg["poses"]])
    np.testing.assert_array_equal(pos, np.column_stack([tr.x, tr.y, tr.placement.z]))


def test_pitch_sign_follows_rep103_nose_up_is_negative() -> None:
    t = plane(shape=(80, 80), gx=0.2)  # rising towards +x
    pl = Robot().place(t, 4.0, 4.0, 0.0)  # heading +x: uphill
    assert bool(pl.valid) and float(pl.pitch) == pytest.approx(-math.atan(0.2), abs=0.01)
    (q,) = ros.quaternions([0.0], [float(pl.pitch)], [float(pl.roll)])
    forward = Rotation.from_quat(q).apply([1.0, 0.0, 0.0])
    assert forward[2] > 0.19  # the nose points up the slope


def test_pose_stamps_follow_arc_length_and_speed(planned) -> None:
    _, plan = planned
    tr = plan.trajectory
    msg = ros.path_message(tr, frame_id="odom", speed=0.5, start_s=2.0)
    assert msg["header"]["frame_id"] == "odom" and all(p["header"]["frame_id"] == "odom" for p in msg["poses"])
    t = np.array([p["header"]["stamp"]["sec"] + 1e-9 * p["header"]["stamp"]["nanosec"] for p in msg["poses"]])
    assert all(0 <= p["header"]["stamp"]["nanosec"] < 10**9 for p in msg["poses"])
    expected = 2.0 + np.concatenate([[0.0], np.cumsum(np.abs(tr.length))]) / 0.5
    np.testing.assert_allclose(t, expected, atol=1e-9)
    assert (np.diff(t) > 0).all()
    assert msg["header"]["stamp"] == msg["poses"][0]["header"]["stamp"]
    # a turn on the spot takes |turn| / turn_rate
    import dataclasses

    turned = dataclasses.replace(tr, length=np.zeros_like(tr.length), turn=np.full_like(tr.turn, 0.25))
    t2 = ros.path_message(turned, turn_rate=0.5)["poses"][-1]["header"]["stamp"]
    assert t2["sec"] + 1e-9 * t2["nanosec"] == pytest.approx(0.5 * (len(tr) - 1))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"speed": 0.0}, "speed"), ({"turn_rate": math.inf}, "turn_rate"), ({"frame_id": ""}, "frame_id")],
)
def test_pose_settings_are_checked(planned, kwargs: dict, match: str) -> None:
    _, plan = planned
    with pytest.raises(ValueError, match=match):
        ros.path_message(plan.trajectory, **kwargs)


def test_pose_yaml_and_json_hold_the_same_message(planned, tmp_path: Path) -> None:
    problem, plan = planned
    opts = rio.OutputOptions(frame_id="site", speed=0.3)
    rio.write_outputs(tmp_path, problem, plan, options=opts)
    from_yaml = yaml.safe_load((tmp_path / "trajectory_poses.yaml").read_text())
    from_json = json.loads((tmp_path / "trajectory_poses.json").read_text())
    assert from_yaml == from_json
    assert list(from_yaml) == ["header", "poses"] and len(from_yaml["poses"]) == len(plan.trajectory)
    assert list(from_yaml["poses"][0]) == ["header", "pose"]
    assert list(from_yaml["poses"][0]["pose"]["orientation"]) == ["x", "y", "z", "w"]
    assert from_yaml["header"]["frame_id"] == "site"
    last = from_yaml["poses"][-1]["header"]["stamp"]
    assert last["sec"] + 1e-9 * last["nanosec"] == pytest.approx(np.abs(plan.trajectory.length).sum() / 0.3)


def test_a_chassis_without_pitch_and_roll_gives_its_body_axes(planned) -> None:
    import dataclasses

    from roughnav.robot.disc import DiscRobot

    problem, plan = planned
    tr = plan.trajectory
    pl = DiscRobot().place(problem.terrain, tr.x, tr.y, tr.theta)
    assert not hasattr(pl, "pitch") and bool(np.all(pl.valid))
    msg = ros.path_message(dataclasses.replace(tr, placement=pl))
    q = np.array([[p["pose"]["orientation"][k] for k in "xyzw"] for p in msg["poses"]])
    assert (q[:, 3] >= 0).all()
    np.testing.assert_allclose(np.swapaxes(Rotation.from_quat(q).as_matrix(), 1, 2), pl.sensor_axes, atol=1e-9)
