"""The compression law (O'Sullivan and Robertson 1996; physics/soil_compression.py) against its
closed forms and a published worked example."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.params.field_soils import DEFAULT_COMPRESSION as C
from bunker_exudyn.physics import soil_compression as sc

RHO_S = 2670.0


def after(stress_Pa: float, v1: float, m: float = C.m) -> float:
    return sc.specific_volume_after_load(stress_Pa, v1, C.N, C.lam, C.kap, C.kap2, m)


def test_the_worked_example_of_soilphysics():
    """soilDeformation(stress = 300, p.density = 2.67, iBD = 1.55, N = 1.9392, CI = 0.06037,
    k = 0.00608, k2 = 0.01916, m = 1.3) prints fBD 1.6385 and vf 1.6295 (README of the R package
    soilphysics, an independent implementation); it rounds to 4 digits, hence the tolerance."""
    v = after(300e3, 2.67 / 1.55)
    assert v == pytest.approx(1.6295, abs=5e-5)
    assert 2.67 / v == pytest.approx(1.6385, abs=5e-5)


def test_compiled_law_is_the_python_definition():
    for stress in (5e3, 20e3, 80e3, 300e3, 2e6):
        assert after(stress, 1.72) == sc.specific_volume_after_load.py_func(stress, 1.72, C.N, C.lam, C.kap, C.kap2, C.m)


@pytest.mark.parametrize("m", [0.0, C.m])
def test_no_change_below_the_precompression_stress(m):
    """A state built to yield at sigma_pc keeps its density for every load up to sigma_pc and
    densifies beyond it; its yield stress is sigma_pc (the two functions are inverse)."""
    pc = 60e3
    v1 = sc.state_at_yield_stress(pc, C.N, C.lam, C.kap, m)
    assert sc.yield_stress_Pa(v1, C.N, C.lam, C.kap, m) == pytest.approx(pc, rel=1e-12)
    for stress in np.linspace(1e3, pc, 25)[:-1]:
        assert after(float(stress), v1, m) == v1
    assert after(pc, v1, m) == pytest.approx(v1, rel=1e-15)  # at the yield stress: on both lines
    assert after(1.01 * pc, v1, m) < v1


def test_uniaxial_density_against_the_two_line_closed_form():
    """m = 0 (yield on the VCL): loaded to sigma > sigma_pc the soil keeps
    v = v_1 - (lambda - kappa) ln(sigma / sigma_pc), so rho_b = rho_s / v, exactly."""
    pc = 40e3
    v1 = sc.state_at_yield_stress(pc, C.N, C.lam, C.kap, 0.0)
    for stress in (50e3, 100e3, 400e3):
        expected = v1 - (C.lam - C.kap) * math.log(stress / pc)
        assert after(stress, v1, 0.0) == pytest.approx(expected, rel=1e-13)
        assert sc.bulk_density_kg_per_m3(after(stress, v1, 0.0), RHO_S) == pytest.approx(RHO_S / expected, rel=1e-13)


def test_reloading_to_the_same_stress():
    """m = 0: a second load to the first load's stress changes nothing (the yield stress is the
    largest stress carried). m > 0: the yield line lies before the VCL, a reload yields at
    sigma_1 exp(-lambda m / (lambda - kappa)) and densifies further (smooth yield; 17 % of the
    first load's change for these parameters)."""
    v0 = sc.state_at_yield_stress(30e3, C.N, C.lam, C.kap, 0.0)
    v1 = after(120e3, v0, 0.0)
    assert after(120e3, v1, 0.0) == v1
    assert sc.yield_stress_Pa(v1, C.N, C.lam, C.kap, 0.0) == pytest.approx(120e3, rel=1e-12)
    w0 = sc.state_at_yield_stress(30e3, C.N, C.lam, C.kap, C.m)
    w1 = after(1e6, w0)  # far enough to reach the VCL (from 30 kPa it is reached near 200 kPa)
    assert w1 == pytest.approx(C.N - (C.lam - C.kap) * math.log(1e3), rel=1e-13)
    assert sc.yield_stress_Pa(w1, C.N, C.lam, C.kap, C.m) == pytest.approx(
        1e6 * math.exp(-C.lam * C.m / (C.lam - C.kap)), rel=1e-9)
    # the reload follows the SCL from the new yield point, Delta = lambda m / (lambda - kappa)
    # before the first load's stress, and keeps v_1 - (kappa_2 - kappa) Delta
    delta = C.lam * C.m / (C.lam - C.kap)
    assert after(1e6, w1) == pytest.approx(w1 - (C.kap2 - C.kap) * delta, rel=1e-13)
