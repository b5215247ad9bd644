"""A run whose results cannot be written where asked keeps them (issue 18, class 1).

Faults, two ways: a real full disk (a 64 KiB tmpfs, mounted by the test where the machine allows
it: root in a container that may mount), and an in-process injection of the OSError a read-only
file system raises, for every file under the target folder. Independent truth: the rescued
result reopens with the run's full data and status; no ``.tmp`` is left; the exit code is the
documented write-failure code (4) and stderr names the rescue folder in one line.
"""
from __future__ import annotations

import errno
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.cli.common import EXIT_WRITE_FAILED
from bunker_exudyn.io.results import CheckpointWarning, Result
from bunker_exudyn.io.safe_files import TEMP_MARK
from tiny_sweep import tiny_rest_sweep  # tests/tiny_sweep.py

RUN = ["--duration", "0.05", "--settle-s", "0.05", "--elements", "40", "--quiet"]


def _rescued(err: str) -> Path:
    match = re.search(r"everything computed is in (\S+)\n", err)
    assert match, err
    return Path(match.group(1))


@pytest.fixture
def tiny_disk(tmp_path):
    mount = tmp_path / "tiny"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"this machine does not let the test mount a small tmpfs ({done.stderr.strip()[:80]}); "
                    f"the injected read-only fault below covers the same code")
    yield mount
    subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_disk_keeps_the_run_in_the_temporary_folder(tiny_disk, capsys):
    out = tiny_disk / "run"
    with pytest.warns(CheckpointWarning, match="the run goes on without checkpoints"):  # the first one failed
        code = main(["run", "rest", "--out", str(out), "--checkpoint-every-s", "0.001", *RUN])
    err = capsys.readouterr().err
    assert code == EXIT_WRITE_FAILED, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    rescued = _rescued(err)
    try:
        assert not rescued.is_relative_to(tiny_disk)  # next to the target was full too: the temporary folder
        result = Result.from_hdf5(rescued / "result.h5")
        assert result.completed and result["time_s"][-1] == pytest.approx(0.05, abs=1e-9)
        assert (rescued / "summary.json").is_file()
        assert not list(tiny_disk.rglob("*.tmp")) and not list(tiny_disk.rglob(f"*{TEMP_MARK}*"))  # no temporary left
    finally:
        shutil.rmtree(rescued, ignore_errors=True)


def _read_only_below(monkeypatch, target: Path) -> None:
    original = Result.to_hdf5

    def to_hdf5(self, path):
        if Path(path).resolve().is_relative_to(target.resolve()):
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return original(self, path)
    monkeypatch.setattr(Result, "to_hdf5", to_hdf5)


def test_a_read_only_target_keeps_the_run_next_to_it(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    _read_only_below(monkeypatch, out)
    code = main(["run", "rest", "--out", str(out), *RUN])
    err = capsys.readouterr().err
    assert code == EXIT_WRITE_FAILED, err
    assert "cannot write the results to" in err and "Read-only file system" in err
    assert len([line for line in err.splitlines() if line.startswith("error:")]) == 1
    rescued = _rescued(err)
    assert rescued.parent == tmp_path and rescued.name.startswith("run.rescued-")
    result = Result.from_hdf5(rescued / "result.h5")
    assert result.completed and len(result["time_s"]) == 6  # 0 to 0.05 s every 0.01 s
    assert (rescued / "ground_reaction.png").is_file()  # the plots go with it


def test_tracking_keeps_its_run_too(tmp_path, monkeypatch, capsys):
    out = tmp_path / "track"
    _read_only_below(monkeypatch, out)
    code = main(["run", "tracking", "--model", "reduced", "--out", str(out), "--duration", "1", "--quiet"])
    err = capsys.readouterr().err
    assert code == EXIT_WRITE_FAILED, err
    assert "tracking/cross_track_error_m" in Result.from_hdf5(_rescued(err) / "result.h5").channels


def test_validate_rescues_the_study_whose_folder_fails_and_goes_on(tmp_path, monkeypatch, capsys):
    out = tmp_path / "suite"
    _read_only_below(monkeypatch, out / "fig16")
    code = main(["validate", "--out", str(out), "--duration", "0.02", "--settle-s", "0.02", "--elements", "40",
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == EXIT_WRITE_FAILED, err
    assert "cannot write fig16" in err
    rescued = _rescued(err)
    assert rescued.parent == out and rescued.name.startswith("fig16.rescued-")
    assert Result.from_hdf5(rescued / "result.h5").completed
    for name in ("fig15", "fig18", "fig20", "fig21"):  # the others, those after it too, ran and were written
        assert Result.from_hdf5(out / name / "result.h5").completed
    assert (out / "report.html").is_file()


SWEEP = tiny_rest_sweep("chassis.mass_kg", [150.0, 180.0])


def test_a_sweep_rescues_points_whose_folder_fails(tmp_path, monkeypatch, capsys):
    spec, out = tmp_path / "grid.toml", tmp_path / "sweep"
    spec.write_text(SWEEP)
    _read_only_below(monkeypatch, out / "points")  # the ledger and tables can be written, the points not
    code = main(["sweep", str(spec), "--out", str(out), "--workers", "0", "--quiet"])
    err = capsys.readouterr().err
    assert code == EXIT_WRITE_FAILED, err
    lines = [line for line in err.splitlines() if line.startswith("error: a point folder")]
    assert len(lines) == 2, err
    from bunker_exudyn.studies.runs.sweep import LEDGER_NAME, Ledger
    finished = [r for r in Ledger(out / LEDGER_NAME).records() if r["event"] == "finished"]
    try:
        for record in finished:  # computed, kept and recorded: status, metrics and where the run is
            assert record["status"] == "completed" and record["metrics"]["max_sinkage_m"] >= 0.0
            assert Result.from_hdf5(record["result"]).completed
    finally:
        for record in finished:
            shutil.rmtree(record.get("written_to", ""), ignore_errors=True)


def test_a_file_size_limit_everywhere_says_the_results_are_lost(tmp_path):
    """A full disk everywhere (a 64 KiB file-size limit for the process, RLIMIT_FSIZE): no folder
    can take the result, and the run says so in one line with exit 4 instead of ending in an
    internal error; it leaves no .tmp and no empty rescue folders behind."""
    import resource
    import signal
    import sys

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond the limit then fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))
    name = f"fsz-{tmp_path.name}"
    done = subprocess.run([sys.executable, "-m", "bunker_exudyn", "run", "rest", "--out", str(tmp_path / name),
                           "--checkpoint-every-s", "0.001", *RUN], capture_output=True, text=True, preexec_fn=limit,
                          timeout=300)
    assert done.returncode == EXIT_WRITE_FAILED, done.stderr[-800:]
    errors = [line for line in done.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and errors[0].endswith("they are lost") and "File too large" in errors[0], done.stderr
    assert "Traceback" not in done.stderr
    assert not list(tmp_path.rglob("*.tmp")) and not list(tmp_path.rglob(f"*{TEMP_MARK}*"))
    assert not list(tmp_path.glob(f"{name}.rescued-*"))
    assert not list(Path(tempfile.gettempdir()).glob(f"bunker-exudyn-rescued-{name}-*"))
