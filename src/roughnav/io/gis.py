"""GIS outputs: the layers as GeoTIFFs, the plan's features as GeoJSON (RFC 7946) and as a GeoPackage.

Everything goes through GDAL (rasterio for rasters, pyogrio for vectors),
the library QGIS and the other GIS tools read with, so a file written here
opens there with its CRS and at its place:

* :func:`write_layers` — ``layers.tif``: elevation, slope, roughness and the
  cost Γ as float32 bands of one DEFLATE-compressed, tiled GeoTIFF
  (floating-point predictor), north row first, with the terrain's CRS and
  :attr:`~roughnav.terrain.grid.Terrain.transform`. NaN is the file's
  nodata: unknown elevation, no plane fit, and Γ where roughnav's Γ is +inf
  (forbidden), so that GIS colour stretches span the traversable values.
* :func:`write_visibility` — ``visibility.tif``: one uint8 band per landmark
  (1 where the landmark is seen, 0 elsewhere), kept apart from the float
  layers: a mask costs one byte a cell and compresses to almost nothing.
* :func:`geojson_frame` — the coordinates of ``plan.geojson``: WGS 84
  longitude/latitude (RFC 7946) when the terrain's CRS is on the Earth, and a
  foreign member that says what they are in every case.
* :func:`write_geopackage` — ``plan.gpkg``: the same features in the
  terrain's own CRS, one layer per geometry type (``points``, ``lines``,
  ``polygons``), so that no GIS shows "Unknown" mixed-geometry sub-layers.
"""

from __future__ import annotations

import os
import struct
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.errors import InputError

__all__ = [
    "GEOJSON_FRAME_MEMBER",
    "GPKG_LAYERS",
    "LAYER_BANDS",
    "crs_of",
    "geojson_frame",
    "layer_arrays",
    "wkb",
    "write_geopackage",
    "write_layers",
    "write_visibility",
]

#: Bands of ``layers.tif``: (description, unit), in band order.
LAYER_BANDS = (("elevation_m", "m"), ("slope_rad", "rad"), ("roughness_m", "m"), ("gamma", ""))
#: Layer of ``plan.gpkg`` of each geometry type.
GPKG_LAYERS = {"Point": "points", "LineString": "lines", "MultiPolygon": "polygons"}
#: Top-level foreign member of ``plan.geojson`` that says which coordinates the file holds.
GEOJSON_FRAME_MEMBER = "roughnav_frame"

# Tiles of the GeoTIFFs [pixels] (a multiple of 16, as TIFF asks).
_TILE = 256
# GeoPackages record a "last change" time; a fixed one keeps the bytes the same for the same input.
_GPKG_DATE = "2000-01-01T00:00:00.000Z"


def crs_of(terrain: Any) -> Any:
    """The terrain's CRS as a :class:`rasterio.crs.CRS`, or None for a local frame.

    Parameters
    ----------
    terrain : Terrain
        Its ``crs`` is an ``"EPSG:nnnn"`` code, an IAU code, WKT or PROJ text, or None.

    Returns
    -------
    rasterio.crs.CRS or None

    Raises
    ------
    InputError
        When GDAL does not understand the CRS text.
    """
    if not terrain.crs:
        return None
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    try:
        return CRS.from_user_input(terrain.crs)
    except CRSError as exc:
        raise InputError(f"terrain crs {terrain.crs!r}: not a CRS GDAL understands ({exc})") from None


# ---------------------------------------------------------------------- rasters


def layer_arrays(terrain: Any, costmap: Any) -> NDArray[np.float32]:
    """The bands of ``layers.tif`` as one float32 array, north row first.

    Parameters
    ----------
    terrain : Terrain
        Elevation [m] (NaN: unknown).
    costmap : CostMap
        Slope [rad], roughness [m] and cost Γ of the same grid.

    Returns
    -------
    ndarray of float32, shape (4, H, W)
        :data:`LAYER_BANDS` in order; row 0 is the northern edge (the row of
        ``terrain.elevation[-1]``). Γ is NaN where roughnav's Γ is +inf.
    """
    gamma = np.where(np.isfinite(costmap.cost), costmap.cost, np.nan)
    stack = np.stack([terrain.elevation, costmap.slope, costmap.roughness, gamma])
    return np.ascontiguousarray(stack[:, ::-1, :], dtype=np.float32)


@contextmanager
def _gdal_env() -> Iterator[None]:
    import rasterio

    # no .aux.xml sidecar next to a temporary name: the GeoTIFF holds all its metadata
    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        yield


def _write_tiff(
    path: str | PathLike[str],
    terrain: Any,
    bands: NDArray[Any],
    descriptions: Sequence[str],
    units: Sequence[str],
    nodata: float | None,
) -> None:
    import rasterio

    count, h, w = bands.shape
    floating = bands.dtype.kind == "f"
    profile = {
        "driver": "GTiff",
        "width": w,
        "height": h,
        "count": count,
        "dtype": bands.dtype.name,
        "crs": crs_of(terrain),
        "transform": terrain.transform,
        "nodata": nodata,
        "compress": "deflate",
        "predictor": 3 if floating else 2,
        "tiled": True,
        "blockxsize": _TILE,
        "blockysize": _TILE,
        "BIGTIFF": "IF_SAFER",
    }
    with _gdal_env(), rasterio.open(os.fspath(path), "w", **profile) as dst:
        dst.write(bands)
        dst.descriptions = tuple(descriptions)
        dst.units = tuple(units)


