"""ParameterSet (params/parameter_set.py): the vehicle and the terrain's soil changed together by
dotted paths, the same for --set, sweeps and Python."""
from __future__ import annotations

import pytest

import bunker_exudyn as bx
from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.params.soils import SoilError
from bunker_exudyn.params.vehicle import ParameterError
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies.runs.registry import make_study
from bunker_exudyn.studies.runs.sweep.runner import build_point_study


def test_updated_changes_vehicle_list_components_and_soil_and_leaves_the_original():
    base = ParameterSet.load(profile="physical", terrain="sandy_loam_paper")
    new = base.updated({"belt.bushing_loss_factor": 0.2, "chassis.centre_of_mass_m[1]": 0.3,
                        "soil.k_phi_N_per_m_n2": 1.0e6})
    assert new.vehicle.belt.bushing_loss_factor == 0.2 and new.vehicle.profile == "physical"
    assert new.vehicle.chassis.centre_of_mass_m[1] == 0.3
    assert new.vehicle.chassis.centre_of_mass_m[0] == base.vehicle.chassis.centre_of_mass_m[0]
    assert new.terrain.soil.k_phi_N_per_m_n2 == 1.0e6
    assert base.terrain.soil.k_phi_N_per_m_n2 != 1.0e6 and base.vehicle.belt.bushing_loss_factor != 0.2
    assert new.vehicle.sha256 != base.vehicle.sha256  # the provenance tells them apart
    assert bx.ParameterSet is ParameterSet


def test_bad_paths_and_values_are_one_line_errors_naming_the_path():
    base = ParameterSet.load()
    with pytest.raises(ParameterError, match="belt.no_such_field"):
        base.updated({"belt.no_such_field": 1.0})
    with pytest.raises(SoilError, match="soil.k_fi: not a soil field"):
        base.updated({"soil.k_fi": 1.0})
    with pytest.raises(ParameterError, match="belt.thickness_m\\[0\\]': not a component of a list parameter"):
        base.updated({"belt.thickness_m[0]": 1.0})


def test_set_sweeps_and_python_build_the_same_parameters():
    """One path, three front doors: --set (RunOptions.overrides), a sweep point and
    ParameterSet.updated give equal vehicles and soils (sha256 included)."""
    values = {"belt.bushing_loss_factor": 0.2, "soil.k_phi_N_per_m_n2": 2.0e6}
    by_set = make_study("pivot-turn", RunOptions(terrain="sandy_loam_paper", profile="physical",
                                                 overrides=("belt.bushing_loss_factor=0.2", "soil.k_phi_N_per_m_n2=2e6")))
    by_sweep = build_point_study({"study": "pivot-turn", "terrain": "sandy_loam_paper", "profile": "physical"}, values)
    by_python = make_study("pivot-turn", RunOptions(), ParameterSet.load(profile="physical", terrain="sandy_loam_paper")
                           .updated(values))
    for study in (by_sweep, by_python):
        assert study.params == by_set.params
        assert study.terrain == by_set.terrain
    assert by_python.name == "pivot-turn"
    # the list components reach --set too
    study = make_study("rest", RunOptions(overrides=("chassis.centre_of_mass_m[1]=0.3",)))
    assert study.params.chassis.centre_of_mass_m[1] == 0.3


def test_a_parameter_sets_profile_brings_its_solver_settings():
    """The physical profile's laws need its [solver] settings (rho_inf 0.5, Anderson over 3):
    given as a ParameterSet, the profile is the vehicle's, and the solver follows it, as it does
    for the same profile given as a run option; a solver option given explicitly still wins."""
    physical = ParameterSet.load(profile="physical")
    by_set = bx.StepSteer().study(RunOptions(), physical).solver
    by_option = bx.StepSteer().study(RunOptions(profile="physical")).solver
    assert by_set == by_option
    assert (by_set.spectral_radius, by_set.newton_acceleration_memory) == (0.5, 3)
    authors = bx.StepSteer().study(RunOptions(), ParameterSet.load()).solver
    assert (authors.spectral_radius, authors.newton_acceleration_memory) == (0.8, 0)
    assert bx.StepSteer().study(RunOptions(newton_acceleration=0), physical).solver.newton_acceleration_memory == 0
