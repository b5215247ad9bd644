"""The ``bunker-exudyn`` command.

Bad input gets one line naming the file, field and allowed range, and exit code 2; a run that
diverges keeps its results, prints its status and exits 1. ``--debug`` shows tracebacks.
"""
from __future__ import annotations

import argparse
import functools
from dataclasses import replace
import json
import math
import os
import sys
import warnings
from pathlib import Path

import bunker_exudyn
from bunker_exudyn.simulation.inputs import (
    DEFAULT_CONTROLLER_MAP, MAX_ABS_OMEGA_RAD_PER_S, MAX_ABS_SPROCKET_SPEED_RAD_PER_S, MAX_ABS_V_M_PER_S)
from bunker_exudyn.model.reduced import ReducedParametersError
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS, RunOptions
from bunker_exudyn.simulation.stopping import stop_on_signals
from bunker_exudyn.params.soils import SoilError
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.schema import InputError, one_line

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 1
EXIT_INTERNAL = 3


class UsageError(InputError):
    """A command-line argument is invalid (one-line message)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise UsageError(f"{self.prog}: {message}")


_SETTLE_CACHE_HELP = ("keep the state reached after settling in DIR and restore it in later runs with the same "
                      "vehicle, elements, terrain, pose, settling time, solver and code instead of settling again "
                      "(tracking: the full model)")


def _positive(name: str, lo: float = 0.0, hi: float = math.inf, integer: bool = False, closed: bool = False):
    """argparse type: a finite number in (lo, hi], or in [lo, hi] with ``closed``."""
    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a{'n integer' if integer else ' number'} (got {text!r})")
        if not ((lo <= value if closed else lo < value) and value <= hi) or not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} must be in {'[' if closed else '('}{lo:g}, {hi:g}] (got {text})")
        return value
    return parse


def _run_option(flag: str, name: str):
    """argparse type of a run option: read as its kind and checked against its one declaration
    (:data:`~bunker_exudyn.simulation.options.RUN_OPTION_FIELDS`)."""
    spec = RUN_OPTION_FIELDS[name]

    def parse(text: str):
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


def run_options(args: argparse.Namespace) -> RunOptions:
    """The run options of parsed ``run``-like arguments (the only place that reads them for a Study)."""
    return RunOptions.from_mapping(vars(args))


def _path(name: str):
    """argparse type: a non-empty path without NUL bytes ('' would silently mean the current folder)."""
    def parse(text: str) -> Path:
        if not text.strip() or "\0" in text:
            raise argparse.ArgumentTypeError(f"{name} must be a non-empty path without NUL bytes (got {text!r})")
        return Path(text)
    return parse


def build_parser() -> argparse.ArgumentParser:
    from bunker_exudyn.studies.registry import STUDY_NAMES
    p = _Parser(prog="bunker-exudyn", description="AgileX BUNKER PRO multibody simulation on Exudyn")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--version", action="version", version=f"bunker-exudyn {bunker_exudyn.__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run a study and write DIR/result.h5 and plots")
    r.add_argument("study", choices=STUDY_NAMES + ("tracking",))
    r.add_argument("--out", required=True, type=_path("--out"), help="output directory")
    r.add_argument("--inputs", type=_path("--inputs"), help="recorded sprocket speeds (.mat with t/speed0/speed1, or .csv)")
    r.add_argument("--duration", type=_run_option("--duration", "duration"), help="simulated time after settling [s]")
    r.add_argument("--elements", type=_run_option("--elements", "elements"), default=80,
                   help="belt elements per track (default 80)")
    r.add_argument("--sprocket-speed-rad-per-s", type=_run_option("--sprocket-speed-rad-per-s", "sprocket_speed_rad_per_s"),
                   default=10.0, help=f"straight: both sprockets [rad/s] (default 10; |W| <= {MAX_ABS_SPROCKET_SPEED_RAD_PER_S:g})")
    r.add_argument("--v-m-per-s", type=_run_option("--v-m-per-s", "v_m_per_s"), default=None,
                   help=f"step-steer, pivot-turn: commanded forward speed [m/s] (defaults 0.5, 0; |V| <= {MAX_ABS_V_M_PER_S:g})")
    r.add_argument("--omega-rad-per-s", type=_run_option("--omega-rad-per-s", "omega_rad_per_s"), default=None,
                   help=f"step-steer, pivot-turn: commanded yaw rate [rad/s] (default 1; |W| <= {MAX_ABS_OMEGA_RAD_PER_S:g})")
    r.add_argument("--terrain", default=None, help="terrain or soil: a built-in name (data/terrains, data/soils) or a path to a terrain or soil TOML")
    r.add_argument("--x-m", type=_run_option("--x-m", "x_m"), default=None,
                   help="initial world x of the vehicle [m] (default 0; fig*: the paper's)")
    r.add_argument("--y-m", type=_run_option("--y-m", "y_m"), default=None,
                   help="initial world y of the vehicle [m] (default 0; fig*: the paper's)")
    r.add_argument("--yaw-deg", type=_run_option("--yaw-deg", "yaw_deg"), default=None,
                   help="initial heading [deg] (default 0; fig*: the paper's)")
    r.add_argument("--params", type=_path("--params"), default=None, help="vehicle parameter TOML (default: built-in)")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override one parameter by its dotted path, e.g. --set belt.grouser_height_m=0.01 (repeatable)")
    r.add_argument("--step-s", type=_run_option("--step-s", "step_s"), default=None,
                   help="solver time step, 1e-5 to 0.01 [s]")
    r.add_argument("--settle-s", type=_run_option("--settle-s", "settle_s"), default=None, help="settling time [s]")
    r.add_argument("--max-wall-s", type=_positive("--max-wall-s", 0.0), default=None,
                   help="stop (status diverged) after this much wall time [s]")
    r.add_argument("--checkpoint-every-s", type=_positive("--checkpoint-every-s", 0.0, 86400.0), default=30.0,
                   help="write DIR/result.h5 with the data so far about this often (wall time) [s]")
    r.add_argument("--settle-cache", type=_path("--settle-cache"), default=None, metavar="DIR",
                   help=_SETTLE_CACHE_HELP)
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument("--reference", type=_path("--reference"), default=None,
                   help="measured signals CSV (time_s,<signal>_<unit>,...): TIC, RMSE, max error, "
                        "correlation -> DIR/metrics.json, metrics.csv")
    r.add_argument("--lead-in-s", type=_run_option("--lead-in-s", "lead_in_s"), default=None,
                   help="fig*: standstill before the first command [s] (default: the paper's, 3-4.6 s)")
    r.add_argument("--path", choices=("lane-change", "figure-eight"), default="lane-change",
                   help="tracking: the path to follow (default lane-change)")
    r.add_argument("--model", choices=("full", "reduced"), default="full",
                   help="tracking: the full multibody model or the reduced model of --reduced-params")
    r.add_argument("--reduced-params", default=None,
                   help="tracking --model reduced: a TOML from `bunker-exudyn identify` or a built-in set "
                        "(data/reduced: linoleum, sandy_loam_paper; default: the one named by --terrain)")
    r.add_argument("--control-period-s", type=_positive("--control-period-s", 0.0, 1.0), default=0.02,
                   help="tracking: control period [s] (default 0.02)")
    r.add_argument("--lookahead-m", type=_positive("--lookahead-m", 0.0, 10.0), default=0.6,
                   help="tracking: pure-pursuit look-ahead distance [m] (default 0.6)")
    _add_validation_parsers(sub)
    _add_plot_parser(sub)
    _add_export_parser(sub)
    _add_animate_parser(sub)
    _add_identify_parser(sub)
    _add_rig_parser(sub)
    _add_sweep_parser(sub)
    _add_compaction_parser(sub)
    return p


def _add_identify_parser(sub) -> None:
    """``identify --terrain SOIL --out params.toml``: the reduced model from full-model runs."""
    i = sub.add_parser("identify", help="identify the reduced model's coefficients from full-model runs "
                                        "(runs the identification manoeuvre unless --runs are given)")
    i.add_argument("--terrain", required=True, help="terrain or soil of the identification (built-in name or TOML)")
    i.add_argument("--out", required=True, type=_path("--out"), help="parameter TOML to write")
    i.add_argument("--runs", nargs="+", type=_path("--runs"), default=None,
                   help="result files of full-model runs to fit (default: run `run identification` now)")
    i.add_argument("--validate", nargs="+", type=_path("--validate"), default=[],
                   help="result files of other full-model runs (e.g. fig15/result.h5) to validate on: TIC "
                        "of forward speed and yaw rate and the speed ratio")
    i.add_argument("--elements", type=_run_option("--elements", "elements"), default=80,
                   help="belt elements per track of the identification run (default 80)")
    i.add_argument("--quiet", action="store_true", help="no progress output")


def _add_rig_parser(sub) -> None:
    """``rig plate-sinkage`` and ``rig traction``: soil test rigs on the vehicle's contact code."""
    from bunker_exudyn.studies.rig import DEFAULT_POINTS, MAX_POINTS
    rig = sub.add_parser("rig", help="soil test rigs on the vehicle's contact law; one JSON object on stdout")
    rigs = rig.add_subparsers(dest="rig", required=True, parser_class=_Parser)
    plate = rigs.add_parser("plate-sinkage", help="static sinkage of a rigid plate under a vertical load")
    traction = rigs.add_parser("traction", help="steady tractive effort, compaction resistance, drawbar pull at a slip")
    for q in (plate, traction):
        q.add_argument("--soil", required=True, help="soil: a built-in name (data/soils) or a path to a soil TOML")
        q.add_argument("--load-N", dest="load_N", required=True, type=_positive("--load-N"), help="vertical load [N]")
        q.add_argument("--width-m", required=True, type=_positive("--width-m", 0.0, 10.0), help="plate width [m]")
        q.add_argument("--length-m", required=True, type=_positive("--length-m", 0.0, 10.0),
                       help="plate (contact) length [m]")
        q.add_argument("--points", type=_positive("--points", 2, MAX_POINTS, integer=True, closed=True),
                       default=DEFAULT_POINTS,
                       help=f"contact points along the length, edges included (default {DEFAULT_POINTS})")
    traction.add_argument("--slip", required=True, type=_positive("--slip", 0.0, 1.0, closed=True),
                          help="slip i = 1 - V/V_t in [0, 1]")


