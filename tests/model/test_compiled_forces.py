"""The compiled belt-force object (src/bunker_exudyn/model/compiled_forces.py) against independent truths:

* every compiled law equals its uncompiled Python definition (bunker_exudyn.jit.uncompiled) on
  random states;
* the object's generalized forces equal the residual of Exudyn's own connectors (bushings as
  ObjectConnectorRigidBodySpringDamper, pairs and terrain as the reference path's connectors) on
  the same state;
* its Jacobian equals a central-difference Jacobian of its forces.

The states are built without solving (unit tier): the vehicle 0.5 mm into a floor (every
element's terrain contact and the wheel overlaps of the initial belt layout are active), random
position, rotation and velocity perturbations of every node, Euler parameters renormalised.
"""
from __future__ import annotations


import exudyn as exu
import numpy as np
import pytest
from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

from bunker_exudyn.model.belt_interactions import all_states, interaction
from bunker_exudyn.model.compiled_forces import belt_forces
from bunker_exudyn.model.contact_manager import ContactManager
from bunker_exudyn.jit import uncompiled
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.runner import build_model
from bunker_exudyn.simulation.study import rest_inputs
from bunker_exudyn.params import surface as surf
from bunker_exudyn.physics.element_contact import (
    OUTPUT_COLUMNS, TerrainTables, element_contact_points, element_terrain_wrench, ground_law, point_tables)
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.physics.belt import grouser_layout
from bunker_exudyn.physics.roller_contact import LAW_KIND, law_vector, roller_contact_law, roller_wrench
from bunker_exudyn.model.vehicle import Pose
from perturbed_state import perturbed_state  # tests/perturbed_state.py

TERRAINS = ("linoleum", "sandy_loam_paper", "dry_sand_lll", "heavy_clay_wes", "slope_10deg_sandy_loam",
            "side_slope_10deg_sandy_loam", "step_0153_concrete", "example_grid")


