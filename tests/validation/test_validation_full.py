"""Full-length validation studies (paper Sec. 3) and the issue's 'done when' criteria.

Marked ``full`` and excluded from the default run (setup.cfg): each study takes about an hour on
a 2-core machine (50-150 wall s per simulated s, 12-39 s simulated). Run with
``pytest -m full tests/validation``. Each study runs once (module cache); the files stay in
pytest's temporary directory. With ``BUNKER_FULL_RESULTS=DIR`` the criteria are checked on runs
already made (``DIR/fig15/result.h5`` ... from ``bunker-exudyn run figNN --out DIR/figNN``)
instead of running them again; a study without a completed result there is run.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from bunker_exudyn.io.results import Result
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies.runs import validation
from bunker_exudyn.studies.runs.registry import make_study, summarise, write_outputs

pytestmark = pytest.mark.full


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    cache: dict = {}

    made = os.environ.get("BUNKER_FULL_RESULTS")

    def get(name: str):
        if name not in cache:
            study = make_study(name)
            path = Path(made or "/nonexistent") / name / "result.h5"
            result = Result.from_hdf5(path) if path.is_file() else None
            if result is None or not result.completed:
                result = study.run()
                write_outputs(study, result, summarise(study, result), tmp_path_factory.mktemp(name))
            cache[name] = (study, result, summarise(study, result))
        return cache[name]
    return get


@pytest.mark.parametrize("name", validation.CASE_NAMES)
def test_runs_to_completion_with_paper_defaults(runs, name):
    study, result, summary = runs(name)
    assert summary["status"] == "completed"
    assert result["time_s"][-1] == pytest.approx(validation.VALIDATION_CASES[name].duration_s, abs=0.011)


@pytest.mark.parametrize("name", ("fig15", "fig20"))
def test_step_steer_turns_slower_than_without_slip(runs, name):
    # skid steering needs slip, so the steady yaw rate lies between 0 and the no-slip value; the
    # forward speed cannot exceed the no-slip speed by more than the 2 % of the belt's polygon effect
    _, _, s = runs(name)
    assert 0.0 < s["steady_yaw_rate_rad_per_s"] < s["no_slip_yaw_rate_rad_per_s"]
    assert 0.0 < s["steady_forward_speed_m_per_s"] < 1.02 * s["no_slip_forward_speed_m_per_s"]


def test_pivot_turn_stays_in_place(runs):
    _, result, s = runs("fig18")
    assert 0.0 < s["steady_yaw_rate_rad_per_s"] < s["no_slip_yaw_rate_rad_per_s"]
    assert abs(s["steady_forward_speed_m_per_s"]) < 0.05  # V = 0 commanded
    xy = result["chassis/position_m"][:, :2]
    assert np.hypot(*(xy - xy[0]).T).max() < 0.3  # the paper's measured drift is about 0.1 m (Sec. 3.2.1)


def test_fig16_spiral_radius_shrinks(runs):
    _, _, s = runs("fig16")
    radii = list(s["path_radius_at_s"].values())
    assert all(r is not None and r > 0.0 for r in radii)
    during_ramp = radii[:4]  # 6, 9, 12, 15 s: omega ramps 0 -> 1 rad/s over 3.2-16.2 s
    assert all(a > b for a, b in zip(during_ramp, during_ramp[1:]))
    assert radii[0] > 2.0 * radii[-1]


def test_fig21_climbs_the_step_without_penetration(runs):
    _, result, s = runs("fig21")
    # a contact point passing through the step face would sink up to the step height (0.153 m)
    # below the surface; the rubber and penalty deflection on concrete is millimetres (measured
    # along the surface normal: at the face's steep transition the vertical sinkage of a point
    # 0.2 mm inside is centimetres, see validation.step_climb_summary)
    assert s["max_contact_penetration_m"] < 0.01
    assert s["ends_on_top"] is True
    assert s["com_height_gain_m"] == pytest.approx(0.153, abs=0.02)
    # the pitch rises (nose up = negative in REP 103) and returns to about zero on top
    assert s["peak_nose_up_pitch_deg"] > 5.0
    assert abs(s["final_pitch_deg"]) < 1.5
    t = result["time_s"]
    pitch = np.degrees(result["chassis/rpy_rad"][:, 1])
    assert np.abs(pitch[t > t[-1] - 1.0]).max() < 1.5


def test_fig21_physical_goes_at_most_5_mm_into_the_step(tmp_path):
    """Issue 31's bound for the physical profile at the paper's N = 80: the deepest contact point
    at most 5 mm inside the concrete along the nearest-surface distance, anywhere in the run (the
    face and the landings on the plateau), and the robot still climbs. Measured 2026-12-24: 4.33 mm
    (the landing at t = 6.53 s; 3.01 mm within 2 cm of the edge); with the free rubber column
    (``rubber_compression = "unconfined"``) 5.3 mm."""
    study = make_study("fig21", RunOptions(profile="physical"))
    result = study.run()
    s = summarise(study, result)
    assert s["status"] == "completed"
    assert s["max_contact_penetration_m"] <= 5e-3
    assert s["ends_on_top"] is True and s["com_height_gain_m"] == pytest.approx(0.153, abs=0.02)
