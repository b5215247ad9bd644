"""The belt's interactions on node states, one at a time: the compiled kernels that
:mod:`bunker_exudyn.model.compiled_forces` sums into its forces, energies and Jacobian.

Node states (position, rotation, velocity, angular velocity, Euler parameters) from the system
coordinates; the generalized forces of a wrench at a body point; and per interaction (a belt
bushing, a roller-belt pair, an element's terrain contact) its kinematics and generalized forces
(paper Secs. 2.2-2.4; the laws themselves are in :mod:`bunker_exudyn.physics`).
"""
from __future__ import annotations

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.belt import chord_shortening, chord_shortening_slope
from bunker_exudyn.physics.cylinder_contact import cylinder_line_load, wheel_belt_wrench
from bunker_exudyn.physics.element_contact import element_terrain_wrench
from bunker_exudyn.physics.kinematics import ep_local_angular_velocity, ep_rotation, xyz_angle_torque, xyz_angles
from bunker_exudyn.physics.roller_contact import (
    LAW_DRIVE_STICK, LAW_FORCE_AT_CENTRE, LAW_KIND, LAW_PITCH_OFFSET, LAW_SURFACE_SAG)

#: ODE2 coordinates of an Euler-parameter rigid-body node (position, 4 Euler parameters).
NODE_COORDINATES = 7
#: The sprocket stick table (``pairs[7]``, one row per object node; the rows of the elements are
#: used): STICK_FLAG 1 where the element sticks to its sprocket, then the stuck point in the
#: element's frame (3 columns from STICK_ELEMENT) and the same point of the wheel in the wheel's
#: frame (3 from STICK_WHEEL) [m]; both coincided when the element stuck or last slid
#: (physics.roller_contact.stick_friction_force).
STICK_FLAG, STICK_ELEMENT, STICK_WHEEL = 0, 1, 4
STICK_COLUMNS = 7


# ------------------------------------------------------------------------------------------
# node states (scalar code throughout: a small numpy array allocated per law evaluation cost
# more than the law itself, measured 1.8 us against 0.2 us per evaluation)
# ------------------------------------------------------------------------------------------
@compiled
def node_state(q, q_t, index, reference, k, pos, rot, vel, omega, ep):
    """State of node ``k`` from the system coordinates: position [m], rotation, velocity [m/s],
    world angular velocity A G_loc(e) e_t [rad/s] (the connectors' definition) and Euler
    parameters, written to row k of the state arrays."""
    i = index[k]
    for c in range(3):
        pos[k, c] = reference[k, c] + q[i + c]
        vel[k, c] = q_t[i + c]
    for c in range(4):
        ep[k, c] = reference[k, 3 + c] + q[i + 3 + c]
    ep_rotation(ep[k], rot[k])
    e0, e1, e2, e3 = ep[k, 0], ep[k, 1], ep[k, 2], ep[k, 3]
    wx, wy, wz = ep_local_angular_velocity(e0, e1, e2, e3, q_t[i + 3], q_t[i + 4], q_t[i + 5], q_t[i + 6])
    r = rot[k]
    for c in range(3):
        omega[k, c] = r[c, 0] * wx + r[c, 1] * wy + r[c, 2] * wz


@compiled
def add_wrench(rot, ep, k, lx, ly, lz, fx, fy, fz, tx, ty, tz, out, row):
    """Add the generalized forces of a force F at the body point (lx, ly, lz) [m] and a torque T
    (both world) [N, N m] on node ``k`` to row ``row`` of ``out`` (7 coordinates):
    Q_x += F, Q_e += G_loc(e)^T (l x A^T F + A^T T)."""
    out[row, 0] += fx
    out[row, 1] += fy
    out[row, 2] += fz
    flx = rot[k, 0, 0] * fx + rot[k, 1, 0] * fy + rot[k, 2, 0] * fz
    fly = rot[k, 0, 1] * fx + rot[k, 1, 1] * fy + rot[k, 2, 1] * fz
    flz = rot[k, 0, 2] * fx + rot[k, 1, 2] * fy + rot[k, 2, 2] * fz
    mx = ly * flz - lz * fly + rot[k, 0, 0] * tx + rot[k, 1, 0] * ty + rot[k, 2, 0] * tz
    my = lz * flx - lx * flz + rot[k, 0, 1] * tx + rot[k, 1, 1] * ty + rot[k, 2, 1] * tz
    mz = lx * fly - ly * flx + rot[k, 0, 2] * tx + rot[k, 1, 2] * ty + rot[k, 2, 2] * tz
    e0, e1, e2, e3 = ep[k, 0], ep[k, 1], ep[k, 2], ep[k, 3]
    out[row, 3] += 2.0 * (-e1 * mx - e2 * my - e3 * mz)
    out[row, 4] += 2.0 * (e0 * mx - e3 * my + e2 * mz)
    out[row, 5] += 2.0 * (e3 * mx + e0 * my - e1 * mz)
    out[row, 6] += 2.0 * (-e2 * mx + e1 * my + e0 * mz)


