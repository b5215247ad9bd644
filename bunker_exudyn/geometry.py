"""Track-plane geometry of one track: wheel centres, links and the wrapped belt.

Coordinates are (x forward, z up) in the track plane relative to the track reference point C
(REP 103 vehicle axes); the authors' (x, y_up) values of the parameter file map directly to
(x, z) because only the lateral axis differs between the two conventions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from bunker_exudyn.params import VehicleParameters
from bunker_exudyn.track.belt import Circle, ClosedPath, bushing_stiffness, convex_hull_path, equal_chord_polygon

WHEEL_NAMES = ("sprocket", "idler_1", "idler_2", "support_roller",
               "road_wheel_1", "road_wheel_2", "road_wheel_3", "road_wheel_4")


def rotate2(v: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotate a track-plane vector counter-clockwise (x towards z) by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def cross2(a: np.ndarray, b: np.ndarray) -> float:
    """z-like component a_x b_z - a_z b_x of two track-plane vectors (CCW positive)."""
    return float(a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class TrackLayout:
    """Wheel centres and belt of one track at the initial configuration.

    Attributes
    ----------
    sprocket_arm_angle_rad : float
        Rotation of the sprocket arm about P1 from the authors' nominal pose (CCW in x-z). [rad]
    wheel_centres : dict[str, ndarray]
        (x, z) of every rolling body. [m]
    belt_vertices : ndarray (N, 2)
        Bushing points of the wrapped belt (element i spans vertex i -> i+1). [m]
    chord_m : float
        Distance between consecutive bushing points. [m]
    pretension_N : float
        Axial bushing force at the initial configuration = K_axial (chord - l_e). [N]
    path_length_m : float
        Length of the belt centre line (convex hull of the offset wheel circles). [m]
    """

    sprocket_arm_angle_rad: float
    wheel_centres: dict
    belt_vertices: np.ndarray
    chord_m: float
    pretension_N: float
    path_length_m: float


def wheel_centres(p: VehicleParameters, arm_angle_rad: float = 0.0) -> dict[str, np.ndarray]:
    """Track-plane wheel centres for a sprocket-arm rotation ``arm_angle_rad`` (others at rest)."""
    s = p.suspension
    p1 = np.array(s.sprocket_arm_pivot_m)
    sprocket = p1 + rotate2(np.array(s.sprocket_centre_m) - p1, arm_angle_rad)
    p2 = np.array(s.idler_rocker_pivot_m)
    fb, rb = np.array(s.front_bogie_pivot_m), np.array(s.rear_bogie_pivot_m)
    fo, ro = np.array(s.bogie_front_wheel_offset_m), np.array(s.bogie_rear_wheel_offset_m)
    # authors' numbering: Road_wheel_1/2 on the front bogie (rear/front), 3/4 on the rear bogie
    return {
        "sprocket": sprocket,
        "idler_1": p2 + np.array(s.idler_1_offset_m),
        "idler_2": p2 + np.array(s.idler_2_offset_m),
        "support_roller": np.array(s.support_roller_centre_m),
        "road_wheel_1": fb + ro,
        "road_wheel_2": fb + fo,
        "road_wheel_3": rb + ro,
        "road_wheel_4": rb + fo,
    }


def wheel_parameters(p: VehicleParameters, name: str):
    """The :class:`Wheel` parameters of wheel ``name``."""
    return getattr(p.wheels, "road_wheel" if name.startswith("road_wheel") else name)


def belt_path(p: VehicleParameters, centres: dict[str, np.ndarray], n_elements: int) -> ClosedPath:
    """Belt centre line: convex hull of the wheel circles offset by half the belt thickness.

    On wheels the belt wraps (arc longer than one element) the circle radius is enlarged to
    sqrt(rho^2 + (l/2)^2) so that the polygon's chords, not its vertices, are tangent to the
    circle rho = R + h/2: element mid-points then just touch the wheel instead of penetrating it.
    """
    h2 = 0.5 * p.belt.thickness_m
    le = p.belt.length_m / n_elements
    base = {k: Circle(tuple(c), wheel_parameters(p, k).radius_m + h2) for k, c in centres.items()}
    first = convex_hull_path(list(base.values()))
    wrapped = set()
    for piece in first.pieces:
        if hasattr(piece, "sweep") and piece.length > le:
            for k, c in base.items():
                if np.allclose(piece.centre, c.centre) and abs(piece.radius - c.radius) < 1e-12:
                    wrapped.add(k)
    circles = [Circle(c.centre, math.sqrt(c.radius ** 2 + 0.25 * le ** 2) if k in wrapped else c.radius)
               for k, c in base.items()]
    return convex_hull_path(circles)


def _spring_torque_about(pivot: np.ndarray, on_moving: np.ndarray, other: np.ndarray, k: float, l0: float) -> float:
    """Torque about ``pivot`` (CCW in x-z) of a spring pulling ``on_moving`` towards ``other``."""
    d = other - on_moving
    length = float(np.linalg.norm(d))
    force = k * (length - l0) * d / length  # tension > 0 pulls the moving end towards the other
    return cross2(on_moving - pivot, force)


def layout_track(p: VehicleParameters, n_elements: int, pretension_N: float | None = None) -> TrackLayout:
    """Wrap the belt around the wheels for ``n_elements`` elements.

    The sprocket arm (the tensioner, spring S0) is rotated about P1 until the belt closes with
    equal chords at the requested axial pretension. With ``pretension_N=None`` the pretension is
    the one that balances spring S0 on the arm (static equilibrium of the arm about P1 under the
    belt tension acting on the sprocket and the S0 force), solved together with the geometry.

    Parameters
    ----------
    p : VehicleParameters
    n_elements : int
        Number of belt elements N (>= 20).
    pretension_N : float or None
        Axial bushing force at the start. [N]
    """
    if n_elements < 20:
        raise ValueError(f"elements per track must be >= 20 (got {n_elements})")
    le = p.belt.length_m / n_elements
    k_axial = bushing_stiffness(p.belt, le).stiffness[0]
    s = p.suspension
    p1 = np.array(s.sprocket_arm_pivot_m)
    spring = s.sprocket_arm_spring

    def geometry(angle: float):
        centres = wheel_centres(p, angle)
        path = belt_path(p, centres, n_elements)
        verts, chord = equal_chord_polygon(path, n_elements)
        return centres, path, verts, chord

    def tension(angle: float) -> float:
        return k_axial * (geometry(angle)[3] - le)

    def arm_balance(angle: float) -> float:
        centres, path, verts, chord = geometry(angle)
        t = k_axial * (chord - le)
        tau_s = _spring_torque_about(p1, p1 + rotate2(np.array(spring.point_on_moving_m) - p1, angle),
                                     np.array(spring.point_on_other_m), spring.stiffness_N_per_m,
                                     spring.free_length_m)
        return tau_s + cross2(centres["sprocket"] - p1, sprocket_belt_force(verts, centres["sprocket"], t))

    if pretension_N is None:
        target = arm_balance
    else:
        target = lambda a: tension(a) - pretension_N  # noqa: E731
    # bracket by scanning forward rotations (the nominal pose makes the path too long, facts
    # §4.5), then backward ones
    grid = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, -0.05, -0.1, -0.2, -0.3]
    lo = hi = None
    for a0, a1 in zip(grid[:10], grid[1:10]):
        if target(a0) * target(a1) <= 0.0:
            lo, hi = a0, a1
            break
    if lo is None:
        for a0, a1 in zip([0.0] + grid[10:-1], grid[10:]):
            if target(a0) * target(a1) <= 0.0:
                lo, hi = a1, a0
                break
    if lo is None:
        raise ValueError("cannot wrap the belt: no sprocket-arm angle in [-0.3, 0.6] rad closes it "
                         "at the requested pretension (check belt length and wheel geometry)")
    angle = brentq(target, lo, hi, xtol=1e-13)
    centres, path, verts, chord = geometry(angle)
    return TrackLayout(angle, centres, verts, chord, k_axial * (chord - le), path.length)


def sprocket_belt_force(vertices: np.ndarray, sprocket_centre: np.ndarray, tension_N: float) -> np.ndarray:
    """Resultant belt force on the sprocket: tension along the two strands leaving its wrap. [N]

    The wrap is the run of vertices within ~1.5 sprocket radii of its centre; the strands are the
    polygon edges entering and leaving that run.
    """
    d = np.linalg.norm(vertices - sprocket_centre[None, :], axis=1)
    near = d < 1.05 * d.min() + 0.01
    n = len(vertices)
    idx = np.flatnonzero(near)
    # first and last vertex of the contiguous wrap (with wrap-around)
    start = next(i for i in idx if not near[(i - 1) % n])
    end = next(i for i in idx if not near[(i + 1) % n])
    u_in = vertices[start] - vertices[(start - 1) % n]
    u_out = vertices[(end + 1) % n] - vertices[end]
    u_in, u_out = u_in / np.linalg.norm(u_in), u_out / np.linalg.norm(u_out)
    return tension_N * (u_out - u_in)


def effective_rolling_radius(p: VehicleParameters, layout: TrackLayout) -> float:
    """No-slip rolling radius of the discretised belt on the sprocket: chord / pitch angle. [m]

    Each element's inner face touches the sprocket at its contact radius R, so element chords
    are tangent to rho = R + h/2 and consecutive elements are phi = 2 atan(c / (2 rho)) apart
    on the sprocket; the belt advances one chord c per phi: r = c / phi (-> rho for N -> inf;
    0.0867 m for N = 80, close to the 0.0864 m implied by the recorded inputs).
    """
    rho = p.wheels.sprocket.radius_m + 0.5 * p.belt.thickness_m
    c = layout.chord_m
    return c / (2.0 * math.atan(c / (2.0 * rho)))
