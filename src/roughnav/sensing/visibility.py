"""Landmarks, the sensor parameters and landmark visibility regions (paper §3.1.2).

A cell P belongs to the visibility region of a landmark L when the sensor S
of a robot standing at P -- at height ``h_s`` along the normal of P's fitted
plane, above the fitted ground point -- satisfies ``d_min <= |SL| <= d_max``,
the segment SL stays above the terrain, and L's elevation above the fitted
plane, seen from S, lies within the head's tilt range (the body lies in that
plane; its heading is free, so the pan limit is not tested). ``h_s`` is the
chassis' reference height plus the sensor's mount height
(:attr:`~roughnav.sensing.sensor.SensorModel.h_s`).

Two methods compute a region, both compiled with numba:

``"exact"`` (:mod:`roughnav.sensing.los`)
    For every cell in range, the segment from its sensor to L is tested
    against the bilinear surface cell by cell, in closed form.
    Cost: O(cells in range x cells per segment).

``"sweep"`` (:mod:`roughnav.sensing.viewshed`)
    One outward sweep from L computes the horizon-height field: the lowest
    height from which L is seen, for every cell within reach, with a bound
    on its error; a second sweep carries the shadows of unknown terrain.
    A sensor just above the horizon (within the error bound) is decided by
    the exact test, so the sweep does not claim a line of sight that
    ``exact`` refuses beyond a small fraction of its region; one just below
    is not re-checked, so its region may be slightly smaller. Cost: O(cells
    in range) plus the grazing re-checks. The measured rates on real
    terrain and the time against GDAL's viewshed are in
    ``benchmarks/results-2026-12-19-visibility.md``.

A region stores only the window of the grid that the range can reach;
``VisibilityRegion.mask`` and ``.distance`` expand it to the full grid on
first access, and :func:`distance_stack` builds the planner's (n, H, W)
input directly from the windows.

The region functions take the sensor as a
:class:`~roughnav.sensing.sensor.SensorModel` (the one sensor object of
every stage) or, as before, as its :class:`SensorParams`.

References
----------
Paper §3.1.2 "Landmark visibility".
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from roughnav.params import param
from roughnav.sensing import viewshed
from roughnav.sensing.los import line_of_sight, region_exact, region_settings
from roughnav.sensing.viewshed import region_sweep
from roughnav.terrain.grid import Terrain

if TYPE_CHECKING:  # any object with the two layers will do (tests pass stand-ins)
    from roughnav.cost.costmap import CostMap
    from roughnav.sensing.sensor import SensorModel

__all__ = [
    "Landmark",
    "SensorParams",
    "VisibilityRegion",
    "as_sensor_model",
    "distance_stack",
    "line_of_sight",
    "sensor_positions",
    "visibility_region",
    "visibility_regions",
]

Method = Literal["sweep", "exact"]
_METHODS = ("sweep", "exact")


# ---------------------------------------------------------------------- data
@dataclass(frozen=True)
class Landmark:
    """A point landmark the robot can localize on.

    Parameters
    ----------
    x, y : float
        Horizontal position [m].
    z : float or None
        Height [m]. None: the terrain height at (x, y) plus ``height``.
    name : str
        Name used in messages and figures.
    height : float
        Height above the terrain [m] when ``z`` is None (e.g. a beacon on a
        mast); ignored when ``z`` is given.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain
    >>> Landmark(1.0, 1.0, name="rock", height=0.5).position(Terrain(np.zeros((30, 30)), 0.1))
    (1.0, 1.0, 0.5)
    """

    x: float
    y: float
    z: float | None = None
    name: str = ""
    height: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"landmark name must be a string, got {type(self.name).__name__}")
        if any(c in self.name for c in ";\n\r\t"):
            # path.csv lists a portion's landmarks separated by ';', one record per line
            raise ValueError(f"landmark {self.name!r}: a name must not hold ';', a tab or a line break")
        for key in ("x", "y", "height", "z"):
            v = getattr(self, key)
            if key == "z" and v is None:
                continue
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"landmark {self.name!r}: {key} must be a number [m], got {v!r}")
            if not np.isfinite(v):
                raise ValueError(
                    f"landmark {self.name!r}: {key} must be finite"
                    + (" or None" if key == "z" else "")
                    + f", got {v!r}"
                )

    def position(self, terrain: Terrain) -> tuple[float, float, float]:
        """World position ``(x, y, z)`` [m] of the landmark on ``terrain``.

        Raises
        ------
        ValueError
            If ``z`` is None and (x, y) lies off the map or on unknown terrain.
        """
        if self.z is not None:
            return (float(self.x), float(self.y), float(self.z))
        h = terrain.height(float(self.x), float(self.y))
        if not np.isfinite(h):
            where = "off the map" if not terrain.contains(self.x, self.y) else "on unknown terrain"
            raise ValueError(
                f"landmark {self.name!r} at ({self.x:g}, {self.y:g}) m lies {where}; "
                "its height cannot be taken from the terrain (give z explicitly)"
            )
        return (float(self.x), float(self.y), float(h) + float(self.height))


@dataclass(frozen=True)
class SensorParams:
    """The landmark sensor of the robot: its mount on the chassis, range and head limits.

    The ``[sensor]`` table of a problem file. What the stages make of it
    (one height for the path and trajectory steps) is
    :class:`~roughnav.sensing.sensor.SensorModel`'s business.

    Parameters
    ----------
    mount_x, mount_y : float
        Position of the sensor mast foot in the chassis' body frame, forward
        and left of the chassis' reference point [m] (the three-axle rover's:
        the middle axle centre). The path step's simplified sensor ignores
        them (it stands on the cell's fitted plane, heading unknown).
    mount_height : float
        Height of the sensor head above the chassis' reference point, along
        the body's up axis [m]. The path step places the sensor
        ``chassis reference height + mount_height`` above the fitted plane
        (:attr:`~roughnav.sensing.sensor.SensorModel.h_s`).
    d_min, d_max : float
        Range [m]: the landmark is detected when ``d_min <= |SL| <= d_max``.
    margin : float
        Occlusion margin [m]: the last ``margin`` metres of the segment SL
        next to the landmark are not tested against the terrain.
    pan_limit : float
        The head pans within ``[-pan_limit, +pan_limit]`` [rad] about the
        body's up axis, from its forward axis (``pi``: all around).
    tilt_min, tilt_max : float
        Tilt range [rad] of the head above the body's forward-left plane
        (positive: looking up).
    """

    mount_x: float = param(0.0, unit="m", doc="sensor mast foot forward of the chassis reference point", ge=-20, le=20)
    mount_y: float = param(0.0, unit="m", doc="sensor mast foot left of the chassis reference point", ge=-20, le=20)
    mount_height: float = param(
        1.0,
        unit="m",
        doc="sensor head above the chassis reference point (e.g. the middle axle), along its up axis",
        ge=0,
        le=100,
    )
    d_min: float = param(1.0, unit="m", doc="shortest detection range", ge=0, le=5000)
    d_max: float = param(
        12.0, unit="m", doc="longest detection range (D_max of the localization factor)", gt=0, le=5000
    )
    margin: float = param(0.3, unit="m", doc="occlusion margin next to the landmark", ge=0, le=100)
    pan_limit: float = param(math.pi, unit="rad", doc="the head pans within ±this of the forward axis", gt=0, le=180)
    tilt_min: float = param(-0.8, unit="rad", doc="lowest head tilt above the body plane (below: < 0)", ge=-90, le=90)
    tilt_max: float = param(0.5, unit="rad", doc="highest head tilt above the body plane", ge=-90, le=90)

    def __post_init__(self) -> None:
        for key in self.__dataclass_fields__:
            v = getattr(self, key)
            if isinstance(v, (bool, np.bool_)) or not (
                isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v)
            ):
                raise ValueError(f"SensorParams.{key} must be a finite number, got {v!r}")
        for key in ("mount_height", "d_min", "d_max", "margin"):
            if getattr(self, key) < 0:
                raise ValueError(f"SensorParams.{key} must be >= 0 m, got {getattr(self, key)!r}")
        if not self.d_max > self.d_min:
            raise ValueError(f"SensorParams needs d_min < d_max, got d_min={self.d_min!r}, d_max={self.d_max!r}")
        if not 0.0 < self.pan_limit <= math.pi:
            raise ValueError(f"SensorParams.pan_limit must lie in (0, pi] rad, got {self.pan_limit!r}")
        if not -math.pi / 2 <= self.tilt_min <= self.tilt_max <= math.pi / 2:
            raise ValueError(
                f"SensorParams tilt range [{self.tilt_min!r}, {self.tilt_max!r}] rad must be ordered "
                "within [-pi/2, pi/2]"
            )


@dataclass(frozen=True, eq=False)
class VisibilityRegion:
    """The visibility region of one landmark.

    Only the window of the grid that the sensor range can reach is stored;
    :attr:`mask` and :attr:`distance` give the full-grid layers (built on
    first access and kept).

    Attributes
    ----------
    landmark : Landmark
    method : str
        ``"sweep"`` or ``"exact"``.
    shape : (H, W)
        Grid shape.
    window : (row0, row1, col0, col1)
        Cells ``[row0:row1, col0:col1]`` hold every cell that can be in the
        region (half-open bounds).
    window_distance : ndarray of float, shape (row1 - row0, col1 - col0)
        Sensor-landmark distance ``|SL|`` [m] in the window; NaN where not
        visible.
    mask : ndarray of bool, shape (H, W)
        True where a robot standing on the cell detects the landmark.
    distance : ndarray of float, shape (H, W)
        Sensor-landmark distance ``|SL|`` [m]; NaN where not visible.
    """

    landmark: Landmark
    method: str
    shape: tuple[int, int]
    window: tuple[int, int, int, int]
    window_distance: NDArray[np.float64]

    @cached_property
    def distance(self) -> NDArray[np.float64]:
        """Sensor-landmark distance ``|SL|`` [m] on the full grid, shape (H, W); NaN where not visible."""
        out = np.full(self.shape, np.nan)
        r0, r1, c0, c1 = self.window
        out[r0:r1, c0:c1] = self.window_distance
        out.setflags(write=False)
        return out

    @cached_property
    def mask(self) -> NDArray[np.bool_]:
        """True where the landmark is visible, shape (H, W)."""
        out = np.zeros(self.shape, dtype=np.bool_)
        r0, r1, c0, c1 = self.window
        out[r0:r1, c0:c1] = np.isfinite(self.window_distance)
        out.setflags(write=False)
        return out


# ---------------------------------------------------------------------- sensor positions
def _sensor_positions(
    terrain: Terrain,
    normal: NDArray[np.float64],
    plane_height: NDArray[np.float64],
    h_s: float,
    window: tuple[int, int, int, int] | None = None,
) -> NDArray[np.float64]:
    """S = (x_P, y_P, plane_height) + h_s * normal for every cell (of ``window``), shape (H, W, 3)."""
    r0, r1, c0, c1 = (0, terrain.shape[0], 0, terrain.shape[1]) if window is None else window
    x, y = terrain.index_to_world(np.arange(r0, r1)[:, None], np.arange(c0, c1)[None, :])
    n = normal[r0:r1, c0:c1]
    s = np.empty((r1 - r0, c1 - c0, 3))
    s[..., 0] = x + h_s * n[..., 0]
    s[..., 1] = y + h_s * n[..., 1]
    s[..., 2] = plane_height[r0:r1, c0:c1] + h_s * n[..., 2]
    return s


def _costmap_fields(terrain: Terrain, costmap: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The ``normal`` (H, W, 3) and ``plane_height`` (H, W) layers of a cost map, checked."""
    try:
        normal = np.ascontiguousarray(costmap.normal, dtype=np.float64)
        plane_height = np.ascontiguousarray(costmap.plane_height, dtype=np.float64)
    except AttributeError as exc:
        raise TypeError("costmap must have the layers 'normal' (H, W, 3) and 'plane_height' (H, W)") from exc
    h, w = terrain.shape
    if normal.shape != (h, w, 3) or plane_height.shape != (h, w):
        raise ValueError(
            f"cost map layers do not match the terrain {terrain.shape}: "
            f"normal {normal.shape}, plane_height {plane_height.shape}"
        )
    return normal, plane_height


def sensor_positions(
    terrain: Terrain, costmap: CostMap, sensor: SensorModel | SensorParams = SensorParams()
) -> NDArray[np.float64]:
    """Sensor position of a robot standing on each cell.

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m].
    costmap : CostMap
        Provides ``normal`` (H, W, 3), the unit normal of each cell's fitted
        plane, and ``plane_height`` (H, W) [m], that plane's height at the
        cell centre (NaN where unknown).
    sensor : SensorModel or SensorParams
        Gives the height ``h_s`` [m] of the sensor over the fitted plane
        (:attr:`~roughnav.sensing.sensor.SensorModel.h_s`).

    Returns
    -------
    ndarray of shape (H, W, 3)
        ``S = (x_P, y_P, plane_height) + h_s * normal`` [m]; NaN where the
        fitted plane is unknown.
    """
    normal, plane_height = _costmap_fields(terrain, costmap)
    return _sensor_positions(terrain, normal, plane_height, as_sensor_model(sensor).h_s)


def as_sensor_model(sensor: SensorModel | SensorParams) -> SensorModel:
    """``sensor`` as a :class:`~roughnav.sensing.sensor.SensorModel`.

    A :class:`SensorParams` alone knows no chassis: its model has the
    chassis reference height 0, so the sensor stands ``mount_height`` above
    the fitted plane.

    Parameters
    ----------
    sensor : SensorModel or SensorParams
        The sensor model, or its parameters (mount [m], range [m], margin [m],
        head limits [rad]).

    Returns
    -------
    SensorModel
    """
    from roughnav.sensing.sensor import SensorModel  # sensor.py builds on this module's SensorParams

    return sensor if isinstance(sensor, SensorModel) else _model_of(sensor)


@lru_cache(maxsize=64)
def _model_of(params: SensorParams) -> SensorModel:
    """The model of a :class:`SensorParams` alone (built once per distinct parameters: both are frozen)."""
    from roughnav.sensing.sensor import SensorModel

    return SensorModel(params)


def _apply_tilt_limits(
    terrain: Terrain,
    normal: NDArray[np.float64],
    plane_height: NDArray[np.float64],
    target: tuple[float, float, float],
    model: SensorModel,
    window: tuple[int, int, int, int],
    dist: NDArray[np.float64],
) -> None:
    """Clear (NaN) the cells of ``dist`` whose landmark elevation above the fitted plane is outside the tilt range.

    The elevation is ``asin((L - S) . n / |L - S|)`` with S the cell's
    sensor position and n its plane normal (whole-window numpy). Unbounded
    limits (``[-pi/2, pi/2]``) change nothing.
    """
    tmin, tmax = model.limits[2:]
    if tmin <= -math.pi / 2 and tmax >= math.pi / 2:
        return
    r0, r1, c0, c1 = window
    seen = np.isfinite(dist)
    if not seen.any():
        return
    n = normal[r0:r1, c0:c1]
    s = _sensor_positions(terrain, normal, plane_height, model.h_s, window)
    v = np.asarray(target, dtype=np.float64) - s
    with np.errstate(invalid="ignore", divide="ignore"):
        up = np.einsum("ijk,ijk->ij", v, n) / np.linalg.norm(v, axis=2)
        elev = np.arcsin(np.clip(up, -1.0, 1.0))
    dist[seen & ~((elev >= tmin) & (elev <= tmax))] = np.nan


# per terrain the sweep has met: whether it is wholly known, and the block maxima of its exact re-check
# (viewshed.terrain_blocks) when they were built over the whole grid; kept while the terrain lives
_BLOCKS: weakref.WeakKeyDictionary[Terrain, tuple[NDArray[np.float64], NDArray[np.float64], bool]] = (
    weakref.WeakKeyDictionary()
)
#: The sweep builds its block maxima once over the whole terrain, for every region, when the grid has at
#: most this many times the patches of the region's window; on a larger grid, over each region's window.
WHOLE_GRID_BLOCKS = 4.0


def terrain_blocks(
    terrain: Terrain, window: tuple[int, int, int, int]
) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    """The sweep's block maxima of ``terrain`` (:func:`~roughnav.sensing.viewshed.terrain_blocks`), and whether it is
    wholly known.

    They depend on the elevation alone (read-only), so every region of the
    terrain, whatever its landmark and range, can share them: on a grid of
    at most :data:`WHOLE_GRID_BLOCKS` times the patches of ``window`` they
    are built once over the whole grid (by the first region) and kept;
    on a larger one (a few regions on a large map) empty arrays are
    returned and the sweep builds them over its window at its first
    re-check. The answer of a region is the same either way (the blocks
    are those of one grid).

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m].
    window : (row0, row1, col0, col1)
        The region's window of cells (half-open bounds).

    Returns
    -------
    (fine, coarse, known)
        The highest corner [m] of each block of 2 x 2 and 8 x 8 patches
        (or empty), and whether every height of the terrain is known.
    """
    blocks = _BLOCKS.get(terrain)
    if blocks is None:
        h, w = terrain.shape
        r0, r1, c0, c1 = window
        known = bool(terrain.known.all())
        if (h - 1) * (w - 1) <= WHOLE_GRID_BLOCKS * (r1 - r0 + 3) * (c1 - c0 + 3):
            blocks = (*viewshed.terrain_blocks(terrain.elevation, 0, h - 2, 0, w - 2), known)
        else:
            blocks = (np.empty((0, 0)), np.empty((0, 0)), known)
        _BLOCKS[terrain] = blocks
    return blocks


# ---------------------------------------------------------------------- public API
def visibility_region(
    terrain: Terrain,
    costmap: CostMap,
    landmark: Landmark,
    sensor: SensorModel | SensorParams = SensorParams(),
    method: Method = "sweep",
) -> VisibilityRegion:
    """The cells from which a robot's sensor detects a landmark.

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m].
    costmap : CostMap
        Provides the fitted planes: ``normal`` (H, W, 3) and
        ``plane_height`` (H, W) [m]; cells where they are NaN are never in
        the region.
    landmark : Landmark
        Must lie on the map.
    sensor : SensorModel or SensorParams
        Height ``h_s`` over the fitted plane [m], range [m], occlusion
        margin [m] and tilt limits [rad]. The body of a robot standing on
        the cell lies in the fitted plane and its heading is not known, so
        the pan limit cannot be tested (some heading points the head at the
        landmark) but the tilt can: a landmark whose elevation above the
        fitted plane, seen from the sensor, lies outside
        ``[tilt_min, tilt_max]`` is not visible from that cell, whatever
        the heading.
    method : {"sweep", "exact"}
        ``"sweep"``: one horizon-height sweep outward from the landmark,
        O(cells in range); ``"exact"``: every segment tested against the
        bilinear surface in closed form. See the module notes for how they
        differ (only on grazing lines of sight).

    Returns
    -------
    VisibilityRegion

    Raises
    ------
    ValueError
        Unknown method, landmark off the map (or, with ``z`` None, on
        unknown terrain), or cost-map layers of the wrong shape.

    References
    ----------
    Paper §3.1.2, the visibility region of a landmark.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from roughnav import Terrain
    >>> t = Terrain(np.zeros((101, 101)), 0.1)
    >>> planes = SimpleNamespace(normal=np.broadcast_to([0.0, 0.0, 1.0], (101, 101, 3)), plane_height=t.elevation)
    >>> r = visibility_region(t, planes, Landmark(5.0, 5.0), SensorParams(mount_height=1.0, d_min=1.5, d_max=3.0))
    >>> bool(r.mask[50, 70]), bool(r.mask[50, 51]), round(float(r.distance[50, 70]), 3)
    (True, False, 2.236)
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    model = as_sensor_model(sensor)
    normal, plane_height = _costmap_fields(terrain, costmap)
    lx, ly, lz = landmark.position(terrain)
    h, w = terrain.shape
    res = terrain.resolution
    x0, y0 = terrain.origin
    if not terrain.contains(lx, ly):
        raise ValueError(f"landmark {landmark.name!r} at ({lx:g}, {ly:g}) m lies off the map")
    h_s = model.h_s
    # 1) the window of cells whose sensor can be within d_max of L (offset <= h_s from the centre)
    reach = model.d_max + h_s
    r0 = max(0, int(np.floor((ly - y0 - reach) / res)))
    r1 = min(h, int(np.ceil((ly - y0 + reach) / res)) + 1)
    c0 = max(0, int(np.floor((lx - x0 - reach) / res)))
    c1 = min(w, int(np.ceil((lx - x0 + reach) / res)) + 1)
    dist = np.full((r1 - r0, c1 - c0), np.nan)
    # 2) the compiled method writes |SL| of the visible cells
    prm = region_settings(terrain, (lx, ly, lz), h_s, model.d_min, model.d_max, model.margin)
    if method == "exact":
        region_exact(terrain.elevation, normal, plane_height, prm, r0, c0, dist)
    else:
        region_sweep(
            terrain.elevation, normal, plane_height, prm, r0, c0, dist, terrain_blocks(terrain, (r0, r1, c0, c1))
        )
    # 3) the head's tilt limits, relative to the fitted plane (any heading: the pan is free)
    _apply_tilt_limits(terrain, normal, plane_height, (lx, ly, lz), model, (r0, r1, c0, c1), dist)
    dist.setflags(write=False)
    return VisibilityRegion(
        landmark=landmark, method=method, shape=(h, w), window=(r0, r1, c0, c1), window_distance=dist
    )


def visibility_regions(
    terrain: Terrain,
    costmap: CostMap,
    landmarks: Iterable[Landmark],
    sensor: SensorModel | SensorParams = SensorParams(),
    method: Method = "sweep",
) -> tuple[VisibilityRegion, ...]:
    """The visibility region of each landmark, in the order given.

    Parameters and errors as :func:`visibility_region`.

    Returns
    -------
    tuple of VisibilityRegion
    """
    model = as_sensor_model(sensor)
    return tuple(visibility_region(terrain, costmap, lm, model, method) for lm in landmarks)


def distance_stack(regions: Sequence[VisibilityRegion], shape: tuple[int, int] | None = None) -> NDArray[np.float64]:
    """Stack the sensor-landmark distances of several regions.

    Parameters
    ----------
    regions : sequence of VisibilityRegion
        All on the same grid.
    shape : (H, W), optional
        Grid shape, needed only when ``regions`` is empty.

    Returns
    -------
    ndarray of shape (n, H, W)
        ``|SL|`` [m] of landmark k at each cell, NaN where it is not visible
        (the path planner's ``distances`` input).

    Raises
    ------
    ValueError
        If the regions have different shapes, or none is given without ``shape``.
    """
    regions = tuple(regions)
    if not regions:
        if shape is None:
            raise ValueError("distance_stack needs at least one region, or the grid shape")
        return np.empty((0, int(shape[0]), int(shape[1])))
    shapes = {r.shape for r in regions}
    if len(shapes) != 1 or (shape is not None and shapes != {tuple(shape)}):
        raise ValueError(f"regions on different grids: {sorted(shapes)}")
    out = np.full((len(regions), *regions[0].shape), np.nan)
    for k, r in enumerate(regions):  # one slice per landmark
        r0, r1, c0, c1 = r.window
        out[k, r0:r1, c0:c1] = r.window_distance
    return out
