"""The soil memory on the rigs, against closed forms (issue 17): a load-unload-reload plate
cycle, a second press to the same pressure, and a track segment driven twice over the same line."""
from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.physics.element_contact import soil_constants
from bunker_exudyn.studies.runs.rig import RigError
from bunker_exudyn.studies.runs.rig_memory import plate_cycle, track_passes

SOIL = load_soil("sandy_loam_paper_plastic")


def test_plate_cycle_follows_the_repetitive_loading_law() -> None:
    """Load, unload to 30 %, reload, load beyond (back on the virgin curve), unload: every
    sinkage and the residual rut against Wong's closed form (rigid plate). Tolerance 1 % (the
    issue's); measured 1e-10 relative: the rig and the closed form evaluate the same law."""
    b, l = 0.15, 0.5
    loads = (2000.0, 600.0, 2000.0, 3000.0, 1000.0)
    cycle = plate_cycle(SOIL, loads, b, l)
    sc = soil_constants(SOIL, b)
    z_u, expected = 0.0, []
    for w in loads:
        p = w / (b * l)
        virgin = (p / sc.k_soil) ** (1.0 / sc.n)
        if virgin >= z_u:
            z_u, z = virgin, virgin
        else:
            z = z_u - (sc.k_soil * z_u ** sc.n - p) / sc.k0_unloading
        expected.append(z)
    assert cycle.sinkage_m == pytest.approx(expected, rel=0.01)
    assert cycle.sinkage_m == pytest.approx(expected, rel=1e-8)  # the measured agreement
    assert cycle.sinkage_m[2] == pytest.approx(cycle.sinkage_m[0], rel=1e-9)  # reloaded to where it was
    assert cycle.deepest_sinkage_m == pytest.approx(z_u, rel=1e-9)
    assert cycle.residual_sinkage_m == pytest.approx(z_u - sc.k_soil * z_u ** sc.n / sc.k0_unloading, rel=0.01)


def test_a_second_press_to_the_same_pressure_sinks_no_further() -> None:
    first, second = plate_cycle(SOIL, (1500.0, 1500.0), 0.15, 0.4).sinkage_m
    assert abs(second - first) <= 1e-9 * first


@pytest.fixture(scope="module")
def passes():
    return track_passes(SOIL, 1000.0, 0.15, 0.4, passes=2, travel_m=0.4, step_m=0.005)


def test_segment_sinkage_is_the_vertical_balance_of_flat_part_and_front_ramp(passes) -> None:
    """First pass, steady: W = b [l k z0^n + (k z0^(n+1) / (n+1)) / tan(alpha)] (the flat part on
    soil pressed to z0 by the front ramp, the ramp's vertical share of the Bekker pressure; the
    rear ramp's p0^2 / (2 k_u) / tan(alpha) is below 1e-3 of W). Tolerance 1 %: measured 0.03 %."""
    sc = soil_constants(SOIL, 0.15)
    t = math.tan(math.radians(15.0))

    def weight(z: float) -> float:
        return 0.15 * (0.4 * sc.k_soil * z ** sc.n + sc.k_soil * z ** (sc.n + 1) / (sc.n + 1) / t)
    z0 = brentq(lambda z: weight(z) - 1000.0, 1e-6, 0.1, xtol=1e-14)
    assert passes.sinkage_m[0] == pytest.approx(z0, rel=0.01)


def test_compaction_resistance_matches_the_closed_form_on_both_passes(passes) -> None:
    """Tolerance 5 % (the issue's): measured 0.03 % (first pass, Bekker's R_c less the rebound)
    and 1.2 % (second pass: reloading then a little virgin soil, resolved by the graded ramp)."""
    for got, want in zip(passes.compaction_resistance_N, passes.closed_form_compaction_resistance_N):
        assert got == pytest.approx(want, rel=0.05)
    sc = soil_constants(SOIL, 0.15)
    z0 = passes.sinkage_m[0]
    bekker = 0.15 * sc.k_soil * z0 ** (sc.n + 1) / (sc.n + 1)
    assert passes.compaction_resistance_N[0] == pytest.approx(bekker, rel=0.05)


def test_second_pass_adds_less_than_the_first_and_the_rut_stays(passes) -> None:
    sc = soil_constants(SOIL, 0.15)
    first, second = passes.rut_depth_m
    assert second - first < first
    z0 = passes.sinkage_m[0]
    assert first == pytest.approx(z0 - sc.k_soil * z0 ** sc.n / sc.k0_unloading, rel=0.01)
    assert passes.compaction_resistance_N[1] < 0.2 * passes.compaction_resistance_N[0]


def test_memory_rigs_refuse_an_elastic_soil() -> None:
    with pytest.raises(RigError, match="elastic"):
        plate_cycle("sandy_loam_paper", (1000.0,), 0.15, 0.4)
    with pytest.raises(RigError, match="loads_N"):
        plate_cycle(SOIL, (1000.0, -1.0), 0.15, 0.4)
