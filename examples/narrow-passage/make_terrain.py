"""Write terrain.npz of the narrow-passage example (run from anywhere; deterministic).

A 24 m x 12 m field at 0.1 m with gentle fractal relief (1.5 cm), cut
across by a low wall: 0.22 m high, 0.3 m thick, along x = 12 m, with one
1.8 m wide gap centred at y = 7.8 m (from y = 6.9 to 8.7), next to the
straight line from the start (3, 6) to the goal (21, 6).

The cost map cannot see the difference: the wall is lower than its
roughness limit (0.25 m) and too thin to tilt the fitted plane past the
slope limit, so crossing it costs Γ ≈ 1.9-2.0 over a 2.6 m band; and once Γ
is dilated by the position uncertainty (Γ(P, I) with I ≈ 0.33 m at the
wall, paper §3.1.3), the 1.8 m gap is no cheaper, so the optimal path goes
straight over the wall. The chassis cannot cross it: at every heading, a
straight crossing has invalid placements (mostly the pitch joint limit,
with the wall between two axles) unless one wheel track passes through the
gap. Only the exact placement of the trajectory
planner finds the way through the gap.

    python examples/narrow-passage/make_terrain.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roughnav import Terrain, fractal_surface
from roughnav.terrain.rasters import write_npz

RESOLUTION = 0.1
SHAPE = (120, 240)  # rows (y), columns (x)
WALL_X, WALL_HALF_THICKNESS, WALL_HEIGHT = 12.0, 0.15, 0.22
GAP_Y, GAP_HALF_WIDTH = 7.8, 0.9


def narrow_passage() -> Terrain:
    """The terrain of the example."""
    h, w = SHAPE
    y, x = np.mgrid[0:h, 0:w] * RESOLUTION
    z = fractal_surface(SHAPE, RESOLUTION, amplitude=0.015, seed=11)
    wall = (np.abs(x - WALL_X) <= WALL_HALF_THICKNESS) & (np.abs(y - GAP_Y) > GAP_HALF_WIDTH)
    z = z + np.where(wall, WALL_HEIGHT, 0.0)
    return Terrain(z, RESOLUTION)


if __name__ == "__main__":
    out = Path(__file__).resolve().parent / "terrain.npz"
    write_npz(narrow_passage(), out)
    print(f"wrote {out}")
