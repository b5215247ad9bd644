"""The commands and python blocks the README and docs/ print, for the docs tiers
(tests/unit/test_doc_commands.py parses them, tests/integration/test_doc_commands_run.py runs them)."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: A token that stands for a value the reader fills in (STUDY, DIR, RESULT.h5, figNN, W2, P, ...).
PLACEHOLDER = re.compile(r"^(?:[A-Z][A-Z0-9_]*(?:\.\w+)?|fig[A-Z]+|[A-Z]+\d*)$")


def documented_commands() -> list[tuple[str, str]]:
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


def command_part(line: str) -> str:
    """The command itself: without a trailing comment, pipe, redirection or a second command."""
    for cut in ("  (", " #", " | ", " && ", " > ", " 2>"):
        line = line.split(cut)[0]
    return line.replace("\\|", "|").strip()


def arguments(line: str) -> list[str]:
    """The command's arguments after ``bunker-exudyn``."""
    return shlex.split(command_part(line))[1:]


def is_synopsis(line: str) -> bool:
    """A command with options in brackets, alternatives, ``...`` or a placeholder token."""
    return (any(ch in line for ch in "[|") or "..." in line
            or any(PLACEHOLDER.match(t) for t in arguments(line)))


def python_blocks() -> list[tuple[str, str]]:
    """(where, code) of every ```python block."""
    return [(str(path.relative_to(ROOT)), block) for path in DOCUMENTS
            for block in re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.S)]
