"""Figures (PNG via matplotlib's Agg backend). Nothing else in roughnav imports this package.

One module per family of figures; this file re-exports them by name.
"""

import matplotlib

matplotlib.use("Agg")

from roughnav.plotting.terrain import draw_terrain, hillshade, plot_cost_map, plot_terrain, terrain_extent  # noqa: E402
from roughnav.plotting.visibility import draw_visibility, plot_visibility, plot_visibility_regions  # noqa: E402
from roughnav.plotting.path import draw_path, draw_wavefront, plot_path, plot_path_uncertainty, plot_wavefronts  # noqa: E402
from roughnav.plotting.placement import plot_placement  # noqa: E402
from roughnav.plotting.trajectory import draw_planning_areas, draw_trajectory, plot_fig9, plot_planning_areas, plot_trajectory  # noqa: E402
from roughnav.plotting.simulate import draw_error_growth, draw_execution_fan, plot_error_growth, plot_execution_fans  # noqa: E402

__all__: list[str] = ["hillshade", "terrain_extent", "draw_terrain", "plot_terrain", "plot_cost_map", "draw_wavefront", "draw_path", "plot_wavefronts", "plot_path", "plot_path_uncertainty", "draw_visibility", "plot_visibility", "plot_visibility_regions", "draw_planning_areas", "draw_trajectory", "plot_planning_areas", "plot_trajectory", "plot_fig9", "plot_placement", "draw_execution_fan", "plot_execution_fans", "draw_error_growth", "plot_error_growth"]
