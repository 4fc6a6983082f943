"""Trajectory-planning figures (paper Fig. 9): planning areas with their potential, the final trajectory.

The map figures show the whole map; when the trajectory covers a small part
of it, a second panel zooms on the trajectory and the landmarks it tracks.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from roughnav.planning.trajectory.api import Trajectory
from roughnav.plotting.palette import DEAD_RECKONING_COLOUR, landmark_colours, landmark_names
from roughnav.plotting.terrain import (
    draw_terrain,
    end_marks,
    landmark_marks,
    map_axes,
    map_figsize,
    outside_legend,
    saved_figure,
    terrain_extent,
    unique_handles,
)
from roughnav.plotting.visibility import draw_visibility
from roughnav.terrain.grid import Terrain

__all__ = ["draw_planning_areas", "draw_trajectory", "plot_fig9", "plot_planning_areas", "plot_trajectory"]

# wheel order of Placement.contacts: FL, FR, ML, MR, RL, RR -> outline FL, ML, RL, RR, MR, FR
_OUTLINE = [0, 2, 4, 5, 3, 1]
_NONE_COLOUR = DEAD_RECKONING_COLOUR
#: A white line outlined in black (visible on the map and in the white legend).
_OUTLINED = [patheffects.withStroke(linewidth=2.4, foreground="black")]
#: A detail panel is added when the zoom box covers less than this share of the map's area.
_DETAIL_SHARE = 0.2


def _landmark_colours(trajectory: Trajectory, regions: Sequence[Any] | None) -> dict[str, str]:
    """Colour per landmark name: by the regions' order (the problem's), else by order of appearance."""
    if regions:
        return landmark_colours(landmark_names(regions))
    order: list[str] = []
    for n in trajectory.landmark:
        if n and n not in order:
            order.append(str(n))
    return landmark_colours(order)


def draw_planning_areas(ax: Axes, trajectory: Trajectory, terrain: Terrain, *, cmap: str = "viridis") -> Any:
    """Draw every portion's planning area coloured by its potential (paper Fig. 9-a).

    Each area's potential is normalised to [0, 1] (0 at its portion's end),
    so that consecutive portions read as one descent towards the goal.

    Parameters
    ----------
    ax : matplotlib Axes
    trajectory : Trajectory
        Its ``areas`` are drawn.
    terrain : Terrain
        The grid of the areas.
    cmap : str
        Colour map of the potential.

    Returns
    -------
    AxesImage
        The image (for a colour bar).
    """
    shape = terrain.shape
    pot = np.full(shape, np.nan)
    for area in trajectory.areas:
        p = area.full_potential(shape)
        m = area.full_mask(shape) & np.isfinite(p)
        if m.any():
            q = p[m] / max(float(p[m].max()), 1e-12)
            # where areas overlap keep the portion drawn last (the later one, nearer to the goal)
            pot[m] = q
    return ax.imshow(
        np.ma.masked_invalid(pot),
        origin="lower",
        extent=terrain_extent(terrain),
        cmap=cmap,
        vmin=0.0,
        vmax=1.0,
        alpha=0.85,
        zorder=2,
        interpolation="nearest",
    )


def draw_trajectory(
    ax: Axes, trajectory: Trajectory, *, every: int = 4, colours: dict[str, str] | None = None
) -> list[Line2D]:
    """Draw a trajectory: its line and the chassis footprint every few configurations.

    The footprint is the outline of the six wheel contacts of each drawn
    configuration, coloured by the landmark tracked there (dark grey: none).

    Parameters
    ----------
    ax : matplotlib Axes
    trajectory : Trajectory
    every : int
        Draw one footprint every ``every`` configurations (and the last, and
        wherever the tracked landmark changes).
    colours : dict of str to colour, optional
        Colour per landmark name.

    Returns
    -------
    list of Line2D
        Legend handles (one per tracked landmark, and "no landmark").
    """
    colours = colours or {}
    ax.plot(trajectory.x, trajectory.y, "-", color="white", lw=2.6, zorder=5)
    ax.plot(trajectory.x, trajectory.y, "-", color="black", lw=1.0, zorder=6)
    lm = np.asarray(trajectory.landmark)
    change = np.flatnonzero(lm[1:] != lm[:-1]) + 1  # every run of a tracked landmark shows
    idx = np.unique(np.r_[np.arange(0, len(trajectory), max(1, int(every))), change, len(trajectory) - 1])
    names = [str(trajectory.landmark[i]) for i in idx]
    face = [colours.get(n, _NONE_COLOUR) if n else _NONE_COLOUR for n in names]
    contacts = getattr(trajectory.placement, "contacts", None)  # wheel contacts of the three-axle chassis
    if contacts is not None:
        outline = np.asarray(contacts)[idx][:, _OUTLINE, :2]
        for name in dict.fromkeys(names):  # one collection per tracked landmark, in order of appearance
            sel = [k for k, n in enumerate(names) if n == name]
            feet = PolyCollection(outline[sel], facecolors="none", edgecolors=face[sel[0]], linewidths=1.1, zorder=7)
            feet.set_gid(f"track:{name}" if name else "track:")
            ax.add_collection(feet)
    hx = np.cos(trajectory.theta[idx])
    hy = np.sin(trajectory.theta[idx])
    ax.quiver(trajectory.x[idx], trajectory.y[idx], hx, hy, color=face, scale=40, width=0.003, zorder=8)
    handles = [
        Line2D([], [], color=c, lw=2, label=f"footprint, tracking {n}") for n, c in colours.items() if n in set(names)
    ]
    if "" in names or any(n not in colours for n in names):
        handles.append(Line2D([], [], color=_NONE_COLOUR, lw=2, label="footprint, no landmark tracked"))
    return handles


def _zoom_box(
    trajectory: Trajectory, terrain: Terrain, regions: Sequence[Any] | None
) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) [m]: the trajectory and the landmarks it tracks, with a margin, within the map."""
    tracked = {str(n) for n in trajectory.landmark if n}
    xs = [float(trajectory.x.min()), float(trajectory.x.max())]
    ys = [float(trajectory.y.min()), float(trajectory.y.max())]
    for reg in regions or ():
        lm = reg.landmark
        if lm.name in tracked:
            xs.append(float(lm.x))
            ys.append(float(lm.y))
    margin = max(2.0, 0.06 * max(max(xs) - min(xs), max(ys) - min(ys)))
    e = terrain_extent(terrain)
    return (
        max(e[0], min(xs) - margin),
        min(e[1], max(xs) + margin),
        max(e[2], min(ys) - margin),
        min(e[3], max(ys) + margin),
    )


