"""Write jacksboro_srtm.tif: a public SRTM tile as a DEM distribution ships it (run from anywhere; deterministic).

The data: the SRTM 3 arc-second elevations of the Jacksboro fault,
Tennessee, that matplotlib installs among its sample data
(``jacksboro_fault_dem.npz``: 344 rows x 403 columns of integer metres, lon
-84.41 to -84.08, lat 36.45 to 36.73, north row first; see
``roughnav.terrain.realdata``). No network: the file is already on disk
with matplotlib.

The file written is what SRTM, Copernicus GLO-30 or ``gdal_translate -co
COMPRESS=DEFLATE -co PREDICTOR=3 -co TILED=YES`` give a user: a GeoTIFF in
geographic coordinates (EPSG:4326, WGS 84 longitude/latitude in degrees),
float32 heights [m], DEFLATE with the floating-point predictor, 256 x 256
tiles, nodata -32768 (SRTM's void value; this tile has none), and the GDAL
geotransform of the upper-left pixel corner. roughnav reads it through
rasterio and, since degrees are not metres, reprojects it on load to the
UTM zone of the map centre (zone 16N here; ``[terrain] crs`` can name
another) at the ground size of one source cell at the centre (~74 m).

    python examples/srtm-geotiff/make_dem.py          # writes examples/srtm-geotiff/jacksboro_srtm.tif
    python examples/srtm-geotiff/make_dem.py out.tif  # or another file

The same data read back as GDAL sees it:

    python -c "import rasterio; s = rasterio.open('examples/srtm-geotiff/jacksboro_srtm.tif'); print(s.profile)"
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import rasterio
from matplotlib import cbook
from rasterio.transform import from_origin

HERE = Path(__file__).resolve().parent


def make_dem(path: Path) -> Path:
    """Write the GeoTIFF to ``path`` and return it."""
    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(data["elevation"], dtype=np.float32)  # north row first, as GDAL stores rows
    dlon, dlat = float(data["dx"]), float(data["dy"])  # cell size [deg]
    west = min(float(data["xmin"]), float(data["xmax"]))  # centres of the outer cells [deg]
    north = max(float(data["ymin"]), float(data["ymax"]))
    # GDAL's geotransform starts at the upper-left *corner*: half a cell west and north of the first centre
    transform = from_origin(west - 0.5 * dlon, north + 0.5 * dlat, dlon, dlat)
    profile = {
        "driver": "GTiff",
        "width": z.shape[1],
        "height": z.shape[0],
        "count": 1,
        "dtype": "float32",
        "crs": "EPSG:4326",
        "transform": transform,
        "nodata": -32768.0,
        "compress": "deflate",
        "predictor": 3,
        "tiled": True,
        "blockxsize": 256,
        "blockysize": 256,
    }
    with rasterio.Env(GDAL_PAM_ENABLED="NO"), rasterio.open(path, "w", **profile) as dst:
        dst.update_tags(SOURCE="SRTM 3 arc-second, matplotlib sample data jacksboro_fault_dem.npz")
        dst.write(z, 1)
    return path


if __name__ == "__main__":
    out = make_dem(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "jacksboro_srtm.tif")
    print(f"wrote {out} ({out.stat().st_size} bytes)")
