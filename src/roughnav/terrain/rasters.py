"""Reading and writing elevation files.

:func:`read_raster` (behind :meth:`roughnav.Terrain.load`) reads every raster
format GDAL reads, through rasterio, plus four formats of its own; one
function, :func:`_finish`, decides the geometry and the CRS of all of them.

=========================  =====================================================
Extension                  Content
=========================  =====================================================
``.npy``                   a 2-D array; needs ``resolution``; origin (0, 0);
                           row 0 = south unless ``row_order="north"``
``.npz``                   keys ``elevation`` (row 0 = south), optional
                           ``resolution``, ``origin`` (x, y of the centre of
                           cell (0, 0)), ``crs``
``.asc``                   ESRI ASCII grid (``ncols``, ``nrows``,
                           ``xllcorner``/``xllcenter``, ``yllcorner``/``yllcenter``,
                           ``cellsize`` or equal ``dx``/``dy``, ``NODATA_value``);
                           its CRS from a ``.prj`` sidecar when there is one
``.pgm``                   8/16-bit PGM (P2 or P5) heightmap; needs ``resolution``
anything else              read by GDAL (rasterio): GeoTIFF of any compression
                           (LZW, DEFLATE, ZSTD, predictors, tiles), ``.vrt``,
                           ``.img``, ISIS ``.cub``, PDS ``.lbl``/``.img``, ``.hgt``,
                           PNG heightmaps, ...; ``.tif``/``.tiff`` must be
                           GeoTIFF and ``.png`` PNG
=========================  =====================================================

Through GDAL: the band ``band`` (1-based) is read with its mask
(``read(band, masked=True)``: nodata, mask bands, alpha), heights are
``raw * scale + offset`` (the band's GDAL scale and offset) times
``z_scale``; a grey palette is looked up; colour images are refused unless
their R, G and B are equal. A raster GDAL finds no georeferencing in (a plain
PNG heightmap, a TIFF without GeoTIFF tags) is read like a heightmap: it
needs ``resolution`` and its lower-left pixel is centred at (0, 0). Rotated or
sheared geotransforms and rasters georeferenced only by ground control points
are refused (warp them first, e.g. ``gdalwarp``).

Orientation: rasters store their north row first; a :class:`Terrain` stores
the lowest y first, so every image-like format (GDAL rasters, ASCII grid,
PGM) is flipped on reading and writing (a south-up GeoTIFF, with a positive
y pixel size, is not).

Units and CRS: a :class:`Terrain` is metric. A file in a geographic CRS
(degrees, e.g. EPSG:4326 SRTM or Copernicus DEMs, or a planetary lon/lat
CRS) is reprojected on load (:mod:`roughnav.terrain.georef`) to the metric
CRS ``crs`` names, or, when none is named, to the UTM zone of the map centre
(Earth) or an azimuthal equidistant projection centred on the map (another
body); the target cell size is ``resolution`` or the source's ground cell
size at the map centre (its smaller side). A projected CRS in feet is
reprojected when ``crs`` names a metric CRS and refused otherwise. ``crs``
on a file without a CRS declares it. A file's cell size is never overridden:
a ``resolution`` that differs from it is an error naming both.

Unknown terrain is NaN. Every failure is a :class:`RasterError` (an
:class:`~roughnav.errors.InputError`, a ``ValueError``) whose message starts
with the file path and says what was expected. A header that declares more
than :data:`MAX_CELLS` cells, or more than the memory limit
(:func:`roughnav.planning.budget.memory_limit_mb`) allows, is refused before
any data is read or inflated. Writers are atomic (a temporary file in the
destination directory, then a rename) and give the files the permissions of
a new file under the umask (0644 normally).
"""

from __future__ import annotations

import io
import os
import re
import warnings
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import IO, Any, TypedDict, Unpack, cast

import numpy as np
from numpy.typing import NDArray

from roughnav.errors import InputError
from roughnav.io.atomic import atomic_path, atomic_write
from roughnav.terrain import georef
from roughnav.terrain.grid import Terrain

__all__ = [
    "MAX_CELLS",
    "ROW_ORDERS",
    "RasterError",
    "RasterInfo",
    "read_raster",
    "read_raster_info",
    "terrain_from_array",
    "terrain_from_xarray",
    "terrain_to_xarray",
    "write_asc",
    "write_geotiff",
    "write_npy",
    "write_npz",
    "write_pgm",
    "write_png_heightmap",
]

_RTOL = 1e-9  # relative tolerance when a file's resolution meets the caller's

#: Largest grid read [cells] (2 GiB as float64): a corrupt or hostile header must not make the reader
#: allocate what the file does not hold (decompression bombs in PNG, TIFF and .npz).
MAX_CELLS = 2**28
#: Bytes per cell a read holds at its peak (raw samples, mask, float64 heights, the Terrain's copy).
_READ_BYTES_PER_CELL = 32
#: Values of ``row_order``: which edge row 0 of a ``.npy`` array is.
ROW_ORDERS = ("south", "north")
#: The formats read without GDAL.
_OWN_FORMATS = (".npy", ".npz", ".asc", ".pgm")
#: GDAL drivers a file of these extensions must be read with.
_DRIVERS = {".tif": "GTiff", ".tiff": "GTiff", ".png": "PNG"}


class RasterError(InputError):
    """An elevation file that cannot be read as asked; the message starts with the path.

    Parameters
    ----------
    message : str
        The full message.
    option : str, optional
        The argument of :func:`read_raster` the error is about (``"resolution"``,
        ``"band"``, ``"crs"``, ``"row_order"``, ``"z_scale"``), None for the file itself.
    """

    def __init__(self, message: str, option: str | None = None) -> None:
        super().__init__(message)
        self.option = option

    def __reduce__(self) -> tuple[Any, ...]:
        return (RasterError, (str(self), self.option))


@dataclass(frozen=True)
class RasterInfo:
    """What :func:`read_raster_info` found and did besides the grid.

    Attributes
    ----------
    driver : str
        ``"npy"``, ``"npz"``, ``"asc"``, ``"pgm"`` or the GDAL driver (``"GTiff"``, ``"PNG"``...).
    band : int
        The band read (1-based).
    source_crs : str or None
        The file's CRS (:func:`~roughnav.terrain.georef.crs_text`), None without one.
    reprojected : str or None
        How the grid was reprojected (source and target CRS, why that target,
        cell size), None when it was not.
    """

    driver: str
    band: int = 1
    source_crs: str | None = None
    reprojected: str | None = None


@dataclass(frozen=True)
class _Raw:
    """A grid as a reader found it: heights row 0 = south, cell size, origin and CRS from the file."""

    z: NDArray[Any]
    cell: tuple[float, float] | None  # (x, y) cell size [CRS units]; None: the file carries none
    origin: tuple[float, float]  # centre of cell (0, 0)
    crs: Any = None  # a CRS string as the file holds it, a rasterio CRS, or None
    driver: str = ""


