"""An independent line-of-sight reference and real terrains at rover scale, for the visibility tests.

The reference (:func:`reference_visible`) is a plain numpy ray march: the
segment from a cell's sensor to the landmark is sampled every ``res / 8``
(horizontal) up to ``margin`` metres before the landmark, and each sample is
compared with the bilinear surface written out here by hand. It shares no
code with the package's ``line_of_sight`` or either region method.

The real terrains (no network: matplotlib's sample data):

* :func:`jacksboro_rover`: the SRTM tile of the Jacksboro fault (``roughnav.jacksboro``)
  as a 1:``scale`` geometric similarity (all three axes), resampled at
  about one model cell per source cell, so the grid keeps the tile's own
  cell-to-cell relief.
* :func:`topobathy_rover`: the topography/bathymetry grid ``topobathy.npz``
  (91 x 120 cells of 1/45 deg latitude x 1/30 deg longitude, lat 48.0-50.0 N,
  lon 126.0-122.0 W: Vancouver Island, the Strait of Georgia and the Coast
  Mountains, -1437 m to 2205 m), cells taken as square at their mean ground
  spacing (2.43 km), scaled horizontally to ``resolution`` per source cell
  and vertically to ``relief`` metres in all.

:func:`false_visible` counts, for a region, the cells it calls visible
whose line of sight the reference (or another region) finds blocked.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from roughnav import Terrain, jacksboro
from roughnav.sensing.visibility import Landmark, SensorParams, sensor_positions, visibility_region


def gradient_planes(terrain: Terrain) -> SimpleNamespace:
    """Cost-map stand-in: normals from the central-difference gradient (tilted sensors)."""
    z = terrain.elevation
    gy, gx = np.gradient(z, terrain.resolution)
    n = np.stack([-gx, -gy, np.ones_like(z)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return SimpleNamespace(normal=n, plane_height=z)


# ---------------------------------------------------------------------- the reference
def bilinear_surface(terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of the cell-centre heights at (x, y) [m]; NaN off the map or on unknown cells."""
    z = terrain.elevation
    h, w = z.shape
    r = (np.asarray(y, dtype=float) - terrain.origin[1]) / terrain.resolution
    c = (np.asarray(x, dtype=float) - terrain.origin[0]) / terrain.resolution
    inside = (r >= 0) & (r <= h - 1) & (c >= 0) & (c <= w - 1)
    r0 = np.clip(np.floor(np.where(inside, r, 0)).astype(int), 0, h - 2)
    c0 = np.clip(np.floor(np.where(inside, c, 0)).astype(int), 0, w - 2)
    fr = np.where(inside, r, 0) - r0
    fc = np.where(inside, c, 0) - c0
    top = z[r0, c0] * (1 - fc) + z[r0, c0 + 1] * fc
    bottom = z[r0 + 1, c0] * (1 - fc) + z[r0 + 1, c0 + 1] * fc
    return np.where(inside, top * (1 - fr) + bottom * fr, np.nan)


def reference_clearance(
    terrain: Terrain, sensors: np.ndarray, landmark: np.ndarray, margin: float, substeps: int = 8
) -> np.ndarray:
    """Smallest height [m] of each sensor's (N, 3) segment to ``landmark`` (3,) above the surface: a ray march.

    Samples ``t = t_end * k / n``, ``k = 0 .. n-1``, with ``t_end = 1 - margin / |SL|`` and
    ``n = ceil(horizontal length * t_end / (res / substeps))``; a sample on unknown terrain or off
    the map counts as -inf. A sensor within ``margin`` of L gets +inf, one with a NaN coordinate -inf.
    """
    step = terrain.resolution / substeps
    out = np.full(len(sensors), -np.inf)
    d = np.linalg.norm(landmark[None, :] - sensors, axis=1)
    t_end = 1.0 - margin / np.maximum(d, 1e-300)
    n = np.maximum(1, np.ceil(np.linalg.norm((landmark[None, :2] - sensors[:, :2]), axis=1) * t_end / step))
    n = np.where(np.isfinite(n), n, 1).astype(np.int64)
    for a in range(0, len(sensors), 2000):  # chunks of sensors, all their samples at once
        b = min(a + 2000, len(sensors))
        counts = n[a:b]
        owner = np.repeat(np.arange(a, b), counts)
        k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        t = t_end[owner] * k / counts[owner - a]
        p = sensors[owner] + t[:, None] * (landmark[None, :] - sensors[owner])
        gap = p[:, 2] - bilinear_surface(terrain, p[:, 0], p[:, 1])
        low = np.full(b - a, np.inf)
        np.minimum.at(low, owner - a, np.where(np.isnan(gap), -np.inf, gap))
        out[a:b] = low
    out[d <= margin] = np.inf
    out[~np.isfinite(d)] = -np.inf
    return out