@compiled
def marker_motion(pos, rot, vel, omega, k, lx, ly, lz):
    """World position [m] and velocity [m/s] of the body point (lx, ly, lz) of node ``k``."""
    mx = rot[k, 0, 0] * lx + rot[k, 0, 1] * ly + rot[k, 0, 2] * lz
    my = rot[k, 1, 0] * lx + rot[k, 1, 1] * ly + rot[k, 1, 2] * lz
    mz = rot[k, 2, 0] * lx + rot[k, 2, 1] * ly + rot[k, 2, 2] * lz
    wx, wy, wz = omega[k, 0], omega[k, 1], omega[k, 2]
    return (pos[k, 0] + mx, pos[k, 1] + my, pos[k, 2] + mz,
            vel[k, 0] + wy * mz - wz * my, vel[k, 1] + wz * mx - wx * mz, vel[k, 2] + wx * my - wy * mx)


@compiled
def to_frame(rot, k, x, y, z):
    """Components A_k^T (x, y, z) of a world vector in the frame of node ``k``."""
    return (rot[k, 0, 0] * x + rot[k, 1, 0] * y + rot[k, 2, 0] * z,
            rot[k, 0, 1] * x + rot[k, 1, 1] * y + rot[k, 2, 1] * z,
            rot[k, 0, 2] * x + rot[k, 1, 2] * y + rot[k, 2, 2] * z)


@compiled
def from_frame(rot, k, x, y, z):
    """World components A_k (x, y, z) of a vector given in the frame of node ``k``."""
    return (rot[k, 0, 0] * x + rot[k, 0, 1] * y + rot[k, 0, 2] * z,
            rot[k, 1, 0] * x + rot[k, 1, 1] * y + rot[k, 1, 2] * z,
            rot[k, 2, 0] * x + rot[k, 2, 1] * y + rot[k, 2, 2] * z)


@compiled
def relative_xyz_angles(rot, k0, k1):
    """Tait-Bryan angles of A_k0^T A_k1 (Exudyn's RotationMatrix2RotXYZ). [rad]"""
    def entry(i: int, j: int) -> float:
        return rot[k0, 0, i] * rot[k1, 0, j] + rot[k0, 1, i] * rot[k1, 1, j] + rot[k0, 2, i] * rot[k1, 2, j]
    return xyz_angles(entry(0, 0), entry(0, 1), entry(0, 2), entry(1, 0), entry(1, 1), entry(1, 2), entry(2, 2))


# ------------------------------------------------------------------------------------------
# interactions: each writes the generalized forces of its node(s) into rows 0, 1 of ``q_out``
# ------------------------------------------------------------------------------------------
@compiled(inline=True)
def bushing_deformation(k0, k1, pos, rot, vel, omega, bushings, item):
    """Deformation and its rate of bushing ``item`` between nodes k0 and k1 (markers at its
    local points, marker frames = body frames), in marker 0's frame (Exudyn's
    RigidBodySpringDamper kinematics): u = (relative displacement [m], Tait-Bryan angles of
    A0^T A1 [rad]) and u' = (relative velocity [m/s], relative angular velocity [rad/s]),
    returned as (u_0..u_5, u'_0..u'_5)."""
    local0, local1 = bushings[2], bushings[3]
    x0, y0, z0, vx0, vy0, vz0 = marker_motion(pos, rot, vel, omega, k0, local0[item, 0], local0[item, 1],
                                              local0[item, 2])
    x1, y1, z1, vx1, vy1, vz1 = marker_motion(pos, rot, vel, omega, k1, local1[item, 0], local1[item, 1],
                                              local1[item, 2])
    ux, uy, uz = to_frame(rot, k0, x1 - x0, y1 - y0, z1 - z0)
    dux, duy, duz = to_frame(rot, k0, vx1 - vx0, vy1 - vy0, vz1 - vz0)
    dax, day, daz = to_frame(rot, k0, omega[k1, 0] - omega[k0, 0], omega[k1, 1] - omega[k0, 1],
                             omega[k1, 2] - omega[k0, 2])
    ax, ay, az = relative_xyz_angles(rot, k0, k1)
    return ux, uy, uz, ax, ay, az, dux, duy, duz, dax, day, daz