def _close(a, b, rel: float) -> float:
    """max |a - b| relative to max(1, |b|) (N, N m scale: 1 N is far below any force here)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


@pytest.mark.parametrize("name", TERRAINS)
def test_compiled_terrain_law_equals_its_python_definition(name):
    """1e-12 of max(1 N, |wrench|): the same operations in the same order (measured at the last
    bit). Random states: centres from 1 cm above to 3 cm below the surface, tilts of a few
    degrees, slip speeds to ~1 m/s, 70 % of the anchors set; elements 0-19 cover every grouser
    section kind and both edge kinds; on the step the centres straddle the edge."""
    params = load_vehicle()
    belt, gc = params.belt, params.ground_contact
    terrain = load_terrain(name)
    tables = TerrainTables.of(terrain, belt.width_m)
    python_law = uncompiled(element_terrain_wrench)
    sections = grouser_layout(belt, 80)
    rng = np.random.default_rng(7)
    touching = 0
    for index in range(20):
        reals, ints = point_tables(element_contact_points(sections[index], belt, belt.length_m / 80,
                                                          gc.transversal_parts, gc.rubber_compression))
        n = len(reals)
        for _ in range(20):
            anchors = rng.normal(0.0, 0.01, (n, 3))
            in_contact = rng.random(n) < 0.7
            x, y = rng.uniform(-1.0, 1.0) + (0.3 if name.startswith("step") else 0.0), rng.uniform(-1.0, 1.0)
            centre = np.array([x, y, terrain.height(x, y) - rng.uniform(-0.01, 0.03)])
            a, b, c = rng.normal(0.0, 0.05, 3)
            rot = np.array(RotXYZ2RotationMatrix([a, b, c]))
            vel, omega = rng.normal(0.0, 0.3, 3), rng.normal(0.0, 0.5, 3)
            if rng.random() < 0.1:
                vel[2], omega[:] = 0.0, 0.0  # the zero-sinkage-rate branch
            out_c, out_p = np.zeros((n, OUTPUT_COLUMNS)), np.zeros((n, OUTPUT_COLUMNS))
            args = (reals, ints, anchors, in_contact, np.full(n, -1.0), np.zeros(n), tables.surface, surf.NO_PLANES, tables.soils,
                    ground_law(gc))
            got = element_terrain_wrench(centre, rot, vel, omega, *args, out_c)
            want = python_law(centre, rot, vel, omega, *args, out_p)
            assert _close(got, want, 1e-12) <= 1e-12
            np.testing.assert_allclose(out_c, out_p, rtol=1e-12, atol=1e-18)
            touching += any(abs(v) > 0 for v in want)
    assert touching > 200  # most states are in contact


def test_compiled_roller_law_equals_its_python_definition(params):
    """Random states around contact (gap +-1 mm, misalignments, slip across the friction law's
    range and exactly zero) for every wheel kind; 1e-12 of max(1, |wrench|)."""
    python_law = uncompiled(roller_wrench)
    le = params.belt.length_m / 80
    rng = np.random.default_rng(3)
    for wheel in ("sprocket", "idler_1", "support_roller", "road_wheel"):
        law = roller_contact_law(getattr(params.wheels, wheel), params.belt, params.roller_contact, le,
                                 wheel == "sprocket")
        vector = law_vector(law)
        for _ in range(300):
            d = (rng.normal(0, 0.01), rng.normal(0, 3e-3), law.radius_m + rng.normal(0, 1e-3))
            v = tuple(rng.normal(0, 0.05, 3) * rng.choice([0.0, 0.1, 1.0, 10.0]))
            w = tuple(rng.normal(0, 1.0, 3))
            axis = tuple(np.array([0.0, 1.0, 0.0]) + rng.normal(0, 0.02, 3))
            got = roller_wrench(*d, *v, *w, *axis, vector)
            want = python_law(*d, *v, *w, *axis, vector)
            assert _close(got, want, 1e-12) <= 1e-12


@pytest.mark.parametrize("name", TERRAINS)
def test_compiled_surface_equals_its_python_definition(name):
    terrain = load_terrain(name)
    python_surface = uncompiled(surf.surface_point)
    rng = np.random.default_rng(5)
    for x, y in rng.uniform(-2.0, 4.0, (200, 2)):
        got = surf.surface_point(terrain.surface, surf.NO_PLANES, 0, x, y)
        want = python_surface(terrain.surface, surf.NO_PLANES, 0, x, y)
        assert got[3] == want[3]
        np.testing.assert_allclose(got[:3], want[:3], rtol=1e-14, atol=1e-15)


# ------------------------------------------------------------------------------------------
# the object against Exudyn's connectors, and its Jacobian
# ------------------------------------------------------------------------------------------
ELEMENTS = 40


def _residual(mbs, model, q, q_t) -> np.ndarray:
    """Exudyn's ODE2 right-hand side of the whole system at (q, q_t), contacts set by the manager."""
    solver = exu.MainSolverImplicitSecondOrder()
    sim = exu.SimulationSettings()
    sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    sim.solution.file.write = False
    solver.InitializeSolver(mbs, sim)
    mbs.systemData.SetODE2Coordinates(q)
    mbs.systemData.SetODE2Coordinates_t(q_t)
    ContactManager(model).update(mbs)
    solver.ComputeODE2RHS(mbs)
    return np.array(solver.GetSystemResidual())[:len(q)]


@pytest.fixture(scope="module")
def systems():
    """The vehicle on the linoleum floor, 0.5 mm deep, on both force paths, and one state."""
    params = load_vehicle()
    drive = rest_inputs(1.0).filtered(params.drive.speed_filter_cutoff_Hz)
    built = {path: build_model(params, load_terrain("linoleum"), drive, ELEMENTS, Pose(ground_clearance_m=-5e-4),
                               force_path=path) for path in ("compiled", "connectors")}
    q, q_t = perturbed_state(built["compiled"][1], np.random.default_rng(11))
    return built, q, q_t


