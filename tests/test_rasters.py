"""Elevation file loaders and writers (roughnav.rasters, Terrain.load / save).

Tolerances: float formats (.npy, .npz, .asc, float GeoTIFF) round-trip
exactly; integer heightmaps (PNG, PGM, integer GeoTIFF) to half a grey level
(z_scale / 2); origins and resolutions to 1e-12 m.
"""

from __future__ import annotations

import re
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
import rasterio
from hypothesis import given, settings
from hypothesis import strategies as st

from roughnav import Terrain
from roughnav.terrain.rasters import (
    read_raster,
    write_asc,
    write_geotiff,
    write_npy,
    write_npz,
    write_pgm,
    write_png_heightmap,
)


def _terrain(shape=(6, 9), res=0.5, origin=(10.25, -3.5), crs=None, nan=True, seed=0) -> Terrain:
    rng = np.random.default_rng(seed)
    z = 100.0 + 10.0 * rng.normal(size=shape)
    if nan:
        z[1, 2] = np.nan
        z[-1, 0] = np.nan
    return Terrain(z, res, origin, crs)


def _same(a: Terrain, b: Terrain, *, atol: float = 0.0) -> None:
    np.testing.assert_array_equal(np.isnan(a.elevation), np.isnan(b.elevation))
    k = ~np.isnan(a.elevation)
    if atol == 0.0:
        np.testing.assert_array_equal(a.elevation[k], b.elevation[k])
    else:
        assert np.max(np.abs(a.elevation[k] - b.elevation[k])) <= atol
    assert a.resolution == pytest.approx(b.resolution, rel=0, abs=1e-12)
    # the file may store the north-west corner: x0 + (W-1)*res comes back with the rounding of that sum
    span = 1e-15 * 8 * max(a.shape) * a.resolution
    assert a.origin == pytest.approx(b.origin, rel=1e-15 * 8, abs=1e-12 + span)


def _esc(p: Path) -> str:
    return re.escape(str(p))


def _gtiff(p: Path, z: np.ndarray, transform, crs=None, **kw) -> Path:
    """A GeoTIFF written by rasterio (GDAL): one band, or one per leading index of a 3-D array."""
    bands = z[None] if z.ndim == 2 else z
    profile = {"driver": "GTiff", "width": z.shape[-1], "height": z.shape[-2], "count": len(bands), "dtype": z.dtype}
    with rasterio.open(p, "w", **profile, transform=transform, crs=crs, **kw) as dst:
        dst.write(bands)
    return p


def _tifffile():
    """tifffile (installed with scikit-image in the test extra): writes GeoTIFF tags by hand, not through GDAL."""
    return pytest.importorskip("tifffile")


# ====================================================================== round trips
def test_npz_round_trip_keeps_everything(tmp_path):
    t = _terrain(crs="EPSG:32631")
    p = tmp_path / "dem.npz"
    t.save(p)
    u = Terrain.load(p)
    _same(t, u)
    assert u.crs == "EPSG:32631"
    assert not list(tmp_path.glob(".*tmp")), "temporary file left behind"


def test_npz_minimal_needs_resolution(tmp_path):
    p = tmp_path / "z.npz"
    np.savez(p, elevation=np.ones((3, 4)))
    with pytest.raises(ValueError, match=_esc(p) + ".*resolution"):
        Terrain.load(p)
    u = Terrain.load(p, resolution=2.0)
    assert u.resolution == 2.0 and u.origin == (0.0, 0.0) and u.crs is None


def test_npy_round_trip(tmp_path):
    t = _terrain(origin=(0.0, 0.0))
    p = tmp_path / "dem.npy"
    write_npy(t, p)
    _same(t, Terrain.load(p, resolution=0.5))


@pytest.mark.parametrize("corner", [False, True])
def test_asc_round_trip(tmp_path, corner):
    t = _terrain()
    p = tmp_path / "dem.asc"
    write_asc(t, p, corner=corner)
    _same(t, Terrain.load(p))


def test_geotiff_round_trip_float(tmp_path):
    t = _terrain(crs="EPSG:32631")
    for point in (False, True):
        p = tmp_path / f"dem_{point}.tif"
        write_geotiff(t, p, pixel_is_point=point)
        u = Terrain.load(p)
        _same(t, u)
        assert u.crs == "EPSG:32631"


