"""Bad reference CSVs (measured signals for ``run --reference`` and ``validate --reference-dir``).

Every case must raise :class:`ReferenceFileError` with a one-line message that starts with the
file name, names the column and says what is allowed. ``load_reference_csv`` checks the file,
``validation.load_reference`` also the signal names and units.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from bunker_exudyn.studies.analysis.agreement import ReferenceFileError, load_reference_csv
from bunker_exudyn.studies.runs.validation import load_reference

# (id, file content, column / what is named, what is allowed / what is wrong)
FILE_CASES = [
    ("empty", "", "file is empty", "header 'time_s,<name>_<unit>,...' expected"),
    ("blank lines only", "\n\n , \n", "file is empty", "expected"),
    ("no time column", "t,yaw_rad\n0,1\n1,2\n", "'time_s' missing", "the first column must be 'time_s'"),
    ("time not first", "yaw_rad,time_s\n1,0\n2,1\n", "'time_s' missing", "first column is 'yaw_rad'"),
    ("time only", "time_s\n0\n1\n", "no signal column", "after 'time_s'"),
    ("no unit", "time_s,speed\n0,1\n1,2\n", "'speed'", "no known unit suffix (allowed: _s, _m"),
    ("unknown unit", "time_s,speed_kmh\n0,1\n1,2\n", "'speed_kmh'", "allowed: _s, _m, _rad"),
    ("unit only", "time_s,_m\n0,1\n1,2\n", "'_m'", "no known unit suffix"),
    ("duplicate signal", "time_s,yaw_rad,yaw_deg\n0,1,2\n1,2,3\n", "'yaw_deg'", "duplicates a signal name"),
    ("time twice", "time_s,time_s\n0,0\n1,1\n", "'time_s'", "duplicates a signal name"),
    ("short row", "time_s,x_m,y_m\n0,1,2\n1,2\n", "row 3", "must have 3 values"),
    ("long row", "time_s,x_m\n0,1\n1,2,3\n", "row 3", "must have 2 values"),
    ("word", "time_s,x_m\n0,1\n1,abc\n", "'x_m' row 3", "is not a number ('abc')"),
    ("empty cell", "time_s,x_m\n0,1\n1,\n", "'x_m' row 3", "is not a number"),
    ("python expression", "time_s,x_m\n0,1\n1,__import__('os')\n", "'x_m' row 3", "is not a number"),
    ("nan", "time_s,yaw_rad\n0,1\n1,nan\n", "'yaw_rad' row 3", "must be finite"),
    ("inf time", "time_s,yaw_rad\n0,1\ninf,1\n", "'time_s' row 3", "must be finite"),
    ("overflowing number", "time_s,x_m\n0,1\n1,1e999\n", "'x_m' row 3", "must be finite"),
    ("single row", "time_s,x_m\n0,1\n", "'time_s'", "at least 2 rows"),
    ("header only", "time_s,x_m\n", "'time_s'", "at least 2 rows"),
    ("repeated time", "time_s,yaw_rad\n0,1\n1,2\n1,3\n", "'time_s'", "strictly increasing (row 4 = 1.0 <= row 3"),
    ("decreasing time", "time_s,yaw_rad\n1,1\n0,2\n", "'time_s'", "strictly increasing"),
    ("quoted newline in a column", 'time_s,"x\n_m"\n0,1\n1,2\n', "'x\\n_m'", "letters, digits and '_'"),
    ("markup in a column", "time_s,<b>x</b>_m\n0,1\n1,2\n", "'<b>x</b>_m'", "letters, digits and '_'"),
    ("space in a column", "time_s,yaw rate_rad\n0,1\n1,2\n", "'yaw rate_rad'", "letters, digits and '_'"),
    ("not UTF-8", b"time_s,x_m\n0,1\n1,\xe9\n", "not a readable CSV file", "codec"),
    ("NUL byte", "time_s,x_m\n0,1\n1,\0\n", "'x_m' row 3", "is not a number"),
]

SIGNAL_CASES = [
    ("unknown signal", "time_s,speed_m_per_s\n0,1\n1,2\n", "'speed_m_per_s'", "is no known signal (signals: x, y, yaw"),
    ("wrong unit for the signal", "time_s,yaw_m\n0,1\n1,2\n", "'yaw_m'", "signal 'yaw' takes rad, deg"),
    ("angle in seconds", "time_s,pitch_s\n0,1\n1,2\n", "'pitch_s'", "takes rad, deg"),
    ("rate in m/s", "time_s,angular_velocity_m_per_s\n0,1\n1,2\n", "'angular_velocity_m_per_s'",
     "takes rad_per_s, deg_per_s"),
]


def _write(tmp_path: Path, content: str | bytes) -> Path:
    path = tmp_path / "fig15.csv"
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return path


def _check(exc: BaseException, column: str, allowed: str) -> None:
    message = str(exc)
    assert type(exc) is ReferenceFileError
    assert len(message.splitlines()) == 1, message
    assert message.startswith("fig15.csv: "), message
    assert column in message and allowed in message, message


@pytest.mark.parametrize("case_id, content, column, allowed", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_bad_reference_file(tmp_path: Path, case_id: str, content, column: str, allowed: str) -> None:
    path = _write(tmp_path, content)
    for load in (load_reference_csv, load_reference):
        with pytest.raises(ReferenceFileError) as info:
            load(path)
        _check(info.value, column, allowed)


@pytest.mark.parametrize("case_id, content, column, allowed", SIGNAL_CASES, ids=[c[0] for c in SIGNAL_CASES])
def test_bad_reference_signal(tmp_path: Path, case_id: str, content: str, column: str, allowed: str) -> None:
    path = _write(tmp_path, content)
    load_reference_csv(path)  # a valid table ...
    with pytest.raises(ReferenceFileError) as info:
        load_reference(path)  # ... of signals the model does not have
    _check(info.value, column, allowed)


def test_missing_or_folder_reference(tmp_path: Path) -> None:
    for path, expected in ((tmp_path / "fig15.csv", "file not found"),
                           (tmp_path / "dir" / "fig15.csv", "not a regular file")):
        if path.parent != tmp_path:
            path.mkdir(parents=True)  # a folder of that name
        with pytest.raises(ReferenceFileError) as info:
            load_reference_csv(path)
        _check(info.value, expected, path.name)