def test_object_forces_equal_the_connectors_residual(systems):
    """The whole system's residual is the same on both paths: bushings against Exudyn's
    RigidBodySpringDamper, pairs and terrain against the reference path's connectors. 1e-12 of
    the largest entry (the bushing forces, ~1e4 N): rounding only (measured ~1e-15)."""
    built, q, q_t = systems
    residuals = {path: _residual(mbs, model, q, q_t) for path, (sc, mbs, model) in built.items()}
    model = built["compiled"][2]
    pairs, elements = model.compiled_forces.pairs[0][0], model.compiled_forces.terrain[0][0]
    assert pairs > 20 and elements > 20  # the state exercises every interaction kind (bottom runs on the floor)
    scale = np.abs(residuals["connectors"]).max()
    assert scale > 1e3
    assert np.abs(residuals["compiled"] - residuals["connectors"]).max() <= 1e-12 * scale


def test_object_jacobian_equals_central_differences_of_its_forces(systems):
    """The kernel's forward-difference Jacobian against central differences (step 1e-7) of the
    force kernel, both weighted as Exudyn asks (factors 1 and 1/(gamma h) ~ 1000 1/s).

    Tolerances: 1e-6 of the largest entry of the whole matrix (the issue's criterion); per
    column 1e-4 of its largest entry plus a floor of 1e-7 of the matrix's largest entry. The
    forward step 1e-9 has a truncation error of ~1e-6..1e-5 relative against the laws' length
    scales (kappa = 1000 1/m smoothing, 0.2 mm shear modulus of the floor) and a round-off
    floor eps |F| / 1e-9 (bushing damping forces of ~1e5 N give ~1e-2 N s/m, times the factor
    1000): measured worst 1.5e-5 (bushings), 1.4e-3 (a terrain column of 12 N/m beside
    1e9 N/m bushing entries) relative."""
    built, q, q_t = systems
    _check_jacobian(*built["compiled"][1:], q, q_t)


@pytest.fixture(scope="module")
def physical_system():
    """The vehicle of the physical profile (hysteretic belt, cylinder contact, pitch-line drive)
    on the linoleum floor, 0.5 mm deep, compiled path, one perturbed state; the bending
    branches anchored 1 mrad from the state (as after a reversal)."""
    params = load_vehicle().with_profile("physical")
    drive = rest_inputs(1.0).filtered(params.drive.speed_filter_cutoff_Hz)
    sc, mbs, model = build_model(params, load_terrain("linoleum"), drive, ELEMENTS, Pose(ground_clearance_m=-5e-4))
    q, q_t = perturbed_state(mbs, np.random.default_rng(12))
    return sc, mbs, model, q, q_t


def test_physical_profile_jacobian_equals_central_differences(physical_system):
    """The same check on the physical profile's laws (tolerances as above): the cylinder law's
    line load on the flat face and on the wrapped wheels' continuous surface, its hysteresis, the
    friction drive, the bushings' hysteresis branch and their chord shortening (the torque's
    u_x column is analytic)."""
    sc, mbs, model, q, q_t = physical_system
    cf = model.compiled_forces
    assert cf.hysteretic

    def move_anchors():
        cf.hysteresis_anchors[:, 4] += np.random.default_rng(4).normal(0.0, 1e-3, len(cf.hysteresis_anchors))

    # whole-matrix tolerance 2e-6: the sprocket's friction drive rises over 1 cm/s of slip
    # (dF/dv ~ 1e5 N s/m at the drive's load); the kernel's forward difference of it is off by
    # 1.3e-6 of the largest entry (measured), the per-column criterion is unchanged
    _check_jacobian(mbs, model, q, q_t, after_contacts=move_anchors, whole_tolerance=2e-6)
    laws = cf.pairs[5]
    assert (laws[:, LAW_KIND] == 1.0).all()
    assert (cf.bushings[8] == model.tracks["left"].element_length_m).all()  # the chords' shortening is on


