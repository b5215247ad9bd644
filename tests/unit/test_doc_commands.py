"""Every `bunker-exudyn ...` command the README and docs/ print (code blocks and inline code)
against the CLI's own parser (issue 35: a documented command must not break unseen; the broken
`--terrain-state RESULT.h5` of docs/soil_memory.md failed exactly here).

* A concrete command (no placeholder) must parse as printed; one printed without its required
  arguments (``bunker-exudyn run step-steer`` in a sentence) must fail for that reason only.
* A synopsis (``run STUDY --out DIR [--elements N]``, ``--model reduced|full``) must name its
  command and only options that command has.

The documented commands and python blocks also run, on short horizons:
tests/integration/test_doc_commands_run.py.
"""
from __future__ import annotations

import argparse
import re

import pytest

from bunker_exudyn import cli
from bunker_exudyn.cli.common import UsageError

from doc_blocks import arguments, documented_commands, is_synopsis, python_blocks  # tests/doc_blocks.py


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


COMMANDS = documented_commands()


def test_the_docs_print_commands_of_every_kind():
    kinds = {arguments(c)[0] for _, c in COMMANDS if arguments(c)}
    assert len(COMMANDS) > 40
    assert {"run", "sweep", "validate", "report", "compaction", "export", "export-fmu", "rig"} <= kinds


@pytest.mark.parametrize("where, line", COMMANDS, ids=[f"{w}:{c[:60]}" for w, c in COMMANDS])
def test_a_documented_command_is_one_the_cli_takes(where, line):
    argv = arguments(line)
    if argv in ([], ["--version"], ["COMMAND", "--help"]):
        return  # the program's own switches
    assert argv[0] in _subparsers(cli.build_parser()), f"{where}: {line!r}: no command {argv[0]!r}"
    parser, rest = _target(argv)
    flags = set(re.findall(r"--[A-Za-z][A-Za-z0-9-]*", " ".join(rest)))  # also inside [--x N] and a|b
    unknown = sorted(flags - _options(parser))
    assert not unknown, f"{where}: {line!r} names options {unknown} that the command does not have"
    if is_synopsis(line):
        return
    try:
        cli.build_parser().parse_args(argv)
    except (UsageError, SystemExit) as exc:
        # a command printed in a sentence without its output folder is a fragment, not an example
        assert "the following arguments are required" in str(exc), f"{where}: {line!r}: {exc}"


PYTHON_BLOCKS = python_blocks()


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
