"""Terrain and cost-map figures (paper Fig. 2), and the terrain background other figures draw on.

Axes are world coordinates in metres, x to the right and y up (row 0 at the
bottom). Unknown terrain is drawn in light grey.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from os import PathLike
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import colors
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import ScalarFormatter
from numpy.typing import ArrayLike, NDArray

from roughnav.cost.costmap import CostMap
from roughnav.terrain.grid import Terrain

__all__ = ["draw_terrain", "hillshade", "plot_cost_map", "plot_terrain", "terrain_extent"]

#: Colour of unknown terrain.
UNKNOWN_COLOUR = (0.85, 0.85, 0.85, 1.0)
#: Colour of forbidden cells (cost inf) in cost-map figures.
FORBIDDEN_COLOUR = (0.75, 0.05, 0.1, 1.0)


@contextmanager
def saved_figure(path_png: str | PathLike[str], dpi: int, *grid: int, **subplots: Any) -> Iterator[tuple[Figure, Any]]:
    """The figure and axes of ``plt.subplots(*grid, **subplots)`` (constrained layout), written as a PNG at the end.

    Every figure function of :mod:`roughnav.plotting` draws inside one: the
    figure is saved to ``path_png`` at ``dpi`` [dots per inch] when the block
    completes, and closed in any case (not saved when the block raises).

    Parameters
    ----------
    path_png : path-like
        Output file.
    dpi : int
        Resolution of the PNG [dots per inch].
    *grid, **subplots
        Passed to :func:`matplotlib.pyplot.subplots` (rows, columns, ``figsize`` [inches], ...).

    Yields
    ------
    fig : matplotlib Figure
    axes : matplotlib Axes or array of Axes
    """
    fig, axes = plt.subplots(*grid, constrained_layout=True, **subplots)
    try:
        yield fig, axes
        fig.savefig(path_png, dpi=dpi)
    finally:
        plt.close(fig)


def crs_label(terrain: Terrain) -> str:
    """A short name of the terrain's coordinate reference system, for figure labels.

    Parameters
    ----------
    terrain : Terrain
        Its ``crs`` (``"EPSG:n"``, an authority code or WKT) is described.

    Returns
    -------
    str
        ``"EPSG:32616, WGS 84 / UTM zone 16N"``, the CRS's name when it has no
        code, or ``"local frame"`` when the terrain has no CRS.
    """
    if not terrain.crs:
        return "local frame"
    try:
        from rasterio.crs import CRS

        crs = CRS.from_user_input(terrain.crs)
        name = crs.to_wkt().split('"')[1] if '"' in crs.to_wkt() else ""
    except Exception:  # an unparsable CRS is still named by its text
        return terrain.crs if len(terrain.crs) <= 40 else terrain.crs[:37] + "..."
    code = terrain.crs if len(terrain.crs) <= 24 else ""
    return ", ".join(v for v in (code, name) if v) or "unnamed CRS"


def map_axes(ax: Axes, terrain: Terrain) -> None:
    """Label a map's axes in the terrain's frame: easting/northing and the CRS, or x/y in a local frame.

    Tick labels are written in full (no "+4.649e6" offset), so UTM
    coordinates read as they are.

    Parameters
    ----------
    ax : matplotlib Axes
        A map drawn in world coordinates [m].
    terrain : Terrain
        The map's terrain (its CRS names the axes).
    """
    if terrain.crs:
        ax.set_xlabel(f"easting [m] ({crs_label(terrain)})")
        ax.set_ylabel("northing [m]")
    else:
        ax.set_xlabel("x [m] (local frame)")
        ax.set_ylabel("y [m]")
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if isinstance(fmt, ScalarFormatter):
            fmt.set_useOffset(False)
            fmt.set_scientific(False)
    ax.set_aspect("equal")


def hillshade(
    elevation: ArrayLike,
    resolution: float,
    *,
    azimuth: float = math.radians(315.0),
    altitude: float = math.radians(45.0),
) -> NDArray[np.float64]:
    """Lambertian shading of an elevation grid lit from a distant source.

    Parameters
    ----------
    elevation : array_like of shape (H, W)
        Height [m], row i along +y; NaN = unknown.
    resolution : float
        Cell size [m].
    azimuth : float
        Direction the light comes from [rad], clockwise from +y (north);
        default 315° (north-west), the cartographers' habit.
    altitude : float
        Elevation of the light above the horizon [rad].

    Returns
    -------
    ndarray of shape (H, W)
        Brightness in [0, 1]; NaN where a neighbour needed for the gradient is
        unknown.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(hillshade(np.zeros((4, 4)), 0.1)[1, 1]), 4)  # flat ground: sin(altitude)
    0.7071
    """
    z = np.asarray(elevation, dtype=np.float64)
    if z.ndim != 2 or min(z.shape) < 2:
        raise ValueError(f"elevation must be a 2-D array of at least 2x2 cells, got shape {z.shape}")
    gy, gx = np.gradient(z, float(resolution))
    light = np.array(
        [math.sin(azimuth) * math.cos(altitude), math.cos(azimuth) * math.cos(altitude), math.sin(altitude)]
    )
    shade = (-gx * light[0] - gy * light[1] + light[2]) / np.sqrt(1.0 + gx * gx + gy * gy)
    return np.clip(shade, 0.0, 1.0)


def terrain_extent(terrain: Terrain | CostMap) -> tuple[float, float, float, float]:
    """``imshow`` extent (left, right, bottom, top) [m] of a grid: cell edges, not centres."""
    h, w = terrain.elevation.shape if isinstance(terrain, Terrain) else terrain.shape
    res = terrain.resolution
    x0, y0 = terrain.origin
    return (x0 - res / 2, x0 + (w - 0.5) * res, y0 - res / 2, y0 + (h - 0.5) * res)


def draw_terrain(
    ax: Axes,
    terrain: Terrain,
    *,
    cmap: str | colors.Colormap | None = None,
    shade: float = 0.6,
    alpha: float = 1.0,
    vmin: float | None = None,
    vmax: float | None = None,
) -> ScalarMappable:
    """Draw the hillshaded elevation of a terrain as the background of an axes.

    Parameters
    ----------
    ax : matplotlib Axes
        Where to draw; its axes are set to metres with equal aspect.
    terrain : Terrain
        The terrain.
    cmap : str or Colormap, optional
        Colour map of the elevation (default: matplotlib's "terrain" without
        its sea blues).
    shade : float
        Strength of the hillshade in [0, 1] (0: flat colours).
    alpha : float
        Opacity of the image.
    vmin, vmax : float, optional
        Elevation range of the colour map [m] (default: that of the known
        cells).

    Returns
    -------
    ScalarMappable
        The elevation colour scale, for ``fig.colorbar``.
    """
    z = terrain.elevation
    known = terrain.known
    lo = vmin if vmin is not None else (float(np.min(z[known])) if known.any() else 0.0)
    hi = vmax if vmax is not None else (float(np.max(z[known])) if known.any() else 1.0)
    if hi <= lo:
        hi = lo + 1.0
    norm = colors.Normalize(lo, hi)
    cm = _land_cmap() if cmap is None else plt.get_cmap(cmap)
    rgba = cm(norm(np.where(known, z, lo)))
    hs = hillshade(z, terrain.resolution)
    hs = np.where(np.isfinite(hs), hs, 1.0)
    rgba[..., :3] *= (1.0 - shade) + shade * hs[..., None]
    rgba[~known] = UNKNOWN_COLOUR
    rgba[..., 3] *= alpha
    ax.imshow(rgba, origin="lower", extent=terrain_extent(terrain), interpolation="nearest")
    map_axes(ax, terrain)
    return ScalarMappable(norm=norm, cmap=cm)


def _land_cmap() -> colors.Colormap:
    """matplotlib's "terrain" colour map from its lowland green up (no sea blue)."""
    return colors.LinearSegmentedColormap.from_list("land", plt.get_cmap("terrain")(np.linspace(0.25, 1.0, 256)))


