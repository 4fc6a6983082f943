"""One landmark visibility region, both methods, beside GDAL and xarray-spatial viewsheds; their false "visible".

A region with ``d_max`` = 150 cells (15 m at 0.1 m) on synthetic terrains
of 256², 512² and 1024² cells and on the real SRTM tile of matplotlib's
sample data (the whole Jacksboro tile as a 1:50 model at 1 m cells, 596² cells
around its centre; 150 cells = 150 m there), the landmark at the map centre. In the same
process, interleaved:

* ``gdal.ViewshedGenerate`` from the landmark with the same radius
  (``maxDistance``), observer height = the landmark's height above the
  ground, target height = the mast ``h_s`` (by reciprocity the question our
  region answers), into GDAL's in-memory driver. Skipped when the GDAL
  Python bindings do not import.
* xarray-spatial ``viewshed`` on the same grid: it has no radius parameter,
  so it computes the whole grid (the table says so).

The issue's target: ``sweep`` on 1024² within 3x of GDAL (goal 2x). The cost
map (the fitted planes that place the sensors) is computed once outside the
timing; it is an input of the region. Like GDAL's output, a region holds the
window of its range; the "full-grid distance" column adds building the
(H, W) distance layer from it.

Each row also gives the sweep / GDAL ratio on the thread's CPU clock
(``time.thread_time``; GDAL runs in the calling thread), steadier than wall
time on a loaded machine, the same for the first region of a terrain (the
sweep keeps the block maxima of its exact re-check per terrain: the first
region builds them over the whole grid, the others share them), the region's
visible cells, and how many grazing sensors the sweep re-checked with the
exact test.

The accuracy table counts, on the real and synthetic cases of
``tests/test_visibility_real.py`` (several landmarks and ranges each), the
cells of each method's region that the exact method, or an independent ray
march at res/8, finds blocked (false "visible"), and the cells exact sees
and the sweep does not (false "hidden", the safe side).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from _timing import interleaved, table
from roughnav import CostParams, Landmark, SensorParams, cost_map, jacksboro, synthetic_terrain, visibility_region

RES = 0.1
D_MAX_CELLS = 150
H_S = 1.2
LANDMARK_HEIGHT = 0.5


def _terrain(n: int | str):
    if n == "jacksboro":  # the whole SRTM tile, 1:50 in all three axes, 1 m cells, a centred square
        t = jacksboro(crop=(0, 0, 344, 403), scale=50.0, resolution=1.0, peaks=1).terrain
        h, w = t.shape
        m = min(h, w)
        return t.crop_index((h - m) // 2, (h - m) // 2 + m, (w - m) // 2, (w - m) // 2 + m)
    return synthetic_terrain((n, n), RES, seed=n, roughness=0.05, rocks=n // 8).terrain


def accuracy() -> str:
    """The false "visible" table of the cases of tests/test_visibility_real.py."""
    from test_visibility_real import CASES, region_totals

    rows = []
    for case in sorted(CASES):
        tot = region_totals(case)
        rows.append(
            {
                "terrain": case,
                "cells in range": int(tot["in_range"]),
                "sweep region": int(tot["sweep"]),
                "exact region": int(tot["exact"]),
                "sweep false visible vs exact [%]": 100 * tot["sweep_vs_exact"] / tot["sweep"],
                "sweep false visible vs ray march [%]": 100 * tot["sweep_vs_ref"] / tot["sweep"],
                "exact false visible vs ray march [%]": 100 * tot["exact_vs_ref"] / tot["exact"],
                "sweep false hidden vs exact [%]": 100 * tot["sweep_hidden"] / tot["exact"],
            }
        )
    return table(
        'False "visible" on real and synthetic terrain (tests/test_visibility_real.py cases, summed over landmarks '
        "and ranges)",
        rows,
        list(rows[0]),
    )


def recheck_count(terrain, cm, lm, sensor) -> int | None:
    """How many grazing sensors of the sweep's region the exact test re-checks (None: the kernel does not say)."""
    import numpy as np

    from roughnav.sensing.los import region_settings
    from roughnav.sensing.viewshed import region_sweep
    from roughnav.sensing.visibility import as_sensor_model, terrain_blocks

    region = visibility_region(terrain, cm, lm, sensor, "sweep")
    r0, r1, c0, c1 = region.window
    model = as_sensor_model(sensor)
    prm = region_settings(terrain, lm.position(terrain), model.h_s, model.d_min, model.d_max, model.margin)
    dist = np.full((r1 - r0, c1 - c0), np.nan)
    n = region_sweep(
        terrain.elevation, cm.normal, cm.plane_height, prm, r0, c0, dist, terrain_blocks(terrain, region.window)
    )
    return None if n is None else int(n)


def first_region(terrain, cm, lm, sensor):
    """The sweep's region as the first of its terrain: the block maxima the sweep keeps per terrain built anew."""
    from roughnav.sensing import visibility

    visibility._BLOCKS.pop(terrain, None)
    return visibility_region(terrain, cm, lm, sensor, "sweep")


def _gdal_case(terrain, xl: float, yl: float, radius: float):
    """A callable running GDAL's viewshed from (xl, yl), or None when GDAL is missing."""
    try:
        from osgeo import gdal
    except ImportError:
        return None
    gdal.UseExceptions()
    h, w = terrain.shape
    res = terrain.resolution
    src = gdal.GetDriverByName("MEM").Create("", w, h, 1, gdal.GDT_Float64)
    src.SetGeoTransform((terrain.origin[0] - res / 2, res, 0.0, terrain.origin[1] + (h - 0.5) * res, 0.0, -res))
    band = src.GetRasterBand(1)
    band.WriteArray(terrain.elevation[::-1])

    def run():
        out = gdal.ViewshedGenerate(
            band, "MEM", "", [], xl, yl, LANDMARK_HEIGHT, H_S, 255, 0, 2, 3, 0.0, gdal.GVM_Edge, radius
        )
        return out.GetRasterBand(1).ReadAsArray()

    run.keep = src  # keep the dataset alive with the band
    return run