def _add_sweep_parser(sub) -> None:
    """``sweep SPEC --out DIR``: a design study, every point an independent run (resumable)."""
    s = sub.add_parser("sweep", help="design study: run every point of a sweep specification (TOML), "
                                     "tables, plots and a sensitivity ranking in DIR; resumes an interrupted sweep")
    s.add_argument("spec", type=_path("SPEC"), help="sweep specification TOML (schema: bunker_exudyn.studies.sweep)")
    s.add_argument("--out", required=True, type=_path("--out"), help="sweep folder (ledger, points/NNNN/, tables, plots)")
    s.add_argument("--workers", type=_positive("--workers", 0, 1024, integer=True, closed=True), default=None,
                   help="worker processes (default 1; 0: in this process); with --scheduler: points in flight "
                        "(default: the cluster's threads)")
    s.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786): run the points on "
                                                     "that cluster (needs dask.distributed and a shared DIR)")
    s.add_argument("--restart", action="store_true", help="discard the results of a different specification in DIR")
    s.add_argument("--quiet", action="store_true", help="no progress output")


def _add_compaction_parser(sub) -> None:
    """``compaction RESULT.h5``: footprint, rut and soil stress at depth of a run on deformable soil."""
    from bunker_exudyn.studies.compaction import DEFAULT_CELL_M, DEFAULT_DEPTHS_M, DEFAULT_XI
    c = sub.add_parser("compaction", help="soil compaction assessment of a run: plots and CSV in DIR, "
                                          "one JSON summary on stdout")
    c.add_argument("result", type=_path("RESULT"), help="result file of a run (DIR/result.h5)")
    c.add_argument("--out", required=True, type=_path("--out"), help="output directory")
    c.add_argument("--xi", type=_positive("--xi", 0.0, 20.0), default=DEFAULT_XI,
                   help=f"concentration factor (3 Boussinesq, 4 hard, 5 normal, 6 soft soil; default {DEFAULT_XI:g})")
    c.add_argument("--depths-m", nargs="+", type=_positive("--depths-m", 0.0, 100.0), default=list(DEFAULT_DEPTHS_M),
                   help="depths below the contact for the stress maps [m] (default 0.1 0.2 0.3 0.5)")
    c.add_argument("--precompression-kPa", dest="precompression_kPa", type=_positive("--precompression-kPa", 0.0, 1e5),
                   default=None, help="soil precompression stress for the risk maps [kPa] (default: no risk map)")
    c.add_argument("--cell-m", type=_positive("--cell-m", 0.0, 1.0), default=DEFAULT_CELL_M,
                   help=f"footprint ground cell [m] (default {DEFAULT_CELL_M:g})")
    c.add_argument("--every", type=_positive("--every", 1, 10**6, integer=True, closed=True), default=None,
                   help="evaluate the soil stress at every K-th sample (default: automatic per depth)")


