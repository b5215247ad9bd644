"""Point-wise track-terrain contact laws of the BUNKER PRO model.

Restates the laws of Febbraro, Dutto, Bascetta, Ferretti, "Object-oriented modelling of a
tracked vehicle for agricultural applications", Comput. Electron. Agric. 230 (2025) 109921,
Section 2.4 ("Track-terrain interaction"), in the form used by the authors' Modelica code
(model ``contact_terrain_grouser``; see ``bunker_pro_model_facts.md`` sections 6 and 11).

Two flavours of every law:

* scalar functions (``bekker_pressure``, ``series_sinkage_split``, ...) take and return floats
  and use :mod:`math` only. They are compiled by numba (:func:`bunker_exudyn.jit.compiled`) and
  called, compiled, by the contact kernels inside the implicit solve; Python code calls them
  like plain functions, and ``.py_func`` is the uncompiled definition.
* ``*_array`` are the same laws over numpy arrays (broadcast against each other), made from the
  scalar definitions by :func:`bunker_exudyn.jit.vectorised`; meant for soil test rigs,
  post-processing and plots. Each law is written once.

Conventions and units (SI throughout)
-------------------------------------
* Sinkages are positive into the ground [m]. Pressures are positive in compression [Pa].
* ``k_soil = k_c / b + k_phi`` is the Bekker modulus of a plate of width ``b`` [N/m^(n+2)],
  i.e. [Pa/m^n]. The authors' code uses ``b = 0.15 m`` (the full belt width) for every point.
* ``k_c`` [N/m^(n+1)], ``k_phi`` [N/m^(n+2)]. Tables that print kN values (Wong Table 2.3, the
  paper's Table 1) must be multiplied by 1e3 first; :mod:`.soils` does that at load time.
* ``cos_theta`` is the cosine of the angle between world up and the element normal. Like the
  authors' code, the series laws clamp it to ``COS_THETA_MIN = 1e-6``.
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.jit import compiled, vectorised

__all__ = [
    "COS_THETA_MIN",
    "RIGID_SINKAGE_THRESHOLD_M",
    "SLIP_SPEED_MIN_M_PER_S",
    "SWITCH_GAIN_S_PER_M",
    "bekker_modulus",
    "bekker_pressure",
    "bekker_pressure_array",
    "series_sinkage_split",
    "series_sinkage_split_array",
    "series_stiffness",
    "series_stiffness_array",
    "series_damping",
    "series_damping_array",
    "series_pressure",
    "series_pressure_array",
    "shear_strength_cap",
    "shear_strength_cap_array",
    "janosi_shear_stress",
    "janosi_shear_stress_array",
    "slip_direction",
    "slip_direction_array",
    "passive_earth_factor",
    "passive_earth_factor_array",
    "bulldozing_force_per_length",
    "bulldozing_force_per_length_array",
    "grouser_traction_force",
    "grouser_traction_force_array",
    "face_sinkage",
    "is_soil_deformed",
    "is_soil_deformed_array",
    "tanh_switch",
    "speed_ramp",
]

#: Lower clamp of cos(theta) used by the authors' code (facts sheet §6.2) [-].
COS_THETA_MIN: float = 1e-6
#: The "1 mm rule" (paper Sec. 2.4, last paragraph; facts sheet §6.4): bulldozing and grouser
#: traction forces are zero unless the soil part of the sinkage measured along the face,
#: dz / cos(theta), exceeds this value. On rigid ground dz is micrometres, so the rule switches
#: them off there [m].
RIGID_SINKAGE_THRESHOLD_M: float = 1e-3
#: Slip speed below which the shear stress is scaled down linearly (authors' code,
#: cos(delta) = v_x / max(0.01, |v|); facts sheet §6.3) [m/s].
SLIP_SPEED_MIN_M_PER_S: float = 0.01
#: Gain of the smooth sign switch 0.5 (tanh(1000 v) + 1) of the authors' code (§6.4) [s/m].
SWITCH_GAIN_S_PER_M: float = 1000.0

_NEWTON_REL_TOL: float = 1e-13
_MAX_ITERATIONS: int = 200


# --------------------------------------------------------------------------------------------
# Pressure-sinkage (Bekker)
# --------------------------------------------------------------------------------------------
@compiled
def bekker_modulus(width_m: float, k_c: float, k_phi: float) -> float:
    """Bekker modulus ``k = k_c / b + k_phi`` of a plate of width ``b``.

    Parameters
    ----------
    width_m : float
        Smaller dimension of the contact patch, b [m].
    k_c : float
        Cohesive modulus of deformation [N/m^(n+1)].
    k_phi : float
        Frictional modulus of deformation [N/m^(n+2)].

    Returns
    -------
    float
        k_c / b + k_phi [N/m^(n+2)].

    Notes
    -----
    Bekker (1969); paper Sec. 2.4, Bekker equation.
    """
    return k_c / width_m + k_phi


@compiled
def bekker_pressure(soil_sinkage_m: float, width_m: float, k_c: float, k_phi: float,
                    n: float) -> float:
    """Static Bekker pressure ``p = (k_c / b + k_phi) z^n`` (zero for ``z <= 0``).

    Parameters
    ----------
    soil_sinkage_m : float
        Soil sinkage z, positive into the ground [m].
    width_m : float
        Plate/track width b [m].
    k_c : float
        Cohesive modulus of deformation [N/m^(n+1)].
    k_phi : float
        Frictional modulus of deformation [N/m^(n+2)].
    n : float
        Exponent of deformation [-].

    Returns
    -------
    float
        Pressure [Pa].

    Notes
    -----
    Bekker (1969); paper Sec. 2.4 (static part of the soil pressure equation);
    terramechanics_reference.md §1.
    """
    if soil_sinkage_m <= 0.0:
        return 0.0
    return (k_c / width_m + k_phi) * soil_sinkage_m ** n


# --------------------------------------------------------------------------------------------
# Soil and rubber springs in series (paper Sec. 2.4, Fig. 10)
# --------------------------------------------------------------------------------------------
@compiled
def _solve_convex(b: float, q: float, c: float) -> float:
    """Root of ``h(x) = x + b x^q - c`` on ``(0, c]`` for ``b > 0``, ``q >= 1``, ``c > 0``.

    ``h`` is increasing and convex, so Newton started from an upper bound converges
    monotonically from above. The start ``x0 = min(c, (c/b)^(1/q))`` is an upper bound (each
    term alone must not exceed c) and is within a factor 2 of the root, hence 3-6 iterations.
    A bracket [lo, hi] is kept anyway and any step leaving it is replaced by bisection
    (round-off safeguard).

    Parameters
    ----------
    b : float
        Coefficient of the power term [m^(1-q)].
    q : float
        Power (>= 1) [-].
    c : float
        Right-hand side [m].

    Returns
    -------
    float
        Root x, relative accuracy ~1e-13 [m].
    """
    x_power = (c / b) ** (1.0 / q)
    x = c if c < x_power else x_power
    lo = 0.0
    hi = x
    qm1 = q - 1.0
    for _ in range(_MAX_ITERATIONS):
        xq1 = x ** qm1
        h = x + b * x * xq1 - c
        if h > 0.0:
            hi = x
        elif h < 0.0:
            lo = x
        else:
            return x
        step = h / (1.0 + q * b * xq1)
        x_new = x - step
        if abs(step) <= _NEWTON_REL_TOL * x:
            return x_new if lo <= x_new <= hi else x
        if not lo < x_new < hi:
            x_new = 0.5 * (lo + hi)
        x = x_new
    return x


@compiled
def series_sinkage_split(total_sinkage_m: float, k_soil: float, n: float,
                         k_rubber_Pa_per_m: float, cos_theta: float
                         ) -> tuple[float, float, float]:
    """Split a total sinkage into soil sinkage and rubber deflection (static springs in series).

    Solves (paper Sec. 2.4, static parts)::

        s = dz + dl cos(theta),     p = k_soil dz^n = k_r dl

    for ``dz`` in ``[0, s]``. For ``n == 1`` the closed form ``dz = s / (1 + a)`` with
    ``a = k_soil cos(theta) / k_r`` is used. Otherwise ``dz + a dz^n = s`` is solved by a
    safeguarded Newton iteration on a convex reformulation: in ``x = dz`` for ``n > 1``, and in
    ``x = dz^n = p / k_soil`` (``x^(1/n) + a x = s``) for ``n < 1``; both are convex and
    increasing, Newton starts from an upper bound (monotone convergence, typically 3-6
    iterations, relative accuracy ~1e-13) with a bisection fallback.

    Parameters
    ----------
    total_sinkage_m : float
        Total sinkage s of the contact point (surface elevation minus point height) [m].
    k_soil : float
        Bekker modulus k_c / b + k_phi [N/m^(n+2)]. ``0`` means no soil resistance.
    n : float
        Bekker exponent, > 0 [-].
    k_rubber_Pa_per_m : float
        Rubber stiffness k_r = E_r / thickness [Pa/m]; ``math.inf`` for a rigid belt.
    cos_theta : float
        Cosine of the angle between world up and the element normal, clamped to
        ``COS_THETA_MIN`` [-].

    Returns
    -------
    soil_sinkage_m : float
        dz [m].
    rubber_deflection_m : float
        dl, along the element normal [m].
    pressure_Pa : float
        p [Pa].

    All three are zero for ``s <= 0``.
    """
    s = total_sinkage_m
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if k_soil <= 0.0:
        return s, 0.0, 0.0
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    a = k_soil * cos_t / k_rubber_Pa_per_m
    if a <= 0.0:  # rigid rubber: pure Bekker
        p = k_soil * s ** n
        return s, p / k_rubber_Pa_per_m, p
    return _series_split_soft(s, k_soil, n, k_rubber_Pa_per_m, a)


@compiled
def _series_split_soft(s: float, k_soil: float, n: float, k_rubber_Pa_per_m: float,
                       a: float) -> tuple[float, float, float]:
    """:func:`series_sinkage_split` for s > 0, k_soil > 0 and a finite rubber, given
    ``a = k_soil cos(theta) / k_r > 0``: (dz [m], dl [m], p [Pa]). Scalar math only: the
    compiled terrain law compiles this function itself (terramechanics/contact_compiled.py)."""
    if n == 1.0:
        dz = s / (1.0 + a)
        p = k_soil * dz
    elif n > 1.0:
        dz = _solve_convex(a, n, s)
        p = k_soil * dz ** n
    else:
        x = _solve_convex(1.0 / a, 1.0 / n, s / a)   # x = dz^n
        p = k_soil * x
        dz = x ** (1.0 / n)
    return dz, p / k_rubber_Pa_per_m, p


@compiled
def _series_compliances(soil_sinkage_m: float, k_soil: float, n: float,
                        k_rubber_Pa_per_m: float, cos_t: float) -> tuple[float, float]:
    """Tangent compliances ``d(dz)/dp`` and ``cos(theta) d(dl)/dp`` at a static split.

    Parameters
    ----------
    soil_sinkage_m : float
        Soil sinkage dz of the static split [m].
    k_soil : float
        Bekker modulus [N/m^(n+2)].
    n : float
        Bekker exponent [-].
    k_rubber_Pa_per_m : float
        Rubber stiffness [Pa/m].
    cos_t : float
        Clamped cos(theta) [-].

    Returns
    -------
    tuple of float
        (soil compliance [m/Pa], rubber compliance projected on s [m/Pa]); the soil one is
        ``math.inf`` where the soil tangent stiffness is zero.
    """
    c_rubber = cos_t / k_rubber_Pa_per_m
    if k_soil <= 0.0:
        return math.inf, c_rubber
    if soil_sinkage_m > 0.0:
        return soil_sinkage_m ** (1.0 - n) / (k_soil * n), c_rubber
    if n < 1.0:
        return 0.0, c_rubber
    if n == 1.0:
        return 1.0 / k_soil, c_rubber
    return math.inf, c_rubber


@compiled
def _tangent_and_soil_weight(c_soil: float, c_rubber: float) -> tuple[float, float]:
    """Series tangent ``dp/ds`` and soil share ``w_soil = d(dz)/ds`` from two compliances.

    Parameters
    ----------
    c_soil : float
        Soil tangent compliance [m/Pa].
    c_rubber : float
        Rubber tangent compliance projected on s [m/Pa].

    Returns
    -------
    tuple of float
        (dp/ds [Pa/m], w_soil [-]); ``w_rubber = 1 - w_soil``.
    """
    if c_soil == math.inf:
        return 0.0, 1.0
    total = c_soil + c_rubber
    if total <= 0.0:  # rigid soil on a rigid belt
        return math.inf, 0.5
    return 1.0 / total, c_soil / total


@compiled
def series_stiffness(total_sinkage_m: float, k_soil: float, n: float,
                     k_rubber_Pa_per_m: float, cos_theta: float) -> float:
    """Tangent ``dp/ds`` of the static series law :func:`series_sinkage_split`.

    From ``ds = d(dz) + cos(theta) d(dl)`` and ``dp = k_soil n dz^(n-1) d(dz) = k_r d(dl)``::

        dp/ds = 1 / ( dz^(1-n) / (n k_soil) + cos(theta) / k_r )

    i.e. the two tangent compliances add. At ``dz -> 0`` the soil tangent is infinite for
    ``n < 1`` (``dp/ds -> k_r / cos(theta)``) and zero for ``n > 1`` (``dp/ds -> 0``).

    Parameters
    ----------
    total_sinkage_m : float
        Total sinkage s [m].
    k_soil : float
        Bekker modulus k_c / b + k_phi [N/m^(n+2)].
    n : float
        Bekker exponent [-].
    k_rubber_Pa_per_m : float
        Rubber stiffness [Pa/m].
    cos_theta : float
        Cosine of the element tilt, clamped to ``COS_THETA_MIN`` [-].

    Returns
    -------
    float
        dp/ds [Pa/m]; zero out of contact (s <= 0).

    Notes
    -----
    Paper Sec. 2.4 (series of Bekker soil and linear rubber), differentiated.
    """
    if total_sinkage_m <= 0.0:
        return 0.0
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    dz = series_sinkage_split(total_sinkage_m, k_soil, n, k_rubber_Pa_per_m, cos_t)[0]
    c_soil, c_rubber = _series_compliances(dz, k_soil, n, k_rubber_Pa_per_m, cos_t)
    return _tangent_and_soil_weight(c_soil, c_rubber)[0]


@compiled
def series_damping(k_vt_soil: float, k_vr_rubber: float, cos_theta: float,
                   soil_sinkage_m: float, k_soil: float, n: float,
                   k_rubber_Pa_per_m: float) -> float:
    """Effective damping ``c_eff`` of two Kelvin-Voigt units in series, reduced to ``p(s, s')``.

    Model (paper Sec. 2.4)::

        p = k_soil dz^n + k_vt dz'          (soil)
        p = k_r dl      + k_vr dl'          (rubber)
        s = dz + dl cos(theta)

    Exactly, this has one internal state (the split), so ``p`` is not a function of ``s, s'``
    alone. The authors' code solves it as an algebraic loop with 1 ms backward differences
    for the rates (facts sheet §6.2). Here it is reduced to ``p = p_static(s) + c_eff s'``.

    Derivation (chosen approximation). Write the rubber in terms of its projection on ``s``,
    ``y = dl cos(theta)``: stiffness ``k_r / cos(theta)``, damping ``k_vr / cos(theta)``.
    Assume the rate is split like a static increment (quasi-static internal node)::

        dz' = w_soil s',   y' = w_rubber s',
        w_soil = d(dz)/ds = C_soil / (C_soil + C_rubber),   w_rubber = 1 - w_soil

    with the tangent compliances ``C_soil = dz^(1-n) / (n k_soil)`` and
    ``C_rubber = cos(theta) / k_r``. The two units then carry different viscous pressures
    ``k_vt dz'`` and ``k_vr dl'``; the single pressure doing the same virtual work on ``s``
    (``p ds = p_soil d(dz) + p_rubber dy``) is their average weighted by the same shares::

        c_eff = k_vt w_soil^2 + (k_vr / cos(theta)) w_rubber^2
              = k_vt (d(dz)/ds)^2 + k_vr cos(theta) (d(dl)/ds)^2

    Equivalently ``c_eff s'^2`` is the power dissipated by both dampers. The same ``c_eff`` is
    the exact first-order (low-frequency) term of the series impedance
    ``1/Z = 1/(k_1 + i w c_1) + 1/(k_2 + i w c_2)`` of the linearised units, so the
    approximation is consistent at the tangent for rates slower than the internal relaxation
    time ``tau = (k_vt + k_vr/cos) / (k_t,soil + k_r/cos)`` (about 1 ms for the paper's sandy
    loam, 1e-5 s for the rigid floors). Above ``1/tau`` the exact series behaves like the two
    dampers in series (much less damping when ``k_vt >> k_vr``); that regime is not resolved.

    Consequences: for ``n < 1`` the soil tangent is infinite at first touch, so ``w_soil -> 0``
    and ``c_eff -> k_vr / cos(theta)`` there; for a very stiff belt ``c_eff -> k_vt``.

    Parameters
    ----------
    k_vt_soil : float
        Soil damping coefficient k_vt [Pa s/m] (= N s/m^3).
    k_vr_rubber : float
        Rubber damping coefficient k_vr [Pa s/m].
    cos_theta : float
        Cosine of the element tilt, clamped to ``COS_THETA_MIN`` [-].
    soil_sinkage_m : float
        Soil sinkage dz of the static split (from :func:`series_sinkage_split`) [m].
    k_soil : float
        Bekker modulus k_c / b + k_phi [N/m^(n+2)].
    n : float
        Bekker exponent [-].
    k_rubber_Pa_per_m : float
        Rubber stiffness [Pa/m].

    Returns
    -------
    float
        c_eff such that p = p_static(s) + c_eff s' [Pa s/m].
    """
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    c_soil, c_rubber = _series_compliances(soil_sinkage_m, k_soil, n, k_rubber_Pa_per_m, cos_t)
    w_soil = _tangent_and_soil_weight(c_soil, c_rubber)[1]
    w_rubber = 1.0 - w_soil
    return k_vt_soil * w_soil * w_soil + k_vr_rubber / cos_t * w_rubber * w_rubber


@compiled
def series_pressure(total_sinkage_m: float, sinkage_rate_m_per_s: float, k_soil: float,
                    n: float, k_vt_soil: float, k_rubber_Pa_per_m: float,
                    k_vr_rubber: float, cos_theta: float) -> tuple[float, float, float]:
    """Contact pressure of the soil-rubber series with damping, ``p = max(0, p_s + c_eff s')``.

    ``p_static`` and the split come from :func:`series_sinkage_split`; ``c_eff`` from
    :func:`series_damping` (see there for the derivation). The ``max(0, .)`` follows the
    paper/code (soil and rubber cannot pull).

    Parameters
    ----------
    total_sinkage_m : float
        Total sinkage s [m].
    sinkage_rate_m_per_s : float
        ds/dt, positive when the point goes deeper [m/s].
    k_soil : float
        Bekker modulus k_c / b + k_phi [N/m^(n+2)].
    n : float
        Bekker exponent [-].
    k_vt_soil : float
        Soil damping k_vt [Pa s/m].
    k_rubber_Pa_per_m : float
        Rubber stiffness k_r [Pa/m].
    k_vr_rubber : float
        Rubber damping k_vr [Pa s/m].
    cos_theta : float
        Cosine of the element tilt, clamped to ``COS_THETA_MIN`` [-].

    Returns
    -------
    pressure_Pa : float
        p >= 0 [Pa].
    soil_sinkage_m : float
        Static soil sinkage dz [m].
    rubber_deflection_m : float
        Static rubber deflection dl [m].

    All zero for ``s <= 0``.

    Notes
    -----
    Paper Sec. 2.4, soil and rubber pressure equations; facts sheet §6.2.
    """
    if total_sinkage_m <= 0.0:
        return 0.0, 0.0, 0.0
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    dz, dl, p = series_sinkage_split(total_sinkage_m, k_soil, n, k_rubber_Pa_per_m, cos_t)
    if sinkage_rate_m_per_s != 0.0:
        c_eff = series_damping(k_vt_soil, k_vr_rubber, cos_t, dz, k_soil, n, k_rubber_Pa_per_m)
        p += c_eff * sinkage_rate_m_per_s
        if p < 0.0:
            p = 0.0
    return p, dz, dl


@compiled
def series_stored_energy_per_area(soil_sinkage_m: float, rubber_deflection_m: float, k_soil: float,
                                  n: float) -> float:
    """Elastic energy per unit area stored in the static soil-rubber series (paper Sec. 2.4,
    :func:`series_sinkage_split`), the potential of its static pressure::

        e = integral of p_s d(dz) + integral of p_s d(dl) = p_s dz / (n + 1) + p_s dl / 2,
        p_s = k_soil dz^n = k_r dl

    so that de/ds = p_s for an untilted element (s = dz + dl). The soil is elastic in this model
    (it springs back along the loading curve), so this energy is returned on unloading and only
    the damping part of the pressure dissipates. [J/m^2]

    Parameters
    ----------
    soil_sinkage_m, rubber_deflection_m : float
        dz and dl of :func:`series_sinkage_split`. [m]
    k_soil : float
        Bekker modulus k_c / b + k_phi (0: no soil resistance). [N/m^(n+2)]
    n : float
        Bekker exponent. [-]
    """
    if soil_sinkage_m <= 0.0 or k_soil <= 0.0:
        return 0.0
    p_static = k_soil * soil_sinkage_m ** n
    return p_static * (soil_sinkage_m / (n + 1.0) + 0.5 * rubber_deflection_m)


# --------------------------------------------------------------------------------------------
# Shear (Mohr-Coulomb / friction cap, Janosi-Hanamoto)
# --------------------------------------------------------------------------------------------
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
    Paper Sec. 2.4 (sin/cos of delta); facts sheet §6.3.
    """
    speed = math.sqrt(v_x * v_x + v_z * v_z)
    denominator = speed if speed > v_min else v_min
    return v_x / denominator, v_z / denominator


# --------------------------------------------------------------------------------------------
# Bulldozing and grouser traction (paper Sec. 2.4, Fig. 12; facts sheet §6.4)
# --------------------------------------------------------------------------------------------
@compiled
def passive_earth_factor(tan_phi: float) -> float:
    """Rankine passive earth pressure factor ``N_phi = tan^2(pi/4 + phi/2)``.

    Parameters
    ----------
    tan_phi : float
        Tangent of the angle of internal shearing resistance [-].

    Returns
    -------
    float
        N_phi [-].

    Notes
    -----
    Paper Sec. 2.4 (definition of N_phi); equal to (1 + sin phi) / (1 - sin phi).
    """
    t = math.tan(0.25 * math.pi + 0.5 * math.atan(tan_phi))
    return t * t


@compiled
def face_sinkage(soil_sinkage_m: float, cos_theta: float) -> float:
    """Soil sinkage measured along the element face, ``dz / cos(theta)``.

    Parameters
    ----------
    soil_sinkage_m : float
        Soil part dz of the sinkage [m].
    cos_theta : float
        Cosine of the element tilt, clamped to ``COS_THETA_MIN`` [-].

    Returns
    -------
    float
        dz / cos(theta) [m].
    """
    return soil_sinkage_m / (cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN)


@compiled
def is_soil_deformed(soil_sinkage_m: float, cos_theta: float,
                     threshold_m: float = RIGID_SINKAGE_THRESHOLD_M) -> bool:
    """The "1 mm rule": True if ``dz / cos(theta) > threshold`` (bulldozing/grouser forces on).

    Parameters
    ----------
    soil_sinkage_m : float
        Soil part dz of the sinkage [m].
    cos_theta : float
        Cosine of the element tilt [-].
    threshold_m : float, optional
        Threshold, default ``RIGID_SINKAGE_THRESHOLD_M`` = 1 mm [m].

    Returns
    -------
    bool
        Whether the bulldozing and grouser traction forces apply.

    Notes
    -----
    Paper Sec. 2.4 (forces "set to zero ... when dz/cos(theta) <= 1 mm"); facts sheet §6.4.
    """
    return face_sinkage(soil_sinkage_m, cos_theta) > threshold_m


@compiled
def tanh_switch(value: float, gain: float = SWITCH_GAIN_S_PER_M) -> float:
    """Smooth step ``0.5 (tanh(gain v) + 1)`` replacing ``(sign(v) + 1) / 2`` (authors' code).

    Parameters
    ----------
    value : float
        Switching variable, usually a slip speed [m/s].
    gain : float, optional
        Sharpness, default 1000 [s/m].

    Returns
    -------
    float
        Value in [0, 1] [-].

    Notes
    -----
    Paper Sec. 2.4 writes sign(); facts sheet §6.4 gives the tanh form of the code.
    """
    return 0.5 * (math.tanh(gain * value) + 1.0)


@compiled
def speed_ramp(speed_m_per_s: float, ramp_speed_m_per_s: float = SLIP_SPEED_MIN_M_PER_S
               ) -> float:
    """Linear ramp ``min(|v| / v_ramp, 1)`` applied to the flat-part bulldozing (code, §6.4).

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
def bulldozing_force_per_length(sinkage_m: float, height_cap_m: float, gamma_s: float,
                                cohesion: float, N_phi: float, squared: bool = True) -> float:
    """Passive (bulldozing) soil resistance per unit length of an element edge.

    ``F' = 1/2 gamma_s h^2 N_phi + 2 c h sqrt(N_phi)`` with ``h = min(sinkage, cap)``
    (``h`` clipped at 0). Multiply by the edge length (``l_e`` for the flat part, ``lg`` for a
    grouser) for the force, and apply the 1 mm rule (:func:`is_soil_deformed`) and the
    direction switches (:func:`tanh_switch`, :func:`speed_ramp`) in the caller.

    ``squared=True`` (default) is the authors' code form, which is the Rankine passive force of
    a vertical wall of height ``h`` per unit width: ``gamma_s h^2`` is N/m^3 * m^2 = N/m and
    ``c h`` is Pa * m = N/m, so both terms are a force per unit length. The paper prints
    ``1/2 gamma_s h N_phi`` (``squared=False``), which is N/m^2, inconsistent with the
    cohesion term (N/m) and with ``F_b = (...) l_e`` being a force; it is kept only for
    comparison with the printed equations.

    Parameters
    ----------
    sinkage_m : float
        Soil sinkage along the face, dz / cos(theta) (see :func:`face_sinkage`) [m].
    height_cap_m : float
        Cap of h: element height h_e = 0.012 for the flat part, grouser height h_g = 0.0125
        for grouser points [m].
    gamma_s : float
        Soil specific weight [N/m^3].
    cohesion : float
        Soil cohesion c [Pa].
    N_phi : float
        Passive earth factor (:func:`passive_earth_factor`) [-].
    squared : bool, optional
        True: code form (h^2); False: paper's printed form (h).

    Returns
    -------
    float
        Force per unit edge length [N/m] (code form).

    Notes
    -----
    Paper Sec. 2.4, F_b and F_g (Wong 2001); facts sheet §6.4 and §11.
    """
    h = sinkage_m if sinkage_m < height_cap_m else height_cap_m
    if h <= 0.0:
        return 0.0
    h_gamma = h * h if squared else h
    return 0.5 * gamma_s * h_gamma * N_phi + 2.0 * cohesion * h * math.sqrt(N_phi)


@compiled
def grouser_traction_force(sinkage_m: float, height_cap_m: float, flat_pressure_Pa: float,
                           gamma_s: float, cohesion: float, N_phi: float, width_m: float,
                           shear_displacement_x_m: float, K_m: float,
                           squared: bool = True) -> float:
    """Magnitude of the grouser traction force on one grouser face of one strip.

    ``F_t = (1/2 gamma_s h^2 N_phi + |p_1| h N_phi + 2 c h sqrt(N_phi)) w (1 - exp(-|j_x|/K))``
    with ``h = min(sinkage, cap)`` (clipped at 0). The surcharge ``|p_1|`` is the pressure of
    the flat point of the same strip. The direction (opposing the x slip, switched by
    ``tanh_switch(+-v_x)``) and the 1 mm rule are applied by the caller. ``squared`` as in
    :func:`bulldozing_force_per_length`.

    Parameters
    ----------
    sinkage_m : float
        Soil sinkage of the grouser point along the face, dz_2 / cos(theta) [m].
    height_cap_m : float
        Grouser height h_g = 0.0125 [m].
    flat_pressure_Pa : float
        Pressure p_1 of the flat point of the same strip (surcharge) [Pa].
    gamma_s : float
        Soil specific weight [N/m^3].
    cohesion : float
        Soil cohesion c [Pa].
    N_phi : float
        Passive earth factor [-].
    width_m : float
        Strip width w_e / nz [m].
    shear_displacement_x_m : float
        Longitudinal shear displacement j_x of the grouser point [m].
    K_m : float
        Shear deformation modulus [m].
    squared : bool, optional
        True: code form (h^2 in the gamma term); False: paper's printed form.

    Returns
    -------
    float
        Force magnitude [N].

    Notes
    -----
    Paper Sec. 2.4, F_t,i (Nicolini et al. 2018); facts sheet §6.4.
    """
    h = sinkage_m if sinkage_m < height_cap_m else height_cap_m
    if h <= 0.0:
        return 0.0
    h_gamma = h * h if squared else h
    per_width = (0.5 * gamma_s * h_gamma * N_phi + abs(flat_pressure_Pa) * h * N_phi
                 + 2.0 * cohesion * h * math.sqrt(N_phi))
    return -per_width * width_m * math.expm1(-abs(shear_displacement_x_m) / K_m)


# --------------------------------------------------------------------------------------------
# Array forms (numpy broadcasting) of the laws above, for rigs, post-processing and plots
# --------------------------------------------------------------------------------------------
bekker_pressure_array = vectorised(bekker_pressure)
series_sinkage_split_array = vectorised(series_sinkage_split, outputs=3)
series_stiffness_array = vectorised(series_stiffness)
series_damping_array = vectorised(series_damping)
series_pressure_array = vectorised(series_pressure, outputs=3)
shear_strength_cap_array = vectorised(shear_strength_cap)
janosi_shear_stress_array = vectorised(janosi_shear_stress)
slip_direction_array = vectorised(slip_direction, outputs=2)
passive_earth_factor_array = vectorised(passive_earth_factor)
bulldozing_force_per_length_array = vectorised(bulldozing_force_per_length)
grouser_traction_force_array = vectorised(grouser_traction_force)
is_soil_deformed_array = vectorised(is_soil_deformed, dtype=np.bool_)
