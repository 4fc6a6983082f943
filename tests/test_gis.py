"""GIS outputs read back with GDAL: layers.tif, visibility.tif, plan.geojson (RFC 7946), plan.gpkg; file modes."""

from __future__ import annotations

import dataclasses
import json
import os
import struct
import time
from pathlib import Path

import numpy as np
import pyogrio
import pyogrio.raw
import pytest
import rasterio
from rasterio.crs import CRS
from rasterio.warp import transform as warp_transform

from _outputs_fixture import rough_terrain, small_plan
from roughnav.cost.costmap import cost_map
from roughnav.io import gis
from roughnav.io import outputs as rio
from roughnav.io.atomic import ByName, write_files
from roughnav.io.problem import Problem
from roughnav.terrain.grid import Terrain

UTM = "EPSG:32631"
#: Mars (2015) equirectangular, the CRS of the usual HiRISE/CTX DTM products.
MARS = "IAU_2015:49910"


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory):
    return small_plan(tmp_path_factory.mktemp("gis"))


def with_crs(problem: Problem, crs: str | None, origin: tuple[float, float] | None = None) -> Problem:
    t = problem.terrain
    return dataclasses.replace(problem, terrain=Terrain(t.elevation, t.resolution, origin or t.origin, crs))


# ---------------------------------------------------------------------- layers.tif, visibility.tif


@pytest.mark.parametrize("crs", [UTM, None])
def test_layers_read_back_with_rasterio(tmp_path: Path, crs: str | None) -> None:
    t = rough_terrain(crs)
    cm = cost_map(t)
    assert np.isinf(cm.cost).any() and np.isfinite(cm.cost).any() and (~t.known).any()
    path = tmp_path / "layers.tif"
    gis.write_layers(path, t, cm)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["layers.tif"]  # no .aux.xml sidecar
    with rasterio.open(path) as src:
        assert src.count == 4 and src.dtypes == ("float32",) * 4
        assert src.descriptions == ("elevation_m", "slope_rad", "roughness_m", "gamma")
        assert src.units == ("m", "rad", "m", None)  # Γ has no unit
        structure = src.tags(ns="IMAGE_STRUCTURE")
        assert structure["COMPRESSION"] == "DEFLATE" and structure["PREDICTOR"] == "3"
        assert src.block_shapes[0] == (256, 256)  # tiled
        assert np.isnan(src.nodata)
        assert (src.crs == CRS.from_user_input(crs)) if crs else src.crs is None
        assert src.transform == t.transform
        bands = src.read()
        # rasterio's row 0 is the north row: the terrain's last row
        expected = [t.elevation, cm.slope, cm.roughness, np.where(np.isinf(cm.cost), np.nan, cm.cost)]
        for got, want in zip(bands, expected):
            np.testing.assert_array_equal(got, want[::-1].astype(np.float32))
        # one cell by its world position: GDAL's own pixel-to-world matches the terrain's
        i, j = 7, 31  # terrain row 7 (from the south), column 31
        x, y = t.index_to_world(i, j)
        r, c = src.index(x, y)
        assert (r, c) == (t.shape[0] - 1 - i, j)
        assert src.xy(r, c) == pytest.approx((x, y))
        assert bands[0][r, c] == np.float32(t.elevation[i, j])
        # forbidden cells are the file's nodata, read back as masked
        gamma = src.read(4, masked=True)
        np.testing.assert_array_equal(gamma.mask, ~np.isfinite(cm.cost)[::-1])


def test_visibility_raster_one_uint8_band_per_landmark(planned, tmp_path: Path) -> None:
    problem, plan = planned
    p = with_crs(problem, UTM)
    gis.write_visibility(tmp_path / "visibility.tif", p.terrain, plan.regions)
    with rasterio.open(tmp_path / "visibility.tif") as src:
        assert src.count == len(plan.regions) and src.dtypes == ("uint8",) * src.count
        assert src.descriptions == tuple(r.landmark.name for r in plan.regions)
        assert src.crs == CRS.from_user_input(UTM) and src.transform == p.terrain.transform
        for k, reg in enumerate(plan.regions):
            np.testing.assert_array_equal(src.read(k + 1), reg.mask[::-1].astype(np.uint8))
    with pytest.raises(ValueError, match="at least one"):
        gis.write_visibility(tmp_path / "none.tif", p.terrain, [])


def test_an_unknown_crs_is_an_input_error(tmp_path: Path) -> None:
    t = rough_terrain("EPSG:999999")
    with pytest.raises(ValueError, match="EPSG:999999"):
        gis.write_layers(tmp_path / "layers.tif", t, cost_map(t))


# ---------------------------------------------------------------------- plan.geojson