def _add_plot_parser(sub) -> None:
    """``plot RESULT.h5``: every figure the study would have made, from the file alone."""
    from bunker_exudyn.studies.plots import FIGURE_FORMATS
    pl = sub.add_parser("plot", help="make every figure of a result.h5 from the file alone")
    pl.add_argument("result", type=_path("RESULT"), help="result.h5 of a run or of the stepping API's save()")
    pl.add_argument("--out", type=_path("--out"), default=None, help="output folder (default: the file's folder)")
    pl.add_argument("--format", choices=FIGURE_FORMATS, default="png", help="file format (default png)")
    pl.add_argument("--dpi", type=_positive("--dpi", 10, 1200, integer=True, closed=True), default=110,
                    help="resolution of raster output, 10-1200 (default 110)")


def _add_export_parser(sub) -> None:
    """``export RESULT.h5 --csv DIR | --mat FILE | --vtk DIR``."""
    ex = sub.add_parser("export", help="write a result.h5 as CSV files, a MATLAB file or a ParaView series")
    ex.add_argument("result", type=_path("RESULT"), help="result.h5")
    to = ex.add_mutually_exclusive_group(required=True)
    to.add_argument("--csv", type=_path("--csv"), metavar="DIR", help="folder for timeseries.csv and the per-element CSVs")
    to.add_argument("--mat", type=_path("--mat"), metavar="FILE", help="MATLAB .mat file to write")
    to.add_argument("--vtk", type=_path("--vtk"), metavar="DIR",
                    help="folder for a ParaView time series (frame_NNNN.vtp and series.pvd)")
    ex.add_argument("--every", type=_positive("--every", 1, 100000, integer=True, closed=True), default=10,
                    help="--vtk: one frame every K samples (default 10: 10 frames per simulated second)")


