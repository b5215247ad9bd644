"""All belt forces of the vehicle in one Exudyn object, evaluated by compiled kernels.

One ``ObjectGenericODE2`` over every belt-element and wheel node carries

* the belt bushings between consecutive elements (Exudyn's ``RigidBodySpringDamper`` law:
  f = K u + D u', u = relative displacement and Tait-Bryan angles in the first marker's frame,
  paper Sec. 2.2; :func:`~bunker_exudyn.model.belt_interactions.bushing_deformation`),
* the roller-belt contacts of the active (wheel, element) pairs (:func:`~bunker_exudyn.physics.roller_contact.roller_wrench`,
  paper Sec. 2.3), with the kinematics of the pair connectors of the reference path,
* the belt-terrain contacts of the active elements (:func:`~bunker_exudyn.physics.element_contact.element_terrain_wrench`,
  paper Sec. 2.4),

so that the forces and their Jacobian enter Exudyn's implicit solve from two compiled calls (the
interactions one at a time: :mod:`bunker_exudyn.model.belt_interactions`): a
force vector and a sparse Jacobian (triplets). The laws are the same compiled functions the
Exudyn connectors of the reference path call (``SolverSettings(force_path="connectors")``); the
active pairs, marker anchors and shear anchors come from the same contact manager, once per step,
so pair changes only change index arrays, never Exudyn objects.

Generalized forces. A force F (world) at the body-fixed point b of an Euler-parameter node and a
torque T (world) give Q_x = F and Q_e = G_loc(e)^T (b x A^T F + A^T T), the virtual work of the
body-frame moment on omega_loc = G_loc(e) e_t (Exudyn's marker Jacobians for unit e; measured
equal to the connectors' residual to 1e-16 relative, tests/model/test_compiled_forces.py).

Jacobian. Exudyn asks for the Jacobian of the object's left-hand side, -(f_q dQ/dq + f_v dQ/dq_t)
with its factors f_q, f_v. Each interaction depends on one or two nodes; its 7 x 7 or 14 x 14
block is formed by forward differences of that interaction alone (two evaluations per
coordinate, steps :data:`FD_STEP`), so a Jacobian costs about as many law evaluations as
Exudyn's object-wise differentiation of the connectors, but compiled, and without one Python
callback per evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import exudyn as exu
import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.model.belt_interactions import (
    NODE_COORDINATES, STICK_COLUMNS, STICK_FLAG, all_states, bushing_deformation, bushing_elastic_force, interaction,
    interaction_counts, node_state, pair_kinematics, relative_xyz_angles, stick_anchor, stick_state)
from bunker_exudyn.model.track_geometry import WHEEL_NAMES
from bunker_exudyn.physics.belt import WRAP_BENDING, chord_shortening, chord_shortening_slope, hysteresis_anchor
from bunker_exudyn.physics.cylinder_contact import wheel_belt_stored_energy
from bunker_exudyn.physics.kinematics import xyz_angle_torque
from bunker_exudyn.physics.roller_contact import LAW_DRIVE_MU, LAW_DRIVE_STICK, stick_friction_force, stick_return
from bunker_exudyn.physics.element_contact import (
    OUTPUT_COLUMNS, OUT_POWER_BULLDOZING, OUT_POWER_GROUSER, OUT_POWER_NORMAL, OUT_POWER_NORMAL_DAMPING,
    OUT_POWER_SHEAR, OUT_REMEMBERS, OUT_STORED_ENERGY, element_terrain_wrench)

#: Forward-difference steps of the Jacobian for positions [m], Euler parameters [-] and their
#: rates [m/s, 1/s]: small against the contact laws' length scales (the 1 mm smoothing width,
#: the 0.2 mm shear modulus of the rigid floor), large against the round-off of world
#: positions (1e-16 m), so an entry is accurate to about 1e-5 relative (tested against central
#: differences).
FD_STEP = 1e-9
#: Step of the contacts' combined difference [m, -]: the position coordinate moves by it and its
#: rate by it times f_v / f_q (about 800 1/s at h = 2 ms: 8e-8 m/s), so that one force
#: evaluation per coordinate gives f_q dQ/dq + f_v dQ/dq_t (half the evaluations of separate
#: differences). Smaller than FD_STEP so that the rate step stays small against the laws' sharpest
#: velocity switches (tanh(1000 v) of bulldozing and grouser traction); the round-off floor is
#: then eps |x| / 1e-10, ~2e-6 relative at |x| ~ 1 m (measured in the Jacobian test).
COMBINED_STEP = 1e-10
#: Every interaction kind (bushings, pairs, terrain): the solver's Jacobian, made once.
_ALL_KINDS = np.ones(3, dtype=np.bool_)


@compiled
def belt_forces(q, q_t, index, reference, pos, rot, vel, omega, ep, bushings, pairs, terrain, out):
    """Generalized forces (n_nodes * 7,) of all interactions at the system state (q, q_t) [N, N m]."""
    all_states(q, q_t, index, reference, pos, rot, vel, omega, ep)
    out[:] = 0.0
    q_item = np.empty((2, NODE_COORDINATES))
    nodes = np.empty(2, dtype=np.int64)
    no_output = np.zeros((0, OUTPUT_COLUMNS))
    counts = interaction_counts(bushings, pairs, terrain)
    for kind in range(3):
        for item in range(counts[kind]):
            n = interaction(kind, item, nodes, pos, rot, vel, omega, ep, bushings, pairs, terrain, no_output, q_item)
            for a in range(n):
                base = NODE_COORDINATES * nodes[a]
                for c in range(NODE_COORDINATES):
                    out[base + c] += q_item[a, c]


@compiled
def belt_hysteresis_anchors(q, q_t, index, reference, pos, rot, vel, omega, ep, bushings, reset):
    """Move the anchors u_r of the bushings' hysteresis branches (``bushings[7]``) by the
    reversal rule :func:`~bunker_exudyn.physics.belt.hysteresis_anchor` at the state (q, q_t),
    or to the current deformation where ``reset`` (a relaxed branch, e.g. the belt as it is
    built); terms without hysteresis are left alone. Called between steps, so that within a step
    the branch is a linear spring and its Jacobian exact."""
    all_states(q, q_t, index, reference, pos, rot, vel, omega, ep)
    hyst, anchor = bushings[6], bushings[7]
    for item in range(bushings[0].shape[0]):
        u = bushing_deformation(bushings[0][item], bushings[1][item], pos, rot, vel, omega, bushings, item)
        for c in range(6):
            if hyst[item, c] > 0.0:
                anchor[item, c] = u[c] if reset else hysteresis_anchor(u[c], u[6 + c], anchor[item, c])


@compiled
def sprocket_stick_update(q, q_t, index, reference, pos, rot, vel, omega, ep, pairs) -> None:
    """Between steps, the stick drive's state (``pairs[7]``) at the state (q, q_t): an element
    that has just come into a stick pair sticks where it is (d = 0); one that stays stuck slides
    by the part of d beyond mu N / k_t (all of it without a normal load;
    :func:`~bunker_exudyn.physics.roller_contact.stick_return`, the return map: the force does
    not jump); an element no longer in a stick pair lets go. The stuck points are re-placed on
    the pitch line under the wheel centre every step, d apart. Within a step the state is fixed,
    so the law is a spring capped at mu N and its Jacobian the derivative of the force the solve
    uses."""
    all_states(q, q_t, index, reference, pos, rot, vel, omega, ep)
    stick, laws, law_rows = pairs[7], pairs[5], pairs[4]
    engaged = np.zeros(stick.shape[0], dtype=np.bool_)
    for item in range(pairs[0][0]):
        law = laws[law_rows[item]]
        stiffness = law[LAW_DRIVE_STICK]
        if stiffness <= 0.0:
            continue
        ke, kw = pairs[1][item], pairs[2][item]
        engaged[ke] = True
        d, normal = stick_state(ke, kw, pos, rot, vel, omega, pairs, item)
        slid = 0.0 if stick[ke, STICK_FLAG] == 0.0 else stick_return(d, normal, stiffness, law[LAW_DRIVE_MU])
        # the stuck points re-placed on the pitch line under the wheel centre as it is now (as the
        # pair's marker anchor is), 'slid' apart: the force's lever stays the pitch radius
        stick_anchor(ke, kw, pos, rot, vel, omega, pairs, item, slid)
    for k in range(stick.shape[0]):
        if not engaged[k]:
            stick[k, STICK_FLAG] = 0.0


#: Entries of :func:`belt_energy`'s output: power of the forces on the bodies [W] and stored
#: elastic energy [J] of the bushings, the roller-belt contacts and the terrain contacts (power
#: by mechanism: normal, shear, bulldozing, grouser traction); then the sprockets' part of the
#: roller-belt entries (the engagement of the drive, already counted in EN_PAIR_*); the energy
#: the bushings' hysteresis branches hold (already in EN_BUSHING_STORED; what a re-anchoring
#: drops of it is the hysteresis loss); then, from EN_BUSHING_VISCOUS on, the power the
#: bushings' viscous damping D_c u'_c^2 takes in each of the six terms (already counted in
#: EN_BUSHING_POWER; >= 0); then the terrain's normal damping power on soils without memory
#: (>= 0) and the normal power and stored energy of the points on soils with memory (parts of
#: EN_TERRAIN_NORMAL_POWER and EN_TERRAIN_STORED; physics.element_contact.OUT_POWER_NORMAL_DAMPING).
(EN_BUSHING_POWER, EN_BUSHING_STORED, EN_PAIR_POWER, EN_PAIR_STORED, EN_TERRAIN_NORMAL_POWER,
 EN_TERRAIN_SHEAR_POWER, EN_BULLDOZING_POWER, EN_GROUSER_POWER, EN_TERRAIN_STORED, EN_SPROCKET_POWER,
 EN_SPROCKET_STORED, EN_HYSTERESIS_STORED, EN_BUSHING_VISCOUS) = range(13)
EN_TERRAIN_DAMPING_POWER, EN_TERRAIN_MEMORY_POWER, EN_TERRAIN_MEMORY_STORED = range(EN_BUSHING_VISCOUS + 6,
                                                                               EN_BUSHING_VISCOUS + 9)
ENERGY_ENTRIES = EN_TERRAIN_MEMORY_STORED + 1
#: Law row of the sprocket in the pairs' law table (rows in the order of WHEEL_NAMES).
SPROCKET_LAW_ROW = WHEEL_NAMES.index("sprocket")


@compiled
def belt_energy(q, q_t, index, reference, pos, rot, vel, omega, ep, bushings, pairs, terrain, out):
    """Energy terms of all interactions at the state (q, q_t) into ``out`` (entries ``EN_*``).

    The power of an interaction is its generalized forces times the coordinate rates,
    Q . q_t, i.e. exactly the work rate of the forces the solve uses (for the terrain contact the
    split by mechanism of :func:`element_terrain_wrench`, whose sum is the same number). Stored
    energies: bushings 1/2 sum K u^2 + 1/2 sum H (u - u_r)^2 (the deformation of the law and its
    hysteresis branch, lost when the branch re-anchors), roller contacts
    :func:`~bunker_exudyn.physics.cylinder_contact.wheel_belt_stored_energy` (and the sprocket's
    stick spring, f^2 / (2 k_t), lost where it slides), terrain contacts
    :func:`~bunker_exudyn.physics.laws.series_stored_energy_per_area`; the bushings' viscous
    power by term, sum over the bushings of D_c u'_c^2 with u' the deformation rate of
    :func:`bushing_deformation` (exactly what the damping forces take from the bodies). [W], [J]
    """
    all_states(q, q_t, index, reference, pos, rot, vel, omega, ep)
    for c in range(ENERGY_ENTRIES):
        out[c] = 0.0
    q_item = np.empty((2, NODE_COORDINATES))
    nodes = np.empty(2, dtype=np.int64)
    no_output = np.zeros((0, OUTPUT_COLUMNS))
    counts = interaction_counts(bushings, pairs, terrain)
    stiffness, damping, hyst, anchor = bushings[4], bushings[5], bushings[6], bushings[7]
    laws = pairs[5]
    (_, active, element_node, point_start, point_count, reals, ints, point_anchors, point_contact, point_memory,
     point_plastic,
     planes, surface, soils, ground_law) = terrain
    points = np.zeros((point_count.max(), OUTPUT_COLUMNS))
    for kind in range(2):
        for item in range(counts[kind]):
            n = interaction(kind, item, nodes, pos, rot, vel, omega, ep, bushings, pairs, terrain, no_output, q_item)
            power = 0.0
            for a in range(n):
                i = index[nodes[a]]
                for c in range(NODE_COORDINATES):
                    power += q_item[a, c] * q_t[i + c]
            if kind == 0:
                u = bushing_deformation(nodes[0], nodes[1], pos, rot, vel, omega, bushings, item)
                stored = branches = 0.0
                for c in range(6):
                    stored += 0.5 * stiffness[item, c] * u[c] * u[c]
                    branches += 0.5 * hyst[item, c] * (u[c] - anchor[item, c]) ** 2
                stored += branches
                out[EN_HYSTERESIS_STORED] += branches
                shortfall = chord_shortening(u[WRAP_BENDING], bushings[8][item])  # 0 for the polygon
                stored += stiffness[item, 0] * (u[0] * shortfall + 0.5 * shortfall * shortfall)
                out[EN_BUSHING_POWER] += power
                out[EN_BUSHING_STORED] += stored
                for c in range(6):  # the damping force D u' does -D u'^2 of work on the bodies
                    out[EN_BUSHING_VISCOUS + c] += damping[item, c] * u[6 + c] * u[6 + c]
            else:
                dx, dy, dz, _vx, _vy, _vz, _wx, _wy, _wz, axis_x, axis_y, axis_z = pair_kinematics(
                    nodes[0], nodes[1], pos, rot, vel, omega, pairs, item)
                law = laws[pairs[4][item]]
                stored = wheel_belt_stored_energy(dx, dy, dz, axis_x, axis_y, axis_z, law)
                if law[LAW_DRIVE_STICK] > 0.0:  # the stick drive's spring holds f^2 / (2 k_t)
                    d, normal = stick_state(nodes[0], nodes[1], pos, rot, vel, omega, pairs, item)
                    f_stick = stick_friction_force(d, normal, law[LAW_DRIVE_STICK], law[LAW_DRIVE_MU])
                    stored += 0.5 * f_stick * f_stick / law[LAW_DRIVE_STICK]
                out[EN_PAIR_POWER] += power
                out[EN_PAIR_STORED] += stored
                if pairs[4][item] == SPROCKET_LAW_ROW:
                    out[EN_SPROCKET_POWER] += power
                    out[EN_SPROCKET_STORED] += stored
    for item in range(counts[2]):
        e = active[item]
        k = element_node[e]
        s, m = point_start[e], point_count[e]
        element_terrain_wrench(pos[k], rot[k], vel[k], omega[k], reals[s:s + m], ints[s:s + m],
                               point_anchors[s:s + m], point_contact[s:s + m], point_memory[s:s + m],
                               point_plastic[s:s + m], surface,
                               planes[s:s + m], soils,
                               ground_law, points[:m])
        for j in range(m):
            out[EN_TERRAIN_NORMAL_POWER] += points[j, OUT_POWER_NORMAL]
            out[EN_TERRAIN_SHEAR_POWER] += points[j, OUT_POWER_SHEAR]
            out[EN_BULLDOZING_POWER] += points[j, OUT_POWER_BULLDOZING]
            out[EN_GROUSER_POWER] += points[j, OUT_POWER_GROUSER]
            out[EN_TERRAIN_STORED] += points[j, OUT_STORED_ENERGY]
            out[EN_TERRAIN_DAMPING_POWER] += points[j, OUT_POWER_NORMAL_DAMPING]
            if points[j, OUT_REMEMBERS] == 1.0:
                out[EN_TERRAIN_MEMORY_POWER] += points[j, OUT_POWER_NORMAL]
                out[EN_TERRAIN_MEMORY_STORED] += points[j, OUT_STORED_ENERGY]


@compiled(inline=True)
def bushing_velocity_map(k0, k1, rot, ep, bushings, item, b_map):
    """The bushing's velocity map B (6, 14): (u', theta') = B (q_t of node k0, q_t of node k1),
    u' = A0^T (v1 + w1 x A1 l1 - v0 - w0 x A0 l0), theta' = A0^T (w1 - w0), w = A G_loc e_t.

    Blocks (columns: position 0-2, Euler parameters 3-6 of each node)::

        u'     = [-A0^T,  l0~ G0,  A0^T,  -A01 l1~ G1]
        theta' = [ 0,    -G0,      0,      A01 G1    ]      A01 = A0^T A1

    The generalized forces are Q = -B^T f (f = K u + D B q_t in marker 0's frame), so the
    bushing's velocity Jacobian is exactly dQ/dq_t = -B^T D B (the law is linear in q_t).
    """
    local0, local1 = bushings[2], bushings[3]
    for r in range(6):
        for c in range(2 * NODE_COORDINATES):
            b_map[r, c] = 0.0
    for node in range(2):
        k = k0 if node == 0 else k1
        local = local0 if node == 0 else local1
        e0, e1, e2, e3 = ep[k, 0], ep[k, 1], ep[k, 2], ep[k, 3]
        g = ((-e1, e0, e3, -e2), (-e2, -e3, e0, e1), (-e3, e2, -e1, e0))
        lx, ly, lz = local[item, 0], local[item, 1], local[item, 2]
        base = NODE_COORDINATES * node
        for j in range(4):
            gx, gy, gz = 2.0 * g[0][j], 2.0 * g[1][j], 2.0 * g[2][j]
            # (l~ G)[:, j] = l x G[:, j]
            cx, cy, cz = ly * gz - lz * gy, lz * gx - lx * gz, lx * gy - ly * gx
            if node == 0:
                b_map[0, base + 3 + j], b_map[1, base + 3 + j], b_map[2, base + 3 + j] = cx, cy, cz
                b_map[3, base + 3 + j], b_map[4, base + 3 + j], b_map[5, base + 3 + j] = -gx, -gy, -gz
            else:
                for r in range(3):
                    # A01[r, :] = (column r of A0) . A1
                    a01x = rot[k0, 0, r] * rot[k1, 0, 0] + rot[k0, 1, r] * rot[k1, 1, 0] + rot[k0, 2, r] * rot[k1, 2, 0]
                    a01y = rot[k0, 0, r] * rot[k1, 0, 1] + rot[k0, 1, r] * rot[k1, 1, 1] + rot[k0, 2, r] * rot[k1, 2, 1]
                    a01z = rot[k0, 0, r] * rot[k1, 0, 2] + rot[k0, 1, r] * rot[k1, 1, 2] + rot[k0, 2, r] * rot[k1, 2, 2]
                    b_map[r, base + 3 + j] = -(a01x * cx + a01y * cy + a01z * cz)
                    b_map[3 + r, base + 3 + j] = a01x * gx + a01y * gy + a01z * gz
        sign = -1.0 if node == 0 else 1.0
        for r in range(3):
            for c in range(3):
                b_map[r, base + c] = sign * rot[k0, c, r]


@compiled(inline=True)
def bushing_analytic_block(k0, k1, pos, rot, vel, omega, ep, bushings, item, factor_q, factor_v, b_map, moment_map,
                           block):
    """The bushing's Jacobian columns that are exact in closed form, into ``block`` [row node,
    row coordinate, column node, column coordinate]: every velocity column, f_v B^T D B, and
    the position columns -f_q dQ/dx = +-f_q B^T [(K_t + H_t) A0^T; 0] (the law is linear in the
    positions: u = A0^T (x1 + ... - x0 - ...); H the hysteresis branch); with the potential law
    (``bushings[9]``) also the position columns of its moment u x e on element 0, G0^T (-[e]x +
    [u]x (K_t + H_t)) A0^T, and its chord torque's mapped by G(a)^-T. The Euler-parameter
    columns of f_q dQ/dq are left to finite differences. ``moment_map`` (3, 3): the caller's scratch."""
    stiffness, damping, hyst = bushings[4], bushings[5], bushings[6]
    bushing_velocity_map(k0, k1, rot, ep, bushings, item, b_map)
    potential = bushings[9][item] != 0.0
    angle_a, bend, _ = relative_xyz_angles(rot, k0, k1)
    coupling = 0.0  # d(wrap torque) / d u_x of the continuous wrap geometry [N m/m]
    if bushings[8][item] > 0.0:
        coupling = stiffness[item, 0] * chord_shortening_slope(bend, bushings[8][item])
    # the wrap torque's direction in element 0's axes: e_y for the connector, G(a)^-T e_y for the
    # potential law (physics.kinematics.xyz_angle_torque)
    wrap_dir = (0.0, 1.0, 0.0)
    if potential:  # moment_map = d(u x e)/du A0^T, (moment axis, x column)
        wrap_dir = xyz_angle_torque(angle_a, bend, 0.0, 1.0, 0.0)
        u = bushing_deformation(k0, k1, pos, rot, vel, omega, bushings, item)
        e = bushing_elastic_force(u[0], u[1], u[2], u[WRAP_BENDING], bushings, item)
        for r in range(3):
            r1, r2 = (r + 1) % 3, (r + 2) % 3
            # row r of d(u x e)/du = -[e]x + [u]x diag(K + H): (r, r) 0, (r, r1), (r, r2)
            j1 = e[r2] - u[r2] * (stiffness[item, r1] + hyst[item, r1])
            j2 = -e[r1] + u[r1] * (stiffness[item, r2] + hyst[item, r2])
            for c in range(3):
                moment_map[r, c] = j1 * rot[k0, c, r1] + j2 * rot[k0, c, r2]
    for rb in range(2):
        for r in range(NODE_COORDINATES):
            row = NODE_COORDINATES * rb + r
            for ca in range(2):
                for c in range(NODE_COORDINATES):
                    col = NODE_COORDINATES * ca + c
                    value = 0.0
                    for k in range(6):
                        value += b_map[k, row] * damping[item, k] * b_map[k, col]
                    block[rb, r, ca, c] = factor_v * value
            # position columns: d f / d x1 = [K_t A0^T; 0] = -d f / d x0, and the continuous wrap
            # geometry's torque K_a (u_x + delta) delta' about the wrap axis, linear in u_x
            for c in range(3):
                value = 0.0
                for k in range(3):
                    value += b_map[k, row] * (stiffness[item, k] + hyst[item, k]) * rot[k0, c, k]
                if potential:
                    value += (b_map[3, row] * wrap_dir[0] + b_map[4, row] * wrap_dir[1]
                              + b_map[5, row] * wrap_dir[2]) * coupling * rot[k0, c, 0]
                    if rb == 0 and r >= 3:  # the moment on element 0: G0^T = -B[3:6, its EP columns]^T
                        for k in range(3):
                            value += b_map[3 + k, row] * moment_map[k, c]
                else:
                    value += b_map[WRAP_BENDING, row] * coupling * rot[k0, c, 0]
                block[rb, r, 0, c] -= factor_q * value
                block[rb, r, 1, c] += factor_q * value


