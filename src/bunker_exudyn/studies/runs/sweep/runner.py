"""Running a sweep: one point as an independent study run, the dispatch loop over an executor with
progress, resume from the ledger and the folder lock.
"""
from __future__ import annotations

import contextlib
import dataclasses
import datetime
import json
import math
import os
import shutil
import socket
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from pathlib import Path
from typing import Any

from bunker_exudyn.io.safe_files import check_target
from bunker_exudyn.io.rescue import write_with_rescue
from bunker_exudyn.schema import one_line
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.simulation.stepping import Simulation
from bunker_exudyn.simulation.study import RunControl
from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.studies.runs.registry import make_study, summarise, write_outputs
from bunker_exudyn.studies.runs.sweep.ledger import LEDGER_NAME, Ledger, json_safe, write_atomic
from bunker_exudyn.studies.runs.sweep.metrics import Metric, evaluate_metrics
from bunker_exudyn.studies.runs.sweep.sensitivity import sweep_table, write_report, write_tables
from bunker_exudyn.studies.runs.sweep.spec import (
    STUDY_OPTIONS, SweepError, SweepSpec)


POINTS_DIR = "points"


def build_point_study(base: Mapping[str, Any], values: Mapping[str, Any]) -> Any:
    """The Study of one point: the base study with the point's options, parameters and soil.

    Parameters
    ----------
    base : Mapping
        ``study`` and base options (:attr:`~bunker_exudyn.studies.runs.sweep.spec.SweepSpec.base`). [units of the options]
    values : Mapping
        Path -> value of the point. [units of the quantities]

    Returns
    -------
    Study
    """
    options = {k: v for k, v in base.items() if k in STUDY_OPTIONS}
    options.update({k: v for k, v in values.items() if k in STUDY_OPTIONS})
    study = make_study(base["study"], RunOptions.from_mapping(options))
    point = ParameterSet(study.params, study.terrain).updated(
        {k: v for k, v in values.items() if k not in STUDY_OPTIONS})
    changes: dict[str, Any] = {"params": point.vehicle, "terrain": point.terrain}
    if options.get("pretension_N") is not None:
        changes["pretension_N"] = options["pretension_N"]
    return dataclasses.replace(study, **changes)


@dataclasses.dataclass(frozen=True)
class PointTask:
    """Everything a worker needs to run one point (picklable).

    Attributes
    ----------
    index : int
        Point number. [-]
    base : Mapping
        :attr:`~bunker_exudyn.studies.runs.sweep.spec.SweepSpec.base`. [units of the options]
    values : Mapping
        Path -> value of the point. [units of the quantities]
    metrics : tuple of Metric
    metric_options : Mapping
    out_dir : str
        The point's folder (``DIR/points/NNNN``). [-]
    """

    index: int
    base: Mapping[str, Any]
    values: Mapping[str, Any]
    metrics: tuple[Metric, ...]
    metric_options: Mapping[str, Mapping[str, Any]]
    out_dir: str


#: Wall-time interval [s] between checkpoints of a running sweep point.
CHECKPOINT_EVERY_S = 30.0

#: Sub-folder of a sweep folder with the settled states its points share (bunker_exudyn.simulation.settling). [-]
SETTLED_DIR = "settled"


def _publish_folder(partial: Path, final: Path) -> None:
    """Move a completely written folder into place (a reader sees the old or the new one, never half)."""
    old = final.with_name(f".{final.name}.old-{os.getpid()}")
    if final.exists():
        os.replace(final, old)
    os.replace(partial, final)
    shutil.rmtree(old, ignore_errors=True)


#: Wall time between a running point's progress notes (its sidecar file), and between the
#: sweep's lines about the points in flight. [s]
POINT_PROGRESS_EVERY_S = 5.0
RUNNING_REPORT_EVERY_S = 10.0


def _progress_note(final: Path) -> Path:
    """The sidecar file a running point notes its progress in (beside its folder, in points/)."""
    return final.with_name(f".{final.name}.progress")


