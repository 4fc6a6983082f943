"""Writing plan results: ``plan.json``, ``path.csv``, ``trajectory.csv``, GIS and ROS files.

The GIS writers (GeoTIFF, GeoJSON coordinates, GeoPackage) are in
:mod:`roughnav.io.gis`, the ROS ones (Nav2 map, ``nav_msgs/Path`` poses) in
:mod:`roughnav.io.ros`; this module registers them all (:data:`FORMATS`).

Every file is written atomically: the bytes go to a temporary file in the
destination directory, which is then renamed over the destination
(``os.replace``), so a failure or an interruption never leaves a partial
file. The documents are deterministic: keys in a fixed order, floats
rounded to :data:`FLOAT_DIGITS` significant digits, NaN and infinities
written as ``null`` (JSON has neither); the same problem gives the same
bytes. Wall-clock timings are the only part that changes between runs: they
sit in their own ``"timings"`` object, left out with ``timings=False``
(``roughnav plan --no-timings``).

The field-by-field description is ``docs/outputs.md``.
"""

from __future__ import annotations

import csv
import dataclasses
import io as _io
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from roughnav._abort import make_folder
from roughnav.errors import InputError
from roughnav.io.atomic import ByName, atomic_path, atomic_write, write_files
from roughnav.io.files import read_regular
from roughnav.io.ros import DEFAULT_FRAME_ID, DEFAULT_SPEED, DEFAULT_TURN_RATE, check_pose_settings

__all__ = [
    "EXTRAS",
    "FLOAT_DIGITS",
    "FORMATS",
    "PATH_CSV_COLUMNS",
    "SCHEMA",
    "TRAJECTORY_CSV_COLUMNS",
    "OutputFormat",
    "OutputOptions",
    "PlanOutputs",
    "atomic_write",
    "dumps_json",
    "failure_document",
    "path_csv",
    "plan_document",
    "plan_features",
    "plan_geojson",
    "read_plan",
    "region_outlines",
    "register_output",
    "timings_dict",
    "trajectory_csv",
    "write_figures",
    "write_json",
    "write_outputs",
]

#: Value of ``"schema"`` in ``plan.json``.
SCHEMA = "roughnav.plan/1"

#: Largest plan.json :func:`read_plan` reads [bytes] (a plan of a 4096² site is a few MB).
MAX_PLAN_BYTES = 256 * 2**20
#: Significant digits of every float written.
FLOAT_DIGITS = 10

#: Columns of ``path.csv`` (name with its unit suffix).
PATH_CSV_COLUMNS = (
    "index",
    "row",
    "col",
    "x_m",
    "y_m",
    "gamma",
    "potential_m",
    "uncertainty_m",
    "portion",
    "landmarks",
)
#: Columns of ``trajectory.csv``; the ``arc_*`` columns describe the arc arriving at the configuration
#: (empty on the first row).
TRAJECTORY_CSV_COLUMNS = (
    "index",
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
    "arc_control",
    "arc_curvature_per_m",
    "arc_length_m",
    "arc_turn_rad",
    "arc_cost_m",
    "arc_hidden_fraction",
)


# ---------------------------------------------------------------------- JSON helpers


