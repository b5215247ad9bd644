"""The report page (issue 35): a title that says what it holds, an overview naming each run's
study, terrain and folder, values with units and three significant digits, per-side values
labelled, the raw tables folded away."""
from __future__ import annotations

import re

import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.views.report import read_study_dir, write_report
from bunker_exudyn.studies.views.report_page import KEY_NUMBERS, quantity, report_title, significant
from report_runs import write_runs  # tests/report_runs.py


@pytest.mark.parametrize("value, text", [(1210.04, "1210"), (0.38542, "0.385"), (-21.109, "-21.1"), (0.0, "0"),
                                         (0.999996, "1.00"), (4.1e-5, "4.10e-05"), (2.5e6, "2.50e+06"),
                                         (float("nan"), "-")])
def test_significant_digits(value, text):
    assert significant(value) == text


def test_quantities_label_the_sides_and_keep_the_unit():
    assert quantity({"right": 491.03, "left": -21.109, "total": 469.921}, "W") == \
        "total 470 W (right 491 W, left -21.1 W)"
    assert quantity([304.12, -44.4], "W") == "right 304 W, left -44.4 W"  # a result from before issue 35
    assert quantity({"right": 0.28637, "left": -0.42901}, "%", 100.0) == "right 28.6 %, left -42.9 %"
    assert quantity(0.0166, "mm", 1000.0) == "16.6 mm" and quantity(None, "m") == "-" and quantity(True) == "yes"


def test_page_reads_as_a_report(tmp_path):
    dirs = write_runs(tmp_path / "runs")
    page = write_report(dirs, tmp_path / "runs" / "report.html").read_text()
    # the title says what the page holds
    assert "<h1>BUNKER PRO simulations compared with measurements: 3 runs (fig15, step-steer, pivot-turn)</h1>" in page
    # the overview names each run's study, profile, terrain and folder (relative to the report)
    overview = page[page.index('<table id="overview">'):]
    overview = overview[: overview.index("</table>")]
    rows = re.findall(r"<tr>(.*?)</tr>", overview)[1:]
    assert len(rows) == 3
    for row, (folder, study, profile, terrain) in zip(rows, [
            ("run_0_fig15", "fig15", "authors", "flat linoleum"),
            ("run_1_step-steer", "step-steer", "physical", "flat sandy_loam_paper"),
            ("run_2_pivot-turn", "pivot-turn", "physical", "flat sandy_loam_paper")]):
        for cell in (folder, study, profile, terrain):
            assert f"<td>{cell}</td>" in row, (cell, row)
    assert "1 of 2 signals in good agreement (TIC &lt; 0.3); worst vx TIC 0.45" in rows[0]
    assert ">470<" in rows[1] and "right 28.6, left -42.9" in rows[1]  # total drive power, slip in %
    assert "diverged at t = 1.2 s" in rows[2]
    # key numbers: units, three significant digits, sides labelled
    for text in ("0.385 m/s (no slip 0.469 m/s)", "total 470 W (right 491 W, left -21.1 W)",
                 "right 52.1 N m, left -12.7 N m", "16.6 mm", "-3.10 mm", "1.30 % of the drive work",
                 "right 304 W, left -44.4 W"):
        assert text in page, text
    assert "the steady window starts before the command&#x27;s last change" in page
    # where the drive work goes, largest first, tiny shares named below the table
    assert page.index(">terrain shear<") < page.index(">belt bushings<")
    assert "each below 0.05 %: bulldozing" in page
    # the raw tables are folded away, after the figures
    assert page.index("<details>") > page.index("<h3>Figures</h3>")
    assert page.count("<details>") == 3 and page.count("<img") == 4
    assert "rut depth" not in page  # a number the run does not have is left out, not shown as '-'


def test_title_kinds_and_the_title_option(tmp_path):
    dirs = write_runs(tmp_path)
    records = [read_study_dir(d) for d in dirs]
    assert report_title(records[1:]).startswith("BUNKER PRO simulation report: 2 runs (step-steer, pivot-turn)")
    assert report_title(records[:1]).startswith("BUNKER PRO validation report (the paper's studies, Sec. 3): 1 run")
    out = tmp_path / "r.html"
    assert main(["report", *map(str, dirs[1:]), "--out", str(out), "--title", "Grouser study <3>"]) == 0
    assert "<h1>Grouser study &lt;3&gt;</h1>" in out.read_text()


def test_every_key_number_has_a_unit_or_is_dimensionless():
    dimensionless = {"cost of transport", "ends on top of the step", "ground reaction / weight, steady"}
    for key in KEY_NUMBERS:
        assert key.unit or key.label in dimensionless, key.label
