"""Vehicle parameters: TOML -> validated frozen dataclasses, converted once to ROS REP 103.

Every number in ``data/vehicles/bunker_pro.toml`` is an inline table ``{ value = ..., source = "..." }``
so that the origin of each value travels with it. Positions in the file are given exactly as in the
authors' Modelica model (x forward, y up, z to the right, origin at the chassis ``frame_a`` = the
suspension reference point C of the left track). :func:`authors_to_vehicle` converts them once,
here, to the project's vehicle frame (REP 103: x forward, y left, z up) whose origin ``V`` lies on
the vehicle centre plane at the height of the track reference points C::

    (x, y, z)_vehicle = (x_a, half_gauge - z_a, y_a)

so the left track plane is y = +half_gauge and the right one y = -half_gauge.
"""
from __future__ import annotations

import difflib
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field, fields, is_dataclass
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints

import numpy as np

from bunker_exudyn.params.profiles import DEFAULT_PROFILE, ProfileError, load_profile
from bunker_exudyn.schema import InputError, Range, is_number, read_input, short
from bunker_exudyn.params.law_choices import (  # noqa: F401 (the choices are part of this module's face)
    BUSHING_DAMPING_MODELS, BUSHING_KINEMATICS, DRIVE_SOURCES, FACE_ONSETS, GROUSER_TRACTIONS, NORMAL_DIRECTIONS,
    ROLLER_CONTACT_MODELS, ROLLER_FORCE_POINTS, RUBBER_COMPRESSIONS, SHEAR_DIRECTIONS, SPROCKET_DRIVES, WRAP_GEOMETRIES)

SCHEMA_VERSION = 1


#: The two tracks in the order of per-track data: the model's track arrays and the results'
#: ``track_left``/``track_right`` groups.
TRACK_SIDES: tuple[str, str] = ("left", "right")
#: The order of drive data (sprocket speeds, commands, drive torques and work), right first as in
#: the recorded files (``speed0`` = right) and the paper's input tables.
DRIVE_SIDES: tuple[str, str] = ("right", "left")


class ParameterError(InputError):
    """A parameter file is invalid; the message is one line naming file, key and allowed range."""


def _rng(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
         hi_open: bool = False, unit: str = "") -> dict:
    """Field metadata: the allowed range (a :class:`~bunker_exudyn.schema.Range`) and unit."""
    return {"range": Range(lo, hi, lo_open, hi_open, unit), "unit": unit}


def _pos(unit: str = "", hi: float | None = None) -> Any:
    """A positive parameter, at most ``hi``."""
    return field(metadata=_rng(0.0, hi, lo_open=True, unit=unit))


def _nonneg(unit: str = "", hi: float | None = None) -> Any:
    """A non-negative parameter, at most ``hi``."""
    return field(metadata=_rng(0.0, hi, unit=unit))


def _coord(unit: str = "m", limit: float = 10.0) -> Any:
    """A coordinate (or each component of a point), within +-``limit``."""
    return field(metadata=_rng(-limit, limit, unit=unit))


# Upper bounds: generous physical limits (a vehicle of this construction up to a few tonnes and
# metres, materials up to steel and beyond); they exist so that a typo such as 1e30 is refused
# with the file and field named instead of overflowing in the model or the solver.
_MAX_LENGTH_M = 10.0
_MAX_MASS_KG = 1.0e5
_MAX_STIFFNESS_N_PER_M = 1.0e10
_MAX_DAMPING_N_S_PER_M = 1.0e8
_MAX_MODULUS_PA = 1.0e12
_MAX_DAMPING_RATIO_S = 10.0


# --------------------------------------------------------------------------------------------
# dataclasses (field names carry units; positions are in the AUTHORS' frame until converted)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Environment:
    gravity_m_per_s2: float = _pos("m/s^2", 100.0)


@dataclass(frozen=True, kw_only=True)
class Chassis:
    mass_kg: float = _pos("kg", _MAX_MASS_KG)
    centre_of_mass_m: tuple[float, float, float] = _coord()  # from frame_a, authors' frame
    inertia_diag_kg_m2: tuple[float, float, float] = _pos("kg m^2", 1.0e6)  # about CM, authors' axes
    imu_position_m: tuple[float, float, float] = _coord()  # from frame_a, authors' frame
    track_gauge_m: float = _pos("m", _MAX_LENGTH_M)


