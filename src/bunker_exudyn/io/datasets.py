"""A result as xarray and pandas objects: :func:`load` and :func:`to_dataframe`.

:func:`load` gives an ``xarray.DataTree`` with one node per channel group (``chassis``,
``energy``, ``track_left``, ``terrain``, ``terrain/snapshot_0``, ...). Every time series is a
variable over the coordinate ``time_s`` [s] (the result's time: 0 where the manoeuvre starts, after
settling), so ``tree["chassis"].ds.sel(time_s=1.0, method="nearest")`` and
``tree["chassis"].to_dataset().to_dataframe()`` work on every time-series group. Its other axes
are named and labelled: ``xyz`` (x, y, z), ``rpy`` (roll, pitch, yaw), ``side`` (right, left),
``wheel`` (sprocket, idler_1, ...), ``bushing_term`` (axial, ..., inplane_bending), ``element`` and
``point`` (indices). Each variable carries ``units`` (from its name) and, for vectors, ``frame``
(ROS REP 103: world z up; vehicle x forward, y left, z up); the root carries the result's
attributes (provenance, status). The terrain maps of a soil with memory are variables over
``y_m`` and ``x_m`` (the grid's node positions [m]) and ``pass``.

xarray is an extra (``pip install 'bunker-exudyn[xarray]'``); :func:`to_dataframe` needs only
pandas. Both read the file through :meth:`~bunker_exudyn.io.results.Result.from_hdf5`, which
checks its layout first.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from bunker_exudyn.io.results import AXIS_LABELS, CHANNEL_FRAMES, Result, _axis_labels, _column_names, channel_units

#: The terrain maps' node axes: their coordinates are the channels of the same name.
MAP_AXES = ("y_m", "x_m")


def _as_result(source: str | Path | Result) -> Result:
    return source if isinstance(source, Result) else Result.from_hdf5(source)


def _split(name: str) -> tuple[str, str]:
    """(group, variable) of a channel name: ``chassis/position_m`` -> (``chassis``, ``position_m``)."""
    group, _, leaf = name.rpartition("/")
    return group, leaf


def _map_dims(shape: tuple[int, ...], sizes: dict[str, int]) -> list[str] | None:
    """Dimensions of a terrain map of ``shape`` on the grid of ``sizes`` (y_m, x_m), or None."""
    if len(shape) < 2 or shape[-2:] != (sizes.get("y_m"), sizes.get("x_m")):
        return None
    return (["pass"] if len(shape) == 3 else [f"axis{k}_{n}" for k, n in enumerate(shape[:-2])]) + list(MAP_AXES)


def _variable(name: str, data: np.ndarray, n_time: int, map_sizes: dict[str, int]) -> tuple[list[str], dict]:
    """Dimensions and attributes of channel ``name``."""
    attrs: dict[str, Any] = {}
    units = channel_units(name)
    if units:
        attrs["units"] = units
    if name in CHANNEL_FRAMES:
        attrs["frame"] = CHANNEL_FRAMES[name]
    _, leaf = _split(name)
    if data.ndim >= 1 and data.shape[0] == n_time and leaf not in MAP_AXES:
        return ["time_s", *_axis_labels(name, data.shape)], attrs
    if leaf in MAP_AXES and data.ndim == 1:
        return [leaf], attrs
    dims = _map_dims(data.shape, map_sizes)
    if dims is None:
        dims = [f"{leaf}_axis{k}" for k in range(data.ndim)]
    return dims, attrs


def _group_dataset(group: str, names: list[str], result: Result):
    """The xarray Dataset of one channel group."""
    import xarray as xr
    t = np.asarray(result["time_s"], dtype=float)
    map_sizes = {leaf: np.asarray(result[f"{group}/{leaf}"]).size for leaf in MAP_AXES
                 if f"{group}/{leaf}" in result.channels}
    variables, coords = {}, {}
    for name in names:
        data = np.asarray(result[name])
        dims, attrs = _variable(name, data, len(t), map_sizes)
        _, leaf = _split(name)
        if dims == [leaf]:  # a coordinate of the maps
            coords[leaf] = xr.Variable(dims, data, attrs)
            continue
        variables[leaf] = xr.Variable(dims, data, attrs)
        for dim, size in zip(dims, data.shape):
            if dim == "time_s":
                coords.setdefault("time_s", xr.Variable(["time_s"], t, {"units": "s", "long_name": "result time"}))
            elif dim in AXIS_LABELS and len(AXIS_LABELS[dim]) == size:
                coords.setdefault(dim, xr.Variable([dim], np.array(AXIS_LABELS[dim])))
    return xr.Dataset(variables, coords=coords)


def _attributes(result: Result) -> dict[str, Any]:
    """The result's attributes as netCDF-style values (numbers and strings; others as JSON)."""
    out = {}
    for key, value in result.attributes.items():
        if isinstance(value, (str, int, float, np.number)) and not isinstance(value, bool):
            out[key] = value
        else:
            out[key] = json.dumps(value, default=str)
    return out


