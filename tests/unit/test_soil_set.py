"""``--set soil.<field>=value`` (issue 32): the soil of the terrain takes the value on the command
line, from Python (RunOptions, Simulation.create's overrides) and in sweeps, through one function
(params.soils.with_soil_values); a name that is no soil field is one line naming it."""
from __future__ import annotations

import pytest

from bunker_exudyn.params.soils import SoilError, soil_value_fields
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.settling import terrain_fingerprint
from bunker_exudyn.studies.runs.registry import make_study
from bunker_exudyn.studies.runs.sweep import apply_soil_overrides


def test_soil_values_reach_the_terrain_and_not_the_vehicle():
    options = RunOptions(terrain="sandy_loam_paper", overrides=("soil.k_phi_N_per_m_n2=2.0e6", "soil.cohesion_Pa=500",
                                                               "belt.grouser_height_m=0.015"))
    parameters = options.parameters()
    world = parameters.terrain
    assert world.soil.k_phi_N_per_m_n2 == 2.0e6 and world.soil.cohesion_Pa == 500.0
    assert parameters.vehicle.belt.grouser_height_m == 0.015
    study = make_study("step-steer", options)
    assert study.terrain.soil.k_phi_N_per_m_n2 == 2.0e6
    # the settled state of another soil is never restored for this one
    assert terrain_fingerprint(study.terrain) != terrain_fingerprint(load_terrain("sandy_loam_paper"))
    # the paper's studies take it too
    assert make_study("fig20", options).terrain.soil.k_phi_N_per_m_n2 == 2.0e6


def test_every_soil_of_a_grid_terrain_and_the_sweep_path_is_the_same_function():
    grid = RunOptions(terrain="example_grid", overrides=("soil.friction_angle_deg=30",)).parameters().terrain
    assert {s.friction_angle_deg for s in grid.soils} == {30.0} and grid.default_soil.friction_angle_deg == 30.0
    swept = apply_soil_overrides(load_terrain("example_grid"), {"friction_angle_deg": 30.0})
    assert terrain_fingerprint(swept) == terrain_fingerprint(grid)


def test_bad_soil_overrides_are_one_line():
    with pytest.raises(SoilError, match=r"soil\.k_phi: not a soil field; did you mean 'k_phi_N_per_m_n2'"):
        RunOptions(terrain="sandy_loam_paper", overrides=("soil.k_phi=2e6",)).parameters()
    with pytest.raises(SoilError) as caught:
        RunOptions(terrain="sandy_loam_paper", overrides=("soil.n=-1",)).parameters()
    assert "\n" not in str(caught.value) and "n" in str(caught.value)
    assert "k_phi_N_per_m_n2" in soil_value_fields() and "is_rigid" not in soil_value_fields()