def test_bushing_energy_is_the_potential_of_its_forces_with_the_chord_shortening(physical_system):
    """The bushings of the continuous wrap geometry (axial rest length shortened by l theta^2 /
    24 at the bend theta, with the torque that goes with it) at the built belt, moved along
    random directions in the track plane (x, z and rotations about y: there the angle-based
    law is a potential, its Tait-Bryan angle being the one rotation), at rest (no damping): the
    change of their stored energy is minus the work of their generalized forces,
    E(q + h v) - E(q - h v) = -2 h Q(q) . v within 1e-4 of the change (central differences;
    measured 2e-6 to 4e-5; the hysteresis branches are part of both). The shortening carries
    about 97 % of the change along these directions, so a missing or wrong torque would show."""
    from bunker_exudyn.model.compiled_forces import EN_BUSHING_STORED
    sc, mbs, model, _q, q_t = physical_system
    cf = model.compiled_forces
    assert (cf.bushings[8] > 0.0).all()
    rest = np.zeros_like(q_t)
    q = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial)).copy()

    def bushing_forces(qq):
        return _bushing_forces(cf, qq, rest)

    def planar_direction(rng):
        v = np.zeros(len(q))
        all_states(q, rest, cf.index, cf.reference, *cf._states)
        for k, e in zip(cf.index, cf._states[4]):
            v[k], v[k + 2] = rng.normal(0.0, 1.0, 2)
            half = np.array([0.0, 0.5 * rng.normal(0.0, 1.0), 0.0])  # a rotation about world y
            v[k + 3] = -half @ e[1:]
            v[k + 4:k + 7] = e[0] * half + np.cross(half, e[1:])
        return v * 1e-3 / np.linalg.norm(v)

    rng = np.random.default_rng(29)
    h = 1e-6
    for _ in range(3):
        v = planar_direction(rng)
        change = cf.energy(q + h * v, rest)[EN_BUSHING_STORED] - cf.energy(q - h * v, rest)[EN_BUSHING_STORED]
        work = -2.0 * h * bushing_forces(q) @ v
        assert change == pytest.approx(work, rel=1e-4), (change, work)


def _bushing_forces(cf, qq, rates):
    """The generalized forces of the bushings alone at (qq, rates), system-sized."""
    return _interaction_forces(cf, qq, rates, 0, range(len(cf.bushings[0])))


def _interaction_forces(cf, qq, rates, kind: int, items) -> np.ndarray:
    """The generalized forces of the interactions ``items`` of ``kind`` (0 bushings, 1 pairs)
    alone at (qq, rates), system-sized."""
    all_states(qq, rates, cf.index, cf.reference, *cf._states)
    pos, rot, vel, omega, ep = cf._states
    out, nodes, q_item = np.zeros(len(qq)), np.zeros(2, dtype=np.int64), np.zeros((2, 7))
    for item in items:
        interaction(kind, item, nodes, pos, rot, vel, omega, ep, cf.bushings, cf.pairs, cf.terrain,
                    np.zeros((0, 1)), q_item)
        for a in range(2):
            out[cf.index[nodes[a]]:cf.index[nodes[a]] + 7] += q_item[a]
    return out


