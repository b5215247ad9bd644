"""Compaction at field scale (issue 33): the footprint library's files, traffic from GNSS logs and
coverage plans, the engine's passes, ruts, stress and precompression, and the whole assessment
from rasters written with rasterio to layers read back with rasterio."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.params.field_soils import CompressionParameters, FieldSoilError, SoilClassTable
from bunker_exudyn.physics.soil_stress import vertical_stress_Pa
from bunker_exudyn.studies.analysis.compaction.field import contact_field, result_from_patches
from bunker_exudyn.studies.analysis.field_scale.assessment import assess_field
from bunker_exudyn.studies.analysis.field_scale.engine import stamp_fields
from bunker_exudyn.studies.analysis.field_scale.footprints import (
    Footprint, FootprintError, FootprintLibrary, FootprintSpec, footprint_from_field)
from bunker_exudyn.studies.analysis.field_scale.traffic import (
    Path2, TrafficError, coverage_plan, drive_with_reduced_model, motion_samples, read_traffic)

rasterio = pytest.importorskip("rasterio", reason="rasterio is not installed (pip install '.[test]' or '.[gis]')")
import rasterio.warp  # noqa: E402
from affine import Affine  # noqa: E402  (rasterio's dependency)

SOIL = "sandy_loam_paper_plastic"
CRS = "EPSG:32632"
E0, N0 = 600000.0, 5100000.0
WEIGHT_N = 1765.8
LENGTH_M, WIDTH_M, GAUGE_M = 0.8, 0.15, 0.58
CELL_M = 0.02


def synthetic_footprint(v: float = 1.0, omega: float = 0.0, sinkage_m: float = 0.01, slope_deg: float = 0.0) -> Footprint:
    """Two uniformly loaded 0.8 x 0.15 m track rectangles carrying the robot's weight, at rest in
    the vehicle frame (three equal samples), sinkage 1 cm: the footprint's closed-form twin."""
    nx, ny = int(round(LENGTH_M / CELL_M)), int(round((GAUGE_M + WIDTH_M) / CELL_M)) + 1
    y = -0.5 * (GAUGE_M + WIDTH_M) + (np.arange(ny) + 0.5) * CELL_M
    under = (np.abs(np.abs(y) - 0.5 * GAUGE_M) < 0.5 * WIDTH_M)[:, None] & np.ones(nx, bool)[None, :]
    load = np.where(under, WEIGHT_N / under.sum(), 0.0)
    return Footprint(FootprintSpec(SOIL, v, omega, slope_deg=slope_deg), CELL_M, -0.5 * LENGTH_M, -0.5 * (GAUGE_M + WIDTH_M),
                     np.repeat(load[None], 3, axis=0), np.where(under, sinkage_m, 0.0), under.astype(float),
                     v, omega, (2.0, 3.0), "synthetic")


def straight_path(y_m: float, x0_m: float, x1_m: float, v: float = 1.0, t0_s: float = 0.0) -> Path2:
    x = np.linspace(x0_m, x1_m, int(abs(x1_m - x0_m) / 0.05) + 1)
    return Path2(t0_s + np.abs(x - x0_m) / v, x, np.full(x.size, y_m))


def write_dem(path: Path, nx: int = 120, ny: int = 60, cell: float = 0.1) -> Path:
    transform = Affine(cell, 0.0, E0 - 0.5 * nx * cell, 0.0, -cell, N0 + 0.5 * ny * cell)
    with rasterio.open(path, "w", driver="GTiff", width=nx, height=ny, count=1, dtype="float32", crs=CRS,
                       transform=transform) as dst:
        dst.write((250.0 + 0.01 * np.arange(nx)[None, :] * np.ones((ny, 1))).astype(np.float32)[None])
    return path


def library_folder(tmp_path: Path, *entries: Footprint) -> Path:
    folder = tmp_path / "library"
    folder.mkdir(exist_ok=True)
    for e in entries or (synthetic_footprint(),):
        e.save(folder / e.spec.file_name)
    return folder


