"""``bunker-exudyn run``: one study, or closed-loop path tracking."""
from __future__ import annotations

import functools
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

from bunker_exudyn.cli.common import (
    EXIT_DIVERGED, SETTLE_CACHE_HELP, UsageError, add_run_options, execute, output_folder, path_arg, number_in_range,
    progress_printer, run_options, settle_cache, write_or_rescue)
from bunker_exudyn.io.recorded_inputs import MAX_ABS_SPROCKET_SPEED_RAD_PER_S
from bunker_exudyn.model.reduced import ReducedParametersError, load_reduced_parameters
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.commands import DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.experiments import Rest
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
from bunker_exudyn.simulation.stepping import Simulation
from bunker_exudyn.simulation.stopping import stop_on_signals
from bunker_exudyn.simulation.study import ground_remembers
from bunker_exudyn.studies.runs import tracking
from bunker_exudyn.studies.runs.registry import STUDY_NAMES, make_study, summarise, write_outputs
from bunker_exudyn.studies.runs.validation import load_reference


#: The options only ``run tracking`` reads, and their defaults (written once: the parser's
#: defaults, and what another study refuses when it is given anything else).
TRACKING_ONLY = {"path": "lane-change", "model": "full", "reduced_params": None, "control_period_s": 0.02,
                 "lookahead_m": 0.6}


def add_parser(sub) -> None:
    """``run STUDY --out DIR``: one study (or ``tracking``), DIR/result.h5 and plots."""
    r = sub.add_parser("run", help="run a study and write DIR/result.h5 and plots")
    r.add_argument("study", choices=STUDY_NAMES + ("tracking",))
    r.add_argument("--out", required=True, type=path_arg("--out"), help="output directory")
    add_run_options(r)  # every declared run option (simulation/options.py), its range and help from there
    r.add_argument("--passes", type=number_in_range("--passes", 1.0, 50.0, integer=True, closed=True), default=None,
                   help="soil with memory: drive the study N times over the same ground, each pass from the "
                        "ruts of the one before (results in OUT/pass_1 .. OUT/pass_N)")
    r.add_argument("--terrain-snapshots-s", dest="terrain_snapshots_s", nargs="+",
                   type=number_in_range("--terrain-snapshots-s", 0.0, 3600.0, closed=True), default=None, metavar="T",
                   help="soil with memory: also keep the ground's maps at these result times [s]")
    r.add_argument("--no-soil-memory", dest="soil_memory", action="store_false",
                   help="treat every soil as elastic, even one with unloading parameters")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override one parameter by its dotted path, e.g. --set belt.grouser_height_m=0.01 (repeatable)")
    r.add_argument("--max-wall-s", type=number_in_range("--max-wall-s", 0.0), default=None,
                   help="stop (status diverged) after this much wall time [s]")
    r.add_argument("--checkpoint-every-s", type=number_in_range("--checkpoint-every-s", 0.0, 86400.0), default=30.0,
                   help="write DIR/result.h5 with the data so far about this often (wall time) [s]")
    r.add_argument("--settle-cache", type=path_arg("--settle-cache"), default=None, metavar="DIR",
                   help=SETTLE_CACHE_HELP)
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument("--reference", type=path_arg("--reference"), default=None,
                   help="measured signals CSV (time_s,<signal>_<unit>,...): TIC, RMSE, max error, "
                        "correlation -> DIR/metrics.json, metrics.csv")
    r.add_argument("--path", choices=("lane-change", "figure-eight"), default=TRACKING_ONLY["path"],
                   help=f"tracking: the path to follow (default {TRACKING_ONLY['path']})")
    r.add_argument("--model", choices=("full", "reduced"), default=TRACKING_ONLY["model"],
                   help="tracking: the full multibody model or the reduced model of --reduced-params")
    r.add_argument("--reduced-params", default=TRACKING_ONLY["reduced_params"],
                   help="tracking --model reduced: a TOML from `bunker-exudyn identify` or a built-in set "
                        "(data/reduced: linoleum, sandy_loam_paper; default: the one named by --terrain)")
    r.add_argument("--control-period-s", type=number_in_range("--control-period-s", 0.0, 1.0),
                   default=TRACKING_ONLY["control_period_s"],
                   help=f"tracking: control period [s] (default {TRACKING_ONLY['control_period_s']:g})")
    r.add_argument("--lookahead-m", type=number_in_range("--lookahead-m", 0.0, 10.0), default=TRACKING_ONLY["lookahead_m"],
                   help=f"tracking: pure-pursuit look-ahead distance [m] (default {TRACKING_ONLY['lookahead_m']:g})")


