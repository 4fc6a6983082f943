"""ROS outputs: a Nav2 ``map_server`` map of the cost map, and the trajectory as a ``nav_msgs/Path``.

**The map** (:func:`occupancy`, :func:`costmap_pgm`, :func:`costmap_yaml`) is
a greyscale PGM and the YAML ``map_server`` loads it with
(``ros2 run nav2_map_server map_server --ros-args -p
yaml_filename:=DIR/costmap.yaml``). It uses ``mode: raw``: map_server then
takes each pixel's grey value as the cell's occupancy (0-100) and any value
above 100 as unknown (-1), with no thresholds in between, so the cost
survives the trip:

* a traversable cell (Γ finite) is ``round(99 (Γ - 1) / (Γ_top - 1))``,
  clipped to 0-99, with ``Γ_top = 1 + w_slope + w_roughness`` the largest Γ
  of the built-in terms (0: flat and smooth; 99: at both limits);
* a forbidden cell (Γ = +inf on known terrain: too steep, too rough, or the
  disc of the plane fit touches unknown terrain or leaves the map) is 100
  (occupied, Nav2's lethal value);
* a cell of unknown elevation is 255 (unknown, -1).

(``trinary`` would keep only free/occupied/unknown by thresholds, and
``scale`` needs an alpha channel for unknown cells, which PGM has not.) A
Nav2 static layer keeps the gradations with ``trinary_costmap: false``.
The image's first row is the map's northern edge (map_server flips it);
``origin`` is the map's lower-left *corner* ``[x, y, yaw]`` in the
terrain's frame.

**The pose list** (:func:`path_message`, :func:`path_yaml`) has the shape
of a ``nav_msgs/msg/Path``: a header (``stamp``, ``frame_id``) and one
``geometry_msgs/PoseStamped`` per configuration, whose orientation is the
quaternion ``(x, y, z, w)`` of the body's yaw θ, pitch and roll (Z-Y-X,
REP 103: x forward, y left, z up; pitch > 0 nose down, roll > 0 left side
up, as the placement reports them). Stamps run from ``start_s`` at
``speed`` [m/s] along the arcs and ``turn_rate`` [rad/s] in turns on the
spot.
"""

from __future__ import annotations

import io as _io
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.errors import InputError

__all__ = [
    "DEFAULT_FRAME_ID",
    "DEFAULT_SPEED",
    "DEFAULT_TURN_RATE",
    "NAV2_OCCUPIED",
    "NAV2_UNKNOWN",
    "check_pose_settings",
    "costmap_pgm",
    "costmap_yaml",
    "occupancy",
    "path_message",
    "path_yaml",
    "quaternions",
]

#: Pixel value of a forbidden cell (Nav2's occupied, lethal).
NAV2_OCCUPIED = 100
#: Pixel value of a cell of unknown elevation (map_server's raw mode reads it as -1, unknown).
NAV2_UNKNOWN = 255
#: Default speed along the arcs for the pose stamps [m/s].
DEFAULT_SPEED = 0.2
#: Default turn rate of a turn on the spot for the pose stamps [rad/s].
DEFAULT_TURN_RATE = 0.5
#: Default ``header.frame_id`` of the pose list (the frame of the Nav2 map).
DEFAULT_FRAME_ID = "map"


# ---------------------------------------------------------------------- the Nav2 map


def occupancy(terrain: Any, costmap: Any) -> NDArray[np.uint8]:
    """The map_server pixel value of every cell, in the grid's order (row 0 = south).

    Parameters
    ----------
    terrain : Terrain
        Which cells have known elevation.
    costmap : CostMap
        Γ of the same grid and the weights of its slope and roughness terms.

    Returns
    -------
    ndarray of uint8, shape (H, W)
        0-99 traversable (from Γ), :data:`NAV2_OCCUPIED` forbidden,
        :data:`NAV2_UNKNOWN` unknown elevation.
    """
    gamma = np.asarray(costmap.cost, dtype=np.float64)
    top = 1.0 + float(costmap.params.w_slope) + float(costmap.params.w_roughness)
    finite = np.isfinite(gamma)
    with np.errstate(invalid="ignore"):
        level = np.rint(99.0 * (np.where(finite, gamma, 1.0) - 1.0) / (top - 1.0))
    out = np.where(finite, np.clip(level, 0, 99), NAV2_OCCUPIED).astype(np.uint8)
    out[~np.asarray(terrain.known)] = NAV2_UNKNOWN
    return out