@dataclass(frozen=True, kw_only=True)
class Wheel:
    """A rolling body (sprocket, idler, roller, road wheel): solid cylinder about the lateral axis."""

    radius_m: float = _pos("m", 2.0)
    width_m: float = _pos("m", 2.0)
    density_kg_per_m3: float = _pos("kg/m^3", 25000.0)
    contact_length_m: float = _pos("m", 2.0)  # L of the contact-stiffness formula (docs/authors_model.md §5)
    contact_width_m: float = _pos("m", 2.0)  # lar of the tilt-stiffness formula
    # drag of the wheel's bearings and seals against its carrier (a constant torque opposing the
    # spin, bunker_exudyn.simulation.runner.WheelBearings); 0 = frictionless bearings (the authors' model)
    bearing_drag_torque_N_m: float = _nonneg("N m", 100.0)

    @property
    def mass_kg(self) -> float:
        return self.density_kg_per_m3 * math.pi * self.radius_m ** 2 * self.width_m

    @property
    def inertia_axial_kg_m2(self) -> float:
        return 0.5 * self.mass_kg * self.radius_m ** 2

    @property
    def inertia_transverse_kg_m2(self) -> float:
        return self.mass_kg * (3.0 * self.radius_m ** 2 + self.width_m ** 2) / 12.0


@dataclass(frozen=True, kw_only=True)
class Spring:
    stiffness_N_per_m: float = _pos("N/m", _MAX_STIFFNESS_N_PER_M)
    damping_N_s_per_m: float = _nonneg("N s/m", _MAX_DAMPING_N_S_PER_M)
    free_length_m: float = _pos("m", _MAX_LENGTH_M)
    point_on_moving_m: tuple[float, float] = _coord()  # track plane (x, y_up), see TOML
    point_on_other_m: tuple[float, float] = _coord()


@dataclass(frozen=True, kw_only=True)
class Suspension:
    """Track-plane geometry relative to the track reference point C, authors' (x, y_up)."""

    sprocket_arm_pivot_m: tuple[float, float] = _coord()
    sprocket_centre_m: tuple[float, float] = _coord()
    idler_rocker_pivot_m: tuple[float, float] = _coord()
    idler_1_offset_m: tuple[float, float] = _coord()  # from the rocker pivot
    idler_2_offset_m: tuple[float, float] = _coord()
    support_roller_centre_m: tuple[float, float] = _coord()
    front_bogie_pivot_m: tuple[float, float] = _coord()  # end of the front road-wheel arm
    rear_bogie_pivot_m: tuple[float, float] = _coord()
    bogie_front_wheel_offset_m: tuple[float, float] = _coord()
    bogie_rear_wheel_offset_m: tuple[float, float] = _coord()
    link_mass_kg: float = _pos("kg", _MAX_MASS_KG)
    bogie_stop_angle_deg: float = _pos("deg", 180.0)
    bogie_stop_stiffness_N_m_per_rad: float = _pos("N m/rad", _MAX_STIFFNESS_N_PER_M)
    bogie_stop_damping_N_m_s_per_rad: float = _nonneg("N m s/rad", _MAX_DAMPING_N_S_PER_M)
    sprocket_arm_spring: Spring = None  # type: ignore[assignment]
    road_arm_spring: Spring = None  # type: ignore[assignment]
    idler_rocker_spring: Spring = None  # type: ignore[assignment]


@dataclass(frozen=True, kw_only=True)
class Wheels:
    sprocket: Wheel = None  # type: ignore[assignment]
    idler_1: Wheel = None  # type: ignore[assignment]
    idler_2: Wheel = None  # type: ignore[assignment]
    support_roller: Wheel = None  # type: ignore[assignment]
    road_wheel: Wheel = None  # type: ignore[assignment]


