"""bunker-exudyn: flexible multibody model of the AgileX BUNKER PRO tracked robot on Exudyn.

Reference: Febbraro, Dutto, Bascetta, Ferretti, "Object-oriented modelling of a tracked vehicle
for agricultural applications", Comput. Electron. Agric. 230 (2025) 109921.

Layers (each imports only from the ones before it): ``jit`` and ``params``/``io`` (the floor),
``physics``, ``model``, ``simulation``, ``studies``, ``cli``. docs/structure.md has the map.

The face at the root (``import bunker_exudyn as bx``), each name imported when first used so that
``import bunker_exudyn`` stays light (:data:`FACE` says where each lives):

* running: ``bx.Simulation`` (one simulation of an experiment, run to its end or stepped:
  ``bx.Simulation(bx.StepSteer(v_m_per_s=0.3), parameters, solver=bx.SolverSettings(...),
  elements_per_track=80, control=bx.RunControl(...)).run()``; the stepping API's
  ``bx.Simulation.create(terrain=..., ...)``), the module ``bx.experiments``,
  ``bx.ImuNoise``, ``bx.make_study(name, bx.RunOptions(...))`` and ``bx.STUDY_NAMES`` (the
  named studies), the experiments themselves (``bx.EXPERIMENTS`` by name, and
  ``bx.StepSteer(v_m_per_s=0.3).study(bx.RunOptions(duration_s=3.0))``, ``bx.Straight``,
  ``bx.Rest``), ``bx.Study`` with ``bx.straight_inputs``, ``bx.SolverSettings``,
  ``bx.RunControl`` (progress, wall-time limit, checkpoints, settle cache, stop of a run),
  ``bx.SettleCache``; what a run writes: ``bx.summarise(study, result)`` and
  ``bx.write_outputs(study, result, summary, folder)``; the energy account's ``bx.MECHANISMS``;
* parameters: ``bx.ParameterSet`` (the vehicle and the terrain with its soil, ``.load(...)`` and
  ``.updated({"belt.x": v, "soil.k_phi_N_per_m_n2": v})``; an experiment's ``.study(options,
  parameters)`` takes it), ``bx.load_vehicle``, ``bx.load_terrain``, ``bx.load_soil``;
* field-scale compaction: ``bx.assess_field`` and ``bx.write_field_outputs`` with
  ``bx.SoilClassTable``, ``bx.FootprintLibrary`` (``bx.FootprintSpec``), ``bx.read_traffic``,
  ``bx.coverage_plan`` and ``bx.dem_frame`` (docs/compaction.md, field scale);
* results: ``bx.Result`` (``Result.from_hdf5``), ``bx.load`` (a result file as an xarray
  DataTree; the ``xarray`` extra) and ``bx.to_dataframe`` (its time series as pandas).
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: The root's names by the module they live in. [-]
_FACE_MODULES: dict[str, tuple[str, ...]] = {
    "bunker_exudyn.simulation.stepping": ("Simulation", "ImuNoise"),
    "bunker_exudyn.simulation.options": ("RunOptions",),
    "bunker_exudyn.simulation.solver": ("SolverSettings",),
    "bunker_exudyn.simulation.study": ("Study", "straight_inputs", "RunControl"),
    "bunker_exudyn.simulation.settling": ("SettleCache",),
    "bunker_exudyn.simulation.energy": ("MECHANISMS",),
    "bunker_exudyn.simulation.experiments": ("Rest", "Straight", "StepSteer"),
    "bunker_exudyn.studies.runs.registry": ("make_study", "STUDY_NAMES", "EXPERIMENTS", "summarise", "write_outputs"),
    "bunker_exudyn.studies.analysis.field_scale": ("assess_field", "write_field_outputs", "SoilClassTable", "FootprintLibrary",
                                          "FootprintSpec", "read_traffic", "coverage_plan", "dem_frame"),
    "bunker_exudyn.params.vehicle": ("load_vehicle",),
    "bunker_exudyn.params.terrain_files": ("load_terrain",),
    "bunker_exudyn.params.parameter_set": ("ParameterSet",),
    "bunker_exudyn.params.soils": ("load_soil",),
    "bunker_exudyn.io.results": ("Result",),
    "bunker_exudyn.io.datasets": ("load", "to_dataframe"),
}
#: The root's names and the modules they live in. [-]
FACE: dict[str, str] = {name: module for module, names in _FACE_MODULES.items() for name in names}
#: Modules the root names as a whole: ``bx.experiments.StepSteer``. [-]
FACE_MODULES: dict[str, str] = {"experiments": "bunker_exudyn.simulation.experiments"}
__all__ = ["__version__", *FACE, *FACE_MODULES]


def __getattr__(name: str):
    """A name of :data:`FACE` (or a module of :data:`FACE_MODULES`), imported on first use."""
    if name in FACE_MODULES:
        return importlib.import_module(FACE_MODULES[name])
    if name in FACE:
        return getattr(importlib.import_module(FACE[name]), name)
    raise AttributeError(f"module 'bunker_exudyn' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(FACE) | set(FACE_MODULES))
