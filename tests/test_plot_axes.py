"""Map figures name their frame: easting/northing with the CRS, or x/y in a local frame, with full tick labels."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roughnav import Terrain
from roughnav.plotting import crs_label, draw_terrain


def _drawn(crs: str | None) -> tuple[str, str, str]:
    z = np.add.outer(np.arange(40.0), np.arange(50.0)) * 0.1
    t = Terrain(z, 10.0, origin=(751_000.0, 4_649_000.0), crs=crs)
    fig, ax = plt.subplots()
    draw_terrain(ax, t)
    fig.canvas.draw()
    offset = ax.yaxis.get_offset_text().get_text() + ax.xaxis.get_offset_text().get_text()
    labels = ax.get_xlabel(), ax.get_ylabel(), offset
    plt.close(fig)
    return labels


def test_a_utm_map_reads_in_eastings_and_northings_with_its_crs_and_no_offset() -> None:
    x, y, offset = _drawn("EPSG:32616")
    assert x.startswith("easting [m]") and "EPSG:32616" in x and "UTM zone 16N" in x
    assert y == "northing [m]"
    assert offset == ""  # no "+4.649e6"


def test_a_local_map_says_it_is_local() -> None:
    x, y, _ = _drawn(None)
    assert x == "x [m] (local frame)" and y == "y [m]"
    assert crs_label(Terrain(np.zeros((2, 2)), 1.0)) == "local frame"
