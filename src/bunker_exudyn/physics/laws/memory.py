"""Normal pressure of a soil with memory under a belt point: Wong's repetitive-loading response
(unloading and reloading along a line of slope k_u = k_0 + A_u z_u; Wong, Theory of Ground
Vehicles, 3rd ed. (2001), Sec. 2.4.3), in series with the rubber as in :mod:`.pressure`.
"""
from __future__ import annotations

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.laws.pressure import (
    COS_THETA_MIN, _damping_of_compliances, _series_compliances, series_sinkage_split)


@compiled
def unloading_stiffness(max_sinkage_m: float, k0_Pa_per_m: float, a_u_Pa_per_m2: float) -> float:
    """Slope of the unloading-reloading line, ``k_u = k_0 + A_u z_u`` (Wong, Theory of Ground
    Vehicles, 3rd ed. (2001), Sec. 2.4.3). [Pa/m]

    Parameters
    ----------
    max_sinkage_m : float
        z_u, the deepest soil sinkage the ground has been loaded to (on the virgin curve). [m]
    k0_Pa_per_m, a_u_Pa_per_m2 : float
        The soil's k_0 [Pa/m] and A_u [Pa/m^2]; both zero for a soil without memory.
    """
    return k0_Pa_per_m + a_u_Pa_per_m2 * max_sinkage_m


@compiled
def permanent_sinkage(max_sinkage_m: float, k_soil: float, n: float, k0_Pa_per_m: float,
                      a_u_Pa_per_m2: float) -> float:
    """Sinkage the soil keeps after it was loaded to ``z_u`` and fully unloaded,
    ``z_p = z_u - p_u / k_u`` with ``p_u = k z_u^n`` (Wong 2001, Sec. 2.4.3): the depth of the
    rut below the original surface. [m]

    Zero for a soil without memory (k_u <= 0), for z_u <= 0, and where the unloading line would
    reach p = 0 above the original surface (p_u / k_u >= z_u: only for z_u below
    (k / k_u)^(1 / (1 - n)) with n < 1, about 1e-22 m for the sandy loam with k_u = 2e8 Pa/m);
    the soil there is treated as elastic (:func:`series_split_with_memory`).
    """
    if max_sinkage_m <= 0.0 or k_soil <= 0.0:
        return 0.0
    k_u = unloading_stiffness(max_sinkage_m, k0_Pa_per_m, a_u_Pa_per_m2)
    if k_u <= 0.0:
        return 0.0
    z_p = max_sinkage_m - k_soil * max_sinkage_m ** n / k_u
    return z_p if z_p > 0.0 else 0.0


@compiled
def memory_soil_pressure(soil_sinkage_m: float, max_sinkage_m: float, k_soil: float, n: float,
                         k0_Pa_per_m: float, a_u_Pa_per_m2: float) -> float:
    """Static soil pressure with memory (Wong 2001, Sec. 2.4.3), the law that
    :func:`series_split_with_memory` puts in series with the rubber::

        z >= z_u:          p = k z^n                      (virgin curve, Bekker)
        z_p < z < z_u:     p = p_u - k_u (z_u - z)        (unloading and reloading line)
        z <= z_p:          p = 0                          (the rut is left)

    with p_u = k z_u^n, k_u = k_0 + A_u z_u and z_p = z_u - p_u / k_u. Without memory
    (z_p = 0, see :func:`permanent_sinkage`) it is the virgin curve. [Pa]
    """
    if soil_sinkage_m <= 0.0:
        return 0.0
    z_p = permanent_sinkage(max_sinkage_m, k_soil, n, k0_Pa_per_m, a_u_Pa_per_m2)
    if z_p <= 0.0 or soil_sinkage_m >= max_sinkage_m:
        return k_soil * soil_sinkage_m ** n
    if soil_sinkage_m <= z_p:
        return 0.0
    k_u = unloading_stiffness(max_sinkage_m, k0_Pa_per_m, a_u_Pa_per_m2)
    return k_soil * max_sinkage_m ** n - k_u * (max_sinkage_m - soil_sinkage_m)


