"""Trajectory-planning figures (paper Fig. 9): planning areas with their potential, the final trajectory."""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.lines import Line2D

from roughnav.planning.trajectory.api import Trajectory
from roughnav.plotting.terrain import draw_terrain, map_axes, saved_figure, terrain_extent
from roughnav.plotting.visibility import REGION_COLOURS, draw_visibility
from roughnav.terrain.grid import Terrain

__all__ = ["draw_planning_areas", "draw_trajectory", "plot_fig9", "plot_planning_areas", "plot_trajectory"]

# wheel order of Placement.contacts: FL, FR, ML, MR, RL, RR -> outline FL, ML, RL, RR, MR, FR
_OUTLINE = [0, 2, 4, 5, 3, 1]
_NONE_COLOUR = "0.15"


def _landmark_colours(trajectory: Trajectory, regions: Sequence[Any] | None) -> dict[str, str]:
    """Colour per landmark name: the order of the regions (as the visibility figures), else of appearance."""
    if regions:
        order = [r.landmark.name for r in regions]
    else:
        order = []
        for n in trajectory.landmark:
            if n and n not in order:
                order.append(str(n))
    return {n: REGION_COLOURS[k % len(REGION_COLOURS)] for k, n in enumerate(order)}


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
        ax.add_collection(PolyCollection(outline, facecolors="none", edgecolors=face, linewidths=1.1, zorder=7))
    hx = np.cos(trajectory.theta[idx])
    hy = np.sin(trajectory.theta[idx])
    ax.quiver(trajectory.x[idx], trajectory.y[idx], hx, hy, color=face, scale=40, width=0.003, zorder=8)
    handles = [Line2D([], [], color=c, lw=2, label=f"tracking {n}") for n, c in colours.items() if n in set(names)]
    handles.append(Line2D([], [], color=_NONE_COLOUR, lw=2, label="no landmark"))
    return handles


def _zoom(ax: Axes, trajectory: Trajectory, terrain: Terrain, margin: float = 2.0) -> None:
    x0, x1, y0, y1 = terrain_extent(terrain)
    ax.set_xlim(max(x0, trajectory.x.min() - margin), min(x1, trajectory.x.max() + margin))
    ax.set_ylim(max(y0, trajectory.y.min() - margin), min(y1, trajectory.y.max() + margin))
    map_axes(ax, terrain)


def _ends(ax: Axes, trajectory: Trajectory) -> None:
    ax.plot([trajectory.x[0]], [trajectory.y[0]], "o", color="white", mec="black", ms=8, zorder=9)
    ax.plot([trajectory.x[-1]], [trajectory.y[-1]], "*", color="gold", mec="black", ms=14, zorder=9)


def plot_planning_areas(
    trajectory: Trajectory,
    terrain: Terrain,
    path_png: str | PathLike[str],
    *,
    path: Any = None,
    title: str | None = None,
) -> None:
    """Write a PNG of the planning areas and their potential along the path (paper Fig. 9-a).

    Parameters
    ----------
    trajectory : Trajectory
    terrain : Terrain
    path_png : path-like
        Output file.
    path : Path, optional
        Drawn over the areas.
    title : str, optional
    """
    with saved_figure(path_png, 130, figsize=(6.6, 5.6)) as (fig, ax):
        _areas_panel(fig, ax, trajectory, terrain, path)
        ax.set_title(title or "Planning areas and potential (Fig. 9-a)")


def _areas_panel(fig: Any, ax: Axes, trajectory: Trajectory, terrain: Terrain, path: Any) -> None:
    """The planning areas with their potential on the terrain, the path over them, a colour bar."""
    draw_terrain(ax, terrain)
    im = draw_planning_areas(ax, trajectory, terrain)
    if path is not None:
        ax.plot(path.x, path.y, "-", color="white", lw=1.2, zorder=4)
    _ends(ax, trajectory)
    _zoom(ax, trajectory, terrain)
    fig.colorbar(im, ax=ax, shrink=0.8, label="potential (per portion, 0 at its end)")


def _trajectory_panel(
    ax: Axes, trajectory: Trajectory, terrain: Terrain, regions: Sequence[Any] | None, every: int, path: Any = None
) -> None:
    """The trajectory with its footprints over the terrain and the regions (the path dashed, if given), a legend."""
    draw_terrain(ax, terrain)
    handles: list[Any] = []
    if regions:
        handles += draw_visibility(ax, terrain, regions, alpha=0.25)
    if path is not None:
        ax.plot(path.x, path.y, "--", color="white", lw=1.0, zorder=4)
    handles += draw_trajectory(ax, trajectory, every=every, colours=_landmark_colours(trajectory, regions))
    _ends(ax, trajectory)
    _zoom(ax, trajectory, terrain)
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.85)


def plot_trajectory(
    trajectory: Trajectory,
    terrain: Terrain,
    path_png: str | PathLike[str],
    *,
    path: Any = None,
    regions: Sequence[Any] | None = None,
    every: int = 4,
    title: str | None = None,
) -> None:
    """Write a PNG of the final trajectory with the chassis footprint (paper Fig. 9-b).

    Parameters
    ----------
    trajectory, terrain, path_png
        As for :func:`plot_planning_areas`.
    path : Path, optional
        The path, drawn thin under the trajectory.
    regions : sequence of VisibilityRegion, optional
        Drawn translucent; they also fix the landmark colours.
    every : int
        One footprint every ``every`` configurations.
    title : str, optional
    """
    with saved_figure(path_png, 130, figsize=(6.6, 5.6)) as (_fig, ax):
        _trajectory_panel(ax, trajectory, terrain, regions, every, path)
        ax.set_title(title or f"Trajectory: {len(trajectory)} configurations, cost {trajectory.cost:.1f} m (Fig. 9-b)")


def plot_fig9(
    trajectory: Trajectory,
    terrain: Terrain,
    path_png: str | PathLike[str],
    *,
    path: Any = None,
    regions: Sequence[Any] | None = None,
    every: int = 4,
) -> None:
    """Write paper Fig. 9 as one PNG: (a) planning areas with the potential, (b) the trajectory.

    Parameters
    ----------
    trajectory, terrain, path_png, path, regions, every
        As for :func:`plot_planning_areas` and :func:`plot_trajectory`.
    """
    with saved_figure(path_png, 130, 1, 2, figsize=(12.5, 5.6)) as (fig, axes):
        a, b = axes
        _areas_panel(fig, a, trajectory, terrain, path)
        a.set_title("(a) planning areas and potential")
        _trajectory_panel(b, trajectory, terrain, regions, every)
        b.set_title(f"(b) trajectory: {len(trajectory)} configurations, cost {trajectory.cost:.1f} m")
