"""Field-scale compaction assessment: a DEM, a soil map and a day's traffic in, georeferenced
layers, a summary and an HTML report out (issue 33; ``bunker-exudyn field``).

:func:`assess_field` reads the DEM (a GeoTIFF, :func:`bunker_exudyn.params.dem.read_dem`; its
cells are the field's cells), the soil map (a class raster put on the DEM's grid by nearest
neighbour, and a :class:`~bunker_exudyn.params.field_soils.SoilClassTable`; or one soil), an
optional precompression raster (kPa, bilinear), the traffic (:mod:`.traffic`) and the footprint
library (:mod:`.footprints`), and runs the engine (:mod:`.engine`). Per traffic sample the soil
under the vehicle's centre chooses the library entries, and its speed and yaw rate the nearest
one; samples whose centre is off the field are not stamped (counted in the summary).

:func:`write_field_outputs` writes, on the DEM's grid and CRS (rasterio, the ``gis`` extra), nodata
outside the field:

* ``field_surface.tif``: ``permanent_rut_m``, ``max_soil_sinkage_m``, ``passes``;
* ``field_stress_<depth>m.tif`` per depth: ``peak_vertical_stress_Pa``, ``risk_class`` (against
  the soil's precompression stress before the traffic: 0 low, 1 moderate, 2 high, as
  :func:`~bunker_exudyn.studies.analysis.compaction.assessment.compaction_risk_class`),
  ``compacting_passes`` (passes whose stress exceeded the precompression stress the cell had
  then), ``precompression_after_Pa`` and ``bulk_density_change_kg_per_m3``;
* ``field_summary.json`` and ``field_summary.csv`` (area and share of the field per risk class
  and depth, the trafficked share, ruts, density change, what the library covered);
* ``field_report.html`` with the maps (PNG files beside it).

Approximations, stated in the summary's ``notes``: footprints are steady, on flat ground (the
DEM's slope along the path chooses among entries on slopes where the library has them; the side
slope is not used); the stress is the vertical stress sigma_z of
the footprint's mean load (Froehlich), the compression law takes it as its stress; one
precompression stress per cell for every depth.
"""
from __future__ import annotations

import csv
import html
import io
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bunker_exudyn.io.safe_files import save_figure, write_text_atomic
from bunker_exudyn.params.dem import Georeference, check_raster_file, import_rasterio, read_dem
from bunker_exudyn.params.field_soils import SoilClassTable
from bunker_exudyn.physics.laws import bekker_modulus
from bunker_exudyn.physics.soil_compression import bulk_density_kg_per_m3
from bunker_exudyn.physics.soil_memory import DEFAULT_PASS_GAP_S
from bunker_exudyn.physics.soil_stress import DEFAULT_XI
from bunker_exudyn.schema import InputError
from bunker_exudyn.studies.analysis.compaction.assessment import RISK_CLASSES, compaction_risk_class
from bunker_exudyn.studies.analysis.field_scale.engine import (
    CellLaw, FieldGrid, FieldState, initial_states, permanent_ruts, run_engine, stamp_fields)
from bunker_exudyn.studies.analysis.field_scale.footprints import FootprintLibrary, OnDemand
from bunker_exudyn.simulation.inputs import KinematicTrajectory
from bunker_exudyn.studies.analysis.field_scale.traffic import Path2, motion_samples

DEFAULT_FIELD_DEPTHS_M = (0.1, 0.3)
NOTES = (
    "footprints are steady runs of the full model, on flat ground or on the slope along the path of the entry chosen; "
    "the side slope is not used",
    "stress at depth: Froehlich / Soehne sigma_z of each footprint's time-mean load; the compression law takes sigma_z",
    "one precompression stress per cell for every depth; risk class against it before the traffic",
    "ruts: the soil memory's law (a later pass at the same load adds no rut); 0 on an elastic soil",
)


class FieldError(InputError):
    """Bad input to the field assessment; one line naming the file or option."""


