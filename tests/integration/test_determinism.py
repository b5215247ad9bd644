"""Determinism: the same inputs give bit-identical results on the same machine, and the
provenance attributes are enough to rerun a result exactly."""
from __future__ import annotations

import json

import numpy as np

from bunker_exudyn.cli import main
from bunker_exudyn.io.results import Result
from bunker_exudyn.simulation.solver import SolverSettings

ARGS = ["run", "step-steer", "--elements", "40", "--duration", "0.03", "--settle-s", "0.02", "--quiet",
        "--set", "belt.grouser_height_m=0.012"]


def test_same_inputs_give_bit_identical_results(tmp_path):
    assert main(ARGS + ["--out", str(tmp_path / "a")]) == 0
    assert main(ARGS + ["--out", str(tmp_path / "b")]) == 0
    a, b = Result.from_hdf5(tmp_path / "a" / "result.h5"), Result.from_hdf5(tmp_path / "b" / "result.h5")
    assert sorted(a.channels) == sorted(b.channels)
    for name in a.channels:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)  # bitwise, NaN == NaN
    # provenance: the same parameter hash (overrides included), input hash and solver settings
    for key in ("vehicle_parameters_sha256", "inputs_sha256", "solver_settings", "initial_pose", "git_commit", "source_sha256"):
        assert key in a.attributes and key in b.attributes, key  # recorded, not missing from both
        assert a.attributes[key] == b.attributes[key], key
    for key in ("vehicle_parameters_sha256", "inputs_sha256", "source_sha256"):
        assert len(a.attributes[key]) == 64 and int(a.attributes[key], 16) >= 0, key
    assert json.loads(a.attributes["solver_settings"])["step_s"] == SolverSettings().step_s
    assert json.loads(a.attributes["vehicle_parameter_overrides"]) == {"belt.grouser_height_m": 0.012}
