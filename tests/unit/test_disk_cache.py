"""The on-disk cache (io/disk_cache.py): values come back exactly; an entry that is damaged, or a
folder that cannot be written, only means the value is computed (the layouts it keeps:
tests/model/test_layout_cache.py)."""
from __future__ import annotations

import json

from bunker_exudyn.io.disk_cache import CACHE_VARIABLE, cache_folder, cached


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
    assert json.loads(entry.read_text())[1] == 0.1 + 0.2  # replaced by a good entry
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
    change in any module gives another folder. NUMBA_CACHE_DIR of the user wins, and an empty
    BUNKER_EXUDYN_CACHE_DIR leaves numba its own cache."""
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
    assert numba_cache_directory({CACHE_VARIABLE: ""}, tree) is None
    # this process compiles into the folder of its own source
    want = numba_cache_directory()
    assert want is None or numba.config.CACHE_DIR == str(want)
    assert numba_cache_directory(environ, PACKAGE_ROOT).name == numba_cache_directory(environ).name
