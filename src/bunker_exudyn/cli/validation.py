"""``bunker-exudyn report`` and ``validate``: the paper's validation (Sec. 3) and its HTML report."""
from __future__ import annotations

import json
import sys

from bunker_exudyn.cli.common import (
    EXIT_DIVERGED, EXIT_WRITE_FAILED, SETTLE_CACHE_HELP, UsageError, add_run_options, output_folder, path_arg,
    number_in_range, progress_printer, settle_cache)
from bunker_exudyn.params.profiles import DEFAULT_PROFILE, MODEL_PROFILES
from bunker_exudyn.simulation.stopping import stop_on_signals
from bunker_exudyn.studies.views.report import run_validation, write_report


def add_parser(sub) -> None:
    """``report DIR... --out FILE`` and ``validate --out DIR``: the paper's validation (Sec. 3)."""
    rep = sub.add_parser("report", help="one self-contained HTML report over run directories")
    rep.add_argument("dirs", nargs="+", type=path_arg("DIR"), help="run directories (each with result.h5)")
    rep.add_argument("--out", required=True, type=path_arg("--out"), help="HTML file to write")
    rep.add_argument("--title", default=None,
                     help="page title (default: says what the runs are, e.g. 'BUNKER PRO simulation report: "
                          "3 runs (step-steer, pivot-turn)')")
    v = sub.add_parser("validate", help="run the paper's five validation studies into DIR/fig15 ... "
                                        "and write DIR/report.html")
    v.add_argument("--out", required=True, type=path_arg("--out"), help="output directory")
    v.add_argument("--duration-scale", type=number_in_range("--duration-scale", 0.0, 10.0), default=1.0,
                   help="factor on each study's duration after its first command (default 1 = the paper's)")
    add_run_options(v, ("duration_s", "elements", "lead_in_s", "settle_s", "profile"), help={
        "duration_s": "one duration for every study [s] (smoke runs; overrides --duration-scale)",
        "lead_in_s": "standstill before the first command [s] (default: the paper's, 3-4.6 s)",
        "profile": f"model profile of every study, one of {', '.join(MODEL_PROFILES)} (default {DEFAULT_PROFILE}; "
                   f"docs/modelling.md)"})
    v.add_argument("--inputs-dir", type=path_arg("--inputs-dir"), default=None,
                   help="folder of the recorded Fig_NN_speeds.mat: studies whose file is there use it")
    v.add_argument("--reference-dir", type=path_arg("--reference-dir"), default=None, help="folder of reference CSVs named fig15.csv ...")
    v.add_argument("--max-wall-s", type=number_in_range("--max-wall-s", 0.0), default=None,
                   help="wall-time limit per study [s]")
    v.add_argument("--settle-cache", type=path_arg("--settle-cache"), default=None, metavar="DIR",
                   help=SETTLE_CACHE_HELP)
    v.add_argument("--quiet", action="store_true", help="no progress output")


def cmd_report(args) -> int:
    if args.out.is_dir():
        raise UsageError(f"--out {args.out}: is a directory; give the HTML file to write, e.g. {args.out / 'report.html'}")
    print(write_report(args.dirs, args.out, title=args.title))
    return 0


def cmd_validate(args) -> int:
    for name, folder in (("--inputs-dir", args.inputs_dir), ("--reference-dir", args.reference_dir)):
        if folder is not None and not folder.is_dir():
            raise UsageError(f"{name}: {folder} is not a directory")
    output_folder("--out", args.out)
    printers = []  # one per study, each closed (its heartbeat stopped) once the study is done

    def progress_factory(study):
        for done in printers:
            done.close()
        printers.append(progress_printer(study.duration_s, args.quiet))
        return printers[-1]

    with stop_on_signals() as stop:
        try:
            report, summaries = run_validation(
                args.out, duration_scale=args.duration_scale, duration_s=args.duration_s, elements=args.elements,
                lead_in_s=args.lead_in_s, settle_s=args.settle_s, profile=args.profile, inputs_dir=args.inputs_dir,
                reference_dir=args.reference_dir, max_wall_s=args.max_wall_s, settle_cache=settle_cache(args),
                progress_factory=progress_factory,
                log=None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True)), stop=stop)
        finally:
            for printer in printers:
                printer.close()
    print(json.dumps({"report": str(report), "studies": summaries}, indent=2))
    rescued = [s for s in summaries if "written_to" in s]
    for s in rescued:
        print(f"error: cannot write {s['study']} to {args.out / s['study']} ({s['write_failure']}); everything "
              f"computed is in {s['written_to']}", file=sys.stderr)
    if report.parent != args.out:
        print(f"error: cannot write the report to {args.out}; it is {report}", file=sys.stderr)
    if rescued or report.parent != args.out:
        return EXIT_WRITE_FAILED
    if stop.reason is not None:
        print(f"bunker-exudyn: validation {stop.reason}; the studies not begun were not run", file=sys.stderr)
        return stop.exit_code
    return 0 if all(s["status"] == "completed" for s in summaries) else EXIT_DIVERGED
