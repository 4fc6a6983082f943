"""Problem: what a planning request is; reading and checking problem files.

A problem file is TOML. Every key carries its unit in its name (``_m``
metres, ``_deg`` degrees, ``_m_per_m`` metres per metre, ``_s`` seconds,
``_per_m`` 1/m); the library works in metres and radians, so degrees are
converted on reading and back on writing (:meth:`Problem.to_dict`).

Tables (see ``docs/problem-format.md`` for the annotated example):

``[terrain]``
    ``source`` (a file path relative to the problem file, or
    ``"builtin:<name>"``), ``resolution_m``, ``origin_m``, ``z_scale``,
    ``band``, ``crs``, ``row_order``, ``crop_m``, ``resample_m``.
``[robot]``
    Overrides of the :class:`~roughnav.robot.three_axle.robot.Robot` defaults.
``[[landmarks]]``
    ``name``, ``x_m``, ``y_m`` (or ``lon_deg``, ``lat_deg``) and either
    ``z_m`` (absolute height) or ``height_m`` (above the terrain).
``[sensor]``, ``[cost]``, ``[uncertainty]``, ``[lattice]``
    Overrides of :class:`~roughnav.sensing.visibility.SensorParams`,
    :class:`~roughnav.cost.costmap.CostParams`,
    :class:`~roughnav.sensing.uncertainty.UncertaintyParams`,
    :class:`~roughnav.planning.trajectory.lattice.LatticeParams`.
``[start]``, ``[goal]``
    ``x_m``, ``y_m`` (or ``lon_deg``, ``lat_deg``), ``theta_deg``.

Positions: ``x_m``/``y_m`` are map coordinates in the terrain's metric CRS
(after any reprojection on load); ``lon_deg``/``lat_deg`` are geographic
coordinates on the datum of that CRS (WGS 84 for a UTM zone chosen for an
EPSG:4326 file), converted with :func:`roughnav.terrain.georef.lonlat_to_xy`.
``[planner]``
    ``mode`` (``"exact"`` or ``"paper"``), ``heuristic``, ``max_labels``.

The mapping of each key to its dataclass field, unit and admissible range is
:data:`TABLES`; for the parameter tables it is generated from the field
metadata (:func:`roughnav.params.param`), and the key tables of
``docs/problem-format.md`` are generated from it (regenerate them with
``python -m roughnav.io.docgen``). Every mistake raises
:class:`ProblemError`, which names the file, the table, the key, the value
and what was expected; an unknown key gets a "did you mean" suggestion, and
a key that has moved (:data:`MOVED_KEYS`, e.g. ``[robot] sensor_height_m``)
names its replacement.

Security: TOML is data only (no code is evaluated); terrain paths are
resolved relative to the problem file's directory; elevation files are read
without pickle.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import math
import os
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from roughnav.cost.costmap import CostParams
from roughnav.errors import InputError
from roughnav.io.files import read_regular
from roughnav.params import ParamInfo, info, param
from roughnav.planning.trajectory.lattice import LatticeParams
from roughnav.robot.three_axle.robot import Robot
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams
from roughnav.terrain.grid import Terrain

__all__ = [
    "BUILTIN_TERRAINS",
    "MOVED_KEYS",
    "TABLES",
    "Key",
    "PlannerSettings",
    "Problem",
    "ProblemError",
    "TerrainSpec",
    "builtin_terrain",
    "keys_markdown",
]

_MISSING: Any = object()

#: Largest problem file read [bytes]; a problem file is a few kB of TOML.
_MAX_PROBLEM_BYTES = 4 * 2**20


class ProblemError(InputError):
    """A mistake in a planning problem, with where it is and what was expected.

    Parameters
    ----------
    message : str
        What is wrong (without the location; it is prefixed).
    file : str, optional
        The problem file (``"<dict>"`` for a problem built in memory).
    table : str, optional
        TOML table, e.g. ``"cost"`` or ``"landmarks[1]"``.
    key : str, optional
        Key in that table, e.g. ``"slope_max_deg"``.
    value : object, optional
        The offending value.
    expected : str, optional
        What was expected instead.

    Examples
    --------
    >>> str(ProblemError("out of range", file="p.toml", table="cost", key="slope_max_deg", value=95,
    ...                  expected="an angle in (0, 90) degrees"))
    'p.toml: [cost] slope_max_deg = 95: out of range; expected an angle in (0, 90) degrees'
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        table: str | None = None,
        key: str | None = None,
        value: Any = _MISSING,
        expected: str | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.table = table
        self.key = key
        self.value = None if value is _MISSING else value
        self.has_value = value is not _MISSING
        self.expected = expected
        super().__init__(self._text(value))

    def _text(self, value: Any) -> str:
        where = []
        if self.file:
            where.append(f"{self.file}:")
        loc = ""
        if self.table:
            loc = f"[{self.table}]"
        if self.key:
            loc = f"{loc} {self.key}" if loc else self.key
        if value is not _MISSING and self.key:
            loc += f" = {_show(value)}"
        if loc:
            where.append(loc + ":")
        text = " ".join(where + [self.message])
        if self.expected:
            text += f"; expected {self.expected}"
        return text

    def __reduce__(self) -> tuple[Any, ...]:
        return (
            _rebuild_problem_error,
            (
                self.message,
                self.file,
                self.table,
                self.key,
                self.value if self.has_value else _MISSING_TOKEN,
                self.expected,
            ),
        )


_MISSING_TOKEN = "__roughnav_missing__"


def _rebuild_problem_error(message: str, file: Any, table: Any, key: Any, value: Any, expected: Any) -> ProblemError:
    return ProblemError(
        message,
        file=file,
        table=table,
        key=key,
        value=_MISSING if value == _MISSING_TOKEN else value,
        expected=expected,
    )


