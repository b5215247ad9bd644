"""Contact between a rolling body (sprocket, idler, roller, road wheel) and one belt element.

Physics of the paper's Sec. 2.3 (docs/authors_model.md §5) as a pure function of the relative kinematics,
plus a thin adapter that turns it into an Exudyn ``RigidBodySpringDamper`` user function, so the
contact forces enter Exudyn's implicit solve (their Jacobian is formed by Exudyn).

Element frame (REP 103 convention of this project): x along the belt, y lateral (left), z the
belt normal pointing to the wheels. Relative kinematics are those of the wheel with respect to
the element, resolved in the element frame.

Modelling notes
---------------
* Marker placement. The element-side marker of a contact pair is re-placed once per time step
  (see :class:`bunker_exudyn.model.contact_manager.ContactManager`) at the element-fixed point where the
  wheel centre currently is; the wheel-side marker is the wheel centre. Both markers therefore
  coincide at the start of each step, so the connector's relative velocity is the velocity of
  the wheel material relative to the element material, and the torques below give each body the
  exact moment of the contact force about its own marker (the paper's pair is not moment
  balanced, docs/authors_model.md §5; ours is, up to the relative displacement within one step, which is
  included in the force point).
* The smoothing window s(d_x, d_z) multiplies every term, as in the paper (kappa = 1000 1/m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.belt import wrapped_surface
from bunker_exudyn.params.vehicle import Belt, RollerContact, Wheel


@dataclass(frozen=True)
class RollerContactLaw:
    """Stiffness and friction data of one rolling body against the belt (docs/authors_model.md §5).

    Attributes
    ----------
    radius_m : float
        Contact radius R of the rolling body. [m]
    half_element_length_m : float
        l_e / 2 of the smoothing window. [m]
    kappa_per_m : float
        Smoothing sharpness kappa. [1/m]
    normal_stiffness_N_per_m, normal_damping_N_s_per_m : float
        K_n, D_n. [N/m], [N s/m]
    lateral_stiffness_N_per_m, lateral_damping_N_s_per_m : float
        K_l, D_l. [N/m], [N s/m]
    tilt_stiffness_N_m_per_rad, tilt_damping_N_m_s_per_rad : float
        K_x = K_y, D_x = D_y of the two misalignment angles. [N m/rad], [N m s/rad]
    tangential_damping_N_s_per_m : float
        D_t of the no-slip sprocket law; 0 selects the friction law. [N s/m]
    friction_gammas : tuple
        gamma_1..gamma_6 of the Oestersoetebier friction law. [-, s/m, s/m, -, s/m, s/m]
    kind : int
        0 the authors' point law (:func:`roller_wrench`), 1 the cylinder against the face
        (:mod:`bunker_exudyn.physics.cylinder_contact`).
    winkler_N_per_m2 : float
        Cylinder law: modulus k_w of the inner rubber as a Winkler layer (line load per overlap
        depth). [N/m^2]
    hysteresis : float
        Cylinder law: beta = pi eta / 4 of the indentation hysteresis. [-]
    hysteresis_rate_m_per_s : float
        Cylinder law: the indentation rate that smooths the loading/unloading switch. [m/s]
    drive_mu : float
        The sprocket's friction drive at the pitch line: mu_d (0: not this drive). [-]
    drive_slip_m_per_s : float
        Its regularisation: slip at the pitch line over which the friction rises to mu_d. [m/s]
    drive_stick_N_per_m : float
        The friction drive as an elastic-plastic stick (``sprocket_drive = "pitch_stick"``): the
        tangential stiffness k_t of the rubber between the sprocket and the pitch line, up to
        mu_d N (:func:`stick_friction_force`; 0: the slip-rate law above). [N/m]
    pitch_offset_m : float
        Distance from the inner face to the belt's pitch line (the element's centre line). [m]
    force_at_centre : bool
        The authors' law applies its force on the element under the wheel centre as it is
        (True) or at the step's anchor (False; ``RollerContact.force_point``).
    surface_curvature_per_m, surface_sag_m : float
        The cylinder law's belt surface on this wheel (``belt.wrap_geometry = "continuous"`` on
        a wheel the belt wraps): the continuous inner surface of a wrapped element,
        :func:`~bunker_exudyn.physics.belt.wrapped_surface` (both 0: the element's flat face). [1/m], [m]
    """

    radius_m: float
    half_element_length_m: float
    kappa_per_m: float
    normal_stiffness_N_per_m: float
    normal_damping_N_s_per_m: float
    lateral_stiffness_N_per_m: float
    lateral_damping_N_s_per_m: float
    tilt_stiffness_N_m_per_rad: float
    tilt_damping_N_m_s_per_rad: float
    tangential_damping_N_s_per_m: float
    friction_gammas: tuple[float, float, float, float, float, float]
    kind: int = 0
    winkler_N_per_m2: float = 0.0
    hysteresis: float = 0.0
    hysteresis_rate_m_per_s: float = 1.0
    drive_mu: float = 0.0
    drive_slip_m_per_s: float = 1.0
    pitch_offset_m: float = 0.0
    drive_stick_N_per_m: float = 0.0
    force_at_centre: bool = False
    surface_curvature_per_m: float = 0.0
    surface_sag_m: float = 0.0


def effective_contact_modulus(e1_Pa: float, nu1: float, e2_Pa: float, nu2: float) -> float:
    """Hertzian effective modulus E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2). [Pa]"""
    return 1.0 / ((1.0 - nu1 ** 2) / e1_Pa + (1.0 - nu2 ** 2) / e2_Pa)


def friction_gammas(c: RollerContact) -> tuple[float, float, float, float, float, float]:
    """Coefficients gamma_1..6 of the friction law of Oestersoetebier et al. (2014), docs/authors_model.md §5.

    Returns (gamma_1 [-], gamma_2 [s/m], gamma_3 [s/m], gamma_4 [-], gamma_5 [s/m],
    gamma_6 [s/m]) from mu_s, mu_k, v_e1, v_e2 and k_v.
    """
    ve1, ve2, kv = c.friction_v_e1_m_per_s, c.friction_v_e2_m_per_s, c.friction_k_v_s_per_m
    g4 = c.friction_mu_kinetic - kv * ve2
    g1 = (c.friction_mu_static - math.tanh(2 * ve1 / ve2) * g4 - 2 * kv * ve1) / (
        math.tanh(2 * ve2 / ve1) - math.tanh(2 * ve1 / ve2)) - g4
    g2 = 2.0 / ve1
    g3 = 3.0 / ve2
    return (g1, g2, g3, g4, g2, kv)


def roller_contact_law(wheel: Wheel, belt: Belt, contact: RollerContact, element_length_m: float,
                       is_sprocket: bool, wrapped: bool = False) -> RollerContactLaw:
    """Contact law of ``wheel`` against the belt (stiffnesses of docs/authors_model.md §5 from E*, L
    and lar). With ``contact.contact_model = "cylinder"`` the law of
    :mod:`~bunker_exudyn.physics.cylinder_contact`: the inner rubber as a Winkler layer k_w =
    E_r lar / (h / 2) with the rubber's loss factor (``belt.bushing_loss_factor``) as its
    hysteresis; with ``contact.sprocket_drive = "pitch_friction"`` the sprocket drives by friction
    at the pitch line instead of the viscous grip (``"pitch_stick"``: as an elastic-plastic stick
    of stiffness :func:`stick_stiffness`). ``wrapped``: the belt wraps this wheel (its
    arc is longer than an element, :func:`~bunker_exudyn.model.track_geometry.wrapped_wheels`);
    with ``belt.wrap_geometry = "continuous"`` the cylinder law then loads the continuous inner
    surface of a wrapped belt instead of the flat face."""
    e_star = effective_contact_modulus(belt.youngs_modulus_Pa, belt.poisson_ratio,
                                       contact.wheel_youngs_modulus_Pa, contact.wheel_poisson_ratio)
    cylinder = contact.contact_model == "cylinder"
    surface = (wrapped_surface(wheel.radius_m, belt.thickness_m, element_length_m)
               if cylinder and wrapped and belt.wrap_geometry == "continuous" else (0.0, 0.0))
    pitch_drive = is_sprocket and contact.sprocket_drive in ("pitch_friction", "pitch_stick")
    stick = is_sprocket and contact.sprocket_drive == "pitch_stick"
    if stick and not cylinder:
        raise ValueError("roller_contact.sprocket_drive = 'pitch_stick' needs roller_contact.contact_model = 'cylinder' "
                         f"(got {contact.contact_model!r})")
    k_n = 0.25 * math.pi * e_star * wheel.contact_length_m
    d_n = k_n * contact.normal_damping_ratio_s
    arm2 = (0.5 * wheel.contact_width_m - 0.25 * wheel.contact_length_m) ** 2
    return RollerContactLaw(
        radius_m=wheel.radius_m,
        half_element_length_m=0.5 * element_length_m,
        kappa_per_m=contact.smoothing_kappa_per_m,
        normal_stiffness_N_per_m=k_n,
        normal_damping_N_s_per_m=d_n,
        lateral_stiffness_N_per_m=k_n,
        lateral_damping_N_s_per_m=d_n,
        tilt_stiffness_N_m_per_rad=k_n * arm2,
        tilt_damping_N_m_s_per_rad=d_n * arm2,
        tangential_damping_N_s_per_m=(contact.sprocket_tangential_damping_N_s_per_m
                                      if is_sprocket and not pitch_drive else 0.0),
        friction_gammas=friction_gammas(contact),
        kind=1 if cylinder else 0,
        winkler_N_per_m2=belt.youngs_modulus_Pa * wheel.contact_width_m / (0.5 * belt.thickness_m) if cylinder else 0.0,
        hysteresis=0.25 * math.pi * belt.bushing_loss_factor if cylinder else 0.0,
        hysteresis_rate_m_per_s=contact.hysteresis_rate_m_per_s,
        drive_mu=contact.sprocket_friction_mu if pitch_drive else 0.0,
        drive_slip_m_per_s=contact.sprocket_friction_slip_m_per_s,
        pitch_offset_m=0.5 * belt.thickness_m,
        drive_stick_N_per_m=stick_stiffness(belt, wheel, element_length_m) if stick else 0.0,
        force_at_centre=contact.force_point == "wheel_centre",
        surface_curvature_per_m=surface[0],
        surface_sag_m=surface[1],
    )


def stick_stiffness(belt: Belt, wheel: Wheel, element_length_m: float) -> float:
    """Tangential stiffness of the sprocket's stick on one element: the inner rubber between the
    wheel and the pitch line (thickness h / 2) sheared over the element's face (the wheel's contact
    width times the element length), k_t = G_r w l_e / (h / 2), G_r = E_r / (2 (1 + nu_r)); the
    tangential counterpart of the cylinder law's Winkler layer k_w = E_r w / (h / 2). [N/m]

    Approximation: the whole face, also where the wheel touches only part of it (at the wrap's
    ends); there the cap mu N, which falls with the contact, decides."""
    return belt.shear_modulus_Pa * wheel.contact_width_m * element_length_m / (0.5 * belt.thickness_m)


#: Entries of the float vector a compiled roller law reads (:func:`law_vector`).
(LAW_RADIUS, LAW_HALF_LENGTH, LAW_KAPPA, LAW_K_N, LAW_D_N, LAW_K_L, LAW_D_L, LAW_K_TILT, LAW_D_TILT, LAW_D_T,
 LAW_G1, LAW_G2, LAW_G3, LAW_G4, LAW_G5, LAW_G6, LAW_KIND, LAW_WINKLER, LAW_HYSTERESIS, LAW_HYSTERESIS_RATE,
 LAW_DRIVE_MU, LAW_DRIVE_SLIP, LAW_PITCH_OFFSET, LAW_FORCE_AT_CENTRE, LAW_SURFACE_CURVATURE, LAW_SURFACE_SAG,
 LAW_DRIVE_STICK) = range(27)
LAW_SIZE = 27


def law_vector(law: RollerContactLaw) -> np.ndarray:
    """The numbers of ``law`` as the float vector of :func:`roller_wrench` (entries ``LAW_*``)."""
    return np.array([law.radius_m, law.half_element_length_m, law.kappa_per_m, law.normal_stiffness_N_per_m,
                     law.normal_damping_N_s_per_m, law.lateral_stiffness_N_per_m, law.lateral_damping_N_s_per_m,
                     law.tilt_stiffness_N_m_per_rad, law.tilt_damping_N_m_s_per_rad,
                     law.tangential_damping_N_s_per_m, *law.friction_gammas, law.kind, law.winkler_N_per_m2,
                     law.hysteresis, law.hysteresis_rate_m_per_s, law.drive_mu, law.drive_slip_m_per_s,
                     law.pitch_offset_m, float(law.force_at_centre), law.surface_curvature_per_m,
                     law.surface_sag_m, law.drive_stick_N_per_m], dtype=float)


@compiled
def friction_coefficient(speed_m_per_s: float, g1: float, g2: float, g3: float, g4: float, g5: float,
                         g6: float) -> float:
    """mu(|v|) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v (paper Sec. 2.3,
    Oestersoetebier et al. 2014). [-]"""
    v = abs(speed_m_per_s)
    return g1 * (math.tanh(g2 * v) - math.tanh(g3 * v)) + g4 * math.tanh(g5 * v) + g6 * v


@compiled
def smoothing_window(d_x: float, d_z: float, radius_m: float, half_length_m: float, kappa_per_m: float) -> float:
    """s(|d_x|, d_z) = 1/2 (tanh(-k (d_z - R)) + 1) 1/2 (tanh(-k (|d_x| - l_e/2)) + 1) (Sec. 2.3). [-]"""
    return 0.25 * (math.tanh(-kappa_per_m * (d_z - radius_m)) + 1.0) * (
        math.tanh(-kappa_per_m * (abs(d_x) - half_length_m)) + 1.0)


@compiled
def stick_friction_force(stick_m: float, normal_N: float, stiffness_N_per_m: float, mu: float) -> float:
    """Tangential force on the wheel of an elastic-plastic friction contact: -k_t d while
    |k_t d| <= mu N (stick: a spring, no creep under a held load), -mu N sign(d) beyond (slide).

    ``stick_m`` is the elastic displacement d of the wheel's material point against the
    element's since they stuck (along the belt; :func:`stick_return` moves the plastic part
    out of it between steps), ``normal_N`` the normal load N. Stored energy: f^2 / (2 k_t). [N]
    """
    cap = mu * normal_N if normal_N > 0.0 else 0.0
    force = stiffness_N_per_m * stick_m
    if force > cap:
        force = cap
    elif force < -cap:
        force = -cap
    return -force


@compiled
def stick_return(stick_m: float, normal_N: float, stiffness_N_per_m: float, mu: float) -> float:
    """Return map of :func:`stick_friction_force` between steps: the elastic displacement after
    the slide, d clipped to +-mu N / k_t (the force does not jump: within the cap it is the same
    number, beyond it the cap either way). [m]"""
    limit = mu * normal_N / stiffness_N_per_m if normal_N > 0.0 else 0.0
    return min(max(stick_m, -limit), limit)


@compiled(inline=True)
def contact_tangential(dy, dz, vx, vcx, vcy, wx, wy, wz, ax, ay, az, f_n, s, law, stick_m):
    """The tangential force, lateral guidance and tilt torques of a wheel on an element, shared
    by the authors' point law (:func:`roller_wrench`) and the cylinder law
    (:func:`~bunker_exudyn.physics.cylinder_contact.cylinder_wrench`).

    ``vcx``, ``vcy``: slip of the wheel surface at the contact on the face [m/s]; ``f_n``: the
    normal load [N]; ``s``: the share of the springs this element takes [-]; ``stick_m``: the
    elastic displacement of the stick drive [m] (:func:`stick_friction_force`; read only where
    the law has one). The tangential force is the sprocket's viscous no-slip grip D_t (on the
    face, paper Sec. 2.3), its friction drive at the pitch line (mu_d tanh(v_p / v_e) f_n, or
    the stick law, h/2 beyond the face) or the Stribeck
    friction mu(v) f_n of the other wheels; the lateral spring K_l, D_l and the tilt springs on
    the misalignment of the spin axis about the element x (tilt) and z (yaw) are shared by s.

    Returns (F_t, F_l [N], T_x, T_z [N m], depth [m]): ``depth`` is the distance of the
    tangential force below the wheel centre (d_z, or d_z + h/2 for the pitch-line drive).
    """
    depth = dz  # of the tangential force below the centre
    if law[LAW_D_T] > 0.0:  # the sprocket: viscous no-slip law
        f_t = -s * law[LAW_D_T] * vcx
    elif law[LAW_DRIVE_MU] > 0.0:  # the sprocket: friction drive at the pitch line, h/2 below the face
        depth = dz + law[LAW_PITCH_OFFSET]
        if law[LAW_DRIVE_STICK] > 0.0:
            f_t = stick_friction_force(stick_m, f_n, law[LAW_DRIVE_STICK], law[LAW_DRIVE_MU])
        else:
            slip = vx - wy * depth + wz * dy
            f_t = -law[LAW_DRIVE_MU] * math.tanh(slip / law[LAW_DRIVE_SLIP]) * f_n
    else:
        mu = friction_coefficient(vcx, law[LAW_G1], law[LAW_G2], law[LAW_G3], law[LAW_G4], law[LAW_G5], law[LAW_G6])
        f_t = -mu * f_n if vcx > 0.0 else (mu * f_n if vcx < 0.0 else 0.0)
    f_l = -s * (law[LAW_K_L] * dy + law[LAW_D_L] * vcy)
    t_x = -s * (law[LAW_K_TILT] * math.atan2(az, ay) + law[LAW_D_TILT] * wx)
    t_z = -s * (law[LAW_K_TILT] * math.atan2(-ax, ay) + law[LAW_D_TILT] * wz)
    return f_t, f_l, t_x, t_z, depth


@compiled
def roller_wrench(dx, dy, dz, vx, vy, vz, wx, wy, wz, ax, ay, az, law):
    """Contact force and torque on the WHEEL, in the element frame (paper Sec. 2.3; docs/authors_model.md §5).

    The one definition of the roller-belt law: compiled, called by the implicit solve's kernel
    (:mod:`bunker_exudyn.model.compiled_forces`) and by the Exudyn connectors of the slow reference
    path.

    Parameters
    ----------
    dx, dy, dz : float
        Wheel centre relative to the element's inner-face centre N, element frame (x along the
        belt, y lateral, z the normal towards the wheels). [m]
    vx, vy, vz : float
        Velocity of the wheel material at its centre relative to the element material at the
        same point. [m/s]
    wx, wy, wz : float
        Angular velocity of the wheel relative to the element. [rad/s]
    ax, ay, az : float
        Wheel spin axis (its local y) in element coordinates; (0, 1, 0) when aligned. [-]
    law : ndarray
        :func:`law_vector` of the wheel's :class:`RollerContactLaw`.

    Returns
    -------
    tuple
        (F_x, F_y, F_z, M_x, M_y, M_z): force on the wheel [N] and torque on the wheel about its
        centre [N m], including the moment of the force applied at the contact point
        C = centre - (d_y, d_z) offsets, i.e. on the element face under the wheel.
    """
    if dz <= 0.0:  # wheel centre on the outer side of the element: no contact by construction
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    s = smoothing_window(dx, dz, law[LAW_RADIUS], law[LAW_HALF_LENGTH], law[LAW_KAPPA])
    # slip of the wheel surface at C relative to the element: v + w_rel x (C - centre),
    # C - centre = (0, -dy, -dz)
    vcx = vx - wy * dz + wz * dy
    vcy = vy + wx * dz
    f_n = -(law[LAW_K_N] * (dz - law[LAW_RADIUS]) + law[LAW_D_N] * vz)
    f_n = s * f_n if f_n > 0.0 else 0.0
    f_t, f_l, t_x, t_z, depth = contact_tangential(dy, dz, vx, vcx, vcy, wx, wy, wz, ax, ay, az, f_n, s, law, 0.0)
    # moment of the force at C about the wheel centre: (C - centre) x F
    m_x = -dy * f_n + dz * f_l + t_x
    m_y = -depth * f_t
    m_z = dy * f_t + t_z
    return f_t, f_l, f_n, m_x, m_y, m_z


#: 8-point Gauss-Legendre nodes and weights on [0, 1] (the quadrature of the normal potential).
_GAUSS_X = np.array([0.019855071751231856, 0.10166676129318664, 0.2372337950418355, 0.4082826787521751,
                     0.5917173212478249, 0.7627662049581645, 0.8983332387068134, 0.9801449282487681])
_GAUSS_W = np.array([0.05061426814518813, 0.11119051722668724, 0.15685332293894363, 0.18134189168918100,
                     0.18134189168918100, 0.15685332293894363, 0.11119051722668724, 0.05061426814518813])


@compiled
def roller_stored_energy(dx, dy, dz, ax, ay, az, law):
    """Elastic energy of the springs of :func:`roller_wrench` at the relative position (d_x,
    d_y, d_z) [m] and spin axis (a_x, a_y, a_z) (same meaning as there), for the energy
    account. [J]

    Normal: the potential of the static normal force s_x(d_x) s_z(d_z) K_n (R - d_z) along d_z,
    integral_0^delta s_x 1/2 (1 + tanh(kappa x)) K_n x dx with delta = R - d_z (8-point
    Gauss-Legendre, exact to ~1e-12 for kappa delta < 5). Lateral and tilt springs: s (K_l d_y^2 +
    K_tilt (alpha_x^2 + alpha_z^2)) / 2 at the window s of the state. Approximation: the window's
    dependence on d_x makes the law non-conservative along the belt, and d_y restarts from the
    re-placed anchor every step; the energy account books what this leaves as the contact's
    dissipation (the work of its forces minus the change of this energy).
    """
    if dz <= 0.0:
        return 0.0
    radius, kappa = law[LAW_RADIUS], law[LAW_KAPPA]
    s = smoothing_window(dx, dz, radius, law[LAW_HALF_LENGTH], kappa)
    s_x = 0.5 * (math.tanh(-kappa * (abs(dx) - law[LAW_HALF_LENGTH])) + 1.0)
    delta = radius - dz
    normal = 0.0
    if delta > 0.0:
        for i in range(_GAUSS_X.shape[0]):
            x = delta * _GAUSS_X[i]
            normal += _GAUSS_W[i] * 0.5 * (1.0 + math.tanh(kappa * x)) * x
        normal *= s_x * law[LAW_K_N] * delta
    tilt_x, tilt_z = math.atan2(az, ay), math.atan2(-ax, ay)
    return normal + 0.5 * s * (law[LAW_K_L] * dy * dy + law[LAW_K_TILT] * (tilt_x * tilt_x + tilt_z * tilt_z))


def roller_contact_wrench(d: tuple[float, float, float], v: tuple[float, float, float],
                          w_rel: tuple[float, float, float], wheel_axis: tuple[float, float, float],
                          law: RollerContactLaw) -> tuple[float, ...]:
    """:func:`roller_wrench` with vector arguments and a :class:`RollerContactLaw` (see there):
    force [N] and torque [N m] on the wheel, element frame."""
    return roller_wrench(float(d[0]), float(d[1]), float(d[2]), float(v[0]), float(v[1]), float(v[2]),
                         float(w_rel[0]), float(w_rel[1]), float(w_rel[2]), float(wheel_axis[0]),
                         float(wheel_axis[1]), float(wheel_axis[2]), law_vector(law))


#: Rotation of both pair markers relative to their bodies: marker axes (x', y', z') =
#: (x, z, -y) of the body, i.e. the authors' element frame (x along, y normal, z lateral). The
#: wheel then spins about the markers' z' axis, the LAST of the Tait-Bryan x-y-z angles Exudyn
#: uses for the relative rotation, so continuous spinning never meets the gimbal-lock
#: singularity at a middle angle of +-90 deg (measured: with the spin as the middle angle,
#: Newton needed 8.4 iterations per step while the belt circulated, against 3 at rest).
PAIR_MARKER_ROTATION = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))


def to_pair_frame(v) -> tuple[float, float, float]:
    """Element-frame (x, y, z) components -> pair-marker (x', y', z') = (x, z, -y)."""
    return (v[0], v[2], -v[1])


def from_pair_frame(v) -> tuple[float, float, float]:
    """Pair-marker (x', y', z') components -> element frame (x, y, z) = (x', -z', y')."""
    return (v[0], -v[2], v[1])