def _needs_detail(box: tuple[float, float, float, float], terrain: Terrain) -> bool:
    e = terrain_extent(terrain)
    return (box[1] - box[0]) * (box[3] - box[2]) < _DETAIL_SHARE * (e[1] - e[0]) * (e[3] - e[2])


def _zoom(ax: Axes, box: tuple[float, float, float, float], terrain: Terrain) -> None:
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    map_axes(ax, terrain)


def _ends(ax: Axes, trajectory: Trajectory) -> list[Line2D]:
    return end_marks(ax, (trajectory.x[0], trajectory.y[0]), (trajectory.x[-1], trajectory.y[-1]))


def _map_panels(
    trajectory: Trajectory,
    terrain: Terrain,
    regions: Sequence[Any] | None,
    path_png: str | PathLike[str] | None,
    fig: Figure | None,
    title: str,
    draw: Any,
) -> Figure:
    """The whole map, and beside it a zoom on the trajectory and the landmarks it tracks when that is small.

    ``draw(ax, detail)`` draws one panel and returns its legend handles; the
    zoomed area is outlined on the whole map; one legend below both.
    """
    box = _zoom_box(trajectory, terrain, regions)
    detail = _needs_detail(box, terrain)
    n = 2 if detail else 1
    size = map_figsize(terrain, map_width=5.6 if detail else 6.0, ncols=n, extra_width=0.8, extra_height=2.6)
    with saved_figure(path_png, 130, 1, n, fig=fig, figsize=size, squeeze=False) as (fig, axes):
        handles = draw(axes[0, 0], not detail)
        axes[0, 0].set_title("whole map" if detail else "", fontsize=10)
        if detail:
            handles += draw(axes[0, 1], True)
            _zoom(axes[0, 1], box, terrain)
            axes[0, 1].set_title("detail (outlined on the map)", fontsize=10)
            axes[0, 0].add_patch(
                Rectangle((box[0], box[2]), box[1] - box[0], box[3] - box[2], fill=False, ec="white", lw=1.2, zorder=9)
            )
        handles = unique_handles(handles)
        outside_legend(axes[0, 0], handles, figure=True, below=True)
        fig.suptitle(title)
    return fig


def plot_planning_areas(
    trajectory: Trajectory,
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    path: Any = None,
    regions: Sequence[Any] | None = None,
    title: str | None = None,
    fig: Figure | None = None,
) -> Figure:
    """The planning areas and their potential along the path (paper Fig. 9-a).

    Parameters
    ----------
    trajectory : Trajectory
    terrain : Terrain
    path_png : path-like, optional
        Write the figure there as a PNG.
    path : Path, optional
        Drawn over the areas.
    regions : sequence of VisibilityRegion, optional
        Their landmarks are marked (in the problem's order, which fixes the colours).
    title : str, optional
    fig : matplotlib Figure, optional
        An empty figure to draw on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """

    def draw(ax: Axes, bar: bool) -> list[Any]:
        return _areas_panel(ax, trajectory, terrain, path, regions, bar)

    return _map_panels(trajectory, terrain, regions, path_png, fig, title or "Planning areas and their potential", draw)