def _show(value: Any) -> str:
    """A short TOML-like rendering of a value for messages."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace('"', '\\"') + '"'
    if isinstance(value, dict):
        return "{...}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


# ---------------------------------------------------------------------- key specifications


@dataclass(frozen=True)
class Key:
    """One key of a problem-file table and the dataclass field it sets.

    The keys of the parameter tables are generated from the field metadata
    (:func:`roughnav.params.param`); those of ``[terrain]``,
    ``[[landmarks]]``, ``[start]``, ``[goal]`` and the top level are listed
    here.

    Attributes
    ----------
    name : str
        The TOML key (unit suffix included).
    field : str
        The dataclass field (or, for grouped keys, ``"field[i]"``: element i
        of a tuple field).
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"floats"`` (a list of
        numbers) or ``"xy"`` (a pair of numbers).
    unit : str
        Unit of the TOML value as written in the docs (``"m"``, ``"deg"``...;
        ``""`` for a pure number).
    scale : float
        Library value = TOML value × scale (π/180 for degrees).
    doc : str
        One-line description.
    info : ParamInfo
        Admissible range (in the TOML unit) and choices, checked on reading.
    """

    name: str
    field: str
    kind: str
    unit: str
    scale: float
    doc: str
    info: ParamInfo

    @classmethod
    def of(cls, info: ParamInfo, field: str) -> Key:
        """The key described by a field's (or a tuple element's) :class:`ParamInfo`."""
        return cls(info.key, field, info.kind, info.file_unit, info.scale, info.doc, info)


def _k(name: str, fld: str, doc: str, unit: str = "m", kind: str = "float", **bounds: Any) -> Key:
    return Key.of(ParamInfo(unit, doc, name, kind, **bounds), fld)


def _param_keys(cls: type) -> tuple[Key, ...]:
    """The keys of a parameter dataclass, in field order, from the field metadata."""
    keys: list[Key] = []
    for f in dataclasses.fields(cls):
        meta = info(f)
        if meta is None:
            continue
        if meta.parts:
            keys.extend(Key.of(p, f"{f.name}[{i}]") for i, p in enumerate(meta.parts))
        elif meta.key:
            keys.append(Key.of(meta, f.name))
    return tuple(keys)


_TERRAIN_KEYS = (
    _k(
        "source",
        "source",
        "elevation file (.npy .npz .asc .pgm, or any raster GDAL reads: .tif .vrt .img .cub .png ...), "
        'relative to the problem file, or "builtin:<name>"',
        "",
        "str",
    ),
    _k(
        "resolution_m",
        "resolution",
        "cell size; required for files without one (.npy, .pgm, heightmaps), must equal a file's own, "
        "the target cell size of a file reprojected on load",
        ge=1e-4,
        le=1e5,
    ),
    _k(
        "origin_m",
        "origin",
        "world position [x, y] of the centre of cell (0, 0) of a file without CRS (a file with a CRS keeps its own)",
        kind="xy",
        ge=-1e9,
        le=1e9,
    ),
    _k(
        "z_scale",
        "z_scale",
        "multiplies every elevation value (after the band's scale and offset)",
        "m per stored unit",
        gt=0,
        le=1e4,
    ),
    _k("band", "band", "band read from a multi-band raster (1 = the first)", "", "int", ge=1, le=65535),
    _k(
        "crs",
        "crs",
        'metric CRS ("EPSG:32617", PROJ or WKT) a file in degrees or another CRS is reprojected to '
        "(default: the UTM zone of the map centre, or an azimuthal equidistant projection off Earth); "
        "declares the CRS of a file without one",
        "",
        "str",
    ),
    _k(
        "row_order",
        "row_order",
        'edge of row 0 of a .npy array: "south" (default, as roughnav writes) or "north" (rasterio read(1))',
        "",
        "str",
        choices=("south", "north"),
    ),
    _k(
        "crop_m",
        "crop",
        "[xmin, xmax, ymin, ymax]: keep the cells whose centres lie inside",
        kind="floats",
        ge=-1e9,
        le=1e9,
    ),
    _k("resample_m", "resample", "resample (bilinear) to this cell size after cropping", ge=1e-4, le=1e5),
)

_LONLAT_KEYS = (
    _k("lon_deg", "lon", "longitude on the terrain CRS's datum (instead of x_m, y_m)", "rad", ge=-180, le=360),
    _k("lat_deg", "lat", "latitude on the terrain CRS's datum (instead of x_m, y_m)", "rad", ge=-90, le=90),
)

_LANDMARK_KEYS = (
    _k("name", "name", "name used in messages, figures and outputs (unique)", "", "str"),
    _k("x_m", "x", "horizontal position (map coordinates of the terrain's CRS)", ge=-1e9, le=1e9),
    _k("y_m", "y", "horizontal position (map coordinates of the terrain's CRS)", ge=-1e9, le=1e9),
    *_LONLAT_KEYS,
    _k("z_m", "z", "absolute height (give z_m or height_m, not both)", ge=-1e6, le=1e6),
    _k("height_m", "height", "height above the terrain at (x, y) (default 0)", ge=0, le=1e4),
)

_POSE_KEYS = (
    _k("x_m", "x", "position (map coordinates of the terrain's CRS)", ge=-1e9, le=1e9),
    _k("y_m", "y", "position (map coordinates of the terrain's CRS)", ge=-1e9, le=1e9),
    *_LONLAT_KEYS,
    _k("theta_deg", "theta", "heading, counter-clockwise from +x (grid east; default 0)", "rad", ge=-3600, le=3600),
)

_TOP_KEYS = (
    _k("name", "name", "short name of the problem", "", "str"),
    _k("description", "description", "what the problem shows", "", "str"),
)

# ---------------------------------------------------------------------- settings and terrain spec


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of :func:`roughnav.planning.pipeline.plan` that are not stage parameters.

    Parameters
    ----------
    mode : {"exact", "paper"}
        Path-planning mode.
    heuristic : bool
        A* ordering of the propagation.
    max_labels : int or None
        Label budget of the propagation (None: unbounded).
    replan_rounds : int
        Rounds of replanning when the trajectory's realized uncertainty
        breaks the bounds (0: none).
    """

    mode: str = param(
        "exact",
        unit="",
        doc='path-planning mode: "exact" (Pareto labels) or "paper" (one node per cell)',
        choices=("exact", "paper"),
    )
    heuristic: bool = param(True, unit="", doc="A* ordering of the propagation (same result in exact mode)")
    max_labels: int | None = param(
        None, unit="", doc="label budget of the propagation (default: none)", kind="int", ge=1, le=1e12
    )
    replan_rounds: int = param(
        3,
        unit="",
        doc="replanning rounds when the trajectory's realized uncertainty breaks the bounds",
        kind="int",
        ge=0,
        le=100,
    )

    def __post_init__(self) -> None:
        if self.mode not in ("exact", "paper"):
            raise ValueError(f"mode must be 'exact' or 'paper', got {self.mode!r}")
        if self.max_labels is not None and (int(self.max_labels) != self.max_labels or self.max_labels < 1):
            raise ValueError(f"max_labels must be a positive integer or None, got {self.max_labels!r}")