@compiled(inline=True)
def bushing_elastic_force(ux, uy, uz, ay, bushings, item):
    """e = dE/du, the translational part of the gradient of bushing ``item``'s stored energy
    (element 0's frame): the axial spring with the chord's shortening at the bend ``ay``
    (physics.belt.chord_shortening; 0 for the polygon), the two shears, each with its hysteresis
    branch H (u - u_r). [N]"""
    stiffness, hyst, anchor = bushings[4], bushings[6], bushings[7]
    axial = stiffness[item, 0] * (ux + chord_shortening(ay, bushings[8][item]))
    return (axial + hyst[item, 0] * (ux - anchor[item, 0]),
            stiffness[item, 1] * uy + hyst[item, 1] * (uy - anchor[item, 1]),
            stiffness[item, 2] * uz + hyst[item, 2] * (uz - anchor[item, 2]))


@compiled(inline=True)
def bushing_forces(k0, k1, pos, rot, vel, omega, ep, bushings, item, q_out):
    """Belt bushing ``item`` between nodes k0 and k1: the connector's law f = K u + D u' in
    marker 0's frame (paper Sec. 2.2; u, u' of :func:`bushing_deformation`); marker 0 receives
    +f, marker 1 -f. With ``bushings[9][item]`` = 1 (``belt.bushing_kinematics = "potential"``)
    the elastic part is the gradient of the stored energy instead: the same force, plus the
    moment u x e on element 0 and the angles' torque mapped by G(a)^-T (see the branch)."""
    local0, local1, stiffness, damping = bushings[2], bushings[3], bushings[4], bushings[5]
    hyst, anchor, chord_length = bushings[6], bushings[7], bushings[8][item]
    ux, uy, uz, ax, ay, az, dux, duy, duz, dax, day, daz = bushing_deformation(k0, k1, pos, rot, vel, omega,
                                                                             bushings, item)
    # the continuous wrap geometry: the axial spring's rest length shortened by the chord's
    # shortfall at the bend a_y (physics.belt.chord_shortening; chord_length 0: the polygon),
    # from the potential 1/2 K_a (u_x + delta(a_y))^2, whose a_y-derivative is the extra torque
    axial = stiffness[item, 0] * (ux + chord_shortening(ay, chord_length))
    # the hysteresis branch H (u - u_r) of the hysteretic law (physics.belt.hysteresis_stiffness);
    # H = 0 for the viscous laws
    mx = my = mz = 0.0  # the extra moment on element 0 of the potential law (world)
    if bushings[9][item] == 0.0:  # the connector's law (Exudyn's RigidBodySpringDamper)
        fx, fy, fz = from_frame(rot, k0, axial + damping[item, 0] * dux + hyst[item, 0] * (ux - anchor[item, 0]),
                                stiffness[item, 1] * uy + damping[item, 1] * duy + hyst[item, 1] * (uy - anchor[item, 1]),
                                stiffness[item, 2] * uz + damping[item, 2] * duz + hyst[item, 2] * (uz - anchor[item, 2]))
        tx, ty, tz = from_frame(rot, k0, stiffness[item, 3] * ax + damping[item, 3] * dax + hyst[item, 3] * (ax - anchor[item, 3]),
                                stiffness[item, 4] * ay + damping[item, 4] * day + hyst[item, 4] * (ay - anchor[item, 4])
                                + axial * chord_shortening_slope(ay, chord_length),
                                stiffness[item, 5] * az + damping[item, 5] * daz + hyst[item, 5] * (az - anchor[item, 5]))
    else:
        # the potential law: the generalized forces of the stored energy E(u, a) = 1/2 K_a (u_x +
        # delta)^2 + 1/2 sum K u^2 + 1/2 sum H (u - u_r)^2, u = A0^T (x1 - x0) in element 0's
        # frame: the elastic force e = dE/du at the markers, the moment u x e on element 0 (the
        # rotation of its frame; Exudyn's connector leaves it out) and the angles' torque
        # G(a)^-T dE/da (physics.kinematics.xyz_angle_torque; the connector applies dE/da itself);
        # the damping D u' as in the connector (its power -D u'^2 either way)
        ex, ey, ez = bushing_elastic_force(ux, uy, uz, ay, bushings, item)
        fx, fy, fz = from_frame(rot, k0, ex + damping[item, 0] * dux, ey + damping[item, 1] * duy,
                                ez + damping[item, 2] * duz)
        mx, my, mz = from_frame(rot, k0, uy * ez - uz * ey, uz * ex - ux * ez, ux * ey - uy * ex)
        sx, sy, sz = xyz_angle_torque(ax, ay, stiffness[item, 3] * ax + hyst[item, 3] * (ax - anchor[item, 3]),
                                      stiffness[item, 4] * ay + hyst[item, 4] * (ay - anchor[item, 4])
                                      + axial * chord_shortening_slope(ay, chord_length),
                                      stiffness[item, 5] * az + hyst[item, 5] * (az - anchor[item, 5]))
        tx, ty, tz = from_frame(rot, k0, sx + damping[item, 3] * dax, sy + damping[item, 4] * day,
                                sz + damping[item, 5] * daz)
    for c in range(NODE_COORDINATES):
        q_out[0, c] = 0.0
        q_out[1, c] = 0.0
    add_wrench(rot, ep, k0, local0[item, 0], local0[item, 1], local0[item, 2], fx, fy, fz, tx + mx, ty + my, tz + mz,
               q_out, 0)
    add_wrench(rot, ep, k1, local1[item, 0], local1[item, 1], local1[item, 2], -fx, -fy, -fz, -tx, -ty, -tz,
               q_out, 1)