def _coords_of(doc: dict, kind: str) -> list:
    return [f["geometry"]["coordinates"] for f in doc["features"] if f["properties"]["kind"] == kind]


def test_geojson_in_wgs84_when_the_crs_is_known(planned) -> None:
    problem, plan = planned
    local = rio.plan_geojson(problem, plan)
    p = with_crs(problem, UTM)
    doc = json.loads(rio.dumps_json(rio.plan_geojson(p, plan)))
    assert "crs" not in doc  # RFC 7946 removed it
    assert doc["roughnav_frame"]["coordinates"] == "wgs84" and doc["roughnav_frame"]["crs"] == UTM
    # the same features and properties as in the local file
    local_props = [f["properties"] for f in json.loads(rio.dumps_json(local))["features"]]
    assert [f["properties"] for f in doc["features"]] == local_props
    assert [f["geometry"]["type"] for f in doc["features"]] == [f["geometry"]["type"] for f in local["features"]]
    (start,) = _coords_of(doc, "start")
    lon, lat = warp_transform(UTM, "EPSG:4326", [problem.q_start[0]], [problem.q_start[1]])
    assert start == pytest.approx([lon[0], lat[0]], abs=1e-9)
    assert -180 <= start[0] <= 180 and -90 <= start[1] <= 90
    (lm,) = _coords_of(doc, "landmark")
    assert lm[2] == pytest.approx(problem.landmarks[0].position(problem.terrain)[2])  # z kept [m]
    (traj,) = _coords_of(doc, "trajectory")
    lon, lat = warp_transform(UTM, "EPSG:4326", plan.trajectory.x.tolist(), plan.trajectory.y.tolist())
    np.testing.assert_allclose(np.array(traj), np.column_stack([lon, lat]), atol=1e-9)


def test_geojson_on_another_planet_keeps_native_coordinates(planned) -> None:
    problem, plan = planned
    doc = rio.plan_geojson(with_crs(problem, MARS), plan)
    assert "crs" not in doc
    frame = doc["roughnav_frame"]
    assert frame["coordinates"] == "native" and frame["crs"] == MARS and frame["units"] == "metre"
    (start,) = _coords_of(doc, "start")
    assert start == [problem.q_start[0], problem.q_start[1]]


def test_gdal_reads_the_geojson_at_its_place(planned, tmp_path: Path) -> None:
    problem, plan = planned
    p = with_crs(problem, UTM)
    rio.write_outputs(tmp_path, p, plan)
    info = pyogrio.read_info(tmp_path / "plan.geojson")
    assert info["crs"] == "EPSG:4326" and info["features"] == len(rio.plan_features(p, plan))
    lon, lat = warp_transform(UTM, "EPSG:4326", [problem.q_start[0]], [problem.q_start[1]])
    xmin, ymin, xmax, ymax = info["total_bounds"]
    assert xmin <= lon[0] <= xmax and ymin <= lat[0] <= ymax


# ---------------------------------------------------------------------- plan.gpkg


def _xyz(wkb: bytes) -> tuple[float, ...]:
    order, kind = struct.unpack("<BI", wkb[:5])
    assert order == 1
    n = 3 if kind in (1001, 0x80000001) else 2
    return struct.unpack(f"<{n}d", wkb[5 : 5 + 8 * n])


@pytest.mark.parametrize("crs", [UTM, MARS, None])
def test_geopackage_layers_read_back_with_pyogrio(planned, tmp_path: Path, crs: str | None) -> None:
    problem, plan = planned
    p = with_crs(problem, crs)
    rio.write_outputs(tmp_path, p, plan)
    path = tmp_path / "plan.gpkg"
    layers = pyogrio.list_layers(path).tolist()
    assert layers == [["points", "Point Z"], ["lines", "LineString"], ["polygons", "MultiPolygon"]]
    counts = {"points": 2 + len(p.landmarks), "lines": 2 + len(plan.path.portions), "polygons": len(plan.regions)}
    for name, n in counts.items():
        info = pyogrio.read_info(path, layer=name)
        assert info["features"] == n, name
        if crs is None:
            assert info["crs"] is None
        else:
            assert CRS.from_user_input(info["crs"]) == CRS.from_user_input(crs)
    meta, _, geoms, fields = pyogrio.raw.read(path, layer="points")
    cols = dict(zip(meta["fields"], fields))
    assert list(cols["kind"]) == ["start", "goal", "landmark"]
    assert _xyz(geoms[0]) == pytest.approx(
        (problem.q_start[0], problem.q_start[1], float(problem.terrain.height(*problem.q_start[:2])))
    )
    assert _xyz(geoms[2]) == pytest.approx(problem.landmarks[0].position(problem.terrain))
    assert cols["theta_rad"][1] == pytest.approx(problem.q_goal[2]) and cols["name"][2] == "mast"
    meta, _, geoms, fields = pyogrio.raw.read(path, layer="lines")
    cols = dict(zip(meta["fields"], fields))
    assert list(cols["kind"]) == ["path"] + ["portion"] * len(plan.path.portions) + ["trajectory"]
    assert cols["length_m"][0] == pytest.approx(plan.path.length)
    assert cols["cost_m"][-1] == pytest.approx(plan.trajectory.cost)
    n = struct.unpack("<I", geoms[-1][5:9])[0]
    xy = np.frombuffer(geoms[-1][9:], dtype="<f8").reshape(n, 2)
    np.testing.assert_array_equal(xy, np.column_stack([plan.trajectory.x, plan.trajectory.y]))
    meta, _, geoms, fields = pyogrio.raw.read(path, layer="polygons")
    cols = dict(zip(meta["fields"], fields))
    assert list(cols["landmark"]) == [r.landmark.name for r in plan.regions]
    assert list(cols["cells"]) == [int(r.mask.sum()) for r in plan.regions]


