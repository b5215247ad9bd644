"""Run time per terrain kind, the README's table: wall and CPU seconds per simulated second of
the main job (a step steer, V = 0.5 m/s, omega = 1 rad/s from t = 1 s) on a rigid floor, a soft
soil, a soft soil with memory, and the soft soil at the Newton tolerance docs/energy.md
recommends for drive power (1e-6).

Each case settles once into a settle cache (not timed), then runs the study restoring that
state, as a second ``bunker-exudyn run`` does; the figure is (wall - build) / simulated time, and
the settling's own cost is printed beside it. A soil with memory settles in every run (its
ground state is not cached); its settling is taken out of the figure. Run ``python bench/terrain_kinds.py`` (about 6 min
of CPU on one core); ``--duration`` sets the simulated seconds after settling (default 3).
"""
from __future__ import annotations

import argparse
import dataclasses
import platform
import tempfile
import time

from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.studies.runs.registry import make_study

#: name -> (terrain, Newton relative tolerance or None for the default). [-]
CASES = {
    "rigid floor (flat_linoleum)": ("flat_linoleum", None),
    "soft soil (sandy_loam_paper)": ("sandy_loam_paper", None),
    "soft soil with memory (sandy_loam_paper_plastic)": ("sandy_loam_paper_plastic", None),
    "soft soil, tolerance 1e-6 (for drive power)": ("sandy_loam_paper", 1e-6),
}


def measure(terrain: str, tolerance: float | None, duration_s: float, profile: str, cache: SettleCache) -> dict:
    """One case: settle into ``cache``, then time the run that restores the settled state."""
    options = RunOptions(terrain=terrain, duration_s=duration_s, newton_tolerance=tolerance, profile=profile)
    t0, c0 = time.perf_counter(), time.process_time()
    make_study("step-steer", options).run(settle_cache=cache)  # settles (or restores) and runs
    first_wall, first_cpu = time.perf_counter() - t0, time.process_time() - c0
    study = make_study("step-steer", dataclasses.replace(options))
    t0, c0 = time.perf_counter(), time.process_time()
    result = study.run(settle_cache=cache)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    build = float(result.attributes.get("build_time_s", 0.0))
    # a soil with memory settles every run (the ground's state is part of it): its settling's
    # wall time (the solver's clock when it passed the end of settling) is not the study's
    settle = 0.0
    if result.attributes.get("settled_state") == "computed":
        effort = result.attributes.get("settling_effort")
        settle = float(effort[0]) if effort is not None else 0.0
    simulated = float(result["time_s"][-1])
    return {"status": result.status, "wall_per_s": (wall - build - settle) / simulated,
            "cpu_per_s": (cpu - build - settle) / simulated, "settle_s": settle,
            "build_s": build, "settle_and_first_run_wall_s": first_wall, "first_run_cpu_s": first_cpu,
            "settled_state": result.attributes.get("settled_state")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds after settling [s]")
    ap.add_argument("--profile", default="authors", help="model profile (authors, physical)")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    args = ap.parse_args(argv)
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_implementation()} "
          f"{platform.python_version()}; profile {args.profile}; step steer, {args.duration:g} s simulated")
    with tempfile.TemporaryDirectory() as folder:
        cache = SettleCache(folder)
        for name in args.cases:
            terrain, tolerance = CASES[name]
            r = measure(terrain, tolerance, args.duration, args.profile, cache)
            print(f"{name:52s} {r['wall_per_s']:6.1f} wall s / simulated s  {r['cpu_per_s']:6.1f} CPU s / s  "
                  f"(build {r['build_s']:.1f} s, settling in the run {r['settle_s']:.1f} s; first run with "
                  f"settling {r['settle_and_first_run_wall_s']:.0f} s; "
                  f"{r['status']}, state {r['settled_state']})", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
