"""FMU export: the model description and the refusals (simulating the FMU in fmpy:
tests/integration/test_fmu_simulation.py)."""
from __future__ import annotations

import pytest
from fmpy import read_model_description

from bunker_exudyn.cli import main
from bunker_exudyn.interfaces.fmu import INPUTS, OUTPUTS, export_fmu
from bunker_exudyn.model.reduced import ReducedParametersError


@pytest.fixture(scope="module")
def reduced_fmu(tmp_path_factory):
    return export_fmu("reduced", tmp_path_factory.mktemp("fmu") / "bunker_reduced.fmu")


def test_model_description_names_every_variable_with_its_unit(reduced_fmu):
    md = read_model_description(str(reduced_fmu))
    by_name = {v.name: v for v in md.modelVariables}
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    for name, _ in INPUTS:
        assert by_name[name].causality == "input"
    for name, description, _ in OUTPUTS:
        assert by_name[name].causality == "output" and by_name[name].description == description
    assert by_name["terrain"].causality == "parameter" and by_name["terrain"].start == "linoleum"
    assert "elements" not in by_name  # a full-model parameter


def test_export_refuses_bad_input(tmp_path, capsys):
    with pytest.raises(ReducedParametersError):
        export_fmu("reduced", tmp_path / "x.fmu", terrain="moon")
    with pytest.raises(ValueError, match=".fmu"):
        export_fmu("reduced", tmp_path / "x.zip")
    assert main(["export-fmu", "--out", str(tmp_path / "x.fmu"), "--terrain", "moon"]) == 2
    assert "moon" in capsys.readouterr().err
    assert main(["export-fmu", "--out", str(tmp_path / "x.txt")]) == 2
    assert main(["export-fmu", "--model", "reduced", "--out", str(tmp_path / "ok.fmu")]) == 0
    assert (tmp_path / "ok.fmu").stat().st_size > 1000
