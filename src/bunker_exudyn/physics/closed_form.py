"""Closed-form Bekker-Wong results used as independent test oracles.

Restated from docs/terramechanics.md §1-§5: M. G. Bekker, *Introduction to
Terrain-Vehicle Systems* (1969); J. Y. Wong, *Theory of Ground Vehicles* (3rd ed. 2001),
Ch. 2 (simplified analysis of a track with uniform pressure); Janosi and Hanamoto (1961).

All results assume a rigid track with uniform normal pressure ``p = W / (n_tracks b l)``.
They are written independently of :mod:`.laws` (no shared helpers) so that they can serve
as oracles for it. SI units: k_c [N/m^(n+1)], k_phi [N/m^(n+2)].
"""
from __future__ import annotations

import math

__all__ = [
    "mean_ground_pressure",
    "static_plate_sinkage",
    "compaction_resistance",
    "tractive_effort_uniform",
    "rankine_passive_force_per_width",
    "bekker_bulldozing_per_width",
    "grouser_track_thrust",
]


def mean_ground_pressure(weight_N: float, width_m: float, contact_length_m: float,
                         n_tracks: int = 2) -> float:
    """Mean ground pressure ``p = W / (n_tracks b l)``.

    Parameters
    ----------
    weight_N : float
        Vehicle weight W [N].
    width_m : float
        Track width b [m].
    contact_length_m : float
        Track contact length l [m].
    n_tracks : int, optional
        Number of tracks sharing W [-].

    Returns
    -------
    float
        Pressure [Pa].

    Notes
    -----
    docs/terramechanics.md §1 (p = W / (2 b l)).
    """
    return weight_N / (n_tracks * width_m * contact_length_m)


def static_plate_sinkage(pressure_Pa: float, width_m: float, k_c: float, k_phi: float,
                         n: float) -> float:
    """Static sinkage of a uniformly loaded plate, ``z0 = (p / (k_c/b + k_phi))^(1/n)``.

    Parameters
    ----------
    pressure_Pa : float
        Uniform pressure p [Pa].
    width_m : float
        Plate width b [m].
    k_c : float
        Cohesive modulus [N/m^(n+1)].
    k_phi : float
        Frictional modulus [N/m^(n+2)].
    n : float
        Exponent [-].

    Returns
    -------
    float
        z0 [m]; 0 for p <= 0.

    Notes
    -----
    Bekker (1969) pressure-sinkage equation inverted; Wong (2001) Ch. 2;
    docs/terramechanics.md §1.
    """
    if pressure_Pa <= 0.0:
        return 0.0
    return (pressure_Pa / (k_c / width_m + k_phi)) ** (1.0 / n)


def compaction_resistance(weight_N: float, width_m: float, contact_length_m: float,
                          k_c: float, k_phi: float, n: float, n_tracks: int = 2) -> float:
    """Compaction (motion) resistance of rigid tracks with uniform pressure.

    ``R_c = n_tracks b (k_c/b + k_phi) z0^(n+1) / (n+1)``, i.e. the work per unit travel of
    pressing a plate of width b from 0 to z0 (integral of b p(z) dz), with z0 from
    :func:`static_plate_sinkage` at ``p = W / (n_tracks b l)``.

    Parameters
    ----------
    weight_N : float
        Vehicle weight W [N].
    width_m : float
        Track width b [m].
    contact_length_m : float
        Track contact length l [m].
    k_c : float
        Cohesive modulus [N/m^(n+1)].
    k_phi : float
        Frictional modulus [N/m^(n+2)].
    n : float
        Exponent [-].
    n_tracks : int, optional
        Number of tracks [-].

    Returns
    -------
    float
        R_c, all tracks together [N].

    Notes
    -----
    Bekker (1969); Wong (2001) Ch. 2, motion resistance of a track (uniform pressure);
    docs/terramechanics.md §2.
    """
    p = mean_ground_pressure(weight_N, width_m, contact_length_m, n_tracks)
    z0 = static_plate_sinkage(p, width_m, k_c, k_phi, n)
    return n_tracks * width_m * (k_c / width_m + k_phi) * z0 ** (n + 1.0) / (n + 1.0)


