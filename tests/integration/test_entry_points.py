"""The command and the package as a fresh interpreter sees them (each test starts one: moved
from the unit tier, which runs in-process)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from bunker_exudyn import cli


def test_version_and_module_entry_point(capsys) -> None:
    """``bunker-exudyn --version`` prints the package version; ``python -m bunker_exudyn`` is the
    same command (run from a neutral folder, so the installed package is what answers)."""
    import bunker_exudyn
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"bunker-exudyn {bunker_exudyn.__version__}"
    done = subprocess.run([sys.executable, "-m", "bunker_exudyn", "--version"], capture_output=True, text=True,
                          cwd="/", timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == f"bunker-exudyn {bunker_exudyn.__version__}"


def test_the_checkout_imports_from_the_project_root():
    """A script run in the project root (the README's examples) imports the checkout's package
    with all its sub-packages (setup.cfg maps them from the top-level folders), not a
    ModuleNotFoundError for bunker_exudyn.studies."""
    root = Path(__file__).resolve().parents[2]
    code = ("import bunker_exudyn.simulation.stepping, bunker_exudyn.physics.belt, bunker_exudyn.physics.laws; "
            "from bunker_exudyn.params.vehicle import load_vehicle; load_vehicle(); "
            "print(bunker_exudyn.physics.belt.__file__)")
    done = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-500:]
    loaded = Path(done.stdout.strip())
    assert loaded.parts[-3:] == ("bunker_exudyn", "physics", "belt.py")
    assert not (root / "bunker_exudyn").exists()
