"""The sweep loop over real worker processes (moved from tests/unit/test_sweep.py: a spawned
worker imports the package, about 3 s each): a worker that dies takes only its points, which
the next run of the same command finishes."""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

from bunker_exudyn.studies.runs import sweep
from sweep_loop import VALID, finished_once, killing_runner, spec_file  # tests/sweep_loop.py


def test_killed_worker_process_then_resume(tmp_path):
    spec = sweep.load_spec(spec_file(tmp_path, VALID))
    out = tmp_path / "out"
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=context) as pool:
        first = sweep.run_sweep(spec, out, pool, slots=2, runner=killing_runner)
    assert first.unfinished > 0 and "worker process died" in first.stopped
    with ProcessPoolExecutor(2, mp_context=context) as pool:
        second = sweep.run_sweep(spec, out, pool, slots=2, runner=killing_runner)
    assert second.unfinished == 0 and second.reran == first.unfinished
    finished_once(out, 6)
