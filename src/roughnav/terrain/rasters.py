"""Reading and writing elevation files.

:func:`read_raster` (behind :meth:`roughnav.Terrain.load`) dispatches on the
file extension; one writer per format produces files that it reads back.

=========================  =====================================================
Extension                  Content
=========================  =====================================================
``.npy``                   a 2-D array; needs ``resolution``; origin (0, 0)
``.npz``                   keys ``elevation``, optional ``resolution``,
                           ``origin`` (x, y of the centre of cell (0, 0)), ``crs``
``.asc``                   ESRI ASCII grid (``ncols``, ``nrows``,
                           ``xllcorner``/``xllcenter``, ``yllcorner``/``yllcenter``,
                           ``cellsize`` or equal ``dx``/``dy``, ``NODATA_value``)
``.tif`` / ``.tiff``       GeoTIFF (ModelPixelScale + ModelTiepoint or an
                           axis-aligned ModelTransformation; PixelIsArea or
                           PixelIsPoint; ``GDAL_NODATA``; EPSG code)
``.png``                   8/16-bit grey heightmap; needs ``resolution``
``.pgm``                   8/16-bit PGM (P2 or P5) heightmap; needs ``resolution``
=========================  =====================================================

Orientation: rasters store their north row first; a :class:`Terrain` stores
the lowest y first, so every image-like format (ASCII grid, GeoTIFF, PNG,
PGM) is flipped on reading and writing. Heightmaps (PNG, PGM) have their
lower-left pixel centred at (0, 0).

Units: ``z_scale`` [m per stored unit] multiplies every format's values
(for heightmaps: metres per grey level). Unknown terrain is NaN: ASCII grid
``NODATA_value``, GeoTIFF ``GDAL_NODATA`` and NaN values in float files
become NaN; a grey+alpha PNG marks unknown cells with alpha 0.

Every failure is a :class:`ValueError` whose message starts with the file
path and says what was expected. A header that declares more than
:data:`MAX_CELLS` cells, or more data than the file holds, is refused before
anything is allocated. Writers are atomic: they write a temporary
file in the destination directory, then rename it over the destination.
"""

from __future__ import annotations

import io
import os
import re
import struct
import zipfile
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from os import PathLike
from pathlib import Path
from typing import IO, Any, cast

import numpy as np
from numba import njit
from numpy.typing import NDArray

from roughnav.io.atomic import atomic_write
from roughnav.terrain.grid import Terrain

__all__ = [
    "MAX_CELLS",
    "read_raster",
    "write_asc",
    "write_geotiff",
    "write_npy",
    "write_npz",
    "write_pgm",
    "write_png_heightmap",
]

_RTOL = 1e-9  # relative tolerance when a file's resolution meets the caller's

# GeoTIFF tags and GeoKeys (GeoTIFF 1.1, OGC 19-008r4)
_TAG_PIXEL_SCALE = 33550
_TAG_TIEPOINT = 33922
_TAG_TRANSFORMATION = 34264
_TAG_GEOKEYS = 34735
_TAG_GDAL_NODATA = 42113
_KEY_MODEL_TYPE = 1024
_KEY_RASTER_TYPE = 1025
_KEY_GEOGRAPHIC_TYPE = 2048
_KEY_PROJECTED_TYPE = 3072
_RASTER_PIXEL_IS_AREA = 1
_RASTER_PIXEL_IS_POINT = 2

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Largest grid read [cells] (2 GiB as float64): a corrupt or hostile header must not make the reader
#: allocate what the file does not hold (decompression bombs in PNG, TIFF and .npz).
MAX_CELLS = 2**28
_PNG_MAX_BYTES = 4 * 2**30  # largest inflated PNG image data read [bytes]