# ---------------------------------------------------------------------------- footprints

def test_footprint_from_a_contact_field_keeps_the_load(tmp_path):
    """A standing rectangle of points read into the vehicle frame: the mean load sums to the
    points' force, the sinkage and the contact fraction land under it; saved and read back."""
    t = np.linspace(0.0, 1.0, 11)
    n_al, n_ac = 20, 3
    x = -0.4 + (np.arange(n_al) + 0.5)[None, :, None] * 0.04 + 0 * np.arange(n_ac)[None, None, :]
    y = 0.2 + (np.arange(n_ac) + 0.5)[None, None, :] * 0.05 + 0 * x
    xy = np.repeat(np.stack([x + 0 * y, y], axis=-1), t.size, axis=0) + np.array([3.0, 1.0])
    track = {"xy_m": xy, "pressure_Pa": np.full(xy.shape[:3], 20e3), "area_m2": np.full((n_al, n_ac), 0.04 * 0.05),
             "soil_sinkage_m": np.full(xy.shape[:3], 0.012)}
    result = result_from_patches(t, {"left": track}, path_m=np.tile([3.0, 1.0], (t.size, 1)))
    fp = footprint_from_field(contact_field(result), FootprintSpec(SOIL, 0.0, 0.0), (0.0, 1.0))
    assert fp.total_load_N == pytest.approx(20e3 * 0.8 * 0.15, rel=1e-12)
    assert fp.max_soil_sinkage_m.max() == pytest.approx(0.012)
    assert fp.contact_fraction.max() == 1.0 and fp.v_m_per_s == 0.0
    back = Footprint.load(fp.save(tmp_path / "fp.h5"))
    assert np.array_equal(back.sample_load_N, fp.sample_load_N) and back.spec == fp.spec


def test_a_foreign_or_damaged_footprint_file_is_refused(tmp_path):
    import h5py
    path = synthetic_footprint().save(tmp_path / "fp.h5")
    with h5py.File(path, "a") as f:
        f.attrs["schema"] = "something else"
    with pytest.raises(FootprintError, match="not a footprint file"):
        Footprint.load(path)
    (tmp_path / "junk.h5").write_bytes(b"not hdf5")
    with pytest.raises(FootprintError, match="junk.h5"):
        Footprint.load(tmp_path / "junk.h5")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FootprintError, match="no footprint files"):
        FootprintLibrary.load(tmp_path / "empty")


# ---------------------------------------------------------------------------- traffic

def test_gnss_csv_in_lat_lon_and_gpx_land_on_the_projected_points(tmp_path):
    """Points made in UTM, turned into WGS 84 latitude and longitude by rasterio, come back to
    within a millimetre of the local coordinates they started from, in CSV and in GPX."""
    east = E0 + np.linspace(-4.0, 4.0, 9)
    north = np.full(9, N0 + 0.5)
    lon, lat = rasterio.warp.transform(CRS, "EPSG:4326", east.tolist(), north.tolist())
    csv_path = tmp_path / "log.csv"
    csv_path.write_text("time_s,lat,lon\n" + "".join(f"{k:.1f},{a:.10f},{b:.10f}\n" for k, (a, b) in enumerate(zip(lat, lon))))
    gpx_path = tmp_path / "log.gpx"
    points = "".join(f'<trkpt lat="{a:.10f}" lon="{b:.10f}"><time>2026-06-01T10:00:{k:02d}Z</time></trkpt>'
                     for k, (a, b) in enumerate(zip(lat, lon)))
    gpx_path.write_text('<?xml version="1.0"?><gpx xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>'
                        f"{points}</trkseg></trk></gpx>")
    for path in (csv_path, gpx_path):
        [p] = read_traffic(path, CRS, (E0, N0))
        assert np.allclose(p.x_m, east - E0, atol=1e-3) and np.allclose(p.y_m, 0.5, atol=1e-3)
        assert np.allclose(p.time_s, np.arange(9.0))
    bad = tmp_path / "bad.csv"
    bad.write_text("when,lat,lon\n1,2,3\n2,3,4\n")
    with pytest.raises(TrafficError, match="bad.csv: header needs a time column"):
        read_traffic(bad, CRS, (E0, N0))


