"""Real elevation data at rover scale: the SRTM tile that ships with matplotlib.

matplotlib installs ``jacksboro_fault_dem.npz`` among its sample data: a
403 x 344 grid of SRTM elevations (3 arc-seconds, about 74 m east-west and
92 m north-south at this latitude; integers in metres) around the
Jacksboro fault in the Cumberland Mountains, Tennessee (lon -84.41 to
-84.08, lat 36.45 to 36.73).

:func:`jacksboro` turns a crop of it into a rover-scale terrain by a
**geometric similarity**: every length, horizontal and vertical, is divided
by the same factor ``scale``, so slopes are the real ones (as SRTM resolves
them) and the scene is a 1:``scale`` model of the real valley. The steps:

1. Rows are flipped to put the south first (the file stores the north row
   first) and the cell spacing is converted to metres on the ground
   (equirectangular approximation at the tile's mean latitude: ``dx =
   Δlon · 111 320 m · cos(lat)``, ``dy = Δlat · 110 574 m``); the cells are
   not square.
2. The crop (source rows and columns) is divided by ``scale`` and
   resampled onto a square grid at ``resolution`` with a cubic spline
   (:func:`scipy.ndimage.map_coordinates`, order 3).
3. Heights are measured from the lowest point of the crop.

What this is not: SRTM cannot see anything smaller than its ~90 m cells,
so the model has none of the rover-scale roughness (rocks, ruts) of a real
site; a 0.1 m cell of the model stands for ``0.1 · scale`` metres of the
valley. The landmarks are placed on real summits of the crop (local maxima
of the source grid, highest first).

The data is read with ``numpy.load`` (no pickle) through
``matplotlib.cbook.get_sample_data``; pyplot is not imported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.terrain.grid import Terrain

__all__ = ["JACKSBORO_CROP", "JACKSBORO_SCALE", "RealTerrain", "jacksboro", "jacksboro_source"]

#: Default similarity factor: the model is 1:JACKSBORO_SCALE (one 74 m source column -> 1.49 m).
JACKSBORO_SCALE = 50.0
#: Default crop of the source grid, south-first: (row0, col0, rows, cols).
JACKSBORO_CROP = (152, 300, 16, 20)

_M_PER_DEG_LAT = 110_574.0
_M_PER_DEG_LON_EQUATOR = 111_320.0


@dataclass(frozen=True, eq=False)
class RealTerrain:
    """A rover-scale model of real elevation data.

    Attributes
    ----------
    terrain : Terrain
        The model, origin (0, 0) at the south-west cell centre of the crop.
    peaks : tuple of (str, float, float, float)
        Summits of the crop, highest first: ``(name, x [m], y [m], z [m])``
        in model coordinates (on the model's highest cell near the summit).
    scale : float
        Similarity factor: real length = model length × scale.
    crop : (row0, col0, rows, cols)
        The source cells used (rows counted from the south).
    spacing : (dx, dy)
        Ground spacing of the source cells [m] (east-west, north-south).
    lonlat : (lon_min, lon_max, lat_min, lat_max)
        Geographic extent of the crop's cell centres [deg].
    description : str
        The scaling, stated in words.
    """

    terrain: Terrain
    peaks: tuple[tuple[str, float, float, float], ...]
    scale: float
    crop: tuple[int, int, int, int]
    spacing: tuple[float, float]
    lonlat: tuple[float, float, float, float]
    description: str


def jacksboro_source() -> tuple[NDArray[np.float64], dict[str, float]]:
    """The SRTM grid shipped with matplotlib, south row first.

    Returns
    -------
    elevation : ndarray of shape (344, 403)
        Heights [m], row 0 the southernmost.
    meta : dict
        ``lon_min``, ``lon_max``, ``lat_min``, ``lat_max`` [deg] of the cell
        centres, ``dlon``, ``dlat`` [deg], ``dx``, ``dy`` [m].

    Raises
    ------
    ValueError
        If matplotlib's sample data cannot be found or read.
    """
    from matplotlib import cbook

    try:
        data: Any = cbook.get_sample_data("jacksboro_fault_dem.npz")
        z = np.asarray(data["elevation"], dtype=np.float64)
        meta = {k: float(data[k]) for k in ("dx", "dy", "xmin", "xmax", "ymin", "ymax")}
    except Exception as exc:
        raise ValueError(f"cannot read matplotlib's sample data jacksboro_fault_dem.npz: {exc}") from None
    if z.ndim != 2:
        raise ValueError(f"jacksboro_fault_dem.npz: elevation is not 2-D (shape {z.shape})")
    lat_lo, lat_hi = sorted((meta["ymin"], meta["ymax"]))
    lat_mid = 0.5 * (lat_lo + lat_hi)
    out = {
        "lon_min": min(meta["xmin"], meta["xmax"]),
        "lon_max": max(meta["xmin"], meta["xmax"]),
        "lat_min": lat_lo,
        "lat_max": lat_hi,
        "dlon": meta["dx"],
        "dlat": meta["dy"],
        "dx": meta["dx"] * _M_PER_DEG_LON_EQUATOR * math.cos(math.radians(lat_mid)),
        "dy": meta["dy"] * _M_PER_DEG_LAT,
    }
    return z[::-1].copy(), out


def jacksboro(
    *,
    crop: tuple[int, int, int, int] = JACKSBORO_CROP,
    scale: float = JACKSBORO_SCALE,
    resolution: float = 0.1,
    peaks: int = 3,
) -> RealTerrain:
    """A rover-scale model of a crop of the Jacksboro SRTM tile (1:``scale`` in all three axes).

    Parameters
    ----------
    crop : (row0, col0, rows, cols)
        Source cells, rows counted from the south (the default is a valley
        with three wooded summits, about 1.5 km x 1.4 km).
    scale : float
        Similarity factor (> 0): every length is divided by it.
    resolution : float
        Cell size of the model [m].
    peaks : int
        Number of summits returned (highest first).

    Returns
    -------
    RealTerrain

    Raises
    ------
    ValueError
        On a crop outside the tile or smaller than 4 x 4 cells, or a
        non-positive scale or resolution.

    Examples
    --------
    >>> rt = jacksboro()  # doctest: +SKIP
    >>> rt.terrain.shape, rt.scale  # doctest: +SKIP
    ((277, 297), 50.0)
    """
    from scipy import ndimage

    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be a positive number, got {scale!r}")
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a positive number of metres, got {resolution!r}")
    z, meta = jacksboro_source()
    r0, c0, nr, nc = (int(v) for v in crop)
    h, w = z.shape
    if nr < 4 or nc < 4 or r0 < 0 or c0 < 0 or r0 + nr > h or c0 + nc > w:
        raise ValueError(f"crop {crop} must be at least 4 x 4 cells inside the {h} x {w} tile")
    src = z[r0 : r0 + nr, c0 : c0 + nc]
    dx, dy = meta["dx"] / scale, meta["dy"] / scale  # model spacing of the source cells [m]
    lx, ly = (nc - 1) * dx, (nr - 1) * dy
    ncols = int(math.floor(lx / resolution + 1e-9)) + 1
    nrows = int(math.floor(ly / resolution + 1e-9)) + 1
    yy, xx = np.meshgrid(np.arange(nrows) * resolution, np.arange(ncols) * resolution, indexing="ij")
    model = ndimage.map_coordinates(src, [yy / dy, xx / dx], order=3, mode="nearest")
    model = (model - float(src.min())) / scale
    terrain = Terrain(model, resolution)

    # summits: local maxima of the source crop (5 x 5 neighbourhood), away from the edges, highest first,
    # at least 4 source cells apart (a flat top holds several equal maxima)
    mx = ndimage.maximum_filter(src, size=5, mode="nearest")
    ii, jj = np.nonzero(src == mx)
    inner = (ii >= 1) & (ii < nr - 1) & (jj >= 1) & (jj < nc - 1)
    ii, jj = ii[inner], jj[inner]
    order = np.lexsort((jj, ii, -src[ii, jj]))
    found: list[tuple[str, float, float, float]] = []
    kept: list[tuple[int, int]] = []
    win = max(1, int(round(0.5 * max(dx, dy) / resolution)))
    for k in order:  # a few dozen local maxima at most
        if len(found) >= peaks:
            break
        if any(math.hypot(ii[k] - a, jj[k] - b) < 4.0 for a, b in kept):
            continue
        kept.append((int(ii[k]), int(jj[k])))
        # the model's highest cell within half a source cell of the summit
        rc, cc = int(round(ii[k] * dy / resolution)), int(round(jj[k] * dx / resolution))
        ra, rb = max(rc - win, 0), min(rc + win + 1, nrows)
        ca, cb = max(cc - win, 0), min(cc + win + 1, ncols)
        sub = model[ra:rb, ca:cb]
        a, b = np.unravel_index(int(np.argmax(sub)), sub.shape)
        r, c = ra + int(a), ca + int(b)
        lon = meta["lon_min"] + (c0 + jj[k]) * meta["dlon"]
        lat = meta["lat_min"] + (r0 + ii[k]) * meta["dlat"]
        name = f"summit {len(found) + 1} ({src[ii[k], jj[k]]:.0f} m, {lat:.4f}N {abs(lon):.4f}W)"
        found.append((name, c * resolution, r * resolution, float(model[r, c])))
    lonlat = (
        meta["lon_min"] + c0 * meta["dlon"],
        meta["lon_min"] + (c0 + nc - 1) * meta["dlon"],
        meta["lat_min"] + r0 * meta["dlat"],
        meta["lat_min"] + (r0 + nr - 1) * meta["dlat"],
    )
    description = (
        f'SRTM 3" elevations of the Jacksboro fault (matplotlib sample data), source rows {r0}-{r0 + nr - 1} '
        f"(from the south) and columns {c0}-{c0 + nc - 1}: {lx * scale / 1000:.2f} km x {ly * scale / 1000:.2f} km "
        f"around lon {lonlat[0]:.3f}..{lonlat[1]:.3f}, lat {lonlat[2]:.3f}..{lonlat[3]:.3f}, relief "
        f"{float(src.max() - src.min()):.0f} m; scaled 1:{scale:g} in all three axes (slopes are the real ones) to "
        f"{lx:.1f} m x {ly:.1f} m with {float(model.max()):.2f} m of relief, resampled to {resolution:g} m cells "
        "(cubic spline); no rover-scale roughness (SRTM resolves ~90 m)."
    )
    return RealTerrain(
        terrain, tuple(found), float(scale), (r0, c0, nr, nc), (meta["dx"], meta["dy"]), lonlat, description
    )
