"""Reduced-order (planar, 3-DOF) skid-steer model of the BUNKER PRO for controllers and estimators.

The chassis is a rigid body moving in the ground plane: forward speed u, lateral speed v and
yaw rate r in the vehicle frame (REP 103: x forward, y left), pose (x, y, psi) in the world.
Each track k at lateral position y_k = +-B/2 carries half the weight W_k = m g / 2 and acts on
the ground through a lumped friction-circle law in the spirit of Wong's quasi-static skid-steer
theory (Wong, Theory of Ground Vehicles, Ch. 7):

* longitudinal slip speed of the track, s_x,k = V_k - (u - r y_k), with the belt speed
  V_k = r_e omega_k (sprocket speed omega_k, rolling radius r_e);
* representative lateral sliding speed of the track, s_y = sqrt(v^2 + (r L / 4)^2) (the mean
  |lateral speed| along a contact patch of length L turning about its middle is r L / 4);
* resultant slip speed S_k = sqrt(s_x,k^2 + k_lat^2 s_y^2) and friction mobilised as in
  Janosi-Hanamoto shear, mu(S) = mu_p (1 - exp(-S / s_0)) (slip-dependent coefficient);
* the shear acts against the slip: F_x,k = c_k s_x,k, lateral force -k_lat c_k v and turning
  resistance moment -k_lat c_k (L/4)^2 r, with c_k = W_k mu(S_k) / S_k [N s/m] (finite at
  S = 0: W mu_p / s_0);
* rolling (motion) resistance f_r m g against u, regularised over 5 cm/s;
* the friction of a track whose belt runs backward is scaled by kappa_rev (forward and reverse
  driving differ with the sprocket at the rear; identified).

Equations of motion (body frame):
    m (du/dt - r v) = sum F_x,k - f_r m g u / sqrt(u^2 + u_reg^2)
    m (dv/dt + r u) = -k_lat v sum c_k
    I_z dr/dt = -sum y_k F_x,k - k_lat (L/4)^2 r sum c_k

The step is linearly implicit: c_k is frozen at the start of the step and the forces, linear in
(u, v, r) given c_k, are taken at the end, so a 2x2 + 1x1 linear solve per step is stable at
control-size steps (10 ms) and keeps every equilibrium exact.

Approximations (stated, measured in the identification report): no load transfer (pitch, roll,
lateral), uniform pressure along the track, no soil memory or sinkage, no suspension; the
coefficients are identified per terrain from runs of the full model
(:mod:`bunker_exudyn.studies.runs.identification`).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path

from bunker_exudyn import data
from bunker_exudyn.schema import InputError, is_bare_name, is_file, read_input
from bunker_exudyn.io.safe_files import write_text_atomic

#: Speed below which rolling resistance fades out linearly (regularisation). [m/s]
ROLLING_RESISTANCE_REGULARISATION_M_PER_S = 0.05


class ReducedParametersError(InputError):
    """A reduced-model parameter file or value is invalid (one-line message)."""


@dataclass(frozen=True)
class ReducedParameters:
    """Coefficients of the reduced model (identified per terrain, see the module docstring).

    Attributes
    ----------
    mass_kg : float
        Total mass m. [kg]
    yaw_inertia_kg_m2 : float
        Yaw moment of inertia I_z about the reference point. [kg m^2]
    rolling_radius_m : float
        Rolling radius r_e of the belt on the sprocket. [m]
    track_gauge_m : float
        Distance B between the track centre lines. [m]
    contact_length_m : float
        Effective contact length L of each track. [m]
    friction_coefficient : float
        Peak mobilised friction mu_p (ground shear / normal load). [-]
    slip_speed_scale_m_per_s : float
        Slip speed s_0 at which 63 % of the friction is mobilised. [m/s]
    lateral_resistance_factor : float
        k_lat: lateral over longitudinal resistance (grousers, bulldozing). [-]
    rolling_resistance_coefficient : float
        f_r: motion resistance over weight. [-]
    reverse_traction_factor : float
        kappa_rev: factor on the friction of a track whose belt runs backward (the drive
        sprocket is at the rear, so forward and reverse driving load the belt differently; the
        full model's pivot turns drift backward because of it). [-]
    gravity_m_per_s2 : float
        [m/s^2]
    speed_filter_cutoff_Hz : float
        Cut-off of the robot's first-order speed filter on the sprocket commands. [Hz]
    terrain : str
        Terrain or soil the coefficients were identified on. [-]
    source : str
        Where the coefficients come from (identification runs, fit quality). [-]
    """

    mass_kg: float
    yaw_inertia_kg_m2: float
    rolling_radius_m: float
    track_gauge_m: float
    contact_length_m: float
    friction_coefficient: float
    slip_speed_scale_m_per_s: float
    lateral_resistance_factor: float
    rolling_resistance_coefficient: float
    reverse_traction_factor: float = 1.0
    gravity_m_per_s2: float = 9.81
    speed_filter_cutoff_Hz: float = 50.0
    terrain: str = ""
    source: str = ""

    #: allowed ranges of the numeric fields (inclusive)
    RANGES = {
        "mass_kg": (1.0, 1e4), "yaw_inertia_kg_m2": (0.01, 1e5), "rolling_radius_m": (0.01, 1.0),
        "track_gauge_m": (0.05, 5.0), "contact_length_m": (0.05, 5.0), "friction_coefficient": (1e-3, 3.0),
        "slip_speed_scale_m_per_s": (1e-4, 5.0), "lateral_resistance_factor": (0.01, 10.0),
        "rolling_resistance_coefficient": (0.0, 1.0), "reverse_traction_factor": (0.1, 10.0),
        "gravity_m_per_s2": (0.1, 100.0),
        "speed_filter_cutoff_Hz": (0.01, 1e4),
    }

    def __post_init__(self) -> None:
        for name, (lo, hi) in self.RANGES.items():
            value = getattr(self, name)
            # the comparison also refuses NaN, inf and integers beyond the float range
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                text = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
                raise ReducedParametersError(f"reduced model: {name} = {text} outside [{lo:g}, {hi:g}]")

    # -- files --------------------------------------------------------------------------------
    def to_toml(self, path: str | Path, header: str = "") -> Path:
        """Write the parameters as TOML (``[reduced_model]`` table); returns the path."""
        lines = [f"# {line}" for line in header.splitlines()] + ["schema_version = 1", "", "[reduced_model]"]
        for f in fields(self):
            value = getattr(self, f.name)
            lines.append(f"{f.name} = {_toml_value(value)}")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, "\n".join(lines) + "\n")
        return path

    @classmethod
    def from_toml(cls, path: str | Path) -> "ReducedParameters":
        """Read a file written by :meth:`to_toml`; ReducedParametersError names file and field."""
        path = Path(path)
        label = path.name
        try:
            data = tomllib.loads(read_input(path))
        except FileNotFoundError:
            raise ReducedParametersError(f"{label}: file not found ({path})") from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ReducedParametersError(f"{label}: not a readable TOML file ({str(exc).splitlines()[0]})") from None
        except RecursionError:
            raise ReducedParametersError(f"{label}: not a readable TOML file (nested too deeply)") from None
        except RecursionError:
            raise ReducedParametersError(f"{label}: not a readable TOML file (nested too deeply)") from None
        table = data.get("reduced_model")
        if not isinstance(table, dict):
            raise ReducedParametersError(f"{label}: table [reduced_model] missing")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(table) - known)
        if unknown:
            raise ReducedParametersError(f"{label}: unknown key reduced_model.{unknown[0]} (allowed: "
                                         f"{', '.join(sorted(known))})")
        required = [f.name for f in fields(cls) if f.name in cls.RANGES and f.default is MISSING]
        absent = [name for name in required if name not in table]
        if absent:
            raise ReducedParametersError(f"{label}: reduced_model.{absent[0]} missing")
        for name in ("terrain", "source"):
            if name in table and not isinstance(table[name], str):
                raise ReducedParametersError(f"{label}: reduced_model.{name} must be a string")
        try:
            return cls(**table)
        except ReducedParametersError as exc:
            raise ReducedParametersError(f"{label}: {exc}".replace("reduced model: ", "reduced_model.")) from None

    def as_dict(self) -> dict:
        return asdict(self)


def _toml_value(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ") + '"'
    return repr(float(value))


@dataclass
class PlanarState:
    """Planar state: world pose (x, y [m], psi [rad]) and body velocities (u, v [m/s], r [rad/s])."""

    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0
    u_m_per_s: float = 0.0
    v_m_per_s: float = 0.0
    r_rad_per_s: float = 0.0


@dataclass(frozen=True)
class TrackForces:
    """Ground forces of the reduced model at one state (vehicle frame).

    Attributes
    ----------
    longitudinal_N : tuple (right, left)
        F_x,k of each track. [N]
    lateral_N : float
        Total lateral force. [N]
    yaw_moment_N_m : float
        Total yaw moment about the reference point. [N m]
    rolling_resistance_N : float
        [N]
    """

    longitudinal_N: tuple[float, float]
    lateral_N: float
    yaw_moment_N_m: float
    rolling_resistance_N: float


def traction_load(load_N: float, belt_m_per_s: float, p: ReducedParameters) -> float:
    """W_k, times kappa_rev when the track's belt runs backward (belt speed < 0). [N]"""
    return load_N * p.reverse_traction_factor if belt_m_per_s < 0.0 else load_N


def damping_coefficient(slip_x_m_per_s: float, slip_y_m_per_s: float, load_N: float, p: ReducedParameters) -> float:
    """c = W mu(S) / S of one track with S = sqrt(s_x^2 + (k_lat s_y)^2). [N s/m]

    mu(S) = mu_p (1 - exp(-S/s_0)) (Janosi-Hanamoto form in slip speed); the limit at S -> 0 is
    W mu_p / s_0 (series expansion below S = 1e-6 s_0).
    """
    s = math.sqrt(slip_x_m_per_s * slip_x_m_per_s + (p.lateral_resistance_factor * slip_y_m_per_s) ** 2)
    x = s / p.slip_speed_scale_m_per_s
    if x < 1e-6:
        return load_N * p.friction_coefficient / p.slip_speed_scale_m_per_s * (1.0 - 0.5 * x)
    return load_N * p.friction_coefficient * -math.expm1(-x) / s


def track_forces(state: PlanarState, belt_right_m_per_s: float, belt_left_m_per_s: float,
                 p: ReducedParameters) -> TrackForces:
    """Ground forces of both tracks at ``state`` with the given belt speeds r_e omega [m/s]."""
    u, v, r = state.u_m_per_s, state.v_m_per_s, state.r_rad_per_s
    half = 0.5 * p.track_gauge_m
    load = 0.5 * p.mass_kg * p.gravity_m_per_s2
    s_y = math.hypot(v, 0.25 * r * p.contact_length_m)
    k = p.lateral_resistance_factor
    fx, c_sum = [], 0.0
    moment = 0.0
    for belt, y in ((belt_right_m_per_s, -half), (belt_left_m_per_s, half)):
        s_x = belt - (u - r * y)
        c = damping_coefficient(s_x, s_y, traction_load(load, belt, p), p)
        fx.append(c * s_x)
        moment -= y * c * s_x
        c_sum += c
    moment -= k * c_sum * (0.25 * p.contact_length_m) ** 2 * r
    rolling = -p.rolling_resistance_coefficient * p.mass_kg * p.gravity_m_per_s2 * u / math.hypot(
        u, ROLLING_RESISTANCE_REGULARISATION_M_PER_S)
    return TrackForces((fx[0], fx[1]), -k * c_sum * v, moment, rolling)


def implicit_step(state: PlanarState, h_s: float, belt_right_m_per_s: float, belt_left_m_per_s: float,
                  p: ReducedParameters) -> tuple[float, float, float, float, float]:
    """Advance the body velocities by one linearly implicit step and update ``state``.

    Returns the accelerations of the step (du/dt - r v, dv/dt + r u, dr/dt) [m/s^2, m/s^2,
    rad/s^2] and the longitudinal ground forces of the right and left track at the new state
    (with the frozen c_k) [N].

    The c_k of :func:`damping_coefficient` are frozen at the start; forces linear in the new
    (u, v, r); Coriolis terms explicit. The pose then advances with the new velocities
    (semi-implicit Euler).
    """
    u, v, r = state.u_m_per_s, state.v_m_per_s, state.r_rad_per_s
    m, inertia = p.mass_kg, p.yaw_inertia_kg_m2
    half = 0.5 * p.track_gauge_m
    load = 0.5 * m * p.gravity_m_per_s2
    k = p.lateral_resistance_factor
    arm2 = (0.25 * p.contact_length_m) ** 2
    s_y = math.hypot(v, 0.25 * r * p.contact_length_m)
    c_r = damping_coefficient(belt_right_m_per_s - (u + r * half), s_y, traction_load(load, belt_right_m_per_s, p), p)
    c_l = damping_coefficient(belt_left_m_per_s - (u - r * half), s_y, traction_load(load, belt_left_m_per_s, p), p)
    c_sum = c_r + c_l
    c_y = half * (c_l - c_r)  # sum c_k y_k
    c_yy = half * half * c_sum  # sum c_k y_k^2
    c_v = c_r * belt_right_m_per_s + c_l * belt_left_m_per_s  # sum c_k V_k
    c_vy = half * (c_l * belt_left_m_per_s - c_r * belt_right_m_per_s)  # sum c_k V_k y_k
    c_rr = p.rolling_resistance_coefficient * m * p.gravity_m_per_s2 / math.hypot(
        u, ROLLING_RESISTANCE_REGULARISATION_M_PER_S)
    # [a11 a12; a12 a22] [u'; r'] = [b1; b2]
    a11 = m / h_s + c_sum + c_rr
    a12 = -c_y
    a22 = inertia / h_s + c_yy + k * arm2 * c_sum
    b1 = m * u / h_s + m * r * v + c_v
    b2 = inertia * r / h_s - c_vy
    det = a11 * a22 - a12 * a12
    u_new = (b1 * a22 - a12 * b2) / det
    r_new = (a11 * b2 - a12 * b1) / det
    v_new = (m * v / h_s - m * r * u) / (m / h_s + k * c_sum)
    acc = ((u_new - u) / h_s - r * v, (v_new - v) / h_s + r * u, (r_new - r) / h_s,
           c_r * (belt_right_m_per_s - (u_new + r_new * half)), c_l * (belt_left_m_per_s - (u_new - r_new * half)))
    state.u_m_per_s, state.v_m_per_s, state.r_rad_per_s = u_new, v_new, r_new
    psi = state.yaw_rad + h_s * r_new
    c, s = math.cos(psi), math.sin(psi)
    state.x_m += h_s * (u_new * c - v_new * s)
    state.y_m += h_s * (u_new * s + v_new * c)
    state.yaw_rad = psi
    return acc


def builtin_reduced_dir() -> Path:
    """Folder of the built-in identified parameter sets (``bunker_exudyn/data/reduced``)."""
    return Path(data.__file__).parent / "reduced"


def load_reduced_parameters(name_or_path: str | Path) -> ReducedParameters:
    """A built-in parameter set by terrain name (``"linoleum"``, ``"sandy_loam_paper"``: the
    coefficients identified in this repository, see their ``source``) or a TOML file."""
    text = str(name_or_path)
    if is_bare_name(name_or_path):
        path = builtin_reduced_dir() / f"{text}.toml"
        if not is_file(path):
            names = sorted(q.stem for q in builtin_reduced_dir().glob("*.toml"))
            raise ReducedParametersError(f"reduced model '{text}': no built-in parameter set (available: "
                                         f"{', '.join(names) or 'none'}; or give a TOML from `bunker-exudyn identify`)")
        return ReducedParameters.from_toml(path)
    return ReducedParameters.from_toml(name_or_path)
