"""The ``physical`` profile's belt-terrain law against independent truth (issue 31).

* the normal force is minus the gradient of the stored energy: an element dragged around a closed
  path on a tilted elastic surface does no net work (the authors' law, vertical sinkage with the
  force along the element's normal, does);
* grouser traction on the tip plane plus side shear: the thrust of a belt run at 100 % slip stays
  below the Mohr-Coulomb strength of the shear areas and matches Bekker's closed form, on two soils
  (the authors' face law exceeds the strength);
* the shear as an elastic-plastic soil (Janosi hardening, stiff unloading): a plate loaded down a
  10 deg slope holds (no creep), where the slip-velocity law creeps at millimetres per second;
* the face forces' onset: continuous in the sinkage (the 1 mm rule is a step);
* bulldozing on a soil with cohesion against Rankine's passive force.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain, InclinedPlane
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.physics import closed_form, laws
from bunker_exudyn.physics.belt import grouser_layout
from bunker_exudyn.physics.contact_points import ContactPoint, PointState
from bunker_exudyn.params.surface import NO_PLANES
from bunker_exudyn.physics.element_contact import (
    OUTPUT_COLUMNS, OUT_POWER_NORMAL, OUT_POWER_NORMAL_DAMPING, TerrainTables, element_contact_points,
    element_ground_wrench)
from bunker_exudyn.physics.shear_anchors import plastic_shear_return, update_anchors
from bunker_exudyn.physics.kinematics import xyz_rotation
from bunker_exudyn.studies.runs.rig import plate_contact_points
from bunker_exudyn.studies.runs.rig_grouser import grouser_thrust

STILL = (0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def authors():
    return load_vehicle()


@pytest.fixture(scope="module")
def physical():
    return load_vehicle().with_profile("physical")


def _flat_points() -> list[ContactPoint]:
    """Four flat points at the corners of a 0.1 x 0.06 m face, no edges (no bulldozing), the belt's
    rubber stiffness under each."""
    k_r = 2.0e9
    return [ContactPoint((x, y, -0.006), 1.5e-3, k_r, False, 0, 0, False, False, 0.012, 0.05, 0.03)
            for x in (0.05, -0.05) for y in (0.03, -0.03)]


def _loop(gc, points, terrain, samples: int = 2400, moving: bool = False) -> dict[str, np.ndarray]:
    """The element law along a closed path of the element's centre and attitude (parameter u, one
    loop in 2 pi s): per sample the power of its wrench, its absolute value, the points' normal
    power and normal damping power [W]; ``moving``: the element's velocities enter the law
    (damping, shear), else it is evaluated at rest (no damping, no shear)."""
    u_samples = np.linspace(0.0, 2.0 * math.pi, samples, endpoint=False)
    h = 1e-6

    def pose(u: float) -> tuple[np.ndarray, np.ndarray]:
        c = np.array([0.03 * math.cos(u), 0.02 * math.sin(u), 0.0])
        c[2] = terrain.height(c[0], c[1]) - 0.004 + 0.0015 * math.sin(2.0 * u)
        return c, xyz_rotation(0.03 * math.sin(u), 0.02 * math.cos(u), 0.1 * math.sin(u + 0.3))

    state = PointState(np.zeros((len(points), 3)), np.zeros(len(points), dtype=bool))
    columns = np.zeros((len(points), OUTPUT_COLUMNS))
    rows = {name: np.empty(samples) for name in ("power", "scale", "normal", "damping")}
    for k, u in enumerate(u_samples):
        c, r = pose(u)
        (cp, rp), (cm, rm) = pose(u + h), pose(u - h)
        velocity = (cp - cm) / (2.0 * h)
        spin = (rp - rm) / (2.0 * h) @ r.T  # [omega]x, world
        omega = np.array([spin[2, 1], spin[0, 2], spin[1, 0]])
        w = np.array(element_ground_wrench(c, r, velocity if moving else STILL, omega if moving else STILL, points,
                                           terrain, gc, state, None, 0.15, columns=columns))
        rows["power"][k] = w[:3] @ velocity + w[3:] @ omega
        rows["scale"][k] = abs(w[:3] @ velocity) + abs(w[3:] @ omega)
        rows["normal"][k] = columns[:, OUT_POWER_NORMAL].sum()
        rows["damping"][k] = columns[:, OUT_POWER_NORMAL_DAMPING].sum()
    return rows


def _loop_work(gc, points, terrain, samples: int = 2400) -> tuple[float, float]:
    """Net and absolute work of the element law's wrench (at rest: no damping, no shear) over a closed
    path of the element's centre and attitude. [J]"""
    rows, dt = _loop(gc, points, terrain, samples), 2.0 * math.pi / samples
    return float(rows["power"].sum() * dt), float(rows["scale"].sum() * dt)


