"""Result of a run: named, unit-bearing channels plus provenance, stored as HDF5 (h5py).

Datasets are named by path with the unit in the name (``time_s``, ``chassis/position_m``, ...);
attributes on the root carry provenance (parameter hashes, versions, git commit, solver settings,
manoeuvre, wall time, status). No pickle.
"""
from __future__ import annotations

import functools
import io
import json
import platform
import subprocess
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

import bunker_exudyn
from bunker_exudyn.schema import MAX_RESULT_FILE_BYTES, InputError, check_input_file, memory_budget_bytes
from bunker_exudyn.jit import tree_sha256
from bunker_exudyn.io.safe_files import write_bytes_atomic, write_text_atomic


#: Unit of a channel from the suffix of its name (the longest suffix that matches), as written
#: to the dataset's ``units`` attribute (UDUNITS-style strings, readable by xarray/pint).
UNIT_SUFFIXES = {
    "_s": "s", "_m": "m", "_m2": "m^2", "_m_per_s": "m/s", "_m_per_s2": "m/s^2", "_rad": "rad",
    "_rad_per_s": "rad/s", "_rad_per_s2": "rad/s^2", "_deg": "deg", "_N": "N", "_N_m": "N m",
    "_N_per_m": "N/m", "_Pa": "Pa", "_J": "J", "_W": "W", "_kg": "kg", "_Hz": "Hz", "_J_per_m": "J/m",
    "_1": "1",
}
#: Frame of the vector channels (ROS REP 103: world z up; vehicle x forward, y left, z up).
CHANNEL_FRAMES = {
    "chassis/position_m": "world", "chassis/velocity_m_per_s": "world", "chassis/angular_velocity_rad_per_s": "world",
    "chassis/rpy_rad": "roll, pitch, yaw (z-y-x) of vehicle in world", "chassis/velocity_vehicle_m_per_s": "vehicle",
    "imu/specific_force_m_per_s2": "vehicle", "imu/angular_rate_rad_per_s": "vehicle", "imu/position_m": "world",
    "ground/force_N": "world",
    **{f"track_{side}/{leaf}": frame for side in ("left", "right") for leaf, frame in (
        ("element_position_m", "world"), ("point_position_m", "world"), ("wheel_position_m", "world"),
        ("element_quaternion_1", "rotation element -> world as the unit quaternion (w, x, y, z)"))},
}


def unit_suffix(name: str) -> str:
    """The longest suffix of :data:`UNIT_SUFFIXES` that channel ``name`` ends with, or ''."""
    leaf = name.rsplit("/", 1)[-1]
    return max((suffix for suffix in UNIT_SUFFIXES if leaf.endswith(suffix)), key=len, default="")


def channel_units(name: str) -> str | None:
    """The unit of channel ``name`` from its suffix (:data:`UNIT_SUFFIXES`), None if it has none."""
    suffix = unit_suffix(name)
    return UNIT_SUFFIXES[suffix] if suffix else None


def _axis_labels(name: str, shape: tuple[int, ...]) -> list[str]:
    """Dimension names of the axes of a channel after the first (time): the element, contact-point
    or wheel axes of the track channels, then xyz (rpy) components or the (right, left) sides."""
    leaf = name.rsplit("/", 1)[-1]
    if name.startswith("track_"):
        labels = ["wheel"] if leaf.startswith("wheel_") else ["element"] + (["point"] if leaf.startswith("point_") else [])
    else:
        labels = []
    labels = labels[:len(shape) - 1]
    for axis in range(len(labels) + 1, len(shape)):
        size = shape[axis]
        if size == 3:
            labels.append("rpy" if leaf == "rpy_rad" else "xyz")
        elif size == 2 and name.startswith("energy/"):
            labels.append("side")
        elif size == 6 and leaf == "dissipated_belt_bushings_viscous_J":
            labels.append("bushing_term")
        elif size == 4 and leaf == "element_quaternion_1":
            labels.append("quaternion")
        else:
            labels.append(f"axis{axis}_{size}")
    return labels


#: The entries of the labelled dimensions, in order. The wheels' and the bushing terms' are
#: model.track_geometry.WHEEL_NAMES and physics.belt.BUSHING_TERMS (layers above this one;
#: tests/unit/test_results_format.py holds them equal).
AXIS_LABELS = {"xyz": ("x", "y", "z"), "rpy": ("roll", "pitch", "yaw"), "side": ("right", "left"),
               "wheel": ("sprocket", "idler_1", "idler_2", "support_roller", "road_wheel_1", "road_wheel_2",
                         "road_wheel_3", "road_wheel_4"),
               "bushing_term": ("axial", "shear_lateral", "shear_normal", "torsion", "wrap_bending",
                                "inplane_bending"),
               "quaternion": ("w", "x", "y", "z")}
