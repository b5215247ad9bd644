"""``bunker-exudyn identify``: the reduced model's coefficients from runs of the full model."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from bunker_exudyn.cli.common import UsageError, add_run_options, code_of, execute, load_result, path_arg
from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies.runs import identification as ident
from bunker_exudyn.studies.analysis.agreement import lowpass_min_samples
from bunker_exudyn.studies.runs.registry import make_study, summarise, write_outputs
from bunker_exudyn.io.safe_files import write_text_atomic
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK


def add_parser(sub) -> None:
    """``identify --terrain SOIL --out params.toml``: the reduced model from full-model runs."""
    i = sub.add_parser("identify", help="identify the reduced model's coefficients from full-model runs "
                                        "(runs the identification manoeuvre unless --runs are given)")
    i.add_argument("--terrain", required=True, help="terrain or soil of the identification (built-in name or TOML)")
    i.add_argument("--out", required=True, type=path_arg("--out"), help="parameter TOML to write")
    i.add_argument("--runs", nargs="+", type=path_arg("--runs"), default=None,
                   help="result files of full-model runs to fit (default: run `run identification` now)")
    i.add_argument("--validate", nargs="+", type=path_arg("--validate"), default=[],
                   help="result files of other full-model runs (e.g. fig15/result.h5) to validate on: TIC "
                        "of forward speed and yaw rate and the speed ratio")
    add_run_options(i, ("elements",), help={
        "elements": f"belt elements per track of the identification run (default {DEFAULT_ELEMENTS_PER_TRACK})"})
    i.add_argument("--quiet", action="store_true", help="no progress output")


def _fit_run(option: str, path: Path):
    """A full-model result to fit or validate on (:func:`load_result`), long enough for the
    low-passed comparison of :func:`~bunker_exudyn.studies.runs.identification.compare`."""
    result = load_result(option, path)
    samples = int(np.count_nonzero(np.asarray(result["time_s"]) >= 0.0))
    if samples < lowpass_min_samples():
        raise UsageError(f"{option} {path}: the run has {samples} samples after settling; the fit compares "
                         f"low-passed signals and needs at least {lowpass_min_samples()} (a longer run)")
    return result


def command(args) -> int:
    """Fit the reduced model; write the TOML and print the fit and validation as JSON."""
    try:
        load_terrain(args.terrain)  # a bad name or file fails now, before any run
    except TerrainError as exc:
        raise UsageError(f"--terrain {exc}") from None
    if args.out.is_dir():
        raise UsageError(f"--out {args.out}: is a directory; give the TOML file to write")
    validation_runs = [_fit_run("--validate", path) for path in args.validate]
    if args.runs:
        runs = [_fit_run("--runs", path) for path in args.runs]
        names = [str(path) for path in args.runs]
    else:
        run_dir = args.out.with_name(args.out.stem + "_identification_run")
        ns = argparse.Namespace(study="identification", terrain=args.terrain, elements=args.elements, quiet=args.quiet,
                                out=run_dir, max_wall_s=None, checkpoint_every_s=60.0)
        study = make_study("identification", RunOptions(terrain=args.terrain, elements=args.elements))
        run_dir.mkdir(parents=True, exist_ok=True)
        if execute(study, ns, summarise, write_outputs, print_summary=False) != 0:
            raise RuntimeError(f"the identification run diverged (see {run_dir}/result.h5)")
        runs = [load_result("--runs", run_dir / "result.h5")]
        names = [str(run_dir / "result.h5")]
    params = load_vehicle(None)
    mass = float(runs[0].attributes.get("total_mass_kg", 180.0))
    radius = effective_rolling_radius(params, layout_track(params, int(runs[0].attributes.get("elements_per_track", DEFAULT_ELEMENTS_PER_TRACK))))
    initial = ident.initial_parameters(mass, radius, params.chassis.track_gauge_m, str(args.terrain),
                                       params.environment.gravity_m_per_s2, params.drive.speed_filter_cutoff_Hz)
    outcome = ident.fit_reduced_model(runs, initial)
    described = [f"{name}: full-model run '{r.attributes.get('study', '?')}' on {r.attributes.get('terrain', '?')} "
                 f"(N = {r.attributes.get('elements_per_track', '?')}, {code_of(r)})" for name, r in zip(names, runs)]
    path = ident.write_identification(outcome, args.out, described)
    report = {"parameters": str(path), "identified": outcome.params.as_dict(), "fit": outcome.fit,
              "least_squares": {"cost": outcome.cost, "evaluations": outcome.evaluations, "wall_s": outcome.wall_s},
              "validation": ident.validate_reduced_model(outcome.params, validation_runs)}
    if args.validate:
        write_text_atomic(args.out.with_suffix(".validation.json"), json.dumps(report, indent=2))
    print(json.dumps(report, indent=2))
    return 0
