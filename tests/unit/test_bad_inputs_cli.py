"""Bad command-line input to every subcommand: exit code 2 and ONE line on stderr that
names the option or file and what is allowed; never a traceback, and never a simulation.

``bunker_exudyn.cli.main`` is called in-process. Every runner is replaced by one that fails the
test, so a case that got past validation cannot start a run.
"""
from __future__ import annotations

import json
from pathlib import Path

import h5py
import pytest

from bunker_exudyn import cli
from bunker_exudyn.params.vehicle import default_vehicle_path
from bunker_exudyn.studies.runs import identification, sweep
from bunker_exudyn.simulation import study as manoeuvres, stepping

DATA = default_vehicle_path().parents[1]


@pytest.fixture(autouse=True)
def no_runs(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("validation let a bad input through: a run was about to start")
    monkeypatch.setattr(manoeuvres.Study, "run", refuse)
    monkeypatch.setattr(sweep, "run_sweep", refuse)
    monkeypatch.setattr(sweep, "open_executor", refuse)
    monkeypatch.setattr(stepping.Simulation, "__init__", refuse)
    monkeypatch.setattr(identification, "fit_reduced_model", refuse)


@pytest.fixture()
def files(tmp_path: Path) -> dict[str, Path]:
    """Input files of the cases: {name: path} (a few bad ones, and plain files where folders belong)."""
    out: dict[str, Path] = {}

    def put(name: str, content: str | bytes) -> None:
        out[name] = tmp_path / name
        out[name].write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    put("file.txt", "a plain file\n")
    put("bad_vehicle.toml", default_vehicle_path().read_text().replace("mass_kg = { value = 149.4571417177305",
                                                                       "mass_kg = { value = -1.0", 1))
    put("bad_terrain.toml", 'schema_version = 1\ntype = "step"\nsoil = "concrete"\nsharpness_per_m = -1\n')
    put("bad_soil.toml", (DATA / "soils" / "concrete.toml").read_text().replace("n = 1.0", "n = -1.0", 1))
    put("bad_speeds.csv", "time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,0,nan\n")
    put("rpm_speeds.csv", "time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,600,600\n")
    put("bad_speeds.mat", b"MATLAB 5.0 MAT-file, but not really" + bytes(200))
    put("bad_ref.csv", "time_s,yaw_rad\n0,0\n0,1\n")
    put("unknown_ref.csv", "time_s,speed_kmh\n0,0\n1,1\n")
    put("bad_spec.toml", "schema_version = 1\nmetrics = [\"steady_yaw_rate\"]\n[base]\nstudy = \"drift\"\n")
    put("not_toml.toml", "schema_version = = 1\n")
    put("spec.toml", (DATA / "sweeps" / "example_grouser_height.toml").read_text())
    put("bad_reduced.toml", (DATA / "reduced" / "linoleum.toml").read_text().replace(
        "friction_coefficient = ", "friction_coefficient = -", 1))
    out["missing"] = tmp_path / "missing"
    empty_dir = tmp_path / "empty_dir"
    empty_dir.mkdir()
    out["empty_dir"] = empty_dir
    corrupt = tmp_path / "corrupt_run"
    corrupt.mkdir()
    (corrupt / "result.h5").write_text("not hdf5")
    out["corrupt_run"] = corrupt
    bad_metrics = tmp_path / "bad_metrics_run"
    bad_metrics.mkdir()
    with h5py.File(bad_metrics / "result.h5", "w") as f:
        f.attrs["study"] = "x"
    (bad_metrics / "metrics.json").write_text(json.dumps({"signals": [{"signal": "yaw", "tic": "low"}]}))
    out["bad_metrics_run"] = bad_metrics
    no_points = tmp_path / "no_points.h5"
    with h5py.File(no_points, "w") as f:
        f["time_s"] = [0.0, 0.01]
    out["no_points.h5"] = no_points
    bad_attr = tmp_path / "bad_attr.h5"
    with h5py.File(bad_attr, "w") as f:
        f["time_s"] = [0.0, 0.01]
        f.attrs["status"] = b"\xff\xfe"
    out["bad_attr.h5"] = bad_attr
    bad_ref_dir = tmp_path / "refs"
    bad_ref_dir.mkdir()
    (bad_ref_dir / "fig15.csv").write_text("time_s,yaw_rad\n0,0\n0,1\n")
    out["refs"] = bad_ref_dir
    return out


RIG = ["--load-N", "100", "--width-m", "0.1", "--length-m", "0.2"]

# (id, argv with {name} placeholders for files, fragments the one error line must contain)
CASES = {
    "top level": [
        ("no command", [], ["the following arguments are required: command"]),
        ("unknown command", ["fly"], ["invalid choice: 'fly'"]),
        ("unknown option alone", ["--bogus"], ["required: command"]),
    ],
    "run": [
        ("unknown study", ["run", "drift", "--out", "{missing}"], ["argument study", "invalid choice: 'drift'"]),
        ("missing --out", ["run", "rest"], ["required: --out"]),
        ("empty --out", ["run", "rest", "--out", ""], ["--out", "non-empty path"]),
        ("--out is a file", ["run", "rest", "--out", "{file.txt}"], ["--out", "file.txt", "is a file"]),
        ("--settle-cache is a file", ["run", "rest", "--out", "{missing}", "--settle-cache", "{file.txt}"],
         ["--settle-cache", "file.txt", "is a file"]),
        ("empty --settle-cache", ["run", "rest", "--out", "{missing}", "--settle-cache", ""],
         ["--settle-cache", "non-empty path"]),
        ("--out cannot be created", ["run", "rest", "--out", "{file.txt}/sub"], ["--out", "cannot write there"]),
        ("duration zero", ["run", "rest", "--out", "{missing}", "--duration", "0"], ["--duration", "(0, 3600]"]),
        ("duration nan", ["run", "rest", "--out", "{missing}", "--duration", "nan"], ["--duration", "(0, 3600]"]),
        ("duration text", ["run", "rest", "--out", "{missing}", "--duration", "long"], ["--duration", "a number"]),
        ("elements too few", ["run", "rest", "--out", "{missing}", "--elements", "10"], ["--elements", "[20, 1000]"]),
        ("elements float", ["run", "rest", "--out", "{missing}", "--elements", "80.5"], ["--elements", "an integer"]),
        ("sprocket speed nan", ["run", "straight", "--out", "{missing}", "--sprocket-speed-rad-per-s", "nan"],
         ["--sprocket-speed-rad-per-s", "[-60, 60]"]),
        ("sprocket speed in rpm", ["run", "straight", "--out", "{missing}", "--sprocket-speed-rad-per-s", "600"],
         ["--sprocket-speed-rad-per-s", "[-60, 60]"]),
        ("v inf", ["run", "step-steer", "--out", "{missing}", "--v-m-per-s", "inf"], ["--v-m-per-s", "[-5, 5]"]),
        ("v in km/h", ["run", "step-steer", "--out", "{missing}", "--v-m-per-s", "18"], ["--v-m-per-s", "[-5, 5]"]),
        ("omega nan", ["run", "pivot-turn", "--out", "{missing}", "--omega-rad-per-s", "nan"],
         ["--omega-rad-per-s", "[-10, 10]"]),
        ("omega in deg/s", ["run", "pivot-turn", "--out", "{missing}", "--omega-rad-per-s", "57"],
         ["--omega-rad-per-s", "[-10, 10]"]),
        ("v and omega too fast together", ["run", "step-steer", "--out", "{missing}", "--v-m-per-s", "4.9",
                                           "--omega-rad-per-s", "9"],
         ["--v-m-per-s 4.9 with --omega-rad-per-s 9", "|speed| <= 60 rad/s"]),
        ("unknown terrain", ["run", "rest", "--out", "{missing}", "--terrain", "nosuch"],
         ["--terrain nosuch: unknown terrain or soil (terrains: "]),
        ("terrain typo", ["run", "rest", "--out", "{missing}", "--terrain", "sandy_loam_papr"],
         ["--terrain sandy_loam_papr:", "did you mean 'sandy_loam_paper'"]),
        ("terrain file missing", ["run", "rest", "--out", "{missing}", "--terrain", "{missing}/t.toml"],
         ["--terrain", "t.toml", "cannot read terrain file"]),
        ("terrain file bad", ["run", "rest", "--out", "{missing}", "--terrain", "{bad_terrain.toml}"],
         ["--terrain", "bad_terrain.toml", "sharpness_per_m", "in (0, 1e+15]"]),
        ("terrain from a bad soil file", ["run", "rest", "--out", "{missing}", "--terrain", "{bad_soil.toml}"],
         ["--terrain", "bad_soil.toml", "'n'", "in (0, 10]"]),
        ("params missing", ["run", "rest", "--out", "{missing}", "--params", "{missing}/v.toml"],
         ["v.toml", "cannot read parameter file"]),
        ("params bad value", ["run", "rest", "--out", "{missing}", "--params", "{bad_vehicle.toml}"],
         ["bad_vehicle.toml", "chassis.mass_kg", "(0, 100000] kg"]),
        ("params not TOML", ["run", "rest", "--out", "{missing}", "--params", "{not_toml.toml}"],
         ["not_toml.toml", "not valid TOML"]),
        ("set without value", ["run", "rest", "--out", "{missing}", "--set", "belt.thickness_m"],
         ["--set 'belt.thickness_m'", "dotted.path=value"]),
        ("set out of range", ["run", "rest", "--out", "{missing}", "--set", "belt.thickness_m=-1"],
         ["belt.thickness_m", "(0, 0.5] m"]),
        ("set unknown key", ["run", "rest", "--out", "{missing}", "--set", "belt.thickness=0.01"],
         ["belt.thickness", "did you mean 'thickness_m'"]),
        ("set provenance", ["run", "rest", "--out", "{missing}", "--set", "sha256=\"0\""], ["sha256", "unknown key"]),
        ("set into a value", ["run", "rest", "--out", "{missing}", "--set", "belt.thickness_m.value=1"],
         ["belt.thickness_m", "is a value, not a table"]),
        ("inputs missing", ["run", "step-steer", "--out", "{missing}", "--inputs", "{missing}/s.csv"],
         ["s.csv", "file not found"]),
        ("inputs wrong suffix", ["run", "step-steer", "--out", "{missing}", "--inputs", "{file.txt}"],
         ["file.txt", "unsupported file suffix '.txt'"]),
        ("inputs nan", ["run", "step-steer", "--out", "{missing}", "--inputs", "{bad_speeds.csv}"],
         ["bad_speeds.csv", "'left_rad_per_s'", "finite"]),
        ("inputs in rpm", ["run", "step-steer", "--out", "{missing}", "--inputs", "{rpm_speeds.csv}"],
         ["rpm_speeds.csv", "|speed| <= 60 rad/s"]),
        ("inputs corrupt mat", ["run", "fig15", "--out", "{missing}", "--inputs", "{bad_speeds.mat}"],
         ["bad_speeds.mat", "not a readable MATLAB 5 file"]),
        ("reference non-increasing", ["run", "fig21", "--out", "{missing}", "--reference", "{bad_ref.csv}"],
         ["bad_ref.csv", "'time_s'", "strictly increasing"]),
        ("reference unknown unit", ["run", "rest", "--out", "{missing}", "--reference", "{unknown_ref.csv}"],
         ["unknown_ref.csv", "'speed_kmh'", "allowed: _s, _m"]),
        ("step zero", ["run", "rest", "--out", "{missing}", "--step-s", "0"], ["--step-s", "[1e-05, 0.01]"]),
        ("Newton tolerance of one", ["run", "rest", "--out", "{missing}", "--newton-tolerance", "1"],
         ["--newton-tolerance", "[1e-10, 0.01]"]),
        ("settle negative", ["run", "rest", "--out", "{missing}", "--settle-s", "-1"], ["--settle-s", "10]"]),
        ("max wall zero", ["run", "rest", "--out", "{missing}", "--max-wall-s", "0"], ["--max-wall-s", "(0, inf)"]),
        ("x nan", ["run", "rest", "--out", "{missing}", "--x-m", "nan"], ["--x-m", "[-10000, 10000]"]),
        ("yaw out of range", ["run", "rest", "--out", "{missing}", "--yaw-deg", "400"], ["--yaw-deg", "[-360, 360]"]),
        ("lead-in negative", ["run", "fig15", "--out", "{missing}", "--lead-in-s", "-1"], ["--lead-in-s", "[0, 3600]"]),
        ("unknown option", ["run", "rest", "--out", "{missing}", "--speed", "3"], ["unrecognized arguments: --speed"]),
    ],
    "rig": [
        ("no rig", ["rig"], ["required: rig"]),
        ("unknown rig", ["rig", "shear"], ["invalid choice: 'shear'"]),
        ("soil missing", ["rig", "plate-sinkage"] + RIG, ["required: --soil"]),
        ("unknown soil", ["rig", "plate-sinkage", "--soil", "nosuch"] + RIG,
         ["--soil nosuch: unknown soil (available: "]),
        ("terrain name for a soil", ["rig", "plate-sinkage", "--soil", "flat_linoleum"] + RIG,
         ["--soil flat_linoleum:", "did you mean 'linoleum'"]),
        ("bad soil file", ["rig", "plate-sinkage", "--soil", "{bad_soil.toml}"] + RIG,
         ["--soil", "bad_soil.toml", "'n'", "in (0, 10]"]),
        ("load zero", ["rig", "plate-sinkage", "--soil", "sandy_loam_paper", "--load-N", "0", "--width-m", "0.1",
                       "--length-m", "0.2"], ["--load-N", "(0, inf)"]),
        ("load nan", ["rig", "plate-sinkage", "--soil", "sandy_loam_paper", "--load-N", "nan", "--width-m", "0.1",
                      "--length-m", "0.2"], ["--load-N", "(0, inf)"]),
        ("load the soil cannot carry", ["rig", "plate-sinkage", "--soil", "sandy_loam_paper", "--load-N", "1e9",
                                        "--width-m", "0.1", "--length-m", "0.2"], ["--load-N", "allowed: (0, "]),
        ("width too large", ["rig", "plate-sinkage", "--soil", "linoleum", "--load-N", "100", "--width-m", "20",
                             "--length-m", "0.2"], ["--width-m", "[0.001, 10]"]),
        ("length negative", ["rig", "plate-sinkage", "--soil", "linoleum", "--load-N", "100", "--width-m", "0.1",
                             "--length-m", "-0.2"], ["--length-m", "[0.001, 10]"]),
        ("points one", ["rig", "plate-sinkage", "--soil", "linoleum", "--points", "1"] + RIG, ["--points", "[2, "]),
        ("slip above 1", ["rig", "traction", "--soil", "sandy_loam_paper", "--slip", "1.5"] + RIG,
         ["--slip", "[0, 1]"]),
        ("slip missing", ["rig", "traction", "--soil", "sandy_loam_paper"] + RIG, ["required: --slip"]),
        ("unknown option", ["rig", "plate-sinkage", "--soil", "linoleum", "--bogus"] + RIG,
         ["unrecognized arguments: --bogus"]),
    ],
    "compaction": [
        ("result missing", ["compaction", "{missing}/result.h5", "--out", "{missing}"],
         ["result.h5", "no such result file"]),
        ("result not HDF5", ["compaction", "{file.txt}", "--out", "{missing}"], ["file.txt", "not an HDF5 result file"]),
        ("result attribute not UTF-8", ["compaction", "{bad_attr.h5}", "--out", "{missing}"],
         ["bad_attr.h5", "has no contact-point channels"]),
        ("result without contact points", ["compaction", "{no_points.h5}", "--out", "{missing}"],
         ["no_points.h5", "has no contact-point channels"]),
        ("--out is a file", ["compaction", "{no_points.h5}", "--out", "{file.txt}"],
         ["file.txt", "--out must be a directory"]),
        ("xi nan", ["compaction", "{no_points.h5}", "--out", "{missing}", "--xi", "nan"], ["--xi", "(0, 20]"]),
        ("depth zero", ["compaction", "{no_points.h5}", "--out", "{missing}", "--depths-m", "0.1", "0"],
         ["--depths-m", "[0.01, 100]"]),
        ("precompression negative", ["compaction", "{no_points.h5}", "--out", "{missing}", "--precompression-kPa", "-5"],
         ["--precompression-kPa", "(0, 100000]"]),
        ("cell too large", ["compaction", "{no_points.h5}", "--out", "{missing}", "--cell-m", "2"], ["--cell-m", "(0, 1]"]),
        ("every zero", ["compaction", "{no_points.h5}", "--out", "{missing}", "--every", "0"], ["--every", "[1, "]),
    ],
    "sweep": [
        ("spec missing", ["sweep", "{missing}/s.toml", "--out", "{missing}"], ["s.toml: file: cannot read"]),
        ("spec not TOML", ["sweep", "{not_toml.toml}", "--out", "{missing}"], ["not_toml.toml: file: not valid TOML"]),
        ("spec bad study", ["sweep", "{bad_spec.toml}", "--out", "{missing}"],
         ["bad_spec.toml: [base] study:", "must be one of"]),
        ("--out is a file", ["sweep", "{spec.toml}", "--out", "{file.txt}"], ["--out", "file.txt", "is a file"]),
        ("workers negative", ["sweep", "{spec.toml}", "--out", "{missing}", "--workers", "-1"], ["--workers", "[0, 1024]"]),
        ("workers text", ["sweep", "{spec.toml}", "--out", "{missing}", "--workers", "many"],
         ["--workers", "an integer"]),
        ("missing --out", ["sweep", "{spec.toml}"], ["required: --out"]),
    ],
    "report": [
        ("no directory", ["report", "--out", "{missing}/r.html"], ["required: dirs"]),
        ("directory missing", ["report", "{missing}", "--out", "{missing}/r.html"], ["missing", "not a directory"]),
        ("no result.h5", ["report", "{empty_dir}", "--out", "{missing}/r.html"], ["empty_dir", "no result.h5"]),
        ("result.h5 not HDF5", ["report", "{corrupt_run}", "--out", "{missing}/r.html"],
         ["result.h5", "not a readable HDF5 result"]),
        ("metrics.json malformed", ["report", "{bad_metrics_run}", "--out", "{missing}/r.html"],
         ["metrics.json", "malformed"]),
        ("--out is a directory", ["report", "{corrupt_run}", "--out", "{empty_dir}"],
         ["--out", "empty_dir", "is a directory"]),
    ],
    "run tracking": [
        ("unknown path", ["run", "tracking", "--out", "{missing}", "--path", "circle"], ["--path", "invalid choice: 'circle'"]),
        ("unknown model", ["run", "tracking", "--out", "{missing}", "--model", "tiny"], ["--model", "invalid choice: 'tiny'"]),
        ("speed zero", ["run", "tracking", "--out", "{missing}", "--v-m-per-s", "0"], ["--v-m-per-s", "(0, 2]"]),
        ("speed too high", ["run", "tracking", "--out", "{missing}", "--v-m-per-s", "3"], ["--v-m-per-s", "(0, 2]"]),
        ("control period zero", ["run", "tracking", "--out", "{missing}", "--control-period-s", "0"],
         ["--control-period-s", "(0, 1]"]),
        ("look-ahead negative", ["run", "tracking", "--out", "{missing}", "--lookahead-m", "-1"],
         ["--lookahead-m", "(0, 10]"]),
        ("terrain unknown", ["run", "tracking", "--out", "{missing}", "--terrain", "nosuchsoil"], ["--terrain", "nosuchsoil"]),
        ("reduced params file missing", ["run", "tracking", "--out", "{missing}", "--model", "reduced",
                                         "--reduced-params", "{missing}/p.toml"], ["--reduced-params", "file not found"]),
        ("reduced params unknown name", ["run", "tracking", "--out", "{missing}", "--model", "reduced",
                                         "--reduced-params", "mud"], ["--reduced-params", "no built-in parameter set",
                                                                      "linoleum"]),
        ("reduced params for an unidentified terrain", ["run", "tracking", "--out", "{missing}", "--model", "reduced",
                                                        "--terrain", "snow_us"], ["--reduced-params", "snow_us"]),
        ("reduced params out of range", ["run", "tracking", "--out", "{missing}", "--model", "reduced",
                                         "--reduced-params", "{bad_reduced.toml}"],
         ["bad_reduced.toml", "friction_coefficient", "outside [0.001, 3]"]),
        ("--out is a file", ["run", "tracking", "--out", "{file.txt}"], ["--out", "file.txt", "is a file"]),
        ("the reduced model for another study", ["run", "step-steer", "--out", "{missing}", "--model", "reduced"],
         ["--model", "only for `run tracking`"]),
        ("a tracking option for another study", ["run", "rest", "--out", "{missing}", "--lookahead-m", "1",
                                                 "--path", "figure-eight"], ["--path, --lookahead-m", "only for"]),
        ("--settle-cache is a file", ["run", "tracking", "--out", "{missing}", "--settle-cache", "{file.txt}"],
         ["--settle-cache", "file.txt", "is a file"]),
    ],
    "identify": [
        ("missing --terrain", ["identify", "--out", "{missing}/p.toml"], ["required: --terrain"]),
        ("terrain unknown", ["identify", "--terrain", "nosuchsoil", "--out", "{missing}/p.toml"], ["--terrain", "nosuchsoil"]),
        ("--out is a directory", ["identify", "--terrain", "linoleum", "--out", "{empty_dir}"],
         ["--out", "is a directory"]),
        ("run file missing", ["identify", "--terrain", "linoleum", "--out", "{missing}/p.toml", "--runs", "{missing}/r.h5"],
         ["--runs", "file not found"]),
        ("run file not HDF5", ["identify", "--terrain", "linoleum", "--out", "{missing}/p.toml", "--runs",
                               "{corrupt_run}/result.h5"], ["--runs", "not a readable result file"]),
        ("validation file missing", ["identify", "--terrain", "linoleum", "--out", "{missing}/p.toml", "--runs",
                                     "{corrupt_run}/result.h5", "--validate", "{missing}/v.h5"],
         ["--validate", "file not found"]),
        ("elements too few", ["identify", "--terrain", "linoleum", "--out", "{missing}/p.toml", "--elements", "5"],
         ["--elements", "[20, 1000]"]),
    ],
    "validate": [
        ("missing --out", ["validate"], ["required: --out"]),
        ("--out is a file", ["validate", "--out", "{file.txt}"], ["--out", "file.txt", "is a file"]),
        ("--settle-cache is a file", ["validate", "--out", "{missing}", "--settle-cache", "{file.txt}"],
         ["--settle-cache", "file.txt", "is a file"]),
        ("inputs dir missing", ["validate", "--out", "{missing}", "--inputs-dir", "{missing}/in"],
         ["--inputs-dir", "is not a directory"]),
        ("reference dir is a file", ["validate", "--out", "{missing}", "--reference-dir", "{file.txt}"],
         ["--reference-dir", "is not a directory"]),
        ("bad reference in the dir", ["validate", "--out", "{missing}", "--reference-dir", "{refs}", "--duration", "0.02",
                                      "--elements", "40", "--settle-s", "0.02", "--quiet"],
         ["fig15.csv", "strictly increasing"]),
        ("duration scale zero", ["validate", "--out", "{missing}", "--duration-scale", "0"],
         ["--duration-scale", "(0, 10]"]),
        ("elements too few", ["validate", "--out", "{missing}", "--elements", "5"], ["--elements", "[20, 1000]"]),
        ("max wall negative", ["validate", "--out", "{missing}", "--max-wall-s", "-1"], ["--max-wall-s", "(0, inf)"]),
    ],
}
ALL = [(command, *case) for command, cases in CASES.items() for case in cases]


@pytest.mark.parametrize("command, case_id, argv, fragments", ALL, ids=[f"{c[0]}: {c[1]}" for c in ALL])
def test_bad_cli_input(files, capsys, command: str, case_id: str, argv: list[str], fragments: list[str]) -> None:
    def fill(text: str) -> str:
        for name, path in files.items():
            text = text.replace("{" + name + "}", str(path))
        return text
    argv, fragments = [fill(a) for a in argv], [fill(f) for f in fragments]
    code = cli.main(argv)
    captured = capsys.readouterr()
    err = captured.err
    assert code == cli.EXIT_BAD_INPUT, err
    assert "Traceback" not in err and "Traceback" not in captured.out
    assert err.endswith("\n") and err.count("\n") == 1, err  # exactly one line
    assert err.startswith("error: "), err
    for fragment in fragments:
        assert fragment in err, (fragment, err)
    assert not files["missing"].exists()  # nothing was written for a bad input


def test_help_exits_cleanly(capsys) -> None:
    for argv in (["--help"], ["run", "--help"], ["rig", "traction", "--help"]):
        with pytest.raises(SystemExit) as info:
            cli.main(argv)
        assert info.value.code == 0
        assert "usage:" in capsys.readouterr().out


def test_progress_reports_settling_and_excludes_it_from_the_time_left(capsys) -> None:
    """Settling (negative study time) is reported; the estimate of the time left uses the rate
    since the settling ended: 180 s of settling, then 1 s of study time per 10 s of wall time,
    at t = 2 of 10 s: 80 s left (not (180 + 20) / 2 x 8 = 800 s)."""
    show = cli.progress_printer(10.0, quiet=False)
    show(-0.3, 0.0)
    show(0.0, 180.0)
    show(2.0, 200.0)
    err = capsys.readouterr().err.splitlines()
    assert "settling" in err[0]
    assert err[-1].endswith("~    80 s left"), err[-1]


def test_values_that_cannot_work_are_refused_before_a_model_is_built(capsys) -> None:
    """Issue 18, class 5: a step of 1e-12 s (built the model, then diverged), a 5000-digit
    integer in --set (internal error), and a lead-in that makes the run longer than its
    3600 s limit each give one line and exit 2; the Python API refuses the same values."""
    import dataclasses

    from bunker_exudyn.params.vehicle import load_vehicle
    from bunker_exudyn.simulation.solver import SolverSettings
    from bunker_exudyn.simulation.study import Study, StudyError, straight_inputs
    from bunker_exudyn.params.terrain_files import load_terrain
    for argv, fragment in ((["run", "straight", "--out", "/nonexistent/x", "--step-s", "1e-12"], "--step-s must be in"),
                           (["run", "straight", "--out", "/nonexistent/x", "--set", "belt.thickness_m=" + "9" * 5000],
                            "too many digits"),
                           (["run", "step-steer", "--out", "/nonexistent/x", "--duration", "3600", "--settle-s", "1"],
                            "3600 s a run may last"),
                           (["run", "fig15", "--out", "/nonexistent/x", "--lead-in-s", "3600"], "duration_s must be")):
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and fragment in err, err
    with pytest.raises(ValueError, match="step_s must be a number"):
        dataclasses.replace(SolverSettings(), step_s=-1e-3)
    with pytest.raises(ValueError, match="max_newton_iterations"):
        dataclasses.replace(SolverSettings(), max_newton_iterations=True)
    for bad in ({"settle_s": -0.1}, {"duration_s": True}, {"elements_per_track": 8.5}):
        arguments = {"duration_s": 1.0, **bad}
        with pytest.raises(StudyError):
            Study("s", load_vehicle(), load_terrain("linoleum"), straight_inputs(1.0, 1.0), **arguments)


def test_numbers_in_files_are_numbers(tmp_path) -> None:
    """Issue 18, class 5: a CSV cell ``1_0`` is not read as 10 (Python's float() accepts the
    digit separator), in recorded inputs and in reference files; a boolean .npy grid is not read
    as heights."""
    import numpy as np

    from bunker_exudyn.schema import InputError
    from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
    from bunker_exudyn.studies.analysis.agreement import ReferenceFileError, load_reference_csv
    from bunker_exudyn.params.terrain import TerrainError
    from bunker_exudyn.params.terrain_files import load_terrain
    inputs = tmp_path / "speeds.csv"
    inputs.write_text("time_s,right_rad_per_s,left_rad_per_s\n0,1_0,10\n1,10,10\n")
    with pytest.raises(InputError, match="1_0"):
        SprocketSpeedProfile.from_csv(inputs)
    reference = tmp_path / "ref.csv"
    reference.write_text("time_s,yaw_rate_rad_per_s\n0,1_0\n1,1\n")
    with pytest.raises(ReferenceFileError, match="1_0"):
        load_reference_csv(reference)
    np.save(tmp_path / "heights.npy", np.ones((7, 9), dtype=bool))
    (tmp_path / "grid.toml").write_text(
        'schema_version = 1\ntype = "grid"\nname = "g"\nheights = "heights.npy"\n'
        'x_m = { start = -1.0, step = 0.5, count = 9 }\ny_m = { start = -1.5, step = 0.5, count = 7 }\n'
        'soil = "sandy_loam_paper"\n')
    with pytest.raises(TerrainError, match="bool, not real numbers"):
        load_terrain(tmp_path / "grid.toml")


def test_terrain_state_takes_a_result_path(tmp_path):
    """``--terrain-state RESULT.h5`` (docs/soil_memory.md) is a path option: the parser keeps
    the file name (it once ran it through a number parser and refused every value)."""
    state = tmp_path / "day1" / "result.h5"
    state.parent.mkdir()
    state.write_bytes(b"x")
    args = cli.build_parser().parse_args(["run", "straight", "--out", str(tmp_path / "o"), "--terrain-state",
                                          str(state)])
    assert args.terrain_state == str(state)
