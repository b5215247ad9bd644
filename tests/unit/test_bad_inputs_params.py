"""Bad vehicle parameter files and ``--set`` overrides: table-driven.

Every case must raise :class:`ParameterError` (the documented error) with a one-line message
naming the file (for files), the field and what is allowed.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from bunker_exudyn.params.vehicle import ParameterError, default_vehicle_path, load_vehicle, parse_overrides

ORIGINAL = default_vehicle_path().read_text(encoding="utf-8")


def edit(section: str, key: str, line: str | None) -> Callable[[str], str]:
    """Replace (or with None delete) the line ``key = ...`` of ``[section]``."""
    def apply(text: str) -> str:
        lines = text.splitlines(keepends=True)
        inside = False
        for i, current in enumerate(lines):
            if current.startswith("["):
                inside = current.strip() == f"[{section}]"
            elif inside and current.startswith(f"{key} ="):
                if line is None:
                    del lines[i]
                else:
                    lines[i] = line + "\n"
                return "".join(lines)
        raise AssertionError(f"no {key} in [{section}]")
    return apply


def value(section: str, key: str, text: str) -> Callable[[str], str]:
    """Set the value of ``[section] key`` (TOML text) with a source."""
    return edit(section, key, f'{key} = {{ value = {text}, source = "bad-input test" }}')


def replace(old: str, new: str) -> Callable[[str], str]:
    def apply(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)
    return apply


def drop_section(section: str) -> Callable[[str], str]:
    def apply(text: str) -> str:
        out, skip = [], False
        for line in text.splitlines(keepends=True):
            if line.startswith("["):
                skip = line.strip() == f"[{section}]"
            if not skip:
                out.append(line)
        return "".join(out)
    return apply


# (id, transformation of the file text, field named, what is allowed / what is wrong)
FILE_CASES = [
    ("negative mass", value("chassis", "mass_kg", "-1.0"), "chassis.mass_kg", "(0, 100000] kg"),
    ("zero mass", value("chassis", "mass_kg", "0"), "chassis.mass_kg", "(0, 100000] kg"),
    ("absurd mass", value("chassis", "mass_kg", "1e300"), "chassis.mass_kg", "(0, 100000] kg"),
    ("absurd stiffness", value("suspension.sprocket_arm_spring", "stiffness_N_per_m", "1e30"),
     "suspension.sprocket_arm_spring.stiffness_N_per_m", "(0, 1e+10] N/m"),
    ("coordinate beyond 10 m", value("chassis", "centre_of_mass_m", "[0.03, 0.13, 11.0]"), "chassis.centre_of_mass_m[2]",
     "[-10, 10] m"),
    ("absurd wheel radius", value("wheels.idler_1", "radius_m", "5.0"), "wheels.idler_1.radius_m", "(0, 2] m"),
    ("absurd damping ratio", value("belt", "bushing_damping_ratio_s", "1e3"), "belt.bushing_damping_ratio_s",
     "[0, 10] s"),
    ("nan stiffness", value("suspension.sprocket_arm_spring", "stiffness_N_per_m", "nan"),
     "suspension.sprocket_arm_spring.stiffness_N_per_m", "must be finite"),
    ("inf modulus", value("belt", "youngs_modulus_Pa", "inf"), "belt.youngs_modulus_Pa", "must be finite"),
    ("-inf damping", value("drive", "chain_damping_N_m_s_per_rad", "-inf"), "drive.chain_damping_N_m_s_per_rad",
     "must be finite"),
    ("400-digit integer", value("drive", "chain_ratio", "1" + "0" * 400), "drive.chain_ratio", "must be finite"),
    ("negative damping", value("suspension.road_arm_spring", "damping_N_s_per_m", "-5.0"),
     "suspension.road_arm_spring.damping_N_s_per_m", "[0, 1e+08] N s/m"),
    ("wheel wider than the bound", value("wheels.idler_1", "width_m", "1e308"), "wheels.idler_1.width_m", "(0, 2] m"),
    ("underflowing wheel mass", value("wheels.support_roller", "radius_m", "1e-320"), "wheels.support_roller",
     "> 0"),
    ("text for a number", value("belt", "grouser_count", '"38"'), "belt.grouser_count", "must be a number"),
    ("boolean for a number", value("belt", "thickness_m", "true"), "belt.thickness_m", "must be a number"),
    ("date for a number", value("belt", "thickness_m", "2020-01-01"), "belt.thickness_m", "must be a number"),
    ("table for a number", value("belt", "thickness_m", "{ a = 1 }"), "belt.thickness_m", "must be a number"),
    ("float for an integer", value("belt", "grouser_count", "38.5"), "belt.grouser_count", "integer"),
    ("integer below range", value("belt", "grouser_count", "1"), "belt.grouser_count", "[2, 1000]"),
    ("integer above range", value("ground_contact", "transversal_parts", "17"), "ground_contact.transversal_parts",
     "[1, 16]"),
    ("poisson above 0.5", value("belt", "poisson_ratio", "0.7"), "belt.poisson_ratio", "[0, 0.5]"),
    ("negative friction", value("roller_contact", "friction_mu_static", "-0.1"), "roller_contact.friction_mu_static",
     "[0, 10]"),
    ("zero gravity", value("environment", "gravity_m_per_s2", "0.0"), "environment.gravity_m_per_s2", "(0, 100]"),
    ("list too short", value("chassis", "inertia_diag_kg_m2", "[3.5, 9.1]"), "chassis.inertia_diag_kg_m2",
     "list of 3 numbers"),
    ("list too long", value("suspension", "sprocket_centre_m", "[1.0, 2.0, 3.0]"), "suspension.sprocket_centre_m",
     "list of 2 numbers"),
    ("scalar for a list", value("suspension", "sprocket_centre_m", "1.0"), "suspension.sprocket_centre_m",
     "list of 2 numbers"),
    ("text in a list", value("chassis", "centre_of_mass_m", '["a", 0.1, 0.2]'), "chassis.centre_of_mass_m[0]",
     "must be a number"),
    ("nan in a list", value("chassis", "imu_position_m", "[0.0, nan, 0.2]"), "chassis.imu_position_m[1]",
     "must be finite"),
    ("negative inertia in a list", value("chassis", "inertia_diag_kg_m2", "[3.5, -9.1, 8.2]"),
     "chassis.inertia_diag_kg_m2[1]", "(0, 1e+06] kg m^2"),
    ("bare number", edit("chassis", "mass_kg", "mass_kg = 149.4"), "chassis.mass_kg", "inline table"),
    ("missing source", edit("belt", "grouser_count", "grouser_count = { value = 38 }"), "belt.grouser_count.source",
     "non-empty string"),
    ("empty source", edit("belt", "grouser_count", 'grouser_count = { value = 38, source = " " }'),
     "belt.grouser_count.source", "non-empty string"),
    ("extra leaf field", edit("belt", "grouser_count", 'grouser_count = { value = 38, source = "x", unit = "-" }'),
     "belt.grouser_count", "allowed: value, source"),
    ("unknown key", replace("track_gauge_m =", "track_gage_m ="), "chassis.track_gage_m", "did you mean 'track_gauge_m'"),
    ("unknown unit in key", replace("thickness_m = {", "thickness_mm = {"), "belt.thickness_mm",
     "did you mean 'thickness_m'"),
    ("unknown table", lambda t: t + '\n[brakes]\nx_m = { value = 1.0, source = "x" }\n', "brakes", "allowed"),
    ("missing key", edit("drive", "chain_ratio", None), "drive.chain_ratio", "missing key"),
    ("missing table", drop_section("drive"), "drive", "missing key"),
    ("table given as value", lambda t: drop_section("drive")(t).replace("[environment]", "drive = 3\n[environment]"),
     "drive", "must be a table"),
    ("table given as leaf", lambda t: drop_section("drive")(t).replace(
        "[environment]", 'drive = { value = 3, source = "x" }\n[environment]'), "drive", "must be a table"),
    ("schema version 2", replace("schema_version = 1", "schema_version = 2"), "schema_version", "must be 1"),
    ("schema version text", replace("schema_version = 1", 'schema_version = "1"'), "schema_version", "must be 1"),
    ("schema version boolean", replace("schema_version = 1", "schema_version = true"), "schema_version", "must be 1"),
    ("schema version float", replace("schema_version = 1", "schema_version = 1.0"), "schema_version", "must be 1"),
    ("schema version missing", replace("schema_version = 1\n", ""), "schema_version", "must be 1"),
    ("name not text", replace('name = "AgileX BUNKER PRO"', "name = 3"), "name", "must be a string"),
    ("grouser longer than pitch", value("belt", "grouser_length_m", "0.06"), "belt.grouser_length_m",
     "< belt.grouser_pitch_m"),
    ("friction speeds swapped", value("roller_contact", "friction_v_e1_m_per_s", "0.6"),
     "roller_contact.friction_v_e1_m_per_s", "< friction_v_e2_m_per_s"),
    ("syntax error", replace("chain_ratio = {", "chain_ratio = = {"), "TOML", "not valid TOML"),
    ("duplicate key", lambda t: t.replace("[drive]\n", "[drive]\nchain_ratio = { value = 1.0, source = \"x\" }\n", 1),
     "TOML", "not valid TOML"),
    ("newline in a key", replace("track_gauge_m =", '"track\\ngauge_m" ='), "chassis.track", "unknown key"),
    ("empty file", lambda t: "", "schema_version", "must be 1"),
]


def _write(tmp_path: Path, content: str | bytes, name: str = "vehicle.toml") -> Path:
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return path


def _check(exc: BaseException, path: Path | None, field: str, allowed: str) -> None:
    message = str(exc)
    assert type(exc) is ParameterError
    assert len(message.splitlines()) == 1, message
    if path is not None:
        assert str(path) in message, message
    assert field in message, message
    assert allowed in message, message


@pytest.mark.parametrize("case_id, transform, field, allowed", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_bad_parameter_file(tmp_path: Path, case_id: str, transform, field: str, allowed: str) -> None:
    path = _write(tmp_path, transform(ORIGINAL))
    with pytest.raises(ParameterError) as info:
        load_vehicle(path)
    _check(info.value, path, field, allowed)


def test_unreadable_parameter_files(tmp_path: Path) -> None:
    """Missing file, a folder, bytes that are not UTF-8 and a NUL byte in the name."""
    for path, fragment in ((tmp_path / "missing.toml", "cannot read"), (tmp_path, "cannot read"),
                           (_write(tmp_path, b"schema_version = 1\nname = \"\xe9\"\n"), "not valid TOML")):
        with pytest.raises(ParameterError) as info:
            load_vehicle(path)
        _check(info.value, path, "", fragment)
    with pytest.raises(ParameterError) as info:
        load_vehicle(str(tmp_path / "a\0b.toml"))
    _check(info.value, None, "a", "cannot read")


# (id, --set items, field named, what is allowed)
OVERRIDE_CASES = [
    ("no equals sign", ["belt.thickness_m"], "belt.thickness_m", "dotted.path=value"),
    ("no path", ["=0.01"], "=0.01", "dotted.path=value"),
    ("empty value", ["belt.thickness_m="], "belt.thickness_m", "must be a number, true/false"),
    ("bare word", ["belt.thickness_m=abc"], "belt.thickness_m", "must be a number, true/false"),
    ("python expression", ["belt.thickness_m=10**3"], "belt.thickness_m", "must be a number, true/false"),
    ("code", ["belt.thickness_m=__import__('os').system('true')"], "belt.thickness_m", "must be a number"),
    ("negative", ["belt.thickness_m=-1"], "belt.thickness_m", "(0, 0.5] m"),
    ("nan", ["belt.thickness_m=nan"], "belt.thickness_m", "must be finite"),
    ("inf", ["belt.thickness_m=inf"], "belt.thickness_m", "must be finite"),
    ("overflowing float", ["belt.thickness_m=1e999"], "belt.thickness_m", "must be finite"),
    ("400-digit integer", ["belt.thickness_m=1" + "0" * 400], "belt.thickness_m", "must be finite"),
    ("quoted number", ['belt.thickness_m="0.01"'], "belt.thickness_m", "must be a number"),
    ("boolean", ["belt.thickness_m=true"], "belt.thickness_m", "must be a number"),
    ("float for an integer", ["belt.grouser_count=38.5"], "belt.grouser_count", "integer"),
    ("integer out of range", ["belt.grouser_count=5000"], "belt.grouser_count", "[2, 1000]"),
    ("unknown key", ["belt.thickness_mm=0.01"], "belt.thickness_mm", "did you mean 'thickness_m'"),
    ("unknown table", ["belts.thickness_m=0.01"], "belts.thickness_m", "unknown table 'belts'"),
    ("a table", ["belt=1"], "belt", "is a table"),
    ("into a value", ["belt.thickness_m.value=1"], "belt.thickness_m.value", "is a value, not a table"),
    ("provenance name", ['name="x"'], "name", "unknown key"),
    ("provenance hash", ['sha256="0"'], "sha256", "unknown key"),
    ("provenance overrides", ['overrides_json="{}"'], "overrides_json", "unknown key"),
    ("provenance file", ['source_file="x.toml"'], "source_file", "unknown key"),
    ("list too short", ["chassis.centre_of_mass_m=[1, 2]"], "chassis.centre_of_mass_m", "list of 3"),
    ("nan in a list", ["chassis.centre_of_mass_m=[1, nan, 2]"], "chassis.centre_of_mass_m[1]", "must be finite"),
    ("cross-field", ["belt.grouser_length_m=0.1"], "belt.grouser_length_m", "< belt.grouser_pitch_m"),
    ("derived underflow", ["wheels.idler_1.radius_m=1e-320"], "wheels.idler_1", "> 0"),
    ("second item bad", ["belt.thickness_m=0.01", "belt.width_m=0"], "belt.width_m", "(0, 2] m"),
]


@pytest.mark.parametrize("case_id, items, field, allowed", OVERRIDE_CASES, ids=[c[0] for c in OVERRIDE_CASES])
def test_bad_override(params, case_id: str, items: list[str], field: str, allowed: str) -> None:
    with pytest.raises(ParameterError) as info:
        params.replace_values(parse_overrides(items))
    _check(info.value, None, field, allowed)


def test_good_override_still_applies(params) -> None:
    new = params.replace_values(parse_overrides(["belt.thickness_m=0.011", "chassis.centre_of_mass_m=[0, 0.1, 0.287]"]))
    assert new.belt.thickness_m == 0.011 and new.chassis.centre_of_mass_m == (0.0, 0.1, 0.287)
    assert new.sha256 != params.sha256 and new.name == params.name
