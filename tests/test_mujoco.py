"""Physics cross-check of place() against MuJoCo: the same chassis dropped on the same terrain, settled.

On smooth terrains (planes; sines whose wavelength is at least four
wheelbases) the settled body height, roll, pitch and joint angles must agree
with the placement: median angle error < 1 deg and median height error
< 2 cm per case. MuJoCo settles at its own horizontal pose (the braked
wheels creep a little on slopes), so place() is evaluated at that pose.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from conftest import plane, sine
from mujoco_chassis import build, ray_height, settle
from roughnav import Robot, place

ROBOT = Robot()
WAVELENGTH = 4.0 * ROBOT.wheelbase + 0.2

CASES = {
    "flat": plane((90, 90), 0.1),
    "plane along x": plane((90, 90), 0.1, gx=0.2),
    "plane across": plane((90, 90), 0.1, gy=-0.18),
    "plane diagonal": plane((90, 90), 0.1, gx=0.12, gy=0.15),
    "sine along x": sine((90, 90), 0.1, amplitude=0.25, wavelength=WAVELENGTH, direction=0.0),
    "sine across": sine((90, 90), 0.1, amplitude=0.25, wavelength=WAVELENGTH, direction=math.pi / 2),
    "sine diagonal": sine((90, 90), 0.1, amplitude=0.3, wavelength=WAVELENGTH, direction=0.7),
}
CONFIGS = [(4.5, 4.5, 0.0), (4.0, 4.8, 0.8), (5.0, 4.0, 2.3), (4.4, 4.2, -1.9)]


def test_heightfield_rows_run_from_minus_y():
    # a terrain that is not symmetric in y: a flipped row order would put the wrong heights under the rays
    t = plane((40, 50), 0.1, gx=0.05, gy=0.3, origin=(1.0, -2.0))
    ch = build(ROBOT, t)
    for x, y in [(1.5, -1.7), (4.0, 1.5), (5.4, -0.3), (2.2, 1.8)]:
        flipped = t.height(x, t.extent[2] + t.extent[3] - y)
        assert abs(flipped - t.height(x, y)) > 0.1
        assert ray_height(ch, x, y) == pytest.approx(t.height(x, y), abs=1e-3)


def test_settled_chassis_agrees_with_place():
    rows = []
    for name, terrain in CASES.items():
        ch = build(ROBOT, terrain)
        dz, dang = [], []
        for x, y, theta in CONFIGS:
            s = settle(ch, x, y, theta)
            assert s.speed < 1e-2, f"{name}: the chassis did not settle (speed {s.speed:.3g})"
            p = place(ROBOT, terrain, s.x, s.y, s.yaw)
            assert bool(p.valid)
            dz.append(abs(s.z - float(p.z)))
            dang.append(
                max(
                    abs(s.roll - float(p.roll)),
                    abs(s.pitch - float(p.pitch)),
                    abs(s.roll_joints[0] - float(p.roll_joints[0])),
                    abs(s.roll_joints[1] - float(p.roll_joints[1])),
                    abs(s.pitch_joint - float(p.pitch_joint)),
                )
            )
        rows.append(
            (
                name,
                float(np.median(dz)),
                float(np.max(dz)),
                math.degrees(float(np.median(dang))),
                math.degrees(float(np.max(dang))),
            )
        )
    print("\ncase               median |dz| [m]  max |dz| [m]  median |d angle| [deg]  max |d angle| [deg]")
    for name, mz, xz, ma, xa in rows:
        print(f"{name:18s} {mz:15.4f} {xz:13.4f} {ma:23.3f} {xa:20.3f}")
    for name, mz, _, ma, _ in rows:
        assert mz < 0.02, f"{name}: median height error {mz:.4f} m"
        assert ma < 1.0, f"{name}: median angle error {ma:.3f} deg"