# ====================================================================== reading
class RasterOptions(TypedDict, total=False):
    """The keyword options of :func:`read_raster`, declared once for the readers that pass them on.

    Their meaning and defaults are those of :func:`read_raster`.
    """

    resolution: float | None
    z_scale: float
    band: int
    crs: str | None
    row_order: str | None


def read_raster(
    path: str | PathLike[str],
    *,
    resolution: float | None = None,
    z_scale: float = 1.0,
    band: int = 1,
    crs: str | None = None,
    row_order: str | None = None,
) -> Terrain:
    """Read an elevation file into a :class:`Terrain`.

    Parameters
    ----------
    path : path-like
        The file; ``.npy``, ``.npz``, ``.asc`` and ``.pgm`` (case-insensitive)
        are read by roughnav, anything else by GDAL (see the module documentation).
    resolution : float, optional
        Cell size [m]. Required for files without one (``.npy``, ``.pgm``,
        heightmaps, an ``.npz`` without ``resolution``); for files that carry
        one it must agree with it to a relative 1e-9; for a file reprojected
        on load it is the target cell size.
    z_scale : float
        Metres per stored unit, > 0 (for heightmaps: per grey level), applied
        after the band's scale and offset.
    band : int
        The band read from a multi-band raster (1-based).
    crs : str, optional
        A metric CRS (``"EPSG:32617"``, a PROJ string, WKT): the CRS a file in
        another CRS is reprojected to; for a file without a CRS, its CRS.
    row_order : {"south", "north"}, optional
        Which edge row 0 of a ``.npy`` array is (default ``"south"``, as
        :func:`write_npy` writes; ``"north"`` for an array saved from
        rasterio's ``read(1)``). Other formats state their own orientation.

    Returns
    -------
    Terrain
        Elevation [m] (NaN where the file says no data), resolution, origin and CRS.

    Raises
    ------
    RasterError
        With a message that starts with the path: missing file, unknown
        format, unreadable, corrupt or truncated content, no or a
        contradictory resolution, non-square cells, a rotated grid, an
        unknown CRS or one in feet without a metric ``crs``, a band out of
        range, data that is not 2-D, a grid without a single known cell, a
        grid too large for :data:`MAX_CELLS` or the memory limit.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> p = os.path.join(d, "dem.asc")
    >>> write_asc(Terrain(np.arange(6.0).reshape(2, 3), 0.5, (10.0, 20.0)), p)
    >>> t = read_raster(p)
    >>> t.resolution, t.origin, float(t.elevation[1, 2])
    (0.5, (10.0, 20.0), 5.0)
    """
    return read_raster_info(path, resolution=resolution, z_scale=z_scale, band=band, crs=crs, row_order=row_order)[0]


def read_raster_info(path: str | PathLike[str], **options: Unpack[RasterOptions]) -> tuple[Terrain, RasterInfo]:
    """:func:`read_raster`, and what it found and did (driver, band, source CRS, reprojection).

    Parameters
    ----------
    path : path-like
        The file.
    **options
        The keyword arguments of :func:`read_raster` (``resolution``,
        ``z_scale``, ``band``, ``crs``, ``row_order``), with its defaults.

    Returns
    -------
    terrain : Terrain
    info : RasterInfo
    """
    unknown = sorted(set(options) - RasterOptions.__optional_keys__)
    if unknown:
        raise TypeError(f"read_raster_info() got unexpected keyword arguments {unknown}")
    band = options.get("band", 1)
    crs = options.get("crs")
    row_order = options.get("row_order")
    p = Path(os.fspath(path))
    res, zs = _check_numbers(str(p), options.get("resolution"), options.get("z_scale", 1.0))
    if isinstance(band, bool) or not isinstance(band, (int, np.integer)) or band < 1:
        raise RasterError(f"{p}: band must be a positive integer (1 = the first band), got {band!r}", "band")
    if row_order is not None and row_order not in ROW_ORDERS:
        raise RasterError(f"{p}: row_order must be 'south' or 'north', got {row_order!r}", "row_order")
    if not p.exists():
        raise RasterError(f"{p}: no such file (expected an elevation file)")
    if not p.is_file():
        raise RasterError(f"{p}: not a regular file (expected an elevation file)")
    ext = p.suffix.lower()
    if ext in _OWN_FORMATS:
        if band != 1:
            raise RasterError(f"{p}: band {band} does not exist; a {ext} file holds one band", "band")
        try:
            z, file_res, origin, file_crs = _OWN_READERS[ext](p)
        except RasterError:
            raise
        except ValueError as exc:  # the readers' messages start with the path
            raise RasterError(str(exc)) from exc
        if row_order is not None and ext != ".npy":
            raise RasterError(
                f"{p}: row_order applies to .npy arrays only; a {ext} file states its own orientation", "row_order"
            )
        if row_order == "north":
            z = z[::-1]
        cell = None if file_res is None else (file_res, file_res)
        raw = _Raw(z, cell, origin, file_crs, ext[1:])
    else:
        if row_order is not None:
            raise RasterError(
                f"{p}: row_order applies to .npy arrays only; a georeferenced raster states its own orientation",
                "row_order",
            )
        raw = _read_gdal(p, int(band))
    return _finish(str(p), raw, res, zs, crs, int(band))


def terrain_from_array(
    z: Any,
    transform: Any,
    crs: Any = None,
    *,
    resolution: float | None = None,
    target_crs: str | None = None,
    where: str = "<array>",
) -> tuple[Terrain, RasterInfo]:
    """A terrain from a north-first array and its GDAL geotransform (the geometry of :func:`read_raster`).

    Parameters
    ----------
    z : array_like of shape (H, W)
        Heights [m], row 0 the northern edge (as rasterio's ``read(1)``
        returns them); NaN unknown.
    transform : affine.Affine or sequence of 6 floats
        Pixel (col, row) to world, GDAL convention (``a, b, c, d, e, f``).
    crs : str or rasterio.crs.CRS, optional
        The array's CRS.
    resolution, target_crs
        As ``resolution`` and ``crs`` of :func:`read_raster`.
    where : str
        Name of the data in error messages.

    Returns
    -------
    terrain : Terrain
    info : RasterInfo
    """
    from affine import Affine

    tr = transform if isinstance(transform, Affine) else Affine(*tuple(transform)[:6])
    a = np.asarray(z)
    if a.dtype.kind not in "biuf" or a.ndim != 2:
        raise RasterError(f"{where}: expected a 2-D numeric array of heights, got {a.dtype} of shape {a.shape}")
    try:
        src_crs = None if crs is None else georef.parse_crs(crs)
    except ValueError as exc:
        raise RasterError(f"{where}: {exc}", "crs") from None
    zs, cell, origin = _from_transform(where, np.asarray(a, dtype=np.float64), tr)
    res, _ = _check_numbers(where, resolution, 1.0)
    return _finish(where, _Raw(zs, cell, origin, src_crs, "array"), res, 1.0, target_crs, 1)