def _janosi_mean_factor(slip: float, contact_length_m: float, K_m: float) -> float:
    """Mean of ``1 - exp(-i x / K)`` over the contact length, ``1 - K/(i l) (1 - e^(-i l/K))``.

    Parameters
    ----------
    slip : float
        Slip i, 0..1 [-].
    contact_length_m : float
        Contact length l [m].
    K_m : float
        Shear deformation modulus [m].

    Returns
    -------
    float
        Factor in [0, 1) [-]; a series is used for i l / K < 1e-4 (avoids cancellation).
    """
    x = slip * contact_length_m / K_m
    if x <= 0.0:
        return 0.0
    if x < 1e-4:
        return x / 2.0 - x * x / 6.0 + x ** 3 / 24.0
    return 1.0 + math.expm1(-x) / x


def tractive_effort_uniform(weight_N: float, width_m: float, contact_length_m: float,
                            slip: float, cohesion_Pa: float, tan_phi: float, K_m: float,
                            n_tracks: int = 2, mu_s: float | None = None) -> float:
    """Tractive effort versus slip of rigid tracks with uniform pressure.

    ``F = (A c + W tan(phi)) [1 - K/(i l) (1 - exp(-i l / K))]``, ``A = n_tracks b l``, which
    is ``A tau_max`` times the contact-length mean of the Janosi-Hanamoto factor with
    ``j(x) = i x``. With ``mu_s`` given, the paper's cap ``tau_max = min(mu_s p, c + p tan phi)``
    is applied to the uniform pressure, i.e. ``A tau_max = min(mu_s W, A c + W tan phi)``.
    Limits: F -> 0 as i -> 0; F -> A tau_max (1 - K/l) as i -> 1 (for l >> K).

    Parameters
    ----------
    weight_N : float
        Vehicle weight W [N].
    width_m : float
        Track width b [m].
    contact_length_m : float
        Track contact length l [m].
    slip : float
        Slip i (0 <= i <= 1) [-].
    cohesion_Pa : float
        Cohesion c [Pa].
    tan_phi : float
        Tangent of the friction angle [-].
    K_m : float
        Shear deformation modulus K [m].
    n_tracks : int, optional
        Number of tracks [-].
    mu_s : float or None, optional
        Track-soil friction coefficient for the cap; None: no cap (Wong's formula) [-].

    Returns
    -------
    float
        Tractive effort F of all tracks [N].

    Notes
    -----
    Wong (2001) Ch. 2, tractive effort-slip of a track with uniform pressure (Janosi and
    Hanamoto 1961); cap: paper Sec. 2.4 (Harnisch et al. 2005); docs/terramechanics.md §4.
    """
    area = n_tracks * width_m * contact_length_m
    strength = area * cohesion_Pa + weight_N * tan_phi
    if mu_s is not None:
        strength = min(mu_s * weight_N, strength)
    return strength * _janosi_mean_factor(slip, contact_length_m, K_m)


