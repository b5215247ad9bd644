"""The documented commands and python blocks run (issue 35; tests/doc_running.py says how, and
what is substituted): every document but docs/formats.md and docs/validation.md, whose commands
tests/integration/test_doc_commands_run_studies.py runs (the two files share the test workers),
then every python block."""
from __future__ import annotations

import pytest

from doc_blocks import arguments  # tests/doc_blocks.py
from doc_running import make_workspace, python_blocks_to_run, run_block, run_command, runnable  # tests/doc_running.py

#: The documents of the other file. [-]
STUDIES = ("docs/formats.md", "docs/validation.md")
COMMANDS = runnable(exclude=STUDIES)
BLOCKS = python_blocks_to_run()


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    return make_workspace(tmp_path_factory.mktemp("reader"))


def test_every_runnable_command_is_run_by_one_of_the_two_files():
    both = runnable()
    assert sorted(both) == sorted(COMMANDS + runnable(documents=STUDIES))
    kinds = {arguments(line)[0] for _, line in both}
    assert {"run", "sweep", "report", "export-fmu"} <= kinds, kinds


@pytest.mark.parametrize("where, line", COMMANDS, ids=[f"{w}:{' '.join(arguments(c))[:50]}" for w, c in COMMANDS])
def test_a_documented_command_runs(where, line, workspace, monkeypatch, capsys):
    run_command(where, line, workspace, monkeypatch, capsys)


@pytest.mark.parametrize("where, code", BLOCKS, ids=[f"{w}:{k}" for k, (w, _) in enumerate(BLOCKS)])
def test_a_documented_python_block_runs(where, code, workspace):
    """After this file's commands: the FMU the fmpy block drives and the run the results block
    loads were made by them."""
    run_block(where, code, workspace, COMMANDS)
