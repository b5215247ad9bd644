"""Seeded fuzz test of every file loader.

Valid parameter, soil and terrain TOMLs, grid files, recorded input CSV/MAT files and reference
CSVs are mutated (keys deleted, renamed or added, types changed, NaN/inf/huge/negative numbers,
unit swaps, truncation, random bytes, ...). Every case must either load or raise the loader's
documented error class with a one-line message naming the file; any other exception is a crash.
A loaded object must also be usable (finite values). The seed is fixed, so CI sees the same
cases every run; ``BUNKER_FUZZ_SEED`` / ``BUNKER_FUZZ_SCALE`` explore more cases locally.
"""
from __future__ import annotations

import copy
import dataclasses
import datetime
import json
import math
import os
import random
import re
import shutil
import tomllib
import traceback
from collections import Counter
from pathlib import Path
from typing import Any, Callable

import h5py
import numpy as np
import scipy.io
import scipy.sparse

from bunker_exudyn.physics import laws
from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.params.vehicle import ParameterError, default_vehicle_path, load_vehicle, parse_overrides
from bunker_exudyn.studies.analysis.agreement import ReferenceFileError, load_reference_csv
from bunker_exudyn.studies.runs.validation import load_reference
from bunker_exudyn.params.soils import Soil, SoilError, load_soil
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain

SEED = int(os.environ.get("BUNKER_FUZZ_SEED", "20250607"))
SCALE = float(os.environ.get("BUNKER_FUZZ_SCALE", "1"))
#: mutated files per input kind in CI; soil files are also loaded as terrains and reference files
#: by both loaders, so the cases are 400 + 200 + 2 x 300 + 400 + 300 + 200 + 2 x 200 + 200 + 200 = 2900
CASES = {"vehicle": 400, "overrides": 200, "soil": 300, "terrain": 400, "inputs_csv": 300, "inputs_mat": 200,
         "reference_csv": 200, "reduced": 200, "sweep": 200}

DATA = default_vehicle_path().parents[1]  # bunker_exudyn/data
TERRAINS = ("flat_linoleum", "step_0153_concrete", "slope_10deg_sandy_loam", "example_grid")
SOILS = ("sandy_loam_paper", "linoleum", "dry_sand_lll", "snow_us")

#: replacement values of the structural mutations
BAD_VALUES: list[Any] = [math.nan, math.inf, -math.inf, 1e308, -1e308, 10 ** 400, -(10 ** 400), 2 ** 63, -1, 0, 0.0,
                         -0.0, 1e-320, -1e-9, "abc", "", " ", "nan", True, False, [], [1.0], [1, 2, 3, 4],
                         [math.nan, 1.0, 2.0], ["a", "b"], {}, {"value": 1}, {"value": 1, "source": "x"},
                         datetime.date(2020, 1, 1), datetime.time(12, 0), "../../etc/passwd", "x" * 300]
NUMBER_TOKENS = ["nan", "inf", "-inf", "1e999", "-1e999", "-1", "0", "0.0", "-0.0", "1e308", "0x1F", "1_000",
                 "9" * 40, "true", '"x"', "[]", "{}", "1e-400", "+nan", "-", "1..2", "1979-05-27"]


# --------------------------------------------------------------------------------------------
# a small TOML writer (documents of inline tables: same data as the original layout)
# --------------------------------------------------------------------------------------------
def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k, ensure_ascii=False)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (datetime.date, datetime.time, datetime.datetime)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def dump_toml(doc: dict) -> str:
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in doc.items())