def cmd_export(args) -> int:
    """Export a result file; print what was written (and what a CSV cannot hold) as JSON."""
    from bunker_exudyn.io.results import export_csv, export_mat
    result = _load_result("RESULT", args.result)
    if args.csv is not None:
        _not_a_file("--csv", args.csv)
        print(json.dumps(export_csv(result, args.csv), indent=2))
    elif args.vtk is not None:
        from bunker_exudyn.studies.animation import AnimationError, export_vtk_series
        _not_a_file("--vtk", args.vtk)
        try:
            print(json.dumps({"files": [str(export_vtk_series(result, args.vtk, args.every))]}, indent=2))
        except AnimationError as exc:
            raise UsageError(str(exc)) from None
    else:
        if args.mat.is_dir():
            raise UsageError(f"--mat {args.mat}: is a directory; give the .mat file to write")
        print(json.dumps({"files": [str(export_mat(result, args.mat))]}, indent=2))
    return 0


def _add_animate_parser(sub) -> None:
    """``animate RESULT.h5 --out FILE``."""
    an = sub.add_parser("animate", help="animate a result.h5 (side view following the vehicle, top view) as GIF or MP4")
    an.add_argument("result", type=_path("RESULT"), help="result.h5 of a run with element fields")
    an.add_argument("--out", required=True, type=_path("--out"), help="FILE.gif or FILE.mp4 (MP4 needs ffmpeg)")
    an.add_argument("--fps", type=_positive("--fps", 1, 60, closed=True), default=20.0, help="frames per second (1-60)")
    an.add_argument("--speed", type=_positive("--speed", 0.0, 100.0), default=1.0,
                    help="simulated seconds per second of video (default 1)")
    an.add_argument("--max-frames", type=_positive("--max-frames", 2, 5000, integer=True, closed=True), default=600,
                    help="frames at most (evenly thinned; default 600)")


def cmd_animate(args) -> int:
    """Write the animation of a result file; print the file as JSON."""
    from bunker_exudyn.studies.animation import AnimationError, animate
    from bunker_exudyn.studies.registry import params_of, terrain_of
    result = _load_result("RESULT", args.result)
    try:
        path = animate(result, args.out, params_of(result), terrain_of(result), args.fps, args.speed, args.max_frames)
    except AnimationError as exc:
        raise UsageError(str(exc)) from None
    print(json.dumps({"animation": str(path)}))
    return 0


def cmd_plot(args) -> int:
    """Write the figures of a result file; print the files written as JSON."""
    from bunker_exudyn.studies.plots import FigureFormat
    from bunker_exudyn.studies.registry import figures_from_attributes
    result = _load_result("RESULT", args.result)
    out = args.out if args.out is not None else args.result.parent
    _not_a_file("--out", out)
    files = figures_from_attributes(result, out, FigureFormat(args.format, args.dpi))
    print(json.dumps({"figures": [str(f) for f in files]}, indent=2))
    return 0


