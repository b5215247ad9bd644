"""The documented commands of docs/formats.md (the worked examples: a run on my own field, my
own sweep) and docs/validation.md (the paper's studies and the report over them) run (issue 35;
tests/doc_running.py says how, and what is substituted)."""
from __future__ import annotations

import pytest

from doc_blocks import arguments  # tests/doc_blocks.py
from doc_running import make_workspace, run_command, runnable  # tests/doc_running.py

#: long: scheduled first among the slower tiers (tests/conftest.py), the documented studies: about 30-40 s on CI
pytestmark = pytest.mark.long

COMMANDS = runnable(documents=("docs/formats.md", "docs/validation.md"))


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    return make_workspace(tmp_path_factory.mktemp("reader"))


@pytest.mark.parametrize("where, line", COMMANDS, ids=[f"{w}:{' '.join(arguments(c))[:50]}" for w, c in COMMANDS])
def test_a_documented_command_runs(where, line, workspace, monkeypatch, capsys):
    run_command(where, line, workspace, monkeypatch, capsys)
