"""A wheel's cylinder against one belt element's inner face: the contact law of the
``physical`` profile (``roller_contact.contact_model = "cylinder"``).

The authors' law (:func:`~bunker_exudyn.physics.roller_contact.roller_wrench`, paper Sec. 2.3)
loads the one element under the wheel centre and blends it over +-1 mm with a tanh window, so
a road wheel's load jumps from element to element at V / l_e. Here the wheel touches every
element its cylinder overlaps, each over the part of its flat face the cylinder enters:

* **Normal load**: the inner rubber as a Winkler layer of modulus k_w = E_r w / (h / 2) (the
  rubber's compliance of the authors' terrain law, docs/authors_model.md §6.2, over the contact width w),
  loaded by the overlap g(x) = sqrt(R^2 - (x - d_x)^2) - d_z of the circle with the face. The
  elastic line load k_w g(x) derives from the potential U = int 1/2 k_w g^2 dx, so the wheel
  receives F = -dU/dd (radial pressure: no torque on the wheel) and the element the opposite
  force at the wheel centre. The integral runs over the element's face only: for two aligned
  elements the two parts add to the load of the whole overlap wherever the hinge lies, so the
  load flows smoothly from element to element.
* **Indentation hysteresis**: the rubber's loss factor eta as a loading/unloading asymmetry of
  the line load, q = k_w g (1 + beta tanh(g' / c)), beta = pi eta / 4 (the rate-independent
  law of :func:`bunker_exudyn.physics.belt.hysteresis_stiffness`: every point of the layer that
  a wheel passes runs the cycle 0 -> g_max -> 0 and loses beta k_w g_max^2 per unit length).
  Rolling therefore costs F_r = (pi/4) eta k_w g_max^2 per wheel (tested).
* **Tangential**: friction mu(v) times the element's normal load at the load's centroid
  (the authors' Stribeck law), or for the sprocket with ``sprocket_drive = "pitch_friction"``
  a drive by friction mu_d tanh(v_p / v_e) N at the belt's pitch line (the element's
  centre line), where the belt's hinge line runs and a tooth would push; with
  ``"pitch_stick"`` the same friction as an elastic-plastic stick (the rubber's shear
  stiffness k_t until mu_d N, then sliding; its state, the stuck points, is kept per element
  by :mod:`bunker_exudyn.model.compiled_forces`).
* **Lateral guidance and tilt**: the authors' springs (Sec. 2.3), shared between the elements
  in proportion to the part of the contact length each holds.
* **Which surface** (``belt.wrap_geometry``): the element's flat face (``polygon``), or, on a
  wheel the belt wraps, the continuous belt's inner surface the element stands for
  (``continuous``; :func:`~bunker_exudyn.physics.belt.wrapped_surface`, a constant of the
  wheel's law, so the law stays a potential of the centre's position): on a wrapped wheel the
  flat face is a chord that cuts into the wheel by l^2 / (8 r_p), the continuous surface is the
  wheel's circle.

Element frame: x along the belt, y lateral, z the normal towards the wheel; all inputs and
outputs as in :func:`~bunker_exudyn.physics.roller_contact.roller_wrench`.
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.belt import surface_height, surface_slope
from bunker_exudyn.physics.roller_contact import (
    LAW_HALF_LENGTH, LAW_HYSTERESIS, LAW_HYSTERESIS_RATE, LAW_K_L, LAW_K_TILT, LAW_KAPPA, LAW_KIND, LAW_RADIUS,
    LAW_SURFACE_CURVATURE, LAW_SURFACE_SAG, LAW_WINKLER, contact_tangential, roller_stored_energy, roller_wrench)

#: Gauss-Legendre nodes and weights on [-1, 1] (6 points per half of the overlap: it is nearly a
#: parabola in x, integrated to ~1e-10 relative; exact for polynomials of degree 11).
_GAUSS_X = np.array([-0.9324695142031521, -0.6612093864662645, -0.2386191860831969, 0.2386191860831969,
                     0.6612093864662645, 0.9324695142031521])
_GAUSS_W = np.array([0.1713244923791704, 0.3607615730481386, 0.4679139345726910, 0.4679139345726910,
                     0.3607615730481386, 0.1713244923791704])


#: Largest surface curvature the law takes, as a fraction of the wheel's 1/R: a surface bent as
#: tightly as the wheel would touch it everywhere at once and the overlap's ends would stop being
#: roots of g. The inner surface of a belt wrapped on the wheel has kappa_i = 1/R
#: (:func:`~bunker_exudyn.physics.belt.wrapped_surface`); the clamp leaves 0.1 % of the flat
#: face's l^2 / (8 R) at the face's ends (1.2 um on the sprocket at 80 elements, 0.5 % of the
#: 0.15 mm the wrap indents it, measured in the tests). [-]
MAX_CURVATURE_FRACTION = 0.999


@compiled
def law_surface(law) -> tuple[float, float]:
    """The belt surface a wheel's law loads: its curvature, clamped to MAX_CURVATURE_FRACTION /
    R, [1/m] and its sag [m] (both 0: the element's flat face)."""
    return min(law[LAW_SURFACE_CURVATURE], MAX_CURVATURE_FRACTION / law[LAW_RADIUS]), law[LAW_SURFACE_SAG]


@compiled
def face_overlap(u, dx, dz, radius_m, curvature_per_m, sag_m):
    """Overlap g of the circle (radius R, centre (d_x, d_z)) with the belt's inner surface at
    u = x - d_x from the centre, the surface bent by kappa and sunk by s in the middle
    (:func:`~bunker_exudyn.physics.belt.surface_height`: z_f(x), a circular arc), g = sqrt(R^2 -
    u^2) - d_z + z_f(x); and its slope dg/du. [m], [-]"""
    root = math.sqrt(max(radius_m * radius_m - u * u, 1e-30))
    x = u + dx
    return root - dz + surface_height(x, curvature_per_m, sag_m), -u / root + surface_slope(x, curvature_per_m)


@compiled
def overlap_interval(dx, dz, radius_m, half_length_m, curvature_per_m, sag_m):
    """Where the circle of radius R centred at (d_x, d_z) overlaps the face |x| <= l/2, the face
    bent by kappa (clamped, :func:`law_surface`) and sunk by s (:func:`face_overlap`; kappa = s
    = 0: flat).

    Returns (x_1, x_2, a): the overlap's ends on the face (x_2 <= x_1: no contact) [m] and the
    half length a of the whole overlap (its chord for a flat face; 0 without contact) [m].
    The ends are the roots of g: exact for a flat face, else from the parabolic approximation
    of the circle refined by two Newton steps on g (only the ends that fall on the face matter:
    the rest is clipped to it).
    """
    kappa = curvature_per_m
    if kappa == 0.0 and sag_m == 0.0:
        if dz <= 0.0 or dz >= radius_m:
            return 0.0, 0.0, 0.0
        a = math.sqrt(radius_m * radius_m - dz * dz)
        return max(-half_length_m, dx - a), min(half_length_m, dx + a), a
    # g(u) ~ A u^2 + B u + C with A < 0 (kappa < 1/R)
    qa = 0.5 * (kappa - 1.0 / radius_m)
    qb = kappa * dx
    qc = radius_m - dz + 0.5 * kappa * dx * dx - sag_m
    disc = qb * qb - 4.0 * qa * qc
    if disc <= 0.0:
        return 0.0, 0.0, 0.0
    lo = (-qb + math.sqrt(disc)) / (2.0 * qa)
    hi = (-qb - math.sqrt(disc)) / (2.0 * qa)
    limit = 0.999999 * radius_m
    first, last = _refined_root(lo, dx, dz, radius_m, kappa, sag_m, limit), _refined_root(
        hi, dx, dz, radius_m, kappa, sag_m, limit)
    if last <= first:
        return 0.0, 0.0, 0.0
    return max(-half_length_m, dx + first), min(half_length_m, dx + last), 0.5 * (last - first)


@compiled
def _refined_root(u, dx, dz, radius_m, curvature_per_m, sag_m, limit):
    """Two Newton steps on g (:func:`face_overlap`) from ``u``, kept within +-``limit``. [m]"""
    for _ in range(2):
        u = min(max(u, -limit), limit)
        g, slope = face_overlap(u, dx, dz, radius_m, curvature_per_m, sag_m)
        if slope != 0.0:
            u -= g / slope
    return min(max(u, -limit), limit)


@compiled
def cylinder_line_load(dx, dz, vx, vz, law):
    """The normal line load of the cylinder on one element's face, integrated.

    Parameters
    ----------
    dx, dz : float
        Wheel centre relative to the face centre N, along the belt and along the normal. [m]
    vx, vz : float
        Rates of d_x and d_z (the wheel centre against the element). [m/s]
    law : ndarray
        :func:`~bunker_exudyn.physics.roller_contact.law_vector` of the wheel.

    Returns
    -------
    tuple
        (F_x, F_z, x_c, U, L): the force on the wheel along the belt and the normal [N], the
        centroid of the line load on the face [m], the elastic energy int 1/2 k_w g^2 dx [J] and
        the length of the face in contact [m]. All zero without contact.
    """
    radius, k_w = law[LAW_RADIUS], law[LAW_WINKLER]
    kappa, sag_m = law_surface(law)
    x1, x2, a = overlap_interval(dx, dz, radius, law[LAW_HALF_LENGTH], kappa, sag_m)
    if x2 <= x1:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    beta, rate_scale = law[LAW_HYSTERESIS], law[LAW_HYSTERESIS_RATE]
    f_x = f_z = moment = energy = 0.0
    # two Gauss rules, split at the overlap's deepest point x = d_x: in rolling the indentation
    # rate, and with it the hysteresis factor, changes sign there (one rule across that step
    # overestimated the rolling resistance by 4 %)
    for part in range(2):
        lo, hi = (x1, min(x2, dx)) if part == 0 else (max(x1, dx), x2)
        if hi <= lo:
            continue
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        for i in range(_GAUSS_X.shape[0]):
            x = mid + half * _GAUSS_X[i]
            u = x - dx
            root = math.sqrt(max(radius * radius - u * u, 1e-30))
            g = root - dz + surface_height(x, kappa, sag_m)
            if g <= 0.0:
                continue
            slope = u / root  # dg/dd_x (the face's bend depends on x only)
            q = k_w * g
            if beta > 0.0:  # loading (g' > 0) carries more than unloading
                q *= 1.0 + beta * math.tanh((slope * vx - vz) / rate_scale)
            w = _GAUSS_W[i] * half
            f_z += w * q
            f_x -= w * q * slope
            moment += w * q * x
            energy += w * 0.5 * k_w * g * g
    centroid = moment / f_z if f_z > 0.0 else 0.5 * (x1 + x2)
    return f_x, f_z, centroid, energy, x2 - x1 if a > 0.0 else 0.0


@compiled
def contact_share(dx, dz, law) -> float:
    """The share of the wheel's lateral guidance and tilt springs this element takes: the part
    of the overlap's chord 2a on its face, times the authors' normal window in d_z (paper Sec.
    2.3), so that the shares of the elements under a wheel add to the window. [-]"""
    radius = law[LAW_RADIUS]
    x1, x2, a = overlap_interval(dx, dz, radius, law[LAW_HALF_LENGTH], *law_surface(law))
    if x2 <= x1 or a <= 0.0:
        return 0.0
    return 0.5 * (math.tanh(-law[LAW_KAPPA] * (dz - radius)) + 1.0) * (x2 - x1) / (2.0 * a)


@compiled
def cylinder_wrench(dx, dy, dz, vx, vy, vz, wx, wy, wz, ax, ay, az, law, stick_m):
    """Contact force and torque on the WHEEL, element frame (see the module docstring).

    Arguments as :func:`~bunker_exudyn.physics.roller_contact.roller_wrench`, and ``stick_m``, the
    elastic displacement of the sprocket's stick drive (``sprocket_drive = "pitch_stick"``;
    :func:`~bunker_exudyn.physics.roller_contact.stick_friction_force`) [m]. The element
    receives the opposite force at the wheel centre and the opposite torque.

    Returns
    -------
    tuple
        (F_x, F_y, F_z, M_x, M_y, M_z): force on the wheel [N] and torque on the wheel about its
        centre [N m] (of the tangential and lateral forces at the contact and the tilt springs;
        the normal load acts through the centre).
    """
    f_x, f_n, x_c, _energy, _length = cylinder_line_load(dx, dz, vx, vz, law)
    if f_n <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    share = contact_share(dx, dz, law)
    # the contact point C on the belt's inner surface: (x_c, -d_y, -d_c) from the centre in the
    # element's y, z, d_c = d_z + s (the continuous surface of a wrapped wheel lies s below the
    # face's middle; 0 on the flat face), so that the friction drive acts at the continuous
    # belt's pitch line, r_p from the centre, where the belt moves at omega r_p
    dc = dz + law[LAW_SURFACE_SAG]
    vcx = vx - wy * dc + wz * dy
    vcy = vy + wx * dc
    f_t, f_l, t_x, t_z, depth = contact_tangential(dy, dc, vx, vcx, vcy, wx, wy, wz, ax, ay, az, f_n, share, law,
                                                   stick_m)
    ox = x_c - dx  # C - centre along the belt
    # (C - centre) x (f_t, f_l, 0) with C - centre = (ox, -d_y, -depth), plus the tilt torques
    m_x = depth * f_l + t_x
    m_y = -depth * f_t
    m_z = ox * f_l + dy * f_t + t_z
    return f_t + f_x, f_l, f_n, m_x, m_y, m_z


@compiled
def cylinder_stored_energy(dx, dy, dz, ax, ay, az, law):
    """Elastic energy of :func:`cylinder_wrench`: the Winkler layer's int 1/2 k_w g^2 dx plus the
    shared lateral and tilt springs, 1/2 s (K_l d_y^2 + K_tilt (alpha_x^2 + alpha_z^2)). [J]"""
    _fx, _fz, _xc, energy, _length = cylinder_line_load(dx, dz, 0.0, 0.0, law)
    share = contact_share(dx, dz, law)
    tilt_x, tilt_z = math.atan2(az, ay), math.atan2(-ax, ay)
    return energy + 0.5 * share * (law[LAW_K_L] * dy * dy + law[LAW_K_TILT] * (tilt_x * tilt_x + tilt_z * tilt_z))


@compiled
def wheel_belt_wrench(dx, dy, dz, vx, vy, vz, wx, wy, wz, ax, ay, az, law, stick_m):
    """The wheel-belt law the wheel's law vector names (``LAW_KIND``): the authors' point law
    (:func:`~bunker_exudyn.physics.roller_contact.roller_wrench`) or :func:`cylinder_wrench`
    (``stick_m``: its stick drive's elastic displacement [m], 0 for every other law);
    force [N] and torque [N m] on the wheel, element frame."""
    if law[LAW_KIND] == 1.0:
        return cylinder_wrench(dx, dy, dz, vx, vy, vz, wx, wy, wz, ax, ay, az, law, stick_m)
    return roller_wrench(dx, dy, dz, vx, vy, vz, wx, wy, wz, ax, ay, az, law)


@compiled
def wheel_belt_stored_energy(dx, dy, dz, ax, ay, az, law):
    """Elastic energy of :func:`wheel_belt_wrench`'s law at the relative position. [J]"""
    if law[LAW_KIND] == 1.0:
        return cylinder_stored_energy(dx, dy, dz, ax, ay, az, law)
    return roller_stored_energy(dx, dy, dz, ax, ay, az, law)