def rankine_passive_force_per_width(height_m: float, specific_weight_N_per_m3: float,
                                    cohesion_Pa: float, friction_angle_rad: float) -> float:
    """Rankine passive earth force on a vertical wall of height h, per unit wall width.

    ``F / b = 1/2 gamma h^2 N_phi + 2 c h sqrt(N_phi)``, with
    ``N_phi = (1 + sin phi) / (1 - sin phi)`` (the same as tan^2(45 deg + phi/2), written
    differently here so that it can check :func:`~bunker_exudyn.physics.laws.soil_thrust.passive_earth_factor`).

    Parameters
    ----------
    height_m : float
        Wall (sinkage) height h [m].
    specific_weight_N_per_m3 : float
        Soil specific weight gamma [N/m^3].
    cohesion_Pa : float
        Cohesion c [Pa].
    friction_angle_rad : float
        Friction angle phi [rad].

    Returns
    -------
    float
        Force per unit width [N/m].

    Notes
    -----
    Rankine passive pressure integrated over h (Wong 2001, Ch. 2, theory of plastic
    equilibrium); the form of the paper's Sec. 2.4 bulldozing forces (code form, h^2);
    docs/terramechanics.md §5.
    """
    sin_phi = math.sin(friction_angle_rad)
    n_phi = (1.0 + sin_phi) / (1.0 - sin_phi)
    return (0.5 * specific_weight_N_per_m3 * height_m ** 2 * n_phi
            + 2.0 * cohesion_Pa * height_m * math.sqrt(n_phi))


def bekker_bulldozing_per_width(sinkage_m: float, cohesion_Pa: float,
                                specific_weight_N_per_m3: float, K_pc: float,
                                K_pgamma: float) -> float:
    """Bekker's bulldozing resistance per unit width.

    ``R_b / b = 0.67 c z K_pc + 0.5 gamma z^2 K_pgamma``.

    Parameters
    ----------
    sinkage_m : float
        Sinkage z [m].
    cohesion_Pa : float
        Cohesion c [Pa].
    specific_weight_N_per_m3 : float
        Soil specific weight gamma [N/m^3].
    K_pc : float
        Bekker's cohesive bulldozing coefficient (function of phi, from the book) [-].
    K_pgamma : float
        Bekker's frictional bulldozing coefficient (function of phi, from the book) [-].

    Returns
    -------
    float
        R_b / b [N/m].

    Notes
    -----
    Bekker (1969); Wong (2001) Ch. 2; docs/terramechanics.md §5. This is not the
    formula the paper uses (that is the Rankine form, :func:`rankine_passive_force_per_width`).
    """
    z = max(sinkage_m, 0.0)
    return 0.67 * cohesion_Pa * z * K_pc + 0.5 * specific_weight_N_per_m3 * z * z * K_pgamma


def grouser_track_thrust(weight_N: float, width_m: float, contact_length_m: float, grouser_height_m: float,
                         slip: float, cohesion_Pa: float, tan_phi: float, K_m: float) -> float:
    """Thrust of one track with grousers, the soil sheared on the grouser-tip plane and on the two
    side planes of the soil held between the grousers, uniform pressure, Janosi mobilisation.

    ``F = b l [c (1 + 2 h / b) + p tan(phi) (1 + 0.64 (h / b) arccot(h / b))] f(i)`` with
    ``p = W / (b l)`` and ``f(i) = 1 - K / (i l) (1 - exp(-i l / K))`` (the contact-length mean of
    Janosi's factor, as :func:`tractive_effort_uniform`).

    Parameters
    ----------
    weight_N : float
        Normal load on the track W [N].
    width_m, contact_length_m : float
        Track width b and contact length l [m].
    grouser_height_m : float
        Grouser height h (sunk in full) [m].
    slip : float
        Slip i, 0 .. 1 [-].
    cohesion_Pa, tan_phi, K_m : float
        c [Pa], tan(phi) [-], K [m].

    Returns
    -------
    float
        Thrust [N].

    Notes
    -----
    The grouser factors are Bekker's (1956, Theory of Land Locomotion), as commonly restated
    (Wong, Theory of Ground Vehicles, Ch. 2); check them against the book before tightening a
    tolerance on them.
    """
    b, l, h = width_m, contact_length_m, grouser_height_m
    p = weight_N / (b * l)
    side = 0.64 * (h / b) * (0.5 * math.pi - math.atan(h / b))
    per_area = cohesion_Pa * (1.0 + 2.0 * h / b) + p * tan_phi * (1.0 + side)
    return b * l * per_area * _janosi_mean_factor(slip, l, K_m)