#: What the entries of the named dimensions are (the ``long_name`` of their scale).
DIMENSION_MEANINGS = {**{dim: ", ".join(labels) for dim, labels in AXIS_LABELS.items()},
                      "element": "belt element (index)", "point": "contact point of the element (index)"}


class CheckpointWarning(UserWarning):
    """A checkpoint could not be written; the run goes on and keeps its data in memory."""


@dataclass
class Result:
    """Channels (name -> ndarray, first axis = time sample) and provenance attributes."""

    channels: dict[str, np.ndarray]
    attributes: dict[str, object] = field(default_factory=dict)

    @property
    def status(self) -> str:
        return str(self.attributes.get("status", "unknown"))

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    def first_invalid_channel(self) -> str | None:
        """Why a read file cannot be a result (one line), or None: every channel must hold
        numbers (a string or object dataset, e.g. a crafted ``time_s``, would fail deep inside a
        study), and ``time_s`` a finite 1-D series."""
        for name, data in self.channels.items():
            if np.asarray(data).dtype.kind not in "biuf":
                return f"channel {name} holds {np.asarray(data).dtype} values, not numbers"
        t = self.channels.get("time_s")
        if t is None:
            return None
        t = np.asarray(t)
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            return "channel time_s must be a 1-D series of finite times [s]"
        if np.any(np.diff(t) < 0.0):
            return "channel time_s runs backwards"
        for name, data in self.channels.items():
            if name.split("/", 1)[0] in TIME_SERIES_GROUPS and np.ndim(data) >= 1 and np.shape(data)[0] != len(t):
                return f"channel {name} has {np.shape(data)[0]} rows, time_s {len(t)}"
        return None

    def window(self, start_s: float, end_s: float | None = None) -> np.ndarray:
        """Boolean mask of the samples with start_s <= t <= end_s."""
        t = self.channels["time_s"]
        return (t >= start_s) & (t <= (t[-1] if end_s is None else end_s))

    def to_hdf5(self, path: str | Path) -> Path:
        """Write all channels and attributes; returns the path.

        The HDF5 image is built in memory and then written as plain bytes to ``path.tmp``, which
        replaces ``path`` atomically: a reader never sees a half-written file, and a write that
        fails (full disk, read-only file system) raises an OSError, leaves the old file and no
        ``.tmp``. (Written straight to disk, a full disk left HDF5 in a state that crashed the
        interpreter at exit.) Costs one compressed copy of the result in memory while writing.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        image = io.BytesIO()
        with h5py.File(image, "w") as f:
            for name, data in self.channels.items():
                f.create_dataset(name, data=np.asarray(data), compression="gzip", compression_opts=4)
            _describe(f, self.channels)
            for key, value in self.attributes.items():
                f.attrs[key] = value if isinstance(value, (int, float, str, np.number)) else json.dumps(value)
        # io.safe_files: a failed write (full disk, signal) leaves the old file and no temporary;
        # a symlink planted at the path is replaced, not written through
        write_bytes_atomic(path, image.getbuffer())
        return path

    def checkpoint(self, path: str | Path) -> str | None:
        """Write a checkpoint (:meth:`to_hdf5`). A write that fails (full disk, read-only folder)
        does not raise: it warns (:class:`CheckpointWarning`, one line) and returns why, so the
        run that checkpoints goes on (without further checkpoints); None after a good write."""
        try:
            self.to_hdf5(path)
        except OSError as exc:
            failure = f"checkpoint {path}: cannot write ({exc.strerror or exc})"
            warnings.warn(f"{failure}; the run goes on without checkpoints", CheckpointWarning, stacklevel=2)
            return failure
        return None

    @classmethod
    def from_hdf5(cls, path: str | Path) -> "Result":
        """Read a result file, its layout checked before any data (:func:`check_result_layout`;
        ResultFileError, one line, for a file that is not one this toolkit wrote)."""
        channels: dict[str, np.ndarray] = {}
        check_input_file(path, MAX_RESULT_FILE_BYTES)
        with h5py.File(path, "r") as f:
            check_result_layout(f, path)

            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and not _is_dimension_scale(name, obj):
                    channels[name] = obj[()]
            f.visititems(visit)
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        return cls(channels, attrs)


#: Top-level groups whose channels are time series (one row per sample of ``time_s``).
TIME_SERIES_GROUPS = frozenset({"chassis", "energy", "ground", "imu", "inputs", "left", "right", "track_left",
                                "track_right"})
#: Attributes a reader takes as numbers, and those it parses as JSON.
NUMBER_ATTRIBUTES = ("total_mass_kg", "duration_s", "settle_s", "elements_per_track", "belt_pretension_N", "steps",
                     "newton_iterations", "jacobian_evaluations", "wall_time_s", "cpu_time_s", "shear_touchdowns",
                     "shear_resets", "newton_acceleration_restarts")
JSON_ATTRIBUTES = ("summary", "solver_settings", "initial_pose", "settling_effort", "solver_time_split_s",
                   "contact_point_area_m2", "soil_memory")


class ResultFileError(InputError):
    """A result file whose layout or attributes this toolkit did not write (one line)."""


def check_result_layout(f: "h5py.File", path: str | Path) -> None:
    """Check an open result file before any data is read: no dataset with external or virtual
    storage (a reader could block on a FIFO or follow a reference to itself), numbers or strings
    only (no object or reference types), the declared size of all datasets within the memory
    budget (a small file can declare a huge chunked dataset), the numeric and JSON attributes of
    their types. ResultFileError names the first offence."""
    budget = memory_budget_bytes()
    total = 0
    problems: list[str] = []

    def visit(name, obj):
        nonlocal total
        if problems or not isinstance(obj, h5py.Dataset):
            return
        if obj.is_virtual:
            problems.append(f"dataset {name} is virtual")
        elif obj.external:
            problems.append(f"dataset {name} has external storage")
        elif obj.dtype.kind not in "biufS" or h5py.check_dtype(vlen=obj.dtype) is not None:
            problems.append(f"dataset {name} holds {obj.dtype} values")
        else:
            total += int(obj.size) * obj.dtype.itemsize
            if total > budget:
                problems.append(f"its datasets declare more than the memory budget of {budget / 2 ** 30:g} GiB")

    f.visititems(visit)
    for key in NUMBER_ATTRIBUTES:
        if not problems and key in f.attrs:
            value = f.attrs[key]
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
                problems.append(f"attribute {key} is not a number")
    for key in JSON_ATTRIBUTES:
        if not problems and key in f.attrs:
            value = f.attrs[key]
            try:
                json.loads(value.decode() if isinstance(value, bytes) else str(value))
            except (ValueError, UnicodeDecodeError):
                problems.append(f"attribute {key} is not JSON")
    if problems:
        raise ResultFileError(f"{path}: not a result file of this toolkit ({problems[0]})")


def _column_names(name: str, width: int, label: str) -> list[str]:
    """CSV column names of a (n, width) channel: xyz / rpy / side suffixes before the unit."""
    suffix = unit_suffix(name)
    tags = AXIS_LABELS[label] if label in ("xyz", "rpy", "side") else tuple(str(k) for k in range(width))
    if not suffix:
        return [f"{name}[{tag}]" for tag in tags]
    return [f"{name[:-len(suffix)]}_{tag}{suffix}" for tag in tags]


def export_csv(result: "Result", out_dir: str | Path, every: int = 1) -> dict[str, list[str]]:
    """Write the result as CSV: ``timeseries.csv`` with every channel of one or two axes (one
    column per component, named with its unit suffix), ``<channel>.csv`` (slashes as ``__``) for
    the per-element channels (time x element), and ``attributes.json``; one row every ``every``
    samples (the first sample kept). Channels of more axes (per contact point) are not written and
    are listed under ``not_exported`` (use the MAT export). Returns {"files": [...],
    "not_exported": [...]}."""
    import pandas as pd
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_all = np.asarray(result["time_s"])
    n = len(t_all)
    t = t_all[::every]
    columns: dict[str, np.ndarray] = {"time_s": t}
    files, skipped = [], []
    for name, data in result.channels.items():
        data = np.asarray(data)
        if name == "time_s":
            continue
        if data.ndim == 0 or data.shape[0] != n or not np.issubdtype(data.dtype, np.number):
            skipped.append(name)
            continue
        data = data[::every]
        if data.ndim == 1:
            columns[name] = data
        elif data.ndim == 2 and name.startswith("track_"):
            path = out / (name.replace("/", "__") + ".csv")
            frame = pd.DataFrame(data, columns=[f"element_{k}" for k in range(data.shape[1])])
            frame.insert(0, "time_s", t)
            write_text_atomic(path, frame.to_csv(index=False))
            files.append(str(path))
        elif data.ndim == 2:
            labels = _axis_labels(name, data.shape)
            for column, values in zip(_column_names(name, data.shape[1], labels[0]), data.T):
                columns[column] = values
        else:
            skipped.append(name)
    path = out / "timeseries.csv"
    write_text_atomic(path, pd.DataFrame(columns).to_csv(index=False))
    write_text_atomic(out / "attributes.json", json.dumps({k: (v if isinstance(v, (str, int, float)) else str(v))
                                                           for k, v in result.attributes.items()}, indent=1))
    return {"files": [str(path), *files, str(out / "attributes.json")], "not_exported": skipped}


def export_mat(result: "Result", path: str | Path) -> Path:
    """Write every channel to a MATLAB file (scipy.io.savemat, v5): names with ``/`` as ``__``,
    a struct ``units`` of the same names, and the attributes as strings in ``attributes``."""
    from scipy.io import savemat
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {name.replace("/", "__"): np.asarray(values) for name, values in result.channels.items()}
    data["units"] = {name.replace("/", "__"): channel_units(name) or "" for name in result.channels}
    data["attributes"] = {k: str(v) for k, v in result.attributes.items()}
    image = io.BytesIO()
    savemat(image, data, long_field_names=True, do_compression=True)
    return write_bytes_atomic(path, image.getvalue())


def _describe(f: h5py.File, channels: dict) -> None:
    """Self-describing datasets: ``units`` (from the name), ``frame`` where it applies, and a
    named dimension scale on every axis (``time_s`` for the first, root-level scales ``xyz``,
    ``side``, ``element``, ... for the others), so that xarray (engine h5netcdf) opens every
    group with named dimensions."""
    time = f["time_s"] if "time_s" in f else None
    n = time.shape[0] if time is not None and time.ndim == 1 else None
    if time is not None:
        time.make_scale("time_s")
    scales: dict[tuple[str, int], h5py.Dataset] = {}

    def scale(label: str, size: int) -> h5py.Dataset:
        key = (label, size)
        if key not in scales:
            name = label if all(k[0] != label for k in scales) else f"{label}_{size}"
            ds = f.create_dataset(name, data=np.arange(size))
            ds.make_scale(name)
            ds.attrs["long_name"] = DIMENSION_MEANINGS.get(label, "index")
            scales[key] = ds
        return scales[key]

    for name in channels:
        ds = f[name]
        units = channel_units(name)
        if units is not None:
            ds.attrs["units"] = units
        if name in CHANNEL_FRAMES:
            ds.attrs["frame"] = CHANNEL_FRAMES[name]
        if name == "time_s" or n is None or ds.ndim == 0 or ds.shape[0] != n:
            continue
        ds.dims[0].attach_scale(time)
        for axis, label in enumerate(_axis_labels(name, ds.shape), start=1):
            ds.dims[axis].attach_scale(scale(label, ds.shape[axis]))


def _is_dimension_scale(name: str, obj) -> bool:
    """A scale :func:`_describe` added (not a channel): every scale but ``time_s``."""
    return name != "time_s" and obj.attrs.get("CLASS") == b"DIMENSION_SCALE"


def _git(directory: Path, *args: str) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(["git", "-C", str(directory), *args], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None


@functools.lru_cache(maxsize=1)
def git_state() -> tuple[str, bool | None]:
    """(commit, dirty) of the code that runs: the commit only when the package's own files are
    tracked by the enclosing git repository (a checkout of this project, e.g. an editable
    install), with dirty = tracked files modified; ('unknown', None) for an installed copy, even
    one inside some repository's virtual environment (asked once per process; the code is then
    identified by :func:`source_sha256`)."""
    package = Path(bunker_exudyn.__file__).resolve()
    tracked = _git(package.parent, "ls-files", "--error-unmatch", package.name)
    if tracked is None or tracked.returncode != 0:
        return "unknown", None
    head = _git(package.parent, "rev-parse", "HEAD")
    status = _git(package.parent, "status", "--porcelain", "--untracked-files=no")
    commit = head.stdout.strip() if head is not None and head.returncode == 0 else ""
    if not commit:
        return "unknown", None
    return commit, bool(status.stdout.strip()) if status is not None and status.returncode == 0 else None


def git_commit() -> str:
    """Commit of the running source tree, or 'unknown' (see :func:`git_state`)."""
    return git_state()[0]


@functools.lru_cache(maxsize=1)
def source_sha256() -> str:
    """SHA-256 over the Python source of the code that ran (:func:`tree_sha256` of the installed
    package). Identifies the code also where :func:`git_commit` cannot: an installed wheel or an
    exported tree."""
    return tree_sha256(Path(bunker_exudyn.__file__).resolve().parent)


def provenance() -> dict[str, str]:
    """Versions and commit for the result attributes."""
    import exudyn as exu
    return {
        "bunker_exudyn_version": bunker_exudyn.__version__,
        "exudyn_version": exu.config.Version() if hasattr(exu, "config") else "unknown",
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "git_commit": git_commit(),
        "git_dirty": "unknown" if git_state()[1] is None else str(git_state()[1]).lower(),
        "source_sha256": source_sha256(),
    }