def test_the_surface_normal_law_is_a_potential_on_a_tilted_plane(authors, physical):
    terrain = InclinedPlane(load_soil("sandy_loam_paper"), longitudinal_slope_deg=12.0, side_slope_deg=-7.0)
    net, done = _loop_work(physical.ground_contact, _flat_points(), terrain)
    assert done > 1.0  # the path does work: about 10 J in and out
    # 1e-6 of the work done: the trapezoid rule on a smooth periodic path converges exponentially
    assert abs(net) <= 1e-6 * done
    net_authors, done_authors = _loop_work(authors.ground_contact, _flat_points(), terrain)
    assert abs(net_authors) > 1e-3 * done_authors  # vertical sinkage, force along the element: no potential


@pytest.mark.parametrize("soil", ["linoleum", "sandy_loam_paper"])
def test_the_normal_damping_power_is_what_the_potential_law_loses(physical, authors, soil):
    """Issue 31: moving around the closed path, the potential law's normal force loses exactly its
    damping's power, the column the energy account books directly: the loop integral of the
    normal power plus the damping power vanishes to 1e-3 of the damping's loss (measured: 4e-9 on
    the sandy loam; 6e-5 on the floor, 1e-11 of the normal work there, unchanged at twice the
    samples), and the damping power is never negative. For the authors' law (vertical sinkage,
    force along the element's normal) the same sum is far from zero (43 J on the floor against a
    loss of 6e-4 J): its elastic part has no potential."""
    terrain = InclinedPlane(load_soil(soil), longitudinal_slope_deg=12.0, side_slope_deg=-7.0)
    dt = 2.0 * math.pi / 2400
    rows = _loop(physical.ground_contact, _flat_points(), terrain, moving=True)
    done = float(np.abs(rows["normal"]).sum() * dt)
    lost = float(rows["damping"].sum() * dt)
    assert done > 1.0 and lost > 1e-8 * done  # the path works the contact, and its damping takes some
    assert rows["damping"].min() >= 0.0
    assert abs(float(rows["normal"].sum() * dt) + lost) <= 1e-3 * lost
    rows = _loop(authors.ground_contact, _flat_points(), terrain, moving=True)
    assert abs(float((rows["normal"] + rows["damping"]).sum() * dt)) > 0.3 * float(rows["damping"].sum() * dt)


@pytest.mark.parametrize("soil", ["sandy_loam_paper", "sandy_loam_michigan"])
def test_grouser_thrust_at_full_slip_is_bounded_by_mohr_coulomb(soil, authors, physical):
    tip = grouser_thrust(soil, vehicle=physical)
    assert tip.grouser_traction == "tip_plane" and tip.tip_depth_m > tip.grouser_height_m  # grousers sunk
    assert tip.normal_load_N == pytest.approx(883.0, rel=1e-9)
    assert tip.thrust_N <= tip.mohr_coulomb_capacity_N
    # 5 %: the bound; measured +0.5 to +1.0 % (point sampling of Janosi's curve along the run)
    assert tip.thrust_N == pytest.approx(tip.closed_form_N, rel=0.05)
    faces = grouser_thrust(soil, vehicle=authors)
    assert faces.thrust_N > 1.1 * faces.mohr_coulomb_capacity_N  # the face law counts the soil twice


