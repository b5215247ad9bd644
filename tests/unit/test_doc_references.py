"""Comments and the parameter files' sources cite the project's own documents: every ``docs/NAME.md §N`` cited in the source and
the tests names a page that exists and a section heading of it, and no comment cites a document
outside the repository."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = [p for folder in ("src", "tests", "bench") for pattern in ("*.py", "*.toml") for p in (ROOT / folder).rglob(pattern)
           if "__pycache__" not in p.parts and p.name != Path(__file__).name]
CITATION = re.compile(r"docs/(\w+)\.md((?:,? ?(?:and )?§[\d.]*\d)+)")


def _sections(page: Path) -> set[str]:
    return {m.group(1) for m in re.finditer(r"^#+ (\d+(?:\.\d+)*)\.? ", page.read_text(), re.M)}


def test_cited_sections_exist():
    missing = []
    for path in SOURCES:
        text = " ".join(path.read_text(encoding="utf-8").split())  # a citation may wrap a line
        for m in CITATION.finditer(text):
            page = ROOT / "docs" / f"{m.group(1)}.md"
            if not page.is_file():
                missing.append(f"{path.relative_to(ROOT)}: docs/{m.group(1)}.md does not exist")
                continue
            for section in re.findall(r"§([\d.]*\d)", m.group(2)):
                if section not in _sections(page):
                    missing.append(f"{path.relative_to(ROOT)}: docs/{m.group(1)}.md has no section {section}")
    assert not missing, missing


def test_no_comment_cites_a_document_outside_the_repository():
    outside = ("model_facts", "facts sheet", "terramechanics_reference", "exudyn_notes", "performance_findings",
               "../shared/reference")
    found = [f"{p.relative_to(ROOT)}: {word}" for p in SOURCES for word in outside
             if word in p.read_text(encoding="utf-8")]
    assert not found, found
