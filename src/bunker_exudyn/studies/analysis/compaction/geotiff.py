"""The compaction maps as georeferenced GeoTIFF layers, for a GIS (issue 33, its output side).

A run's world frame is local: x, y in metres from where the run's coordinates start (REP 103,
z up). :class:`Placement` puts it in a projected coordinate reference system: the world origin
at (easting, northing) and the world x axis at an azimuth from east (counter-clockwise, so 0 =
x east, y north; the frame is ENU). :func:`write_layers` writes, with rasterio (the ``gis``
extra), one GeoTIFF per grid of the assessment:

* ``footprint.tif``: peak and time-mean contact pressure [Pa], contact time [s] and the deepest
  soil sinkage [m] per cell of the footprint grid;
* ``stress_<depth>m.tif`` per depth: the largest vertical stress over time [Pa] and, with a
  precompression stress, the risk class (0 low, 1 moderate, 2 high, as the risk maps);
* ``ground_memory.tif`` on a soil with memory: the permanent rut [m] and the passes per node.

Each band has a name (its description) and a unit (the band's ``units``); cells the tracks never
loaded are nodata (:data:`NODATA`). Rows run north to south, as GIS rasters do.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.io.safe_files import atomic_target
from bunker_exudyn.params.dem import check_raster_file, import_rasterio
from bunker_exudyn.schema import InputError
from bunker_exudyn.studies.analysis.compaction.assessment import NEGLIGIBLE_RATIO, compaction_risk_class

#: The value of a cell the tracks never loaded. [-]
NODATA = -9999.0


class GeoError(InputError):
    """A placement or output the GeoTIFF writer cannot take; one line."""


@dataclass(frozen=True)
class Placement:
    """Where the run's world frame lies in a projected CRS.

    Parameters
    ----------
    crs : str
        A projected coordinate reference system in metres, e.g. ``EPSG:32632`` (UTM 32N). [-]
    easting_m, northing_m : float
        The world origin's coordinates in ``crs``. [m]
    x_azimuth_deg : float
        Direction of the world x axis, counter-clockwise from east. [deg]
    """

    crs: str
    easting_m: float
    northing_m: float
    x_azimuth_deg: float = 0.0

    @classmethod
    def of_terrain(cls, attributes: dict) -> "Placement":
        """The placement a run on a DEM terrain records (its attribute ``terrain_georeference``,
        params.dem); GeoError for a run on a terrain without one."""
        import json
        georeference = attributes.get("terrain_georeference")
        if isinstance(georeference, str):
            georeference = json.loads(georeference)
        if not isinstance(georeference, dict):
            raise GeoError("--crs terrain: the run's terrain has no georeference (not a DEM terrain); give the "
                           "CRS and --origin-en")
        return cls(str(georeference["crs"]), float(georeference["origin_easting_m"]),
                   float(georeference["origin_northing_m"]))

    def checked_crs(self):
        """The rasterio CRS, or GeoError: not a CRS, or one not in metres (a geographic CRS)."""
        rasterio = _rasterio()
        if os.path.exists(self.crs):  # a file naming the CRS: GDAL reads it (a pipe would block)
            check_raster_file(self.crs, GeoError, "--crs")
        try:
            crs = rasterio.crs.CRS.from_user_input(self.crs)
        except rasterio.errors.CRSError as exc:
            raise GeoError(f"--crs {self.crs}: not a coordinate reference system ({exc})") from None
        if not crs.is_projected:
            raise GeoError(f"--crs {self.crs}: a geographic CRS (degrees); give a projected CRS in metres, "
                           f"e.g. the UTM zone of the field (EPSG:326NN)")
        return crs

    def transform(self, x_edge_m: float, y_top_m: float, cell_m: float):
        """The affine map (column, row) -> (easting, northing) of a north-up raster whose column 0
        starts at world x ``x_edge_m`` and whose row 0 is the cell row below world y ``y_top_m``."""
        from affine import Affine
        c, s = math.cos(math.radians(self.x_azimuth_deg)), math.sin(math.radians(self.x_azimuth_deg))
        return Affine(cell_m * c, cell_m * s, self.easting_m + c * x_edge_m - s * y_top_m,
                      cell_m * s, -cell_m * c, self.northing_m + s * x_edge_m + c * y_top_m)


def _rasterio():
    return import_rasterio(GeoError, "GeoTIFF output")


def write_raster(path: Path, placement: Placement, crs, x_edges_m: np.ndarray, y_edges_m: np.ndarray,
                 bands: list[tuple[str, str, np.ndarray]]) -> Path:
    """One GeoTIFF of (name, unit, values (ny, nx) on the cell edges ``x_edges_m``, ``y_edges_m``
    with rows at increasing y) bands in ``crs`` (:meth:`Placement.checked_crs`); NaN becomes
    :data:`NODATA`. Written atomically."""
    rasterio = _rasterio()
    cell = float(x_edges_m[1] - x_edges_m[0])
    stack = np.stack([np.where(np.isfinite(v), v, NODATA)[::-1] for _, _, v in bands]).astype(np.float32)
    profile = {"driver": "GTiff", "width": stack.shape[2], "height": stack.shape[1], "count": len(bands),
               "dtype": "float32", "crs": crs, "nodata": NODATA,
               "transform": placement.transform(float(x_edges_m[0]), float(y_edges_m[-1]), cell)}
    with atomic_target(path) as temporary:
        with rasterio.open(temporary, "w", **profile) as dst:
            dst.write(stack)
            for k, (name, unit, _) in enumerate(bands, start=1):
                dst.set_band_description(k, name)
                dst.update_tags(k, units=unit)
            dst.units = tuple(unit for _, unit, _ in bands)
            dst.update_tags(frame="world x, y of the run placed by origin (easting, northing) and x azimuth",
                            origin_easting_m=str(placement.easting_m), origin_northing_m=str(placement.northing_m),
                            x_azimuth_deg=str(placement.x_azimuth_deg))
    return path


def write_layers(assessment, out_dir: Path, placement: Placement) -> list[Path]:
    """The GeoTIFFs of a :class:`~bunker_exudyn.studies.analysis.compaction.assessment.CompactionAssessment`
    (module text) in ``out_dir``; returns their paths."""
    crs = placement.checked_crs()  # a bad CRS fails before any file is written
    a, out = assessment, Path(out_dir)
    fp = a.footprint
    never = fp.peak_pressure_Pa <= 0.0
    files = [write_raster(out / "footprint.tif", placement, crs, fp.grid.x_edges_m, fp.grid.y_edges_m, [
        ("peak_contact_pressure_Pa", "Pa", np.where(never, np.nan, fp.peak_pressure_Pa)),
        ("mean_contact_pressure_Pa", "Pa", np.where(never, np.nan, fp.mean_pressure_Pa)),
        ("contact_time_s", "s", np.where(never, np.nan, fp.contact_time_s)),
        ("max_soil_sinkage_m", "m", np.where(never, np.nan, fp.max_soil_sinkage_m))])]
    for index, m in enumerate(a.stress):
        loaded = m.max_stress_Pa > 0.0
        bands = [("max_vertical_stress_Pa", "Pa", np.where(loaded, m.max_stress_Pa, np.nan))]
        if a.precompression_Pa is not None:
            ratio = m.max_stress_Pa / a.precompression_at(index)
            bands.append(("risk_class", "0 low, 1 moderate, 2 high",
                          np.where(ratio >= NEGLIGIBLE_RATIO, compaction_risk_class(ratio), np.nan)))
        files.append(write_raster(out / f"stress_{m.depth_m:g}m.tif", placement, crs, m.grid.x_edges_m, m.grid.y_edges_m,
                                  bands))
    g = a.ground
    if g is not None and g.x_m.size > 1 and g.y_m.size > 1:
        h = 0.5 * g.cell_m
        loaded = g.max_soil_sinkage_m > 0.0
        files.append(write_raster(out / "ground_memory.tif", placement, crs, np.append(g.x_m - h, g.x_m[-1] + h),
                                  np.append(g.y_m - h, g.y_m[-1] + h), [
                                      ("permanent_rut_m", "m", np.where(loaded, g.permanent_sinkage_m, np.nan)),
                                      ("passes", "-", np.where(loaded, g.passes, np.nan))]))
    return files
