"""Every `bunker-exudyn ...` command the README and docs/ print (code blocks and inline code)
against the CLI's own parser (issue 35: a documented command must not break unseen; the broken
`--terrain-state RESULT.h5` of docs/soil_memory.md failed exactly here).

* A concrete command (no placeholder) must parse as printed; one printed without its required
  arguments (``bunker-exudyn run step-steer`` in a sentence) must fail for that reason only.
* A synopsis (``run STUDY --out DIR [--elements N]``, ``--model reduced|full``) must name its
  command and only options that command has.

What this tier does not do: run the commands (the integration tier runs each kind of command on
short horizons; a full-length run of every documented block would take hours).
"""
from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import pytest

from bunker_exudyn import cli
from bunker_exudyn.cli.common import UsageError

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: A token that stands for a value the reader fills in (STUDY, DIR, RESULT.h5, figNN, W2, P, ...).
PLACEHOLDER = re.compile(r"^(?:[A-Z][A-Z0-9_]*(?:\.\w+)?|fig[A-Z]+|[A-Z]+\d*)$")


def _documented_commands() -> list[tuple[str, str]]:
    """(where, command) of every command line in a code block and every inline code span."""
    found = []
    for path in DOCUMENTS:
        text = path.read_text(encoding="utf-8")
        where = str(path.relative_to(ROOT))
        for block in re.findall(r"```[a-z]*\n(.*?)```", text, re.S):
            for line in block.replace("\\\n", " ").splitlines():
                line = line.strip().removeprefix("$ ")
                if line.startswith("bunker-exudyn"):
                    found.append((where, line))
        for span in re.findall(r"`(bunker-exudyn(?: [^`]*)?)`", text.replace("\n", " ")):
            found.append((where, span))
    return found


def _command_part(line: str) -> str:
    """The command itself: without a trailing comment, pipe, redirection or a second command."""
    for cut in ("  (", " #", " | ", " && ", " > ", " 2>"):
        line = line.split(cut)[0]
    return line.replace("\\|", "|").strip()


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(actions[0].choices) if actions else {}


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {flag for action in parser._actions for flag in action.option_strings}


def _target(argv: list[str]) -> tuple[argparse.ArgumentParser, list[str]]:
    """The (sub)parser a command line runs and the tokens after its name."""
    parser, rest = cli.build_parser(), list(argv)
    while rest and rest[0] in _subparsers(parser):
        parser, rest = _subparsers(parser)[rest[0]], rest[1:]
    return parser, rest


COMMANDS = _documented_commands()


def test_the_docs_print_commands_of_every_kind():
    kinds = {shlex.split(_command_part(c))[1] for _, c in COMMANDS if len(shlex.split(_command_part(c))) > 1}
    assert len(COMMANDS) > 40
    assert {"run", "sweep", "validate", "report", "compaction", "export", "export-fmu", "rig"} <= kinds


@pytest.mark.parametrize("where, line", COMMANDS, ids=[f"{w}:{c[:60]}" for w, c in COMMANDS])
def test_a_documented_command_is_one_the_cli_takes(where, line):
    argv = shlex.split(_command_part(line))[1:]
    if argv in ([], ["--version"], ["COMMAND", "--help"]):
        return  # the program's own switches
    assert argv[0] in _subparsers(cli.build_parser()), f"{where}: {line!r}: no command {argv[0]!r}"
    parser, rest = _target(argv)
    flags = set(re.findall(r"--[A-Za-z][A-Za-z0-9-]*", " ".join(rest)))  # also inside [--x N] and a|b
    unknown = sorted(flags - _options(parser))
    assert not unknown, f"{where}: {line!r} names options {unknown} that the command does not have"
    synopsis = any(ch in line for ch in "[|") or "..." in line or any(PLACEHOLDER.match(t) for t in argv)
    if synopsis:
        return
    try:
        cli.build_parser().parse_args(argv)
    except (UsageError, SystemExit) as exc:
        # a command printed in a sentence without its output folder is a fragment, not an example
        assert "the following arguments are required" in str(exc), f"{where}: {line!r}: {exc}"


def _python_blocks() -> list[tuple[str, str]]:
    return [(str(path.relative_to(ROOT)), block) for path in DOCUMENTS
            for block in re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.S)]


PYTHON_BLOCKS = _python_blocks()


@pytest.mark.parametrize("where, block", PYTHON_BLOCKS, ids=[f"{w}:{k}" for k, (w, _) in enumerate(PYTHON_BLOCKS)])
def test_a_documented_python_block_compiles_and_its_imports_resolve(where, block):
    """Each ```python block compiles, and what it imports from the package exists (a renamed module
    or function breaks here); the README's stepping example also runs (test_readme_example.py)."""
    import ast
    import importlib
    import importlib.util
    tree = ast.parse(block, filename=where)  # a syntax error fails here
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("bunker_exudyn"):
            module = importlib.import_module(node.module)
            for alias in node.names:
                assert hasattr(module, alias.name) or importlib.util.find_spec(f"{node.module}.{alias.name}"), \
                    f"{where}: {node.module} has no {alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("bunker_exudyn"):
                    importlib.import_module(alias.name)
    # attributes used on the package root (bx.load, bunker_exudyn.to_dataframe)
    import bunker_exudyn
    roots = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
             if a.name == "bunker_exudyn"}
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in roots:
            assert hasattr(bunker_exudyn, node.attr), f"{where}: bunker_exudyn has no {node.attr}"
