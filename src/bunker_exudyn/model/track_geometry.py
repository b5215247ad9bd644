"""Track-plane geometry of one track: wheel centres, links and the wrapped belt.

Coordinates are (x forward, z up) in the track plane relative to the track reference point C
(REP 103 vehicle axes); the authors' (x, y_up) values of the parameter file map directly to
(x, z) because only the lateral axis differs between the two conventions.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from bunker_exudyn.io.disk_cache import cached
from bunker_exudyn.io.results import source_sha256
from bunker_exudyn.params.vehicle import VehicleParameters
from bunker_exudyn.physics.belt import (
    Circle, ClosedPath, bushing_stiffness, convex_hull_path, equal_chord_polygon)
from bunker_exudyn.physics.roller_contact import roller_contact_law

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
    idler_rocker_angle_rad: float = 0.0
    contact_deflection_m: dict = None  # type: ignore[assignment]


def wheel_centres(p: VehicleParameters, arm_angle_rad: float = 0.0, rocker_angle_rad: float = 0.0
                  ) -> dict[str, np.ndarray]:
    """Track-plane wheel centres for sprocket-arm and idler-rocker rotations (CCW in x-z). [m]"""
    s = p.suspension
    p1 = np.array(s.sprocket_arm_pivot_m)
    sprocket = p1 + rotate2(np.array(s.sprocket_centre_m) - p1, arm_angle_rad)
    p2 = np.array(s.idler_rocker_pivot_m)
    fb, rb = np.array(s.front_bogie_pivot_m), np.array(s.rear_bogie_pivot_m)
    fo, ro = np.array(s.bogie_front_wheel_offset_m), np.array(s.bogie_rear_wheel_offset_m)
    # authors' numbering: Road_wheel_1/2 on the front bogie (rear/front), 3/4 on the rear bogie
    return {
        "sprocket": sprocket,
        "idler_1": p2 + rotate2(np.array(s.idler_1_offset_m), rocker_angle_rad),
        "idler_2": p2 + rotate2(np.array(s.idler_2_offset_m), rocker_angle_rad),
        "support_roller": np.array(s.support_roller_centre_m),
        "road_wheel_1": fb + ro,
        "road_wheel_2": fb + fo,
        "road_wheel_3": rb + ro,
        "road_wheel_4": rb + fo,
    }


def wheel_parameters(p: VehicleParameters, name: str):
    """The :class:`~bunker_exudyn.params.vehicle.Wheel` parameters of wheel ``name``."""
    return getattr(p.wheels, "road_wheel" if name.startswith("road_wheel") else name)


def wrapped_wheels(p: VehicleParameters, centres: dict[str, np.ndarray], n_elements: int) -> set[str]:
    """The wheels the belt wraps: those whose arc of the belt centre line (the convex hull of the
    wheel circles offset by h/2) is longer than one element."""
    h2 = 0.5 * p.belt.thickness_m
    le = p.belt.length_m / n_elements
    base = {k: Circle(tuple(c), wheel_parameters(p, k).radius_m + h2) for k, c in centres.items()}
    wrapped = set()
    for piece in convex_hull_path(list(base.values())).pieces:
        if hasattr(piece, "sweep") and piece.length > le:
            for k, c in base.items():
                if np.allclose(piece.centre, c.centre) and abs(piece.radius - c.radius) < 1e-12:
                    wrapped.add(k)
    return wrapped


def belt_path(p: VehicleParameters, centres: dict[str, np.ndarray], n_elements: int,
              penetration_m: dict[str, float] | None = None) -> ClosedPath:
    """Belt centre line: convex hull of the wheel circles offset by half the belt thickness.

    On wheels the belt wraps (arc longer than one element) the circle radius is enlarged to
    sqrt(rho^2 + (l/2)^2) so that the polygon's chords, not its vertices, are tangent to the
    circle rho = R + h/2: element mid-points then just touch the wheel instead of penetrating it.
    ``penetration_m`` moves them that much into the wheel (the static contact deflection).
    """
    penetration_m = penetration_m or {}
    h2 = 0.5 * p.belt.thickness_m
    le = p.belt.length_m / n_elements
    base = {k: Circle(tuple(c), wheel_parameters(p, k).radius_m + h2) for k, c in centres.items()}
    wrapped = wrapped_wheels(p, centres, n_elements)
    circles = [Circle(c.centre, math.sqrt((c.radius - penetration_m.get(k, 0.0)) ** 2 + 0.25 * le ** 2)
                      if k in wrapped else c.radius) for k, c in base.items()]
    return convex_hull_path(circles)


def _spring_torque_about(pivot: np.ndarray, on_moving: np.ndarray, other: np.ndarray, k: float, l0: float) -> float:
    """Torque about ``pivot`` (CCW in x-z) of a spring pulling ``on_moving`` towards ``other``."""
    d = other - on_moving
    length = float(np.linalg.norm(d))
    force = k * (length - l0) * d / length  # tension > 0 pulls the moving end towards the other
    return cross2(on_moving - pivot, force)


def vertex_wheel_forces(p: VehicleParameters, vertices: np.ndarray, centres: dict[str, np.ndarray],
                        tension_N: float) -> dict[str, np.ndarray]:
    """Resultant belt force on each wheel for a uniform belt tension. [N]

    At vertex k the tension of the two adjoining chords gives the inward force
    T (u_k - u_(k-1)); it is carried by the wheel nearest to the vertex if the vertex lies within
    one element length of that wheel's contact circle (free spans carry none).
    """
    n = len(vertices)
    u = np.roll(vertices, -1, axis=0) - vertices
    u /= np.linalg.norm(u, axis=1)[:, None]
    bend = tension_N * (u - np.roll(u, 1, axis=0))
    le = p.belt.length_m / n
    h2 = 0.5 * p.belt.thickness_m
    out = {k: np.zeros(2) for k in centres}
    names = list(centres)
    radii = np.array([wheel_parameters(p, w).radius_m + h2 for w in names])
    cen = np.array([centres[w] for w in names])
    for k in range(n):
        gaps = np.linalg.norm(vertices[k][None, :] - cen, axis=1) - radii
        j = int(np.argmin(gaps))
        if gaps[j] < le:
            out[names[j]] += bend[k]
    return out


def _spring_end(pivot: np.ndarray, point: tuple, angle: float) -> np.ndarray:
    return pivot + rotate2(np.array(point) - pivot, angle)


def _bracket_root(fun, grid: list[float], what: str) -> float:
    """Root of ``fun`` in the first interval of ``grid`` where it changes sign."""
    prev = fun(grid[0])
    for g0, g1 in zip(grid[:-1], grid[1:]):
        cur = fun(g1)
        if prev * cur <= 0.0:
            return brentq(fun, g0, g1, xtol=1e-12)
        prev = cur
    raise ValueError(f"cannot wrap the belt: {what} has no root in [{grid[0]}, {grid[-1]}] rad")


def _layout_to_json(layout: TrackLayout) -> dict:
    return {"arm": layout.sprocket_arm_angle_rad, "centres": {k: v.tolist() for k, v in layout.wheel_centres.items()},
            "vertices": layout.belt_vertices.tolist(), "chord": layout.chord_m, "pretension": layout.pretension_N,
            "path": layout.path_length_m, "rocker": layout.idler_rocker_angle_rad,
            "deflection": dict(layout.contact_deflection_m or {})}


def _json_numbers(value, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` (decoded JSON) as a float array of ``shape``; ValueError unless every entry is
    a finite JSON number (a boolean is not a number here)."""
    array = np.array(value, dtype=object)
    if array.shape != shape or not all(type(x) in (int, float) and math.isfinite(x) for x in array.flat):
        raise ValueError(f"not {shape} finite numbers")
    return array.astype(float)