@dataclass
class FieldAssessment:
    """The engine's result on the field grid, with what it was computed from."""

    grid: FieldGrid
    georeference: Georeference
    depths_m: tuple[float, ...]
    inside: np.ndarray
    class_code: np.ndarray
    state: FieldState
    permanent_rut_m: np.ndarray
    initial_precompression_Pa: np.ndarray
    initial_bulk_density_kg_per_m3: np.ndarray
    bulk_density_kg_per_m3: np.ndarray
    motion: KinematicTrajectory
    entry_per_sample: np.ndarray
    summary: dict = field(default_factory=dict)

    def risk_class(self, d: int) -> np.ndarray:
        """Risk class per cell at depth index d (-1 outside the field)."""
        ratio = self.state.peak_stress_Pa[d] / self.initial_precompression_Pa
        return np.where(self.inside, compaction_risk_class(ratio), -1)

    def bulk_density_change(self, d: int) -> np.ndarray:
        return self.bulk_density_kg_per_m3[d] - self.initial_bulk_density_kg_per_m3[d]


def _dst_transform(grid: FieldGrid, georef: Georeference):
    from affine import Affine
    return Affine(grid.cell_m, 0.0, georef.origin_easting_m + grid.x0_m, 0.0, -grid.cell_m,
                  georef.origin_northing_m + grid.y0_m + grid.ny * grid.cell_m)


def raster_on_grid(path: str | Path, grid: FieldGrid, georef: Georeference, what: str, nearest: bool) -> np.ndarray:
    """Band 1 of a raster put on the field grid (rows at increasing y), NaN where it has no
    data; nearest neighbour (class codes) or bilinear."""
    rasterio = import_rasterio(FieldError, f"{what} {path}")
    check_raster_file(path, FieldError, what)
    try:
        with rasterio.open(path) as src:
            if src.crs is None:
                raise FieldError(f"{what} {path}: has no coordinate reference system")
            values = src.read(1, masked=True).astype(float).filled(np.nan)
            out = np.full(grid.shape, np.nan)
            rasterio.warp.reproject(values, out, src_transform=src.transform, src_crs=src.crs,
                                    dst_transform=_dst_transform(grid, georef), dst_crs=georef.crs,
                                    resampling=(rasterio.warp.Resampling.nearest if nearest
                                                else rasterio.warp.Resampling.bilinear),
                                    src_nodata=np.nan, dst_nodata=np.nan)
    except rasterio.errors.RasterioIOError as exc:
        raise FieldError(f"{what} {path}: cannot read it as a raster ({exc})") from None
    return out[::-1]


def cell_law(grid: FieldGrid, codes: np.ndarray, soils: SoilClassTable, precompression_kPa: np.ndarray | None
             ) -> tuple[CellLaw, np.ndarray]:
    """The law per cell from its class (and the precompression raster where it has data), and
    the inside mask."""
    inside = np.zeros(grid.shape, dtype=bool)
    arrays = {k: np.ones(grid.shape) for k in ("N", "lam", "kap", "kap2", "m", "pc", "rho_s")}
    arrays["m"][:] = 0.0
    arrays["lam"][:], arrays["kap"][:] = 2.0, 1.0  # placeholders outside the field (never used)
    for code, cls in soils.classes.items():
        sel = codes == code
        inside |= sel
        c = cls.compression
        for key, value in (("N", c.N), ("lam", c.lam), ("kap", c.kap), ("kap2", c.kap2), ("m", c.m),
                           ("pc", cls.precompression_Pa), ("rho_s", c.particle_density_kg_per_m3)):
            arrays[key][sel] = value
    if precompression_kPa is not None:
        given = inside & np.isfinite(precompression_kPa)
        if given.any() and not (precompression_kPa[given] > 0).all():
            raise FieldError("precompression raster: values must be > 0 kPa")
        arrays["pc"][given] = 1000.0 * precompression_kPa[given]
    volume = initial_states(arrays["pc"], arrays["N"], arrays["lam"], arrays["kap"], arrays["m"], inside)
    if (inside & ~(volume > 1.0)).any():
        raise FieldError("soil classes: a precompression stress gives a specific volume <= 1 with this compression "
                         "law (denser than the particles); check N, lambda and the precompression stress")
    return CellLaw(inside, arrays["N"], arrays["lam"], arrays["kap"], arrays["kap2"], arrays["m"], arrays["pc"],
                   volume), arrays["rho_s"]


def _class_names(soils: SoilClassTable) -> dict[int, str]:
    return {code: c.soil.name for code, c in soils.classes.items()}


