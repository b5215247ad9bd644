"""Motion resistance and rut against speed on the sandy loam, both profiles:
``python bench/soil_speed_sweep.py --out DIR [--profile physical]`` (about 12 min per profile on
2 cores). The cases and what they report: :mod:`bunker_exudyn.studies.runs.speed_sweep`."""
from __future__ import annotations

import argparse
from pathlib import Path

from bunker_exudyn.studies.runs.speed_sweep import format_table, run_speed_sweep


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output folder (speed_sweep.json)")
    ap.add_argument("--profile", choices=("authors", "physical"), action="append",
                    help="profile(s) to run (default both; e.g. two processes, one per profile)")
    ap.add_argument("--soil", default="sandy_loam_paper", help="built-in soil or terrain name")
    args = ap.parse_args(argv)
    rows = run_speed_sweep(args.out, tuple(args.profile or ("authors", "physical")), soil=args.soil,
                           log=lambda line: print(line, flush=True))
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
