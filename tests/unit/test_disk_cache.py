"""The on-disk cache (io/disk_cache.py): values come back exactly; an entry that is damaged, or a
folder that cannot be written, only means the value is computed (the layouts it keeps:
tests/model/test_layout_cache.py)."""
from __future__ import annotations

import json

import os

import pytest

from bunker_exudyn.io.disk_cache import CACHE_VARIABLE, MAX_ENTRY_BYTES, cache_folder, cached
from deadline import outcome_within  # tests/deadline.py


def _counting():
    calls = []

    def compute():
        calls.append(1)
        return [1.0, 0.1 + 0.2, 1e-300]
    return calls, compute


def test_a_kept_value_is_returned_exactly_and_computed_once(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_VARIABLE, str(tmp_path))
    calls, compute = _counting()
    first = cached("k", "key", compute, list, list)
    second = cached("k", "key", compute, list, list)
    assert first == second == [1.0, 0.1 + 0.2, 1e-300] and len(calls) == 1
    assert cached("k", "other key", compute, list, list) == first and len(calls) == 2


def test_a_damaged_entry_or_an_unwritable_folder_only_costs_the_computation(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_VARIABLE, str(tmp_path))
    calls, compute = _counting()
    cached("k", "key", compute, list, list)
    (entry,) = (tmp_path / "k").glob("*.json")
    entry.write_text('{"half": ')
    assert cached("k", "key", compute, list, list)[1] == 0.1 + 0.2 and len(calls) == 2
    assert json.loads(entry.read_text())["value"][1] == 0.1 + 0.2  # replaced by a good entry
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv(CACHE_VARIABLE, str(blocker))  # a file where the folder should be
    assert cached("k", "key", compute, list, list) == [1.0, 0.1 + 0.2, 1e-300] and len(calls) == 3
    monkeypatch.setenv(CACHE_VARIABLE, "")
    assert cache_folder() is None
    cached("k", "key", compute, list, list)
    assert len(calls) == 4


def test_compiled_kernels_are_kept_per_version_of_the_whole_source(tmp_path):
    """Numba checks a cached kernel only against the file that defines it, so a kernel that
    inlines a law of another module kept the old law after that module changed (issue 30). The
    kernels are therefore kept in a folder named by the hash of the whole package source: a
    change in any module gives another folder. NUMBA_CACHE_DIR of the user wins; with the other
    caches off (BUNKER_EXUDYN_CACHE_DIR empty) the kernels stay in the default place."""
    import numba

    from bunker_exudyn.jit import PACKAGE_ROOT, numba_cache_directory
    tree = tmp_path / "package"
    (tree / "physics").mkdir(parents=True)
    (tree / "physics" / "law.py").write_text("def law(x):\n    return x\n")
    (tree / "kernel.py").write_text("def kernel(x):\n    return x\n")
    environ = {CACHE_VARIABLE: str(tmp_path / "cache")}
    first = numba_cache_directory(environ, tree)
    assert first.parent == tmp_path / "cache" / "numba"
    (tree / "physics" / "law.py").write_text("def law(x):\n    return 2 * x\n")  # only the callee changes
    second = numba_cache_directory(environ, tree)
    assert second != first and second.parent == first.parent
    assert numba_cache_directory({**environ, "NUMBA_CACHE_DIR": "/elsewhere"}, tree) is None
    off = numba_cache_directory({CACHE_VARIABLE: "", "XDG_CACHE_HOME": str(tmp_path / "xdg")}, tree)
    assert off == tmp_path / "xdg" / "bunker-exudyn" / "numba" / second.name  # never numba's stale-prone default
    # this process compiles into the folder of its own source
    want = numba_cache_directory()
    assert want is None or numba.config.CACHE_DIR == str(want)
    assert numba_cache_directory(environ, PACKAGE_ROOT).name == numba_cache_directory(environ).name


def _entry_path(tmp_path, monkeypatch):
    """The folder set up and the path of the entry of key "key" (made once, then returned)."""
    monkeypatch.setenv(CACHE_VARIABLE, str(tmp_path))
    cached("k", "key", lambda: [1.0], list, list)
    (entry,) = (tmp_path / "k").glob("*.json")
    return entry


def _strict(value):
    """A decoder that checks what it reads (as a cache's user must): a list of floats."""
    if not isinstance(value, list) or not all(type(x) is float for x in value):
        raise ValueError("not a list of floats")
    return value


@pytest.mark.parametrize("planted", ["list for a mapping", "boolean for a number", "another key's entry",
                                     "old format", "NaN", "deep nesting", "not UTF-8"])
def test_a_hostile_entry_is_computed_and_replaced(tmp_path, monkeypatch, planted):
    """Issue 34, class 3: whatever an entry file holds, a run only gets slower. A wrong type, a
    boolean where a number belongs, the entry of another key under this key's name, the format
    before issue 34, NaN, nesting beyond the parser, bytes that are not UTF-8: the value is
    computed, and a good entry written in its place."""
    entry = _entry_path(tmp_path, monkeypatch)
    good = json.loads(entry.read_text())
    texts = {
        "list for a mapping": json.dumps([good]),
        "boolean for a number": json.dumps({**good, "value": [True]}),
        "another key's entry": json.dumps({**good, "key": "another key", "value": [9.0]}),
        "old format": json.dumps([9.0]),
        "NaN": '{"schema": 1, "key": "key", "value": [NaN]}',
        "deep nesting": "[" * 100000 + "]" * 100000,
    }
    if planted == "not UTF-8":
        entry.write_bytes(b"\xff\xfe\x00")
    else:
        entry.write_text(texts[planted])
    calls = []
    assert cached("k", "key", lambda: calls.append(1) or [2.0], list, _strict) == [2.0] and calls == [1]
    assert json.loads(entry.read_text())["value"] == [2.0]


def test_an_entry_that_is_no_regular_file_neither_hangs_nor_exhausts_memory(tmp_path, monkeypatch):
    """A FIFO in the entry's place is not waited on; a symlink (to an endless device, or to any
    file) is not followed; an oversized file is not read; each is replaced by a good entry. The
    FIFO case runs in a thread with a deadline, so a regression fails instead of hanging."""
    entry = _entry_path(tmp_path, monkeypatch)
    for plant in ("fifo", "symlink to /dev/zero", "symlink to a good entry", "oversized"):
        entry.unlink()
        if plant == "fifo":
            os.mkfifo(entry)
        elif plant == "symlink to /dev/zero":
            entry.symlink_to("/dev/zero")
        elif plant == "symlink to a good entry":
            other = tmp_path / "elsewhere.json"
            other.write_text(json.dumps({"schema": 1, "key": "key", "value": [9.0]}))
            entry.symlink_to(other)
        else:
            entry.write_text(json.dumps({"schema": 1, "key": "key", "value": [0.5] * (MAX_ENTRY_BYTES // 4)}))
        got = outcome_within(lambda: cached("k", "key", lambda: [3.0], list, _strict))
        assert got == [[3.0]], plant
        assert entry.is_file() and not entry.is_symlink(), plant
        assert json.loads(entry.read_text())["value"] == [3.0], plant
