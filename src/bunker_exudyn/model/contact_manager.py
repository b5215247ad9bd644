"""Once-per-step management of the contacts (Exudyn adapter, vectorised numpy).

Between time steps it
* switches roller-belt pairs on only where the wheel can touch the element in this step (wheel
  centre on the inner side, normal gap below ``gap_margin_m``, within ``x_margin_m`` of the
  element's length) and off elsewhere: a switched-off pair has zero normal force anyway
  (no penetration) and its smoothing factor is below 5e-5, so the error is that small;
* re-places the element-side marker of every active pair at the wheel centre (see
  :mod:`bunker_exudyn.physics.roller_contact`);
* switches each element's terrain contact on when any of its points is within
  ``ground_margin_m`` of the surface, and sets or clears the shear anchors of the points;
* on a terrain without a compiled surface, refreshes every point's tangent plane (see
  :mod:`bunker_exudyn.params.surface`, kind PLANES);
* on a soil with memory, raises the ground's memory from the step just taken and measures the
  contact and anchor rules from the deformed surface (:mod:`bunker_exudyn.physics.soil_memory`).

The same rules serve both force paths: on the compiled path they fill the index tables of the
compiled object (:class:`~bunker_exudyn.model.compiled_forces.CompiledForces`), on the reference path
they switch and re-place Exudyn connectors.

It reads the node states from the coordinate vector in one call (:class:`RigidNodeReader`) and
treats all contact points of a track as one array (the per-element shear states are views into
it), so a step costs about 1 ms instead of 5.5 (measured, N = 80; the per-element Python loop
was 13 % of the solve time).

A pair that is switched off between steps could only start touching within one step if the
relative approach exceeded the margin in one step (5 mm per ms = 5 m/s), far above any speed here.
"""
from __future__ import annotations

import math

import exudyn as exu
import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.model.track_geometry import WHEEL_NAMES
from bunker_exudyn.params.surface import plane_rows, surface_point
from bunker_exudyn.physics.shear_anchors import plastic_shear_return, update_anchors
from bunker_exudyn.physics.kinematics import ep_rotation
from bunker_exudyn.physics.roller_contact import PAIR_MARKER_ROTATION


#: Deepest penetration of a wheel into the belt's inner rubber the pair rule allows for when it
#: switches the cylinder law's pairs on: 4 mm, about four times the static overlap under a road
#: wheel (0.6-1 mm). [m]
CYLINDER_REACH_M = 4e-3