@dataclass(frozen=True)
class TerrainSpec:
    """How the terrain of a problem was obtained (the resolved ``[terrain]`` table).

    Parameters
    ----------
    source : str
        As written in the file (a path or ``"builtin:<name>"``).
    path : str or None
        Absolute path of the elevation file (None for a built-in terrain).
    resolution, origin, z_scale, crop, resample, band, crs, row_order
        The ``[terrain]`` options (None: not given).
    reprojected : str or None
        How the file was reprojected on load (source and target CRS, cell
        size), None when it was not.
    """

    source: str
    path: str | None = None
    resolution: float | None = None
    origin: tuple[float, float] | None = None
    z_scale: float = 1.0
    crop: tuple[float, float, float, float] | None = None
    resample: float | None = None
    band: int | None = None
    crs: str | None = None
    row_order: str | None = None
    reprojected: str | None = None


#: Keys that have moved: (table, old key) -> what replaces it. The sensor is one
#: ``[sensor]`` table: its mount on the chassis, one height (over the chassis' reference
#: point; the path step adds the chassis' reference height over the ground), range, head limits.
MOVED_KEYS: dict[tuple[str, str], str] = {
    ("robot", "sensor_height_m"): "[sensor] mount_height_m (the head above the middle axle)",
    ("robot", "sensor_x_m"): "[sensor] mount_x_m",
    ("robot", "sensor_y_m"): "[sensor] mount_y_m",
    ("robot", "sensor_pan_limit_deg"): "[sensor] pan_limit_deg",
    ("robot", "sensor_tilt_min_deg"): "[sensor] tilt_min_deg",
    ("robot", "sensor_tilt_max_deg"): "[sensor] tilt_max_deg",
    ("sensor", "mast_height_m"): (
        "[sensor] mount_height_m (one sensor height: the head above the chassis' reference point, "
        "e.g. the middle axle; over the fitted ground the path step adds the chassis' reference height, "
        "the wheel radius)"
    ),
}

_ROBOT_KEYS = _param_keys(Robot)
_SENSOR_KEYS = _param_keys(SensorParams)
_COST_KEYS = _param_keys(CostParams)
_UNCERTAINTY_KEYS = _param_keys(UncertaintyParams)
_LATTICE_KEYS = _param_keys(LatticeParams)
_PLANNER_KEYS = _param_keys(PlannerSettings)

#: Every table of a problem file: TOML table name -> its keys (``""``: top level).
TABLES: dict[str, tuple[Key, ...]] = {
    "": _TOP_KEYS,
    "terrain": _TERRAIN_KEYS,
    "robot": _ROBOT_KEYS,
    "landmarks": _LANDMARK_KEYS,
    "sensor": _SENSOR_KEYS,
    "cost": _COST_KEYS,
    "uncertainty": _UNCERTAINTY_KEYS,
    "lattice": _LATTICE_KEYS,
    "start": _POSE_KEYS,
    "goal": _POSE_KEYS,
    "planner": _PLANNER_KEYS,
}

_TABLE_ORDER = ("terrain", "robot", "landmarks", "sensor", "cost", "uncertainty", "lattice", "start", "goal", "planner")


# ---------------------------------------------------------------------- built-in terrains


def _builtin_two_landmarks() -> Terrain:
    from roughnav.io.builtin import two_landmarks

    return two_landmarks().terrain


def _builtin_jacksboro() -> Terrain:
    from roughnav.terrain.realdata import jacksboro

    return jacksboro().terrain


_BUILTIN_TERRAINS: dict[str, Callable[[], Terrain]] = {
    "two_landmarks": _builtin_two_landmarks,
    "jacksboro": _builtin_jacksboro,
}

#: Names accepted by ``source = "builtin:<name>"``.
BUILTIN_TERRAINS: tuple[str, ...] = tuple(sorted(_BUILTIN_TERRAINS))


def builtin_terrain(name: str) -> Terrain:
    """The built-in terrain ``name`` (see :data:`BUILTIN_TERRAINS`).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the known ones).
    """
    try:
        build = _BUILTIN_TERRAINS[name]
    except KeyError:
        raise ValueError(f"unknown built-in terrain {name!r}; known: {', '.join(BUILTIN_TERRAINS)}") from None
    return build()


# ---------------------------------------------------------------------- the problem


