"""Bad recorded input files, .mat and .csv: table-driven.

Every case must raise :class:`InputError` with a one-line message that starts with the file
name, names the field and says what is allowed.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import h5py
import numpy as np
import pytest
import scipy.io
import scipy.sparse

from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.io.recorded_inputs import RecordedInputError

T = np.array([[0.0, 0.02, 0.04, 0.06]])
W = np.array([[0.0, 1.0, 2.0, 2.0]])
HEADER = "time_s,right_rad_per_s,left_rad_per_s\n"
GOOD_ROWS = "0,0,0\n0.02,1,1\n0.04,2,2\n"


def mat(**fields: Any) -> Callable[[Path], None]:
    """A MATLAB 5 file with t/speed0/speed1 (a field set to None is left out)."""
    def write(path: Path) -> None:
        content = {"t": T, "speed0": W, "speed1": W, **fields}
        scipy.io.savemat(str(path), {k: v for k, v in content.items() if v is not None})
    return write


def raw(content: bytes | str) -> Callable[[Path], None]:
    return lambda path: path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))


def v73(path: Path) -> None:
    """A MATLAB v7.3 file (HDF5) - not readable by scipy.io.loadmat."""
    with h5py.File(path, "w") as f:
        f["t"], f["speed0"], f["speed1"] = T, W, W


def data_type_of_speed1(code: int) -> Callable[[Path], None]:
    """An uncompressed MAT file whose speed1 data tag says data type ``code`` (9 = miDOUBLE)."""
    def write(path: Path) -> None:
        scipy.io.savemat(str(path), {"t": T, "speed0": W, "speed1": W}, do_compression=False)
        b = bytearray(path.read_bytes())
        b[b.index(b"speed1") + 8] = code  # the tag after the name (padded to 8 bytes)
        path.write_bytes(bytes(b))
    return write


def corrupt(offset: int, data: bytes) -> Callable[[Path], None]:
    """A valid compressed MAT file with ``data`` written over it at ``offset``."""
    def write(path: Path) -> None:
        scipy.io.savemat(str(path), {"t": T, "speed0": W, "speed1": W}, do_compression=True)
        b = bytearray(path.read_bytes())
        b[offset:offset + len(data)] = data
        path.write_bytes(bytes(b))
    return write


# (id, file name, writer, field named, what is allowed / what is wrong)
MAT_CASES = [
    ("missing t", "a.mat", mat(t=None), "'t'", "missing (file has ['speed0', 'speed1'])"),
    ("missing speed1", "a.mat", mat(speed1=None), "'speed1'", "expected fields 't', 'speed0', 'speed1'"),
    ("renamed field", "a.mat", mat(speed1=None, speed_1=W), "'speed1'", "missing"),
    ("nan speed", "a.mat", mat(speed0=np.array([[0.0, np.nan, 1.0, 1.0]])), "'speed0'", "must be finite"),
    ("inf time", "a.mat", mat(t=np.array([[0.0, np.inf, 1.0, 2.0]])), "'t'", "must be finite"),
    ("-inf speed", "a.mat", mat(speed1=np.array([[0.0, -np.inf, 1.0, 1.0]])), "'speed1'", "must be finite"),
    ("repeated time", "a.mat", mat(t=np.array([[0.0, 0.02, 0.02, 0.06]])), "'t'", "strictly increasing"),
    ("decreasing time", "a.mat", mat(t=T[:, ::-1].copy()), "'t'", "strictly increasing"),
    ("negative start", "a.mat", mat(t=np.array([[-0.1, 0.02, 0.04, 0.06]])), "'t'", "start at >= 0 s"),
    ("time in ms", "a.mat", mat(t=T * 1e5), "'t'", "must end at <= 3600 s"),
    ("samples too close", "a.mat", mat(t=np.array([[0.0, 1e-9, 2e-9, 3e-9]])), "'t'", ">= 1e-06 s apart"),
    ("speed field shorter", "a.mat", mat(speed1=W[:, :3]), "'speed1'", "as many samples as 't' (4), got 3"),
    ("time field shorter", "a.mat", mat(t=T[:, :3]), "'speed0'", "as many samples as 't' (3), got 4"),
    ("matrix", "a.mat", mat(speed0=np.ones((2, 4))), "'speed0'", "1 x N row of numbers"),
    ("column instead of row", "a.mat", mat(t=T.T, speed0=W.T, speed1=W.T), None, None),  # accepted
    ("single sample", "a.mat", mat(t=T[:, :1], speed0=W[:, :1], speed1=W[:, :1]), "'t'", "at least 2 samples"),
    ("empty field", "a.mat", mat(t=np.zeros((0, 0))), "'t'", "1 x N row of numbers"),
    ("scalar field", "a.mat", mat(speed0=1.0), "'speed0'", "as many samples as 't'"),
    ("absurd speed", "a.mat", mat(speed1=np.array([[0.0, 61.0, 0.0, 0.0]])), "'speed1'", "|speed| <= 60 rad/s"),
    ("speeds in rpm", "a.mat", mat(speed0=W * 60.0), "'speed0'", "|speed| <= 60 rad/s"),
    ("speeds in deg/s", "a.mat", mat(speed1=W * 57.3), "'speed1'", "|speed| <= 60 rad/s"),
    ("text field", "a.mat", mat(speed0="fast"), "'speed0'", "must contain real numbers"),
    ("complex field", "a.mat", mat(speed0=W + 1j), "'speed0'", "must contain real numbers"),
    ("cell array", "a.mat", mat(t=np.array([T, "x"], dtype=object)), "'t'", "must contain real numbers"),
    ("struct", "a.mat", mat(t={"value": T}), "'t'", "must contain real numbers"),
    ("sparse", "a.mat", mat(speed0=scipy.sparse.csr_matrix(W)), "'speed0'", "must contain real numbers"),
    ("logical field (stored as 0/1)", "a.mat", mat(speed0=W > 0), None, None),  # accepted
    ("empty file", "a.mat", raw(b""), "not a readable MATLAB 5 file", "expected fields 't', 'speed0', 'speed1'"),
    ("text file", "a.mat", raw("not a mat file " * 20), "not a readable MATLAB 5 file", "expected fields"),
    ("v7.3 (HDF5)", "a.mat", v73, "not a readable MATLAB 5 file", "expected fields"),
    ("truncated", "a.mat", lambda p: (mat()(p), p.write_bytes(p.read_bytes()[:200])), "not a readable MATLAB 5 file",
     "expected fields"),
    ("corrupt compressed data", "a.mat", corrupt(200, b"\xff" * 16), "not a readable MATLAB 5 file", "expected"),
    ("corrupt header", "a.mat", corrupt(126, b"\x00\x00\x00\x00"), "not a readable MATLAB 5 file", "expected"),
    # found by the fuzz test: scipy.io.loadmat 1.17 dies with a segmentation fault on this file
    # (one byte changed); the layout check refuses it before loadmat reads it
    ("unknown data type (crashed scipy)", "a.mat", data_type_of_speed1(186), "not a readable MATLAB 5 file",
     "unknown data type 186"),
    ("text data type for numbers", "a.mat", data_type_of_speed1(16), "not a readable MATLAB 5 file",
     "real part of 'speed1'"),
    ("unknown class code", "a.mat", lambda p: (mat()(p), p.write_bytes(
        p.read_bytes().replace(b"\x06\x00\x00\x00\x08\x00\x00\x00\x06\x00\x00\x00", b"\x06\x00\x00\x00\x08\x00\x00\x00\xc8\x00\x00\x00", 1))),
     "not a readable MATLAB 5 file", "unknown MATLAB class 200"),
    ("dimensions disagree with the data", "a.mat", lambda p: (mat()(p), p.write_bytes(
        p.read_bytes().replace(b"\x01\x00\x00\x00\x04\x00\x00\x00", b"\x01\x00\x00\x00\x00\x00\x01\x00", 1))),
     "not a readable MATLAB 5 file", "does not hold"),
    ("MATLAB 4 file", "a.mat", lambda p: scipy.io.savemat(str(p), {"t": T, "speed0": W, "speed1": W}, format="4"),
     "not a readable MATLAB 5 file", "no MATLAB 5 header"),
]

CSV_CASES = [
    ("empty", "a.csv", raw(""), "header row missing", "time_s,right_rad_per_s,left_rad_per_s"),
    ("blank lines only", "a.csv", raw("\n \n,,\n"), "header row missing", "time_s,right_rad_per_s"),
    ("header only", "a.csv", raw(HEADER), "'time_s'", "at least 2 samples"),
    ("no header", "a.csv", raw(GOOD_ROWS), "header must be", "got '0,0,0'"),
    ("header units missing", "a.csv", raw("time,right,left\n" + GOOD_ROWS), "header must be", "'t_s' accepted"),
    ("header columns swapped", "a.csv", raw("time_s,left_rad_per_s,right_rad_per_s\n" + GOOD_ROWS), "header must be",
     "time_s,right_rad_per_s,left_rad_per_s"),
    ("header in rpm", "a.csv", raw("time_s,right_rpm,left_rpm\n" + GOOD_ROWS), "header must be", "got"),
    ("header time in ms", "a.csv", raw("time_ms,right_rad_per_s,left_rad_per_s\n" + GOOD_ROWS), "header must be",
     "'t_s' accepted"),
    ("extra column", "a.csv", raw("time_s,right_rad_per_s,left_rad_per_s,x_m\n0,0,0,0\n1,0,0,0\n"), "header must be",
     "x_m"),
    ("missing column", "a.csv", raw("time_s,right_rad_per_s\n0,0\n1,0\n"), "header must be", "got"),
    ("semicolons", "a.csv", raw(HEADER.replace(",", ";") + GOOD_ROWS.replace(",", ";")), "header must be", "got"),
    ("quoted newline in header", "a.csv", raw('"time\ns",right_rad_per_s,left_rad_per_s\n' + GOOD_ROWS),
     "header must be", "got"),
    ("short row", "a.csv", raw(HEADER + "0,0,0\n1,0\n"), "row 3", "must have 3 values"),
    ("long row", "a.csv", raw(HEADER + "0,0,0\n1,0,0,0\n"), "row 3", "must have 3 values"),
    ("row after blank line", "a.csv", raw(HEADER + "0,0,0\n\n1,0\n"), "row 4", "must have 3 values"),
    ("word", "a.csv", raw(HEADER + "0,0,0\n1,fast,0\n"), "'right_rad_per_s' row 3", "is not a number ('fast')"),
    ("empty cell", "a.csv", raw(HEADER + "0,0,0\n1,,0\n"), "'right_rad_per_s' row 3", "is not a number"),
    ("python expression", "a.csv", raw(HEADER + "0,0,0\n1,2*3,0\n"), "'right_rad_per_s' row 3", "is not a number"),
    ("nan", "a.csv", raw(HEADER + "0,0,0\n1,0,nan\n"), "'left_rad_per_s'", "must be finite"),
    ("inf", "a.csv", raw(HEADER + "0,0,0\ninf,0,0\n"), "'time_s'", "must be finite"),
    ("overflowing number", "a.csv", raw(HEADER + "0,0,0\n1,1e999,0\n"), "'right_rad_per_s'", "must be finite"),
    ("decreasing time", "a.csv", raw(HEADER + "0,0,0\n1,0,0\n0.5,0,0\n"), "'time_s'", "strictly increasing"),
    ("repeated time", "a.csv", raw(HEADER + "0,0,0\n1,0,0\n1,0,0\n"), "'time_s'", "strictly increasing"),
    ("negative start", "a.csv", raw(HEADER + "-1,0,0\n1,0,0\n"), "'time_s'", "start at >= 0 s"),
    ("time in ms", "a.csv", raw(HEADER + "0,0,0\n20,1,1\n40000,1,1\n"), "'time_s'", "must end at <= 3600 s"),
    ("samples too close", "a.csv", raw(HEADER + "0,0,0\n1e-9,0,0\n"), "'time_s'", ">= 1e-06 s apart"),
    ("absurd speed", "a.csv", raw(HEADER + "0,0,0\n1,600,0\n"), "'right_rad_per_s'", "|speed| <= 60 rad/s"),
    ("speeds in rpm", "a.csv", raw(HEADER + "0,0,0\n1,95.5,95.5\n"), "'right_rad_per_s'", "|speed| <= 60 rad/s"),
    ("t_s header, bad time", "a.csv", raw("t_s,right_rad_per_s,left_rad_per_s\n0,0,0\n0,0,0\n"), "'t_s'",
     "strictly increasing"),
    ("not UTF-8", "a.csv", raw(HEADER.encode() + b"0,0,0\n1,\xe9,0\n"), "not a readable CSV file", "expected header"),
    ("NUL byte", "a.csv", raw(HEADER + "0,0,0\n1,\0,0\n"), "'right_rad_per_s' row 3", "is not a number"),
    ("missing file", "nowhere.csv", None, "file not found", "expected header 'time_s,right_rad_per_s"),
    ("unknown suffix", "a.txt", raw(HEADER + GOOD_ROWS), "unsupported file suffix '.txt'", "allowed: '.mat', '.csv'"),
    ("no suffix", "speeds", raw(HEADER + GOOD_ROWS), "unsupported file suffix ''", "allowed: '.mat', '.csv'"),
    ("folder", "folder.csv", lambda p: p.mkdir(), "not a regular file", "expected header"),
]


@pytest.mark.parametrize("case_id, name, writer, field, allowed", MAT_CASES + CSV_CASES,
                         ids=[c[0] for c in MAT_CASES + CSV_CASES])
def test_bad_recorded_input(tmp_path: Path, case_id: str, name: str, writer, field: str | None,
                            allowed: str | None) -> None:
    path = tmp_path / name
    if writer is not None:
        writer(path)
    if field is None:  # a tolerated variant: it loads
        assert SprocketSpeedProfile.load(path).time_s.size == T.size
        return
    with pytest.raises(InputError) as info:
        SprocketSpeedProfile.load(path)
    message = str(info.value)
    assert type(info.value) is RecordedInputError
    assert len(message.splitlines()) == 1, message
    assert message.startswith(f"{name}: "), message
    assert field in message and allowed in message, message


def test_command_descriptions_are_not_taken_for_file_names() -> None:
    """A source description with a slash ('rad/s') is named whole, not cut at the slash."""
    with pytest.raises(InputError) as info:
        SprocketSpeedProfile(np.array([0.0, 1.0]), np.array([0.0, 99.0]), np.zeros(2), "both sprockets at 99 rad/s")
    assert str(info.value).startswith("both sprockets at 99 rad/s: field 'right_rad_per_s'")
