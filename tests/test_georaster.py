"""Real elevation data in: GeoTIFFs as GDAL writes them, CRSs, reprojection, row order, xarray.

Every file here is written with rasterio in tmp_path (no network): the
compressions and predictors of DEM distributions, scale/offset, nodata,
a Mars equirectangular CRS, an EPSG:4326 (SRTM-like) grid reprojected to
metres and compared with GDAL's own warper, and the mistakes a user makes
(conflicting resolution_m, unknown CRS, band out of range) through the
command line.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.crs import CRS
from rasterio.enums import Resampling
from rasterio.transform import from_origin
from rasterio.vrt import WarpedVRT
from rasterio.warp import calculate_default_transform

from roughnav import Terrain
from roughnav.cli import main
from roughnav.io.problem import Problem, ProblemError
from roughnav.terrain.georef import lonlat_to_xy, pixel_to_world
from roughnav.terrain.rasters import RasterError, read_raster, read_raster_info, write_geotiff, write_npy

MARS_EQC = "+proj=eqc +lat_ts=0 +lon_0=0 +x_0=0 +y_0=0 +R=3396190 +units=m +no_defs"


def _heights(shape=(40, 50), seed=0, base=300.0) -> np.ndarray:
    """A smooth relief [m], north row first, float64."""
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w]
    rng = np.random.default_rng(seed)
    return base + 20.0 * np.sin(xx / 7.0) * np.cos(yy / 9.0) + rng.normal(0.0, 0.5, size=shape)


def _write(path: Path, z: np.ndarray, crs, transform, **kw) -> Path:
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=z.shape[1],
        height=z.shape[0],
        count=1 if z.ndim == 2 else z.shape[0],
        dtype=z.dtype,
        crs=crs,
        transform=transform,
        **kw,
    ) as dst:
        dst.write(z, 1) if z.ndim == 2 else dst.write(z)
    return path


# ====================================================================== GeoTIFFs as distributions ship them
@pytest.mark.parametrize(
    "options",
    [
        {"compress": "lzw", "predictor": 3},
        {"compress": "deflate", "predictor": 3, "tiled": True, "blockxsize": 16, "blockysize": 16},
        {"compress": "zstd", "predictor": 2},
    ],
    ids=["lzw-pred3", "deflate-pred3-tiled", "zstd"],
)
def test_compressed_float_geotiffs_load_with_heights_resolution_origin_crs(tmp_path, options):
    z = _heights().astype(np.float32)
    p = _write(tmp_path / "dem.tif", z, "EPSG:32617", from_origin(600_000.0, 4_050_000.0, 2.0, 2.0), **options)
    t = Terrain.load(p)
    np.testing.assert_array_equal(t.elevation, z[::-1].astype(np.float64))
    assert t.resolution == 2.0
    # centre of the south-west cell: x = left + res/2, y = top - (H - 1/2) res
    assert t.origin == (600_001.0, 4_050_000.0 - 39.5 * 2.0)
    assert t.crs == "EPSG:32617"
    assert t.transform == from_origin(600_000.0, 4_050_000.0, 2.0, 2.0)


def test_deflate_nodata_becomes_unknown(tmp_path):
    z = _heights().astype(np.float32)
    z[3, 4] = z[10, 20] = -9999.0
    p = _write(
        tmp_path / "nd.tif", z, "EPSG:32631", from_origin(0.0, 100.0, 1.0, 1.0), compress="deflate", nodata=-9999
    )
    t = Terrain.load(p)
    unknown = np.argwhere(np.isnan(t.elevation[::-1]))
    assert unknown.tolist() == [[3, 4], [10, 20]]
    assert t.known.sum() == z.size - 2


def test_int16_scale_offset(tmp_path):
    z = _heights(base=250.0)
    raw = np.rint((z - 300.0) / 0.01).astype(np.int16)
    p = _write(tmp_path / "i16.tif", raw, "EPSG:32617", from_origin(500_000.0, 4_000_000.0, 30.0, 30.0), nodata=-32768)
    with rasterio.open(p, "r+") as dst:
        dst.scales = (0.01,)
        dst.offsets = (300.0,)
    t = Terrain.load(p)
    np.testing.assert_allclose(t.elevation, (raw.astype(np.float64) * 0.01 + 300.0)[::-1], rtol=0, atol=1e-9)
    assert np.max(np.abs(t.elevation - z[::-1])) <= 0.005 + 1e-9
    # z_scale applies after scale/offset (e.g. feet to metres)
    u = Terrain.load(p, z_scale=0.3048)
    np.testing.assert_allclose(u.elevation, 0.3048 * t.elevation, rtol=1e-15)


@pytest.mark.parametrize("crs", [MARS_EQC, "IAU_2015:49910"], ids=["proj-string", "iau-code"])
def test_mars_equirectangular_keeps_its_crs(tmp_path, crs):
    z = _heights().astype(np.float32)
    tr = from_origin(8_130_000.0, -250_000.0, 1.0, 1.0)
    p = _write(tmp_path / "dtm.tif", z, crs, tr, compress="deflate", predictor=3)
    t = Terrain.load(p)
    assert t.crs is not None
    assert t.crs == ("IAU_2015:49910" if crs.startswith("IAU") else t.crs)
    back = CRS.from_user_input(t.crs)
    assert back.is_projected and back.to_dict()["R"] == 3396190
    assert back == CRS.from_user_input(crs)
    assert t.resolution == 1.0 and t.origin == (8_130_000.5, -250_000.0 - 39.5)
    # a GeoTIFF written back carries the same CRS (outputs build CRS.from_user_input(t.crs))
    write_geotiff(t, tmp_path / "back.tif")
    with rasterio.open(tmp_path / "back.tif") as src:
        assert src.crs == CRS.from_user_input(crs)
        assert src.transform == tr


def _srtm_like(tmp_path: Path) -> tuple[Path, np.ndarray, object]:
    """A 3 arc-second EPSG:4326 grid near Jacksboro, Tennessee (lon -84.2, lat 36.6), DEFLATE + predictor 3."""
    z = _heights((60, 70)).astype(np.float32)
    z[5, 5] = np.nan
    tr = from_origin(-84.20, 36.62, 1.0 / 1200.0, 1.0 / 1200.0)
    return _write(tmp_path / "srtm.tif", z, "EPSG:4326", tr, compress="deflate", predictor=3, nodata=np.nan), z, tr


def test_geographic_grid_is_reprojected_to_utm_within_one_cell_of_gdal_warp(tmp_path):
    p, z, tr = _srtm_like(tmp_path)
    t, info = read_raster_info(p)
    # UTM zone 16N holds lon -84.2 (zone 16: -90..-84); cells of ~74 m (the east-west side at 36.6 N), not 1e-3 "m"
    assert t.crs == "EPSG:32616"
    assert info.source_crs == "EPSG:4326" and "UTM zone 16N" in (info.reprojected or "")
    assert 70.0 < t.resolution < 80.0
    # GDAL's own warper (a WarpedVRT: gdalwarp's engine) on the same file, onto the same cell size
    with rasterio.open(p) as src:
        dst_tr, w, h = calculate_default_transform(
            src.crs, "EPSG:32616", src.width, src.height, *src.bounds, resolution=t.resolution
        )
        with WarpedVRT(src, crs="EPSG:32616", transform=dst_tr, width=w, height=h, resampling=Resampling.bilinear) as v:
            ref = v.read(1, masked=True).astype(np.float64).filled(np.nan)
    assert abs(t.transform.c - dst_tr.c) <= t.resolution and abs(t.transform.f - dst_tr.f) <= t.resolution
    assert abs(t.shape[0] - h) <= 1 and abs(t.shape[1] - w) <= 1
    ours = t.elevation[::-1][: min(h, t.shape[0]), : min(w, t.shape[1])]
    ref = ref[: ours.shape[0], : ours.shape[1]]
    both = np.isfinite(ours) & np.isfinite(ref)
    assert both.sum() > 0.5 * ours.size
    assert np.max(np.abs(ours[both] - ref[both])) < 0.05  # metres, on a relief of +-20 m
    # and a point given in lon/lat lands where the source says: height of the source cell at its centre
    lon, lat = pixel_to_world(tr, 30.5, 20.5)  # centre of source pixel (row 20, col 30)
    x, y = lonlat_to_xy(t.crs, lon, lat)
    assert abs(float(t.height(x[0], y[0])) - float(z[20, 30])) < 2.0


def test_geographic_grid_to_a_named_crs_and_resolution(tmp_path):
    p, _, _ = _srtm_like(tmp_path)
    t, info = read_raster_info(p, crs="EPSG:32617", resolution=100.0)
    assert t.crs == "EPSG:32617" and t.resolution == 100.0
    assert "named by crs" in (info.reprojected or "")
    with pytest.raises(RasterError, match="crs = 'EPSG:4326' is not a projected CRS in metres"):
        read_raster(p, crs="EPSG:4326")


def test_planetary_geographic_grid_gets_an_azimuthal_equidistant_projection(tmp_path):
    z = _heights().astype(np.float32)
    p = _write(tmp_path / "mars_geo.tif", z, "IAU_2015:49900", from_origin(137.30, -4.50, 1e-4, 1e-4))
    t, info = read_raster_info(p)
    crs = CRS.from_user_input(t.crs)
    assert crs.to_dict()["proj"] == "aeqd" and crs.to_dict()["R"] == 3396190
    # 1e-4 degree on a sphere of radius 3396.19 km: 5.93 m
    assert t.resolution == pytest.approx(math.radians(1e-4) * 3_396_190.0 * math.cos(math.radians(4.502)), rel=1e-3)
    assert "azimuthal equidistant" in (info.reprojected or "")
    # the map centre is the projection's origin
    cx, cy = 0.5 * (t.extent[0] + t.extent[1]), 0.5 * (t.extent[2] + t.extent[3])
    assert abs(cx) < t.resolution and abs(cy) < t.resolution


def test_projected_feet_are_refused_or_reprojected(tmp_path):
    z = _heights().astype(np.float32)
    p = _write(tmp_path / "ft.tif", z, "EPSG:2227", from_origin(6_000_000.0, 2_000_000.0, 10.0, 10.0))
    with pytest.raises(RasterError, match="EPSG:2227 is in US survey foot, not metres") as info:
        Terrain.load(p)
    assert info.value.option == "crs"
    t = Terrain.load(p, crs="EPSG:32610")
    assert t.crs == "EPSG:32610" and t.resolution == pytest.approx(10.0 * 0.3048006, rel=1e-3)


def test_rotated_grid_and_band_out_of_range_and_unknown_crs(tmp_path):
    z = _heights().astype(np.float32)
    rot = rasterio.Affine(1.0, 0.2, 0.0, 0.1, -1.0, 0.0)
    p = _write(tmp_path / "rot.tif", z, "EPSG:32631", rot)
    with pytest.raises(RasterError, match="rotated or sheared grid"):
        Terrain.load(p)
    q = _write(tmp_path / "two.tif", np.stack([z, z + 1.0]), "EPSG:32631", from_origin(100, 100, 1, 1))
    np.testing.assert_array_equal(Terrain.load(q, band=2).elevation, Terrain.load(q).elevation + 1.0)
    with pytest.raises(RasterError, match=r"two.tif: band 3 does not exist; the file has 2 band\(s\)"):
        Terrain.load(q, band=3)
    with pytest.raises(RasterError, match="unknown CRS 'EPSG:999999'"):
        Terrain.load(q, crs="EPSG:999999")


def _sparse(path: Path, side: int) -> Path:
    """A sparse tiled GeoTIFF declaring side x side float32 cells, with no tile written (a few hundred bytes)."""
    profile = {"driver": "GTiff", "width": side, "height": side, "count": 1, "dtype": "float32", "tiled": True}
    with rasterio.open(path, "w", **profile, crs="EPSG:32617", transform=from_origin(100, 100, 1, 1), sparse_ok=True):
        pass
    return path


def test_header_larger_than_the_limits_is_refused_before_reading(tmp_path, monkeypatch):
    p = _sparse(tmp_path / "huge.tif", 20_000)
    assert p.stat().st_size < 2_000_000
    with pytest.raises(RasterError, match=r"declares a grid of shape \(20000, 20000\), more than the"):
        Terrain.load(p)
    monkeypatch.setenv("ROUGHNAV_MEMORY_LIMIT_MB", "16")
    with pytest.raises(RasterError, match="more than the memory limit of 16 MiB"):
        Terrain.load(_sparse(tmp_path / "big.tif", 2000))


# ====================================================================== row order and round trips
def test_rasterio_array_round_trips_through_terrain_xarray_and_geotiff(tmp_path):
    pytest.importorskip("rioxarray")
    z = _heights().astype(np.float64)
    tr = from_origin(712_000.0, 4_051_000.0, 5.0, 5.0)
    p = _write(tmp_path / "src.tif", z, "EPSG:32616", tr, compress="deflate", predictor=3)
    with rasterio.open(p) as src:
        original, transform, crs = src.read(1), src.transform, src.crs
    t = Terrain.load(p)
    assert t.transform == transform
    # Terrain.from_array on what rasterio read is the same terrain
    u = Terrain.from_array(original, transform, crs)
    np.testing.assert_array_equal(u.elevation, t.elevation)
    assert (u.origin, u.resolution, u.crs) == (t.origin, t.resolution, t.crs)
    # to_xarray: north row first, y descending, rio transform and CRS
    da = t.to_xarray()
    assert da.dims == ("y", "x") and bool(np.all(np.diff(da["y"].values) < 0))
    np.testing.assert_array_equal(da.values, original)
    assert da.rio.transform() == transform and da.rio.crs == crs
    np.testing.assert_array_equal(Terrain.from_xarray(da).elevation, t.elevation)
    # GeoTIFF written back: rasterio reads the original array, transform and CRS
    write_geotiff(t, tmp_path / "back.tif")
    with rasterio.open(tmp_path / "back.tif") as src:
        np.testing.assert_array_equal(src.read(1), original)
        assert src.transform == transform and src.crs == crs
        assert src.compression.name == "deflate" and src.tags(ns="IMAGE_STRUCTURE").get("PREDICTOR") == "3"
    assert (tmp_path / "back.tif").stat().st_mode & 0o777 == 0o666 & ~_umask()


def _umask() -> int:
    import os

    m = os.umask(0o022)
    os.umask(m)
    return m


def test_to_xarray_without_rioxarray_writes_a_cf_grid_mapping(monkeypatch):
    import sys

    t = Terrain(_heights((5, 6)), 2.0, (101.0, 203.0), "EPSG:32631")
    monkeypatch.setitem(sys.modules, "rioxarray", None)  # import rioxarray -> ImportError
    da = t.to_xarray()
    ref = da.coords["spatial_ref"].attrs
    assert CRS.from_wkt(ref["crs_wkt"]).to_epsg() == 32631
    assert [float(v) for v in ref["GeoTransform"].split()] == list(t.transform.to_gdal())
    u = Terrain.from_xarray(da)  # from the coordinates and the CF grid mapping
    np.testing.assert_array_equal(u.elevation, t.elevation)
    assert u.origin == pytest.approx(t.origin, abs=1e-9) and u.resolution == pytest.approx(2.0) and u.crs == t.crs


def test_npy_row_order(tmp_path):
    z = _heights((4, 5))  # north row first, as rasterio's read(1)
    p = tmp_path / "north.npy"
    np.save(p, z)
    south = Terrain.load(p, resolution=1.0)
    north = Terrain.load(p, resolution=1.0, row_order="north")
    np.testing.assert_array_equal(south.elevation, z)
    np.testing.assert_array_equal(north.elevation, z[::-1])
    # write_npy writes row 0 = south: the default reads it back as written
    write_npy(north, tmp_path / "w.npy")
    np.testing.assert_array_equal(Terrain.load(tmp_path / "w.npy", resolution=1.0).elevation, north.elevation)
    with pytest.raises(RasterError, match="row_order applies to .npy arrays only"):
        Terrain.load(_write(tmp_path / "a.tif", z, None, from_origin(0, 4, 1, 1)), row_order="north")


# ====================================================================== problem files and the command line
_PROBLEM = """
[terrain]
source = "{source}"
{terrain}

