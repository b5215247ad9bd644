"""The laws of the ``physical`` model profile against closed forms (issue 29).

* the profile itself: data with a source per value, applied before user overrides, recorded;
* rubber hysteresis of the belt bending (physics.belt): a chain of rigid elements pulled around a
  drum loses (pi/4) eta EI V / R^2, independent of the element count;
* the wheels' cylinder-against-face law (physics.cylinder_contact): the static load of the
  Winkler layer, rolling resistance (pi/4) eta k_w g^2, a line load that flows smoothly from
  element to element (no component at V / l_e), the same law compiled and in Python;
* the sprocket's friction drive at the pitch line: torque = tangential force x pitch radius.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bunker_exudyn.jit import uncompiled
from bunker_exudyn.params.profiles import MODEL_PROFILES, ProfileError, load_profile
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.physics.belt import (
    WRAP_BENDING, bushing_stiffness, chord_shortening, element_modal_masses, hysteresis_anchor, hysteresis_stiffness)
from bunker_exudyn.physics.belt import surface_height, surface_shape, wrapped_surface
from bunker_exudyn.physics.cylinder_contact import cylinder_line_load, cylinder_wrench, face_overlap, wheel_belt_wrench
from bunker_exudyn.physics.roller_contact import (
    LAW_DRIVE_STICK, LAW_HALF_LENGTH, LAW_SURFACE_CURVATURE, LAW_SURFACE_SAG, law_vector, roller_contact_law,
    stick_friction_force, stick_return)

WHEELS = ("sprocket", "idler_1", "idler_2", "support_roller", "road_wheel")


@pytest.fixture(scope="module")
def physical():
    return load_vehicle().with_profile("physical")


def _law(params, wheel: str, elements: int = 80, **changes) -> np.ndarray:
    law = law_vector(roller_contact_law(getattr(params.wheels, wheel), params.belt, params.roller_contact,
                                        params.belt.length_m / elements, wheel == "sprocket"))
    for index, value in changes.items():
        law[int(index)] = value
    return law


# ------------------------------------------------------------------------------------------
# the profile as data
# ------------------------------------------------------------------------------------------
def test_every_profile_value_has_a_source_and_authors_changes_nothing():
    assert MODEL_PROFILES[0] == "authors"
    assert load_profile("authors").overrides == {}
    prof = load_profile("physical")
    assert prof.overrides and set(prof.sources) == set(prof.overrides)
    assert all(len(s) > 20 for s in prof.sources.values())
    base = load_vehicle()
    assert base.with_profile("authors") == base


def test_physical_profile_sets_the_laws_and_user_overrides_win(physical):
    assert physical.profile == "physical"
    assert physical.belt.bushing_damping == "hysteretic"
    assert physical.roller_contact.contact_model == "cylinder"
    assert physical.roller_contact.sprocket_drive == "pitch_stick"
    assert physical.wheels.road_wheel.bearing_drag_torque_N_m > 0.0
    user = physical.replace_values({"belt.bushing_loss_factor": 0.2})
    assert user.belt.bushing_loss_factor == 0.2 and user.profile == "physical"
    with pytest.raises(ProfileError, match="not one of authors, physical"):
        load_vehicle().with_profile("fysical")


# ------------------------------------------------------------------------------------------
# belt bending as rubber hysteresis
# ------------------------------------------------------------------------------------------
def test_hysteresis_branch_loses_pi_eta_k_a2_per_harmonic_cycle():
    """A harmonic deformation of amplitude A through the branch's reversal rule, integrated as
    the work of K u + H (u - u_r) between two reversals at -A two cycles apart (the same state
    at both ends): pi eta K A^2 per cycle (the loss factor's definition), to the time step's
    rounding of the reversal (0.2 % at 2000 steps per cycle)."""
    k, eta, amp = 50.0, 0.15, 0.02
    h = hysteresis_stiffness(k, eta)
    t = np.linspace(0.0, 3.0, 6001)  # three cycles of 1 s; reversals at -A at 0.75 and 2.75 s
    u = amp * np.sin(2.0 * math.pi * t)
    rate = np.gradient(u, t)
    anchor, work = 0.0, 0.0
    for i in range(1, len(t)):
        if 0.75 < t[i] <= 2.75:
            force = k * u[i] + h * (u[i] - anchor)  # the branch within the step: a linear spring
            force_old = k * u[i - 1] + h * (u[i - 1] - anchor)
            work += 0.5 * (force + force_old) * (u[i] - u[i - 1])
        anchor = hysteresis_anchor(u[i], rate[i], anchor)
    assert work == pytest.approx(2.0 * math.pi * eta * k * amp ** 2, rel=2e-3)


def _drum_bending_loss_W(params, elements: int, radius_m: float, speed_m_per_s: float, wrap_rad: float) -> float:
    """Mean power the wrapping-bending terms of the belt's bushings take while a chain of rigid
    elements (hinges on the pitch line, element length of ``elements`` per track) runs at speed
    V from a straight, around a drum of radius R by ``wrap_rad`` and off along the tangent.
    Kinematics exact (every hinge on the path, each element along its chord), the bushing law
    of the profile (K u + H (u - u_r), the anchors moved by the reversal rule between steps, as
    the model does). [W]"""
    le = params.belt.length_m / elements
    law = bushing_stiffness(params.belt, le)
    k, hyst = law.stiffness[WRAP_BENDING], law.hysteresis[WRAP_BENDING]
    arc = radius_m * wrap_rad

    def point(s: np.ndarray) -> np.ndarray:  # the path: straight (s < 0), arc, tangent
        s = np.asarray(s, dtype=float)
        phi = np.clip(s, 0.0, arc) / radius_m
        x = np.where(s < 0.0, s, radius_m * np.sin(phi))
        y = np.where(s < 0.0, 0.0, radius_m * (1.0 - np.cos(phi)))
        beyond = np.maximum(s - arc, 0.0)
        return np.stack([x + beyond * np.cos(wrap_rad), y + beyond * np.sin(wrap_rad)], axis=-1)

    duration = 10.0 * le / speed_m_per_s  # ten element passes
    # hinge arc positions at t = 0: the chain's ends stay on the straights all the time
    hinges = np.arange(-16, int(arc / le) + 8) * le
    steps = 4000
    dt = duration / steps
    anchors = np.zeros(len(hinges) - 2)
    angles_old = None
    work = 0.0
    for i in range(steps + 1):
        p = point(hinges + speed_m_per_s * i * dt)
        chord = np.diff(p, axis=0)
        heading = np.unwrap(np.arctan2(chord[:, 1], chord[:, 0]))
        angles = np.diff(heading)  # relative rotation of neighbouring elements [rad]
        if angles_old is not None:
            force = k * angles + hyst * (angles - anchors)
            force_old = k * angles_old + hyst * (angles_old - anchors)
            work += float(np.sum(0.5 * (force + force_old) * (angles - angles_old)))
            rates = (angles - angles_old) / dt
            anchors = np.array([hysteresis_anchor(a, r, b) for a, r, b in zip(angles, rates, anchors)])
        angles_old = angles
    # the stored elastic parts return to the same values after whole element passes
    return work / duration


@pytest.mark.parametrize("elements", (76, 152))
def test_belt_around_a_drum_loses_the_hysteresis_closed_form_at_two_element_counts(physical, elements):
    """(pi/4) eta EI V / R^2 (every section runs 0 -> 1/R -> 0 once; the closed form of
    physics.belt.hysteresis_stiffness), EI = E b h^3 / 12 of the belt. Tolerance 5 % (the
    issue's): the chain bends at its hinges by the chord angle 2 asin(l / 2R), (l/R)^2 / 12 more
    than l / R (0.7 % at N = 76, R = 0.1 m)."""
    belt = physical.belt
    ei = belt.youngs_modulus_Pa * belt.width_m * belt.thickness_m ** 3 / 12.0
    radius, speed = 0.1, 0.86
    want = 0.25 * math.pi * belt.bushing_loss_factor * ei * speed / radius ** 2
    got = _drum_bending_loss_W(physical, elements, radius, speed, 0.5 * math.pi)
    assert got == pytest.approx(want, rel=0.05)


def test_hysteretic_law_has_hysteresis_on_bending_and_modal_damping_on_every_term(physical):
    """Hysteresis H = pi eta K / 4 on the wrapping bending only; every term gets zeta = eta / 2
    on its own element mode (D = eta sqrt(K m), not proportional to K)."""
    le = physical.belt.length_m / 80
    law = bushing_stiffness(physical.belt, le)
    masses = element_modal_masses(physical.belt, le)
    eta = physical.belt.bushing_loss_factor
    for c in range(6):
        if c == WRAP_BENDING:
            assert law.hysteresis[c] == pytest.approx(0.25 * math.pi * eta * law.stiffness[c], rel=1e-12)
        else:
            assert law.hysteresis[c] == 0.0
        zeta = law.damping[c] / (2.0 * math.sqrt(law.stiffness[c] * masses[c]))
        assert zeta == pytest.approx(eta / 2.0, rel=1e-12)


# ------------------------------------------------------------------------------------------
# cylinder against the element's face
# ------------------------------------------------------------------------------------------
def _segment_area(radius: float, dz: float) -> float:
    """Area of the circle's segment below the chord at distance dz from the centre. [m^2]"""
    return radius ** 2 * math.acos(dz / radius) - dz * math.sqrt(radius ** 2 - dz ** 2)


@pytest.mark.parametrize("wheel", WHEELS)
def test_static_load_is_the_winkler_layer_over_the_overlap(physical, wheel):
    """At rest F_z = k_w x (area of the circle's segment below the face), on a face long enough
    to hold the whole overlap: 1e-6 (6-point Gauss on a near-parabola), no tangential force."""
    law = _law(physical, wheel)
    law[LAW_HALF_LENGTH] = 0.05
    radius, k_w = law[0], _winkler(physical, wheel)
    for depth in (1e-5, 2e-4, 1e-3):
        f_x, f_z, x_c, energy, length = cylinder_line_load(0.0, radius - depth, 0.0, 0.0, law)
        assert f_z == pytest.approx(k_w * _segment_area(radius, radius - depth), rel=1e-6)
        assert abs(f_x) < 1e-9 * f_z and abs(x_c) < 1e-12
        assert length == pytest.approx(2.0 * math.sqrt(radius ** 2 - (radius - depth) ** 2), rel=1e-12)


def _winkler(params, wheel: str) -> float:
    w = getattr(params.wheels, wheel)
    return params.belt.youngs_modulus_Pa * w.contact_width_m / (0.5 * params.belt.thickness_m)


@pytest.mark.parametrize("wheel", ("road_wheel", "idler_1", "support_roller"))
def test_rolling_resistance_is_the_hysteresis_closed_form(physical, wheel):
    """A wheel rolling at constant depth g over the face: F_r = (pi/4) eta k_w g^2 against the
    motion. Tolerance 5 %: near the bottom of the overlap the indentation rate falls below the
    law's smoothing rate (hysteresis_rate_m_per_s, 2 cm/s), where the loss is rounded off
    (measured 1.8 % low for the road wheel, 3.7 % for idler 1 of the larger radius)."""
    law = _law(physical, wheel)
    law[LAW_HALF_LENGTH] = 0.05
    radius, k_w, eta = law[0], _winkler(physical, wheel), physical.belt.bushing_loss_factor
    g, speed = 8e-4, 0.86
    f_x, *_ = cylinder_line_load(0.0, radius - g, speed, 0.0, law)  # the centre moves along +x over the face
    assert -f_x == pytest.approx(0.25 * math.pi * eta * k_w * g ** 2, rel=0.05)
    f_x0, *_ = cylinder_line_load(0.0, radius - g, 0.0, 0.0, law)
    assert abs(f_x0) < 1e-9  # no resistance at rest


def _load_over_a_polygon(law: np.ndarray, length: float, kink_rad: float, depth: float,
                         samples: int = 200) -> np.ndarray:
    """Radial load on a wheel rolling at constant depth over a polygon of rigid elements of
    length ``length`` that meet at hinges kinked by ``kink_rad`` (the belt bent around a drum:
    vertices on a circle of radius l / (2 sin(alpha/2))), sampled over one element pitch; each
    element takes the law at the wheel centre in its own frame. ``depth``: into the middle of a
    face. [N]"""
    rho = length / (2.0 * math.sin(0.5 * kink_rad))
    centre_radius = rho * math.cos(0.5 * kink_rad) + law[0] - depth
    out = np.empty(samples)
    for i, s in enumerate(np.linspace(0.0, 1.0, samples, endpoint=False)):
        theta = (s - 0.5) * kink_rad
        wheel = centre_radius * np.array([math.sin(theta), math.cos(theta)])
        total = 0.0
        for j in range(-3, 4):
            c = j * kink_rad
            normal, tangent = np.array([math.sin(c), math.cos(c)]), np.array([math.cos(c), -math.sin(c)])
            d = wheel - rho * math.cos(0.5 * kink_rad) * normal
            f = wheel_belt_wrench(d @ tangent, 0.0, d @ normal, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, law, 0.0)
            total += (f[0] * tangent + f[2] * normal) @ wheel / np.linalg.norm(wheel)
        out[i] = total
    return out


def test_road_wheel_line_load_has_no_element_passing_jump(physical, params):
    """A road wheel at constant depth (0.6 mm, about its static overlap) rolling over the
    elements of an 80-element belt that bends by 1 deg at each hinge.

    Cylinder law: the load's component at V / l_e is below 5 % of its mean (the issue's bound;
    measured 4.1 %) and its higher harmonics below 0.5 % (0.12 %): the load flows smoothly from
    element to element. What is left at V / l_e is the polygon's own geometry (its vertices
    stand l alpha / 8 = 0.06 mm proud of the faces), which falls as l^2 with the element count.
    The authors' point law, which loads the element under the centre, jumps at every hinge: its
    peak-to-peak variation is above 20 % (27 %), against the cylinder's 8 %."""
    le = physical.belt.length_m / 80
    measured = {}
    for name, params_ in (("cylinder", physical), ("authors", params)):
        loads = _load_over_a_polygon(_law(params_, "road_wheel"), le, math.radians(1.0), 6e-4)
        spectrum = 2.0 * np.abs(np.fft.rfft(loads)) / len(loads) / loads.mean()
        measured[name] = (spectrum[1], spectrum[2:6].max(), np.ptp(loads) / loads.mean())
    first, higher, spread = measured["cylinder"]
    assert first < 0.05 and higher < 0.005 and spread < 0.10, measured
    assert measured["authors"][2] > 0.20, measured


def test_cylinder_law_compiled_equals_its_python_definition(physical):
    """Random states around contact for every wheel (overlap to 2 mm, misalignment, slip and
    indentation rates across the smoothing), 1e-12 of max(1, |wrench|): the same operations."""
    python_law = uncompiled(cylinder_wrench)
    rng = np.random.default_rng(29)
    touching = 0
    for wheel in WHEELS:
        law = _law(physical, wheel)
        for _ in range(300):
            d = (rng.normal(0, 0.01), rng.normal(0, 3e-3), law[0] - abs(rng.normal(0, 1e-3)))
            v = tuple(rng.normal(0, 0.05, 3) * rng.choice([0.0, 0.1, 1.0, 10.0]))
            w = tuple(rng.normal(0, 1.0, 3))
            axis = tuple(np.array([0.0, 1.0, 0.0]) + rng.normal(0, 0.02, 3))
            law[LAW_SURFACE_CURVATURE], law[LAW_SURFACE_SAG] = (
                (0.0, 0.0) if rng.uniform() < 0.5 else (rng.uniform(-5.0, 1.0 / law[0]), rng.uniform(-1e-4, 1.2e-3)))
            stick = rng.normal(0.0, 2e-4) if law[LAW_DRIVE_STICK] > 0.0 else 0.0
            got = np.array(cylinder_wrench(*d, *v, *w, *axis, law, stick))
            want = np.array(python_law(*d, *v, *w, *axis, law, stick))
            assert np.abs(got - want).max() <= 1e-12 * max(1.0, np.abs(want).max())
            touching += abs(want[2]) > 0
    assert touching > 1000


def _wrapped_element(radius: float, thickness: float, length: float) -> tuple[float, float, float]:
    """An element of a belt wrapped uniformly on a wheel of radius R with the continuous
    geometry: its hinges on the pitch circle r_p = R + h/2, each element's arc between them as
    long as the element, l (its chord shortened, ``chord_shortening``): (bend at each hinge
    theta = l / r_p [rad], the wheel centre's height over the flat inner face d_z = r_p cos(theta
    / 2) - h/2 [m], r_p [m])."""
    pitch = radius + 0.5 * thickness
    bend = length / pitch
    return bend, pitch * math.cos(0.5 * bend) - 0.5 * thickness, pitch


@pytest.mark.parametrize("elements", [76, 152])
def test_the_continuous_surfaces_of_a_wrapped_belt_lie_on_its_circles(physical, elements):
    """A belt wrapped uniformly around each wheel (``_wrapped_element``). The rigid element's
    flat inner face cuts into the wheel by about l^2 / (8 r_p) in the middle (1.2-2.7 mm at 76
    elements, 0.3-0.7 mm at 152) and its flat outer face stands as far inside the wrap's outer
    circle r_p + h/2. The surfaces of ``surface_shape`` and ``surface_height`` (circular arcs)
    lie on those circles along the whole element, within 1e-6 of the flat faces' error (they are
    the circles; the rest is rounding); a straight run (no bends) keeps the flat faces."""
    h = physical.belt.thickness_m
    le = physical.belt.length_m / elements
    for wheel in ("sprocket", "idler_1", "idler_2", "support_roller", "road_wheel"):
        radius = getattr(physical.wheels, wheel).radius_m
        bend, dz, pitch = _wrapped_element(radius, h, le)
        flat_error = pitch - pitch * math.cos(0.5 * bend)
        inner = surface_shape(bend, bend, le, 0.5 * h)
        outer = surface_shape(bend, bend, le, -0.5 * h)
        centre_z_outer = pitch * math.cos(0.5 * bend) + 0.5 * h  # the wrap's centre over the flat outer face
        for x in np.linspace(-0.5 * le, 0.5 * le, 11):
            g, _slope = face_overlap(x, 0.0, dz, radius, float(inner[0]), float(inner[1]))
            assert abs(g) < 1e-6 * flat_error, (wheel, x, g, flat_error)
            z_out = surface_height(x, float(outer[0]), float(outer[1]))  # over the flat outer face, inwards
            distance = math.hypot(x, centre_z_outer - z_out)
            assert abs(distance - (pitch + 0.5 * h)) < 1e-6 * flat_error, (wheel, x, distance)
        assert face_overlap(0.0, 0.0, dz, radius, 0.0, 0.0)[0] == pytest.approx(flat_error, rel=1e-9)
    straight = surface_shape(0.0, 0.0, le, 0.5 * h)
    assert straight[0] == 0.0 and straight[1] == 0.0


@pytest.mark.parametrize("elements", [76, 152])
def test_shortened_chords_wrap_the_belt_length_the_arc_holds(physical, elements):
    """A polygon belt on the pitch circle of each wheel, every hinge chord shortened by
    ``chord_shortening`` of the bend it makes (solved for the bend by fixed point): the pitch
    circle's arc between two hinges is the element length l within 1 % of the rigid chord's
    error l theta^2 / 24 (measured below 0.1 %: O(theta^4)); without the shortening the arc is
    longer by that error (0.03-0.6 mm per element)."""
    le = physical.belt.length_m / elements
    for wheel in ("sprocket", "idler_1", "idler_2", "support_roller", "road_wheel"):
        pitch = getattr(physical.wheels, wheel).radius_m + 0.5 * physical.belt.thickness_m
        rigid = 2.0 * math.asin(0.5 * le / pitch)
        error = pitch * rigid - le
        bend = rigid
        for _ in range(20):
            bend = 2.0 * math.asin(0.5 * (le - float(chord_shortening(bend, le))) / pitch)
        assert error > 0.9 * le * rigid ** 2 / 24.0
        assert abs(pitch * bend - le) < 0.01 * error, (wheel, pitch * bend - le, error)


def test_a_wheel_on_the_continuous_inner_surface_takes_the_whole_wrap(physical):
    """A wheel pressed 0.15 mm into a belt element wrapped on it (the wheel law's surface of the
    continuous wrap geometry, ``wrapped_surface``): the overlap covers the whole face and the
    load is k_w g l within 0.5 % (the surface is the wheel's circle but for the clamp of its
    curvature, MAX_CURVATURE_FRACTION: 1.2 um at the face's ends against g); on the flat face only
    its middle carries, with more than three times the load (the chord cuts in). Only wheels the belt wraps get the surface, and only
    with the continuous geometry."""
    h = physical.belt.thickness_m
    for wheel in ("sprocket", "idler_1"):
        flat_law = _law(physical, wheel)
        radius, k_w = flat_law[0], _winkler(physical, wheel)
        le = 2.0 * flat_law[LAW_HALF_LENGTH]
        w = getattr(physical.wheels, wheel)
        law = law_vector(roller_contact_law(w, physical.belt, physical.roller_contact, le, wheel == "sprocket",
                                            wrapped=True))
        assert (law[LAW_SURFACE_CURVATURE], law[LAW_SURFACE_SAG]) == wrapped_surface(radius, h, le)
        assert flat_law[LAW_SURFACE_CURVATURE] == 0.0 and flat_law[LAW_SURFACE_SAG] == 0.0  # not wrapped
        _bend, dz, _pitch = _wrapped_element(radius, h, le)
        g = 1.5e-4
        bent = cylinder_line_load(0.0, dz - g, 0.0, 0.0, law)
        flat = cylinder_line_load(0.0, dz - g, 0.0, 0.0, flat_law)
        assert bent[4] == pytest.approx(le, rel=1e-9)
        assert bent[1] == pytest.approx(k_w * g * le, rel=0.005)
        assert flat[1] > 3.0 * bent[1]
    polygon = dataclasses.replace(physical, belt=dataclasses.replace(physical.belt, wrap_geometry="polygon"))
    law = law_vector(roller_contact_law(physical.wheels.sprocket, polygon.belt, polygon.roller_contact, 0.03, True,
                                        wrapped=True))
    assert law[LAW_SURFACE_CURVATURE] == 0.0 and law[LAW_SURFACE_SAG] == 0.0


# ------------------------------------------------------------------------------------------
# the sprocket's drive at the pitch line
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("drive", ["pitch_friction", "pitch_stick"])
def test_sprocket_torque_is_tangential_force_times_pitch_radius(physical, drive):
    """Elements wrapped on the sprocket (overlap 0.1 mm), the sprocket turning faster than the
    belt (the drive slips by 2 cm/s at the pitch line): the torque on the sprocket about its
    centre equals the tangential force on it times the pitch radius R + h/2 (the belt's hinge
    line, 0.0856 m), within 1 % (the issue's bound; the force acts 0.1 mm inside the pitch line,
    0.12 %), on the flat face and on the continuous surface of the wrapped belt (whose pitch
    line is the pitch circle, not the hinge chord 1.1 mm inside it). The authors' viscous grip
    acts at the inner face R = 0.080 m instead. Both friction drives: the slip-rate law, and the
    stick law sliding (its elastic displacement 1 mm, beyond mu N / k_t)."""
    physical = physical.replace_values({"roller_contact.sprocket_drive": drive})
    flat = _law(physical, "sprocket")
    le = 2.0 * flat[LAW_HALF_LENGTH]
    wrapped = law_vector(roller_contact_law(physical.wheels.sprocket, physical.belt, physical.roller_contact, le,
                                            True, wrapped=True))
    stick = 1e-3 if drive == "pitch_stick" else 0.0
    for law in (flat, wrapped):
        radius = law[0]
        pitch = radius + 0.5 * physical.belt.thickness_m
        assert pitch == pytest.approx(0.0856, abs=1e-3)
        depth = 1e-4
        omega = 10.0
        # wheel centre against the element: d = (0, 0, R - s - g); the sprocket spins about the
        # element's lateral axis; the element (belt) moves 2 cm/s slower than the pitch line
        belt_speed = omega * pitch - 0.02
        f = wheel_belt_wrench(0.0, 0.0, radius - law[LAW_SURFACE_SAG] - depth, -belt_speed, 0.0, 0.0, 0.0, -omega,
                              0.0, 0.0, 1.0, 0.0, law, stick)
        f_t, torque = f[0], f[4]
        assert abs(f_t) > 0.1 * f[2]  # the drive is engaged (friction, near mu N)
        assert -torque / f_t == pytest.approx(pitch, rel=0.01)


# ------------------------------------------------------------------------------------------
# the profile wherever a run is made
# ------------------------------------------------------------------------------------------
def test_run_options_apply_the_profile_and_its_solver_setting():
    from bunker_exudyn.simulation.options import RunOptions
    from bunker_exudyn.simulation.solver import SolverSettings
    assert RunOptions().solver() == SolverSettings()
    physical = RunOptions(profile="physical", step_s=1e-3)
    assert physical.parameters().vehicle.profile == "physical"
    assert physical.solver().spectral_radius == 0.5 and physical.solver().step_s == 1e-3
    user = RunOptions(profile="physical", overrides=("belt.bushing_loss_factor=0.2",)).parameters().vehicle
    assert user.belt.bushing_loss_factor == 0.2 and user.belt.bushing_damping == "hysteretic"


def test_a_result_gives_back_the_parameters_of_its_profile():
    """params_of(result) rebuilds what the run used from its attributes (profile + overrides);
    a result written before the profiles (no model_profile) is the authors'. Every value
    equal; the parameter hash chains the calls that made the set, so it may differ."""
    from bunker_exudyn.io.results import Result
    from bunker_exudyn.studies.runs.registry import params_of
    run = load_vehicle().with_profile("physical").replace_values({"belt.grouser_height_m": 0.01})
    attrs = {"model_profile": "physical", "vehicle_parameter_overrides": run.overrides_json}
    again = params_of(Result({"time_s": np.zeros(1)}, attrs))
    assert dataclasses.replace(again, sha256=run.sha256) == run
    old = params_of(Result({"time_s": np.zeros(1)}, {"vehicle_parameter_overrides": "{}"}))
    assert old == load_vehicle()


def test_sweeps_take_the_profile_in_base_and_as_a_variable(tmp_path):
    from bunker_exudyn.studies.runs import sweep
    from bunker_exudyn.studies.runs.sweep.runner import build_point_study
    text = ('schema_version = 1\nmetrics = ["steady_yaw_rate"]\n[base]\nstudy = "straight"\nduration_s = 0.5\n'
            'profile = "physical"\n[sampling]\nmethod = "grid"\n[[vary]]\npath = "belt.bushing_loss_factor"\n'
            'values = [0.05, 0.2]\n')
    spec = sweep.load_spec(_write(tmp_path / "a.toml", text))
    study = build_point_study(spec.base, spec.points[1])
    assert study.params.profile == "physical" and study.params.belt.bushing_loss_factor == 0.2
    assert study.solver.spectral_radius == 0.5
    varied = text.replace('profile = "physical"\n', "").replace(
        'path = "belt.bushing_loss_factor"\nvalues = [0.05, 0.2]', 'path = "profile"\nvalues = ["authors", "physical"]')
    spec = sweep.load_spec(_write(tmp_path / "b.toml", varied))
    assert [build_point_study(spec.base, p).params.profile for p in spec.points] == ["authors", "physical"]
    with pytest.raises(sweep.SweepError, match="profile.*one of authors, physical"):
        sweep.load_spec(_write(tmp_path / "c.toml", text.replace('profile = "physical"', 'profile = "fysical"')))


def _write(path, text: str):
    path.write_text(text)
    return path


def test_interfaces_refuse_a_bad_profile_in_one_line():
    from bunker_exudyn.simulation.stepping import Simulation
    with pytest.raises(ValueError, match="one of authors, physical"):
        Simulation.create(profile="fysical")
    gym_env = pytest.importorskip("bunker_exudyn.interfaces.gym_env")
    with pytest.raises(ValueError, match="full model only"):
        gym_env.BunkerEnv(model="reduced", profile="physical")


def test_stick_drive_holds_a_load_as_a_spring_and_slides_at_mu_n():
    """The stick law (sprocket_drive = "pitch_stick"): within mu N the rubber's spring -k_t d
    (a held load does not creep), mu N against the displacement beyond it, nothing without a
    normal load; the return map between steps leaves d at the cap and the force unchanged
    (exactly: the same number)."""
    k, mu, normal = 1.5e6, 0.8, 200.0
    assert stick_friction_force(1e-5, normal, k, mu) == pytest.approx(-15.0, rel=1e-12)
    assert stick_friction_force(-1e-3, normal, k, mu) == pytest.approx(mu * normal, rel=1e-12)
    assert stick_friction_force(1e-3, 0.0, k, mu) == 0.0
    for d in (-1e-3, -1e-5, 0.0, 2e-5, 5e-4):
        slid = stick_return(d, normal, k, mu)
        assert stick_friction_force(slid, normal, k, mu) == stick_friction_force(d, normal, k, mu)
        assert abs(slid) <= mu * normal / k * (1.0 + 1e-12)
        assert slid == d or abs(slid) < abs(d)
    assert stick_return(1e-3, 0.0, k, mu) == 0.0


def test_stick_stiffness_is_the_inner_rubber_in_shear(physical):
    """k_t = G_r A / t: the inner rubber (t = h/2) sheared over the element's face (the sprocket's
    contact width times l_e), G_r = E_r / (2 (1 + nu_r)); the sprocket's law only, and only with
    the cylinder contact (the authors' point law has no face to stick)."""
    params = physical.replace_values({"roller_contact.sprocket_drive": "pitch_stick"})
    b, sprocket = params.belt, params.wheels.sprocket
    area = sprocket.contact_width_m * b.length_m / 80
    assert _law(params, "sprocket")[LAW_DRIVE_STICK] == pytest.approx(
        b.youngs_modulus_Pa / (2.0 * (1.0 + b.poisson_ratio)) * area / (0.5 * b.thickness_m), rel=1e-12)
    assert all(_law(params, wheel)[LAW_DRIVE_STICK] == 0.0 for wheel in WHEELS if wheel != "sprocket")
    assert _law(physical.replace_values({"roller_contact.sprocket_drive": "pitch_friction"}), "sprocket")[
        LAW_DRIVE_STICK] == 0.0
    with pytest.raises(ValueError, match="needs roller_contact.contact_model = 'cylinder'"):
        _law(params.replace_values({"roller_contact.contact_model": "authors"}), "sprocket")
