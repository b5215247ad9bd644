"""Soil parameter sets: the :class:`Soil` record and its TOML loader.

Bundled files live in ``bunker_exudyn/data/soils/NAME.toml`` (repository ``src/bunker_exudyn/data/soils``).
File format (``schema_version = 1``; the user's page with a worked example: docs/formats.md §2)::

    schema_version = 1
    name = "sandy_loam_paper"
    description = "..."
    citation = "..."
    is_rigid = false
    k_c_N_per_m_n1 = 52530.0          # or k_c_kN_per_m_n1 = 52.53
    k_phi_N_per_m_n2 = 1127970.0      # or k_phi_kN_per_m_n2 = 1127.97
    n = 0.9
    cohesion_Pa = 0.0                 # or cohesion_kPa
    friction_angle_deg = 20.0
    shear_modulus_K_m = 0.025
    friction_coefficient_mu_s = 0.9
    damping_k_vt_Pa_s_per_m = 530100.0
    specific_weight_N_per_m3 = 11000.0   # or specific_weight_kN_per_m3
    unloading_k0_Pa_per_m = 2.0e8        # optional: a soil with memory (or unloading_k0_kN_per_m3)
    unloading_A_u_Pa_per_m2 = 0.0        # optional (or unloading_A_u_kN_per_m4)

    [source]                          # optional, one string per value key
    n = "Wong (2001) Table 2.3"

Every key states its unit. kN-based values are accepted only through the explicitly named
``*_kN_*`` / ``*_kPa`` keys and are converted to SI once, at load time. Any problem raises a
one-line :class:`SoilError` naming the file, the key and the allowed range.

Bekker moduli are those of the paper, Sec. 2.4 (Febbraro et al. 2025); parameter meaning as in
Wong (2001) Ch. 2. The two unloading keys give the soil a memory: k_u = k_0 + A_u z_u, the slope
of Wong's unloading-reloading line (Sec. 2.4.3; docs/soil_memory.md); without them the soil is
elastic, as in the paper.
"""
from __future__ import annotations

import dataclasses
import difflib
import importlib.resources
import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

from bunker_exudyn.schema import (
    InputError, Range, as_float, checked_number, did_you_mean, is_bare_name, is_file, read_utf8, short)

__all__ = ["Soil", "SoilError", "SCHEMA_VERSION", "load_soil", "list_soils", "soil_from_mapping"]

#: Version of the soil TOML schema understood by this loader.
SCHEMA_VERSION: int = 1

_TEXT_KEYS: tuple[str, ...] = ("name", "description", "citation")

#: value key -> (check, description of the allowed range). The upper bounds are far beyond any
#: soil (the stiffest set, linoleum, has k_phi = 1e10, c = 2.3e6 Pa, n <= 1.6, mu_s <= 0.9): they
#: catch unit errors and keep k_c / b + k_phi and the pressures finite.
_NUMERIC_RULES: dict[str, Range] = {
    "k_c_N_per_m_n1": Range(0.0, 1e15, unit="N/m^(n+1)"),
    "k_phi_N_per_m_n2": Range(0.0, 1e15, unit="N/m^(n+2)"),
    "n": Range(0.0, 10.0, lo_open=True),
    "cohesion_Pa": Range(0.0, 1e12, unit="Pa"),
    "friction_angle_deg": Range(0.0, 90.0, hi_open=True, unit="deg"),
    "shear_modulus_K_m": Range(0.0, 10.0, lo_open=True, unit="m"),
    "friction_coefficient_mu_s": Range(0.0, 10.0),
    "damping_k_vt_Pa_s_per_m": Range(0.0, 1e15, unit="Pa s/m"),
    "specific_weight_N_per_m3": Range(0.0, 1e6, unit="N/m^3"),
}

#: Optional value keys (default 0): the repetitive-loading response (Wong 2001, Sec. 2.4.3),
#: k_u = k_0 + A_u z_u. Both 0 (or absent): the soil is elastic (no memory).
_OPTIONAL_RULES: dict[str, Range] = {
    "unloading_k0_Pa_per_m": Range(0.0, 1e15, unit="Pa/m"),
    "unloading_A_u_Pa_per_m2": Range(0.0, 1e18, unit="Pa/m^2"),
}

#: Explicitly named non-SI keys: key -> (SI key, factor to SI).
SCALED_KEYS: dict[str, tuple[str, float]] = {
    "k_c_kN_per_m_n1": ("k_c_N_per_m_n1", 1e3),
    "k_phi_kN_per_m_n2": ("k_phi_N_per_m_n2", 1e3),
    "cohesion_kPa": ("cohesion_Pa", 1e3),
    "damping_k_vt_kN_s_per_m3": ("damping_k_vt_Pa_s_per_m", 1e3),
    "specific_weight_kN_per_m3": ("specific_weight_N_per_m3", 1e3),
    "unloading_k0_kN_per_m3": ("unloading_k0_Pa_per_m", 1e3),
    "unloading_A_u_kN_per_m4": ("unloading_A_u_Pa_per_m2", 1e3),
}