def terrain_from_xarray(da: Any, *, resolution: float | None = None, target_crs: str | None = None) -> Terrain:
    """The terrain of a 2-D DataArray (see :meth:`Terrain.from_xarray`)."""
    from affine import Affine

    if getattr(da, "ndim", None) != 2 or set(da.dims) != {"x", "y"}:
        raise RasterError(
            f"<DataArray>: expected a 2-D array with dims ('y', 'x'), got dims {getattr(da, 'dims', None)}"
        )
    da = da.transpose("y", "x")
    z = np.array(da.values, dtype=np.float64)
    rio = _rio(da)
    if rio is not None:
        transform, crs, nodata = rio.transform(), rio.crs, rio.nodata
    else:
        x = np.asarray(da["x"].values, dtype=np.float64)
        y = np.asarray(da["y"].values, dtype=np.float64)
        if x.size < 2 or y.size < 2:
            raise RasterError(f"<DataArray>: expected at least 2x2 cells, got shape {z.shape}")
        dx, dy = (x[-1] - x[0]) / (x.size - 1), (y[-1] - y[0]) / (y.size - 1)
        for name, v, step in (("x", x, dx), ("y", y, dy)):
            if not np.allclose(np.diff(v), step, rtol=1e-9, atol=0.0):
                raise RasterError(f"<DataArray>: the {name} coordinates are not evenly spaced")
        transform = Affine(dx, 0.0, x[0] - 0.5 * dx, 0.0, dy, y[0] - 0.5 * dy)
        ref = da.coords.get(da.attrs.get("grid_mapping", "spatial_ref"))
        attrs = {} if ref is None else ref.attrs
        crs = attrs.get("crs_wkt") or attrs.get("spatial_ref") or None
        nodata = da.attrs.get("_FillValue")
    if nodata is not None and np.isfinite(nodata):
        z[z == nodata] = np.nan
    return terrain_from_array(z, transform, crs, resolution=resolution, target_crs=target_crs, where="<DataArray>")[0]


def _rio(da: Any) -> Any:
    """The rioxarray accessor of ``da`` (None without rioxarray)."""
    try:
        import rioxarray  # noqa: F401  (registers the .rio accessor)
    except ImportError:
        return None
    return da.rio


def terrain_to_xarray(terrain: Terrain, name: str = "elevation") -> Any:
    """The terrain as a DataArray, north row first (see :meth:`Terrain.to_xarray`)."""
    import xarray as xr

    da = xr.DataArray(
        np.array(terrain.elevation[::-1]),
        dims=("y", "x"),
        coords={"y": terrain.y[::-1].copy(), "x": terrain.x},
        name=name,
        attrs={"units": "m", "long_name": "terrain height"},
    )
    crs = None if terrain.crs is None else georef.parse_crs(terrain.crs)
    if _rio(da) is not None:
        if crs is not None:
            da = da.rio.write_crs(crs)
        return da.rio.write_transform(terrain.transform)
    attrs = {"GeoTransform": " ".join(repr(float(v)) for v in terrain.transform.to_gdal())}
    if crs is not None:
        wkt = crs.to_wkt()
        attrs.update(crs_wkt=wkt, spatial_ref=wkt)
    da = da.assign_coords(spatial_ref=xr.DataArray(np.int64(0), attrs=attrs))
    da.encoding["grid_mapping"] = "spatial_ref"
    return da


def _check_numbers(where: str, resolution: Any, z_scale: Any) -> tuple[float | None, float]:
    res = None
    if resolution is not None:
        res = _float_or_none(resolution)
        if isinstance(resolution, bool) or res is None or not np.isfinite(res) or res <= 0.0:
            raise RasterError(
                f"{where}: resolution must be a positive number of metres, got {resolution!r}", "resolution"
            )
    zs = _float_or_none(z_scale)
    if zs is None or not np.isfinite(zs) or zs <= 0.0:
        raise RasterError(
            f"{where}: z_scale must be a positive number of metres per stored unit, got {z_scale!r}", "z_scale"
        )
    return res, zs


def _float_or_none(v: Any) -> float | None:
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


# ---------------------------------------------------------------------- geometry and CRS: one place
def _finish(
    where: str, raw: _Raw, resolution: float | None, z_scale: float, crs: str | None, band: int
) -> tuple[Terrain, RasterInfo]:
    """The terrain of a grid as read: CRS checks, reprojection, cell size, origin; then the Terrain."""
    target = None
    if crs is not None:
        try:
            target = georef.parse_crs(crs)
        except ValueError as exc:
            raise RasterError(f"{where}: crs: {exc}", "crs") from None
        if not georef.is_metric(target):
            raise RasterError(
                f"{where}: crs = {crs!r} is not a projected CRS in metres (its unit: {georef.unit_text(target)}); "
                "expected a metric CRS such as a UTM zone 'EPSG:326nn'",
                "crs",
            )
    src = raw.crs
    if src is not None and not hasattr(src, "to_wkt"):  # a string from an .npz
        try:
            src = georef.parse_crs(src)
        except ValueError as exc:
            raise RasterError(f"{where}: the file's CRS: {exc}") from None
    z = np.asarray(raw.z, dtype=np.float64) * z_scale
    # an .npz keeps its CRS string as written (files saved before stay byte-identical); others are named by GDAL
    source_text = None if src is None else (raw.crs if raw.driver == "npz" else georef.crs_text(src))
    note: str | None = None
    out_crs: str | None
    if src is not None and (not georef.is_metric(src) or (target is not None and target != src)):
        z, res, origin, out_crs, note = _reproject(where, raw, z, src, target, resolution)
    else:
        res = _resolve_resolution(where, raw.cell, resolution, src)
        origin = raw.origin
        out_crs = source_text if target is None else georef.crs_text(target)
    try:
        terrain = Terrain(z, res, origin, out_crs)
    except ValueError as exc:
        raise RasterError(f"{where}: {exc}") from exc
    if not terrain.known.any():
        raise RasterError(
            f"{where}: no known cell (every value is NaN, infinite or NODATA); "
            "expected an elevation grid with known cells"
        )
    return terrain, RasterInfo(raw.driver, band, source_text, note)


def _reproject(
    where: str, raw: _Raw, z: NDArray[np.float64], src: Any, target: Any, resolution: float | None
) -> tuple[NDArray[np.float64], float, tuple[float, float], str, str]:
    """Reproject a grid in a non-metric (or another) CRS to ``target`` or the automatic metric CRS."""
    from affine import Affine

    unit = georef.unit_text(src)
    if not (src.is_geographic or src.is_projected):
        raise RasterError(
            f"{where}: unsupported CRS (neither geographic nor projected): {georef.short_text(src)}", "crs"
        )
    if target is None and not src.is_geographic:
        raise RasterError(
            f"{where}: the file's CRS {georef.short_text(src)} is in {unit}, not metres; name a metric CRS to "
            "reproject it to (crs = 'EPSG:...', [terrain] crs in a problem file)",
            "crs",
        )
    if raw.cell is None:
        raise RasterError(f"{where}: the file has a CRS but no cell size; expected a georeferenced grid")
    h, w = z.shape
    dx, dy = raw.cell
    x0, y0 = raw.origin
    transform = Affine(dx, 0.0, x0 - 0.5 * dx, 0.0, -dy, y0 + (h - 0.5) * dy)
    why = "named by crs" if target is not None else ""
    if target is None:
        lon, lat = georef.pixel_to_world(transform, 0.5 * w, 0.5 * h)
        try:
            target, why = georef.auto_metric_crs(src, float(lon), float(lat))
        except ValueError as exc:
            raise RasterError(f"{where}: cannot choose a metric CRS: {exc}", "crs") from None
    try:
        res = resolution if resolution is not None else georef.ground_cell_size(src, target, transform, (h, w))
        zn, tr = georef.reproject_grid(z[::-1], transform, src, target, res, _cell_limit())
    except ValueError as exc:
        raise RasterError(f"{where}: cannot reproject from {georef.short_text(src)}: {exc}", "crs") from None
    z2, cell, origin = _from_transform(where, zn, tr)
    out = georef.crs_text(target)
    note = (
        f"reprojected from {georef.short_text(src)} ({unit}) to {georef.short_text(target)} ({why}) "
        f"at {cell[0]:g} m cells, bilinear: {z2.shape[1]} x {z2.shape[0]} cells"
    )
    return z2, cell[0], origin, out, note


