"""Assembly of the BUNKER PRO on one Exudyn MainSystem (thin adapter over the physics modules).

Topology per track (paper Sec. 2.1, docs/authors_model.md §3): sprocket on a spring-loaded arm (S0) pivoting
on the motor axis P1; idler rocker (spring S2) carrying two idlers; support roller on the chassis;
two road-wheel arms pivoting at C with the scissor spring S1; a bogie on each arm carrying two road
wheels, with +-3 deg rotational stops; a chain (torsional spring-damper on the sprocket angle
relative to the chassis) driven by the filtered sprocket-speed input (its angle and speed set as
the connector's offsets before every step, see simulate.ChainReference). The two tracks are one
template placed at y = +-gauge/2 (left/right).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import exudyn as exu
import numpy as np
from exudyn.itemInterface import MarkerBodyRigid, ObjectConnectorRigidBodySpringDamper, ObjectGround
from exudyn.utilities import RigidBodyInertia

from bunker_exudyn.model.compiled_forces import CompiledForces
from bunker_exudyn.model.connectors import make_ground_user_function, make_roller_user_function
from bunker_exudyn.model.track_geometry import (
    TrackLayout, WHEEL_NAMES, layout_track, rotate2, wheel_parameters, wrapped_wheels)
from bunker_exudyn.params.vehicle import (
    TRACK_SIDES, VehicleParameters, authors_inertia_to_vehicle, authors_to_vehicle)
from bunker_exudyn.physics.belt import bushing_stiffness, grouser_layout
from bunker_exudyn.physics.element_contact import TerrainTables, TrackPoints, belt_ground_law, element_contact_points
from bunker_exudyn.physics.soil_memory import SoilMemory
from bunker_exudyn.physics.motor import MotorEnvelope, make_drive_user_function
from bunker_exudyn.physics.roller_contact import PAIR_MARKER_ROTATION, law_vector, roller_contact_law

#: How the belt forces (bushings, roller-belt and belt-terrain contact) enter the solve: one
#: compiled Exudyn object (the default), or one Exudyn connector per bushing, pair and element
#: calling the same compiled laws (the slow reference of bench/ and the tests).
FORCE_PATHS = ("compiled", "connectors")
#: Belt elements per track unless a run says otherwise: the paper's N = 80 (Sec. 2.2). Every
#: front door (CLI, RunOptions, Study, the stepping API, Gymnasium, the FMU, the validation suite)
#: takes its default from here; tests/unit/test_front_door_defaults.py holds them to it. [-]
DEFAULT_ELEMENTS_PER_TRACK = 80
_HIDDEN = {"show": False, "drawSize": -1.0, "color": [-1.0, -1.0, -1.0, -1.0]}
LINK_NAMES = ("sprocket_arm", "idler_rocker", "front_arm", "rear_arm", "front_bogie", "rear_bogie")


@dataclass(frozen=True)
class Pose:
    """Initial planar pose of the vehicle origin V (centre plane, at the height of C).

    Attributes
    ----------
    x_m, y_m : float
        World position of V. [m]
    yaw_rad : float
        Heading, counter-clockwise from world x. [rad]
    ground_clearance_m : float
        Initial gap between the lowest belt point and the terrain. [m]
    """

    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0
    ground_clearance_m: float = 5e-4


@dataclass
class TrackModel:
    """Exudyn handles and contact data of one track."""

    side: str
    lateral_y_m: float
    layout: TrackLayout
    element_bodies: list = field(default_factory=list)
    element_nodes: list = field(default_factory=list)
    element_length_m: float = 0.0
    wheel_bodies: dict = field(default_factory=dict)
    wheel_nodes: dict = field(default_factory=dict)
    wheel_laws: dict = field(default_factory=dict)
    link_bodies: dict = field(default_factory=dict)
    # roller pairs: arrays indexed [wheel_index, element]
    pair_connectors: np.ndarray | None = None
    pair_markers: np.ndarray | None = None
    ground_connectors: list = field(default_factory=list)
    contact_points: list = field(default_factory=list)  # per element: list[ContactPoint]
    # all contact points of the track as one array; points.states[i] is element i's PointState
    points: TrackPoints | None = None
    sprocket_chain: int = -1
    bogie_stops: list = field(default_factory=list)  # rotational stops (front, rear)
    # bearing drag of each wheel with a drag torque: (connector, drag torque [N m]), by wheel name
    bearings: dict = field(default_factory=dict)
    # compiled path: index of element 0 among all elements (= its node in the compiled object)
    # and the compiled object's node of each wheel (WHEEL_NAMES order)
    element_offset: int = 0
    wheel_object_nodes: np.ndarray | None = None


@dataclass
class VehicleModel:
    """Everything a simulation needs to drive, observe and manage the assembled vehicle."""

    params: VehicleParameters
    mbs: object
    chassis_body: int
    chassis_node: int
    tracks: dict
    imu_local_m: np.ndarray
    com_local_m: np.ndarray
    total_mass_kg: float
    part_masses: dict
    inner_face_offset_m: float
    terrain: object
    force_path: str = "compiled"
    terrain_tables: TerrainTables | None = None
    # the points of both tracks as one array (the tracks' points are views into it)
    all_points: TrackPoints | None = None
    compiled_forces: CompiledForces | None = None
    soil_memory: SoilMemory | None = None


def terrain_frame(gradient: tuple[float, float], yaw_rad: float) -> np.ndarray:
    """Initial vehicle rotation (vehicle -> world) standing on a plane of slope ``gradient``.

    The vehicle z axis is the surface normal n = (-dz/dx, -dz/dy, 1)/|.|, the x axis is the
    surface tangent in the vertical plane of the heading ``yaw_rad`` (plan-view heading kept),
    y = z x x (REP 103). On level ground this is the rotation about world z by ``yaw_rad``.
    """
    gx, gy = gradient
    n = np.array([-gx, -gy, 1.0]) / math.sqrt(gx * gx + gy * gy + 1.0)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    x = np.array([c, s, gx * c + gy * s])  # tangent of the surface in the heading's vertical plane
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(n, x), n])


class VehicleBuilder:
    """Builds the vehicle on a MainSystem from parameters (the vehicle never reads files).

    Parameters
    ----------
    params : VehicleParameters
    elements_per_track : int
        Belt elements N per track (default 80 as in the paper; 40 and 160 work too).
    pretension_N : float or None
        Belt pretension at the start; None = the S0-spring equilibrium (see layout_track). [N]
    force_path : str
        One of :data:`FORCE_PATHS`: the belt forces in one compiled object (``"compiled"``) or in
        Exudyn connectors (``"connectors"``, the slow reference); both call the same laws.
    """

    def __init__(self, params: VehicleParameters, elements_per_track: int = DEFAULT_ELEMENTS_PER_TRACK,
                 pretension_N: float | None = None, force_path: str = "compiled") -> None:
        if force_path not in FORCE_PATHS:
            raise ValueError(f"force_path must be one of {FORCE_PATHS}, got {force_path!r}")
        if force_path == "connectors" and (params.belt.bushing_damping == "hysteretic"
                                           or params.roller_contact.contact_model != "authors"
                                           or params.roller_contact.sprocket_drive != "authors"
                                           or params.roller_contact.force_point != "step_anchor"
                                           or params.belt.wrap_geometry != "polygon"
                                           or params.belt.bushing_kinematics != "connector"):
            raise ValueError("the connectors force path has the authors' belt and roller laws only; the hysteretic "
                             "belt, the cylinder contact, the force under the wheel centre, the continuous "
                             "wrap geometry and the potential bushing need force_path='compiled'")
        self.p = params
        self.force_path = force_path
        self.n = elements_per_track
        self.layout = layout_track(params, elements_per_track, pretension_N)
        self.le = params.belt.length_m / elements_per_track
        self.sections = grouser_layout(params.belt, elements_per_track)

    # -- geometry helpers ------------------------------------------------------------------
    def lowest_point_z_m(self) -> float:
        """Lowest belt point (grouser tip or outer face) below C in the initial layout. [m]"""
        v = self.layout.belt_vertices
        z_mid = 0.5 * (v[:, 1] + np.roll(v[:, 1], -1))
        hg = self.p.belt.grouser_height_m
        return float(z_mid.min() - 0.5 * self.p.belt.thickness_m - hg)

    def build(self, mbs, terrain, pose: Pose = Pose(), soil_memory: SoilMemory | None = None) -> VehicleModel:
        """Create all bodies, joints, springs and contacts.

        Parameters
        ----------
        mbs : exudyn MainSystem
        terrain : terrain object (height, gradient, soil_at)
        pose : Pose
        soil_memory : SoilMemory or None
            The ground's memory of this run (:mod:`bunker_exudyn.physics.soil_memory`), used by
            the soils with unloading parameters; None: every soil is elastic.
        """
        p = self.p
        g = p.environment.gravity_m_per_s2
        gravity = [0.0, 0.0, -g]
        half = 0.5 * p.chassis.track_gauge_m
        # stand on the tangent plane of the terrain at the start point, the lowest belt point
        # ground_clearance_m above it along the normal
        rot = terrain_frame(terrain.gradient(pose.x_m, pose.y_m), pose.yaw_rad)
        surface = np.array([pose.x_m, pose.y_m, terrain.height(pose.x_m, pose.y_m)])
        origin = surface + rot[:, 2] * (pose.ground_clearance_m - self.lowest_point_z_m())

        def world(pv: np.ndarray) -> np.ndarray:
            return origin + rot @ pv

        ground = mbs.AddObject(ObjectGround())
        ground_marker = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
        # chassis (its mass carries the 12 link masses' complement so the total is unchanged)
        link_total = 2 * len(LINK_NAMES) * p.suspension.link_mass_kg
        com_v = authors_to_vehicle(p.chassis.centre_of_mass_m, half)
        chassis_mass = p.chassis.mass_kg - link_total
        inertia = RigidBodyInertia(mass=chassis_mass,
                                   inertiaTensor=np.diag(authors_inertia_to_vehicle(p.chassis.inertia_diag_kg_m2)),
                                   com=[0, 0, 0])
        chassis = mbs.CreateRigidBody(referencePosition=list(world(com_v)), referenceRotationMatrix=rot,
                                      inertia=inertia, gravity=gravity, nodeType=exu.NodeType.RotationEulerParameters)
        chassis_node = mbs.GetObject(chassis)["nodeNumber"]
        masses = {"chassis": chassis_mass}
        tables = TerrainTables.of(terrain, p.belt.width_m)
        if soil_memory is not None:
            tables = tables.with_memory(soil_memory)
        gc = p.ground_contact
        element_points = [element_contact_points(self.sections[i], p.belt, self.le, gc.transversal_parts,
                                                 gc.rubber_compression) for i in range(self.n)]
        track_points, all_points = TrackPoints.shared([element_points for _ in TRACK_SIDES])
        tracks = {}
        for t, side in enumerate(TRACK_SIDES):
            y_side = half if side == "left" else -half
            tm = self._build_track(mbs, side, y_side, chassis, world, rot, gravity, masses)
            tm.contact_points, tm.points, tm.element_offset = element_points, track_points[t], t * self.n
            if self.force_path == "connectors":
                self._add_connectors(mbs, tm, ground_marker, tables)
            tracks[side] = tm
        compiled = self._compiled_forces(tracks, all_points, tables) if self.force_path == "compiled" else None
        if compiled is not None:
            compiled.add_to(mbs)
        imu_v = authors_to_vehicle(p.chassis.imu_position_m, half)
        total = sum(masses.values())
        return VehicleModel(params=p, mbs=mbs, chassis_body=chassis, chassis_node=chassis_node, tracks=tracks,
                            imu_local_m=imu_v - com_v, com_local_m=com_v, total_mass_kg=total, part_masses=masses,
                            inner_face_offset_m=0.5 * p.belt.thickness_m, terrain=terrain,
                            force_path=self.force_path, terrain_tables=tables, all_points=all_points,
                            compiled_forces=compiled, soil_memory=soil_memory)

    # -- one track ------------------------------------------------------------------------
    def _build_track(self, mbs, side: str, y_side: float, chassis: int, world: Callable[[np.ndarray], np.ndarray],
                     rot: np.ndarray, gravity: list[float], masses: dict[str, float]) -> TrackModel:
        """One track on ``side`` at lateral position ``y_side`` [m] of the vehicle frame: the
        suspension links and their joints, the wheels with their contact laws and bearing drag,
        the suspension springs, the bogie stops, the chain drive, then the belt elements
        (:meth:`_build_belt`), each added to ``mbs`` in this order (the order fixes the item
        numbers, and with them the solver's results to the last bit). ``chassis``: its body;
        ``world`` maps vehicle-frame points to the world [m]; ``rot`` the vehicle's rotation;
        ``masses`` collects every body's mass [kg] by name."""
        tm = TrackModel(side=side, lateral_y_m=y_side, layout=self.layout, element_length_m=self.le)
        parts = _TrackParts(mbs, side, y_side, world, rot, gravity, masses, self._local)
        links = self._suspension_links(parts, chassis)
        tm.link_bodies = links
        self._wheels(parts, tm, chassis, links)
        self._suspension_springs(parts, chassis, links)
        self._bogie_stops(parts, tm, links)
        self._chain(parts, tm, chassis)
        self._build_belt(mbs, tm, parts.plane, rot, gravity, masses)
        return tm

    def _suspension_links(self, parts: "_TrackParts", chassis: int) -> dict[str, int]:
        """The six light links (sprocket arm, idler rocker, road-wheel arms, bogies) on their
        revolute joints (docs/authors_model.md §3); their bodies by name."""
        s, centres = self.p.suspension, self.layout.wheel_centres
        p1, p2 = np.array(s.sprocket_arm_pivot_m), np.array(s.idler_rocker_pivot_m)
        c0 = np.zeros(2)
        fb, rb = np.array(s.front_bogie_pivot_m), np.array(s.rear_bogie_pivot_m)
        ml = s.link_mass_kg
        link_inertia = [ml * 0.01 / 12.0] * 3  # a 0.1 m rod-like link; tiny, only to carry joints
        links = {
            "sprocket_arm": parts.body("sprocket_arm", 0.5 * (p1 + centres["sprocket"]), ml, link_inertia),
            "idler_rocker": parts.body("idler_rocker", 0.5 * (p2 + centres["idler_1"]), ml, link_inertia),
            "front_arm": parts.body("front_arm", 0.5 * (c0 + fb), ml, link_inertia),
            "rear_arm": parts.body("rear_arm", 0.5 * (c0 + rb), ml, link_inertia),
            "front_bogie": parts.body("front_bogie", fb, ml, link_inertia),
            "rear_bogie": parts.body("rear_bogie", rb, ml, link_inertia),
        }
        parts.revolute(chassis, links["sprocket_arm"], p1)
        parts.revolute(chassis, links["idler_rocker"], p2)
        parts.revolute(chassis, links["front_arm"], c0)
        parts.revolute(chassis, links["rear_arm"], c0)
        parts.revolute(links["front_arm"], links["front_bogie"], fb)
        parts.revolute(links["rear_arm"], links["rear_bogie"], rb)
        return links

    def _wheels(self, parts: "_TrackParts", tm: TrackModel, chassis: int, links: dict[str, int]) -> None:
        """Every wheel on its carrier's revolute joint, its contact law with the belt and, where
        it has one, its bearing drag (a torsional connector whose torque is set every step)."""
        p, centres = self.p, self.layout.wheel_centres
        wrapped = wrapped_wheels(p, centres, self.n)  # where the cylinder law may see a wrapped belt
        carriers = {"sprocket": links["sprocket_arm"], "idler_1": links["idler_rocker"],
                    "idler_2": links["idler_rocker"], "support_roller": chassis,
                    "road_wheel_1": links["front_bogie"], "road_wheel_2": links["front_bogie"],
                    "road_wheel_3": links["rear_bogie"], "road_wheel_4": links["rear_bogie"]}
        for name in WHEEL_NAMES:
            w = wheel_parameters(p, name)
            it, ia = w.inertia_transverse_kg_m2, w.inertia_axial_kg_m2
            b = parts.body(name, centres[name], w.mass_kg, [it, ia, it])
            tm.wheel_bodies[name] = b
            tm.wheel_nodes[name] = parts.mbs.GetObject(b)["nodeNumber"]
            parts.revolute(carriers[name], b, centres[name])
            tm.wheel_laws[name] = roller_contact_law(w, p.belt, p.roller_contact, self.le, name == "sprocket",
                                                     wrapped=name in wrapped)
            if w.bearing_drag_torque_N_m > 0.0:  # its torque is set before every step (simulation.runner)
                tm.bearings[name] = (parts.mbs.CreateTorsionalSpringDamper(
                    itemNumbers=[carriers[name], b], position=list(parts.plane(centres[name])),
                    axis=list(parts.lateral), stiffness=0.0, damping=0.0, unlimitedRotations=True, show=False),
                    w.bearing_drag_torque_N_m)

    def _suspension_springs(self, parts: "_TrackParts", chassis: int, links: dict[str, int]) -> None:
        """Springs S0 (sprocket arm - chassis), S1 (front arm - rear arm), S2 (idler rocker -
        chassis) at the built layout's arm angles (docs/authors_model.md §3)."""
        s, lay = self.p.suspension, self.layout
        p1, p2 = np.array(s.sprocket_arm_pivot_m), np.array(s.idler_rocker_pivot_m)
        sp0, sp1, sp2 = s.sprocket_arm_spring, s.road_arm_spring, s.idler_rocker_spring
        parts.spring(links["sprocket_arm"], p1 + rotate2(np.array(sp0.point_on_moving_m) - p1, lay.sprocket_arm_angle_rad),
                     chassis, np.array(sp0.point_on_other_m), sp0)
        parts.spring(links["front_arm"], np.array(sp1.point_on_moving_m), links["rear_arm"],
                     np.array(sp1.point_on_other_m), sp1)
        parts.spring(links["idler_rocker"], p2 + rotate2(np.array(sp2.point_on_moving_m) - p2, lay.idler_rocker_angle_rad),
                     chassis, np.array(sp2.point_on_other_m), sp2)

    def _bogie_stops(self, parts: "_TrackParts", tm: TrackModel, links: dict[str, int]) -> None:
        """The bogies' rotational stops (docs/authors_model.md §3.4)."""
        s = self.p.suspension
        for arm_name, bogie_name, pivot in (("front_arm", "front_bogie", s.front_bogie_pivot_m),
                                            ("rear_arm", "rear_bogie", s.rear_bogie_pivot_m)):
            tm.bogie_stops.append(parts.mbs.CreateTorsionalSpringDamper(
                itemNumbers=[links[arm_name], links[bogie_name]], position=list(parts.plane(np.array(pivot))),
                axis=list(parts.lateral),
                springTorqueUserFunction=make_stop_user_function(math.radians(s.bogie_stop_angle_deg),
                                                                 s.bogie_stop_stiffness_N_m_per_rad,
                                                                 s.bogie_stop_damping_N_m_s_per_rad),
                show=False))

    def _chain(self, parts: "_TrackParts", tm: TrackModel, chassis: int) -> None:
        """The chain: the sprocket's angle relative to the chassis follows the motor rotor (ratio
        1:1); the connector's torque is K (phi - offset) + D (w - velocity offset), with the rotor
        angle and speed as offsets (set before every step from the drive input); with the motor
        option, the speed controller's law clipped to the motors' envelope
        (:mod:`bunker_exudyn.physics.motor`)."""
        d = self.p.drive
        motor = {"springTorqueUserFunction": make_drive_user_function(MotorEnvelope.of(d))} if d.source == "motor" else {}
        stiffness, damping = d.controller_gains()
        tm.sprocket_chain = parts.mbs.CreateTorsionalSpringDamper(
            itemNumbers=[chassis, tm.wheel_bodies["sprocket"]], position=list(parts.plane(self.layout.wheel_centres["sprocket"])),
            axis=list(parts.lateral), stiffness=stiffness, damping=damping, unlimitedRotations=True, show=False, **motor)

    @staticmethod
    def _local(mbs, b: int, world_point: np.ndarray) -> np.ndarray:
        node = mbs.GetObject(b)["nodeNumber"]
        ref = np.array(mbs.GetNodeParameter(node, "referenceCoordinates")[0:3])
        rot = np.array(mbs.GetNodeOutput(node, exu.OutputVariableType.RotationMatrix,
                                         configuration=exu.ConfigurationType.Reference)).reshape(3, 3)
        return rot.T @ (world_point - ref)

    def _build_belt(self, mbs, tm: TrackModel, plane, rot, gravity, masses) -> None:
        """The belt element bodies of one track (their forces are added by the force path)."""
        p, le, n = self.p, self.le, self.n
        b = p.belt
        verts = self.layout.belt_vertices
        m_el = b.mass_kg / n
        h = b.thickness_m
        for i in range(n):
            a, c = verts[i], verts[(i + 1) % n]
            u = (c - a) / np.linalg.norm(c - a)
            ex = rot @ np.array([u[0], 0.0, u[1]])
            ey = rot @ np.array([0.0, 1.0, 0.0])
            ez = np.cross(ex, ey)
            r_el = np.column_stack([ex, ey, ez])
            sec = self.sections[i]
            m_g = sec.mass_fraction * b.grouser_mass_kg
            # box inertia of the element (scaled as configured) plus the grouser part, about the
            # element centre; the grouser part's own inertia is neglected (point mass, 1e-6 kg m^2)
            ibox = np.array([b.width_m ** 2 + h ** 2, le ** 2 + h ** 2, le ** 2 + b.width_m ** 2]) * m_el / 12.0
            ibox *= b.element_inertia_scale
            mass = m_el + m_g
            if m_g > 0.0:
                rg = np.array([sec.centre_m - 0.5 * le, 0.0, -0.5 * h - 0.5 * b.grouser_height_m])
                com = rg * m_g / mass
                i_ref = np.diag(ibox) + m_g * (np.dot(rg, rg) * np.eye(3) - np.outer(rg, rg))
                i_com = i_ref - mass * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
            else:
                com, i_com = np.zeros(3), np.diag(ibox)
            inertia = RigidBodyInertia(mass=mass, inertiaTensor=i_com, com=list(com), inertiaTensorAtCOM=True)
            centre = plane(0.5 * (a + c))
            body = mbs.CreateRigidBody(referencePosition=list(centre), referenceRotationMatrix=r_el, inertia=inertia,
                                       gravity=gravity, nodeType=exu.NodeType.RotationEulerParameters, show=False)
            masses[f"{tm.side}/element_{i}"] = mass
            tm.element_bodies.append(body)
            tm.element_nodes.append(mbs.GetObject(body)["nodeNumber"])

    def _add_connectors(self, mbs, tm: TrackModel, ground_marker: int, tables: TerrainTables) -> None:
        """The reference path's belt forces of one track: a bushing connector per element pair,
        a (switched) connector per (wheel, element) pair, a terrain connector per element."""
        p, le, n = self.p, self.le, self.n
        h = p.belt.thickness_m
        bush = bushing_stiffness(p.belt, le)
        element_markers_w = [mbs.AddMarker(MarkerBodyRigid(bodyNumber=body, localPosition=[-0.5 * le, 0, 0]))
                             for body in tm.element_bodies]
        element_markers_e = [mbs.AddMarker(MarkerBodyRigid(bodyNumber=body, localPosition=[0.5 * le, 0, 0]))
                             for body in tm.element_bodies]
        for i in range(n):
            mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
                markerNumbers=[element_markers_e[i], element_markers_w[(i + 1) % n]],
                stiffness=np.diag(bush.stiffness), damping=np.diag(bush.damping),
                visualization=_HIDDEN))
        # roller-belt contact pairs (inactive until the contact manager switches them on)
        nw = len(WHEEL_NAMES)
        tm.pair_connectors = np.zeros((nw, n), dtype=int)
        tm.pair_markers = np.zeros((nw, n), dtype=int)
        for k, name in enumerate(WHEEL_NAMES):
            wm = mbs.AddMarker(MarkerBodyRigid(bodyNumber=tm.wheel_bodies[name],
                                               localHT=exu.HT(np.array(PAIR_MARKER_ROTATION), [0.0, 0.0, 0.0])))
            uf = make_roller_user_function(tm.wheel_laws[name])
            for i in range(n):
                em = mbs.AddMarker(MarkerBodyRigid(bodyNumber=tm.element_bodies[i],
                                                   localHT=exu.HT(np.array(PAIR_MARKER_ROTATION), [0.0, 0.0, 0.5 * h])))
                tm.pair_markers[k, i] = em
                tm.pair_connectors[k, i] = mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
                    markerNumbers=[em, wm], springForceTorqueUserFunction=uf, activeConnector=False,
                    visualization=_HIDDEN))
        # terrain contact: one connector per element
        for i in range(n):
            cm = mbs.AddMarker(MarkerBodyRigid(bodyNumber=tm.element_bodies[i], localPosition=[0, 0, 0]))
            uf = make_ground_user_function(tm.points, i, tables, belt_ground_law(p.ground_contact, p.belt))
            tm.ground_connectors.append(mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
                markerNumbers=[ground_marker, cm], springForceTorqueUserFunction=uf, activeConnector=False,
                visualization=_HIDDEN)))

    def _compiled_forces(self, tracks: dict, all_points: TrackPoints, tables: TerrainTables) -> CompiledForces:
        """The compiled path's object: every bushing, pair and terrain contact of both tracks.

        Object nodes: the elements of the tracks in :data:`TRACK_SIDES` order (track t, element i at
        t N + i), then the wheels of each track in :data:`WHEEL_NAMES` order.
        """
        p, le, n = self.p, self.le, self.n
        bush = bushing_stiffness(p.belt, le)
        nodes = [k for side in TRACK_SIDES for k in tracks[side].element_nodes]
        for side in TRACK_SIDES:
            tm = tracks[side]
            tm.wheel_object_nodes = len(nodes) + np.arange(len(WHEEL_NAMES))
            nodes += [tm.wheel_nodes[w] for w in WHEEL_NAMES]
        first = np.arange(len(TRACK_SIDES) * n)
        second = (first // n) * n + (first + 1) % n  # the next element of the same track
        m = len(first)
        # then the hysteresis branches' stiffness and their anchors (state, relaxed at the built
        # belt by the contact manager); last, the element length of the chord's shortening
        # (physics.belt.chord_shortening) with the continuous wrap geometry, 0 for the polygon;
        # then 1 for a bushing whose elastic law is the gradient of its stored energy
        # (belt.bushing_kinematics = "potential"), 0 for the connector's
        chord = le if p.belt.wrap_geometry == "continuous" else 0.0
        potential = 1.0 if p.belt.bushing_kinematics == "potential" else 0.0
        bushings = (first.astype(np.int64), second.astype(np.int64), np.tile([0.5 * le, 0.0, 0.0], (m, 1)),
                    np.tile([-0.5 * le, 0.0, 0.0], (m, 1)), np.tile(np.array(bush.stiffness), (m, 1)),
                    np.tile(np.array(bush.damping), (m, 1)), np.tile(np.array(bush.hysteresis), (m, 1)),
                    np.zeros((m, 6)), np.full(m, chord), np.full(m, potential))
        laws = np.array([law_vector(tracks[TRACK_SIDES[0]].wheel_laws[w]) for w in WHEEL_NAMES])
        gc = p.ground_contact
        pts = all_points
        terrain_static = (np.arange(m, dtype=np.int64), pts.starts.astype(np.int64), pts.counts.astype(np.int64),
                          pts.reals, pts.ints, pts.state.anchor_m, pts.state.in_contact, pts.state.max_sinkage_m,
                          pts.state.plastic_slip_m,
                          pts.planes, tables.surface,
                          tables.soils, belt_ground_law(gc, p.belt))
        return CompiledForces(nodes, bushings, laws, 0.5 * p.belt.thickness_m, terrain_static,
                              pair_capacity=len(TRACK_SIDES) * len(WHEEL_NAMES) * n)


@dataclass
class _TrackParts:
    """How one track's rigid parts are added to ``mbs``: in its plane at ``y_side`` [m] of the
    vehicle frame (``world`` maps vehicle-frame points to the world, ``rot`` the vehicle's
    rotation), every body's mass [kg] collected in ``masses``; ``local(mbs, body, point)`` a
    world point in a body's frame."""

    mbs: object
    side: str
    y_side: float
    world: Callable[[np.ndarray], np.ndarray]
    rot: np.ndarray
    gravity: list[float]
    masses: dict[str, float]
    local: Callable

    @property
    def lateral(self) -> np.ndarray:
        """The track's lateral axis (the joints' axis), world. [-]"""
        return self.rot @ np.array([0.0, 1.0, 0.0])

    def plane(self, xz) -> np.ndarray:
        """Track-plane (x, z) [m] -> world point [m]."""
        return self.world(np.array([xz[0], self.y_side, xz[1]]))

    def body(self, name: str, centre_xz, mass: float, inertia_diag) -> int:
        """A rigid body of ``mass`` [kg] and principal inertia [kg m^2] centred at the plane point ``centre_xz``."""
        inertia = RigidBodyInertia(mass=mass, inertiaTensor=np.diag(inertia_diag), com=[0, 0, 0])
        b = self.mbs.CreateRigidBody(referencePosition=list(self.plane(centre_xz)), referenceRotationMatrix=self.rot,
                                     inertia=inertia, gravity=self.gravity, nodeType=exu.NodeType.RotationEulerParameters)
        self.masses[f"{self.side}/{name}"] = mass
        return b

    def revolute(self, b0: int, b1: int, at_xz) -> None:
        """A revolute joint of the two bodies about the lateral axis at the plane point ``at_xz``."""
        self.mbs.CreateRevoluteJoint(itemNumbers=[b0, b1], position=list(self.plane(at_xz)), axis=list(self.lateral),
                                     useGlobalFrame=True, show=False)

    def spring(self, b_moving: int, moving_xz, b_other: int, other_xz, sp) -> None:
        """A linear spring-damper ``sp`` between plane points of two bodies."""
        pos_m, pos_o = self.plane(moving_xz), self.plane(other_xz)
        self.mbs.CreateSpringDamper(itemNumbers=[b_moving, b_other],
                                    localPosition0=list(self.local(self.mbs, b_moving, pos_m)),
                                    localPosition1=list(self.local(self.mbs, b_other, pos_o)),
                                    referenceLength=sp.free_length_m, stiffness=sp.stiffness_N_per_m,
                                    damping=sp.damping_N_s_per_m, show=False)


def sprocket_state(mbs, track, rotation: np.ndarray, chassis_omega: np.ndarray) -> tuple[float, float]:
    """Sprocket speed relative to the chassis about the lateral axis [rad/s] and the chain
    torque on the sprocket [N m] of one track (positive = driving forward)."""
    w_s = np.array(mbs.GetNodeOutput(track.wheel_nodes["sprocket"], exu.OutputVariableType.AngularVelocity))
    speed = float(np.dot(w_s - chassis_omega, rotation[:, 1]))
    # the connector's torque K (phi - offset) + D (w - velocity offset) acts negatively on the
    # sprocket (see ChainReference)
    return speed, -float(mbs.GetObjectOutput(track.sprocket_chain, exu.OutputVariableType.TorqueLocal))


def make_stop_user_function(limit_rad: float, stiffness: float, damping: float):
    """Exudyn torsional user function of a rotational stop (docs/authors_model.md §3.4).

    tau = max(0, K (phi - phi0) + D w) beyond +phi0, min(0, K (phi + phi0) + D w) beyond -phi0,
    0 inside; Exudyn applies -tau to the second body, so the stop pushes back towards the range.
    """

    def user_function(mbs, t, item_index, rotation, angular_velocity, k, d, offset):
        if rotation > limit_rad:
            return max(0.0, stiffness * (rotation - limit_rad) + damping * angular_velocity)
        if rotation < -limit_rad:
            return min(0.0, stiffness * (rotation + limit_rad) + damping * angular_velocity)
        return 0.0

    return user_function
