"""The worked examples of docs/formats.md are real files: every fenced block that starts with
``# file: NAME`` is written into a folder and loaded by the toolkit's own readers (terrain, soil,
sweep), and the values the page states about them are checked."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import GridTerrain, StepTerrain
from bunker_exudyn.params.terrain_files import list_terrains, load_terrain
from bunker_exudyn.studies.runs.sweep import load_spec
from bunker_exudyn.studies.runs.sweep.spec import builtin_sweeps

DOCS = Path(__file__).resolve().parents[2] / "docs"
DATA = Path(__file__).resolve().parents[2] / "src" / "bunker_exudyn" / "data"
_BLOCK = re.compile(r"^```[a-z]*\n# file: (\S+)\n(.*?)^```", re.S | re.M)


@pytest.fixture(scope="module")
def examples(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("formats")
    text = (DOCS / "formats.md").read_text(encoding="utf-8")
    blocks = _BLOCK.findall(text)
    assert len(blocks) >= 6, "the worked examples of docs/formats.md were not found"
    for name, body in blocks:
        (folder / name).write_text(f"# file: {name}\n{body}", encoding="utf-8")
    return folder


def test_my_field_grid_terrain(examples):
    field = load_terrain(examples / "my_field.toml")
    assert isinstance(field, GridTerrain)
    assert field.height(0.0, 0.0) == pytest.approx(-0.04, abs=1e-12)  # the furrow's bottom, a node
    assert field.height(-1.0, 1.0) == pytest.approx(0.0, abs=1e-12)
    assert field.soil_at(2.5, 0.2).name == "heavy_clay_wes"  # the wet patch between x = 2 and 3 m
    assert field.soil_at(0.5, 0.2).name == "sandy_loam_paper"


def test_my_clay_soil_and_its_kerb(examples):
    clay = load_soil(examples / "my_clay.toml")
    assert clay.k_c_N_per_m_n1 == pytest.approx(13190.0) and clay.cohesion_Pa == pytest.approx(4140.0)
    assert clay.unloading_k0_Pa_per_m == pytest.approx(2.0e8)  # a soil with memory
    kerb = load_terrain(examples / "my_step.toml")
    assert isinstance(kerb, StepTerrain)
    assert kerb.height(1.0, 0.0) == pytest.approx(0.10) and kerb.height(0.0, 0.0) == pytest.approx(0.0, abs=1e-9)
    assert kerb.soil_at(1.0, 0.0).name == "my_clay"


def test_my_grouser_sweep(examples):
    spec = load_spec(examples / "my_grousers.toml")
    assert len(spec.points) == 3
    assert [p["belt.grouser_height_m"] for p in spec.points] == [0.008, 0.0125, 0.018]


def test_shipped_files_point_at_the_format_page():
    """The headers of the built-in terrain and sweep files name docs/formats.md, not a module."""
    for path in [DATA / "terrains" / f"{name}.toml" for name in list_terrains()] + list(builtin_sweeps().values()):
        head = path.read_text(encoding="utf-8").splitlines()[0]
        assert "docs/formats.md" in head, (path.name, head)
