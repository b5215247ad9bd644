"""Recorded sprocket-speed files (``Fig_NN_speeds.mat``, CSV): reading, the checks of every value,
and the limits of what is accepted. Bad input is a one-line :class:`RecordedInputError` naming the
file, the field and the rule.
"""
from __future__ import annotations

import csv
import io
import math
import struct
import zlib
from pathlib import Path
from typing import Sequence, Union

import numpy as np
import scipy.io

from bunker_exudyn.schema import MAX_DATA_FILE_BYTES, InputError, check_input_file, one_line, read_input


def csv_number(cell: str) -> float:
    """A number of a CSV cell as written in a table: Python's float() without its underscore
    digit separators (``1_0`` is not 10). Raises ValueError otherwise."""
    if "_" in cell:
        raise ValueError(f"not a number: {cell!r}")
    return float(cell)


#: Largest accepted magnitude of a sprocket speed [rad/s]. At the belt pitch radius of 0.0856 m
#: this is about 5.1 m/s of track speed, several times anything the robot is driven at (the
#: recorded files peak at 10.9 rad/s). A larger value almost surely is a unit error (rpm,
#: motor-shaft speed or deg/s), so it is rejected rather than simulated.
MAX_ABS_SPROCKET_SPEED_RAD_PER_S: float = 60.0

#: Latest accepted sample time of a recorded input file [s] (the CLI's --duration limit; a
#: larger one is most likely a time column in milliseconds). The run lasts as long as the file.
MAX_FILE_TIME_S: float = 3600.0

#: Shortest accepted sample interval of a recorded input file [s] (recorders sample at 10-20 ms;
#: a shorter interval is a unit error, and the filter divides by it).
MIN_FILE_SAMPLE_INTERVAL_S: float = 1e-6

MAT_FIELDS: tuple[str, str, str] = ("t", "speed0", "speed1")

CSV_FIELDS: tuple[str, str, str] = ("time_s", "right_rad_per_s", "left_rad_per_s")

CSV_TIME_ALIASES: tuple[str, str] = ("time_s", "t_s")

PathLike = Union[str, Path]


class RecordedInputError(InputError):
    """Invalid input file or input data; the message is one line naming file, field and rule."""


def source_label(source: str) -> str:
    """Short name of a source for error messages: the file name for paths, else the text.

    Only a source that ends in ``.mat`` / ``.csv`` is a path: a description such as
    "both sprockets at 10 rad/s" contains a slash but is no file.
    """
    if source.lower().endswith((".mat", ".csv")):
        return Path(source).name
    return source


def _as_vector(label: str, name: str, value: object) -> np.ndarray:
    """Return ``value`` as a 1-D float array, accepting 1 x N, N x 1 and 1-D input.

    Parameters
    ----------
    label : str
        File name or description used in error messages [-].
    name : str
        Field name used in error messages [-].
    value : object
        Array-like data [unit of the field].

    Returns
    -------
    np.ndarray
        1-D float64 copy [unit of the field].
    """
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise RecordedInputError(
            f"{label}: field '{name}' must contain real numbers (got dtype {array.dtype})"
        )
    if array.ndim == 2 and 1 in array.shape:
        array = array.reshape(-1)
    if array.ndim != 1:
        raise RecordedInputError(
            f"{label}: field '{name}' must be a 1 x N row of numbers (got shape {array.shape})"
        )
    return np.array(array, dtype=np.float64)