VALUE_KEYS: tuple[str, ...] = tuple(_NUMERIC_RULES) + tuple(_OPTIONAL_RULES) + ("is_rigid",)
_FILE_KEYS: tuple[str, ...] = (("schema_version",) + _TEXT_KEYS + VALUE_KEYS
                               + tuple(SCALED_KEYS) + ("source",))


class SoilError(InputError):
    """Invalid or missing soil definition (one-line message naming file and key)."""


def _fail(origin: str, key: str | None, message: str) -> SoilError:
    """Build a one-line :class:`SoilError`.

    Parameters
    ----------
    origin : str
        File path or other origin of the data [-].
    key : str or None
        Offending key, if any [-].
    message : str
        What is wrong and what is allowed [-].

    Returns
    -------
    SoilError
        The error to raise.
    """
    where = f"{origin}: key '{key}'" if key is not None else origin
    return SoilError(f"{where}: {message}".replace("\n", " "))


@dataclass(frozen=True)
class Soil:
    """One terrain parameter set, SI units (paper Sec. 2.4, Table 1; Wong 2001 Table 2.3).

    Parameters
    ----------
    name : str
        Identifier (file stem for bundled soils) [-].
    description : str
        Human-readable description [-].
    citation : str
        Where the values come from [-].
    k_c_N_per_m_n1 : float
        Cohesive modulus of deformation k_c [N/m^(n+1)].
    k_phi_N_per_m_n2 : float
        Frictional modulus of deformation k_phi [N/m^(n+2)].
    n : float
        Exponent of deformation [-].
    cohesion_Pa : float
        Apparent cohesion c [Pa].
    friction_angle_deg : float
        Angle of internal shearing resistance phi [deg].
    shear_modulus_K_m : float
        Janosi-Hanamoto shear deformation modulus K [m].
    friction_coefficient_mu_s : float
        Track-soil friction coefficient mu_s [-].
    damping_k_vt_Pa_s_per_m : float
        Soil damping coefficient k_vt [Pa s/m] (= N s/m^3).
    specific_weight_N_per_m3 : float
        Specific weight gamma_s [N/m^3].
    is_rigid : bool
        True for rigid surfaces (linoleum, concrete) [-].
    unloading_k0_Pa_per_m, unloading_A_u_Pa_per_m2 : float
        k_0 [Pa/m] and A_u [Pa/m^2] of the unloading-reloading slope k_u = k_0 + A_u z_u
        (Wong 2001, Sec. 2.4.3); both 0: the soil is elastic, it has no memory. [SI]
    sources : tuple of (str, str)
        Per-value source notes as (key, text) pairs [-].
    """

    name: str
    description: str
    citation: str
    k_c_N_per_m_n1: float
    k_phi_N_per_m_n2: float
    n: float
    cohesion_Pa: float
    friction_angle_deg: float
    shear_modulus_K_m: float
    friction_coefficient_mu_s: float
    damping_k_vt_Pa_s_per_m: float
    specific_weight_N_per_m3: float
    is_rigid: bool = False
    unloading_k0_Pa_per_m: float = 0.0
    unloading_A_u_Pa_per_m2: float = 0.0
    sources: tuple[tuple[str, str], ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        """Validate the values (same rules as the TOML loader)."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                  if f.name in VALUE_KEYS}
        checked = _check_values(values, f"Soil({self.name!r})")
        for key, value in checked.items():   # store ints given by a caller as floats
            object.__setattr__(self, key, value)

    @property
    def has_memory(self) -> bool:
        """True if the soil keeps its ruts (unloading parameters given, Wong 2001 Sec. 2.4.3)."""
        return self.unloading_k0_Pa_per_m > 0.0 or self.unloading_A_u_Pa_per_m2 > 0.0

    @property
    def tan_phi(self) -> float:
        """Tangent of the friction angle [-]."""
        return math.tan(math.radians(self.friction_angle_deg))

    @property
    def friction_angle_rad(self) -> float:
        """Friction angle phi [rad]."""
        return math.radians(self.friction_angle_deg)

    def source(self, key: str) -> str:
        """Source note of one value ('' if none was given).

        Parameters
        ----------
        key : str
            SI value key, e.g. ``"n"`` [-].

        Returns
        -------
        str
            Source text [-].
        """
        return dict(self.sources).get(key, "")


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------
def _check_number(value: Any, key: str, origin: str) -> float:
    """Coerce a TOML number (int or float, not bool) to a finite float and range-check it.

    Parameters
    ----------
    value : Any
        Raw value [unit of the key].
    key : str
        SI key naming the rule [-].
    origin : str
        File or origin for messages [-].

    Returns
    -------
    float
        The value [unit of the key].
    """
    try:
        return checked_number(value, _NUMERIC_RULES[key])
    except ValueError as exc:
        raise _fail(origin, key, str(exc)) from None


def _check_values(values: Mapping[str, Any], origin: str) -> dict[str, Any]:
    """Check all SI value keys (types, ranges, k_c/k_phi not both zero).

    Parameters
    ----------
    values : Mapping
        SI key -> raw value [units of the keys].
    origin : str
        File or origin for messages [-].

    Returns
    -------
    dict
        Checked values (floats, bool for is_rigid) [units of the keys].
    """
    checked: dict[str, Any] = {}
    for key in _NUMERIC_RULES:
        if key not in values:
            alternatives = [k for k, (si, _) in SCALED_KEYS.items() if si == key]
            alt = f" (or '{alternatives[0]}')" if alternatives else ""
            raise _fail(origin, key, f"missing (required{alt}, in {_NUMERIC_RULES[key].text()})")
        checked[key] = _check_number(values[key], key, origin)
    for key, rule in _OPTIONAL_RULES.items():
        try:
            checked[key] = checked_number(values.get(key, 0.0), rule)
        except ValueError as exc:
            raise _fail(origin, key, str(exc)) from None
    rigid = values.get("is_rigid", False)
    if not isinstance(rigid, bool):
        raise _fail(origin, "is_rigid", f"must be true or false, got {short(rigid)}")
    checked["is_rigid"] = rigid
    if checked["k_c_N_per_m_n1"] == 0.0 and checked["k_phi_N_per_m_n2"] == 0.0:
        raise _fail(origin, "k_phi_N_per_m_n2", "k_c and k_phi must not both be 0 "
                                                "(the soil would carry no load)")
    return checked


def _resolve_scaled_keys(data: Mapping[str, Any], origin: str) -> dict[str, Any]:
    """Convert explicitly named kN/kPa keys to SI keys (once), refusing duplicates.

    Parameters
    ----------
    data : Mapping
        File content [units of the keys].
    origin : str
        File or origin for messages [-].

    Returns
    -------
    dict
        Content with only SI value keys [SI].
    """
    resolved = {k: v for k, v in data.items() if k not in SCALED_KEYS}
    for key, (si_key, factor) in SCALED_KEYS.items():
        if key not in data:
            continue
        if si_key in data:
            raise _fail(origin, key, f"given together with '{si_key}'; use only one of them")
        raw = data[key]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise _fail(origin, key, f"must be a number, got {type(raw).__name__} {short(raw)}")
        resolved[si_key] = as_float(raw) * factor
    return resolved


def _check_sources(raw: Any, origin: str) -> tuple[tuple[str, str], ...]:
    """Validate the optional ``[source]`` table.

    Parameters
    ----------
    raw : Any
        The table (key -> text) [-].
    origin : str
        File or origin for messages [-].

    Returns
    -------
    tuple of (str, str)
        Source notes keyed by SI value key (kN keys mapped to their SI key) [-].
    """
    if not isinstance(raw, Mapping):
        raise _fail(origin, "source", "must be a table of key = \"text\"")
    allowed = VALUE_KEYS + tuple(SCALED_KEYS)
    notes = []
    for key, text in raw.items():
        if key not in allowed:
            raise _fail(origin, f"source.{key}", "unknown value key" + did_you_mean(key,
                                                                                     allowed))
        if not isinstance(text, str):
            raise _fail(origin, f"source.{key}", f"must be a string, got {text!r}")
        notes.append((SCALED_KEYS.get(key, (key, 1.0))[0], text))
    return tuple(notes)


def soil_from_mapping(data: Mapping[str, Any], origin: str = "<mapping>") -> Soil:
    """Build a validated :class:`Soil` from parsed TOML content.

    Parameters
    ----------
    data : Mapping
        Parsed file content (see the module docstring for the keys) [units of the keys].
    origin : str, optional
        Name used in error messages (file path) [-].

    Returns
    -------
    Soil
        The soil, SI units [-].

    Raises
    ------
    SoilError
        Unknown, missing, mistyped or out-of-range keys.
    """
    for key in data:
        if key not in _FILE_KEYS:
            raise _fail(origin, key, "unknown key" + did_you_mean(key, _FILE_KEYS))
    version = data.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool) or version != SCHEMA_VERSION:
        raise _fail(origin, "schema_version",
                    f"must be {SCHEMA_VERSION}, got {version!r}" if version is not None
                    else f"missing (required, = {SCHEMA_VERSION})")
    for key in _TEXT_KEYS:
        if key not in data:
            raise _fail(origin, key, "missing (required, a string)")
        if not isinstance(data[key], str) or (key == "name" and not data[key].strip()):
            raise _fail(origin, key, f"must be a non-empty string, got {data[key]!r}")
    values = _check_values(_resolve_scaled_keys(data, origin), origin)
    sources = _check_sources(data.get("source", {}), origin)
    return Soil(name=data["name"], description=data["description"],
                citation=data["citation"], sources=sources, **values)


# --------------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------------
def _package_soil_dir() -> Any:
    """Folder of the bundled soil files (a Traversable).

    Returns
    -------
    importlib.resources.abc.Traversable
        ``bunker_exudyn.data / soils`` [-].
    """
    return importlib.resources.files("bunker_exudyn.data") / "soils"


def list_soils() -> list[str]:
    """Names of the bundled soils (sorted).

    Returns
    -------
    list of str
        File stems of ``data/soils/*.toml`` [-].
    """
    return sorted(entry.name[:-5] for entry in _package_soil_dir().iterdir()
                  if entry.name.endswith(".toml"))


def _parse_toml(text: str, origin: str) -> dict[str, Any]:
    """Parse TOML text, turning syntax errors into :class:`SoilError`.

    Parameters
    ----------
    text : str
        File content [-].
    origin : str
        File path for messages [-].

    Returns
    -------
    dict
        Parsed content [-].
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _fail(origin, None, f"invalid TOML ({exc})") from None
    except RecursionError:
        raise _fail(origin, None, "invalid TOML (nested too deeply)") from None


def load_soil(name_or_path: str | os.PathLike[str]) -> Soil:
    """Load a soil by bundled name (``"sandy_loam_paper"``) or from a user's TOML path.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A bare name looks up ``bunker_exudyn/data/soils/NAME.toml``; anything with a
        directory part or a ``.toml`` suffix (or a Path object) is read as a file [-].

    Returns
    -------
    Soil
        Validated soil in SI units [-].

    Raises
    ------
    SoilError
        Unknown name, unreadable file, invalid TOML or invalid values.
    """
    if is_bare_name(name_or_path):
        resource = _package_soil_dir() / f"{name_or_path}.toml"
        origin = str(resource)
        if not is_file(resource):
            available = list_soils()
            close = difflib.get_close_matches(str(name_or_path), available, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            # named by what the user typed, not by the package folder searched
            raise _fail(str(name_or_path), None, f"unknown soil{hint} (available: {', '.join(available)})")
        text = resource.read_text(encoding="utf-8")
    else:
        path = Path(name_or_path)
        origin = str(path)
        text = read_utf8(path, origin, "soil file", _fail)
    return soil_from_mapping(_parse_toml(text, origin), origin)


def soil_value_fields() -> tuple[str, ...]:
    """The numeric fields of :class:`Soil`, the ``<field>`` of a ``soil.<field>`` override (of
    ``--set`` and of a sweep). [-]"""
    hints = get_type_hints(Soil)
    return tuple(f.name for f in dataclasses.fields(Soil) if hints[f.name] is float)


def soil_overrides(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """The ``soil.<field>`` entries of dotted-path overrides, as field -> value; a SoilError (one
    line, with the allowed fields) for a ``soil.`` path that names no soil field."""
    fields = soil_value_fields()
    out = {}
    for path, value in overrides.items():
        if not path.startswith("soil."):
            continue
        name = path[len("soil."):]
        if name not in fields:
            raise SoilError(f"--set {path}: not a soil field{did_you_mean(name, fields)}")
        out[name] = value
    return out


def with_soil_values(terrain: Any, values: Mapping[str, Any]) -> Any:
    """``terrain`` with its soil (every soil of a gridded terrain, and the soil outside it) given
    the field values ``values`` (field -> value, e.g. ``{"k_phi_N_per_m_n2": 1e6}``, the
    ``soil.<field>`` of ``--set`` and of a sweep). The soils keep their names; the settle cache
    tells them apart by their values (``settling.terrain_fingerprint``). Raises SoilError (one
    line) for a value outside a field's range; a terrain given by a Python function keeps its own
    soil function unchanged only if ``values`` is empty."""
    if not values:
        return terrain

    def vary(soil: Soil) -> Soil:
        return dataclasses.replace(soil, **values)

    if hasattr(terrain, "soils"):
        return dataclasses.replace(terrain, soils=tuple(vary(s) for s in terrain.soils),
                                   default_soil=vary(terrain.default_soil))
    if not hasattr(terrain, "soil"):
        raise SoilError(f"terrain {getattr(terrain, 'name', type(terrain).__name__)}: has no soil to set "
                        f"{', '.join(sorted(values))} on")
    return dataclasses.replace(terrain, soil=vary(terrain.soil))
