"""Terrain files: reading a terrain TOML (or a soil name or file, a flat terrain of that soil) into
one of the terrains of :mod:`bunker_exudyn.params.terrain`.

Terrain files (``schema_version = 1``; the user's page with a worked example: docs/formats.md §1)
---------------------------------------------------------------------------------------------
Bundled files live in ``bunker_exudyn/data/terrains/NAME.toml`` (repository
``src/bunker_exudyn/data/terrains``). :func:`load_terrain` also accepts a soil name or soil TOML (a flat terrain of
that soil) and a path to a user's terrain TOML. Keys common to all types::

    schema_version = 1
    type = "flat"              # "flat" | "inclined" | "step" | "grid"
    name = "my_terrain"        # optional, default: the file stem
    description = "..."        # optional
    soil = "sandy_loam_paper"  # bundled soil name, or soil TOML path relative to this file;
                               # optional only if load_terrain(..., default_soil=...) is given

Type-specific keys (all optional, defaults as in the classes)::

    # type = "flat"
    height_m = 0.0
    # type = "inclined": dz/dx = tan(longitudinal), dz/dy = tan(side); |angle| < 90
    longitudinal_slope_deg = 10.0
    side_slope_deg = 0.0
    height_m = 0.0
    # type = "step"
    height_m = 0.153
    edge_x_m = 0.3
    sharpness_per_m = 1e4      # > 0 and <= 1e15
    # type = "grid"
    heights = "heights.csv"    # required; .csv (comma separated, '#' comments) or .npy, [m];
                               # shape (ny, nx): row j is y_m[j], column i is x_m[i];
                               # |height| <= 1e4 m (also height_m of the other types)
    x_m = [0.0, 0.5, 1.0]      # required: explicit, strictly increasing axis [m] (spacing
                               # >= 1e-6 m, |x| <= 1e7 m), or
    x_m = { start = 0.0, step = 0.5, count = 3 }   # count optional (default: from heights)
    y_m = ...                  # required, same forms
    soils = ["sandy_loam_paper", "dry_sand_lll"]   # instead of `soil`: one soil per index
    soil_index = "soils.csv"   # optional, integers in [0, len(soils)), shape (ny-1, nx-1):
                               # one per cell, row j = cell [y_m[j], y_m[j+1]]; default all 0
    outside_soil = "linoleum"  # optional soil outside the grid; default: the default_soil
                               # argument of load_terrain, else the first soil

Files are parsed without code execution (``tomllib``; ``np.load(..., allow_pickle=False)``).
Every problem raises a one-line :class:`TerrainError` naming the file, the key and what is
allowed (same style as :class:`~bunker_exudyn.params.soils.SoilError`). Analytic terrains
have no file form (that would need code execution); build them in Python.
"""
from __future__ import annotations

import difflib
import importlib.resources
import io
import math
import os
import tomllib
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bunker_exudyn.params.dem import read_dem
from bunker_exudyn.params.soils import (
    SCALED_KEYS, Soil, SoilError, VALUE_KEYS, list_soils, load_soil, soil_from_mapping)
from bunker_exudyn.params.terrain import (
    FlatTerrain, GridTerrain, InclinedPlane, StepTerrain, TerrainError, check_axis, check_heights,
    check_soil_index, check_terrain_number, number_fields, terrain_error)
from bunker_exudyn.schema import (
    MAX_DATA_FILE_BYTES, as_float, did_you_mean, is_bare_name, is_file, read_input, read_utf8, short)

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable


_SOIL_VALUE_KEYS = frozenset(VALUE_KEYS) | frozenset(SCALED_KEYS)

__all__ = ["SCHEMA_VERSION", "list_terrains", "load_terrain", "terrain_from_mapping"]

#: Version of the terrain TOML schema understood by this loader.
SCHEMA_VERSION: int = 1

_SIMPLE_TYPES: dict[str, type] = {"flat": FlatTerrain, "inclined": InclinedPlane,
                                  "step": StepTerrain}

_COMMON_KEYS: tuple[str, ...] = ("schema_version", "type", "name", "description", "soil")

_GRID_KEYS: tuple[str, ...] = ("heights", "x_m", "y_m", "soils", "soil_index", "outside_soil", "origin_en")

_AXIS_KEYS: tuple[str, ...] = ("start", "step", "count")

_TYPE_KEYS: dict[str, tuple[str, ...]] = {
    **{kind: number_fields(cls) for kind, cls in _SIMPLE_TYPES.items()}, "grid": _GRID_KEYS}


