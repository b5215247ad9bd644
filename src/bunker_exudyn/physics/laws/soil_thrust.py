"""Forces of the soil on the faces of a sunken element: bulldozing (lateral) and grouser traction
(longitudinal), switched on by the 1 mm rule (paper Sec. 2.4, Fig. 12).
"""
from __future__ import annotations

import math

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.laws.pressure import COS_THETA_MIN


#: The "1 mm rule" (paper Sec. 2.4, last paragraph; docs/authors_model.md §6.4): bulldozing and grouser
#: traction forces are zero unless the soil part of the sinkage measured along the face,
#: dz / cos(theta), exceeds this value. On rigid ground dz is micrometres, so the rule switches
#: them off there [m].
RIGID_SINKAGE_THRESHOLD_M: float = 1e-3

#: Gain of the smooth sign switch 0.5 (tanh(1000 v) + 1) of the authors' code (docs/authors_model.md §6.4) [s/m].
SWITCH_GAIN_S_PER_M: float = 1000.0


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
    Paper Sec. 2.4 (forces "set to zero ... when dz/cos(theta) <= 1 mm"); docs/authors_model.md §6.4.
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
    Paper Sec. 2.4 writes sign(); docs/authors_model.md §6.4 gives the tanh form of the code.
    """
    return 0.5 * (math.tanh(gain * value) + 1.0)


@compiled
def bulldozing_force_per_length(sinkage_m: float, height_cap_m: float, gamma_s: float,
                                cohesion: float, N_phi: float, squared: bool = True) -> float:
    """Passive (bulldozing) soil resistance per unit length of an element edge.

    ``F' = 1/2 gamma_s h^2 N_phi + 2 c h sqrt(N_phi)`` with ``h = min(sinkage, cap)``
    (``h`` clipped at 0). Multiply by the edge length (``l_e`` for the flat part, ``lg`` for a
    grouser) for the force, and apply the 1 mm rule (:func:`is_soil_deformed`) and the
    direction switches (:func:`tanh_switch`, :func:`~bunker_exudyn.physics.laws.shear.speed_ramp`) in the caller.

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
    Paper Sec. 2.4, F_b and F_g (Wong 2001); docs/authors_model.md §6.4 and §11.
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
    Paper Sec. 2.4, F_t,i (Nicolini et al. 2018); docs/authors_model.md §6.4.
    """
    h = sinkage_m if sinkage_m < height_cap_m else height_cap_m
    if h <= 0.0:
        return 0.0
    h_gamma = h * h if squared else h
    per_width = (0.5 * gamma_s * h_gamma * N_phi + abs(flat_pressure_Pa) * h * N_phi
                 + 2.0 * cohesion * h * math.sqrt(N_phi))
    return -per_width * width_m * math.expm1(-abs(shear_displacement_x_m) / K_m)


@compiled
def face_onset_weight(face_sinkage_m: float, ramp_m: float) -> float:
    """Smooth onset of the face forces with the soil sinkage along the face, replacing the step of
    the 1 mm rule (:func:`is_soil_deformed`): ``3 t^2 - 2 t^3`` with ``t = h / ramp`` clipped to
    [0, 1], so the forces and their slope are continuous (issue 31). On rigid ground the soil
    sinkage is micrometres, so the faces stay off there as with the rule. [-]

    Parameters
    ----------
    face_sinkage_m : float
        Soil sinkage along the face, dz / cos(theta) [m].
    ramp_m : float
        Sinkage of full force, > 0 (the rule's 1 mm) [m].
    """
    if face_sinkage_m <= 0.0:
        return 0.0
    t = face_sinkage_m / ramp_m
    if t >= 1.0:
        return 1.0
    return t * t * (3.0 - 2.0 * t)


@compiled
def side_shear_force(sinkage_m: float, height_cap_m: float, pressure_Pa: float, cohesion: float,
                     tan_phi: float, earth_pressure_ratio: float, side_length_m: float,
                     mobilisation: float) -> float:
    """Shear force on one side plane of the soil held between two grousers (tip-plane traction).

    ``F_s = (c + K_s p tan(phi)) h l_s g`` with ``h = min(sinkage, cap)`` and g the mobilised
    fraction of the point's shear (Janosi's ``1 - exp(-|j| / K)`` or its hardening form): the
    vertical plane at the belt's edge, from the grouser tips up over the sunk grouser height, along
    the side length ``l_s``, sheared with the Mohr-Coulomb strength under the lateral earth
    pressure ``K_s p``. With ``K_s = 0.5`` and ``c = 0`` this is Bekker's grouser factor
    ``1 + 0.64 (h/b) arccot(h/b)`` for ``h << b`` (Bekker 1956, Theory of Land Locomotion; Wong,
    Theory of Ground Vehicles, Sec. 2.4), with cohesion its ``c (1 + 2 h / b)``. [N]

    Parameters
    ----------
    sinkage_m : float
        Soil sinkage of the grouser tip along the face [m].
    height_cap_m : float
        Grouser height [m].
    pressure_Pa : float
        Normal pressure of the belt over the held soil [Pa].
    cohesion, tan_phi : float
        c [Pa] and tan(phi) [-] of the soil.
    earth_pressure_ratio : float
        K_s, lateral over vertical stress in the held soil [-].
    side_length_m : float
        Length of the side plane the point stands for [m].
    mobilisation : float
        tau / tau_max of the point's shear, 0 .. 1 [-].
    """
    h = sinkage_m if sinkage_m < height_cap_m else height_cap_m
    if h <= 0.0 or pressure_Pa < 0.0:
        return 0.0
    strength = cohesion + earth_pressure_ratio * pressure_Pa * tan_phi
    return strength * h * side_length_m * mobilisation
