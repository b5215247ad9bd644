"""The compaction maps as GeoTIFF layers (issue 33, its output side): read back with rasterio,
each layer has the CRS asked for, the transform that puts a known world point on its known
cell, named bands with units, and nodata where the tracks never pressed."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.analysis import compaction as cp
from bunker_exudyn.studies.analysis.compaction.geotiff import NODATA, GeoError, Placement, write_layers

rasterio = pytest.importorskip("rasterio", reason="rasterio is not installed (pip install '.[test]' or '.[gis]')")

Q_PA = 20e3


def _track(x0_m: float, y0_m: float, samples: int = 1, n_along: int = 20, n_across: int = 3, length_m: float = 0.8,
           width_m: float = 0.15) -> dict:
    """A standing track over ``samples`` samples: a rectangle [x0, x0 + L] x [y0, y0 + B] pressed at Q_PA."""
    dx, dy = length_m / n_along, width_m / n_across
    x = x0_m + (np.arange(n_along) + 0.5)[None, :, None] * dx + 0.0 * np.arange(n_across)[None, None, :]
    x = np.repeat(x, samples, axis=0)
    y = np.broadcast_to(y0_m + (np.arange(n_across) + 0.5)[None, None, :] * dy, x.shape)
    return {"xy_m": np.stack([x, y], axis=-1), "pressure_Pa": np.full(x.shape, Q_PA),
            "area_m2": np.full((n_along, n_across), dx * dy), "soil_sinkage_m": np.full(x.shape, 0.01)}


@pytest.fixture(scope="module")
def assessment():
    result = cp.result_from_patches((0.0,), {"left": _track(1.0, 0.2), "right": _track(1.0, -0.35)})
    return cp.assess_compaction(result, depths_m=(0.1, 0.3), precompression_Pa=10e3)


@pytest.mark.parametrize("azimuth_deg", [0.0, 30.0])
def test_layers_read_back_with_their_crs_transform_bands_and_nodata(assessment, tmp_path, azimuth_deg):
    placement = Placement("EPSG:32632", 500000.0, 5000000.0, azimuth_deg)
    files = write_layers(assessment, tmp_path, placement)
    assert sorted(f.name for f in files) == ["footprint.tif", "stress_0.1m.tif", "stress_0.3m.tif"]
    with rasterio.open(tmp_path / "footprint.tif") as src:
        assert src.crs.to_epsg() == 32632 and src.nodata == NODATA and src.count == 4
        assert src.descriptions == ("peak_contact_pressure_Pa", "mean_contact_pressure_Pa", "contact_time_s",
                                    "max_soil_sinkage_m")
        assert src.units == ("Pa", "Pa", "s", "m")
        peak = src.read(1)
        # a world point inside the left track, (1.4, 0.275) m, is where the placement puts it
        c, s = math.cos(math.radians(azimuth_deg)), math.sin(math.radians(azimuth_deg))
        east, north = 500000.0 + c * 1.4 - s * 0.275, 5000000.0 + s * 1.4 + c * 0.275
        row, col = src.index(east, north)
        assert peak[row, col] == pytest.approx(Q_PA, rel=1e-6)
        # between the tracks (world y = 0) the ground was never pressed: nodata
        row, col = src.index(500000.0 + c * 1.4, 5000000.0 + s * 1.4)
        assert peak[row, col] == NODATA
        assert src.res[0] == pytest.approx(assessment.footprint.grid.cell_m, rel=1e-9)
    with rasterio.open(tmp_path / "stress_0.1m.tif") as src:
        assert src.descriptions == ("max_vertical_stress_Pa", "risk_class")
        stress, risk = src.read(1), src.read(2)
        loaded = stress != NODATA
        assert loaded.any() and stress[loaded].max() <= Q_PA * 1.01  # never above the surface pressure
        assert set(np.unique(risk[risk != NODATA])) <= {0.0, 1.0, 2.0}


def test_a_geographic_or_unknown_crs_is_refused_in_one_line(assessment, tmp_path):
    with pytest.raises(GeoError, match="geographic CRS"):
        write_layers(assessment, tmp_path, Placement("EPSG:4326", 0.0, 0.0))
    with pytest.raises(GeoError, match="not a coordinate reference system"):
        Placement("EPSG:99999999", 0.0, 0.0).checked_crs()
    assert not list(tmp_path.iterdir())  # nothing written


def test_cli_writes_the_layers_and_refuses_a_placement_without_crs(tmp_path, capsys):
    result = cp.result_from_patches((0.0, 0.1, 0.2), {"left": _track(0.0, 0.2, 3), "right": _track(0.0, -0.35, 3)})
    path = result.to_hdf5(tmp_path / "run" / "result.h5")
    out = tmp_path / "maps"
    assert main(["compaction", str(path), "--out", str(out), "--crs", "EPSG:25832", "--origin-en", "600000",
                 "5300000", "--depths-m", "0.2"]) == 0
    with rasterio.open(out / "stress_0.2m.tif") as src:
        assert src.crs.to_epsg() == 25832
        assert src.bounds.left > 599990 and src.bounds.top < 5300010
    capsys.readouterr()
    assert main(["compaction", str(path), "--out", str(out), "--origin-en", "1", "2"]) == 2
    assert "give --crs too" in capsys.readouterr().err
    assert main(["compaction", str(path), "--out", str(out), "--crs", "EPSG:4326"]) == 2
    err = capsys.readouterr().err.strip()
    assert "geographic CRS" in err and "\n" not in err
