"""Shared test fixtures: the built-in parameter set and the recorded-input folder; and, on a
machine whose kernel cache is empty (a fresh CI), the kernels compiled once while the unit tier
runs."""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import pytest

from bunker_exudyn.jit import kernels_cached
from bunker_exudyn.params.vehicle import load_vehicle

#: Environment variable that hands the warm-up's outcome file to the test workers (pytest-xdist
#: workers inherit the controller's environment).
WARM_UP_VARIABLE = "BUNKER_EXUDYN_TEST_WARM_UP"
#: The tiers that run before the others, while the warm-up compiles: the unit tier builds no
#: vehicle (tests/unit; the few of its tests that call a compiled law compile that law).
FIRST_TIERS = ("unit",)
#: How long a test waits for the warm-up before it compiles for itself [s].
WARM_UP_WAIT_S = 900.0


def _in_first_tiers(node) -> bool:
    """Whether the test ``node`` (an item, or a request's node) is in one of :data:`FIRST_TIERS`."""
    return any(t in Path(str(node.fspath)).parts for t in FIRST_TIERS)


def _workers_beside_the_warm_up() -> int:
    """How many test workers run the first tiers while the warm-up compiles: one core is left to
    the warm-up (at least one worker runs). On 2 cores the second worker, also running unit tests,
    made three processes share two cores: the warm-up took 97 s instead of 56 s, and both workers
    compiled the laws their unit tests call a second and third time (the unit tier's tests took
    135 s of worker time against 49 s on a warm cache; CI at e9e1bfe)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, cores - 1)


def _runs_beside_the_warm_up(request) -> bool:
    """Whether the test of ``request`` may run before the warm-up has ended: a first-tier test on
    one of the first :func:`_workers_beside_the_warm_up` workers (every first-tier test without
    pytest-xdist)."""
    if not _in_first_tiers(request.node):
        return False
    worker = getattr(request.config, "workerinput", {}).get("workerid", "gw0")
    return int(worker.removeprefix("gw") or 0) < _workers_beside_the_warm_up()


#: The warm-up: one short rest on the plastic soil with its memory, through the package's face and
#: nothing written (the command line's five figures and result file cost 2 s more; the same 85
#: kernels compile either way).
WARM_UP_CODE = """
import bunker_exudyn as bx
result = bx.Simulation(bx.Rest(), bx.ParameterSet.load(terrain="sandy_loam_paper_plastic"),
                       options=bx.RunOptions(duration_s=0.02, settle_s=0.02), elements_per_track=40).run()
raise SystemExit(0 if result.completed else f"warm-up run: {result.status}")
"""


def _warm_up(outcome_file: Path) -> None:
    """:data:`WARM_UP_CODE` in a process of its own: it compiles the full model's kernels and the
    memory's, and keeps the 40-element layout that many tests use. Its outcome (one line) goes to
    ``outcome_file``, written last, by rename."""
    t0 = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, "-c", WARM_UP_CODE], capture_output=True, text=True,
                              timeout=WARM_UP_WAIT_S)
        outcome = ("compiled" if done.returncode == 0
                   else f"failed (exit {done.returncode}): {done.stderr.strip()[-200:]}")
    except (OSError, subprocess.SubprocessError) as exc:
        outcome = f"failed: {exc}"
    partial = outcome_file.with_suffix(".partial")
    partial.write_text(f"kernel cache warm-up {outcome} in {time.perf_counter() - t0:.0f} s\n")
    partial.replace(outcome_file)


def pytest_sessionstart(session) -> None:
    """On an empty kernel cache, compile the kernels once, in the background of the session's
    main process: with an empty cache every worker, and every process a test starts (a command, a
    sweep's or Dask's workers), would compile the same kernels at the same time (about a minute
    each on 2 cores). The unit tier runs meanwhile (:func:`pytest_collection_modifyitems`); the
    other tiers wait for it (:func:`_kernels_compiled`). A failure here is not the tests' to judge:
    it is reported in one line and the tests then compile as they go."""
    if hasattr(session.config, "workerinput") or kernels_cached() is not False:
        return
    folder = Path(tempfile.mkdtemp(prefix="bunker-exudyn-warm-up-"))
    outcome_file = folder / "outcome.txt"
    os.environ[WARM_UP_VARIABLE] = str(outcome_file)
    threading.Thread(target=_warm_up, args=(outcome_file,), daemon=True).start()
    _compile_the_imports()


def _compile_the_imports() -> None:
    """Import every module of the package here, before pytest-xdist starts the workers (its
    session start runs after this one): after an install without bytecode (``.ci/run``: pip's
    ``--no-compile``) Python compiles each module the first time it is imported and keeps the
    bytecode, so the two workers, which would each compile numpy, scipy, matplotlib, numba and the
    package at the same moment (a cold collection took 19 s against 5 s warm), start from kept
    bytecode. The warm-up compiles its own imports meanwhile, on the other core. An import that
    fails is left to the tests to report."""
    import importlib
    import pkgutil

    import bunker_exudyn
    for module in pkgutil.walk_packages(bunker_exudyn.__path__, "bunker_exudyn."):
        if not module.name.endswith("__main__"):
            try:
                importlib.import_module(module.name)
            except Exception:  # noqa: BLE001 - reported by the tests that import it
                pass


def pytest_collection_modifyitems(session, config, items) -> None:
    """The unit tier first, so that the workers have tests to run while the kernels compile;
    then the files marked ``long`` (few tests of tens of seconds: started last, one of them
    kept one worker busy alone for a minute); then the files with more tests first (a stable
    sort: a file's tests keep their order). pytest-xdist hands out the files in this order:
    setup.cfg turns off its own reordering by test count (``--no-loadscope-reorder``), which put
    unit files behind the first model and integration files, whose tests then waited for the
    warm-up with a core idle."""
    def tier(item) -> int:
        if _in_first_tiers(item):
            return 0
        return 1 if item.get_closest_marker("long") is not None else 2

    count = Counter(str(item.fspath) for item in items)
    items.sort(key=lambda item: (tier(item), -count[str(item.fspath)]))


def pytest_terminal_summary(terminalreporter) -> None:
    """Say how the warm-up went (one line), where one ran."""
    outcome_file = os.environ.get(WARM_UP_VARIABLE)
    if outcome_file and Path(outcome_file).is_file():
        terminalreporter.write_line(Path(outcome_file).read_text().strip())


@pytest.fixture(scope="session")
def _kernels_compiled() -> None:
    """Wait for the warm-up of :func:`pytest_sessionstart`, where one runs."""
    outcome_file = os.environ.get(WARM_UP_VARIABLE)
    if not outcome_file:
        return
    deadline = time.monotonic() + WARM_UP_WAIT_S
    while not Path(outcome_file).is_file() and time.monotonic() < deadline:
        time.sleep(0.2)


@pytest.fixture(autouse=True)
def _after_the_warm_up(request) -> None:
    """Tests outside the first tiers build vehicles: they start once the kernels are compiled, and
    so do the workers that leave their core to the warm-up (:func:`_runs_beside_the_warm_up`)."""
    if not _runs_beside_the_warm_up(request):
        request.getfixturevalue("_kernels_compiled")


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
