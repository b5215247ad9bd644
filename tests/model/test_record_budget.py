"""A run whose recorded channels would exceed the memory budget is refused before it starts
(issue 18, class 4), with the same rule for element fields on and off."""
from __future__ import annotations

import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.schema import MEMORY_BUDGET_VARIABLE
from bunker_exudyn.simulation.study import Study, StudyError, rest_inputs


def test_recording_over_the_budget_is_refused_and_without_element_fields_it_fits(params, monkeypatch):
    # N = 40: one sample with element fields is 16 B x (200 + 80 x 36) = 49 kB; 0.05 s of settling
    # and 1 s every 0.01 s is 106 samples, 5.2 MB: over a budget of 4 MiB; without element fields 0.3 MB
    monkeypatch.setenv(MEMORY_BUDGET_VARIABLE, str(4 / 1024))
    study = Study("rest", params, FlatTerrain(load_soil("linoleum")), rest_inputs(1.0), duration_s=1.0,
                  elements_per_track=40, settle_s=0.05, record_element_fields=True)
    with pytest.raises(StudyError, match=r"recording 1 s with element fields every 0\.01 s would need about "
                                         r"0\.00\d+ GiB, above the memory budget"):
        study.run()
    short = Study("rest", params, FlatTerrain(load_soil("linoleum")), rest_inputs(0.02), duration_s=0.02,
                  elements_per_track=40, settle_s=0.05, record_element_fields=False)
    assert short.run().completed
