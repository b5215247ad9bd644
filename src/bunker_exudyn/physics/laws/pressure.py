"""Normal pressure under a belt point: Bekker pressure-sinkage, in series with the rubber's
compliance (paper Sec. 2.4, Fig. 10), its tangent stiffness, damping and stored energy.
"""
from __future__ import annotations

import math

from bunker_exudyn.jit import compiled


#: Lower clamp of cos(theta) used by the authors' code (docs/authors_model.md §6.2) [-].
COS_THETA_MIN: float = 1e-6

_NEWTON_REL_TOL: float = 1e-13

_MAX_ITERATIONS: int = 200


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
    docs/terramechanics.md §1.
    """
    if soil_sinkage_m <= 0.0:
        return 0.0
    return (k_c / width_m + k_phi) * soil_sinkage_m ** n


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
    compiled terrain law compiles this function itself (physics/element_contact.py)."""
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
    for the rates (docs/authors_model.md §6.2). Here it is reduced to ``p = p_static(s) + c_eff s'``.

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
    return _damping_of_compliances(k_vt_soil, k_vr_rubber, cos_t, c_soil, c_rubber)


@compiled
def _damping_of_compliances(k_vt_soil: float, k_vr_rubber: float, cos_t: float, c_soil: float,
                            c_rubber: float) -> float:
    """``c_eff`` of :func:`series_damping` from the two tangent compliances [m/Pa]. [Pa s/m]"""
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
    Paper Sec. 2.4, soil and rubber pressure equations; docs/authors_model.md §6.2.
    """
    p, dz, dl, _ = series_pressure_parts(total_sinkage_m, sinkage_rate_m_per_s, k_soil, n, k_vt_soil,
                                         k_rubber_Pa_per_m, k_vr_rubber, cos_theta)
    return p, dz, dl


@compiled
def series_pressure_parts(total_sinkage_m: float, sinkage_rate_m_per_s: float, k_soil: float,
                          n: float, k_vt_soil: float, k_rubber_Pa_per_m: float,
                          k_vr_rubber: float, cos_theta: float) -> tuple[float, float, float, float]:
    """:func:`series_pressure` (p [Pa], dz [m], dl [m]) and its static part p_s [Pa], the
    pressure at rate 0: ``p - p_s`` is the damping's share (the energy account books its power,
    physics.element_contact.OUT_POWER_NORMAL_DAMPING). All zero for ``s <= 0``."""
    if total_sinkage_m <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    cos_t = cos_theta if cos_theta > COS_THETA_MIN else COS_THETA_MIN
    dz, dl, p_static = series_sinkage_split(total_sinkage_m, k_soil, n, k_rubber_Pa_per_m, cos_t)
    p = p_static
    if sinkage_rate_m_per_s != 0.0:
        c_eff = series_damping(k_vt_soil, k_vr_rubber, cos_t, dz, k_soil, n, k_rubber_Pa_per_m)
        p += c_eff * sinkage_rate_m_per_s
        if p < 0.0:
            p = 0.0
    return p, dz, dl, p_static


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