def _add_validation_parsers(sub) -> None:
    """``report DIR... --out FILE`` and ``validate --out DIR``: the paper's validation (Sec. 3)."""
    rep = sub.add_parser("report", help="one self-contained HTML report over run directories")
    rep.add_argument("dirs", nargs="+", type=_path("DIR"), help="run directories (each with result.h5)")
    rep.add_argument("--out", required=True, type=_path("--out"), help="HTML file to write")
    v = sub.add_parser("validate", help="run the paper's five validation studies into DIR/fig15 ... "
                                        "and write DIR/report.html")
    v.add_argument("--out", required=True, type=_path("--out"), help="output directory")
    v.add_argument("--duration-scale", type=_positive("--duration-scale", 0.0, 10.0), default=1.0,
                   help="factor on each study's duration after its first command (default 1 = the paper's)")
    v.add_argument("--duration", type=_run_option("--duration", "duration"), default=None,
                   help="one duration for every study [s] (smoke runs; overrides --duration-scale)")
    v.add_argument("--elements", type=_run_option("--elements", "elements"), default=80,
                   help="belt elements per track (default 80)")
    v.add_argument("--lead-in-s", type=_run_option("--lead-in-s", "lead_in_s"), default=None,
                   help="standstill before the first command [s] (default: the paper's, 3-4.6 s)")
    v.add_argument("--settle-s", type=_run_option("--settle-s", "settle_s"), default=None, help="settling time [s]")
    v.add_argument("--inputs-dir", type=_path("--inputs-dir"), default=None,
                   help="folder of the recorded Fig_NN_speeds.mat: studies whose file is there use it")
    v.add_argument("--reference-dir", type=_path("--reference-dir"), default=None, help="folder of reference CSVs named fig15.csv ...")
    v.add_argument("--max-wall-s", type=_positive("--max-wall-s", 0.0), default=None,
                   help="wall-time limit per study [s]")
    v.add_argument("--settle-cache", type=_path("--settle-cache"), default=None, metavar="DIR",
                   help=_SETTLE_CACHE_HELP)
    v.add_argument("--quiet", action="store_true", help="no progress output")


def _not_a_file(option: str, path: Path) -> None:
    """An output directory option must not name an existing file (found before any run)."""
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: is a file; give a directory (new or existing)")


def _settle_cache(args):
    """The ``--settle-cache`` of ``args`` as a SettleCache (checked: not a file), or None."""
    folder = getattr(args, "settle_cache", None)
    if folder is None:
        return None
    from bunker_exudyn.simulation.settling import SettleCache
    _not_a_file("--settle-cache", folder)
    if folder.is_dir() and not os.access(folder, os.W_OK):
        print(f"warning: --settle-cache {folder}: not writable; settled states are restored from it but not kept",
              file=sys.stderr)
    return SettleCache(folder)


def cmd_report(args) -> int:
    from bunker_exudyn.studies.report import write_report
    if args.out.is_dir():
        raise UsageError(f"--out {args.out}: is a directory; give the HTML file to write, e.g. {args.out / 'report.html'}")
    print(write_report(args.dirs, args.out))
    return 0


def cmd_validate(args) -> int:
    from bunker_exudyn.studies.report import run_validation
    for name, folder in (("--inputs-dir", args.inputs_dir), ("--reference-dir", args.reference_dir)):
        if folder is not None and not folder.is_dir():
            raise UsageError(f"{name}: {folder} is not a directory")
    _not_a_file("--out", args.out)
    with stop_on_signals() as stop:
        report, summaries = run_validation(
            args.out, duration_scale=args.duration_scale, duration_s=args.duration, elements=args.elements,
            lead_in_s=args.lead_in_s, settle_s=args.settle_s, inputs_dir=args.inputs_dir,
            reference_dir=args.reference_dir, max_wall_s=args.max_wall_s, settle_cache=_settle_cache(args),
            progress_factory=lambda study: _progress_printer(study.duration_s, args.quiet),
            log=None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True)), stop=stop)
    print(json.dumps({"report": str(report), "studies": summaries}, indent=2))
    if stop.reason is not None:
        print(f"bunker-exudyn: validation {stop.reason}; the studies not begun were not run", file=sys.stderr)
        return stop.exit_code
    return 0 if all(s["status"] == "completed" for s in summaries) else EXIT_DIVERGED


def _code_of(result) -> str:
    """'git abcdef12', else 'source sha256 0123456789ab' (code installed outside git), else 'code unknown'."""
    commit = str(result.attributes.get("git_commit", "unknown"))
    if commit != "unknown":
        return f"git {commit[:8]}"
    source = str(result.attributes.get("source_sha256", ""))
    return f"source sha256 {source[:12]}" if source else "code unknown"


def _progress_printer(total_s: float, quiet: bool):
    """Progress lines on stderr about every 5 s of wall time: while settling (negative study time)
    how far it is, then the study time with an estimate of the time left from the rate since
    the settling ended (the settling's cost is not the run's)."""
    last = [-math.inf]
    start = [None]  # wall time of the first sample at t >= 0 [s]

    def show(t: float, wall: float) -> None:
        if quiet:
            return
        if t < 0.0:
            if wall - last[0] >= 5.0:
                last[0] = wall
                print(f"  settling: {-t:5.2f} s to go   wall {wall:7.1f} s", file=sys.stderr, flush=True)
            return
        if start[0] is None:
            start[0] = wall
        if wall - last[0] < 5.0 and t < total_s - 1e-9:
            return
        last[0] = wall
        rate = (wall - start[0]) / t if t > 0.05 else float("nan")
        left = f"~{rate * (total_s - t):6.0f} s left" if math.isfinite(rate) else "~     ? s left"
        print(f"  t = {t:7.2f} / {total_s:.2f} s   wall {wall:7.1f} s   {left}", file=sys.stderr, flush=True)
    return show


