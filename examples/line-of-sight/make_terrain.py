"""Write terrain.npz of the line-of-sight example (run from anywhere; deterministic).

A 20 m x 14 m field at 0.1 m of gentle fractal relief (2 cm) with a beacon
on a short post at (9, 7) and, within its 6 m range, relief that hides it:
a ridge 1.5 m high, 0.6 m thick and 6 m long, running north-south 2 m east
of the beacon, and three boulders 1.2 m high south-west of it. The head
(1.2 m above the ground) looks over none of them at the beacon (0.5 m), so
each casts a shadow inside the range disc: a wide one east of the ridge,
narrow ones behind the boulders. The visibility region is the range disc
minus these shadows: line of sight, not range, gives it its shape.

    python examples/line-of-sight/make_terrain.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roughnav import Terrain
from roughnav.terrain.rasters import write_npz
from roughnav.terrain.synthetic import Rock, synthetic_terrain

RESOLUTION = 0.1
SHAPE = (140, 200)  # rows (y), columns (x)
BEACON = (9.0, 7.0)
#: The ridge: centre x, half thickness, y from, y to, height [m].
RIDGE = (11.0, 0.3, 4.0, 10.0, 1.5)
BOULDERS = (Rock(6.5, 5.0, 0.6, 1.2), Rock(7.8, 3.6, 0.6, 1.2), Rock(5.4, 7.4, 0.6, 1.2))


def line_of_sight(relief: bool = True) -> Terrain:
    """The terrain of the example (``relief=False``: the same ground without the ridge and the boulders)."""
    t = synthetic_terrain(SHAPE, RESOLUTION, seed=1307, roughness=0.02, rocks=BOULDERS if relief else ()).terrain
    if not relief:
        return t
    h, w = SHAPE
    y, x = np.mgrid[0:h, 0:w] * RESOLUTION
    xc, half, y0, y1, height = RIDGE
    ridge = (np.abs(x - xc) <= half) & (y >= y0) & (y <= y1)
    return Terrain(t.elevation + np.where(ridge, height, 0.0), RESOLUTION)


if __name__ == "__main__":
    out = Path(__file__).resolve().parent / "terrain.npz"
    write_npz(line_of_sight(), out)
    print(f"wrote {out}")
