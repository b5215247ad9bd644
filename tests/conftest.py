"""Shared test fixtures: the built-in parameter set and the recorded-input folder."""
from __future__ import annotations

from pathlib import Path

import pytest

from bunker_exudyn.params.vehicle import load_vehicle

#: ../shared/data/recorded_inputs seen from the project root (never copied into the repo)
RECORDED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "recorded_inputs"


@pytest.fixture(scope="session")
def params():
    return load_vehicle()


@pytest.fixture(scope="session")
def recorded_dir() -> Path:
    if not RECORDED.is_dir():
        pytest.skip(f"recorded inputs not found at {RECORDED} (the shared/ folder beside the project)")
    return RECORDED
