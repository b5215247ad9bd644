"""Once-per-step management of the contact connectors (Exudyn adapter, vectorised numpy).

Between time steps it
* switches roller-belt pairs on only where the wheel can touch the element in this step (wheel
  centre on the inner side, normal gap below ``gap_margin_m``, within ``x_margin_m`` of the
  element's length) and off elsewhere: a switched-off pair has zero normal force anyway
  (no penetration) and its smoothing factor is below 5e-5, so the error is that small;
* re-places the element-side marker of every active pair at the wheel centre (see
  :mod:`bunker_exudyn.track.roller_contact`);
* switches each element's terrain connector on when any of its points is within
  ``ground_margin_m`` of the surface, and sets or clears the shear anchors of the points.

A pair that is switched off between steps could only start touching within one step if the
relative approach exceeded the margin in one step (5 mm per ms = 5 m/s), far above any speed here.
"""
from __future__ import annotations

import numpy as np
import exudyn as exu

from bunker_exudyn.geometry import WHEEL_NAMES
from bunker_exudyn.terramechanics.contact import update_anchors
from bunker_exudyn.track.roller_contact import PAIR_MARKER_ROTATION


class ContactManager:
    """Keeps the active contact set and the shear anchors of a :class:`VehicleModel` up to date."""

    def __init__(self, model, gap_margin_m: float = 5e-3, x_margin_m: float = 5e-3,
                 ground_margin_m: float = 5e-3) -> None:
        self.model = model
        self.gap_margin_m = gap_margin_m
        self.x_margin_m = x_margin_m
        self.ground_margin_m = ground_margin_m
        self.pair_rotation = np.array(PAIR_MARKER_ROTATION)
        self.radii = np.array([model.tracks["left"].wheel_laws[w].radius_m for w in WHEEL_NAMES])
        self.pair_active = {s: np.zeros_like(t.pair_connectors, dtype=bool) for s, t in model.tracks.items()}
        self.ground_active = {s: np.zeros(len(t.ground_connectors), dtype=bool) for s, t in model.tracks.items()}
        self.local_points = {s: [np.array([p.position_m for p in pts]).reshape(-1, 3) for pts in t.contact_points]
                             for s, t in model.tracks.items()}

    @staticmethod
    def node_states(mbs, nodes) -> tuple[np.ndarray, np.ndarray]:
        """Positions (n, 3) and rotation matrices (n, 3, 3) of ``nodes``."""
        pos = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.Position) for n in nodes])
        rot = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.RotationMatrix) for n in nodes]).reshape(-1, 3, 3)
        return pos, rot

    def update(self, mbs) -> None:
        """Refresh the active sets, marker positions and anchors (call before every step)."""
        h2 = self.model.inner_face_offset_m
        terrain = self.model.terrain
        for side, tm in self.model.tracks.items():
            pos, rot = self.node_states(mbs, tm.element_nodes)
            wpos = np.array([mbs.GetNodeOutput(tm.wheel_nodes[w], exu.OutputVariableType.Position) for w in WHEEL_NAMES])
            n_face = pos + h2 * rot[:, :, 2]
            le2 = 0.5 * tm.element_length_m
            active_now = self.pair_active[side]
            for k in range(len(WHEEL_NAMES)):
                d = np.einsum("nji,nj->ni", rot, wpos[k][None, :] - n_face)
                want = ((d[:, 2] > 0.0) & (d[:, 2] < self.radii[k] + self.gap_margin_m)
                        & (np.abs(d[:, 0]) < le2 + self.x_margin_m) & (np.abs(d[:, 1]) < 0.1))
                for i in np.flatnonzero(want | active_now[k]):
                    con, mk = int(tm.pair_connectors[k, i]), int(tm.pair_markers[k, i])
                    if want[i]:
                        dx, dy, dz = (float(v) for v in d[i])
                        mbs.SetMarkerParameter(mk, "localHT", exu.HT(self.pair_rotation, [dx, dy, h2 + dz]))
                        # offset in pair-marker components (x', y', z') = (x, z, -y)
                        mbs.SetObjectParameter(con, "offset", [dx, dz, -dy, 0.0, 0.0, 0.0])
                        if not active_now[k, i]:
                            mbs.SetObjectParameter(con, "activeConnector", True)
                    else:
                        mbs.SetObjectParameter(con, "activeConnector", False)
                active_now[k] = want
            g_active = self.ground_active[side]
            for i, (con, state) in enumerate(zip(tm.ground_connectors, tm.point_states)):
                pts = self.local_points[side][i]
                world = pos[i][None, :] + pts @ rot[i].T
                heights = np.array([terrain.height(x, y) for x, y in world[:, :2]])
                sink = heights - world[:, 2]
                update_anchors(state, world, sink)
                want = bool(np.any(sink > -self.ground_margin_m))
                if want != g_active[i]:
                    mbs.SetObjectParameter(con, "activeConnector", want)
                    g_active[i] = want

    def active_counts(self) -> dict:
        """Number of active roller pairs and terrain connectors per side (for statistics)."""
        return {s: (int(self.pair_active[s].sum()), int(self.ground_active[s].sum())) for s in self.pair_active}