def _check_finite(label: str, name: str, values: np.ndarray) -> None:
    """Raise :class:`InputError` if ``values`` contains NaN or inf."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise RecordedInputError(
            f"{label}: field '{name}' must be finite (sample {bad[0]} is {values[bad[0]]})"
        )


def _check_time(label: str, name: str, time_s: np.ndarray) -> None:
    """Raise :class:`InputError` unless ``time_s`` has >= 2 samples, starts >= 0, increases."""
    if time_s.size < 2:
        raise RecordedInputError(f"{label}: field '{name}' must have at least 2 samples (got {time_s.size})")
    _check_finite(label, name, time_s)
    if time_s[0] < 0.0:
        raise RecordedInputError(f"{label}: field '{name}' must start at >= 0 s (got {float(time_s[0])!r})")
    bad = np.flatnonzero(np.diff(time_s) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise RecordedInputError(
            f"{label}: field '{name}' must be strictly increasing "
            f"(sample {k} = {float(time_s[k])!r} <= sample {k - 1} = {float(time_s[k - 1])!r})"
        )


def check_file_time(label: str, name: str, time_s: np.ndarray) -> None:
    """Raise :class:`InputError` unless a file's (valid) time ends <= MAX_FILE_TIME_S and its
    samples are at least MIN_FILE_SAMPLE_INTERVAL_S apart."""
    if time_s[-1] > MAX_FILE_TIME_S:
        raise RecordedInputError(
            f"{label}: field '{name}' must end at <= {MAX_FILE_TIME_S:g} s "
            f"(got {float(time_s[-1])!r} s; a time column in ms?)"
        )
    short = np.flatnonzero(np.diff(time_s) < MIN_FILE_SAMPLE_INTERVAL_S)
    if short.size:
        k = int(short[0]) + 1
        raise RecordedInputError(
            f"{label}: field '{name}' samples must be >= {MIN_FILE_SAMPLE_INTERVAL_S:g} s apart "
            f"(sample {k} = {float(time_s[k])!r}, sample {k - 1} = {float(time_s[k - 1])!r})"
        )


def _check_speed(label: str, name: str, speed: np.ndarray, n_time: int, time_name: str) -> None:
    """Raise :class:`InputError` on a length mismatch, NaN/inf or an absurd magnitude."""
    if speed.size != n_time:
        raise RecordedInputError(
            f"{label}: field '{name}' must have as many samples as '{time_name}' "
            f"({n_time}), got {speed.size}"
        )
    _check_finite(label, name, speed)
    bad = np.flatnonzero(np.abs(speed) > MAX_ABS_SPROCKET_SPEED_RAD_PER_S)
    if bad.size:
        raise RecordedInputError(
            f"{label}: field '{name}' must satisfy |speed| <= "
            f"{MAX_ABS_SPROCKET_SPEED_RAD_PER_S:g} rad/s (sample {bad[0]} is {float(speed[bad[0]])!r})"
        )


def validated_arrays(
    label: str, names: Sequence[str], time_s: object, right: object, left: object
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate a (time, right, left) triple and return read-only float arrays.

    Parameters
    ----------
    label : str
        File name or description used in error messages [-].
    names : Sequence[str]
        Names of the time, right and left fields as the user knows them [-].
    time_s, right, left : object
        Array-like time [s] and sprocket speeds [rad/s].

    Returns
    -------
    tuple of np.ndarray
        Time [s], right speed [rad/s], left speed [rad/s].
    """
    t = _as_vector(label, names[0], time_s)
    r = _as_vector(label, names[1], right)
    w = _as_vector(label, names[2], left)
    _check_time(label, names[0], t)
    _check_speed(label, names[1], r, t.size, names[0])
    _check_speed(label, names[2], w, t.size, names[0])
    for array in (t, r, w):
        array.setflags(write=False)
    return t, r, w


def parse_csv_rows(
    label: str, header: Sequence[str], rows: Sequence[Sequence[str]], lines: Sequence[int] | None = None
) -> list[np.ndarray]:
    """Convert CSV data rows to three float columns; line numbers are those of the file.

    Parameters
    ----------
    label : str
        File name for error messages [-].
    header : Sequence[str]
        Column names [-].
    rows : Sequence[Sequence[str]]
        Data rows as read by :mod:`csv` [-].
    lines : Sequence[int], optional
        File line of each row (default: the header is line 1, rows follow without gaps) [-].

    Returns
    -------
    list of np.ndarray
        Time [s], right and left speed [rad/s].
    """
    columns: list[list[float]] = [[], [], []]
    for line, row in zip(range(2, len(rows) + 2) if lines is None else lines, rows):
        if len(row) != len(header):
            raise RecordedInputError(
                f"{label}: row {line} must have {len(header)} values "
                f"({','.join(header)}), got {len(row)}"
            )
        for column, (name, cell) in enumerate(zip(header, row)):
            try:
                columns[column].append(csv_number(cell))
            except ValueError:
                raise RecordedInputError(
                    f"{label}: field '{name}' row {line} is not a number ({cell.strip()!r})"
                ) from None
    return [np.array(column, dtype=float) for column in columns]


class Mat5Error(ValueError):
    """The bytes are not a well-formed MATLAB 5 file (the message says where)."""


#: Bytes per value of the MAT 5 numeric data types (miINT8 ... miUINT64; 8, 10, 11 are reserved).
_MI_ITEMSIZE: dict[int, int] = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8}

_MI_TYPES = frozenset(_MI_ITEMSIZE) | {14, 15, 16, 17, 18}  # + miMATRIX, miCOMPRESSED, miUTF8/16/32

_MX_NUMERIC = range(6, 16)  # mxDOUBLE_CLASS ... mxUINT64_CLASS

_MX_KINDS = {1: "cell", 2: "struct", 3: "object", 4: "char", 5: "sparse", 16: "function handle", 17: "opaque"}

#: Largest decompressed variable accepted [bytes] (a recorded input is a few hundred kB).
_MAX_MAT_ELEMENT_BYTES = 256 * 2 ** 20