def _num(x: Any) -> float | int | None:
    """A JSON number rounded to FLOAT_DIGITS significant digits; None for NaN or inf."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    v = float(x)
    if not math.isfinite(v):
        return None
    r = float(f"{v:.{FLOAT_DIGITS}g}")
    return 0.0 if r == 0.0 else r  # no "-0.0"


def _clean(obj: Any) -> Any:
    """Plain JSON values: rounded floats, lists for tuples and arrays, str keys."""
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, float, np.integer, np.floating)):
        return _num(obj)
    if isinstance(obj, Mapping):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return [_clean(v) for v in obj.tolist()]
    if isinstance(obj, (list, tuple, frozenset, set)):
        items = sorted(obj) if isinstance(obj, (frozenset, set)) else obj
        return [_clean(v) for v in items]
    return str(obj)


def dumps_json(obj: Any) -> str:
    """Deterministic JSON text: objects one key per line, lists of scalars on one line.

    Parameters
    ----------
    obj : object
        Made of dicts, lists, tuples, numpy arrays, numbers, str, bool, None.

    Returns
    -------
    str
        UTF-8 JSON text ending with a newline.
    """
    out: list[str] = []
    _dump(_clean(obj), 0, out)
    out.append("\n")
    return "".join(out)


def _scalar(v: Any) -> str:
    return json.dumps(v, ensure_ascii=False, allow_nan=False)


def _dump(v: Any, level: int, out: list[str]) -> None:
    pad = "  " * (level + 1)
    if isinstance(v, dict):
        if not v:
            out.append("{}")
            return
        out.append("{\n")
        for i, (k, item) in enumerate(v.items()):
            out.append(f"{pad}{_scalar(k)}: ")
            _dump(item, level + 1, out)
            out.append(",\n" if i < len(v) - 1 else "\n")
        out.append("  " * level + "}")
    elif isinstance(v, list):
        if all(not isinstance(x, (dict, list)) for x in v):
            out.append("[" + ", ".join(_scalar(x) for x in v) + "]")
            return
        out.append("[\n")
        for i, item in enumerate(v):
            out.append(pad)
            _dump(item, level + 1, out)
            out.append(",\n" if i < len(v) - 1 else "\n")
        out.append("  " * level + "]")
    else:
        out.append(_scalar(v))


def write_json(path: str | PathLike[str], obj: Any) -> None:
    """Write ``obj`` as deterministic JSON (see :func:`dumps_json`), atomically."""
    atomic_write(path, dumps_json(obj))


# ---------------------------------------------------------------------- plan.json


def _path_dict(path: Any) -> dict[str, Any]:
    portion = np.zeros(len(path), dtype=np.int64)
    for k, p in enumerate(path.portions):
        portion[p.start : p.end] = k
    return {
        "cells": len(path),
        "length_m": path.length,
        "total_potential_m": path.total_potential,
        "goal_uncertainty_m": path.goal_uncertainty,
        "row": np.asarray(path.cells)[:, 0],
        "col": np.asarray(path.cells)[:, 1],
        "x_m": path.x,
        "y_m": path.y,
        "gamma": path.gamma,
        "potential_m": path.potential,
        "uncertainty_m": path.uncertainty,
        "portion": portion,
        "landmarks": [list(names) for names in path.landmarks],
    }


#: JSON names of PortionStats fields that carry a unit.
_STAT_NAMES = {"cost": "cost_m"}


def _portions_list(path: Any, trajectory: Any = None) -> list[dict[str, Any]]:
    out = []
    stats = tuple(getattr(trajectory, "portions", ())) if trajectory is not None else ()
    for k, p in enumerate(path.portions):
        d: dict[str, Any] = {
            "index": k,
            "start": int(p.start),
            "end": int(p.end),
            "landmarks": sorted(p.landmarks),
            "dead_reckoning": bool(p.dead_reckoning),
            "start_uncertainty_m": path.uncertainty[p.start],
            "end_uncertainty_m": path.uncertainty[p.end - 1],
        }
        if k < len(stats):
            # every field of PortionStats but the wall time (timings are kept apart)
            d["trajectory"] = {
                _STAT_NAMES.get(f.name, f.name): getattr(stats[k], f.name)
                for f in dataclasses.fields(stats[k])
                if f.name not in ("landmarks", "time")
            }
        out.append(d)
    return out


def _trajectory_dict(tr: Any, realized: Any = None) -> dict[str, Any]:
    """The ``trajectory`` object of ``plan.json`` (``realized``, a RealizedUncertainty, gives ``realized_*``)."""
    pl = tr.placement
    rj = np.asarray(pl.roll_joints)
    return {
        "configurations": len(tr),
        "cost_m": tr.cost,
        "distance_travelled_m": tr.distance_travelled,
        "x_m": tr.x,
        "y_m": tr.y,
        "theta_rad": tr.theta,
        "z_m": pl.z,
        "roll_rad": pl.roll,
        "pitch_rad": pl.pitch,
        "roll_joint_front_rad": rj[:, 0],
        "roll_joint_rear_rad": rj[:, 1],
        "pitch_joint_rad": pl.pitch_joint,
        "tipover_margin_rad": pl.tipover_margin,
        "clearance_m": pl.clearance,
        "portion": tr.portion,
        "landmark": [str(s) for s in tr.landmark],
        "pan_rad": tr.pan,
        "tilt_rad": tr.tilt,
        "distance_m": tr.distance,
        "uncertainty_m": tr.uncertainty,
        "realized_ok": None if realized is None else realized.ok,
        "realized_max_uncertainty_m": None if realized is None else realized.max_uncertainty,
        "realized_goal_uncertainty_m": None if realized is None else realized.goal_uncertainty,
        "arcs": {
            "control": tr.control,
            "curvature_per_m": tr.curvature,
            "length_m": tr.length,
            "turn_rad": tr.turn,
            "cost_m": tr.arc_cost,
            "hidden_fraction": tr.hidden_fraction,
        },
    }


def _header(problem: Any) -> dict[str, Any]:
    from roughnav import __version__

    return {
        "schema": SCHEMA,
        "roughnav_version": __version__,
        "problem_file": problem.source,
    }


def plan_document(problem: Any, plan: Any, *, timings: bool = True) -> dict[str, Any]:
    """The ``plan.json`` document of a successful plan.

    Parameters
    ----------
    problem : Problem
        The request (its resolved parameters are recorded).
    plan : Plan
        The result of :func:`roughnav.planning.pipeline.plan`.
    timings : bool
        Include the wall-time ``"timings"`` object (the only part that
        differs between runs).

    Returns
    -------
    dict
        Keys in this order: ``schema``, ``roughnav_version``,
        ``problem_file``, ``status`` (``"planned"``), ``reason`` (None),
        ``problem``, ``terrain``, ``landmarks``, ``path``, ``portions``,
        ``trajectory``, ``search``, and ``timings`` when asked.
    """
    doc = _header(problem)
    doc["status"] = "planned"
    doc["reason"] = None
    doc["message"] = None
    doc["problem"] = problem.to_dict()
    doc["terrain"] = problem.terrain_info()
    doc["landmarks"] = _landmarks(problem, plan.regions)
    doc["path"] = _path_dict(plan.path)
    doc["portions"] = _portions_list(plan.path, plan.trajectory)
    doc["trajectory"] = _trajectory_dict(plan.trajectory, getattr(plan, "realized", None))
    doc["replanning"] = list(getattr(plan, "replanning", ()))
    doc["search"] = {
        "mode": plan.mode,
        "expanded": plan.wavefront.expanded,
        "labels": plan.wavefront.labels,
        "trajectory_expansions": int(sum(s.expansions for s in plan.trajectory.portions)),
    }
    if plan.wavefront.gap > 0:  # the certified bound Π <= (1 + gap)·Π* of a search with a gap
        doc["search"]["gap"] = plan.wavefront.gap
        doc["search"]["lower_bound_m"] = plan.wavefront.lower_bound
        doc["search"]["certified_ratio"] = plan.wavefront.certified_ratio
    if timings:
        doc["timings"] = timings_dict(plan.timings, getattr(plan, "compile_timings", None))
    return doc


def timings_dict(wall: dict[str, float], compiled: dict[str, float] | None = None) -> dict[str, Any]:
    """The ``"timings"`` object of ``plan.json``: wall time per stage, and its compile and run parts.

    Parameters
    ----------
    wall : dict of str to float
        Wall time [s] of each stage (``Plan.timings``), ``"total"`` included.
    compiled : dict of str to float, optional
        Time [s] of each stage spent loading or compiling numba kernels
        (``Plan.compile_timings``; None or empty: not measured, only the wall
        times are written).

    Returns
    -------
    dict
        ``<stage>_s`` [s] for every stage of ``wall``, then, when measured,
        ``compile_s`` and ``run_s``: objects with the same stages, the wall
        time split into kernel loading and compiling and the rest
        (``compile_s[k] + run_s[k] == <k>_s``).

    Examples
    --------
    >>> d = timings_dict({"costmap": 2.5, "total": 3.0}, {"costmap": 2.0, "total": 2.0})
    >>> d["costmap_s"], d["compile_s"], d["run_s"]
    (2.5, {'costmap': 2.0, 'total': 2.0}, {'costmap': 0.5, 'total': 1.0})
    """
    out: dict[str, Any] = {f"{k}_s": v for k, v in wall.items()}
    if compiled:
        part = {k: min(float(compiled.get(k, 0.0)), v) for k, v in wall.items()}
        out["compile_s"] = part
        out["run_s"] = {k: v - part[k] for k, v in wall.items()}
    return out


def failure_document(
    problem: Any,
    error: Any,
    *,
    timings: bool = True,
    elapsed: float | None = None,
    compiled: float | None = None,
) -> dict[str, Any]:
    """The ``plan.json`` document when there is no plan (:class:`~roughnav.errors.NoPathError`).

    Same header, ``problem`` and ``terrain`` as :func:`plan_document`;
    ``status`` is ``"no_path"``, ``reason`` the error's reason, and
    ``failure`` holds ``best_goal_uncertainty_m``, ``expanded`` and
    ``portion``. ``path``, ``portions`` and ``trajectory`` are None. With
    ``timings``, ``elapsed`` [s] is ``timings.total_s`` and ``compiled`` [s]
    (the part of it spent loading or compiling kernels) its
    ``compile_s.total`` (:func:`timings_dict`).
    """
    doc = _header(problem)
    doc["status"] = "no_path"
    doc["reason"] = error.reason
    doc["message"] = " ".join(str(error).split())
    doc["problem"] = problem.to_dict()
    doc["terrain"] = problem.terrain_info()
    doc["landmarks"] = _landmarks(problem, None)
    doc["path"] = None
    doc["portions"] = None
    doc["trajectory"] = None
    doc["replanning"] = list(getattr(error, "replanning", ()))
    doc["search"] = {
        "mode": problem.planner.mode,
        "expanded": error.expanded,
        "labels": None,
        "trajectory_expansions": None,
    }
    doc["failure"] = {
        "best_goal_uncertainty_m": error.best_goal_uncertainty,
        "expanded": error.expanded,
        "portion": error.portion,
    }
    if timings and elapsed is not None:
        doc["timings"] = timings_dict({"total": elapsed}, None if compiled is None else {"total": compiled})
    return doc


def _landmarks(problem: Any, regions: Sequence[Any] | None) -> list[dict[str, Any]]:
    out = []
    for i, lm in enumerate(problem.landmarks):
        x, y, z = lm.position(problem.terrain)
        d: dict[str, Any] = {"name": lm.name, "x_m": x, "y_m": y, "z_m": z}
        if regions is not None and i < len(regions):
            d["visible_cells"] = int(np.count_nonzero(regions[i].mask))
        else:
            d["visible_cells"] = None
        out.append(d)
    return out


def read_plan(path: str | PathLike[str]) -> dict[str, Any]:
    """Read a ``plan.json`` and check its schema.

    Parameters
    ----------
    path : path-like
        The file, or the directory holding ``plan.json``.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        Naming the file: missing, not a regular file, over
        :data:`MAX_PLAN_BYTES`, not JSON, or not a ``roughnav.plan/1``
        document.
    """
    p = FsPath(os.fspath(path))
    if p.is_dir():
        p = p / "plan.json"
    raw = read_regular(p, MAX_PLAN_BYTES, "a plan.json written by roughnav plan")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not UTF-8 text at byte {exc.start} (expected a plan.json)") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}: not JSON ({exc})") from None
    except RecursionError:
        raise InputError(f"{p}: arrays nested too deeply (expected a plan.json written by roughnav plan)") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        found = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{p}: schema {found!r}; expected {SCHEMA!r}")
    for key in ("status", "problem", "terrain"):
        if key not in doc:
            raise InputError(f"{p}: missing {key!r}; expected a complete {SCHEMA} document")
    return doc


# ---------------------------------------------------------------------- CSV


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    n = _num(v)
    return "" if n is None else repr(n) if isinstance(n, float) else str(n)


def _csv(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_cell(v) for v in row])
    return buf.getvalue()


def path_csv(path: Any) -> str:
    """``path.csv``: one row per path cell; columns :data:`PATH_CSV_COLUMNS`.

    ``landmarks`` lists the names of the landmarks visible at the cell,
    separated by ``;`` (empty: dead reckoning).
    """
    d = _path_dict(path)
    rows = zip(
        range(len(path)),
        d["row"],
        d["col"],
        d["x_m"],
        d["y_m"],
        d["gamma"],
        d["potential_m"],
        d["uncertainty_m"],
        d["portion"],
        (";".join(n) for n in d["landmarks"]),
    )
    return _csv(PATH_CSV_COLUMNS, rows)


def trajectory_csv(trajectory: Any) -> str:
    """``trajectory.csv``: one row per configuration; columns :data:`TRAJECTORY_CSV_COLUMNS`.

    Angles in radians; NaN (no tracked landmark) and the arc columns of the
    first row are empty.
    """
    d = _trajectory_dict(trajectory)
    n = d["configurations"]
    arcs = d["arcs"]

    def arc(col: str, i: int) -> Any:
        return None if i == 0 else arcs[col][i - 1]

    rows = (
        (
            i,
            d["x_m"][i],
            d["y_m"][i],
            d["theta_rad"][i],
            d["z_m"][i],
            d["roll_rad"][i],
            d["pitch_rad"][i],
            d["roll_joint_front_rad"][i],
            d["roll_joint_rear_rad"][i],
            d["pitch_joint_rad"][i],
            d["tipover_margin_rad"][i],
            d["clearance_m"][i],
            d["portion"][i],
            d["landmark"][i],
            d["pan_rad"][i],
            d["tilt_rad"][i],
            d["distance_m"][i],
            None if d["uncertainty_m"] is None else d["uncertainty_m"][i],
            arc("control", i),
            arc("curvature_per_m", i),
            arc("length_m", i),
            arc("turn_rad", i),
            arc("cost_m", i),
            arc("hidden_fraction", i),
        )
        for i in range(n)
    )
    return _csv(TRAJECTORY_CSV_COLUMNS, rows)


# ---------------------------------------------------------------------- region outlines


@njit(cache=True)
def _chain_rings(
    sv: NDArray[np.int64], ev: NDArray[np.int64], dirs: NDArray[np.int64], nv: int
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:  # pragma: no cover - compiled
    """Chain directed boundary edges into closed rings (interior on the left).

    At a vertex with two outgoing edges (cells touching at a corner only)
    the left turn is taken, so 4-connected pieces get separate rings.
    Only the corners of each ring (direction changes) are kept.
    Returns the vertex ids of all rings concatenated and the ring offsets.
    """
    ne = sv.shape[0]
    out1 = np.full(nv, -1, np.int64)
    out2 = np.full(nv, -1, np.int64)
    for e in range(ne):
        if out1[sv[e]] < 0:
            out1[sv[e]] = e
        else:
            out2[sv[e]] = e
    used = np.zeros(ne, np.bool_)
    verts = np.empty(ne + 1, np.int64)
    offsets = np.empty(ne + 1, np.int64)
    nverts = 0
    nrings = 0
    offsets[0] = 0
    for e0 in range(ne):
        if used[e0]:
            continue
        cur = e0
        start_v = sv[e0]
        verts[nverts] = start_v  # the ring starts at a corner (e0 is its first edge after a turn, see below)
        nverts += 1
        while True:
            used[cur] = True
            v = ev[cur]
            nxt = -1
            for cand in (out1[v], out2[v]):
                if cand < 0 or (used[cand] and cand != e0):
                    continue
                if nxt < 0 or dirs[cand] == (dirs[cur] + 1) % 4:
                    nxt = cand
            if nxt < 0 or nxt == e0:
                if dirs[cur] == dirs[e0]:  # start vertex is not a corner: drop it
                    verts[offsets[nrings]] = verts[nverts - 1]
                    nverts -= 1
                break
            if dirs[nxt] != dirs[cur]:
                verts[nverts] = v
                nverts += 1
            cur = nxt
        nrings += 1
        offsets[nrings] = nverts
    return verts[:nverts].copy(), offsets[: nrings + 1].copy()


def region_outlines(
    mask: ArrayLike, origin: Sequence[float] = (0.0, 0.0), resolution: float = 1.0
) -> list[list[NDArray[np.float64]]]:
    """Polygon outlines of a boolean grid mask along the cell boundaries.

    Parameters
    ----------
    mask : array_like of bool, shape (H, W)
        Row i along +y, column j along +x.
    origin : (x, y)
        World position of the centre of cell (0, 0) [m].
    resolution : float
        Cell size [m].

    Returns
    -------
    list of polygons
        GeoJSON MultiPolygon coordinates: each polygon is a list of closed
        rings, ndarray of shape (n, 2) of ``x, y`` [m] (first point repeated last), the exterior
        ring counter-clockwise first, then its holes clockwise (RFC 7946).
        Pieces touching only at a corner are separate polygons.

    Examples
    --------
    >>> [ring.tolist() for ring in region_outlines([[True, True], [False, True]], (0.0, 0.0), 1.0)[0]]
    [[[-0.5, -0.5], [1.5, -0.5], [1.5, 1.5], [0.5, 1.5], [0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5]]]
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"mask must be 2-D, got shape {m.shape}")
    h, w = m.shape
    if not m.any():
        return []
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = m
    inner = pad[1:-1, 1:-1]
    nv = (h + 1) * (w + 1)
    parts = []
    # (outside neighbour test, start corner (di, dj), end corner, direction 0:+x 1:+y 2:-x 3:-y)
    for nb, (si, sj), (ei, ej), d in (
        (pad[:-2, 1:-1], (0, 0), (0, 1), 0),  # bottom edge, +x
        (pad[1:-1, 2:], (0, 1), (1, 1), 1),  # right edge, +y
        (pad[2:, 1:-1], (1, 1), (1, 0), 2),  # top edge, -x
        (pad[1:-1, :-2], (1, 0), (0, 0), 3),  # left edge, -y
    ):
        ii, jj = np.nonzero(inner & ~nb)
        parts.append(((ii + si) * (w + 1) + jj + sj, (ii + ei) * (w + 1) + jj + ej, np.full(ii.size, d)))
    sv = np.concatenate([p[0] for p in parts]).astype(np.int64)
    ev = np.concatenate([p[1] for p in parts]).astype(np.int64)
    dirs = np.concatenate([p[2] for p in parts]).astype(np.int64)
    order = np.lexsort((dirs, sv))  # deterministic order: by start vertex
    sv, ev, dirs = sv[order], ev[order], dirs[order]
    # start every ring on a corner: an edge whose predecessor runs in another direction
    verts, offsets = _chain_rings(sv, ev, dirs, nv)
    vi, vj = np.divmod(verts, w + 1)
    x = origin[0] + (vj - 0.5) * resolution
    y = origin[1] + (vi - 0.5) * resolution
    # signed areas (shoelace) and the component of each ring (the cell left of its first edge)
    rings = []
    for k in range(offsets.size - 1):
        a, b = offsets[k], offsets[k + 1]
        rx, ry = x[a:b], y[a:b]
        area = 0.5 * float(np.sum(rx * np.roll(ry, -1) - np.roll(rx, -1) * ry))
        rings.append((area, rx, ry))
    from scipy import ndimage

    labels, _ = ndimage.label(m)
    polys: dict[int, list[Any]] = {}
    holes: list[tuple[int, Any]] = []
    for area, rx, ry in rings:
        ring = np.column_stack([np.append(rx, rx[0]), np.append(ry, ry[0])])
        # a cell inside the ring next to its first edge: the interior is on the left
        dx, dy = np.sign(rx[1] - rx[0]), np.sign(ry[1] - ry[0])
        cx = (rx[0] + rx[1]) / 2 - dy * resolution / 2
        cy = (ry[0] + ry[1]) / 2 + dx * resolution / 2
        cj = int(round((cx - origin[0]) / resolution))
        ci = int(round((cy - origin[1]) / resolution))
        lab = int(labels[min(max(ci, 0), h - 1), min(max(cj, 0), w - 1)])
        if area > 0:
            polys.setdefault(lab, []).insert(0, ring)
        else:
            holes.append((lab, ring))
    for lab, ring in holes:
        polys.setdefault(lab, []).append(ring)
    return [polys[k] for k in sorted(polys)]