@dataclass(frozen=True, kw_only=True)
class Drive:
    chain_stiffness_N_m_per_rad: float = _pos("N m/rad", _MAX_STIFFNESS_N_PER_M)
    chain_damping_N_m_s_per_rad: float = _nonneg("N m s/rad", _MAX_DAMPING_N_S_PER_M)
    chain_ratio: float = _pos("-", 100.0)
    speed_filter_cutoff_Hz: float = _pos("Hz", 1.0e4)
    # "speed": the paper's ideal speed source through the chain; "motor": the chain torque
    # limited by the motors' torque-speed envelope (bunker_exudyn.physics.motor)
    source: str = field(metadata={"choices": DRIVE_SOURCES})
    motor_rated_power_W: float = _pos("W", 1.0e6)
    motor_peak_torque_N_m: float = _pos("N m", 1.0e4)
    motor_gear_ratio: float = _pos("-", 1.0e3)
    motor_gear_efficiency: float = field(metadata=_rng(0.0, 1.0, lo_open=True, unit="-"))
    motor_controller_integral_gain_N_m_per_rad: float = _pos("N m/rad", _MAX_STIFFNESS_N_PER_M)
    motor_controller_proportional_gain_N_m_s_per_rad: float = _nonneg("N m s/rad", _MAX_DAMPING_N_S_PER_M)

    def controller_gains(self) -> tuple[float, float]:
        """(K [N m/rad], D [N m s/rad]) of the sprocket's speed loop: the chain's stiffness and
        damping for the ideal source (docs/authors_model.md §3.5), the speed controller's integral and
        proportional gains for the motor option."""
        if self.source == "motor":
            return self.motor_controller_integral_gain_N_m_per_rad, self.motor_controller_proportional_gain_N_m_s_per_rad
        return self.chain_stiffness_N_m_per_rad, self.chain_damping_N_m_s_per_rad


@dataclass(frozen=True, kw_only=True)
class Belt:
    grouser_pitch_m: float = _pos("m", 1.0)
    grouser_count: int = field(default=0, metadata=_rng(2, 1000))
    grouser_length_m: float = _pos("m", 2.0)
    # lugs of tracked vehicles up to a few tonnes stay below about 0.1 m (issue 35: 0.5 m was accepted)
    grouser_height_m: float = _pos("m", 0.15)
    grouser_mass_kg: float = _nonneg("kg", 100.0)
    thickness_m: float = _pos("m", 0.5)
    width_m: float = _pos("m", 2.0)
    mass_kg: float = _pos("kg", _MAX_MASS_KG)
    youngs_modulus_Pa: float = _pos("Pa", _MAX_MODULUS_PA)
    poisson_ratio: float = field(default=0.0, metadata=_rng(0.0, 0.5))
    bushing_stiffness_factor: float = _pos("-", 1.0e3)
    # the bushings' damping law: "authors" (D = ratio x K, the two ratios below) or
    # "loss_factor" (D = eta K / (2 pi f_ref), track.belt.bushing_stiffness)
    bushing_damping: str = field(metadata={"choices": BUSHING_DAMPING_MODELS})
    bushing_damping_ratio_s: float = _nonneg("s", _MAX_DAMPING_RATIO_S)
    bushing_bending_damping_ratio_s: float = _nonneg("s", _MAX_DAMPING_RATIO_S)
    bushing_loss_factor: float = _nonneg("-", 2.0)
    bushing_loss_reference_frequency_Hz: float = _pos("Hz", 1.0e4)
    element_inertia_scale: float = _pos("-", 1.0e3)
    # the wrapped belt's contact surfaces and length (WRAP_GEOMETRIES)
    wrap_geometry: str = field(default="polygon", metadata={"choices": WRAP_GEOMETRIES})
    # how the bushings' elastic law acts on the elements (BUSHING_KINEMATICS)
    bushing_kinematics: str = field(default="connector", metadata={"choices": BUSHING_KINEMATICS})
    # the rubber's bulk modulus and Gent and Lindley's numerical factor beta of a bonded block's
    # compression modulus E (1 + beta S^2) (GroundContact.rubber_compression = "bonded_block" only)
    bulk_modulus_Pa: float = field(default=2.0e9, metadata=_rng(1.0e6, _MAX_MODULUS_PA, unit="Pa"))
    compression_shape_coefficient: float = field(default=1.04, metadata=_rng(0.0, 4.0, unit="-"))

    @property
    def length_m(self) -> float:
        """Unstretched belt length = grouser pitch x grouser count. [m]"""
        return self.grouser_pitch_m * self.grouser_count

    @property
    def shear_modulus_Pa(self) -> float:
        return self.youngs_modulus_Pa / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True, kw_only=True)