@dataclass(frozen=True, eq=False)
class Problem:
    """A planning request: terrain, robot, landmarks, start, goal and every parameter.

    Build one with :meth:`load` (a TOML file) or :meth:`from_dict`; both
    check everything and raise :class:`ProblemError` on the first mistake.

    Attributes
    ----------
    terrain : Terrain
        The elevation grid, after the ``[terrain]`` options.
    robot : Robot
        The chassis (``[robot]``).
    landmarks : tuple of Landmark
        One per ``[[landmarks]]`` table, in file order.
    q_start, q_goal : tuple of float
        Start and goal configurations ``(x [m], y [m], θ [rad])``.
    cost, sensor, uncertainty, lattice, planner
        The ``[cost]``, ``[sensor]``, ``[uncertainty]``, ``[lattice]`` and
        ``[planner]`` tables: :class:`CostParams`, :class:`SensorParams`,
        :class:`UncertaintyParams`, :class:`LatticeParams`,
        :class:`PlannerSettings`.
    terrain_spec : TerrainSpec
        Where the terrain came from.
    source : str
        The problem file (absolute path) or ``"<dict>"``.
    name, description : str
    """

    terrain: Terrain
    robot: Robot
    landmarks: tuple[Landmark, ...]
    q_start: tuple[float, float, float]
    q_goal: tuple[float, float, float]
    cost: CostParams = CostParams()
    sensor: SensorParams = SensorParams()
    uncertainty: UncertaintyParams = UncertaintyParams()
    lattice: LatticeParams = LatticeParams()
    planner: PlannerSettings = PlannerSettings()
    terrain_spec: TerrainSpec = field(default_factory=lambda: TerrainSpec("<memory>"))
    source: str = "<dict>"
    name: str = ""
    description: str = ""

    # ------------------------------------------------------------------ reading
    @classmethod
    def load(cls, path: str | PathLike[str]) -> Problem:
        """Read and check a TOML problem file.

        Parameters
        ----------
        path : path-like
            The problem file; a relative terrain ``source`` is resolved
            against its directory.

        Returns
        -------
        Problem
            The checked problem, its terrain read.

        Raises
        ------
        ProblemError
            On a missing or unreadable file, a path that is not a regular
            file (directory, FIFO, device), a file over 4 MiB, text that is
            not UTF-8, a TOML syntax error, or any
            mistake in the content (naming table, key, value and what was
            expected).
        """
        p = FsPath(os.fspath(path))
        shown = str(p)
        try:
            raw = read_regular(p, _MAX_PROBLEM_BYTES, "a TOML problem file")
        except InputError as exc:
            why = str(exc).removeprefix(f"{shown}: ")
            if "more than the" in why:
                why = (
                    f"larger than {_MAX_PROBLEM_BYTES // 2**20} MiB (expected a TOML problem file; "
                    "the elevation belongs in its own file)"
                )
            raise ProblemError(why, file=shown) from None
        if raw.startswith(b"\xef\xbb\xbf"):  # a byte-order mark some editors write: not part of the text
            raw = raw[3:]
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ProblemError(
                f"not UTF-8 text at byte {exc.start} (expected a TOML problem file)", file=shown
            ) from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ProblemError(f"TOML syntax error: {exc}", file=shown) from None
        except RecursionError:
            why = "arrays or tables nested too deeply (expected a TOML problem file)"
            raise ProblemError(why, file=shown) from None
        return cls.from_dict(data, p.resolve().parent, source=shown)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], base_dir: str | PathLike[str] = ".", *, source: str = "<dict>") -> Problem:
        """Build and check a problem from a parsed TOML document.

        Parameters
        ----------
        d : mapping
            Tables as in a problem file (e.g. the output of
            :func:`tomllib.load`, or :meth:`to_dict`).
        base_dir : path-like
            Directory against which a relative terrain ``source`` is resolved.
        source : str
            Name of the document in error messages.

        Returns
        -------
        Problem
            The checked problem.

        Raises
        ------
        ProblemError
            On the first mistake (naming table, key, value and what was expected).
        """
        return _Reader(source, FsPath(os.fspath(base_dir))).problem(d)

    # ------------------------------------------------------------------ writing
    def to_dict(self) -> dict[str, Any]:
        """The resolved problem: every table and every key, defaults included, in file units.

        ``Problem.from_dict(p.to_dict(), base_dir)`` rebuilds the same
        problem (the terrain from its source). Options that were not given
        are None (JSON ``null``; :meth:`from_dict` reads None as "not
        given"). The ``[terrain]`` table is the request as written; the
        resulting grid is described by :meth:`terrain_info`.

        Returns
        -------
        dict
            Plain JSON/TOML-compatible values, tables in a fixed order.
        """
        spec = self.terrain_spec
        out: dict[str, Any] = {"name": self.name, "description": self.description}
        terrain: dict[str, Any] = {
            "source": spec.source,
            "resolution_m": spec.resolution,
            "origin_m": None if spec.origin is None else list(spec.origin),
            "z_scale": spec.z_scale,
            "crop_m": None if spec.crop is None else list(spec.crop),
            "resample_m": spec.resample,
        }
        # keys added with GDAL reading appear when given (the documents of earlier problems stay the same)
        for key, v in (("band", spec.band), ("crs", spec.crs), ("row_order", spec.row_order)):
            if v is not None:
                terrain[key] = v
        out["terrain"] = terrain
        out["robot"] = _table_values(_ROBOT_KEYS, self.robot)
        # a landmark is given by its absolute z_m or by its height_m above the terrain, never both
        out["landmarks"] = [
            {"name": lm.name, "x_m": lm.x, "y_m": lm.y, "z_m": lm.z, "height_m": lm.height if lm.z is None else None}
            for lm in self.landmarks
        ]
        out["sensor"] = _table_values(_SENSOR_KEYS, self.sensor)
        out["cost"] = _table_values(_COST_KEYS, self.cost)
        out["uncertainty"] = _table_values(_UNCERTAINTY_KEYS, self.uncertainty)
        out["lattice"] = _table_values(_LATTICE_KEYS, self.lattice)
        out["start"] = {"x_m": self.q_start[0], "y_m": self.q_start[1], "theta_deg": math.degrees(self.q_start[2])}
        out["goal"] = {"x_m": self.q_goal[0], "y_m": self.q_goal[1], "theta_deg": math.degrees(self.q_goal[2])}
        out["planner"] = _table_values(_PLANNER_KEYS, self.planner)
        return out

    # ------------------------------------------------------------------ using
    def plan(self, *, memory_limit_mb: float | None = None, time_limit_s: float | None = None) -> Any:
        """Plan this problem: :func:`roughnav.planning.pipeline.plan_problem` (path, then trajectory).

        Parameters
        ----------
        memory_limit_mb, time_limit_s : float, optional
            The memory bound [MiB] and the time limit of one stage [s], as for ``plan_problem``.

        Returns
        -------
        Plan
            The plan; a request with no plan raises ``NoPathError``, a bad one ``InputError``.
        """
        from roughnav.planning.pipeline import plan_problem

        return plan_problem(self, memory_limit_mb=memory_limit_mb, time_limit_s=time_limit_s)

    def simulate(self, runs: int = 200, *, seed: int = 0, workers: int = 1, params: Any = None) -> Any:
        """Execute the landmark-aware and the landmark-blind plan in simulation (:func:`roughnav.simulate`).

        Parameters
        ----------
        runs : int
            Monte Carlo runs per plan [runs].
        seed : int
            Seed of the first run.
        workers : int
            Processes [processes].
        params : SimParams, optional
            Execution model (noise, controller, goal tolerance in m); default ``SimParams()``.

        Returns
        -------
        Comparison
            Both Monte Carlos and both plans.
        """
        from roughnav.sim.problem import simulate_problem
        from roughnav.sim.simulate import SimParams

        return simulate_problem(self, runs=runs, seed=seed, workers=workers, params=params or SimParams())

    def terrain_info(self) -> dict[str, Any]:
        """Where the terrain came from and a fingerprint of it (for plan.json).

        Returns
        -------
        dict
            ``path`` (absolute file path or None), ``shape`` [rows, cols],
            ``resolution_m``, ``origin_m`` (centre of cell (0, 0)),
            ``extent_m`` [xmin, xmax, ymin, ymax] of the cell centres,
            ``crs``, ``known_fraction`` and ``sha256`` of the little-endian
            float64 elevation bytes.
        """
        t = self.terrain
        z = np.ascontiguousarray(t.elevation, dtype="<f8")
        return {
            "path": self.terrain_spec.path,
            "shape": [int(t.shape[0]), int(t.shape[1])],
            "resolution_m": t.resolution,
            "origin_m": [t.origin[0], t.origin[1]],
            "extent_m": [float(v) for v in t.extent],
            "crs": t.crs,
            "known_fraction": float(t.known.mean()),
            "sha256": hashlib.sha256(z.tobytes()).hexdigest(),
        }