def write_layers(path: str | PathLike[str], terrain: Any, costmap: Any) -> None:
    """Write ``layers.tif``: elevation, slope, roughness and Γ (see :func:`layer_arrays`).

    Parameters
    ----------
    path : path-like
        The GeoTIFF to create (overwritten).
    terrain : Terrain
        The grid: its CRS and :attr:`~roughnav.terrain.grid.Terrain.transform` go into the file.
    costmap : CostMap
        The layers of the same grid.
    """
    _write_tiff(
        path,
        terrain,
        layer_arrays(terrain, costmap),
        [name for name, _ in LAYER_BANDS],
        [unit for _, unit in LAYER_BANDS],
        float("nan"),
    )


def write_visibility(path: str | PathLike[str], terrain: Any, regions: Sequence[Any]) -> None:
    """Write ``visibility.tif``: one uint8 band per landmark, 1 where it is seen, north row first.

    Parameters
    ----------
    path : path-like
        The GeoTIFF to create (overwritten).
    terrain : Terrain
        The grid (CRS and transform).
    regions : sequence of VisibilityRegion
        One per landmark, in order; band ``k + 1`` is ``regions[k]``, its
        description the landmark's name.
    """
    if not regions:
        raise ValueError("write_visibility needs at least one visibility region")
    bands = np.stack([np.asarray(r.mask, dtype=np.uint8)[::-1] for r in regions])
    _write_tiff(
        path, terrain, np.ascontiguousarray(bands), [r.landmark.name for r in regions], [""] * len(regions), None
    )


# ---------------------------------------------------------------------- GeoJSON coordinates