class RollerContact:
    """Wheel/idler/sprocket-belt contact, paper Sec. 2.3; docs/authors_model.md §5."""

    wheel_youngs_modulus_Pa: float = _pos("Pa", _MAX_MODULUS_PA)
    wheel_poisson_ratio: float = field(default=0.0, metadata=_rng(0.0, 0.5))
    smoothing_kappa_per_m: float = _pos("1/m", 1.0e9)
    normal_damping_ratio_s: float = _nonneg("s", _MAX_DAMPING_RATIO_S)
    sprocket_tangential_damping_N_s_per_m: float = _pos("N s/m", _MAX_DAMPING_N_S_PER_M)
    friction_mu_static: float = _nonneg("-", 10.0)
    friction_mu_kinetic: float = _nonneg("-", 10.0)
    friction_v_e1_m_per_s: float = _pos("m/s", 100.0)
    friction_v_e2_m_per_s: float = _pos("m/s", 100.0)
    friction_k_v_s_per_m: float = _nonneg("s/m", 100.0)
    # "authors": the paper's law at the wheel centre, windowed over the element (Sec. 2.3);
    # "cylinder": the wheel's cylinder against each element's flat face, a line load over the
    # elements it touches (bunker_exudyn.physics.cylinder_contact)
    contact_model: str = field(metadata={"choices": ROLLER_CONTACT_MODELS})
    # the authors' law's force point on the element (ROLLER_FORCE_POINTS; the cylinder law always
    # acts under the wheel centre as it is)
    force_point: str = field(metadata={"choices": ROLLER_FORCE_POINTS})
    # indentation hysteresis of the cylinder law: the rate of indentation below which the
    # loading/unloading switch is smoothed (tanh) [m/s]
    hysteresis_rate_m_per_s: float = _pos("m/s", 10.0)
    # "authors": viscous no-slip grip D_t on the inner face; "pitch_friction": friction
    # mu x normal force at the belt's pitch line; "pitch_stick": the same friction as an
    # elastic-plastic stick (docs/modelling.md)
    sprocket_drive: str = field(metadata={"choices": SPROCKET_DRIVES})
    sprocket_friction_mu: float = _nonneg("-", 10.0)
    # slip speed at the pitch line over which the drive's friction rises to mu (tanh;
    # "pitch_friction" only) [m/s]
    sprocket_friction_slip_m_per_s: float = _pos("m/s", 10.0)


@dataclass(frozen=True, kw_only=True)
class GroundContact:
    """Belt-terrain contact numbers that belong to the vehicle (paper Sec. 2.4)."""

    transversal_parts: int = field(default=0, metadata=_rng(1, 16))
    rubber_damping_Pa_s_per_m: float = _nonneg("Pa s/m", 1.0e12)
    shear_reset_rate_per_s: float = _pos("1/s", 1.0e6)
    slip_velocity_regularisation_m_per_s: float = _pos("m/s", 10.0)
    # the law's variants (authors' model first; the physical profile takes the second)
    normal_direction: str = field(default="element", metadata={"choices": NORMAL_DIRECTIONS})
    grouser_traction: str = field(default="faces", metadata={"choices": GROUSER_TRACTIONS})
    shear_direction: str = field(default="slip_velocity", metadata={"choices": SHEAR_DIRECTIONS})
    face_onset: str = field(default="step", metadata={"choices": FACE_ONSETS})
    # how the rubber under a contact point compresses: E / t, or as a bonded block (RUBBER_COMPRESSIONS)
    rubber_compression: str = field(default="unconfined", metadata={"choices": RUBBER_COMPRESSIONS})
    # tip-plane traction: lateral earth pressure on the side planes over the belt's pressure [-]
    side_earth_pressure_ratio: float = field(default=0.5, metadata=_rng(0.0, 2.0, unit="-"))
    # displacement-directed shear: the soil's unloading shear stiffness over Janosi's initial slope
    # tau_max / K (laws.hardening_shear_mobilisation) [-]
    shear_unloading_ratio: float = field(default=10.0, metadata=_rng(1.0, 1.0e4, unit="-"))
    # a point keeps its shear anchor while it lifts less than this above the ground, so that j
    # accumulates along the whole contact under a track (Wong's j = i x) through the belt's lift
    # between road wheels; 0: reset as soon as the point leaves the ground (the paper) [m]
    shear_reset_height_m: float = field(default=0.0, metadata=_rng(0.0, 0.1, unit="m"))
    # the soil damping k_vt the law uses [Pa s/m]; negative: the soil file's
    soil_damping_Pa_s_per_m: float = field(default=-1.0, metadata=_rng(-1.0, 1.0e9, unit="Pa s/m"))


