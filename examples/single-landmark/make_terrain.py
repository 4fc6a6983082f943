"""Write terrain.npz of the single-landmark example (run from anywhere; deterministic).

The situation of paper §3.3 and Fig. 6: one landmark, and a goal that dead
reckoning cannot reach. A 20 m x 20 m field at 0.1 m of fractal relief
(3 cm), a scatter of rocks, and one smooth hill in the north-west whose top
carries the landmark (a beacon 0.3 m above it). The start (2, 2) and the
goal (18, 18) lie on the diagonal, 22.6 m apart; the hill stands 8.5 m off
that line, beyond the sensor's 6 m range, so the path must bend towards it
to localize.

    python examples/single-landmark/make_terrain.py
"""

from __future__ import annotations

from pathlib import Path

from roughnav import Terrain
from roughnav.terrain.rasters import write_npz
from roughnav.terrain.synthetic import Hill, Rock, synthetic_terrain

RESOLUTION = 0.1
SHAPE = (200, 200)  # rows (y), columns (x)
HILL = Hill(4.0, 16.0, 2.0, 1.3, "beacon hill")
ROCKS = (Rock(9.0, 7.0, 0.5, 0.35), Rock(12.0, 13.0, 0.5, 0.35), Rock(6.0, 9.5, 0.4, 0.3), Rock(15.0, 10.0, 0.4, 0.3))


def single_landmark() -> Terrain:
    """The terrain of the example."""
    return synthetic_terrain(SHAPE, RESOLUTION, seed=613, roughness=0.03, hills=(HILL,), rocks=ROCKS).terrain


if __name__ == "__main__":
    out = Path(__file__).resolve().parent / "terrain.npz"
    write_npz(single_landmark(), out)
    print(f"wrote {out}")
