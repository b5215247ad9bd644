"""Parameter loading, validation and the one frame conversion (authors' y-up -> REP 103)."""
from __future__ import annotations

import re

import numpy as np
import pytest

from bunker_exudyn.params.vehicle import (
    ParameterError, authors_inertia_to_vehicle, authors_to_vehicle, default_vehicle_path, load_vehicle)


def test_builtin_set_loads_with_hash(params):
    assert params.name == "AgileX BUNKER PRO"
    assert len(params.sha256) == 64
    assert params.belt.length_m == pytest.approx(0.0586 * 38)


def test_wheel_masses_match_fact_sheet(params):
    # docs/authors_model.md §3.2 derived masses (kg), to the 5 digits printed there
    assert params.wheels.sprocket.mass_kg == pytest.approx(2.95437, abs=1e-5)
    assert params.wheels.idler_1.mass_kg == pytest.approx(1.64534, abs=1e-5)
    assert params.wheels.idler_2.mass_kg == pytest.approx(1.48611, abs=1e-5)
    assert params.wheels.support_roller.mass_kg == pytest.approx(0.86174, abs=1e-5)
    assert params.wheels.road_wheel.mass_kg == pytest.approx(0.20597, abs=1e-5)


def test_frame_conversion_places_tracks_and_cm(params):
    half = 0.5 * params.chassis.track_gauge_m
    # frame_a is the LEFT track reference point C: y = +half in REP 103
    assert np.allclose(authors_to_vehicle((0, 0, 0), half), [0, half, 0])
    # the right track reference point (authors' z = +0.574, to the right) is at y = -half
    assert np.allclose(authors_to_vehicle((0, 0, 0.574), half), [0, -half, 0])
    # an authors' "up" offset becomes +z, forward stays +x
    assert np.allclose(authors_to_vehicle((0.1, 0.2, 0.287), half), [0.1, 0.0, 0.2])
    cm = authors_to_vehicle(params.chassis.centre_of_mass_m, half)
    assert cm[1] == pytest.approx(0.0, abs=1e-12)  # on the centre plane
    # inertia about (x, y_up, z_right) -> about (x, y_left, z_up): yaw inertia is the authors' I_22
    assert np.allclose(authors_inertia_to_vehicle((1.0, 2.0, 3.0)), [1.0, 3.0, 2.0])


def _write(tmp_path, text):
    path = tmp_path / "vehicle.toml"
    path.write_text(text)
    return path


BAD_CASES = [
    ("negative mass", ("mass_kg = { value = 149.4571417177305", "mass_kg = { value = -1.0"), r"chassis\.mass_kg.*outside the allowed range \(0, 100000\] kg"),
    ("unknown key", ("track_gauge_m =", "track_gage_m ="), r"unknown key 'chassis\.track_gage_m' \(did you mean 'track_gauge_m'\?\)"),
    ("missing source", ('grouser_count = { value = 38, source = "paper Table A.2; docs/authors_model.md §4.4" }', "grouser_count = { value = 38 }"), r"belt\.grouser_count\.source"),
    ("wrong type", ("grouser_count = { value = 38,", 'grouser_count = { value = "38",'), r"belt\.grouser_count.*must be a number"),
    ("float for int", ("grouser_count = { value = 38,", "grouser_count = { value = 38.5,"), r"belt\.grouser_count.*integer"),
    ("poisson > 0.5", ("poisson_ratio = { value = 0.5,", "poisson_ratio = { value = 0.7,"), r"belt\.poisson_ratio.*\[0, 0\.5\]"),
    ("wrong list length", ("inertia_diag_kg_m2 = { value = [3.58309, 9.18668, 8.29163]", "inertia_diag_kg_m2 = { value = [3.58309, 9.18668]"), r"inertia_diag_kg_m2.*list of 3"),
    ("schema version", ("schema_version = 1", "schema_version = 7"), r"schema_version must be 1"),
    ("not a table", ("[drive]\n", "drive = 3\n[drive_x]\n"), r"drive"),
    ("nan", ("stiffness_N_per_m = { value = 131389.9743, source = \"paper Table A.2 131.39 N/mm; docs/authors_model.md §3.3\" }", "stiffness_N_per_m = { value = nan, source = \"x\" }"), r"must be finite|outside"),
]


