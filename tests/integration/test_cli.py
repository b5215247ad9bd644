"""The command line: a short run writes its files; bad input exits 2 with one line."""
from __future__ import annotations

import json

import h5py
import pytest

from bunker_exudyn.cli import main


def test_rest_run_writes_result_and_plots(tmp_path, capsys):
    out = tmp_path / "rest"
    code = main(["run", "rest", "--out", str(out), "--duration", "0.05", "--settle-s", "0.05", "--elements", "40", "--quiet"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "completed"
    with h5py.File(out / "result.h5") as f:
        for name in ("time_s", "chassis/position_m", "chassis/rpy_rad", "chassis/velocity_m_per_s",
                     "chassis/angular_velocity_rad_per_s", "ground/normal_force_N",
                     "inputs/sprocket_speed_right_rad_per_s", "left/sprocket_speed_rad_per_s",
                     "track_left/element_ground_force_N"):
            assert name in f, name
        assert f["chassis/position_m"].shape[1] == 3
        assert f.attrs["status"] == "completed"
        assert len(f.attrs["vehicle_parameters_sha256"]) == 64
    for png in ("manoeuvre.png", "ground_reaction.png", "sprocket_speeds.png"):
        assert (out / png).stat().st_size > 1000


@pytest.mark.parametrize("argv,needle", [
    (["run", "nosuch", "--out", "x"], "invalid choice"),
    (["run", "rest"], "--out"),
    (["run", "rest", "--out", "x", "--elements", "five"], "--elements"),
    (["run", "rest", "--out", "x", "--duration", "-1"], "--duration"),
    (["run", "rest", "--out", "x", "--terrain", "no_such_soil"], "no_such_soil"),
    (["run", "step-steer", "--out", "x", "--inputs", "missing.mat"], "missing.mat"),
    (["run", "rest", "--out", "x", "--params", "missing.toml"], "missing.toml"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, needle):
    argv = [a if a != "x" else str(tmp_path / "x") for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert needle in err


def test_bad_inputs_file_names_field(tmp_path, capsys):
    bad = tmp_path / "speeds.csv"
    bad.write_text("time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n0.1,nan,1\n")
    assert main(["run", "step-steer", "--out", str(tmp_path / "o"), "--inputs", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "speeds.csv" in err and "right_rad_per_s" in err


def test_run_stopped_early_keeps_its_results(tmp_path, capsys):
    """A run stopped before its end (here by the wall-time limit, during settling) writes every
    sample it computed, records the reason, and exits 1."""
    out = tmp_path / "stopped"
    code = main(["run", "rest", "--out", str(out), "--elements", "40", "--settle-s", "0.5", "--max-wall-s", "3", "--quiet"])
    assert code == 1
    assert "diverged at t = " in capsys.readouterr().err
    with h5py.File(out / "result.h5") as f:
        assert f.attrs["status"].startswith("diverged at t = ")
        assert "wall-time limit" in f.attrs["status"]
        t = f["time_s"][()]
        assert len(t) > 0 and t[0] < 0.0  # settling samples kept, at negative result time


def test_set_a_soil_field_on_the_command_line(tmp_path, capsys):
    """Issue 32: ``--set soil.<field>=value`` changes the terrain's soil; the result records the
    soil's numbers (attribute ``soil_parameters``); a field the soil lacks exits 2 in one line."""
    out = tmp_path / "run"
    assert main(["run", "rest", "--terrain", "sandy_loam_paper", "--set", "soil.k_phi_N_per_m_n2=2.0e6",
                 "--duration", "0.05", "--settle-s", "0.05", "--out", str(out), "--quiet"]) == 0
    with h5py.File(out / "result.h5") as f:
        soils = json.loads(f.attrs["soil_parameters"])
    assert soils["sandy_loam_paper"]["k_phi_N_per_m_n2"] == 2.0e6
    assert soils["sandy_loam_paper"]["k_c_N_per_m_n1"] == 52530.0  # the others are the soil file's
    capsys.readouterr()
    assert main(["run", "rest", "--terrain", "sandy_loam_paper", "--set", "soil.kphi=1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "soil.kphi: not a soil field" in err and "\n" not in err