def reference_visible(
    terrain: Terrain, sensors: np.ndarray, landmark: np.ndarray, margin: float, substeps: int = 8
) -> np.ndarray:
    """Whether each sensor (N, 3) [m] sees ``landmark`` (3,) [m]: every sample of the ray march above the surface."""
    return reference_clearance(terrain, sensors, landmark, margin, substeps) > 0.0


# ---------------------------------------------------------------------- real terrains at rover scale
def jacksboro_rover(scale: float = 50.0, resolution: float = 1.0, crop=(100, 100, 200, 200)) -> Terrain:
    """A crop of the Jacksboro SRTM tile, 1:``scale`` (default: 1.49 x 1.84 m source cells ~ 1.5 x 1.8 cells)."""
    return jacksboro(crop=crop, scale=scale, resolution=resolution, peaks=1).terrain


def topobathy_rover(resolution: float = 0.25, relief: float = 3.0) -> Terrain:
    """matplotlib's ``topobathy.npz`` as a rover-scale grid: one source cell per model cell of ``resolution`` m.

    Heights are shifted to start at 0 and scaled to ``relief`` metres (the horizontal scale is
    2.43 km / ``resolution``, the vertical one 3642 m / ``relief``: the default exaggerates slopes
    8 times, to a median of 14 deg, rough at the scale of one cell). Rows are south first (the
    file's order).
    """
    from matplotlib import cbook

    with np.load(cbook.get_sample_data("topobathy.npz", asfileobj=False)) as data:
        topo = np.asarray(data["topo"], dtype=np.float64)
        lat = np.asarray(data["latitude"], dtype=np.float64)
    assert lat[0] < lat[-1] and topo.shape == (91, 120)
    z = (topo - topo.min()) * (relief / float(topo.max() - topo.min()))
    return Terrain(z, resolution)


# ---------------------------------------------------------------------- measuring a method
def landmarks_on(terrain: Terrain, n: int, seed: int, height: float) -> list[Landmark]:
    """``n`` landmarks at seeded random positions at least 2 m inside the map, ``height`` m above the ground."""
    rng = np.random.default_rng(seed)
    h, w = terrain.shape
    res = terrain.resolution
    m = int(math.ceil(2.0 / res))
    return [
        Landmark(float(rng.integers(m, w - m) * res + 0.37 * res), float(rng.integers(m, h - m) * res - 0.21 * res),
                 name=f"L{k}", height=height)
        for k in range(n)
    ]  # fmt: skip


def false_visible(terrain: Terrain, landmark: Landmark, sensor: SensorParams, planes=None) -> dict[str, float]:
    """Counts for one landmark: region sizes and false "visible" of both methods, against exact and the reference.

    Returns the cells in range, the sizes of both regions, and for ``m`` in (sweep, exact):
    ``{m}_vs_exact`` (cells of m's region that exact calls hidden) and ``{m}_vs_ref`` (cells of m's
    region the reference ray march finds blocked), plus ``sweep_hidden`` (cells exact sees and
    sweep does not: the safe side).
    """
    planes = gradient_planes(terrain) if planes is None else planes
    sw = visibility_region(terrain, planes, landmark, sensor, "sweep").mask
    ex = visibility_region(terrain, planes, landmark, sensor, "exact").mask
    s = sensor_positions(terrain, planes, sensor)
    lxyz = np.array(landmark.position(terrain))
    d = np.linalg.norm(s - lxyz, axis=-1)
    in_range = (d >= sensor.d_min) & (d <= sensor.d_max)
    cand = sw | ex
    ref = np.zeros_like(cand)
    ref[cand] = reference_visible(terrain, s[cand], lxyz, sensor.margin)
    return {
        "in_range": float(np.count_nonzero(in_range)),
        "sweep": float(np.count_nonzero(sw)),
        "exact": float(np.count_nonzero(ex)),
        "sweep_vs_exact": float(np.count_nonzero(sw & ~ex)),
        "sweep_hidden": float(np.count_nonzero(ex & ~sw)),
        "sweep_vs_ref": float(np.count_nonzero(sw & ~ref)),
        "exact_vs_ref": float(np.count_nonzero(ex & ~ref)),
        "ref": float(np.count_nonzero(ref)),
    }