def _package_terrain_dir() -> Any:
    """Folder of the bundled terrain files, ``bunker_exudyn.data / terrains`` (a Traversable)."""
    return importlib.resources.files("bunker_exudyn.data") / "terrains"


def list_terrains() -> list[str]:
    """Names of the bundled terrains (sorted file stems of ``data/terrains/*.toml``). [-]"""
    return sorted(entry.name[:-5] for entry in _package_terrain_dir().iterdir()
                  if entry.name.endswith(".toml"))


def load_terrain(spec: str | os.PathLike[str], default_soil: Soil | None = None) -> Any:
    """Load a terrain by name or path.

    Parameters
    ----------
    spec : str or os.PathLike
        A bare name (no directory part, no ``.toml``) is looked up first among the bundled
        terrains (:func:`list_terrains`), then among the bundled soils (giving a
        :class:`FlatTerrain` of that soil, so ``--terrain linoleum`` keeps working). Anything
        else is read as a file: a terrain TOML (module docstring), or a soil TOML (no ``type``
        key and a soil value key such as ``k_phi_*``) giving a flat terrain. [-]
    default_soil : Soil or None
        Soil of a terrain file without ``soil`` / ``soils``, and the default soil outside a
        grid. [-]

    Returns
    -------
    FlatTerrain, InclinedPlane, StepTerrain or GridTerrain
        The terrain.

    Raises
    ------
    TerrainError
        Unknown name, unreadable file, invalid TOML or any invalid value (one line).
    """
    if not is_bare_name(spec):
        path = Path(spec)
        return _load_file(path, path.parent, default_soil)
    name = str(spec)
    resource = _package_terrain_dir() / f"{name}.toml"
    if is_file(resource):
        return _load_file(resource, _package_terrain_dir(), default_soil)
    if name in list_soils():
        return _flat_on(load_soil(name))
    close = difflib.get_close_matches(name, list_terrains() + list_soils(), n=1)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    # named by what the user typed, not by the package folder searched
    raise terrain_error(name, None, f"unknown terrain or soil{hint} (terrains: {', '.join(list_terrains())}; "
                            f"soils: {', '.join(list_soils())})")


def _flat_on(soil: Soil) -> FlatTerrain:
    """The flat terrain z = 0 of one soil, named like the CLI's ("flat <soil>")."""
    return FlatTerrain(soil, name=f"flat {soil.name}")


def _load_file(resource: Path | Traversable, base: Path | Traversable,
               default_soil: Soil | None) -> Any:
    """Read, parse and build a terrain (or soil) TOML file; see :func:`load_terrain`."""
    origin = str(resource)
    text = read_utf8(resource, origin, "terrain file", terrain_error)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise terrain_error(origin, None, f"invalid TOML ({exc})") from None
    except RecursionError:
        raise terrain_error(origin, None, "invalid TOML (nested too deeply)") from None
    if "type" not in data and any(key in _SOIL_VALUE_KEYS for key in data):  # a soil file
        try:
            return _flat_on(soil_from_mapping(data, origin))
        except SoilError as exc:
            raise TerrainError(str(exc)) from None
    stem = resource.name[:-5] if resource.name.endswith(".toml") else resource.name
    return terrain_from_mapping(data, origin, base, default_soil, stem)


def terrain_from_mapping(data: Mapping[str, Any], origin: str = "<mapping>",
                         base: Path | Traversable = Path(), default_soil: Soil | None = None,
                         default_name: str = "terrain") -> Any:
    """Build a validated terrain from parsed terrain-TOML content (module docstring).

    Parameters
    ----------
    data : Mapping
        Parsed file content. [units of the keys]
    origin : str
        Name used in error messages (file path). [-]
    base : Path or Traversable
        Folder that relative soil and grid file names are resolved against. [-]
    default_soil : Soil or None
        Soil when the file names none; default soil outside a grid. [-]
    default_name : str
        Name when the file has no ``name`` key. [-]

    Returns
    -------
    FlatTerrain, InclinedPlane, StepTerrain or GridTerrain
        The terrain.
    """
    kind = _check_header(data, origin)
    allowed = _COMMON_KEYS + _TYPE_KEYS[kind]
    for key in data:
        if key not in allowed:
            other = [k for k, keys in _TYPE_KEYS.items() if key in keys]
            note = f" (a key of type '{other[0]}')" if other else ""
            raise terrain_error(origin, key, f"unknown key for type '{kind}'{note}"
                        + did_you_mean(key, allowed))
    name = _text(data, "name", default_name, origin)
    _text(data, "description", "", origin)
    if kind == "grid":
        return _grid_from_mapping(data, origin, base, default_soil, name)
    soil = _soil_key(data, "soil", origin, base, default_soil)
    numbers = {key: check_terrain_number(data[key], key, origin) for key in _TYPE_KEYS[kind]
               if key in data}
    return _SIMPLE_TYPES[kind](soil, name=name, **numbers)


