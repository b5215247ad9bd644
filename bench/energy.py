"""Energy benchmark: the power balance and the motion resistance of the standard cases.

Run ``python bench/energy.py`` (about 10 min): the 4 s straight run (10 rad/s) and step steer
(0.5 m/s, 1 rad/s) on linoleum and the 4 s pivot turn on the sandy loam, then a straight run at
10 rad/s on every library soil (``--soil-seconds``, default 1.5 s). For each it prints the drive
work, the balance residual as a fraction of it (the issue-16 criterion: at most 1 %), the
steady cost of transport (drive power / (weight x speed), the motion-resistance coefficient;
at most 0.10 for the straight run on linoleum) and each mechanism's share of the dissipation.
``--set PATH=VALUE`` changes a vehicle parameter (e.g. ``belt.bushing_damping="loss_factor"``),
``--step-s``, ``--tolerance``, ``--absolute-tolerance`` and ``--anderson`` the solver. ``--step-check --seconds 1.5`` (about 4 min) runs the
three cases at h = 1 and 2 ms and prints how much their mean drive power and torque differ (the
issue-16 criterion: at most 3 %). Numbers of record: docs/energy.md.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from bunker_exudyn.simulation.energy import MECHANISMS, energy_summary
from bunker_exudyn.params.vehicle import load_vehicle, parse_overrides
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.study import Study, step_steer_inputs, straight_inputs
from bunker_exudyn.studies.runs.registry import steady_window
from bunker_exudyn.params.soils import list_soils, load_soil
from bunker_exudyn.params.terrain import FlatTerrain

#: The balance cases: (soil, commanded V [m/s], commanded omega [rad/s]); None: both sprockets
#: at 10 rad/s.
CASES = {"straight": ("linoleum", None, None), "step-steer": ("linoleum", 0.5, 1.0),
         "pivot-turn": ("sandy_loam_paper", 0.0, 1.0)}


def run(name: str, soil: str, v, omega, seconds: float, params, solver: SolverSettings) -> tuple[str, dict | None]:
    """One run: its line of the table and its steady-window energy summary (None if it stopped early)."""
    inputs = straight_inputs(10.0, seconds, start_s=0.0) if v is None else step_steer_inputs(v, omega, seconds, start_s=0.0)
    study = Study(name, params, FlatTerrain(load_soil(soil)), inputs, seconds, solver=solver, settle_s=0.3,
                  record_element_fields=False)
    cpu = time.process_time()
    r = study.run()
    cpu = time.process_time() - cpu
    if len(r["time_s"]) < 3:
        return f"{name:11s} {soil:22s} {r.status}", None
    weight = r.attributes["total_mass_kg"] * params.environment.gravity_m_per_s2
    work = r["energy/drive_work_J"].sum(axis=1)
    residual = r["energy/balance_residual_J"][-1] / work[-1]
    s = energy_summary(r.channels, steady_window(r), weight)
    shares = " ".join(f"{m}:{s['dissipation_share'][m]:.2f}" for m in MECHANISMS
                      if abs(s["dissipation_share"][m]) >= 0.005)
    torque = s["mean_drive_torque_N_m"]  # drive work / rotation (the sampled mean aliases, docs/energy.md)
    return (f"{name:11s} {soil:22s} {r.status[:9]:9s} {seconds:4.1f} s  W {work[-1]:8.1f} J  residual {residual:+7.2%}  "
            f"CoT {s['cost_of_transport']:.3f}  P {s['mean_drive_power_W']['right']:6.1f} {s['mean_drive_power_W']['left']:6.1f} W  "
            f"T {torque['right']:6.2f} {torque['left']:6.2f} N m  cpu {cpu:5.0f} s  {shares}"), s


def step_check(seconds: float, params, solver: SolverSettings, cases) -> None:
    """The issue-16 step criterion: each case at h = 1 and 2 ms; mean drive power and torque of
    each side over the steady window, and their difference (at most 3 %)."""
    summaries = {}
    for h in (1e-3, 2e-3):
        for name in cases:
            soil, v, omega = CASES[name]
            line, summaries[name, h] = run(name, soil, v, omega, seconds, params, dataclasses.replace(solver, step_s=h))
            print(f"h {h * 1e3:.0f} ms  {line}", flush=True)
    for name in cases:
        one, two = summaries[name, 1e-3], summaries[name, 2e-3]
        if one is None or two is None:
            print(f"{name:11s} incomplete")
            continue
        diff = {key: {side: abs(two[key][side] - one[key][side]) / abs(one[key][side]) for side in ("right", "left")}
                for key in ("mean_drive_power_W", "mean_drive_torque_N_m")}
        print(f"{name:11s} h = 1 -> 2 ms: power {diff['mean_drive_power_W']['right']:.1%} "
              f"{diff['mean_drive_power_W']['left']:.1%}, torque {diff['mean_drive_torque_N_m']['right']:.1%} "
              f"{diff['mean_drive_torque_N_m']['left']:.1%} (right, left)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="length of the balance cases [s]")
    ap.add_argument("--soil-seconds", type=float, default=1.5, help="length of the per-soil straight runs [s]")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--soils", nargs="*", default=None, help="soils of the per-soil runs (default: all)")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE")
    ap.add_argument("--step-s", type=float, default=SolverSettings().step_s)
    ap.add_argument("--tolerance", type=float, default=SolverSettings().newton_relative_tolerance)
    ap.add_argument("--absolute-tolerance", type=float, default=SolverSettings().newton_absolute_tolerance,
                    help="Newton absolute tolerance on the residual's L2 norm (with --tolerance 1e-10: an absolute criterion)")
    ap.add_argument("--anderson", type=int, default=SolverSettings().newton_acceleration_memory,
                    help="Anderson acceleration memory of the Newton iteration (0: off; issue 30)")
    ap.add_argument("--step-check", action="store_true",
                    help="run the cases at h = 1 and 2 ms and print how much power and torque differ")
    args = ap.parse_args(argv)
    params = load_vehicle().replace_values(parse_overrides(args.set))
    solver = dataclasses.replace(SolverSettings(), step_s=args.step_s, newton_relative_tolerance=args.tolerance,
                                 newton_absolute_tolerance=args.absolute_tolerance,
                                 newton_acceleration_memory=args.anderson)
    print(f"# h = {solver.step_s} s, Newton tolerance {solver.newton_relative_tolerance:g} relative, "
          f"{solver.newton_absolute_tolerance:g} absolute, Anderson memory {solver.newton_acceleration_memory}, "
          f"overrides {args.set}")
    if args.step_check:
        step_check(args.seconds, params, solver, args.cases)
        return 0
    for name in args.cases:
        soil, v, omega = CASES[name]
        print(run(name, soil, v, omega, args.seconds, params, solver)[0], flush=True)
    for soil in (list_soils() if args.soils is None else args.soils):
        print(run("straight", soil, None, None, args.soil_seconds, params, solver)[0], flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