def _areas_panel(
    ax: Axes, trajectory: Trajectory, terrain: Terrain, path: Any, regions: Sequence[Any] | None, bar: bool
) -> list[Any]:
    """The planning areas with their potential on the terrain, the path over them (a colour bar if ``bar``)."""
    draw_terrain(ax, terrain)
    im = draw_planning_areas(ax, trajectory, terrain)
    handles: list[Any] = []
    if path is not None:
        handles += ax.plot(path.x, path.y, "-", color="white", lw=1.2, zorder=4, label="path", path_effects=_OUTLINED)
    if regions:
        handles += landmark_marks(ax, regions, _landmark_colours(trajectory, regions))
    handles += _ends(ax, trajectory)
    map_axes(ax, terrain)
    if bar:
        ax.get_figure(root=True).colorbar(im, ax=ax, shrink=0.8, label="potential (per portion, 0 at its end)")  # type: ignore[union-attr]
    return handles


def _trajectory_panel(
    ax: Axes, trajectory: Trajectory, terrain: Terrain, regions: Sequence[Any] | None, every: int, path: Any = None
) -> list[Any]:
    """The trajectory with its footprints over the terrain and the regions (the path dashed, if given); handles."""
    draw_terrain(ax, terrain)
    colours = _landmark_colours(trajectory, regions)
    handles: list[Any] = _ends(ax, trajectory)
    if regions:
        handles += draw_visibility(ax, terrain, regions, alpha=0.25, colours=colours)
    if path is not None:
        handles += ax.plot(path.x, path.y, "--", color="white", lw=1.0, zorder=4, label="path", path_effects=_OUTLINED)
    handles += draw_trajectory(ax, trajectory, every=every, colours=colours)
    handles.append(Line2D([], [], color="black", lw=1.0, label="trajectory"))
    map_axes(ax, terrain)
    return handles


def plot_trajectory(
    trajectory: Trajectory,
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    path: Any = None,
    regions: Sequence[Any] | None = None,
    every: int = 4,
    title: str | None = None,
    fig: Figure | None = None,
) -> Figure:
    """The final trajectory with the chassis footprint (paper Fig. 9-b), on the whole map and zoomed.

    Parameters
    ----------
    trajectory, terrain, path_png
        As for :func:`plot_planning_areas`.
    path : Path, optional
        The path, drawn thin under the trajectory.
    regions : sequence of VisibilityRegion, optional
        Drawn translucent, with their landmarks; they also fix the landmark colours.
    every : int
        One footprint every ``every`` configurations.
    title : str, optional
    fig : matplotlib Figure, optional
        An empty figure to draw on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """

    def draw(ax: Axes, _bar: bool) -> list[Any]:
        return _trajectory_panel(ax, trajectory, terrain, regions, every, path)

    head = title or f"Trajectory: {len(trajectory)} configurations, cost {trajectory.cost:.1f} m"
    return _map_panels(trajectory, terrain, regions, path_png, fig, head, draw)


def plot_fig9(
    trajectory: Trajectory,
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    path: Any = None,
    regions: Sequence[Any] | None = None,
    every: int = 4,
    fig: Figure | None = None,
) -> Figure:
    """Paper Fig. 9 as one figure, zoomed on the trajectory and its tracked landmarks: (a) areas, (b) trajectory.

    Parameters
    ----------
    trajectory, terrain, path_png, path, regions, every
        As for :func:`plot_planning_areas` and :func:`plot_trajectory`.
    fig : matplotlib Figure, optional
        An empty figure to draw on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """
    box = _zoom_box(trajectory, terrain, regions)
    with saved_figure(path_png, 130, 1, 2, fig=fig, figsize=(12.5, 6.4)) as (fig, (a, b)):
        handles = _areas_panel(a, trajectory, terrain, path, regions, True)
        handles += _trajectory_panel(b, trajectory, terrain, regions, every)
        for ax in (a, b):
            _zoom(ax, box, terrain)
        a.set_title("(a) planning areas and their potential")
        b.set_title(f"(b) trajectory: {len(trajectory)} configurations, cost {trajectory.cost:.1f} m")
        handles = unique_handles(handles)
        outside_legend(a, handles, figure=True, below=True)
    return fig