def _spun_sprockets(mbs, model, q: np.ndarray, angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """``q`` with both sprockets turned by ``angle_rad`` about their own spin axis (body y), and
    the derivative of that turn's coordinates by the angle (e (x) (0, 0, 1/2, 0) in the Euler
    parameters)."""
    q, tangent = q.copy(), np.zeros(len(q))
    reference = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
    half = 0.5 * angle_rad
    for tm in model.tracks.values():
        i = mbs.GetNodeODE2Index(int(tm.wheel_nodes["sprocket"]))
        e = reference[i + 3:i + 7] + q[i + 3:i + 7]
        spun = np.array([e[0] * np.cos(half) - e[2] * np.sin(half), e[1] * np.cos(half) - e[3] * np.sin(half),
                         e[2] * np.cos(half) + e[0] * np.sin(half), e[3] * np.cos(half) + e[1] * np.sin(half)])
        q[i + 3:i + 7] = spun - reference[i + 3:i + 7]
        tangent[i + 3:i + 7] = 0.5 * np.array([-spun[2], -spun[3], spun[0], spun[1]])
    return q, tangent


def test_sprocket_stick_is_a_spring_on_the_pitch_line(physical_system):
    """The physical profile's stick drive (sprocket_drive = "pitch_stick") at the built belt,
    at rest: the contact manager sticks every element in a sprocket pair where it is (d = 0).
    The elements centred under the sprockets pressed 0.1 mm into them, the sprocket turned by
    phi = 1e-5 rad against its belt moves each loaded element's stuck point by the arc of the
    pitch line, d = phi (R + h/2 - 0.1 mm) within 1 % (measured 4e-11: the points were re-placed
    on the pitch line at the pressed state), and the change of the sprockets' stored energy (the
    stick springs; the cylinder's line load does not change with the spin) is minus the work of
    the sprocket pairs' forces along the turn within 1e-6 (central differences, h = 1e-7 rad;
    measured 4e-10: within the cap the law is a linear spring; the unloaded elements have no cap
    and no force). Turned by 1e-3 rad, the return map leaves every stuck element's spring within
    its cap mu N."""
    from bunker_exudyn.model.belt_interactions import STICK_FLAG, pair_kinematics, stick_displacement, stick_state
    from bunker_exudyn.model.compiled_forces import EN_SPROCKET_STORED, SPROCKET_LAW_ROW
    from bunker_exudyn.physics.roller_contact import LAW_DRIVE_MU, LAW_DRIVE_STICK, LAW_SURFACE_SAG
    sc, mbs, model, _q, q_t = physical_system
    cf = model.compiled_forces
    assert cf.sticking
    rest = np.zeros_like(q_t)
    q = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial)).copy()
    _residual(mbs, model, q, rest)  # the manager sets the pairs and sticks the sprocket's elements
    items = [i for i in range(int(cf.pairs[0][0])) if cf.pairs[4][i] == SPROCKET_LAW_ROW]
    law = cf.pairs[5][SPROCKET_LAW_ROW]
    # the built belt lies a few millimetres off the sprocket's circle (the belt tightens onto it
    # in the settling): press the elements centred under the sprocket 0.1 mm into it
    indent = 1e-4
    all_states(q, rest, cf.index, cf.reference, *cf._states)
    pos, rot, vel, omega, _ep = cf._states
    for item in items:
        ke, kw = cf.pairs[1][item], cf.pairs[2][item]
        dx, _dy, dz = pair_kinematics(ke, kw, pos, rot, vel, omega, cf.pairs, item)[:3]
        if abs(dx) < 1e-3:
            q[cf.index[ke]:cf.index[ke] + 3] += (dz + law[LAW_SURFACE_SAG] - law[0] + indent) * rot[ke][:, 2]
    _residual(mbs, model, q, rest)
    stuck = cf.sprocket_stick[:, STICK_FLAG] == 1.0
    assert len(items) >= 6 and stuck.sum() == len(items)
    pitch = law[0] + 0.5 * model.params.belt.thickness_m - indent
    phi = 1e-5
    spun, tangent = _spun_sprockets(mbs, model, q, phi)
    all_states(spun, rest, cf.index, cf.reference, *cf._states)
    pos, rot, vel, omega, _ep = cf._states
    loaded = 0
    for item in items:
        ke, kw = cf.pairs[1][item], cf.pairs[2][item]
        d, normal = stick_state(ke, kw, pos, rot, vel, omega, cf.pairs, item)
        assert d == stick_displacement(ke, kw, pos, rot, cf.pairs)
        if normal > 10.0:
            loaded += 1
            assert abs(d) == pytest.approx(phi * pitch, rel=0.01)
    assert loaded >= 4
    h = 1e-7
    change = (cf.energy(_spun_sprockets(mbs, model, q, phi + h)[0], rest)[EN_SPROCKET_STORED]
              - cf.energy(_spun_sprockets(mbs, model, q, phi - h)[0], rest)[EN_SPROCKET_STORED])
    work = -2.0 * h * _interaction_forces(cf, spun, rest, 1, items) @ tangent
    assert work > 0.0  # the turn loads the springs
    assert change == pytest.approx(work, rel=1e-6), (change, work)
    # a larger turn: the return map slides the stuck points of the elements beyond their cap
    wide, _ = _spun_sprockets(mbs, model, q, 1e-3)
    cf.update_sprocket_stick(wide, rest)
    all_states(wide, rest, cf.index, cf.reference, *cf._states)
    capped = 0
    for item in items:
        ke, kw = cf.pairs[1][item], cf.pairs[2][item]
        d, normal = stick_state(ke, kw, pos, rot, vel, omega, cf.pairs, item)
        # (1e-9 N: the round-off of d, ~1e-17 m on positions of ~1 m, times k_t ~ 3e6 N/m)
        assert law[LAW_DRIVE_STICK] * abs(d) <= law[LAW_DRIVE_MU] * normal * (1.0 + 1e-9) + 1e-9
        capped += law[LAW_DRIVE_STICK] * 1e-3 * pitch > law[LAW_DRIVE_MU] * normal
    assert capped >= 1