def assess_field(dem: str | Path, soils: SoilClassTable, traffic: list[Path2], library: FootprintLibrary,
                 soil_raster: str | Path | None = None, precompression_raster: str | Path | None = None,
                 depths_m=DEFAULT_FIELD_DEPTHS_M, xi: float = DEFAULT_XI, gap_s: float = DEFAULT_PASS_GAP_S,
                 origin_en: tuple[float, float] | None = None, spacing_m: float | None = None,
                 on_demand: OnDemand | None = None) -> FieldAssessment:
    """Run the field engine (module text). ``traffic`` is in the DEM's local frame (read it
    with :func:`.traffic.read_traffic` and :func:`dem_frame`); with ``on_demand`` the entries
    the traffic needs and the library lacks are computed first (full-model runs)."""
    started = time.perf_counter()
    x, y, heights, georef = read_dem(Path(dem), f"DEM {dem}", origin_en)
    if x.size < 2 or y.size < 2:
        raise FieldError(f"DEM {dem}: needs at least 2 x 2 cells")
    cell = float(x[1] - x[0])
    grid = FieldGrid(float(x[0] - 0.5 * cell), float(y[0] - 0.5 * cell), cell, x.size, y.size)
    if soil_raster is not None:
        raw = raster_on_grid(soil_raster, grid, georef, "soil class raster", nearest=True)
        codes = np.where(np.isfinite(raw), np.nan_to_num(raw), 0).astype(np.int64)
    else:
        codes = np.full(grid.shape, min(soils.classes), dtype=np.int64)
    pc_kpa = None if precompression_raster is None else raster_on_grid(
        precompression_raster, grid, georef, "precompression raster", nearest=False)
    law, rho_s = cell_law(grid, codes, soils, pc_kpa)
    if not law.inside.any():
        raise FieldError(f"soil class raster {soil_raster}: no cell holds a class of {soils.origin} "
                         f"({', '.join(map(str, sorted(soils.classes)))})")
    motion = motion_samples(traffic, spacing_m=spacing_m or min(0.5 * cell, 0.05))
    # the soil under the vehicle's centre chooses the entries; the motion the nearest of them
    centre_code = grid.sample(np.where(law.inside, codes, 0), motion.x_m, motion.y_m, 0)
    slope = _slope_along_path_deg(grid, heights, motion)
    if on_demand is not None:
        specs = [spec for code, cls in soils.classes.items() if (centre_code == code).any()
                 for spec in on_demand.specs(cls.soil_name, motion.v_m_per_s[centre_code == code],
                                             motion.omega_rad_per_s[centre_code == code], slope[centre_code == code])]
        on_demand.build(specs, library.folder)
        library = FootprintLibrary.load(library.folder)
    entries, entry = [], np.full(motion.time_s.size, -1, dtype=np.int64)
    used: dict[str, int] = {}
    mismatch = np.zeros(3)
    for code, cls in soils.classes.items():
        sel = centre_code == code
        if not sel.any():
            continue
        soil_entries, nearest = library.nearest(cls.soil_name, motion.v_m_per_s[sel], motion.omega_rad_per_s[sel],
                                                slope[sel], model=on_demand)
        offset = len(entries)
        entries += soil_entries
        entry[sel] = offset + nearest
        ev = np.array([e.v_m_per_s for e in soil_entries])[nearest]
        ew = np.array([e.omega_rad_per_s for e in soil_entries])[nearest]
        es = np.array([e.spec.slope_deg for e in soil_entries])[nearest]
        mismatch = np.maximum(mismatch, [np.abs(ev - motion.v_m_per_s[sel]).max(),
                                         np.abs(ew - motion.omega_rad_per_s[sel]).max(), np.abs(es - slope[sel]).max()])
        for k, e in enumerate(soil_entries):
            count = int((nearest == k).sum())
            if count:
                used[e.spec.file_name] = used.get(e.spec.file_name, 0) + count
    if not entries:
        raise FieldError("traffic: no sample of the traffic lies on the field")
    fields = stamp_fields(entries, depths_m, xi, field_cell_m=cell)
    state = run_engine(motion.time_s, motion.x_m, motion.y_m, motion.yaw_rad, entry, fields, grid, law, gap_s)
    rut = _ruts(codes, soils, state.max_soil_sinkage_m)
    rho0 = bulk_density_kg_per_m3(law.specific_volume, rho_s)
    rho = bulk_density_kg_per_m3(state.specific_volume, rho_s)
    a = FieldAssessment(grid, georef, tuple(float(d) for d in depths_m), law.inside, codes, state,
                        np.where(law.inside, rut, 0.0), law.precompression_Pa, np.repeat(rho0[None], len(depths_m), 0),
                        rho, motion, entry)
    a.summary = field_summary(a, soils, used, tuple(float(m) for m in mismatch), float(np.abs(slope).max(initial=0.0)), library, time.perf_counter() - started,
                              int((entry < 0).sum()), traffic)
    return a


