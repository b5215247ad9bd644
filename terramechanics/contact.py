"""Belt element - terrain contact (paper Sec. 2.4; facts sheet §6) and its Exudyn adapter.

One Exudyn ``RigidBodySpringDamper`` connects a ground marker (marker 0, world frame) with the
element centre (marker 1). Its user function evaluates, for every transversal part of the
element, the flat point and (if the element carries a grouser section) the grouser tip:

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

Moment arms of bulldozing and grouser-traction forces: applied at the contact point shifted
half the face sinkage towards the surface (paper Sec. 2.4 uses the same half-height rule).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from bunker_exudyn.kinematics import rotation_xyz
from bunker_exudyn.params import Belt, GroundContact
from bunker_exudyn.terramechanics import laws
from bunker_exudyn.track.belt import GrouserSection


@dataclass(frozen=True)
class ContactPoint:
    """One terrain contact point of an element (element frame, origin at the element centre).

    Attributes
    ----------
    position_m : tuple
        (x along, y lateral, z normal) of the point; the outer face is at z = -h/2. [m]
    area_m2 : float
        Area carried by the point. [m^2]
    rubber_stiffness_Pa_per_m : float
        k_r = E / (rubber thickness under the point). [Pa/m]
    is_grouser : bool
    part : int
        Transversal part index, 0 at the +y (left) edge.
    edge : int
        +1 for the part at the +y edge, -1 at the -y edge, 0 inside (both for a single part).
    face_front, face_back : bool
        Grouser faces in this element (grouser points only).
    height_cap_m : float
        Cap of the bulldozing height: element thickness (flat) or grouser height. [m]
    edge_length_m : float
        Length of the element edge along the belt carried by the point (l_e flat, lg grouser). [m]
    strip_width_m : float
        Width of the point's transversal part, w_e / n (grouser face width). [m]
    """

    position_m: tuple[float, float, float]
    area_m2: float
    rubber_stiffness_Pa_per_m: float
    is_grouser: bool
    part: int
    edge: int
    face_front: bool
    face_back: bool
    height_cap_m: float
    edge_length_m: float
    strip_width_m: float


def element_contact_points(section: GrouserSection, belt: Belt, element_length_m: float,
                           parts: int) -> list[ContactPoint]:
    """Contact points of one element: per part a flat point and, with a grouser, a tip point.

    Positions follow the paper's Sec. 2.4 (O_i,1 at cm1, O_i,2 at cm2 and -h_g), expressed from
    the element centre; rubber stiffness k_r = E/(h/2) for the flat face and E/(h/2 + h_g) at a
    grouser tip (facts §6.2).
    """
    h, b, hg = belt.thickness_m, belt.width_m, belt.grouser_height_m
    le = element_length_m
    strip = b / parts
    points = []
    for i in range(parts):
        y = 0.5 * b - (i + 0.5) * strip
        edge = (1 if i == 0 else 0) - (1 if i == parts - 1 else 0)
        if parts == 1:
            edge = 2  # both edges belong to the single part
        a_g = section.length_m * strip
        a_f = le * strip - a_g
        x_f = section.free_centre_m - 0.5 * le
        if a_f > 1e-12:
            points.append(ContactPoint((x_f, y, -0.5 * h), a_f, belt.youngs_modulus_Pa / (0.5 * h), False,
                                       i, edge, False, False, h, le, strip))
        if section.has_grouser:
            points.append(ContactPoint((section.centre_m - 0.5 * le, y, -0.5 * h - hg), a_g,
                                       belt.youngs_modulus_Pa / (0.5 * h + hg), True, i, edge,
                                       section.front_face, section.back_face, hg, section.length_m, strip))
    return points


@dataclass
class PointState:
    """Per-element contact state owned by the contact manager (mutable, numpy arrays).

    Attributes
    ----------
    anchor_m : ndarray (n_points, 3)
        World position of each point when its contact began. [m]
    in_contact : ndarray (n_points,) of bool
        Whether the anchor is valid (point was in contact at the last step start).
    """

    anchor_m: np.ndarray
    in_contact: np.ndarray


class TrackPoints:
    """All terrain contact points of one track as one array (for the once-per-step update).

    Attributes
    ----------
    element : ndarray (n_points,) of int
        Element index of each point. [-]
    starts : ndarray (n_elements,) of int
        Index of each element's first point. [-]
    local_m : ndarray (n_points, 3)
        Point positions in their element's body frame. [m]
    state : PointState
        Shear state of all points; ``states[i]`` (element i's, read by its terrain user
        function) is a view into it, so updating ``state`` in place updates every element.
    states : list of PointState
    """

    def __init__(self, contact_points: list[list["ContactPoint"]]) -> None:
        counts = [len(pts) for pts in contact_points]
        if min(counts, default=0) < 1:
            raise ValueError("TrackPoints: every element needs at least one contact point")
        self.element = np.repeat(np.arange(len(counts)), counts)
        self.starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)
        self.local_m = np.array([p.position_m for pts in contact_points for p in pts], dtype=float).reshape(-1, 3)
        self.state = PointState(anchor_m=np.zeros((len(self.element), 3)), in_contact=np.zeros(len(self.element), dtype=bool))
        self.states = [PointState(anchor_m=self.state.anchor_m[s:s + c], in_contact=self.state.in_contact[s:s + c])
                       for s, c in zip(self.starts, counts)]

    def world(self, position_m: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """World positions (n_points, 3) of the points for element centres ``position_m``
        (n_elements, 3) [m] and rotation matrices ``rotation`` (n_elements, 3, 3). [m]"""
        return position_m[self.element] + np.einsum("nij,nj->ni", rotation[self.element], self.local_m)


@dataclass
class PointOutput:
    """Last evaluated per-point quantities, for result channels (written by the user function)."""

    total_sinkage_m: np.ndarray
    soil_sinkage_m: np.ndarray
    rubber_deflection_m: np.ndarray
    pressure_Pa: np.ndarray
    shear_stress_Pa: np.ndarray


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


@functools.lru_cache(maxsize=256)
def soil_constants(soil, bekker_width_m: float) -> SoilConstants:
    """:class:`SoilConstants` of ``soil`` for the Bekker width ``bekker_width_m`` [m]."""
    tan_phi = math.tan(math.radians(soil.friction_angle_deg))
    return SoilConstants(soil.k_c_N_per_m_n1 / bekker_width_m + soil.k_phi_N_per_m_n2, soil.n,
                         soil.damping_k_vt_Pa_s_per_m, soil.friction_coefficient_mu_s, soil.cohesion_Pa,
                         tan_phi, soil.shear_modulus_K_m, soil.specific_weight_N_per_m3,
                         laws.passive_earth_factor(tan_phi))


def soil_constants_lookup(terrain, bekker_width_m: float) -> Callable[[float, float], SoilConstants]:
    """Fast ``(x, y) -> SoilConstants`` for ``terrain`` (hot path of the contact).

    A uniform terrain answers with its one precomputed set; otherwise the constants are cached
    per soil object (hashing a Soil dataclass on every call cost about 1 us).
    """
    if getattr(terrain, "is_uniform", False):
        constants = soil_constants(terrain.soil_at(0.0, 0.0), bekker_width_m)
        return lambda x_m, y_m: constants
    cache: dict[int, SoilConstants] = {}

    def lookup(x_m: float, y_m: float) -> SoilConstants:
        soil = terrain.soil_at(x_m, y_m)
        sc = cache.get(id(soil))
        if sc is None:
            sc = cache[id(soil)] = soil_constants(soil, bekker_width_m)
        return sc
    return lookup


def _cross(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def element_ground_wrench(centre, rot, vel, omega, points: list[ContactPoint], terrain,
                          gc: GroundContact, state: PointState, out: PointOutput | None,
                          bekker_width_m: float,
                          constants_at: Callable[[float, float], SoilConstants] | None = None) -> tuple[float, ...]:
    """Terrain force and torque on one element (world frame, torque about the element centre).

    Parameters
    ----------
    centre : sequence of 3 floats
        Element centre, world. [m]
    rot : 3x3 nested sequence
        Element rotation matrix (element -> world). [-]
    vel, omega : sequence of 3 floats
        Velocity of the centre and angular velocity, world. [m/s], [rad/s]
    points : list of ContactPoint
    terrain : terrain object with ``height``, ``gradient`` and ``soil_at``
    gc : GroundContact
    state : PointState
        Anchors for the shear displacement.
    out : PointOutput or None
        Filled with the per-point quantities when given.
    bekker_width_m : float
        b of k_c/b (the authors use the full belt width). [m]
    constants_at : callable or None
        ``(x, y) -> SoilConstants`` from :func:`soil_constants_lookup` (for the same terrain and
        width); built here when not given.

    Returns
    -------
    tuple
        (F_x, F_y, F_z, M_x, M_y, M_z) on the element. [N], [N m]
    """
    if constants_at is None:
        constants_at = soil_constants_lookup(terrain, bekker_width_m)
    ex = (rot[0][0], rot[1][0], rot[2][0])
    ey = (rot[0][1], rot[1][1], rot[2][1])
    ez = (rot[0][2], rot[1][2], rot[2][2])
    cos_theta = max(1e-6, ez[2])
    fx = fy = fz = mx = my = mz = 0.0
    flat_pressure = {}
    v_reg = gc.slip_velocity_regularisation_m_per_s
    for k, pt in enumerate(points):
        lx, ly, lz = pt.position_m
        r = (ex[0] * lx + ey[0] * ly + ez[0] * lz,
             ex[1] * lx + ey[1] * ly + ez[1] * lz,
             ex[2] * lx + ey[2] * ly + ez[2] * lz)
        px, py, pz = centre[0] + r[0], centre[1] + r[1], centre[2] + r[2]
        surface = terrain.height(px, py)
        s = surface - pz
        if s <= 0.0:
            if out is not None:
                out.total_sinkage_m[k] = out.soil_sinkage_m[k] = out.rubber_deflection_m[k] = 0.0
                out.pressure_Pa[k] = out.shear_stress_Pa[k] = 0.0
            continue
        sc = constants_at(px, py)
        wr = _cross(omega, r)
        vp = (vel[0] + wr[0], vel[1] + wr[1], vel[2] + wr[2])
        gx, gy = terrain.gradient(px, py)
        s_rate = gx * vp[0] + gy * vp[1] - vp[2]
        p, dz, dl = laws.series_pressure(s, s_rate, sc.k_soil, sc.n, sc.k_vt,
                                         pt.rubber_stiffness_Pa_per_m, gc.rubber_damping_Pa_s_per_m,
                                         cos_theta)
        if not pt.is_grouser:
            flat_pressure[pt.part] = p
        # slip velocity in the element's x and y (lateral) directions
        vx = vp[0] * ex[0] + vp[1] * ex[1] + vp[2] * ex[2]
        vy = vp[0] * ey[0] + vp[1] * ey[1] + vp[2] * ey[2]
        if state.in_contact[k]:
            a = state.anchor_m[k]
            jw = (px - a[0], py - a[1], pz - a[2])
            jx = jw[0] * ex[0] + jw[1] * ex[1] + jw[2] * ex[2]
            jy = jw[0] * ey[0] + jw[1] * ey[1] + jw[2] * ey[2]
            j = math.hypot(jx, jy)
        else:
            jx = j = 0.0
        tau_max = laws.shear_strength_cap(p, sc.mu_s, sc.cohesion_Pa, sc.tan_phi)
        tau = laws.janosi_shear_stress(j, tau_max, sc.K_m)
        cd, sd = laws.slip_direction(vx, vy, v_reg)
        a_k = pt.area_m2
        f_n, f_x, f_y = p * a_k, -tau * cd * a_k, -tau * sd * a_k
        # element frame -> world: normal along +ez, shear along ex / ey
        fpx = f_n * ez[0] + f_x * ex[0] + f_y * ey[0]
        fpy = f_n * ez[1] + f_x * ex[1] + f_y * ey[1]
        fpz = f_n * ez[2] + f_x * ex[2] + f_y * ey[2]
        # bulldozing (edges) and grouser traction (faces): 1 mm rule
        h_face = laws.face_sinkage(dz, cos_theta)
        if laws.is_soil_deformed(dz, cos_theta):
            n_phi = sc.n_phi
            extra_x = extra_y = 0.0
            if pt.edge != 0:
                fb = laws.bulldozing_force_per_length(h_face, pt.height_cap_m, sc.gamma_s,
                                                      sc.cohesion_Pa, n_phi) * pt.edge_length_m
                ramp = laws.speed_ramp(vy) if not pt.is_grouser else 1.0
                if pt.edge in (1, 2):
                    extra_y -= fb * laws.tanh_switch(vy) * ramp
                if pt.edge in (-1, 2):
                    extra_y += fb * laws.tanh_switch(-vy) * ramp
            if pt.is_grouser and (pt.face_front or pt.face_back):
                ft = laws.grouser_traction_force(h_face, pt.height_cap_m, abs(flat_pressure.get(pt.part, 0.0)),
                                                 sc.gamma_s, sc.cohesion_Pa, n_phi,
                                                 pt.strip_width_m, jx, sc.K_m)
                if pt.face_front:
                    extra_x -= ft * laws.tanh_switch(vx)
                if pt.face_back:
                    extra_x += ft * laws.tanh_switch(-vx)
            if extra_x or extra_y:
                fpx += extra_x * ex[0] + extra_y * ey[0]
                fpy += extra_x * ex[1] + extra_y * ey[1]
                fpz += extra_x * ex[2] + extra_y * ey[2]
        fx += fpx
        fy += fpy
        fz += fpz
        lever = (r[0] + 0.5 * h_face * ez[0], r[1] + 0.5 * h_face * ez[1], r[2] + 0.5 * h_face * ez[2])
        m = _cross(lever, (fpx, fpy, fpz))
        mx += m[0]
        my += m[1]
        mz += m[2]
        if out is not None:
            out.total_sinkage_m[k] = s
            out.soil_sinkage_m[k] = dz
            out.rubber_deflection_m[k] = dl
            out.pressure_Pa[k] = p
            out.shear_stress_Pa[k] = tau
    return (fx, fy, fz, mx, my, mz)


def element_contact_summary(points: list[ContactPoint], out: PointOutput) -> tuple[float, float, float, float, float]:
    """Per-element contact quantities from the per-point output of :func:`element_ground_wrench`.

    Returns
    -------
    tuple
        (deepest soil sinkage [m], deepest rubber deflection [m], area-weighted mean pressure
        over the element's ground face [Pa], area-weighted mean shear stress [Pa], mean soil
        sinkage of the grouser tips [m] or NaN if the element carries no grouser).
        The means weight every point by its area, so sum(p A) / sum(A) times the face area is
        the normal force the element carries (up to the tilt of the element).
    """
    areas = np.array([pt.area_m2 for pt in points])
    grouser = np.array([pt.is_grouser for pt in points])
    total_area = areas.sum()
    return (float(out.soil_sinkage_m.max(initial=0.0)), float(out.rubber_deflection_m.max(initial=0.0)),
            float(areas @ out.pressure_Pa / total_area), float(areas @ out.shear_stress_Pa / total_area),
            float(out.soil_sinkage_m[grouser].mean()) if grouser.any() else math.nan)


def update_anchors(state: PointState, world_points_m: np.ndarray, sinkage_m: np.ndarray) -> None:
    """Set the shear anchor of points that touched down, clear those that lost contact.

    Called once per time step: a point in contact (sinkage > 0) that was not keeps its current
    world position as anchor (j = 0 there); a point out of contact is cleared, which resets its
    shear displacement to zero (the paper's fast reset with kappa_j).
    """
    touching = sinkage_m > 0.0
    new = touching & ~state.in_contact
    state.anchor_m[new] = world_points_m[new]
    state.in_contact[:] = touching


def make_ground_user_function(points: list[ContactPoint], terrain, gc: GroundContact, state: PointState,
                              bekker_width_m: float) -> Callable:
    """Exudyn ``springForceTorqueUserFunction`` for marker 0 = ground (world), marker 1 = element centre.

    Exudyn applies (-f, -m) of the returned vector to marker 1, so we return minus the wrench on
    the element. ``displacement`` is the element centre in world coordinates because marker 0 is
    the world origin with identity orientation.
    """

    constants_at = soil_constants_lookup(terrain, bekker_width_m)

    def user_function(mbs, t, item_index, displacement, rotation, velocity, angular_velocity,
                      stiffness, damping, rot_j0, rot_j1, offset):
        # marker 0 is the world origin with identity orientation, so the relative rotation of
        # marker 1 is the element orientation (Tait-Bryan x-y-z angles)
        w = element_ground_wrench(displacement, rotation_xyz(rotation), velocity, angular_velocity, points, terrain, gc,
                                  state, None, bekker_width_m, constants_at)
        return [-w[0], -w[1], -w[2], -w[3], -w[4], -w[5]]

    return user_function
