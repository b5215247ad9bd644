"""The belt's contact points with the ground: where they sit on an element (the grouser
section's faces, tips and flat), their per-point state (shear anchors, contact flags, the planes
of the terrain under them) and the tables the compiled contact law reads
(:func:`~bunker_exudyn.physics.element_contact.element_terrain_wrench`, paper Sec. 2.4).
Split from :mod:`bunker_exudyn.physics.element_contact`, which re-exports these names.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bunker_exudyn.params.surface import PLANE_COLUMNS
from bunker_exudyn.params.vehicle import Belt
from bunker_exudyn.physics.belt import GrouserSection, ground_rubber_stiffness


@dataclass(frozen=True)
class ContactPoint:
    """One terrain contact point of an element (element frame, origin at the element centre).

    Attributes
    ----------
    position_m : tuple
        (x along, y lateral, z normal) of the point; the outer face is at z = -h/2. [m]
    area_m2 : float
        Area carried by the point. [m^2]
    rubber_stiffness_Pa_per_m : float
        k_r = E / (rubber thickness under the point). [Pa/m]
    is_grouser : bool
    part : int
        Transversal part index, 0 at the +y (left) edge.
    edge : int
        +1 for the part at the +y edge, -1 at the -y edge, 0 inside (both for a single part).
    face_front, face_back : bool
        Grouser faces in this element (grouser points only).
    height_cap_m : float
        Cap of the bulldozing height: element thickness (flat) or grouser height. [m]
    edge_length_m : float
        Length of the element edge along the belt carried by the point (l_e flat, lg grouser). [m]
    strip_width_m : float
        Width of the point's transversal part, w_e / n (grouser face width). [m]
    footprint_x_m, footprint_length_m : float or None
        The rectangle of ground the point presses (for the soil's memory,
        :mod:`bunker_exudyn.physics.soil_memory`): its centre along the element x and its length,
        times ``strip_width_m``; None: centred on the point, ``edge_length_m`` long. A flat
        point of the belt stands for its whole element face (the grouser tip, deeper, overrides
        its own part). [m]
    """

    position_m: tuple[float, float, float]
    area_m2: float
    rubber_stiffness_Pa_per_m: float
    is_grouser: bool
    part: int
    edge: int
    face_front: bool
    face_back: bool
    height_cap_m: float
    edge_length_m: float
    strip_width_m: float
    footprint_x_m: float | None = None
    footprint_length_m: float | None = None


def element_contact_points(section: GrouserSection, belt: Belt, element_length_m: float,
                           parts: int, rubber_compression: str) -> list[ContactPoint]:
    """Contact points of one element: per part a flat point and, with a grouser, a tip point.

    Positions follow the paper's Sec. 2.4 (O_i,1 at cm1, O_i,2 at cm2 and -h_g), expressed from
    the element centre; rubber stiffness from
    :func:`~bunker_exudyn.physics.belt.ground_rubber_stiffness` (``GroundContact.rubber_compression``;
    "unconfined": k_r = E/(h/2) for the flat face and E/(h/2 + h_g) at a grouser tip,
    docs/authors_model.md §6.2).
    """
    h, b, hg = belt.thickness_m, belt.width_m, belt.grouser_height_m
    k_flat, k_tip = ground_rubber_stiffness(belt, rubber_compression)
    le = element_length_m
    strip = b / parts
    points = []
    for i in range(parts):
        y = 0.5 * b - (i + 0.5) * strip
        edge = (1 if i == 0 else 0) - (1 if i == parts - 1 else 0)
        if parts == 1:
            edge = 2  # both edges belong to the single part
        a_g = section.length_m * strip
        a_f = le * strip - a_g
        x_f = section.free_centre_m - 0.5 * le
        if a_f > 1e-12:
            points.append(ContactPoint((x_f, y, -0.5 * h), a_f, k_flat, False,
                                       i, edge, False, False, h, le, strip, 0.0, le))
        if section.has_grouser:
            points.append(ContactPoint((section.centre_m - 0.5 * le, y, -0.5 * h - hg), a_g,
                                       k_tip, True, i, edge,
                                       section.front_face, section.back_face, hg, section.length_m, strip))
    return points


@dataclass
class PointState:
    """Per-element contact state owned by the contact manager (mutable, numpy arrays).

    Attributes
    ----------
    anchor_m : ndarray (n_points, 3)
        World position of each point when its contact began. [m]
    in_contact : ndarray (n_points,) of bool
        Whether the anchor is valid (point was in contact at the last step start).
    max_sinkage_m : ndarray (n_points,) or None
        On a soil with memory: the deepest soil sinkage z_u of the ground under each point in
        contact, carried with the point since its contact began (as its anchor is), so that the
        law sees the point's own state and not the grid's interpolation of it; -1 (or None for
        all points) where the law reads the ground's grid (:mod:`bunker_exudyn.physics.soil_memory`). [m]
    plastic_slip_m : ndarray (n_points,) or None
        With the elastic-plastic shear (``GroundContact.shear_direction = "displacement"``): the
        plastic shear slip kappa each point accumulated since its contact began; its anchor is then
        the origin of the elastic shear displacement (:func:`~bunker_exudyn.physics.laws.plastic_return`).
        None: zero for all points. [m]
    """

    anchor_m: np.ndarray
    in_contact: np.ndarray
    max_sinkage_m: np.ndarray | None = None
    plastic_slip_m: np.ndarray | None = None


class TrackPoints:
    """All terrain contact points of one track as one array (for the once-per-step update).

    Attributes
    ----------
    element : ndarray (n_points,) of int
        Element index of each point. [-]
    starts : ndarray (n_elements,) of int
        Index of each element's first point. [-]
    local_m : ndarray (n_points, 3)
        Point positions in their element's body frame. [m]
    state : PointState
        Shear state of all points; ``states[i]`` (element i's, read by its terrain user
        function) is a view into it, so updating ``state`` in place updates every element.
    states : list of PointState
    """

    def __init__(self, contact_points: list[list["ContactPoint"]], buffers: tuple | None = None) -> None:
        counts = [len(pts) for pts in contact_points]
        if min(counts, default=0) < 1:
            raise ValueError("TrackPoints: every element needs at least one contact point")
        self.element = np.repeat(np.arange(len(counts)), counts)
        self.starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)
        self.local_m = np.array([p.position_m for pts in contact_points for p in pts], dtype=float).reshape(-1, 3)
        self.counts = np.asarray(counts, dtype=int)
        n = len(self.element)
        # anchors, contact flags and tangent planes (of a terrain without a compiled surface,
        # refreshed once per step); views into shared arrays when ``buffers`` are given
        anchor, in_contact, planes, max_sinkage, plastic = buffers if buffers is not None else (
            np.zeros((n, 3)), np.zeros(n, dtype=bool), np.zeros((n, PLANE_COLUMNS)), np.full(n, -1.0), np.zeros(n))
        self.state = PointState(anchor_m=anchor, in_contact=in_contact, max_sinkage_m=max_sinkage,
                                plastic_slip_m=plastic)
        self.states = [PointState(anchor_m=self.state.anchor_m[s:s + c], in_contact=self.state.in_contact[s:s + c],
                                  max_sinkage_m=self.state.max_sinkage_m[s:s + c],
                                  plastic_slip_m=self.state.plastic_slip_m[s:s + c])
                       for s, c in zip(self.starts, counts)]
        self.reals, self.ints = point_tables([p for pts in contact_points for p in pts])
        self.planes = planes

    @classmethod
    def shared(cls, tracks: list[list[list["ContactPoint"]]]) -> tuple[list["TrackPoints"], "TrackPoints"]:
        """TrackPoints of several tracks whose state arrays are views into those of one
        TrackPoints over all their elements (returned second, elements in track order), so that
        a kernel over all tracks and the per-track updates see the same memory."""
        joint = cls([pts for track in tracks for pts in track])
        parts, start = [], 0
        for track in tracks:
            n = sum(len(pts) for pts in track)
            views = (joint.state.anchor_m[start:start + n], joint.state.in_contact[start:start + n],
                     joint.planes[start:start + n], joint.state.max_sinkage_m[start:start + n],
                     joint.state.plastic_slip_m[start:start + n])
            parts.append(cls(track, views))
            start += n
        return parts, joint

    def element_views(self, element: int) -> tuple[np.ndarray, ...]:
        """Element ``element``'s rows of (reals, ints, anchors, contact flags, point memory, plastic
        slip, planes): views into the track's arrays, so in-place updates of the track reach them."""
        s, c = self.starts[element], self.counts[element]
        return (self.reals[s:s + c], self.ints[s:s + c], self.state.anchor_m[s:s + c], self.state.in_contact[s:s + c],
                self.state.max_sinkage_m[s:s + c], self.state.plastic_slip_m[s:s + c], self.planes[s:s + c])

    def world(self, position_m: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """World positions (n_points, 3) of the points for element centres ``position_m``
        (n_elements, 3) [m] and rotation matrices ``rotation`` (n_elements, 3, 3). [m]"""
        return position_m[self.element] + np.einsum("nij,nj->ni", rotation[self.element], self.local_m)


@dataclass
class PointOutput:
    """Last evaluated per-point quantities, for result channels (written by the user function)."""

    total_sinkage_m: np.ndarray
    soil_sinkage_m: np.ndarray
    rubber_deflection_m: np.ndarray
    pressure_Pa: np.ndarray
    shear_stress_Pa: np.ndarray


def point_tables(points: list[ContactPoint]) -> tuple[np.ndarray, np.ndarray]:
    """The contact points as a float table (n, 10) and an integer table (n, 5) (columns ``PT_*``)."""
    reals = np.array([[*pt.position_m, pt.area_m2, pt.rubber_stiffness_Pa_per_m, pt.height_cap_m, pt.edge_length_m,
                       pt.strip_width_m, pt.position_m[0] if pt.footprint_x_m is None else pt.footprint_x_m,
                       pt.edge_length_m if pt.footprint_length_m is None else pt.footprint_length_m]
                      for pt in points], dtype=float).reshape(-1, 10)
    ints = np.array([[int(pt.is_grouser), pt.part, pt.edge, int(pt.face_front), int(pt.face_back)] for pt in points],
                    dtype=np.int64).reshape(-1, 5)
    return reals, ints