def _load_result(option: str, path: Path):
    """A result file given on the command line, or a UsageError naming the option."""
    from bunker_exudyn.io.results import Result
    if not path.is_file():
        raise UsageError(f"{option} {path}: file not found")
    try:
        result = Result.from_hdf5(path)
    except (OSError, KeyError, ValueError) as exc:
        raise UsageError(f"{option} {path}: not a readable result file ({one_line(exc)[:120]})") from None
    missing = [c for c in ("time_s", "chassis/velocity_vehicle_m_per_s", "chassis/angular_velocity_rad_per_s",
                           "inputs/sprocket_speed_right_rad_per_s", "inputs/sprocket_speed_left_rad_per_s")
               if c not in result.channels]
    if missing:
        raise UsageError(f"{option} {path}: channel {missing[0]} missing (not a run of the full model?)")
    if len(result["time_s"]) < 3 or result["time_s"][-1] <= 0.0:
        raise UsageError(f"{option} {path}: the run has no samples after settling")
    return result


def cmd_identify(args) -> int:
    """Fit the reduced model; write the TOML and print the fit and validation as JSON."""
    from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track
    from bunker_exudyn.params.vehicle import load_vehicle
    from bunker_exudyn.studies import identification as ident
    from bunker_exudyn.params.terrain import load_terrain
    try:
        terrain = load_terrain(args.terrain)
    except TerrainError as exc:
        raise UsageError(f"--terrain {exc}") from None
    if args.out.is_dir():
        raise UsageError(f"--out {args.out}: is a directory; give the TOML file to write")
    validation_runs = [_load_result("--validate", path) for path in args.validate]
    if args.runs:
        runs = [_load_result("--runs", path) for path in args.runs]
        names = [str(path) for path in args.runs]
    else:
        run_dir = args.out.with_name(args.out.stem + "_identification_run")
        ns = argparse.Namespace(study="identification", terrain=args.terrain, elements=args.elements, quiet=args.quiet,
                                out=run_dir, max_wall_s=None, checkpoint_every_s=60.0)
        from bunker_exudyn.studies.registry import make_study, summarise, write_outputs
        study = make_study("identification", RunOptions(terrain=args.terrain, elements=args.elements))
        run_dir.mkdir(parents=True, exist_ok=True)
        if _execute(study, ns, summarise, write_outputs, print_summary=False) != 0:
            raise RuntimeError(f"the identification run diverged (see {run_dir}/result.h5)")
        runs = [_load_result("--runs", run_dir / "result.h5")]
        names = [str(run_dir / "result.h5")]
    params = load_vehicle(None)
    mass = float(runs[0].attributes.get("total_mass_kg", 180.0))
    radius = effective_rolling_radius(params, layout_track(params, int(runs[0].attributes.get("elements_per_track", 80))))
    initial = ident.initial_parameters(mass, radius, params.chassis.track_gauge_m, str(args.terrain),
                                       params.environment.gravity_m_per_s2, params.drive.speed_filter_cutoff_Hz)
    outcome = ident.fit_reduced_model(runs, initial)
    described = [f"{name}: full-model run '{r.attributes.get('study', '?')}' on {r.attributes.get('terrain', '?')} "
                 f"(N = {r.attributes.get('elements_per_track', '?')}, {_code_of(r)})" for name, r in zip(names, runs)]
    path = ident.write_identification(outcome, args.out, described)
    report = {"parameters": str(path), "identified": outcome.params.as_dict(), "fit": outcome.fit,
              "least_squares": {"cost": outcome.cost, "evaluations": outcome.evaluations, "wall_s": outcome.wall_s},
              "validation": ident.validate_reduced_model(outcome.params, validation_runs)}
    if args.validate:
        args.out.with_suffix(".validation.json").write_text(json.dumps(report, indent=2))
    print(json.dumps(report, indent=2))
    return 0


