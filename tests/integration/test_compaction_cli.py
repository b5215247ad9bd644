"""``bunker-exudyn compaction``: files, one JSON summary on stdout, exit 2 with one line on bad input.

The input is a small synthetic result.h5 (two tracks of uniform pressure driving along x),
written with ``Result.to_hdf5``; no Exudyn run.
"""
from __future__ import annotations

import csv
import json
import subprocess
from pathlib import Path
import sys

import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.io.results import Result
from bunker_exudyn.studies.analysis.compaction import result_from_patches

PRESSURE_PA = 30e3


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    """Two 0.6 x 0.15 m tracks, 10 elements x 2 points, 30 kPa, 0.5 m/s for 0.3 s."""
    t = np.arange(31) * 0.01
    along = (np.arange(10) + 0.5) * 0.06
    tracks = {}
    for side, y0 in (("left", 0.25), ("right", -0.4)):
        x, y = np.meshgrid(along, y0 + np.array([0.0375, 0.1125]), indexing="ij")
        xy = np.stack([x, y], axis=-1)[None] + np.array([1.0, 0.0]) * 0.5 * t[:, None, None, None]
        tracks[side] = {"xy_m": xy, "pressure_Pa": np.full(xy.shape[:3], PRESSURE_PA),
                        "area_m2": np.full((10, 2), 0.06 * 0.075), "soil_sinkage_m": np.full(xy.shape[:3], 0.01)}
    path = tmp_path_factory.mktemp("compaction") / "result.h5"
    result_from_patches(t, tracks, path_m=np.stack([0.3 + 0.5 * t, 0.0 * t], axis=1)).to_hdf5(path)
    return path