def _mat5_tag(buf: bytes, pos: int, end: int, order: str) -> tuple[int, int, int, int]:
    """(data type, byte count, data start, next element) of the element tag at ``pos``."""
    if pos + 8 > end:
        raise Mat5Error(f"element at byte {pos} runs past the end")
    first, second = struct.unpack_from(order + "II", buf, pos)
    if first >> 16:  # small data element: type and count in 4 bytes, data in the next 4
        mdtype, nbytes, start, following = first & 0xFFFF, first >> 16, pos + 4, pos + 8
        if nbytes > 4:
            raise Mat5Error(f"small element at byte {pos} claims {nbytes} bytes")
    else:
        mdtype, nbytes, start = first, second, pos + 8
        if nbytes > end - start:
            raise Mat5Error(f"element at byte {pos} claims {nbytes} bytes, {end - start} left")
        following = min(start + nbytes + (-nbytes % 8), end)
    if mdtype not in _MI_TYPES:
        raise Mat5Error(f"unknown data type {mdtype} at byte {pos}")
    return mdtype, nbytes, start, following


def _mat5_matrix(buf: bytes, start: int, end: int, order: str, body: bool) -> tuple[str, int, bool]:
    """Check an miMATRIX element's flags, dimensions and name (and, with ``body``, its numeric
    data); return (name, MATLAB class, complex)."""
    mdtype, nbytes, data, pos = _mat5_tag(buf, start, end, order)
    if mdtype != 6 or nbytes != 8:
        raise Mat5Error(f"array flags at byte {start} are not 2 x uint32")
    flags = struct.unpack_from(order + "I", buf, data)[0]
    mclass, is_complex = flags & 0xFF, bool(flags & 0x800)
    if not 1 <= mclass <= 17:
        raise Mat5Error(f"unknown MATLAB class {mclass} at byte {data}")
    at = pos
    mdtype, nbytes, data, pos = _mat5_tag(buf, at, end, order)
    if mdtype != 5 or nbytes % 4 or nbytes < 8:
        raise Mat5Error(f"dimensions at byte {at} are not >= 2 int32")
    dims = struct.unpack_from(f"{order}{nbytes // 4}i", buf, data)
    if min(dims) < 0:
        raise Mat5Error(f"negative dimension {min(dims)} at byte {data}")
    at = pos
    mdtype, nbytes, data, pos = _mat5_tag(buf, at, end, order)
    if mdtype != 1:
        raise Mat5Error(f"array name at byte {at} is not int8 text")
    name = buf[data:data + nbytes].decode("latin-1")
    if body and mclass in _MX_NUMERIC:
        count = math.prod(dims)
        for part in ("real", "imaginary")[: 1 + is_complex]:
            at = pos
            mdtype, nbytes, data, pos = _mat5_tag(buf, at, end, order)
            if mdtype not in _MI_ITEMSIZE or nbytes != count * _MI_ITEMSIZE[mdtype]:
                raise Mat5Error(f"{part} part of '{name}' at byte {at} does not hold {count} numbers")
    return name, mclass, is_complex


def mat5_layout(raw: bytes, fields: Sequence[str]) -> tuple[list[str], dict[str, str]]:
    """Check the layout of a MATLAB 5 file (header, every variable's tag, flags, dimensions and
    name, the numeric data of ``fields``); return the variable names and, for those of
    ``fields`` that are not real numeric arrays, their kind (cell, char, complex, ...)."""
    if len(raw) < 128:
        raise Mat5Error("shorter than the 128-byte MATLAB 5 header")
    order = {b"IM": "<", b"MI": ">"}.get(raw[126:128])
    if order is None:
        raise Mat5Error("no MATLAB 5 header (a MATLAB 4 file, or no MAT file)")
    if struct.unpack_from(order + "H", raw, 124)[0] != 0x0100:
        raise Mat5Error("not version 5 (a MATLAB 7.3 file is HDF5: save with -v7)")
    names: list[str] = []
    kinds: dict[str, str] = {}
    pos = 128
    while pos < len(raw):
        mdtype, nbytes, data, _ = _mat5_tag(raw, pos, len(raw), order)
        buf, start, end = raw, data, data + nbytes
        if mdtype == 15:  # miCOMPRESSED: one zlib-compressed element
            inflate = zlib.decompressobj()
            try:
                buf = inflate.decompress(raw[data:data + nbytes], _MAX_MAT_ELEMENT_BYTES)
            except zlib.error as exc:
                raise Mat5Error(f"compressed element at byte {pos}: {exc}") from None
            if inflate.unconsumed_tail:
                raise Mat5Error(f"compressed element at byte {pos} inflates beyond "
                                 f"{_MAX_MAT_ELEMENT_BYTES // 2 ** 20} MiB")
            mdtype, inner, start, _ = _mat5_tag(buf, 0, len(buf), order)
            end = start + inner
        if mdtype != 14:
            raise Mat5Error(f"element at byte {pos} is not a variable (type {mdtype})")
        name, mclass, is_complex = _mat5_matrix(buf, start, end, order, body=False)
        names.append(name)
        if name in fields:  # loadmat will read its data: check that too
            _mat5_matrix(buf, start, end, order, body=True)
            if mclass not in _MX_NUMERIC or is_complex:
                kinds[name] = "complex" if mclass in _MX_NUMERIC else _MX_KINDS.get(mclass, "non-numeric")
        pos = data + nbytes
    return sorted(names), kinds


