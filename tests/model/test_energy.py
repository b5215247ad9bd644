"""The energy account's pieces (src/bunker_exudyn/simulation/energy.py) against independent truths:

* the kinetic energy of every rigid body equals Exudyn's own ``KineticEnergy`` body output, the
  gravitational energy sum m g z of the centres of mass from Exudyn's body positions;
* the power the compiled object reports per mechanism sums to its generalized forces times the
  coordinate rates (the work rate of the forces the solve uses);
* each stored-energy function is the potential of its static law (central differences);
* the energy summary of a closed-form run (constant power at constant speed).

States: the vehicle (N = 40) 0.5 mm into the floor, nodes perturbed, as in
tests/model/test_compiled_forces.py.
"""
from __future__ import annotations

import exudyn as exu
import numpy as np
import pytest

from bunker_exudyn.model.compiled_forces import (
    EN_BULLDOZING_POWER, EN_BUSHING_POWER, EN_BUSHING_VISCOUS, EN_GROUSER_POWER, EN_PAIR_POWER, EN_TERRAIN_NORMAL_POWER,
    EN_TERRAIN_SHEAR_POWER)
from bunker_exudyn.model.contact_manager import ContactManager
from bunker_exudyn.simulation.energy import MECHANISMS, RigidBodies, energy_summary, stop_stored_energy
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.runner import build_model
from bunker_exudyn.simulation.study import rest_inputs
from bunker_exudyn.physics import laws
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.physics.roller_contact import LAW_SURFACE_SAG, law_vector, roller_contact_law
from bunker_exudyn.model.vehicle import Pose, make_stop_user_function
from bunker_exudyn.physics.cylinder_contact import wheel_belt_stored_energy, wheel_belt_wrench
from perturbed_state import perturbed_state  # tests/perturbed_state.py

OVT = exu.OutputVariableType


@pytest.fixture(scope="module", params=["authors", "physical"])
def system(request):
    """The vehicle on the floor (compiled path), 0.5 mm deep, at a perturbed state with random
    velocities, contacts set by the manager; both model profiles."""
    params = load_vehicle().with_profile(request.param)
    drive = rest_inputs(1.0).filtered(params.drive.speed_filter_cutoff_Hz)
    sc, mbs, model = build_model(params, load_terrain("linoleum"), drive, 40, Pose(ground_clearance_m=-5e-4))
    q, q_t = perturbed_state(mbs, np.random.default_rng(4))
    sd = mbs.systemData
    sd.SetODE2Coordinates(q)
    sd.SetODE2Coordinates_t(q_t)
    model.compiled_forces.bind(mbs)
    ContactManager(model).update(mbs)
    return mbs, model, q, q_t


def test_kinetic_and_gravitational_energy_equal_exudyns(system):
    """1e-12 relative: the same formula (reference-point form of ObjectRigidBody) in another
    order; z of every centre of mass from Exudyn's body output at the centre of mass."""
    mbs, model, q, q_t = system
    bodies = RigidBodies.of(mbs)
    kinetic, gravitational = bodies.energies(q, q_t, 9.81)
    want_kinetic = want_gravitational = 0.0
    for o in range(mbs.systemData.NumberOfObjects()):
        obj = mbs.GetObject(o)
        if obj["objectType"] == "RigidBody":
            want_kinetic += mbs.GetObjectOutputBody(o, OVT.KineticEnergy, [0.0, 0.0, 0.0])
            z = mbs.GetObjectOutputBody(o, OVT.Position, list(obj["centerOfMass"]))[2]
            want_gravitational += obj["mass"] * 9.81 * z
    assert len(bodies.mass) == 2 * (40 + 8 + 6) + 1
    assert bodies.mass.sum() == pytest.approx(model.total_mass_kg, rel=1e-12)
    assert kinetic == pytest.approx(want_kinetic, rel=1e-12)
    assert gravitational == pytest.approx(want_gravitational, rel=1e-12)


