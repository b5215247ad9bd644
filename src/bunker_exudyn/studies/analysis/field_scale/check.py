"""The field engine against the full model (issue 33's check; ``bench/field_scale.py check``,
``tests/validation/test_field_engine.py``).

A full-model run on a soil with memory is both the truth and the traffic: the engine stamps a
footprint library along the run's own chassis path (as a GNSS log would give it) on a flat DEM,
and :func:`compare_with_full_model` sets per field cell what the engine gives beside what the run
itself left: the permanent rut (``terrain/permanent_sinkage_m``), the largest sigma_z at each
depth (the compaction assessment's maps of the run,
:func:`~bunker_exudyn.studies.analysis.compaction.maps.max_vertical_stress_map`), both max-pooled into the
field cells, and the trafficked cells (``terrain/passes`` > 0).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.params.field_soils import SoilClassTable
from bunker_exudyn.studies.analysis.compaction import contact_field, max_vertical_stress_map
from bunker_exudyn.studies.analysis.field_scale.assessment import assess_field
from bunker_exudyn.studies.analysis.field_scale.engine import FieldGrid
from bunker_exudyn.studies.analysis.field_scale.footprints import FootprintLibrary
from bunker_exudyn.studies.analysis.field_scale.traffic import Path2

#: Where the check's flat DEMs lie (UTM 32N). [m]
CHECK_CRS, CHECK_ORIGIN_EN = "EPSG:32632", (500000.0, 5000000.0)
#: The check's soil (with memory: it keeps ruts) and precompression stress. [-, kPa]
CHECK_SOIL, CHECK_PRECOMPRESSION_KPA = "sandy_loam_paper_plastic", 30.0
#: The library runs: name -> commanded V [m/s], omega [rad/s] (4 s step steers).
LIBRARY_RUNS = {"lib_v10_w0": (1.0, 0.0), "lib_v05_w0": (0.5, 0.0), "lib_v05_wp05": (0.5, 0.5),
                "lib_v05_wm05": (0.5, -0.5)}
#: The check runs: name -> V [m/s], omega [rad/s], duration [s]: a 10 m strip, U-turns both ways.
CHECK_RUNS = {"strip_v10": (1.0, 0.0, 11.0), "turn_left": (0.5, 0.5, 8.0), "turn_right": (0.5, -0.5, 8.0)}


def full_model_run(runs: Path, name: str, v_m_per_s: float, omega_rad_per_s: float, duration_s: float) -> Result:
    """A step steer (command at 1 s) on :data:`CHECK_SOIL`, N = 80, authors profile; kept as
    ``runs/name/result.h5`` and read from there when it exists (a completed run)."""
    from bunker_exudyn.simulation.experiments import StepSteer
    from bunker_exudyn.simulation.options import RunOptions
    path = runs / name / "result.h5"
    if path.exists():
        result = Result.from_hdf5(path)
        if result.attributes.get("status") == "completed":
            return result
    study = StepSteer(v_m_per_s=v_m_per_s, omega_rad_per_s=omega_rad_per_s, duration_s=duration_s).study(
        RunOptions(terrain=CHECK_SOIL))
    result = study.run()
    path.parent.mkdir(parents=True, exist_ok=True)
    result.to_hdf5(path)
    return result


def check_library(runs: Path) -> FootprintLibrary:
    """The library of :data:`LIBRARY_RUNS` in ``runs/library`` (made from the runs once)."""
    from bunker_exudyn.studies.analysis.field_scale.footprints import FootprintSpec, footprint_from_result
    folder = runs / "library"
    folder.mkdir(parents=True, exist_ok=True)
    for name, (v, w) in LIBRARY_RUNS.items():
        spec = FootprintSpec(CHECK_SOIL, v, w)
        if not (folder / spec.file_name).exists():
            footprint_from_result(full_model_run(runs, name, v, w, 4.0), spec, source=name).save(folder / spec.file_name)
    return FootprintLibrary.load(folder)


def check_run(runs: Path, name: str, library: FootprintLibrary, cell_m: float = 0.05) -> Comparison:
    """One check run compared (the strip after its 3 m of acceleration and before its last 1.5 m)."""
    v, w, duration = CHECK_RUNS[name]
    result = full_model_run(runs, name, v, w, duration)
    end_x = float(np.asarray(result["chassis/position_m"])[-1, 0])
    strip = name.startswith("strip")
    return compare_with_full_model(result, library, SoilClassTable.single(CHECK_SOIL, CHECK_PRECOMPRESSION_KPA), runs,
                                   cell_m, 3.0 if strip else None, end_x - 1.5 if strip else None, name)


@dataclass(frozen=True)
class Comparison:
    """Engine and full model over the compared cells: rut [m], peak and median (over the cells
    above half the peak) sigma_z per depth [Pa], trafficked cells and those farther than one
    cell from the other's trafficked cells (engine-only, full-only), and the engine's wall time."""

    depths_m: tuple[float, ...]
    rut_m: tuple[float, float]
    peak_stress_Pa: tuple[tuple[float, float], ...]
    median_stress_Pa: tuple[tuple[float, float], ...]
    trafficked_cells: tuple[int, int]
    cells_farther_than_one: tuple[int, int]
    engine_wall_s: float


def pooled_into(grid: FieldGrid, x_m, y_m, values) -> np.ndarray:
    """The largest of ``values`` at points (x, y) per field cell (0 where none)."""
    i, j = grid.cell_index(np.ravel(x_m), np.ravel(y_m))
    ok = (i >= 0) & (i < grid.nx) & (j >= 0) & (j < grid.ny)
    out = np.zeros(grid.shape)
    np.maximum.at(out, (j[ok], i[ok]), np.ravel(values)[ok])
    return out


def flat_dem(path: Path, x0_m: float, x1_m: float, y0_m: float, y1_m: float, cell_m: float) -> Path:
    """A flat GeoTIFF DEM over the local rectangle [x0, x1] x [y0, y1] about
    :data:`CHECK_ORIGIN_EN` (rasterio)."""
    import rasterio
    from affine import Affine
    nx, ny = int(round((x1_m - x0_m) / cell_m)), int(round((y1_m - y0_m) / cell_m))
    e0, n0 = CHECK_ORIGIN_EN
    with rasterio.open(path, "w", driver="GTiff", width=nx, height=ny, count=1, dtype="float32", crs=CHECK_CRS,
                       transform=Affine(cell_m, 0, e0 + x0_m, 0, -cell_m, n0 + y1_m)) as dst:
        dst.write(np.full((1, ny, nx), 100.0, dtype=np.float32))
    return path


def compare_with_full_model(result: Result, library: FootprintLibrary, soils: SoilClassTable, folder: Path,
                            cell_m: float = 0.05, from_x_m: float | None = None, to_x_m: float | None = None,
                            name: str = "run") -> Comparison:
    """Stamp ``library`` along the run's chassis path on a flat DEM of ``cell_m`` cells (written
    into ``folder``) and compare with the run (module text), over the cells with
    ``from_x_m <= x < to_x_m`` (default: all; a strip's acceleration is left out so)."""
    import time
    from scipy.ndimage import binary_dilation
    t, pos = np.asarray(result["time_s"]), np.asarray(result["chassis/position_m"])
    dem = flat_dem(folder / f"dem_{name}.tif", np.floor(pos[:, 0].min() - 2), np.ceil(pos[:, 0].max() + 2),
                   np.floor(pos[:, 1].min() - 2), np.ceil(pos[:, 1].max() + 2), cell_m)
    started = time.perf_counter()
    a = assess_field(dem, soils, [Path2(t, pos[:, 0], pos[:, 1])], library, origin_en=CHECK_ORIGIN_EN)
    wall = time.perf_counter() - started
    g = a.grid
    xc = np.broadcast_to(g.x_centres_m[None, :], g.shape)
    sel = (xc >= (-np.inf if from_x_m is None else from_x_m)) & (xc < (np.inf if to_x_m is None else to_x_m))
    X, Y = np.meshgrid(np.asarray(result["terrain/x_m"]), np.asarray(result["terrain/y_m"]))
    full_rut = pooled_into(g, X, Y, np.asarray(result["terrain/permanent_sinkage_m"]))
    full_passes = pooled_into(g, X, Y, np.asarray(result["terrain/passes"]))
    field = contact_field(result, name)
    peaks, medians = [], []
    for d, depth in enumerate(a.depths_m):
        m = max_vertical_stress_map(field, depth)
        MX, MY = np.meshgrid(m.grid.x_centres_m, m.grid.y_centres_m)
        full = pooled_into(g, MX, MY, m.max_stress_Pa)
        engine = a.state.peak_stress_Pa[d]
        peaks.append((float(engine[sel].max()), float(full[sel].max())))
        medians.append(tuple(float(np.median(v[sel & (v > 0.5 * v[sel].max())])) for v in (engine, full)))
    eng, ful = sel & (a.state.passes > 0), sel & (full_passes > 0)
    near = np.ones((3, 3), bool)
    return Comparison(a.depths_m, (float(a.permanent_rut_m[sel].max()), float(full_rut[sel].max())), tuple(peaks),
                      tuple(medians), (int(eng.sum()), int(ful.sum())),
                      (int((eng & ~binary_dilation(ful, near)).sum()), int((ful & ~binary_dilation(eng, near)).sum())),
                      wall)
