"""The sweep specification (TOML, ``schema_version = 1``; the format is documented in
:mod:`bunker_exudyn.studies.runs.sweep`): reading and checking it, and applying a point's values to
the vehicle parameters and the soil.
"""
from __future__ import annotations

import dataclasses
import difflib
import hashlib
import importlib.resources
import json
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, get_type_hints

from bunker_exudyn.params.parameter_set import DEFAULT_TERRAIN, vehicle_with_values
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.params.soils import SoilError, soil_value_fields, with_soil_values
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.params.vehicle import ParameterError, VehicleParameters, load_vehicle
from bunker_exudyn.schema import InputError, Range, is_bare_name, is_number, one_line, read_input, suggestion
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.options import OptionField, RUN_OPTION_FIELDS
from bunker_exudyn.studies.runs.registry import STUDY_NAMES
from bunker_exudyn.studies.runs.sweep.metrics import Metric, MetricRegistry, default_metrics
from bunker_exudyn.studies.runs.sweep.sampling import Variable, sample_points


SCHEMA_VERSION = 1

METHODS = ("grid", "zip", "latin-hypercube", "sobol")

SCALES = ("linear", "log")

#: Largest number of points a specification may generate (guards against a typo in a count).
MAX_POINTS = 100_000


class SweepError(InputError):
    """Invalid sweep specification or sweep folder (one line naming file, field and what is allowed)."""


#: Study options of ``[base]`` and ``[[vary]]``: the run options of ``bunker-exudyn run`` (their one
#: declaration, :data:`~bunker_exudyn.simulation.options.RUN_OPTION_FIELDS`), plus the sweep's own
#: max_wall_s and the Study field pretension_N.
STUDY_OPTIONS: Mapping[str, OptionField] = {
    **RUN_OPTION_FIELDS,
    "max_wall_s": OptionField("float", Range(0.0, None, lo_open=True, unit="s")),
    "pretension_N": OptionField("float", Range(0.0, None, lo_open=True, unit="N")),
}

_TOP_KEYS = ("schema_version", "description", "metrics", "base", "sampling", "vary", "metric_options")

_SAMPLING_KEYS = ("method", "samples", "seed")

_VARY_KEYS = ("path", "values", "range", "count", "scale")

_SOIL_FIELDS = soil_value_fields()


def _fail(file: str, field: str, message: str) -> SweepError:
    return SweepError(f"{file}: {field}: {message}".replace("\n", " "))


def _check_keys(table: Mapping[str, Any], allowed: Sequence[str], file: str, where: str) -> None:
    for key in table:
        if key not in allowed:
            raise _fail(file, f"{where}{key}", "unknown key" + suggestion(key, allowed))


def check_option(name: str, value: Any) -> Any:
    """Validate a study option's value as ``bunker-exudyn run`` would; ValueError says what is allowed.

    Parameters
    ----------
    name : str
        Option name (a key of :data:`STUDY_OPTIONS`). [-]
    value : Any
        Value. [unit of the option]

    Returns
    -------
    Any
        The value (int for integer options, float for numeric ones). [unit of the option]
    """
    return STUDY_OPTIONS[name].check(value)


def vehicle_parameter_paths(params: VehicleParameters) -> dict[str, bool]:
    """Every numeric parameter path of a parameter set (list components as ``path[i]``).

    Returns
    -------
    dict
        Dotted path -> True for an integer parameter. [-]
    """
    out: dict[str, bool] = {}

    def walk(obj: Any, prefix: str) -> None:
        hints = get_type_hints(type(obj))
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                walk(value, f"{prefix}{f.name}.")
            elif isinstance(value, tuple):
                out.update({f"{prefix}{f.name}[{i}]": False for i in range(len(value))})
            elif is_number(value):
                out[prefix + f.name] = hints[f.name] is int

    walk(params, "")
    return out


#: A parameter set with dotted-path overrides, ``path[i]`` one component of a list parameter
#: (params.parameter_set.vehicle_with_values, shared with ``--set`` and ParameterSet.updated).
apply_vehicle_overrides = vehicle_with_values


