"""Terrain and cost-map figures (paper Fig. 2), and the terrain background other figures draw on.

Axes are world coordinates in metres, x to the right and y up (row 0 at the
bottom). Unknown terrain is drawn in light grey.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from os import PathLike
from typing import Any, Literal

import matplotlib
import numpy as np
from matplotlib import colors
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import ScalarFormatter
from numpy.typing import ArrayLike, NDArray

from roughnav.cost.costmap import CostMap
from roughnav.plotting.palette import DEAD_RECKONING_COLOUR, landmark_names
from roughnav.terrain.grid import Terrain

__all__ = [
    "crs_label",
    "draw_terrain",
    "end_marks",
    "hillshade",
    "landmark_marks",
    "map_axes",
    "map_figsize",
    "new_figure",
    "outside_legend",
    "plot_cost_map",
    "plot_terrain",
    "saved_figure",
    "terrain_extent",
    "unique_handles",
]

#: Colour of unknown terrain.
UNKNOWN_COLOUR = (0.85, 0.85, 0.85, 1.0)
#: Colour of forbidden cells (cost inf) in cost-map figures.
FORBIDDEN_COLOUR = (0.75, 0.05, 0.1, 1.0)


def new_figure(
    path_png: str | PathLike[str] | None,
    figsize: tuple[float, float],
    *,
    layout: Literal["constrained"] | None = "constrained",
) -> Figure:
    """A new empty figure of ``figsize`` [inches] with its ``layout`` engine (None: margins set by hand).

    A figure only written to a file is a plain :class:`~matplotlib.figure.Figure`
    (no pyplot state, no backend needed: a PNG is drawn by Agg); one not
    written (``path_png`` None, for interactive use) is made by pyplot so that
    ``plt.show()`` shows it.
    """
    if path_png is None:
        import matplotlib.pyplot as plt  # only for a figure shown, not written

        return plt.figure(figsize=figsize, layout=layout)
    return Figure(figsize=figsize, layout=layout)


@contextmanager
def saved_figure(
    path_png: str | PathLike[str] | None,
    dpi: int,
    *grid: int,
    ax: Axes | None = None,
    fig: Figure | None = None,
    figsize: tuple[float, float] = (6.4, 4.8),
    **subplots: Any,
) -> Iterator[tuple[Figure, Any]]:
    """The figure and axes a figure function draws on, written as a PNG at the end when asked.

    Every figure function of :mod:`roughnav.plotting` draws inside one: on
    the caller's ``ax`` (one panel) or ``fig`` (its panels are added to it),
    else on a new figure (:func:`new_figure`); when the block completes the
    figure is saved to ``path_png`` at ``dpi`` (nothing is written when
    ``path_png`` is None or the block raises). The figure is never closed:
    the function returns it.

    Parameters
    ----------
    path_png : path-like or None
        Output file (None: none).
    dpi : int
        Resolution of the PNG [dots per inch].
    *grid : int
        Rows and columns of panels (``Figure.subplots``); none with ``ax``.
    ax : matplotlib Axes, optional
        Draw on it (single-panel figures only).
    fig : matplotlib Figure, optional
        Add the panels to it.
    figsize : (float, float)
        Size of a new figure [inches].
    **subplots
        Passed to :meth:`matplotlib.figure.Figure.subplots` (``squeeze``, ...).

    Yields
    ------
    fig : matplotlib Figure
    axes : matplotlib Axes or array of Axes

    Raises
    ------
    ValueError
        If ``ax`` is given to a figure of several panels.
    """
    if ax is not None:
        if any(n != 1 for n in grid):
            raise ValueError(f"this figure has {'x'.join(map(str, grid))} panels: give fig=, not ax=")
        figure = ax.get_figure(root=True)
        assert isinstance(figure, Figure)
        axes: Any = ax
        if subplots.get("squeeze", True) is False:
            axes = np.array([[ax]])
    else:
        figure = fig if fig is not None else new_figure(path_png, figsize)
        axes = figure.subplots(*grid, **subplots)
    yield figure, axes
    if ax is None and fig is None:
        fit_to_maps(figure)
    if path_png is not None:
        figure.savefig(path_png, dpi=dpi)


def fit_to_maps(fig: Figure, *, passes: int = 2) -> None:
    """Trim the blank bands an equal-aspect map leaves in its figure (above and below, or beside it).

    After a layout pass, the room each map axes was given but could not use
    (its box is shrunk to the map's aspect) is cut from the figure's height
    or width, so that the figure hugs the maps and their labels.

    Parameters
    ----------
    fig : matplotlib Figure
        A figure with a layout engine (constrained), holding map axes (aspect 1).
    passes : int
        Layout passes (each trims what the previous left).
    """
    for _ in range(passes):
        fig.draw_without_rendering()
        maps = [a for a in fig.axes if a.name == "rectilinear" and a.get_aspect() == 1.0]
        if not maps:
            return
        spare_h = min(a.get_position(original=True).height - a.get_position(original=False).height for a in maps)
        spare_w = min(a.get_position(original=True).width - a.get_position(original=False).width for a in maps)
        w, h = fig.get_size_inches()
        if spare_h > 0.01:
            fig.set_figheight(h * (1.0 - 0.98 * spare_h))
        elif spare_w > 0.01:
            fig.set_figwidth(w * (1.0 - 0.98 * spare_w * len({round(a.get_position().x0, 3) for a in maps})))
        else:
            break
    for _ in range(2):  # the constrained layout settles on the new size (one pass starts from the last)
        fig.draw_without_rendering()


def map_figsize(
    terrain: Terrain | CostMap,
    *,
    map_width: float = 5.6,
    ncols: int = 1,
    extra_width: float = 0.0,
    extra_height: float = 1.1,
    max_map_height: float = 7.5,
) -> tuple[float, float]:
    """A figure size [inches] whose map panels have the map's aspect (no blank bands on a non-square map).

    Parameters
    ----------
    terrain : Terrain or CostMap
        The map (its rows / columns ratio).
    map_width : float
        Width of one map panel [inches] (reduced so that it is at most ``max_map_height`` high).
    ncols : int
        Map panels side by side.
    extra_width : float
        Room beside the panels (colour bars, legends) [inches].
    extra_height : float
        Room for the title and the axis labels [inches].
    max_map_height : float
        Tallest map panel [inches].

    Returns
    -------
    (float, float)
        Width and height [inches].
    """
    h, w = terrain.elevation.shape if isinstance(terrain, Terrain) else terrain.shape
    aspect = min(max(h / w, 0.2), 5.0)
    width = min(map_width, max_map_height / aspect)
    return (ncols * width + extra_width, width * aspect + extra_height)


def outside_legend(
    ax: Axes, handles: Sequence[Any], *, figure: bool = False, below: bool = False, **kwargs: Any
) -> Legend | None:
    """A legend of ``handles`` outside the map (it covers nothing drawn); None without handles.

    Parameters
    ----------
    ax : matplotlib Axes
        The axes the legend explains.
    handles : sequence of Artist
        Each with its label.
    figure : bool
        A figure legend in the constrained layout's margin (right of the
        panels, or below them), for a figure drawn here; else an axes legend
        just right of ``ax`` (for a caller's axes).
    below : bool
        With ``figure``: below the panels, in as many columns as fit the figure's width.
    **kwargs
        Passed to ``legend`` (``fontsize``, ``title``, ...).
    """
    if not handles:
        return None
    handles = list(handles)
    opts: dict[str, Any] = {"fontsize": 8}
    opts.update(kwargs)
    fig = ax.get_figure(root=True)
    if figure and isinstance(fig, Figure):
        if below:
            longest = max(len(str(h.get_label())) for h in handles)
            fit = int((fig.get_figwidth() - 0.3) / (0.062 * longest + 0.75))
            opts.setdefault("ncols", max(1, min(len(handles), fit)))
            return fig.legend(handles=handles, loc="outside lower center", **opts)
        return fig.legend(handles=handles, loc="outside right upper", **opts)
    return ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **opts)


def unique_handles(*groups: Sequence[Any]) -> list[Any]:
    """Legend handles of several panels, each label once (its first handle), in order.

    Parameters
    ----------
    *groups : sequence of Artist
        The handles of each panel.
    """
    seen: dict[str, Any] = {}
    for group in groups:
        for h in group:
            seen.setdefault(str(h.get_label()), h)
    return list(seen.values())


def end_marks(ax: Axes, start: Sequence[float] | None, goal: Sequence[float] | None) -> list[Line2D]:
    """Mark the start (white disc) and the goal (white star) [m]; the legend handles of the marks drawn.

    Parameters
    ----------
    ax : matplotlib Axes
        A map in world coordinates [m].
    start, goal : (x, y[, theta]), optional
        The ends [m] (None: not drawn).
    """
    handles = []
    for q, marker, ms, label in ((start, "o", 8, "start"), (goal, "*", 13, "goal")):
        if q is not None:
            (line,) = ax.plot(
                [q[0]], [q[1]], marker, ls="none", color="white", mec="black", ms=ms, label=label, zorder=9
            )
            handles.append(line)
    return handles


def landmark_marks(ax: Axes, landmarks: Sequence[Any], colours: dict[str, str], *, names: bool = True) -> list[Line2D]:
    """Mark landmarks as triangles in their colours, named beside; one legend handle per landmark.

    Parameters
    ----------
    ax : matplotlib Axes
        A map in world coordinates [m].
    landmarks : sequence of Landmark or VisibilityRegion
        Their ``x``, ``y`` [m] and name (a region's landmark).
    colours : dict of str to str
        From :func:`roughnav.plotting.palette.landmark_colours`.
    names : bool
        Write each name beside its triangle.

    Returns
    -------
    list of Line2D
        The triangles (``gid`` ``"landmark:<name>"``), labelled ``"landmark <name>"``.
    """
    handles = []
    for lm, name in zip((getattr(i, "landmark", i) for i in landmarks), landmark_names(landmarks)):
        colour = colours.get(name, DEAD_RECKONING_COLOUR)
        (mark,) = ax.plot(
            [lm.x], [lm.y], "^", ls="none", color=colour, mec="black", ms=10, zorder=9, label=f"landmark {name}"
        )
        mark.set_gid(f"landmark:{name}")
        handles.append(mark)
        if names:
            ax.annotate(
                name,
                (lm.x, lm.y),
                xytext=(6, 6),
                textcoords="offset points",
                fontsize=8,
                weight="bold",
                zorder=9,
                annotation_clip=True,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7},
            )
    return handles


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
    cm = _land_cmap() if cmap is None else matplotlib.colormaps.get_cmap(cmap)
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
    return colors.LinearSegmentedColormap.from_list(
        "land", matplotlib.colormaps.get_cmap("terrain")(np.linspace(0.25, 1.0, 256))
    )


def plot_terrain(
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """The hillshaded terrain with an elevation colour bar.

    Parameters
    ----------
    terrain : Terrain
        The terrain.
    path_png : path-like, optional
        Write the figure there as a PNG.
    title : str, optional
        Figure title (default "Terrain").
    ax : matplotlib Axes, optional
        Draw on it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    size = map_figsize(terrain, extra_width=1.2)
    with saved_figure(path_png, 120, ax=ax, figsize=size) as (fig, ax):
        sm = draw_terrain(ax, terrain)
        fig.colorbar(sm, ax=ax, label="elevation [m]", shrink=0.85)
        ax.set_title(title if title is not None else "Terrain")
    return fig


def plot_cost_map(
    costmap: CostMap,
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    title: str | None = None,
    fig: Figure | None = None,
) -> Figure:
    """A terrain and its cost map side by side (paper Fig. 2).

    Parameters
    ----------
    costmap : CostMap
        The cost map of ``terrain``.
    terrain : Terrain
        The terrain (same grid).
    path_png : path-like, optional
        Write the figure there as a PNG.
    title : str, optional
        Figure title.
    fig : matplotlib Figure, optional
        An empty figure to draw the two panels on (default: a new one).

    Returns
    -------
    matplotlib Figure

    Raises
    ------
    ValueError
        If the cost map and the terrain are on different grids.
    """
    if costmap.shape != terrain.shape or not math.isclose(costmap.resolution, terrain.resolution):
        raise ValueError(f"cost map grid {costmap.shape} differs from the terrain's {terrain.shape}")
    cost = costmap.cost
    finite = np.isfinite(cost)
    size = map_figsize(terrain, map_width=5.0, ncols=2, extra_width=2.4, extra_height=1.6)
    with saved_figure(path_png, 120, 1, 2, fig=fig, figsize=size) as (fig, (ax0, ax1)):
        sm = draw_terrain(ax0, terrain)
        fig.colorbar(sm, ax=ax0, label="elevation [m]", shrink=0.85)
        ax0.set_title("Terrain")
        lo = 1.0
        hi = float(np.max(cost[finite])) if finite.any() else 2.0
        norm = colors.Normalize(lo, max(hi, lo + 1e-6))
        cm = matplotlib.colormaps.get_cmap("viridis")
        rgba = cm(norm(np.where(finite, cost, lo)))
        rgba[~finite] = FORBIDDEN_COLOUR
        rgba[~terrain.known] = UNKNOWN_COLOUR
        ax1.imshow(rgba, origin="lower", extent=terrain_extent(terrain), interpolation="nearest")
        map_axes(ax1, terrain)
        p = costmap.params
        ax1.set_title(
            f"Cost Γ\n(r_cd = {p.r_cd:g} m, σ_max = {math.degrees(p.slope_max):.0f}°, ρ_max = {p.roughness_max:g} m)",
            fontsize=10,
        )
        fig.colorbar(ScalarMappable(norm=norm, cmap=cm), ax=ax1, label="cost Γ", shrink=0.85)
        fig.legend(
            handles=[
                Patch(color=FORBIDDEN_COLOUR, label="forbidden (Γ = ∞)"),
                Patch(color=UNKNOWN_COLOUR, label="unknown"),
            ],
            loc="outside lower center",
            ncols=2,
            fontsize=8,
            frameon=False,
        )
        if title is not None:
            fig.suptitle(title)
    return fig