def test_mechanism_powers_sum_to_the_objects_forces_times_rates(system):
    """The per-mechanism powers (the terrain split point by point at the points of application)
    add up to Q . q_t of the object's generalized forces: 1e-9 of sum |Q_i q_t,i| (rounding of
    a sum of ~1e4 terms of either sign)."""
    mbs, model, q, q_t = system
    cf = model.compiled_forces
    forces = cf.forces(q, q_t)
    rates = q_t[cf.index[:, None] + np.arange(7)].ravel()
    terms = forces * rates
    out = cf.energy(q, q_t)
    assert cf.pairs[0][0] > 10 and cf.terrain[0][0] > 10
    total = sum(out[k] for k in (EN_BUSHING_POWER, EN_PAIR_POWER, EN_TERRAIN_NORMAL_POWER, EN_TERRAIN_SHEAR_POWER,
                                 EN_BULLDOZING_POWER, EN_GROUSER_POWER))
    assert abs(total - terms.sum()) <= 1e-9 * np.abs(terms).sum()
    assert out[EN_TERRAIN_NORMAL_POWER] != 0.0 and out[EN_TERRAIN_SHEAR_POWER] != 0.0


def test_bushing_viscous_power_is_what_the_dampers_take(system):
    """The viscous sub-account by term equals the power the bushing damping forces do on the
    bodies: the bushings' power with the damping as it is minus the same with D = 0, through the
    generalized forces (add_wrench), not the D u'^2 formula. 1e-9 of the bushings' |power|."""
    mbs, model, q, q_t = system
    cf = model.compiled_forces
    out = cf.energy(q, q_t)
    viscous = out[EN_BUSHING_VISCOUS:EN_BUSHING_VISCOUS + 6]
    damping = cf.bushings[5]
    kept = damping.copy()
    try:
        damping[:] = 0.0
        undamped = cf.energy(q, q_t)
    finally:
        damping[:] = kept
    assert np.all(viscous >= 0.0) and viscous.sum() > 0.0
    took = undamped[EN_BUSHING_POWER] - out[EN_BUSHING_POWER]
    assert took == pytest.approx(viscous.sum(), rel=1e-9)
    np.testing.assert_array_equal(undamped[EN_BUSHING_VISCOUS:EN_BUSHING_VISCOUS + 6], 0.0)


@pytest.mark.parametrize("k_soil, n, k_rubber", [(2.0e6, 0.7, 8.0e7), (5.0e5, 1.0, 8.0e7), (3.0e7, 1.4, 8.0e7),
                                                 (1.0e10, 1.0, 8.33e8)])
def test_terrain_stored_energy_is_the_potential_of_the_static_pressure(k_soil, n, k_rubber):
    """d e / d s = p_s of the static series law (untilted element), central differences with a
    step of 1e-4 s: 1e-6 relative (truncation ~ (step)^2 e''' / 6). Soft soils and the rigid
    floor's penalty set (k_c = 0, k_phi = 1e10, n = 1)."""
    def energy(s: float) -> float:
        dz, dl, _ = laws.series_sinkage_split(s, k_soil, n, k_rubber, 1.0)
        return laws.series_stored_energy_per_area(dz, dl, k_soil, n)

    for s in (1e-4, 1e-3, 5e-3, 2e-2):
        step = 1e-4 * s
        slope = (energy(s + step) - energy(s - step)) / (2.0 * step)
        assert slope == pytest.approx(laws.series_sinkage_split(s, k_soil, n, k_rubber, 1.0)[2], rel=1e-6)


@pytest.mark.parametrize("profile, axes, deltas, step_factor", [
    ("authors", (2,), (1e-5, 1e-4, 1e-3, 3e-3), 1e-3), ("physical", (2, 0), (1e-4, 1e-3), 1e-4)])
def test_wheel_energy_is_the_potential_of_its_static_load(params, profile, axes, deltas, step_factor):
    """-dE/d(d_z) equals the static normal force of the wheel law (aligned wheel, no lateral
    offset, no motion), and for the physical profile's cylinder law also -dE/d(d_x) its
    along-belt force (a potential of the centre's position; the authors' window is not), across
    the authors' smoothing window in d_z and d_x, and with the cylinder across the face's end
    (where the face's part of the overlap changes with d_x), on the flat face and, for the
    cylinder, on the continuous inner surface of a belt wrapped on the wheel (``wrapped=True``). Central
    differences, 1e-6 relative (the quadratures are exact to ~1e-10 there)."""
    vehicle = params.with_profile(profile)
    le = vehicle.belt.length_m / 80
    for wheel in ("sprocket", "road_wheel"):
        law = roller_contact_law(getattr(vehicle.wheels, wheel), vehicle.belt, vehicle.roller_contact, le,
                                 wheel == "sprocket")
        vector = law_vector(law)
        wrapped = law_vector(roller_contact_law(getattr(vehicle.wheels, wheel), vehicle.belt, vehicle.roller_contact,
                                                le, wheel == "sprocket", wrapped=True))
        vectors = (vector, wrapped) if profile == "physical" else (vector,)
        for dx, vector in [(dx, v) for dx in (0.0, 0.3 * le, 0.5 * le) for v in vectors]:
            for delta in deltas:
                dz, step = law.radius_m - delta - vector[LAW_SURFACE_SAG], step_factor * delta
                f = wheel_belt_wrench(dx, 0.0, dz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, vector, 0.0)
                for axis in axes:
                    plus, minus = [dx, 0.0, dz], [dx, 0.0, dz]
                    plus[axis] += step
                    minus[axis] -= step
                    slope = (wheel_belt_stored_energy(*plus, 0.0, 1.0, 0.0, vector)
                             - wheel_belt_stored_energy(*minus, 0.0, 1.0, 0.0, vector)) / (2.0 * step)
                    assert -slope == pytest.approx(f[axis], rel=1e-6, abs=1e-9 * abs(f[2]))


