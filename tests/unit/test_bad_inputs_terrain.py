"""Bad terrain files, grids and terrain names: table-driven.

Every case must raise :class:`TerrainError` with a one-line message that starts with the terrain
file (or the name given), names the key and says what is allowed.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import GridTerrain, StepTerrain, TerrainError
from bunker_exudyn.params.terrain_files import load_terrain

GRID = ('schema_version = 1\ntype = "grid"\nheights = "h.csv"\nx_m = [0.0, 1.0, 2.0]\ny_m = [0.0, 1.0]\n'
        'soils = ["linoleum", "dry_sand_lll"]\n')
HEIGHTS = "0,0,0\n0,1,0\n"
HEIGHTS_ARRAY = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
FLAT = 'schema_version = 1\ntype = "flat"\nsoil = "linoleum"\n'
STEP = 'schema_version = 1\ntype = "step"\nsoil = "concrete"\n'


def grid(**replace: str) -> str:
    """GRID with ``key = value`` lines replaced (value None: line removed)."""
    lines = []
    for line in GRID.splitlines():
        key = line.split(" = ")[0]
        if key in replace:
            if replace[key] is not None:
                lines.append(f"{key} = {replace[key]}")
        else:
            lines.append(line)
    return "\n".join(lines) + "\n"


def npy_grid(array: Any) -> tuple[str, dict]:
    """A grid whose heights come from ``h.npy`` holding ``array``."""
    return grid(heights='"h.npy"'), {"h.npy": array}


# (id, terrain TOML, extra files {name: text | bytes | ndarray}, key named, what is allowed / wrong)
CASES = [
    # header and common keys
    ("schema version 2", FLAT.replace("= 1", "= 2", 1), {}, "schema_version", "must be 1"),
    ("schema version boolean", FLAT.replace("= 1", "= true", 1), {}, "schema_version", "must be 1"),
    ("schema version missing", FLAT.replace("schema_version = 1\n", ""), {}, "schema_version", "missing"),
    ("type missing", FLAT.replace('type = "flat"\n', ""), {}, "type", "missing"),
    ("type unknown", FLAT.replace('"flat"', '"hill"'), {}, "type", "allowed: 'flat', 'inclined', 'step', 'grid'"),
    ("type a list", FLAT.replace('"flat"', '["flat"]'), {}, "type", "allowed"),
    ("type a table", FLAT.replace('"flat"', "{ value = 'flat' }"), {}, "type", "allowed"),
    ("name empty", FLAT + 'name = " "\n', {}, "name", "non-empty string"),
    ("description number", FLAT + "description = 3\n", {}, "description", "non-empty string"),
    ("unknown key", FLAT + "hieght_m = 0.1\n", {}, "hieght_m", "did you mean 'height_m'"),
    ("key of another type", FLAT + "edge_x_m = 0.3\n", {}, "edge_x_m", "a key of type 'step'"),
    # soils
    ("soil missing", FLAT.replace('soil = "linoleum"\n', ""), {}, "soil", "missing (required: a bundled soil name"),
    ("soil unknown", FLAT.replace("linoleum", "linolium"), {}, "soil", "did you mean 'linoleum'"),
    ("soil a number", FLAT.replace('"linoleum"', "3"), {}, "soil", "must be a soil name or soil TOML path"),
    ("soil empty", FLAT.replace('"linoleum"', '""'), {}, "soil", "must be a soil name"),
    ("soil file missing", FLAT.replace('"linoleum"', '"nope/soil.toml"'), {}, "soil", "cannot read soil file"),
    ("soil file invalid", FLAT.replace('"linoleum"', '"s.toml"'), {"s.toml": "n = -1\n"}, "soil", "schema_version"),
    ("soil file is this terrain", FLAT.replace('"linoleum"', '"terrain.toml"'), {}, "soil", "key 'type': unknown key"),
    # numbers of the simple types
    ("height nan", FLAT + "height_m = nan\n", {}, "height_m", "must be a finite number"),
    ("height absurd", FLAT + "height_m = 1e5\n", {}, "height_m", "in [-10000, 10000] m"),
    ("height text", FLAT + 'height_m = "0"\n', {}, "height_m", "must be a number"),
    ("height boolean", FLAT + "height_m = false\n", {}, "height_m", "must be a number"),
    ("height 400 digits", FLAT + "height_m = 1" + "0" * 400 + "\n", {}, "height_m", "must be a finite number"),
    ("slope 90", 'schema_version = 1\ntype = "inclined"\nsoil = "concrete"\nlongitudinal_slope_deg = 90\n', {},
     "longitudinal_slope_deg", "in (-90, 90) deg"),
    ("side slope -inf", 'schema_version = 1\ntype = "inclined"\nsoil = "concrete"\nside_slope_deg = -inf\n', {},
     "side_slope_deg", "must be a finite number"),
    ("sharpness zero", STEP + "sharpness_per_m = 0\n", {}, "sharpness_per_m", "in (0, 1e+15] 1/m"),
    ("sharpness absurd", STEP + "sharpness_per_m = 1e300\n", {}, "sharpness_per_m", "in (0, 1e+15] 1/m"),
    ("edge inf", STEP + "edge_x_m = inf\n", {}, "edge_x_m", "must be a finite number"),
    # grid files
    ("heights missing", grid(heights=None), {}, "heights", "missing (required: a .csv or .npy"),
    ("heights not a file name", grid(heights="3"), {}, "heights", "must name a .csv or .npy file"),
    ("heights .txt", grid(heights='"h.txt"'), {"h.txt": HEIGHTS}, "heights", "must name a .csv or .npy file"),
    ("heights file missing", GRID, {}, "heights", "cannot read"),
    ("heights nan", GRID, {"h.csv": "0,0,0\n0,nan,0\n"}, "heights", "must be finite"),
    ("heights inf", GRID, {"h.csv": "0,0,0\n0,inf,0\n"}, "heights", "must be finite"),
    ("heights absurd", GRID, {"h.csv": "0,0,0\n0,1e300,0\n"}, "heights", "|height| <= 10000 m"),
    ("heights text cell", GRID, {"h.csv": "0,0,0\n0,a,0\n"}, "heights", "is not a numeric table"),
    ("heights ragged", GRID, {"h.csv": "0,0,0\n0,1\n"}, "heights", "is not a numeric table"),
    ("heights one row", GRID, {"h.csv": "0,0,0\n"}, "heights", "at least 2 x 2"),
    ("heights empty", GRID, {"h.csv": "# no data\n"}, "heights", "at least 2 x 2"),
    ("heights transposed", GRID, {"h.csv": "0,0\n0,1\n0,0\n"}, "x_m", "'heights' has 2"),
    ("heights not UTF-8", GRID, {"h.csv": b"0,0,0\n0,\xe9,0\n"}, "heights", "is not a numeric table"),
    ("npy pickled objects", *npy_grid(HEIGHTS_ARRAY.astype(object)), "heights", "allow_pickle"),
    ("npy complex", *npy_grid(HEIGHTS_ARRAY + 1j), "heights", "real numbers"),
    ("npy text", *npy_grid(HEIGHTS_ARRAY.astype(str)), "heights", "real numbers"),
    ("npy records", *npy_grid(np.zeros((2, 3), dtype=[("a", float), ("b", int)])), "heights", "real numbers"),
    ("npy 3-d", *npy_grid(HEIGHTS_ARRAY[None]), "heights", "2-d table"),
    ("npy 0-d", *npy_grid(np.array(1.0)), "heights", "2-d table"),
    ("npy truncated", grid(heights='"h.npy"'), {"h.npy": b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortr"},
     "heights", "is not a numeric table"),
    ("npy garbage", grid(heights='"h.npy"'), {"h.npy": b"not a numpy file at all"}, "heights",
     "is not a numeric table"),
    # axes
    ("axis missing", grid(y_m=None), {"h.csv": HEIGHTS}, "y_m", "missing (required: a list"),
    ("axis a number", grid(y_m="1.0"), {"h.csv": HEIGHTS}, "y_m", "must be a list of coordinates or a table"),
    ("axis with booleans", grid(y_m="[true, false]"), {"h.csv": HEIGHTS}, "y_m", "must be a list of coordinates"),
    ("axis with text", grid(y_m='["0", "1"]'), {"h.csv": HEIGHTS}, "y_m", "must be a list of coordinates"),
    ("axis nested", grid(y_m="[[0.0], [1.0]]"), {"h.csv": HEIGHTS}, "y_m", "must be a list of coordinates"),
    ("axis nan", grid(y_m="[0.0, nan]"), {"h.csv": HEIGHTS}, "y_m", "must be finite"),
    ("axis absurd", grid(y_m="[0.0, 1e300]"), {"h.csv": HEIGHTS}, "y_m", "|coordinate| <= 1e+07 m"),
    ("axis 400 digits", grid(y_m="[0, 1" + "0" * 400 + "]"), {"h.csv": HEIGHTS}, "y_m", "must be numbers"),
    ("axis decreasing", grid(x_m="[0.0, 2.0, 1.0]"), {"h.csv": HEIGHTS}, "x_m", "strictly increasing"),
    ("axis repeated node", grid(x_m="[0.0, 1.0, 1.0]"), {"h.csv": HEIGHTS}, "x_m", "strictly increasing"),
    ("axis spacing tiny", grid(x_m="[0.0, 1e-9, 2e-9]"), {"h.csv": HEIGHTS}, "x_m", "node spacing must be"),
    ("axis too long", grid(x_m="[0.0, 1.0, 2.0, 3.0]"), {"h.csv": HEIGHTS}, "x_m", "'heights' has 3"),
    ("regular axis zero step", grid(y_m="{ start = 0.0, step = 0.0 }"), {"h.csv": HEIGHTS}, "y_m",
     "strictly increasing"),
    ("regular axis negative step", grid(y_m="{ start = 0.0, step = -1.0 }"), {"h.csv": HEIGHTS}, "y_m",
     "strictly increasing"),
    ("regular axis text step", grid(y_m='{ start = 0.0, step = "1" }'), {"h.csv": HEIGHTS}, "y_m",
     "'start' and 'step' must be numbers"),
    ("regular axis missing start", grid(y_m="{ step = 1.0 }"), {"h.csv": HEIGHTS}, "y_m",
     "'start' and 'step' must be numbers"),
    ("regular axis huge count", grid(y_m="{ start = 0.0, step = 1.0, count = 1000000000000 }"),
     {"h.csv": HEIGHTS}, "y_m", "'heights' has 2"),
    ("regular axis count 1", grid(y_m="{ start = 0.0, step = 1.0, count = 1 }"), {"h.csv": HEIGHTS}, "y_m.count",
     "integer >= 2"),
    ("regular axis float count", grid(y_m="{ start = 0.0, step = 1.0, count = 2.0 }"), {"h.csv": HEIGHTS},
     "y_m.count", "integer >= 2"),
    ("regular axis unknown key", grid(y_m="{ start = 0.0, stp = 1.0 }"), {"h.csv": HEIGHTS}, "y_m.stp",
     "did you mean 'step'"),
    ("regular axis overflowing", grid(y_m="{ start = 0.0, step = 1e308 }"), {"h.csv": HEIGHTS}, "y_m",
     "|coordinate| <= 1e+07 m"),
    # soils of a grid
    ("soils empty", grid(soils="[]"), {"h.csv": HEIGHTS}, "soils", "non-empty list"),
    ("soils not a list", grid(soils='"linoleum"'), {"h.csv": HEIGHTS}, "soils", "non-empty list"),
    ("soils unknown", grid(soils='["linoleum", "sandd"]'), {"h.csv": HEIGHTS}, "soils", "unknown soil"),
    ("soil and soils", GRID + 'soil = "linoleum"\n', {"h.csv": HEIGHTS}, "soils", "use only one of them"),
    ("soil index out of range", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0,2\n"}, "soil_index",
     "integers 0 .. 1"),
    ("soil index negative", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0,-1\n"}, "soil_index",
     "integers 0 .. 1"),
    ("soil index fractional", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0,0.5\n"}, "soil_index",
     "integers 0 .. 1"),
    ("soil index nan", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0,nan\n"}, "soil_index",
     "integers 0 .. 1"),
    ("soil index shape", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0\n"}, "soil_index",
     "one entry per cell"),
    ("soil index without soils", grid(soils=None) + 'soil = "linoleum"\nsoil_index = "s.csv"\n',
     {"h.csv": HEIGHTS, "s.csv": "0,0\n"}, "soil_index", "needs the list 'soils'"),
    ("outside soil unknown", GRID + 'outside_soil = "nosuch"\n', {"h.csv": HEIGHTS}, "outside_soil", "unknown soil"),
    # TOML itself
    ("syntax error", FLAT + "height_m = = 0\n", {}, "invalid TOML", "invalid TOML"),
    ("duplicate key", FLAT + 'soil = "concrete"\n', {}, "invalid TOML", "invalid TOML"),
]


def _write_files(folder: Path, body: str, files: dict) -> Path:
    for name, content in files.items():
        target = folder / name
        if isinstance(content, np.ndarray):
            np.save(target, content, allow_pickle=True)  # an attacker's file may hold pickles
        elif isinstance(content, bytes):
            target.write_bytes(content)
        else:
            target.write_text(content, encoding="utf-8")
    path = folder / "terrain.toml"
    path.write_text(body, encoding="utf-8")
    return path


def _check(exc: BaseException, origin: str, key: str, allowed: str) -> None:
    message = str(exc)
    assert type(exc) is TerrainError
    assert len(message.splitlines()) == 1, message
    assert message.startswith(origin), message
    assert key in message and allowed in message, message


@pytest.mark.parametrize("case_id, body, files, key, allowed", CASES, ids=[c[0] for c in CASES])
def test_bad_terrain_file(tmp_path: Path, case_id: str, body: str, files: dict, key: str, allowed: str) -> None:
    path = _write_files(tmp_path, body, files)
    with pytest.raises(TerrainError) as info:
        load_terrain(path)
    _check(info.value, str(path), key, allowed)


def test_unreadable_terrain_files(tmp_path: Path) -> None:
    bad_utf8 = tmp_path / "latin1.toml"
    bad_utf8.write_bytes(b'schema_version = 1\ntype = "flat"\nname = "\xe9"\n')
    for spec, allowed in ((tmp_path / "missing.toml", "cannot read terrain file"),
                          (bad_utf8, "not a UTF-8 text file"),
                          (str(tmp_path / "a\0b.toml"), "cannot read terrain file")):
        with pytest.raises(TerrainError) as info:
            load_terrain(spec)
        _check(info.value, str(spec).split("\0")[0], "", allowed)


@pytest.mark.parametrize("spec, allowed", [
    ("nosuch", "unknown terrain or soil (terrains: "),
    ("step_0153_concret", "did you mean 'step_0153_concrete'"),
    ("x" * 300, "unknown terrain or soil"),
    ("", "unknown terrain or soil"),
])
def test_unknown_terrain_name_names_what_was_given(spec: str, allowed: str) -> None:
    """The message starts with the name given, not with the package folder that was searched."""
    with pytest.raises(TerrainError) as info:
        load_terrain(spec)
    message = str(info.value)
    assert len(message.splitlines()) == 1 and message.startswith(f"{spec}:"), message
    assert allowed in message and "data/terrains" not in message and "soils: linoleum" not in message


def test_constructors_raise_terrain_error() -> None:
    soil = load_soil("concrete")
    with pytest.raises(TerrainError, match="sharpness_per_m"):
        StepTerrain(soil, sharpness_per_m=1e300)
    with pytest.raises(TerrainError, match="heights_m.*10000"):
        GridTerrain([0.0, 1.0], [0.0, 1.0], [[0.0, 0.0], [0.0, 1e5]], (soil,))
    with pytest.raises(TerrainError, match="x_m.*node spacing"):
        GridTerrain([0.0, 1e-12], [0.0, 1.0], [[0.0, 0.0], [0.0, 0.0]], (soil,))