def _resolve_resolution(where: str, cell: tuple[float, float] | None, given: float | None, crs: Any = None) -> float:
    """The cell size from the file and/or the caller; square cells; they must agree."""
    if cell is None:
        if given is None:
            raise RasterError(
                f"{where}: the file carries no cell size; pass resolution=<metres per cell> "
                "(e.g. Terrain.load(path, resolution=0.1); resolution_m in a problem file)",
                "resolution",
            )
        return given
    dx, dy = cell
    for v in (dx, dy):
        if not np.isfinite(v) or v <= 0.0:
            raise RasterError(f"{where}: cell size in the file must be a positive number, got {v!r}")
    unit = "m" if crs is None else ("m" if georef.is_metric(crs) else georef.unit_text(crs))
    if abs(dx - dy) > _RTOL * max(dx, dy):
        raise RasterError(
            f"{where}: non-square cells: x = {dx!r} {unit}, y = {dy!r} {unit}; roughnav needs square cells "
            "(resample the raster first, e.g. gdalwarp -tr)"
        )
    if given is not None and abs(given - dx) > _RTOL * max(abs(given), abs(dx)):
        raise RasterError(
            f"{where}: resolution={given!r} m contradicts the file's cell size {dx!r} m; "
            "omit resolution (resolution_m) or pass the file's value (resample with resample_m)",
            "resolution",
        )
    return dx


def _from_transform(
    where: str, z: NDArray[Any], tr: Any
) -> tuple[NDArray[Any], tuple[float, float], tuple[float, float]]:
    """Heights row 0 = south, cell size and cell-centre origin of a grid with a GDAL geotransform.

    Columns running west and rows running north (a south-up raster) are
    reordered; rotated or sheared transforms are refused.
    """
    a, b, c, d, e, f = (float(v) for v in tuple(tr)[:6])
    if b != 0.0 or d != 0.0:
        raise RasterError(
            f"{where}: rotated or sheared grid (geotransform {a!r}, {b!r}, {c!r}, {d!r}, {e!r}, {f!r}); "
            "expected a north-up grid: warp it first (gdalwarp)"
        )
    if not all(np.isfinite(v) for v in (a, c, e, f)) or a == 0.0 or e == 0.0:
        raise RasterError(f"{where}: degenerate geotransform ({a!r}, {b!r}, {c!r}, {d!r}, {e!r}, {f!r})")
    h, w = z.shape[:2]
    if a < 0.0:  # columns run towards -x
        z, c, a = z[:, ::-1], c + a * w, -a
    if e < 0.0:  # north-up: file row 0 is the northern edge
        return z[::-1], (a, -e), (c + 0.5 * a, f + e * (h - 0.5))
    return z, (a, e), (c + 0.5 * a, f + 0.5 * e)


