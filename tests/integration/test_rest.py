"""Vehicle at rest on rigid ground: mass budget, centre of mass, weight = ground reaction.

Independent truths: the sum of the parameter-file masses (Table A.2: 180 kg), the mass-weighted
mean of the part centres computed from the track layout, and static equilibrium (the total
vertical ground reaction must equal m g once the settling transient has decayed).
"""
from __future__ import annotations

import numpy as np
import pytest
import exudyn as exu

from bunker_exudyn.model.track_geometry import WHEEL_NAMES, wheel_parameters
from bunker_exudyn.simulation.study import Study, rest_inputs
from bunker_exudyn.simulation.runner import build_model
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain


@pytest.fixture(scope="module")
def rest_result(params):
    study = Study("rest", params, FlatTerrain(load_soil("linoleum")), rest_inputs(0.2), duration_s=0.2,
                  elements_per_track=80, settle_s=0.7, record_element_fields=False)
    return study.run()


def test_mass_budget_is_table_a2(params):
    w = params.wheels
    wheels = w.sprocket.mass_kg + w.idler_1.mass_kg + w.idler_2.mass_kg + w.support_roller.mass_kg + 4 * w.road_wheel.mass_kg
    per_track = wheels + params.belt.mass_kg + params.belt.grouser_count * params.belt.grouser_mass_kg
    expected = params.chassis.mass_kg + 2 * per_track
    assert expected == pytest.approx(180.0, abs=1e-3)  # Table A.2 (our 38-grouser decision)
    drive = rest_inputs(1.0).filtered(50.0)
    _, mbs, model = build_model(params, FlatTerrain(load_soil("linoleum")), drive, 80)
    assert model.total_mass_kg == pytest.approx(expected, rel=1e-12)
    # assembled centre of mass from Exudyn's bodies vs the mass-weighted part centres
    total, moment = 0.0, np.zeros(3)
    for i in range(mbs.systemData.NumberOfObjects()):
        obj = mbs.GetObject(i)
        if obj.get("objectType") != "RigidBody":
            continue
        m = obj["mass"]
        com = np.array(mbs.GetObjectOutputBody(i, exu.OutputVariableType.Position, localPosition=list(obj["centerOfMass"]),
                                               configuration=exu.ConfigurationType.Reference))
        total += m
        moment += m * com
    assert total == pytest.approx(expected, rel=1e-12)
    com_exudyn = moment / total
    # independent estimate from the parameter file and the layout: chassis, wheels, and the
    # belts with their grousers at the chord mid-points
    origin = np.array(mbs.GetNodeOutput(model.chassis_node, exu.OutputVariableType.Position,
                                        configuration=exu.ConfigurationType.Reference)) - model.com_local_m
    parts = [(model.part_masses["chassis"], model.com_local_m)]
    for side, tm in model.tracks.items():
        y = tm.lateral_y_m
        for name in WHEEL_NAMES:
            c = tm.layout.wheel_centres[name]
            parts.append((wheel_parameters(params, name).mass_kg, np.array([c[0], y, c[1]])))
        v = tm.layout.belt_vertices
        mids = 0.5 * (v + np.roll(v, -1, axis=0))
        m_el = (params.belt.mass_kg + params.belt.grouser_count * params.belt.grouser_mass_kg) / len(v)
        parts += [(m_el, np.array([x, y, z])) for x, z in mids]
    est = sum(m * p for m, p in parts) / sum(m for m, _ in parts)
    # left out of the estimate: the 12 link masses (0.6 kg, near the CM) and the grousers' offset
    # below the belt line and their uneven spread over elements: < 1 mm together, hence 2 mm
    assert np.allclose(com_exudyn - origin, est, atol=2e-3)
    assert abs(com_exudyn[1] - origin[1]) < 1e-9  # left/right symmetric


def test_ground_reaction_equals_weight_at_rest(params, rest_result):
    r = rest_result
    assert r.completed, r.status
    weight = r.attributes["total_mass_kg"] * params.environment.gravity_m_per_s2
    fz = r["ground/normal_force_N"]
    # tolerance 0.5 %; the residual is the decaying settling oscillation
    assert fz.mean() == pytest.approx(weight, rel=5e-3)
    assert np.all(np.abs(fz / weight - 1.0) < 0.02)
    v = r["chassis/velocity_m_per_s"]
    assert np.abs(v).max() < 5e-3  # standing still
