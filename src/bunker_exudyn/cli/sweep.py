"""``bunker-exudyn sweep``: a design study, every point an independent run (resumable)."""
from __future__ import annotations

import json
import sys

from bunker_exudyn.cli.common import EXIT_DIVERGED, EXIT_WRITE_FAILED, output_folder, path_arg, number_in_range
from bunker_exudyn.simulation.stopping import raise_on_sigterm
from bunker_exudyn.studies.runs import sweep


def add_parser(sub) -> None:
    """``sweep SPEC --out DIR``: a design study, every point an independent run (resumable)."""
    s = sub.add_parser("sweep", help="design study: run every point of a sweep specification (TOML), "
                                     "tables, plots and a sensitivity ranking in DIR; resumes an interrupted sweep")
    s.add_argument("spec", type=path_arg("SPEC"), help="sweep specification TOML (format: docs/formats.md), or a built-in one "
                                                   "by name (example_grouser_height, example_suspension_lhs)")
    s.add_argument("--out", required=True, type=path_arg("--out"), help="sweep folder (ledger, points/NNNN/, tables, plots)")
    s.add_argument("--workers", type=number_in_range("--workers", 0, 1024, integer=True, closed=True), default=None,
                   help="worker processes (default 1; 0: in this process); with --scheduler: points in flight "
                        "(default: the cluster's threads)")
    s.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786): run the points on "
                                                     "that cluster (needs dask.distributed and a shared DIR)")
    s.add_argument("--restart", action="store_true", help="discard the results of a different specification in DIR")
    s.add_argument("--quiet", action="store_true", help="no progress output")


def command(args) -> int:
    """Run or resume a sweep; exit 0 if every point completed, 1 if a point diverged, failed or is unfinished."""
    spec = sweep.load_spec(args.spec)
    output_folder("--out", args.out)
    done = sum(r.get("event") == "finished" for r in sweep.check_resumable(spec, args.out, args.restart))
    show = None if args.quiet else (lambda p: print(sweep.format_progress(p), file=sys.stderr, flush=True))
    # SIGTERM ends the sweep like Ctrl-C: running points recorded as interrupted, tables of the
    # finished ones written, exit 143; a rerun resumes
    with raise_on_sigterm(), sweep.open_executor(args.workers, args.scheduler) as (executor, slots):
        if not args.quiet:
            print(f"sweep {args.spec}: {len(spec.points)} points ({spec.method}, {done} already finished), "
                  f"{len(spec.metrics)} metrics, {slots} in flight -> {args.out}", file=sys.stderr)
            warning = sweep.energy_accuracy_warning([m.name for m in spec.metrics], spec.base, spec.points)
            if warning:
                print(warning, file=sys.stderr)
        outcome = sweep.run_sweep(spec, args.out, executor, slots, progress=show, restart=args.restart)
    print(json.dumps(outcome.as_dict(), indent=2))
    for line in outcome.rescued:
        print(f"error: a point folder could not take its results; {line}", file=sys.stderr)
    if outcome.rescued:
        return EXIT_WRITE_FAILED
    if outcome.unfinished:
        print(f"bunker-exudyn: sweep incomplete, {outcome.unfinished} points not finished ({outcome.stopped}); "
              f"rerun the same command to resume", file=sys.stderr)
    return 0 if outcome.all_completed else EXIT_DIVERGED