@compiled(inline=True)
def pair_kinematics(ke, kw, pos, rot, vel, omega, pairs, item):
    """Relative kinematics of roller-belt contact ``item`` (wheel node ``kw`` on element node
    ``ke``), the arguments of :func:`~bunker_exudyn.physics.roller_contact.roller_wrench`.

    The kinematics are those of the reference path's pair connector, resolved in the element
    frame: marker 0 on the element at the element-fixed anchor point (where the wheel centre was
    at the start of the step), marker 1 at the wheel centre. The wheel centre relative to the
    inner-face centre N (the face offset along the normal) is anchor - N + A_e^T (p_w - p_0);
    the relative velocity is that of the wheel centre against the element material at marker
    0; the spin axis is the wheel's y axis in element axes (what the connector derives from the
    relative angles). Returns (d_x, d_y, d_z [m], v_x, v_y, v_z [m/s], w_x, w_y, w_z [rad/s],
    a_x, a_y, a_z [-]).
    """
    anchors, face_offset = pairs[3], pairs[6]
    lx, ly, lz = anchors[item, 0], anchors[item, 1], anchors[item, 2]
    x0, y0, z0, vx0, vy0, vz0 = marker_motion(pos, rot, vel, omega, ke, lx, ly, lz)
    ux, uy, uz = to_frame(rot, ke, pos[kw, 0] - x0, pos[kw, 1] - y0, pos[kw, 2] - z0)
    vx, vy, vz = to_frame(rot, ke, vel[kw, 0] - vx0, vel[kw, 1] - vy0, vel[kw, 2] - vz0)
    wx, wy, wz = to_frame(rot, ke, omega[kw, 0] - omega[ke, 0], omega[kw, 1] - omega[ke, 1],
                          omega[kw, 2] - omega[ke, 2])
    axis_x, axis_y, axis_z = to_frame(rot, ke, rot[kw, 0, 1], rot[kw, 1, 1], rot[kw, 2, 1])
    return lx + ux, ly + uy, lz - face_offset + uz, vx, vy, vz, wx, wy, wz, axis_x, axis_y, axis_z