# ---------------------------------------------------------------------- size and memory before reading
def _cell_limit() -> int:
    """The largest grid read [cells]: :data:`MAX_CELLS`, or less when the memory limit says so."""
    from roughnav.planning.budget import memory_limit_mb  # lazy: planning sits above terrain

    by_memory = int(memory_limit_mb() * 2**20 // _READ_BYTES_PER_CELL)
    return min(MAX_CELLS, by_memory)


def _check_budget(where: str, shape: tuple[int, ...]) -> None:
    """Refuse a declared grid larger than :func:`_cell_limit` cells (before any data is read)."""
    cells = float(np.prod(np.asarray(shape, dtype=np.float64))) if shape else 1.0
    if cells > MAX_CELLS:
        raise RasterError(
            f"{where}: the file declares a grid of shape {tuple(shape)}, more than the {MAX_CELLS} cells "
            "roughnav reads (crop or resample it first)"
        )
    if cells > _cell_limit():
        from roughnav.planning.budget import memory_limit_mb

        raise RasterError(
            f"{where}: the file declares a grid of shape {tuple(shape)}: reading it needs about "
            f"{cells * _READ_BYTES_PER_CELL / 2**20:.0f} MiB, more than the memory limit of {memory_limit_mb():g} MiB "
            "(ROUGHNAV_MEMORY_LIMIT_MB; crop or resample the file first)"
        )


# ---------------------------------------------------------------------- GDAL (rasterio)
def _read_gdal(p: Path, band: int) -> _Raw:
    """One band of any raster GDAL reads, with its mask, scale/offset, geotransform and CRS."""
    import rasterio
    from rasterio.enums import ColorInterp
    from rasterio.errors import NotGeoreferencedWarning, RasterioError

    ext = p.suffix.lower()
    driver = _DRIVERS.get(ext)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.open(p, driver=driver) as src:
                h, w, count = int(src.height), int(src.width), int(src.count)
                if src.subdatasets:
                    # a multi-page TIFF (or a container of several rasters): GDAL opens the first only
                    raise RasterError(
                        f"{p}: holds {len(src.subdatasets)} rasters (pages or subdatasets); roughnav reads "
                        "one: extract the one to plan on (e.g. gdal_translate GTIFF_DIR:2:FILE out.tif)"
                    )
                _check_budget(str(p), (h, w))
                if band > count:
                    raise RasterError(
                        f"{p}: band {band} does not exist; the file has {count} band(s) "
                        f"(expected band 1..{count}; [terrain] band in a problem file)",
                        "band",
                    )
                dtype = np.dtype(src.dtypes[band - 1])
                if dtype.kind not in "biuf":
                    raise RasterError(f"{p}: expected numeric samples, band {band} holds {dtype}")
                tr, crs = src.transform, src.crs
                georeferenced = not (tr.is_identity and crs is None)
                if not georeferenced and (src.gcps[0] or src.rpcs is not None):
                    raise RasterError(
                        f"{p}: georeferenced by ground control points or RPCs only (a warped grid); "
                        "expected a geotransform: warp it first (gdalwarp)"
                    )
                data = src.read(band, masked=True)
                interp = tuple(src.colorinterp)
                z = np.where(np.ma.getmaskarray(data), np.nan, np.ma.getdata(data).astype(np.float64))
                if interp[band - 1] == ColorInterp.palette:
                    z = _grey_palette(p, src.colormap(band), np.ma.getdata(data), z)
                elif interp[band - 1] in (ColorInterp.red, ColorInterp.green, ColorInterp.blue) and count >= 3:
                    _refuse_colour(p, src, interp, np.ma.getdata(data))
                scale = float(src.scales[band - 1] or 1.0)
                offset = float(src.offsets[band - 1] or 0.0)
                drv = str(src.driver)
    except RasterError:
        raise
    except (RasterioError, OSError, ValueError, _gdal_error_type()) as exc:
        cause = exc.__cause__ or exc
        what = {"GTiff": "GeoTIFF", "PNG": "PNG"}.get(driver or "", "raster GDAL can read")
        if driver is None and "not recognized" in str(exc):
            raise RasterError(
                f"{p}: not a raster GDAL can read, nor one of roughnav's own formats (extension {p.suffix!r}; "
                f"expected {', '.join(_OWN_FORMATS)} or a GDAL raster such as .tif, .vrt, .img, .cub, .png)"
            ) from None
        kind = "TIFF" if what == "GeoTIFF" else what
        raise RasterError(
            f"{p}: not a readable {kind} file (truncated or corrupt? expected a {what}): {cause}"
        ) from None
    if scale != 1.0 or offset != 0.0:
        z = z * scale + offset
    if not georeferenced:
        return _Raw(z[::-1], None, (0.0, 0.0), None, drv)
    zs, cell, origin = _from_transform(str(p), z, tr)
    return _Raw(zs, cell, origin, crs, drv)


def _gdal_error_type() -> type[Exception]:
    """The base class of the GDAL errors rasterio raises as they are (``CPLE_*``; not public in rasterio)."""
    try:
        from rasterio._err import CPLE_BaseError
    except ImportError:  # pragma: no cover - a rasterio that moved it: its errors become RasterioError
        from rasterio.errors import RasterioError as CPLE_BaseError
    return cast(type[Exception], CPLE_BaseError)


def _grey_palette(p: Path, cmap: dict[int, Any], idx: NDArray[Any], z: NDArray[np.float64]) -> NDArray[np.float64]:
    """Heights of a palette raster: the palette's grey levels (a colour palette is refused)."""
    lut = np.zeros(max(cmap) + 1 if cmap else 1, dtype=np.float64)
    for k, rgba in cmap.items():  # at most 65536 entries
        if not rgba[0] == rgba[1] == rgba[2]:
            raise RasterError(f"{p}: expected a grey heightmap, the palette holds colours (entry {k}: {rgba})")
        lut[k] = rgba[0]
    if idx.size and int(idx.max()) >= lut.size:
        raise RasterError(f"{p}: the palette raster refers to colours beyond its palette")
    return np.where(np.isnan(z), np.nan, lut[idx.astype(np.int64)])


def _refuse_colour(p: Path, src: Any, interp: tuple[Any, ...], first: NDArray[Any]) -> None:
    """Refuse an RGB image whose red, green and blue differ (a grey image stored as RGB is fine)."""
    from rasterio.enums import ColorInterp

    rgb = [interp.index(c) + 1 for c in (ColorInterp.red, ColorInterp.green, ColorInterp.blue) if c in interp]
    for b in rgb:
        if not np.array_equal(src.read(b), first):
            raise RasterError(
                f"{p}: expected a grey heightmap or an elevation band, the image holds colour "
                f"(R, G, B differ; {src.count} bands of shape {(src.height, src.width)})"
            )


_Own = tuple[NDArray[Any], float | None, tuple[float, float], str | None]


def _check_2d(p: Path, a: NDArray[Any], what: str) -> NDArray[Any]:
    """Squeeze single bands; refuse anything that is not one 2-D grid."""
    if a.ndim == 3 and a.shape[-1] == 1:
        a = a[..., 0]
    elif a.ndim == 3 and a.shape[0] == 1:
        a = a[0]
    if a.ndim != 2:
        raise ValueError(f"{p}: expected 2-D elevation data (one band), the {what} holds shape {a.shape}")
    return a


def _read_bytes(p: Path) -> bytes:
    try:
        return p.read_bytes()
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the file ({exc})") from exc


# ---------------------------------------------------------------------- numpy
_NPY_MAGIC = b"\x93NUMPY"


def _read_npy(p: Path) -> _Own:
    raw = _read_bytes(p)
    if not raw.startswith(_NPY_MAGIC):
        # np.load would take a zip for an .npz archive and text for nothing at all
        raise ValueError(f"{p}: not a .npy file (magic {raw[:6]!r}; expected {_NPY_MAGIC!r}, a 2-D numeric array)")
    try:
        with _npz_errors(p, _NPY_UNREADABLE, _NPY_UNREADABLE):
            _check_npy_header(str(p), io.BytesIO(raw), len(raw))
            a = np.load(io.BytesIO(raw), allow_pickle=False)
    except MemoryError:
        raise ValueError(f"{p}: the .npy header declares an array too large to allocate") from None
    return _numeric_2d(p, a, ".npy array"), None, (0.0, 0.0), None


_NPY_UNREADABLE = (
    "not a readable .npy array of numbers (expected a 2-D numeric array; pickled object arrays are refused)"
)


def _check_npy_header(where: str, f: IO[bytes], size: int) -> None:
    """Refuse what numpy would allocate or fail on with its own words, from the header of a ``.npy`` stream.

    ``f`` is at the start of the stream (an ``.npy`` file, or a member of
    an ``.npz`` archive) of ``size`` bytes; refused with ``where`` first: a
    negative dimension, more cells than roughnav reads, a payload shorter
    than the declared shape.
    """
    major, _ = np.lib.format.read_magic(f)
    read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
    shape, _, dtype = read_header(f)
    if any(int(n) < 0 for n in shape):
        raise ValueError(f"{where}: the header declares the shape {tuple(shape)}; expected dimensions >= 0")
    _check_budget(where, tuple(shape))
    cells = int(np.prod(shape, dtype=np.float64)) if shape else 1
    if dtype.itemsize and cells * dtype.itemsize > size - f.tell():
        raise ValueError(
            f"{where}: truncated: the header declares {shape} of {dtype} ({cells * dtype.itemsize} bytes), "
            f"the file holds {size - f.tell()}"
        )


def _numeric_2d(p: Path, a: Any, what: str) -> NDArray[Any]:
    a = np.asarray(a)
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{p}: expected a numeric elevation array, the {what} has dtype {a.dtype}")
    return _check_2d(p, a, what)


@contextmanager
def _npz_errors(p: Path, unreadable: str, other: str) -> Iterator[None]:
    """Turn the errors of the block into ``ValueError("{p}: {what}: {error}")``.

    A ValueError whose message already starts with the path passes as it is;
    another ValueError gets ``unreadable``, any other exception ``other``.
    """
    try:
        yield
    except ValueError as exc:
        if str(exc).startswith(str(p)):
            raise
        raise ValueError(f"{p}: {unreadable}: {exc}") from exc
    except Exception as exc:
        raise ValueError(f"{p}: {other}: {exc}") from exc


_NPZ_UNREADABLE = "not a readable .npz archive of numeric arrays"
_NPZ_MEMBERS = ("elevation.npy", "resolution.npy", "origin.npy", "crs.npy")


def _read_npz(p: Path) -> _Own:
    with _npz_errors(p, _NPZ_UNREADABLE, _NPZ_UNREADABLE):
        # numpy leaks the handle of a path it fails to open as a zip; pass our own
        raw = _read_bytes(p)
        if zipfile.is_zipfile(io.BytesIO(raw)):
            with zipfile.ZipFile(io.BytesIO(raw)) as archive:
                # the inflated sizes bound what numpy will allocate (zipfile stops at file_size)
                inflated = sum(i.file_size for i in archive.infolist())
                if inflated > 8 * MAX_CELLS + 2**20:
                    raise ValueError(
                        f"{p}: the .npz archive inflates to {inflated} bytes, more than the {MAX_CELLS} "
                        "float64 cells roughnav reads"
                    )
                for info in archive.infolist():  # the members read below: their headers before numpy's allocation
                    if info.filename in _NPZ_MEMBERS:
                        with archive.open(info) as stream:
                            _check_npy_header(f"{p}: .npz member {info.filename!r}", stream, info.file_size)
        f = np.load(io.BytesIO(raw), allow_pickle=False)
    if not isinstance(f, np.lib.npyio.NpzFile):
        raise ValueError(
            f"{p}: expected an .npz archive (keys elevation, optional resolution, origin, crs), "
            "found a single .npy array"
        )
    try:
        with _npz_errors(
            p, ".npz archive holds an unreadable array (pickled objects are refused)", "corrupt .npz archive"
        ):
            keys = set(f.files)
            if "elevation" not in keys:
                raise ValueError(
                    f"{p}: .npz archive has no 'elevation' array (found keys {sorted(keys)}); "
                    "expected keys elevation, optional resolution, origin, crs"
                )
            z = f["elevation"]
            res = f["resolution"] if "resolution" in keys else None
            origin = f["origin"] if "origin" in keys else None
            crs = f["crs"] if "crs" in keys else None
    finally:
        f.close()
    for name, member in (("elevation", z), ("resolution", res), ("origin", origin), ("crs", crs)):
        if member is not None and not isinstance(member, np.ndarray):
            # numpy returns the raw bytes of a member without the .npy suffix
            raise ValueError(f"{p}: .npz member {name!r} is not a .npy array (found {type(member).__name__})")
    z = _numeric_2d(p, z, "'elevation' array")
    file_res = None
    if res is not None:
        if res.size != 1 or res.dtype.kind not in "biuf":
            raise ValueError(f"{p}: 'resolution' must be one number [m], got {res!r}")
        file_res = float(res.reshape(()))
    o = (0.0, 0.0)
    if origin is not None:
        if origin.shape != (2,) or origin.dtype.kind not in "biuf":
            raise ValueError(f"{p}: 'origin' must be two numbers (x, y) [m], got {origin!r}")
        o = (float(origin[0]), float(origin[1]))
    c = None
    if crs is not None:
        if crs.size != 1 or crs.dtype.kind != "U":
            raise ValueError(f"{p}: 'crs' must be one string, got {crs!r}")
        c = str(crs.reshape(())) or None
    return z, file_res, o, c


# ---------------------------------------------------------------------- ESRI ASCII grid
_ASC_KEYS = {
    "ncols",
    "nrows",
    "xllcorner",
    "xllcenter",
    "yllcorner",
    "yllcenter",
    "cellsize",
    "dx",
    "dy",
    "nodata_value",
}
_ASC_HEADER_RE = re.compile(r"\s*([A-Za-z_]+)[ \t]+(\S+)[ \t]*(?:\r?\n|$)")


def _read_asc(p: Path) -> _Own:
    raw = _read_bytes(p)
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{p}: not an ESRI ASCII grid (non-ASCII bytes at offset {exc.start})") from exc
    # 1) header: "key value" lines until the first line that starts with a number
    header: dict[str, str] = {}
    pos = 0
    while True:
        m = _ASC_HEADER_RE.match(text, pos)
        if m is None:
            break
        key = m.group(1).lower()
        if key in ("nan", "inf", "infinity"):  # a data row of two values, not a header line
            break
        if key not in _ASC_KEYS:
            raise ValueError(
                f"{p}: unknown ESRI ASCII grid header key {m.group(1)!r}; expected "
                "ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize (or dx, dy), NODATA_value"
            )
        if key in header:
            raise ValueError(f"{p}: ESRI ASCII grid header repeats {m.group(1)!r}")
        header[key] = m.group(2)
        pos = m.end()

    def num(key: str) -> float:
        try:
            return float(header[key])
        except ValueError as exc:
            raise ValueError(f"{p}: ESRI ASCII grid header {key} = {header[key]!r} is not a number") from exc

    for key in ("ncols", "nrows"):
        if key not in header:
            raise ValueError(f"{p}: ESRI ASCII grid header lacks {key} (truncated or not an .asc file?)")
    ncols, nrows = num("ncols"), num("nrows")
    if (
        not (np.isfinite(ncols) and np.isfinite(nrows))
        or ncols != int(ncols)
        or nrows != int(nrows)
        or min(ncols, nrows) < 1
    ):
        raise ValueError(
            f"{p}: ESRI ASCII grid ncols={header['ncols']}, nrows={header['nrows']} must be positive integers"
        )
    w, h = int(ncols), int(nrows)
    # 2) cell size: cellsize, or dx and dy that must be equal
    if "cellsize" in header:
        if "dx" in header or "dy" in header:
            raise ValueError(f"{p}: ESRI ASCII grid header has both cellsize and dx/dy; expected one of them")
        res = num("cellsize")
    elif "dx" in header and "dy" in header:
        dx, dy = num("dx"), num("dy")
        if abs(dx - dy) > _RTOL * max(abs(dx), abs(dy)):
            raise ValueError(
                f"{p}: non-square cells dx={dx!r} m, dy={dy!r} m; roughnav needs square cells (resample the grid first)"
            )
        res = dx
    else:
        raise ValueError(f"{p}: ESRI ASCII grid header lacks cellsize (or dx and dy)")
    # 3) lower-left reference: the corner of the lower-left cell, or its centre
    origin = []
    for axis in ("x", "y"):
        corner, centre = f"{axis}llcorner", f"{axis}llcenter"
        if (corner in header) == (centre in header):
            raise ValueError(f"{p}: ESRI ASCII grid header needs exactly one of {corner}, {centre}")
        origin.append(num(corner) + 0.5 * res if corner in header else num(centre))
    # 4) values: whitespace-separated, north row first
    tokens = text[pos:].split()
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError as exc:
        raise ValueError(f"{p}: ESRI ASCII grid data holds a value that is not a number ({exc})") from exc
    if values.size != w * h:
        raise ValueError(
            f"{p}: ESRI ASCII grid expected nrows*ncols = {h}*{w} = {h * w} values, found {values.size}"
            + (" (truncated file?)" if values.size < w * h else "")
        )
    z = values.reshape(h, w)[::-1]
    if "nodata_value" in header:
        nodata = num("nodata_value")
        z = np.where(z == nodata, np.nan, z) if np.isfinite(nodata) else z
    return z, res, (origin[0], origin[1]), _sidecar_crs(p)


def _sidecar_crs(p: Path) -> str | None:
    """The CRS of an ASCII grid from its ``.prj`` sidecar (ESRI WKT, as GIS tools write it), None without one."""
    prj = next((q for q in (p.with_suffix(".prj"), p.with_suffix(".PRJ")) if q.is_file()), None)
    if prj is None:
        return None
    raw = _read_bytes(prj)
    if len(raw) > 2**20:
        raise ValueError(f"{p}: its .prj sidecar {prj.name} is larger than 1 MiB; expected a WKT CRS")
    try:
        text = raw.decode("utf-8").strip()
    except UnicodeDecodeError:
        raise ValueError(f"{p}: its .prj sidecar {prj.name} is not text; expected a WKT CRS") from None
    return text or None


# ---------------------------------------------------------------------- PGM
_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n]*\n?)*(\S+)")