@dataclass(frozen=True, kw_only=True)
class VehicleParameters:
    name: str = ""
    environment: Environment = None  # type: ignore[assignment]
    chassis: Chassis = None  # type: ignore[assignment]
    suspension: Suspension = None  # type: ignore[assignment]
    wheels: Wheels = None  # type: ignore[assignment]
    drive: Drive = None  # type: ignore[assignment]
    belt: Belt = None  # type: ignore[assignment]
    roller_contact: RollerContact = None  # type: ignore[assignment]
    ground_contact: GroundContact = None  # type: ignore[assignment]
    source_file: str = ""
    sha256: str = ""
    overrides_json: str = "{}"  # dotted-path overrides applied to the file (sorted JSON)
    profile: str = DEFAULT_PROFILE  # the model profile applied (bunker_exudyn.params.profiles)

    @classmethod
    def load(cls, path: str | Path | None = None) -> "VehicleParameters":
        """Load and validate a vehicle parameter file (default: the built-in BUNKER PRO set)."""
        return load_vehicle(path)

    def with_profile(self, name: str) -> "VehicleParameters":
        """Return a copy with the model profile ``name`` applied (its overrides, as
        :meth:`replace_values`; one of :data:`~bunker_exudyn.params.profiles.MODEL_PROFILES`).
        Apply it before user overrides, so that those win; a profile is applied once."""
        profile = load_profile(name)
        if self.profile != DEFAULT_PROFILE and name != self.profile:
            raise ProfileError(f"{self.source_file}: profile {self.profile!r} is applied already, cannot apply "
                               f"{name!r} on top")
        return replace(self.replace_values(profile.overrides), profile=name)

    def replace_values(self, overrides: dict[str, Any]) -> "VehicleParameters":
        """Return a copy with dotted-path overrides applied, e.g. {"belt.thickness_m": 0.01}.

        The copy passes the same cross-field checks as a loaded file, and its ``sha256`` hashes
        the file's hash together with the overrides (sorted JSON), so a result's provenance
        tells an overridden parameter set from the file it came from.
        """
        if not overrides:
            return self
        new = _apply_overrides(self, overrides)
        _check_consistency(new, f"{self.source_file} (with overrides {sorted(overrides)})")
        merged = {**json.loads(self.overrides_json), **overrides}
        text = json.dumps(merged, sort_keys=True, default=str)
        digest = hashlib.sha256((self.sha256 + json.dumps(overrides, sort_keys=True, default=str)).encode())
        return replace(new, sha256=digest.hexdigest(), overrides_json=text)


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["belt.grouser_height_m=0.01", ...]`` -> ``{"belt.grouser_height_m": 0.01}``.

    The value is read as a TOML value (number, boolean, array, quoted string), so no code is
    executed; each item must be ``dotted.path=value``.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set {item!r}: expected dotted.path=value, e.g. belt.grouser_height_m=0.01")
        shown = item if len(item) <= 80 else item[:77] + "..."
        try:
            out[key.strip()] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            raise ParameterError(f"--set {shown!r}: the value must be a number, true/false, an array or a quoted string")
        except ValueError:  # e.g. an integer of more digits than Python converts (4300)
            raise ParameterError(f"--set {shown!r}: the value is not a number Python can read (too many digits?)")
        except RecursionError:  # arrays nested thousands deep: no parameter is
            raise ParameterError(f"--set {shown!r}: the value is nested too deeply (a parameter is a number, a "
                                 f"string or a flat array)")
    return out


# --------------------------------------------------------------------------------------------
# frame conversion (the only place where the authors' y-up frame is touched)
# --------------------------------------------------------------------------------------------
def authors_to_vehicle(point_a: tuple[float, float, float] | np.ndarray, half_gauge_m: float) -> np.ndarray:
    """Convert a point from the authors' chassis frame to the REP 103 vehicle frame.

    Parameters
    ----------
    point_a : array_like
        (x forward, y up, z right) relative to the authors' chassis ``frame_a``. [m]
    half_gauge_m : float
        Half of the track gauge; frame_a is the left track's reference point. [m]

    Returns
    -------
    ndarray
        (x forward, y left, z up) relative to the vehicle origin V on the centre plane. [m]
    """
    xa, ya, za = (float(v) for v in point_a)
    return np.array([xa, half_gauge_m - za, ya])


