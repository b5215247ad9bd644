"""Parked on a slope with the drive held: how fast the robot creeps down (issue 31's bound).

Run ``python bench/parked_creep.py`` (about 6 min on one core): the ``rest`` study (both sprockets
held at zero speed, N = 80) for 6 s on a 10 deg slope, on the sandy loam
(``slope_10deg_sandy_loam``) and on linoleum, under both model profiles. It prints the creep,
the chassis speed along the slope fitted over the last second, beside the distance crept over the
run. The issue's bound for the physical profile: below 0.1 mm/s after 5 s. Numbers of record:
docs/terramechanics.md ("Parked on a 10 deg slope").
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies.runs.registry import make_study

#: The linoleum slope (no built-in terrain file has it): a plane rising 10 deg along +x.
LINOLEUM_SLOPE = """schema_version = 1
type = "inclined"
name = "slope_10deg_linoleum"
description = "Plane rising 10 deg along +x, linoleum"
soil = "linoleum"
longitudinal_slope_deg = 10.0
side_slope_deg = 0.0
height_m = 0.0
"""


def creep(terrain: str, profile: str, seconds: float, overrides: tuple[str, ...]) -> str:
    """One parked run: its line of the table."""
    options = RunOptions(profile=profile, terrain=terrain, duration_s=seconds, overrides=overrides)
    study = make_study("rest", options)
    cpu = time.process_time()
    r = study.run()
    cpu = time.process_time() - cpu
    t, x = np.asarray(r["time_s"]), np.asarray(r["chassis/position_m"])
    if len(t) < 3:
        return f"{Path(terrain).stem:24s} {profile:9s} {r.status}"
    last = t >= t[-1] - 1.0
    # the distance along the slope (x and z of the world: the plane rises along +x)
    along = np.hypot(x[:, 0] - x[0, 0], x[:, 2] - x[0, 2]) * np.sign(x[:, 0] - x[0, 0] + 1e-300)
    speed = np.polyfit(t[last], along[last], 1)[0]
    return (f"{Path(terrain).stem:24s} {profile:9s} {r.status[:9]:9s} creep {speed * 1e3:+9.5f} mm/s over the last "
            f"second, {along[-1] * 1e3:+7.2f} mm in {t[-1] - t[0]:.1f} s  cpu {cpu:4.0f} s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0, help="parked time after settling [s]")
    ap.add_argument("--profiles", nargs="+", default=["authors", "physical"])
    ap.add_argument("--terrains", nargs="+", default=["slope_10deg_sandy_loam", "linoleum"],
                    help="built-in terrain names or TOML paths; 'linoleum': the 10 deg linoleum slope")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="vehicle parameter override")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        slope = Path(folder) / "slope_10deg_linoleum.toml"
        slope.write_text(LINOLEUM_SLOPE)
        for terrain in args.terrains:
            for profile in args.profiles:
                print(creep(str(slope) if terrain == "linoleum" else terrain, profile, args.seconds, tuple(args.set)),
                      flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
