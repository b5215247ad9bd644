"""A run on a DEM terrain (issue 33): the vehicle settles on the GeoTIFF's surface, the result
records where its frame lies, and ``compaction --crs terrain`` writes the maps in the DEM's CRS
at the right place."""
from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from bunker_exudyn.cli import main

rasterio = pytest.importorskip("rasterio", reason="rasterio is not installed (pip install '.[test]' or '.[gis]')")
from affine import Affine  # noqa: E402

E0, N0 = 640000.0, 5100000.0


def test_a_run_on_a_dem_and_its_maps_in_the_dems_crs(tmp_path, capsys):
    nx, ny = 41, 41  # 10 m x 10 m at 0.25 m, a 5 % slope to the north, centred on (E0, N0)
    transform = Affine(0.25, 0.0, E0 - 5.125, 0.0, -0.25, N0 + 5.125)
    rows = np.arange(ny)[:, None] + 0.5 + 0.0 * np.arange(nx)[None, :]
    north = N0 + 5.125 - 0.25 * rows
    with rasterio.open(tmp_path / "dem.tif", "w", driver="GTiff", width=nx, height=ny, count=1, dtype="float64",
                       crs="EPSG:32632", transform=transform) as dst:
        dst.write(200.0 + 0.05 * (north - N0), 1)
    (tmp_path / "field.toml").write_text('schema_version = 1\ntype = "grid"\nheights = "dem.tif"\n'
                                         'soil = "sandy_loam_paper"\n')
    out = tmp_path / "run"
    assert main(["run", "rest", "--terrain", str(tmp_path / "field.toml"), "--duration", "0.05", "--settle-s", "0.2",
                 "--out", str(out), "--quiet"]) == 0
    with h5py.File(out / "result.h5") as f:
        georeference = json.loads(f.attrs["terrain_georeference"])
        z = f["chassis/position_m"][-1, 2]
    assert georeference == {"crs": "EPSG:32632", "origin_easting_m": E0, "origin_northing_m": N0,
                            "origin_elevation_m": 200.0, "source_crs": "EPSG:32632"}
    assert 0.0 < z < 0.6  # on the DEM's surface: 200 m at the origin is world z = 0
    capsys.readouterr()
    maps = tmp_path / "maps"
    assert main(["compaction", str(out / "result.h5"), "--out", str(maps), "--crs", "terrain",
                 "--depths-m", "0.2"]) == 0
    with rasterio.open(maps / "footprint.tif") as src:
        assert src.crs.to_epsg() == 32632
        left, bottom, right, top = src.bounds
        # the tracks stand around the origin: the footprint lies within a metre of (E0, N0)
        assert E0 - 1.0 < left < right < E0 + 1.0 and N0 - 1.0 < bottom < top < N0 + 1.0
    assert main(["compaction", str(out / "result.h5"), "--out", str(maps), "--crs", "terrain", "--origin-en",
                 "1", "2"]) == 2