def _slope_creep(gc, soil_name: str, load_N: float = 400.0, slope_deg: float = 10.0, seconds: float = 5.0,
                 dt: float = 0.01) -> float:
    """Quasi-static creep of a plate (0.15 x 0.6 m) loaded by a block of weight ``load_N`` on a slope:
    each step finds the downhill speed v at which the law's shear balances the downhill weight with
    the shear anchors of the step before (implicit Euler, the contact manager's anchor update between
    steps); returns v over the last second [m/s]."""
    alpha = math.radians(slope_deg)
    terrain = InclinedPlane(load_soil(soil_name), longitudinal_slope_deg=slope_deg)
    points = plate_contact_points(0.15, 0.6, 13, 2.0e9)
    rot = np.array([[math.cos(alpha), 0.0, -math.sin(alpha)], [0.0, 1.0, 0.0], [math.sin(alpha), 0.0, math.cos(alpha)]])
    along, normal = rot[:, 0], rot[:, 2]
    local = np.array([pt.position_m for pt in points])
    state = PointState(np.zeros((len(points), 3)), np.zeros(len(points), dtype=bool))

    def wrench(u: float, depth: float, v: float) -> np.ndarray:
        centre = along * u - normal * depth  # the plate face 'depth' below the slope, 'u' up it
        return np.array(element_ground_wrench(centre, rot, along * v, STILL, points, terrain, gc, state, None, 0.15))

    depth = brentq(lambda d: wrench(0.0, d, 0.0)[:3] @ normal - load_N * math.cos(alpha), 1e-6, 0.2, xtol=1e-14)
    u, speeds = 0.0, []
    world = lambda: along * u - normal * depth + local @ rot.T  # noqa: E731
    state.plastic_slip_m = np.zeros(len(points))
    update_anchors(state, world(), np.ones(len(points)))
    tables = TerrainTables.of(terrain, 0.15)
    for _ in range(int(round(seconds / dt))):
        def balance(v: float) -> float:  # uphill shear minus the downhill weight, at u + v dt
            return wrench(u + v * dt, depth, v)[:3] @ along - load_N * math.sin(alpha)
        v = 0.0 if balance(0.0) >= 0.0 else brentq(balance, -20.0, 0.0, xtol=1e-12)
        u += v * dt
        speeds.append(v)
        if gc.shear_direction == "displacement":  # the contact manager's return map
            plastic_shear_return(tables.surface, NO_PLANES, tables.soils, world(), rot[None], np.zeros(len(points),
                                 dtype=np.int64), state.in_contact.copy(), state.anchor_m, state.plastic_slip_m,
                                 gc.shear_unloading_ratio)
        update_anchors(state, world(), np.ones(len(points)))
    return float(np.mean(speeds[-int(round(1.0 / dt)):]))


@pytest.mark.parametrize("soil", ["sandy_loam_paper", "linoleum"])
def test_a_plate_parked_on_a_10_deg_slope_holds_with_the_elastic_plastic_shear(soil, authors, physical):
    held = _slope_creep(physical.ground_contact, soil)
    assert abs(held) < 1e-4  # the bound: 0.1 mm/s after 5 s
    creep = _slope_creep(authors.ground_contact, soil)
    # slip-velocity direction: shear ~ v / 1 cm/s at low slip, the block creeps at mm/s
    assert creep < -1e-3


def test_elastic_plastic_shear_follows_janosi_then_unloads_stiffly():
    """The hardening law: first loading is Janosi's curve; the return map keeps the force and moves
    the excess into plastic slip; unloading runs down the elastic line R tau_max / K; a reversal
    yields at the hardened strength; the stored elastic displacement stays below K / R."""
    K, R = 0.025, 10.0
    g = laws.hardening_shear_mobilisation
    for e in (1e-4, 0.01, 0.05):
        assert g(e, 0.0, K, R) == pytest.approx(1.0 - math.exp(-e / K), rel=1e-12)
    e, kappa = laws.plastic_return(0.05, 0.0, K, R)
    assert g(e, kappa, K, R) == pytest.approx(g(0.05, 0.0, K, R), rel=1e-12)  # no jump at the update
    assert e <= K / R and kappa == pytest.approx(0.05 - e)
    assert g(0.5 * e, kappa, K, R) == pytest.approx(0.5 * g(e, kappa, K, R))  # elastic unloading
    assert laws.plastic_return(0.5 * e, kappa, K, R) == (0.5 * e, kappa)  # nothing flows on the line
    # loading on from the return follows Janosi's curve in the accumulated slip
    assert g(e + 0.01, kappa, K, R) == pytest.approx(1.0 - math.exp(-(0.06) / K), rel=1e-9)
    # the anchor moves along j by the plastic part; a new contact starts with no plastic slip
    state = PointState(np.zeros((2, 3)), np.array([True, False]), plastic_slip_m=np.array([0.0, 0.3]))
    world = np.array([[0.05, 0.0, -0.01], [0.5, 0.5, 0.0]])
    tables = TerrainTables.of(FlatTerrain(load_soil("sandy_loam_paper")), 0.15)
    plastic_shear_return(tables.surface, NO_PLANES, tables.soils, world, np.eye(3)[None], np.zeros(2, dtype=np.int64),
                         np.array([True, False]), state.anchor_m, state.plastic_slip_m, R)
    np.testing.assert_allclose(state.anchor_m[0], [0.05 - e, 0.0, 0.0], atol=1e-15)  # the normal offset kept
    assert state.plastic_slip_m[0] == pytest.approx(kappa)
    update_anchors(state, world, np.ones(2))
    np.testing.assert_allclose(state.anchor_m[1], world[1])
    assert state.plastic_slip_m[1] == 0.0


