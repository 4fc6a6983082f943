"""The README's section on real elevation data: its roughnav commands run, and the files its QGIS and Nav2
lines open exist and read back with GDAL (rasterio, pyogrio) and as Nav2 reads them.

The ``qgis`` and ``ros2`` programs are not installed here; the test checks what they would be given.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from roughnav.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _section() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"^## Real elevation data, GIS and ROS\n(.*?)^## ", text, re.S | re.M)
    assert m, "README.md has no section 'Real elevation data, GIS and ROS'"
    return m.group(1)


def _commands() -> list[list[str]]:
    lines: list[list[str]] = []
    for block in re.findall(r"```sh\n(.*?)```", _section(), re.S):
        for line in block.splitlines():
            line = line.strip()
            if line and not line.startswith("#"):
                lines.append(shlex.split(line))
    return lines


def test_the_section_reads_a_real_geotiff_and_exports_to_qgis_and_nav2() -> None:
    programs = [c[0] for c in _commands()]
    assert programs.count("roughnav") >= 2
    assert "qgis" in programs and "ros2" in programs
    assert any(c[:2] == ["roughnav", "plan"] and "--nav2" in c and "--layers" in c for c in _commands())


def test_the_commands_run_and_write_what_qgis_and_nav2_open(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    rasterio = pytest.importorskip("rasterio")
    pyogrio = pytest.importorskip("pyogrio")
    yaml = pytest.importorskip("yaml")
    from PIL import Image

    monkeypatch.chdir(ROOT)
    results = tmp_path / "results"
    opened: list[Path] = []
    for cmd in _commands():
        cmd = [a.replace("results/", f"{results}/").replace("$PWD/", "") for a in cmd]
        if cmd[0] == "roughnav":
            assert main(cmd[1:]) == 0, capsys.readouterr()
        else:  # qgis FILE..., ros2 run ... yaml_filename:=FILE, ros2 topic pub ... "$(cat FILE)"
            for arg in cmd[1:]:
                for found in re.findall(r"(/\S+\.(?:tif|gpkg|yaml))", arg):
                    opened.append(Path(found))
    names = {p.name for p in opened}
    assert {"layers.tif", "plan.gpkg", "costmap.yaml", "trajectory_poses.yaml"} <= names
    out = capsys.readouterr().out
    assert "reprojected from EPSG:4326" in out and "EPSG:32616" in out
    for p in opened:
        assert p.is_file(), p
        if p.suffix == ".tif":
            with rasterio.open(p) as ds:
                assert ds.crs.to_epsg() == 32616
                assert ds.count == 4
                assert np.isfinite(ds.read(1)).any()
        elif p.suffix == ".gpkg":
            layers = {str(name) for name, _ in pyogrio.list_layers(p)}
            assert {"points", "lines"} <= layers
            assert "32616" in pyogrio.read_info(p, layer="lines")["crs"]
        elif p.name == "costmap.yaml":
            doc = yaml.safe_load(p.read_text())
            assert doc["mode"] == "raw" and doc["resolution"] > 70.0
            pgm = np.asarray(Image.open(p.parent / doc["image"]))
            assert pgm.ndim == 2 and pgm.dtype == np.uint8
            with rasterio.open(p.parent / "layers.tif") as ds:
                assert pgm.shape == (ds.height, ds.width)
                # map_server puts the image's lower-left pixel at `origin`: the lower-left corner of the map
                left, bottom = ds.bounds.left, ds.bounds.bottom
            assert doc["origin"][0] == pytest.approx(left) and doc["origin"][1] == pytest.approx(bottom)
        else:  # the pose list ros2 topic pub is given
            poses = yaml.safe_load(p.read_text())["poses"]
            assert len(poses) > 10
            q = poses[0]["pose"]["orientation"]
            assert q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1.0)
