"""One run shared by the test files that read the same study (tests/integration/test_straight.py
and test_energy_balance.py both read 0.6 s of straight driving on the floor): the first test
worker to ask runs it and keeps the result in the session's shared temporary folder, the others
read that file (a file lock orders them), so the suite pays for the run once.

The key is the SHA-256 of the study's repr (every field: vehicle, terrain, inputs, solver), so
a changed study is another run. The file is the result's own HDF5 (``Result.to_hdf5``, read back
by ``Result.from_hdf5`` with its checks): channels bit for bit, attributes as a result file keeps
them.
"""
from __future__ import annotations

import fcntl
import hashlib

from bunker_exudyn.io.results import Result
from bunker_exudyn.simulation.study import Study


def shared_result(study: Study, tmp_path_factory) -> Result:
    """The result of ``study``: run here, or read from the run another worker kept."""
    # under pytest-xdist each worker's base folder is a child of the session's one
    root = tmp_path_factory.getbasetemp().parent / "shared_runs"
    root.mkdir(parents=True, exist_ok=True)
    key = hashlib.sha256(repr(study).encode()).hexdigest()[:20]
    path = root / f"{study.name}_{key}.h5"
    with open(root / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.is_file():
            return Result.from_hdf5(path)
        result = study.run()
        if result.completed:
            result.to_hdf5(path)
        return result


def straight_on_the_floor(params) -> Study:
    """0.3 s of settling and 0.6 s at 10 rad/s on linoleum (N = 80, default solver, no element
    fields): the run of test_straight.py and test_energy_balance.py."""
    from bunker_exudyn.params.soils import load_soil
    from bunker_exudyn.params.terrain import FlatTerrain
    from bunker_exudyn.simulation.study import straight_inputs
    return Study("straight", params, FlatTerrain(load_soil("linoleum")), straight_inputs(10.0, 0.6, start_s=0.0),
                 duration_s=0.6, elements_per_track=80, settle_s=0.3, record_element_fields=False)