def rotation_from_euler_parameters(ep: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of Euler parameters ep = (e0, e1, e2, e3), shape (n, 4).

    The form Exudyn uses for its EP nodes, R = I + 2 e0 [e~] + 2 [e~]^2 with e = (e1, e2, e3)
    (equal to GetNodeOutput(RotationMatrix) to rounding, tested), so a parameter vector that
    satisfies |ep| = 1 only to the solver tolerance gives Exudyn's matrix, not a renormalised one.
    """
    e0, e1, e2, e3 = ep[:, 0], ep[:, 1], ep[:, 2], ep[:, 3]
    r = np.empty((len(ep), 3, 3))
    r[:, 0, 0] = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    r[:, 0, 1] = 2.0 * (e1 * e2 - e0 * e3)
    r[:, 0, 2] = 2.0 * (e1 * e3 + e0 * e2)
    r[:, 1, 0] = 2.0 * (e1 * e2 + e0 * e3)
    r[:, 1, 1] = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
    r[:, 1, 2] = 2.0 * (e2 * e3 - e0 * e1)
    r[:, 2, 0] = 2.0 * (e1 * e3 - e0 * e2)
    r[:, 2, 1] = 2.0 * (e2 * e3 + e0 * e1)
    r[:, 2, 2] = 1.0 - 2.0 * (e1 * e1 + e2 * e2)
    return r


class RigidNodeReader:
    """Positions and rotation matrices of a fixed list of Euler-parameter rigid-body nodes, read
    from the system's coordinate vector in one Exudyn call (Exudyn adapter; the system must be
    assembled). 0.03 ms for 80 nodes instead of 0.25 ms of GetNodeOutput calls (measured)."""

    def __init__(self, mbs, nodes) -> None:
        start = np.array([mbs.GetNodeODE2Index(int(n)) for n in nodes], dtype=int)
        if np.any(start < 0):
            raise ValueError("RigidNodeReader: the system is not assembled (node without coordinates)")
        self.position_index = start[:, None] + np.arange(3)
        self.parameter_index = start[:, None] + np.arange(3, 7)
        reference = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
        self.reference_position_m = reference[self.position_index]
        self.reference_parameters = reference[self.parameter_index]

    def read(self, mbs) -> tuple[np.ndarray, np.ndarray]:
        """Current positions (n, 3) [m] and rotation matrices (n, 3, 3) of the nodes."""
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        return (self.reference_position_m + q[self.position_index],
                rotation_from_euler_parameters(self.reference_parameters + q[self.parameter_index]))

    def euler_parameters(self, mbs) -> np.ndarray:
        """Current Euler parameters (n, 4) (e0, e1, e2, e3) = the unit quaternion (w, x, y, z)
        of the nodes' rotations, as :meth:`read` uses them (not renormalised). [-]"""
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        return self.reference_parameters + q[self.parameter_index]

    def read_velocities(self, mbs, rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Current velocities (n, 3) [m/s] and world angular velocities A G_loc(e) e_t (n, 3)
        [rad/s] of the nodes (``rotation`` from :meth:`read`)."""
        sd = mbs.systemData
        q, q_t = np.asarray(sd.GetODE2Coordinates()), np.asarray(sd.GetODE2Coordinates_t())
        e = self.reference_parameters + q[self.parameter_index]
        e_t = q_t[self.parameter_index]
        e0, e1, e2, e3 = e.T
        g_local = 2.0 * np.stack([np.stack([-e1, e0, e3, -e2], -1), np.stack([-e2, -e3, e0, e1], -1),
                                  np.stack([-e3, e2, -e1, e0], -1)], 1)  # (n, 3, 4), Exudyn's EP2Glocal
        w_local = np.einsum("nij,nj->ni", g_local, e_t)
        return q_t[self.position_index], np.einsum("nij,nj->ni", rotation, w_local)


@compiled
def _node_pose(q, index, reference, k, pos, rot):
    """Position and rotation of Euler-parameter node ``k`` (rows of ``index``/``reference``)
    from the system coordinates ``q``, into pos[k], rot[k]."""
    i = index[k]
    e = np.empty(4)
    for c in range(3):
        pos[k, c] = reference[k, c] + q[i + c]
    for c in range(4):
        e[c] = reference[k, 3 + c] + q[i + 3 + c]
    ep_rotation(e, rot[k])


@compiled
def track_contact_state(q, element_index, element_reference, wheel_index, wheel_reference, radii, face_offset_m,
                        half_length_m, gap_margin_m, x_margins_m, point_element, point_local, surface, planes,
                        pos, rot, wheel_pos, wheel_rot, d, want, world, heights):
    """Contact candidates of one track at the state ``q`` (compiled; the rules of
    :class:`ContactManager`): every wheel centre relative to every element's inner-face centre
    in element axes ``d`` (wheels, elements, 3) [m] and the pairs that can touch in the next
    step ``want``; the world positions of the terrain points ``world`` [m] and the surface
    heights under them ``heights`` [m]. Element and wheel poses go to the given arrays."""
    n, m = element_index.shape[0], wheel_index.shape[0]
    for i in range(n):
        _node_pose(q, element_index, element_reference, i, pos, rot)
    for k in range(m):
        _node_pose(q, wheel_index, wheel_reference, k, wheel_pos, wheel_rot)
    for k in range(m):
        for i in range(n):
            rx = wheel_pos[k, 0] - (pos[i, 0] + face_offset_m * rot[i, 0, 2])
            ry = wheel_pos[k, 1] - (pos[i, 1] + face_offset_m * rot[i, 1, 2])
            rz = wheel_pos[k, 2] - (pos[i, 2] + face_offset_m * rot[i, 2, 2])
            for c in range(3):
                d[k, i, c] = rot[i, 0, c] * rx + rot[i, 1, c] * ry + rot[i, 2, c] * rz
            want[k, i] = (d[k, i, 2] > 0.0 and d[k, i, 2] < radii[k] + gap_margin_m
                          and abs(d[k, i, 0]) < half_length_m + x_margins_m[k] and abs(d[k, i, 1]) < 0.1)
    for j in range(point_element.shape[0]):
        e = point_element[j]
        for c in range(3):
            world[j, c] = (pos[e, c] + rot[e, c, 0] * point_local[j, 0] + rot[e, c, 1] * point_local[j, 1]
                           + rot[e, c, 2] * point_local[j, 2])
        heights[j] = surface_point(surface, planes, j, world[j, 0], world[j, 1])[0]


def node_planes(model):
    """``(x, y) -> PLANES rows`` of the model's terrain at ground nodes, for a terrain without a
    compiled surface (its Python height and gradient); None otherwise."""
    tables = model.terrain_tables
    if tables is None or not tables.per_point_planes:
        return None
    soil_row = tables.soil_row(model.terrain)
    return lambda x_m, y_m: plane_rows(model.terrain, x_m, y_m, soil_row)


class NonFiniteTerrain(ValueError):
    """The terrain's height under a belt point is NaN or infinite (a broken terrain function):
    the run stops with this as its reason rather than treating the point as off the ground."""


class ContactManager:
    """Keeps the active contact set and the shear anchors of a :class:`~bunker_exudyn.model.vehicle.VehicleModel` up to date
    (create it after ``mbs.Assemble()``; on the compiled path this also binds the compiled
    object to the assembled system)."""

    def __init__(self, model, gap_margin_m: float = 5e-3, x_margin_m: float = 5e-3,
                 ground_margin_m: float = 5e-3) -> None:
        self.model = model
        self.gap_margin_m = gap_margin_m
        self.x_margin_m = x_margin_m
        self.ground_margin_m = ground_margin_m
        # shear anchors set (a point touched down) and cleared (it left the ground) since the start
        self.shear_touchdowns = self.shear_resets = 0
        self.pair_rotation = np.array(PAIR_MARKER_ROTATION)
        laws = [model.tracks["left"].wheel_laws[w] for w in WHEEL_NAMES]
        self.radii = np.array([law.radius_m for law in laws])
        # along the belt: the cylinder law touches an element wherever its overlap reaches the
        # face, up to the chord of CYLINDER_REACH_M of penetration beyond the element's end
        self.x_margins = np.array([x_margin_m + (math.sqrt(law.radius_m ** 2 - (law.radius_m - CYLINDER_REACH_M) ** 2)
                                                 if law.kind == 1 else 0.0) for law in laws])
        self.pair_active = {s: np.zeros((len(WHEEL_NAMES), len(t.element_nodes)), dtype=bool)
                            for s, t in model.tracks.items()}
        self.ground_active = {s: np.zeros(len(t.element_nodes), dtype=bool) for s, t in model.tracks.items()}
        mbs = model.mbs
        self.compiled = model.compiled_forces
        if self.compiled is not None:
            self.compiled.bind(mbs)
        tables = model.terrain_tables
        self.soil_row = tables.soil_row(model.terrain) if tables is not None and tables.per_point_planes else None
        self.surface = tables.surface
        self.node_planes = node_planes(model)  # for the ground's snapshots on a Python terrain
        self._tracks = {side: self._track_arrays(mbs, tm) for side, tm in model.tracks.items()}

    @staticmethod
    def _track_arrays(mbs, tm) -> dict:
        """Node indices, reference coordinates and work arrays of one track's contact kernel."""
        elements = RigidNodeReader(mbs, tm.element_nodes)
        wheels = RigidNodeReader(mbs, [tm.wheel_nodes[w] for w in WHEEL_NAMES])
        n, m, n_points = len(tm.element_nodes), len(WHEEL_NAMES), len(tm.points.element)

        def nodes(reader: RigidNodeReader) -> tuple[np.ndarray, np.ndarray]:
            return (reader.position_index[:, 0].astype(np.int64),
                    np.ascontiguousarray(np.hstack([reader.reference_position_m, reader.reference_parameters])))

        return {"elements": nodes(elements), "wheels": nodes(wheels), "pos": np.zeros((n, 3)),
                "rot": np.zeros((n, 3, 3)), "wheel_pos": np.zeros((m, 3)), "wheel_rot": np.zeros((m, 3, 3)),
                "d": np.zeros((m, n, 3)), "want": np.zeros((m, n), dtype=bool), "world": np.zeros((n_points, 3)),
                "heights": np.zeros(n_points)}

    def _state(self, q: np.ndarray, side: str, tm) -> dict:
        """Run the compiled contact kernel for one track; its arrays (updated in place)."""
        a = self._tracks[side]
        track_contact_state(q, *a["elements"], *a["wheels"], self.radii, self.model.inner_face_offset_m,
                            0.5 * tm.element_length_m, self.gap_margin_m, self.x_margins, tm.points.element,
                            tm.points.local_m, self.surface, tm.points.planes, a["pos"], a["rot"], a["wheel_pos"],
                            a["wheel_rot"], a["d"], a["want"], a["world"], a["heights"])
        return a

    def update(self, mbs) -> None:
        """Refresh the active sets, marker positions and anchors (call before every step)."""
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        pairs = []
        ground = []
        for side, tm in self.model.tracks.items():
            a = self._state(q, side, tm)
            if self.soil_row is not None:  # a Python terrain: tangent planes at the step's start
                world = a["world"]
                tm.points.planes[:] = plane_rows(self.model.terrain, world[:, 0], world[:, 1], self.soil_row)
                a = self._state(q, side, tm)  # heights on the refreshed planes
            pairs.append(self._update_pairs(mbs, tm, a["d"], a["want"], self.pair_active[side]))
            ground.append(self._update_ground(mbs, side, tm, a["world"], a["heights"]))
        if self.model.soil_memory is not None:  # the ground at the chosen times, once both tracks wrote
            self.model.soil_memory.snapshot_if_due(mbs.systemData.GetTime(), self.surface,
                                                   self.model.terrain_tables.soils, self.node_planes)
        if self.compiled is not None:
            self.compiled.set_pairs(*(np.concatenate(column) for column in zip(*pairs)))
            self.compiled.set_terrain_elements(np.concatenate(ground))
            q_t = np.asarray(mbs.systemData.GetODE2Coordinates_t())
            # the belt's hysteresis branches re-anchor where the step just taken reversed, and the
            # sprocket's stuck points slide where the drive's friction was at its cap
            self.compiled.update_hysteresis(q, q_t)
            self.compiled.update_sprocket_stick(q, q_t)

    def _update_pairs(self, mbs, tm, d: np.ndarray, want: np.ndarray, active_now: np.ndarray) -> tuple[np.ndarray, ...]:
        """Switch and re-place the roller-belt pairs of one track (``d``, ``want`` from
        :func:`track_contact_state`); on the compiled path, return the active pairs' (element
        node, wheel node, marker anchor, law row) for the object."""
        h2 = self.model.inner_face_offset_m
        if self.compiled is not None:
            active_now[:] = want
            k, i = np.nonzero(want)
            anchors = d[k, i] + np.array([0.0, 0.0, h2])  # element-frame marker position, as the connector's
            return tm.element_offset + i, tm.wheel_object_nodes[k], anchors, k
        for k, i in zip(*np.nonzero(want | active_now)):
            con, mk = int(tm.pair_connectors[k, i]), int(tm.pair_markers[k, i])
            if want[k, i]:
                dx, dy, dz = (float(v) for v in d[k, i])
                mbs.SetMarkerParameter(mk, "localHT", exu.HT(self.pair_rotation, [dx, dy, h2 + dz]))
                # offset in pair-marker components (x', y', z') = (x, z, -y)
                mbs.SetObjectParameter(con, "offset", [dx, dz, -dy, 0.0, 0.0, 0.0])
                if not active_now[k, i]:
                    mbs.SetObjectParameter(con, "activeConnector", True)
            else:
                mbs.SetObjectParameter(con, "activeConnector", False)
        active_now[:] = want
        return ()

    def _update_ground(self, mbs, side: str, tm, world: np.ndarray, heights: np.ndarray) -> np.ndarray:
        """Shear anchors of all points of one track, and its terrain contacts switched on where
        any point of the element is within ``ground_margin_m`` of the surface; returns the
        active elements' indices among all elements (for the compiled object)."""
        points = tm.points
        if not np.all(np.isfinite(heights)):
            k = int(np.flatnonzero(~np.isfinite(heights))[0])
            raise NonFiniteTerrain(f"terrain {getattr(self.model.terrain, 'name', '?')!r} has no finite height under "
                                   f"the {side} track at x = {world[k, 0]:.4f} m, y = {world[k, 1]:.4f} m")
        memory = self.model.soil_memory
        a = self._tracks[side]  # the track's element rotations of this step (ContactManager._state)
        if memory is not None:  # the ground remembers the step just taken; heights: the deformed surface
            memory.remember(self.surface, points.planes, self.model.terrain_tables.soils, world, a["rot"],
                            points.element, points.reals, points.state, mbs.systemData.GetTime(), heights)
        sink = heights - world[:, 2]
        gc = self.model.params.ground_contact
        if gc.shear_direction == "displacement":  # elastic-plastic shear: the plastic part flows
            plastic_shear_return(self.surface, points.planes, self.model.terrain_tables.soils, world, a["rot"],
                                 points.element, (sink > 0.0) & points.state.in_contact, points.state.anchor_m,
                                 points.state.plastic_slip_m, gc.shear_unloading_ratio)
        touchdowns, resets = update_anchors(points.state, world, sink, gc.shear_reset_height_m)
        self.shear_touchdowns += touchdowns
        self.shear_resets += resets
        want = np.maximum.reduceat(sink > -self.ground_margin_m, points.starts)
        g_active = self.ground_active[side]
        if self.compiled is None:
            for i in np.flatnonzero(want != g_active):
                mbs.SetObjectParameter(tm.ground_connectors[i], "activeConnector", bool(want[i]))
        g_active[:] = want
        return tm.element_offset + np.flatnonzero(want)

    def active_counts(self) -> dict:
        """Number of active roller pairs and terrain connectors per side (for statistics)."""
        return {s: (int(self.pair_active[s].sum()), int(self.ground_active[s].sum())) for s in self.pair_active}
