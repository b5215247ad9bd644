"""What is not an input file is refused before it is read (issue 18, class 4): a pipe (it would
block for ever), a device (/dev/zero never ends), a file far larger than any input of its kind,
and a TOML nested deeper than the parser's recursion. Each gives one line naming the option and
exit code 2, within seconds (an alarm fails the test instead of hanging it)."""
from __future__ import annotations

import os
import signal

import pytest

from bunker_exudyn import cli
from bunker_exudyn.schema import MAX_TEXT_FILE_BYTES, check_input_file


@pytest.fixture(autouse=True)
def _no_hang():
    signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(TimeoutError("the command hung")))
    signal.alarm(60)
    yield
    signal.alarm(0)


def _bad(argv, capsys, *fragments):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.toml"
    os.mkfifo(path)
    return path


def test_a_pipe_is_refused_everywhere(fifo, tmp_path, capsys):
    out = str(tmp_path / "out")
    for argv, option in ((["run", "rest", "--params", str(fifo)], "pipe.toml"),
                         (["run", "rest", "--terrain", str(fifo)], "--terrain"),
                         (["run", "rest", "--inputs", str(fifo.rename(tmp_path / "pipe.csv"))], "pipe.csv")):
        _bad(argv + ["--out", out], capsys, option)
        fifo = tmp_path / "pipe.toml"
        if not fifo.exists():
            os.mkfifo(fifo)
    _bad(["sweep", str(fifo), "--out", out], capsys, "pipe.toml")
    csv_pipe = tmp_path / "ref.csv"
    os.mkfifo(csv_pipe)
    _bad(["run", "rest", "--reference", str(csv_pipe), "--out", out], capsys, "ref.csv")
    h5_pipe = tmp_path / "result.h5"
    os.mkfifo(h5_pipe)
    _bad(["plot", str(h5_pipe)], capsys, "result.h5")


def test_a_device_is_refused(tmp_path, capsys):
    _bad(["run", "rest", "--terrain", "/dev/zero", "--out", str(tmp_path / "o")], capsys, "--terrain", "/dev/zero")
    _bad(["run", "rest", "--params", "/dev/zero", "--out", str(tmp_path / "o")], capsys, "/dev/zero")


def test_a_huge_file_is_refused_without_parsing_it(tmp_path, capsys):
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(MAX_TEXT_FILE_BYTES + 1)  # sparse: no time to write it
    _bad(["run", "rest", "--params", str(big), "--out", str(tmp_path / "o")], capsys, "big.toml", "MiB")
    _bad(["run", "rest", "--terrain", str(big), "--out", str(tmp_path / "o")], capsys, "big.toml", "MiB")
    with pytest.raises(OSError, match="more than the 16 MiB"):
        check_input_file(big)


def test_deeply_nested_toml_is_a_one_line_error(tmp_path, capsys):
    deep = "a = " + "[" * 5000 + "]" * 5000 + "\n"
    for name, argv in (("p.toml", ["run", "rest", "--params"]), ("t.toml", ["run", "rest", "--terrain"])):
        path = tmp_path / name
        path.write_text(deep)
        _bad(argv + [str(path), "--out", str(tmp_path / "o")], capsys, name, "nested too deeply")
    spec = tmp_path / "s.toml"
    spec.write_text(deep)
    _bad(["sweep", str(spec), "--out", str(tmp_path / "o")], capsys, "s.toml", "nested too deeply")


def test_an_output_folder_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    """/proc cannot take a file even for root: refused up front (exit 2, one line), not after a
    run computed for nothing; the probe file of a writable folder is removed again."""
    from bunker_exudyn.simulation.study import Study

    def refuse(*_args, **_kwargs):
        raise AssertionError("a model was run for an unwritable --out")
    monkeypatch.setattr(Study, "run", refuse)
    for argv in (["run", "rest", "--out", "/proc"], ["run", "rest", "--out", "/proc/new/folder"],
                 ["validate", "--out", "/proc"]):
        _bad(argv, capsys, "cannot write there")
    from bunker_exudyn.cli.common import output_folder
    output_folder("--out", tmp_path / "new" / "folder")
    assert list(tmp_path.iterdir()) == []  # nothing created, no probe left behind
