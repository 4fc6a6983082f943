"""Coordinate reference systems of elevation grids: names, metric targets, reprojection.

Every length of the planner is a metre, so a :class:`~roughnav.terrain.grid.Terrain`
lives in a *metric* frame: a projected CRS whose unit is the metre, or a local
frame without a CRS. This module is the one place that deals with the others:

* :func:`crs_text` names a CRS the way :attr:`Terrain.crs` stores it:
  ``"EPSG:nnnn"`` when GDAL identifies an EPSG code, ``"AUTHORITY:code"``
  (e.g. ``"IAU_2015:49910"`` for a Mars equirectangular CRS, ``"ESRI:102003"``)
  for another authority, else the WKT2 text. ``rasterio.crs.CRS.from_user_input``
  reads any of the three back.
* :func:`auto_metric_crs` chooses the metric CRS a geographic grid (degrees)
  is reprojected to when the caller names none: on Earth the UTM zone (WGS 84)
  of the map centre; on another body (or beyond 84° of latitude) an azimuthal
  equidistant projection centred on the map, on the body's ellipsoid as the
  source CRS gives it.
* :func:`reproject_grid` reprojects a north-first grid with
  :func:`rasterio.warp.reproject` (bilinear; unknown cells stay NaN) onto
  square cells of a given size; :func:`ground_cell_size` is the source's
  cell size on the ground at the map centre, the default target size.
* :func:`lonlat_to_xy` converts geographic coordinates (of the CRS's own
  datum) to map coordinates.

rasterio is imported inside the functions, so ``import roughnav`` stays light.
Every failure is a :class:`ValueError` with a plain message; the callers
prefix the file or key it concerns.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "auto_metric_crs",
    "crs_text",
    "geographic_of",
    "ground_cell_size",
    "is_metric",
    "lonlat_to_xy",
    "parse_crs",
    "pixel_to_world",
    "reproject_grid",
    "short_text",
    "unit_text",
]

#: Semi-major axes [m] taken for the Earth (every terrestrial ellipsoid lies within).
_EARTH_A = (6_350_000.0, 6_400_000.0)
_SPHEROID_RE = re.compile(r'SPHEROID\["[^"]*",\s*([-+0-9.eE]+),\s*([-+0-9.eE]+)')


def parse_crs(value: Any) -> Any:
    """A :class:`rasterio.crs.CRS` from an EPSG/authority code, a PROJ string, WKT or a CRS.

    Parameters
    ----------
    value : str or rasterio.crs.CRS
        E.g. ``"EPSG:32617"``, ``"IAU_2015:49910"``, ``"+proj=eqc +R=3396190 +units=m"``.

    Returns
    -------
    rasterio.crs.CRS

    Raises
    ------
    ValueError
        When GDAL does not know the CRS (the message quotes GDAL's reason).
    """
    import rasterio
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    if isinstance(value, CRS):
        return value
    text = str(value).strip()
    if not text:
        raise ValueError("empty CRS; expected e.g. 'EPSG:32617', a PROJ string or WKT")
    try:
        with rasterio.Env():  # GDAL's errors reach Python (and the one-line message), not stderr
            crs = CRS.from_user_input(text)
    except (CRSError, ValueError) as exc:  # rasterio parses "EPSG:..." with int(): a ValueError of Python's
        shown = text if len(text) <= 60 else text[:57] + "..."
        why = f" ({exc})" if isinstance(exc, CRSError) else ""
        raise ValueError(f"unknown CRS {shown!r}{why}; expected e.g. 'EPSG:32617', a PROJ string or WKT") from None
    return crs


def crs_text(crs: Any) -> str:
    """The name :attr:`Terrain.crs` keeps for a CRS: ``"EPSG:n"``, ``"AUTHORITY:code"`` or WKT2.

    Parameters
    ----------
    crs : rasterio.crs.CRS

    Returns
    -------
    str

    Examples
    --------
    >>> crs_text(parse_crs("+proj=utm +zone=17 +datum=WGS84 +units=m +no_defs"))
    'EPSG:32617'
    """
    epsg = crs.to_epsg()
    if epsg:
        return f"EPSG:{epsg}"
    auth = crs.to_authority()
    if auth:
        return f"{auth[0]}:{auth[1]}"
    return str(crs.to_wkt(version="WKT2_2019"))


def short_text(crs: Any) -> str:
    """A CRS for messages: its code, or its PROJ string when it has no code (not the long WKT)."""
    text = crs_text(crs)
    if "[" not in text:
        return text
    proj = str(crs.to_proj4() or "").replace("=True", "")
    return proj or text[:60] + "..."


def is_metric(crs: Any) -> bool:
    """Whether ``crs`` is a projected CRS whose linear unit is the metre."""
    if not crs.is_projected:
        return False
    _, factor = crs.linear_units_factor
    return bool(abs(float(factor) - 1.0) < 1e-12)


def unit_text(crs: Any) -> str:
    """The unit of a CRS's coordinates in words (``"degree"``, ``"US survey foot"``, ``"metre"``)."""
    if crs.is_geographic:
        return "degree"
    if crs.is_projected:
        return str(crs.linear_units_factor[0])
    return "unknown unit"


def _ellipsoid(crs: Any) -> tuple[float, float]:
    """Semi-major axis [m] and inverse flattening (0 for a sphere) of the CRS's ellipsoid."""
    m = _SPHEROID_RE.search(crs.to_wkt())
    if m is None:
        raise ValueError("the CRS names no ellipsoid; expected a geographic or projected CRS of a body")
    return float(m.group(1)), float(m.group(2))


def geographic_of(crs: Any) -> Any:
    """The geographic CRS (longitude, latitude in degrees) of the datum of ``crs``.

    Parameters
    ----------
    crs : rasterio.crs.CRS
        A geographic or projected CRS.

    Returns
    -------
    rasterio.crs.CRS
        ``crs`` itself when geographic, else its base geographic CRS.
    """
    from rasterio.crs import CRS

    if crs.is_geographic:
        return crs
    wkt = crs.to_wkt()  # WKT1 (GDAL): PROJCS[name, GEOGCS[...], PROJECTION[...], ...]
    start = wkt.find("GEOGCS[")
    if not crs.is_projected or start < 0:
        raise ValueError("the CRS has no geographic base (neither geographic nor projected)")
    depth = 0
    for i in range(start, len(wkt)):
        if wkt[i] == "[":
            depth += 1
        elif wkt[i] == "]":
            depth -= 1
            if depth == 0:
                return CRS.from_wkt(wkt[start : i + 1])
    raise ValueError("the CRS's WKT is truncated")


def auto_metric_crs(crs: Any, lon: float, lat: float) -> tuple[Any, str]:
    """The metric CRS a geographic grid centred at (lon, lat) is reprojected to by default.

    Parameters
    ----------
    crs : rasterio.crs.CRS
        The grid's geographic CRS.
    lon, lat : float
        Map centre [deg] in that CRS.

    Returns
    -------
    crs : rasterio.crs.CRS
        On Earth within 84° of the equator: the WGS 84 UTM zone of the centre
        (``EPSG:326zz`` north, ``EPSG:327zz`` south). Elsewhere: an azimuthal
        equidistant projection centred on (lon, lat) on the CRS's ellipsoid.
    description : str
        The choice, in words.
    """
    from rasterio.crs import CRS

    a, invf = _ellipsoid(crs)
    if _EARTH_A[0] < a < _EARTH_A[1] and abs(lat) <= 84.0:
        zone = int(math.floor((lon + 180.0) / 6.0)) % 60 + 1
        hemi = "N" if lat >= 0.0 else "S"
        code = (32600 if lat >= 0.0 else 32700) + zone
        return CRS.from_epsg(code), f"WGS 84 / UTM zone {zone}{hemi}, the zone of the map centre"
    shape = f"+R={a!r}" if invf == 0.0 else f"+a={a!r} +rf={invf!r}"
    proj = f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 {shape} +units=m +no_defs"
    return (
        CRS.from_proj4(proj),
        f"azimuthal equidistant projection centred on the map (lat {lat:.6f}, lon {lon:.6f}), ellipsoid a = {a:g} m",
    )


def _no_operation(exc: Exception, src: Any, dst: Any) -> ValueError:
    """A short error for a coordinate operation PROJ cannot do (its own message quotes whole PROJJSON CRSs)."""
    reason = str(exc).split(" from ", 1)[0].strip() or type(exc).__name__
    return ValueError(f"{reason} from {short_text(src)} to {short_text(dst)} (e.g. two different bodies)")


def _transform_points(src: Any, dst: Any, xs: list[float], ys: list[float]) -> tuple[list[float], list[float]]:
    """:func:`rasterio.warp.transform`, with PROJ's failures as a short ValueError."""
    from rasterio.warp import transform

    try:
        out = transform(src, dst, xs, ys)
    except Exception as exc:  # rasterio raises CPLE_* errors that share no public base class
        raise _no_operation(exc, src, dst) from None
    return list(out[0]), list(out[1])


def lonlat_to_xy(crs: Any, lon: Any, lat: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Map coordinates of geographic points.

    Parameters
    ----------
    crs : str or rasterio.crs.CRS
        The map's CRS (e.g. :attr:`Terrain.crs`).
    lon, lat : array_like
        Longitude and latitude [deg] on the datum of ``crs`` (its base
        geographic CRS).

    Returns
    -------
    x, y : ndarray
        Map coordinates [the CRS's unit, metres for a Terrain].

    Examples
    --------
    >>> x, y = lonlat_to_xy("EPSG:32617", -81.0, 0.0)
    >>> float(x[0]), float(y[0])
    (500000.0, 0.0)
    """
    dst = parse_crs(crs)
    lo = np.atleast_1d(np.asarray(lon, dtype=np.float64))
    la = np.atleast_1d(np.asarray(lat, dtype=np.float64))
    xs, ys = _transform_points(geographic_of(dst), dst, lo.tolist(), la.tolist())
    return np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)


def ground_cell_size(src_crs: Any, dst_crs: Any, transform: Any, shape: tuple[int, int]) -> float:
    """The smaller side [dst units] of the source cell at the map centre, measured in ``dst_crs``.

    Parameters
    ----------
    src_crs, dst_crs : rasterio.crs.CRS
    transform : affine.Affine
        The source grid's geotransform (north-up, GDAL convention).
    shape : (H, W)
        The source grid's shape.

    Returns
    -------
    float
    """
    h, w = shape
    cols = np.array([0.5 * w, 0.5 * w + 1.0, 0.5 * w])
    rows = np.array([0.5 * h, 0.5 * h, 0.5 * h + 1.0])
    px, py = pixel_to_world(transform, cols, rows)
    xs, ys = _transform_points(src_crs, dst_crs, px.tolist(), py.tolist())
    side_x = math.hypot(xs[1] - xs[0], ys[1] - ys[0])
    side_y = math.hypot(xs[2] - xs[0], ys[2] - ys[0])
    return float(min(side_x, side_y))


def pixel_to_world(transform: Any, col: Any, row: Any) -> tuple[Any, Any]:
    """World coordinates of fractional pixel positions under a GDAL geotransform.

    Parameters
    ----------
    transform : affine.Affine
        ``x = a*col + b*row + c``, ``y = d*col + e*row + f``.
    col, row : array_like
        Pixel positions (0, 0 is the upper-left corner of the upper-left pixel).

    Returns
    -------
    x, y : float or ndarray
    """
    a, b, c, d, e, f = (float(v) for v in tuple(transform)[:6])
    col = np.asarray(col, dtype=np.float64)
    row = np.asarray(row, dtype=np.float64)
    return a * col + b * row + c, d * col + e * row + f


def reproject_grid(
    z: NDArray[np.float64],
    transform: Any,
    src_crs: Any,
    dst_crs: Any,
    resolution: float,
    max_cells: int,
) -> tuple[NDArray[np.float64], Any]:
    """Reproject a north-first grid onto square cells (bilinear; NaN is unknown and stays so).

    The target grid covers the source's footprint with cells of
    ``resolution``, as ``gdalwarp -t_srs dst -tr res res -r bilinear`` does.

    Parameters
    ----------
    z : ndarray of shape (H, W)
        Heights [m], north row first; NaN unknown.
    transform : affine.Affine
        The source geotransform (GDAL convention).
    src_crs, dst_crs : rasterio.crs.CRS
    resolution : float
        Target cell size [dst units].
    max_cells : int
        Largest target grid [cells]; a bigger one is refused before it is allocated.

    Returns
    -------
    z : ndarray
        The reprojected heights, north row first.
    transform : affine.Affine
        Its geotransform.

    Raises
    ------
    ValueError
        When the target grid would exceed ``max_cells``, or PROJ finds no
        operation between the two CRSs (e.g. different bodies).
    """
    from rasterio.transform import array_bounds
    from rasterio.warp import Resampling, calculate_default_transform, reproject

    h, w = z.shape
    west, south, east, north = array_bounds(h, w, transform)
    try:
        dst_transform, dw, dh = calculate_default_transform(
            src_crs, dst_crs, w, h, left=west, bottom=south, right=east, top=north, resolution=resolution
        )
    except Exception as exc:  # CRSError, CPLE_* errors
        raise _no_operation(exc, src_crs, dst_crs) from None
    if dw is None or dh is None or dw < 2 or dh < 2:
        raise ValueError(f"reprojection at {resolution:g} m leaves fewer than 2x2 cells")
    if float(dw) * float(dh) > max_cells:
        raise ValueError(
            f"reprojection at {resolution:g} m cells gives a grid of {dh} x {dw} cells, more than the "
            f"{max_cells} roughnav reads; choose a coarser resolution_m"
        )
    out = np.full((int(dh), int(dw)), np.nan, dtype=np.float64)
    kwargs = dict(
        source=np.ascontiguousarray(z, dtype=np.float64),
        destination=out,
        src_transform=transform,
        src_crs=src_crs,
        src_nodata=np.nan,
        dst_transform=dst_transform,
        dst_crs=dst_crs,
        dst_nodata=np.nan,
        resampling=Resampling.bilinear,
    )
    try:
        reproject(**kwargs)
    except Exception as exc:
        raise _no_operation(exc, src_crs, dst_crs) from None
    return out, dst_transform