def test_potential_bushing_is_conservative_where_the_connector_is_not(physical_system):
    """The physical profile's potential bushing law (belt.bushing_kinematics = "potential") at a
    perturbed state (every bushing stretched, sheared and bent in 3-D), at rest, moved along
    random directions of every node (positions and rotations in 3-D): E(q + h v) - E(q - h v) =
    -2 h Q(q) . v within 1e-5 of the work (central differences, h = 1e-6 on |v| = 1e-3;
    measured 4e-8 - 8e-7, the directions' first-order tangency to the perturbed Euler
    parameters). The connector law (Exudyn's RigidBodySpringDamper kinematics) at the same state
    and along the same directions misses by more than 3e-4 (measured 8e-4 - 4.5e-3), each time
    1000x the potential law's or more: the books' error of docs/modelling.md."""
    from bunker_exudyn.model.compiled_forces import EN_BUSHING_STORED
    sc, mbs, model, q, q_t = physical_system
    cf = model.compiled_forces
    assert (cf.bushings[9] == 1.0).all()
    rest = np.zeros_like(q_t)
    q = q.copy()
    rng = np.random.default_rng(40)

    def direction():
        v = np.zeros(len(q))
        all_states(q, rest, cf.index, cf.reference, *cf._states)
        for k, e in zip(cf.index, cf._states[4]):
            v[k:k + 3] = rng.normal(0.0, 1.0, 3)
            half = 0.5 * rng.normal(0.0, 1.0, 3)  # a rotation about a random world axis
            v[k + 3] = -half @ e[1:]
            v[k + 4:k + 7] = e[0] * half + np.cross(half, e[1:])
        return v * 1e-3 / np.linalg.norm(v)

    def mismatch(v, h=1e-6):
        change = cf.energy(q + h * v, rest)[EN_BUSHING_STORED] - cf.energy(q - h * v, rest)[EN_BUSHING_STORED]
        work = -2.0 * h * _bushing_forces(cf, q, rest) @ v
        return abs(change - work) / abs(work)

    directions = [direction() for _ in range(3)]
    potential = [mismatch(v) for v in directions]
    assert max(potential) <= 1e-5, potential
    kinematics = cf.bushings[9]
    try:
        kinematics[:] = 0.0
        connector = [mismatch(v) for v in directions]
    finally:
        kinematics[:] = 1.0
    assert min(connector) > 3e-4, connector


