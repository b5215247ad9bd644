"""Benchmark of the reduced model: wall and CPU seconds per simulated second, and times faster
than real time, open loop (the identification/validation path, the way an MPC would roll it
out) and closed loop through the stepping API at 10, 20 and 50 ms control periods.

Run ``python bench/bench_reduced.py [--params linoleum] [--full RESULT.h5]``; with ``--full``
it also prints the ratio to that full-model run's wall time on the same input.
"""
from __future__ import annotations

import argparse
import time

from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.simulation.study import step_steer_inputs
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation, simulate_profile


def _timed(fn, repeats: int = 5) -> tuple[float, float]:
    """Best (wall, CPU) seconds of ``repeats`` calls."""
    best = (float("inf"), float("inf"))
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, (time.perf_counter() - w0, time.process_time() - c0))
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="linoleum", help="built-in reduced parameter set or TOML")
    ap.add_argument("--seconds", type=float, default=39.0, help="simulated time per case [s]")
    ap.add_argument("--full", default=None, help="a full-model result.h5 on the same kind of input, for the ratio")
    args = ap.parse_args(argv)
    params = load_reduced_parameters(args.params)
    profile = step_steer_inputs(0.5, 1.0, args.seconds, start_s=4.617)  # the fig15 command
    rows = []
    wall, cpu = _timed(lambda: simulate_profile(params, profile, args.seconds))
    rows.append(("open loop (fig15 command)", wall, cpu))
    for period in (0.01, 0.02, 0.05):
        def closed_loop(period=period):
            sim = ReducedSimulation(params)
            while sim.time_s < args.seconds - 1e-9:
                sim.observe()
                sim.step(period, v_m_per_s=0.5, omega_rad_per_s=1.0)
        wall, cpu = _timed(closed_loop, repeats=3)
        rows.append((f"closed loop, {1e3 * period:g} ms control", wall, cpu))
    print(f"reduced model '{args.params}', {args.seconds:g} s simulated per case (best of repeats)")
    print(f"{'case':34s} {'wall/sim':>10s} {'CPU/sim':>10s} {'x real time (wall)':>19s}")
    for name, wall, cpu in rows:
        print(f"{name:34s} {wall / args.seconds:10.2e} {cpu / args.seconds:10.2e} {args.seconds / wall:19.0f}")
    if args.full:
        from bunker_exudyn.io.results import Result
        full = Result.from_hdf5(args.full)
        full_wall = float(full.attributes["wall_time_s"]) / (float(full["time_s"][-1]) + float(full.attributes.get("settle_s", 0.0)))
        print(f"full model ({args.full}): {full_wall:.1f} wall s per simulated s -> open-loop ratio "
              f"{full_wall / (rows[0][1] / args.seconds):.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