def _ruts(codes: np.ndarray, soils: SoilClassTable, max_sinkage_m: np.ndarray) -> np.ndarray:
    """The soil memory's permanent rut per cell, with each class's soil at the Bekker width of
    the built-in vehicle's belt (as the model's contact law takes it). [m]"""
    from bunker_exudyn.params.vehicle import load_vehicle
    width = load_vehicle().belt.width_m
    per_cell = {k: np.zeros(codes.shape) for k in ("k", "n", "k0", "a_u")}
    for code, cls in soils.classes.items():
        s, sel = cls.soil, codes == code
        for key, value in (("k", bekker_modulus(width, s.k_c_N_per_m_n1, s.k_phi_N_per_m_n2)), ("n", s.n),
                           ("k0", s.unloading_k0_Pa_per_m), ("a_u", s.unloading_A_u_Pa_per_m2)):
            per_cell[key][sel] = value
    return permanent_ruts(np.ascontiguousarray(max_sinkage_m, dtype=float), *per_cell.values())


def _slope_along_path_deg(grid: FieldGrid, heights: np.ndarray, motion: KinematicTrajectory) -> np.ndarray:
    """The DEM's slope along the heading at every pose, positive uphill. [deg]"""
    gy, gx = np.gradient(heights, grid.cell_m)
    sx = grid.sample(gx, motion.x_m, motion.y_m, 0.0)
    sy = grid.sample(gy, motion.x_m, motion.y_m, 0.0)
    along = sx * np.cos(motion.yaw_rad) + sy * np.sin(motion.yaw_rad)
    return np.degrees(np.arctan(along))


def field_summary(a: FieldAssessment, soils: SoilClassTable, used: dict, mismatch: tuple[float, float, float], slope_deg: float,
                  library: FootprintLibrary, wall_s: float, off_field: int, traffic: list[Path2]) -> dict:
    """The summary (module text); areas in m^2, shares of the field's area."""
    cell_area = a.grid.cell_m ** 2
    field_area = float(a.inside.sum() * cell_area)
    trafficked = a.inside & (a.state.passes > 0)
    share = lambda mask: round(float(mask.sum() * cell_area) / field_area, 6) if field_area else 0.0  # noqa: E731
    depths = []
    for d, depth in enumerate(a.depths_m):
        risk = a.risk_class(d)
        change = a.bulk_density_change(d)
        compacting = a.inside & (a.state.compacting_passes[d] > 0)
        depths.append({
            "depth_m": depth,
            "peak_vertical_stress_Pa": float(a.state.peak_stress_Pa[d][a.inside].max(initial=0.0)),
            "risk_area_m2": {name: float((risk == k).sum() * cell_area) for k, name in enumerate(RISK_CLASSES)},
            "risk_share": {name: share(risk == k) for k, name in enumerate(RISK_CLASSES)},
            "compacted_area_m2": float(compacting.sum() * cell_area), "compacted_share": share(compacting),
            "max_bulk_density_change_kg_per_m3": float(change[a.inside].max(initial=0.0)),
            "mean_bulk_density_change_in_traffic_kg_per_m3": float(change[trafficked].mean()) if trafficked.any() else 0.0,
            "max_precompression_after_Pa": float(a.state.precompression_Pa[d][a.inside].max(initial=0.0)),
        })
    passes = a.state.passes[a.inside]
    return {
        "field": {"cells": int(a.inside.sum()), "area_m2": field_area, "cell_m": a.grid.cell_m,
                  "crs": a.georeference.crs, "soil_classes": _class_names(soils),
                  "compression_law_source": soils.source},
        "traffic": {"paths": len(traffic), "length_m": round(sum(p.length_m for p in traffic), 3),
                    "duration_s": round(float(sum(p.time_s[-1] - p.time_s[0] for p in traffic)), 3),
                    "samples": int(a.motion.time_s.size), "samples_off_field": off_field,
                    "max_speed_m_per_s": float(np.abs(a.motion.v_m_per_s).max(initial=0.0)),
                    "max_yaw_rate_rad_per_s": float(np.abs(a.motion.omega_rad_per_s).max(initial=0.0)),
                    "max_slope_along_path_deg": round(slope_deg, 3)},
        "library": {"folder": library.folder, "entries_used": used,
                    "max_speed_mismatch_m_per_s": round(mismatch[0], 4),
                    "max_yaw_rate_mismatch_rad_per_s": round(mismatch[1], 4),
                    "max_slope_mismatch_deg": round(mismatch[2], 3)},
        "trafficked_area_m2": float(trafficked.sum() * cell_area), "trafficked_share": share(trafficked),
        "max_passes": int(passes.max(initial=0)),
        "area_by_passes_m2": {str(k): float((passes == k).sum() * cell_area) for k in range(1, int(passes.max(initial=0)) + 1)},
        "max_permanent_rut_m": float(a.permanent_rut_m.max(initial=0.0)),
        "mean_permanent_rut_in_traffic_m": float(a.permanent_rut_m[trafficked].mean()) if trafficked.any() else 0.0,
        "depths": depths, "engine_wall_s": round(wall_s, 3), "notes": list(NOTES),
        "warnings": field_warnings(mismatch, off_field, int(a.motion.time_s.size)),
    }


