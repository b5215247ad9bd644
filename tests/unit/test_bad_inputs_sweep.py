"""Bad sweep specifications: table-driven, beyond ``test_sweep.py``'s cases.

Every case must raise :class:`SweepError` with a one-line message ``<file>: <field>: <what is
wrong / allowed>``. No Exudyn run: ``load_spec`` validates everything before a sweep starts.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from bunker_exudyn.studies.runs import sweep

HEAD = 'schema_version = 1\nmetrics = ["steady_yaw_rate"]\n'
VARY = 'path = "belt.width_m"\nvalues = [0.1]'


def spec(base: str = 'study = "straight"', vary: str = VARY, top: str = "", tail: str = "") -> str:
    return f"{HEAD}{top}\n[base]\n{base}\n[[vary]]\n{vary}\n{tail}"


BIG = "1" + "0" * 400
# (id, specification text, field named, what is wrong / allowed)
CASES = [
    ("not UTF-8", b"schema_version = 1\nmetrics = [\"\xe9\"]\n", "file", "not valid TOML"),
    ("unknown top-level key", spec(top="sweep = 1\n"), "sweep", "unknown key"),
    ("schema version boolean", spec().replace("schema_version = 1", "schema_version = true"), "schema_version",
     "must be 1"),
    ("schema version missing", spec().replace("schema_version = 1\n", ""), "schema_version", "must be 1"),
    ("description number", spec(top="description = 3\n"), "description", "must be a string"),
    ("metrics a string", spec().replace('["steady_yaw_rate"]', '"steady_yaw_rate"'), "metrics",
     "non-empty list of metric names"),
    ("metrics repeated", spec().replace('["steady_yaw_rate"]', '["steady_yaw_rate", "steady_yaw_rate"]'), "metrics",
     "repeated names"),
    ("metric options a number", spec(top="metric_options = 3\n"), "metric_options", "table of tables"),
    ("metric option a number", spec(tail="[metric_options]\nsteady_yaw_rate = 3\n"),
     "metric_options.steady_yaw_rate", "table of keyword = value"),
    ("base missing", HEAD + f"[[vary]]\n{VARY}\n", "base", "must be a table [base]"),
    ("base a number", HEAD + f"base = 3\n[[vary]]\n{VARY}\n", "base", "must be a table [base]"),
    ("study missing", spec(base='duration_s = 1.0'), "[base] study", "must be one of rest, straight"),
    ("duration nan", spec(base='study = "rest"\nduration_s = nan'), "[base] duration_s", "finite number"),
    ("elements float", spec(base='study = "rest"\nelements = 40.5'), "[base] elements", "integer in [20, 1000]"),
    ("v out of the CLI range", spec(base='study = "step-steer"\nv_m_per_s = 50.0'), "[base] v_m_per_s",
     "[-5, 5]"),
    ("omega inf", spec(base='study = "step-steer"\nomega_rad_per_s = inf'), "[base] omega_rad_per_s",
     "finite number"),
    ("sprocket speed absurd", spec(base='study = "straight"\nsprocket_speed_rad_per_s = 600.0'),
     "[base] sprocket_speed_rad_per_s", "[-60, 60]"),
    ("x out of range", spec(base='study = "rest"\nx_m = 1e9'), "[base] x_m", "[-10000, 10000]"),
    ("Newton tolerance zero", spec(base='study = "rest"\nnewton_tolerance = 0.0'), "[base] newton_tolerance",
     "[1e-10, 0.01]"),
    ("400-digit integer", spec(base=f'study = "rest"\nduration_s = {BIG}'), "[base] duration_s", "finite number"),
    ("terrain unknown", spec(base='study = "rest"\nterrain = "nosuch"'), "[base] terrain",
     "nosuch: unknown terrain or soil"),
    ("terrain a number", spec(base='study = "rest"\nterrain = 3'), "[base] terrain", "non-empty string"),
    ("params missing", spec(base='study = "rest"\nparams = "none.toml"'), "[base] params", "cannot read parameter file"),
    ("inputs missing", spec(base='study = "rest"\ninputs = "none.csv"'), "[base] inputs", "file not found"),
    ("inputs wrong suffix", spec(base='study = "rest"\ninputs = "speeds.txt"'), "[base] inputs",
     "unsupported file suffix"),
    ("pretension negative", spec(base='study = "rest"\npretension_N = -1.0'), "[base] pretension_N", "(0, inf)"),
    ("sampling a number", spec(top="sampling = 3\n"), "sampling", "must be a table [sampling]"),
    ("seed negative", spec(tail='[sampling]\nmethod = "latin-hypercube"\nsamples = 4\nseed = -1\n'),
     "[sampling] seed", "integer >= 0"),
    ("samples zero", spec(tail='[sampling]\nmethod = "latin-hypercube"\nsamples = 0\n'), "[sampling] samples",
     "integer in [1, 100000]"),
    ("samples huge", spec(tail='[sampling]\nmethod = "sobol"\nsamples = 100000000000\n'), "[sampling] samples",
     "integer in [1, 100000]"),
    ("vary a table", HEAD + '[base]\nstudy = "rest"\n[vary]\npath = "belt.width_m"\nvalues = [0.1]\n', "vary",
     "at least one [[vary]]"),
    ("vary entry a number", HEAD + 'vary = [3]\n[base]\nstudy = "rest"\n', "[[vary]] #1",
     "must be a table with path"),
    ("path a number", spec(vary="path = 3\nvalues = [0.1]"), "[[vary]] #1 path", "must be a string"),
    ("path missing", spec(vary="values = [0.1]"), "[[vary]] #1 path", "must be a string"),
    ("path provenance", spec(vary='path = "sha256"\nvalues = ["0"]'), "[[vary]] #1 path", "unknown path 'sha256'"),
    ("path index out of range", spec(vary='path = "chassis.centre_of_mass_m[5]"\nvalues = [0.1]'),
     "[[vary]] #1 path", "did you mean 'chassis.centre_of_mass_m[2]'"),
    ("values nan", spec(vary='path = "belt.width_m"\nvalues = [nan]'), "[[vary]] #1 values", "finite numbers"),
    ("values nested", spec(vary='path = "belt.width_m"\nvalues = [[0.1]]'), "[[vary]] #1 values", "finite numbers"),
    ("values text for a number", spec(vary='path = "belt.width_m"\nvalues = ["0.1"]'), "[[vary]] #1 values",
     "finite numbers"),
    ("values number for text", spec(vary='path = "terrain"\nvalues = [1]'), "[[vary]] #1 values", "strings"),
    ("values 400 digits", spec(vary=f'path = "belt.grouser_count"\nvalues = [{BIG}]'), "[[vary]] #1 values",
     "integers"),
    ("values out of the parameter range", spec(vary='path = "belt.poisson_ratio"\nvalues = [0.7]'),
     "[[vary]] #1 values", "[0, 0.5]"),
    ("values break a cross-field rule", spec(vary='path = "belt.grouser_length_m"\nvalues = [0.1]'),
     "[[vary]] #1 values", "< belt.grouser_pitch_m"),
    ("soil value out of range", spec(vary='path = "soil.n"\nvalues = [-1.0]'), "[[vary]] #1 values", "'n'"),
    ("terrain value unknown", spec(vary='path = "terrain"\nvalues = ["linoleum", "nosuch"]'), "[[vary]] #1 values",
     "nosuch"),
    ("range inf", spec(vary='path = "belt.width_m"\nrange = [0.1, inf]\ncount = 2'), "[[vary]] #1 range",
     "two finite numbers"),
    ("range 400 digits", spec(vary=f'path = "belt.grouser_count"\nrange = [2, {BIG}]\ncount = 2'),
     "[[vary]] #1 range", "two finite numbers"),
    ("range one number", spec(vary='path = "belt.width_m"\nrange = [0.1]\ncount = 2'), "[[vary]] #1 range",
     "[lo, hi]"),
    ("range end out of the parameter range", spec(vary='path = "belt.poisson_ratio"\nrange = [0.1, 0.7]\ncount = 2'),
     "[[vary]] #1 range", "value 0.7"),
    ("count huge", spec(vary='path = "belt.width_m"\nrange = [0.1, 0.2]\ncount = 1000000000000'),
     "[[vary]] #1 count", "at most 100000"),
    ("count float", spec(vary='path = "belt.width_m"\nrange = [0.1, 0.2]\ncount = 3.0'), "[[vary]] #1 count",
     "integer >= 2"),
    ("integer levels do not fit", spec(vary='path = "elements"\nrange = [40, 41]\ncount = 5'), "[[vary]] #1 count",
     "do not fit"),
    ("too many points", HEAD + '[base]\nstudy = "rest"\n' + "".join(
        f'[[vary]]\npath = "{p}"\nrange = [0.01, 0.02]\ncount = 1000\n' for p in ("belt.width_m", "belt.thickness_m")),
     "vary", "at most 100000"),
]


@pytest.mark.parametrize("case_id, text, field, allowed", CASES, ids=[c[0] for c in CASES])
def test_bad_sweep_spec(tmp_path: Path, case_id: str, text, field: str, allowed: str) -> None:
    path = tmp_path / "spec.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    with pytest.raises(sweep.SweepError) as info:
        sweep.load_spec(path)
    message = str(info.value)
    assert type(info.value) is sweep.SweepError
    assert len(message.splitlines()) == 1, message
    assert message.startswith(f"{path}: {field}:"), message
    assert allowed in message, message


def test_unreadable_spec(tmp_path: Path) -> None:
    for path in (tmp_path / "none.toml", tmp_path):
        with pytest.raises(sweep.SweepError) as info:
            sweep.load_spec(path)
        assert str(info.value).startswith(f"{path}: file: cannot read the sweep specification")