def test_geotiff_round_trip_int16_compressed_tiled(tmp_path):
    t = _terrain(res=0.25, origin=(500000.0, 4100000.0), crs="EPSG:32617")
    p = tmp_path / "dem.tiff"
    write_geotiff(t, p, dtype=np.int16, nodata=-32768)
    u = Terrain.load(p)
    _same(t, u, atol=0.5)
    assert u.crs == "EPSG:32617"
    with rasterio.open(p) as src:
        assert src.crs.to_epsg() == 32617 and src.nodata == -32768 and src.dtypes == ("int16",)
        assert src.compression.name == "deflate" and src.profile["tiled"]
        assert src.tags(ns="IMAGE_STRUCTURE").get("PREDICTOR") == "2"
        assert tuple(src.transform) == tuple(t.transform)


@pytest.mark.parametrize("bit_depth, z_scale", [(8, 0.5), (16, 0.01)])
def test_png_round_trip(tmp_path, bit_depth, z_scale):
    t = _terrain(origin=(0.0, 0.0), nan=False)
    p = tmp_path / "dem.png"
    write_png_heightmap(t, p, z_scale=z_scale, bit_depth=bit_depth)
    _same(t, Terrain.load(p, resolution=0.5, z_scale=z_scale), atol=0.5 * z_scale + 1e-12)


def test_png_unknown_cells_use_alpha(tmp_path):
    t = _terrain(origin=(0.0, 0.0), nan=True)
    p = tmp_path / "dem.png"
    write_png_heightmap(t, p, z_scale=0.01)
    _same(t, Terrain.load(p, resolution=0.5, z_scale=0.01), atol=0.005 + 1e-12)


@pytest.mark.parametrize("ascii", [False, True])
@pytest.mark.parametrize("bit_depth, z_scale", [(8, 0.5), (16, 0.01)])
def test_pgm_round_trip(tmp_path, bit_depth, z_scale, ascii):
    t = _terrain(origin=(0.0, 0.0), nan=False)
    p = tmp_path / "dem.pgm"
    write_pgm(t, p, z_scale=z_scale, bit_depth=bit_depth, ascii=ascii)
    _same(t, Terrain.load(p, resolution=0.5, z_scale=z_scale), atol=0.5 * z_scale + 1e-12)


@settings(max_examples=25, deadline=None)
@given(
    h=st.integers(2, 12),
    w=st.integers(2, 12),
    res=st.floats(1e-3, 1e3),
    x0=st.floats(-1e6, 1e6),
    y0=st.floats(-1e6, 1e6),
    seed=st.integers(0, 2**31),
)
def test_float_formats_round_trip_exactly(tmp_path_factory, h, w, res, x0, y0, seed):
    d = tmp_path_factory.mktemp("rt")
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(h, w)) * 1e3
    z[rng.random((h, w)) < 0.1] = np.nan
    z[0, 0] = 0.0  # at least one known cell: a grid with none is refused
    t = Terrain(z, res, (x0, y0), "EPSG:2154")
    for name, write in (("a.npz", write_npz), ("a.asc", write_asc), ("a.tif", write_geotiff)):
        write(t, d / name)
        _same(t, Terrain.load(d / name))
    # a corner-referenced grid or a PixelIsArea GeoTIFF goes through x0 -/+ res/2
    write_asc(t, d / "c.asc", corner=True)
    u = Terrain.load(d / "c.asc")
    assert u.origin == pytest.approx((x0, y0), rel=1e-12, abs=1e-9 * res)


def test_z_scale_applies_to_every_format(tmp_path):
    t = _terrain(nan=False, origin=(0.0, 0.0))
    write_npz(t, tmp_path / "a.npz")
    write_asc(t, tmp_path / "a.asc")
    write_geotiff(t, tmp_path / "a.tif")
    write_npy(t, tmp_path / "a.npy")
    for name in ("a.npz", "a.asc", "a.tif", "a.npy"):
        u = Terrain.load(tmp_path / name, resolution=0.5, z_scale=0.3048)
        np.testing.assert_allclose(u.elevation, 0.3048 * t.elevation, rtol=1e-15)


