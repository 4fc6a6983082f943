"""Terrain: grid geometry, raster files, synthetic terrains and real-data examples."""

from roughnav.terrain import rasters as _rasters
from roughnav.terrain.grid import Terrain
from roughnav.terrain.rasters import *  # noqa: F403
from roughnav.terrain.realdata import RealTerrain, jacksboro
from roughnav.terrain.synthetic import Hill, Rock, Step, SyntheticTerrain, fractal_surface, synthetic_terrain

__all__ = [
    "Hill",
    "RealTerrain",
    "Rock",
    "Step",
    "SyntheticTerrain",
    "Terrain",
    "fractal_surface",
    "jacksboro",
    "synthetic_terrain",
    *_rasters.__all__,
]
