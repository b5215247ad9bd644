"""Once-per-step management of the contacts (Exudyn adapter, vectorised numpy).

Between time steps it
* switches roller-belt pairs on only where the wheel can touch the element in this step (wheel
  centre on the inner side, normal gap below ``gap_margin_m``, within ``x_margin_m`` of the
  element's length) and off elsewhere: a switched-off pair has zero normal force anyway
  (no penetration) and its smoothing factor is below 5e-5, so the error is that small;
* re-places the element-side marker of every active pair at the wheel centre (see
  :mod:`bunker_exudyn.track.roller_contact`);
* switches each element's terrain contact on when any of its points is within
  ``ground_margin_m`` of the surface, and sets or clears the shear anchors of the points;
* on a terrain without a compiled surface, refreshes every point's tangent plane (see
  :mod:`bunker_exudyn.terramechanics.surface`, kind PLANES).

The same rules serve both force paths: on the compiled path they fill the index tables of the
compiled object (:class:`~bunker_exudyn.compiled_forces.CompiledForces`), on the reference path
they switch and re-place Exudyn connectors.

It reads the node states from the coordinate vector in one call (:class:`RigidNodeReader`) and
treats all contact points of a track as one array (the per-element shear states are views into
it), so a step costs about 1 ms instead of 5.5 (measured, N = 80; the per-element Python loop
was 13 % of the solve time).

A pair that is switched off between steps could only start touching within one step if the
relative approach exceeded the margin in one step (5 mm per ms = 5 m/s), far above any speed here.
"""
from __future__ import annotations

import numpy as np
import exudyn as exu

from bunker_exudyn.geometry import WHEEL_NAMES
from bunker_exudyn.terramechanics.contact import update_anchors
from bunker_exudyn.terramechanics.surface import plane_rows
from bunker_exudyn.terramechanics.terrain import surface_heights
from bunker_exudyn.track.roller_contact import PAIR_MARKER_ROTATION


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


class NonFiniteTerrain(ValueError):
    """The terrain's height under a belt point is NaN or infinite (a broken terrain function):
    the run stops with this as its reason rather than treating the point as off the ground."""


class ContactManager:
    """Keeps the active contact set and the shear anchors of a :class:`VehicleModel` up to date
    (create it after ``mbs.Assemble()``; on the compiled path this also binds the compiled
    object to the assembled system)."""

    def __init__(self, model, gap_margin_m: float = 5e-3, x_margin_m: float = 5e-3,
                 ground_margin_m: float = 5e-3) -> None:
        self.model = model
        self.gap_margin_m = gap_margin_m
        self.x_margin_m = x_margin_m
        self.ground_margin_m = ground_margin_m
        self.pair_rotation = np.array(PAIR_MARKER_ROTATION)
        self.radii = np.array([model.tracks["left"].wheel_laws[w].radius_m for w in WHEEL_NAMES])
        self.pair_active = {s: np.zeros((len(WHEEL_NAMES), len(t.element_nodes)), dtype=bool)
                            for s, t in model.tracks.items()}
        self.ground_active = {s: np.zeros(len(t.element_nodes), dtype=bool) for s, t in model.tracks.items()}
        mbs = model.mbs
        self.elements = {s: RigidNodeReader(mbs, t.element_nodes) for s, t in model.tracks.items()}
        self.wheels = {s: RigidNodeReader(mbs, [t.wheel_nodes[w] for w in WHEEL_NAMES]) for s, t in model.tracks.items()}
        self.compiled = model.compiled_forces
        if self.compiled is not None:
            self.compiled.bind(mbs)
        tables = model.terrain_tables
        self.soil_row = tables.soil_row(model.terrain) if tables is not None and tables.per_point_planes else None

    def update(self, mbs) -> None:
        """Refresh the active sets, marker positions and anchors (call before every step)."""
        pairs = []
        ground = []
        for side, tm in self.model.tracks.items():
            pos, rot = self.elements[side].read(mbs)
            pairs.append(self._update_pairs(mbs, side, tm, pos, rot))
            ground.append(self._update_ground(mbs, side, tm, pos, rot))
        if self.compiled is not None:
            self.compiled.set_pairs(*(np.concatenate(column) for column in zip(*pairs)))
            self.compiled.set_terrain_elements(np.concatenate(ground))

    def _update_pairs(self, mbs, side: str, tm, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, ...]:
        """Switch and re-place the roller-belt pairs of one track; on the compiled path, return
        the active pairs' (element node, wheel node, marker anchor, law row) for the object."""
        h2 = self.model.inner_face_offset_m
        wpos = self.wheels[side].read(mbs)[0]
        n_face = pos + h2 * rot[:, :, 2]
        le2 = 0.5 * tm.element_length_m
        active_now = self.pair_active[side]
        # wheel centres relative to every element's inner-face centre, element frame: [wheel, element]
        d = np.einsum("nji,knj->kni", rot, wpos[:, None, :] - n_face[None, :, :])
        want = ((d[..., 2] > 0.0) & (d[..., 2] < self.radii[:, None] + self.gap_margin_m)
                & (np.abs(d[..., 0]) < le2 + self.x_margin_m) & (np.abs(d[..., 1]) < 0.1))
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

    def _update_ground(self, mbs, side: str, tm, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """Shear anchors of all points of one track, and its terrain contacts switched on where
        any point of the element is within ``ground_margin_m`` of the surface; returns the
        active elements' indices among all elements (for the compiled object)."""
        points = tm.points
        world = points.world(pos, rot)
        if self.soil_row is not None:  # a Python terrain: tangent planes at the step's start
            points.planes[:] = plane_rows(self.model.terrain, world[:, 0], world[:, 1], self.soil_row)
        heights = surface_heights(self.model.terrain, world[:, 0], world[:, 1])
        if not np.all(np.isfinite(heights)):
            k = int(np.flatnonzero(~np.isfinite(heights))[0])
            raise NonFiniteTerrain(f"terrain {getattr(self.model.terrain, 'name', '?')!r} has no finite height under "
                                   f"the {side} track at x = {world[k, 0]:.4f} m, y = {world[k, 1]:.4f} m")
        sink = heights - world[:, 2]
        update_anchors(points.state, world, sink)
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
