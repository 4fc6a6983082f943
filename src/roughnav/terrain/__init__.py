"""Terrain: grid geometry, raster files, synthetic terrains and real-data examples."""

from roughnav.terrain.grid import Terrain
from roughnav.terrain.rasters import (
    read_raster,
    write_asc,
    write_geotiff,
    write_npy,
    write_npz,
    write_pgm,
    write_png_heightmap,
)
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
    "read_raster",
    "synthetic_terrain",
    "write_asc",
    "write_geotiff",
    "write_npy",
    "write_npz",
    "write_pgm",
    "write_png_heightmap",
]