def _read_pgm(p: Path) -> _Own:
    raw = _read_bytes(p)
    magic = raw[:2]
    if magic not in (b"P2", b"P5"):
        raise ValueError(f"{p}: not a PGM file (magic {magic!r}; expected P2 or P5)")
    # header: width, height, maxval, separated by whitespace and '#' comments
    pos, fields = 2, []
    for name in ("width", "height", "maxval"):
        m = _PGM_TOKEN.match(raw, pos)
        if m is None or not m.group(1).isdigit():
            raise ValueError(f"{p}: PGM header lacks a valid {name} (truncated file?)")
        fields.append(int(m.group(1)))
        pos = m.end()
    w, h, maxval = fields
    if w < 1 or h < 1 or not 0 < maxval <= 65535:
        raise ValueError(f"{p}: PGM header width={w}, height={h}, maxval={maxval}; expected maxval in 1..65535")
    if magic == b"P5":
        if pos >= len(raw) or not raw[pos : pos + 1].isspace():
            raise ValueError(f"{p}: PGM header must end with one whitespace byte before the raster")
        pos += 1
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        nbytes = w * h * dtype.itemsize
        if len(raw) - pos < nbytes:
            raise ValueError(f"{p}: truncated PGM: expected {nbytes} raster bytes for {w}x{h}, found {len(raw) - pos}")
        z = np.frombuffer(raw, dtype=dtype, count=w * h, offset=pos).astype(np.float64)
    else:
        tokens = raw[pos:].split()
        if len(tokens) < w * h:
            raise ValueError(f"{p}: truncated PGM: expected {w * h} values for {w}x{h}, found {len(tokens)}")
        try:
            z = np.array(tokens[: w * h], dtype=np.float64)
        except ValueError as exc:
            raise ValueError(f"{p}: PGM (P2) holds a value that is not a number ({exc})") from exc
        if np.any(z != np.floor(z)) or np.any(z < 0):
            raise ValueError(f"{p}: PGM (P2) values must be non-negative integers")
    if z.max(initial=0.0) > maxval:
        raise ValueError(f"{p}: PGM value {z.max():g} exceeds maxval {maxval}")
    return z.reshape(h, w)[::-1], None, (0.0, 0.0), None