[[landmarks]]
name = "mast"
{landmark}
height_m = 2.0

[sensor]
d_max_m = 400.0

[cost]
r_cd_m = 200.0    # a disc of several cells of an SRTM-like grid (the default 0.3 m is below one cell)

[start]
{start}

[goal]
{goal}
"""


def _problem(d: Path, source: str, terrain: str = "", landmark: str = "", start: str = "", goal: str = "") -> Path:
    f = d / "problem.toml"
    f.write_text(_PROBLEM.format(source=source, terrain=terrain, landmark=landmark, start=start, goal=goal))
    return f


def test_positions_in_lon_lat_and_in_metres_agree(tmp_path):
    p, _, _ = _srtm_like(tmp_path)
    lon_s, lat_s, lon_g, lat_g = -84.19, 36.60, -84.16, 36.58
    f = _problem(
        tmp_path,
        p.name,
        landmark="lon_deg = -84.175\nlat_deg = 36.59",
        start=f"lon_deg = {lon_s}\nlat_deg = {lat_s}",
        goal=f"lon_deg = {lon_g}\nlat_deg = {lat_g}\ntheta_deg = 90.0",
    )
    a = Problem.load(f)
    assert a.terrain.crs == "EPSG:32616" and a.terrain_spec.reprojected
    x, y = lonlat_to_xy("EPSG:32616", [lon_s, lon_g, -84.175], [lat_s, lat_g, 36.59])
    (xs, xg, xl), (ys, yg, yl) = x.tolist(), y.tolist()
    assert a.q_start[:2] == pytest.approx((xs, ys), abs=1e-6)
    assert a.q_goal == pytest.approx((xg, yg, math.pi / 2), abs=1e-6)
    # the same problem in map coordinates
    f = _problem(
        tmp_path,
        p.name,
        landmark=f"x_m = {xl!r}\ny_m = {yl!r}",
        start=f"x_m = {xs!r}\ny_m = {ys!r}",
        goal=f"x_m = {xg!r}\ny_m = {yg!r}\ntheta_deg = 90.0",
    )
    b = Problem.load(f)
    assert b.q_start == a.q_start and b.q_goal == a.q_goal
    assert (b.landmarks[0].x, b.landmarks[0].y) == pytest.approx((a.landmarks[0].x, a.landmarks[0].y), abs=1e-9)
    # lon/lat need a CRS; not both forms at once
    with pytest.raises(ProblemError, match=r"\[start\] lon_deg = .*not both"):
        Problem.load(
            _problem(tmp_path, p.name, landmark=f"x_m = {xl!r}\ny_m = {yl!r}", start="x_m = 1.0\nlon_deg = 1.0")
        )


def test_lon_lat_need_a_crs(tmp_path):
    np.save(tmp_path / "dem.npy", np.zeros((20, 20)))
    f = _problem(
        tmp_path,
        "dem.npy",
        "resolution_m = 1.0",
        "x_m = 5.0\ny_m = 5.0",
        "lon_deg = 1.0\nlat_deg = 2.0",
        "x_m = 15.0\ny_m = 15.0",
    )
    with pytest.raises(ProblemError, match=r"\[start\] lon_deg = 1.0: the terrain has no CRS"):
        Problem.load(f)


def _one_line_exit_2(capfd, args: list[str], words: tuple[str, ...]) -> None:
    # capfd, not capsys: GDAL and PROJ write their own messages to file descriptor 2, below Python
    assert main(args) == 2
    err = capfd.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, err


@pytest.mark.parametrize("command", ["check", "plan"])
@pytest.mark.parametrize(
    "terrain, words",
    [
        ("resolution_m = 1.0", ("[terrain] resolution_m = 1.0", "contradicts the file's cell size 5.0 m")),
        ('crs = "EPSG:999999"', ('[terrain] crs = "EPSG:999999"', "unknown CRS")),
        ('crs = "+proj=longlat +datum=WGS84"', ("[terrain] crs", "not a projected CRS in metres")),
        ("band = 2", ("[terrain] band = 2", "band 2 does not exist; the file has 1 band(s)")),
        ("origin_m = [0.0, 0.0]", ("[terrain] origin_m", "georeferenced (EPSG:32616)", "misregister")),
    ],
    ids=["conflicting resolution", "unknown crs", "geographic target crs", "band out of range", "origin moved"],
)
def test_cli_refuses_bad_terrain_options_with_exit_2_and_one_line(tmp_path, capfd, command, terrain, words):
    z = _heights().astype(np.float32)
    _write(tmp_path / "dem.tif", z, "EPSG:32616", from_origin(700_000.0, 4_000_000.0, 5.0, 5.0), compress="lzw")
    f = _problem(
        tmp_path,
        "dem.tif",
        terrain,
        "x_m = 700100.0\ny_m = 3999900.0",
        "x_m = 700020.0\ny_m = 3999820.0",
        "x_m = 700200.0\ny_m = 3999850.0",
    )
    args = [command, str(f)] + (["--out", str(tmp_path / "out"), "--no-figures"] if command == "plan" else [])
    _one_line_exit_2(capfd, args, words)
    assert not (tmp_path / "out").exists()


def test_cli_refuses_a_file_in_an_unsupported_crs(tmp_path, capfd):
    # a projected Mars grid asked to become UTM on Earth: PROJ has no operation between two bodies
    z = _heights().astype(np.float32)
    _write(tmp_path / "dtm.tif", z, MARS_EQC, from_origin(0.0, 50.0, 1.0, 1.0))
    f = _problem(
        tmp_path,
        "dtm.tif",
        'crs = "EPSG:32617"',
        "x_m = 5.0\ny_m = -5.0",
        "x_m = 2.0\ny_m = -2.0",
        "x_m = 30.0\ny_m = -30.0",
    )
    _one_line_exit_2(capfd, ["check", str(f)], ("[terrain] crs", "cannot reproject"))


def test_ascii_grid_takes_its_crs_from_a_prj_sidecar(tmp_path):
    from roughnav.terrain.rasters import write_asc

    t = Terrain(_heights((6, 7)), 30.0, (500_015.0, 4_000_015.0))
    write_asc(t, tmp_path / "dem.asc")
    assert Terrain.load(tmp_path / "dem.asc").crs is None
    (tmp_path / "dem.prj").write_text(CRS.from_epsg(32617).to_wkt(version="WKT1_ESRI"))
    u = Terrain.load(tmp_path / "dem.asc")
    assert u.crs == "EPSG:32617"
    np.testing.assert_array_equal(u.elevation, t.elevation)
    (tmp_path / "dem.prj").write_text("not a crs")
    with pytest.raises(RasterError, match="dem.asc: the file's CRS: unknown CRS 'not a crs'"):
        Terrain.load(tmp_path / "dem.asc")