def authors_inertia_to_vehicle(diag_a: tuple[float, float, float]) -> np.ndarray:
    """Principal inertias (about authors' x, y_up, z_right) -> (about x, y_left, z_up). [kg m^2]"""
    ixx, iyy_up, izz_right = diag_a
    return np.array([ixx, izz_right, iyy_up])


def plane_to_vehicle(xy_up: tuple[float, float], lateral_y_m: float) -> np.ndarray:
    """Track-plane point (x, y_up) of the authors -> vehicle (x, y_left, z_up) at lateral y. [m]"""
    return np.array([float(xy_up[0]), lateral_y_m, float(xy_up[1])])


# --------------------------------------------------------------------------------------------
# loading and validation
# --------------------------------------------------------------------------------------------
def default_vehicle_path() -> Path:
    """Path of the built-in BUNKER PRO parameter set."""
    return Path(str(resources.files("bunker_exudyn.data") / "vehicles" / "bunker_pro.toml"))


def load_vehicle(path: str | Path | None = None) -> VehicleParameters:
    """Read, validate and return a :class:`VehicleParameters` (raises :class:`ParameterError`)."""
    p = Path(path) if path is not None else default_vehicle_path()
    try:
        raw_bytes = read_input(p, binary=True)
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the name
        raise ParameterError(f"{p}: cannot read parameter file ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        data = tomllib.loads(raw_bytes.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{p}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ParameterError(f"{p}: not valid TOML (nested too deeply)") from None
    version = data.pop("schema_version", None)
    if type(version) is not int or version != SCHEMA_VERSION:
        raise ParameterError(f"{p}: schema_version must be {SCHEMA_VERSION} (got {version!r})")
    name = data.pop("name", "")
    if not isinstance(name, str):
        raise ParameterError(f"{p}: name must be a string")
    data.pop("description", None)
    values = _build(VehicleParameters, data, str(p), "", skip={"name", "source_file", "sha256", "overrides_json", "profile"})
    params = VehicleParameters(**values, name=name, source_file=str(p),
                               sha256=hashlib.sha256(raw_bytes).hexdigest())
    _check_consistency(params, str(p))
    return params


def _is_param_leaf(v: Any) -> bool:
    return isinstance(v, dict) and "value" in v


def _build(cls: type, table: dict, file: str, prefix: str, skip: set[str] = frozenset()) -> dict:
    hints = get_type_hints(cls)
    names = [f.name for f in fields(cls) if f.name not in skip]
    for key in table:
        if key not in names:
            close = difflib.get_close_matches(key, names, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (allowed: {', '.join(names)})"
            raise ParameterError(f"{file}: unknown key '{prefix}{key}'{hint}")
    out: dict[str, Any] = {}
    for f in fields(cls):
        if f.name in skip:
            continue
        key = prefix + f.name
        if f.name not in table:
            raise ParameterError(f"{file}: missing key '{key}'")
        typ = hints[f.name]
        raw = table[f.name]
        if is_dataclass(typ):
            if not isinstance(raw, dict) or _is_param_leaf(raw):
                raise ParameterError(f"{file}: '{key}' must be a table [{key}]")
            out[f.name] = typ(**_build(typ, raw, file, key + "."))
        else:
            out[f.name] = _leaf(raw, typ, f.metadata, file, key)
    return out


def _leaf(raw: Any, typ: Any, meta: Any, file: str, key: str) -> Any:
    if not _is_param_leaf(raw):
        raise ParameterError(f"{file}: '{key}' must be an inline table {{ value = ..., source = \"...\" }}")
    extra = set(raw) - {"value", "source"}
    if extra:
        raise ParameterError(f"{file}: '{key}' has unknown fields {sorted(extra)} (allowed: value, source)")
    if not isinstance(raw.get("source"), str) or not raw["source"].strip():
        raise ParameterError(f"{file}: '{key}.source' must be a non-empty string saying where the value comes from")
    value = raw["value"]
    unit = meta.get("unit", "")
    if get_origin(typ) is tuple:
        n = len(get_args(typ))
        if not isinstance(value, list) or len(value) != n:
            raise ParameterError(f"{file}: '{key}' must be a list of {n} numbers [{unit}]")
        vals = tuple(_number(v, float, meta, file, f"{key}[{i}]", unit) for i, v in enumerate(value))
        return vals
    if "choices" in meta:
        if value not in meta["choices"]:
            raise ParameterError(f"{file}: '{key}' = {short(value)} is not one of {', '.join(meta['choices'])}")
        return value
    return _number(value, typ, meta, file, key, unit)


def _number(value: Any, typ: Any, meta: Any, file: str, key: str, unit: str) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{file}: '{key}' must be a number [{unit}] (got {short(value)})")
    if typ is int:
        if not isinstance(value, int):
            raise ParameterError(f"{file}: '{key}' must be an integer (got {short(value)})")
    elif not is_number(value):
        raise ParameterError(f"{file}: '{key}' must be finite (got {short(value)})")
    allowed = meta.get("range")
    if allowed is not None and not allowed.contains(value):
        raise ParameterError(f"{file}: '{key}' = {short(value)} is outside the allowed range {allowed.text()}")
    return typ(value) if typ in (int, float) else value


def _check_consistency(p: VehicleParameters, file: str) -> None:
    """Cross-field checks that a single range cannot express."""
    _check_derived(p, file)
    b = p.belt
    if b.grouser_length_m >= b.grouser_pitch_m:
        raise ParameterError(f"{file}: 'belt.grouser_length_m' must be < belt.grouser_pitch_m")
    if p.roller_contact.friction_v_e1_m_per_s >= p.roller_contact.friction_v_e2_m_per_s:
        raise ParameterError(f"{file}: 'roller_contact.friction_v_e1_m_per_s' must be < friction_v_e2_m_per_s")


def _check_derived(p: VehicleParameters, file: str) -> None:
    """Masses and inertias derived from several values must be finite and > 0 (each value may be
    in range while their product overflows or underflows, e.g. a width of 1e308 m)."""
    derived = [(f"wheels.{name}", getattr(p.wheels, name), ("mass_kg", "inertia_axial_kg_m2",
                                                           "inertia_transverse_kg_m2"))
               for name in ("sprocket", "idler_1", "idler_2", "support_roller", "road_wheel")]
    derived.append(("belt", p.belt, ("length_m", "shear_modulus_Pa")))
    for where, obj, names in derived:
        for name in names:
            try:
                value = getattr(obj, name)
            except (OverflowError, ZeroDivisionError):
                value = math.inf
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f"{file}: '{where}' gives {name} = {value!r}; its values must give a "
                                     f"finite {name} > 0 (a unit error?)")


def _parameter_fields(obj: Any) -> dict[str, Any]:
    """Fields of ``obj`` that a file sets: tables, ranged values and choices (not name,
    source_file, sha256, overrides_json: an override must not fake the provenance)."""
    hints = get_type_hints(type(obj))
    return {f.name: f for f in fields(obj)
            if "range" in f.metadata or "choices" in f.metadata or is_dataclass(hints[f.name])}


def _apply_overrides(obj: Any, overrides: dict[str, Any]) -> Any:
    """Apply dotted-path overrides to nested frozen dataclasses, validating each value's range."""
    for path, value in overrides.items():
        parts = path.split(".")
        chain = [obj]
        for depth, part in enumerate(parts[:-1]):
            if not is_dataclass(chain[-1]):
                raise ParameterError(f"override '{path}': '{'.'.join(parts[:depth])}' is a value, not a table")
            names = list(_parameter_fields(chain[-1]))
            if part not in names:
                raise ParameterError(f"override '{path}': unknown table '{part}' (allowed: {', '.join(names)})")
            chain.append(getattr(chain[-1], part))
        leaf_owner = chain[-1]
        if not is_dataclass(leaf_owner):
            raise ParameterError(f"override '{path}': '{'.'.join(parts[:-1])}' is a value, not a table")
        fmap = _parameter_fields(leaf_owner)
        if parts[-1] not in fmap:
            close = difflib.get_close_matches(parts[-1], list(fmap), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (allowed: {', '.join(fmap)})"
            raise ParameterError(f"override '{path}': unknown key{hint}")
        f = fmap[parts[-1]]
        typ = get_type_hints(type(leaf_owner))[f.name]
        if is_dataclass(typ):
            raise ParameterError(f"override '{path}': is a table, give one of its keys")
        checked = _leaf({"value": value, "source": "override"}, typ, f.metadata, "override", path)
        new = replace(leaf_owner, **{f.name: checked})
        for owner, part in zip(reversed(chain[:-1]), reversed(parts[:-1])):
            new = replace(owner, **{part: new})
        obj = new
    return obj
