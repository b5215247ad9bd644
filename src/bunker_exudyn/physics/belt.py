"""Track belt: element geometry, bushing stiffness, wrapping around the wheels, grouser layout.

Pure geometry and physics; no Exudyn. All 2-D geometry is in the track plane with coordinates
(x forward, z up) of the vehicle frame, relative to the track reference point C.

References: the paper, Sec. 2.2 (elements and bushings); docs/authors_model.md §4 (authors' code).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.params.law_choices import RUBBER_COMPRESSIONS
from bunker_exudyn.params.vehicle import Belt


# ----------------------------------------------------------------------------------------------
# bushings
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BushingStiffness:
    """Diagonal bushing stiffness, damping and hysteresis in the element frame (x along, y
    lateral, z normal).

    Attributes are 6-vectors (3 translations [N/m], 3 rotations [N m/rad]), damping [N s/m,
    N m s/rad] and the stiffness of the hysteresis branch (:func:`hysteresis_stiffness`; 0 for
    the viscous laws) [N/m, N m/rad].
    """

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    hysteresis: tuple[float, ...] = (0.0,) * 6


def hysteresis_stiffness(stiffness: float, loss_factor: float) -> float:
    """Stiffness H of the rate-independent hysteresis branch of a spring K with loss factor eta.

    The branch carries H (u - u_r), where u_r is the deformation at the last reversal of the
    motion (:func:`hysteresis_anchor`): while the deformation moves away from u_r the branch
    stores H (u - u_r)^2 / 2, which is lost at the next reversal. A cycle 0 -> u_1 -> 0 then
    loses H u_1^2, and a harmonic cycle of amplitude A (two reversals, 2A apart) 4 H A^2. Equal
    to the pi eta K A^2 of a material of loss factor eta: H = pi eta K / 4. The loss depends on
    the amplitude only, not on the rate (Reid's rate-independent damping, T. J. Reid, J. Acoust.
    Soc. Am. 28 (1956) 1040, with the branch restarted at each reversal so that a mean
    deformation does not dissipate). A belt of bending stiffness EI wrapped at speed V around a
    wheel of radius R bends every section 0 -> 1/R -> 0, so it loses (pi/4) eta EI V / R^2 per
    wheel: per unit length, independent of the element count.

    Parameters
    ----------
    stiffness : float
        K of the spring. [N/m] or [N m/rad]
    loss_factor : float
        eta of the material. [-]

    Returns
    -------
    float
        H = pi eta K / 4. [N/m] or [N m/rad]
    """
    return 0.25 * math.pi * loss_factor * stiffness


@compiled
def hysteresis_anchor(deformation: float, rate: float, anchor: float) -> float:
    """The reversal rule of the hysteresis branch (:func:`hysteresis_stiffness`): the branch's
    anchor u_r after a step that ends at deformation u with rate u' [unit/s]: u where the motion
    has turned back towards the anchor ((u - u_r) u' < 0), else unchanged. [unit of u]"""
    return deformation if (deformation - anchor) * rate < 0.0 else anchor


#: The six terms of a belt bushing, in the order of its stiffness and damping rows (element axes:
#: x along the belt, y lateral, z the belt's normal): stretch, the two shears, torsion about x,
#: the wrapping bending about y and the in-plane bending about z.
BUSHING_TERMS = ("axial", "shear_lateral", "shear_normal", "torsion", "wrap_bending", "inplane_bending")
#: Index of the wrapping bending (about the element's lateral axis) among the six bushing terms.
WRAP_BENDING = BUSHING_TERMS.index("wrap_bending")


def element_modal_masses(belt: Belt, element_length_m: float) -> tuple[float, ...]:
    """Reduced mass (translations) or reduced inertia (rotations) of the relative motion of two
    neighbouring belt elements on their bushing, per term (x, y, z, about x, y, z): half the
    element's mass m_e = m_belt l / L_belt or half its box inertia, m_e (b^2 + h^2) / 12, m_e
    (l^2 + h^2) / 12, m_e (l^2 + b^2) / 12. The grousers' mass is left out (ASSUMPTION: it raises
    the masses, and the damping of :func:`modal_loss_damping` with their root, by at most
    sqrt(1 + m_g / m_e)). [kg], [kg m^2]"""
    h, b, l = belt.thickness_m, belt.width_m, element_length_m
    half = 0.5 * belt.mass_kg * l / belt.length_m
    return (half, half, half, half * (b * b + h * h) / 12.0, half * (l * l + h * h) / 12.0,
            half * (l * l + b * b) / 12.0)


def surface_shape(bend_before_rad, bend_after_rad, element_length_m: float, offset_m: float):
    """The continuous belt's surface at an element, ``offset_m`` from the hinge line towards the
    inner side (+h/2: the inner surface the wheels touch; -h/2: the outer one on the ground), as
    (kappa_s, s) for :func:`surface_height`.

    A continuous belt of thickness h wraps a wheel with its pitch line (where the rigid
    elements' hinges lie) at r_p = R + h/2 and its inner surface on the wheel, at R. The rigid
    element's flat faces are chords: the inner one cuts into the wheel by l^2 / (8 r_p) in the
    middle (1.1 mm on the sprocket at 80 elements, against the 0.1-0.3 mm the load indents), the
    outer one stands that much inside the wrapped belt's outer surface. Both change with the
    element length, and with them the load split between the wrapped wheels and the road
    wheels, and the turning. The surface the continuous belt has there: the pitch line's
    curvature kappa_p = (theta_1 + theta_2) / (2 l) from the bends theta at the element's two
    hinges (positive towards the inner side), the surface's kappa_s = kappa_p / (1 - kappa_p
    offset) (the offset curve), and its depth below the flat face in the middle, s = (1 -
    cos(theta / 2)) / kappa_p ~ kappa_p l^2 / 8 (the sagitta of the hinge chord,
    theta = (theta_1 + theta_2) / 2). With :func:`surface_height`'s circular arc this is, for a
    uniform wrap, the wheel's circle (inner) or the wrap's outer circle; on a straight run (no
    bends) it is the flat face. Floats or arrays (bends [rad]); returns ([1/m], [m]).
    """
    theta = 0.5 * (np.asarray(bend_before_rad) + np.asarray(bend_after_rad))
    kappa_p = theta / element_length_m
    kappa_s = kappa_p / np.maximum(1.0 - kappa_p * offset_m, 0.5)
    # the hinge chord's sagitta (1 - cos(theta / 2)) / kappa_p, written stably for small theta
    sag = np.where(theta != 0.0, 2.0 * np.sin(0.25 * theta) ** 2 / np.where(theta != 0.0, kappa_p, 1.0), 0.0)
    return kappa_s, sag


def wrapped_surface(radius_m: float, thickness_m: float, element_length_m: float) -> tuple[float, float]:
    """The inner surface (kappa_i [1/m], s [m]) of :func:`surface_shape` of an element wrapped on
    a wheel of radius R: the bends of a belt whose pitch line lies on the circle R + h/2 with
    every hinge chord shortened to its arc (:func:`chord_shortening`), theta = l / (R + h/2)."""
    bend = element_length_m / (radius_m + 0.5 * thickness_m)
    curvature, sag = surface_shape(bend, bend, element_length_m, 0.5 * thickness_m)
    return float(curvature), float(sag)


@compiled
def surface_height(x_m, curvature_per_m, sag_m):
    """Height of the continuous belt's surface over the element's flat face at x along it,
    towards the inner side: the circular arc of curvature kappa_s through the point s below the
    face's middle, (1 - sqrt(1 - kappa_s^2 x^2)) / kappa_s - s = kappa_s x^2 / (1 + sqrt(1 -
    kappa_s^2 x^2)) - s (:func:`surface_shape`; negative: outwards, away from the wrap's
    centre; |kappa_s x| < 1 on an element). [m]"""
    k2x2 = min(curvature_per_m * curvature_per_m * x_m * x_m, 1.0)
    return curvature_per_m * x_m * x_m / (1.0 + math.sqrt(1.0 - k2x2)) - sag_m


@compiled
def surface_slope(x_m, curvature_per_m):
    """d :func:`surface_height` / dx = kappa_s x / sqrt(1 - kappa_s^2 x^2) (capped just below
    |kappa_s x| = 1). [-]"""
    k2x2 = min(curvature_per_m * curvature_per_m * x_m * x_m, 0.999999)
    return curvature_per_m * x_m / math.sqrt(1.0 - k2x2)


@compiled
def chord_shortening(bend_rad, element_length_m):
    """How much shorter than the arc it stands for a hinge chord is: a continuous belt bent by
    theta over an element's length l (pitch-line curvature theta / l) holds l between two
    hinges along the arc, whose chord is (2 l / theta) sin(theta / 2) = l (1 - theta^2 / 24 +
    O(theta^4)). A rigid element keeps its hinges l apart, so a polygon belt wrapped on a wheel
    is longer than the belt by l theta^2 / 24 per element (0.14 mm per element on the sprocket at
    76 elements, ~3 mm around the track), which the tensioner takes up: tension and load split
    then depend on the element count. ``belt.wrap_geometry = "continuous"`` shortens each
    bushing's axial rest length by this, at the bend the bushing makes (a potential of its
    deformation: model.belt_interactions.bushing_forces). [m]"""
    return element_length_m * bend_rad * bend_rad / 24.0


@compiled
def chord_shortening_slope(bend_rad, element_length_m):
    """d :func:`chord_shortening` / d theta = l theta / 12. [m/rad]"""
    return element_length_m * bend_rad / 12.0


def modal_loss_damping(stiffness: float, modal_mass: float, loss_factor: float) -> float:
    """Viscous damping that gives the mode of a spring K on a modal mass m the loss of a material
    of loss factor eta: the damping ratio zeta = eta / 2 at resonance (Nashif, Jones & Henderson,
    Vibration Damping, Wiley 1985, Sec. 3), D = 2 zeta sqrt(K m) = eta sqrt(K m): the bushing
    terms' own element vibration (0.26-6.5 kHz at 80 elements), not the motion the track's path
    imposes. [N s/m] or [N m s/rad]"""
    return loss_factor * math.sqrt(stiffness * modal_mass)


def bushing_stiffness(belt: Belt, element_length_m: float) -> BushingStiffness:
    """Bushing stiffness from the rubber's E and G and the element section (paper Sec. 2.2).

    Uses the formulas of the authors' code (docs/authors_model.md §4.3), which differ from the paper's print:
    axial E A/l, shear G A/l, torsion G h b^3/(12 l), in-plane bending E h b^3/(12 l), each
    multiplied by ``belt.bushing_stiffness_factor``; the wrapping bending E b h^3/(12 l) is not
    multiplied. Damping by ``belt.bushing_damping``: ``"authors"`` D = ratio x K (ratio 0.1 s;
    0.01 s for the wrapping bending), as in the authors' code; ``"loss_factor"`` D = eta K /
    (2 pi f_ref), the viscous damping that dissipates per cycle what a rubber of loss factor eta
    does at the frequency f_ref (exact at f_ref only: at frequency f it damps f / f_ref times as
    much per cycle); ``"hysteretic"`` a rate-independent hysteresis branch of loss factor eta
    on the wrapping bending (:func:`hysteresis_stiffness`: the bending the track's path imposes)
    and on every term the viscous damping that gives the element's own mode on it the rubber's
    loss (:func:`modal_loss_damping`; not proportional to K: D = eta sqrt(K m), which on the
    wrapping bending takes 0.2 % of the hysteresis loss at 80 elements, falling as l_e).

    Parameters
    ----------
    belt : Belt
        Belt parameters (E, nu, thickness h, width b, factor k).
    element_length_m : float
        Bushing length l = unstretched element length. [m]
    """
    e, g = belt.youngs_modulus_Pa, belt.shear_modulus_Pa
    h, b, l, k = belt.thickness_m, belt.width_m, element_length_m, belt.bushing_stiffness_factor
    area = h * b
    axial = e * area / l * k
    shear = g * area / l * k
    torsion = g * h * b ** 3 / (12.0 * l) * k
    wrap_bending = e * b * h ** 3 / (12.0 * l)  # about the lateral axis: no factor (authors' code)
    inplane_bending = e * h * b ** 3 / (12.0 * l) * k  # about the belt normal
    stiff = (axial, shear, shear, torsion, wrap_bending, inplane_bending)
    if belt.bushing_damping == "hysteretic":
        eta = belt.bushing_loss_factor
        damp = tuple(modal_loss_damping(stiff[c], mass, eta) for c, mass in enumerate(element_modal_masses(belt, l)))
        hyst = tuple(hysteresis_stiffness(stiff[c], eta) if c == WRAP_BENDING else 0.0 for c in range(6))
        return BushingStiffness(stiff, damp, hyst)
    if belt.bushing_damping == "loss_factor":
        r = rb = belt.bushing_loss_factor / (2.0 * math.pi * belt.bushing_loss_reference_frequency_Hz)
    else:
        r, rb = belt.bushing_damping_ratio_s, belt.bushing_bending_damping_ratio_s
    damp = (r * axial, r * shear, r * shear, r * torsion, rb * wrap_bending, r * inplane_bending)
    return BushingStiffness(stiff, damp)


# ----------------------------------------------------------------------------------------------
# grousers
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GrouserSection:
    """Grouser layout of one element (element-local x from the element start, 0..l_e).

    Attributes
    ----------
    length_m : float
        lg, grouser length inside the element (0 = no grouser). [m]
    centre_m : float
        cm2, x of the centre of the grouser part. [m]
    free_centre_m : float
        cm1, x of the centroid of the grouser-free part. [m]
    front_face, back_face : bool
        fr: a +x-facing grouser face lies in this element; fl: a -x-facing face does.
    mass_fraction : float
        Sum of (section length / grouser length) over the sections: share of grouser masses.
    """

    length_m: float
    centre_m: float
    free_centre_m: float
    front_face: bool
    back_face: bool
    mass_fraction: float

    @property
    def has_grouser(self) -> bool:
        return self.length_m > 0.0


def grouser_layout(belt: Belt, n_elements: int) -> list[GrouserSection]:
    """Place the grousers from the grouser pitch on the unrolled belt, for any element count.

    Grouser i (i = 0..count-1) is centred at arc length i x pitch from the start of element 0 and
    spans +-length/2 (docs/authors_model.md §4.4, the authors' ``script_grouser``); a grouser may straddle two or
    more elements (wrap-around included). Section lengths, centres and face flags follow.
    """
    le = belt.length_m / n_elements
    lg_full = belt.grouser_length_m
    intervals: list[list[tuple[float, float]]] = [[] for _ in range(n_elements)]
    back_faces = [False] * n_elements
    front_faces = [False] * n_elements
    eps = 1e-12
    for i in range(belt.grouser_count):
        a = i * belt.grouser_pitch_m - 0.5 * lg_full  # back (-x facing) face
        b = a + lg_full  # front (+x facing) face
        # the element holding each face: a in [e0, e0 + le), b in (e0, e0 + le]
        back_faces[math.floor(a / le + eps) % n_elements] = True
        front_faces[(math.ceil(b / le - eps) - 1) % n_elements] = True
        for k in range(math.floor(a / le + eps), math.floor((b - eps) / le) + 1):
            e0 = k * le
            lo, hi = max(a, e0), min(b, e0 + le)
            if hi - lo > eps:
                intervals[k % n_elements].append((lo - e0, hi - e0))
    out = []
    for idx, ivs in enumerate(intervals):
        lg = sum(h - l for l, h in ivs)
        if lg <= 0.0:
            out.append(GrouserSection(0.0, 0.0, 0.5 * le, False, False, 0.0))
            continue
        cm2 = sum((h - l) * 0.5 * (l + h) for l, h in ivs) / lg
        free = le - lg
        cm1 = (0.5 * le * le - cm2 * lg) / free if free > 1e-12 else 0.5 * le
        out.append(GrouserSection(lg, cm2, cm1, front_faces[idx], back_faces[idx], lg / lg_full))
    return out


# ----------------------------------------------------------------------------------------------
# the rubber between the belt's mid-plane and the ground
# ----------------------------------------------------------------------------------------------
def block_shape_factor(length_m: float, width_m: float, thickness_m: float) -> float:
    """Shape factor S of a rectangular rubber block loaded on its l x w faces: one loaded area over
    the force-free area around it, ``l w / (2 (l + w) t)`` (Gent and Lindley 1959). [-]"""
    return length_m * width_m / (2.0 * (length_m + width_m) * thickness_m)


def bonded_block_modulus(youngs_modulus_Pa: float, shape_factor: float, coefficient: float,
                         bulk_modulus_Pa: float) -> float:
    """Apparent compression modulus of a rubber block held at both loaded faces [Pa].

    Gent and Lindley (1959), The compression of bonded rubber blocks, Proc. Inst. Mech. Eng. 173:
    the faces cannot spread, so the block compresses only by bulging its free sides, and
    ``E_a = E (1 + beta S^2)``; for a large S the bulk compression adds in series,
    ``1 / E_c = 1 / E_a + 1 / B``. S -> 0 gives the free column's E (the authors' law).
    """
    apparent = youngs_modulus_Pa * (1.0 + coefficient * shape_factor ** 2)
    return 1.0 / (1.0 / apparent + 1.0 / bulk_modulus_Pa)


def ground_rubber_stiffness(belt: Belt, compression: str) -> tuple[float, float]:
    """Stiffness per area k_r = E_c / t of the rubber between the belt's mid-plane and the ground,
    under a flat point and under a grouser tip: (flat, tip) [Pa/m] (paper Sec. 2.4, k_r).

    ``compression = "unconfined"`` (the authors' model): ``E / (h/2)`` and ``E / (h/2 + h_g)``.
    ``"bonded_block"`` (:func:`bonded_block_modulus`): each block compresses with the shape it has.
    Under a flat point, the belt's half thickness over the free belt between two grousers
    (``pitch - l_g`` long, the belt's width wide); under a tip, the grouser bar (``l_g`` x width x
    ``h_g``) in series with the belt's half thickness under it. The bar is moulded with the belt;
    its tip is taken as held by friction on the ground (no slip at the loaded faces, the formula's
    premise: an approximation whose other bound is the unconfined column). The element count does
    not enter: a grouser split between two elements is one bar.
    """
    h, hg, E = belt.thickness_m, belt.grouser_height_m, belt.youngs_modulus_Pa
    if compression == "unconfined":
        return E / (0.5 * h), E / (0.5 * h + hg)
    if compression != "bonded_block":
        raise ValueError(f"rubber_compression {compression!r}: expected one of {', '.join(RUBBER_COMPRESSIONS)}")

    def modulus(length_m: float, thickness_m: float) -> float:
        s = block_shape_factor(length_m, belt.width_m, thickness_m)
        return bonded_block_modulus(E, s, belt.compression_shape_coefficient, belt.bulk_modulus_Pa)

    lg = belt.grouser_length_m
    flat = modulus(belt.grouser_pitch_m - lg, 0.5 * h) / (0.5 * h)
    tip = 1.0 / (hg / modulus(lg, hg) + 0.5 * h / modulus(lg, 0.5 * h))
    return flat, tip


# ----------------------------------------------------------------------------------------------
# wrapping: the belt centre line as the convex hull of the wheel circles
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Circle:
    centre: tuple[float, float]
    radius: float


class _Arc:
    """Counter-clockwise arc in the (x, z) plane (plain floats: evaluated ~1e6 times per layout)."""

    def __init__(self, centre, radius: float, angle0: float, sweep: float) -> None:
        self.centre = np.asarray(centre, float)
        self.cx, self.cz = float(centre[0]), float(centre[1])
        self.radius, self.angle0, self.sweep = float(radius), float(angle0), float(sweep)
        self.length = self.radius * self.sweep

    def point(self, s: float) -> tuple[float, float]:
        a = self.angle0 + s / self.radius
        return (self.cx + self.radius * math.cos(a), self.cz + self.radius * math.sin(a))


class _Line:
    """Straight segment in the (x, z) plane."""

    def __init__(self, p0, p1) -> None:
        self.x0, self.z0 = float(p0[0]), float(p0[1])
        self.dx, self.dz = float(p1[0]) - self.x0, float(p1[1]) - self.z0
        self.length = math.hypot(self.dx, self.dz)

    def point(self, s: float) -> tuple[float, float]:
        f = s / self.length
        return (self.x0 + self.dx * f, self.z0 + self.dz * f)


class ClosedPath:
    """A closed convex curve of arcs and tangent lines, traversed counter-clockwise in (x, z)."""

    def __init__(self, pieces: list) -> None:
        self.pieces = [p for p in pieces if p.length > 1e-12]
        self.starts = [0.0]
        for piece in self.pieces:
            self.starts.append(self.starts[-1] + piece.length)

    @property
    def length(self) -> float:
        return self.starts[-1]

    def point(self, s: float) -> tuple[float, float]:
        """Point at arc length ``s`` (wrapped to one loop). [m]"""
        s = s % self.starts[-1]
        k = min(max(bisect.bisect_right(self.starts, s) - 1, 0), len(self.pieces) - 1)
        return self.pieces[k].point(s - self.starts[k])


def _tangent_normal_angle(ci: Circle, cj: Circle) -> float:
    """Outward-normal angle of the outer tangent from circle i to j (CCW traversal)."""
    dx, dz = cj.centre[0] - ci.centre[0], cj.centre[1] - ci.centre[1]
    d = math.hypot(dx, dz)
    alpha = math.atan2(dz, dx)
    return alpha - math.acos(max(-1.0, min(1.0, (ci.radius - cj.radius) / d)))


def convex_hull_path(circles: list[Circle]) -> ClosedPath:
    """Belt centre line around ``circles``: their convex hull (gift wrapping on circles).

    Circles not on the hull (or touching it only tangentially between two others) get no arc.
    The traversal starts at the bottom of the lowest circle and runs counter-clockwise seen with
    x to the right and z up (bottom run forward, front up, top run rearward).
    """
    two_pi = 2.0 * math.pi
    start = min(range(len(circles)), key=lambda k: (circles[k].centre[1] - circles[k].radius, circles[k].centre[0]))
    current, beta = start, -0.5 * math.pi
    pieces: list = []
    visited = 0
    while True:
        best, best_delta, best_dist = None, None, -1.0
        for j, cj in enumerate(circles):
            if j == current:
                continue
            b = _tangent_normal_angle(circles[current], cj)
            delta = (b - beta) % two_pi
            # a turn of a hair under a full circle is no turn (rounding) only for a circle ahead
            # along the current tangent: one behind on the same line (wheels of equal bottom, as
            # the sprocket and road wheels at some element counts) would send the wrap back and
            # forth between the two
            ahead = ((cj.centre[0] - circles[current].centre[0]) * -math.sin(beta)
                     + (cj.centre[1] - circles[current].centre[1]) * math.cos(beta)) > 0.0
            if delta > two_pi - 1e-9 and ahead:
                delta = 0.0
            dist = math.dist(circles[current].centre, cj.centre)
            # ties (circles on one tangent line) go to the farthest, except that the start
            # circle, when tied, closes the loop (else the wrap passes it and never closes)
            tie = best is not None and abs(delta - best_delta) <= 1e-9
            if (best is None or delta < best_delta - 1e-9
                    or (tie and best != start and (j == start or dist > best_dist))):
                best, best_delta, best_dist = j, delta, dist
        ci, cj = circles[current], circles[best]
        c_i = np.asarray(ci.centre, float)
        pieces.append(_Arc(c_i, ci.radius, beta, best_delta))
        beta = beta + best_delta
        n = np.array([math.cos(beta), math.sin(beta)])
        pieces.append(_Line(c_i + ci.radius * n, np.asarray(cj.centre, float) + cj.radius * n))
        current = best
        visited += 1
        if current == start:
            final = (-0.5 * math.pi - beta) % two_pi
            pieces.append(_Arc(np.asarray(circles[start].centre, float), circles[start].radius, beta, final))
            break
        if visited > 4 * len(circles):
            raise RuntimeError("convex hull of the wheel circles did not close")
    return ClosedPath(pieces)


def _secant(fun, x0: float, x1: float, tol: float, max_iter: int = 50, residual_tol: float = 1e-12) -> float:
    """Secant iteration for a smooth, nearly linear scalar equation fun(x) = 0: stops when a step
    is below ``tol``. Where rounding keeps the steps above ``tol`` (the iterates jitter by a few
    ulps around the root, which happened for some element counts), the best iterate is taken
    if its residual is below ``residual_tol`` (both uses solve for lengths in metres: 1 pm),
    else RuntimeError."""
    f0, f1 = fun(x0), fun(x1)
    best, best_f = (x1, f1) if abs(f1) <= abs(f0) else (x0, f0)
    for _ in range(max_iter):
        if f1 == f0:
            return x1
        x2 = x1 - f1 * (x1 - x0) / (f1 - f0)
        x0, f0, x1 = x1, f1, x2
        f1 = fun(x1)
        if abs(x1 - x0) < tol:
            return x1
        if abs(f1) < abs(best_f):
            best, best_f = x1, f1
    if abs(best_f) <= residual_tol:
        return best
    raise RuntimeError("secant iteration did not converge")


def _next_vertex(path: ClosedPath, s0: float, chord: float) -> float:
    """Arc length s > s0 at which |P(s) - P(s0)| = chord (first crossing; the distance grows
    almost linearly with s over one chord on a convex path, so a secant iteration converges in
    3-5 steps)."""
    x0, z0 = path.point(s0)

    def f(s: float) -> float:
        x, z = path.point(s)
        return math.hypot(x - x0, z - z0) - chord

    return _secant(f, s0 + chord, s0 + 1.001 * chord, 1e-15)


def equal_chord_polygon(path: ClosedPath, n: int) -> tuple[np.ndarray, float]:
    """N vertices on ``path`` with equal chords that close the loop exactly.

    Returns
    -------
    vertices : ndarray (n, 2)
        Bushing points (x, z). [m]
    chord : float
        Common chord length. [m]
    """
    total = path.length

    def closure(chord: float) -> float:
        s = 0.0
        for _ in range(n):
            s = _next_vertex(path, s, chord)
        return s - total

    chord = _secant(closure, total / n * 0.999, total / n, 1e-16)
    verts, s = [path.point(0.0)], 0.0
    for _ in range(n - 1):
        s = _next_vertex(path, s, chord)
        verts.append(path.point(s))
    return np.array(verts), chord