def _winding_contains(polygon: np.ndarray, point: np.ndarray) -> bool:
    """True if ``point`` (x, z) lies inside the closed ``polygon`` (N, 2) (winding number)."""
    winding = 0
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        cross = (b[0] - a[0]) * (point[1] - a[1]) - (point[0] - a[0]) * (b[1] - a[1])
        if a[1] <= point[1] < b[1] and cross > 0.0:
            winding += 1
        elif b[1] <= point[1] < a[1] and cross < 0.0:
            winding -= 1
    return winding != 0


def _layout_from_json(entry: dict, n_elements: int) -> TrackLayout:
    """The cached layout, or ValueError when the entry is not a layout of ``n_elements`` that
    could have been wrapped: every field of its type, finite, the chords equal (to 1e-8: the
    wrapping closes to 1 pm), the belt's path about N chords long, the contact deflections
    within 1 cm, and every wheel inside the belt."""
    if not isinstance(entry, dict) or not isinstance(entry.get("centres"), dict) \
            or not isinstance(entry.get("deflection"), dict):
        raise ValueError("not a layout entry")
    vertices = _json_numbers(entry["vertices"], (n_elements, 2))
    if set(entry["centres"]) != set(WHEEL_NAMES):
        raise ValueError("not the wheels of this track")
    centres = {k: _json_numbers(v, (2,)) for k, v in entry["centres"].items()}
    arm, chord, tension, path, rocker = (float(_json_numbers(entry[k], ())) for k in
                                         ("arm", "chord", "pretension", "path", "rocker"))
    deflection = {k: float(_json_numbers(v, ())) for k, v in entry["deflection"].items()}
    chords = np.linalg.norm(np.roll(vertices, -1, axis=0) - vertices, axis=1)
    if (chord <= 0.0 or np.abs(chords / chord - 1.0).max() > 1e-8 or not 0.9 < n_elements * chord / path < 1.1
            or not set(deflection) <= set(WHEEL_NAMES) or not all(abs(d) <= 0.01 for d in deflection.values())
            or not all(_winding_contains(vertices, c) for c in centres.values())):
        raise ValueError("not a layout this belt can have")
    return TrackLayout(arm, centres, vertices, chord, tension, path, rocker, deflection)


