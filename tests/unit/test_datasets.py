"""A result as xarray and pandas objects (src/bunker_exudyn/io/datasets.py, issue 35): every
time-series group has the ``time_s`` coordinate, so ``sel(time_s=...)`` and ``to_dataframe()``
work on it; the named axes carry their labels, the variables their units and frames; terrain maps
lie over their node coordinates. Independent truth: the channels the file was written from."""
from __future__ import annotations

import sys

import numpy as np
import pytest

import bunker_exudyn as bx
from bunker_exudyn.io.results import Result

xr = pytest.importorskip("xarray", reason="the xarray extra is not installed (pip install 'bunker-exudyn[xarray]')")


def _result(n: int = 5) -> Result:
    t = np.linspace(0.0, 0.04, n)
    x, y = np.array([0.0, 0.05, 0.1]), np.array([-0.05, 0.0])
    return Result({"time_s": t, "chassis/position_m": np.column_stack([t, 2 * t, 3 * t]),
                   "chassis/rpy_rad": np.zeros((n, 3)), "energy/drive_power_W": np.column_stack([t, -t]),
                   "energy/dissipated_belt_bushings_viscous_J": np.outer(t, np.arange(6.0)),
                   "track_left/wheel_position_m": np.ones((n, 8, 3)),
                   "track_left/point_pressure_Pa": np.arange(n * 3 * 2.0).reshape(n, 3, 2),
                   "terrain/x_m": x, "terrain/y_m": y, "terrain/max_soil_sinkage_m": np.arange(6.0).reshape(2, 3),
                   "terrain/peak_pressure_per_pass_Pa": np.zeros((4, 2, 3)),
                   "terrain/snapshot_time_s": np.array([0.02]),
                   "terrain/snapshot_0/x_m": x, "terrain/snapshot_0/y_m": y,
                   "terrain/snapshot_0/max_soil_sinkage_m": np.ones((2, 3))},
                  {"status": "completed", "study": "x", "summary": {"a": 1}})


def test_load_gives_a_tree_over_time_with_labelled_axes(tmp_path):
    r = _result()
    tree = bx.load(r.to_hdf5(tmp_path / "result.h5"))
    chassis = tree["chassis"].to_dataset()
    np.testing.assert_array_equal(chassis["time_s"], r["time_s"])
    assert chassis["position_m"].dims == ("time_s", "xyz") and list(chassis["xyz"].values) == ["x", "y", "z"]
    assert chassis["position_m"].attrs == {"units": "m", "frame": "world"}
    assert float(chassis["position_m"].sel(time_s=0.02, xyz="y")) == pytest.approx(0.04)
    assert list(chassis["rpy"].values) == ["roll", "pitch", "yaw"]
    energy = tree["energy"].to_dataset()
    assert float(energy["drive_power_W"].sel(time_s=0.04, side="left")) == pytest.approx(-0.04)
    assert float(energy["dissipated_belt_bushings_viscous_J"].sel(time_s=0.01, bushing_term="wrap_bending")) \
        == pytest.approx(0.04)
    wheels = tree["track_left"].to_dataset()["wheel_position_m"]
    assert wheels.dims == ("time_s", "wheel", "xyz") and wheels["wheel"].values[0] == "sprocket"
    assert tree["track_left"].to_dataset()["point_pressure_Pa"].dims == ("time_s", "element", "point")
    assert tree.attrs["status"] == "completed" and tree.attrs["summary"] == '{"a": 1}'
    for group in ("chassis", "energy", "track_left"):  # every time-series group tabulates
        frame = tree[group].to_dataset().to_dataframe()
        assert "time_s" in frame.index.names and len(frame) > 0


def test_terrain_maps_lie_over_their_node_coordinates(tmp_path):
    tree = bx.load(_result())
    terrain = tree["terrain"].to_dataset()
    z = terrain["max_soil_sinkage_m"]
    assert z.dims == ("y_m", "x_m") and float(z.sel(x_m=0.1, y_m=0.0)) == 5.0
    assert terrain["peak_pressure_per_pass_Pa"].dims == ("pass", "y_m", "x_m")
    assert tree["terrain/snapshot_0"].to_dataset()["max_soil_sinkage_m"].dims == ("y_m", "x_m")


def test_to_dataframe_has_one_named_column_per_component():
    r = _result()
    frame = bx.to_dataframe(r)
    assert frame.index.name == "time_s" and np.allclose(frame.index, r["time_s"])
    np.testing.assert_array_equal(frame["chassis/position_y_m"], 2 * r["time_s"])
    np.testing.assert_array_equal(frame["energy/drive_power_left_W"], -r["time_s"])
    assert "energy/dissipated_belt_bushings_viscous_J[torsion]" in frame
    assert "track_left/point_pressure_Pa" not in " ".join(frame.columns)  # three axes: load() has it
    chassis = bx.to_dataframe(r, "chassis")
    assert all(c.startswith("chassis/") for c in chassis.columns) and chassis.shape == (5, 6)
    with pytest.raises(KeyError, match="no time series in group 'nosuch'"):
        bx.to_dataframe(r, "nosuch")


def test_without_xarray_load_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match=r"pip install 'bunker-exudyn\[xarray\]'"):
        bx.load(_result())
