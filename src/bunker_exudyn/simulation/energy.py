"""Energy account of a run: drive work, kinetic and potential energy, dissipation by mechanism.

The account is kept at every solver step (not only at the recorded samples) from the same forces
the implicit solve uses, and closes as

    drive work = (kinetic + potential)(t) - (kinetic + potential)(t0) + sum of the dissipation
                 + balance residual,

where the potential energy is gravity plus every elastic energy stored in the model. What each
term is:

* **drive work** of a side: the integral of the chain torque on the sprocket times the
  sprocket's speed relative to the chassis (the torque the chain transmits, at the state it
  acts on; the chain itself, outside the vehicle, is the motor's side of the account).
* **kinetic energy**: 1/2 m v^2 + m v . (omega x A c) + 1/2 omega_loc . J omega_loc of every rigid
  body (reference-point form of Exudyn's ObjectRigidBody: J about the node, c its centre of
  mass); **gravitational energy** m g z of every centre of mass.
* **dissipation of a mechanism X**: -integral of P_X - (E_X(t) - E_X(t0)), P_X the power of X's
  forces on the bodies and E_X its stored elastic energy, for the belt bushings, the roller-belt
  contacts, the terrain contacts (split into normal: soil and rubber damping; shear and
  friction; bulldozing; grouser traction) and the bogie stops; the wheel bearings' drag torques
  (:class:`~bunker_exudyn.simulation.runner.WheelBearings`) by their power; the suspension spring-dampers
  by their damping power d L'^2 directly (their law is linear); with the potential ground law
  (``ground_contact.normal_direction = "surface"``, the physical profile) the terrain normal's
  loss on soils without memory by its damping power too, (p(s, s') - p(s, 0)) A s' >= 0 (the
  books' difference would add the trapezoid's error on the stiff elastic contact, which then
  shows in the balance residual; on soils with memory the plastic loss keeps the books' form).
  Energy released when the contact
  manager re-places a contact's anchors between steps is booked to that contact's dissipation.
  Approximations, each booked where it stays: the terrain shear (Janosi-Hanamoto on the shear
  displacement since contact began) has no stored-energy term, so the elastic part of a
  sticking shear spring shows as a transient negative shear dissipation and is returned to it;
  the roller contact's stored energy is approximate where its smoothing window varies
  (:func:`~bunker_exudyn.physics.roller_contact.roller_stored_energy`).
* **sub-accounts** (parts of a mechanism above, not added to the sum): the sprockets' part of
  the roller-belt contacts (``energy/dissipated_sprocket_engagement_J``) and the bushings'
  viscous damping by term (``energy/dissipated_belt_bushings_viscous_J``, columns
  :data:`BUSHING_TERMS`, the integral of D_c u'_c^2) and the hysteresis branches' loss
  (``energy/dissipated_belt_hysteresis_J``: the energy a branch holds when it re-anchors at a
  reversal, exact, without quadrature). What ``belt_bushings`` holds beyond the two is the
  books' error on the stiff elastic terms (trapezoidal power against the stored-energy change
  over a step; measured 7 % of the bushings' loss with the authors' belt, straight on the floor,
  docs/energy.md).
* **balance residual**: what the books leave, i.e. the time-integration error of the solver
  (generalized-alpha's numerical damping at spectral radius < 1, the constraint drift of the
  joints) and of the trapezoidal quadrature of the powers at the solver's steps. Measured
  (docs/energy.md): 1-4 % of the drive work while rolling at the default step and tolerance,
  falling with both; 0.2-0.4 % of the released energy in a drop onto the ground
  (tests/integration/test_energy_balance.py).

Exudyn calls of this module: node coordinates (through the compiled object's arrays), connector
outputs and parameters; it needs the compiled force path, which evaluates the belt's energy
terms from its kernels (:func:`bunker_exudyn.model.compiled_forces.belt_energy`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import exudyn as exu
import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.model.compiled_forces import (
    EN_BULLDOZING_POWER, EN_BUSHING_POWER, EN_BUSHING_STORED, EN_GROUSER_POWER, EN_PAIR_POWER,
    EN_BUSHING_VISCOUS, EN_HYSTERESIS_STORED, EN_PAIR_STORED, EN_SPROCKET_POWER, EN_SPROCKET_STORED, EN_TERRAIN_DAMPING_POWER, EN_TERRAIN_MEMORY_POWER,
    EN_TERRAIN_MEMORY_STORED, EN_TERRAIN_NORMAL_POWER, EN_TERRAIN_SHEAR_POWER, EN_TERRAIN_STORED, NODE_COORDINATES)
from bunker_exudyn.model.vehicle import make_stop_user_function, sprocket_state
from bunker_exudyn.params.vehicle import DRIVE_SIDES
from bunker_exudyn.physics.belt import BUSHING_TERMS
from bunker_exudyn.physics.kinematics import ep_local_angular_velocity, ep_rotation

OVT = exu.OutputVariableType

#: Mechanisms of ``energy/dissipated_<mechanism>_J``, in the order of the account's arrays.
MECHANISMS = ("belt_bushings", "roller_belt", "terrain_normal", "terrain_shear", "bulldozing", "grouser_traction",
              "bogie_stops", "suspension_dampers", "wheel_bearings")
#: (power entry, stored-energy entry or -1) of :func:`~bunker_exudyn.model.compiled_forces.belt_energy`
#: for the belt mechanisms (the first six of :data:`MECHANISMS`); the terrain's stored energy
#: belongs to its normal contact.
_BELT_ENTRIES = ((EN_BUSHING_POWER, EN_BUSHING_STORED), (EN_PAIR_POWER, EN_PAIR_STORED),
                 (EN_TERRAIN_NORMAL_POWER, EN_TERRAIN_STORED), (EN_TERRAIN_SHEAR_POWER, -1),
                 (EN_BULLDOZING_POWER, -1), (EN_GROUSER_POWER, -1))
#: A later state time than the last one by more than this is a new step (a step the solver
#: retries after a Newton failure starts again from the same time). [s]
_NEW_STEP_S = 1e-12


@compiled
def body_energies(q, q_t, index, reference, mass, com, inertia, gravity_m_per_s2):
    """(kinetic [J], gravitational [J]) of rigid bodies on Euler-parameter nodes.

    Parameters
    ----------
    q, q_t : ndarray
        System ODE2 coordinates and their rates (Exudyn's current configuration).
    index : ndarray (n,) of int
        First ODE2 coordinate of each body's node.
    reference : ndarray (n, 7)
        Reference coordinates of the nodes (position, Euler parameters).
    mass : ndarray (n,)
        [kg]
    com : ndarray (n, 3)
        Centre of mass relative to the node, body frame. [m]
    inertia : ndarray (n, 6)
        Inertia about the node, body frame, Exudyn's order (J_xx, J_yy, J_zz, J_yz, J_xz, J_xy).
        [kg m^2]
    gravity_m_per_s2 : float
        g, acting along -z. [m/s^2]
    """
    rot = np.empty((3, 3))
    ep = np.empty(4)
    kinetic = potential = 0.0
    for b in range(index.shape[0]):
        i = index[b]
        for c in range(4):
            ep[c] = reference[b, 3 + c] + q[i + 3 + c]
        ep_rotation(ep, rot)
        wx, wy, wz = ep_local_angular_velocity(ep[0], ep[1], ep[2], ep[3], q_t[i + 3], q_t[i + 4], q_t[i + 5],
                                               q_t[i + 6])
        cx, cy, cz = com[b, 0], com[b, 1], com[b, 2]
        # omega_loc x c in body axes, then to world
        lx, ly, lz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx
        vx, vy, vz = q_t[i], q_t[i + 1], q_t[i + 2]
        cross = (vx * (rot[0, 0] * lx + rot[0, 1] * ly + rot[0, 2] * lz)
                 + vy * (rot[1, 0] * lx + rot[1, 1] * ly + rot[1, 2] * lz)
                 + vz * (rot[2, 0] * lx + rot[2, 1] * ly + rot[2, 2] * lz))
        j = inertia[b]
        spin = (j[0] * wx * wx + j[1] * wy * wy + j[2] * wz * wz
                + 2.0 * (j[3] * wy * wz + j[4] * wx * wz + j[5] * wx * wy))
        kinetic += 0.5 * mass[b] * (vx * vx + vy * vy + vz * vz) + mass[b] * cross + 0.5 * spin
        z = reference[b, 2] + q[i + 2] + rot[2, 0] * cx + rot[2, 1] * cy + rot[2, 2] * cz
        potential += mass[b] * gravity_m_per_s2 * z
    return kinetic, potential


@dataclass(frozen=True)
class RigidBodies:
    """Mass data of every rigid body of a system, as the arrays of :func:`body_energies`."""

    index: np.ndarray
    reference: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray

    @classmethod
    def of(cls, mbs) -> "RigidBodies":
        """All ObjectRigidBody items of the assembled ``mbs`` (Euler-parameter nodes)."""
        rows = []
        for o in range(mbs.systemData.NumberOfObjects()):
            obj = mbs.GetObject(o)
            if obj["objectType"] != "RigidBody":
                continue
            node = obj["nodeNumber"]
            if mbs.GetNode(node)["nodeType"] != "RigidBodyEP":
                raise ValueError(f"energy account: body {o} is not on an Euler-parameter node")
            rows.append((mbs.GetNodeODE2Index(node), np.asarray(mbs.GetNodeParameter(node, "referenceCoordinates")),
                         obj["mass"], obj["centerOfMass"], obj["inertia"]))
        reference = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
        index = np.array([r[0] for r in rows], dtype=np.int64)
        return cls(index=index,
                   reference=np.ascontiguousarray(reference[index[:, None] + np.arange(NODE_COORDINATES)]),
                   mass=np.array([r[2] for r in rows], dtype=float),
                   com=np.array([r[3] for r in rows], dtype=float).reshape(-1, 3),
                   inertia=np.array([r[4] for r in rows], dtype=float).reshape(-1, 6))

    def energies(self, q: np.ndarray, q_t: np.ndarray, gravity_m_per_s2: float) -> tuple[float, float]:
        """(kinetic, gravitational) energy at (q, q_t). [J]"""
        return body_energies(q, q_t, self.index, self.reference, self.mass, self.com, self.inertia,
                             float(gravity_m_per_s2))


def stop_stored_energy(angle_rad: float, limit_rad: float, stiffness_N_m_per_rad: float) -> float:
    """Elastic energy of a rotational stop (docs/authors_model.md §3.4) at ``angle_rad``: 1/2 K (|phi| - phi0)^2
    beyond the limit phi0, 0 inside. [J]"""
    beyond = abs(angle_rad) - limit_rad
    return 0.5 * stiffness_N_m_per_rad * beyond * beyond if beyond > 0.0 else 0.0


@dataclass
class _Terms:
    """Powers [W] and stored energies [J] of the mechanisms at one state, and the drive power."""

    power: np.ndarray  # (len(MECHANISMS),); suspension dampers: their damping power (>= 0)
    stored: np.ndarray  # (len(MECHANISMS) + 1,): the mechanisms', then the suspension springs'
    drive_power: np.ndarray  # (2,) right, left
    kinetic: float
    gravitational: float
    # the sprockets' part of the roller-belt power [W] and stored energy [J] (the drive's
    # engagement; a sub-account of roller_belt, not a mechanism of its own)
    sprocket_power: float = 0.0
    sprocket_stored: float = 0.0
    # the power the bushings' viscous damping takes, by term (BUSHING_TERMS; a sub-account of
    # belt_bushings: its rest is the wrapping bending's hysteresis) [W]
    bushing_viscous_power: np.ndarray = field(default_factory=lambda: np.zeros(len(BUSHING_TERMS)))
    # the energy the bushings' hysteresis branches hold (a part of stored[belt_bushings]) [J]
    hysteresis_stored: float = 0.0
    # the terrain's normal contact in parts: the damping power on soils without memory (>= 0)
    # [W], the power [W] and stored energy [J] of the points on soils with memory
    terrain_normal_parts: np.ndarray = field(default_factory=lambda: np.zeros(3))


class EnergyAccount:
    """Keeps the energy books of one running vehicle (see the module docstring).

    Call :meth:`end_of_step` with every state the solver reaches (and the initial one), and
    :meth:`start_of_step` after the contact manager has updated the contact tables for the next
    step; :meth:`channels` gives the result channels at the last state.
    """

    def __init__(self, model, mbs, stops) -> None:
        """``stops``: the run's :class:`~bunker_exudyn.simulation.runner.BogieStops` (which connectors
        are switched on, kept by it once per step)."""
        if model.compiled_forces is None:
            raise ValueError("the energy account needs the compiled force path (SolverSettings.force_path)")
        self.model, self.mbs = model, mbs
        self.forces = model.compiled_forces
        self.bodies = RigidBodies.of(mbs)
        self.gravity = model.params.environment.gravity_m_per_s2
        # the potential ground law (normal along the surface): its normal force is the gradient
        # of the stored energy plus the damping, so the damping's power is its loss, booked
        # directly (>= 0 at every step, as the suspension dampers'); the books' difference would
        # add the quadrature error of the stiff elastic part (kHz on the floor), which goes to
        # the balance residual instead. On soils with memory the plastic loss needs the books.
        self.terrain_direct = model.params.ground_contact.normal_direction == "surface"
        s = model.params.suspension
        self.stop_limit = math.radians(s.bogie_stop_angle_deg)
        self.stop_stiffness = s.bogie_stop_stiffness_N_m_per_rad
        self.stop_law = make_stop_user_function(self.stop_limit, self.stop_stiffness,
                                                s.bogie_stop_damping_N_m_s_per_rad)
        self.stops = stops
        self.bearings = [entry for tm in model.tracks.values() for entry in tm.bearings.values()]
        self.springs = [o for o in range(mbs.systemData.NumberOfObjects())
                        if mbs.GetObject(o)["objectType"] == "ConnectorSpringDamper"]
        self.spring_data = [(mbs.GetObject(o)["stiffness"], mbs.GetObject(o)["damping"],
                             mbs.GetObject(o)["referenceLength"]) for o in self.springs]
        if self.forces.index is None:
            self.forces.bind(mbs)
        n = len(MECHANISMS)
        self.time_s: float | None = None
        self.initial: _Terms | None = None
        self.start: _Terms | None = None
        self.end: _Terms | None = None
        self.dissipated_J = np.zeros(n)
        self.sprocket_dissipated_J = 0.0  # the part of roller_belt the sprockets' engagement takes
        self.bushing_viscous_J = np.zeros(len(BUSHING_TERMS))  # the part of belt_bushings the dampers take
        self.hysteresis_J = 0.0  # the part of belt_bushings the hysteresis branches drop at reversals
        self.drive_work_J = np.zeros(2)
        self._needs_start = False

    # -- evaluation --------------------------------------------------------------------------
    def _belt_terms(self, power: np.ndarray, stored: np.ndarray, viscous: np.ndarray,
                    terrain: np.ndarray) -> tuple[float, float, float]:
        """The compiled object's mechanisms into ``power`` and ``stored``, the bushings' viscous
        power by term into ``viscous`` [W], the terrain normal's parts into ``terrain``
        (:attr:`_Terms.terrain_normal_parts`); returns the sprockets' part of the roller-belt power
        [W] and stored energy [J], and the energy the hysteresis branches hold [J]."""
        sd = self.mbs.systemData
        belt = self.forces.energy(sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t())
        for m, (p_entry, e_entry) in enumerate(_BELT_ENTRIES):
            power[m] = belt[p_entry]
            stored[m] = belt[e_entry] if e_entry >= 0 else 0.0
        viscous[:] = belt[EN_BUSHING_VISCOUS:EN_BUSHING_VISCOUS + len(BUSHING_TERMS)]
        terrain[:] = belt[[EN_TERRAIN_DAMPING_POWER, EN_TERRAIN_MEMORY_POWER, EN_TERRAIN_MEMORY_STORED]]
        return float(belt[EN_SPROCKET_POWER]), float(belt[EN_SPROCKET_STORED]), float(belt[EN_HYSTERESIS_STORED])

    def _bearing_power(self) -> float:
        """Power of the wheel bearings' drag torques on the bodies (<= 0), at the torques set for
        the coming step. [W]"""
        power = 0.0
        for connector, _drag in self.bearings:
            torque = float(self.mbs.GetObjectParameter(connector, "torque"))
            power -= torque * float(self.mbs.GetObjectOutput(connector, OVT.AngularVelocityLocal))
        return power

    def _terms(self) -> _Terms:
        mbs, sd = self.mbs, self.mbs.systemData
        q, q_t = sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t()
        n = len(MECHANISMS)
        power, stored, viscous, terrain = np.zeros(n), np.zeros(n + 1), np.zeros(len(BUSHING_TERMS)), np.zeros(3)
        sprocket_power, sprocket_stored, branches = self._belt_terms(power, stored, viscous, terrain)
        stops = MECHANISMS.index("bogie_stops")
        for stop, active in zip(self.stops.stops, self.stops.active):
            angle = float(mbs.GetObjectOutput(stop, OVT.Rotation))
            rate = float(mbs.GetObjectOutput(stop, OVT.AngularVelocityLocal))
            torque = self.stop_law(mbs, 0.0, stop, angle, rate, 0.0, 0.0, 0.0) if active else 0.0
            power[stops] -= torque * rate  # Exudyn applies +tau to body 0 and -tau to body 1
            stored[stops] += stop_stored_energy(angle, self.stop_limit, self.stop_stiffness) if active else 0.0
        power[MECHANISMS.index("wheel_bearings")] = self._bearing_power()
        dampers = MECHANISMS.index("suspension_dampers")
        for spring, (k, d, length0) in zip(self.springs, self.spring_data):
            length = float(mbs.GetObjectOutput(spring, OVT.Distance))
            rate = float(np.dot(mbs.GetObjectOutput(spring, OVT.Displacement),
                                mbs.GetObjectOutput(spring, OVT.Velocity))) / length
            power[dampers] += d * rate * rate
            stored[n] += 0.5 * k * (length - length0) ** 2
        drive = np.zeros(2)
        rot = np.array(mbs.GetNodeOutput(self.model.chassis_node, OVT.RotationMatrix)).reshape(3, 3)
        omega = np.array(mbs.GetNodeOutput(self.model.chassis_node, OVT.AngularVelocity))
        for i, side in enumerate(DRIVE_SIDES):
            speed, torque = sprocket_state(mbs, self.model.tracks[side], rot, omega)
            drive[i] = speed * torque
        kinetic, gravitational = self.bodies.energies(q, q_t, self.gravity)
        return _Terms(power, stored, drive, kinetic, gravitational, sprocket_power, sprocket_stored, viscous, branches,
                      terrain)

    # -- the books ---------------------------------------------------------------------------
    def end_of_step(self, t_s: float) -> None:
        """Book the step that ended at the current state (time ``t_s`` [s]); the first call
        opens the account. A repeated call at the same time (a retried step) is ignored."""
        if self.time_s is not None and t_s <= self.time_s + _NEW_STEP_S:
            return
        end = self._terms()
        if self.time_s is None:
            self.initial = end
        else:
            dt, start = t_s - self.time_s, self.start
            damper = MECHANISMS.index("suspension_dampers")
            work = 0.5 * (start.power + end.power) * dt
            stored_change = end.stored[:len(MECHANISMS)] - start.stored[:len(MECHANISMS)]
            booked = -work - stored_change
            booked[damper] = work[damper]  # damping power, booked directly
            if self.terrain_direct:
                normal = MECHANISMS.index("terrain_normal")
                parts_work = 0.5 * (start.terrain_normal_parts + end.terrain_normal_parts) * dt
                booked[normal] = parts_work[0] - parts_work[1] - (end.terrain_normal_parts[2]
                                                                  - start.terrain_normal_parts[2])
            self.dissipated_J += booked
            self.sprocket_dissipated_J += (-0.5 * (start.sprocket_power + end.sprocket_power) * dt
                                           - (end.sprocket_stored - start.sprocket_stored))
            self.bushing_viscous_J += 0.5 * (start.bushing_viscous_power + end.bushing_viscous_power) * dt
            self.drive_work_J += 0.5 * (start.drive_power + end.drive_power) * dt
        self.time_s, self.end = t_s, end
        self.start = end
        self._needs_start = True

    def start_of_step(self) -> None:
        """Re-evaluate the contacts after the contact manager changed their tables (pairs,
        anchors) at the last state; the stored energy this releases is dissipated."""
        if not self._needs_start:
            return
        self._needs_start = False
        # only the contacts changed: re-evaluate the compiled object's terms, keep the others
        end = self.end
        start = _Terms(end.power.copy(), end.stored.copy(), end.drive_power, end.kinetic, end.gravitational)
        start.sprocket_power, start.sprocket_stored, start.hysteresis_stored = self._belt_terms(
            start.power, start.stored, start.bushing_viscous_power, start.terrain_normal_parts)
        start.power[MECHANISMS.index("wheel_bearings")] = self._bearing_power()  # the torques set for the step
        if self.initial is self.end:  # the account opens with the contacts as the first step sees them
            self.initial = self.end = start
        else:
            released = self.end.stored[:len(MECHANISMS)] - start.stored[:len(MECHANISMS)]
            # only the memory points' release is booked (the rest: the residual). APPROXIMATION: a
            # loaded point that crosses the memory grid's edge changes law (elastic outside), and
            # its stored energy enters or leaves the memory part here whole; the grid covers the
            # run's path, so this happens only where a run drives off it
            if self.terrain_direct:
                released[MECHANISMS.index("terrain_normal")] = (self.end.terrain_normal_parts[2]
                                                                - start.terrain_normal_parts[2])
            self.dissipated_J += released
            self.sprocket_dissipated_J += self.end.sprocket_stored - start.sprocket_stored
            # between steps the state stands still: what the branches hold less is what the
            # re-anchoring at a reversal dropped, the hysteresis loss (no quadrature in it)
            self.hysteresis_J += self.end.hysteresis_stored - start.hysteresis_stored
        self.start = start

    # -- results -----------------------------------------------------------------------------
    @property
    def potential_J(self) -> float:
        """Gravitational plus elastic energy at the last state. [J]"""
        return self.end.gravitational + float(self.end.stored.sum())

    @property
    def balance_residual_J(self) -> float:
        """Drive work - (kinetic + potential change) - all dissipation since the first state. [J]"""
        e, e0 = self.end, self.initial
        change = (e.kinetic - e0.kinetic) + (self.potential_J - e0.gravitational - float(e0.stored.sum()))
        return float(self.drive_work_J.sum() - change - self.dissipated_J.sum())

    def channels(self) -> dict[str, object]:
        """The ``energy/...`` result channels at the last state (cumulative since the first)."""
        out: dict[str, object] = {
            "energy/drive_work_J": self.drive_work_J.copy(),
            "energy/drive_power_W": self.end.drive_power.copy(),
            "energy/kinetic_J": self.end.kinetic,
            "energy/potential_J": self.potential_J,
            "energy/potential_gravity_J": self.end.gravitational,
            "energy/potential_elastic_J": float(self.end.stored.sum()),
        }
        for m, name in enumerate(MECHANISMS):
            out[f"energy/dissipated_{name}_J"] = float(self.dissipated_J[m])
        out["energy/dissipated_sprocket_engagement_J"] = self.sprocket_dissipated_J
        out["energy/dissipated_belt_bushings_viscous_J"] = self.bushing_viscous_J.copy()
        out["energy/dissipated_belt_hysteresis_J"] = self.hysteresis_J
        out["energy/balance_residual_J"] = self.balance_residual_J
        return out


def _by_side(values) -> dict[str, float]:
    """``{"right": values[0], "left": values[1]}`` (the order of the per-side channels)."""
    return {side: float(value) for side, value in zip(("right", "left"), values)}


def energy_summary(channels: dict, mask: np.ndarray, weight_N: float) -> dict:
    """Energy numbers of a run over the samples ``mask`` (e.g. the steady window), from its
    ``energy/...`` channels.

    Keys: ``drive_work_J`` (both sides), ``distance_m`` (path length of the chassis),
    ``energy_per_metre_J_per_m``, ``cost_of_transport`` (drive work / (weight x distance), the
    motion-resistance coefficient of a steady run) [-], ``mean_drive_power_W`` and
    ``peak_drive_power_W`` ({right, left, total}; the total's peak is that of the summed power,
    on the mean's basis), ``mean_drive_torque_N_m`` ({right, left}: the
    drive work over the sprocket's rotation relative to the chassis, the torque that did the
    work; a mean of the 10 ms torque samples aliases the element-passing oscillation, about 2 %
    at h = 2 ms, docs/energy.md; nan for a sprocket that hardly turned), ``dissipation_share``
    (each mechanism's share of the dissipation in the window) and ``balance_residual_fraction``
    (residual change / drive work). Raises KeyError without the energy channels, ValueError with
    fewer than 2 samples.
    """
    t = np.asarray(channels["time_s"])[mask]
    if len(t) < 2:
        raise ValueError("energy summary: fewer than 2 samples in the window")
    work = np.asarray(channels["energy/drive_work_J"])[mask]
    power = np.asarray(channels["energy/drive_power_W"])[mask]
    speed = np.linalg.norm(np.asarray(channels["chassis/velocity_m_per_s"])[mask, :2], axis=1)
    distance = float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t)))
    drive = float(work[-1].sum() - work[0].sum())
    # a result written before a mechanism was accounted has no channel for it (wheel_bearings
    # came with the model profiles): nothing was dissipated there
    lost = {name: float(channels[f"energy/dissipated_{name}_J"][mask][-1] - channels[f"energy/dissipated_{name}_J"][mask][0])
            for name in MECHANISMS if f"energy/dissipated_{name}_J" in channels}
    total_lost = sum(lost.values())
    residual = np.asarray(channels["energy/balance_residual_J"])[mask]
    omega = np.column_stack([np.asarray(channels[f"{side}/sprocket_speed_rad_per_s"])[mask] for side in ("right", "left")])
    rotation = np.sum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t)[:, None], axis=0)
    side_work = work[-1] - work[0]
    torque = [float(w / a) if abs(a) > 1e-3 else float("nan") for w, a in zip(side_work, rotation)]
    out = {"drive_work_J": drive, "distance_m": distance,
           "energy_per_metre_J_per_m": drive / distance if distance > 1e-6 else float("nan"),
           "cost_of_transport": drive / (weight_N * distance) if distance > 1e-6 else float("nan"),
           "mean_drive_power_W": {**_by_side(side_work / (t[-1] - t[0])), "total": drive / (t[-1] - t[0])},
           "peak_drive_power_W": {**_by_side(np.max(np.abs(power), axis=0)),
                                  "total": float(np.max(np.abs(power.sum(axis=1))))},
           "mean_drive_torque_N_m": _by_side(torque),
           "dissipation_share": {name: (value / total_lost if total_lost > 0 else float("nan"))
                                 for name, value in lost.items()},
           "balance_residual_fraction": float((residual[-1] - residual[0]) / drive) if drive != 0 else float("nan")}
    return out