def costmap_pgm(terrain: Any, costmap: Any) -> bytes:
    """``costmap.pgm``: the :func:`occupancy` values as an 8-bit binary PGM, northern row first.

    Parameters
    ----------
    terrain : Terrain
    costmap : CostMap

    Returns
    -------
    bytes
        The file (Pillow's PGM encoder of a uint8 image, ``P5``, maxval 255).
    """
    from PIL import Image

    buf = _io.BytesIO()
    Image.fromarray(np.ascontiguousarray(occupancy(terrain, costmap)[::-1])).save(buf, format="PPM")
    return buf.getvalue()


def _yaml_float(v: Any) -> str:
    r = float(f"{float(v):.10g}")
    return repr(0.0 if r == 0.0 else r)


def costmap_yaml(terrain: Any, costmap: Any, image: str = "costmap.pgm") -> str:
    """``costmap.yaml``: the map_server description of :func:`costmap_pgm`.

    Parameters
    ----------
    terrain : Terrain
        Resolution [m] and position of the grid.
    costmap : CostMap
        For the Γ scale recorded in the comments.
    image : str
        The PGM's file name, relative to the YAML's folder.

    Returns
    -------
    str
        Keys ``image``, ``mode`` (``raw``), ``resolution`` [m/pixel],
        ``origin`` ``[x, y, yaw]`` [m, m, rad] of the lower-left corner of
        the lower-left cell, ``negate``, ``occupied_thresh``,
        ``free_thresh`` (map_server requires the last three; raw mode does
        not use them).
    """
    res = terrain.resolution
    x0, y0 = terrain.origin
    top = 1.0 + float(costmap.params.w_slope) + float(costmap.params.w_roughness)
    lines = [
        "# Nav2 map_server map of a roughnav cost map (mode raw: each pixel is the cell's occupancy).",
        f"# 0-99: traversable, round(99 * (gamma - 1) / {_yaml_float(top - 1.0)}); "
        f"{NAV2_OCCUPIED}: forbidden (gamma = inf); {NAV2_UNKNOWN}: unknown elevation (read as -1).",
        f"# origin: lower-left corner of the map in the terrain's frame (crs: {terrain.crs or 'none, local metres'}).",
        f"image: {image}",
        "mode: raw",
        f"resolution: {_yaml_float(res)}",
        f"origin: [{_yaml_float(x0 - 0.5 * res)}, {_yaml_float(y0 - 0.5 * res)}, 0.0]",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.25",
    ]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- the pose list


def quaternions(yaw: Any, pitch: Any, roll: Any) -> NDArray[np.float64]:
    """Unit quaternions ``(x, y, z, w)`` of Z-Y-X (yaw, pitch, roll) attitudes, ``w >= 0``.

    Parameters
    ----------
    yaw, pitch, roll : array_like, shape (M,)
        Heading about z (counter-clockwise from +x), then pitch about the
        new y (left; > 0 nose down), then roll about the new x (forward;
        > 0 left side up) [rad], as in REP 103.

    Returns
    -------
    ndarray, shape (M, 4)

    Examples
    --------
    >>> quaternions([math.pi / 2], [0.0], [0.0]).round(6).tolist()
    [[0.0, 0.0, 0.707107, 0.707107]]
    """
    from scipy.spatial.transform import Rotation

    angles = np.column_stack([np.ravel(yaw), np.ravel(pitch), np.ravel(roll)]).astype(np.float64)
    q = Rotation.from_euler("ZYX", angles).as_quat()
    q = np.where(q[:, 3:4] < 0.0, -q, q)
    return np.asarray(q, dtype=np.float64)


def check_pose_settings(frame_id: str, speed: float, turn_rate: float, start_s: float = 0.0) -> None:
    """Check the settings of :func:`path_message` (its parameters, same units).

    Raises
    ------
    InputError
        Naming the setting: a speed [m/s] or turn rate [rad/s] that is not a
        positive finite number, a start [s] that is negative, or an empty
        frame id.
    """
    for name, v, low in (("speed", speed, False), ("turn_rate", turn_rate, False), ("start_s", start_s, True)):
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if not (ok and (v >= 0 if low else v > 0)):
            raise InputError(f"pose list: {name} must be a {'non-negative' if low else 'positive'} number, got {v!r}")
    if not isinstance(frame_id, str) or not frame_id.strip():
        raise InputError(f"pose list: frame_id must be a non-empty string, got {frame_id!r}")


