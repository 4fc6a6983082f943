"""Figures (matplotlib). Nothing else in roughnav imports this package but the outputs' figure writers.

One module per family of figures; this file re-exports them by name. Every
``plot_*`` function draws on a new figure, or on the caller's ``ax`` / ``fig``,
and returns the :class:`~matplotlib.figure.Figure`; given a file name it also
writes it as a PNG. Importing the package never chooses a matplotlib backend
(figures only written to files need none; the command line picks Agg for itself).
A landmark has one colour in every figure: :func:`landmark_colours`, by the
problem's landmark order.
"""

from roughnav.plotting.palette import LANDMARK_COLOURS, landmark_colour, landmark_colours, landmark_names
from roughnav.plotting.path import (
    draw_closest_approach,
    draw_path,
    draw_wavefront,
    plot_path,
    plot_path_uncertainty,
    plot_wavefront,
    plot_wavefronts,
)
from roughnav.plotting.placement import draw_placement_3d, plot_placement, plot_placements
from roughnav.plotting.simulate import (
    draw_calibration,
    draw_error_growth,
    draw_execution_fan,
    plot_calibration,
    plot_error_growth,
    plot_execution_fans,
)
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
    "LANDMARK_COLOURS",
    "crs_label",
    "draw_calibration",
    "draw_closest_approach",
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
    "landmark_colour",
    "landmark_colours",
    "landmark_names",
    "map_axes",
    "plot_calibration",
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
    "plot_wavefront",
    "plot_wavefronts",
    "terrain_extent",
]