def geojson_frame(terrain: Any, geometries: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The geometries of ``plan.geojson`` in RFC 7946 coordinates, and the member that says what they are.

    Parameters
    ----------
    terrain : Terrain
        The grid the geometries' coordinates [m] are in.
    geometries : sequence of dict
        GeoJSON geometries in the terrain's coordinates (arrays allowed).

    Returns
    -------
    geometries : list of dict
        Reprojected to WGS 84 longitude, latitude [deg] (z [m] unchanged)
        when the terrain's CRS is on the Earth; else the same coordinates.
    frame : dict
        The value of the top-level :data:`GEOJSON_FRAME_MEMBER`:
        ``coordinates`` is ``"wgs84"`` (reprojected), ``"local"`` (no CRS: a
        local metric frame, x east and y north [m]) or ``"native"`` (a CRS
        that GDAL cannot take to WGS 84, e.g. on another planet: the
        coordinates are in that CRS); ``crs`` is the terrain's CRS text (or
        None); ``note`` says it in words. No ``"crs"`` member is written:
        RFC 7946 removed it, and a reader assumes WGS 84.
    """
    plain = [_plain(g) for g in geometries]
    crs = crs_of(terrain)
    if crs is None:
        return plain, {
            "coordinates": "local",
            "crs": None,
            "units": "m",
            "note": "local metric frame of the terrain (x east, y north, metres); "
            "no geographic reference: these are not longitudes and latitudes",
        }
    from rasterio._err import CPLE_BaseError  # the GDAL errors rasterio raises (no public alias)
    from rasterio.errors import RasterioError
    from rasterio.warp import transform_geom

    try:
        moved = transform_geom(crs, "EPSG:4326", plain) if plain else []
    except (CPLE_BaseError, RasterioError) as exc:  # no operation to WGS 84 (another body)
        units = crs.linear_units or "unknown"
        return plain, {
            "coordinates": "native",
            "crs": terrain.crs,
            "units": units,
            "note": f"coordinates in the terrain's CRS (not WGS 84: GDAL finds no transformation to it: {exc}); "
            "plan.gpkg carries this CRS",
        }
    return [_plain(g) for g in moved], {
        "coordinates": "wgs84",
        "crs": terrain.crs,
        "units": "deg",
        "note": "longitude, latitude [deg] on WGS 84 (RFC 7946), reprojected from the terrain's CRS; "
        "z [m] as in the terrain; plan.gpkg has the same features in the terrain's CRS",
    }


def _plain(g: Mapping[str, Any]) -> dict[str, Any]:
    """A geometry with nested lists of floats for coordinates (what GDAL and JSON take)."""
    return {"type": g["type"], "coordinates": _nested(g["coordinates"])}


def _nested(c: Any) -> Any:
    if isinstance(c, np.ndarray):
        return c.tolist()
    if isinstance(c, (list, tuple)):
        return [_nested(v) for v in c]
    return float(c)


# ---------------------------------------------------------------------- WKB and the GeoPackage


def _coords(c: Any, dims: int) -> bytes:
    a = np.asarray(c, dtype="<f8").reshape(-1, dims)
    return struct.pack("<I", a.shape[0]) + a.tobytes()


def wkb(geometry: Mapping[str, Any], z: float | None = None) -> bytes:
    """ISO well-known binary (little endian) of a GeoJSON Point, LineString or MultiPolygon.

    Parameters
    ----------
    geometry : dict
        ``{"type": ..., "coordinates": ...}``; a Point may have a third
        coordinate (then it is a Point Z).
    z : float or None
        Height [m] given to a two-coordinate Point to make it a Point Z.

    Returns
    -------
    bytes

    Examples
    --------
    >>> wkb({"type": "Point", "coordinates": [1.0, 2.0]}).hex()
    '0101000000000000000000f03f0000000000000040'
    """
    kind, c = geometry["type"], geometry["coordinates"]
    if kind == "Point":
        p = [float(v) for v in c]
        if z is not None and len(p) == 2:
            p.append(float(z))
        return struct.pack("<BI", 1, 1 if len(p) == 2 else 1001) + struct.pack(f"<{len(p)}d", *p)
    if kind == "LineString":
        return struct.pack("<BI", 1, 2) + _coords(c, 2)
    if kind == "MultiPolygon":
        out = [struct.pack("<BII", 1, 6, len(c))]
        for poly in c:
            out.append(struct.pack("<BII", 1, 3, len(poly)))
            out.extend(_coords(ring, 2) for ring in poly)
        return b"".join(out)
    raise ValueError(f"wkb: geometry type {kind!r} is not written (Point, LineString, MultiPolygon)")


def _column(values: Sequence[Any]) -> tuple[NDArray[Any], NDArray[np.bool_] | None]:
    """One attribute column: its numpy array and its null mask (None when no value is missing)."""
    missing = np.array([v is None for v in values], dtype=bool)
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, (bool, np.bool_)) for v in present):
        arr: NDArray[Any] = np.array([bool(v) if v is not None else False for v in values])
    elif present and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in present):
        arr = np.array([int(v) if v is not None else 0 for v in values], dtype=np.int64)
    elif present and all(isinstance(v, (int, float, np.integer, np.floating)) for v in present):
        arr = np.array([float(v) if v is not None else np.nan for v in values], dtype=np.float64)
    else:
        arr = np.array(["" if v is None else _text(v) for v in values], dtype=object)
    return arr, (missing if missing.any() else None)


def _text(v: Any) -> str:
    if isinstance(v, (list, tuple, set, frozenset)):
        return ";".join(str(x) for x in (sorted(v) if isinstance(v, (set, frozenset)) else v))
    return str(v)


def write_geopackage(
    path: str | PathLike[str],
    terrain: Any,
    features: Sequence[tuple[dict[str, Any], dict[str, Any]]],
) -> list[str]:
    """Write ``plan.gpkg``: the features in the terrain's CRS, one layer per geometry type.

    Parameters
    ----------
    path : path-like
        The GeoPackage to create (it must not exist).
    terrain : Terrain
        The grid the coordinates [m] are in: its CRS is the layers' CRS (none
        for a local frame: GDAL's "undefined Cartesian" SRS). Two-coordinate
        points get the terrain's height there as z, so that the ``points``
        layer is all Point Z.
    features : sequence of (geometry, properties)
        GeoJSON-like geometries (Point, LineString, MultiPolygon) and their
        properties; a layer's fields are the union of its features'
        properties in order of appearance (missing ones are null; lists are
        written as ``;``-separated text).

    Returns
    -------
    list of str
        The layer names written, in order (:data:`GPKG_LAYERS`).
    """
    import pyogrio
    import pyogrio.raw

    crs = crs_of(terrain)
    wkt = crs.to_wkt() if crs is not None else None
    written = []
    old = pyogrio.get_gdal_config_option("OGR_CURRENT_DATE")
    if old is None:
        pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": _GPKG_DATE})
    try:
        for gtype, layer in GPKG_LAYERS.items():
            members = [(g, p) for g, p in features if g["type"] == gtype]
            if not members:
                continue
            three_d = gtype == "Point" and any(len(g["coordinates"]) == 3 for g, _ in members)
            geoms = np.array([wkb(g, _ground(terrain, g) if three_d else None) for g, _ in members], dtype=object)
            names: list[str] = []
            for _, props in members:
                names.extend(k for k in props if k not in names)
            columns = [_column([props.get(k) for _, props in members]) for k in names]
            with warnings.catch_warnings():
                # a local frame has no CRS on purpose (GDAL's "undefined Cartesian" SRS): no warning
                warnings.filterwarnings("ignore", message="'crs' was not provided", category=UserWarning)
                pyogrio.raw.write(
                    os.fspath(path),
                    geoms,
                    [c[0] for c in columns],
                    names,
                    field_mask=[c[1] for c in columns],
                    layer=layer,
                    driver="GPKG",
                    geometry_type=f"{gtype} Z" if three_d else gtype,
                    crs=wkt,
                    nan_as_null=False,
                )
            written.append(layer)
    finally:
        if old is None:
            pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": None})
    return written


def _ground(terrain: Any, g: Mapping[str, Any]) -> float | None:
    c = g["coordinates"]
    return None if len(c) == 3 else float(terrain.height(float(c[0]), float(c[1])))
