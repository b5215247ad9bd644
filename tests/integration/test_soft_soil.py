"""Vehicle on deformable soil (the paper's outdoor sandy loam): balance and contact channels.

Independent truths: static equilibrium (total vertical ground reaction = m g once settled), the
series law at every loaded point (soil pressure k dz^n equals the contact pressure, paper
Sec. 2.4), and the bounds of a uniformly loaded plate (Bekker): the mean soil sinkage under the
vehicle cannot be smaller than that of the whole weight spread over both full track footprints.
"""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.simulation.study import Study, rest_inputs
from bunker_exudyn.physics.closed_form import static_plate_sinkage
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain


@pytest.fixture(scope="module")
def soft_rest(params):
    soil = load_soil("sandy_loam_paper")
    study = Study("rest", params, FlatTerrain(soil), rest_inputs(0.1), duration_s=0.1, elements_per_track=80,
                  settle_s=0.4)
    return study, study.run()


def test_weight_equals_ground_reaction_on_sand(soft_rest):
    study, result = soft_rest
    assert result.completed, result.status
    weight = result.attributes["total_mass_kg"] * study.params.environment.gravity_m_per_s2
    # 1 %: the settling transient (drop into the soil) has decayed to well below this by 0.4 s
    assert result["ground/normal_force_N"][-5:].mean() == pytest.approx(weight, rel=0.01)


def test_element_channels_are_consistent(soft_rest):
    study, result = soft_rest
    soil = load_soil("sandy_loam_paper")
    k = soil.k_c_N_per_m_n1 / study.params.belt.width_m + soil.k_phi_N_per_m_n2
    for side in ("left", "right"):
        dz = result[f"track_{side}/point_soil_sinkage_m"][-1]
        p = result[f"track_{side}/point_pressure_Pa"][-1]
        loaded = np.isfinite(dz) & (dz > 1e-4)
        assert loaded.sum() > 20  # the tracks stand on many points
        # p = k dz^n + (viscous part): the vehicle is still sinking slowly (the soil damping
        # k_vt = 530 kPa s/m gives a settling time constant k_vt / k_tangent of about 0.2 s), so
        # the contact pressure exceeds the static Bekker pressure; the excess over k_vt is the
        # sinking rate (c_eff = k_vt here: the soil is 200x softer than the rubber), measured
        # 2-5 mm/s at 0.5 s after touch-down, bounded by 1 cm/s
        excess = p[loaded] - k * dz[loaded] ** soil.n
        assert excess.min() > -1e-6 * p[loaded].max()
        assert (excess / soil.damping_k_vt_Pa_s_per_m).max() < 1e-2
        elem = result[f"track_{side}/element_soil_sinkage_m"][-1]
        assert elem.shape == (80,)
        np.testing.assert_allclose(elem, np.nanmax(np.where(np.isfinite(dz), dz, 0.0), axis=1), rtol=1e-12)
        grouser = result[f"track_{side}/element_grouser_sinkage_m"][-1]
        # element 13 (index 12) carries a full grouser (paper Fig. 19)
        assert np.isfinite(grouser[12])


def test_sinkage_is_at_least_the_uniform_plate_value(soft_rest):
    study, result = soft_rest
    soil = load_soil("sandy_loam_paper")
    weight = result.attributes["total_mass_kg"] * study.params.environment.gravity_m_per_s2
    b = study.params.belt.width_m
    # the whole weight on both tracks' flat footprints (about 0.6 m each): a lower bound for the
    # deepest sinkage, since the real pressure is concentrated under the wheels and grousers
    z_uniform = static_plate_sinkage(weight / (2 * b * 0.6), b, soil.k_c_N_per_m_n1, soil.k_phi_N_per_m_n2, soil.n)
    deepest = max(result[f"track_{s}/element_soil_sinkage_m"][-1].max() for s in ("left", "right"))
    assert z_uniform < deepest < 10 * z_uniform


def test_chassis_sinks_and_stays_put(soft_rest):
    _, result = soft_rest
    pos = result["chassis/position_m"]
    # still settling into the sand, but slowly; no horizontal creep beyond 1 mm in 0.1 s
    assert abs(pos[-1, 2] - pos[0, 2]) < 1e-3
    assert np.linalg.norm(pos[-1, :2] - pos[0, :2]) < 1e-3