# ====================================================================== orientation and georeferencing
def test_asc_north_row_first_and_nodata(tmp_path):
    p = tmp_path / "hand.asc"
    p.write_text("NCOLS 3\nNROWS 2\nXLLCORNER 100\nYLLCORNER 200\nCELLSIZE 2\nNODATA_VALUE -9999\n1 2 3\n4 -9999 6\n")
    t = Terrain.load(p)
    # row 0 is the southern (last) file row; the corner is half a cell off the centre
    np.testing.assert_array_equal(t.elevation, [[4.0, np.nan, 6.0], [1.0, 2.0, 3.0]])
    assert t.origin == (101.0, 201.0)
    assert t.resolution == 2.0
    p.write_text(p.read_text().replace("XLLCORNER", "xllcenter").replace("YLLCORNER", "yllcenter"))
    assert Terrain.load(p).origin == (100.0, 200.0)


def test_asc_values_may_wrap_lines_and_dx_dy(tmp_path):
    p = tmp_path / "wrap.asc"
    p.write_text("ncols 2\nnrows 3\nxllcenter 0\nyllcenter 0\ndx 0.5\ndy 0.5\n1 2 3\n4\n5 6\n")
    t = Terrain.load(p)
    np.testing.assert_array_equal(t.elevation, [[5, 6], [3, 4], [1, 2]])
    assert t.resolution == 0.5


def test_geotiff_written_by_tifffile_hand_computed_origin(tmp_path):
    # 3 rows x 4 cols, 2 m pixels; raster point (1, 1) (I=1 column, J=1 row) at (1000, 5000).
    # PixelIsArea: the north-west pixel corner is raster (0, 0) -> world (998, 5002); its
    # centre (0.5, 0.5) -> (999, 5001). Our row 0 is the southern raster row 2, whose
    # west pixel centre is raster (0.5, 2.5) -> (999, 5000 - 2*1.5) = (999, 4997).
    tifffile = _tifffile()
    data = np.arange(12, dtype=np.float32).reshape(3, 4)
    p = tmp_path / "hand.tif"
    tags = [
        (33550, "d", 3, (2.0, 2.0, 0.0), True),
        (33922, "d", 6, (1.0, 1.0, 0.0, 1000.0, 5000.0, 0.0), True),
        (34735, "H", 12, (1, 1, 0, 2, 1024, 0, 1, 1, 3072, 0, 1, 32632), True),
        (42113, "s", 0, "5", True),
    ]
    tifffile.imwrite(p, data, extratags=tags)
    t = Terrain.load(p)
    assert t.origin == (999.0, 4997.0)
    assert t.resolution == 2.0
    assert t.crs == "EPSG:32632"
    expected = np.arange(12, dtype=np.float64).reshape(3, 4)[::-1].copy()
    expected[expected == 5] = np.nan
    np.testing.assert_array_equal(t.elevation, expected)
    # PixelIsPoint (GTRasterTypeGeoKey 1025 = 2): raster (c, r) is the pixel centre, so
    # the south-west centre is raster (0, 2) -> (1000 - 2, 5000 - 2*1) = (998, 4998).
    tags[2] = (34735, "H", 16, (1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 2, 3072, 0, 1, 32632), True)
    tifffile.imwrite(p, data, extratags=tags)
    assert Terrain.load(p).origin == (998.0, 4998.0)


