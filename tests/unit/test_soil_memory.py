"""Soil with memory (issue 17): the repetitive-loading law against its closed form, the memory
grid's bookkeeping, and the soil files' unloading parameters."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.params import surface as surf
from bunker_exudyn.params.soils import SoilError, load_soil, soil_from_mapping
from bunker_exudyn.physics import laws
from bunker_exudyn.physics.element_contact import soil_constants
from bunker_exudyn.physics.soil_memory import MAX_RECORDED_PASSES, SoilMemory, remember_contacts

SOIL = load_soil("sandy_loam_paper_plastic")
SC = soil_constants(SOIL, 0.15)
K, N, K0 = SC.k_soil, SC.n, SC.k0_unloading
K_RUBBER = 1e7 / 0.006  # the belt's flat face [Pa/m]


def wong(z: float, z_u: float) -> float:
    """Wong (2001) Sec. 2.4.3, written out here independently: virgin Bekker beyond z_u, the
    unloading line p_u - k_u (z_u - z) below it, zero below the rut. [Pa]"""
    p_u, k_u = K * z_u ** N, K0
    if z >= z_u:
        return K * z ** N
    return max(p_u - k_u * (z_u - z), 0.0)


@pytest.mark.parametrize("z_u", [0.004, 0.012, 0.03])
def test_memory_pressure_is_wongs_law_on_every_branch(z_u: float) -> None:
    z_p = z_u - K * z_u ** N / K0
    assert laws.permanent_sinkage(z_u, K, N, K0, 0.0) == pytest.approx(z_p, rel=1e-12)
    for z in np.linspace(0.0, 2.0 * z_u, 41):
        assert laws.memory_soil_pressure(z, z_u, K, N, K0, 0.0) == pytest.approx(wong(z, z_u), rel=1e-12, abs=1e-9)
    # continuous where the branches meet: at z_u (line meets the virgin curve) and at z_p (p = 0)
    for z in (z_u, z_p):
        below = laws.memory_soil_pressure(z * (1 - 1e-12), z_u, K, N, K0, 0.0)
        above = laws.memory_soil_pressure(z * (1 + 1e-12), z_u, K, N, K0, 0.0)
        assert abs(above - below) <= 1e-6 * K * z_u ** N


def test_unloading_slope_grows_with_a_u() -> None:
    assert laws.unloading_stiffness(0.02, 1e6, 5e8) == pytest.approx(1e6 + 5e8 * 0.02)
    assert laws.permanent_sinkage(0.02, K, N, 0.0, 0.0) == 0.0  # no parameters: elastic


@pytest.mark.parametrize("s", [0.0119, 0.01195, 0.0121, 0.02])
def test_series_split_with_memory_balances_soil_and_rubber(s: float) -> None:
    """s = dz + dl cos(theta), k_r dl = p = soil law(dz) on the line and on the virgin curve."""
    z_u, cos_t = 0.012, 0.97
    dz, dl, p, c_soil = laws.series_split_with_memory(s, z_u, K, N, K_RUBBER, cos_t, K0, 0.0)
    if s <= laws.permanent_sinkage(z_u, K, N, K0, 0.0):
        assert (dz, dl, p) == (0.0, 0.0, 0.0)
        return
    assert dz + dl * cos_t == pytest.approx(s, rel=1e-12)
    assert K_RUBBER * dl == pytest.approx(p, rel=1e-12)
    assert wong(dz, z_u) == pytest.approx(p, rel=1e-9)
    assert (c_soil == pytest.approx(1.0 / K0)) == (dz < z_u)


def test_memory_law_is_the_elastic_law_where_nothing_is_remembered() -> None:
    for s, rate in [(0.01, 0.0), (0.01, 0.05), (0.003, -0.02)]:
        elastic = laws.series_pressure(s, rate, K, N, SC.k_vt, K_RUBBER, 1e3, 0.99)
        assert laws.series_pressure_with_memory(s, rate, 0.0, K, N, SC.k_vt, K_RUBBER, 1e3, 0.99, K0, 0.0)[:3] \
            == elastic
        assert laws.series_pressure_with_memory(s, rate, 0.02, K, N, SC.k_vt, K_RUBBER, 1e3, 0.99, 0.0, 0.0)[:3] \
            == elastic


def test_recoverable_energy_is_the_potential_of_the_unloading_line() -> None:
    """Along the line the soil is elastic: d(energy)/dz = p; on the virgin curve the work done
    exceeds the energy stored (the rest stays in the rut), so the dissipation is >= 0."""
    z_u, h = 0.012, 1e-8
    for z in np.linspace(z_u - 0.9 * K * z_u ** N / K0, z_u - h, 7):
        e1 = laws.memory_stored_energy_per_area(z + h, 0.0, K, N, z_u, K0, 0.0)
        e0 = laws.memory_stored_energy_per_area(z - h, 0.0, K, N, z_u, K0, 0.0)
        assert (e1 - e0) / (2 * h) == pytest.approx(wong(z, z_u), rel=1e-5)
    for z in np.linspace(0.001, 0.05, 20):  # virgin loading: z_u follows z
        de = (laws.memory_stored_energy_per_area(z + h, 0.0, K, N, z + h, K0, 0.0)
              - laws.memory_stored_energy_per_area(z, 0.0, K, N, z, K0, 0.0)) / h
        assert 0.0 <= de <= K * z ** N


def _memory(cell: float = 0.01, n: int = 41) -> SoilMemory:
    return SoilMemory.blank(-0.5 * (n - 1) * cell, -0.5 * (n - 1) * cell, cell, n, n)


def test_grid_lookup_is_bilinear_and_minus_one_outside() -> None:
    memory = _memory()
    memory.max_sinkage_m[:] = np.add.outer(0.001 * np.arange(41), 0.0002 * np.arange(41))  # linear in y, x
    surface = memory.surface(surf.analytic_surface(surf.FLAT, 0.0))
    for x, y in [(0.0, 0.0), (0.0133, -0.0771), (0.19, 0.2)]:
        i, j = (x + 0.2) / 0.01, (y + 0.2) / 0.01
        assert surf.memory_max_sinkage(surface, x, y) == pytest.approx(0.001 * j + 0.0002 * i, rel=1e-12)
    assert surf.memory_max_sinkage(surface, 0.21, 0.0) == -1.0
    assert surf.memory_max_sinkage(surface, math.nan, 0.0) == -1.0
    assert surf.memory_max_sinkage(surf.analytic_surface(surf.FLAT, 0.0), 0.0, 0.0) == -1.0


def _tilted_face(pitch_rad: float) -> tuple:
    """One flat point of a 4 cm x 6 cm face pitched nose-up by ``pitch_rad``, centre 8 mm deep."""
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    rot = np.array([[[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]])
    reals = np.array([[0.0, 0.0, 0.0, 0.04 * 0.06, math.inf, 0.0, 0.04, 0.06, 0.0, 0.04]])
    return rot, reals, np.array([[0.0, 0.0, -0.008]])


def test_footprint_writes_the_face_plane_sinkage_at_every_node() -> None:
    """A rigid face pitched by 5 deg: each node under it gets the sinkage of the plane there (on
    a rigid belt the soil sinkage is the total), nodes outside its footprint stay virgin."""
    memory = _memory(cell=0.005)
    surface = memory.surface(surf.analytic_surface(surf.FLAT, 0.0))
    soils = np.array([list(vars(SC).values())])
    pitch = math.radians(5.0)
    rot, reals, world = _tilted_face(pitch)
    heights = np.zeros(1)
    remember_contacts(surface, surf.NO_PLANES, soils, world, rot, np.zeros(1, dtype=np.int64), reals,
                      np.zeros(1, dtype=bool), np.full(1, -1.0), 0.0, 3.0, memory.passes, memory.last_loaded_s,
                      memory.peak_pressure_Pa, heights)
    x, y = np.meshgrid(memory.x_m, memory.y_m)
    half_length = 0.02 * math.cos(pitch)
    inside = (np.abs(x) <= half_length + 1e-12) & (np.abs(y) <= 0.03 + 1e-12)
    expected = 0.008 - x * math.tan(pitch)  # the face rises towards +x
    np.testing.assert_allclose(memory.max_sinkage_m[inside], expected[inside], rtol=1e-9)
    assert np.all(memory.max_sinkage_m[~inside] == 0.0)
    assert np.all(memory.passes[inside] == 1.0)
    np.testing.assert_allclose(memory.peak_pressure_Pa[0][inside], K * expected[inside] ** N, rtol=1e-9)
    # the deformed surface under the point: the original one minus the rut left at its z_u
    assert heights[0] == pytest.approx(-laws.permanent_sinkage(0.008, K, N, K0, 0.0), rel=1e-9)


def test_passes_count_contact_episodes_separated_by_the_gap() -> None:
    memory = _memory(cell=0.005)
    surface = memory.surface(surf.analytic_surface(surf.FLAT, 0.0))
    soils = np.array([list(vars(SC).values())])
    rot, reals, world = _tilted_face(0.0)
    for t in (0.0, 0.1, 0.2, 5.0, 5.1, 20.0):  # three episodes with the 3 s gap
        remember_contacts(surface, surf.NO_PLANES, soils, world, rot, np.zeros(1, dtype=np.int64), reals,
                          np.zeros(1, dtype=bool), np.full(1, -1.0), t, 3.0, memory.passes, memory.last_loaded_s,
                          memory.peak_pressure_Pa, np.zeros(1))
    centre = memory.passes[20, 20]
    assert centre == 3.0
    assert memory.peak_pressure_Pa[:3, 20, 20] == pytest.approx([K * 0.008 ** N] * 3, rel=1e-9)
    assert np.all(memory.peak_pressure_Pa[3:MAX_RECORDED_PASSES, 20, 20] == 0.0)


def test_maps_round_trip_onto_a_grid_on_the_same_lattice() -> None:
    memory = _memory(cell=0.01)
    memory.max_sinkage_m[10:15, 12:20] = 0.01
    memory.passes[10:15, 12:20] = 2.0
    surface = memory.surface(surf.analytic_surface(surf.FLAT, 0.0))
    soils = np.array([list(vars(SC).values())])
    maps = memory.maps(surface, soils)
    assert maps["terrain/max_soil_sinkage_m"].shape == (7, 10)  # the loaded nodes and a margin of one
    np.testing.assert_allclose(maps["terrain/height_m"], -maps["terrain/permanent_sinkage_m"])
    again = SoilMemory.blank(memory.x0_m - 0.05, memory.y0_m + 0.03, 0.01, 50, 50)
    again.load_maps(maps, "test")
    assert again.max_sinkage_m.sum() == pytest.approx(memory.max_sinkage_m.sum())
    assert np.all(np.isneginf(again.last_loaded_s))  # a new run starts a new pass
    with pytest.raises(ValueError, match="not on the nodes"):
        SoilMemory.blank(memory.x0_m + 0.003, memory.y0_m, 0.01, 50, 50).load_maps(maps, "test")
    with pytest.raises(ValueError, match="beyond"):
        SoilMemory.blank(memory.x0_m, memory.y0_m, 0.01, 12, 12).load_maps(maps, "test")


def test_soil_files_take_the_unloading_parameters_with_units() -> None:
    assert SOIL.has_memory and SOIL.unloading_k0_Pa_per_m == 2e8
    assert not load_soil("sandy_loam_paper").has_memory  # the library soils stay elastic
    base = {"schema_version": 1, "name": "s", "description": "d", "citation": "c", "k_c_N_per_m_n1": 1.0,
            "k_phi_N_per_m_n2": 1e6, "n": 1.0, "cohesion_Pa": 0.0, "friction_angle_deg": 30.0,
            "shear_modulus_K_m": 0.01, "friction_coefficient_mu_s": 0.5, "damping_k_vt_Pa_s_per_m": 0.0,
            "specific_weight_N_per_m3": 1e4}
    soil = soil_from_mapping({**base, "unloading_k0_kN_per_m3": 5e4, "unloading_A_u_kN_per_m4": 2e5})
    assert (soil.unloading_k0_Pa_per_m, soil.unloading_A_u_Pa_per_m2) == (5e7, 2e8)
    with pytest.raises(SoilError, match="unloading_k0_Pa_per_m"):
        soil_from_mapping({**base, "unloading_k0_Pa_per_m": -1.0})


def test_permanent_rut_sweep_metric() -> None:
    """The sweep metric reads the result's maps; an elastic run gives NaN and says why."""
    from bunker_exudyn.io.results import Result
    from bunker_exudyn.studies.runs import sweep
    x, y = np.arange(4) * 0.02, np.arange(3) * 0.02
    z_u = np.array([[0.0, 0.01, 0.012, 0.0], [0.0, 0.01, 0.012, 0.0], [0.0, 0.0, 0.0, 0.0]])
    z_p = np.where(z_u > 0, z_u - 1e-4, 0.0)
    passes = np.array([[0.0, 1.0, 2.0, 0.0], [0.0, 1.0, 2.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    channels = {"terrain/x_m": x, "terrain/y_m": y, "terrain/max_soil_sinkage_m": z_u,
                "terrain/permanent_sinkage_m": z_p, "terrain/passes": passes,
                "terrain/peak_pressure_per_pass_Pa": np.zeros((MAX_RECORDED_PASSES, 3, 4))}
    metric = sweep.default_metrics()["permanent_rut"]
    values, notes = sweep.evaluate_metrics([metric], None, Result(channels))
    assert values["permanent_rut.permanent_rut_max_m"] == pytest.approx(0.012 - 1e-4)
    assert values["permanent_rut.permanent_rut_mean_m"] == pytest.approx(0.011 - 1e-4)
    assert values["permanent_rut.max_passes"] == 2.0
    assert values["permanent_rut.area_passed_twice_or_more_m2"] == pytest.approx(2 * 0.02 ** 2)
    values, notes = sweep.evaluate_metrics([metric], None, Result({"time_s": np.zeros(2)}))
    assert math.isnan(values["permanent_rut"]) and "elastic soil" in notes["permanent_rut"]


def test_a_terrain_state_beyond_the_grid_is_refused_when_the_study_is_made(tmp_path) -> None:
    """Ruts 30 m away from a 16 m grid around the start: StudyError when the Study is made (a
    run must not fail on its input later), naming the file and what to change."""
    from bunker_exudyn.io.results import Result
    from bunker_exudyn.params.terrain import FlatTerrain
    from bunker_exudyn.params.vehicle import load_vehicle
    from bunker_exudyn.physics.soil_memory import MemorySettings
    from bunker_exudyn.simulation.study import Study, StudyError, rest_inputs
    terrain = FlatTerrain(SOIL)
    x, y = 30.0 + 0.02 * np.arange(3), 0.02 * np.arange(2)
    state = Result({"terrain/x_m": x, "terrain/y_m": y, "terrain/max_soil_sinkage_m": np.full((2, 3), 0.01)},
                   {"terrain": terrain.name, "soil": SOIL.name})
    path = state.to_hdf5(tmp_path / "far.h5")
    with pytest.raises(StudyError, match="reaches beyond this run's grid"):
        Study("rest", load_vehicle(), terrain, rest_inputs(0.1), duration_s=0.1,
              soil_memory=MemorySettings(initial_state=str(path)))
