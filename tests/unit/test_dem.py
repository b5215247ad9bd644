"""A DEM (GeoTIFF) as the heights of a grid terrain (issue 33, its input side): the axes from its
georeference in the local ENU frame, a geographic DEM reprojected to its UTM zone, and one-line
errors for what cannot be a terrain. The DEMs are written here with rasterio itself."""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.params.dem import utm_crs_of
from bunker_exudyn.params.terrain import GridTerrain, TerrainError
from bunker_exudyn.params.terrain_files import load_terrain

rasterio = pytest.importorskip("rasterio", reason="rasterio is not installed (pip install '.[test]' or '.[gis]')")
from affine import Affine  # noqa: E402  (rasterio's dependency)

E0, N0, PIXEL_M = 500000.0, 5000000.0, 0.5


def _plane(east, north):
    """The test DEM: a plane rising 10 % to the east and 5 % to the north. [m]"""
    return 100.0 + 0.1 * (east - E0) + 0.05 * (north - N0)


def _write_dem(path, crs="EPSG:32632", transform=None, heights=None, nodata=None):
    nx, ny = 21, 11
    transform = transform or Affine(PIXEL_M, 0.0, E0, 0.0, -PIXEL_M, N0 + ny * PIXEL_M)
    if heights is None:
        cols, rows = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5)
        east, north = transform @ (cols, rows)
        heights = _plane(np.asarray(east), np.asarray(north))
    with rasterio.open(path, "w", driver="GTiff", width=heights.shape[1], height=heights.shape[0], count=1,
                       dtype="float64", crs=crs, transform=transform, nodata=nodata) as dst:
        dst.write(heights, 1)
    return path


def _terrain_file(folder, extra: str = "") -> str:
    path = folder / "field.toml"
    path.write_text(f'schema_version = 1\ntype = "grid"\nheights = "dem.tif"\nsoil = "sandy_loam_paper"\n{extra}')
    return str(path)


def test_a_projected_dem_is_a_grid_terrain_in_the_local_frame(tmp_path):
    _write_dem(tmp_path / "dem.tif")
    field = load_terrain(_terrain_file(tmp_path))
    assert isinstance(field, GridTerrain)
    g = field.georeference
    assert g.crs == "EPSG:32632" and g.source_crs == "EPSG:32632"
    # the origin: the DEM's centre rounded to the metre; axes at the pixel centres, increasing
    assert (g.origin_easting_m, g.origin_northing_m) == (500005.0, 5000003.0)
    assert np.diff(field.x_m) == pytest.approx(PIXEL_M) and np.diff(field.y_m) == pytest.approx(PIXEL_M)
    assert field.x_m[0] == pytest.approx(E0 + 0.25 - 500005.0)
    # a plane is reproduced exactly by the Hermite patches, and north is +y
    assert g.origin_elevation_m == 101.0  # the median height (100.875 m) rounded: world z = 0 there
    for x, y in ((0.0, 0.0), (2.3, -1.1), (-4.0, 2.0)):
        assert field.height(x, y) + 101.0 == pytest.approx(_plane(500005.0 + x, 5000003.0 + y), abs=1e-9)
    assert field.soil_at(0.0, 0.0).name == "sandy_loam_paper"


def test_the_origin_can_be_given(tmp_path):
    _write_dem(tmp_path / "dem.tif")
    field = load_terrain(_terrain_file(tmp_path, "origin_en = [500000.0, 5000000.0]\n"))
    assert field.x_m[0] == pytest.approx(0.25) and field.y_m[0] == pytest.approx(0.25)
    assert field.height(1.0, 1.0) + field.georeference.origin_elevation_m == pytest.approx(_plane(E0 + 1.0, N0 + 1.0),
                                                                                          abs=1e-9)


def test_a_geographic_dem_is_reprojected_to_its_utm_zone(tmp_path):
    # about 40 m x 20 m near Milan (UTM 32N), 1e-5 deg pixels, a plane in the local metres
    lon0, lat0, step = 9.19, 45.46, 1e-5
    nx, ny = 50, 25
    transform = Affine(step, 0.0, lon0, 0.0, -step, lat0 + ny * step)
    cols, rows = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5)
    lon, lat = transform @ (cols, rows)
    heights = 120.0 + 1000.0 * (np.asarray(lon) - lon0)  # rises to the east
    _write_dem(tmp_path / "dem.tif", crs="EPSG:4326", transform=transform, heights=heights)
    field = load_terrain(_terrain_file(tmp_path))
    g = field.georeference
    assert utm_crs_of(lon0, lat0) == "EPSG:32632" and g.crs == "EPSG:32632" and g.source_crs == "EPSG:4326"
    assert np.isfinite(field.heights_m).all() and field.heights_m.shape[0] >= 20 and field.heights_m.shape[1] >= 40
    # the slope survives the reprojection: 1000 m per degree of longitude = 1000 / 78 km ... per metre east
    metres_per_degree_east = 111320.0 * np.cos(np.radians(lat0))
    slope = (field.height(5.0, 0.0) - field.height(-5.0, 0.0)) / 10.0
    assert slope == pytest.approx(1000.0 / metres_per_degree_east, rel=0.03)


@pytest.mark.parametrize("case, needle", [
    ("axes", "given with a GeoTIFF 'heights'"), ("nodata", "nodata cells"), ("rotated", "is rotated"),
    ("origin", "origin_en"), ("not a raster", "cannot read")])
def test_what_cannot_be_a_terrain_is_one_line(tmp_path, case, needle):
    extra = ""
    if case == "axes":
        _write_dem(tmp_path / "dem.tif")
        extra = "x_m = [0.0, 1.0]\n"
    elif case == "nodata":
        heights = np.full((11, 21), 100.0)
        heights[5, 5] = -9999.0
        _write_dem(tmp_path / "dem.tif", heights=heights, nodata=-9999.0)
    elif case == "rotated":
        _write_dem(tmp_path / "dem.tif", transform=Affine(0.5, 0.1, E0, 0.1, -0.5, N0))
    elif case == "origin":
        _write_dem(tmp_path / "dem.tif")
        extra = 'origin_en = [1.0, "north"]\n'
    else:
        (tmp_path / "dem.tif").write_text("not a GeoTIFF")
    with pytest.raises(TerrainError) as caught:
        load_terrain(_terrain_file(tmp_path, extra))
    message = str(caught.value)
    assert needle in message and "\n" not in message and "field.toml" in message
