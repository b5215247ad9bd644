"""The five validation studies (paper Sec. 3) over a short horizon through ``bunker-exudyn validate``.

One ``validate`` call runs fig15 ... fig21 for 0.05 s after 0.05 s of settling with 40 elements per
track and the first command 0.01 s after the start (so every study is driven, not only standing),
compares fig15 and fig21 with small reference files, and writes the report. About 2-3 minutes on
a shared 2-core machine.
"""
from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.runs import validation
from figure_titles import recording_figure_titles, untitled  # tests/figure_titles.py

SHORT = ["--duration", "0.05", "--settle-s", "0.05", "--elements", "40", "--lead-in-s", "0.01", "--quiet"]


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    root = tmp_path_factory.mktemp("validate")
    refs = root / "refs"
    refs.mkdir()
    t = np.linspace(0.0, 0.05, 11)
    (refs / "fig21.csv").write_text("time_s,pitch_rate_deg_per_s,longitudinal_acceleration_g\n"
                                    + "".join(f"{x:.3f},0.0,{0.1 * x:.6f}\n" for x in t))
    (refs / "fig15.csv").write_text("time_s,yaw_deg,linear_velocity_m_per_s\n"
                                    + "".join(f"{x:.3f},-9.3,{x:.6f}\n" for x in t))
    out = root / "out"
    with recording_figure_titles() as figures:
        code = main(["validate", "--out", str(out), "--reference-dir", str(refs)] + SHORT)
    FIGURES.extend(figures)
    return code, out


FIGURES: list[tuple[str, str]] = []  # (file, title) of every figure the validation saved


def test_every_figure_of_the_validation_has_a_title(suite):
    """Issue 35: the five studies' figures (the case figures fig19 and fig21 too) all have titles."""
    assert len(FIGURES) >= 5 * 4
    assert not untitled(FIGURES), untitled(FIGURES)
    assert any("fig21.png" in name for name, _ in FIGURES) and any("fig19.png" in name for name, _ in FIGURES)


def test_validate_completes_all_five(suite, capsys):
    code, out = suite
    assert code == 0
    for name in validation.CASE_NAMES:
        summary = json.loads((out / name / "summary.json").read_text())
        assert summary["status"] == "completed", name
        assert summary["simulated_s"] == pytest.approx(0.05, abs=1e-6)


@pytest.mark.parametrize("name", validation.CASE_NAMES)
def test_each_study_writes_its_files(suite, name):
    _, out = suite
    d = out / name
    figures = {"manoeuvre.png", "sprocket_speeds.png", "ground_reaction.png"}
    figures |= {f"{fig}.png" for fig in validation.VALIDATION_CASES[name].figures}
    for png in figures:
        assert (d / png).stat().st_size > 1000, png
    with h5py.File(d / "result.h5") as f:
        assert f.attrs["study"] == name and f.attrs["status"] == "completed"
        assert f.attrs["elements_per_track"] == 40
        right = f["inputs/sprocket_speed_right_rad_per_s"][()]
        assert np.abs(right).max() > 1.0  # the command was applied (0.01 s after the start)


def test_fig21_climb_numbers_in_summary(suite):
    _, out = suite
    summary = json.loads((out / "fig21" / "summary.json").read_text())
    assert summary["ends_on_top"] is False  # 0.05 s: still on the floor, 1 m before the step
    # standing level on the rigid floor: a pitch of a fraction of a degree, and a penetration of
    # the grouser tips' rubber only (0.1 mm under the static load; 3 mm would mean a fall-through)
    assert abs(summary["peak_nose_up_pitch_deg"]) < 1.0
    assert 0.0 < summary["max_contact_penetration_m"] < 3e-3


def test_metrics_written_for_the_references(suite):
    _, out = suite
    for name, signals in (("fig21", {"pitch_rate", "longitudinal_acceleration"}),
                          ("fig15", {"yaw", "linear_velocity"})):
        doc = json.loads((out / name / "metrics.json").read_text())
        assert {row["signal"] for row in doc["signals"]} == signals
        assert (out / name / "metrics.csv").is_file()
    tic = {(name, row["signal"]): row["tic"] for name in ("fig15", "fig21")
           for row in json.loads((out / name / "metrics.json").read_text())["signals"]}
    # against a zero reference TIC = rms(sim) / (rms(sim) + 0) = 1 exactly, whatever the run did
    assert tic["fig21", "pitch_rate"] == pytest.approx(1.0, abs=1e-12)
    # the yaw reference (-9.3 deg at 11 times) against the run's yaw, by the definition of TIC
    # (Theil 1966): rms(sim - ref) / (rms(sim) + rms(ref)), the run interpolated to the reference
    # times inside the run's time range
    with h5py.File(out / "fig15" / "result.h5") as f:
        t, yaw = f["time_s"][()], np.degrees(f["chassis/rpy_rad"][()][:, 2])
    t_ref = np.linspace(0.0, 0.05, 11)
    t_ref = t_ref[(t_ref >= t[0]) & (t_ref <= t[-1])]  # the common time range
    sim = np.interp(t_ref, t, yaw)
    expected = np.sqrt(np.mean((sim + 9.3) ** 2)) / (np.sqrt(np.mean(sim ** 2)) + 9.3)
    assert tic["fig15", "yaw"] == pytest.approx(expected, rel=1e-6)
    # fig15 starts at yaw = -9.312 deg (docs/authors_model.md §9): the reference -9.3 deg agrees well
    yaw = next(r for r in json.loads((out / "fig15" / "metrics.json").read_text())["signals"] if r["signal"] == "yaw")
    assert yaw["good_agreement"] is True and yaw["paper_tic"] == 0.004


def test_report_covers_every_study(suite, tmp_path):
    _, out = suite
    text = (out / "report.html").read_text()
    for name in validation.CASE_NAMES:
        assert f". {name}</h2>" in text
    assert text.count("data:image/png;base64,") >= 5 * 3 + 3  # three plots each, fig19 twice, fig21 once
    assert "good agreement" in text
    # the report command over the same directories
    again = tmp_path / "again.html"
    assert main(["report"] + [str(out / n) for n in validation.CASE_NAMES] + ["--out", str(again)]) == 0
    assert again.stat().st_size > 10000