def _stamp(ns: int) -> dict[str, int]:
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def path_message(
    trajectory: Any,
    *,
    frame_id: str = DEFAULT_FRAME_ID,
    speed: float = DEFAULT_SPEED,
    turn_rate: float = DEFAULT_TURN_RATE,
    start_s: float = 0.0,
) -> dict[str, Any]:
    """The trajectory as a ``nav_msgs/msg/Path``-shaped dict.

    Parameters
    ----------
    trajectory : Trajectory
        Configurations, their placements (``z``, ``pitch``, ``roll``; a
        chassis without them gives its ``sensor_axes`` instead) and arcs.
    frame_id : str
        ``header.frame_id`` of the path and of every pose.
    speed : float
        Speed along the arcs [m/s] (> 0).
    turn_rate : float
        Turn rate of a turn on the spot [rad/s] (> 0).
    start_s : float
        Stamp of the first pose [s] (>= 0).

    Returns
    -------
    dict
        ``{"header": {"stamp": {"sec", "nanosec"}, "frame_id"}, "poses": [
        {"header": ..., "pose": {"position": {"x", "y", "z"}, "orientation":
        {"x", "y", "z", "w"}}}, ...]}``; pose i's stamp is ``start_s`` plus
        the time of arcs 0..i-1 (``|length| / speed + |turn| / turn_rate``).

    Raises
    ------
    InputError
        For a speed, turn rate or start that is not a positive (start:
        non-negative) finite number, or an empty frame id.
    """
    check_pose_settings(frame_id, speed, turn_rate, start_s)
    pl = trajectory.placement
    x, y = np.asarray(trajectory.x, dtype=np.float64), np.asarray(trajectory.y, dtype=np.float64)
    z = np.asarray(pl.z, dtype=np.float64)
    if hasattr(pl, "pitch") and hasattr(pl, "roll"):
        q = quaternions(trajectory.theta, pl.pitch, pl.roll)
    else:
        from scipy.spatial.transform import Rotation

        q = Rotation.from_matrix(np.swapaxes(np.asarray(pl.sensor_axes), -1, -2)).as_quat()
        q = np.where(q[:, 3:4] < 0.0, -q, q)
    dt = np.abs(np.asarray(trajectory.length)) / speed + np.abs(np.asarray(trajectory.turn)) / turn_rate
    t = start_s + np.concatenate([[0.0], np.cumsum(dt)])
    ns = np.rint(t * 1e9).astype(np.int64)
    poses = []
    for i in range(x.shape[0]):
        poses.append(
            {
                "header": {"stamp": _stamp(ns[i]), "frame_id": frame_id},
                "pose": {
                    "position": {"x": x[i], "y": y[i], "z": z[i]},
                    "orientation": {"x": q[i, 0], "y": q[i, 1], "z": q[i, 2], "w": q[i, 3]},
                },
            }
        )
    return {"header": {"stamp": _stamp(ns[0] if len(ns) else 0), "frame_id": frame_id}, "poses": poses}


def _flow(d: dict[str, Any]) -> str:
    return "{" + ", ".join(f"{k}: {_yaml_scalar(v)}" for k, v in d.items()) + "}"


def _yaml_scalar(v: Any) -> str:
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return ".nan" if not math.isfinite(float(v)) else _yaml_float(v)
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def path_yaml(message: dict[str, Any], comments: Sequence[str] = ()) -> str:
    """A :func:`path_message` as YAML (what ``ros2 topic pub`` takes), deterministic text.

    Parameters
    ----------
    message : dict
        From :func:`path_message`.
    comments : sequence of str
        Lines written first as YAML comments.

    Returns
    -------
    str
    """

    def header(h: dict[str, Any], pad: str) -> list[str]:
        return [
            f"{pad}header:",
            f"{pad}  stamp: {_flow(h['stamp'])}",
            f"{pad}  frame_id: {_yaml_scalar(h['frame_id'])}",
        ]

    out = [f"# {c}" for c in comments]
    out += header(message["header"], "")
    out.append("poses:" if message["poses"] else "poses: []")
    for p in message["poses"]:
        h = header(p["header"], "    ")
        out.append("  - " + h[0].lstrip())
        out += h[1:]
        out.append("    pose:")
        out.append(f"      position: {_flow(p['pose']['position'])}")
        out.append(f"      orientation: {_flow(p['pose']['orientation'])}")
    return "\n".join(out) + "\n"
