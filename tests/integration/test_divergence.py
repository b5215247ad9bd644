"""A run that diverges stops with a clear status and keeps every result up to that time.

The divergence is provoked honestly through the physics inputs: a terrain whose elevation is NaN
beyond x = 0.6 m, which the front of the belt reaches after about 0.1 s; the contact manager then
stops the run, naming the terrain and the point.
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.study import Study, straight_inputs
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import AnalyticTerrain


def test_diverging_run_keeps_its_results_and_says_why():
    terrain = AnalyticTerrain(load_soil("linoleum"), lambda x, y: 0.0 if x < 0.6 else math.nan,
                              lambda x, y: (0.0, 0.0), name="NaN beyond x = 0.6 m")
    study = Study("straight", load_vehicle(), terrain, straight_inputs(10.0, 1.0, start_s=0.0), 1.0, 40,
                  settle_s=0.02)
    result = study.run()
    assert not result.completed
    assert result.status.startswith("diverged at t = ")
    assert "'NaN beyond x = 0.6 m' has no finite height" in result.status, result.status
    t_stop = float(result.status.split("diverged at t = ")[1].split(" s")[0])
    assert 0.0 < t_stop < 1.0
    t = result["time_s"]
    assert len(t) > 2 and t[-1] <= t_stop + 1e-9  # everything up to the stop is kept
    assert np.all(np.isfinite(result["chassis/position_m"][:-1]))