def _run(argv, capsys):
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_writes_plots_and_tables_and_prints_the_summary(result_file, tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, err = _run(["compaction", result_file, "--out", out, "--precompression-kPa", "10",
                              "--depths-m", "0.1", "0.3"], capsys)
    assert code == 0
    summary = json.loads(stdout)
    # the verdict, one line per depth on stderr (issue 35), from the rows of the summary
    verdict = err.strip().splitlines()
    assert len(verdict) == 2 and summary["verdict"] == [line.removeprefix("compaction ") for line in verdict]
    top = summary["depths"][0]
    want = "high" if top["max_stress_ratio"] >= 1.0 else "moderate" if top["max_stress_ratio"] >= 0.5 else "low"
    assert verdict[0].startswith(f"compaction at 0.1 m: peak vertical stress {1e-3 * top['max_vertical_stress_Pa']:.1f} kPa")
    assert f"x the precompression stress 10 kPa: {want} risk" in verdict[0]
    assert {"result", "xi", "depths_m", "precompression_Pa", "cell_m", "samples", "metrics", "depths",
            "risk_classes", "rut_depth_note", "files"} <= set(summary)
    assert summary["xi"] == 5.0 and summary["depths_m"] == [0.1, 0.3] and summary["precompression_Pa"] == 10e3
    m = summary["metrics"]
    assert m["peak_ground_pressure_Pa"] == pytest.approx(PRESSURE_PA) and m["max_soil_sinkage_m"] == pytest.approx(0.01)
    assert m["max_vertical_stress_Pa_at_100_mm"] > m["max_vertical_stress_Pa_at_300_mm"] > 0
    assert m["area_above_precompression_m2_at_100_mm"] > 0
    names = {"compaction_depths.csv", "rut_profile.csv", "footprint.png", "rut_profile.png", "stress_depth.png",
             "stress_maps.png", "risk_maps.png"}
    assert {p.name for p in out.iterdir()} == names and all((out / n).stat().st_size > 0 for n in names)
    rows = list(csv.DictReader((out / "compaction_depths.csv").open()))
    assert [float(r["depth_m"]) for r in rows] == [0.1, 0.3]
    assert float(rows[0]["max_vertical_stress_Pa"]) == pytest.approx(m["max_vertical_stress_Pa_at_100_mm"])
    assert "no plastic memory" in summary["rut_depth_note"]


def test_without_precompression_there_is_no_risk_map(result_file, tmp_path, capsys):
    code, stdout, _ = _run(["compaction", result_file, "--out", tmp_path, "--xi", "3", "--cell-m", "0.04",
                            "--every", "5"], capsys)
    summary = json.loads(stdout)
    assert code == 0 and summary["precompression_Pa"] is None and not (tmp_path / "risk_maps.png").exists()
    assert all(line.endswith("(no verdict: give --precompression-kPa)") for line in summary["verdict"])
    assert [r["time_stride"] for r in summary["depths"]] == [5, 5, 5, 5]
    assert not any(k.startswith("area_above") for k in summary["metrics"])


def test_console_command_prints_exactly_one_json_object(result_file, tmp_path):
    # the installed console script, run outside the source tree (whose folder would shadow the
    # installed package on sys.path)
    script = str(Path(sys.executable).with_name("bunker-exudyn"))
    done = subprocess.run([script, "compaction", str(result_file), "--out", str(tmp_path), "--depths-m", "0.2"],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.returncode == 0
    assert done.stderr == "compaction at 0.2 m: peak vertical stress " + done.stderr.split("stress ", 1)[1]
    assert done.stderr.strip().endswith("(no verdict: give --precompression-kPa)")  # the verdict only
    value, end = json.JSONDecoder().raw_decode(done.stdout)
    assert isinstance(value, dict) and done.stdout[end:].strip() == ""


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "notes.h5").write_text("not an HDF5 file\n")
    t = np.arange(3) * 0.01  # a run recorded without element fields: no contact-point channels
    Result({"time_s": t, "chassis/position_m": np.zeros((3, 3))}, {"status": "completed"}).to_hdf5(d / "bare.h5")
    (d / "taken").write_text("a file where --out wants a directory\n")
    return d


@pytest.mark.parametrize("argv,needle", [
    (["{bad}/missing.h5"], "missing.h5: no such result file"),
    (["{bad}/notes.h5"], "notes.h5: not an HDF5 result file"),
    (["{bad}/bare.h5"], "bare.h5: has no contact-point channels"),
    (["{good}", "--xi", "0"], "--xi must be in (0, 20]"),
    (["{good}", "--xi", "-5"], "--xi must be in (0, 20]"),
    (["{good}", "--xi", "five"], "--xi must be a number"),
    (["{good}", "--depths-m", "0.1", "-0.2"], "--depths-m must be in [0.01, 100]"),
    (["{good}", "--depths-m", "1e-9"], "--depths-m must be in [0.01, 100]"),
    (["{good}", "--depths-m", "0"], "--depths-m must be in [0.01, 100]"),
    (["{good}", "--cell-m", "0"], "--cell-m must be in (0, 1]"),
    (["{good}", "--precompression-kPa", "-50"], "--precompression-kPa must be in (0, "),
    (["{good}", "--every", "0"], "--every must be in [1, "),
    (["{good}", "--every", "2.5"], "--every must be an integer"),
])
def test_bad_input_exits_2_with_one_line(result_file, bad_files, tmp_path, capsys, argv, needle):
    args = [a.format(bad=bad_files, good=result_file) for a in argv]
    code, out, err = _run(["compaction"] + args + ["--out", tmp_path / "out"], capsys)
    assert code == 2 and out == ""
    err = err.strip()
    assert "\n" not in err and "Traceback" not in err and needle in err, err
    assert not (tmp_path / "out").exists()  # nothing written


@pytest.mark.parametrize("argv,needle", [
    (["compaction", "{good}"], "--out"),
    (["compaction", "{good}", "--out", "{bad}/taken"], "taken: --out must be a directory"),
])
def test_bad_output_exits_2_with_one_line(result_file, bad_files, capsys, argv, needle):
    code, out, err = _run([a.format(bad=bad_files, good=result_file) for a in argv], capsys)
    err = err.strip()
    assert code == 2 and out == "" and "\n" not in err and "Traceback" not in err and needle in err, err