def test_the_shear_anchor_survives_a_lift_between_road_wheels(physical):
    """With ``shear_reset_height_m`` a point that lifts less than that keeps its anchor and plastic
    slip (j accumulates along the whole contact); higher it resets; the counts are returned."""
    height = physical.ground_contact.shear_reset_height_m
    assert height == pytest.approx(0.005)
    state = PointState(np.zeros((3, 3)), np.zeros(3, dtype=bool), plastic_slip_m=np.zeros(3))
    world = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    assert update_anchors(state, world, np.full(3, 1e-3), height) == (3, 0)  # all touch down
    state.plastic_slip_m[:] = 0.01
    moved = world + np.array([0.02, 0.0, 0.0])
    lift = np.array([1e-3, -2e-3, -8e-3])  # in contact, 2 mm up, 8 mm up
    assert update_anchors(state, moved, lift, height) == (0, 1)
    assert state.in_contact.tolist() == [True, True, False]
    assert update_anchors(state, moved, np.full(3, 1e-3), height) == (1, 0)  # the 8 mm one touches down anew
    np.testing.assert_allclose(state.anchor_m[:2], world[:2])  # j kept: 2 cm since the first touchdown
    np.testing.assert_allclose(state.anchor_m[2], moved[2])
    assert state.plastic_slip_m.tolist() == [0.01, 0.01, 0.0]
    # the authors' reset: any lift clears the anchor
    assert update_anchors(state, moved, lift, 0.0) == (0, 2)


def test_face_forces_come_on_smoothly_with_the_ramp(authors, physical):
    terrain = FlatTerrain(load_soil("sandy_loam_michigan"))  # c = 4.83 kPa: bulldozing 2 c h sqrt(N_phi)
    belt = physical.belt
    sections = grouser_layout(belt, 114)  # every third element between two grousers
    plain = next(s for s in sections if not s.has_grouser)
    points = element_contact_points(plain, belt, belt.length_m / 114, physical.ground_contact.transversal_parts,
                                    "unconfined")  # the face forces' onset, on the free rubber column
    face_z = points[0].position_m[2]

    def lateral(vehicle, depth):
        """Lateral force of the element, its face ``depth`` deep, sliding sideways at 0.3 m/s."""
        state = PointState(np.zeros((len(points), 3)), np.zeros(len(points), dtype=bool))
        return element_ground_wrench((0.0, 0.0, -face_z - depth), np.eye(3), (0.0, 0.3, 0.0), STILL, points, terrain,
                                     vehicle.ground_contact, state, None, belt.width_m)[1]

    depths = np.linspace(0.5e-3, 1.6e-3, 221)  # the soil sinkage crosses the 1 mm rule
    jump = {name: np.max(np.abs(np.diff([lateral(v, d) for d in depths])))
            for name, v in (("authors", authors), ("physical", physical))}
    assert jump["authors"] > 0.05  # the rule's step: ~0.12 N of bulldozing at once (N)
    assert jump["physical"] < 5e-3  # the ramp: 5 um of sinkage change it by about 1 mN
    assert laws.face_onset_weight(0.0, 1e-3) == 0.0 and laws.face_onset_weight(2e-3, 1e-3) == 1.0
    assert laws.face_onset_weight(0.5e-3, 1e-3) == pytest.approx(0.5)