def cmd_tracking(args) -> int:
    """``run tracking``: pure pursuit along a path with the full or the reduced model."""
    from bunker_exudyn.studies import tracking
    from bunker_exudyn.studies.registry import make_study
    from bunker_exudyn.simulation.stepping import Simulation
    from bunker_exudyn.params.terrain import load_terrain
    _not_a_file("--out", args.out)
    _settle_cache(args)  # checked for both models; the reduced model does not settle
    path = tracking.builtin_path(args.path)
    x0, y0, yaw0 = path.start_pose()
    speed = 0.5 if args.v_m_per_s is None else args.v_m_per_s
    if not 0.0 < speed <= 2.0:
        raise UsageError(f"--v-m-per-s: tracking speed must be in (0, 2] m/s (got {speed:g})")
    controller = tracking.PurePursuit(speed_m_per_s=speed, lookahead_m=args.lookahead_m)
    if args.model == "reduced":
        from bunker_exudyn.model.reduced import load_reduced_parameters
        from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
        source = args.reduced_params if args.reduced_params is not None else (args.terrain or "linoleum")
        try:
            reduced = load_reduced_parameters(source)
        except ReducedParametersError as exc:
            raise UsageError(f"--reduced-params {exc}") from None
        sim = ReducedSimulation(reduced, (x0, y0, yaw0))
        title = f"tracking {path.name}: reduced model ({reduced.terrain})"
    else:
        if args.terrain is not None:
            try:
                load_terrain(args.terrain)
            except TerrainError as exc:
                raise UsageError(f"--terrain {exc}") from None
        args.x_m, args.y_m, args.yaw_deg = x0, y0, math.degrees(yaw0)
        study = replace(make_study("rest", run_options(args)), name="tracking", description=f"pure pursuit along {path.name}",
                        record_element_fields=False)
        sim = Simulation(study, max_wall_s=args.max_wall_s, settle_cache=_settle_cache(args))
        title = f"tracking {path.name}: full model on {getattr(study.terrain, 'name', args.terrain)}"
    args.out.mkdir(parents=True, exist_ok=True)
    limit = args.duration if args.duration is not None else 1.5 * path.length_m / speed + 2.0
    outcome = tracking.track_path(sim, path, controller, args.control_period_s, max_time_s=limit,
                                  progress=_progress_printer(limit, args.quiet), checkpoint_path=args.out / "result.h5",
                                  checkpoint_every_s=args.checkpoint_every_s)
    tracking.write_tracking_outputs(outcome, path, args.out, title)
    print(json.dumps(outcome.summary, indent=2))
    if outcome.summary["status"] != "completed":
        print(f"bunker-exudyn: {outcome.summary['status']}", file=sys.stderr)
        return EXIT_DIVERGED
    return 0


def cmd_run(args) -> int:
    if args.study == "tracking":
        return cmd_tracking(args)
    from bunker_exudyn.studies.registry import make_study, summarise, write_outputs
    from bunker_exudyn.studies.validation import load_reference
    from bunker_exudyn.params.terrain import load_terrain
    _not_a_file("--out", args.out)
    _settle_cache(args)
    _check_command(args)
    if args.terrain is not None:  # name the option (make_study loads it again: cheap)
        try:
            load_terrain(args.terrain)
        except TerrainError as exc:
            raise UsageError(f"--terrain {exc}") from None
    study = make_study(args.study, run_options(args))  # all user input is read and validated here
    reference = None if args.reference is None else (args.reference, load_reference(args.reference))
    try:  # an unwritable --out fails now, not after the run
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {args.out}: cannot create the directory ({exc.strerror or exc})") from None
    try:
        return _execute(study, args, summarise, functools.partial(write_outputs, reference=reference))
    except InputError as exc:  # raised by our own code after every input was read and checked
        raise RuntimeError(f"internal error after input validation: {exc}") from exc


def _check_command(args) -> None:
    """The sprocket speeds of a commanded (V, omega) must stay within the input limit (as a file's)."""
    if args.study not in ("step-steer", "pivot-turn") or args.inputs is not None:
        return
    v = (0.5 if args.study == "step-steer" else 0.0) if args.v_m_per_s is None else args.v_m_per_s
    om = 1.0 if args.omega_rad_per_s is None else args.omega_rad_per_s
    right, left = DEFAULT_CONTROLLER_MAP.wheel_speeds(v, om)
    if max(abs(right), abs(left)) > MAX_ABS_SPROCKET_SPEED_RAD_PER_S:
        raise UsageError(f"--v-m-per-s {v:g} with --omega-rad-per-s {om:g} needs sprocket speeds of {right:.1f} "
                         f"(right) and {left:.1f} (left) rad/s; allowed: |speed| <= "
                         f"{MAX_ABS_SPROCKET_SPEED_RAD_PER_S:g} rad/s")


