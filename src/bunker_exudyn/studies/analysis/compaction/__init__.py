"""Soil compaction assessment of a run on deformable soil (``bunker-exudyn compaction``).

Input: the contact-point field that a run records, ``track_{left,right}/point_position_m``
(T, elements, P, 3, world), ``point_pressure_Pa`` and ``point_soil_sinkage_m`` (T, elements, P),
the result attribute ``contact_point_area_m2`` (area of every point) and ``chassis/position_m``
and ``chassis/rpy_rad`` (path and heading).

* **Footprint map** (:func:`footprint`): the contact pressure binned onto a ground grid; per cell
  the peak and the time-mean pressure while loaded, and the contact time.
* **Rut depth** (:func:`rut_profile`): on an elastic soil (the paper's) per ground cell the
  maximum soil sinkage reached, and its profile along the chassis path: the Bekker contact is
  elastic, a point's soil sinkage returns to zero once it is unloaded, so "rut depth" is the
  *maximum soil sinkage that the cell experienced*. On a soil with memory (unloading parameters,
  :mod:`bunker_exudyn.physics.soil_memory`) it is the permanent rut the ground kept, with the
  passes and the peak pressure of each pass per node (:mod:`.memory`), and a later pass can be
  judged against the precompression stress raised by the earlier one.
* **Vertical soil stress** (:func:`vertical_stress_Pa`, :func:`max_vertical_stress_map`): the
  Boussinesq / Froehlich / Soehne point-load solution with concentration factor xi, superposed
  over the contact patches, maximum over time under every ground cell at chosen depths, and the
  compaction risk against a precompression stress (:func:`compaction_risk_class`).

Conventions and simplifications
-------------------------------
* Every contact point carries the normal force p A of its patch; it is applied as a *vertical*
  point load at the point's horizontal position (flat ground; on a slope the normal is tilted by
  the slope angle, which is ignored).
* A point's patch is a rectangle of the point's area: across the track the strip width of the
  point (the lateral spacing of an element's points, read from the recorded positions), along
  the track area / width, aligned with the chassis heading. For binning and for the stress
  integral each patch is split into equal sub-patches no larger than a chosen spacing, each
  carrying its share of the force (force is conserved exactly).
* Depths are measured below the loaded surface (the contact is taken as the soil surface, as in
  SoilFlex, Keller et al. 2007); the sinkage of the contact itself (mm to cm) is not added.

References
----------
Boussinesq (1885); Froehlich, *Druckverteilung im Baugrunde* (1934); Soehne, Grundlagen der
Landtechnik 5 (1953) 49-63; Keller, Defossez, Weisskopf, Arvidsson, Richard, *SoilFlex: a model
for prediction of soil stresses and soil compaction due to agricultural field traffic*,
Soil Till. Res. 93 (2007) 391-411; Stettler et al., *Terranimo*, Landtechnik 69 (2014) 132-138
(stress against soil strength); docs/terramechanics.md §8.
"""
from __future__ import annotations

from bunker_exudyn.physics.soil_stress import DEFAULT_XI, point_load_vertical_stress_Pa, vertical_stress_Pa
from bunker_exudyn.studies.analysis.compaction.assessment import (
    CompactionAssessment, DEFAULT_DEPTHS_M, NEGLIGIBLE_RATIO, RISK_CLASSES, RISK_RATIO_BOUNDS,
    assess_compaction, compaction_metrics, compaction_risk_class, plot_assessment, run_assessment)
from bunker_exudyn.studies.analysis.compaction.field import (
    CompactionError, ContactField, DEFAULT_CELL_M, Grid, SubPatches, bin_contact, contact_field, load_result,
    result_from_patches, sample_durations_s)
from bunker_exudyn.studies.analysis.compaction.memory import MEMORY_RUT_NOTE, GroundMemory
from bunker_exudyn.studies.analysis.compaction.maps import (
    Footprint, INFLUENCE_DEPTHS, MAX_AUTO_STRIDE, RUT_NOTE, RutProfile, STRESS_RESOLUTION_PER_DEPTH,
    StressMap, TRAVEL_PER_DEPTH, auto_time_stride, cell_load_vertical_stress_Pa, deposit_loads,
    depth_resolution_m, footprint, max_stress_profile_Pa, max_vertical_stress_map, rut_profile,
    vertical_stress_at_time_Pa)

__all__ = [
    "CompactionAssessment", "CompactionError", "ContactField", "DEFAULT_CELL_M", "DEFAULT_DEPTHS_M", "GroundMemory",
    "MEMORY_RUT_NOTE",
    "DEFAULT_XI", "Footprint", "Grid", "INFLUENCE_DEPTHS", "MAX_AUTO_STRIDE", "NEGLIGIBLE_RATIO",
    "RISK_CLASSES", "RISK_RATIO_BOUNDS", "RUT_NOTE", "RutProfile", "STRESS_RESOLUTION_PER_DEPTH",
    "StressMap", "SubPatches", "TRAVEL_PER_DEPTH", "assess_compaction", "auto_time_stride", "bin_contact",
    "cell_load_vertical_stress_Pa", "compaction_metrics", "compaction_risk_class", "contact_field",
    "deposit_loads", "depth_resolution_m", "footprint", "load_result", "max_stress_profile_Pa",
    "max_vertical_stress_map", "plot_assessment", "point_load_vertical_stress_Pa", "result_from_patches",
    "run_assessment", "rut_profile", "sample_durations_s", "vertical_stress_Pa", "vertical_stress_at_time_Pa"]
