"""The compaction assessment of a run (``bunker-exudyn compaction``): footprint, rut, stress maps at
chosen depths and the compaction risk against a precompression stress; its CSV tables, plots and
JSON summary.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.physics.soil_stress import DEFAULT_XI
from bunker_exudyn.schema import Range
from bunker_exudyn.studies.analysis.compaction.field import (
    CompactionError, ContactField, DEFAULT_CELL_M, Grid, contact_field, load_result, sample_durations_s)
from bunker_exudyn.studies.analysis.compaction.maps import (
    Footprint, RUT_NOTE, RutProfile, StressMap, depth_resolution_m, footprint, max_stress_profile_Pa,
    max_vertical_stress_map, rut_profile)
from bunker_exudyn.studies.analysis.compaction.memory import MEMORY_RUT_NOTE, GroundMemory
from bunker_exudyn.io.safe_files import save_figure, write_text_atomic


DEFAULT_DEPTHS_M = (0.1, 0.2, 0.3, 0.5)

#: risk classes of sigma_z / sigma_pc: index = class, upper bounds of the ratio
RISK_CLASSES = ("low", "moderate", "high")

RISK_RATIO_BOUNDS = (0.5, 1.0)

#: risk maps leave cells with sigma_z / sigma_pc below this blank (no load to speak of)
NEGLIGIBLE_RATIO = 0.05


def compaction_risk_class(stress_ratio) -> np.ndarray:
    """Compaction risk class from sigma_z / sigma_pc (index into :data:`RISK_CLASSES`).

    Parameters
    ----------
    stress_ratio : array_like
        Vertical soil stress over the soil's precompression stress. [-]

    Returns
    -------
    ndarray of int
        0 "low" (ratio < 0.5), 1 "moderate" (0.5 <= ratio < 1: recompression range, elastic, but
        with little margin for wetter soil or repeated passes), 2 "high" (ratio >= 1: the stress
        exceeds the precompression stress, plastic (virgin) compression expected). The bound 1 is
        the physical one (Terranimo principle: stress against soil strength); 0.5 is this
        project's safety margin.
    """
    return np.digitize(np.asarray(stress_ratio, dtype=float), RISK_RATIO_BOUNDS).astype(int)


#: Depths the stress maps may be asked for [m]: the stress grid cell at depth z is z times
#: STRESS_RESOLUTION_PER_DEPTH (z / 10), so a depth below 1 cm would need cells below 1 mm over the
#: whole footprint (a depth of 1e-9 m asked for an array beyond the address space); compaction
#: of agricultural soil is assessed at 0.1-0.5 m.
DEPTH_RANGE = Range(0.01, 100.0, unit="m")


def _check_settings(xi: float, depths_m, cell_m: float, precompression_Pa: float | None,
                    time_stride: int | None) -> tuple[float, ...]:
    if not (math.isfinite(xi) and 0.0 < xi <= 20.0):
        raise CompactionError("xi", f"concentration factor must be in (0, 20] (got {xi:g})")
    depths = tuple(sorted({float(z) for z in depths_m}))
    if not depths or not all(DEPTH_RANGE.contains(z) for z in depths):
        raise CompactionError("depths_m", f"depths must be in {DEPTH_RANGE.text()}, at least one (got {list(depths_m)})")
    if not (math.isfinite(cell_m) and 0.0 < cell_m <= 1.0):
        raise CompactionError("cell_m", f"cell size must be in (0, 1] m (got {cell_m:g})")
    if precompression_Pa is not None and not (math.isfinite(precompression_Pa) and precompression_Pa > 0.0):
        raise CompactionError("precompression_Pa", f"must be > 0 (got {precompression_Pa:g})")
    if time_stride is not None and (int(time_stride) != time_stride or time_stride < 1):
        raise CompactionError("time_stride", f"must be an integer >= 1 (got {time_stride})")
    return depths


@dataclass(frozen=True)
class CompactionAssessment:
    """Footprint, rut and stress of one run (see :func:`assess_compaction`)."""

    field: ContactField
    xi: float
    precompression_Pa: float | None
    footprint: Footprint
    rut: RutProfile
    stress: tuple[StressMap, ...]
    profile_depths_m: np.ndarray
    profile_points_m: np.ndarray  # (2, 2): under the shallowest peak, on the vehicle centre line
    profile_Pa: np.ndarray  # (D, 2) max over time
    ground: GroundMemory | None = None  # the ground's memory (soil with memory), else None
    # per depth: the precompression stress per cell raised by the stress of earlier passes [Pa]
    precompression_maps_Pa: tuple[np.ndarray, ...] | None = None

    def precompression_at(self, index: int):
        """The precompression stress of stress map ``index``: a map (accumulated state of earlier
        passes) or the given value. [Pa]"""
        if self.precompression_maps_Pa is not None:
            return self.precompression_maps_Pa[index]
        return self.precompression_Pa

    @property
    def rut_note(self) -> str:
        return RUT_NOTE if self.ground is None else MEMORY_RUT_NOTE

    def ground_pressure_Pa(self) -> tuple[float, float]:
        """(peak point pressure, time-mean of total force / loaded contact area). [Pa]"""
        f = self.field
        on = f.loaded
        if not on.any():
            return 0.0, 0.0
        area = (on * f.area_m2).sum(axis=1)
        mean = np.divide(f.force_N.sum(axis=1), area, out=np.zeros_like(area), where=area > 0)
        dt = sample_durations_s(f.time_s)
        w = np.where(area > 0, dt if dt.sum() > 0 else 1.0, 0.0)
        return float(f.pressure_Pa.max()), float((w * mean).sum() / w.sum())

    def _centre_line_Pa(self, depth_m: float) -> float:
        return float(np.interp(depth_m, self.profile_depths_m, self.profile_Pa[:, 1]))

    def depth_rows(self) -> list[dict[str, float | None]]:
        """One row per depth: peak stress, where and when, centre-line stress, area at risk."""
        rows = []
        for index, m in enumerate(self.stress):
            s, x, y, t = m.peak()
            row = {"depth_m": m.depth_m, "max_vertical_stress_Pa": s, "x_of_max_m": round(x, 6),
                   "y_of_max_m": round(y, 6), "time_of_max_s": round(t, 6) if math.isfinite(t) else None,
                   "centre_line_max_vertical_stress_Pa": self._centre_line_Pa(m.depth_m),
                   "resolution_m": round(m.grid.cell_m, 9), "time_stride": m.time_stride}
            if self.precompression_Pa is not None:
                pc = self.precompression_at(index)
                ratio = float(np.max(m.max_stress_Pa / pc))
                row.update({"precompression_Pa": float(np.max(pc)), "max_stress_ratio": ratio,
                            "area_moderate_risk_m2": round(m.area_above_m2(RISK_RATIO_BOUNDS[0] * pc)
                                                           - m.area_above_m2(RISK_RATIO_BOUNDS[1] * pc), 9),
                            "area_above_precompression_m2": m.area_above_m2(pc)})
            rows.append(row)
        return rows

    def metrics(self) -> dict[str, float]:
        """Flat dict of floats for design sweeps (keys carry the unit and the depth in mm)."""
        peak, mean = self.ground_pressure_Pa()
        out = {"peak_ground_pressure_Pa": peak, "mean_ground_pressure_Pa": mean,
               "max_soil_sinkage_m": float(self.field.soil_sinkage_m.max(initial=0.0)),
               "footprint_area_m2": self.footprint.loaded_area_m2}
        if self.ground is not None:
            out.update(self.ground.metrics())
        for row in self.depth_rows():
            tag = f"{row['depth_m'] * 1000:g}_mm"
            out[f"max_vertical_stress_Pa_at_{tag}"] = row["max_vertical_stress_Pa"]
            if self.precompression_Pa is not None:
                out[f"max_stress_ratio_at_{tag}"] = row["max_stress_ratio"]
                out[f"area_above_precompression_m2_at_{tag}"] = row["area_above_precompression_m2"]
        return {k: float(v) for k, v in out.items()}


def assess_compaction(result: Result, xi: float = DEFAULT_XI, depths_m=DEFAULT_DEPTHS_M,
                      precompression_Pa: float | None = None, cell_m: float = DEFAULT_CELL_M,
                      time_stride: int | None = None, strip_width_m: float | None = None,
                      source: str = "result", previous: Result | None = None) -> CompactionAssessment:
    """Footprint, rut and vertical soil stress of a run (module notes for the conventions).

    On a soil with memory the rut is the permanent one and the passes and loading history per
    node are reported (:mod:`.memory`). With ``previous`` (the result of the pass before, on the
    same ground) the risk of this pass is judged against the accumulated state: per cell the
    precompression stress max(sigma_pc, sigma_z of the previous pass) at each depth.

    Parameters
    ----------
    result : Result
        A run with contact-point channels.
    xi : float
        Concentration factor in (0, 20]. [-]
    depths_m : sequence of float
        Depths below the loaded surface for the stress maps. [m]
    precompression_Pa : float, optional
        Soil precompression stress sigma_pc; without it no risk is assessed. [Pa]
    cell_m : float
        Footprint cell (the stress maps have their own grids, :func:`depth_resolution_m`). [m]
    time_stride : int, optional
        Evaluate the stress every k-th sample (default: automatic per depth,
        :func:`~bunker_exudyn.studies.analysis.compaction.maps.auto_time_stride`).
    strip_width_m : float, optional
        Lateral width of the contact patches (default: from the recorded positions). [m]
    source : str
        Name of the result in error messages.
    previous : Result, optional
        The earlier pass (its stress maps raise the precompression stress); needs
        ``precompression_Pa``.
    """
    depths = _check_settings(xi, depths_m, cell_m, precompression_Pa, time_stride)
    if previous is not None and precompression_Pa is None:
        raise CompactionError("previous", "the accumulated state of an earlier pass needs a precompression stress")
    field = contact_field(result, source, strip_width_m)
    if not field.loaded.any():
        raise CompactionError(source, "no contact point carries load at any sample (nothing touches deformable ground)")
    fp = footprint(field, cell_m)
    maps = tuple(max_vertical_stress_map(field, z, xi, time_stride=time_stride) for z in depths)
    _, x, y, t = maps[0].peak()
    k = int(np.argmin(np.abs(field.time_s - t)))
    ea = np.array([math.cos(field.heading_rad[k]), math.sin(field.heading_rad[k])])
    centre = field.path_m[k] + ((np.array([x, y]) - field.path_m[k]) @ ea) * ea
    columns = np.array([[x, y], centre])
    profile_depths = np.union1d(np.linspace(0.5 * depths[0], 1.2 * depths[-1], 24), depths)
    profile = max_stress_profile_Pa(field, columns[:, 0], columns[:, 1], profile_depths, xi,
                                    spacing_m=depth_resolution_m(depths[0]), time_stride=time_stride)
    ground = GroundMemory.of(result)
    raised = None
    if previous is not None:
        earlier = contact_field(previous, "previous pass", strip_width_m)
        raised = tuple(np.maximum(precompression_Pa, earlier_map(earlier, m, xi, time_stride)) for m in maps)
    return CompactionAssessment(field, float(xi), precompression_Pa, fp, rut_profile(fp, field, ground), maps,
                                profile_depths, columns, profile, ground, raised)


def earlier_map(earlier: ContactField, now: StressMap, xi: float, time_stride: int | None) -> np.ndarray:
    """The largest vertical stress an earlier pass put on the cells of the stress map ``now``
    (at its depth, on its grid; cells the earlier pass did not reach: 0). [Pa]"""
    before = max_vertical_stress_map(earlier, now.depth_m, xi, time_stride=time_stride)
    x, y = np.meshgrid(now.grid.x_centres_m, now.grid.y_centres_m)
    return before.grid.sample(before.max_stress_Pa, x, y)


def compaction_metrics(result: Result, xi: float = DEFAULT_XI, depths_m=DEFAULT_DEPTHS_M,
                       precompression_Pa: float | None = None, cell_m: float = DEFAULT_CELL_M,
                       time_stride: int | None = None) -> dict[str, float]:
    """Compaction metrics of a run as a flat dict of floats (for design sweeps).

    Keys: ``peak_ground_pressure_Pa``, ``mean_ground_pressure_Pa`` (time mean of total normal
    force over loaded contact area), ``max_soil_sinkage_m`` (elastic soil: maximum, not a
    permanent rut), ``footprint_area_m2``, and per depth (e.g. ``..._at_100_mm``)
    ``max_vertical_stress_Pa_at_*``; with ``precompression_Pa`` also ``max_stress_ratio_at_*``
    and ``area_above_precompression_m2_at_*``. Arguments as :func:`assess_compaction`.
    """
    return assess_compaction(result, xi, depths_m, precompression_Pa, cell_m, time_stride).metrics()


def _write_csv(path: Path, rows: list[dict]) -> Path:
    stream = io.StringIO(newline="")
    w = csv.DictWriter(stream, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    return write_text_atomic(path, stream.getvalue())


def _colour_bar(fig, ax, mappable, label: str):
    """A colour bar as tall as its map, in an axis of its own beside it (so that neither the
    map's title nor a neighbour overlaps it)."""
    from mpl_toolkits.axes_grid1 import make_axes_locatable
    return fig.colorbar(mappable, cax=make_axes_locatable(ax).append_axes("right", size="4%", pad=0.08), label=label)


def _panel_height_in(grid: Grid, width_in: float) -> float:
    """Height of a map panel ``width_in`` wide that shows ``grid`` at equal scale, with room for
    its title and axis labels (at least 2.5 in, at most 7 in). [in]"""
    return min(max(width_in * grid.ny / max(grid.nx, 1) + 1.3, 2.5), 7.0)


def _map_panel(fig, ax, grid: Grid, values: np.ndarray, label: str, title: str, path_m=None, **kw):
    """One map on ``grid`` (NaN blank) with its colour bar (returned) and the chassis path."""
    mesh = ax.pcolormesh(grid.x_edges_m, grid.y_edges_m, np.ma.masked_invalid(values), shading="flat", **kw)
    ax.set_aspect("equal")
    bar = _colour_bar(fig, ax, mesh, label)
    if path_m is not None:
        ax.plot(path_m[:, 0], path_m[:, 1], "k-", lw=0.8, label="chassis path")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    return bar


def plot_assessment(a: CompactionAssessment, out_dir: Path) -> list[Path]:
    """footprint.png, rut_profile.png, stress_depth.png, stress_maps.png and (with a
    precompression stress) risk_maps.png in ``out_dir``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    files = []
    fp, path = a.footprint, a.field.path_m
    fig, ax = plt.subplots(2, 2, figsize=(12, 2 * _panel_height_in(fp.grid, 5.0) + 0.6))
    never = fp.peak_pressure_Pa <= 0
    _map_panel(fig, ax[0, 0], fp.grid, np.where(never, np.nan, fp.peak_pressure_Pa / 1e3), "kPa",
               "peak contact pressure", path)
    _map_panel(fig, ax[0, 1], fp.grid, fp.mean_pressure_Pa / 1e3, "kPa", "time-mean pressure while loaded", path)
    _map_panel(fig, ax[1, 0], fp.grid, np.where(never, np.nan, fp.contact_time_s), "s", "contact time", path)
    if a.ground is None:
        _map_panel(fig, ax[1, 1], fp.grid, np.where(never, np.nan, fp.max_soil_sinkage_m * 1e3), "mm",
                   "rut depth = max soil sinkage (elastic soil)", path)
    else:
        _ground_panel(fig, ax[1, 1], a.ground, a.ground.permanent_sinkage_m * 1e3, "mm", "permanent rut", path)
    fig.suptitle(f"Footprint of both tracks on a {fp.grid.cell_m * 100:g} cm grid: contact pressure, contact time "
                 f"and rut (the line: the chassis path)")
    fig.tight_layout()
    files.append(out_dir / "footprint.png")
    save_figure(fig, files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(a.rut.station_m, a.rut.left_m * 1e3, label="left track")
    ax.plot(a.rut.station_m, a.rut.right_m * 1e3, label="right track")
    ax.set_xlabel("distance travelled by the chassis [m]")
    if a.ground is None:
        ax.set_ylabel("rut depth = max soil sinkage [mm]")
        ax.set_title("rut depth along the path (elastic soil: maximum sinkage, no permanent rut)", fontsize=9)
    else:
        ax.set_ylabel("permanent rut depth [mm]")
        ax.set_title("rut the ground kept along the path (soil with memory)", fontsize=9)
    ax.ticklabel_format(useOffset=False)
    ax.legend()
    fig.tight_layout()
    files.append(out_dir / "rut_profile.png")
    save_figure(fig, files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 6))
    rows = a.depth_rows()
    ax.plot([r["max_vertical_stress_Pa"] / 1e3 for r in rows], [r["depth_m"] for r in rows], "ko-",
            label="maximum over the ground")
    (xp, yp), (xc, yc) = a.profile_points_m
    ax.plot(a.profile_Pa[:, 0] / 1e3, a.profile_depths_m, "r-", label=f"under the peak ({xp:.2f}, {yp:.2f}) m")
    ax.plot(a.profile_Pa[:, 1] / 1e3, a.profile_depths_m, "b--", label=f"vehicle centre line ({xc:.2f}, {yc:.2f}) m")
    if a.precompression_Pa is not None:
        ax.axvline(a.precompression_Pa / 1e3, color="grey", ls=":", label="precompression stress")
    ax.invert_yaxis()
    ax.set_xlabel("max vertical stress over time sigma_z [kPa]")
    ax.set_ylabel("depth below the contact [m]")
    ax.set_title(f"Froehlich/Soehne, xi = {a.xi:g}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    files.append(out_dir / "stress_depth.png")
    save_figure(fig, files[-1], dpi=110)
    plt.close(fig)

    if a.ground is not None:
        fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
        loaded = a.ground.max_soil_sinkage_m > 0.0
        _ground_panel(fig, ax[0], a.ground, np.where(loaded, a.ground.permanent_sinkage_m * 1e3, np.nan), "mm",
                      "permanent rut", path)
        _ground_panel(fig, ax[1], a.ground, np.where(loaded, a.ground.passes, np.nan), "passes",
                      "passes over each node", path)
        fig.tight_layout()
        files.append(out_dir / "ground_memory.png")
        save_figure(fig, files[-1], dpi=110)
        plt.close(fig)

    n = len(a.stress)
    cmap = ListedColormap(["#4daf4a", "#ffd92f", "#e41a1c"])
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], cmap.N)
    kinds = [("stress_maps.png", None)] + ([("risk_maps.png", a.precompression_Pa)] if a.precompression_Pa else [])
    for name, pc in kinds:
        fig, ax = plt.subplots(1, n, figsize=(4.5 * n, _panel_height_in(a.stress[-1].grid, 3.6) + 0.6), squeeze=False)
        for index, (axis, m) in enumerate(zip(ax[0], a.stress)):
            if pc is None:
                _map_panel(fig, axis, m.grid, m.max_stress_Pa / 1e3, "kPa", f"max sigma_z at {m.depth_m:g} m", path)
            else:
                ratio = m.max_stress_Pa / a.precompression_at(index)
                risk = np.where(ratio >= NEGLIGIBLE_RATIO, compaction_risk_class(ratio), np.nan)
                what = (f"sigma_pc = {a.precompression_Pa / 1e3:g} kPa" if a.precompression_maps_Pa is None
                        else f"sigma_pc >= {a.precompression_Pa / 1e3:g} kPa, raised by the earlier pass")
                bar = _map_panel(fig, axis, m.grid, risk, "risk class", f"risk at {m.depth_m:g} m ({what})", path,
                                 cmap=cmap, norm=norm)
                bar.set_ticks(range(len(RISK_CLASSES)), labels=RISK_CLASSES)
        fig.suptitle(f"Compaction risk by depth: sigma_z / sigma_pc low < 0.5, moderate < 1, high >= 1, "
                     f"blank < {NEGLIGIBLE_RATIO:g} (Froehlich/Soehne, xi = {a.xi:g})" if pc else
                     f"Vertical soil stress sigma_z by depth, the maximum over the run (Froehlich/Soehne, "
                     f"concentration factor xi = {a.xi:g})")
        fig.tight_layout()
        files.append(out_dir / name)
        save_figure(fig, files[-1], dpi=110)
        plt.close(fig)
    return files


def _ground_panel(fig, ax, ground: GroundMemory, values: np.ndarray, label: str, title: str, path_m=None):
    """A map of the ground's memory on its node grid (nodes at the cell centres)."""
    h = 0.5 * ground.cell_m
    extent = (ground.x_m[0] - h, ground.x_m[-1] + h, ground.y_m[0] - h, ground.y_m[-1] + h)
    image = ax.imshow(values, origin="lower", extent=extent, aspect="equal")
    if path_m is not None:
        ax.plot(path_m[:, 0], path_m[:, 1], "w--", lw=0.8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    _colour_bar(fig, ax, image, label)


def run_assessment(result_path: str | Path, out_dir: str | Path, xi: float = DEFAULT_XI,
                   depths_m=DEFAULT_DEPTHS_M, precompression_Pa: float | None = None,
                   cell_m: float = DEFAULT_CELL_M, time_stride: int | None = None,
                   previous_path: str | Path | None = None, placement=None) -> dict:
    """Assess a result file and write its tables and plots (the ``compaction`` command).

    Writes ``compaction_depths.csv`` (one row per depth), ``rut_profile.csv`` and the plots of
    :func:`plot_assessment` into ``out_dir`` and, with a
    :class:`~bunker_exudyn.studies.analysis.compaction.geotiff.Placement` (or ``"terrain"``: the one a run
    on a DEM terrain records), the maps as GeoTIFF layers
    (:func:`~bunker_exudyn.studies.analysis.compaction.geotiff.write_layers`; the ``gis`` extra); returns
    the JSON summary (metrics, per-depth rows, settings, files).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise CompactionError(str(out_dir), "--out must be a directory (a file of that name exists)")
    result = load_result(result_path)
    previous = None if previous_path is None else load_result(previous_path)
    a = assess_compaction(result, xi, depths_m, precompression_Pa, cell_m, time_stride, source=str(result_path),
                          previous=previous)
    out.mkdir(parents=True, exist_ok=True)
    rows = a.depth_rows()
    files = [_write_csv(out / "compaction_depths.csv", rows),
             _write_csv(out / "rut_profile.csv", [{"station_m": s, "left_rut_depth_m": l, "right_rut_depth_m": r}
                                                  for s, l, r in zip(a.rut.station_m, a.rut.left_m, a.rut.right_m)])]
    if a.ground is not None:
        files.append(_write_csv(out / "ground_memory.csv", a.ground.rows() or [{"x_m": None}]))
    files += plot_assessment(a, out)
    if placement is not None:
        from bunker_exudyn.studies.analysis.compaction.geotiff import Placement, write_layers  # geotiff reads this module
        if placement == "terrain":  # the run's DEM terrain says where its frame lies
            placement = Placement.of_terrain(result.attributes)
        files += write_layers(a, out, placement)
    floor = rigid_floor(result)
    summary = {"result": str(result_path), "xi": a.xi, "depths_m": [m.depth_m for m in a.stress],
               "rigid_floor": floor, "precompression_Pa": precompression_Pa, "cell_m": cell_m,
               "samples": int(a.field.time_s.size), "metrics": a.metrics(), "depths": rows,
               "risk_classes": {"low": "sigma_z/sigma_pc < 0.5", "moderate": "0.5 <= ratio < 1", "high": "ratio >= 1"},
               "rut_depth_note": a.rut_note, "accumulated_from": None if previous_path is None else str(previous_path),
               "files": [str(f) for f in files]}
    summary["verdict"] = verdict_lines(summary)
    return summary


def rigid_floor(result: Result) -> str | None:
    """The soil's name if the run was on a rigid floor (its soil file says ``is_rigid``: the
    ground cannot compact), else None (also for a soil that cannot be read back)."""
    from bunker_exudyn.params.soils import SoilError, load_soil
    name = str(result.attributes.get("soil", ""))
    try:
        return name if name and load_soil(name).is_rigid else None
    except (SoilError, OSError, ValueError):
        return None


def verdict_lines(summary: dict) -> list[str]:
    """One line per depth: the peak vertical stress [kPa] and, with a precompression stress, its
    ratio to it and the risk class (:data:`RISK_CLASSES` by :data:`RISK_RATIO_BOUNDS`) with the
    areas at moderate and high risk; first a line naming a rigid floor."""
    lines = []
    if summary.get("rigid_floor"):
        lines.append(f"the run was on a rigid floor ({summary['rigid_floor']}): that ground does not compact; the "
                     f"stresses below are those a soil would take under the measured pressures")
    for row in summary["depths"]:
        stress_kPa = 1e-3 * row["max_vertical_stress_Pa"]
        head = f"at {row['depth_m']:g} m: peak vertical stress {stress_kPa:.1f} kPa"
        pc = row.get("precompression_Pa")
        if pc is None:
            lines.append(f"{head} (no verdict: give --precompression-kPa)")
            continue
        ratio = row["max_stress_ratio"]
        risk = RISK_CLASSES[int(ratio >= RISK_RATIO_BOUNDS[0]) + int(ratio >= RISK_RATIO_BOUNDS[1])]
        lines.append(f"{head} = {ratio:.2f} x the precompression stress {1e-3 * pc:.0f} kPa: {risk} risk "
                     f"(area at moderate risk or above {row['area_moderate_risk_m2']:.2f} m^2, above the precompression "
                     f"stress {row['area_above_precompression_m2']:.2f} m^2)")
    return lines
