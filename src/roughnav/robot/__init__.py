"""Robots: the Chassis protocol (what trajectory planning needs of a robot) and its implementations.

* :mod:`roughnav.robot.chassis` — the :class:`Chassis` protocol.
* :mod:`roughnav.robot.three_axle` — the three-axle articulated rover (paper §2.1).
"""

from roughnav.robot.chassis import Chassis, ChassisPlacement

__all__ = ["Chassis", "ChassisPlacement"]