#: A terrain with the sweep's ``soil.<field>`` values (params.soils.with_soil_values, shared
#: with ``--set soil.<field>=...``).
apply_soil_overrides = with_soil_values


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification and its points.

    Attributes
    ----------
    file : str
        Specification file. [-]
    text : str
        Its content (copied to the sweep folder). [-]
    base : dict
        Study name (key ``study``) and options, file names resolved. [units of the options]
    variables : tuple of Variable
    method : str
    samples : int or None
    seed : int
    metrics : tuple of Metric
    metric_options : dict
        Metric name -> keyword options. [-]
    points : tuple of dict
        Path -> value of every point. [units of the quantities]
    sha256 : str
        Hash of everything that determines the results (base, points, metrics, input files). [-]
    """

    file: str
    text: str
    base: Mapping[str, Any]
    variables: tuple[Variable, ...]
    method: str
    samples: int | None
    seed: int
    metrics: tuple[Metric, ...]
    metric_options: Mapping[str, Mapping[str, Any]]
    points: tuple[Mapping[str, Any], ...]
    sha256: str


class _Context:
    """What the validation of one specification needs: file name, folder, base study and its data."""

    def __init__(self, file: str, folder: Path) -> None:
        self.file, self.folder = file, folder
        self.params: VehicleParameters | None = None
        self.terrain: Any = None
        self.parameter_paths: dict[str, bool] = {}

    def resolve(self, name: str, value: str) -> str:
        """File-name options relative to the specification folder (bare terrain names kept)."""
        if STUDY_OPTIONS[name].kind == "path" or (STUDY_OPTIONS[name].kind == "terrain" and not is_bare_name(value)):
            return str((self.folder / value).resolve())
        return value

    def check_value(self, var: Variable, value: Any, field: str) -> None:
        """Refuse a value the run would refuse (one line naming the field)."""
        try:
            if var.target == "vehicle":
                apply_vehicle_overrides(self.params, {var.path: value})
            elif var.target == "soil":
                apply_soil_overrides(self.terrain, {var.path[len("soil."):]: value})
            else:
                check_option(var.path, value)
                _load_option_file(var.path, value)
        except (ValueError, ParameterError, SoilError, TerrainError, InputError) as exc:
            raise _fail(self.file, field, f"value {value!r}: {one_line(exc)}") from None


def _load_option_file(name: str, value: Any) -> None:
    """Load the file or terrain a text option names (raises the loader's one-line error)."""
    if name == "terrain":
        load_terrain(value)
    elif name == "params":
        load_vehicle(value)
    elif name == "inputs":
        SprocketSpeedProfile.load(value)


def _parse_base(table: Any, ctx: _Context) -> dict[str, Any]:
    if not isinstance(table, Mapping):
        raise _fail(ctx.file, "base", "must be a table [base] with study = ... and its options")
    _check_keys(table, ("study",) + tuple(STUDY_OPTIONS), ctx.file, "[base] ")
    if table.get("study") not in STUDY_NAMES:
        raise _fail(ctx.file, "[base] study", f"must be one of {', '.join(STUDY_NAMES)} (got {table.get('study')!r})")
    base: dict[str, Any] = {"study": table["study"]}
    for name, value in table.items():
        if name == "study":
            continue
        try:
            base[name] = check_option(name, value)
            if isinstance(value, str):
                base[name] = ctx.resolve(name, value)
                _load_option_file(name, base[name])
        except (ValueError, ParameterError, SoilError, TerrainError, InputError) as exc:
            raise _fail(ctx.file, f"[base] {name}", one_line(exc)) from None
    ctx.params = load_vehicle(base.get("params")).with_profile(base.get("profile", DEFAULT_PROFILE))
    ctx.terrain = load_terrain(base.get("terrain") or DEFAULT_TERRAIN)
    ctx.parameter_paths = vehicle_parameter_paths(ctx.params)
    return base


def _classify(path: Any, ctx: _Context, field: str) -> tuple[str, bool, bool]:
    """(target, integer, numeric) of a vary path, or a SweepError with a suggestion."""
    if not isinstance(path, str) or not path:
        raise _fail(ctx.file, field, f"must be a string: a parameter path, soil.<field> or a study option (got {path!r})")
    if path in STUDY_OPTIONS:
        kind = STUDY_OPTIONS[path].kind
        return "option", kind == "int", kind in ("int", "float")
    if path.startswith("soil.") and path[5:] in _SOIL_FIELDS:
        return "soil", False, True
    if path in ctx.parameter_paths:
        return "vehicle", ctx.parameter_paths[path], True
    if f"{path}[0]" in ctx.parameter_paths:
        raise _fail(ctx.file, field, f"'{path}' is a list; vary one component, e.g. '{path}[0]'")
    allowed = list(STUDY_OPTIONS) + [f"soil.{f}" for f in _SOIL_FIELDS] + list(ctx.parameter_paths)
    close = difflib.get_close_matches(path, allowed, n=1, cutoff=0.6)
    hint = (f"did you mean '{close[0]}'?" if close else
            "allowed: a vehicle parameter path such as 'belt.grouser_height_m', soil.<field> "
            f"({', '.join(_SOIL_FIELDS)}) or a study option ({', '.join(STUDY_OPTIONS)})")
    raise _fail(ctx.file, field, f"unknown path '{path}' ({hint})")


def _parse_values(raw: Any, integer: bool, numeric: bool, field: str, ctx: _Context) -> tuple:
    if not isinstance(raw, list) or not raw:
        raise _fail(ctx.file, field, f"must be a non-empty list (got {raw!r})")
    for value in raw:
        ok = (is_number(value) and (not integer or isinstance(value, int))) if numeric else isinstance(value, str)
        if not ok:
            what = "integers" if integer else "finite numbers" if numeric else "strings"
            raise _fail(ctx.file, field, f"must be a list of {what} (got {value!r})")
    if len(set(raw)) != len(raw):
        raise _fail(ctx.file, field, f"has repeated values {raw!r}")
    return tuple(raw)


def _parse_range(raw: Any, scale: str, integer: bool, field: str, ctx: _Context) -> tuple[float, float]:
    if not (isinstance(raw, list) and len(raw) == 2 and all(is_number(v) for v in raw) and raw[0] < raw[1]):
        raise _fail(ctx.file, field, f"must be [lo, hi] of two finite numbers with lo < hi (got {raw!r})")
    if integer and not all(isinstance(v, int) for v in raw):
        raise _fail(ctx.file, field, f"must be [lo, hi] of integers for an integer quantity (got {raw!r})")
    if scale == "log" and raw[0] <= 0.0:
        raise _fail(ctx.file, field, f"must have lo > 0 with scale = \"log\" (got {raw!r})")
    return raw[0], raw[1]


def _parse_variable(entry: Any, number: int, method: str, ctx: _Context) -> Variable:
    where = f"[[vary]] #{number} "
    if not isinstance(entry, Mapping):
        raise _fail(ctx.file, where.strip(), "must be a table with path = ... and values or range")
    _check_keys(entry, _VARY_KEYS, ctx.file, where)
    target, integer, numeric = _classify(entry.get("path"), ctx, where + "path")
    path = entry["path"]
    scale = entry.get("scale", "linear")
    if scale not in SCALES:
        raise _fail(ctx.file, where + "scale", f"must be one of {', '.join(SCALES)} (got {scale!r})")
    if ("values" in entry) == ("range" in entry):
        raise _fail(ctx.file, where.strip(), "give exactly one of 'values' or 'range'")
    qmc = method in ("latin-hypercube", "sobol")
    if "values" in entry:
        for key in ("count", "scale"):
            if key in entry:
                raise _fail(ctx.file, where + key, "goes with 'range', not with 'values'")
        values = _parse_values(entry["values"], integer, numeric, where + "values", ctx)
        if not numeric:  # file names relative to the specification
            values = tuple(ctx.resolve(path, v) for v in values)
        var = Variable(path, target, values=values, integer=integer)
        candidates = var.values
    else:
        if not numeric:
            raise _fail(ctx.file, where + "range", f"'{path}' is text; give values = [...]")
        bounds = _parse_range(entry["range"], scale, integer, where + "range", ctx)
        count = entry.get("count")
        if qmc and count is not None:
            raise _fail(ctx.file, where + "count", f"not used by method '{method}' (the sampling sets the points)")
        if not qmc and (isinstance(count, bool) or not isinstance(count, int) or not 2 <= count <= MAX_POINTS):
            raise _fail(ctx.file, where + "count", f"must be an integer >= 2 (at most {MAX_POINTS}) with a range in "
                                                   f"a '{method}' sweep (got {count!r})")
        var = Variable(path, target, bounds=bounds, count=count, scale=scale, integer=integer)
        if not qmc and len(set(var.levels())) < count:
            raise _fail(ctx.file, where + "count", f"{count} integer levels do not fit in {list(bounds)}")
        candidates = bounds
    for value in candidates:
        ctx.check_value(var, value, where + ("values" if var.values is not None else "range"))
    return var


def _parse_sampling(table: Any, file: str) -> tuple[str, int | None, int]:
    if table is None:
        table = {}
    if not isinstance(table, Mapping):
        raise _fail(file, "sampling", "must be a table [sampling]")
    _check_keys(table, _SAMPLING_KEYS, file, "[sampling] ")
    method = table.get("method", "grid")
    if method not in METHODS:
        raise _fail(file, "[sampling] method", f"unknown method {method!r}" + suggestion(str(method), METHODS))
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(file, "[sampling] seed", f"must be an integer >= 0 (got {seed!r})")
    samples = table.get("samples")
    if method in ("grid", "zip"):
        if samples is not None:
            raise _fail(file, "[sampling] samples", f"not used by method '{method}' (the values set the points)")
        return method, None, seed
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_POINTS:
        raise _fail(file, "[sampling] samples", f"must be an integer in [1, {MAX_POINTS}] for method '{method}' (got {samples!r})")
    if method == "sobol" and samples & (samples - 1):
        raise _fail(file, "[sampling] samples", f"must be a power of 2 for method 'sobol' (got {samples}; "
                                                f"e.g. {1 << (samples.bit_length() - 1)} or {1 << samples.bit_length()})")
    return method, samples, seed


def _parse_metrics(raw: Any, options: Any, registry: MetricRegistry, file: str
                   ) -> tuple[tuple[Metric, ...], dict[str, dict[str, Any]]]:
    if not isinstance(raw, list) or not raw or not all(isinstance(m, str) for m in raw):
        raise _fail(file, "metrics", f"must be a non-empty list of metric names (allowed: {', '.join(registry.names())})")
    for name in raw:
        if name not in registry:
            raise _fail(file, "metrics", f"unknown metric '{name}'" + suggestion(name, registry.names()))
    if len(set(raw)) != len(raw):
        raise _fail(file, "metrics", f"has repeated names {raw!r}")
    metrics = tuple(registry[name] for name in raw)
    options = {} if options is None else options
    if not isinstance(options, Mapping):
        raise _fail(file, "metric_options", "must be a table of tables [metric_options.NAME]")
    checked: dict[str, dict[str, Any]] = {}
    for name, table in options.items():
        if name not in raw:
            raise _fail(file, f"metric_options.{name}", "names no metric of 'metrics'" + suggestion(name, raw))
        allowed = registry[name].options
        if not isinstance(table, Mapping):
            raise _fail(file, f"metric_options.{name}", "must be a table of keyword = value")
        if allowed is not None:
            _check_keys(table, allowed or ("(none)",), file, f"metric_options.{name}.")
        checked[name] = dict(table)
    return metrics, checked


def _file_hashes(base: Mapping[str, Any], variables: Sequence[Variable]) -> dict[str, str]:
    """sha256 of every existing file a base option or varied value names. [-]"""
    names = [v for k, v in base.items() if k in STUDY_OPTIONS and isinstance(v, str)]
    names += [v for var in variables if var.values for v in var.values if isinstance(v, str)]
    return {n: hashlib.sha256(Path(n).read_bytes()).hexdigest() for n in sorted(set(names)) if Path(n).is_file()}


def builtin_sweeps() -> dict[str, Path]:
    """The sweep specifications shipped in ``bunker_exudyn/data/sweeps``, by name (file stem)."""
    folder = Path(str(importlib.resources.files("bunker_exudyn.data") / "sweeps"))
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def resolve_spec(path: str | os.PathLike[str]) -> Path:
    """``path`` if it names an existing file, else the built-in specification of that name (with or
    without ``.toml``, with or without the ``data/sweeps/`` the docs print), else ``path``."""
    p = Path(path)
    if p.exists():
        return p
    builtin = builtin_sweeps().get(p.stem if p.suffix == ".toml" else p.name)
    return builtin if builtin is not None else p


def load_spec(path: str | os.PathLike[str], metrics: MetricRegistry | None = None) -> SweepSpec:
    """Read and fully validate a sweep specification (module docstring); generate its points.

    Parameters
    ----------
    path : str or PathLike
        TOML file, or the name of a built-in one (:func:`builtin_sweeps`, :func:`resolve_spec`). [-]
    metrics : MetricRegistry or None
        Registry the ``metrics`` names refer to (default :func:`default_metrics`). [-]

    Raises
    ------
    SweepError
        One line naming the file, the field and what is allowed.
    """
    p = resolve_spec(path)
    file = str(path)
    try:
        text = read_input(p)
        data = tomllib.loads(text)
    except OSError as exc:
        names = ", ".join(builtin_sweeps())
        raise _fail(file, "file", f"cannot read the sweep specification ({exc.strerror}); built-in: {names}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise _fail(file, "file", f"not valid TOML ({exc})") from None
    except RecursionError:
        raise _fail(file, "file", "not valid TOML (nested too deeply)") from None
    _check_keys(data, _TOP_KEYS, file, "")
    if data.get("schema_version") != SCHEMA_VERSION or isinstance(data.get("schema_version"), bool):
        raise _fail(file, "schema_version", f"must be {SCHEMA_VERSION} (got {data.get('schema_version')!r})")
    if not isinstance(data.get("description", ""), str):
        raise _fail(file, "description", "must be a string")
    ctx = _Context(file, p.resolve().parent)
    try:
        base = _parse_base(data.get("base"), ctx)
    except (ParameterError, TerrainError) as exc:
        raise _fail(file, "[base]", one_line(exc)) from None
    method, samples, seed = _parse_sampling(data.get("sampling"), file)
    entries = data.get("vary")
    if not isinstance(entries, list) or not entries:
        raise _fail(file, "vary", "needs at least one [[vary]] table with path = ... and values or range")
    variables = tuple(_parse_variable(e, k, method, ctx) for k, e in enumerate(entries, start=1))
    seen: set[str] = set()
    for k, var in enumerate(variables, start=1):
        if var.path in seen or (var.path in STUDY_OPTIONS and var.path in base):
            raise _fail(file, f"[[vary]] #{k} path", f"'{var.path}' is already set (in [base] or an earlier [[vary]])")
        seen.add(var.path)
    if method == "zip" and len({len(v.levels()) for v in variables}) > 1:
        raise _fail(file, "vary", f"method 'zip' needs the same number of levels in every [[vary]] "
                                  f"(got {[len(v.levels()) for v in variables]})")
    if samples is not None:
        n_points = samples
    elif method == "grid":
        n_points = math.prod(len(v.levels()) for v in variables)
    else:
        n_points = len(variables[0].levels())
    if n_points > MAX_POINTS:
        raise _fail(file, "vary", f"{n_points} points; at most {MAX_POINTS}")
    metric_list, metric_options = _parse_metrics(data.get("metrics"), data.get("metric_options"),
                                                 metrics or default_metrics(), file)
    points = tuple(sample_points(variables, method, samples, seed))
    identity = {"schema_version": SCHEMA_VERSION, "base": base, "points": points, "method": method,
                "metrics": [m.name for m in metric_list], "metric_options": metric_options,
                "files": _file_hashes(base, variables)}
    sha = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()
    return SweepSpec(file, text, base, variables, method, samples, seed, metric_list, metric_options, points, sha)
