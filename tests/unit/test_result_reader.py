"""Issue 34, class 4: one reader checks a result file's layout before it reads any data, and
every command that takes a result file refuses a hostile one in one line with exit 2 (no hang,
no memory exhaustion, no crash)."""
from __future__ import annotations

import os

import h5py
import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.io.results import Result, ResultFileError
from deadline import outcome_within  # tests/deadline.py


def _good(path, n=5):
    with h5py.File(path, "w") as f:
        f["time_s"] = np.arange(n, dtype=float) * 0.01
        f["chassis/velocity_vehicle_m_per_s"] = np.zeros((n, 3))
        f.attrs["total_mass_kg"] = 180.0
        f.attrs["summary"] = "{}"
    return path


def _hostile(tmp_path, kind: str):
    path = tmp_path / f"{kind.replace(' ', '_')}.h5"
    _good(path)
    with h5py.File(path, "a") as f:
        if kind == "virtual self-reference":
            layout = h5py.VirtualLayout(shape=(5,), dtype=float)
            layout[:] = h5py.VirtualSource(str(path), "time_s", shape=(5,))
            f.create_virtual_dataset("chassis/echo", layout)
        elif kind == "external FIFO":
            fifo = tmp_path / "raw.fifo"
            os.mkfifo(fifo)
            f.create_dataset("chassis/raw", shape=(5,), dtype=float, external=[(str(fifo), 0, 40)])
        elif kind == "huge declared chunks":
            f.create_dataset("chassis/huge", shape=(10 ** 10,), dtype=float, chunks=(2 ** 16,), compression="gzip")
        elif kind == "object strings":
            f.create_dataset("chassis/words", data=np.array(["a", "b"], dtype=object), dtype=h5py.string_dtype())
        elif kind == "mass not a number":
            f.attrs["total_mass_kg"] = "heavy"
        elif kind == "mass a boolean":
            f.attrs["total_mass_kg"] = True
        elif kind == "broken JSON":
            f.attrs["summary"] = "{not json"
    return path


HOSTILE = ["virtual self-reference", "external FIFO", "huge declared chunks", "object strings", "mass not a number",
           "mass a boolean", "broken JSON"]


@pytest.mark.parametrize("kind", HOSTILE)
def test_a_hostile_layout_is_refused_before_any_data_is_read(tmp_path, kind):
    path = _hostile(tmp_path, kind)
    outcome = [str(x) for x in outcome_within(lambda: (Result.from_hdf5(path), "read")[1], catch=(ResultFileError,))]
    assert len(outcome) == 1 and outcome[0] != "read", kind
    assert "not a result file of this toolkit" in outcome[0] and "\n" not in outcome[0]


@pytest.mark.parametrize("kind", ["huge declared chunks", "broken JSON"])
@pytest.mark.parametrize("command", ["plot", "export", "compaction", "animate", "report", "terrain-state"])
def test_every_reading_command_gives_one_line_and_exit_2(tmp_path, capsys, kind, command):
    path = str(_hostile(tmp_path, kind))
    folder = tmp_path / "run"
    folder.mkdir()
    os.replace(path, folder / "result.h5")
    path = str(folder / "result.h5")
    argv = {"plot": ["plot", path, "--out", str(tmp_path / "o")],
            "export": ["export", path, "--csv", str(tmp_path / "o")],
            "compaction": ["compaction", path, "--out", str(tmp_path / "o")],
            "animate": ["animate", path, "--out", str(tmp_path / "o.gif")],
            "report": ["report", str(folder), "--out", str(tmp_path / "report.html")],
            # a soil with memory continued from a file: refused before the model is built
            "terrain-state": ["run", "straight", "--terrain", "sandy_loam_paper_plastic", "--terrain-state", path,
                              "--out", str(tmp_path / "o"), "--quiet"]}[command]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "not a result file" in err, err


def test_times_that_run_backwards_or_channels_of_another_length_are_not_a_result(tmp_path):
    path = _good(tmp_path / "backwards.h5")
    with h5py.File(path, "a") as f:
        f["time_s"][...] = np.array([0.0, 0.02, 0.01, 0.03, 0.04])
    assert "runs backwards" in Result.from_hdf5(path).first_invalid_channel()
    path = _good(tmp_path / "rows.h5")
    with h5py.File(path, "a") as f:
        f["chassis/short"] = np.zeros(3)
    assert "has 3 rows" in Result.from_hdf5(path).first_invalid_channel()
    assert Result.from_hdf5(_good(tmp_path / "good.h5")).first_invalid_channel() is None