_OWN_READERS: dict[str, Callable[[Path], _Own]] = {
    ".npy": _read_npy,
    ".npz": _read_npz,
    ".asc": _read_asc,
    ".pgm": _read_pgm,
}


# ====================================================================== writing
# Every writer goes through roughnav.io.atomic (temporary file, fsync, rename); the files get the
# permissions of a new file under the umask (0644 normally), like any tool's output.


def write_npz(terrain: Terrain, path: str | PathLike[str]) -> None:
    """Write a terrain as ``.npz`` (elevation, resolution, origin, crs).

    Parameters
    ----------
    terrain : Terrain
        Elevation [m], cell size [m], origin [m] and CRS are stored exactly.
    path : path-like
        Destination; written atomically, no extension is appended.
    """
    arrays: dict[str, Any] = {
        "elevation": np.asarray(terrain.elevation, dtype=np.float64),
        "resolution": np.float64(terrain.resolution),
        "origin": np.asarray(terrain.origin, dtype=np.float64),
    }
    if terrain.crs is not None:
        arrays["crs"] = np.str_(terrain.crs)
    atomic_write(path, lambda f: np.savez_compressed(f, **arrays))


def write_npy(terrain: Terrain, path: str | PathLike[str]) -> None:
    """Write the elevation [m] alone as a float64 ``.npy`` array.

    Resolution, origin and CRS are not kept: pass ``resolution=`` when
    loading it.

    Parameters
    ----------
    terrain : Terrain
    path : path-like
        Destination; written atomically.
    """
    z = np.asarray(terrain.elevation, dtype=np.float64)
    atomic_write(path, lambda f: np.save(f, z, allow_pickle=False))


def write_asc(
    terrain: Terrain,
    path: str | PathLike[str],
    *,
    corner: bool = False,
    nodata: float = -9999.0,
) -> None:
    """Write an ESRI ASCII grid (north row first).

    Values are written with 17 significant digits, so float64 elevations
    read back exactly.

    Parameters
    ----------
    terrain : Terrain
    path : path-like
        Destination; written atomically.
    corner : bool
        Write ``xllcorner``/``yllcorner`` (the lower-left corner of the
        lower-left cell, origin minus half a cell) instead of
        ``xllcenter``/``yllcenter`` (exactly the origin).
    nodata : float
        ``NODATA_value`` written for unknown (NaN) cells; must not occur
        among the known heights [m].

    Raises
    ------
    ValueError
        If a known height equals ``nodata``.
    """
    z = np.asarray(terrain.elevation, dtype=np.float64)
    if np.any(z == nodata):
        raise ValueError(f"{os.fspath(path)}: nodata={nodata!r} occurs among the heights; choose another value")
    h, w = z.shape
    res = terrain.resolution
    x0, y0 = terrain.origin
    if corner:
        ref = f"xllcorner {x0 - 0.5 * res!r}\nyllcorner {y0 - 0.5 * res!r}\n"
    else:
        ref = f"xllcenter {x0!r}\nyllcenter {y0!r}\n"
    head = f"ncols {w}\nnrows {h}\n{ref}cellsize {res!r}\nNODATA_value {nodata!r}\n"
    body = np.where(np.isnan(z), nodata, z)[::-1]

    def write(f: IO[bytes]) -> None:
        f.write(head.encode("ascii"))
        np.savetxt(f, body, fmt="%.17g", delimiter=" ")

    atomic_write(path, write)


@contextmanager
def _gdal_file(path: str | PathLike[str], **profile: Any) -> Iterator[Any]:
    """A rasterio dataset opened for writing on a temporary file renamed over ``path`` when done.

    GDAL's auxiliary ``.aux.xml`` files are disabled, so one file is written;
    its permissions are those of a new file under the umask.
    """
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.Env(GDAL_PAM_ENABLED="NO"), atomic_path(path) as tmp, rasterio.open(tmp, "w", **profile) as dst:
            yield dst