def load(source: str | Path | Result):
    """The result file ``source`` (or a :class:`Result`) as an ``xarray.DataTree``: one node per
    channel group, time series over ``time_s`` [s], named and labelled axes, ``units`` and
    ``frame`` on every variable, the result's attributes on the root (module docstring).

    Raises ImportError with the install line if xarray is not installed, and the result
    reader's one-line :class:`~bunker_exudyn.schema.InputError` for a file that is no result."""
    try:
        import xarray as xr
    except ImportError:
        raise ImportError("bunker_exudyn.load needs xarray: pip install 'bunker-exudyn[xarray]'") from None
    result = _as_result(source)
    groups: dict[str, list[str]] = {}
    for name in result.channels:
        if name != "time_s":
            groups.setdefault(_split(name)[0], []).append(name)
    root = xr.Dataset(coords={"time_s": xr.Variable(["time_s"], np.asarray(result["time_s"], dtype=float),
                                                    {"units": "s", "long_name": "result time"})},
                      attrs=_attributes(result))
    nodes = {"/": root}
    for group, names in groups.items():
        nodes[f"/{group}" if group else "/"] = (_group_dataset(group, names, result) if group
                                                else root.merge(_group_dataset(group, names, result)))
    return xr.DataTree.from_dict(nodes)


def to_dataframe(source: str | Path | Result, group: str | None = None):
    """The time series of ``source`` (a result file or a :class:`Result`) as a pandas DataFrame
    indexed by ``time_s`` [s]: one column per component of every channel of one or two axes
    (``chassis/position_x_m``, ``energy/drive_power_right_W``, ``track_left/element_pressure_Pa[3]``,
    ...), the channels of ``group`` only if given (e.g. ``"chassis"``). Channels of more axes
    (per contact point) and the terrain maps are left out (use :func:`load`)."""
    import pandas as pd
    result = _as_result(source)
    t = np.asarray(result["time_s"], dtype=float)
    columns: dict[str, np.ndarray] = {}
    for name, data in result.channels.items():
        data = np.asarray(data)
        if name == "time_s" or (group is not None and _split(name)[0] != group):
            continue
        if data.ndim == 0 or data.shape[0] != len(t) or data.ndim > 2:
            continue
        if data.ndim == 1:
            columns[name] = data
            continue
        labels = _axis_labels(name, data.shape)
        label = labels[0] if labels else ""
        names = (_column_names(name, data.shape[1], label) if label in ("xyz", "rpy", "side")
                 else [f"{name}[{tag}]" for tag in AXIS_LABELS.get(label, range(data.shape[1]))])
        columns.update(zip(names, data.T))
    if group is not None and not columns:
        groups = sorted({_split(n)[0] for n in result.channels if "/" in n})
        raise KeyError(f"to_dataframe: no time series in group {group!r} (groups: {', '.join(groups)})")
    return pd.DataFrame(columns, index=pd.Index(t, name="time_s"))
