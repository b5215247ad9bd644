"""``bunker-exudyn rig``: one JSON object on stdout; bad input exits 2 with one line naming the option."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path
import sys

import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.runs import rig, rig_memory

PLATE = ["rig", "plate-sinkage", "--soil", "sandy_loam_paper", "--load-N", "900", "--width-m", "0.15",
         "--length-m", "0.6"]
TRACTION = ["rig", "traction", "--soil", "sandy_loam_paper", "--load-N", "900", "--width-m", "0.15",
            "--length-m", "0.6", "--slip", "0.2"]
PLATE_KEYS = {"rig", "soil", "load_N", "width_m", "length_m", "points", "bekker_width_m",
              "rubber_stiffness_Pa_per_m", "sinkage_m", "total_sinkage_m", "rubber_deflection_m",
              "pressure_Pa", "contact_area_m2", "vertical_force_N"}
TRACTION_KEYS = PLATE_KEYS | {"slip", "track_speed_m_per_s", "slip_velocity_m_per_s", "shear_cap",
                              "tractive_effort_N", "motion_resistance_N", "drawbar_pull_N"}


def _run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_plate_sinkage_prints_the_rig_result(capsys):
    code, out, err = _run(PLATE, capsys)
    assert code == 0 and err == ""
    result = json.loads(out)
    assert set(result) == PLATE_KEYS and result["rig"] == "plate_sinkage"
    assert result == rig.plate_sinkage("sandy_loam_paper", 900.0, 0.15, 0.6).as_dict()


def test_traction_prints_the_rig_result_with_points(capsys):
    code, out, err = _run(TRACTION + ["--points", "51"], capsys)
    assert code == 0 and err == ""
    result = json.loads(out)
    assert set(result) == TRACTION_KEYS and result["points"] == 51 and result["slip"] == 0.2
    assert result == rig.traction_at_slip("sandy_loam_paper", 900.0, 0.15, 0.6, 0.2, points=51).as_dict()
    assert result["drawbar_pull_N"] < result["tractive_effort_N"]


def test_console_command_prints_exactly_one_json_object(tmp_path):
    # the installed console script, run outside the source tree (whose folder would shadow the
    # installed package on sys.path)
    script = str(Path(sys.executable).with_name("bunker-exudyn"))
    done = subprocess.run([script] + TRACTION, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.returncode == 0 and done.stderr == ""
    value, end = json.JSONDecoder().raw_decode(done.stdout)
    assert isinstance(value, dict) and done.stdout[end:].strip() == ""


def _with(argv, option, value):
    i = argv.index(option)
    return argv[:i + 1] + [value] + argv[i + 2:]


@pytest.mark.parametrize("argv,needle", [
    (_with(PLATE, "--soil", "no_such_soil"), "--soil"),
    (_with(PLATE, "--soil", "missing/soil.toml"), "--soil"),
    (_with(PLATE, "--load-N", "-900"), "--load-N must be in (0, inf)"),
    (_with(PLATE, "--load-N", "heavy"), "--load-N must be a number"),
    (_with(PLATE, "--width-m", "0"), "--width-m must be in [0.001, 10]"),
    (_with(PLATE, "--length-m", "inf"), "--length-m"),
    (_with(TRACTION, "--slip", "1.5"), "--slip must be in [0, 1]"),
    (_with(TRACTION, "--slip", "-0.1"), "--slip must be in [0, 1]"),
    (TRACTION[:-2], "--slip"),
    (PLATE + ["--points", "1"], "--points must be in [2, "),
    (PLATE + ["--points", "2.5"], "--points must be an integer"),
    (_with(_with(PLATE, "--soil", "snow_us"), "--load-N", "1e5"), "--load-N: 100000 N sinks"),
    (["rig", "shear-box"], "invalid choice"),
    (["rig"], "rig"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = _run(argv, capsys)
    assert code == 2 and out == ""
    err = err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert needle in err, err


def test_plate_cycle_and_passes_on_a_soil_with_memory(capsys):
    """``plate-sinkage --then-N`` and ``passes`` print the memory rigs' results; an elastic soil is
    refused with one line naming --soil (exit 2)."""
    soil = ["--soil", "sandy_loam_paper_plastic", "--width-m", "0.15"]
    code, out, _ = _run(["rig", "plate-sinkage", *soil, "--length-m", "0.5", "--load-N", "2000", "--points", "21",
                         "--then-N", "600", "2000"], capsys)
    assert code == 0
    expected = rig_memory.plate_cycle("sandy_loam_paper_plastic", (2000.0, 600.0, 2000.0), 0.15, 0.5, points=21).as_dict()
    assert json.loads(out) == json.loads(json.dumps(expected))
    code, out, _ = _run(["rig", "passes", *soil, "--length-m", "0.3", "--load-N", "800", "--travel-m", "0.2",
                         "--step-m", "0.01"], capsys)
    assert code == 0
    passes = json.loads(out)
    assert passes["rig"] == "track_passes" and len(passes["rut_depth_m"]) == 2
    code, out, err = _run(["rig", "passes", "--soil", "sandy_loam_paper", "--width-m", "0.15", "--length-m", "0.3",
                           "--load-N", "800"], capsys)
    assert code == 2 and out == "" and err.startswith("error: --soil: sandy_loam_paper has no unloading")
    assert len(err.strip().splitlines()) == 1


def test_grouser_thrust_prints_the_rig_result(capsys):
    code, out, err = _run(["rig", "grouser-thrust", "--soil", "sandy_loam_michigan", "--profile", "physical"], capsys)
    assert code == 0 and err == ""
    result = json.loads(out)
    assert result["rig"] == "grouser_thrust" and result["grouser_traction"] == "tip_plane"
    assert result["elements_per_track"] == 76 and result["run_elements"] == 20
    assert result["thrust_N"] <= result["mohr_coulomb_capacity_N"]
    assert result["thrust_N"] == pytest.approx(result["closed_form_N"], rel=0.05)


@pytest.mark.parametrize("option, value", [("--slip", "0"), ("--load-N", "0"), ("--length-m", "9"),
                                           ("--elements", "10"), ("--profile", "nosuch")])
def test_grouser_thrust_refuses_bad_input_in_one_line(option, value, capsys):
    code, out, err = _run(["rig", "grouser-thrust", "--soil", "sandy_loam_paper", option, value], capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and option in err