def test_bulldozing_with_cohesion_is_rankine_passive_force(physical):
    soil = load_soil("sandy_loam_michigan")
    assert soil.cohesion_Pa > 4000.0
    terrain = FlatTerrain(soil)
    length = 0.05
    edge = [ContactPoint((0.0, 0.0, 0.0), 0.15 * length, math.inf, False, 0, 1, False, False, 0.012, length, 0.15)]
    state = PointState(np.zeros((1, 3)), np.zeros(1, dtype=bool))
    depth = 0.008
    w = element_ground_wrench((0.0, 0.0, -depth), np.eye(3), (0.0, 0.5, 0.0), STILL, edge, terrain,
                              physical.ground_contact, state, None, 0.15)
    rankine = closed_form.rankine_passive_force_per_width(depth, soil.specific_weight_N_per_m3, soil.cohesion_Pa,
                                                          math.radians(soil.friction_angle_deg)) * length
    assert rankine > 5.0  # the cohesion's share: ~7 N on this 5 cm edge (c = 0 gives ~0.07 N)
    assert -w[1] == pytest.approx(rankine, rel=1e-3)  # tanh(1000 x 0.5) = 1 to 1e-3


def test_the_rubber_under_a_point_compresses_as_a_bonded_block(authors, physical):
    """Gent and Lindley's bonded block (physics.belt.ground_rubber_stiffness). The authors' profile
    keeps the free column E / t bit for bit; the physical one stiffens each block by its shape,
    never below the free column and never above the bulk modulus; the stiffness is the belt's, not
    the discretisation's (the same at every element count)."""
    from bunker_exudyn.physics.belt import bonded_block_modulus, ground_rubber_stiffness

    belt = authors.belt
    h, hg, E = belt.thickness_m, belt.grouser_height_m, belt.youngs_modulus_Pa
    assert authors.ground_contact.rubber_compression == "unconfined"
    assert physical.ground_contact.rubber_compression == "bonded_block"
    assert ground_rubber_stiffness(belt, "unconfined") == (E / (0.5 * h), E / (0.5 * h + hg))
    # the limits of the law: a thin slab (S -> 0) is the free column (with the bulk compliance in
    # series), a wide one is the bulk modulus
    bulk, beta = belt.bulk_modulus_Pa, belt.compression_shape_coefficient
    assert bonded_block_modulus(E, 0.0, beta, bulk) == pytest.approx(E * bulk / (E + bulk), rel=1e-12)
    assert bonded_block_modulus(E, 1.0e4, beta, bulk) == pytest.approx(bulk, rel=1e-3)
    # by hand, the vehicle file's block (14.6 x 150 mm grouser bar, 12.5 mm high, on the 6 mm
    # half belt; the flat belt 44 mm between two grousers): S = l w / (2 (l + w) t)
    s_bar = 0.0146 * 0.15 / (2 * (0.0146 + 0.15) * 0.0125)
    s_under = 0.0146 * 0.15 / (2 * (0.0146 + 0.15) * 0.006)
    s_flat = 0.044 * 0.15 / (2 * (0.044 + 0.15) * 0.006)

    def e_c(s):
        return 1.0 / (1.0 / (E * (1.0 + beta * s * s)) + 1.0 / bulk)

    flat, tip = ground_rubber_stiffness(physical.belt, "bonded_block")
    assert flat == pytest.approx(e_c(s_flat) / 0.006, rel=1e-9)
    assert tip == pytest.approx(1.0 / (0.0125 / e_c(s_bar) + 0.006 / e_c(s_under)), rel=1e-9)
    assert 1.4 < tip / (E / (0.5 * h + hg)) < 1.6 and 8.0 < flat / (E / (0.5 * h)) < 10.0
    gc = physical.ground_contact
    for n in (40, 80, 114):
        sections = grouser_layout(physical.belt, n)
        stiffness = {(pt.is_grouser, pt.rubber_stiffness_Pa_per_m)
                     for s in sections for pt in element_contact_points(s, physical.belt, physical.belt.length_m / n,
                                                                        gc.transversal_parts, gc.rubber_compression)}
        assert stiffness == {(False, flat), (True, tip)}, n
