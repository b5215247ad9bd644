"""Compaction at field scale (issue 33): the engine against the full model, and a hectare's cost.

``python bench/field_scale.py check [--runs DIR]`` (about 12 min on one core when it runs the
full model; seconds with ``--runs`` holding the runs of an earlier call): the full model on the
plastic sandy loam (``sandy_loam_paper_plastic``, N = 80, authors profile) builds a footprint
library (steady step steers at 1 m/s straight, 0.5 m/s straight and 0.5 m/s at +-0.5 rad/s,
4 s each) and drives three check runs: a 10 m strip at 1 m/s and a headland U-turn (0.5 m/s,
+-0.5 rad/s, radius 1 m) to the left and to the right. The engine then stamps the library
along each check run's own chassis path (as a GNSS log would give it) on a flat DEM of 5 cm
cells, and both are compared per field cell: the permanent rut (the full model's
``terrain/permanent_sinkage_m``), the largest sigma_z at 0.1 and 0.3 m (the full model's
compaction maps, max-pooled into the field cells) and the trafficked cells (the full model's
``terrain/passes``), on the strip after its 3 m of acceleration.

``python bench/field_scale.py hectare --library DIR``: a 100 x 100 m field (DEM of 0.1 m
cells, 1e6 cells), a coverage plan of 20 passes of 100 m at 1 m/s 5 m apart with headland
turns at 0.5 m/s (about 2300 s of driving), one soil; prints the wall time of the assessment and
of writing its layers and report, on one core (``taskset -c 0``); ``--drive reduced`` lets the
reduced model drive the plan first (pure pursuit at 1 m/s).

``python bench/field_scale.py example --library DIR``: the workflow of docs/compaction.md from
files (DEM, soil class raster and table, a GNSS log in latitude and longitude) to the maps.

Numbers of record: docs/compaction.md (field scale).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bunker_exudyn.studies.analysis.field_scale.check import CHECK_ORIGIN_EN, CHECK_SOIL as SOIL

E0, N0 = CHECK_ORIGIN_EN


def check(runs: Path, cell_m: float) -> None:
    from bunker_exudyn.studies.analysis.field_scale.check import CHECK_RUNS, check_library, check_run
    runs.mkdir(parents=True, exist_ok=True)
    library = check_library(runs)
    print(f"{'run':12s} {'quantity':32s} {'engine':>10s} {'full model':>10s} {'diff':>8s}")
    for name in CHECK_RUNS:
        c = check_run(runs, name, library, cell_m)
        rows = [("permanent rut max [mm]", 1e3 * c.rut_m[0], 1e3 * c.rut_m[1])]
        for depth, peak, median in zip(c.depths_m, c.peak_stress_Pa, c.median_stress_Pa):
            rows.append((f"peak sigma_z at {depth:g} m [kPa]", peak[0] / 1e3, peak[1] / 1e3))
            rows.append(("  median on the loaded half [kPa]", median[0] / 1e3, median[1] / 1e3))
        for label, e, f in rows:
            print(f"{name:12s} {label:32s} {e:10.2f} {f:10.2f} {100 * (e / f - 1):+7.1f}%")
        print(f"{name:12s} trafficked cells {c.trafficked_cells[0]} (engine) / {c.trafficked_cells[1]} (full model); "
              f"farther than one cell from the other's: {c.cells_farther_than_one[0]} / {c.cells_farther_than_one[1]}; "
              f"engine {c.engine_wall_s:.1f} s")


def hectare(library: Path, out: Path, drive: str) -> None:
    from bunker_exudyn.params.field_soils import SoilClassTable
    from bunker_exudyn.studies.analysis.field_scale.assessment import assess_field, field_extent, write_field_outputs
    from bunker_exudyn.studies.analysis.field_scale.footprints import FootprintLibrary
    from bunker_exudyn.studies.analysis.field_scale.check import flat_dem
    from bunker_exudyn.studies.analysis.field_scale.traffic import coverage_plan, drive_with_reduced_model
    out.mkdir(parents=True, exist_ok=True)
    dem = flat_dem(out / "dem_1ha.tif", -50.0, 50.0, -50.0, 50.0, 0.1)
    lib = FootprintLibrary.load(library)
    plan = coverage_plan(field_extent(dem, (E0, N0)), working_width_m=5.0, speed_m_per_s=1.0, headland_m=0.0)
    print(f"plan: {plan[0].length_m:.0f} m in {plan[0].time_s[-1]:.0f} s")
    started = time.perf_counter()
    if drive == "reduced":
        plan = drive_with_reduced_model(plan, "sandy_loam_paper", 1.0)
        print(f"driven by the reduced model: {plan[0].length_m:.0f} m in {plan[0].time_s[-1]:.0f} s, "
              f"{time.perf_counter() - started:.1f} s of wall time")
    a = assess_field(dem, SoilClassTable.single(SOIL, 30.0), plan, lib, origin_en=(E0, N0))
    assessed = time.perf_counter() - started
    write_field_outputs(a, out)
    total = time.perf_counter() - started
    print(f"1 ha, {a.motion.time_s.size} samples, {a.grid.nx * a.grid.ny} cells: assessment {assessed:.1f} s, with layers "
          f"and report {total:.1f} s (CPU affinity {sorted(os.sched_getaffinity(0))})")
    print(f"trafficked share {a.summary['trafficked_share']:.4f}, high risk at 0.1 m "
          f"{a.summary['depths'][0]['risk_share']['high']:.4f}")


def example(library: Path, out: Path) -> None:
    """The workflow of docs/compaction.md from files: a 40 x 30 m DEM (a 2 % slope), a soil class
    raster (the west half at 20 kPa precompression, the east half at 40 kPa), a soil class table,
    a GNSS log in latitude and longitude (four passes 3 m apart and their headland turns at
    1 m/s, logged at 5 Hz), then ``bunker-exudyn field assess``."""
    import rasterio
    import rasterio.warp
    from affine import Affine
    from bunker_exudyn.cli import main as cli
    from bunker_exudyn.studies.analysis.field_scale.traffic import coverage_plan
    out.mkdir(parents=True, exist_ok=True)
    nx, ny, cell = 400, 300, 0.1
    profile = {"driver": "GTiff", "width": nx, "height": ny, "count": 1, "crs": "EPSG:32632",
               "transform": Affine(cell, 0, E0 - 20.0, 0, -cell, N0 + 15.0)}
    with rasterio.open(out / "dem.tif", "w", dtype="float32", **profile) as dst:
        dst.write((100.0 + 0.02 * cell * np.arange(nx)[None, :] * np.ones((ny, 1))).astype(np.float32)[None])
    codes = np.where(np.arange(nx)[None, :] < nx // 2, 1, 2) * np.ones((ny, 1))
    codes[:10], codes[-10:], codes[:, :10], codes[:, -10:] = 0, 0, 0, 0
    with rasterio.open(out / "soil_classes.tif", "w", dtype="uint8", nodata=0, **profile) as dst:
        dst.write(codes.astype(np.uint8)[None])
    (out / "soils.toml").write_text(f'[classes.1]\nsoil = "{SOIL}"\nprecompression_kPa = 20\n\n'
                                    f'[classes.2]\nsoil = "{SOIL}"\nprecompression_kPa = 40\n')
    [plan] = coverage_plan([[-18, -6], [18, -6], [18, 6], [-18, 6]], working_width_m=3.0, speed_m_per_s=1.0,
                           headland_m=1.0, turn_speed_m_per_s=1.0)
    keep = np.searchsorted(plan.time_s, np.arange(0.0, plan.time_s[-1], 0.2))
    lon, lat = rasterio.warp.transform("EPSG:32632", "EPSG:4326", (E0 + plan.x_m[keep]).tolist(),
                                       (N0 + plan.y_m[keep]).tolist())
    (out / "gnss.csv").write_text("time_s,lat,lon\n" + "".join(
        f"{t:.2f},{a:.9f},{b:.9f}\n" for t, a, b in zip(plan.time_s[keep], lat, lon)))
    started = time.perf_counter()
    code = cli(["field", "assess", "--dem", str(out / "dem.tif"), "--soil-classes", str(out / "soils.toml"),
                "--soil-raster", str(out / "soil_classes.tif"), "--traffic", str(out / "gnss.csv"),
                "--library", str(library), "--out", str(out / "assessment")])
    print(f"exit {code}, {time.perf_counter() - started:.1f} s; maps in {out / 'assessment'}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="what", required=True)
    c = sub.add_parser("check")
    c.add_argument("--runs", type=Path, default=None, help="folder of the full-model runs (kept for later calls)")
    c.add_argument("--cell-m", type=float, default=0.05)
    h = sub.add_parser("hectare")
    h.add_argument("--library", type=Path, required=True)
    h.add_argument("--out", type=Path, default=None)
    h.add_argument("--drive", choices=("plan", "reduced"), default="plan")
    x = sub.add_parser("example")
    x.add_argument("--library", type=Path, required=True)
    x.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    if args.what == "example":
        example(args.library, args.out or Path(tempfile.mkdtemp(prefix="field_example_")))
    elif args.what == "check":
        check(args.runs or Path(tempfile.mkdtemp(prefix="field_check_")), args.cell_m)
    else:
        hectare(args.library, args.out or Path(tempfile.mkdtemp(prefix="field_1ha_")), args.drive)
    return 0


if __name__ == "__main__":
    sys.exit(main())
