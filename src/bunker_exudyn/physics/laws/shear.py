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
    smooth through j = 0 (``tau`` grows linearly in ``|j|`` there) and independent of the slip
    speed, so the ground holds a parked vehicle without creep where the shear strength suffices
    (issue 31; its magnitude with stiff unloading: :func:`hardening_shear_mobilisation`).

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
def hardening_shear_mobilisation(elastic_m: float, plastic_slip_m: float, K_m: float,
                                 unloading_ratio: float) -> float:
    """Mobilised fraction ``tau / tau_max`` of an elastic-plastic soil shear with Janosi hardening:
    ``g = min(R e / K, 1 - exp(-(kappa + e) / K))``.

    ``e`` is the elastic shear displacement (from the point's plastic origin, its anchor), ``kappa``
    the plastic slip accumulated since the contact began (both carried between steps and updated by
    :func:`plastic_return`), ``R`` the ratio of the unloading stiffness to Janosi's initial slope
    tau_max / K. On first loading (kappa = 0) this is Janosi's curve exactly (``1 - exp(-u) <= R u``
    for R >= 1); loading on continues along it in the accumulated slip; unloading and reversal follow
    the stiff elastic line ``R e / K`` up to the hardened strength. The stored energy is that of the
    elastic part only (about tau^2 / (2 k_e) per area), so the ground does not give the work of
    shearing back, and a point at rest holds any shear below its strength (no creep). [-]

    Parameters
    ----------
    elastic_m : float
        |e|, the elastic shear displacement [m].
    plastic_slip_m : float
        kappa >= 0 [m].
    K_m : float
        Janosi's shear deformation modulus, > 0 [m].
    unloading_ratio : float
        R >= 1 [-].
    """
    elastic = unloading_ratio * elastic_m / K_m
    janosi = -math.expm1(-(plastic_slip_m + elastic_m) / K_m)
    return elastic if elastic < janosi else janosi


@compiled
def plastic_return(elastic_m: float, plastic_slip_m: float, K_m: float,
                   unloading_ratio: float) -> tuple[float, float]:
    """Return map of :func:`hardening_shear_mobilisation` at the end of a step: where the shear is
    on the Janosi branch, the part of ``e`` beyond the elastic line becomes plastic slip.

    Returns
    -------
    tuple of float
        (new elastic displacement e' [m], new plastic slip kappa' [m]), with the same mobilisation
        (``g(e', kappa') = g(e, kappa)``), so the force does not jump at the update.
    """
    g = hardening_shear_mobilisation(elastic_m, plastic_slip_m, K_m, unloading_ratio)
    elastic = g * K_m / unloading_ratio
    if elastic >= elastic_m:  # on the elastic line: nothing flows
        return elastic_m, plastic_slip_m
    return elastic, plastic_slip_m + elastic_m - elastic
