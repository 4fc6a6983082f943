"""Robots: the Chassis protocol (what trajectory planning needs of a robot) and its implementations.

* :mod:`roughnav.robot.chassis` — the :class:`Chassis` protocol.
* :mod:`roughnav.robot.three_axle` — the three-axle articulated rover of the paper (§2.1).
* :mod:`roughnav.robot.disc` — a disc robot resting on the plane fitted under it.
"""

from roughnav.robot.chassis import Chassis, ChassisPlacement
from roughnav.robot.disc import DiscPlacement, DiscReason, DiscRobot

__all__ = ["Chassis", "ChassisPlacement", "DiscPlacement", "DiscReason", "DiscRobot"]