def point_progress_writer(final: Path, duration_s: float) -> Callable[[float, float], None]:
    """The progress callback of a point's run: its study time and wall time, written to
    :func:`_progress_note` about every :data:`POINT_PROGRESS_EVERY_S` of wall time (atomically;
    a note that cannot be written is skipped, never the run)."""
    last = [-math.inf]

    def note(t: float, wall: float) -> None:
        if wall - last[0] < POINT_PROGRESS_EVERY_S:
            return
        last[0] = wall
        with contextlib.suppress(OSError):
            write_atomic(_progress_note(final), json.dumps({"t_s": t, "duration_s": duration_s, "wall_s": wall}))
    return note


@contextlib.contextmanager
def _reporting_while_blocked(report: Callable[[], None] | None, every_s: float):
    """Call ``report()`` every ``every_s`` of wall time from a helper thread while the block runs.

    A serial executor (``--workers 0``) runs a point inside ``submit``, so the sweep's own loop
    cannot speak until the point ends; around ``submit`` this keeps its lines about the point in
    flight coming. With a pool ``submit`` returns at once and nothing is reported here."""
    if report is None:
        yield
        return
    done = threading.Event()

    def beat() -> None:
        while not done.wait(every_s):
            report()
    thread = threading.Thread(target=beat, name="sweep-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def read_point_progress(final: Path) -> dict[str, float] | None:
    """A running point's last note (:func:`point_progress_writer`), None if there is none or it
    is not one (a small regular file of three numbers)."""
    path = _progress_note(final)
    try:
        if not path.is_file() or path.is_symlink() or path.stat().st_size > 4096:
            return None
        note = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    keys = ("t_s", "duration_s", "wall_s")
    if not isinstance(note, dict) or not all(isinstance(note.get(k), (int, float)) and not isinstance(note.get(k), bool)
                                             and math.isfinite(note[k]) for k in keys):
        return None
    return {k: float(note[k]) for k in keys}


def run_point(task: PointTask) -> dict[str, Any]:
    """Run one point (in a worker): build, run, write its folder, compute its metrics.

    Never raises on a failing run: the status says ``completed``, ``diverged at t = ... s: ...``
    or ``error: <type>: <message>``.

    Returns
    -------
    dict
        ``status``, ``metrics`` (column -> value), ``metric_notes``, ``wall_time_s`` [s],
        ``result`` (file, relative to the sweep folder), ``host``, ``pid``; and ``written_to``,
        ``write_failure`` when the point's folder could not take its results (io.rescue).
    """
    t0 = time.perf_counter()
    final = Path(task.out_dir)
    metrics: dict[str, float] = {}
    notes: dict[str, str] = {}
    rescue: dict[str, str] = {}
    try:
        study = build_point_study(task.base, task.values)
        # The point is written into a partial folder, published when complete. While it runs, the
        # result so far is checkpointed there (about every 30 s of wall time), so a killed worker
        # leaves a readable result.h5 behind; a resumed sweep reruns the point and replaces it.
        partial = final.with_name(f".{final.name}.partial-{os.getpid()}")
        for stale in final.parent.glob(f".{final.name}.partial-*"):
            shutil.rmtree(stale, ignore_errors=True)
        partial.mkdir(parents=True)
        # points with the same vehicle, elements, terrain, pose and settling share one settling
        # (DIR/settled, see bunker_exudyn.simulation.settling): a sweep over the manoeuvre settles once
        result = Simulation(study, control=RunControl(
            progress=point_progress_writer(final, study.duration_s), max_wall_s=task.base.get("max_wall_s"),
            checkpoint_path=partial / "result.h5", checkpoint_every_s=CHECKPOINT_EVERY_S,
            settle_cache=SettleCache(final.parent.parent / SETTLED_DIR))).run()
        result.attributes["sweep_point"] = json.dumps({"point": task.index, "parameters": dict(task.values)})
        summary = summarise(study, result)
        # a point folder that cannot take the results: rescued next to it or in the temporary folder
        written, failure = write_with_rescue(lambda folder: write_outputs(study, result, summary, folder), partial)
        if failure is None:
            _publish_folder(partial, final)
        else:
            rescue = {"written_to": str(written), "write_failure": failure}
        status = result.status
        if result.completed:
            metrics, notes = evaluate_metrics(task.metrics, study, result, task.metric_options)
    except Exception as exc:  # recorded, the sweep goes on
        status = f"error: {type(exc).__name__}: {one_line(exc)}"
    result_file = f"{final.parent.name}/{final.name}/result.h5" if (final / "result.h5").is_file() else None
    if rescue:
        result_file = str(Path(rescue["written_to"]) / "result.h5")
    return {"status": status, "metrics": metrics, "metric_notes": notes,
            "wall_time_s": round(time.perf_counter() - t0, 3), "result": result_file,
            "host": socket.gethostname(), "pid": os.getpid(), **rescue}


@dataclasses.dataclass(frozen=True)
class SweepProgress:
    """Where a sweep stands after a point has finished.

    Attributes
    ----------
    done, failed, remaining, total : int
        Completed points, diverged or failed points, points still to run, all points. [-]
    elapsed_s : float
        Wall time of this session. [s]
    eta_s : float
        Estimated wall time left (this session's rate), NaN before the first point. [s]
    point : int
        The point that just finished. [-]
    status : str
    point_wall_s : float
        Its wall time. [s]
    """

    done: int
    failed: int
    remaining: int
    total: int
    elapsed_s: float
    eta_s: float
    point: int
    status: str
    point_wall_s: float


@dataclasses.dataclass(frozen=True)
class PointsRunning:
    """The points in flight while none finishes (every :data:`RUNNING_REPORT_EVERY_S`).

    Attributes
    ----------
    points : tuple of (int, dict or None, float)
        Each point, its last progress note (:func:`read_point_progress`: ``t_s``, ``duration_s``,
        ``wall_s``; None while it builds, compiles or has not noted yet) and the wall time since it
        was submitted. [-], [s]
    """

    points: tuple[tuple[int, dict | None, float], ...]


def format_progress(p: SweepProgress | PointsRunning) -> str:
    """One progress line, e.g. ``point 0003 completed (12.3 s) | 4 done, 0 failed, 5 remaining, ~1 min left``,
    or for the points in flight ``running: point 0004 at t = 1.20 / 2.00 s (35 s), point 0005 building (12 s)``."""
    if isinstance(p, PointsRunning):
        parts = []
        for index, note, wall in p.points:
            where = ("building and settling" if note is None or note["t_s"] < 0.0
                     else f"at t = {note['t_s']:.2f} / {note['duration_s']:.2f} s")
            parts.append(f"point {index:04d} {where} ({wall:.0f} s)")
        return "  running: " + ", ".join(parts)
    left = "?" if not math.isfinite(p.eta_s) else f"{p.eta_s:.0f} s" if p.eta_s < 120 else f"{p.eta_s / 60:.0f} min"
    return (f"  point {p.point:04d} {p.status[:70]} ({p.point_wall_s:.1f} s) | {p.done} done, {p.failed} failed, "
            f"{p.remaining} remaining, ~{left} left")


@dataclasses.dataclass(frozen=True)
class SweepOutcome:
    """Counts and files of a sweep after a session.

    Attributes
    ----------
    total, completed, diverged, errors, unfinished : int
    reran : int
        Points run in this session. [-]
    stopped : str
        Why points are unfinished ('' if none is). [-]
    out_dir : str
    files : tuple of str
        Table and plot files written. [-]
    rescued : tuple of str
        "point N: folder" of the points whose folder could not take their results, written to
        a rescue folder instead. [-]
    """

    total: int
    completed: int
    diverged: int
    errors: int
    unfinished: int
    reran: int
    stopped: str
    out_dir: str
    files: tuple[str, ...]
    rescued: tuple[str, ...] = ()

    @property
    def all_completed(self) -> bool:
        return self.completed == self.total

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _status_kind(status: str) -> str:
    return "completed" if status == "completed" else "diverged" if status.startswith("diverged") else "error"


@contextlib.contextmanager
def _folder_lock(out: Path) -> Iterator[None]:
    """Exclusive lock of the sweep folder (two commands on one folder would run points twice)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    # opened, never truncated or followed: a symlink planted as the lock (never one of ours) is
    # removed, not its target, and one planted again in between is refused (O_NOFOLLOW: ELOOP)
    lock = out / ".lock"
    if lock.is_symlink():
        lock.unlink()
    check_target(lock)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        descriptor = os.open(lock, flags, 0o644)
    except OSError as exc:
        raise SweepError(f"{lock}: cannot open the sweep's lock ({exc.strerror or exc})") from None
    with os.fdopen(descriptor, "r+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SweepError(f"{out}: another sweep is running in this folder") from None
        yield


def check_resumable(spec: SweepSpec, out_dir: str | os.PathLike[str], restart: bool = False) -> list[dict[str, Any]]:
    """Ledger records of ``out_dir`` if they belong to ``spec`` ([] for a new sweep folder).

    Raises
    ------
    SweepError
        The folder holds a sweep of another specification and ``restart`` is False (one line).
    """
    ledger = Ledger(Path(out_dir) / LEDGER_NAME)
    records = ledger.records()
    if records and records[0].get("spec_sha256") != spec.sha256:
        if restart:
            return []
        raise SweepError(f"{ledger.path}: written by a different sweep specification (sha256 "
                         f"{str(records[0].get('spec_sha256'))[:12]} != {spec.sha256[:12]} of {spec.file}); "
                         f"use --restart to discard its results, or another --out")
    return records


def _open_ledger(spec: SweepSpec, out: Path, restart: bool) -> tuple[Ledger, dict[int, dict[str, Any]]]:
    """The folder's ledger with its finished records; a new one for a new (or restarted) sweep."""
    ledger = Ledger(out / LEDGER_NAME)
    ledger.repair()
    records = check_resumable(spec, out, restart)
    if not records and ledger.path.exists():  # restart: discard the other sweep
        ledger.path.unlink()
        shutil.rmtree(out / POINTS_DIR, ignore_errors=True)
    if not records:
        write_atomic(out / "spec.toml", spec.text)
        ledger.append({"event": "sweep", "spec_sha256": spec.sha256, "spec": spec.file, "points": len(spec.points),
                       "created": _now()})
    finished = {r["point"]: r for r in records if r.get("event") == "finished"}
    return ledger, finished


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def _point_folder(out: Path, index: int, total: int) -> Path:
    return out / POINTS_DIR / f"{index:0{max(4, len(str(total - 1)))}d}"


def _clean_partials(points: Path) -> None:
    """Remove half-written point folders left by a killed worker."""
    if points.is_dir():
        for entry in points.glob(".*.partial-*"):
            shutil.rmtree(entry, ignore_errors=True)
        for entry in points.glob(".*.old-*"):
            shutil.rmtree(entry, ignore_errors=True)
        for entry in points.glob(".*.progress"):  # a killed worker's last progress note
            with contextlib.suppress(OSError):
                entry.unlink()


def run_sweep(spec: SweepSpec, out_dir: str | os.PathLike[str], executor: Executor, slots: int = 1,
              runner: Callable[[PointTask], Mapping[str, Any]] = run_point,
              progress: Callable[[SweepProgress], None] | None = None, restart: bool = False) -> SweepOutcome:
    """Run (or resume) a sweep: every point not yet finished, through ``executor``.

    Parameters
    ----------
    spec : SweepSpec
    out_dir : str or PathLike
        Sweep folder. [-]
    executor : concurrent.futures.Executor
        Where the points run (:func:`~bunker_exudyn.studies.runs.sweep.executor.open_executor`). [-]
    slots : int
        Points kept in flight at once. [-]
    runner : callable
        ``runner(PointTask) -> dict`` with ``status``, ``metrics``, ``wall_time_s`` [s] and
        optionally ``metric_notes``, ``result``, ``host``, ``pid`` (:func:`run_point`; tests
        inject a fast fake). Must be picklable for process and Dask executors.
    progress : callable or None
        Called with a :class:`SweepProgress` after each point. [-]
    restart : bool
        Discard a previous sweep of another specification in ``out_dir``. [-]

    Returns
    -------
    SweepOutcome
        Points whose execution failed (a killed worker) stay unfinished, with ``stopped`` saying
        why; rerunning resumes them. KeyboardInterrupt is re-raised after recording.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with _folder_lock(out):
        ledger, finished = _open_ledger(spec, out, restart)
        _clean_partials(out / POINTS_DIR)
        todo = iter([i for i in range(len(spec.points)) if i not in finished])
        in_flight: dict[Future, int] = {}
        submitted: dict[int, float] = {}  # point -> wall time it was submitted [s]
        stopped: list[str] = []
        reran = 0
        t0 = time.perf_counter()

        def report(index: int) -> None:
            if progress is None:
                return
            kinds = [_status_kind(r["status"]) for r in finished.values()]
            remaining = len(spec.points) - len(finished)
            rate = (time.perf_counter() - t0) / max(reran, 1)
            progress(SweepProgress(kinds.count("completed"), len(kinds) - kinds.count("completed"), remaining,
                                   len(spec.points), time.perf_counter() - t0, rate * remaining if reran else math.nan,
                                   index, finished[index]["status"], float(finished[index].get("wall_time_s") or 0.0)))

        def points_running(indices: list[int]) -> PointsRunning:
            now = time.perf_counter()
            return PointsRunning(tuple((i, read_point_progress(_point_folder(out, i, len(spec.points))),
                                        now - submitted[i]) for i in indices))

        def running(index: int) -> Callable[[], None] | None:
            return None if progress is None else (lambda: progress(points_running([index])))

        try:
            while True:
                while not stopped and len(in_flight) < slots and (index := next(todo, None)) is not None:
                    task = PointTask(index, dict(spec.base), dict(spec.points[index]), spec.metrics,
                                     spec.metric_options, str(_point_folder(out, index, len(spec.points))))
                    submitted[index] = time.perf_counter()
                    try:
                        with _reporting_while_blocked(running(index), RUNNING_REPORT_EVERY_S):
                            in_flight[executor.submit(runner, task)] = index
                    except (BrokenExecutor, RuntimeError) as exc:  # the pool died before this point
                        reason = f"{type(exc).__name__}: {one_line(exc)}"
                        # a broken pool is a worker that died, whichever call finds it first
                        stopped.append(f"a worker process died (the executor refused point {index}: {reason})"
                                       if isinstance(exc, BrokenExecutor) else
                                       f"the executor refused point {index} ({reason})")
                        break
                    ledger.append({"event": "running", "point": index, "time": _now()})
                if not in_flight:
                    break
                done, _ = wait(list(in_flight), timeout=RUNNING_REPORT_EVERY_S, return_when=FIRST_COMPLETED)
                if not done:  # nothing finished for a while: say where the points in flight are
                    if progress is not None:
                        progress(points_running(sorted(in_flight.values())))
                    continue
                for future in done:
                    exc = future.exception() if not future.cancelled() else None
                    if isinstance(exc, KeyboardInterrupt):
                        raise KeyboardInterrupt
                    index = in_flight.pop(future)
                    with contextlib.suppress(OSError):  # the point's progress note, done with
                        _progress_note(_point_folder(out, index, len(spec.points))).unlink(missing_ok=True)
                    if future.cancelled() or exc is not None:  # the machinery failed, not the run
                        reason = "cancelled" if exc is None else f"{type(exc).__name__}: {one_line(exc)}"
                        ledger.append({"event": "interrupted", "point": index, "reason": reason, "time": _now()})
                        if isinstance(exc, BrokenExecutor) and not stopped:
                            stopped.append(f"a worker process died ({reason})")
                        elif not stopped:
                            stopped.append(f"point {index}: {reason}")
                        continue
                    own = ("event", "point", "parameters", "time")
                    record = {"event": "finished", "point": index, "parameters": dict(spec.points[index]),
                              **{k: v for k, v in dict(future.result()).items() if k not in own}, "time": _now()}
                    ledger.append(record)
                    finished[index] = json.loads(json.dumps(json_safe(record)))
                    reran += 1
                    report(index)
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM raised as Terminated (a KeyboardInterrupt)
            for future, index in in_flight.items():
                future.cancel()
                ledger.append({"event": "interrupted", "point": index, "reason": type(exc).__name__, "time": _now()})
            write_tables(sweep_table(spec, finished), out)
            raise
        table = sweep_table(spec, finished)
        files = write_tables(table, out)
        if len(finished) == len(spec.points):
            files += write_report(spec, table, out)
    kinds = [_status_kind(r["status"]) for r in finished.values()]
    return SweepOutcome(len(spec.points), kinds.count("completed"), kinds.count("diverged"), kinds.count("error"),
                        len(spec.points) - len(finished), reran, stopped[0] if stopped else "", str(out),
                        tuple(str(f) for f in files),
                        tuple(f"point {i}: {r['written_to']} ({r.get('write_failure', '')})"
                              for i, r in sorted(finished.items()) if r.get("written_to")))
