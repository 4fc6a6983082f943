"""roughnav: uncertainty-aware motion planning for an articulated rover on rough terrain.

The two-step planner of "Robust motion planning for rough terrain
navigation" (path planning with landmark-aware uncertainty propagation, then
trajectory planning of a three-axle articulated chassis along the path),
with an exact search mode, a physics cross-check and an execution simulator.
"""

from .terrain import Terrain
from .synthetic import Hill, Rock, Step, SyntheticTerrain, fractal_surface, synthetic_terrain

__version__ = "0.1.0"

__all__ = [
    "Terrain",
    "Hill",
    "Rock",
    "Step",
    "SyntheticTerrain",
    "fractal_surface",
    "synthetic_terrain",
]