@compiled
def belt_jacobian(q, q_t, index, reference, pos, rot, vel, omega, ep, bushings, pairs, terrain, factor_q,
                  factor_v, kinds, triplets) -> int:
    """Jacobian of the object's left-hand side, -(factor_q dQ/dq + factor_v dQ/dq_t), as
    (row, column, value) triplets in object coordinates (zeros left out, duplicates summed by
    Exudyn); returns the number of triplets written. ``q`` and ``q_t`` are perturbed in place
    and restored.

    Bushings: position and velocity columns in closed form (:func:`bushing_analytic_block`),
    Euler-parameter columns by forward differences (step :data:`FD_STEP`); contacts: every
    column by one forward difference along (f_q, f_v) (step :data:`COMBINED_STEP`). ``kinds``
    (3,) selects the interaction kinds taken (bushings, pairs, terrain; all for the solver, one
    at a time for the Newton diagnostic).
    """
    all_states(q, q_t, index, reference, pos, rot, vel, omega, ep)
    base_q = np.empty((2, NODE_COORDINATES))
    step_q = np.empty((2, NODE_COORDINATES))
    block = np.empty((2, NODE_COORDINATES, 2, NODE_COORDINATES))  # [row node, row coord, col node, col coord]
    b_map = np.empty((6, 2 * NODE_COORDINATES))
    moment_map = np.empty((3, 3))
    nodes = np.empty(2, dtype=np.int64)
    scratch = np.empty(2, dtype=np.int64)
    no_output = np.zeros((0, OUTPUT_COLUMNS))
    weight_q = factor_q / FD_STEP
    # contacts: one perturbation (step_c, step_c_t) proportional to (factor_q, factor_v) per
    # coordinate gives the weighted sum of both derivatives at once
    if factor_q > 0.0:
        step_c, step_c_t, weight_c = COMBINED_STEP, COMBINED_STEP * factor_v / factor_q, factor_q / COMBINED_STEP
    else:
        step_c, step_c_t, weight_c = 0.0, COMBINED_STEP, factor_v / COMBINED_STEP
    written = 0
    counts = interaction_counts(bushings, pairs, terrain)
    for kind in range(3):
        if not kinds[kind]:
            continue
        for item in range(counts[kind]):
            n = interaction(kind, item, nodes, pos, rot, vel, omega, ep, bushings, pairs, terrain, no_output, base_q)
            if kind == 0:
                bushing_analytic_block(nodes[0], nodes[1], pos, rot, vel, omega, ep, bushings, item, factor_q, factor_v,
                                       b_map, moment_map, block)
            for a in range(n):
                k = nodes[a]
                i = index[k]
                for c in range(3 if kind == 0 else 0, NODE_COORDINATES):
                    keep, keep_t = q[i + c], q_t[i + c]
                    if kind == 0:  # bushing: the Euler-parameter columns of dQ/dq only
                        q[i + c] = keep + FD_STEP
                        weight = weight_q
                    else:  # contact: f_q dQ/dq + f_v dQ/dq_t from one step along (f_q, f_v)
                        q[i + c] = keep + step_c
                        q_t[i + c] = keep_t + step_c_t
                        weight = weight_c
                    node_state(q, q_t, index, reference, k, pos, rot, vel, omega, ep)
                    interaction(kind, item, scratch, pos, rot, vel, omega, ep, bushings, pairs, terrain, no_output,
                                 step_q)
                    q[i + c], q_t[i + c] = keep, keep_t
                    for b in range(n):
                        for r in range(NODE_COORDINATES):
                            value = (base_q[b, r] - step_q[b, r]) * weight
                            if kind == 0:
                                block[b, r, a, c] += value
                            else:
                                block[b, r, a, c] = value
                node_state(q, q_t, index, reference, k, pos, rot, vel, omega, ep)
            for b in range(n):
                for r in range(NODE_COORDINATES):
                    row = NODE_COORDINATES * nodes[b] + r
                    for a in range(n):
                        for c in range(NODE_COORDINATES):
                            value = block[b, r, a, c]
                            if value != 0.0:
                                triplets[written, 0] = row
                                triplets[written, 1] = NODE_COORDINATES * nodes[a] + c
                                triplets[written, 2] = value
                                written += 1
    return written