def write_geotiff(
    terrain: Terrain,
    path: str | PathLike[str],
    *,
    dtype: Any = np.float64,
    nodata: float | None = None,
    pixel_is_point: bool = False,
    compress: str = "DEFLATE",
) -> None:
    """Write a GeoTIFF through rasterio: tiled, compressed, with the terrain's transform and CRS.

    Parameters
    ----------
    terrain : Terrain
        Heights [m]; its :attr:`~Terrain.transform` and CRS (when known) are written.
    path : path-like
        Destination; written atomically, permissions under the umask.
    dtype : numpy dtype
        Sample type; float64 keeps elevations exact. Integer types round.
    nodata : float, optional
        Value written for unknown cells and recorded as the band's nodata;
        default NaN for float types. Required for integer types when the
        terrain has unknown cells.
    pixel_is_point : bool
        Record ``AREA_OR_POINT=Point`` (GeoTIFF PixelIsPoint: the tie point
        is the pixel centre); the geometry read back is the same.
    compress : str
        GDAL compression (``"DEFLATE"``, ``"LZW"``, ``"ZSTD"``, ``"NONE"``...),
        with the floating-point predictor (3) for float types and the
        horizontal one (2) for integers.

    Raises
    ------
    ValueError
        If unknown cells cannot be represented, or ``nodata`` occurs among
        the known heights.
    """
    dt = np.dtype(dtype)
    z = np.asarray(terrain.elevation, dtype=np.float64)
    unknown = np.isnan(z)
    if nodata is None and dt.kind == "f":
        nodata = float("nan")
    if unknown.any() and nodata is None:
        raise ValueError(f"{os.fspath(path)}: the terrain has unknown cells; pass nodata= for dtype {dt}")
    if nodata is not None and not np.isnan(nodata) and np.any(z == nodata):
        raise ValueError(f"{os.fspath(path)}: nodata={nodata!r} occurs among the heights; choose another value")
    out = np.where(unknown, np.nan if nodata is None else nodata, z)[::-1]
    data = np.rint(out).astype(dt) if dt.kind in "iu" else out.astype(dt)
    h, w = data.shape
    options: dict[str, Any] = {}
    if str(compress).upper() != "NONE":
        options = {"compress": compress, "predictor": 3 if dt.kind == "f" else 2}
    with _gdal_file(
        path,
        driver="GTiff",
        width=w,
        height=h,
        count=1,
        dtype=dt.name,
        transform=terrain.transform,
        crs=None if terrain.crs is None else georef.parse_crs(terrain.crs),
        nodata=nodata,
        tiled=True,
        blockxsize=256,
        blockysize=256,
        **options,
    ) as dst:
        if pixel_is_point:
            dst.update_tags(AREA_OR_POINT="Point")
        dst.write(data, 1)


def _levels(
    terrain: Terrain, path: str | PathLike[str], z_scale: float, bit_depth: int, allow_nan: bool
) -> NDArray[Any]:
    """Heights [m] -> integer grey levels, north row first."""
    if bit_depth not in (8, 16):
        raise ValueError(f"{os.fspath(path)}: bit_depth must be 8 or 16, got {bit_depth!r}")
    if not np.isfinite(z_scale) or z_scale <= 0.0:
        raise ValueError(
            f"{os.fspath(path)}: z_scale must be a positive number of metres per grey level, got {z_scale!r}"
        )
    z = np.asarray(terrain.elevation, dtype=np.float64)
    unknown = np.isnan(z)
    if unknown.any() and not allow_nan:
        raise ValueError(f"{os.fspath(path)}: the terrain has unknown cells, which this format cannot store")
    top = (1 << bit_depth) - 1
    lv = np.rint(np.where(unknown, 0.0, z) / z_scale)
    if lv.min() < 0 or lv.max() > top:
        raise ValueError(
            f"{os.fspath(path)}: heights {np.nanmin(z):g}..{np.nanmax(z):g} m at z_scale={z_scale:g} m per level "
            f"need grey levels {lv.min():g}..{lv.max():g}, outside 0..{top} of {bit_depth}-bit; "
            "raise z_scale or shift the heights"
        )
    return lv.astype(np.uint16 if bit_depth == 16 else np.uint8)[::-1]


def write_png_heightmap(
    terrain: Terrain,
    path: str | PathLike[str],
    *,
    z_scale: float = 1.0,
    bit_depth: int = 16,
) -> None:
    """Write an 8/16-bit grey PNG heightmap (grey level = height / z_scale) through rasterio (GDAL).

    Unknown cells are stored with alpha 0 (a grey+alpha PNG); otherwise the
    PNG is plain grey. Resolution and origin are not stored.

    Parameters
    ----------
    terrain : Terrain
    path : path-like
        Destination; written atomically, permissions under the umask.
    z_scale : float
        Metres per grey level; heights are rounded to the nearest level
        (error <= z_scale / 2).
    bit_depth : {8, 16}

    Raises
    ------
    ValueError
        If the heights need levels outside ``0 .. 2**bit_depth - 1``.
    """
    lv = _levels(terrain, path, z_scale, bit_depth, allow_nan=True)
    known = ~np.isnan(terrain.elevation[::-1])
    h, w = lv.shape
    bands = [lv] if known.all() else [lv, np.where(known, (1 << bit_depth) - 1, 0).astype(lv.dtype)]
    with _gdal_file(path, driver="PNG", width=w, height=h, count=len(bands), dtype=lv.dtype.name) as dst:
        for i, b in enumerate(bands):
            dst.write(b, i + 1)


def write_pgm(
    terrain: Terrain,
    path: str | PathLike[str],
    *,
    z_scale: float = 1.0,
    bit_depth: int = 16,
    ascii: bool = False,
) -> None:
    """Write an 8/16-bit PGM heightmap (grey level = height / z_scale).

    Parameters
    ----------
    terrain : Terrain
        Must have no unknown cells (PGM has no NODATA).
    path : path-like
        Destination; written atomically.
    z_scale : float
        Metres per grey level; heights are rounded to the nearest level.
    bit_depth : {8, 16}
        Sets maxval to 255 or 65535 (16-bit samples are big-endian).
    ascii : bool
        Write plain P2 text instead of binary P5.

    Raises
    ------
    ValueError
        If the terrain has unknown cells or the heights need levels outside
        ``0 .. 2**bit_depth - 1``.
    """
    lv = _levels(terrain, path, z_scale, bit_depth, allow_nan=False)
    h, w = lv.shape
    maxval = (1 << bit_depth) - 1

    def write(f: IO[bytes]) -> None:
        f.write(f"{'P2' if ascii else 'P5'}\n{w} {h}\n{maxval}\n".encode("ascii"))
        if ascii:
            np.savetxt(f, lv, fmt="%d", delimiter=" ")
        else:
            f.write(lv.astype(">u2" if bit_depth == 16 else np.uint8).tobytes())

    atomic_write(path, write)
