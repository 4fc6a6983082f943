"""examples/srtm-geotiff: a public SRTM tile as a compressed EPSG:4326 GeoTIFF, planned in UTM metres."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import rasterio

from roughnav.cli.app import main
from roughnav.io.problem import Problem
from roughnav.terrain.georef import lonlat_to_xy

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "srtm-geotiff"


def _make_dem():
    sys.path.insert(0, str(EXAMPLE))
    try:
        import make_dem
    finally:
        sys.path.pop(0)
    return make_dem


def test_committed_geotiff_is_what_the_script_writes_and_ships_like_a_dem(tmp_path: Path) -> None:
    out = _make_dem().make_dem(tmp_path / "dem.tif")
    committed = EXAMPLE / "jacksboro_srtm.tif"
    assert out.read_bytes() == committed.read_bytes()
    assert committed.stat().st_size < 1_000_000
    with rasterio.open(committed) as src:
        assert src.crs.to_epsg() == 4326 and src.dtypes == ("float32",)
        assert src.compression.name == "deflate" and src.profile["tiled"]
        assert src.tags(ns="IMAGE_STRUCTURE").get("PREDICTOR") == "3"
        assert (src.height, src.width) == (344, 403)


def test_problem_is_reprojected_to_utm_16n_with_lon_lat_endpoints(tmp_path: Path) -> None:
    p = Problem.load(EXAMPLE / "problem.toml")
    t = p.terrain
    assert t.crs == "EPSG:32616"
    assert "EPSG:4326" in (p.terrain_spec.reprojected or "") and "UTM zone 16N" in (p.terrain_spec.reprojected or "")
    assert 74.0 < t.resolution < 75.5  # the ground size of 3 arc-seconds of longitude at 36.6 N
    x, y = lonlat_to_xy("EPSG:32616", [-84.19, -84.12], [36.56, 36.61])
    assert p.q_start[:2] == pytest.approx((x[0], y[0]), abs=1e-6)
    assert p.q_goal[:2] == pytest.approx((x[1], y[1]), abs=1e-6)
    # plan.json states the grid's CRS; the trajectory runs in UTM metres on the map
    assert main(["--quiet", "plan", str(EXAMPLE / "problem.toml"), "--out", str(tmp_path), "--no-figures"]) == 0
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["problem"]["terrain"]["source"] == "jacksboro_srtm.tif"
    xmin, xmax, ymin, ymax = t.extent
    assert all(xmin <= v <= xmax for v in doc["trajectory"]["x_m"])
    assert all(ymin <= v <= ymax for v in doc["trajectory"]["y_m"])
