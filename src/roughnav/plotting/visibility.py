"""Landmark visibility region figures (paper Fig. 4).

Axes are world coordinates in metres, x to the right and y up, over the
hillshaded terrain of :func:`roughnav.plotting.terrain.draw_terrain`. Each
landmark has its colour of :func:`roughnav.plotting.palette.landmark_colours`.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike

import numpy as np
from matplotlib import colors
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from roughnav.plotting.palette import LANDMARK_COLOURS, landmark_colours, landmark_names
from roughnav.plotting.terrain import (
    draw_terrain,
    landmark_marks,
    map_figsize,
    outside_legend,
    saved_figure,
    terrain_extent,
)
from roughnav.sensing.visibility import VisibilityRegion
from roughnav.terrain.grid import Terrain

__all__ = ["REGION_COLOURS", "draw_visibility", "plot_visibility", "plot_visibility_regions"]

#: One colour per landmark, in the problem's order (cycled): :data:`roughnav.plotting.palette.LANDMARK_COLOURS`.
REGION_COLOURS = LANDMARK_COLOURS


def draw_visibility(
    ax: Axes,
    terrain: Terrain,
    regions: Sequence[VisibilityRegion],
    *,
    alpha: float = 0.35,
    colours: dict[str, str] | None = None,
    marks: bool = True,
) -> list[Patch]:
    """Draw visibility regions over an axes in world coordinates.

    Each region is filled in its landmark's translucent colour with its
    outline; its landmark is marked with a triangle and named.

    Parameters
    ----------
    ax : matplotlib Axes
    terrain : Terrain
        The grid of the regions.
    regions : sequence of VisibilityRegion
        In the problem's landmark order.
    alpha : float
        Opacity of the fill, in [0, 1].
    colours : dict of str to str, optional
        Colour per landmark name (default: :func:`~roughnav.plotting.palette.landmark_colours`
        of the regions' landmarks, in their order).
    marks : bool
        Also mark and name the landmarks (their triangles join the returned handles).

    Returns
    -------
    list of Artist
        Legend handles: one patch per region, then the landmark triangles
        (the regions' outlines drawn have the ``gid`` ``"region:<name>"``).
    """
    names = landmark_names(regions)
    colours = colours if colours is not None else landmark_colours(names)
    handles: list[Patch] = []
    extent = terrain_extent(terrain)
    for reg, name in zip(regions, names):
        colour = colours[name]
        rgba = np.zeros((*terrain.shape, 4))
        rgba[reg.mask] = colors.to_rgba(colour, alpha)
        ax.imshow(rgba, origin="lower", extent=extent, interpolation="nearest", zorder=2)
        if reg.mask.any():
            outline = ax.contour(
                terrain.x, terrain.y, reg.mask.astype(float), levels=[0.5], colors=[colour], linewidths=0.8, zorder=3
            )
            outline.set_gid(f"region:{name}")
        share = np.count_nonzero(reg.mask) / reg.mask.size
        patch = Patch(
            facecolor=colors.to_rgba(colour, alpha),
            edgecolor=colour,
            label=f"seen from {name} ({100 * share:.1f} % of the map)",
        )
        handles.append(patch)
    if marks:
        handles += landmark_marks(ax, regions, colours)  # type: ignore[arg-type]
    return handles


def plot_visibility(
    terrain: Terrain,
    regions: Sequence[VisibilityRegion],
    path_png: str | PathLike[str] | None = None,
    *,
    title: str | None = "Landmark visibility regions",
    dpi: int = 120,
    ax: Axes | None = None,
) -> Figure:
    """Landmark visibility regions over the hillshaded terrain (paper Fig. 4), a legend beside.

    Parameters
    ----------
    terrain : Terrain
    regions : sequence of VisibilityRegion
        As returned by :func:`roughnav.visibility_regions`.
    path_png : path-like, optional
        Write the figure there as a PNG.
    title : str or None
        Figure title.
    dpi : int
        Resolution of the PNG [dots per inch].
    ax : matplotlib Axes, optional
        Draw on it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    own = ax is None  # a figure drawn here: its legend goes in the layout's margin
    with saved_figure(path_png, dpi, ax=ax, figsize=map_figsize(terrain, extra_width=3.0)) as (fig, ax):
        draw_terrain(ax, terrain, shade=0.7, alpha=0.9)
        outside_legend(ax, draw_visibility(ax, terrain, regions), figure=own)
        if title:
            ax.set_title(title)
    return fig


#: The name the command line looks for.
plot_visibility_regions = plot_visibility
