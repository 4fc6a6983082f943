"""Terrain: an elevation grid with its geometry.

This module is the one place that converts between grid indices and world
coordinates. Conventions (see DESIGN.md):

* ``elevation[i, j]``: row ``i`` is y, column ``j`` is x; **row 0 is the
  southern edge** (the lowest y). GDAL, rasterio (``read(1)``), rioxarray and
  image files store the *northern* row first: :attr:`Terrain.transform` is the
  geotransform of ``elevation[::-1]``, and :meth:`Terrain.from_array`,
  :meth:`Terrain.from_xarray`, :meth:`Terrain.to_xarray` and the raster
  readers and writers flip the rows. ``.npy`` files are read as row 0 =
  south unless ``row_order="north"``.
* The centre of cell ``(i, j)`` is ``(x0 + j*res, y0 + i*res)`` where
  ``origin = (x0, y0)`` is the world position of the centre of cell ``(0, 0)``.
* Between cell centres the surface is bilinear; outside the grid it is
  unknown. NaN marks unknown terrain; any bilinear query that touches an
  unknown cell is unknown (NaN).

References
----------
Paper §2.1: "The terrain is described by surface patches defined from an
elevation map in z associated with a regular grid in (x, y)."
"""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike
from typing import TYPE_CHECKING, Any, Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav._kernels.grid import EDGE, bilinear, bilinear_many, cells_of

if TYPE_CHECKING:
    from roughnav.terrain.rasters import RasterOptions

__all__ = ["Terrain"]