def test_geopackage_bytes_are_deterministic(planned, tmp_path: Path) -> None:
    problem, plan = planned
    p = with_crs(problem, UTM)
    feats = rio.plan_features(p, plan)
    gis.write_geopackage(tmp_path / "a.gpkg", p.terrain, feats)
    time.sleep(0.01)  # GeoPackages record a change time in milliseconds
    gis.write_geopackage(tmp_path / "b.gpkg", p.terrain, feats)
    assert (tmp_path / "a.gpkg").read_bytes() == (tmp_path / "b.gpkg").read_bytes()
    assert pyogrio.get_gdal_config_option("OGR_CURRENT_DATE") is None  # the setting is put back


def test_wkb_matches_gdal() -> None:
    ring = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]
    geoms = [
        {"type": "Point", "coordinates": [1.5, -2.0, 3.0]},
        {"type": "LineString", "coordinates": [[0.0, 1.0], [2.0, 3.0]]},
        {"type": "MultiPolygon", "coordinates": [[ring], [ring, ring]]},
    ]
    # GDAL parses our WKB back to the same geometries (read through a GeoJSON file it writes)
    for g in geoms:
        import tempfile

        with tempfile.TemporaryDirectory() as d:
            f = os.path.join(d, "g.geojson")
            geom = np.array([gis.wkb(g)], dtype=object)
            pyogrio.raw.write(f, geom, [], [], driver="GeoJSON", geometry_type=g["type"], crs="EPSG:4326")
            back = json.loads(Path(f).read_text())["features"][0]["geometry"]
        assert back == g
    with pytest.raises(ValueError, match="Polygon"):
        gis.wkb({"type": "Polygon", "coordinates": [ring]})


# ---------------------------------------------------------------------- all-or-nothing, file modes


def test_a_failing_library_writer_leaves_the_directory_unchanged(tmp_path: Path) -> None:
    (tmp_path / "plan.json").write_text("previous\n")

    def fails(path: Path) -> None:
        path.write_bytes(b"half a file")
        raise RuntimeError("GDAL failed")

    with pytest.raises(RuntimeError, match="GDAL failed"):
        write_files([(tmp_path / "a.txt", "a\n"), (tmp_path / "b.tif", ByName(fails)), (tmp_path / "plan.json", "x")])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]
    assert (tmp_path / "plan.json").read_text() == "previous\n"


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o027, 0o640)])
def test_every_output_has_the_mode_of_a_new_file(planned, tmp_path: Path, umask: int, mode: int, monkeypatch) -> None:
    problem, plan = planned
    p = with_crs(problem, UTM)
    # one real figure (matplotlib writes it) beside every document, raster and GeoPackage
    monkeypatch.setattr(rio, "FORMATS", [f for f in rio.FORMATS if f.kind == "document" or f.name == "terrain.png"])
    old = os.umask(umask)
    try:
        names = rio.write_outputs(tmp_path, p, plan, options=rio.OutputOptions(frozenset(rio.EXTRAS)))
        names += rio.write_figures(tmp_path, rio.PlanOutputs.of_plan(p, plan))
    finally:
        os.umask(old)
    assert {"layers.tif", "visibility.tif", "plan.gpkg", "costmap.pgm", "terrain.png"} <= set(names)
    assert sorted(q.name for q in tmp_path.iterdir()) == sorted(names)  # no temporary or sidecar file left
    for name in names:
        assert os.stat(tmp_path / name).st_mode & 0o777 == mode, name
