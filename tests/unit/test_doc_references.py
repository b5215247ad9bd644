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


#: Where code is named: the package and its tests, benchmarks, docs and README.
CODE_NAMING = [p for p in (*SOURCES, *(ROOT / "docs").glob("*.md"), ROOT / "README.md") if p.suffix in (".py", ".md", ".toml")]
FILE_REFERENCE = re.compile(r"(?<![\w/.-])((?:[a-z_0-9]+/)+[a-z_0-9]+\.py)\b")
DOTTED_REFERENCE = re.compile(r"\bbunker_exudyn(?:\.[A-Za-z_]\w*)+")
ROLE_REFERENCE = re.compile(r":(?:func|mod|class|data|meth|attr|exc):`~?([A-Za-z_][\w.]*)`")


def _resolves(dotted: str) -> bool:
    """True if ``dotted`` names a module, or an attribute (a dataclass field too) of one."""
    import dataclasses
    import importlib
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            fields = {f.name for f in dataclasses.fields(obj)} if dataclasses.is_dataclass(obj) else set()
            if name in fields:
                return name == parts[-1]
            if not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


def _module_contexts(path: Path) -> list[str]:
    """Prefixes a Sphinx role in ``path`` may be relative to: none, the package, and the file's
    own module and its parents (for a file of the package)."""
    contexts = ["", "bunker_exudyn."]
    relative = path.relative_to(ROOT)
    if relative.parts[0] == "src":
        parts = list(relative.with_suffix("").parts[1:])
        if parts[-1] == "__init__":
            parts.pop()
        contexts += [".".join(parts[:i]) + "." for i in range(len(parts), 0, -1)]
    return contexts


def test_code_named_in_the_source_and_the_docs_exists():
    """Issue 32: docstrings, comments and pages named modules that no longer existed. Every file
    path of the repository (``model/compiled_forces.py``, ``tests/unit/x.py``), every dotted
    ``bunker_exudyn.*`` name and every Sphinx role (``:func:`...```, relative to its module)
    must name what is there."""
    stale = []
    for path in CODE_NAMING:
        text = path.read_text(encoding="utf-8")
        for m in FILE_REFERENCE.finditer(text):
            ref = m.group(1)
            if not any((base / ref).exists() for base in (ROOT, ROOT / "src", ROOT / "src" / "bunker_exudyn", ROOT / "tests")):
                stale.append(f"{path.relative_to(ROOT)}: {ref}")
        for m in DOTTED_REFERENCE.finditer(text):
            if not _resolves(m.group(0)):
                stale.append(f"{path.relative_to(ROOT)}: {m.group(0)}")
        if path.suffix == ".py":
            for m in ROLE_REFERENCE.finditer(text):
                if "." in m.group(1) and not any(_resolves(c + m.group(1)) for c in _module_contexts(path)):
                    stale.append(f"{path.relative_to(ROOT)}: role {m.group(1)}")
    assert not stale, stale


_ROLE = re.compile(r":(func|class|mod|data|meth|attr|exc):`~?([A-Za-z_][\w.]*)`")


def _chain(obj, parts):
    import dataclasses
    for name in parts:
        if isinstance(obj, type) and dataclasses.is_dataclass(obj) and name in {f.name for f in dataclasses.fields(obj)}:
            obj = None  # a dataclass field without a class-level default
            continue
        obj = getattr(obj, name)
    return obj


def _role_target_resolves(module, target: str) -> bool:
    """As Sphinx would look a target up: absolute, else in the module (its names and the methods
    and attributes of its classes), else below the package, else as a module of its own."""
    import inspect
    if target.startswith("bunker_exudyn"):
        return _resolves(target)
    parts = target.split(".")
    for scope in [module] + [cls for _, cls in inspect.getmembers(module, inspect.isclass)]:
        try:
            _chain(scope, parts)
            return True
        except AttributeError:
            pass
    return _resolves(f"bunker_exudyn.{target}") or _resolves(target)


def test_every_code_reference_of_a_docstring_resolves():
    """Issue 32: a ``:func:`` / ``:class:`` / ``:mod:`` / ``:meth:`` / ``:attr:`` / ``:data:``
    target names code that exists (a renamed or moved function breaks here, not in a reader's
    hands)."""
    import importlib
    package = ROOT / "src" / "bunker_exudyn"
    stale = []
    for path in sorted(p for p in package.rglob("*.py") if p.name != "__main__.py"):
        text = path.read_text(encoding="utf-8")
        name = ("bunker_exudyn." + ".".join(path.relative_to(package).with_suffix("").parts)).removesuffix(".__init__")
        module = importlib.import_module(name)
        stale += [f"{path.relative_to(ROOT)}:{text[:m.start()].count(chr(10)) + 1}: {m.group(0)}"
                  for m in _ROLE.finditer(text) if not _role_target_resolves(module, m.group(2))]
    assert not stale, "\n".join(stale)