#: The library is taken as covering the traffic within half its on-demand step. [m/s, rad/s, deg]
MISMATCH_BOUNDS = (0.125, 0.125, 2.5)


def field_warnings(mismatch: tuple[float, float, float], off_field: int, samples: int) -> list[str]:
    """What the reader must know about the result's footing (also in the report)."""
    out = []
    if mismatch[0] > MISMATCH_BOUNDS[0] or mismatch[1] > MISMATCH_BOUNDS[1]:
        out.append(f"the library lacks footprints near part of the traffic (speed off by up to {mismatch[0]:.2f} m/s, "
                   f"yaw rate by up to {mismatch[1]:.2f} rad/s): add them (field library, or field assess "
                   f"--build-missing)")
    if mismatch[2] > MISMATCH_BOUNDS[2]:
        out.append(f"the library's footprints lie on slopes up to {mismatch[2]:.1f} deg off the DEM's slope along "
                   f"the path: add entries on slopes (field library --slopes-deg, or field assess --build-missing)")
    if off_field:
        out.append(f"{off_field} of {samples} traffic samples lie off the field (not stamped)")
    return out


def write_field_outputs(a: FieldAssessment, out_dir: str | Path) -> list[Path]:
    """The GeoTIFF layers, the summary (JSON, CSV), the maps and the HTML report (module text)."""
    from bunker_exudyn.studies.analysis.compaction.geotiff import Placement, write_raster
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    g = a.georeference
    placement = Placement(g.crs, g.origin_easting_m, g.origin_northing_m)
    crs = placement.checked_crs()
    nan_out = lambda v: np.where(a.inside, v, np.nan)  # noqa: E731
    xe, ye = a.grid.x_edges_m, a.grid.y_edges_m
    files = [write_raster(out / "field_surface.tif", placement, crs, xe, ye, [
        ("permanent_rut_m", "m", nan_out(a.permanent_rut_m)),
        ("max_soil_sinkage_m", "m", nan_out(a.state.max_soil_sinkage_m)),
        ("passes", "-", nan_out(a.state.passes.astype(float)))])]
    for d, depth in enumerate(a.depths_m):
        files.append(write_raster(out / f"field_stress_{depth:g}m.tif", placement, crs, xe, ye, [
            ("peak_vertical_stress_Pa", "Pa", nan_out(a.state.peak_stress_Pa[d])),
            ("risk_class", "0 low, 1 moderate, 2 high", nan_out(a.risk_class(d).astype(float))),
            ("compacting_passes", "-", nan_out(a.state.compacting_passes[d].astype(float))),
            ("precompression_after_Pa", "Pa", nan_out(a.state.precompression_Pa[d])),
            ("bulk_density_change_kg_per_m3", "kg/m^3", nan_out(a.bulk_density_change(d)))]))
    files.append(write_text_atomic(out / "field_summary.json", json.dumps(a.summary, indent=2) + "\n"))
    files.append(write_text_atomic(out / "field_summary.csv", _summary_csv(a.summary)))
    figures = plot_field(a, out)
    files += figures
    files.append(write_text_atomic(out / "field_report.html", render_field_report(a.summary, figures)))
    return files


