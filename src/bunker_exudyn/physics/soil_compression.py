"""Soil compression: the bulk density a soil keeps after it was loaded to a stress (issue 33).

O'Sullivan and Robertson, *Critical state soil parameters from intact samples of two agricultural
topsoils*, Soil Till. Res. 39 (1996) 161-173, the law of COMPSOIL (O'Sullivan, Henshall, Dickson,
Soil Till. Res. 49 (1999) 325-335) and SoilFlex (Keller et al., Soil Till. Res. 93 (2007)
391-411). In the plane of specific volume v = rho_s / rho_b against ln(stress / 1 kPa):

* the virgin compression line (VCL): v = N - lambda ln s;
* the recompression (rebound) line (RCL) of a state: slope kappa, v = v_1 - kappa ln s, with v_1
  the state's specific volume at 1 kPa (the state variable here);
* the yield line (YL): parallel to the VCL, m units of ln s before it, v = N - lambda (m + ln s);
  a state yields where its RCL meets the YL, at the precompression (yield) stress
  s_y = exp((N - lambda m - v_1) / (lambda - kappa));
* between the YL and the VCL the soil follows the steeper compression line (SCL), slope kappa_2,
  from its yield point to the VCL.

Loaded to s and unloaded, the soil keeps v_1' = v(s) + kappa ln s, the RCL through the point
reached: below s_y nothing changes; on the VCL v_1' = N - (lambda - kappa) ln s. With m = 0 the
yield line is the VCL, the SCL vanishes and the law is the two-line (Casagrande) form whose yield
stress is the largest stress the soil has carried. With m > 0 a soil loaded to s_1 yields again
at s_1 exp(-lambda m / (lambda - kappa)): repeated equal loads go on densifying it a little (the
smooth yield of intact soil).

The law is written in the stress the parameters were measured with. The field engine gives it the
vertical stress sigma_z (parameters of a uniaxial / oedometer test); SoilFlex uses the mean normal
stress of the full stress tensor, which the Froehlich point-load solution here does not give.
"""
from __future__ import annotations

import math

from bunker_exudyn.jit import compiled

#: Reference stress of the law's lines (N is the specific volume at 1 kPa). [Pa]
REFERENCE_STRESS_PA: float = 1000.0


@compiled
def yield_stress_Pa(v1: float, N: float, lam: float, kap: float, m: float) -> float:
    """The precompression (yield) stress of a state: where its recompression line meets the yield
    line, ``exp((N - lambda m - v_1) / (lambda - kappa))`` kPa (O'Sullivan and Robertson 1996). [Pa]

    Parameters
    ----------
    v1 : float
        Specific volume of the state at 1 kPa on its recompression line. [-]
    N, lam, kap, m : float
        Specific volume of the VCL at 1 kPa, VCL and RCL slopes (lambda > kappa > 0), and the
        yield line's offset m >= 0 in ln(stress). [-]
    """
    return REFERENCE_STRESS_PA * math.exp((N - lam * m - v1) / (lam - kap))


@compiled
def state_at_yield_stress(yield_Pa: float, N: float, lam: float, kap: float, m: float) -> float:
    """The specific volume v_1 of the state whose yield stress is ``yield_Pa``, the inverse of
    :func:`yield_stress_Pa`: ``N - lambda m - (lambda - kappa) ln(s_y / 1 kPa)``. [-]"""
    return N - lam * m - (lam - kap) * math.log(yield_Pa / REFERENCE_STRESS_PA)


@compiled
def specific_volume_after_load(stress_Pa: float, v1: float, N: float, lam: float, kap: float,
                               kap2: float, m: float) -> float:
    """Specific volume v_1' (at 1 kPa on its new recompression line) of a soil in state ``v1``
    after it was loaded to ``stress_Pa`` and unloaded (module text). Never above ``v1``. [-]

    Parameters
    ----------
    stress_Pa : float
        Largest stress of the load, in the law's stress measure. [Pa]
    v1 : float
        The state before the load. [-]
    N, lam, kap, kap2, m : float
        VCL at 1 kPa, slopes of the VCL, RCL and SCL (lambda > kappa_2 > kappa > 0 when m > 0) and
        the yield line's offset. [-]
    """
    if stress_Pa <= REFERENCE_STRESS_PA:
        return v1
    x = math.log(stress_Pa / REFERENCE_STRESS_PA)
    x_yield = (N - lam * m - v1) / (lam - kap)
    if x <= x_yield:
        return v1                                   # on the recompression line: elastic
    v_loaded = N - lam * x                          # on the VCL
    if m > 0.0:
        # the steeper line from the yield point, until it meets the VCL (states lie below the VCL)
        v_loaded = min(v_loaded, v1 - kap * x_yield - kap2 * (x - x_yield))
    return min(v1, v_loaded + kap * x)


def bulk_density_kg_per_m3(v1, particle_density_kg_per_m3):
    """Dry bulk density rho_b = rho_s / v of a state (its v at the law's reference stress); floats
    or arrays. [kg/m^3]"""
    return particle_density_kg_per_m3 / v1
