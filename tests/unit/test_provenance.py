"""Provenance identifies the code that ran, also outside a git checkout."""
from __future__ import annotations

import shutil
from pathlib import Path

import bunker_exudyn

from bunker_exudyn.io import results


def test_source_hash_covers_every_module_of_the_package(tmp_path):
    """The recorded hash is the tree hash of the installed package; it changes when a module deep
    in a sub-package changes or is added, and not when a data file changes."""
    package = Path(bunker_exudyn.__file__).resolve().parent
    copy = tmp_path / "bunker_exudyn"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert results.provenance()["source_sha256"] == results.source_sha256() == results.tree_sha256(copy)
    law = copy / "physics" / "laws" / "pressure.py"
    law.write_bytes(law.read_bytes() + b"\n")
    changed = results.tree_sha256(copy)
    assert changed != results.source_sha256()
    (copy / "studies" / "extra.py").write_text("x = 1\n")
    assert results.tree_sha256(copy) != changed
    added = results.tree_sha256(copy)
    vehicle = copy / "data" / "vehicles" / "bunker_pro.toml"
    vehicle.write_text(vehicle.read_text() + "\n")
    assert results.tree_sha256(copy) == added


def test_commit_is_recorded_only_for_this_projects_own_tracked_files(tmp_path, monkeypatch):
    """A package file tracked by the enclosing repository gives its commit and a dirty flag; an
    untracked copy inside a repository (an installed package in a checkout's .venv, a copy
    dropped into another project) gives 'unknown', not that repository's commit."""
    import subprocess
    from types import SimpleNamespace

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(tmp_path), *args], capture_output=True, text=True, check=True,
                              env={"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
                                   "GIT_COMMITTER_EMAIL": "t@t", "PATH": "/usr/bin:/bin:/usr/local/bin"}).stdout.strip()

    package = tmp_path / "bunker_exudyn"
    package.mkdir()
    (package / "__init__.py").write_text("x = 1\n")
    git("init", "-q")
    git("add", "bunker_exudyn/__init__.py")
    git("commit", "-q", "-m", "c")
    head = git("rev-parse", "HEAD")

    def state_for(file: Path):
        monkeypatch.setattr(results, "bunker_exudyn", SimpleNamespace(__file__=str(file)))
        results.git_state.cache_clear()
        return results.git_state()

    try:
        assert state_for(package / "__init__.py") == (head, False)
        (package / "__init__.py").write_text("x = 2\n")
        assert state_for(package / "__init__.py") == (head, True)
        copy = tmp_path / "venv" / "site-packages" / "bunker_exudyn"
        copy.mkdir(parents=True)
        (copy / "__init__.py").write_text("x = 1\n")
        assert state_for(copy / "__init__.py") == ("unknown", None)
    finally:
        results.git_state.cache_clear()