def _table_values(keys: tuple[Key, ...], obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k in keys:
        name, idx = _field_index(k.field)
        v = getattr(obj, name)
        if idx is not None:
            v = v[idx]
        if v is None:
            out[k.name] = None
        elif k.kind == "floats":
            out[k.name] = [float(x) / k.scale for x in v]
        elif k.kind == "float":
            out[k.name] = float(v) / k.scale
        elif k.kind == "int":
            out[k.name] = int(v)
        else:
            out[k.name] = v
    return out


def _field_index(fld: str) -> tuple[str, int | None]:
    if fld.endswith("]"):
        name, idx = fld[:-1].split("[")
        return name, int(idx)
    return fld, None


# ---------------------------------------------------------------------- the reader


class _Reader:
    """Checks one document; every error names ``self.file``."""

    def __init__(self, file: str, base_dir: FsPath) -> None:
        self.file = file
        self.base_dir = base_dir

    def error(
        self,
        message: str,
        table: str | None = None,
        key: str | None = None,
        value: Any = _MISSING,
        expected: str | None = None,
    ) -> ProblemError:
        return ProblemError(message, file=self.file, table=table or None, key=key, value=value, expected=expected)

    # ---- generic helpers
    def table(self, d: Mapping[str, Any], name: str, required: bool = False) -> dict[str, Any]:
        if name not in d:
            if required:
                raise self.error(f"missing table [{name}]", expected=_TABLE_EXPECT.get(name))
            return {}
        t = d[name]
        if not isinstance(t, Mapping):
            raise self.error(
                "must be a table",
                key=name,
                value=t,
                expected=f"a [{name}] table" + (f" ({_TABLE_EXPECT[name]})" if name in _TABLE_EXPECT else ""),
            )
        return dict(t)

    def unknown(self, t: Mapping[str, Any], table: str, keys: tuple[Key, ...]) -> None:
        known = [k.name for k in keys]
        for key in t:
            if key not in known and (table, str(key)) in MOVED_KEYS:
                raise self.error(f"moved; use {MOVED_KEYS[table, str(key)]}", table, str(key))
            if key not in known:
                hint = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
                if key in _TABLE_ORDER or key in ("name", "description"):
                    # TOML puts every key after a [table] header into that table
                    msg = (
                        f"unknown key; {key!r} belongs at the top level or in its own [{key}] table, "
                        f"not under [{table.split('[')[0]}]"
                    )
                else:
                    msg = f"unknown key; did you mean {hint[0]!r}?" if hint else "unknown key"
                raise self.error(msg, table, str(key), expected="one of " + ", ".join(known))

    def value(self, table: str, k: Key, v: Any) -> Any:
        """Check the type and range of one value; return it in library units."""
        expect_unit = f" [{k.unit}]" if k.unit else ""
        if v is None:
            raise self.error("has no value", table, k.name, expected=_kind_text(k) + expect_unit)
        if k.kind == "str":
            if not isinstance(v, str):
                raise self.error("wrong type", table, k.name, v, "a string")
            choices = k.info.choices
            if choices and v not in choices:
                raise self.error("not a valid choice", table, k.name, v, "one of " + ", ".join(map(repr, choices)))
            return v
        if k.kind == "bool":
            if not isinstance(v, bool):
                raise self.error("wrong type", table, k.name, v, "true or false")
            return v
        if k.kind == "int":
            if isinstance(v, bool) or not isinstance(v, int):
                raise self.error("wrong type", table, k.name, v, "an integer")
            self.check_range(table, k, v, v)
            return v
        if k.kind in ("floats", "xy"):
            if not isinstance(v, list) or not v:
                raise self.error("wrong type", table, k.name, v, _kind_text(k) + expect_unit)
            out = [self.number(table, k, x, whole=v) for x in v]
            for x in out:
                self.check_range(table, k, x, v)
            if k.kind == "xy" and len(out) != 2:
                raise self.error("wrong length", table, k.name, v, "two numbers [x, y]" + expect_unit)
            if k.name == "crop_m" and len(out) != 4:
                raise self.error("wrong length", table, k.name, v, "four numbers [xmin, xmax, ymin, ymax] [m]")
            return tuple(x * k.scale for x in out)
        x = self.number(table, k, v)
        self.check_range(table, k, x, v)
        return x * k.scale

    def number(self, table: str, k: Key, v: Any, whole: Any = _MISSING) -> float:
        shown = v if whole is _MISSING else whole
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error("wrong type", table, k.name, shown, _kind_text(k) + (f" [{k.unit}]" if k.unit else ""))
        x = float(v)
        if not math.isfinite(x):
            raise self.error(
                "not a finite number", table, k.name, shown, "a finite number" + (f" [{k.unit}]" if k.unit else "")
            )
        return x

    def check_range(self, table: str, k: Key, x: float, shown: Any) -> None:
        if not k.info.admits(x):
            raise self.error("out of range", table, k.name, shown, k.info.expected_text())

    def values(self, t: Mapping[str, Any], table: str, keys: tuple[Key, ...]) -> dict[str, Any]:
        """Checked library values of the keys present, by TOML key."""
        self.unknown(t, table, keys)
        by_name = {k.name: k for k in keys}
        return {name: self.value(table, by_name[name], v) for name, v in t.items() if v is not None}

    def build(self, cls: type, table: str, keys: tuple[Key, ...], t: Mapping[str, Any], base: Any = None) -> Any:
        """A dataclass from the table's overrides, its ``__post_init__`` errors located."""
        vals = self.values(t, table, keys)
        base = cls() if base is None else base
        kwargs: dict[str, Any] = {}
        for k in keys:
            if k.name not in vals:
                continue
            name, idx = _field_index(k.field)
            if idx is None:
                kwargs[name] = vals[k.name]
            else:
                cur = list(kwargs.get(name, getattr(base, name)))
                cur[idx] = vals[k.name]
                kwargs[name] = tuple(cur)
        try:
            return dataclasses.replace(base, **kwargs)
        except (ValueError, TypeError) as exc:
            raise self.located(exc, table, keys, t) from None

    def located(self, exc: Exception, table: str, keys: tuple[Key, ...], t: Mapping[str, Any]) -> ProblemError:
        """A dataclass validation error, attributed to the TOML key whose field the message names."""
        msg = str(exc)
        best = None
        best_rank: tuple[int, int] | None = None
        for k in keys:
            pos = _mention(msg, _field_index(k.field)[0])
            if pos < 0:
                continue
            rank = (0 if k.name in t else 1, pos)  # a key the table sets, mentioned first
            if best_rank is None or rank < best_rank:
                best, best_rank = k, rank
        if best is None:
            return self.error(f"invalid: {msg}", table)
        return self.error(f"invalid: {msg}", table, best.name, t.get(best.name, _MISSING))

    # ---- the tables
    def problem(self, d: Mapping[str, Any]) -> Problem:
        if not isinstance(d, Mapping):
            raise self.error("the document must be a table of tables", expected="a TOML document")
        allowed = set(_TABLE_ORDER) | {k.name for k in _TOP_KEYS}
        for key in d:
            if key not in allowed:
                known = [t for t in _TABLE_ORDER] + ["name", "description"]
                hint = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
                raise self.error(
                    f"unknown table or key; did you mean {hint[0]!r}?" if hint else "unknown table or key",
                    key=str(key),
                    expected="one of the tables "
                    + ", ".join(f"[{t}]" for t in _TABLE_ORDER)
                    + " or the keys name, description",
                )
        name = self.top_string(d, "name")
        description = self.top_string(d, "description")
        terrain, spec = self.terrain(self.table(d, "terrain", required=True))
        robot = self.build(Robot, "robot", _ROBOT_KEYS, self.table(d, "robot"))
        sensor = self.build(SensorParams, "sensor", _SENSOR_KEYS, self.table(d, "sensor"))
        cost = self.build(CostParams, "cost", _COST_KEYS, self.table(d, "cost"))
        uncertainty = self.build(UncertaintyParams, "uncertainty", _UNCERTAINTY_KEYS, self.table(d, "uncertainty"))
        lattice = self.build(LatticeParams, "lattice", _LATTICE_KEYS, self.table(d, "lattice"))
        planner_t = self.table(d, "planner")
        planner = self.build(PlannerSettings, "planner", _PLANNER_KEYS, planner_t)
        self.relative_checks(d, terrain, cost, lattice)
        landmarks = self.landmarks(d.get("landmarks", []), terrain)
        q_start = self.pose(self.table(d, "start", required=True), "start", terrain)
        q_goal = self.pose(self.table(d, "goal", required=True), "goal", terrain)
        if math.hypot(q_goal[0] - q_start[0], q_goal[1] - q_start[1]) < terrain.resolution:
            raise self.error(
                "the goal lies within one cell of the start",
                "goal",
                "x_m",
                d["goal"].get("x_m"),
                f"a goal at least one cell ({terrain.resolution:g} m) away from the start",
            )
        return Problem(
            terrain,
            robot,
            landmarks,
            q_start,
            q_goal,
            cost,
            sensor,
            uncertainty,
            lattice,
            planner,
            spec,
            self.file,
            name,
            description,
        )

    def relative_checks(self, d: Mapping[str, Any], terrain: Terrain, cost: Any, lattice: Any) -> None:
        """The bounds relative to the map: the plane fit's disc at least a cell, one arc at most the map."""
        res, (lx, ly) = terrain.resolution, terrain.size
        checks = (
            # (refused, table, key, message, expected)
            (
                cost.r_cd < res * (1.0 - 1e-9),
                "cost",
                "r_cd_m",
                f"the disc CD is smaller than one cell ({res:g} m): no plane can be fitted",
                f"a number in [{res:g}, 1000] m (at least the terrain's cell size)",
            ),
            (
                lattice.step > max(lx, ly),
                "lattice",
                "step_m",
                f"one arc is longer than the map ({lx:g} m x {ly:g} m)",
                f"a number in [0.001, {max(lx, ly):g}] m (at most the longer side of the map)",
            ),
        )
        for refused, table, key, message, expected in checks:
            if refused:
                raise self.error(message, table, key, dict(d.get(table, {})).get(key, _MISSING), expected)

    def top_string(self, d: Mapping[str, Any], key: str) -> str:
        if key not in d:
            return ""
        v = d[key]
        if not isinstance(v, str):
            raise self.error("wrong type", None, key, v, "a string")
        return v

    def terrain(self, t: dict[str, Any]) -> tuple[Terrain, TerrainSpec]:
        table = "terrain"
        if "source" not in t:
            raise self.error(
                "missing key",
                table,
                "source",
                expected='an elevation file path or "builtin:<name>" (' + ", ".join(BUILTIN_TERRAINS) + ")",
            )
        vals = self.values(t, table, _TERRAIN_KEYS)
        source: str = vals["source"]
        res = vals.get("resolution_m")
        z_scale = vals.get("z_scale", 1.0)
        path: str | None = None
        reprojected: str | None = None
        if source.startswith("builtin:"):
            name = source[len("builtin:") :]
            if name not in _BUILTIN_TERRAINS:
                hint = difflib.get_close_matches(name, BUILTIN_TERRAINS, n=1, cutoff=0.5)
                raise self.error(
                    "unknown built-in terrain" + (f"; did you mean 'builtin:{hint[0]}'?" if hint else ""),
                    table,
                    "source",
                    source,
                    expected="one of " + ", ".join(f"'builtin:{n}'" for n in BUILTIN_TERRAINS),
                )
            for key in ("band", "crs", "row_order"):
                if key in vals:
                    raise self.error(
                        "a built-in terrain has one band in a local metric frame",
                        table,
                        key,
                        t[key],
                        "no band, crs or row_order with a built-in terrain",
                    )
            terrain = builtin_terrain(name)
            if z_scale != 1.0:
                terrain = terrain.with_elevation(terrain.elevation * z_scale)
            if res is not None:
                terrain = Terrain(terrain.elevation, res, terrain.origin, terrain.crs)
        else:
            if not source.strip():
                raise self.error("empty path", table, "source", source, "an elevation file path")
            if "\0" in source:  # os.stat's "embedded null byte" otherwise
                raise self.error("a name with a NUL byte", table, "source", source, "an elevation file path")
            p = FsPath(source)
            if not p.is_absolute():
                p = self.base_dir / p
            try:
                path = str(p.resolve())
            except (RuntimeError, OSError):  # a loop of symbolic links
                raise self.error("a loop of symbolic links", table, "source", source, "an elevation file") from None
            terrain, reprojected = self.read_terrain(p, vals, t)
        if "origin_m" in vals:
            ox, oy = vals["origin_m"]
            fx, fy = terrain.origin
            if terrain.crs is not None and max(abs(ox - fx), abs(oy - fy)) > 1e-9 * max(1.0, abs(fx), abs(fy)):
                raise self.error(
                    f"the file is georeferenced ({_short_crs(terrain.crs)}) and places the centre of cell (0, 0) "
                    f"at ({fx!r}, {fy!r}) m; moving it would misregister the map",
                    table,
                    "origin_m",
                    t["origin_m"],
                    "no origin_m for a file with a CRS (or the file's own origin)",
                )
            terrain = Terrain(terrain.elevation, terrain.resolution, vals["origin_m"], terrain.crs)
        crop = vals.get("crop_m")
        if crop is not None:
            xmin, xmax, ymin, ymax = crop
            if not (xmin < xmax and ymin < ymax):
                raise self.error(
                    "empty box",
                    table,
                    "crop_m",
                    t["crop_m"],
                    "[xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax",
                )
            try:
                terrain = terrain.crop(xmin, xmax, ymin, ymax)
            except ValueError as exc:
                raise self.error(
                    f"cannot crop: {exc}",
                    table,
                    "crop_m",
                    t["crop_m"],
                    f"a box overlapping the terrain (extent {_extent_text(terrain)})",
                ) from None
        resample = vals.get("resample_m")
        if resample is not None:
            cells = (terrain.size[0] / resample + 1.0) * (terrain.size[1] / resample + 1.0)
            if cells > _MAX_CELLS:
                raise self.error(
                    f"would make {cells:.3g} cells of the {terrain.size[0]:g} m x {terrain.size[1]:g} m map",
                    table,
                    "resample_m",
                    t["resample_m"],
                    f"a cell size >= {math.sqrt(terrain.size[0] * terrain.size[1] / _MAX_CELLS):.3g} m "
                    f"(at most {_MAX_CELLS:.0e} cells)",
                )
            try:
                terrain = terrain.resample(resample)
            except ValueError as exc:
                raise self.error(f"cannot resample: {exc}", table, "resample_m", t["resample_m"]) from None
        if not terrain.known.any():
            raise self.error(
                "the terrain has no known cell (all NaN)", table, "source", source, "an elevation grid with known cells"
            )
        z_max = float(np.max(np.abs(terrain.elevation[terrain.known])))
        if not z_max <= _MAX_ELEVATION:
            key = "z_scale" if "z_scale" in t else "source"
            raise self.error(
                f"elevations reach {z_max:.3g} m",
                table,
                key,
                t[key],
                f"elevations within ±{_MAX_ELEVATION:g} m" + (" (a smaller z_scale)" if key == "z_scale" else ""),
            )
        spec = TerrainSpec(
            source,
            path,
            res,
            vals.get("origin_m"),
            z_scale,
            crop,
            resample,
            vals.get("band"),
            vals.get("crs"),
            vals.get("row_order"),
            reprojected,
        )
        return terrain, spec

    def read_terrain(self, p: FsPath, vals: Mapping[str, Any], t: Mapping[str, Any]) -> tuple[Terrain, str | None]:
        """The terrain file with the ``[terrain]`` options; its errors attributed to the key they concern."""
        from roughnav.terrain.rasters import RasterError, read_raster_info

        try:
            terrain, info = read_raster_info(
                p,
                resolution=vals.get("resolution_m"),
                z_scale=vals.get("z_scale", 1.0),
                band=vals.get("band", 1),
                crs=vals.get("crs"),
                row_order=vals.get("row_order"),
            )
        except RasterError as exc:
            key = _RASTER_KEYS.get(exc.option or "", "source")
            msg = str(exc)
            if key == "resolution_m" and "carries no cell size" in msg:
                raise self.error(
                    "the elevation file carries no cell size",
                    "terrain",
                    "resolution_m",
                    expected="resolution_m = <metres per cell> for this format",
                ) from None
            raise self.error(
                f"cannot read the elevation file: {_strip_path(msg, p)}", "terrain", key, t.get(key, _MISSING)
            ) from None
        except OSError as exc:
            raise self.error(
                f"cannot read the elevation file: {exc.strerror or exc}", "terrain", "source", t["source"]
            ) from None
        return terrain, info.reprojected

    def landmarks(self, items: Any, terrain: Terrain) -> tuple[Landmark, ...]:
        if isinstance(items, Mapping):
            raise self.error(
                "must be an array of tables",
                key="landmarks",
                value=items,
                expected="[[landmarks]] entries (double brackets), one per landmark",
            )
        if not isinstance(items, list):
            raise self.error(
                "must be an array of tables", key="landmarks", value=items, expected="[[landmarks]] entries"
            )
        out: list[Landmark] = []
        seen: dict[str, int] = {}
        for i, t in enumerate(items):
            table = f"landmarks[{i}]"
            if not isinstance(t, Mapping):
                raise self.error("must be a table", table, value=t, expected="a [[landmarks]] table")
            vals = self.values(t, table, _LANDMARK_KEYS)
            x, y, at = self.position(vals, t, table, terrain, "the landmark's position")
            if "z_m" in vals and "height_m" in vals:
                raise self.error(
                    "give z_m or height_m, not both",
                    table,
                    "height_m",
                    t["height_m"],
                    "z_m (absolute) or height_m (above the terrain)",
                )
            name = vals.get("name", f"L{i}")
            if not name.strip():
                raise self.error("empty name", table, "name", name, "a non-empty name")
            if name in seen:
                raise self.error(
                    f"duplicate name (also landmarks[{seen[name]}])", table, "name", name, "a unique name per landmark"
                )
            seen[name] = i
            self.on_map(terrain, x, y, table, t, "the landmark ", at)
            if "z_m" not in vals and not np.isfinite(terrain.height(x, y)):
                raise self.error(
                    f"the landmark ({x:g}, {y:g}) m stands on unknown terrain and has no z_m",
                    table,
                    at,
                    t[at],
                    "a position on known terrain, or an absolute z_m",
                )
            try:
                out.append(Landmark(x, y, vals.get("z_m"), name, vals.get("height_m", 0.0)))
            except ValueError as exc:
                raise self.located(exc, table, _LANDMARK_KEYS, t) from None
        return tuple(out)

    def position(
        self, vals: Mapping[str, Any], t: Mapping[str, Any], table: str, terrain: Terrain, what: str
    ) -> tuple[float, float, str]:
        """Map position (x, y) [m] of a table from ``x_m``/``y_m`` or ``lon_deg``/``lat_deg``, and the key given."""
        xy = [k for k in ("x_m", "y_m") if k in vals]
        ll = [k for k in ("lon_deg", "lat_deg") if k in vals]
        if xy and ll:
            raise self.error(
                "give x_m, y_m or lon_deg, lat_deg, not both", table, ll[0], t[ll[0]], f"{what} given once"
            )
        if not ll:
            for key in ("x_m", "y_m"):
                if key not in vals:
                    raise self.error("missing key", table, key, expected=f"{what} [m] (x_m, y_m; or lon_deg, lat_deg)")
            return vals["x_m"], vals["y_m"], "x_m"
        for key in ("lon_deg", "lat_deg"):
            if key not in vals:
                raise self.error("missing key", table, key, expected=f"{what} as lon_deg and lat_deg [deg]")
        if terrain.crs is None:
            raise self.error(
                "the terrain has no CRS to place geographic coordinates in",
                table,
                "lon_deg",
                t["lon_deg"],
                "x_m, y_m in the map frame, or a terrain file with a CRS (or [terrain] crs)",
            )
        from roughnav.terrain.georef import lonlat_to_xy

        lon, lat = float(t["lon_deg"]), float(t["lat_deg"])
        try:
            xs, ys = lonlat_to_xy(terrain.crs, lon, lat)
        except Exception as exc:  # PROJ refuses points outside a projection's domain in many ways
            raise self.error(
                f"cannot convert to the terrain's CRS: {exc}", table, "lon_deg", t["lon_deg"], "a point on the map"
            ) from None
        x, y = float(xs[0]), float(ys[0])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise self.error(
                "outside the domain of the terrain's CRS", table, "lon_deg", t["lon_deg"], "a point on the map"
            )
        return x, y, "lon_deg"

    def on_map(
        self,
        terrain: Terrain,
        x: float,
        y: float,
        table: str,
        t: Mapping[str, Any],
        what: str = "",
        key: str = "x_m",
    ) -> None:
        """Raise the error of a position (x, y) [m] outside the map, attributed to the table's ``key``."""
        if not bool(terrain.contains(x, y)):
            raise self.error(
                f"{what}({x:g}, {y:g}) m is outside the map",
                table,
                key,
                t[key],
                f"a position within the terrain extent {_extent_text(terrain)}",
            )

    def pose(self, t: Mapping[str, Any], table: str, terrain: Terrain) -> tuple[float, float, float]:
        vals = self.values(t, table, _POSE_KEYS)
        x, y, at = self.position(vals, t, table, terrain, f"the {table} position")
        th = vals.get("theta_deg", 0.0)
        self.on_map(terrain, x, y, table, t, key=at)
        r, c = terrain.nearest_cell(x, y)
        if not bool(terrain.known[r, c]):
            raise self.error(
                f"({x:g}, {y:g}) m lies on unknown terrain", table, at, t[at], "a position on known terrain"
            )
        th = math.remainder(th, 2.0 * math.pi)
        return (x, y, th)


#: Most cells a ``[terrain]`` resample_m may make (1e9 cells: 8 GB of elevations, before any layer).
_MAX_CELLS = 1e9
#: Largest elevation magnitude of a terrain [m] (ten times the height of Olympus Mons above its datum).
_MAX_ELEVATION = 2.5e5

#: ``[terrain]`` key of each option of :func:`roughnav.terrain.rasters.read_raster` (its errors name it).
_RASTER_KEYS = {
    "resolution": "resolution_m",
    "z_scale": "z_scale",
    "band": "band",
    "crs": "crs",
    "row_order": "row_order",
}

_TABLE_EXPECT = {
    "terrain": 'source = "<file>" or "builtin:<name>"',
    "start": "x_m, y_m and theta_deg of the start",
    "goal": "x_m, y_m and theta_deg of the goal",
}


def _kind_text(k: Key) -> str:
    return {
        "float": "a number",
        "int": "an integer",
        "bool": "true or false",
        "str": "a string",
        "floats": "a list of numbers",
        "xy": "two numbers [x, y]",
    }[k.kind]


def _mention(msg: str, word: str) -> int:
    """Position of ``word`` as a whole identifier (a ``Class.`` prefix allowed) in ``msg``; -1 if absent."""
    import re

    m = re.search(rf"(?<![A-Za-z_]){re.escape(word)}(?![A-Za-z_])", msg)
    return -1 if m is None else m.start()


def _extent_text(t: Terrain) -> str:
    xmin, xmax, ymin, ymax = t.extent
    return f"x in [{xmin:g}, {xmax:g}] m, y in [{ymin:g}, {ymax:g}] m"


def _short_crs(crs: str) -> str:
    """A CRS as messages show it: the code, or the first words of a WKT."""
    return crs if len(crs) <= 40 else crs[:37] + "..."


def _strip_path(msg: str, p: FsPath) -> str:
    """A raster error message without its leading path (the location says it)."""
    for prefix in (f"{p}: ", f"{p.resolve()}: "):
        if msg.startswith(prefix):
            return msg[len(prefix) :] + f" ({p})"
    return msg


# ---------------------------------------------------------------------- documentation


def keys_markdown() -> str:
    """The key tables of ``docs/problem-format.md`` ("Every key"), generated from :data:`TABLES`.

    Returns
    -------
    str
        Markdown: one table per TOML table with key, unit, dataclass field,
        default (in file units), checked range and meaning.
    """
    defaults: dict[str, Any] = {
        "robot": Robot(),
        "sensor": SensorParams(),
        "cost": CostParams(),
        "uncertainty": UncertaintyParams(),
        "lattice": LatticeParams(),
        "planner": PlannerSettings(),
    }

    def fmt(v: Any) -> str:
        if v is None:
            return "—"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return f"{v:.6g}"
        if isinstance(v, str):
            return f'"{v}"'
        return str(v)

    out: list[str] = []
    for t in ("",) + _TABLE_ORDER:
        out.append("### Top level" if not t else (f"### `[[{t}]]`" if t == "landmarks" else f"### `[{t}]`"))
        out.append("")
        if t in defaults:
            out.append(f"Overrides of `{type(defaults[t]).__name__}`; every key is optional.")
            out.append("")
        out.append("| key | unit | field | default | range | meaning |")
        out.append("|---|---|---|---|---|---|")
        for k in TABLES[t]:
            d = "—"
            if t in defaults:
                name, idx = _field_index(k.field)
                v = getattr(defaults[t], name)
                if idx is not None:
                    v = v[idx]
                if v is not None and k.kind == "float":
                    v = float(v) / k.scale
                d = fmt(v)
            elif k.name == "z_scale":
                d = "1"
            if k.info.choices:
                rng = " or ".join(f'"{c}"' for c in k.info.choices)
            elif k.kind in ("float", "int"):
                rng = k.info.range_text()
            else:
                rng = ""
            doc = k.doc.replace("<name>", "NAME")
            out.append(f"| `{k.name}` | {k.unit} | `{k.field}` | {d} | {rng} | {doc} |")
        out.append("")
    return "\n".join(out)
