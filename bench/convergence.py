"""Convergence in time step and element count: ``python bench/convergence.py --out DIR`` (about
10 min). The cases and what they report: :mod:`bunker_exudyn.studies.runs.convergence`."""
from __future__ import annotations

import argparse
from pathlib import Path

from bunker_exudyn.studies.runs.convergence import CASE_SETS, format_table, run_convergence


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output folder (convergence.json)")
    ap.add_argument("--duration-s", type=float, default=2.5, help="simulated time of each case [s]")
    ap.add_argument("--set", choices=sorted(CASE_SETS), default="default",
                    help="default: time step and N = 40/80/160 (authors); elements: N = 76/114/152 for both "
                         "profiles plus 80/160 (authors), step steer and straight driving (issue 29; hours); physical: "
                         "its physical-profile cases (about 40 min)")
    ap.add_argument("--manoeuvre", choices=("step-steer", "straight"), default=None,
                    help="run the set's cases of this manoeuvre only (e.g. two processes, one per manoeuvre)")
    args = ap.parse_args(argv)
    print(format_table(run_convergence(args.out, args.duration_s, log=lambda line: print(line, flush=True),
                                       case_set=args.set, manoeuvre=args.manoeuvre)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