def _check_header(data: Mapping[str, Any], origin: str) -> str:
    """Check ``schema_version`` and ``type``; return the type."""
    version = data.get("schema_version")
    if type(version) is not int or version != SCHEMA_VERSION:
        raise terrain_error(origin, "schema_version", f"must be {SCHEMA_VERSION}, got {version!r}"
                    if version is not None else f"missing (required, = {SCHEMA_VERSION})")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in _TYPE_KEYS:
        hint = "missing (required)" if kind is None else f"unknown type {short(kind)}"
        raise terrain_error(origin, "type", f"{hint}; allowed: {', '.join(map(repr, _TYPE_KEYS))}")
    return kind


def _text(data: Mapping[str, Any], key: str, default: str, origin: str) -> str:
    """Optional non-empty string value ``data[key]`` (``default`` when absent)."""
    value = data.get(key, default)
    if not isinstance(value, str) or (key == "name" and not value.strip()):
        raise terrain_error(origin, key, f"must be a non-empty string, got {value!r}")
    return value


def _soil_key(data: Mapping[str, Any], key: str, origin: str, base: Path | Traversable,
              default: Soil | None) -> Soil:
    """The soil named by ``data[key]`` (``default`` when absent and given)."""
    if key not in data:
        if default is not None:
            return default
        raise terrain_error(origin, key, f"missing (required: a bundled soil name ("
                                 f"{', '.join(list_soils())}) or a soil TOML path relative to "
                                 f"this file)")
    return _load_soil_spec(data[key], origin, key, base)


def _load_soil_spec(spec: Any, origin: str, key: str, base: Path | Traversable) -> Soil:
    """Load one soil by bundled name or by a path relative to ``base``."""
    if not isinstance(spec, str) or not spec.strip():
        raise terrain_error(origin, key, f"must be a soil name or soil TOML path, got {spec!r}")
    try:
        return load_soil(spec if is_bare_name(spec) else base / spec)
    except SoilError as exc:
        raise terrain_error(origin, key, str(exc)) from None


def _grid_from_mapping(data: Mapping[str, Any], origin: str, base: Path | Traversable,
                       default_soil: Soil | None, name: str) -> GridTerrain:
    """Build a :class:`GridTerrain` from a ``type = "grid"`` table (module docstring)."""
    georeference = None
    if isinstance(data.get("heights"), str) and data["heights"].lower().endswith((".tif", ".tiff")):
        # a DEM: the axes come from its georeference (params.dem), in the local frame
        for key in ("x_m", "y_m"):
            if key in data:
                raise terrain_error(origin, key, "given with a GeoTIFF 'heights', whose axes come from the raster")
        x, y, raw, georeference = read_dem(Path(str(base / data["heights"])), origin, _origin_en(data, origin))
    else:
        if "origin_en" in data:
            raise terrain_error(origin, "origin_en", "applies to a GeoTIFF 'heights' only")
        raw = _read_array(data, "heights", origin, base, required=True)
    if raw.ndim != 2 or min(raw.shape) < 2:
        raise terrain_error(origin, "heights", f"must be a 2-d table of at least 2 x 2 (rows = y, "
                                       f"columns = x), got shape {raw.shape}")
    if georeference is None:
        x = _axis_key(data, "x_m", raw.shape[1], origin)
        y = _axis_key(data, "y_m", raw.shape[0], origin)
    heights = check_heights(raw, (y.size, x.size), origin, "heights")
    if "soil" in data and "soils" in data:
        raise terrain_error(origin, "soils", "given together with 'soil'; use only one of them")
    if "soils" in data:
        specs = data["soils"]
        if not isinstance(specs, list) or not specs:
            raise terrain_error(origin, "soils", f"must be a non-empty list of soil names or paths, "
                                         f"got {specs!r}")
        soils = tuple(_load_soil_spec(spec, origin, "soils", base) for spec in specs)
    else:
        soils = (_soil_key(data, "soil", origin, base, default_soil),)
    raw_index = _read_array(data, "soil_index", origin, base, required=False)
    if raw_index is not None and "soils" not in data:
        raise terrain_error(origin, "soil_index", "needs the list 'soils' it indexes")
    index = check_soil_index(raw_index, (y.size - 1, x.size - 1), len(soils), origin,
                              "soil_index")
    outside = (_load_soil_spec(data["outside_soil"], origin, "outside_soil", base)
               if "outside_soil" in data else default_soil)
    try:
        return GridTerrain(x, y, heights, soils, index, outside, name, georeference=georeference)
    except TerrainError as exc:  # name the file, not the object
        raise terrain_error(origin, "heights", str(exc)) from None