# ====================================================================== reading
def read_raster(
    path: str | PathLike[str],
    *,
    resolution: float | None = None,
    z_scale: float = 1.0,
) -> Terrain:
    """Read an elevation file into a :class:`Terrain`.

    Parameters
    ----------
    path : path-like
        The file; its extension (case-insensitive) selects the format, see
        the module documentation.
    resolution : float, optional
        Cell size [m]. Required for ``.npy``, ``.png``, ``.pgm`` and an
        ``.npz`` without ``resolution``; for files that carry one it must
        agree with it to a relative 1e-9.
    z_scale : float
        Metres per stored unit, > 0 (for heightmaps: per grey level).

    Returns
    -------
    Terrain
        Elevation [m] (NaN where the file says no data), resolution, origin and CRS.

    Raises
    ------
    ValueError
        With a message that starts with the path: missing file, unknown
        extension, unreadable, corrupt or truncated content, no or a
        contradictory resolution, non-square cells, data that is not 2-D,
        a grid without a single known cell.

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
    p = Path(os.fspath(path))
    if resolution is not None:
        res = _float_or_none(resolution)
        if res is None or not np.isfinite(res) or res <= 0.0:
            raise ValueError(f"{p}: resolution must be a positive number of metres, got {resolution!r}")
        resolution = res
    zs = _float_or_none(z_scale)
    if zs is None or not np.isfinite(zs) or zs <= 0.0:
        raise ValueError(f"{p}: z_scale must be a positive number of metres per stored unit, got {z_scale!r}")
    ext = p.suffix.lower()
    reader = _READERS.get(ext)
    if reader is None:
        raise ValueError(
            f"{p}: unknown elevation file extension {p.suffix!r}; expected one of {', '.join(sorted(_READERS))}"
        )
    if not p.exists():
        raise ValueError(f"{p}: no such file (expected an elevation file)")
    if not p.is_file():
        raise ValueError(f"{p}: not a regular file (expected an elevation file)")
    z, file_res, origin, crs = reader(p)
    res = _resolve_resolution(p, file_res, resolution)
    z = np.asarray(z, dtype=np.float64) * zs
    try:
        terrain = Terrain(z, res, origin, crs)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from exc
    if not terrain.known.any():
        raise ValueError(
            f"{p}: no known cell (every value is NaN, infinite or NODATA); expected an elevation grid with known cells"
        )
    return terrain


_Raw = tuple[NDArray[Any], float | None, tuple[float, float], str | None]


def _float_or_none(v: Any) -> float | None:
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def _resolve_resolution(p: Path, file_res: float | None, given: float | None) -> float:
    """The cell size from the file and/or the caller; they must agree."""
    if file_res is None:
        if given is None:
            raise ValueError(
                f"{p}: the file carries no cell size; pass resolution=<metres per cell> "
                "(e.g. Terrain.load(path, resolution=0.1))"
            )
        return given
    if not np.isfinite(file_res) or file_res <= 0.0:
        raise ValueError(f"{p}: cell size in the file must be a positive number, got {file_res!r}")
    if given is not None and abs(given - file_res) > _RTOL * max(abs(given), abs(file_res)):
        raise ValueError(
            f"{p}: resolution={given!r} m contradicts the file's cell size {file_res!r} m; "
            "omit resolution or pass the file's value"
        )
    return file_res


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


def _read_npy(p: Path) -> _Raw:
    raw = _read_bytes(p)
    if not raw.startswith(_NPY_MAGIC):
        # np.load would take a zip for an .npz archive and text for nothing at all
        raise ValueError(f"{p}: not a .npy file (magic {raw[:6]!r}; expected {_NPY_MAGIC!r}, a 2-D numeric array)")
    try:
        f = io.BytesIO(raw)
        major, _ = np.lib.format.read_magic(f)
        read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        shape, _, dtype = read_header(f)
        cells = int(np.prod(shape, dtype=np.float64)) if shape else 1
        _check_cells(p, cells, shape)
        if dtype.itemsize and cells * dtype.itemsize > len(raw) - f.tell():
            raise ValueError(
                f"truncated: the header declares {shape} of {dtype} ({cells * dtype.itemsize} bytes), "
                f"the file holds {len(raw) - f.tell()}"
            )
        a = np.load(io.BytesIO(raw), allow_pickle=False)
    except Exception as exc:
        if isinstance(exc, MemoryError):
            raise ValueError(f"{p}: the .npy header declares an array too large to allocate") from None
        raise ValueError(
            f"{p}: not a readable .npy array of numbers (expected a 2-D numeric array; "
            f"pickled object arrays are refused): {exc}"
        ) from exc
    return _numeric_2d(p, a, ".npy array"), None, (0.0, 0.0), None


def _check_cells(p: Path, cells: float, shape: Any) -> None:
    if cells > MAX_CELLS:
        raise ValueError(
            f"{p}: the file declares a grid of shape {tuple(shape)}, more than the {MAX_CELLS} cells "
            "roughnav reads (crop or resample it first)"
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


def _read_npz(p: Path) -> _Raw:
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


def _read_asc(p: Path) -> _Raw:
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
    if ncols != int(ncols) or nrows != int(nrows) or ncols < 1 or nrows < 1:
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
    return z, res, (origin[0], origin[1]), None


# ---------------------------------------------------------------------- GeoTIFF
def _read_geotiff(p: Path) -> _Raw:
    import tifffile

    try:
        with tifffile.TiffFile(p) as tif:
            if not tif.pages:
                raise ValueError("no image in the file")
            page = cast(tifffile.TiffPage, tif.pages[0])  # the first page is a page, not a frame
            tags = {t.code: t.value for t in page.tags.values()}
            if page.size > MAX_CELLS:
                raise _TooLarge(
                    f"the file declares a grid of shape {page.shape}, more than the {MAX_CELLS} cells "
                    "roughnav reads (crop or resample it first)"
                )
            held = int(sum(page.databytecounts))
            if page.compression == 1 and held < page.nbytes:
                # uncompressed strips shorter than the image: tifffile would pad them, a tiny file then
                # "holds" gigabytes
                raise _TooLarge(
                    f"truncated TIFF: the image of shape {page.shape} ({page.dtype}) needs {page.nbytes} "
                    f"bytes, its strips or tiles hold {held}"
                )
            data = page.asarray()
    except _TooLarge as exc:
        raise ValueError(f"{p}: {exc}") from None
    except Exception as exc:  # tifffile raises many types on corrupt input
        raise ValueError(f"{p}: not a readable TIFF file (expected a GeoTIFF elevation raster): {exc}") from exc
    data = _check_2d(p, np.asarray(data), "TIFF image")
    if data.dtype.kind not in "biuf":
        raise ValueError(f"{p}: expected numeric TIFF samples, got dtype {data.dtype}")
    h = data.shape[0]
    z = data.astype(np.float64)
    # 1) NODATA (GDAL stores it as an ASCII string)
    if _TAG_GDAL_NODATA in tags:
        text = str(tags[_TAG_GDAL_NODATA]).strip().strip("\x00")
        try:
            nodata = float(text)
        except ValueError as exc:
            raise ValueError(f"{p}: GDAL_NODATA tag {text!r} is not a number") from exc
        if np.isfinite(nodata):
            z[z == nodata] = np.nan
    # 2) GeoKeys: raster type and EPSG code
    keys = _geokeys(p, tags.get(_TAG_GEOKEYS))
    raster_type = keys.get(_KEY_RASTER_TYPE, _RASTER_PIXEL_IS_AREA)
    if raster_type not in (_RASTER_PIXEL_IS_AREA, _RASTER_PIXEL_IS_POINT):
        raise ValueError(f"{p}: GTRasterTypeGeoKey = {raster_type}; expected 1 (PixelIsArea) or 2 (PixelIsPoint)")
    crs = None
    for key in (_KEY_PROJECTED_TYPE, _KEY_GEOGRAPHIC_TYPE):
        code = keys.get(key)
        if isinstance(code, int) and 0 < code < 32767:
            crs = f"EPSG:{code}"
            break
    # 3) raster -> model transform: x = X + sx*(I - I0), y = Y - sy*(J - J0)
    if _TAG_PIXEL_SCALE in tags and _TAG_TIEPOINT in tags:
        scale = np.asarray(tags[_TAG_PIXEL_SCALE], dtype=np.float64).ravel()
        tie = np.asarray(tags[_TAG_TIEPOINT], dtype=np.float64).ravel()
        if scale.size < 2 or tie.size < 6:
            raise ValueError(f"{p}: ModelPixelScaleTag or ModelTiepointTag too short (3 and 6 numbers expected)")
        sx, sy = float(scale[0]), float(scale[1])
        i0, j0, x_tie, y_tie = float(tie[0]), float(tie[1]), float(tie[3]), float(tie[4])
    elif _TAG_TRANSFORMATION in tags:
        m = np.asarray(tags[_TAG_TRANSFORMATION], dtype=np.float64).ravel()
        if m.size != 16:
            raise ValueError(f"{p}: ModelTransformationTag must hold 16 numbers, got {m.size}")
        if m[1] != 0.0 or m[4] != 0.0:
            raise ValueError(f"{p}: rotated or sheared GeoTIFF grid (ModelTransformation); expected a north-up grid")
        sx, sy = float(m[0]), float(-m[5])
        i0, j0, x_tie, y_tie = 0.0, 0.0, float(m[3]), float(m[7])
    elif _TAG_TIEPOINT in tags and np.asarray(tags[_TAG_TIEPOINT]).size > 6:
        raise ValueError(f"{p}: GeoTIFF georeferenced by several tie points (warped grid); expected a pixel scale")
    else:
        raise ValueError(
            f"{p}: TIFF without georeferencing (no ModelPixelScale + ModelTiepoint or ModelTransformation tags); "
            "save it as .npy/.png and pass resolution=, or add the GeoTIFF tags"
        )
    if sx <= 0.0 or sy == 0.0 or not (np.isfinite(sx) and np.isfinite(sy)):
        raise ValueError(f"{p}: GeoTIFF pixel scale ({sx!r}, {sy!r}) must be positive and finite")
    if abs(sx - abs(sy)) > _RTOL * max(sx, abs(sy)):
        raise ValueError(
            f"{p}: non-square cells: GeoTIFF pixel scale x={sx!r} m, y={abs(sy)!r} m; roughnav needs square cells "
            "(resample the raster first)"
        )
    # pixel centres sit at raster (c + 1/2, r + 1/2) for PixelIsArea, (c, r) for PixelIsPoint
    off = 0.5 if raster_type == _RASTER_PIXEL_IS_AREA else 0.0
    x0 = x_tie + sx * (off - i0)
    if sy > 0.0:  # north-up: raster row 0 is the northern edge; our row 0 is raster row h-1
        y0 = y_tie - sy * (h - 1 + off - j0)
        z = z[::-1]
    else:  # south-up raster: rows already run towards +y
        y0 = y_tie - sy * (off - j0)
    return z, sx, (x0, y0), crs


class _TooLarge(Exception):
    """A raster header declares more cells than :data:`MAX_CELLS`."""


def _geokeys(p: Path, value: Any) -> dict[int, Any]:
    """Short GeoKeys (those stored in the directory itself) by key ID."""
    if value is None:
        return {}
    k = np.asarray(value).ravel()
    if k.size < 4 or k.size < 4 + 4 * int(k[3]):
        raise ValueError(f"{p}: GeoKeyDirectoryTag is truncated ({k.size} values)")
    entries = k[4 : 4 + 4 * int(k[3])].reshape(-1, 4)
    short = entries[:, 1] == 0
    return {int(kid): int(v) for kid, v in zip(entries[short, 0], entries[short, 3])}


# ---------------------------------------------------------------------- PNG
def _read_png(p: Path) -> _Raw:
    raw = _read_bytes(p)
    grey = _decode_png(p, raw)
    return grey[::-1], None, (0.0, 0.0), None


def _decode_png(p: Path, raw: bytes) -> NDArray[np.float64]:
    """Grey levels of an 8/16-bit PNG as float64 (NaN where alpha is 0)."""
    if not raw.startswith(_PNG_SIGNATURE):
        raise ValueError(f"{p}: not a PNG file (bad signature)")
    # 1) chunks: IHDR, optional PLTE, IDAT..., IEND; CRCs checked
    pos, ihdr, plte, idat, seen_end = len(_PNG_SIGNATURE), None, None, [], False
    while pos < len(raw):
        if pos + 8 > len(raw):
            break
        length, ctype = struct.unpack(">I4s", raw[pos : pos + 8])
        body = raw[pos + 8 : pos + 8 + length]
        crc = raw[pos + 8 + length : pos + 12 + length]
        if len(body) != length or len(crc) != 4:
            break
        if zlib.crc32(ctype + body) != struct.unpack(">I", crc)[0]:
            raise ValueError(f"{p}: corrupt PNG (CRC mismatch in chunk {ctype!r})")
        if ctype == b"IHDR":
            ihdr = body
        elif ctype == b"PLTE":
            plte = body
        elif ctype == b"IDAT":
            idat.append(body)
        elif ctype == b"IEND":
            seen_end = True
            break
        pos += 12 + length
    if not seen_end:
        raise ValueError(f"{p}: truncated PNG (no IEND chunk)")
    if ihdr is None or len(ihdr) != 13 or not idat:
        raise ValueError(f"{p}: corrupt PNG (missing IHDR or IDAT)")
    w, h, depth, ctype_, comp, filt, interlace = struct.unpack(">IIBBBBB", ihdr)
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}.get(ctype_)
    if channels is None or comp != 0 or filt != 0:
        raise ValueError(f"{p}: unsupported PNG (colour type {ctype_}, compression {comp}, filter {filt})")
    if (ctype_ == 3 and depth != 8) or (ctype_ != 3 and depth not in (8, 16)):
        raise ValueError(f"{p}: expected an 8- or 16-bit PNG heightmap, got bit depth {depth}")
    if interlace != 0:
        raise ValueError(f"{p}: interlaced PNG is not supported; expected a non-interlaced heightmap")
    # 2) inflate and undo the per-row filters
    bpp = channels * depth // 8
    stride = w * bpp
    _check_cells(p, float(w) * float(h), (h, w))
    expected = h * (stride + 1)
    if expected > _PNG_MAX_BYTES:
        raise ValueError(
            f"{p}: PNG of {w}x{h} pixels needs {expected} bytes of image data, more than the "
            f"{_PNG_MAX_BYTES // 2**30} GiB roughnav reads; expected a smaller heightmap"
        )
    try:
        # bounded inflate: a few kB of IDAT must not expand to gigabytes (decompression bomb)
        data = zlib.decompressobj().decompress(b"".join(idat), expected + 1)
    except zlib.error as exc:
        raise ValueError(f"{p}: corrupt PNG image data ({exc})") from exc
    if len(data) != h * (stride + 1):
        raise ValueError(f"{p}: PNG image data holds {len(data)} bytes, expected {h * (stride + 1)} for {w}x{h}")
    rows = np.frombuffer(data, dtype=np.uint8).reshape(h, stride + 1)
    if rows[:, 0].max(initial=0) > 4:
        raise ValueError(f"{p}: corrupt PNG (unknown row filter type {int(rows[:, 0].max())})")
    pix = _png_unfilter(rows, bpp)
    samples = pix.view(">u2").astype(np.uint16) if depth == 16 else pix
    samples = samples.reshape(h, w, channels)
    # 3) to grey levels
    if ctype_ == 3:
        if plte is None or len(plte) % 3:
            raise ValueError(f"{p}: palette PNG without a valid PLTE chunk")
        pal = np.frombuffer(plte, dtype=np.uint8).reshape(-1, 3)
        if int(samples.max(initial=0)) >= len(pal):
            raise ValueError(f"{p}: palette PNG refers to colours beyond its palette")
        if np.any(pal[:, 0] != pal[:, 1]) or np.any(pal[:, 0] != pal[:, 2]):
            raise ValueError(f"{p}: expected a grey heightmap, the PNG palette holds colours")
        return pal[samples[..., 0], 0].astype(np.float64)
    colour = samples[..., :3] if channels >= 3 else samples[..., :1]
    if channels >= 3 and (np.any(colour[..., 0] != colour[..., 1]) or np.any(colour[..., 0] != colour[..., 2])):
        raise ValueError(f"{p}: expected a grey heightmap, the PNG holds colour (R, G, B differ); shape {(h, w, 3)}")
    z = colour[..., 0].astype(np.float64)
    if channels in (2, 4):
        z[samples[..., -1] == 0] = np.nan
    return z


@njit(cache=True)
def _png_unfilter(rows: NDArray[np.uint8], bpp: int) -> NDArray[np.uint8]:
    """Undo PNG filters 0-4 row by row (PNG spec §9); rows[:, 0] is the type."""
    h, n = rows.shape[0], rows.shape[1] - 1
    out = np.zeros((h, n), dtype=np.uint8)
    prev = np.zeros(n, dtype=np.int32)
    for r in range(h):
        kind = rows[r, 0]
        for k in range(n):
            x = np.int32(rows[r, k + 1])
            a = np.int32(out[r, k - bpp]) if k >= bpp else np.int32(0)
            b = prev[k]
            if kind == 1:
                x += a
            elif kind == 2:
                x += b
            elif kind == 3:
                x += (a + b) // 2
            elif kind == 4:
                c = np.int32(out[r - 1, k - bpp]) if (k >= bpp and r > 0) else np.int32(0)
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                if pa <= pb and pa <= pc:
                    x += a
                elif pb <= pc:
                    x += b
                else:
                    x += c
            out[r, k] = np.uint8(x & 255)
        for k in range(n):
            prev[k] = np.int32(out[r, k])
    return out


# ---------------------------------------------------------------------- PGM
_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n]*\n?)*(\S+)")


def _read_pgm(p: Path) -> _Raw:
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


_READERS: dict[str, Callable[[Path], _Raw]] = {
    ".npy": _read_npy,
    ".npz": _read_npz,
    ".asc": _read_asc,
    ".tif": _read_geotiff,
    ".tiff": _read_geotiff,
    ".png": _read_png,
    ".pgm": _read_pgm,
}


# ====================================================================== writing
# Every writer goes through roughnav.io.atomic (temporary file, fsync, rename); raster files keep the
# owner-only permissions (0600) of the temporary file, as they always had.
_RASTER_MODE = None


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
    atomic_write(path, lambda f: np.savez_compressed(f, **arrays), mode=_RASTER_MODE)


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
    atomic_write(path, lambda f: np.save(f, z, allow_pickle=False), mode=_RASTER_MODE)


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

    atomic_write(path, write, mode=_RASTER_MODE)


def write_geotiff(
    terrain: Terrain,
    path: str | PathLike[str],
    *,
    dtype: Any = np.float64,
    nodata: float | None = None,
    pixel_is_point: bool = False,
) -> None:
    """Write a GeoTIFF with ModelPixelScale, ModelTiepoint and GeoKeys.

    Parameters
    ----------
    terrain : Terrain
        Its CRS, when of the form ``"EPSG:NNNN"``, is written as
        GeographicTypeGeoKey (codes 4000-4999) or ProjectedCSTypeGeoKey.
    path : path-like
        Destination; written atomically.
    dtype : numpy dtype
        Sample type; float64 keeps elevations exact. Integer types round.
    nodata : float, optional
        Value written for unknown cells and recorded in ``GDAL_NODATA``;
        default NaN for float types. Required for integer types when the
        terrain has unknown cells.
    pixel_is_point : bool
        Georeference pixel centres (``PixelIsPoint``) rather than pixel
        areas (``PixelIsArea``, the default, tie point at the corner).

    Raises
    ------
    ValueError
        If unknown cells cannot be represented, or ``nodata`` occurs among
        the known heights.
    """
    import tifffile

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
    h = z.shape[0]
    res = terrain.resolution
    x0, y0 = terrain.origin
    off = 0.0 if pixel_is_point else 0.5
    # tie raster point (0, 0): the corner (PixelIsArea) or centre (PixelIsPoint) of the north-west pixel
    tie = (0.0, 0.0, 0.0, x0 - off * res, y0 + (h - 1 + off) * res, 0.0)
    geokeys = [(_KEY_MODEL_TYPE, 0, 1, 1), (_KEY_RASTER_TYPE, 0, 1, 2 if pixel_is_point else 1)]
    if terrain.crs is not None:
        m = re.fullmatch(r"EPSG:(\d+)", terrain.crs.strip(), flags=re.IGNORECASE)
        if m:
            code = int(m.group(1))
            if 4000 <= code < 5000:
                geokeys[0] = (_KEY_MODEL_TYPE, 0, 1, 2)
                geokeys.append((_KEY_GEOGRAPHIC_TYPE, 0, 1, code))
            else:
                geokeys.append((_KEY_PROJECTED_TYPE, 0, 1, code))
    directory = [1, 1, 0, len(geokeys)] + [v for k in sorted(geokeys) for v in k]
    extratags: list[tuple[int, str, int, Any, bool]] = [
        (_TAG_PIXEL_SCALE, "d", 3, (res, res, 0.0), True),
        (_TAG_TIEPOINT, "d", 6, tie, True),
        (_TAG_GEOKEYS, "H", len(directory), tuple(directory), True),
    ]
    if nodata is not None:
        extratags.append((_TAG_GDAL_NODATA, "s", 0, "nan" if np.isnan(nodata) else repr(float(nodata)), True))

    def write(f: IO[bytes]) -> None:
        buf = io.BytesIO()
        tifffile.imwrite(buf, data, photometric="minisblack", extratags=extratags)
        f.write(buf.getvalue())

    atomic_write(path, write, mode=_RASTER_MODE)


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
    """Write an 8/16-bit grey PNG heightmap (grey level = height / z_scale).

    Unknown cells are stored with alpha 0 (grey+alpha PNG); otherwise the
    PNG is plain grey. Resolution and origin are not stored.

    Parameters
    ----------
    terrain : Terrain
    path : path-like
        Destination; written atomically.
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
    alpha = ~np.isnan(terrain.elevation[::-1])
    h, w = lv.shape
    top = (1 << bit_depth) - 1
    if alpha.all():
        samples, colour_type = lv[..., None], 0
    else:
        samples, colour_type = np.stack([lv, np.where(alpha, top, 0).astype(lv.dtype)], axis=-1), 4
    pix = samples.astype(">u2" if bit_depth == 16 else np.uint8).view(np.uint8).reshape(h, -1)
    # filter type 2 (Up) on every row: smooth terrain compresses well
    up = np.diff(pix, axis=0, prepend=np.zeros((1, pix.shape[1]), dtype=np.uint8))
    scan = np.concatenate([np.full((h, 1), 2, dtype=np.uint8), up], axis=1)

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", w, h, bit_depth, colour_type, 0, 0, 0)
    blob = (
        _PNG_SIGNATURE + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(scan.tobytes(), 6)) + chunk(b"IEND", b"")
    )
    atomic_write(path, lambda f: f.write(blob), mode=_RASTER_MODE)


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

    atomic_write(path, write, mode=_RASTER_MODE)