def test_stop_energy_is_the_potential_of_the_stop_torque(params):
    """d E / d phi = the stop's static torque on both sides of the range (central differences,
    exact for the quadratic energy up to rounding: 1e-6 relative)."""
    s = params.suspension
    limit = np.radians(s.bogie_stop_angle_deg)
    law = make_stop_user_function(limit, s.bogie_stop_stiffness_N_m_per_rad, 0.0)
    for phi in (-limit - 0.02, -limit - 1e-3, 0.0, limit * 0.5, limit + 1e-3, limit + 0.02):
        step = 1e-7
        slope = (stop_stored_energy(phi + step, limit, s.bogie_stop_stiffness_N_m_per_rad)
                 - stop_stored_energy(phi - step, limit, s.bogie_stop_stiffness_N_m_per_rad)) / (2.0 * step)
        assert slope == pytest.approx(law(None, 0.0, 0, phi, 0.0, 0.0, 0.0, 0.0), rel=1e-6, abs=1e-6)


def test_energy_summary_of_a_closed_form_run():
    """A run at constant speed 0.5 m/s (heading 30 deg) with constant drive powers (60 W right,
    40 W left) and constant loss rates: energy per metre = P / V, cost of transport = P / (W V),
    shares = the rates' shares, residual fraction as constructed; the sprockets turn at 6 and
    4 rad/s: mean torque = drive work / rotation = P / omega. Exact up to rounding."""
    t = np.linspace(0.0, 4.0, 401)
    speed, weight = 0.5, 1765.8
    heading = np.radians(30.0)
    rates = dict(zip(MECHANISMS, (40.0, 30.0, 5.0, 15.0, 0.0, 0.0, 0.0, 6.0, 2.0)))
    channels = {"time_s": t, "chassis/velocity_m_per_s": np.tile([speed * np.cos(heading), speed * np.sin(heading), 0.0],
                                                                 (len(t), 1)),
                "energy/drive_work_J": np.column_stack([60.0 * t, 40.0 * t]),
                "energy/drive_power_W": np.tile([60.0, 40.0], (len(t), 1)),
                "energy/balance_residual_J": 2.0 * t,
                "right/sprocket_speed_rad_per_s": np.full_like(t, 6.0), "left/sprocket_speed_rad_per_s": np.full_like(t, 4.0)}
    for name, rate in rates.items():
        channels[f"energy/dissipated_{name}_J"] = rate * t
    mask = t >= 1.0
    out = energy_summary(channels, mask, weight)
    assert out["distance_m"] == pytest.approx(1.5, rel=1e-12)
    assert out["energy_per_metre_J_per_m"] == pytest.approx(100.0 / speed, rel=1e-12)
    assert out["cost_of_transport"] == pytest.approx(100.0 / (weight * speed), rel=1e-12)
    assert out["mean_drive_power_W"] == pytest.approx({"right": 60.0, "left": 40.0, "total": 100.0}, rel=1e-12)
    assert out["peak_drive_power_W"] == pytest.approx({"right": 60.0, "left": 40.0, "total": 100.0}, rel=1e-12)
    assert out["mean_drive_torque_N_m"] == pytest.approx({"right": 10.0, "left": 10.0}, rel=1e-12)
    assert out["dissipation_share"]["belt_bushings"] == pytest.approx(40.0 / 98.0, rel=1e-12)
    assert out["balance_residual_fraction"] == pytest.approx(0.02, rel=1e-12)
    channels["left/sprocket_speed_rad_per_s"] = np.zeros_like(t)  # a sprocket held still: no mean torque
    assert np.isnan(energy_summary(channels, mask, weight)["mean_drive_torque_N_m"]["left"])