@compiled(inline=True)
def stick_displacement(ke, kw, pos, rot, pairs) -> float:
    """The elastic displacement d of element ``ke``'s stick on its sprocket ``kw``: the wheel's
    stuck point against the element's, along the element's x (the belt) [m]; 0 where the element
    does not stick (``pairs[7]``, :data:`STICK_FLAG`)."""
    stick = pairs[7]
    if stick[ke, STICK_FLAG] == 0.0:
        return 0.0
    ex, ey, ez = from_frame(rot, ke, stick[ke, STICK_ELEMENT], stick[ke, STICK_ELEMENT + 1], stick[ke, STICK_ELEMENT + 2])
    wx, wy, wz = from_frame(rot, kw, stick[ke, STICK_WHEEL], stick[ke, STICK_WHEEL + 1], stick[ke, STICK_WHEEL + 2])
    return to_frame(rot, ke, pos[kw, 0] + wx - pos[ke, 0] - ex, pos[kw, 1] + wy - pos[ke, 1] - ey,
                    pos[kw, 2] + wz - pos[ke, 2] - ez)[0]


@compiled(inline=True)
def stick_state(ke, kw, pos, rot, vel, omega, pairs, item):
    """The stick drive of pair ``item`` (its law has one: ``LAW_DRIVE_STICK`` > 0): the elastic
    displacement d [m] (:func:`stick_displacement`) and the normal load N the law caps it with
    (the cylinder law's line load, :func:`~bunker_exudyn.physics.cylinder_contact.cylinder_line_load`)
    [N]."""
    dx, _dy, dz, vx, _vy, vz, _wx, _wy, _wz, _ax, _ay, _az = pair_kinematics(ke, kw, pos, rot, vel, omega, pairs, item)
    normal = cylinder_line_load(dx, dz, vx, vz, pairs[5][pairs[4][item]])[1]
    return stick_displacement(ke, kw, pos, rot, pairs), normal


@compiled(inline=True)
def stick_anchor(ke, kw, pos, rot, vel, omega, pairs, item, stick_m) -> None:
    """Stick element ``ke`` to its sprocket ``kw`` (pair ``item``) with the elastic displacement
    ``stick_m`` [m]: the element's stuck point is on the belt's pitch line under the wheel centre
    (where the drive's force acts, depth d_z + sag + h/2 below the centre), the wheel's the same
    world point moved by ``stick_m`` along the element's x."""
    law = pairs[5][pairs[4][item]]
    dx, dy, dz, _vx, _vy, _vz, _wx, _wy, _wz, _ax, _ay, _az = pair_kinematics(ke, kw, pos, rot, vel, omega, pairs, item)
    stick = pairs[7]
    # element frame: the wheel centre is at (d_x, d_y, d_z + face offset) from the element node
    lx, ly, lz = dx, dy, pairs[6] - law[LAW_SURFACE_SAG] - law[LAW_PITCH_OFFSET]
    stick[ke, STICK_FLAG] = 1.0
    stick[ke, STICK_ELEMENT], stick[ke, STICK_ELEMENT + 1], stick[ke, STICK_ELEMENT + 2] = lx, ly, lz
    px, py, pz = from_frame(rot, ke, lx + stick_m, ly, lz)
    stick[ke, STICK_WHEEL], stick[ke, STICK_WHEEL + 1], stick[ke, STICK_WHEEL + 2] = to_frame(
        rot, kw, pos[ke, 0] + px - pos[kw, 0], pos[ke, 1] + py - pos[kw, 1], pos[ke, 2] + pz - pos[kw, 2])