def test_geotiff_model_transformation(tmp_path):
    tifffile = _tifffile()
    data = np.ones((2, 3), dtype=np.float32)
    m = (0.5, 0.0, 0.0, 10.0, 0.0, -0.5, 0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    p = tmp_path / "m.tif"
    tifffile.imwrite(p, data, extratags=[(34264, "d", 16, m, True)])
    t = Terrain.load(p)
    assert t.resolution == 0.5
    assert t.origin == (10.25, 20.0 - 0.5 * 1.5)


def test_written_png_reads_in_matplotlib_and_pillow(tmp_path):
    t = _terrain(origin=(0.0, 0.0), nan=False)
    lv16 = np.rint(t.elevation[::-1] / 0.01)
    p = tmp_path / "a.png"
    write_png_heightmap(t, p, z_scale=0.01, bit_depth=16)
    import matplotlib.image as mimage

    m = mimage.imread(p)  # matplotlib scales 16-bit levels to [0, 1]
    np.testing.assert_array_equal(np.rint(m.astype(np.float64) * 65535), lv16)
    PIL = pytest.importorskip("PIL.Image")
    write_png_heightmap(t, p, z_scale=0.5, bit_depth=8)
    np.testing.assert_array_equal(np.asarray(PIL.open(p)), np.rint(t.elevation[::-1] / 0.5))


def _png_bytes(levels: np.ndarray, bit_depth: int, filters: np.ndarray, colour_type: int = 0) -> bytes:
    """Reference PNG encoder: per-row filter types 0-4 (PNG spec §9), numpy only."""
    h, w = levels.shape[:2]
    raw = levels.astype(">u2" if bit_depth == 16 else np.uint8).view(np.uint8).reshape(h, -1).astype(np.int64)
    channels = levels.shape[2] if levels.ndim == 3 else 1
    bpp = channels * bit_depth // 8
    up = np.vstack([np.zeros((1, raw.shape[1]), np.int64), raw[:-1]])
    left = np.hstack([np.zeros((h, bpp), np.int64), raw[:, :-bpp]])
    upleft = np.hstack([np.zeros((h, bpp), np.int64), up[:, :-bpp]])
    pa, pb, pc = np.abs(up - upleft), np.abs(left - upleft), np.abs(left + up - 2 * upleft)
    paeth = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, up, upleft))
    pred = np.stack([np.zeros_like(raw), left, up, (left + up) // 2, paeth])
    rows = (raw - pred[filters, np.arange(h)]) % 256
    scan = np.hstack([filters[:, None], rows]).astype(np.uint8).tobytes()

    def chunk(k, b):
        return struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b))

    ihdr = struct.pack(">IIBBBBB", w, h, bit_depth, colour_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(scan)) + chunk(b"IEND", b"")


@pytest.mark.parametrize("bit_depth", [8, 16])
def test_png_decoder_handles_every_row_filter(tmp_path, bit_depth):
    rng = np.random.default_rng(3)
    h, w = 15, 11
    levels = rng.integers(0, 1 << bit_depth, size=(h, w))
    filters = np.arange(h) % 5
    p = tmp_path / "f.png"
    p.write_bytes(_png_bytes(levels, bit_depth, filters))
    np.testing.assert_array_equal(Terrain.load(p, resolution=1.0).elevation, levels[::-1])
    # grey stored as RGB (R = G = B) is accepted
    p.write_bytes(_png_bytes(np.repeat(levels[..., None], 3, axis=2), bit_depth, filters[::-1].copy(), 2))
    np.testing.assert_array_equal(Terrain.load(p, resolution=1.0).elevation, levels[::-1])


def test_pgm_with_comments(tmp_path):
    p = tmp_path / "c.pgm"
    p.write_bytes(b"P2\n# a comment\n3 2 # trailing\n1000\n0 1 2\n3 4 1000\n")
    t = Terrain.load(p, resolution=0.1, z_scale=0.001)
    np.testing.assert_allclose(t.elevation, [[0.003, 0.004, 1.0], [0.0, 0.001, 0.002]], rtol=1e-15)
    p.write_bytes(b"P5 2 2 65535\n" + np.array([1, 256, 65535, 7], ">u2").tobytes())
    np.testing.assert_array_equal(Terrain.load(p, resolution=1.0).elevation, [[65535, 7], [1, 256]])


# ====================================================================== bad files
def test_missing_file(tmp_path):
    p = tmp_path / "nope.asc"
    with pytest.raises(ValueError, match=_esc(p) + ".*no such file"):
        Terrain.load(p)


def test_unknown_extension(tmp_path):
    p = tmp_path / "dem.xyz"
    p.write_text("1 2 3\n")
    with pytest.raises(ValueError, match=_esc(p) + ".*not a raster GDAL can read.*extension '.xyz'.*\\.asc"):
        Terrain.load(p)


def test_truncated_asc(tmp_path):
    p = tmp_path / "t.asc"
    p.write_text("ncols 3\nnrows 2\nxllcorner 0\n")
    with pytest.raises(ValueError, match=_esc(p) + ".*(cellsize|truncated)"):
        Terrain.load(p)
    p.write_text("ncols 3\n")
    with pytest.raises(ValueError, match=_esc(p) + ".*lacks nrows"):
        Terrain.load(p)