def test_motion_samples_of_a_circle():
    """A circle of radius 2 m driven at 0.5 m/s: speed 0.5 m/s and yaw rate 0.25 rad/s
    everywhere off its ends (the baseline heading is exact on a circle up to its chord)."""
    phi = np.linspace(0.0, 1.5 * np.pi, 600)
    path = Path2(phi * 2.0 / 0.5, 2.0 * np.cos(phi), 2.0 * np.sin(phi))
    m = motion_samples([path])
    core = slice(m.time_s.size // 10, -m.time_s.size // 10)
    assert np.allclose(m.v_m_per_s[core], 0.5, rtol=1e-3)
    assert np.allclose(m.omega_rad_per_s[core], 0.25, rtol=1e-3)
    assert np.abs(np.diff(m.yaw_rad)).max() <= math.radians(1.0) + 1e-9


def test_coverage_plan_passes_and_turns():
    """A 20 x 10 m rectangle at 2 m width along x: 5 passes (2 m apart, the first 1 m inside),
    each from 2 m inside to 2 m inside the ends, joined by four half-circle turns of radius 1 m."""
    [plan] = coverage_plan([[0, 0], [20, 0], [20, 10], [0, 10]], working_width_m=2.0, speed_m_per_s=1.0)
    straight = np.isclose(plan.y_m, np.round(plan.y_m - 1.0, 0) + 1.0, atol=1e-9) & np.isin(
        np.round(plan.y_m, 6), [1.0, 3.0, 5.0, 7.0, 9.0])
    assert sorted(set(np.round(plan.y_m[straight], 6))) == [1.0, 3.0, 5.0, 7.0, 9.0]
    assert plan.x_m.min() >= 2.0 - 1.0 - 1e-9 and plan.x_m.max() <= 18.0 + 1.0 + 1e-9
    # rel 2e-3: the turns are polylines with a point every 0.1 m, 4e-4 short of the arcs
    assert plan.length_m == pytest.approx(5 * 16.0 + 4 * math.pi * 1.0, rel=2e-3)
    assert plan.time_s[-1] == pytest.approx(5 * 16.0 / 1.0 + 4 * math.pi * 1.0 / 0.5, rel=2e-3)


def test_a_coverage_plan_driven_by_the_reduced_model():
    """The reduced model (identified on the paper's sandy loam) follows a 10 x 6 m plan with
    pure pursuit: it reaches the end, stays within 10 cm of the planned passes, drives at the
    pass speed throughout (the pure pursuit keeps one speed; the plan's slower turns are not
    kept) and its heading is its own, which the motion samples take."""
    [plan] = coverage_plan([[0, 0], [10, 0], [10, 6], [0, 6]], working_width_m=2.0, speed_m_per_s=0.8)
    [driven] = drive_with_reduced_model([plan], "sandy_loam_paper", 0.8)
    on_pass = (driven.x_m > 3.0) & (driven.x_m < 7.0)
    assert np.abs(driven.y_m[on_pass] - np.round((driven.y_m[on_pass] - 1.0) / 2.0) * 2.0 - 1.0).max() < 0.1
    assert driven.time_s[-1] == pytest.approx(plan.length_m / 0.8, rel=0.1) and driven.yaw_rad is not None
    m = motion_samples([driven])
    # 0.02 rad: the samples interpolate the heading on arc length, this check on time
    assert np.allclose(np.interp(m.time_s, driven.time_s, np.unwrap(driven.yaw_rad)), m.yaw_rad, atol=0.02)
    with pytest.raises(TrafficError, match="no built-in parameter set"):
        drive_with_reduced_model([plan], "no_such_soil", 0.8)


# ---------------------------------------------------------------------------- engine

def _assess(tmp_path, traffic, soils=None, **kw):
    dem = write_dem(tmp_path / "dem.tif")
    return assess_field(dem, soils or SoilClassTable.single(SOIL, 10.0), traffic,
                        FootprintLibrary.load(library_folder(tmp_path)), **kw)


def test_stress_under_the_track_is_the_superposed_closed_form(tmp_path):
    """One straight pass: the peak sigma_z under the left track's centre line is the direct
    superposition of the footprint's loads at that point (the engine's envelope of a steady
    footprint is its stress field; max-pooled over the 0.1 m field cell and sampled at the
    nearest 2 cm cell: within 2 %)."""
    a = _assess(tmp_path, [straight_path(0.0, -4.0, 4.0)], depths_m=(0.1, 0.3))
    fp = synthetic_footprint()
    yv, xv = np.nonzero(fp.load_N > 0)
    lx, ly, lf = fp.x0_m + (xv + 0.5) * CELL_M, fp.y0_m + (yv + 0.5) * CELL_M, fp.load_N[yv, xv]
    j = int(np.floor((0.5 * GAUGE_M - a.grid.y0_m) / a.grid.cell_m))
    i = int(np.floor((0.0 - a.grid.x0_m) / a.grid.cell_m))
    for d, depth in enumerate(a.depths_m):
        xs = np.linspace(-0.5, 0.5, 201)
        ys = np.full(xs.size, 0.5 * GAUGE_M)
        exact = max(float(vertical_stress_Pa(np.array([x]), np.array([y]), depth, lx, ly, lf)[0])
                    for x, y in zip(xs, ys))
        assert a.state.peak_stress_Pa[d, j, i] == pytest.approx(exact, rel=0.02)


def test_second_pass_at_the_same_load_adds_no_risk_nor_rut(tmp_path):
    """Two passes on the same line, 20 s apart: the cells under a track count 2 passes, the rut
    is the first pass's (the soil memory reloads along its unloading line), the precompression
    stress after is the first pass's stress, and only the first pass compacts (the second
    meets a precompression stress equal to its own stress). With the two-line law (m = 0) the
    density after two passes is the density after one."""
    line = [straight_path(0.0, -4.0, 4.0), straight_path(0.0, -4.0, 4.0, t0_s=30.0)]
    two_line = SoilClassTable.single(SOIL, 1.5, CompressionParameters(1.9392, 0.06037, 0.00608, 0.01916, 0.0, 2670.0))
    one = _assess(tmp_path, line[:1], two_line)
    two = _assess(tmp_path, line, two_line)
    under = one.state.passes > 0
    assert under.any() and (two.state.passes[under] == 2).all()
    assert np.array_equal(two.permanent_rut_m, one.permanent_rut_m)
    soil = load_soil(SOIL)  # z_p = z_u - k z_u^n / k_0 (Wong's unloading line, A_u = 0), k at the belt width
    k = soil.k_c_N_per_m_n1 / load_vehicle().belt.width_m + soil.k_phi_N_per_m_n2
    assert one.permanent_rut_m[under].max() == pytest.approx(0.01 - k * 0.01 ** soil.n / soil.unloading_k0_Pa_per_m,
                                                             rel=1e-12)
    for d in range(len(one.depths_m)):
        raised = one.state.compacting_passes[d] > 0
        assert raised.any()
        assert np.array_equal(two.state.compacting_passes[d], one.state.compacting_passes[d])
        assert np.array_equal(two.state.precompression_Pa[d], one.state.precompression_Pa[d])
        assert np.allclose(two.state.precompression_Pa[d][raised], one.state.peak_stress_Pa[d][raised])
        assert np.array_equal(two.bulk_density_kg_per_m3[d], one.bulk_density_kg_per_m3[d])
        assert (one.bulk_density_change(d)[raised] > 0).all() and (one.bulk_density_change(d)[~raised] == 0).all()


def test_on_demand_asks_for_the_traffic_s_rounded_motions():
    from bunker_exudyn.studies.analysis.field_scale.footprints import OnDemand
    specs = OnDemand().specs(SOIL, np.array([0.98, 1.04, 0.52, 3.0, 0.0]), np.array([0.02, -0.1, 0.6, 0.0, -5.0]))
    assert [(s.v_m_per_s, s.omega_rad_per_s) for s in specs] == [(0.0, -2.0), (0.5, 0.5), (1.0, 0.0), (1.5, 0.0)]
    assert FootprintSpec(SOIL, 1.0, -0.0).file_name == FootprintSpec(SOIL, 1.0, 0.0).file_name


def test_the_slope_along_the_path_chooses_the_entry(tmp_path):
    """The test DEM rises 0.1 m per metre east (5.7 deg). With a flat entry (1 cm sinkage) and
    one on a 5 deg uphill (2 cm), a pass east takes the uphill one, a pass west (downhill) the
    flat one; the summary says how far the chosen entries lie from the DEM's slope."""
    dem = write_dem(tmp_path / "dem.tif")
    folder = library_folder(tmp_path, synthetic_footprint(), synthetic_footprint(sinkage_m=0.02, slope_deg=5.0))
    library = FootprintLibrary.load(folder)
    soils = SoilClassTable.single(SOIL, 10.0)
    east = assess_field(dem, soils, [straight_path(0.0, -4.0, 4.0)], library)
    west = assess_field(dem, soils, [straight_path(0.0, 4.0, -4.0)], library)
    assert east.state.max_soil_sinkage_m.max() == pytest.approx(0.02)
    assert west.state.max_soil_sinkage_m.max() == pytest.approx(0.01)
    slope = math.degrees(math.atan(0.1))
    assert east.summary["traffic"]["max_slope_along_path_deg"] == pytest.approx(slope, abs=0.01)  # float32 heights near 250 m
    assert east.summary["library"]["max_slope_mismatch_deg"] == pytest.approx(slope - 5.0, abs=0.01)
    assert west.summary["library"]["max_slope_mismatch_deg"] == pytest.approx(slope, abs=0.01)  # float32 heights near 250 m
    assert any("slopes" in w for w in west.summary["warnings"]) and not any("slopes" in w for w in east.summary["warnings"])


def test_stamp_fields_refuse_mixed_cells():
    other = synthetic_footprint()
    other = Footprint(other.spec, 0.05, other.x0_m, other.y0_m, other.sample_load_N, other.max_soil_sinkage_m,
                      other.contact_fraction, 1.0, 0.0, (0.0, 1.0))
    with pytest.raises(ValueError, match="cells differ"):
        stamp_fields([synthetic_footprint(), other], (0.1,))


# ---------------------------------------------------------------------------- the whole assessment

def test_field_assessment_from_rasters_to_layers(tmp_path):
    """The issue's check: a GeoTIFF DEM, a soil class raster (class 1 inside, 0 in a 1 m border)
    and a GNSS CSV in latitude and longitude (made with rasterio's transform); the CLI runs the
    assessment; every output layer read back with rasterio has the DEM's CRS, transform and
    shape, named bands with units, and nodata outside the field."""
    dem = write_dem(tmp_path / "dem.tif")
    with rasterio.open(dem) as src:
        profile, transform, shape = src.profile, src.transform, src.shape
    codes = np.zeros(shape, dtype=np.uint8)
    codes[10:-10, 10:-10] = 1
    soil_raster = tmp_path / "soil.tif"
    with rasterio.open(soil_raster, "w", **{**profile, "dtype": "uint8", "nodata": 0}) as dst:
        dst.write(codes[None])
    table = tmp_path / "soils.toml"
    table.write_text(f'[classes.1]\nsoil = "{SOIL}"\nprecompression_kPa = 10\n')
    log = tmp_path / "log.csv"  # a GNSS log in WGS 84, ISO times at 10 Hz
    lon, lat = rasterio.warp.transform(CRS, "EPSG:4326", [E0 - 5.0 + 0.1 * k for k in range(101)], [N0] * 101)
    log.write_text("time,latitude,longitude\n" + "".join(
        f"2026-06-01T10:00:{0.1 * k:06.3f}Z,{a:.10f},{b:.10f}\n" for k, (a, b) in enumerate(zip(lat, lon))))
    out = tmp_path / "out"
    code = main(["field", "assess", "--dem", str(dem), "--soil-classes", str(table), "--soil-raster", str(soil_raster),
                 "--traffic", str(log), "--library", str(library_folder(tmp_path)), "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "field_summary.json").read_text())
    assert summary["field"]["cells"] == int((codes == 1).sum())
    assert 0 < summary["trafficked_share"] < 1 and summary["max_passes"] == 1
    expected = {"field_surface.tif": ["permanent_rut_m", "max_soil_sinkage_m", "passes"],
                "field_stress_0.1m.tif": ["peak_vertical_stress_Pa", "risk_class", "compacting_passes",
                                          "precompression_after_Pa", "bulk_density_change_kg_per_m3"]}
    for name, bands in expected.items():
        with rasterio.open(out / name) as src:
            assert src.crs == rasterio.crs.CRS.from_string(CRS)
            assert src.transform.almost_equals(transform, precision=1e-6) and src.shape == shape
            assert list(src.descriptions) == bands and all(u for u in src.units)
            values = src.read(masked=True)
            assert values.mask[:, codes == 0].all() and not values.mask[:, codes == 1].any()
    with rasterio.open(out / "field_surface.tif") as src:
        passes = src.read(3)
        # the log runs along northing N0, the tracks at +-0.29 m: a row 0.29 m north is trafficked
        row = int((transform.f - (N0 + 0.5 * GAUGE_M)) / -transform.e)
        assert (passes[row, 20:60] == 1).all()
    assert (out / "field_report.html").read_text().count("<img") == 2
    assert (out / "field_summary.csv").read_text().startswith("depth_m,risk_class,area_m2,share_of_field")


def test_bad_field_input_is_one_line(tmp_path, capsys):
    dem = write_dem(tmp_path / "dem.tif")
    base = ["field", "assess", "--dem", str(dem), "--out", str(tmp_path / "o"), "--library", str(tmp_path / "nolib")]
    assert main(base + ["--soil", SOIL, "--precompression-kPa", "10", "--coverage-width-m", "2"]) == 2
    assert "nolib: no such footprint library folder" in capsys.readouterr().err
    assert main(base + ["--soil", SOIL, "--coverage-width-m", "2"]) == 2
    assert "--precompression-kPa" in capsys.readouterr().err
    table = tmp_path / "t.toml"
    table.write_text('[classes.1]\nsoil = "linoleum"\nprecompression_kPa = 10\n')
    with pytest.raises(FieldSoilError, match="rigid floor"):
        SoilClassTable.load(table)
    table.write_text('[classes.1]\nsoil = "sandy_loam_paper"\nprecompression_kPa = 10\n[classes.1.compression]\nlambda = 0.001\n')
    with pytest.raises(FieldSoilError, match="classes.1.compression.lambda"):
        SoilClassTable.load(table)


def test_coverage_plan_assessment(tmp_path):
    """--coverage-width-m over the DEM's 12 x 6 m: passes every metre, the whole run from the CLI."""
    dem = write_dem(tmp_path / "dem.tif")
    out = tmp_path / "plan"
    assert main(["field", "assess", "--dem", str(dem), "--soil", SOIL, "--precompression-kPa", "10",
                 "--coverage-width-m", "1.5", "--library", str(library_folder(tmp_path)), "--out", str(out)]) == 0
    summary = json.loads((out / "field_summary.json").read_text())
    assert summary["traffic"]["length_m"] > 3 * 8.0 and summary["trafficked_share"] > 0.3