def read_mat(path: PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a recorded ``Fig_NN_speeds.mat`` file.

    Parameters
    ----------
    path : str or Path
        MATLAB 5 file with 1 x N rows ``t`` [s], ``speed0`` (right) and ``speed1`` (left)
        [rad/s of the sprocket, positive = forward].

    Returns
    -------
    tuple of numpy.ndarray
        Validated time [s], right and left sprocket speed [rad/s].
    """
    path = Path(path)
    label = path.name
    expected = "expected fields 't', 'speed0', 'speed1' as 1 x N rows"
    if not path.exists():
        raise RecordedInputError(f"{label}: file not found ({path}); {expected}")
    try:
        raw = read_input(path, binary=True, max_bytes=MAX_DATA_FILE_BYTES)
    except OSError as exc:
        raise RecordedInputError(f"{label}: cannot read the file ({exc.strerror or exc}); {expected}") from None
    # scipy's reader indexes C tables with type and class codes taken from the file, so a
    # corrupt file can crash the process (segmentation fault, scipy 1.17): check the layout
    # first, then let loadmat read only the three fields
    try:
        present, classes = mat5_layout(raw, MAT_FIELDS)
    except Mat5Error as exc:
        raise RecordedInputError(f"{label}: file is not a readable MATLAB 5 file ({exc}); {expected}") from None
    if classes:
        name, kind = next(iter(classes.items()))
        raise RecordedInputError(f"{label}: field '{name}' must contain real numbers (got a MATLAB {kind} array)")
    try:
        content = scipy.io.loadmat(io.BytesIO(raw), variable_names=list(MAT_FIELDS))
    except Exception as exc:  # noqa: BLE001 - a corrupt file makes the parser fail in many ways
        # (zlib.error, IndexError, struct errors, ...): any of them means "not readable"
        reason = one_line(exc) or type(exc).__name__
        raise RecordedInputError(
            f"{label}: file is not a readable MATLAB 5 file ({reason[:200]}); {expected}"
        ) from None
    for name in MAT_FIELDS:
        if name not in content:
            raise RecordedInputError(
                f"{label}: field '{name}' missing (file has {present}); {expected}"
            )
    arrays = validated_arrays(label, MAT_FIELDS, *(content[name] for name in MAT_FIELDS))
    check_file_time(label, MAT_FIELDS[0], arrays[0])
    return arrays[0], arrays[1], arrays[2]


def read_csv(path: PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a CSV file with the header ``time_s,right_rad_per_s,left_rad_per_s``.

    ``t_s`` is accepted instead of ``time_s``. Blank lines are ignored.

    Parameters
    ----------
    path : str or Path
        CSV file: time [s], right and left sprocket speed [rad/s].

    Returns
    -------
    tuple of numpy.ndarray
        Validated time [s], right and left sprocket speed [rad/s].
    """
    path = Path(path)
    label = path.name
    header_text = ",".join(CSV_FIELDS)
    if not path.exists():
        raise RecordedInputError(f"{label}: file not found ({path}); expected header '{header_text}'")
    try:
        check_input_file(path)
        with path.open(newline="", encoding="utf-8") as stream:
            reader = csv.reader(stream)
            numbered = [(reader.line_num, row) for row in reader if any(cell.strip() for cell in row)]
        rows = [row for _, row in numbered]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise RecordedInputError(
            f"{label}: file is not a readable CSV file ({one_line(exc)}); "
            f"expected header '{header_text}'"
        ) from exc
    if not rows:
        raise RecordedInputError(f"{label}: header row missing (file is empty); expected '{header_text}'")
    header = [cell.strip() for cell in rows[0]]
    if len(header) != 3 or header[0] not in CSV_TIME_ALIASES or header[1:] != list(CSV_FIELDS[1:]):
        raise RecordedInputError(
            f"{label}: header must be '{header_text}' ('t_s' accepted for time), "
            f"got '{','.join(header)}'"
        )
    columns = parse_csv_rows(label, header, rows[1:], [line for line, _ in numbered[1:]])
    arrays = validated_arrays(label, header, *columns)
    check_file_time(label, header[0], arrays[0])
    return arrays[0], arrays[1], arrays[2]