#: The parts of the vehicle parameters :func:`wrap_track` reads (the belt, the wheels, the springs
#: of the arm and the rocker, the roller-belt contact's stiffness): a layout is keyed by them
#: alone, so a change of mass, drive or ground contact reuses it
#: (tests/model/test_layout_cache.py records what the wrapping reads and holds this list).
LAYOUT_PARAMETERS: tuple[str, ...] = ("belt", "roller_contact", "suspension", "wheels")


@functools.lru_cache(maxsize=32)
def layout_track(p: VehicleParameters, n_elements: int, pretension_N: float | None = None) -> TrackLayout:
    """:func:`wrap_track`, kept per process and on disk (:mod:`bunker_exudyn.io.disk_cache`: the
    wrapping takes about 5 s and every new process would repeat it; a kept layout is
    bit-identical to a computed one, and a change of the parameters it reads
    (:data:`LAYOUT_PARAMETERS`) or of the code computes it anew)."""
    # keyed by every value of the parameters the wrapping reads (repr: floats exactly), not the
    # file hash, which a parameter set changed in Python (dataclasses.replace) keeps
    read = "|".join(repr(getattr(p, name)) for name in LAYOUT_PARAMETERS)
    key = f"{read}|{n_elements}|{pretension_N!r}|{source_sha256()}"
    return cached("layouts", key, lambda: wrap_track(p, n_elements, pretension_N), _layout_to_json,
                  lambda entry: _layout_from_json(entry, n_elements))


