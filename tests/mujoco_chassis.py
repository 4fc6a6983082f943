"""A MuJoCo model of the articulated chassis on a heightfield, for cross-checking place().

Shared by ``tests/test_mujoco.py`` and ``benchmarks/bench_placement.py``.
MuJoCo is a test/benchmark extra, not a dependency of roughnav.

The model mirrors :mod:`roughnav.placement`: the middle axle module (free
joint) carries the middle wheels; the front and rear links hang on it through
pitch hinges about its lateral axis, kept symmetric by a joint equality (so
the middle module's pitch bisects the links, like the placement's body);
each outer axle turns about its link through a roll hinge. Wheels are thin
cylinders fixed to their axles (braked). Joints are damped so the chassis
settles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from roughnav import Robot, Terrain

WHEEL_HALF_WIDTH = 0.01  # [m]: thin wheels, close to the placement's discs


def chassis_xml(robot: Robot, terrain: Terrain, timestep: float = 0.002) -> str:
    """MJCF text of the terrain heightfield and the chassis (heights filled in by :func:`build`)."""
    h, w = terrain.shape
    res = terrain.resolution
    rx = (w - 1) * res / 2
    ry = (h - 1) * res / 2
    z = terrain.elevation
    zmin = float(np.nanmin(z))
    span = max(float(np.nanmax(z)) - zmin, 1e-3)
    cx = terrain.origin[0] + rx
    cy = terrain.origin[1] + ry
    r = robot.wheel_radius
    hw = robot.track / 2
    bl, bw = robot.body_length, robot.body_width
    lf, lr = robot.front_spacing, robot.rear_spacing

    def wheels(prefix: str) -> str:
        return "\n".join(
            f'<geom name="{prefix}_{side}" type="cylinder" size="{r} {WHEEL_HALF_WIDTH}" '
            f'pos="0 {sgn * hw} 0" zaxis="0 1 0" mass="4" friction="1.2 0.01 0.001"/>'
            for side, sgn in (("left", 1), ("right", -1))
        )

    # bodies (no collision): their masses put the mass centre where the robot says
    return f"""
<mujoco model="roughnav_chassis">
  <option timestep="{timestep}" gravity="0 0 -9.81" integrator="implicitfast"/>
  <default>
    <geom solref="0.004 1" solimp="0.95 0.99 0.001"/>
    <joint damping="40" armature="0.5"/>
  </default>
  <asset>
    <hfield name="terrain" nrow="{h}" ncol="{w}" size="{rx} {ry} {span} 0.1"/>
  </asset>
  <worldbody>
    <geom name="ground" type="hfield" hfield="terrain" pos="{cx} {cy} {zmin}" friction="1.2 0.01 0.001"/>
    <body name="middle" pos="0 0 1">
      <freejoint name="root"/>
      <geom name="middle_body" type="box" size="{bl / 4} {bw / 2} 0.05" pos="{robot.mass_offset} {robot.mass_lateral} {robot.mass_height}" mass="30" contype="0" conaffinity="0"/>
      {wheels("middle")}
      <body name="front_link">
        <joint name="pitch_front" type="hinge" axis="0 1 0"/>
        <geom type="box" size="{bl / 2} {bw / 2} 0.03" pos="{lf / 2} 0 {robot.body_clearance + 0.03}" mass="2" contype="0" conaffinity="0"/>
        <body name="front_axle" pos="{lf} 0 0">
          <joint name="roll_front" type="hinge" axis="1 0 0"/>
          <geom type="capsule" fromto="0 {-hw} 0 0 {hw} 0" size="0.03" mass="1" contype="0" conaffinity="0"/>
          {wheels("front")}
        </body>
      </body>
      <body name="rear_link">
        <joint name="pitch_rear" type="hinge" axis="0 1 0"/>
        <geom type="box" size="{bl / 2} {bw / 2} 0.03" pos="{-lr / 2} 0 {robot.body_clearance + 0.03}" mass="2" contype="0" conaffinity="0"/>
        <body name="rear_axle" pos="{-lr} 0 0">
          <joint name="roll_rear" type="hinge" axis="1 0 0"/>
          <geom type="capsule" fromto="0 {-hw} 0 0 {hw} 0" size="0.03" mass="1" contype="0" conaffinity="0"/>
          {wheels("rear")}
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="pitch_front" joint2="pitch_rear" polycoef="0 -1 0 0 0"/>
  </equality>