# ------------------------------------------------------------------------------------------
# Exudyn adapter
# ------------------------------------------------------------------------------------------
@dataclass
class CompiledForces:
    """The generic object and the arrays its kernels read (build with :meth:`add_to`).

    The pair and terrain tables have room for every (wheel, element) pair and every element;
    the contact manager writes the active ones and their counts before each step
    (:meth:`set_pairs`, :meth:`set_terrain_elements`).
    """

    nodes: list
    bushings: tuple
    pair_laws: np.ndarray
    face_offset_m: float
    terrain_static: tuple
    pair_capacity: int
    object_number: int = -1
    index: np.ndarray = field(default=None)
    reference: np.ndarray = field(default=None)
    pairs: tuple = field(default=None)
    terrain: tuple = field(default=None)

    def __post_init__(self) -> None:
        n = len(self.nodes)
        self._states = (np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 4)))
        self._force = np.zeros(n * NODE_COORDINATES)
        cap = self.pair_capacity
        self._pair_arrays = (np.zeros(1, dtype=np.int64), np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64),
                             np.zeros((cap, 3)), np.zeros(cap, dtype=np.int64))
        self._stick = np.zeros((n, STICK_COLUMNS))
        self.pairs = (*self._pair_arrays, self.pair_laws, float(self.face_offset_m), self._stick)
        element_node, point_start, point_count = self.terrain_static[:3]
        self._terrain_count = np.zeros(1, dtype=np.int64)
        self._terrain_active = np.zeros(len(element_node), dtype=np.int64)
        self.terrain = (self._terrain_count, self._terrain_active, *self.terrain_static)
        blocks = self.bushings[0].shape[0] + cap
        self._triplets = np.zeros((blocks * (2 * NODE_COORDINATES) ** 2 + len(element_node) * NODE_COORDINATES ** 2, 3))
        self._matrix = exu.MatrixContainer()

    def add_to(self, mbs) -> int:
        """Add the ObjectGenericODE2 to ``mbs`` (before ``Assemble``); returns its number."""
        from exudyn.itemInterface import ObjectGenericODE2
        self.object_number = mbs.AddObject(ObjectGenericODE2(
            nodeNumbers=[int(k) for k in self.nodes], forceUserFunction=self._force_function,
            jacobianUserFunction=self._jacobian_function))
        return self.object_number

    def bind(self, mbs) -> None:
        """Read the coordinate indices and reference values of the nodes (after ``Assemble``)."""
        self.index = np.array([mbs.GetNodeODE2Index(int(k)) for k in self.nodes], dtype=np.int64)
        if np.any(self.index < 0):
            raise ValueError("CompiledForces.bind: the system is not assembled")
        reference = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
        self.reference = np.ascontiguousarray(reference[self.index[:, None] + np.arange(NODE_COORDINATES)])

    # -- per-step tables -------------------------------------------------------------------
    def set_pairs(self, elements: np.ndarray, wheels: np.ndarray, anchors: np.ndarray, law_rows: np.ndarray) -> None:
        """Active pairs: object node indices of element and wheel, marker anchor on the element
        (element frame) [m], law row."""
        count, e, w, a, rows = self._pair_arrays
        n = len(elements)
        count[0] = n
        e[:n], w[:n], a[:n], rows[:n] = elements, wheels, anchors, law_rows

    def set_terrain_elements(self, active: np.ndarray) -> None:
        """Active terrain elements (indices into the element tables)."""
        self._terrain_count[0] = len(active)
        self._terrain_active[:len(active)] = active

    # -- evaluation --------------------------------------------------------------------------
    def forces(self, q: np.ndarray, q_t: np.ndarray) -> np.ndarray:
        """Generalized forces of the object at system coordinates (q, q_t). [N, N m]"""
        belt_forces(q, q_t, self.index, self.reference, *self._states, self.bushings, self.pairs, self.terrain,
                    self._force)
        return self._force

    @property
    def hysteretic(self) -> bool:
        """True if any bushing term has a hysteresis branch (its anchors are state of the run)."""
        return bool(np.any(self.bushings[6] > 0.0))

    @property
    def hysteresis_anchors(self) -> np.ndarray:
        """The anchors u_r of the bushings' hysteresis branches (n_bushings, 6), in place."""
        return self.bushings[7]

    def update_hysteresis(self, q: np.ndarray, q_t: np.ndarray, reset: bool = False) -> None:
        """:func:`belt_hysteresis_anchors` at (q, q_t) (between steps; ``reset``: relax every branch)."""
        if self.hysteretic:
            belt_hysteresis_anchors(q, q_t, self.index, self.reference, *self._states, self.bushings, bool(reset))

    @property
    def sticking(self) -> bool:
        """True if a wheel's law has the stick drive (its stuck points are state of the run)."""
        return bool(np.any(self.pair_laws[:, LAW_DRIVE_STICK] > 0.0))

    @property
    def sprocket_stick(self) -> np.ndarray:
        """The stick drive's table (n_nodes, STICK_COLUMNS): flag, stuck points (belt_interactions.STICK_*), in place."""
        return self._stick

    def update_sprocket_stick(self, q: np.ndarray, q_t: np.ndarray) -> None:
        """:func:`sprocket_stick_update` at (q, q_t), for the active pairs (between steps, after :meth:`set_pairs`)."""
        if self.sticking:
            sprocket_stick_update(q, q_t, self.index, self.reference, *self._states, self.pairs)

    def energy(self, q: np.ndarray, q_t: np.ndarray) -> np.ndarray:
        """:func:`belt_energy` at system coordinates (q, q_t): entries ``EN_*``. [W], [J]"""
        out = np.zeros(ENERGY_ENTRIES)
        belt_energy(q, q_t, self.index, self.reference, *self._states, self.bushings, self.pairs, self.terrain, out)
        return out

    def jacobian_triplets(self, q: np.ndarray, q_t: np.ndarray, factor_q: float, factor_v: float,
                          kinds: tuple[bool, bool, bool] = (True, True, True)) -> np.ndarray:
        """Triplets (n, 3) of -(factor_q dQ/dq + factor_v dQ/dq_t) in object coordinates, of the
        interaction ``kinds`` (bushings, pairs, terrain) asked for."""
        n = belt_jacobian(np.array(q), np.array(q_t), self.index, self.reference, *self._states, self.bushings,
                          self.pairs, self.terrain, float(factor_q), float(factor_v), _ALL_KINDS if kinds == (True, True, True) else np.array(kinds, dtype=np.bool_),
                          self._triplets)
        return self._triplets[:n]

    def _force_function(self, mbs, t, item_number, q, q_t):
        if self.index is None:  # a solver evaluates the system before anything bound it
            self.bind(mbs)
        sd = mbs.systemData
        return self.forces(sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t())

    def _jacobian_function(self, mbs, t, item_number, q, q_t, factor_q, factor_v):
        if self.index is None:
            self.bind(mbs)
        sd = mbs.systemData
        triplets = self.jacobian_triplets(sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t(), factor_q, factor_v)
        n = len(self._force)
        self._matrix.SetWithSparseMatrixCSR(n, n, triplets, useDenseMatrix=False)
        return self._matrix
