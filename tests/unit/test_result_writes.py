"""Result files are written atomically and a failed write leaves neither a half file nor a .tmp."""
from __future__ import annotations

import numpy as np

from bunker_exudyn.io.results import Result


def test_a_failed_write_keeps_the_old_file_and_leaves_no_tmp(tmp_path):
    path = tmp_path / "result.h5"
    Result({"time_s": np.arange(3.0)}, {"status": "completed"}).to_hdf5(path)
    bad = Result({"time_s": np.arange(3.0), "broken": np.array([object(), object()])}, {"status": "running"})
    try:
        bad.to_hdf5(path)
    except TypeError:  # h5py cannot store Python objects: the write fails half-way
        pass
    else:
        raise AssertionError("the object channel was written")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.h5"]
    assert Result.from_hdf5(path).status == "completed"


def test_checkpoint_reports_a_failed_write_instead_of_raising(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    import pytest
    from bunker_exudyn.io.results import CheckpointWarning
    with pytest.warns(CheckpointWarning, match="the run goes on without checkpoints"):  # said once, in one line
        failure = Result({"time_s": np.arange(3.0)}, {}).checkpoint(blocker / "sub" / "result.h5")
    assert failure is not None and failure.startswith(f"checkpoint {blocker / 'sub' / 'result.h5'}: cannot write")
    assert Result({"time_s": np.arange(3.0)}, {}).checkpoint(tmp_path / "ok.h5") is None


def _crafted(path, time_s) -> str:
    import h5py
    with h5py.File(path, "w") as f:
        f.create_dataset("time_s", data=time_s)
        for name in ("chassis/velocity_vehicle_m_per_s", "chassis/angular_velocity_rad_per_s"):
            f.create_dataset(name, data=np.zeros((3, 3)))
        for name in ("inputs/sprocket_speed_right_rad_per_s", "inputs/sprocket_speed_left_rad_per_s"):
            f.create_dataset(name, data=np.zeros(3))
        f.attrs["status"] = "completed"
    return str(path)


def test_a_result_with_string_or_nan_times_is_bad_input_everywhere(tmp_path, capsys):
    """Issue 18 class 5: a ``time_s`` of strings made compaction and identify fail with exit 3."""
    from bunker_exudyn.cli import main
    cases = {"strings": (np.array([b"0", b"1", b"2"]), "holds"), "nan": (np.array([0.0, np.nan, 1.0]), "finite"),
             "matrix": (np.zeros((3, 2)), "1-D")}
    for label, (times, expected) in cases.items():
        f = _crafted(tmp_path / f"{label}.h5", times)
        for argv in (["compaction", f, "--out", str(tmp_path / "o")],
                     ["identify", "--terrain", "linoleum", "--runs", f, "--out", str(tmp_path / "p.toml")],
                     ["plot", f, "--out", str(tmp_path / "plots")]):
            assert main(argv) == 2, (label, argv)
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and f in err and expected in err, (label, argv, err)
    assert Result.from_hdf5(_crafted(tmp_path / "good.h5", np.arange(3.0))).first_invalid_channel() is None