</mujoco>
"""


@dataclass
class Chassis:
    """A compiled model with its data, and the terrain it stands on."""

    model: mujoco.MjModel
    data: mujoco.MjData
    terrain: Terrain
    robot: Robot


def build(robot: Robot, terrain: Terrain, timestep: float = 0.002) -> Chassis:
    """Compile the model and load the terrain's heights into the heightfield.

    ``hfield_data`` row 0 is the -y edge, like ``terrain.elevation`` (the MJCF
    ``elevation`` attribute would list +y first); :func:`ray_height` checks it.
    """
    model = mujoco.MjModel.from_xml_string(chassis_xml(robot, terrain, timestep))
    z = terrain.elevation
    zmin = float(np.nanmin(z))
    span = float(model.hfield_size[0, 2])
    model.hfield_data[:] = np.clip((np.nan_to_num(z, nan=zmin) - zmin) / span, 0.0, 1.0).ravel()
    return Chassis(model, mujoco.MjData(model), terrain, robot)


def ray_height(ch: Chassis, x: float, y: float) -> float:
    """Height of the MuJoCo ground under (x, y), by a ray cast straight down."""
    top = float(np.nanmax(ch.terrain.elevation)) + 5.0
    geomid = np.zeros(1, dtype=np.int32)
    group = np.array([1, 1, 1, 1, 1, 1], dtype=np.uint8)
    mujoco.mj_forward(ch.model, ch.data)
    ground = mujoco.mj_name2id(ch.model, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    d = mujoco.mj_ray(ch.model, ch.data, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]), group, True, -1, geomid)
    if d < 0 or geomid[0] != ground:
        return float("nan")
    return top - d


@dataclass
class Settled:
    """The chassis at rest: horizontal pose and what place() also reports."""

    x: float
    y: float
    yaw: float
    z: float
    roll: float
    pitch: float
    roll_joints: tuple[float, float]
    pitch_joint: float
    speed: float


def _zyx(quat: np.ndarray) -> tuple[float, float, float]:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, quat)
    m = m.reshape(3, 3)
    yaw = math.atan2(m[1, 0], m[0, 0])
    pitch = -math.asin(max(-1.0, min(1.0, m[2, 0])))
    roll = math.atan2(m[2, 1], m[2, 2])
    return yaw, pitch, roll


def settle(ch: Chassis, x: float, y: float, theta: float, seconds: float = 2.0, drop: float = 0.03) -> Settled:
    """Drop the chassis at (x, y, theta) just above the terrain and let it come to rest."""
    m, d = ch.model, ch.data
    mujoco.mj_resetData(m, d)
    zmax = ch.terrain.height(
        x
        + np.array([1, 1, 0, 0, -1, -1]) * 0.6 * math.cos(theta)
        - np.array([1, -1, 1, -1, 1, -1]) * 0.4 * math.sin(theta),
        y
        + np.array([1, 1, 0, 0, -1, -1]) * 0.6 * math.sin(theta)
        + np.array([1, -1, 1, -1, 1, -1]) * 0.4 * math.cos(theta),
    )
    d.qpos[0:3] = [x, y, float(np.nanmax(zmax)) + ch.robot.wheel_radius + drop]
    d.qpos[3:7] = [math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)]
    steps = int(round(seconds / m.opt.timestep))
    mujoco.mj_step(m, d, steps)
    yaw, pitch, roll = _zyx(d.qpos[3:7])
    q = {
        name: float(d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]])
        for name in ("pitch_front", "pitch_rear", "roll_front", "roll_rear")
    }
    return Settled(
        x=float(d.qpos[0]),
        y=float(d.qpos[1]),
        yaw=yaw,
        z=float(d.qpos[2]),
        roll=roll,
        pitch=pitch,
        roll_joints=(q["roll_front"], q["roll_rear"]),
        pitch_joint=q["pitch_front"] - q["pitch_rear"],
        speed=float(np.linalg.norm(d.qvel)),
    )
