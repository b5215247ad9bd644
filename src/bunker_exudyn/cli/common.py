"""Shared pieces of the subcommands: exit codes, argument types, progress, running a study."""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable

from bunker_exudyn.io.safe_files import remove_stale_temporaries
from bunker_exudyn.io.rescue import ResultsLost, write_with_rescue
from bunker_exudyn.io.results import Result
from bunker_exudyn.schema import InputError, Range, one_line, short
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS, RunOptions
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.simulation.stopping import stop_on_signals
from bunker_exudyn.simulation.stepping import Simulation
from bunker_exudyn.simulation.study import RunControl, Study


EXIT_BAD_INPUT = 2

EXIT_DIVERGED = 1

EXIT_INTERNAL = 3

#: The results could not be written where asked; they are where the one-line message says.
EXIT_WRITE_FAILED = 4


class UsageError(InputError):
    """A command-line argument is invalid (one-line message)."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise UsageError(f"{self.prog}: {message}")


SETTLE_CACHE_HELP = ("keep the state reached after settling in DIR and restore it in later runs with the same "
                      "vehicle, elements, terrain, pose, settling time, solver and code instead of settling again "
                      "(tracking: the full model)")


def number_in_range(name: str, lo: float = 0.0, hi: float = math.inf, integer: bool = False, closed: bool = False):
    """argparse type of the option ``name``: a finite number (an integer with ``integer``) in
    (lo, hi], or in [lo, hi] with ``closed``; anything else is a one-line usage error."""
    allowed = Range(lo, hi if math.isfinite(hi) else None, lo_open=not closed)

    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a{'n integer' if integer else ' number'} (got {text!r})")
        if not allowed.contains(value):
            raise argparse.ArgumentTypeError(f"{name} must be in {allowed.text()} (got {text})")
        return value
    return parse


def run_option(flag: str, name: str):
    """argparse type of a run option: read as its kind and checked against its one declaration
    (:data:`~bunker_exudyn.simulation.options.RUN_OPTION_FIELDS`)."""
    spec = RUN_OPTION_FIELDS[name]

    def parse(text: str):
        value = text  # a path, terrain or choice is checked as given
        if spec.kind in ("int", "float"):
            try:
                value = int(text) if spec.kind == "int" else float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"{flag} must be a{'n integer' if spec.kind == 'int' else ' number'} (got {text!r})")
        try:
            return spec.check(value)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{flag} {exc}")
    return parse


def add_run_options(parser: argparse.ArgumentParser, names: tuple[str, ...] | None = None,
                    help: dict[str, str] | None = None) -> None:
    """Add the run options ``names`` (default: all of
    :data:`~bunker_exudyn.simulation.options.RUN_OPTION_FIELDS`) as ``--name-with-dashes``,
    each parsed and checked by its declaration, with its declared help text (``help`` replaces
    it per name, as a command words an option differently) and the :class:`RunOptions` default."""
    defaults = {f.name: f.default for f in dataclasses.fields(RunOptions)}
    for name in RUN_OPTION_FIELDS if names is None else names:
        spec = RUN_OPTION_FIELDS[name]
        flag = spec.flag or "--" + name.replace("_", "-")
        kind = _text(path_arg(flag)) if spec.kind == "path" else run_option(flag, name)
        text = (help or {}).get(name, spec.help_text()).replace("%", "%%")
        parser.add_argument(flag, dest=name, type=kind, default=defaults[name], metavar=spec.metavar, help=text)


def _text(parse: Callable[[str], Path]) -> Callable[[str], str]:
    """A path argument type whose value is kept as text (as :class:`RunOptions` holds it)."""
    return lambda text: str(parse(text))


def run_options(args: argparse.Namespace) -> RunOptions:
    """The run options of parsed ``run``-like arguments (the only place that reads them for a Study)."""
    return RunOptions.from_mapping(vars(args))


#: Longest path and path component the file systems take [bytes] (Linux PATH_MAX, NAME_MAX).
MAX_PATH_BYTES, MAX_NAME_BYTES = 4096, 255


def path_arg(name: str):
    """argparse type: a non-empty path without NUL bytes ('' would silently mean the current
    folder) whose length and components the file system can take (a longer one made every
    later file call fail with 'File name too long')."""
    def parse(text: str) -> Path:
        if not text.strip() or "\0" in text:
            raise argparse.ArgumentTypeError(f"{name} must be a non-empty path without NUL bytes (got {short(text)})")
        encoded = os.fsencode(text)
        if len(encoded) > MAX_PATH_BYTES or any(len(part) > MAX_NAME_BYTES for part in encoded.split(b"/")):
            raise argparse.ArgumentTypeError(f"{name} is too long for a path ({len(encoded)} bytes; at most "
                                             f"{MAX_PATH_BYTES}, and {MAX_NAME_BYTES} per folder or file name)")
        return Path(text)
    return parse


def output_folder(option: str, path: Path) -> None:
    """An output folder option: not an existing file, and writable (the folder, or the nearest
    existing folder above it, takes a probe file), checked before any model is built so that a
    run is never computed only to be lost at the first write."""
    not_a_file(option, path)
    folder = path
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        handle, probe = tempfile.mkstemp(dir=folder, prefix=".bunker-exudyn-write-probe-")
        os.close(handle)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None
    if path.is_dir():  # what an earlier command killed mid-write left (io.safe_files)
        remove_stale_temporaries(path)


def not_a_file(option: str, path: Path) -> None:
    """An output directory option must not name an existing file (found before any run)."""
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: is a file; give a directory (new or existing)")


def settle_cache(args):
    """The ``--settle-cache`` of ``args`` as a SettleCache (checked: not a file), or None."""
    folder = getattr(args, "settle_cache", None)
    if folder is None:
        return None
    not_a_file("--settle-cache", folder)
    if folder.is_dir() and not os.access(folder, os.W_OK):
        print(f"warning: --settle-cache {folder}: not writable; settled states are restored from it but not kept",
              file=sys.stderr)
    return SettleCache(folder)


def code_of(result) -> str:
    """'git abcdef12', else 'source sha256 0123456789ab' (code installed outside git), else 'code unknown'."""
    commit = str(result.attributes.get("git_commit", "unknown"))
    if commit != "unknown":
        return f"git {commit[:8]}"
    source = str(result.attributes.get("source_sha256", ""))
    return f"source sha256 {source[:12]}" if source else "code unknown"


class ProgressPrinter:
    """Progress lines on stderr (:func:`progress_printer`): called with (study time [s], wall
    time [s]) by the run at its samples, and told its phases by :meth:`phase` (building the
    vehicle, settling); a line about every 5 s of wall time, and at once for the first sample
    after settling (the study's t = 0) and for the last. Whenever ``heartbeat_s`` of wall time pass without a line (a first run
    compiles its kernels for about a minute; a hard step can take long), a heartbeat line says
    what the run is doing and for how long, so no stretch goes silent."""

    def __init__(self, total_s: float, quiet: bool, heartbeat_s: float = 10.0, stream=None) -> None:
        self.total_s, self.quiet, self.heartbeat_s = total_s, quiet, heartbeat_s
        self.stream = stream
        self._last = -math.inf  # wall time (study clock) of the last progress line [s]
        self._start: float | None = None  # wall time of the first sample at t >= 0 [s]
        self._printed = time.monotonic()
        self._activity = "starting"
        self._since = time.monotonic()
        self._lock = threading.Lock()
        self._beat: threading.Thread | None = None
        self._done = threading.Event()

    def _print(self, line: str) -> None:
        with self._lock:
            print(line, file=self.stream or sys.stderr, flush=True)
            self._printed = time.monotonic()

    def phase(self, line: str, activity: str) -> None:
        """A new phase: ``line`` now; ``activity`` is what the heartbeat says while it lasts."""
        if self.quiet:
            return
        self._activity, self._since = activity, time.monotonic()
        self._print(f"  {line}")
        if self._beat is None:
            self._beat = threading.Thread(target=self._heartbeat, name="bunker-exudyn progress", daemon=True)
            self._beat.start()

    def _heartbeat(self) -> None:
        while not self._done.wait(min(1.0, self.heartbeat_s / 4)):
            if time.monotonic() - self._printed >= self.heartbeat_s:
                self._print(f"  ... still {self._activity} ({time.monotonic() - self._since:.0f} s)")

    def close(self) -> None:
        """Stop the heartbeat (the run ended)."""
        self._done.set()

    def __call__(self, t: float, wall: float) -> None:
        if self.quiet:
            return
        if t < 0.0:
            self._activity = f"settling, {-t:.2f} s to go"
            self._since = time.monotonic()
            if wall - self._last >= 5.0:
                self._last = wall
                self._print(f"  settling: {-t:5.2f} s to go   wall {wall:7.1f} s")
            return
        self._activity, self._since = f"running, at t = {t:.2f} s", time.monotonic()
        first = self._start is None  # the run's first sample (settling over): said at once
        if first:
            self._start = wall
        if not first and wall - self._last < 5.0 and t < self.total_s - 1e-9:
            return
        self._last = wall
        rate = (wall - self._start) / t if t > 0.05 else float("nan")
        left = f"~{rate * (self.total_s - t):6.0f} s left" if math.isfinite(rate) else "~     ? s left"
        self._print(f"  t = {t:7.2f} / {self.total_s:.2f} s   wall {wall:7.1f} s   {left}")
        if t >= self.total_s - 1e-9:  # the run's last sample: nothing left to beat for
            self.close()


def progress_printer(total_s: float, quiet: bool) -> ProgressPrinter:
    """Progress lines on stderr about every 5 s of wall time: while settling (negative study time)
    how far it is, then the study time with an estimate of the time left from the rate since
    the settling ended (the settling's cost is not the run's); before that the run's phases with
    a heartbeat (:class:`ProgressPrinter`)."""
    return ProgressPrinter(total_s, quiet)


def load_result(option: str, path: Path):
    """A result file given on the command line, or a UsageError naming the option."""
    if not path.exists():
        raise UsageError(f"{option} {path}: file not found")
    try:
        result = Result.from_hdf5(path)
    except (OSError, KeyError, ValueError) as exc:
        raise UsageError(f"{option} {path}: not a readable result file ({one_line(exc)[:120]})") from None
    invalid = result.first_invalid_channel()
    if invalid is not None:
        raise UsageError(f"{option} {path}: not a result file of this toolkit ({invalid})")
    missing = [c for c in ("time_s", "chassis/velocity_vehicle_m_per_s", "chassis/angular_velocity_rad_per_s",
                           "inputs/sprocket_speed_right_rad_per_s", "inputs/sprocket_speed_left_rad_per_s")
               if c not in result.channels]
    if missing:
        raise UsageError(f"{option} {path}: channel {missing[0]} missing (not a run of the full model?)")
    if len(result["time_s"]) < 3 or result["time_s"][-1] <= 0.0:
        raise UsageError(f"{option} {path}: the run has no samples after settling")
    return result


def execute(study: Study, args: argparse.Namespace, summarise: Callable[[Study, Result], dict],
            write_outputs: Callable[[Study, Result, dict, Path], None], print_summary: bool = True) -> int:
    """Run ``study`` as a CLI command does and write its results: the header lines (unless
    ``args.quiet``), a progress line, checkpoints into ``args.out``/result.h5, the settle cache
    and the wall-time limit of ``args``, and signals stopping it with everything so far; then
    ``summarise(study, result)``, ``write_outputs(study, result, summary, folder)`` (rescued into
    another folder if ``args.out`` cannot take it) and the summary as JSON on stdout
    (``print_summary``). Returns the exit code: 0, the stop signal's, EXIT_DIVERGED or
    EXIT_WRITE_FAILED."""
    if not args.quiet:
        print(f"{study.name}: {study.description}", file=sys.stderr)
        print(f"  elements per track {study.elements_per_track}, settling {study.settle_s:g} s, "
              f"duration {study.duration_s:g} s, step {study.solver.step_s:g} s, "
              f"Newton tolerance {study.solver.newton_relative_tolerance:g}", file=sys.stderr)
    progress = progress_printer(study.duration_s, args.quiet)
    with stop_on_signals() as stop:
        try:
            result = Simulation(study, control=RunControl(
                progress=progress, max_wall_s=args.max_wall_s, checkpoint_path=Path(args.out) / "result.h5",
                checkpoint_every_s=getattr(args, "checkpoint_every_s", 30.0), settle_cache=settle_cache(args),
                stop=stop)).run()
        finally:
            progress.close()
    summary = summarise(study, result)
    written = write_or_rescue(lambda folder: write_outputs(study, result, summary, folder), Path(args.out))
    if print_summary:
        print(json.dumps(summary, indent=2))
    for warning in summary.get("warnings", []):
        print(f"warning: {warning}", file=sys.stderr)
    if not result.completed:
        print(f"bunker-exudyn: {result.status}", file=sys.stderr)
    if written != 0:
        return written
    if not result.completed:
        return stop.exit_code if stop.reason is not None else EXIT_DIVERGED
    return 0


def write_or_rescue(write: Callable[[Path], None], out: Path) -> int:
    """``write(out)``, rescued into another folder if ``out`` cannot take it
    (:func:`~bunker_exudyn.io.rescue.write_with_rescue`); says where in one line. Returns 0, or
    EXIT_WRITE_FAILED (the results are in the rescue folder, or, when none took them, lost, which
    the line says)."""
    try:
        folder, failure = write_with_rescue(write, out)
    except ResultsLost as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    if failure is None:
        return 0
    print(f"error: cannot write the results to {out} ({failure}); everything computed is in {folder}", file=sys.stderr)
    return EXIT_WRITE_FAILED


def warning_line(message, category, filename, lineno, line=None) -> str:
    """Warnings of the library (e.g. a settled state that could not be kept) as one line."""
    return f"warning: {one_line(message)}\n"