# ---------------------------------------------------------------------- GeoJSON and GeoPackage features


def plan_features(
    problem: Any, plan: Any = None, regions: Sequence[Any] | None = None
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """The plan's vector features in the terrain's coordinates: (geometry, properties) pairs.

    What ``plan.geojson`` (reprojected) and ``plan.gpkg`` (as they are)
    hold; see :func:`plan_geojson` for the kinds and their properties.

    Parameters
    ----------
    problem : Problem
    plan : Plan or None
        Without one, only the start, goal, landmarks and ``regions``.
    regions : sequence of VisibilityRegion or None
        Default: the plan's.

    Returns
    -------
    list of (dict, dict)
        GeoJSON geometries (coordinates [m], arrays allowed) and properties
        (``kind`` first).
    """
    t = problem.terrain
    feats: list[tuple[dict[str, Any], dict[str, Any]]] = []
    for kind, q in (("start", problem.q_start), ("goal", problem.q_goal)):
        feats.append(({"type": "Point", "coordinates": [q[0], q[1]]}, {"kind": kind, "theta_rad": q[2]}))
    for lm in problem.landmarks:
        x, y, z = lm.position(t)
        feats.append(({"type": "Point", "coordinates": [x, y, z]}, {"kind": "landmark", "name": lm.name}))
    regs = regions if regions is not None else (plan.regions if plan is not None else ())
    for reg in regs:
        feats.append(
            (
                {"type": "MultiPolygon", "coordinates": region_outlines(reg.mask, t.origin, t.resolution)},
                {"kind": "visibility_region", "landmark": reg.landmark.name, "cells": int(np.count_nonzero(reg.mask))},
            )
        )
    if plan is not None:
        path = plan.path
        feats.append(
            (
                {"type": "LineString", "coordinates": np.column_stack([path.x, path.y])},
                {
                    "kind": "path",
                    "cells": len(path),
                    "length_m": path.length,
                    "total_potential_m": path.total_potential,
                    "goal_uncertainty_m": path.goal_uncertainty,
                },
            )
        )
        for k, p in enumerate(path.portions):
            end = min(p.end + 1, len(path))  # include the first cell of the next portion: no gaps
            feats.append(
                (
                    {
                        "type": "LineString",
                        "coordinates": np.column_stack([path.x[p.start : end], path.y[p.start : end]]),
                    },
                    {
                        "kind": "portion",
                        "index": k,
                        "landmarks": sorted(p.landmarks),
                        "dead_reckoning": bool(p.dead_reckoning),
                    },
                )
            )
        tr = plan.trajectory
        feats.append(
            (
                {"type": "LineString", "coordinates": np.column_stack([tr.x, tr.y])},
                {"kind": "trajectory", "configurations": len(tr), "cost_m": tr.cost},
            )
        )
    return feats


def plan_geojson(problem: Any, plan: Any = None, regions: Sequence[Any] | None = None) -> dict[str, Any]:
    """``plan.geojson`` (RFC 7946): start, goal, landmarks, visibility regions, path (and portions), trajectory.

    Features, each with ``properties.kind``: ``"start"``, ``"goal"`` (Point,
    ``theta_rad``); ``"landmark"`` (Point with z, ``name``);
    ``"visibility_region"`` (MultiPolygon of cell outlines, ``landmark``,
    ``cells``); ``"path"`` (LineString, ``cells``, ``length_m``,
    ``total_potential_m``, ``goal_uncertainty_m``); ``"portion"``
    (LineString, ``index``, ``landmarks``, ``dead_reckoning``);
    ``"trajectory"`` (LineString, ``configurations``, ``cost_m``).

    Coordinates are WGS 84 longitude, latitude [deg] when the terrain's CRS
    is on the Earth (reprojected by GDAL), else the terrain's own [m]; the
    top-level member ``"roughnav_frame"`` says which
    (:func:`roughnav.io.gis.geojson_frame`). There is no ``"crs"`` member:
    RFC 7946 removed it.
    """
    from roughnav.io.gis import GEOJSON_FRAME_MEMBER, geojson_frame

    feats = plan_features(problem, plan, regions)
    geoms, frame = geojson_frame(problem.terrain, [g for g, _ in feats])
    return {
        "type": "FeatureCollection",
        GEOJSON_FRAME_MEMBER: frame,
        "features": [{"type": "Feature", "properties": props, "geometry": g} for g, (_, props) in zip(geoms, feats)],
    }


# ---------------------------------------------------------------------- everything at once


# ---------------------------------------------------------------------- the registry of output formats


#: The optional groups of outputs (:attr:`OutputOptions.extras`): the GeoTIFF layers, the Nav2 map.
EXTRAS = ("layers", "nav2")


@dataclass(frozen=True)
class OutputOptions:
    """How the optional outputs are made.

    Attributes
    ----------
    extras : frozenset of str
        Optional groups to write too (:data:`EXTRAS`): ``"layers"``
        (``layers.tif``, ``visibility.tif``), ``"nav2"`` (``costmap.pgm``,
        ``costmap.yaml``).
    frame_id : str
        ``frame_id`` of the pose lists (the frame of the Nav2 map).
    speed : float
        Speed [m/s] along the arcs that times the pose lists.
    turn_rate : float
        Turn rate [rad/s] of a turn on the spot that times the pose lists.
    """

    extras: frozenset[str] = frozenset()
    frame_id: str = DEFAULT_FRAME_ID
    speed: float = DEFAULT_SPEED
    turn_rate: float = DEFAULT_TURN_RATE

    def __post_init__(self) -> None:
        unknown = sorted(set(self.extras) - set(EXTRAS))
        if unknown:
            raise InputError(f"unknown output group(s) {unknown}; expected some of {list(EXTRAS)}")
        check_pose_settings(self.frame_id, self.speed, self.turn_rate)
        object.__setattr__(self, "extras", frozenset(self.extras))


@dataclass(frozen=True)
class PlanOutputs:
    """What the output writers read: a problem and what was planned for it.

    Attributes
    ----------
    problem : Problem
    plan : Plan or None
        The planning result (None when only figures of partial results are drawn).
    costmap : CostMap or None
    regions : sequence of VisibilityRegion or None
    path : Path or None
    trajectory : Trajectory or None
    timings : bool
        Include wall-clock timings in ``plan.json``.
    options : OutputOptions
        The optional outputs and the settings of the pose lists.
    wavefront : Wavefront or None
        The propagation of a plan that found no path (drawn in ``wavefront.png``).
    """

    problem: Any
    plan: Any = None
    costmap: Any = None
    regions: Any = None
    path: Any = None
    trajectory: Any = None
    timings: bool = True
    options: OutputOptions = OutputOptions()
    wavefront: Any = None

    @classmethod
    def of_plan(
        cls, problem: Any, plan: Any, *, timings: bool = True, options: OutputOptions | None = None
    ) -> PlanOutputs:
        """The outputs of a full planning result (its cost map, regions, path and trajectory)."""
        opts = options if options is not None else OutputOptions()
        return cls(problem, plan, plan.costmap, plan.regions, plan.path, plan.trajectory, timings, opts)


@dataclass(frozen=True)
class OutputFormat:
    """One output file: its name and its writer.

    Attributes
    ----------
    name : str
        File name inside the output folder.
    kind : {"document", "figure"}
        A document writer returns the file's content; a figure writer draws
        into the file name it is given.
    write : callable
        ``write(outputs) -> str | bytes | ByName`` (document; a
        :class:`~roughnav.io.atomic.ByName` for a library that writes to a
        file name) or ``write(outputs, path) -> None`` (figure).
    applies : callable
        ``applies(outputs) -> bool``: whether the file is written for these
        outputs (e.g. no path figure without a path).
    """

    name: str
    kind: str
    write: Callable[..., Any]
    applies: Callable[[PlanOutputs], bool]


#: Every registered output format, in the order they are written (``plan.json`` always last of the documents).
FORMATS: list[OutputFormat] = []


def _always(outputs: PlanOutputs) -> bool:
    return True


def register_output(
    name: str, *, kind: str = "document", applies: Callable[[PlanOutputs], bool] = _always
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Register a writer of the output file ``name`` (a decorator).

    Parameters
    ----------
    name : str
        File name inside the output folder (unique).
    kind : {"document", "figure"}
        ``"document"``: the writer takes a :class:`PlanOutputs` and returns
        the file's content (str, bytes, or a :class:`~roughnav.io.atomic.ByName`
        that writes the file from its name), written by :func:`write_outputs`.
        ``"figure"``: the writer takes a :class:`PlanOutputs` and a file name
        and draws into it, called by :func:`write_figures`.
    applies : callable
        ``applies(outputs) -> bool``: whether the file is written (default:
        always).

    Returns
    -------
    callable
        The decorator (it returns the writer unchanged).
    """
    if kind not in ("document", "figure"):
        raise ValueError(f"kind must be 'document' or 'figure', got {kind!r}")
    if any(f.name == name for f in FORMATS):
        raise ValueError(f"an output named {name!r} is already registered")

    def decorate(write: Callable[..., Any]) -> Callable[..., Any]:
        FORMATS.append(OutputFormat(name, kind, write, applies))
        return write

    return decorate


@register_output("path.csv")
def _write_path_csv(o: PlanOutputs) -> str:
    return path_csv(o.plan.path)


@register_output("trajectory.csv")
def _write_trajectory_csv(o: PlanOutputs) -> str:
    return trajectory_csv(o.plan.trajectory)


@register_output("plan.geojson")
def _write_plan_geojson(o: PlanOutputs) -> str:
    return dumps_json(plan_geojson(o.problem, o.plan))


@register_output("plan.gpkg")
def _write_plan_gpkg(o: PlanOutputs) -> ByName:
    from roughnav.io.gis import write_geopackage

    feats = plan_features(o.problem, o.plan)
    return ByName(lambda p: write_geopackage(p, o.problem.terrain, feats))


def _pose_list(o: PlanOutputs) -> dict[str, Any]:
    from roughnav.io.ros import path_message

    opts = o.options
    return path_message(o.plan.trajectory, frame_id=opts.frame_id, speed=opts.speed, turn_rate=opts.turn_rate)


def _pose_comments(o: PlanOutputs) -> list[str]:
    opts = o.options
    return [
        "nav_msgs/msg/Path of a roughnav trajectory: body pose (middle axle frame), REP 103 quaternions (x, y, z, w)",
        f"stamps at {opts.speed:g} m/s along the arcs and {opts.turn_rate:g} rad/s in turns on the spot; "
        f"crs of frame {opts.frame_id!r}: {o.problem.terrain.crs or 'none (local metres)'}",
    ]


@register_output("trajectory_poses.yaml")
def _write_poses_yaml(o: PlanOutputs) -> str:
    from roughnav.io.ros import path_yaml

    return path_yaml(_pose_list(o), _pose_comments(o))


@register_output("trajectory_poses.json")
def _write_poses_json(o: PlanOutputs) -> str:
    return dumps_json(_pose_list(o))


def _wants(group: str) -> Callable[[PlanOutputs], bool]:
    return lambda o: group in o.options.extras and o.costmap is not None


@register_output("layers.tif", applies=_wants("layers"))
def _write_layers(o: PlanOutputs) -> ByName:
    from roughnav.io.gis import write_layers

    return ByName(lambda p: write_layers(p, o.problem.terrain, o.costmap))


@register_output("visibility.tif", applies=lambda o: _wants("layers")(o) and bool(o.regions))
def _write_visibility(o: PlanOutputs) -> ByName:
    from roughnav.io.gis import write_visibility

    return ByName(lambda p: write_visibility(p, o.problem.terrain, o.regions))


@register_output("costmap.pgm", applies=_wants("nav2"))
def _write_costmap_pgm(o: PlanOutputs) -> bytes:
    from roughnav.io.ros import costmap_pgm

    return costmap_pgm(o.problem.terrain, o.costmap)


@register_output("costmap.yaml", applies=_wants("nav2"))
def _write_costmap_yaml(o: PlanOutputs) -> str:
    from roughnav.io.ros import costmap_yaml

    return costmap_yaml(o.problem.terrain, o.costmap, "costmap.pgm")


@register_output("plan.json")
def _write_plan_json(o: PlanOutputs) -> str:
    return dumps_json(plan_document(o.problem, o.plan, timings=o.timings))


def write_outputs(
    out_dir: str | PathLike[str],
    problem: Any,
    plan: Any,
    *,
    timings: bool = True,
    options: OutputOptions | None = None,
) -> list[str]:
    """Write every registered document that applies (``path.csv`` ... ``plan.json``; docs/outputs.md lists them).

    Parameters
    ----------
    out_dir : path-like
        Output folder; created when missing.
    problem : Problem
    plan : Plan
    timings : bool
        Include wall-clock timings [s] in ``plan.json``.
    options : OutputOptions or None
        Optional outputs (``layers``, ``nav2``) and the pose lists' frame,
        speed [m/s] and turn rate [rad/s]; default :class:`OutputOptions()`.

    Returns
    -------
    list of str
        The file names written, in order.

    Notes
    -----
    Every document is built in memory first and written to a temporary
    file in ``out_dir``; only when all are on disk are they renamed over
    their destinations (``plan.json`` last), by
    :func:`roughnav.io.atomic.write_files`. An error or an interruption
    (SIGINT) before that leaves the folder as it was.
    """
    out = FsPath(os.fspath(out_dir))
    make_folder(out)  # not after an abort: a staging folder removed by its clean-up stays removed
    outputs = PlanOutputs.of_plan(problem, plan, timings=timings, options=options)
    docs = [(f.name, f.write(outputs)) for f in FORMATS if f.kind == "document" and f.applies(outputs)]
    docs.sort(key=lambda doc: doc[0] == "plan.json")  # the file that says the set is complete goes last
    write_files([(out / name, text) for name, text in docs])
    return [name for name, _ in docs]


def output_names() -> tuple[str, ...]:
    """The names (and ``fnmatch`` patterns) of every file a roughnav command writes into an output folder.

    Returns
    -------
    tuple of str
        The registered documents and figures, ``roughnav demo``'s ``wavefronts.png`` and ``roughnav simulate``'s files.
    """
    return (*(f.name for f in FORMATS), "wavefronts.png", "simulate.json", "simulate_*.png")


def write_figures(out_dir: str | PathLike[str], outputs: PlanOutputs) -> list[str]:
    """Draw every registered figure that applies into ``out_dir``, each file atomically.

    Parameters
    ----------
    out_dir : path-like
        Output folder (must exist).
    outputs : PlanOutputs
        The problem and what was planned (parts may be None).

    Returns
    -------
    list of str
        The file names written, in order.
    """
    out = FsPath(os.fspath(out_dir))
    written: list[str] = []
    for f in FORMATS:
        if f.kind == "figure" and f.applies(outputs):
            with atomic_path(out / f.name) as tmp:
                f.write(outputs, tmp)
            written.append(f.name)
    return written


# ---------------------------------------------------------------------- the figure set


def _plotting() -> Any:
    """The plotting package (imported late: it loads matplotlib)."""
    from roughnav import plotting

    return plotting


def _has_plot(name: str) -> bool:
    return hasattr(_plotting(), name)


def _title(o: PlanOutputs) -> str:
    return o.problem.name or FsPath(o.problem.source).stem


@register_output("terrain.png", kind="figure")
def _fig_terrain(o: PlanOutputs, p: FsPath) -> None:
    _plotting().plot_terrain(o.problem.terrain, p, title=f"{_title(o)}: terrain")


@register_output("costmap.png", kind="figure", applies=lambda o: o.costmap is not None)
def _fig_costmap(o: PlanOutputs, p: FsPath) -> None:
    _plotting().plot_cost_map(o.costmap, o.problem.terrain, p)


@register_output(
    "visibility.png", kind="figure", applies=lambda o: bool(o.regions) and _has_plot("plot_visibility_regions")
)
def _fig_visibility(o: PlanOutputs, p: FsPath) -> None:
    _plotting().plot_visibility_regions(o.problem.terrain, o.regions, p)


@register_output("path.png", kind="figure", applies=lambda o: o.path is not None and _has_plot("plot_path"))
def _fig_path(o: PlanOutputs, p: FsPath) -> None:
    pr = o.problem
    _plotting().plot_path(o.path, pr.terrain, o.regions, p, start=pr.q_start, goal=pr.q_goal)


@register_output(
    "path_uncertainty.png", kind="figure", applies=lambda o: o.path is not None and _has_plot("plot_path_uncertainty")
)
def _fig_path_uncertainty(o: PlanOutputs, p: FsPath) -> None:
    names = [lm.name for lm in o.problem.landmarks]
    _plotting().plot_path_uncertainty(o.path, o.problem.uncertainty, p, landmark_names=names, trajectory=o.trajectory)


@register_output(
    "trajectory.png", kind="figure", applies=lambda o: o.trajectory is not None and _has_plot("plot_trajectory")
)
def _fig_trajectory(o: PlanOutputs, p: FsPath) -> None:
    _plotting().plot_trajectory(o.trajectory, o.problem.terrain, p, path=o.path, regions=o.regions)


@register_output(
    "planning_areas.png",
    kind="figure",
    applies=lambda o: (
        o.trajectory is not None and bool(getattr(o.trajectory, "areas", ())) and _has_plot("plot_planning_areas")
    ),
)
def _fig_planning_areas(o: PlanOutputs, p: FsPath) -> None:
    _plotting().plot_planning_areas(o.trajectory, o.problem.terrain, p, path=o.path, regions=o.regions)


@register_output("wavefront.png", kind="figure", applies=lambda o: o.path is None and o.wavefront is not None)
def _fig_wavefront(o: PlanOutputs, p: FsPath) -> None:
    pr = o.problem
    _plotting().plot_wavefront(
        o.wavefront,
        pr.terrain,
        p,
        regions=o.regions or (),
        landmarks=pr.landmarks,
        start=pr.q_start,
        goal=pr.q_goal,
        uncertainty=pr.uncertainty,
        title=f"{_title(o)}: "
        + (f"no path ({o.wavefront.reason})" if o.wavefront.path is None else "a path, but no trajectory along it"),
    )


@register_output("plan.html", kind="figure", applies=lambda o: o.trajectory is not None)
def _fig_plan_html(o: PlanOutputs, p: FsPath) -> None:
    from roughnav.plotting.viewer import write_plan_html

    write_plan_html(p, o, title=_title(o))