def _check_jacobian(mbs, model, q, q_t, after_contacts=None, whole_tolerance: float = 1e-6) -> None:
    """The check of :func:`test_object_jacobian_equals_central_differences_of_its_forces` on one
    system and state (``after_contacts``: called once the contacts are set)."""
    _residual(mbs, model, q, q_t)  # sets the contacts
    if after_contacts is not None:
        after_contacts()
    # the shear law has a kink at zero shear displacement (tau ~ |j|), where the manager has
    # just put the anchors of new contact points: move every anchor 10 um away from it (as
    # after some slip), so that central and forward differences have the same limit
    anchors = model.all_points.state.anchor_m
    anchors += np.random.default_rng(2).normal(0.0, 1e-5, anchors.shape)
    cf = model.compiled_forces
    n = len(cf.nodes) * 7
    factor_q, factor_v = 1.0, 1000.0
    triplets = cf.jacobian_triplets(q, q_t, factor_q, factor_v)
    got = np.zeros((n, n))
    np.add.at(got, (triplets[:, 0].astype(int), triplets[:, 1].astype(int)), triplets[:, 2])

    def forces(qq, vv):
        out = np.zeros(n)
        belt_forces(qq, vv, cf.index, cf.reference, *cf._states, cf.bushings, cf.pairs, cf.terrain, out)
        return out

    want = np.zeros((n, n))
    h = 1e-7
    for k in range(len(cf.nodes)):
        for c in range(7):
            i = cf.index[k] + c
            column = np.zeros(n)
            for vector, factor in ((q, factor_q), (q_t, factor_v)):
                keep = vector[i]
                vector[i] = keep + h
                plus = forces(q, q_t)
                vector[i] = keep - h
                minus = forces(q, q_t)
                vector[i] = keep
                column -= factor * (plus - minus) / (2 * h)
            want[:, 7 * k + c] = column
    assert np.abs(got - want).max() <= whole_tolerance * np.abs(want).max()
    floor = 1e-7 * np.abs(want).max()
    excess = np.abs(got - want).max(axis=0) - (1e-4 * np.abs(want).max(axis=0) + floor)
    assert excess.max() <= 0.0, excess.max()