def plot_terrain(terrain: Terrain, path_png: str | PathLike[str], *, title: str | None = None) -> None:
    """Write a PNG of the hillshaded terrain with an elevation colour bar.

    Parameters
    ----------
    terrain : Terrain
        The terrain.
    path_png : path-like
        Output file.
    title : str, optional
        Figure title.
    """
    with saved_figure(path_png, 120, figsize=(6.4, 5.4)) as (fig, ax):
        sm = draw_terrain(ax, terrain)
        fig.colorbar(sm, ax=ax, label="elevation [m]", shrink=0.85)
        ax.set_title(title if title is not None else "Terrain")


def plot_cost_map(
    costmap: CostMap, terrain: Terrain, path_png: str | PathLike[str], *, title: str | None = None
) -> None:
    """Write a PNG of a terrain and its cost map side by side (paper Fig. 2).

    Parameters
    ----------
    costmap : CostMap
        The cost map of ``terrain``.
    terrain : Terrain
        The terrain (same grid).
    path_png : path-like
        Output file.
    title : str, optional
        Figure title.

    Raises
    ------
    ValueError
        If the cost map and the terrain are on different grids.
    """
    if costmap.shape != terrain.shape or not math.isclose(costmap.resolution, terrain.resolution):
        raise ValueError(f"cost map grid {costmap.shape} differs from the terrain's {terrain.shape}")
    cost = costmap.cost
    finite = np.isfinite(cost)
    with saved_figure(path_png, 120, 1, 2, figsize=(12.0, 5.2)) as (fig, (ax0, ax1)):
        sm = draw_terrain(ax0, terrain)
        fig.colorbar(sm, ax=ax0, label="elevation [m]", shrink=0.85)
        ax0.set_title("Terrain")
        lo = 1.0
        hi = float(np.max(cost[finite])) if finite.any() else 2.0
        norm = colors.Normalize(lo, max(hi, lo + 1e-6))
        cm = plt.get_cmap("viridis")
        rgba = cm(norm(np.where(finite, cost, lo)))
        rgba[~finite] = FORBIDDEN_COLOUR
        rgba[~terrain.known] = UNKNOWN_COLOUR
        ax1.imshow(rgba, origin="lower", extent=terrain_extent(terrain), interpolation="nearest")
        map_axes(ax1, terrain)
        p = costmap.params
        ax1.set_title(
            f"Cost Γ (r_cd = {p.r_cd:g} m, σ_max = {math.degrees(p.slope_max):.0f}°, ρ_max = {p.roughness_max:g} m)"
        )
        fig.colorbar(ScalarMappable(norm=norm, cmap=cm), ax=ax1, label="cost Γ", shrink=0.85)
        ax1.legend(
            handles=[
                Patch(color=FORBIDDEN_COLOUR, label="forbidden (Γ = ∞)"),
                Patch(color=UNKNOWN_COLOUR, label="unknown"),
            ],
            loc="upper right",
            fontsize=8,
            framealpha=0.8,
        )
        if title is not None:
            fig.suptitle(title)