def wrap_track(p: VehicleParameters, n_elements: int, pretension_N: float | None = None) -> TrackLayout:
    """Wrap the belt around the wheels for ``n_elements`` elements, in static equilibrium.

    Unknowns: the rotation of the sprocket arm about P1 (the tensioner, spring S0) and of the
    idler rocker about P2 (spring S2); the belt closes with equal chords and its axial force
    T = K_axial (chord - l_e) follows from the closure. With ``pretension_N=None`` both angles
    are solved (nested 1-D root finding) so that the arm and the rocker are in moment balance under
    their springs and the belt forces on their wheels; with a chosen pretension the arm angle is
    set by the closure at that tension and only the rocker is balanced (spring S0 then settles in
    the first instants). Wrapped elements are placed at the static contact deflection that carries
    the belt's bending force, so the start is close to equilibrium. The road-wheel arms stay at
    their nominal angles (the vehicle weight settles them).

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
    p1, p2 = np.array(s.sprocket_arm_pivot_m), np.array(s.idler_rocker_pivot_m)
    sp0, sp2 = s.sprocket_arm_spring, s.idler_rocker_spring
    k_n = {w: roller_contact_law(wheel_parameters(p, w), p.belt, p.roller_contact, le, w == "sprocket").normal_stiffness_N_per_m
           for w in WHEEL_NAMES}
    h2 = 0.5 * p.belt.thickness_m
    penetration: dict[str, float] = {}

    def geometry(arm: float, rocker: float):
        centres = wheel_centres(p, arm, rocker)
        verts, chord = equal_chord_polygon(belt_path(p, centres, n_elements, penetration), n_elements)
        return centres, verts, chord

    def balances(arm: float, rocker: float):
        centres, verts, chord = geometry(arm, rocker)
        t = k_axial * (chord - le)
        f = vertex_wheel_forces(p, verts, centres, t)
        tau_arm = _spring_torque_about(p1, _spring_end(p1, sp0.point_on_moving_m, arm), np.array(sp0.point_on_other_m),
                                       sp0.stiffness_N_per_m, sp0.free_length_m) + cross2(centres["sprocket"] - p1, f["sprocket"])
        tau_rocker = (_spring_torque_about(p2, _spring_end(p2, sp2.point_on_moving_m, rocker), np.array(sp2.point_on_other_m),
                                           sp2.stiffness_N_per_m, sp2.free_length_m)
                      + cross2(centres["idler_1"] - p2, f["idler_1"]) + cross2(centres["idler_2"] - p2, f["idler_2"]))
        return tau_arm, tau_rocker, t

    arm_grid = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6]

    def arm_for(rocker: float) -> float:
        if pretension_N is None:
            return _bracket_root(lambda a: balances(a, rocker)[0], arm_grid, "sprocket-arm balance")
        return _bracket_root(lambda a: balances(a, rocker)[2] - pretension_N, arm_grid, "pretension")

    def solve() -> tuple[float, float]:
        rocker_residual = lambda r: balances(arm_for(r), r)[1]  # noqa: E731
        try:
            r = _bracket_root(rocker_residual, [0.0, -0.05, -0.1, -0.15, -0.2, -0.3, -0.4], "rocker balance")
        except ValueError:
            r = _bracket_root(rocker_residual, [0.0, 0.05, 0.1, 0.2, 0.3, 0.4], "rocker balance")
        return arm_for(r), r

    arm, rocker = solve()
    for _ in range(2):  # static contact deflection of the wrapped elements, from the tension
        centres, verts, chord = geometry(arm, rocker)
        t = k_axial * (chord - le)
        for w, f in vertex_wheel_forces(p, verts, centres, t).items():
            n_here = max(1, int(np.sum(np.linalg.norm(verts - centres[w], axis=1)
                                       < wheel_parameters(p, w).radius_m + h2 + le)))
            penetration[w] = float(np.linalg.norm(f)) / n_here / k_n[w]
        arm, rocker = solve()
    centres, verts, chord = geometry(arm, rocker)
    path_len = belt_path(p, centres, n_elements, penetration).length
    return TrackLayout(float(arm), centres, verts, chord, k_axial * (chord - le), path_len, float(rocker), dict(penetration))


def effective_rolling_radius(p: VehicleParameters, layout: TrackLayout) -> float:
    """No-slip rolling radius of the discretised belt on the sprocket: chord / pitch angle. [m]

    Under tension the bushing points (polygon vertices) wrap the sprocket on its pitch circle
    rho = R + h/2 (the belt centre line), so consecutive elements are phi = 2 asin(c / (2 rho))
    apart and the belt advances one chord c per phi: r = c / phi, slightly below rho
    (docs/authors_model.md §10.2: 0.0856 m for N = 80; measured in the straight study: 0.08562 m).
    """
    rho = p.wheels.sprocket.radius_m + 0.5 * p.belt.thickness_m
    c = layout.chord_m
    return c / (2.0 * math.asin(c / (2.0 * rho)))