# --------------------------------------------------------------------------------------------
# mutations
# --------------------------------------------------------------------------------------------
def _nodes(obj: Any, path: tuple = ()) -> list[tuple]:
    out = [path] if path else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _nodes(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _nodes(v, path + (i,))
    return out


def _get(obj: Any, path: tuple) -> Any:
    for p in path:
        obj = obj[p]
    return obj


def _unit_swap(key: str, rng: random.Random) -> str:
    swaps = [("_m", "_mm"), ("_kg", "_g"), ("_N_", "_kN_"), ("_Pa", "_kPa"), ("_deg", "_rad"), ("_s", "_ms"),
             ("_N_per_m_n1", "_kN_per_m_n1"), ("_N_per_m_n2", "_kN_per_m_n2"), ("_Pa_s_per_m", "_kN_s_per_m3"),
             ("_N_per_m3", "_kN_per_m3")]
    rng.shuffle(swaps)
    for a, b in swaps:
        if a in key:
            return key.replace(a, b, 1)
    return key + "_x"


def mutate_structure(doc: dict, rng: random.Random) -> tuple[dict, list[str]]:
    """1-3 random structural mutations of a parsed TOML document (a deep copy)."""
    doc = json.loads(json.dumps(doc, default=str))  # deep copy (the inputs hold no dates)
    notes = []
    for _ in range(rng.randint(1, 3)):
        nodes = _nodes(doc)
        if not nodes:
            break
        path = rng.choice(nodes)
        parent, last = _get(doc, path[:-1]), path[-1]
        current = parent[last]
        op = rng.choice(["delete", "replace", "replace", "replace", "scale", "rename", "add", "wrap", "type"])
        if op == "delete":
            del parent[last]
        elif op == "replace":
            parent[last] = copy.deepcopy(rng.choice(BAD_VALUES))  # a copy: BAD_VALUES holds lists and tables
        elif op == "scale" and isinstance(current, (int, float)) and not isinstance(current, bool):
            try:
                parent[last] = current * rng.choice([-1, 1000, 1e-3, 1e6, 60 / (2 * math.pi), 180 / math.pi, 1e300])
            except OverflowError:  # an earlier mutation made it a 400-digit integer
                parent[last] = math.inf
        elif op == "rename" and isinstance(parent, dict):
            new = rng.choice([_unit_swap(str(last), rng), str(last)[:-1], str(last).upper(), str(last) + " ", ""])
            parent[new] = parent.pop(last)
        elif op == "add" and isinstance(current, dict):
            current[rng.choice(["extra", "value", "source", "schema_version", "type", "k_c_kN_per_m_n1", "heights",
                                "cohesion_kPa", "soil_index"])] = copy.deepcopy(rng.choice(BAD_VALUES))
        elif op == "wrap":
            parent[last] = rng.choice([[current], {"value": current}, {"value": current, "source": ""}])
        else:  # type
            if isinstance(current, bool):
                parent[last] = int(current)
            elif isinstance(current, int):
                parent[last] = float(current) + rng.choice([0.0, 0.5]) if abs(current) < 2 ** 60 else str(current)
            elif isinstance(current, float):
                parent[last] = str(current) if rng.random() < 0.5 or not math.isfinite(current) else int(current)
            elif isinstance(current, str):
                parent[last] = rng.choice([0, [current], current * 3, current[: len(current) // 2]])
            else:
                parent[last] = copy.deepcopy(rng.choice(BAD_VALUES))
        notes.append(f"{op} {'.'.join(map(str, path))}")
    return doc, notes


def mutate_text(data: bytes, rng: random.Random) -> tuple[bytes, str]:
    """One random byte- or line-level mutation of a text file."""
    lines = data.split(b"\n")
    op = rng.choice(["truncate", "delete_line", "dup_line", "insert_bytes", "flip_bytes", "number", "number",
                     "empty", "random_file", "bom", "latin1", "swap_lines", "crlf", "nul"])
    if op == "truncate":
        return data[: rng.randrange(len(data) + 1)], op
    if op == "delete_line" and len(lines) > 1:
        del lines[rng.randrange(len(lines))]
    elif op == "dup_line":
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
    elif op == "insert_bytes":
        i = rng.randrange(len(data) + 1)
        return data[:i] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 20))) + data[i:], op
    elif op == "flip_bytes":
        b = bytearray(data)
        for _ in range(rng.randint(1, 5)):
            if b:
                b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b), op
    elif op == "number":
        tokens = list(re.finditer(rb"(?<![A-Za-z_])-?\d+(\.\d+)?(e-?\d+)?", data))
        if tokens:
            m = rng.choice(tokens)
            return data[: m.start()] + rng.choice(NUMBER_TOKENS).encode() + data[m.end():], f"number {m.group().decode()}"
    elif op == "empty":
        return b"", op
    elif op == "random_file":
        return bytes(rng.randrange(256) for _ in range(rng.randint(1, 400))), op
    elif op == "bom":
        return b"\xef\xbb\xbf" + data, op
    elif op == "latin1":
        return data.replace(b"e", b"\xe9", 1), op
    elif op == "swap_lines" and len(lines) > 2:
        i, j = rng.sample(range(len(lines)), 2)
        lines[i], lines[j] = lines[j], lines[i]
    elif op == "crlf":
        return data.replace(b"\n", b"\r\n"), op
    elif op == "nul":
        i = rng.randrange(len(data) + 1)
        return data[:i] + b"\x00" + data[i:], op
    return b"\n".join(lines), op