@compiled
def series_split_with_memory(total_sinkage_m: float, max_sinkage_m: float, k_soil: float, n: float,
                             k_rubber_Pa_per_m: float, cos_theta: float, k0_Pa_per_m: float,
                             a_u_Pa_per_m2: float) -> tuple[float, float, float, float]:
    """:func:`series_sinkage_split` for the soil with memory (:func:`memory_soil_pressure`).

    On the unloading-reloading line the soil is a linear spring of slope k_u from z_p, so the
    series with the rubber has the closed form (s = dz + dl cos(theta), p = k_u (dz - z_p) = k_r dl)::

        p = (s - z_p) / (1 / k_u + cos(theta) / k_r),   dz = z_p + p / k_u,   dl = p / k_r

    valid for z_p < s < s_u = z_u + p_u cos(theta) / k_r (where p reaches p_u); beyond s_u the
    split is the virgin one (then dz >= z_u), below z_p there is no contact.

    Returns
    -------
    tuple of float
        (dz [m], dl [m], p [Pa], c_soil [m/Pa]): the split, the static pressure and the soil's
        tangent compliance on the unloading line (1 / k_u), or -1 on the virgin curve (the
        compliance is then that of :func:`~bunker_exudyn.physics.laws.pressure.series_damping`).
    """
    z_p = permanent_sinkage(max_sinkage_m, k_soil, n, k0_Pa_per_m, a_u_Pa_per_m2)
    if z_p <= 0.0:
        dz, dl, p = series_sinkage_split(total_sinkage_m, k_soil, n, k_rubber_Pa_per_m, cos_theta)
        return dz, dl, p, -1.0
    if total_sinkage_m <= z_p:
        return 0.0, 0.0, 0.0, -1.0
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    c_rubber = cos_t / k_rubber_Pa_per_m
    p_u = k_soil * max_sinkage_m ** n
    if total_sinkage_m >= max_sinkage_m + p_u * c_rubber:
        dz, dl, p = series_sinkage_split(total_sinkage_m, k_soil, n, k_rubber_Pa_per_m, cos_t)
        return dz, dl, p, -1.0
    c_soil = 1.0 / unloading_stiffness(max_sinkage_m, k0_Pa_per_m, a_u_Pa_per_m2)
    p = (total_sinkage_m - z_p) / (c_soil + c_rubber)
    return z_p + p * c_soil, p / k_rubber_Pa_per_m, p, c_soil


@compiled
def series_pressure_with_memory(total_sinkage_m: float, sinkage_rate_m_per_s: float, max_sinkage_m: float,
                                k_soil: float, n: float, k_vt_soil: float, k_rubber_Pa_per_m: float,
                                k_vr_rubber: float, cos_theta: float, k0_Pa_per_m: float,
                                a_u_Pa_per_m2: float) -> tuple[float, float, float]:
    """:func:`~bunker_exudyn.physics.laws.pressure.series_pressure` on the soil with memory: the static pressure of
    :func:`series_split_with_memory` plus the damping ``c_eff s'`` of :func:`~bunker_exudyn.physics.laws.pressure.series_damping`
    with the soil's tangent compliance of the branch it is on (1 / k_u on the unloading line).
    On the virgin curve it is :func:`~bunker_exudyn.physics.laws.pressure.series_pressure`, operation for operation.

    Returns
    -------
    tuple of float
        (p >= 0 [Pa], dz [m], dl [m]).
    """
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    dz, dl, p, c_soil = series_split_with_memory(total_sinkage_m, max_sinkage_m, k_soil, n, k_rubber_Pa_per_m,
                                                 cos_t, k0_Pa_per_m, a_u_Pa_per_m2)
    if p <= 0.0 and dz <= 0.0:
        return 0.0, 0.0, 0.0
    if c_soil < 0.0:  # virgin branch
        c_soil = _series_compliances(dz, k_soil, n, k_rubber_Pa_per_m, cos_t)[0]
    if sinkage_rate_m_per_s != 0.0:
        p += _damping_of_compliances(k_vt_soil, k_vr_rubber, cos_t, c_soil, cos_t / k_rubber_Pa_per_m) \
            * sinkage_rate_m_per_s
        if p < 0.0:
            p = 0.0
    return p, dz, dl


@compiled
def memory_stored_energy_per_area(soil_sinkage_m: float, rubber_deflection_m: float, k_soil: float,
                                  n: float, max_sinkage_m: float, k0_Pa_per_m: float,
                                  a_u_Pa_per_m2: float) -> float:
    """Recoverable elastic energy per unit area of the soil with memory and the rubber: what the
    unloading line and the rubber give back, ``p_s^2 / (2 k_u) + p_s dl / 2`` with the static
    soil pressure p_s and k_u at max(z_u, dz) (the line the soil would unload along). The rest
    of the work done on the soil stays in the rut (plastic work, dissipated). [J/m^2]
    """
    if soil_sinkage_m <= 0.0 or k_soil <= 0.0:
        return 0.0
    z_u = soil_sinkage_m if soil_sinkage_m > max_sinkage_m else max_sinkage_m
    p_s = memory_soil_pressure(soil_sinkage_m, max_sinkage_m, k_soil, n, k0_Pa_per_m, a_u_Pa_per_m2)
    k_u = unloading_stiffness(z_u, k0_Pa_per_m, a_u_Pa_per_m2)
    return 0.5 * p_s * p_s / k_u + 0.5 * p_s * rubber_deflection_m
