"""The check that a saved result loads as an xarray DataTree (issue 35), shared by the run and
the stepping-API tests."""
from __future__ import annotations

import numpy as np
import pytest


def loads_as_a_tree(path, back) -> None:
    """``bunker_exudyn.load`` (issue 35) on a saved file: every group with time series has the
    ``time_s`` coordinate, selects by time and tabulates; the values are the file's."""
    xr = pytest.importorskip("xarray", reason="the xarray extra is not installed")
    import bunker_exudyn as bx
    tree = bx.load(path)
    t = back["time_s"]
    for name in back.channels:
        group, _, leaf = name.rpartition("/")
        data = back[name]
        if not group or data.ndim == 0 or data.shape[0] != len(t):
            continue
        ds = tree[group].to_dataset()
        np.testing.assert_array_equal(ds[leaf].values, data)
        assert ds[leaf].dims[0] == "time_s"
        np.testing.assert_array_equal(ds[leaf].sel(time_s=t[-1]).values, data[-1])
        assert len(ds[leaf].to_dataframe()) == data.size
    assert isinstance(tree, xr.DataTree)
    frame = bx.to_dataframe(path, "chassis")
    np.testing.assert_array_equal(frame["chassis/position_x_m"].values, back["chassis/position_m"][:, 0])
