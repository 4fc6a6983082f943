"""Figures (PNG via matplotlib's Agg backend). Nothing else in roughnav imports this package.

One module per family of figures; this file re-exports them by name.
"""

import matplotlib

matplotlib.use("Agg")

from roughnav.plotting.path import draw_path, draw_wavefront, plot_path, plot_path_uncertainty, plot_wavefronts
from roughnav.plotting.placement import draw_placement_3d, plot_placement, plot_placements
from roughnav.plotting.simulate import draw_error_growth, draw_execution_fan, plot_error_growth, plot_execution_fans
from roughnav.plotting.terrain import (
    crs_label,
    draw_terrain,
    hillshade,
    map_axes,
    plot_cost_map,
    plot_terrain,
    terrain_extent,
)
from roughnav.plotting.trajectory import (
    draw_planning_areas,
    draw_trajectory,
    plot_fig9,
    plot_planning_areas,
    plot_trajectory,
)
from roughnav.plotting.visibility import draw_visibility, plot_visibility, plot_visibility_regions

__all__: list[str] = [
    "crs_label",
    "draw_error_growth",
    "draw_execution_fan",
    "draw_path",
    "draw_placement_3d",
    "draw_planning_areas",
    "draw_terrain",
    "draw_trajectory",
    "draw_visibility",
    "draw_wavefront",
    "hillshade",
    "map_axes",
    "plot_cost_map",
    "plot_error_growth",
    "plot_execution_fans",
    "plot_fig9",
    "plot_path",
    "plot_path_uncertainty",
    "plot_placement",
    "plot_placements",
    "plot_planning_areas",
    "plot_terrain",
    "plot_trajectory",
    "plot_visibility",
    "plot_visibility_regions",
    "plot_wavefronts",
    "terrain_extent",
]