@pytest.mark.parametrize("label,edit,pattern", BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_files_give_one_line_errors(tmp_path, label, edit, pattern):
    text = default_vehicle_path().read_text()
    assert edit[0] in text, f"test edit anchor missing: {edit[0]}"
    path = _write(tmp_path, text.replace(edit[0], edit[1], 1))
    with pytest.raises(ParameterError) as info:
        load_vehicle(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert str(path) in msg
    assert re.search(pattern, msg), msg


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_vehicle(tmp_path / "nope.toml")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_vehicle(_write(tmp_path, "schema_version = = 1"))


def test_overrides_are_validated(params):
    q = params.replace_values({"belt.thickness_m": 0.01, "suspension.sprocket_arm_spring.stiffness_N_per_m": 1e5})
    assert q.belt.thickness_m == 0.01 and q.suspension.sprocket_arm_spring.stiffness_N_per_m == 1e5
    assert params.belt.thickness_m == 0.012  # frozen original unchanged
    with pytest.raises(ParameterError, match="did you mean 'thickness_m'"):
        params.replace_values({"belt.thicknes_m": 0.01})
    with pytest.raises(ParameterError, match="outside the allowed range"):
        params.replace_values({"belt.thickness_m": -0.01})
    with pytest.raises(ParameterError, match=r"grouser_height_m.*outside the allowed range \(0, 0.15\] m"):
        params.replace_values({"belt.grouser_height_m": 0.5})  # issue 35: a 50 cm grouser was accepted


def test_overrides_change_the_provenance_hash_and_keep_the_cross_checks(params):
    from bunker_exudyn.params.vehicle import ParameterError
    changed = params.replace_values({"belt.grouser_height_m": 0.010})
    assert changed.belt.grouser_height_m == 0.010
    assert changed.sha256 != params.sha256
    assert params.replace_values({"belt.grouser_height_m": 0.010}).sha256 == changed.sha256  # deterministic
    assert params.replace_values({}).sha256 == params.sha256
    with pytest.raises(ParameterError):  # grouser longer than its pitch: a cross-field check
        params.replace_values({"belt.grouser_length_m": 1.5 * params.belt.grouser_pitch_m})


@pytest.mark.parametrize("items,expected", [
    (["belt.grouser_height_m=0.01"], {"belt.grouser_height_m": 0.01}),
    (["a.b = 3", "c.d=true"], {"a.b": 3, "c.d": True}),
    (['x.y=[1.0, 2.0]'], {"x.y": [1.0, 2.0]}),
])
def test_parse_overrides(items, expected):
    from bunker_exudyn.params.vehicle import parse_overrides
    assert parse_overrides(items) == expected


@pytest.mark.parametrize("item", ["belt.grouser_height_m", "=3", "a.b=__import__('os')", "a.b=1 2"])
def test_parse_overrides_rejects_bad_items_in_one_line(item):
    from bunker_exudyn.params.vehicle import ParameterError, parse_overrides
    with pytest.raises(ParameterError) as e:
        parse_overrides([item])
    assert "\n" not in str(e.value) and "--set" in str(e.value)


def test_bushing_damping_law_is_a_named_choice():
    """belt.bushing_damping takes "authors" or "loss_factor"; anything else is refused in one
    line naming the key and the choices."""
    from bunker_exudyn.params.vehicle import parse_overrides
    p = load_vehicle()
    assert p.belt.bushing_damping == "authors"
    assert p.replace_values(parse_overrides(['belt.bushing_damping="loss_factor"'])).belt.bushing_damping == "loss_factor"
    for bad in ('"viscous"', "3"):
        with pytest.raises(ParameterError, match=r"belt\.bushing_damping.*not one of authors, loss_factor"):
            p.replace_values(parse_overrides([f"belt.bushing_damping={bad}"]))