def _summary_csv(summary: dict) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["depth_m", "risk_class", "area_m2", "share_of_field"])
    for d in summary["depths"]:
        for name in RISK_CLASSES:
            writer.writerow([d["depth_m"], name, d["risk_area_m2"][name], d["risk_share"][name]])
        writer.writerow([d["depth_m"], "compacted (a pass above the precompression stress)", d["compacted_area_m2"],
                         d["compacted_share"]])
    writer.writerow(["surface", "trafficked", summary["trafficked_area_m2"], summary["trafficked_share"]])
    return buffer.getvalue()


def plot_field(a: FieldAssessment, out: Path) -> list[Path]:
    """PNG maps: ruts and passes with the traffic; risk class and density change per depth."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    g = a.georeference
    extent = (g.origin_easting_m + a.grid.x0_m, g.origin_easting_m + a.grid.x_edges_m[-1],
              g.origin_northing_m + a.grid.y0_m, g.origin_northing_m + a.grid.y_edges_m[-1])
    masked = lambda v: np.ma.masked_where(~a.inside, v)  # noqa: E731
    paths = []

    def panel(ax, values, title, label, ticks=None, **kw):
        im = ax.imshow(masked(values), origin="lower", extent=extent, **kw)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("easting [m]")
        ax.set_ylabel("northing [m]")
        ax.ticklabel_format(useOffset=False, style="plain")
        ax.locator_params(axis="x", nbins=4)
        bar = fig.colorbar(im, ax=ax, label=label, shrink=0.8)
        if ticks:
            bar.set_ticks(range(len(ticks)), labels=ticks)

    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    panel(axes[0], 1000 * a.permanent_rut_m, "permanent rut", "rut [mm]", cmap="viridis")
    panel(axes[1], a.state.passes.astype(float), "passes", "passes [-]", cmap="magma_r")
    axes[1].plot(g.origin_easting_m + a.motion.x_m, g.origin_northing_m + a.motion.y_m, "c-", lw=0.4, alpha=0.6)
    axes[1].set_xlim(extent[0], extent[1])
    axes[1].set_ylim(extent[2], extent[3])
    fig.tight_layout()
    paths.append(save_figure(fig, out / "field_surface.png", dpi=110))
    plt.close(fig)
    risk_map = ListedColormap(["#4caf50", "#ff9800", "#e53935"])
    fig, axes = plt.subplots(2, len(a.depths_m), figsize=(6 * len(a.depths_m), 9), squeeze=False)
    for d, depth in enumerate(a.depths_m):
        panel(axes[0, d], a.risk_class(d).astype(float), f"compaction risk at {depth:g} m", "sigma_z / precompression",
              ticks=["low (< 0.5)", "moderate", "high (>= 1)"], cmap=risk_map, vmin=-0.5, vmax=2.5)
        panel(axes[1, d], a.bulk_density_change(d), f"bulk density change at {depth:g} m", "[kg/m^3]", cmap="cividis")
    fig.tight_layout()
    paths.append(save_figure(fig, out / "field_risk.png", dpi=110))
    plt.close(fig)
    return paths


def render_field_report(summary: dict, figures: list[Path]) -> str:
    """A self-contained HTML page of the summary and the maps."""
    from bunker_exudyn.studies.views.report_page import figure
    e = html.escape
    rows = []
    for d in summary["depths"]:
        cells = "".join(f"<td class=num>{100 * d['risk_share'][n]:.2f} %</td>" for n in RISK_CLASSES)
        rows.append(f"<tr><td>{d['depth_m']:g} m</td><td class=num>{d['peak_vertical_stress_Pa'] / 1000:.1f} kPa</td>"
                    f"{cells}<td class=num>{100 * d['compacted_share']:.2f} %</td>"
                    f"<td class=num>{d['max_bulk_density_change_kg_per_m3']:.1f}</td></tr>")
    t, lib = summary["traffic"], summary["library"]
    facts = [("field area", f"{summary['field']['area_m2']:.1f} m^2 ({summary['field']['cells']} cells of "
                            f"{summary['field']['cell_m']:g} m, {summary['field']['crs']})"),
             ("traffic", f"{t['paths']} paths, {t['length_m']:.1f} m, {t['duration_s']:.1f} s, "
                         f"{t['samples_off_field']} of {t['samples']} samples off the field"),
             ("trafficked share", f"{100 * summary['trafficked_share']:.2f} % (max {summary['max_passes']} passes)"),
             ("permanent rut", f"max {1000 * summary['max_permanent_rut_m']:.1f} mm, mean in the traffic "
                               f"{1000 * summary['mean_permanent_rut_in_traffic_m']:.1f} mm"),
             ("footprints used", ", ".join(f"{k} ({v} samples)" for k, v in lib["entries_used"].items())),
             ("library mismatch", f"speed up to {lib['max_speed_mismatch_m_per_s']:g} m/s, yaw rate up to "
                                  f"{lib['max_yaw_rate_mismatch_rad_per_s']:g} rad/s"),
             ("steepest slope along the path", f"{t['max_slope_along_path_deg']:g} deg (the entries chosen lie up to "
                                               f"{lib['max_slope_mismatch_deg']:g} deg off it)"),
             ("compression law", summary["field"]["compression_law_source"]),
             ("engine wall time", f"{summary['engine_wall_s']:g} s (with compiling its kernels in a fresh process)")]
    warnings = "".join(f"<li class=warning>{e(w)}</li>" for w in summary.get("warnings", []))
    body = ["<h1>Field compaction assessment</h1>", f"<ul>{warnings}</ul>" if warnings else "",
            "<table>" + "".join(f"<tr><th>{e(k)}</th><td>{e(str(v))}</td></tr>" for k, v in facts) + "</table>",
            "<h2>Risk by depth (share of the field)</h2>",
            "<table><tr><th>depth</th><th>peak sigma_z</th>" + "".join(f"<th>{n}</th>" for n in RISK_CLASSES)
            + "<th>compacted</th><th>max density change [kg/m^3]</th></tr>" + "".join(rows) + "</table>",
            "<p class=note>risk: sigma_z / precompression stress &lt; 0.5 low, &lt; 1 moderate, &ge; 1 high; compacted: "
            "a pass whose stress exceeded the precompression stress the cell had then.</p>",
            "<h2>Maps</h2>"] + [figure(p) for p in figures] + \
        ["<h2>Approximations</h2><ul>" + "".join(f"<li>{e(n)}</li>" for n in summary["notes"]) + "</ul>"]
    style = ("body{font-family:sans-serif;margin:2em;max-width:1300px}table{border-collapse:collapse;margin:.5em 0}"
             "th,td{border:1px solid #bbb;padding:.25em .6em;text-align:left}td.num{text-align:right}"
             "img{max-width:100%}.note{color:#666;font-size:.9em}.warning{color:#8a4b00}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Field compaction assessment"
            f"</title><style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def dem_frame(dem: str | Path, origin_en: tuple[float, float] | None = None) -> tuple[str, tuple[float, float]]:
    """The DEM's projected CRS and the local frame's origin (easting, northing), to read traffic
    in."""
    _, _, _, georef = read_dem(Path(dem), f"DEM {dem}", origin_en)
    return georef.crs, (georef.origin_easting_m, georef.origin_northing_m)


def field_extent(dem: str | Path, origin_en: tuple[float, float] | None = None) -> np.ndarray:
    """The DEM's rectangle in its local frame, as a boundary for a coverage plan (4 x 2). [m]"""
    x, y, _, _ = read_dem(Path(dem), f"DEM {dem}", origin_en)
    h = 0.5 * float(x[1] - x[0]) if x.size > 1 else 0.0
    x0, x1, y0, y1 = x[0] - h, x[-1] + h, y[0] - h, y[-1] + h
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