@dataclass(frozen=True, eq=False)
class Terrain:
    """An immutable elevation grid.

    Parameters
    ----------
    elevation : ndarray of shape (H, W)
        Terrain height [m]; NaN marks unknown terrain. Copied to a read-only
        float64 array.
    resolution : float
        Cell size [m], the same along x and y.
    origin : tuple of float
        World position ``(x, y)`` [m] of the centre of cell ``(0, 0)``.
    crs : str or None
        Coordinate reference system, e.g. ``"EPSG:32631"``, when known.

    Raises
    ------
    ValueError
        If the elevation is not a real numeric 2-D array of at least 2x2
        cells, or the resolution is not a positive finite number.

    Examples
    --------
    >>> import numpy as np
    >>> t = Terrain(np.zeros((3, 4)), 0.5, origin=(10.0, 20.0))
    >>> t.index_to_world(2, 3)
    (11.5, 21.0)
    >>> float(t.height(10.25, 20.0))
    0.0
    """

    elevation: NDArray[np.float64]
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    crs: str | None = None
    _known: NDArray[np.bool_] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        raw = np.asarray(self.elevation)
        if raw.dtype.kind not in "biuf":
            # complex (imaginary part dropped), strings ("1.5" parsed) and objects (None -> NaN) are refused
            raise ValueError(f"elevation must be a real numeric array [m], got dtype {raw.dtype}")
        z = np.array(raw, dtype=np.float64, copy=True)
        if z.ndim != 2:
            raise ValueError(f"elevation must be a 2-D array, got shape {z.shape}")
        if z.shape[0] < 2 or z.shape[1] < 2:
            raise ValueError(f"elevation must have at least 2x2 cells, got shape {z.shape}")
        z[np.isinf(z)] = np.nan
        z.setflags(write=False)
        try:
            res = float(self.resolution)
        except (TypeError, ValueError):
            raise ValueError(
                f"resolution must be a positive finite number of metres, got {self.resolution!r}"
            ) from None
        if isinstance(self.resolution, (bool, np.bool_)) or not np.isfinite(res) or res <= 0.0:
            raise ValueError(f"resolution must be a positive finite number of metres, got {self.resolution!r}")
        try:
            ox, oy = (float(v) for v in self.origin)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"origin must be a pair of numbers (x, y) in metres, got {self.origin!r}") from exc
        if not (np.isfinite(ox) and np.isfinite(oy)):
            raise ValueError(f"origin must be finite, got {self.origin!r}")
        known = np.isfinite(z)
        known.setflags(write=False)
        object.__setattr__(self, "elevation", z)
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "origin", (ox, oy))
        object.__setattr__(self, "crs", None if self.crs is None else str(self.crs))
        object.__setattr__(self, "_known", known)

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(H, W)`` (rows along y, columns along x)."""
        h, w = self.elevation.shape
        return int(h), int(w)

    @property
    def known(self) -> NDArray[np.bool_]:
        """Boolean mask of known cells, shape (H, W) (read-only)."""
        return self._known

    @property
    def x(self) -> NDArray[np.float64]:
        """World x [m] of each column's cell centre, shape (W,)."""
        return np.asarray(self.origin[0] + self.resolution * np.arange(self.shape[1]), dtype=np.float64)

    @property
    def y(self) -> NDArray[np.float64]:
        """World y [m] of each row's cell centre, shape (H,)."""
        return np.asarray(self.origin[1] + self.resolution * np.arange(self.shape[0]), dtype=np.float64)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` [m] of the cell centres."""
        h, w = self.shape
        x0, y0 = self.origin
        return (x0, x0 + (w - 1) * self.resolution, y0, y0 + (h - 1) * self.resolution)

    @property
    def size(self) -> tuple[float, float]:
        """Width and height ``(Lx, Ly)`` [m] spanned by the cell centres."""
        xmin, xmax, ymin, ymax = self.extent
        return (xmax - xmin, ymax - ymin)

    @property
    def transform(self) -> Any:
        """The affine geotransform in GDAL's convention, an :class:`affine.Affine`.

        GDAL (and rasterio, QGIS, rioxarray) store the north row first and
        place the transform at the *upper-left corner* of the upper-left
        pixel: ``x = a*col + c``, ``y = e*row + f`` with ``e = -resolution``.
        A :class:`Terrain` stores the *lowest y* row first and keeps the
        *centre* of that row's first cell as :attr:`origin`. So the array
        that goes with this transform is ``elevation[::-1]``, and

        ``transform = Affine(res, 0, x0 - res/2, 0, -res, y0 + (H - 1/2)*res)``.

        Returns
        -------
        affine.Affine
            Pixel (col, row-from-north) to world (x, y) [m, or the CRS's units].

        Examples
        --------
        >>> import numpy as np
        >>> t = Terrain(np.zeros((3, 4)), 0.5, origin=(10.0, 20.0))
        >>> tuple(t.transform)[:6]
        (0.5, 0.0, 9.75, 0.0, -0.5, 21.25)
        """
        from affine import Affine

        h, _ = self.shape
        res = self.resolution
        x0, y0 = self.origin
        return Affine(res, 0.0, x0 - 0.5 * res, 0.0, -res, y0 + (h - 0.5) * res)

    def index_to_world(self, row: ArrayLike, col: ArrayLike) -> tuple[Any, Any]:
        """World coordinates of cell centres.

        Parameters
        ----------
        row, col : array_like
            Row (y) and column (x) indices; fractional values are allowed.

        Returns
        -------
        x, y : float or ndarray
            World coordinates [m], broadcast over the inputs.
        """
        r = np.asarray(row, dtype=np.float64)
        c = np.asarray(col, dtype=np.float64)
        x = self.origin[0] + c * self.resolution
        y = self.origin[1] + r * self.resolution
        if x.ndim == 0 and y.ndim == 0:
            return float(x), float(y)
        return x, y

    def world_to_index(self, x: ArrayLike, y: ArrayLike) -> tuple[Any, Any]:
        """Fractional grid indices of world points.

        Parameters
        ----------
        x, y : array_like
            World coordinates [m].

        Returns
        -------
        row, col : float or ndarray
            Fractional row (y) and column (x) indices.
        """
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        col = (xa - self.origin[0]) / self.resolution
        row = (ya - self.origin[1]) / self.resolution
        if col.ndim == 0 and row.ndim == 0:
            return float(row), float(col)
        return row, col

    def nearest_cell(self, x: ArrayLike, y: ArrayLike) -> tuple[Any, Any]:
        """Index of the cell whose centre is nearest to each world point.

        A point half-way between two centres goes to the higher index. Points
        outside the grid give indices outside ``[0, H) x [0, W)``; use
        :meth:`contains` to test for that (a non-finite or huge coordinate
        gives ``-2**63``).

        Parameters
        ----------
        x, y : array_like
            World coordinates [m] of the points (any shapes that broadcast together).

        Returns
        -------
        row, col : int or ndarray of int
        """
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        ri, ci = cells_of(_flat(xa), _flat(ya), self.origin[0], self.origin[1], self.resolution)
        if xa.ndim == 0:
            return int(ri[0]), int(ci[0])
        return ri.reshape(xa.shape), ci.reshape(xa.shape)

    def contains(self, x: ArrayLike, y: ArrayLike) -> Any:
        """Whether world points ``(x, y)`` [m] lie within the span of the cell centres.

        The span is widened by the rounding tolerance of
        :data:`roughnav._kernels.grid.EDGE` cells, so a point computed on the
        edge (a crop bound, an extent corner) counts as inside.

        Returns
        -------
        bool or ndarray of bool
            Broadcast over ``x`` and ``y``.
        """
        h, w = self.shape
        if (pt := _point(x, y)) is not None:  # one point: no array round trip (a landmark's check per region)
            rp, cp = (pt[1] - self.origin[1]) / self.resolution, (pt[0] - self.origin[0]) / self.resolution
            return bool(-EDGE <= rp <= h - 1 + EDGE and -EDGE <= cp <= w - 1 + EDGE)
        r, c = self.world_to_index(x, y)
        r = np.asarray(r)
        c = np.asarray(c)
        e = EDGE
        inside = (r >= -e) & (r <= h - 1 + e) & (c >= -e) & (c <= w - 1 + e)
        return bool(inside) if inside.ndim == 0 else inside

    def height(self, x: ArrayLike, y: ArrayLike) -> Any:
        """Bilinear terrain height at world points.

        Parameters
        ----------
        x, y : array_like
            World coordinates [m]; broadcast together.

        Returns
        -------
        float or ndarray
            Height [m]; NaN outside the grid or where any of the four
            surrounding cells is unknown.
        """
        if (pt := _point(x, y)) is not None:  # one point: the compiled lookup itself (a landmark's height per region)
            rp, cp = (pt[1] - self.origin[1]) / self.resolution, (pt[0] - self.origin[0]) / self.resolution
            return float(bilinear(self.elevation, rp, cp))
        r, c = self.world_to_index(x, y)
        r, c = np.broadcast_arrays(np.asarray(r, dtype=np.float64), np.asarray(c, dtype=np.float64))
        out = _bilinear(self.elevation, r, c)
        return float(out) if out.ndim == 0 else out

    # ------------------------------------------------------------------ derived maps
    def resample(self, resolution: float) -> Terrain:
        """Bilinear resampling to another cell size.

        The new grid starts at the same origin and covers the span of the old
        cell centres. A new cell is unknown where any of the old cells it
        interpolates from is unknown.

        Parameters
        ----------
        resolution : float
            New cell size [m].

        Returns
        -------
        Terrain
        """
        res = float(resolution)
        if not np.isfinite(res) or res <= 0.0:
            raise ValueError(f"resample resolution must be a positive number of metres, got {resolution!r}")
        lx, ly = self.size
        w = int(np.floor(lx / res + 1e-9)) + 1
        h = int(np.floor(ly / res + 1e-9)) + 1
        if w < 2 or h < 2:
            raise ValueError(f"resample resolution {res} m leaves fewer than 2x2 cells on a {lx:g} m x {ly:g} m map")
        f = res / self.resolution
        rows = np.arange(h) * f
        cols = np.arange(w) * f
        rr, cc = np.meshgrid(rows, cols, indexing="ij")
        z = _bilinear(self.elevation, rr, cc)
        return Terrain(z, res, self.origin, self.crs)

    def crop(self, xmin: float, xmax: float, ymin: float, ymax: float) -> Terrain:
        """The sub-grid of the cells whose centres lie in a world rectangle.

        Parameters
        ----------
        xmin, xmax, ymin, ymax : float
            Bounds of the rectangle [m] (inclusive).

        Returns
        -------
        Terrain
        """
        r0, c0 = self.world_to_index(xmin, ymin)
        r1, c1 = self.world_to_index(xmax, ymax)
        eps = 1e-9
        c0i, c1i = max(int(np.ceil(c0 - eps)), 0), min(int(np.floor(c1 + eps)), self.shape[1] - 1)
        r0i, r1i = max(int(np.ceil(r0 - eps)), 0), min(int(np.floor(r1 + eps)), self.shape[0] - 1)
        if c1i - c0i < 1 or r1i - r0i < 1:
            raise ValueError(
                f"crop x=[{xmin}, {xmax}] y=[{ymin}, {ymax}] m keeps fewer than 2x2 cells of the map "
                f"(extent {self.extent})"
            )
        return self.crop_index(r0i, r1i + 1, c0i, c1i + 1)

    def crop_index(self, row0: int, row1: int, col0: int, col1: int) -> Terrain:
        """The sub-grid ``elevation[row0:row1, col0:col1]`` with its origin.

        Parameters
        ----------
        row0, row1, col0, col1 : int
            Half-open index ranges.

        Returns
        -------
        Terrain
        """
        x, y = self.index_to_world(row0, col0)
        return Terrain(self.elevation[row0:row1, col0:col1], self.resolution, (x, y), self.crs)

    def with_elevation(self, elevation: ArrayLike) -> Terrain:
        """A terrain with the same geometry and another elevation array."""
        z = np.asarray(elevation, dtype=np.float64)
        if z.shape != self.shape:
            raise ValueError(f"elevation shape {z.shape} differs from the terrain's {self.shape}")
        return Terrain(z, self.resolution, self.origin, self.crs)

    # ------------------------------------------------------------------ arrays and files
    @classmethod
    def from_array(
        cls,
        z: ArrayLike,
        transform: Any,
        crs: Any = None,
        *,
        resolution: float | None = None,
        target_crs: str | None = None,
    ) -> Terrain:
        """A terrain from a north-first array and its GDAL geotransform, as rasterio gives them.

        ``Terrain.from_array(src.read(1), src.transform, src.crs)`` is the
        terrain of an open rasterio dataset (``Terrain.load`` also applies
        masks and scale/offset). The geometry is decided as for a file
        (:func:`roughnav.terrain.rasters.read_raster`): a geographic CRS is
        reprojected to metres, non-square cells and rotated transforms are refused.

        Parameters
        ----------
        z : array_like of shape (H, W)
            Heights [m], row 0 the **northern** edge; NaN unknown.
        transform : affine.Affine or sequence of 6 floats
            Pixel (col, row) to world, GDAL convention.
        crs : str or rasterio.crs.CRS, optional
            The array's CRS.
        resolution : float, optional
            Cell size [m]: must equal the array's (metric CRS), or the target
            cell size when it is reprojected.
        target_crs : str, optional
            Metric CRS to reproject to (default: chosen as for a file).

        Returns
        -------
        Terrain

        Examples
        --------
        >>> from affine import Affine
        >>> t = Terrain.from_array(np.array([[1.0, 2.0], [3.0, 4.0]]), Affine(2.0, 0, 100.0, 0, -2.0, 50.0))
        >>> t.origin, t.elevation.tolist()
        ((101.0, 47.0), [[3.0, 4.0], [1.0, 2.0]])
        """
        from roughnav.terrain.rasters import terrain_from_array

        return terrain_from_array(z, transform, crs, resolution=resolution, target_crs=target_crs)[0]

    @classmethod
    def from_xarray(cls, da: Any, *, resolution: float | None = None, target_crs: str | None = None) -> Terrain:
        """A terrain from a 2-D :class:`xarray.DataArray` with ``y`` and ``x`` cell-centre coordinates.

        The geotransform and CRS are rioxarray's (``da.rio.transform()``,
        ``da.rio.crs``) when rioxarray is installed, else they come from the
        ``x``/``y`` coordinates (evenly spaced) and a CF grid-mapping
        coordinate (``spatial_ref`` with ``crs_wkt``, as rioxarray writes it).
        Either row order of ``y`` is accepted; ``da.rio.nodata`` (or the
        ``_FillValue`` attribute) marks unknown cells.

        Parameters
        ----------
        da : xarray.DataArray
            Heights [m], dims ``("y", "x")`` (or ``("x", "y")``).
        resolution, target_crs
            As for :meth:`from_array`.

        Returns
        -------
        Terrain
        """
        from roughnav.terrain.rasters import terrain_from_xarray

        return terrain_from_xarray(da, resolution=resolution, target_crs=target_crs)

    def to_xarray(self, name: str = "elevation") -> Any:
        """The terrain as a rioxarray-compatible :class:`xarray.DataArray` (north row first).

        Dims ``("y", "x")``, ``x``/``y`` the cell-centre coordinates [m] with
        ``y`` descending (as rioxarray and GDAL order rows); the CRS and the
        geotransform are written with rioxarray when it is installed, else as
        a CF ``spatial_ref`` grid-mapping coordinate (``crs_wkt``,
        ``spatial_ref``, ``GeoTransform``), which rioxarray reads. So
        ``da.rio.transform() == terrain.transform`` and ``da.rio.crs`` is the CRS.

        Parameters
        ----------
        name : str
            Name of the array.

        Returns
        -------
        xarray.DataArray
            Heights [m]; NaN unknown. Requires xarray.
        """
        from roughnav.terrain.rasters import terrain_to_xarray

        return terrain_to_xarray(self, name)

    @classmethod
    def load(cls, path: str | PathLike[str], **options: Unpack[RasterOptions]) -> Terrain:
        """Read an elevation file: any raster GDAL reads, ``.npy``, ``.npz``, ``.asc``, ``.pgm``.

        One call to :func:`roughnav.terrain.rasters.read_raster`, which
        documents the formats, the geometry (CRS, reprojection, row order)
        and the keyword options.

        Parameters
        ----------
        path : path-like
            The file.
        **options
            ``resolution`` [m], ``z_scale`` [m per stored unit], ``band``
            (1-based), ``crs``, ``row_order``: those of
            :func:`~roughnav.terrain.rasters.read_raster`, with its defaults.

        Returns
        -------
        Terrain

        Raises
        ------
        ValueError
            Naming the file (a :class:`~roughnav.terrain.rasters.RasterError`).
        """
        from roughnav.terrain.rasters import read_raster

        return read_raster(path, **options)

    def save(self, path: str | PathLike[str]) -> None:
        """Write the terrain as ``.npz`` (elevation, resolution, origin, crs).

        Parameters
        ----------
        path : path-like
            Destination file; written atomically.
        """
        from roughnav.terrain.rasters import write_npz

        write_npz(self, path)


def _flat(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a contiguous 1-D array (a copy only when needed)."""
    return np.ascontiguousarray(a).reshape(-1)


def _point(x: object, y: object) -> tuple[float, float] | None:
    """``(x, y)`` as floats when both are plain numbers (not arrays), else None."""
    if isinstance(x, (int, float)) and isinstance(y, (int, float)):
        return float(x), float(y)
    return None


def _bilinear(z: NDArray[np.float64], r: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    """Bilinear interpolation of ``z`` at fractional indices of one shape (NaN outside or next to NaN)."""
    r = np.asarray(r, dtype=np.float64)
    return bilinear_many(z, _flat(r), _flat(np.asarray(c, dtype=np.float64))).reshape(r.shape)
