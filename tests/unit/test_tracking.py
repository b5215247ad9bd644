"""Tracking study pieces: path geometry against closed forms, the pure-pursuit law, and the
closed loop on the reduced model (fast); the CLI run: tests/integration/test_tracking_cli.py."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.studies.runs import tracking
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation


def test_lane_change_geometry():
    path = tracking.lane_change_path(lateral_offset_m=1.0, lead_m=2.0, change_m=3.0, tail_m=3.0)
    assert path.xy_m[0] == pytest.approx([0.0, 0.0]) and path.xy_m[-1] == pytest.approx([8.0, 1.0])
    # arc length of y = (1 - cos(pi (x-2)/3))/2 over the change, plus the straights (quadrature)
    change = quad(lambda x: math.hypot(1.0, 0.5 * math.pi / 3.0 * math.sin(math.pi * x / 3.0)), 0.0, 3.0)[0]
    assert path.length_m == pytest.approx(5.0 + change, rel=1e-5)
    assert path.start_pose() == pytest.approx((0.0, 0.0, 0.0))


def test_figure_eight_geometry_and_closest_point():
    a = 2.0
    path = tracking.figure_eight_path(half_width_m=a)
    exact = quad(lambda t: a * math.hypot(math.cos(t), math.cos(2 * t)), 0.0, 2 * math.pi, limit=200)[0]
    assert path.length_m == pytest.approx(exact, rel=1e-5)
    assert path.closed and path.start_pose()[2] == pytest.approx(math.pi / 4)
    # a point 0.1 m outside the right lobe's tip (2, 0): distance 0.1, arc length a quarter lap
    s, d, p = path.closest(np.array([2.1, 0.0]), s_hint_m=0.25 * path.length_m)
    assert d == pytest.approx(0.1, abs=1e-6) and p == pytest.approx([2.0, 0.0], abs=1e-6)
    assert s == pytest.approx(0.25 * path.length_m, rel=1e-3)
    # at the crossing the search window keeps the current lap position (no jump to the other branch)
    s0, _, _ = path.closest(np.array([0.0, 0.0]), s_hint_m=0.5 * path.length_m)
    assert s0 == pytest.approx(0.5 * path.length_m, rel=1e-3)


def test_pure_pursuit_law():
    ctrl = tracking.PurePursuit(speed_m_per_s=0.5, lookahead_m=1.0, max_omega_rad_per_s=10.0)
    path = tracking.Path2D.from_points("line", np.column_stack([np.linspace(0, 10, 1001), np.zeros(1001)]))
    # on the line, heading along it: no turn
    assert ctrl.command(path, np.array([1.0, 0.0]), 0.0, 1.0) == pytest.approx((0.5, 0.0))
    # 0.3 m to the left of the line, heading along it: goal at (2, 0), alpha = atan2(-0.3, 1)
    v, omega = ctrl.command(path, np.array([1.0, 0.3]), 0.0, 1.0)
    alpha = math.atan2(-0.3, 1.0)
    assert omega == pytest.approx(0.5 * 2.0 * math.sin(alpha) / math.hypot(1.0, 0.3))
    limited = tracking.PurePursuit(max_omega_rad_per_s=0.1).command(path, np.array([1.0, 0.3]), 0.0, 1.0)
    assert limited[1] == -0.1


@pytest.mark.parametrize("name, rms_limit_m", [("lane-change", 0.03), ("figure-eight", 0.08)])
def test_closed_loop_on_the_reduced_model_reaches_the_end(name, rms_limit_m):
    """Limits: pure pursuit cuts corners by about L_d^2 kappa / 2 (3.6 cm on the figure-eight's
    1 m^-1 lobes at L_d = 0.6 m), measured RMS 1.0 and 3.8 cm."""
    path = tracking.builtin_path(name)
    sim = ReducedSimulation(load_reduced_parameters("linoleum"), path.start_pose())
    outcome = tracking.track_path(sim, path, tracking.PurePursuit())
    s = outcome.summary
    assert s["status"] == "completed" and s["reached_path_end"]
    assert s["rms_cross_track_error_m"] < rms_limit_m
    assert s["simulated_s"] == pytest.approx(path.length_m / 0.5, rel=0.1)
    assert len(outcome.result["tracking/cross_track_error_m"]) == len(outcome.result["time_s"])


def test_tracking_run_checkpoints_while_it_drives(tmp_path, monkeypatch):
    """With a ~0 interval every control period writes the run so far (status ``running:
    checkpoint ...``) atomically; the file is readable and ends at the time of the last write."""
    from bunker_exudyn.io.results import Result
    statuses = []
    original = Result.to_hdf5

    def recording(self, target):
        statuses.append(self.status)
        return original(self, target)
    monkeypatch.setattr(Result, "to_hdf5", recording)
    path = tracking.builtin_path("lane-change")
    sim = ReducedSimulation(load_reduced_parameters("linoleum"), path.start_pose())
    target = tmp_path / "result.h5"
    tracking.track_path(sim, path, tracking.PurePursuit(), max_time_s=1.0, checkpoint_path=target,
                        checkpoint_every_s=1e-9)
    assert len(statuses) >= 40 and all(s.startswith("running: checkpoint at t = ") for s in statuses)
    last = Result.from_hdf5(target)
    assert last.status == statuses[-1] and last["time_s"][-1] == pytest.approx(1.0, abs=0.021)
