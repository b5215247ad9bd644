"""Belt element - terrain contact (paper Sec. 2.4; docs/authors_model.md §6): the law of one element.

:func:`element_terrain_wrench` evaluates, for every transversal part of the element, the flat
point and (if the element carries a grouser section) the grouser tip (the compiled force object
calls it; the connector path's user function is in :mod:`bunker_exudyn.model.connectors`):

* total sinkage s = surface height - point height (measured vertically, as in the authors' code),
  split between soil (Bekker) and rubber in series (:func:`laws.series_pressure`);
* shear: Janosi-Hanamoto tau = min(mu_s p, c + p tan phi) (1 - exp(-j/K)), direction from the
  slip velocity (regularised below 1 cm/s);
* bulldozing on the lateral edges and grouser traction on the grouser faces, active only where
  the soil sinkage exceeds 1 mm (the "1 mm rule" that switches them off on rigid ground).

Shear displacement. The paper integrates dj/dt = slip velocity while in contact and resets j
quickly when contact is lost. On ground that does not move, that integral is the displacement of
the point since contact began, projected on the element axes. We therefore store, per point, the
world position at contact start (the *anchor*, updated once per step by the contact manager) and
compute j = (p - anchor) projected on the element x and y axes. j is then a function of the
current positions, so the stiff shear spring (K = 0.2 mm on rigid ground) enters the implicit
solve; j resets to zero at once when contact is lost (the paper's kappa_j = 1000 1/s gives
~1 ms). Approximation: a point that touches down inside a step gets its anchor at the next step
start; during that one step it carries no shear (error <= one step of slip displacement).

Soil with memory (docs/soil_memory.md): where the soil has unloading parameters and the run
keeps the ground's memory (the surface carries it, :func:`~bunker_exudyn.params.surface.memory_max_sinkage`),
the point's z_u (its own while in contact, else the grid's) selects Wong's unloading-reloading
line or the virgin curve (:func:`laws.series_pressure_with_memory`), the point is in contact only
below the rut z_p, and bulldozing and grouser traction act on the sinkage below the rut,
dz - z_p. Without memory every expression is the elastic law's, bit for bit.

Moment arms of bulldozing and grouser-traction forces: applied at the contact point shifted
half the face sinkage towards the surface (paper Sec. 2.4 uses the same half-height rule).
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.params.surface import (
    NO_PLANES, PLANES, analytic_surface, plane_rows, point_max_sinkage, surface_point)
from bunker_exudyn.params.vehicle import GroundContact
from bunker_exudyn.physics import laws
from bunker_exudyn.physics.contact_points import (  # noqa: F401  (re-exported)
    ContactPoint, PointOutput, PointState, TrackPoints, element_contact_points, point_tables)

if TYPE_CHECKING:
    from bunker_exudyn.physics.soil_memory import SoilMemory


@dataclass(frozen=True)
class SoilConstants:
    """Per-soil numbers the contact needs at every point, computed once per (soil, width)."""

    k_soil: float  # k_c / b + k_phi [N/m^(n+2)]
    n: float
    k_vt: float  # soil damping [Pa s/m]
    mu_s: float
    cohesion_Pa: float
    tan_phi: float
    K_m: float
    gamma_s: float  # [N/m^3]
    n_phi: float  # passive earth factor [-]
    k0_unloading: float  # k_0 of the unloading slope k_u = k_0 + A_u z_u [Pa/m] (0: no memory)
    a_u_unloading: float  # A_u [Pa/m^2]


@functools.lru_cache(maxsize=256)
def soil_constants(soil, bekker_width_m: float) -> SoilConstants:
    """:class:`SoilConstants` of ``soil`` for the Bekker width ``bekker_width_m`` [m]."""
    tan_phi = math.tan(math.radians(soil.friction_angle_deg))
    k_soil = laws.bekker_modulus(bekker_width_m, soil.k_c_N_per_m_n1, soil.k_phi_N_per_m_n2)
    return SoilConstants(k_soil, soil.n,
                         soil.damping_k_vt_Pa_s_per_m, soil.friction_coefficient_mu_s, soil.cohesion_Pa,
                         tan_phi, soil.shear_modulus_K_m, soil.specific_weight_N_per_m3,
                         laws.passive_earth_factor(tan_phi), soil.unloading_k0_Pa_per_m, soil.unloading_A_u_Pa_per_m2)


def soil_table(soils, bekker_width_m: float) -> np.ndarray:
    """Rows of :class:`SoilConstants` (one per soil, in the order of ``soils``) as the float
    table the compiled law reads: columns ``SOIL_*`` below."""
    return np.array([dataclasses.astuple(soil_constants(soil, bekker_width_m)) for soil in soils],
                    dtype=float).reshape(-1, len(dataclasses.fields(SoilConstants)))


#: Columns of :func:`soil_table` (the fields of :class:`SoilConstants`).
(SOIL_K, SOIL_N, SOIL_K_VT, SOIL_MU_S, SOIL_COHESION, SOIL_TAN_PHI, SOIL_K_SHEAR, SOIL_GAMMA,
 SOIL_N_PHI, SOIL_K0_UNLOADING, SOIL_A_U_UNLOADING) = range(11)
#: Real columns of :func:`point_tables`.
(PT_X, PT_Y, PT_Z, PT_AREA, PT_K_RUBBER, PT_HEIGHT_CAP, PT_EDGE_LENGTH, PT_STRIP_WIDTH, PT_FOOTPRINT_X,
 PT_FOOTPRINT_LENGTH) = range(10)
#: Integer columns of :func:`point_tables`.
PT_IS_GROUSER, PT_PART, PT_EDGE, PT_FACE_FRONT, PT_FACE_BACK = range(5)
#: Columns of the per-point output of :func:`element_terrain_wrench`: total sinkage, soil
#: sinkage, rubber deflection [m], pressure, shear stress [Pa]; the power [W] of the point's
#: normal force, shear force, bulldozing force and grouser traction on the element (force times
#: the velocity of its point of application; their sum over the points is the power of the
#: element's wrench, F . v + M . omega) and the elastic energy stored under the point [J]
#: (:func:`laws.series_stored_energy_per_area` times the area), for the energy account; then,
#: for a point on a soil without memory, the power its normal damping takes [W] (the part of the
#: pressure beyond the static series law's, p(s, s') - p(s, 0), times the area and the
#: penetration rate: >= 0, also where the pressure is cut at zero), and 1.0 for a point on a
#: soil with memory (whose loss is plastic too, only the books' difference tells it). Along the
#: surface normal (the potential law) the damping power is the dissipation of the normal force
#: beyond its potential; along the element's normal (the authors' law) it is not the whole loss.
(OUT_TOTAL_SINKAGE, OUT_SOIL_SINKAGE, OUT_RUBBER_DEFLECTION, OUT_PRESSURE, OUT_SHEAR, OUT_POWER_NORMAL,
 OUT_POWER_SHEAR, OUT_POWER_BULLDOZING, OUT_POWER_GROUSER, OUT_STORED_ENERGY, OUT_POWER_NORMAL_DAMPING,
 OUT_REMEMBERS) = range(12)
OUTPUT_COLUMNS = 12
#: Entries of the ground-law vector (:func:`ground_law`): the rubber damping k_vr [Pa s/m], the
#: slip-speed regularisation [m/s], the law's variants as flags (1.0: the physical variant of
#: ``GroundContact.normal_direction``, ``grouser_traction``, ``shear_direction``), the ramp of the
#: face onset (0: the 1 mm step) [m], the side planes' earth pressure ratio K_s [-], the side length
#: per unit grouser length (grouser pitch / grouser length) [-], the soil damping k_vt the law
#: uses (negative: each soil's own) [Pa s/m] and the shear's unloading stiffness ratio R [-].
(GL_RUBBER_DAMPING, GL_SLIP_REGULARISATION, GL_NORMAL_ALONG_SURFACE, GL_TIP_PLANE, GL_SHEAR_FROM_DISPLACEMENT,
 GL_FACE_RAMP_M, GL_SIDE_EARTH_RATIO, GL_SIDE_LENGTH_RATIO, GL_SOIL_DAMPING, GL_SHEAR_UNLOADING_RATIO) = range(10)
GROUND_LAW_SIZE = 10


def ground_law(gc: GroundContact, grouser_pitch_m: float = 0.0, grouser_length_m: float = 1.0) -> np.ndarray:
    """The ground-law vector (entries ``GL_*``) of the contact numbers ``gc`` for a belt whose
    grousers are ``grouser_length_m`` long at a pitch of ``grouser_pitch_m`` [m] (0: no side planes,
    e.g. a rig's plate)."""
    law = np.zeros(GROUND_LAW_SIZE)
    law[GL_RUBBER_DAMPING] = gc.rubber_damping_Pa_s_per_m
    law[GL_SLIP_REGULARISATION] = gc.slip_velocity_regularisation_m_per_s
    law[GL_NORMAL_ALONG_SURFACE] = float(gc.normal_direction == "surface")
    law[GL_TIP_PLANE] = float(gc.grouser_traction == "tip_plane")
    law[GL_SHEAR_FROM_DISPLACEMENT] = float(gc.shear_direction == "displacement")
    law[GL_FACE_RAMP_M] = laws.RIGID_SINKAGE_THRESHOLD_M if gc.face_onset == "ramp" else 0.0
    law[GL_SIDE_EARTH_RATIO] = gc.side_earth_pressure_ratio
    law[GL_SIDE_LENGTH_RATIO] = grouser_pitch_m / grouser_length_m
    law[GL_SOIL_DAMPING] = gc.soil_damping_Pa_s_per_m
    law[GL_SHEAR_UNLOADING_RATIO] = gc.shear_unloading_ratio
    return law


def belt_ground_law(gc: GroundContact, belt) -> np.ndarray:
    """:func:`ground_law` of the belt ``belt`` (its grouser pitch and length)."""
    return ground_law(gc, belt.grouser_pitch_m, belt.grouser_length_m)


@compiled
def soil_remembers(soil_row) -> bool:
    """True for a :func:`soil_table` row with unloading parameters (a soil with memory)."""
    return soil_row[SOIL_K0_UNLOADING] > 0.0 or soil_row[SOIL_A_U_UNLOADING] > 0.0


@compiled
def element_terrain_wrench(centre, rot, vel, omega, reals, ints, anchors, in_contact, point_memory, plastic_slip,
                           surface, planes, soils, law, out):
    """Terrain force and torque on one element (paper Sec. 2.4; docs/authors_model.md §6): the one
    definition of the element-terrain law, compiled, called by the implicit solve's kernels, the
    Exudyn connectors of the slow reference path, the recorder and the rigs.

    For every contact point of the element (the flat point and, with a grouser section, the
    grouser tip of each transversal part, in the order of :func:`element_contact_points`):

    * total sinkage s = surface height - point height (vertical, as in the authors' code), split
      between soil (Bekker) and rubber in series with the damping of :func:`laws.series_pressure`,
      the force along the element's normal; or (``GL_NORMAL_ALONG_SURFACE``) the penetration
      s / sqrt(1 + |grad z|^2) and the force both along the surface's normal, the rubber
      compressed along it too: the elastic force is then minus the gradient of the point's stored
      energy on every planar surface (on a curved one the penetration is the closest-point
      distance to first order: the term s grad(1 / sqrt(1 + |grad z|^2)) is left out);
    * shear tau = min(mu_s p, c + p tan phi) (1 - exp(-|j|/K)) against the slip direction, with
      j the displacement of the point since contact began, on the element's x and y axes; or
      (``GL_SHEAR_FROM_DISPLACEMENT``) an elastic-plastic soil: j is the elastic displacement from
      the point's plastic origin (its anchor), tau = tau_max g(|j|, kappa) against j with Janosi
      hardening in the plastic slip kappa and stiff unloading
      (:func:`laws.hardening_shear_mobilisation`; the contact manager's return map between steps,
      :func:`~bunker_exudyn.physics.shear_anchors.plastic_shear_return`);
    * bulldozing on the lateral edges and grouser traction on the grouser faces where the soil
      sinkage along the face exceeds 1 mm (or with a smooth onset over that millimetre,
      ``GL_FACE_RAMP_M``), applied half the face sinkage towards the surface. With
      ``GL_TIP_PLANE`` the grouser faces carry no force: the soil held between the grousers is
      sheared on the tip plane (the tips' own shear) and on the two side planes at the belt's edges
      (:func:`laws.side_shear_force`).

    Parameters
    ----------
    centre, vel, omega : ndarray (3,)
        Element centre [m], its velocity [m/s] and angular velocity [rad/s], world.
    rot : ndarray (3, 3)
        Element rotation (element -> world). [-]
    reals, ints : ndarray
        The element's rows of :func:`point_tables`.
    anchors : ndarray (n, 3)
        World position of each point when its contact began (valid where ``in_contact``). [m]
    in_contact : ndarray (n,) of bool
    point_memory : ndarray (n,)
        z_u of each point in contact on a soil with memory (:class:`PointState`
        ``max_sinkage_m``), -1: read the surface's memory grid. [m]
    plastic_slip : ndarray (n,)
        kappa of each point (:class:`PointState` ``plastic_slip_m``), read with
        ``GL_SHEAR_FROM_DISPLACEMENT`` only. [m]
    surface : tuple
        The terrain's :data:`~.surface.Surface`; ``planes`` the element's rows of the per-point
        tangent planes (read by the PLANES kind only).
    soils : ndarray
        :func:`soil_table` of the soil rows the surface returns.
    law : ndarray (GROUND_LAW_SIZE,)
        :func:`ground_law`: k_vr, the slip regularisation and the law's variants.
    out : ndarray (n, OUTPUT_COLUMNS) or (0, OUTPUT_COLUMNS)
        Filled with the per-point quantities (columns ``OUT_*``) when it has n rows.

    Returns
    -------
    tuple
        (F_x, F_y, F_z, M_x, M_y, M_z) on the element, world frame, moment about its centre.
        [N], [N m]
    """
    ex0, ex1, ex2 = rot[0, 0], rot[1, 0], rot[2, 0]
    ey0, ey1, ey2 = rot[0, 1], rot[1, 1], rot[2, 1]
    ez0, ez1, ez2 = rot[0, 2], rot[1, 2], rot[2, 2]
    cos_t = ez2 if ez2 > laws.COS_THETA_MIN else laws.COS_THETA_MIN
    record = out.shape[0] > 0
    rubber_damping, slip_regularisation = law[GL_RUBBER_DAMPING], law[GL_SLIP_REGULARISATION]
    along_surface, tip_plane = law[GL_NORMAL_ALONG_SURFACE] == 1.0, law[GL_TIP_PLANE] == 1.0
    from_displacement, face_ramp = law[GL_SHEAR_FROM_DISPLACEMENT] == 1.0, law[GL_FACE_RAMP_M]
    fx = fy = fz = mx = my = mz = 0.0
    # pressure of the latest flat point and its part: a part's flat point precedes its grouser
    # tip (element_contact_points), whose traction takes it as surcharge
    flat_part, flat_pressure, flat_area = -1, 0.0, 0.0
    for k in range(reals.shape[0]):
        is_grouser, part = ints[k, PT_IS_GROUSER], ints[k, PT_PART]
        if is_grouser == 0:
            flat_part, flat_pressure, flat_area = part, 0.0, reals[k, PT_AREA]
        lx, ly, lz = reals[k, PT_X], reals[k, PT_Y], reals[k, PT_Z]
        r0 = ex0 * lx + ey0 * ly + ez0 * lz
        r1 = ex1 * lx + ey1 * ly + ez1 * lz
        r2 = ex2 * lx + ey2 * ly + ez2 * lz
        px, py, pz = centre[0] + r0, centre[1] + r1, centre[2] + r2
        z_surface, gx, gy, soil = surface_point(surface, planes, k, px, py)
        s = z_surface - pz
        soil_row = soils[soil]
        # the soil's memory: deepest sinkage z_u here (-1: none) and the rut depth z_p it left
        remembers, z_u, z_p = False, -1.0, 0.0
        if soil_remembers(soil_row):
            z_u = point_max_sinkage(surface, point_memory[k], in_contact[k], px, py)
            remembers = z_u >= 0.0
            if remembers:
                z_p = laws.permanent_sinkage(z_u, soil_row[SOIL_K], soil_row[SOIL_N], soil_row[SOIL_K0_UNLOADING],
                                             soil_row[SOIL_A_U_UNLOADING])
        if s <= z_p:  # out of contact (a NaN height propagates: the solve then stops as diverged)
            if record:
                for c in range(OUTPUT_COLUMNS):
                    out[k, c] = 0.0
            continue
        vpx = vel[0] + (omega[1] * r2 - omega[2] * r1)
        vpy = vel[1] + (omega[2] * r0 - omega[0] * r2)
        vpz = vel[2] + (omega[0] * r1 - omega[1] * r0)
        s_rate = gx * vpx + gy * vpy - vpz
        # the direction of the penetration's force: the element's normal, or the surface's
        nx, ny, nz, cos_law = ez0, ez1, ez2, cos_t
        if along_surface:
            inv_norm = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
            nx, ny, nz, cos_law = -gx * inv_norm, -gy * inv_norm, inv_norm, 1.0
            s, s_rate = s * inv_norm, s_rate * inv_norm
        k_vt = soil_row[SOIL_K_VT] if law[GL_SOIL_DAMPING] < 0.0 else law[GL_SOIL_DAMPING]
        if remembers:
            p, dz, dl = laws.series_pressure_with_memory(
                s, s_rate, z_u, soil_row[SOIL_K], soil_row[SOIL_N], k_vt, reals[k, PT_K_RUBBER], rubber_damping,
                cos_law, soil_row[SOIL_K0_UNLOADING], soil_row[SOIL_A_U_UNLOADING])
        else:
            p, dz, dl, p_static = laws.series_pressure_parts(s, s_rate, soil_row[SOIL_K], soil_row[SOIL_N], k_vt,
                                                             reals[k, PT_K_RUBBER], rubber_damping, cos_law)
        if is_grouser == 0:
            flat_pressure = p
        # slip velocity in the element's x and y (lateral) directions
        vx = vpx * ex0 + vpy * ex1 + vpz * ex2
        vy = vpx * ey0 + vpy * ey1 + vpz * ey2
        if in_contact[k]:
            jw0, jw1, jw2 = px - anchors[k, 0], py - anchors[k, 1], pz - anchors[k, 2]
            jx = jw0 * ex0 + jw1 * ex1 + jw2 * ex2
            jy = jw0 * ey0 + jw1 * ey1 + jw2 * ey2
            j = math.hypot(jx, jy)
        else:
            jx = jy = j = 0.0
        # bulldozing and grouser faces work below the current (deformed) surface: depth dz - z_p
        h_face = laws.face_sinkage(dz - z_p, cos_t)
        if face_ramp > 0.0:  # the face forces' onset: the 1 mm rule's step or its smooth ramp
            onset = laws.face_onset_weight(h_face, face_ramp)
        else:
            onset = 1.0 if laws.is_soil_deformed(dz - z_p, cos_t) else 0.0
        tau_max = laws.shear_strength_cap(p, soil_row[SOIL_MU_S], soil_row[SOIL_COHESION], soil_row[SOIL_TAN_PHI])
        if tip_plane and onset > 0.0 and p > 0.0:  # sunk: the soil shears in itself (Mohr-Coulomb), not the rubber
            tau_max += onset * (soil_row[SOIL_COHESION] + p * soil_row[SOIL_TAN_PHI] - tau_max)
        if from_displacement:  # elastic-plastic: Janosi hardening in kappa, stiff unloading (j = 0 out of contact)
            mobilised = laws.hardening_shear_mobilisation(j, plastic_slip[k], soil_row[SOIL_K_SHEAR],
                                                          law[GL_SHEAR_UNLOADING_RATIO])
            tau = tau_max * mobilised
            cd, sd = laws.displacement_direction(jx, jy)
        else:
            tau = laws.janosi_shear_stress(j, tau_max, soil_row[SOIL_K_SHEAR])
            # tau / tau_max, read by the side planes only (not evaluated for the authors' law)
            mobilised = -math.expm1(-j / soil_row[SOIL_K_SHEAR]) if tip_plane else 0.0
            cd, sd = laws.slip_direction(vx, vy, slip_regularisation)
        area = reals[k, PT_AREA]
        f_n, f_x, f_y = p * area, -tau * cd * area, -tau * sd * area
        # element frame -> world: normal along n (the element's +ez or the surface's), shear along ex / ey
        fpx = f_n * nx + f_x * ex0 + f_y * ey0
        fpy = f_n * ny + f_x * ex1 + f_y * ey1
        fpz = f_n * nz + f_x * ex2 + f_y * ey2
        # bulldozing (edges) and grouser traction (faces), from the onset above
        extra_x = extra_y = 0.0  # grouser traction along ex, bulldozing along ey [N]
        if onset > 0.0:
            n_phi, gamma_s, cohesion = soil_row[SOIL_N_PHI], soil_row[SOIL_GAMMA], soil_row[SOIL_COHESION]
            cap = reals[k, PT_HEIGHT_CAP]
            edge = ints[k, PT_EDGE]
            if edge != 0:
                fb = laws.bulldozing_force_per_length(h_face, cap, gamma_s, cohesion, n_phi) * reals[k, PT_EDGE_LENGTH]
                ramp = (laws.speed_ramp(vy) if is_grouser == 0 else 1.0) * onset
                if edge == 1 or edge == 2:
                    extra_y -= fb * laws.tanh_switch(vy) * ramp
                if edge == -1 or edge == 2:
                    extra_y += fb * laws.tanh_switch(-vy) * ramp
                if tip_plane and is_grouser == 1:  # the held soil's side plane(s) at the belt's edge
                    # vertical stress in the held soil: the part's mean pressure on the tip plane
                    surcharge = p
                    if flat_part == part:
                        surcharge = (flat_pressure * flat_area + p * area) / (flat_area + area)
                    fs = laws.side_shear_force(h_face, cap, surcharge, cohesion, soil_row[SOIL_TAN_PHI],
                                               law[GL_SIDE_EARTH_RATIO],
                                               law[GL_SIDE_LENGTH_RATIO] * reals[k, PT_EDGE_LENGTH], mobilised)
                    extra_x -= fs * cd * onset * (2.0 if edge == 2 else 1.0)
            front, back = ints[k, PT_FACE_FRONT], ints[k, PT_FACE_BACK]
            if not tip_plane and is_grouser == 1 and (front == 1 or back == 1):
                surcharge = abs(flat_pressure) if flat_part == part else 0.0
                ft = laws.grouser_traction_force(h_face, cap, surcharge, gamma_s, cohesion, n_phi,
                                                 reals[k, PT_STRIP_WIDTH], jx, soil_row[SOIL_K_SHEAR])
                if front == 1:
                    extra_x -= ft * laws.tanh_switch(vx) * onset
                if back == 1:
                    extra_x += ft * laws.tanh_switch(-vx) * onset
            fpx += extra_x * ex0 + extra_y * ey0
            fpy += extra_x * ex1 + extra_y * ey1
            fpz += extra_x * ex2 + extra_y * ey2
        fx += fpx
        fy += fpy
        fz += fpz
        l0, l1, l2 = r0 + 0.5 * h_face * ez0, r1 + 0.5 * h_face * ez1, r2 + 0.5 * h_face * ez2
        # the contact's own forces act at the point (a0 = r) in the surface-normal law, so that the
        # normal force is the gradient of the point's energy; the authors' law applies them at l too
        a0, a1, a2 = (r0, r1, r2) if along_surface else (l0, l1, l2)
        if along_surface:  # r x f + (l - r) x (face forces), l - r = h/2 ez
            wx, wy, wz = extra_x * ex0 + extra_y * ey0, extra_x * ex1 + extra_y * ey1, extra_x * ex2 + extra_y * ey2
            d0, d1, d2 = 0.5 * h_face * ez0, 0.5 * h_face * ez1, 0.5 * h_face * ez2
            mx += r1 * fpz - r2 * fpy + d1 * wz - d2 * wy
            my += r2 * fpx - r0 * fpz + d2 * wx - d0 * wz
            mz += r0 * fpy - r1 * fpx + d0 * wy - d1 * wx
        else:
            mx += l1 * fpz - l2 * fpy
            my += l2 * fpx - l0 * fpz
            mz += l0 * fpy - l1 * fpx
        if record:
            out[k, OUT_TOTAL_SINKAGE] = s
            out[k, OUT_SOIL_SINKAGE] = dz
            out[k, OUT_RUBBER_DEFLECTION] = dl
            out[k, OUT_PRESSURE] = p
            out[k, OUT_SHEAR] = tau
            # velocities of the points of application a (normal, shear) and l (faces): v + omega x a
            ux = vel[0] + (omega[1] * a2 - omega[2] * a1)
            uy = vel[1] + (omega[2] * a0 - omega[0] * a2)
            uz = vel[2] + (omega[0] * a1 - omega[1] * a0)
            out[k, OUT_POWER_NORMAL] = f_n * (ux * nx + uy * ny + uz * nz)
            out[k, OUT_POWER_SHEAR] = f_x * (ux * ex0 + uy * ex1 + uz * ex2) + f_y * (ux * ey0 + uy * ey1 + uz * ey2)
            ux = vel[0] + (omega[1] * l2 - omega[2] * l1)
            uy = vel[1] + (omega[2] * l0 - omega[0] * l2)
            uz = vel[2] + (omega[0] * l1 - omega[1] * l0)
            out[k, OUT_POWER_BULLDOZING] = extra_y * (ux * ey0 + uy * ey1 + uz * ey2)
            out[k, OUT_POWER_GROUSER] = extra_x * (ux * ex0 + uy * ex1 + uz * ex2)
            if remembers:
                out[k, OUT_STORED_ENERGY] = area * laws.memory_stored_energy_per_area(
                    dz, dl, soil_row[SOIL_K], soil_row[SOIL_N], z_u, soil_row[SOIL_K0_UNLOADING], soil_row[SOIL_A_U_UNLOADING])
                out[k, OUT_POWER_NORMAL_DAMPING], out[k, OUT_REMEMBERS] = 0.0, 1.0
            else:
                out[k, OUT_STORED_ENERGY] = area * laws.series_stored_energy_per_area(dz, dl, soil_row[SOIL_K], soil_row[SOIL_N])
                out[k, OUT_POWER_NORMAL_DAMPING], out[k, OUT_REMEMBERS] = (p - p_static) * area * s_rate, 0.0
    return fx, fy, fz, mx, my, mz


def terrain_soils(terrain) -> tuple:
    """The soils of a terrain, in the order of its soil rows (one for a single-soil terrain)."""
    return tuple(terrain.soils_by_row()) if hasattr(terrain, "soils_by_row") else (terrain.soil_at(0.0, 0.0),)


@dataclass(frozen=True)
class TerrainTables:
    """What the compiled law needs of a terrain: its surface, the soil table of its soil rows,
    and whether the surface is the per-step tangent planes of a Python terrain (PLANES)."""

    surface: tuple
    soils: np.ndarray
    per_point_planes: bool
    soils_by_row: tuple

    @classmethod
    def of(cls, terrain, bekker_width_m: float) -> "TerrainTables":
        """Tables of ``terrain`` for the Bekker width ``bekker_width_m`` [m]."""
        compiled_surface = getattr(terrain, "surface", None)
        rows = terrain_soils(terrain)
        if compiled_surface is None:
            compiled_surface = analytic_surface(PLANES)
        return cls(compiled_surface, soil_table(rows, bekker_width_m), compiled_surface[0] == PLANES, tuple(rows))

    def with_memory(self, memory) -> "TerrainTables":
        """These tables with the surface carrying ``memory`` (a
        :class:`~bunker_exudyn.physics.soil_memory.SoilMemory`, shared, updated in place)."""
        return dataclasses.replace(self, surface=memory.surface(self.surface))

    def soil_row(self, terrain) -> Callable[[float, float], int]:
        """``(x, y) -> soil row`` of a PLANES terrain (by identity of its ``soil_at``)."""
        index = {id(soil): k for k, soil in enumerate(self.soils_by_row)}
        return lambda x_m, y_m: index[id(terrain.soil_at(x_m, y_m))]


@functools.lru_cache(maxsize=256)
def _point_tables_cached(points: tuple[ContactPoint, ...]) -> tuple[np.ndarray, np.ndarray]:
    return point_tables(list(points))


@functools.lru_cache(maxsize=64)
def _terrain_tables_cached(terrain, bekker_width_m: float) -> TerrainTables:
    return TerrainTables.of(terrain, bekker_width_m)


def element_ground_wrench(centre, rot, vel, omega, points: list[ContactPoint], terrain,
                          gc: GroundContact, state: PointState, out: PointOutput | None,
                          bekker_width_m: float, memory: "SoilMemory | None" = None,
                          law: np.ndarray | None = None, columns: np.ndarray | None = None) -> tuple[float, ...]:
    """:func:`element_terrain_wrench` for one element given as Python data (rigs, tests).

    Parameters
    ----------
    centre, vel, omega : sequence of 3 floats
        Element centre [m], velocity [m/s], angular velocity [rad/s], world.
    rot : 3x3 nested sequence
        Element rotation matrix (element -> world). [-]
    points : list of ContactPoint
    terrain : terrain object
        A terrain without a compiled surface is evaluated on its tangent planes at the points'
        current positions (exact heights and slopes there).
    gc : GroundContact
    state : PointState
        Anchors for the shear displacement.
    out : PointOutput or None
        Filled with the per-point quantities when given.
    bekker_width_m : float
        b of k_c/b (the authors use the full belt width). [m]
    memory : SoilMemory or None
        The ground's memory (:mod:`bunker_exudyn.physics.soil_memory`) for a soil with
        unloading parameters; None: the soil is elastic.
    law : ndarray or None
        The :func:`ground_law` vector; None: ``ground_law(gc)`` (no grouser side planes).
    columns : ndarray (len(points), OUTPUT_COLUMNS) or None
        Filled with every per-point quantity (columns ``OUT_*``: powers, stored energy, ...)
        when given.

    Returns
    -------
    tuple
        (F_x, F_y, F_z, M_x, M_y, M_z) on the element, world, about its centre. [N], [N m]
    """
    reals, ints = _point_tables_cached(tuple(points))
    tables = _terrain_tables_cached(terrain, bekker_width_m)
    if memory is not None:
        tables = tables.with_memory(memory)
    c, r = np.asarray(centre, dtype=float), np.ascontiguousarray(rot, dtype=float)
    planes = NO_PLANES
    if tables.per_point_planes:
        world = c + reals[:, :3] @ r.T
        planes = plane_rows(terrain, world[:, 0], world[:, 1], tables.soil_row(terrain))
    table = columns if columns is not None else np.zeros((len(points) if out is not None else 0, OUTPUT_COLUMNS))
    point_memory = np.full(len(points), -1.0) if state.max_sinkage_m is None else \
        np.asarray(state.max_sinkage_m, dtype=float)
    plastic = np.zeros(len(points)) if state.plastic_slip_m is None else np.asarray(state.plastic_slip_m, dtype=float)
    w = element_terrain_wrench(c, r, np.asarray(vel, dtype=float), np.asarray(omega, dtype=float), reals, ints,
                               np.asarray(state.anchor_m, dtype=float), np.asarray(state.in_contact, dtype=bool),
                               point_memory, plastic, tables.surface, planes, tables.soils,
                               ground_law(gc) if law is None else law, table)
    if out is not None:
        for column, target in enumerate((out.total_sinkage_m, out.soil_sinkage_m, out.rubber_deflection_m,
                                         out.pressure_Pa, out.shear_stress_Pa)):
            target[:] = table[:, column]
    return w


@compiled
def track_terrain_fields(pos, rot, vel, omega, starts, counts, reals, ints, anchors, in_contact, point_memory,
                         plastic_slip, surface, planes, soils, law, out_points, out_wrench):
    """:func:`element_terrain_wrench` of every element of a track (states (n, ...) world), with
    the per-point quantities into ``out_points`` (points, OUTPUT_COLUMNS) and the wrenches
    (F, M about the centre, world) into ``out_wrench`` (n, 6). [N], [N m]"""
    for i in range(pos.shape[0]):
        s, c = starts[i], counts[i]
        w = element_terrain_wrench(pos[i], rot[i], vel[i], omega[i], reals[s:s + c], ints[s:s + c], anchors[s:s + c],
                                   in_contact[s:s + c], point_memory[s:s + c], plastic_slip[s:s + c], surface,
                                   planes[s:s + c], soils,
                                   law, out_points[s:s + c])
        for j in range(6):
            out_wrench[i, j] = w[j]


def contact_summary(points: "TrackPoints", out: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per-element contact quantities of a track from the per-point output of
    :func:`track_terrain_fields`.

    Returns
    -------
    tuple of ndarray (n_elements,)
        (deepest soil sinkage [m], deepest rubber deflection [m], area-weighted mean pressure
        over the element's ground face [Pa], area-weighted mean shear stress [Pa], mean soil
        sinkage of the grouser tips [m] or NaN if the element carries no grouser).
        The means weight every point by its area, so sum(p A) / sum(A) times the face area is
        the normal force the element carries (up to the tilt of the element).
    """
    starts = points.starts
    area = points.reals[:, PT_AREA]
    grouser = points.ints[:, PT_IS_GROUSER] == 1
    total_area = np.add.reduceat(area, starts)
    grouser_count = np.add.reduceat(grouser.astype(float), starts)
    with np.errstate(invalid="ignore", divide="ignore"):
        grouser_sinkage = np.add.reduceat(np.where(grouser, out[:, OUT_SOIL_SINKAGE], 0.0), starts) / grouser_count
    return (np.maximum(np.maximum.reduceat(out[:, OUT_SOIL_SINKAGE], starts), 0.0),
            np.maximum(np.maximum.reduceat(out[:, OUT_RUBBER_DEFLECTION], starts), 0.0),
            np.add.reduceat(area * out[:, OUT_PRESSURE], starts) / total_area,
            np.add.reduceat(area * out[:, OUT_SHEAR], starts) / total_area,
            np.where(grouser_count > 0, grouser_sinkage, np.nan))