def test_contact_kernel_equals_the_numpy_rules(systems):
    """The compiled contact kernel of the manager (track_contact_state) against the same rules
    written with numpy: wheel centres relative to the elements' inner faces, the pairs that can
    touch, the world positions of the terrain points and the heights under them (1e-15 m:
    the same operations)."""
    from bunker_exudyn.model.contact_manager import RigidNodeReader
    from bunker_exudyn.model.track_geometry import WHEEL_NAMES
    built, q, q_t = systems
    sc, mbs, model = built["compiled"]
    _residual(mbs, model, q, q_t)
    manager = ContactManager(model)
    q_now = np.asarray(mbs.systemData.GetODE2Coordinates())
    for side, tm in model.tracks.items():
        got = manager._state(q_now, side, tm)
        pos, rot = RigidNodeReader(mbs, tm.element_nodes).read(mbs)
        wheels = RigidNodeReader(mbs, [tm.wheel_nodes[w] for w in WHEEL_NAMES]).read(mbs)[0]
        face = pos + model.inner_face_offset_m * rot[:, :, 2]
        d = np.einsum("nji,knj->kni", rot, wheels[:, None, :] - face[None, :, :])
        want = ((d[..., 2] > 0.0) & (d[..., 2] < manager.radii[:, None] + manager.gap_margin_m)
                & (np.abs(d[..., 0]) < 0.5 * tm.element_length_m + manager.x_margin_m) & (np.abs(d[..., 1]) < 0.1))
        world = tm.points.world(pos, rot)
        np.testing.assert_allclose(got["d"], d, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(got["want"], want)
        np.testing.assert_allclose(got["world"], world, rtol=0, atol=1e-15)
        np.testing.assert_allclose(got["heights"], model.terrain.heights(world[:, 0], world[:, 1]), rtol=0, atol=1e-15)
        assert want.sum() > 5


# ------------------------------------------------------------------------------------------
# where the authors' pair law acts on the element (RollerContact.force_point)
# ------------------------------------------------------------------------------------------
def _pair_moments(mbs, model, q, q_t, shift_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Per active pair, with the anchors set at (q, q_t) and the wheels then moved by
    ``shift_m`` along world x (as within a step): the total moment about the world origin of
    the forces and torques the pair applies to its element and its wheel [N m], and the wheel
    centre's offset from the element's anchor, world axes [m]. A torque is read back from the
    Euler-parameter forces Q_e = G(e)^T m_local (G G^T = 4 I for unit e)."""
    _residual(mbs, model, q, q_t)  # the contact manager sets the pairs and their anchors
    cf = model.compiled_forces
    q = q.copy()
    for k in cf.nodes[len(cf.nodes) - sum(len(tm.wheel_object_nodes) for tm in model.tracks.values()):]:
        q[mbs.GetNodeODE2Index(int(k))] += shift_m
    all_states(q, q_t, cf.index, cf.reference, *cf._states)
    pos, rot, vel, omega, ep = cf._states
    moments, offsets = [], []
    nodes, q_item = np.zeros(2, dtype=np.int64), np.zeros((2, 7))
    for item in range(int(cf.pairs[0][0])):
        interaction(1, item, nodes, pos, rot, vel, omega, ep, cf.bushings, cf.pairs, cf.terrain,
                    np.zeros((0, OUTPUT_COLUMNS)), q_item)
        total = np.zeros(3)
        for a, k in enumerate(nodes):
            e = ep[k]
            g = 2.0 * np.array([[-e[1], e[0], e[3], -e[2]], [-e[2], -e[3], e[0], e[1]], [-e[3], e[2], -e[1], e[0]]])
            torque = rot[k] @ (0.25 * g @ q_item[a, 3:])
            total += np.cross(pos[k], q_item[a, :3]) + torque
        moments.append(total)
        ke, kw = nodes
        offsets.append(pos[kw] - (pos[ke] + rot[ke] @ cf.pairs[3][item]))
    return np.array(moments), np.array(offsets)


def test_pair_force_under_the_wheel_centre_balances_the_moments(systems):
    """With ``force_point = "wheel_centre"`` each pair applies -F to its element under the wheel
    centre and +F at the wheel centre: the pair's forces and torques have no resultant moment
    (angular momentum is conserved; 1e-9 N m: rounding of forces ~1e3 N on levers ~1 m, measured
    1e-11). With the step's anchor (the default, bit-identical to before issue 30) the moment
    left is that of the force on the lever from the anchor to the wheel centre, u x F, once the
    wheel has moved over the element since the anchor was set (here 1 mm, as in a step at
    0.5 m/s)."""
    built, q, q_t = systems
    params = load_vehicle().replace_values({"roller_contact.force_point": "wheel_centre"})
    drive = rest_inputs(1.0).filtered(params.drive.speed_filter_cutoff_Hz)
    sc, mbs, model = build_model(params, load_terrain("linoleum"), drive, ELEMENTS, Pose(ground_clearance_m=-5e-4))
    centred, _ = _pair_moments(mbs, model, q.copy(), q_t.copy(), 1e-3)
    anchored, offsets = _pair_moments(*built["compiled"][1:], q.copy(), q_t.copy(), 1e-3)
    assert len(centred) > 20 and len(centred) == len(anchored)
    assert np.abs(offsets[:, 0]).min() > 0.9e-3  # the wheels moved 1 mm off their anchors
    assert np.abs(centred).max() <= 1e-9, np.abs(centred).max()  # rounding of ~1e3 N x 1 m
    assert np.abs(anchored).max() > 1e-3