@compiled(inline=True)
def pair_forces(ke, kw, pos, rot, vel, omega, ep, pairs, item, q_out):
    """Roller-belt contact ``item``: wheel node ``kw`` on element node ``ke`` (paper Sec. 2.3),
    the law :func:`~bunker_exudyn.physics.roller_contact.roller_wrench` at the kinematics of
    :func:`pair_kinematics`, the force applied at the element's anchor point. Row 0: element,
    row 1: wheel."""
    anchors, law_rows, laws = pairs[3], pairs[4], pairs[5]
    dx, dy, dz, vx, vy, vz, wx, wy, wz, axis_x, axis_y, axis_z = pair_kinematics(ke, kw, pos, rot, vel, omega,
                                                                               pairs, item)
    law = laws[law_rows[item]]
    stick_m = stick_displacement(ke, kw, pos, rot, pairs) if law[LAW_DRIVE_STICK] > 0.0 else 0.0
    f_t, f_l, f_n, m_x, m_y, m_z = wheel_belt_wrench(dx, dy, dz, vx, vy, vz, wx, wy, wz, axis_x, axis_y, axis_z, law,
                                                     stick_m)
    fx, fy, fz = from_frame(rot, ke, f_t, f_l, f_n)
    tx, ty, tz = from_frame(rot, ke, m_x, m_y, m_z)
    for c in range(NODE_COORDINATES):
        q_out[0, c] = 0.0
        q_out[1, c] = 0.0
    # the element's force point: the step's anchor (the authors' law as the pair connector applies
    # it, force_point "step_anchor"), or the wheel centre as it is now (force_point
    # "wheel_centre", the authors' code; the cylinder law always: it derives from a potential of
    # the centre's position in element axes)
    px, py, pz = anchors[item, 0], anchors[item, 1], anchors[item, 2]
    if law[LAW_KIND] == 1.0 or law[LAW_FORCE_AT_CENTRE] == 1.0:
        px, py, pz = dx, dy, dz + pairs[6]
    add_wrench(rot, ep, ke, px, py, pz, -fx, -fy, -fz, -tx, -ty, -tz, q_out, 0)
    add_wrench(rot, ep, kw, 0.0, 0.0, 0.0, fx, fy, fz, tx, ty, tz, q_out, 1)


@compiled(inline=True)
def terrain_forces(k, pos, rot, vel, omega, ep, reals, ints, anchors, in_contact, point_memory, plastic_slip, surface,
                   planes, soils,
                   ground_law, no_output, q_out):
    """Terrain contact of element node ``k`` (paper Sec. 2.4): the element law's wrench about the
    centre, as generalized forces in row 0 of ``q_out``."""
    w = element_terrain_wrench(pos[k], rot[k], vel[k], omega[k], reals, ints, anchors, in_contact, point_memory, plastic_slip,
                               surface, planes, soils, ground_law, no_output)
    for c in range(NODE_COORDINATES):
        q_out[0, c] = 0.0
    add_wrench(rot, ep, k, 0.0, 0.0, 0.0, w[0], w[1], w[2], w[3], w[4], w[5], q_out, 0)


# ------------------------------------------------------------------------------------------
# the object's force vector and Jacobian
# ------------------------------------------------------------------------------------------
@compiled(inline=True)
def interaction(kind, item, nodes_out, pos, rot, vel, omega, ep, bushings, pairs, terrain, no_output,
                 q_out) -> int:
    """Evaluate interaction ``item`` of ``kind`` (0 bushing, 1 pair, 2 terrain element) into
    ``q_out``; its node indices into ``nodes_out``; returns the number of nodes (1 or 2)."""
    if kind == 0:
        k0, k1 = bushings[0][item], bushings[1][item]
        bushing_forces(k0, k1, pos, rot, vel, omega, ep, bushings, item, q_out)
        nodes_out[0], nodes_out[1] = k0, k1
        return 2
    if kind == 1:
        ke, kw = pairs[1][item], pairs[2][item]
        pair_forces(ke, kw, pos, rot, vel, omega, ep, pairs, item, q_out)
        nodes_out[0], nodes_out[1] = ke, kw
        return 2
    (count, active, element_node, point_start, point_count, reals, ints, point_anchors, point_contact, point_memory,
     point_plastic,
     planes, surface, soils, ground_law) = terrain
    e = active[item]
    k = element_node[e]
    s, n = point_start[e], point_count[e]
    terrain_forces(k, pos, rot, vel, omega, ep, reals[s:s + n], ints[s:s + n], point_anchors[s:s + n],
                   point_contact[s:s + n], point_memory[s:s + n], point_plastic[s:s + n], surface, planes[s:s + n], soils,
                   ground_law,
                   no_output, q_out)
    nodes_out[0] = k
    return 1


@compiled
def all_states(q, q_t, index, reference, pos, rot, vel, omega, ep):
    for k in range(index.shape[0]):
        node_state(q, q_t, index, reference, k, pos, rot, vel, omega, ep)


@compiled
def interaction_counts(bushings, pairs, terrain):
    return bushings[0].shape[0], pairs[0][0], terrain[0][0]
