"""The package's folders are layers: a module imports only from its own layer or the ones below.

Order (floor first): jit and schema helpers, params and io, physics, model, simulation, studies,
interfaces (Gymnasium, FMU, ROS), cli. Checked on every import statement of the source
(function-level imports included), so a new import that runs up a layer fails here. Also: only the CLI uses argparse.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

import bunker_exudyn

PACKAGE = Path(bunker_exudyn.__file__).resolve().parent
RANK = {"jit": 0, "schema": 0, "data": 0, "params": 1, "io": 1, "physics": 2, "model": 3, "simulation": 4, "studies": 5,
        "interfaces": 6, "cli": 7, "__main__": 8}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _imports(path: Path) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("bunker_exudyn"):
            if node.module == "bunker_exudyn":
                found += [(node.lineno, f"bunker_exudyn.{a.name}") for a in node.names]
            else:
                found.append((node.lineno, node.module))
        elif isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.startswith("bunker_exudyn")]
    return found


SOURCES = sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_module_belongs_to_a_layer():
    for path in SOURCES:
        rel = path.relative_to(PACKAGE)
        if len(rel.parts) == 1 and rel.name != "__init__.py":
            assert rel.stem in RANK, f"{rel}: top-level module outside the layer table"
        elif len(rel.parts) > 1:
            assert rel.parts[0] in RANK, f"{rel}: folder {rel.parts[0]} is not a layer"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_no_import_runs_up_a_layer(path: Path):
    rel = path.relative_to(PACKAGE)
    if rel.parts == ("__init__.py",):
        return
    own = rel.parts[0] if len(rel.parts) > 1 else rel.stem
    for line, module in _imports(path):
        target = _layer(module)
        if target is None or target == own:
            continue
        assert RANK.get(target, 0) <= RANK[own], f"{rel}:{line} imports {module} (layer {target} above {own})"
        assert RANK.get(target, 0) < RANK[own] or RANK[own] == 0, \
            f"{rel}:{line} imports {module}: layers {own} and {target} stand side by side, neither may import the other"


def test_only_the_cli_uses_argparse():
    for path in SOURCES:
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] == "cli":
            continue
        text = path.read_text()
        assert "getattr(args" not in text and "argparse" not in text, rel


#: Longest module of the package (issue 32: a module a newcomer can read whole). [lines]
MAX_MODULE_LINES = 600


def test_no_module_is_longer_than_a_newcomer_reads_whole():
    long = {str(p.relative_to(PACKAGE)): n for p in SOURCES
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"over {MAX_MODULE_LINES} lines (split by job): {long}"
