"""The vehicle on a soil with memory (issue 17): ruts at rest, a second pass, the extra motion
resistance, and the terrain maps of the result.

Independent truths: Wong's repetitive-loading law at every node the track left (the rut is the
deepest sinkage less the rebound p_u / k_u of the peak static pressure the track put there, and
the deepest sinkage is Bekker's of that pressure), a second pass over compacted ground sinks less
than the first, and a soil that keeps its ruts returns no energy behind the track (more drive
power than on the same soil without memory).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.physics.element_contact import soil_constants
from bunker_exudyn.physics.soil_memory import MemorySettings
from bunker_exudyn.simulation.study import Study, StudyError, straight_inputs

PLASTIC = load_soil("sandy_loam_paper_plastic")
SC = soil_constants(PLASTIC, 0.15)


def _study(params, soil, memory: MemorySettings = MemorySettings()) -> Study:
    return Study("straight", params, FlatTerrain(soil), straight_inputs(10.0, 0.8, start_s=0.1), duration_s=0.8,
                 elements_per_track=40, settle_s=0.4, soil_memory=memory)


@pytest.fixture(scope="module")
def runs(params, tmp_path_factory):
    first = _study(params, PLASTIC, MemorySettings(snapshot_times_s=(0.4,))).run()
    path = tmp_path_factory.mktemp("memory") / "pass1.h5"
    first.to_hdf5(path)
    second = _study(params, PLASTIC, MemorySettings(initial_state=str(path))).run()
    elastic = _study(params, load_soil("sandy_loam_paper")).run()
    return first, second, elastic, path


def _left_behind(result) -> np.ndarray:
    """Nodes the track loaded and has left (no point of either track over them at the end)."""
    x, y = np.meshgrid(result["terrain/x_m"], result["terrain/y_m"])
    free = result["terrain/max_soil_sinkage_m"] > 0.0
    for side in ("left", "right"):
        pts = result[f"track_{side}/point_position_m"][-1].reshape(-1, 3)
        low = pts[pts[:, 2] < np.median(pts[:, 2])]  # the ground run
        under = (x >= low[:, 0].min() - 0.02) & (np.abs(y - np.median(low[:, 1])) < 0.1)
        free &= ~under
    return free


def test_the_rut_at_rest_is_wongs_permanent_sinkage_of_the_pressure_under_the_track(runs) -> None:
    """Tolerance 10 % (the issue's) on the mean over the nodes left behind; measured below 1e-6
    per node (sinkage and pressure come from the same split at the node)."""
    first = runs[0]
    assert first.completed, first.status
    left = _left_behind(first)
    assert left.sum() > 100
    peak = first["terrain/peak_pressure_per_pass_Pa"].max(axis=0)[left]
    deepest = (peak / SC.k_soil) ** (1.0 / SC.n)
    predicted = deepest - peak / SC.k0_unloading
    rut = first["terrain/permanent_sinkage_m"][left]
    assert rut.mean() == pytest.approx(predicted.mean(), rel=0.10)
    np.testing.assert_allclose(rut, predicted, rtol=1e-6, atol=1e-9)
    assert 0.005 < rut.mean() < 0.05  # centimetres of rut, and far more than the 0.1 mm rebound
    np.testing.assert_allclose(first["terrain/height_m"], -first["terrain/permanent_sinkage_m"])


def test_a_second_pass_sinks_less_than_the_first(runs) -> None:
    first, second, _, path = runs
    assert second.completed, second.status
    assert second.attributes["soil_memory"]["initial_state"] == str(path)
    x1, y1 = first["terrain/x_m"], first["terrain/y_m"]
    x2, y2 = second["terrain/x_m"], second["terrain/y_m"]
    i, j = np.searchsorted(x2, x1[0] - 1e-9), np.searchsorted(y2, y1[0] - 1e-9)
    after = second["terrain/permanent_sinkage_m"][j:j + y1.size, i:i + x1.size]
    rut = first["terrain/permanent_sinkage_m"]
    loaded = rut > 0.0
    assert np.all(after[loaded] >= rut[loaded] - 1e-12)  # ruts only deepen
    assert 0.0 < (after - rut)[loaded].mean() < rut[loaded].mean()
    passes = second["terrain/passes"][j:j + y1.size, i:i + x1.size][loaded]
    # the same line again: nearly every node of the first rut is loaded a second time (a node
    # only a grouser or a belt edge touched may be missed when the belt lands a little apart)
    assert passes.max() == 2.0 and np.mean(passes == 2.0) > 0.8


def test_memory_costs_drive_power(runs) -> None:
    """N = 40, 10 rad/s: measured +8 % over the elastic sandy loam (N = 80: +3.9 % at 5 rad/s,
    +0.07 % at 10 rad/s, where the paper's soil damping already takes the elastic rebound;
    docs/soil_memory.md). Only the sign is asserted."""
    first, _, elastic, _ = runs
    window = first["time_s"] > 0.5
    plastic_power = first["energy/drive_power_W"][window].sum(axis=1).mean()
    elastic_power = elastic["energy/drive_power_W"][elastic["time_s"] > 0.5].sum(axis=1).mean()
    assert plastic_power > elastic_power
    assert "terrain/x_m" not in elastic.channels
    assert elastic.attributes["soil_memory"]["active"] is False


def test_a_terrain_state_from_another_terrain_is_refused(params, runs) -> None:
    path = runs[3]
    other = replace(PLASTIC, name="other_soil")
    with pytest.raises(StudyError, match="on soil 'other_soil'"):
        _study(params, other, MemorySettings(initial_state=str(path)))


def test_compaction_of_the_second_pass_reports_passes_ruts_and_the_accumulated_state(runs) -> None:
    """Per node: passes and the permanent rut (the result's maps); the risk of the second pass is
    judged against the precompression stress raised by the first pass's stress, so it cannot
    cover more ground than against the soil's own precompression stress."""
    from bunker_exudyn.studies.analysis.compaction import assess_compaction
    first, second = runs[0], runs[1]
    fresh = assess_compaction(second, depths_m=(0.1,), precompression_Pa=10e3)
    accumulated = assess_compaction(second, depths_m=(0.1,), precompression_Pa=10e3, previous=first)
    metrics = accumulated.metrics()
    assert metrics["max_passes"] == 2.0 and metrics["area_passed_twice_or_more_m2"] > 0.0
    assert metrics["permanent_rut_max_m"] == pytest.approx(second["terrain/permanent_sinkage_m"].max())
    rows = accumulated.ground.rows()
    assert {"passes", "permanent_rut_m", "peak_pressure_pass_2_Pa"} <= set(rows[0])
    assert accumulated.rut_note.startswith("rut depth = permanent")
    raised = accumulated.precompression_maps_Pa[0]
    assert raised.min() >= 10e3 and raised.max() > 10e3
    above = [a.depth_rows()[0]["area_above_precompression_m2"] for a in (fresh, accumulated)]
    assert above[1] <= above[0]
    assert accumulated.depth_rows()[0]["max_stress_ratio"] <= fresh.depth_rows()[0]["max_stress_ratio"]


def test_the_ground_is_kept_at_the_chosen_times_too(runs) -> None:
    """A snapshot at t = 0.4 s: the state of the step starting at or after it, on its own crop of
    the grid; ruts only deepen, so every node of the snapshot is at most as deep at the end."""
    first = runs[0]
    t = first["terrain/snapshot_time_s"]
    assert t.shape == (1,) and 0.4 <= t[0] < 0.4 + 2 * first.attributes["solver_settings"]["step_s"] + 1e-9
    x, y = first["terrain/snapshot_0/x_m"], first["terrain/snapshot_0/y_m"]
    early = first["terrain/snapshot_0/permanent_sinkage_m"]
    xe, ye = first["terrain/x_m"], first["terrain/y_m"]
    i, j = np.searchsorted(xe, x[0] - 1e-9), np.searchsorted(ye, y[0] - 1e-9)
    end = first["terrain/permanent_sinkage_m"][j:j + y.size, i:i + x.size]
    assert early.shape == end.shape and np.all(end >= early - 1e-12)
    assert (end > early + 1e-6).any()  # the vehicle went on pressing new ground


def test_cli_refuses_bad_memory_options_with_one_line(tmp_path, capsys) -> None:
    """Exit 2 and one line naming the option: a terrain state that is no result, --passes on an
    elastic soil or with tracking."""
    from bunker_exudyn.cli import main
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5")
    cases = [["run", "straight", "--terrain", "sandy_loam_paper_plastic", "--terrain-state", str(junk)],
             ["run", "straight", "--terrain", "sandy_loam_paper", "--passes", "2"],
             ["run", "tracking", "--terrain", "sandy_loam_paper_plastic", "--passes", "2"],
             ["run", "straight", "--terrain", "sandy_loam_paper_plastic", "--memory-cell-m", "0"]]
    for argv in cases:
        code = main(argv + ["--out", str(tmp_path / "out"), "--quiet"])
        err = capsys.readouterr().err.strip()
        assert code == 2, (argv, err)
        assert len(err.splitlines()) == 1 and err.startswith("error:"), err
        assert "must be a number" not in err, err  # the path option once had a number parser


def test_a_python_terrain_keeps_its_ruts_on_its_own_surface(params) -> None:
    """A terrain given by a Python function (no compiled surface, tangent planes per point): the
    maps' surface height is the function's height less the rut at every node."""
    from bunker_exudyn.params.terrain import AnalyticTerrain
    from bunker_exudyn.simulation.study import rest_inputs
    terrain = AnalyticTerrain(PLASTIC, lambda x, y: 0.2 + 0.01 * x, name="gentle_ramp")
    result = Study("rest", params, terrain, rest_inputs(0.1), duration_s=0.1, elements_per_track=40,
                   settle_s=0.3).run()
    assert result.completed, result.status
    x, y = np.meshgrid(result["terrain/x_m"], result["terrain/y_m"])
    np.testing.assert_allclose(result["terrain/height_m"], 0.2 + 0.01 * x - result["terrain/permanent_sinkage_m"],
                               rtol=0, atol=1e-12)
    assert result["terrain/permanent_sinkage_m"].max() > 0.001
