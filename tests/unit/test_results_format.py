"""The result file describes itself: units from the channel names, frames of the
vector channels, and a named dimension scale on every axis (``time_s``, ``xyz``, ``side``,
``element``, ...), which xarray's h5netcdf engine reads as named dimensions (checked by hand with
xarray 2026.9 / h5netcdf 1.9, not a dependency)."""
from __future__ import annotations

import h5py
import numpy as np
import pytest

from bunker_exudyn.io.results import Result, channel_units


@pytest.mark.parametrize("name, unit", [("time_s", "s"), ("chassis/position_m", "m"), ("a/sprocket_torque_N_m", "N m"),
                                        ("imu/specific_force_m_per_s2", "m/s^2"), ("x/angular_velocity_rad_per_s", "rad/s"),
                                        ("track_left/point_pressure_Pa", "Pa"), ("energy/drive_power_W", "W"),
                                        ("energy/kinetic_J", "J"), ("energy_per_metre_J_per_m", "J/m"),
                                        ("no_unit", None)])
def test_units_come_from_the_longest_matching_suffix(name, unit):
    assert channel_units(name) == unit


def test_written_datasets_carry_units_frames_and_the_time_scale(tmp_path):
    n = 5
    channels = {"time_s": np.linspace(0.0, 0.04, n), "chassis/position_m": np.zeros((n, 3)),
                "chassis/velocity_vehicle_m_per_s": np.zeros((n, 3)), "energy/drive_work_J": np.zeros((n, 2)),
                "track_left/point_position_m": np.zeros((n, 4, 2, 3)), "track_left/element_pressure_Pa": np.zeros((n, 4))}
    path = Result(channels, {"status": "completed"}).to_hdf5(tmp_path / "r.h5")
    with h5py.File(path, "r") as f:
        assert f["chassis/position_m"].attrs["units"] == "m" and f["chassis/position_m"].attrs["frame"] == "world"
        assert f["chassis/velocity_vehicle_m_per_s"].attrs["frame"] == "vehicle"
        def dims(name):
            return [list(d.keys())[0] for d in f[name].dims]
        assert dims("track_left/point_position_m") == ["time_s", "element", "point", "xyz"]
        assert dims("energy/drive_work_J") == ["time_s", "side"]
        assert f["side"].attrs["long_name"] == "right, left"
        for name in channels:
            if name != "time_s":
                np.testing.assert_array_equal(f[name].dims[0][0][()], channels["time_s"])
    back = Result.from_hdf5(path)
    assert sorted(back.channels) == sorted(channels)  # the scale adds no datasets


def test_labelled_axes_say_the_kernels_order(tmp_path):
    from bunker_exudyn.io.results import AXIS_LABELS
    from bunker_exudyn.model.track_geometry import WHEEL_NAMES
    from bunker_exudyn.physics.belt import BUSHING_TERMS
    assert AXIS_LABELS["bushing_term"] == BUSHING_TERMS and AXIS_LABELS["wheel"] == WHEEL_NAMES
    n = 3
    channels = {"time_s": np.linspace(0.0, 0.02, n), "energy/dissipated_belt_bushings_viscous_J": np.zeros((n, 6))}
    path = Result(channels, {"status": "completed"}).to_hdf5(tmp_path / "r.h5")
    with h5py.File(path, "r") as f:
        dims = [list(d.keys())[0] for d in f["energy/dissipated_belt_bushings_viscous_J"].dims]
        assert dims == ["time_s", "bushing_term"]


def _synthetic(n: int = 4) -> Result:
    t = np.linspace(0.0, 0.03, n)
    return Result({"time_s": t, "chassis/position_m": np.column_stack([t, 2 * t, 3 * t]),
                   "energy/drive_work_J": np.column_stack([t, -t]), "ground/normal_force_N": 1765.8 + t,
                   "track_left/element_pressure_Pa": np.arange(n * 3.0).reshape(n, 3),
                   "track_left/point_position_m": np.zeros((n, 3, 2, 3))}, {"status": "completed", "study": "x"})


def test_csv_export_names_components_and_lists_what_it_cannot_hold(tmp_path):
    import pandas as pd
    from bunker_exudyn.io.results import export_csv
    done = export_csv(_synthetic(), tmp_path)
    series = pd.read_csv(tmp_path / "timeseries.csv")
    assert list(series.columns) == ["time_s", "chassis/position_x_m", "chassis/position_y_m", "chassis/position_z_m",
                                    "energy/drive_work_right_J", "energy/drive_work_left_J", "ground/normal_force_N"]
    np.testing.assert_allclose(series["energy/drive_work_left_J"], -series["time_s"])
    elements = pd.read_csv(tmp_path / "track_left__element_pressure_Pa.csv")
    assert list(elements.columns) == ["time_s", "element_0", "element_1", "element_2"]
    assert done["not_exported"] == ["track_left/point_position_m"]


def test_csv_export_keeps_one_row_every_k_samples(tmp_path):
    """``export --csv --every K`` (issue 35: it was silently ignored): every K-th sample from the
    first, in the time series and in the per-element files alike."""
    import pandas as pd
    from bunker_exudyn.io.results import export_csv
    r = _synthetic()
    export_csv(r, tmp_path, every=3)
    series = pd.read_csv(tmp_path / "timeseries.csv")
    np.testing.assert_allclose(series["time_s"], r["time_s"][::3])
    np.testing.assert_allclose(series["chassis/position_z_m"], r["chassis/position_m"][::3, 2])
    elements = pd.read_csv(tmp_path / "track_left__element_pressure_Pa.csv")
    np.testing.assert_allclose(elements["element_1"], r["track_left/element_pressure_Pa"][::3, 1])


def test_mat_export_round_trips_with_units(tmp_path):
    from scipy.io import loadmat
    from bunker_exudyn.io.results import export_mat
    r = _synthetic()
    mat = loadmat(export_mat(r, tmp_path / "r.mat"))
    np.testing.assert_array_equal(mat["chassis__position_m"], r["chassis/position_m"])
    assert mat["track_left__point_position_m"].shape == (4, 3, 2, 3)
    assert str(mat["units"]["energy__drive_work_J"][0, 0][0]) == "J"