def cmd_tracking(args) -> int:
    """``run tracking``: pure pursuit along a path with the full or the reduced model."""
    output_folder("--out", args.out)
    settle_cache(args)  # checked for both models; the reduced model does not settle
    path = tracking.builtin_path(args.path)
    x0, y0, yaw0 = path.start_pose()
    speed = 0.5 if args.v_m_per_s is None else args.v_m_per_s
    if not 0.0 < speed <= 2.0:
        raise UsageError(f"--v-m-per-s: tracking speed must be in (0, 2] m/s (got {speed:g})")
    controller = tracking.PurePursuit(speed_m_per_s=speed, lookahead_m=args.lookahead_m)
    if args.model == "reduced":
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
        study = replace(Rest(name="tracking", description=f"pure pursuit along {path.name}").study(run_options(args)),
                        record_element_fields=False)
        sim = Simulation(study, max_wall_s=args.max_wall_s, settle_cache=settle_cache(args))
        title = f"tracking {path.name}: full model on {getattr(study.terrain, 'name', args.terrain)}"
    args.out.mkdir(parents=True, exist_ok=True)
    limit = args.duration_s if args.duration_s is not None else tracking.default_time_limit_s(path, speed)
    progress = progress_printer(limit, args.quiet)
    with stop_on_signals() as stop:
        try:
            outcome = tracking.track_path(sim, path, controller, args.control_period_s, max_time_s=limit,
                                          progress=progress, checkpoint_path=args.out / "result.h5",
                                          checkpoint_every_s=args.checkpoint_every_s, stop=stop)
        finally:
            progress.close()
    written = write_or_rescue(lambda folder: tracking.write_tracking_outputs(outcome, path, folder, title), args.out)
    print(json.dumps(outcome.summary, indent=2))
    if outcome.summary["status"] != "completed":
        print(f"bunker-exudyn: {outcome.summary['status']}", file=sys.stderr)
    if written != 0:
        return written
    if stop.reason is not None:
        return stop.exit_code
    return EXIT_DIVERGED if outcome.summary["status"] != "completed" else 0


def command(args) -> int:
    """Run the study of ``args`` (or tracking); exit 0, 1 if it diverged, 130/143 on a signal."""
    if args.study == "tracking":
        if args.passes is not None:
            raise UsageError("--passes: not for tracking (drive a study N times; tracking takes --terrain-state)")
        return cmd_tracking(args)
    given = [f"--{name.replace('_', '-')}" for name, default in TRACKING_ONLY.items() if getattr(args, name) != default]
    if given:  # never ignored in silence: `run step-steer --model reduced` would run the full model
        raise UsageError(f"{', '.join(given)}: only for `run tracking` (the {args.study} study runs the full "
                         "model; the reduced model's other front doors: the stepping API and export-fmu)")
    output_folder("--out", args.out)
    settle_cache(args)
    _check_command(args)
    if args.terrain is not None:  # name the option (make_study loads it again: cheap)
        try:
            load_terrain(args.terrain)
        except TerrainError as exc:
            raise UsageError(f"--terrain {exc}") from None
    study = make_study(args.study, run_options(args))  # all user input is read and validated here
    if args.passes is not None and not ground_remembers(study.terrain, study.soil_memory):
        raise UsageError("--passes: needs a soil with memory (unloading parameters) and the memory on")
    reference = None if args.reference is None else (args.reference, load_reference(args.reference))
    try:  # an unwritable --out fails now, not after the run
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {args.out}: cannot create the directory ({exc.strerror or exc})") from None
    try:
        if args.passes is None:
            return execute(study, args, summarise, functools.partial(write_outputs, reference=reference))
        return _run_passes(study, args, reference)
    except InputError as exc:  # raised by our own code after every input was read and checked
        raise RuntimeError(f"internal error after input validation: {exc}") from exc


def _run_passes(study, args, reference) -> int:
    """``--passes N``: the study N times from the same start, each pass on the ground the pass
    before left (its ``terrain/*`` maps), results in OUT/pass_k; stops at the first pass that
    does not complete."""
    passes = int(args.passes)
    base, previous = Path(args.out), study.soil_memory.initial_state
    for k in range(1, passes + 1):
        args.out = base / f"pass_{k}"
        args.out.mkdir(parents=True, exist_ok=True)
        this = replace(study, description=f"{study.description} (pass {k} of {passes})",
                       soil_memory=replace(study.soil_memory, initial_state=previous))
        code = execute(this, args, summarise, functools.partial(write_outputs, reference=reference))
        if code != 0:
            return code
        previous = str(args.out / "result.h5")
    return 0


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