@pytest.mark.parametrize("values, found", [("1 2 3\n4 5\n", 5), ("1 2 3\n4 5 6 7\n", 7)])
def test_asc_wrong_number_of_values(tmp_path, values, found):
    p = tmp_path / "n.asc"
    p.write_text("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n" + values)
    with pytest.raises(ValueError, match=_esc(p) + f".*expected nrows\\*ncols = 2\\*3 = 6 values, found {found}"):
        Terrain.load(p)


def test_asc_garbage_value(tmp_path):
    p = tmp_path / "g.asc"
    p.write_text("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 x\n")
    with pytest.raises(ValueError, match=_esc(p) + ".*not a number"):
        Terrain.load(p)


def test_corrupt_tiff(tmp_path):
    good = tmp_path / "good.tif"
    write_geotiff(_terrain(), good)
    raw = good.read_bytes()
    p = tmp_path / "bad.tif"
    p.write_bytes(b"II*\x00" + bytes(range(256)) * 4)
    with pytest.raises(ValueError, match=_esc(p) + ".*not a readable TIFF"):
        Terrain.load(p)
    p.write_bytes(raw[: len(raw) // 3])
    with pytest.raises(ValueError, match=_esc(p)):
        Terrain.load(p)
    p.write_bytes(b"this is not a tiff at all")
    with pytest.raises(ValueError, match=_esc(p) + ".*not a readable TIFF"):
        Terrain.load(p)


def test_tiff_without_georeferencing_reads_like_a_heightmap(tmp_path):
    p = tmp_path / "plain.tif"
    z = np.arange(9, dtype=np.float32).reshape(3, 3)
    _gtiff(p, z, None)
    with pytest.raises(ValueError, match=_esc(p) + ".*carries no cell size; pass resolution="):
        Terrain.load(p)
    t = Terrain.load(p, resolution=0.5)
    assert t.origin == (0.0, 0.0) and t.crs is None
    np.testing.assert_array_equal(t.elevation, z[::-1])


def test_truncated_png(tmp_path):
    good = tmp_path / "good.png"
    write_png_heightmap(_terrain(nan=False), good, z_scale=0.01)
    raw = good.read_bytes()
    p = tmp_path / "cut.png"
    idat = raw.index(b"IDAT")
    # cut inside the image data, inside the header, inside the signature (a file cut after the image data,
    # in the IEND trailer, still holds the whole image and reads)
    for n in (idat + 12, len(raw) // 2, 20, 4):
        p.write_bytes(raw[:n])
        with pytest.raises(ValueError, match=_esc(p) + ".*not a readable PNG file \\(truncated or corrupt"):
            Terrain.load(p, resolution=1.0)
    flipped = bytearray(raw)
    flipped[idat + 8] ^= 0xFF  # inside the IDAT body -> CRC mismatch
    p.write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match=_esc(p) + ".*corrupt"):
        Terrain.load(p, resolution=1.0)


def test_truncated_pgm(tmp_path):
    p = tmp_path / "cut.pgm"
    p.write_bytes(b"P5\n4 4\n255\n" + bytes(10))
    with pytest.raises(ValueError, match=_esc(p) + ".*truncated PGM.*16"):
        Terrain.load(p, resolution=1.0)
    p.write_bytes(b"P5\n4 ")
    with pytest.raises(ValueError, match=_esc(p) + ".*lacks a valid height"):
        Terrain.load(p, resolution=1.0)


def test_npz_without_elevation(tmp_path):
    p = tmp_path / "e.npz"
    np.savez(p, heights=np.ones((3, 3)), resolution=1.0)
    with pytest.raises(ValueError, match=_esc(p) + ".*no 'elevation' array.*heights"):
        Terrain.load(p)


def test_npy_object_array_refused(tmp_path):
    p = tmp_path / "o.npy"
    np.save(p, np.array([[{"a": 1}, None], [1, 2]], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match=_esc(p) + ".*pickle"):
        Terrain.load(p, resolution=1.0)


def test_corrupt_npy_and_npz(tmp_path):
    for name in ("c.npy", "c.npz"):
        p = tmp_path / name
        p.write_bytes(b"\x93NUMPY garbage" if name.endswith("npy") else b"PK\x03\x04 garbage")
        with pytest.raises(ValueError, match=_esc(p)):
            Terrain.load(p, resolution=1.0)


def test_three_d_data_refused(tmp_path):
    cube = np.zeros((3, 4, 5))
    p = tmp_path / "cube.npy"
    np.save(p, cube)
    with pytest.raises(ValueError, match=_esc(p) + ".*2-D.*\\(3, 4, 5\\)"):
        Terrain.load(p, resolution=1.0)
    p = tmp_path / "cube.npz"
    np.savez(p, elevation=cube, resolution=1.0)
    with pytest.raises(ValueError, match=_esc(p) + ".*2-D"):
        Terrain.load(p)
    p = tmp_path / "rgb.tif"
    colour = np.random.default_rng(0).integers(0, 256, size=(3, 4, 5)).astype(np.uint8)
    _gtiff(p, colour, rasterio.transform.from_origin(0, 4, 1, 1), photometric="RGB")
    with pytest.raises(ValueError, match=_esc(p) + ".*holds colour.*3 bands of shape \\(4, 5\\)"):
        Terrain.load(p)
    p = tmp_path / "rgb.png"
    colour = np.random.default_rng(0).integers(0, 256, size=(4, 5, 3))
    p.write_bytes(_png_bytes(colour, 8, np.zeros(4, np.int64), colour_type=2))
    with pytest.raises(ValueError, match=_esc(p) + ".*grey heightmap"):
        Terrain.load(p, resolution=1.0)


def test_single_band_tiff_is_accepted(tmp_path):
    tifffile = _tifffile()
    p = tmp_path / "band.tif"
    tifffile.imwrite(
        p,
        np.ones((1, 4, 5), np.float32),
        photometric="minisblack",
        extratags=[(33550, "d", 3, (1.0, 1.0, 0.0), True), (33922, "d", 6, (0, 0, 0, 0, 0, 0), True)],
    )
    assert Terrain.load(p).shape == (4, 5)


def test_non_square_cells(tmp_path):
    p = tmp_path / "ns.asc"
    p.write_text("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ndx 1\ndy 2\n1 2\n3 4\n")
    with pytest.raises(ValueError, match=_esc(p) + ".*non-square cells dx=1.0 m, dy=2.0 m"):
        Terrain.load(p)
    p = tmp_path / "ns.tif"
    _gtiff(p, np.ones((3, 3), np.float32), rasterio.transform.from_origin(0, 6, 1.0, 2.0), "EPSG:32631")
    with pytest.raises(ValueError, match=_esc(p) + ".*non-square cells: x = 1.0 m, y = 2.0 m"):
        Terrain.load(p)


def test_contradictory_resolution(tmp_path):
    t = _terrain()
    for name, write in (("a.npz", write_npz), ("a.asc", write_asc), ("a.tif", write_geotiff)):
        p = tmp_path / name
        write(t, p)
        with pytest.raises(ValueError, match=_esc(p) + ".*resolution=0.25 m contradicts the file's cell size 0.5 m"):
            Terrain.load(p, resolution=0.25)
        assert Terrain.load(p, resolution=0.5 * (1 + 1e-12)).resolution == 0.5


@pytest.mark.parametrize("name", ["a.npy", "a.png", "a.pgm"])
def test_missing_resolution(tmp_path, name):
    t = _terrain(nan=False)
    p = tmp_path / name
    {"a.npy": write_npy, "a.png": write_png_heightmap, "a.pgm": write_pgm}[name](t, p)
    with pytest.raises(ValueError, match=_esc(p) + ".*no cell size; pass resolution="):
        Terrain.load(p)


def test_bad_arguments_and_tiny_grid(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, np.ones((1, 5)))
    with pytest.raises(ValueError, match=_esc(p) + ".*at least 2x2"):
        Terrain.load(p, resolution=1.0)
    with pytest.raises(ValueError, match=_esc(p) + ".*z_scale"):
        Terrain.load(p, resolution=1.0, z_scale=0.0)
    with pytest.raises(
        ValueError, match=_esc(p) + ".*resolution must be positive|" + _esc(p) + ".*resolution must be a positive"
    ):
        Terrain.load(p, resolution=-1.0)


def test_writers_refuse_unrepresentable_heights(tmp_path):
    t = _terrain(nan=True)
    with pytest.raises(ValueError, match="unknown cells"):
        write_pgm(t, tmp_path / "a.pgm")
    with pytest.raises(ValueError, match="grey levels"):
        write_png_heightmap(Terrain(-np.ones((2, 2)), 1.0), tmp_path / "a.png")
    with pytest.raises(ValueError, match="nodata"):
        write_asc(Terrain(np.full((2, 2), -9999.0), 1.0), tmp_path / "a.asc")
    assert not list(tmp_path.iterdir())


def test_read_raster_is_terrain_load(tmp_path):
    t = _terrain()
    p = tmp_path / "a.npz"
    write_npz(t, p)
    _same(read_raster(p), Terrain.load(p))


def test_asc_data_row_may_start_with_nan(tmp_path):
    p = tmp_path / "nan.asc"
    p.write_text("ncols 2\nnrows 2\nxllcenter 0\nyllcenter 0\ncellsize 1\nnan 5\n1 2\n")
    np.testing.assert_array_equal(Terrain.load(p).elevation, [[1, 2], [np.nan, 5]])


def test_write_replaces_existing_file_atomically(tmp_path):
    p = tmp_path / "a.tif"
    p.write_bytes(b"old content")
    t = _terrain()
    write_geotiff(t, p)
    _same(t, Terrain.load(p))
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.tif"]


@settings(max_examples=30, deadline=None)
@given(
    h=st.integers(1, 9),
    w=st.integers(1, 9),
    bit_depth=st.sampled_from([8, 16]),
    alpha=st.booleans(),
    seed=st.integers(0, 2**31),
)
def test_png_decoder_matches_reference_encoder(tmp_path_factory, h, w, bit_depth, alpha, seed):
    rng = np.random.default_rng(seed)
    h, w = h + 1, w + 1
    levels = rng.integers(0, 1 << bit_depth, size=(h, w))
    filters = rng.integers(0, 5, size=h)
    if alpha:
        a = np.where(rng.random((h, w)) < 0.2, 0, (1 << bit_depth) - 1)
        blob = _png_bytes(np.stack([levels, a], axis=-1), bit_depth, filters, colour_type=4)
    else:
        blob = _png_bytes(levels, bit_depth, filters)
    p = tmp_path_factory.mktemp("png") / "r.png"
    p.write_bytes(blob)
    expected = levels.astype(np.float64)
    if alpha:
        expected[a == 0] = np.nan
    np.testing.assert_array_equal(Terrain.load(p, resolution=1.0).elevation, expected[::-1])


def test_npz_that_is_really_npy_or_holds_objects(tmp_path):
    p = tmp_path / "x.npz"
    with open(p, "wb") as f:
        np.save(f, np.ones((3, 3)))
    with pytest.raises(ValueError, match=_esc(p) + ".*expected an .npz archive"):
        Terrain.load(p, resolution=1.0)
    np.savez(p, elevation=np.array([[None, 1], [2, 3]], dtype=object), resolution=1.0)
    with pytest.raises(ValueError, match=_esc(p) + ".*pickled objects are refused"):
        Terrain.load(p)


def test_south_up_geotiff_keeps_row_order(tmp_path):
    # positive y pixel size: raster rows run towards +y; pixel (r, c) centre at (10 + c + 0.5, 20 + r + 0.5)
    p = tmp_path / "south.tif"
    data = np.arange(6, dtype=np.float32).reshape(2, 3)
    _gtiff(p, data, rasterio.Affine(1.0, 0.0, 10.0, 0.0, 1.0, 20.0))
    t = Terrain.load(p)
    assert t.origin == (10.5, 20.5)
    np.testing.assert_array_equal(t.elevation, data)


@pytest.mark.parametrize(
    "side, limit_mb, words", [(60_000, None, "more than the"), (3000, "16", "memory limit of 16 MiB")]
)
def test_png_bomb_is_refused_from_its_header(tmp_path, monkeypatch, side, limit_mb, words):
    # a 16-bit grey PNG whose header declares side x side pixels over a few bytes of image data
    def chunk(k, b):
        return struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b))

    ihdr = struct.pack(">IIBBBBB", side, side, 16, 0, 0, 0, 0)
    blob = (
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(4096))) + chunk(b"IEND", b"")
    )
    p = tmp_path / "bomb.png"
    p.write_bytes(blob)
    if limit_mb:
        monkeypatch.setenv("ROUGHNAV_MEMORY_LIMIT_MB", limit_mb)
    with pytest.raises(ValueError, match=_esc(p) + f".*declares a grid of shape \\({side}, {side}\\).*{words}"):
        Terrain.load(p, resolution=1.0)
