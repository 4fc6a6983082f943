"""Landmark visibility region figures (paper Fig. 4).

Axes are world coordinates in metres, x to the right and y up, over the
hillshaded terrain of :func:`roughnav.plotting.terrain.draw_terrain`.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike

import numpy as np
from matplotlib import colors
from matplotlib.axes import Axes
from matplotlib.patches import Patch

from roughnav.plotting.terrain import draw_terrain, saved_figure, terrain_extent
from roughnav.sensing.visibility import VisibilityRegion
from roughnav.terrain.grid import Terrain

__all__ = ["draw_visibility", "plot_visibility", "plot_visibility_regions"]

#: One colour per landmark, in order (cycled).
REGION_COLOURS = ("#1f77b4", "#ff7f0e", "#9467bd", "#d62728", "#17becf", "#e377c2", "#8c564b", "#bcbd22")


def draw_visibility(
    ax: Axes, terrain: Terrain, regions: Sequence[VisibilityRegion], *, alpha: float = 0.35
) -> list[Patch]:
    """Draw visibility regions over an axes in world coordinates.

    Each region is filled in its own translucent colour with its outline;
    its landmark is marked with a triangle and named.

    Parameters
    ----------
    ax : matplotlib Axes
    terrain : Terrain
        The grid of the regions.
    regions : sequence of VisibilityRegion
    alpha : float
        Opacity of the fill.

    Returns
    -------
    list of Patch
        Legend handles, one per region.
    """
    handles = []
    extent = terrain_extent(terrain)
    for k, reg in enumerate(regions):
        colour = REGION_COLOURS[k % len(REGION_COLOURS)]
        rgba = np.zeros((*terrain.shape, 4))
        rgba[reg.mask] = colors.to_rgba(colour, alpha)
        ax.imshow(rgba, origin="lower", extent=extent, interpolation="nearest", zorder=2)
        if reg.mask.any():
            ax.contour(
                terrain.x, terrain.y, reg.mask.astype(float), levels=[0.5], colors=[colour], linewidths=0.8, zorder=3
            )
        lm = reg.landmark
        name = lm.name or f"L{k + 1}"
        ax.plot([lm.x], [lm.y], "^", color=colour, mec="black", ms=10, zorder=5)
        ax.annotate(
            name,
            (lm.x, lm.y),
            xytext=(6, 6),
            textcoords="offset points",
            fontsize=9,
            weight="bold",
            color="black",
            zorder=5,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7},
        )
        share = np.count_nonzero(reg.mask) / reg.mask.size
        handles.append(
            Patch(
                facecolor=colors.to_rgba(colour, alpha),
                edgecolor=colour,
                label=f"{name} ({reg.method}, {100 * share:.1f} % of the map)",
            )
        )
    return handles


def plot_visibility(
    terrain: Terrain,
    regions: Sequence[VisibilityRegion],
    path_png: str | PathLike[str],
    *,
    title: str | None = "Landmark visibility regions",
    dpi: int = 120,
) -> None:
    """Write a PNG of landmark visibility regions over the hillshaded terrain (paper Fig. 4).

    Parameters
    ----------
    terrain : Terrain
    regions : sequence of VisibilityRegion
        As returned by :func:`roughnav.visibility_regions`.
    path_png : path
        Output file.
    title : str or None
        Figure title.
    dpi : int
        Resolution of the PNG.
    """
    h, w = terrain.shape
    aspect = h / w
    with saved_figure(path_png, dpi, figsize=(7.5, max(3.0, 7.5 * aspect))) as (_fig, ax):
        draw_terrain(ax, terrain, shade=0.7, alpha=0.9)
        handles = draw_visibility(ax, terrain, regions)
        if handles:
            ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
        if title:
            ax.set_title(title)


#: The name the command line looks for.
plot_visibility_regions = plot_visibility
