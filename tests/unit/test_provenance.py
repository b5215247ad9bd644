"""Provenance identifies the code that ran, also outside a git checkout."""
from __future__ import annotations

import hashlib
import importlib
from pathlib import Path

from bunker_exudyn import results


def test_source_hash_covers_every_module_of_the_packages():
    """Recomputed independently: the hash over (package/file name, bytes) of every .py file."""
    digest = hashlib.sha256()
    count = 0
    for name in ("bunker_exudyn", "bunker_exudyn.studies", "bunker_exudyn.track", "bunker_exudyn.terramechanics"):
        folder = Path(importlib.import_module(name).__file__).resolve().parent
        for path in sorted(folder.glob("*.py")):
            digest.update(f"{name}/{path.name}\0".encode() + path.read_bytes())
            count += 1
    assert count > 20  # the sub-packages were found, not only the top level
    assert results.source_sha256() == digest.hexdigest()
    assert results.provenance()["source_sha256"] == digest.hexdigest()