def _execute(study, args, summarise, write_outputs, print_summary: bool = True) -> int:
    if not args.quiet:
        print(f"{study.name}: {study.description}", file=sys.stderr)
        print(f"  elements per track {study.elements_per_track}, settling {study.settle_s:g} s, "
              f"duration {study.duration_s:g} s, step {study.solver.step_s:g} s", file=sys.stderr)
    with stop_on_signals() as stop:
        result = study.run(progress=_progress_printer(study.duration_s, args.quiet), max_wall_s=args.max_wall_s,
                           checkpoint_path=Path(args.out) / "result.h5",
                           checkpoint_every_s=getattr(args, "checkpoint_every_s", 30.0),
                           settle_cache=_settle_cache(args), stop=stop)
    summary = summarise(study, result)
    write_outputs(study, result, summary, args.out)
    if print_summary:
        print(json.dumps(summary, indent=2))
    for warning in summary.get("warnings", []):
        print(f"warning: {warning}", file=sys.stderr)
    if not result.completed:
        print(f"bunker-exudyn: {result.status}", file=sys.stderr)
        return stop.exit_code if stop.reason is not None else EXIT_DIVERGED
    return 0


def cmd_rig(args) -> int:
    """Run one soil test rig and print its result as one JSON object (exit 0)."""
    from bunker_exudyn.studies import rig
    from bunker_exudyn.params.soils import load_soil
    try:
        soil = load_soil(args.soil)
    except SoilError as exc:  # the message starts with the name or file given
        raise UsageError(f"--soil {exc}") from None
    try:
        if args.rig == "plate-sinkage":
            result = rig.plate_sinkage(soil, args.load_N, args.width_m, args.length_m, points=args.points)
        else:
            result = rig.traction_at_slip(soil, args.load_N, args.width_m, args.length_m, args.slip, points=args.points)
    except rig.RigError as exc:  # e.g. a load the soil cannot carry: name the option
        raise UsageError(f"--{exc.argument.replace('_', '-')}: {exc.reason}") from None
    print(json.dumps(result.as_dict(), indent=2))
    return 0


def cmd_compaction(args) -> int:
    """Assess a result file, write plots and CSV into ``--out`` and print one JSON summary (exit 0)."""
    from bunker_exudyn.studies.compaction import run_assessment
    pc = None if args.precompression_kPa is None else 1e3 * args.precompression_kPa
    summary = run_assessment(args.result, args.out, xi=args.xi, depths_m=args.depths_m, precompression_Pa=pc,
                             cell_m=args.cell_m, time_stride=args.every)
    print(json.dumps(summary, indent=2))
    return 0


def cmd_sweep(args) -> int:
    """Run or resume a sweep; exit 0 if every point completed, 1 if a point diverged, failed or is unfinished."""
    from bunker_exudyn.studies import sweep
    spec = sweep.load_spec(args.spec)
    _not_a_file("--out", args.out)
    done = sum(r.get("event") == "finished" for r in sweep.check_resumable(spec, args.out, args.restart))
    show = None if args.quiet else (lambda p: print(sweep.format_progress(p), file=sys.stderr, flush=True))
    with sweep.open_executor(args.workers, args.scheduler) as (executor, slots):
        if not args.quiet:
            print(f"sweep {args.spec}: {len(spec.points)} points ({spec.method}, {done} already finished), "
                  f"{len(spec.metrics)} metrics, {slots} in flight -> {args.out}", file=sys.stderr)
        outcome = sweep.run_sweep(spec, args.out, executor, slots, progress=show, restart=args.restart)
    print(json.dumps(outcome.as_dict(), indent=2))
    if outcome.unfinished:
        print(f"bunker-exudyn: sweep incomplete, {outcome.unfinished} points not finished ({outcome.stopped}); "
              f"rerun the same command to resume", file=sys.stderr)
    return 0 if outcome.all_completed else EXIT_DIVERGED


def _warning_line(message, category, filename, lineno, line=None) -> str:
    """Warnings of the library (e.g. a settled state that could not be kept) as one line."""
    return f"warning: {one_line(message)}\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    previous_format, warnings.formatwarning = warnings.formatwarning, _warning_line
    try:
        return _dispatch(argv, debug)
    finally:
        warnings.formatwarning = previous_format


def _dispatch(argv: list[str], debug: bool) -> int:
    try:
        args = build_parser().parse_args(argv)
        commands = {"run": cmd_run, "report": cmd_report, "validate": cmd_validate, "rig": cmd_rig,
                    "sweep": cmd_sweep, "compaction": cmd_compaction, "identify": cmd_identify, "plot": cmd_plot,
                    "export": cmd_export, "animate": cmd_animate}
        return commands[args.command](args)
    except InputError as exc:  # every reader's bad-input error (bunker_exudyn.schema), UsageError included
        if debug:
            raise
        print(f"error: {one_line(exc) or type(exc).__name__}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # an internal error: say so in one line, never a traceback
        if debug:
            raise
        print(f"internal error: {type(exc).__name__}: {one_line(exc)[:300]} "
              f"(rerun with --debug for a traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
