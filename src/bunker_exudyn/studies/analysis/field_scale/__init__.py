"""Compaction at field scale (issue 33; ``bunker-exudyn field``; docs/compaction.md, field scale):
footprints of the full model in a library (:mod:`.footprints`), traffic from GNSS logs and
coverage plans (:mod:`.traffic`), the stamping engine (:mod:`.engine`) and the assessment with its
GeoTIFF layers, summary and report (:mod:`.assessment`).

From Python (the package root has the names)::

    import bunker_exudyn as bx
    crs, origin = bx.dem_frame("dem.tif")
    traffic = bx.read_traffic("gnss.csv", crs, origin)
    a = bx.assess_field("dem.tif", bx.SoilClassTable.load("soils.toml"), traffic,
                        bx.FootprintLibrary.load("library"), soil_raster="classes.tif")
    bx.write_field_outputs(a, "field")
"""
from __future__ import annotations

from bunker_exudyn.params.field_soils import CompressionParameters, SoilClassTable
from bunker_exudyn.studies.analysis.field_scale.assessment import (
    FieldAssessment, FieldError, assess_field, dem_frame, field_extent, write_field_outputs)
from bunker_exudyn.studies.analysis.field_scale.footprints import (
    Footprint, FootprintLibrary, FootprintSpec, OnDemand, build_footprint, build_library, footprint_from_result)
from bunker_exudyn.studies.analysis.field_scale.traffic import (
    Path2, coverage_plan, drive_with_reduced_model, motion_samples, read_traffic)

__all__ = ["CompressionParameters", "FieldAssessment", "FieldError", "Footprint", "FootprintLibrary", "FootprintSpec",
           "OnDemand", "Path2", "SoilClassTable", "assess_field", "build_footprint", "build_library", "coverage_plan",
           "dem_frame", "drive_with_reduced_model", "field_extent", "footprint_from_result", "motion_samples",
           "read_traffic", "write_field_outputs"]