# --------------------------------------------------------------------------------------------
# the harness
# --------------------------------------------------------------------------------------------
class Harness:
    """Runs cases, counts outcomes and collects crashes (anything but load or documented error)."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.outcomes: Counter = Counter()
        self.crashes: list[str] = []

    def case(self, note: str, call: Callable[[], Any], error: type[Exception], names: str,
             check: Callable[[Any], None] | None = None) -> None:
        try:
            obj = call()
        except error as exc:
            message = str(exc)
            if not message or len(message.splitlines()) != 1:
                self.crashes.append(f"{note}: {type(exc).__name__} message is not one line: {message!r}")
            elif names not in message:
                self.crashes.append(f"{note}: message does not name {names!r}: {message!r}")
            else:
                self.outcomes["error"] += 1
            return
        except Exception as exc:  # noqa: BLE001 - a crash is what the fuzz looks for
            tb = traceback.extract_tb(exc.__traceback__)[-1]
            self.crashes.append(f"{note}: {type(exc).__name__}: {str(exc)[:200]} "
                                f"({Path(tb.filename).name}:{tb.lineno})")
            return
        try:
            if check is not None:
                check(obj)
        except Exception as exc:  # noqa: BLE001
            self.crashes.append(f"{note}: loaded but unusable: {type(exc).__name__}: {str(exc)[:200]}")
            return
        self.outcomes["loaded"] += 1

    def finish(self) -> None:
        total = sum(self.outcomes.values()) + len(self.crashes)
        print(f"fuzz {self.kind}: {total} cases, {self.outcomes['loaded']} loaded, "
              f"{self.outcomes['error']} documented errors, {len(self.crashes)} crashes")
        assert not self.crashes, f"{len(self.crashes)} crashes:\n" + "\n".join(self.crashes[:30])
        assert total >= 1


def _n(kind: str) -> int:
    return max(1, int(CASES[kind] * SCALE))


def _rng(kind: str) -> random.Random:
    return random.Random(f"{SEED}-{kind}")


def _finite_leaves(obj: Any) -> None:
    """Every float of a (nested) dataclass is finite."""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            _finite_leaves(v)
        for x in (v if isinstance(v, tuple) else (v,)):
            if isinstance(x, float):
                assert math.isfinite(x), f"{f.name} = {x}"


def _check_vehicle(p: Any) -> None:
    _finite_leaves(p)
    for name in ("sprocket", "idler_1", "idler_2", "support_roller", "road_wheel"):
        w = getattr(p.wheels, name)
        assert math.isfinite(w.mass_kg) and w.mass_kg > 0 and math.isfinite(w.inertia_transverse_kg_m2)
    assert math.isfinite(p.belt.length_m) and math.isfinite(p.belt.shear_modulus_Pa)


def _check_soil(s: Soil) -> None:
    _finite_leaves(s)
    assert math.isfinite(laws.bekker_modulus(0.15, s.k_c_N_per_m_n1, s.k_phi_N_per_m_n2)) and laws.bekker_modulus(0.15, s.k_c_N_per_m_n1, s.k_phi_N_per_m_n2) > 0


def _check_terrain(t: Any) -> None:
    for x, y in ((0.0, 0.0), (0.37, -0.21), (1.0, 0.5), (-50.0, 80.0)):
        z = t.height(x, y)
        g = t.gradient(x, y)
        assert isinstance(z, float) and math.isfinite(z)
        assert all(isinstance(v, float) and math.isfinite(v) for v in g)
        assert isinstance(t.soil_at(x, y), Soil)


def _check_profile(p: SprocketSpeedProfile) -> None:
    for a in (p.time_s, p.right_rad_per_s, p.left_rad_per_s):
        assert np.all(np.isfinite(a))
    p.filtered().speed(p.end_s)


def _fuzz_toml_file(kind: str, label: str, originals: list[Path], tmp_path: Path, load: Callable[[Path], Any],
                    error: type[Exception], check: Callable[[Any], None] | None = None) -> None:
    """Structural (60 %) or text mutations of the given valid TOML files, loaded by ``load``."""
    rng, h = _rng(kind), Harness(label)
    texts = {source: source.read_bytes() for source in originals}
    parsed = {source: tomllib.loads(text.decode()) for source, text in texts.items()}  # parsed once, copied per case
    for k in range(_n(kind)):
        source = rng.choice(originals)
        original = texts[source]
        path = tmp_path / source.name
        if rng.random() < 0.6:
            mutated, notes = mutate_structure(copy.deepcopy(parsed[source]), rng)
            path.write_text(dump_toml(mutated), encoding="utf-8")
            note = f"{kind} #{k} {source.name} " + "; ".join(notes)
        else:
            data, op = mutate_text(original, rng)
            path.write_bytes(data)
            note = f"{kind} #{k} {source.name} text {op}"
        h.case(note, lambda: load(path), error, path.name, check)
    h.finish()


# --------------------------------------------------------------------------------------------
# vehicle parameter files and --set overrides
# --------------------------------------------------------------------------------------------
def test_fuzz_vehicle_parameter_files(tmp_path: Path) -> None:
    _fuzz_toml_file("vehicle", "vehicle parameter TOML", [default_vehicle_path()], tmp_path, load_vehicle,
                    ParameterError, _check_vehicle)


def test_fuzz_parameter_overrides(params) -> None:
    rng, h = _rng("overrides"), Harness("--set overrides")
    from bunker_exudyn.studies.runs.sweep import vehicle_parameter_paths
    paths = sorted(p.split("[")[0] for p in vehicle_parameter_paths(params))
    extra = ["name", "sha256", "source_file", "belt", "", ".", "belt.", "belt..thickness_m", "belt.thickness_m.value",
             "wheels.sprocket.mass_kg", "chassis.centre_of_mass_m.x", "nosuch.key", "belt.thickness_m[0]"]
    values = ["1", "-1", "0", "nan", "inf", "-inf", "1e999", "1e308", "[1, 2]", "[1, 2, 3]", "[nan, 1, 2]", '"s"',
              "true", "{ a = 1 }", "abc", "", "=", "10**3", "0x10", "1_000", "2020-01-01", "[[1]]", "'x'", "9" * 400]
    for k in range(_n("overrides")):
        items = []
        for _ in range(rng.randint(1, 3)):
            key = rng.choice(paths) if rng.random() < 0.7 else rng.choice(extra)
            value = rng.choice(values) if rng.random() < 0.8 else str(rng.uniform(-1e3, 1e3))
            items.append(rng.choice([f"{key}={value}", f"{key} = {value}", key, f"={value}", f"{key}=={value}"]))
        h.case(f"overrides #{k} {items}", lambda: params.replace_values(parse_overrides(items)), ParameterError,
               "", _check_vehicle)
    h.finish()


def test_fuzz_reduced_model_parameter_files(tmp_path: Path) -> None:
    from bunker_exudyn.model.reduced import ReducedParameters, ReducedParametersError, builtin_reduced_dir
    _fuzz_toml_file("reduced", "reduced-model parameter TOML", sorted(builtin_reduced_dir().glob("*.toml")), tmp_path,
                    ReducedParameters.from_toml, ReducedParametersError, _finite_leaves)


def test_fuzz_sweep_specs(tmp_path: Path) -> None:
    from bunker_exudyn.studies.runs.sweep import SweepError, load_spec

    def check(spec: Any) -> None:
        assert spec.points and all(isinstance(point, dict) for point in spec.points)
    _fuzz_toml_file("sweep", "sweep spec TOML", sorted((DATA / "sweeps").glob("*.toml")), tmp_path, load_spec,
                    SweepError, check)


# --------------------------------------------------------------------------------------------
# soils (as soils and as flat terrains)
# --------------------------------------------------------------------------------------------
def test_fuzz_soil_files(tmp_path: Path) -> None:
    rng, h = _rng("soil"), Harness("soil TOML")
    for k in range(_n("soil")):
        name = rng.choice(SOILS)
        original = (DATA / "soils" / f"{name}.toml").read_bytes()
        path = tmp_path / f"{name}.toml"
        if rng.random() < 0.6:
            doc = tomllib.loads(original.decode())
            if rng.random() < 0.3:  # unit swap: an SI key renamed to its kN form, value kept (or both given)
                key = rng.choice([k_ for k_ in doc if k_.startswith(("k_c", "k_phi", "cohesion", "specific", "damping"))])
                new = _unit_swap(key, rng)
                doc[new] = doc[key] if rng.random() < 0.5 else doc.pop(key)
                notes = [f"unit swap {key} -> {new}"]
                if rng.random() < 0.5:
                    doc, more = mutate_structure(doc, rng)
                    notes += more
            else:
                doc, notes = mutate_structure(doc, rng)
            path.write_text(dump_toml(doc), encoding="utf-8")
            note = f"soil #{k} {name} " + "; ".join(notes)
        else:
            data, op = mutate_text(original, rng)
            path.write_bytes(data)
            note = f"soil #{k} {name} text {op}"
        h.case(note, lambda: load_soil(path), SoilError, path.name, _check_soil)
        h.case(note + " (as terrain)", lambda: load_terrain(path), TerrainError, path.name, _check_terrain)
    h.finish()


# --------------------------------------------------------------------------------------------
# terrains and their grid files
# --------------------------------------------------------------------------------------------
def _grid_bytes_mutation(folder: Path, rng: random.Random) -> str:
    """Mutate the heights or soil-index file of a grid terrain copied to ``folder``."""
    target = folder / rng.choice(["example_grid_heights.csv", "example_grid_soil_index.csv"])
    if rng.random() < 0.5:
        data, op = mutate_text(target.read_bytes(), rng)
        target.write_bytes(data)
        return f"{target.name} text {op}"
    table = np.loadtxt(target, delimiter=",", comments="#", ndmin=2)
    op = rng.choice(["nan", "inf", "huge", "negative", "drop_row", "drop_col", "transpose", "float_index",
                     "one_row", "ragged", "3d_npy", "object_npy", "complex_npy", "string_npy", "npy_flip",
                     "structured_npy", "empty"])
    i, j = rng.randrange(table.shape[0]), rng.randrange(table.shape[1])
    if op in ("nan", "inf", "huge", "negative", "float_index"):
        table[i, j] = {"nan": np.nan, "inf": np.inf, "huge": 1e300, "negative": -1.0, "float_index": 0.5}[op]
    elif op == "drop_row":
        table = np.delete(table, i, axis=0)
    elif op == "drop_col":
        table = np.delete(table, j, axis=1)
    elif op == "transpose":
        table = table.T
    elif op == "one_row":
        table = table[:1]
    elif op == "empty":
        target.write_text("# nothing\n")
        return f"{target.name} {op}"
    elif op == "ragged":
        lines = target.read_text().splitlines()
        data_lines = [n for n, line in enumerate(lines) if line and not line.startswith("#")]
        n = rng.choice(data_lines)
        lines[n] = lines[n].rsplit(",", 1)[0]
        target.write_text("\n".join(lines) + "\n")
        return f"{target.name} {op}"
    if op.endswith("npy") or op == "npy_flip":
        npy = target.with_suffix(".npy")
        array: Any = table
        if op == "3d_npy":
            array = table[None]
        elif op == "object_npy":
            array = table.astype(object)
        elif op == "complex_npy":
            array = table + 1j
        elif op == "string_npy":
            array = table.astype(str)
        elif op == "structured_npy":
            array = np.zeros(table.shape, dtype=[("a", float), ("b", int)])
        np.save(npy, array, allow_pickle=True)
        if op == "npy_flip":
            b = bytearray(npy.read_bytes())
            for _ in range(rng.randint(1, 4)):
                b[rng.randrange(len(b))] = rng.randrange(256)
            npy.write_bytes(bytes(b[: rng.randrange(len(b) + 1)]) if rng.random() < 0.3 else bytes(b))
        toml = folder / "terrain.toml"
        key = "heights" if "heights" in target.name else "soil_index"
        toml.write_text(re.sub(rf'^{key} = ".*"$', f'{key} = "{npy.name}"', toml.read_text(), flags=re.M))
        return f"{target.name} {op}"
    np.savetxt(target, table, delimiter=",", fmt="%.17g")
    return f"{target.name} {op}"


def test_fuzz_terrain_files(tmp_path: Path) -> None:
    rng, h = _rng("terrain"), Harness("terrain TOML and grids")
    originals = {name: (DATA / "terrains" / f"{name}.toml").read_bytes() for name in TERRAINS}
    for k in range(_n("terrain")):
        folder = tmp_path / f"case{k}"
        folder.mkdir()
        name = rng.choice(TERRAINS)
        for extra in ("example_grid_heights.csv", "example_grid_soil_index.csv"):
            shutil.copy(DATA / "terrains" / extra, folder / extra)
        shutil.copy(DATA / "soils" / "dry_sand_lll.toml", folder / "my_soil.toml")
        path = folder / "terrain.toml"
        original = originals[name]
        r = rng.random()
        if name == "example_grid" and r < 0.35:
            path.write_bytes(original)
            note = f"terrain #{k} {name} grid file {_grid_bytes_mutation(folder, rng)}"
        elif r < 0.75:
            doc = tomllib.loads(original.decode())
            if rng.random() < 0.2:
                doc["soil" if "soil" in doc or name != "example_grid" else "outside_soil"] = rng.choice(
                    ["my_soil.toml", "nosuch", "../my_soil.toml", "my_soil", "/", "terrain.toml", "example_grid"])
            doc, notes = mutate_structure(doc, rng)
            path.write_text(dump_toml(doc), encoding="utf-8")
            note = f"terrain #{k} {name} " + "; ".join(notes)
        else:
            data, op = mutate_text(original, rng)
            path.write_bytes(data)
            note = f"terrain #{k} {name} text {op}"
        h.case(note, lambda: load_terrain(path), TerrainError, path.name, _check_terrain)
    h.finish()


# --------------------------------------------------------------------------------------------
# recorded inputs (.csv and .mat)
# --------------------------------------------------------------------------------------------
def _valid_rows(rng: random.Random) -> np.ndarray:
    n = rng.randint(2, 60)
    t = np.cumsum(np.r_[rng.uniform(0, 1), [rng.uniform(1e-3, 0.1) for _ in range(n - 1)]])
    return np.column_stack([t, [rng.uniform(-12, 12) for _ in range(n)], [rng.uniform(-12, 12) for _ in range(n)]])


def _csv_text(header: list[str], rows: np.ndarray) -> bytes:
    return (",".join(header) + "\n" + "".join(",".join(f"{v!r}" for v in row) + "\n" for row in rows.tolist())).encode()


def test_fuzz_recorded_input_csv(tmp_path: Path) -> None:
    rng, h = _rng("inputs_csv"), Harness("recorded input CSV")
    path = tmp_path / "speeds.csv"
    for k in range(_n("inputs_csv")):
        rows = _valid_rows(rng)
        header = [rng.choice(["time_s", "t_s"]), "right_rad_per_s", "left_rad_per_s"]
        op = rng.choice(["text", "text", "nan", "inf", "huge", "negative_time", "non_increasing", "rpm", "deg_per_s",
                         "ms", "drop_column", "extra_column", "header_typo", "header_swap", "short_row", "one_row",
                         "header_only", "semicolon", "quoted", "blank_lines", "word", "none"])
        i, j = rng.randrange(len(rows)), rng.randrange(3)
        if op in ("nan", "inf", "huge"):
            rows[i, j] = {"nan": np.nan, "inf": -np.inf, "huge": 1e300}[op]
        elif op == "negative_time":
            rows[0, 0] = -rng.uniform(1e-6, 10)
        elif op == "non_increasing" and len(rows) > 1:
            rows[i, 0] = rows[i - 1, 0]
        elif op == "rpm":
            rows[:, 1:] *= 60 / (2 * math.pi)
        elif op == "deg_per_s":
            rows[:, 1:] *= 180 / math.pi
        elif op == "ms":
            rows[:, 0] *= 1000
        elif op == "drop_column":
            del header[j]
            rows = np.delete(rows, j, axis=1)
        elif op == "extra_column":
            header.append("extra_rad_per_s")
            rows = np.column_stack([rows, rows[:, 1]])
        elif op == "header_typo":
            header[j] = header[j].replace("_s", "_ms")
        elif op == "header_swap":
            header[1], header[2] = header[2], header[1]
        elif op == "one_row":
            rows = rows[:1]
        elif op == "header_only":
            rows = rows[:0]
        data = _csv_text(header, rows)
        if op == "text":
            data, sub = mutate_text(data, rng)
            op = f"text {sub}"
        elif op == "short_row":
            lines = data.split(b"\n")
            n = rng.randrange(1, len(lines) - 1) if len(lines) > 2 else 0
            lines[n] = lines[n].rsplit(b",", 1)[0]
            data = b"\n".join(lines)
        elif op == "semicolon":
            data = data.replace(b",", b";")
        elif op == "quoted":
            data = data.replace(b",", b'","')
        elif op == "blank_lines":
            data = data.replace(b"\n", b"\n\n ,, \n")
        elif op == "word":
            data = data.replace(b"0", b"zero", 1)
        path.write_bytes(data)
        h.case(f"csv #{k} {op}", lambda: SprocketSpeedProfile.load(path), InputError, path.name, _check_profile)
    h.finish()


def test_fuzz_recorded_input_mat(tmp_path: Path) -> None:
    rng, h = _rng("inputs_mat"), Harness("recorded input MAT")
    path = tmp_path / "Fig_99_speeds.mat"
    for k in range(_n("inputs_mat")):
        rows = _valid_rows(rng)
        fields: dict[str, Any] = {"t": rows[:, 0][None, :], "speed0": rows[:, 1][None, :], "speed1": rows[:, 2][None, :]}
        name = rng.choice(list(fields))
        op = rng.choice(["bytes", "bytes", "bytes", "tag_bytes", "tag_bytes", "delete", "nan", "inf", "huge", "column",
                         "matrix", "string",
                         "complex", "cell", "struct", "empty", "scalar", "shorter", "int", "bool", "non_increasing",
                         "rename", "v73", "sparse", "none"])
        if op == "delete":
            del fields[name]
        elif op in ("nan", "inf", "huge"):
            fields[name] = fields[name].copy()
            fields[name][0, rng.randrange(fields[name].shape[1])] = {"nan": np.nan, "inf": np.inf, "huge": 1e300}[op]
        elif op == "column":
            fields[name] = fields[name].T
        elif op == "matrix":
            fields[name] = np.tile(fields[name], (3, 1))
        elif op == "string":
            fields[name] = "speeds"
        elif op == "complex":
            fields[name] = fields[name] + 1j
        elif op == "cell":
            fields[name] = np.array([fields[name], "x"], dtype=object)
        elif op == "struct":
            fields[name] = {"value": fields[name]}
        elif op == "empty":
            fields[name] = np.zeros((0, 0))
        elif op == "scalar":
            fields[name] = 1.0
        elif op == "shorter":
            fields[name] = fields[name][:, :-1]
        elif op == "int":
            fields[name] = np.round(fields[name]).astype(np.int32)
        elif op == "bool":
            fields[name] = fields[name] > 0
        elif op == "non_increasing":
            fields["t"] = fields["t"][:, ::-1].copy()
        elif op == "rename":
            fields[name + "x"] = fields.pop(name)
        elif op == "sparse":
            fields[name] = scipy.sparse.csr_matrix(fields[name])
        if op == "v73":
            with h5py.File(path, "w") as f:
                for key, value in fields.items():
                    f[key] = value
        else:
            scipy.io.savemat(path, fields, do_compression=rng.random() < 0.5)
        if op == "bytes":
            data, sub = mutate_text(path.read_bytes(), rng)
            path.write_bytes(data)
            op = f"bytes {sub}"
        elif op == "tag_bytes":  # the header and the first tags: types, sizes, flags, dimensions
            b = bytearray(path.read_bytes())
            for _ in range(rng.randint(1, 3)):
                b[rng.randrange(120, min(len(b), 260))] = rng.randrange(256)
            path.write_bytes(bytes(b))
        h.case(f"mat #{k} {op} {name}", lambda: SprocketSpeedProfile.load(path), InputError, path.name, _check_profile)
    h.finish()


# --------------------------------------------------------------------------------------------
# reference CSVs
# --------------------------------------------------------------------------------------------
def test_fuzz_reference_csv(tmp_path: Path) -> None:
    rng, h = _rng("reference_csv"), Harness("reference CSV")
    path = tmp_path / "fig15.csv"
    columns = ["time_s", "yaw_deg", "angular_velocity_deg_per_s", "forward_speed_m_per_s", "pitch_rad"]
    for k in range(_n("reference_csv")):
        rows = _valid_rows(rng)
        header = [columns[0]] + rng.sample(columns[1:], 2)
        op = rng.choice(["text", "text", "nan", "non_increasing", "unit", "duplicate", "no_time", "one_row",
                         "unknown_signal", "none"])
        if op == "nan":
            rows[rng.randrange(len(rows)), rng.randrange(3)] = np.nan
        elif op == "non_increasing" and len(rows) > 1:
            rows[-1, 0] = rows[0, 0]
        elif op == "unit":
            header[1] = header[1].rsplit("_", 1)[0] + "_furlong"
        elif op == "duplicate":
            header[2] = header[1]
        elif op == "no_time":
            header[0] = "t"
        elif op == "one_row":
            rows = rows[:1]
        elif op == "unknown_signal":
            header[1] = "nosuch_m"
        data = _csv_text(header, rows)
        if op == "text":
            data, sub = mutate_text(data, rng)
            op = f"text {sub}"
        path.write_bytes(data)
        h.case(f"reference #{k} {op}", lambda: load_reference_csv(path), ReferenceFileError, path.name)
        h.case(f"reference #{k} {op} (signals)", lambda: load_reference(path), ReferenceFileError, path.name)
    h.finish()