def _origin_en(data: Mapping[str, Any], origin: str) -> tuple[float, float] | None:
    """``origin_en = [easting, northing]`` [m] of a DEM terrain, None when not given."""
    if "origin_en" not in data:
        return None
    value = data["origin_en"]
    if not (isinstance(value, list) and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        raise terrain_error(origin, "origin_en", f"must be [easting, northing] in metres, got {short(value)}")
    return float(value[0]), float(value[1])


def _read_array(data: Mapping[str, Any], key: str, origin: str, base: Path | Traversable,
                required: bool) -> np.ndarray | None:
    """Array from the .csv or .npy file named by ``data[key]`` (relative to ``base``)."""
    if key not in data:
        if required:
            raise terrain_error(origin, key, "missing (required: a .csv or .npy file relative to this "
                                     "file)")
        return None
    rel = data[key]
    if not isinstance(rel, str) or not rel.lower().endswith((".csv", ".npy")):
        raise terrain_error(origin, key, f"must name a .csv or .npy file, got {rel!r}")
    resource = base / rel
    try:
        if rel.lower().endswith(".npy"):
            data_bytes = read_input(resource, binary=True, max_bytes=MAX_DATA_FILE_BYTES)
            try:
                array = np.load(io.BytesIO(data_bytes), allow_pickle=False)
            except Exception as exc:  # noqa: BLE001 - a corrupt header fails in many ways (TokenError, ...)
                raise ValueError(" ".join(str(exc).split())[:200] or type(exc).__name__) from None
            if not isinstance(array, np.ndarray) or array.dtype.kind not in "iuf":
                raise ValueError(f"its values are {getattr(array, 'dtype', type(array).__name__)}, not real numbers")
            return array
        with warnings.catch_warnings():  # an empty table is reported below by its shape
            warnings.simplefilter("ignore", UserWarning)
            return np.loadtxt(io.StringIO(read_input(resource)), delimiter=",",
                              comments="#", ndmin=2)
    except OSError as exc:
        raise terrain_error(origin, key, f"cannot read '{resource}' ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise terrain_error(origin, key, f"'{resource}' is not a numeric table ({exc})") from None


def _axis_key(data: Mapping[str, Any], key: str, count: int, origin: str) -> np.ndarray:
    """Grid axis from an explicit list or a ``{start, step, count}`` table (``count`` nodes)."""
    if key not in data:
        raise terrain_error(origin, key, "missing (required: a list of coordinates or "
                                 "{ start = ..., step = ..., count = ... })")
    spec = data[key]
    if isinstance(spec, Mapping):
        axis = _regular_axis(spec, key, count, origin)
    elif isinstance(spec, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in spec):
        axis = check_axis(spec, origin, key)
    else:
        raise terrain_error(origin, key, f"must be a list of coordinates or a table {{start, step, "
                                 f"count}}, got {spec!r}")
    if axis.size != count:
        raise terrain_error(origin, key, f"has {axis.size} nodes but 'heights' has {count} along it")
    return axis


def _regular_axis(spec: Mapping[str, Any], key: str, count: int, origin: str) -> np.ndarray:
    """Axis start + step * arange(count) from a ``{start, step, count}`` table."""
    for sub in spec:
        if sub not in _AXIS_KEYS:
            raise terrain_error(origin, f"{key}.{sub}", "unknown key" + did_you_mean(sub, _AXIS_KEYS))
    values = [spec.get(sub) for sub in ("start", "step")]
    n = spec.get("count", count)
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in values):
        raise terrain_error(origin, key, f"'start' and 'step' must be numbers, got {[short(v) for v in values]}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise terrain_error(origin, f"{key}.count", f"must be an integer >= 2, got {short(n)}")
    if n != count:  # before building it: a count of 10**12 must not allocate
        raise terrain_error(origin, key, f"has {short(n)} nodes (count) but 'heights' has {count} along it")
    start, step = (as_float(v) for v in values)
    with np.errstate(over="ignore", invalid="ignore"):
        axis = start + step * np.arange(n)
    return check_axis(axis, origin, key)