def _xrspatial_case(terrain, xl: float, yl: float):
    try:
        import xarray as xr
        from xrspatial import viewshed
    except ImportError:
        return None
    da = xr.DataArray(terrain.elevation, dims=("y", "x"), coords={"y": terrain.y, "x": terrain.x})
    return lambda: viewshed(da, x=xl, y=yl, observer_elev=LANDMARK_HEIGHT, target_elev=H_S)


def main(quick: bool = False) -> str:
    sizes: list[int | str] = [256] if quick else [256, 512, 1024, "jacksboro"]
    repeats = 2 if quick else 5
    repeats_fast = 5 if quick else 61
    rows = []
    rows_xrs = []
    for n in sizes:
        t = _terrain(n)
        res = t.resolution
        free_head = {"tilt_min": -math.pi / 2, "tilt_max": math.pi / 2}  # GDAL has no head limits
        sensor = SensorParams(mount_height=H_S, d_min=1.0, d_max=D_MAX_CELLS * res, margin=0.3, **free_head)
        cm = cost_map(t, CostParams(r_cd=0.8 * res / RES))
        cx, cy = t.index_to_world(t.shape[0] // 2, t.shape[1] // 2)
        lm = Landmark(float(cx), float(cy), name="centre", height=LANDMARK_HEIGHT)
        cases = {
            "sweep": lambda: visibility_region(t, cm, lm, sensor, "sweep"),
            "sweep_full": lambda: visibility_region(t, cm, lm, sensor, "sweep").distance,
        }
        gd = _gdal_case(t, float(cx), float(cy), sensor.d_max)
        if gd is not None:
            cases["gdal"] = gd
        # the millisecond cases interleaved with many repeats (robust on a shared machine),
        # the slow exact method on its own
        times = interleaved(cases, repeats=repeats_fast)
        # the same on the thread's CPU clock (GDAL runs in the calling thread too): steadier on a loaded machine
        cpu = interleaved(
            {k: cases[k] for k in ("sweep", "gdal") if k in cases}
            | {"sweep_first": lambda: first_region(t, cm, lm, sensor)},
            repeats=repeats_fast,
            clock=time.thread_time,
        )
        times.update(interleaved({"exact": lambda: visibility_region(t, cm, lm, sensor, "exact")}, repeats=repeats))
        row = {
            "grid": f"{n}²" if isinstance(n, int) else f"{n} {t.shape[0]}² at {res:g} m",
            "sweep [s]": times["sweep"],
            "sweep + full-grid distance [s]": times["sweep_full"],
            "exact [s]": times["exact"],
            "visible cells": int(visibility_region(t, cm, lm, sensor, "sweep").mask.sum()),
            "re-checked": recheck_count(t, cm, lm, sensor),
        }
        if gd is not None:
            row["GDAL ViewshedGenerate [s]"] = times["gdal"]
            row["sweep / GDAL"] = times["sweep"] / times["gdal"]
            row["sweep + full grid / GDAL"] = times["sweep_full"] / times["gdal"]
            row["exact / GDAL"] = times["exact"] / times["gdal"]
            row["sweep / GDAL, CPU time"] = cpu["sweep"] / cpu["gdal"]
            row["first region of the terrain / GDAL, CPU time"] = cpu["sweep_first"] / cpu["gdal"]
        else:
            row["GDAL ViewshedGenerate [s]"] = "not installed"
        rows.append(row)
        xr_case = _xrspatial_case(t, float(cx), float(cy))
        if xr_case is not None and isinstance(n, int) and (not quick or n <= 256):
            tx = interleaved(
                {"sweep": cases["sweep"], "xrs": xr_case}, repeats=1 if n >= 1024 else max(1, repeats // 2)
            )
            rows_xrs.append(
                {
                    "grid": f"{n}²",
                    "xarray-spatial viewshed [s] (whole grid, no radius)": tx["xrs"],
                    "sweep [s]": tx["sweep"],
                    "sweep / xarray-spatial": tx["sweep"] / tx["xrs"],
                }
            )
    out = table(
        f"Visibility region (d_max = {D_MAX_CELLS} cells) vs GDAL ViewshedGenerate (same radius), "
        "median of interleaved runs",
        rows,
        [
            "grid",
            "sweep [s]",
            "sweep + full-grid distance [s]",
            "exact [s]",
            "GDAL ViewshedGenerate [s]",
            "sweep / GDAL",
            "sweep + full grid / GDAL",
            "exact / GDAL",
            "sweep / GDAL, CPU time",
            "first region of the terrain / GDAL, CPU time",
            "visible cells",
            "re-checked",
        ],
    )
    if not quick:
        out += "\n" + accuracy()
    if rows_xrs:
        out += "\n" + table(
            "Visibility region (sweep) vs xarray-spatial viewshed (which has no radius: it computes the whole grid)",
            rows_xrs,
            ["grid", "xarray-spatial viewshed [s] (whole grid, no radius)", "sweep [s]", "sweep / xarray-spatial"],
        )
    return out


if __name__ == "__main__":
    print(main("--quick" in sys.argv))
