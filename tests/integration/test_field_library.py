"""The footprint library from the full model (issue 33): ``field library`` computes an entry from
a short step steer on the plastic sandy loam, and ``field assess --build-missing`` uses it without
computing it again (N = 40 elements: a coarse belt keeps the run short). The same on a Dask
cluster (one worker process, which compiles the kernels afresh: about a minute more) is in the
``slow`` tier."""
from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.analysis.field_scale.footprints import Footprint, FootprintSpec

distributed = pytest.importorskip("dask.distributed")
rasterio = pytest.importorskip("rasterio")
from affine import Affine  # noqa: E402

SOIL = "sandy_loam_paper_plastic"
WEIGHT_N = 180.0 * 9.81


def test_library_then_assess_with_build_missing(tmp_path):
    _library_then_assess(tmp_path, [])


@pytest.mark.slow
def test_library_on_dask_then_assess_with_build_missing(tmp_path):
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.ERROR) as cluster:
        _library_then_assess(tmp_path, ["--scheduler", cluster.scheduler_address])


def _library_then_assess(tmp_path, scheduler: list[str]) -> None:
    library = tmp_path / "library"
    code = main(["field", "library", "--soil", SOIL, "--speeds-m-per-s", "0.5", "--duration-s", "2", "--elements", "40", *scheduler,
                 "--out", str(library)])
    assert code == 0
    [path] = library.glob("*.h5")
    assert path.name == FootprintSpec(SOIL, 0.5, 0.0, elements=40).file_name
    fp = Footprint.load(path)
    # the window [1, 2] s holds the start: the mean ground reaction is the weight within 3 %
    # (pitch and heave while it accelerates), the tracks are 0.8-0.9 m long, the robot moves
    assert fp.total_load_N == pytest.approx(WEIGHT_N, rel=0.03)
    loaded_x = np.flatnonzero(fp.contact_fraction.max(axis=0) > 0)
    assert 0.7 < (loaded_x[-1] - loaded_x[0] + 1) * fp.cell_m < 1.0
    assert 0.05 < fp.v_m_per_s < 0.6 and fp.max_soil_sinkage_m.max() > 0.005
    dem = tmp_path / "dem.tif"
    with rasterio.open(dem, "w", driver="GTiff", width=80, height=40, count=1, dtype="float32", crs="EPSG:32632",
                       transform=Affine(0.1, 0, 600000.0 - 4.0, 0, -0.1, 5100000.0 + 2.0)) as dst:
        dst.write(np.full((1, 40, 80), 50.0, dtype=np.float32))
    log = tmp_path / "log.csv"
    log.write_text("time_s,easting_m,northing_m\n" + "".join(
        f"{0.2 * k:.1f},{600000.0 - 3.0 + 0.1 * k:.2f},5100000.0\n" for k in range(61)))
    out = tmp_path / "field"
    assert main(["field", "assess", "--dem", str(dem), "--soil", SOIL, "--precompression-kPa", "20",
                 "--traffic", str(log), "--library", str(library), "--build-missing", "--elements", "40", "--out", str(out)]) == 0
    assert sorted(library.glob("*.h5")) == [path]  # the log's 0.5 m/s straight at N = 40 is the entry built above
    summary = json.loads((out / "field_summary.json").read_text())
    assert summary["library"]["entries_used"] == {path.name: summary["traffic"]["samples"]}
    # the rut is z_u less the unloading line's rebound (p_u / k_0, about 0.5 % of 15 mm): 2 %
    assert summary["max_permanent_rut_m"] == pytest.approx(fp.max_soil_sinkage_m.max(), rel=0.02)
