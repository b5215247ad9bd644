"""Shear under a belt point: the Mohr-Coulomb / friction cap and the Janosi-Hanamoto law with its
shear-displacement state, and the slip direction (paper Sec. 2.4).
"""
from __future__ import annotations

import math

from bunker_exudyn.jit import compiled


#: Slip speed below which the shear stress is scaled down linearly (authors' code,
#: cos(delta) = v_x / max(0.01, |v|); docs/authors_model.md §6.3) [m/s].
SLIP_SPEED_MIN_M_PER_S: float = 0.01


@compiled
def shear_strength_cap(pressure_Pa: float, mu_s: float, cohesion_Pa: float,
                       tan_phi: float) -> float:
    """Maximum shear stress ``tau_max = min(mu_s p, c + p tan(phi))`` (zero for ``p <= 0``).

    Parameters
    ----------
    pressure_Pa : float
        Normal pressure p [Pa].
    mu_s : float
        Track-soil friction coefficient [-].
    cohesion_Pa : float
        Apparent soil cohesion c [Pa].
    tan_phi : float
        Tangent of the angle of internal shearing resistance [-].

    Returns
    -------
    float
        tau_max [Pa].

    Notes
    -----
    Paper Sec. 2.4 (Mohr-Coulomb, Wong 2001; friction cap, Harnisch et al. 2005).
    """
    if pressure_Pa <= 0.0:
        return 0.0
    friction = mu_s * pressure_Pa
    soil = cohesion_Pa + pressure_Pa * tan_phi
    return friction if friction < soil else soil


@compiled
def janosi_shear_stress(shear_displacement_m: float, tau_max_Pa: float, K_m: float) -> float:
    """Janosi-Hanamoto shear stress ``tau = tau_max (1 - exp(-|j| / K))``.

    Parameters
    ----------
    shear_displacement_m : float
        Total shear displacement j (sign ignored) [m].
    tau_max_Pa : float
        Maximum shear stress, e.g. from :func:`shear_strength_cap` [Pa].
    K_m : float
        Shear deformation modulus K, > 0 [m].

    Returns
    -------
    float
        tau [Pa].

    Notes
    -----
    Paper eq. (5); Janosi and Hanamoto (1961).
    """
    return -tau_max_Pa * math.expm1(-abs(shear_displacement_m) / K_m)


@compiled
def slip_direction(v_x: float, v_z: float,
                   v_min: float = SLIP_SPEED_MIN_M_PER_S) -> tuple[float, float]:
    """Slip direction ``(cos(delta), sin(delta)) = (v_x, v_z) / max(v_min, |v|)``.

    Below ``v_min`` the returned vector is shorter than 1, i.e. the shear is scaled down
    linearly with the slip speed (authors' code; regularises the sign at zero slip).

    Parameters
    ----------
    v_x : float
        Slip velocity along the element x axis [m/s].
    v_z : float
        Slip velocity along the element z axis [m/s].
    v_min : float, optional
        Regularisation speed [m/s].

    Returns
    -------
    tuple of float
        (cos(delta), sin(delta)) [-].

    Notes
    -----
    Paper Sec. 2.4 (sin/cos of delta); docs/authors_model.md §6.3.
    """
    speed = math.sqrt(v_x * v_x + v_z * v_z)
    denominator = speed if speed > v_min else v_min
    return v_x / denominator, v_z / denominator


@compiled
def speed_ramp(speed_m_per_s: float, ramp_speed_m_per_s: float = SLIP_SPEED_MIN_M_PER_S
               ) -> float:
    """Linear ramp ``min(|v| / v_ramp, 1)`` applied to the flat-part bulldozing (code, docs/authors_model.md §6.4).

    Parameters
    ----------
    speed_m_per_s : float
        Lateral slip speed [m/s].
    ramp_speed_m_per_s : float, optional
        Speed of full force, default 0.01 [m/s].

    Returns
    -------
    float
        Factor in [0, 1] [-].
    """
    r = abs(speed_m_per_s) / ramp_speed_m_per_s
    return r if r < 1.0 else 1.0


@compiled
def displacement_direction(j_x_m: float, j_y_m: float) -> tuple[float, float]:
    """Unit direction ``(j_x, j_y) / |j|`` of the shear displacement (zero at ``j = 0``).

    With it the shear stress ``-tau(|j|) j / |j|`` is the force of an elastic-plastic shear spring:
    smooth through j = 0 (``tau`` grows as ``tau_max |j| / K`` there) and independent of the slip
    speed, so the ground holds a parked vehicle without creep where the shear strength suffices
    (issue 31; the anchor that makes j plastic: :func:`plastic_shear_displacement`).

    Parameters
    ----------
    j_x_m, j_y_m : float
        Shear displacement along the element x and y axes [m].

    Returns
    -------
    tuple of float
        (cos(delta), sin(delta)) [-].
    """
    j = math.sqrt(j_x_m * j_x_m + j_y_m * j_y_m)
    if j <= 0.0:
        return 0.0, 0.0
    return j_x_m / j, j_y_m / j


@compiled
def plastic_shear_displacement(K_m: float, mobilised_fraction: float) -> float:
    """Shear displacement at which Janosi's law mobilises ``mobilised_fraction`` of the shear
    strength, ``j_p = -K ln(1 - fraction)`` (4.6 K at 0.99). Beyond it the soil is taken as
    sheared through: the anchor of the shear displacement slides so that ``|j| = j_p``. [m]

    Parameters
    ----------
    K_m : float
        Shear deformation modulus K > 0 [m].
    mobilised_fraction : float
        tau / tau_max at which the anchor slides, in (0, 1) [-].
    """
    return -K_m * math.log1p(-mobilised_fraction)
