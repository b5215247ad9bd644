"""Performance benchmark: wall seconds per simulated second for the standard cases.

Run ``python bench/bench.py`` (all cases) or ``python bench/bench.py --smoke`` (one short case, no
timing assertions; CI runs it through tests/integration/test_bench_smoke.py).

For each case it prints the settling phase and the steady part separately, the number of steps,
Newton iterations and Jacobian evaluations per step, the share of time in Jacobian,
factorization, RHS and Python, and every wall/sim figure also as a ratio to a fixed reference
workload (a chain of 80 rigid bodies joined by belt bushings, held at both ends),
timed in the same run, so numbers from different machines can be compared.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import dataclass

import numpy as np


@dataclass
class CaseResult:
    case: str
    elements: int
    settle_wall_per_sim: float
    steady_wall_per_sim: float
    steady_cpu_per_sim: float
    steps_per_s: float
    newton_per_step: float
    jacobians_per_step: float
    shares: dict
    steady_speed_m_per_s: float
    steady_yaw_rate_rad_per_s: float
    max_soil_sinkage_m: float
    settle_wall_s: float = 0.0
    build_s: float = 0.0
    settled_state: str = ""


#: The bench cases: (terrain, commanded V [m/s], commanded omega [rad/s]); straight drives both
#: sprockets at 10 rad/s instead.
CASES = {
    "straight": ("linoleum", None, None),
    "step-steer": ("linoleum", 0.5, 1.0),
    "pivot-turn": ("sandy_loam_paper", 0.0, 1.0),
}


def reference_workload(seconds: float = 0.5) -> float:
    """Wall seconds per simulated second of a fixed Exudyn workload (machine yardstick).

    A chain of 80 rigid bodies (EP nodes) joined by RigidBodySpringDamper bushings of the belt's
    stiffness, held at both ends and sagging under gravity; h = 1e-3, modified Newton; no Python
    user functions.
    """
    import exudyn as exu
    from exudyn.itemInterface import MarkerBodyRigid, ObjectConnectorRigidBodySpringDamper
    from exudyn.utilities import InertiaCuboid
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    n, length = 80, 0.028
    bodies = [mbs.CreateRigidBody(referencePosition=[(i + 0.5) * length, 0, 0], inertia=InertiaCuboid(1000, [length, 0.15, 0.012]),
                                  gravity=[0, 0, -9.81], nodeType=exu.NodeType.RotationEulerParameters) for i in range(n)]
    hidden = {"show": False, "drawSize": -1.0, "color": [-1.0] * 4}
    stiff, damp = np.diag([6e7, 2e7, 2e7, 4e4, 8, 1e5]), np.diag([6e6, 2e6, 2e6, 4e3, 0.08, 1e4])
    for i in range(n - 1):
        m0 = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bodies[i], localPosition=[0.5 * length, 0, 0]))
        m1 = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bodies[i + 1], localPosition=[-0.5 * length, 0, 0]))
        mbs.AddObject(ObjectConnectorRigidBodySpringDamper(markerNumbers=[m0, m1], stiffness=stiff, damping=damp, visualization=hidden))
    ground = mbs.CreateGround()
    for body, x_end, local in ((bodies[0], 0.0, -0.5 * length), (bodies[-1], n * length, 0.5 * length)):
        mg = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[x_end, 0, 0]))
        mb = mbs.AddMarker(MarkerBodyRigid(bodyNumber=body, localPosition=[local, 0, 0]))
        mbs.AddObject(ObjectConnectorRigidBodySpringDamper(markerNumbers=[mg, mb], stiffness=stiff, damping=damp, visualization=hidden))
    mbs.Assemble()
    sim = exu.SimulationSettings()
    sim.timeIntegration.endTime = seconds
    sim.timeIntegration.numberOfSteps = int(seconds / 1e-3)
    sim.timeIntegration.newton.useModifiedNewton = True
    sim.timeIntegration.newton.relativeTolerance = 1e-4
    sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    sim.solution.file.write = False
    sim.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
    sim.timeIntegration.verboseMode = 0
    t0 = time.perf_counter()
    mbs.SolveDynamic(sim)
    return (time.perf_counter() - t0) / seconds


def run_case(case: str, elements: int, steady_s: float, settle_s: float, solver=None, settle_cache=None) -> CaseResult:
    """Run one bench case and measure it (settling and steady part separately; ``settle_cache``:
    a :class:`~bunker_exudyn.settling.SettleCache` to keep or restore the settled state in)."""
    from bunker_exudyn.params import load_vehicle
    from bunker_exudyn.simulate import SolverSettings
    from bunker_exudyn.studies.manoeuvres import Study, step_steer_inputs, straight_inputs
    from bunker_exudyn.terramechanics.terrain import load_terrain
    soil, v, omega = CASES[case]
    if v is None:
        inputs = straight_inputs(10.0, steady_s, start_s=0.0)
    else:
        inputs = step_steer_inputs(v, omega, steady_s, start_s=0.0)
    study = Study(case, load_vehicle(), load_terrain(soil), inputs, steady_s, elements, solver or SolverSettings(),
                  settle_s=settle_s, record_element_fields=True)
    result = study.run(settle_cache=settle_cache)
    a = result.attributes
    wall, cpu = a["wall_time_s"], a["cpu_time_s"]
    settle_wall, settle_steps, settle_newton, settle_jac = a["settling_effort"]
    steady_steps = max(a["steps"] - settle_steps, 1)
    shares = {k: round(v_ / a["solver_time_split_s"]["total"], 3) for k, v_ in a["solver_time_split_s"].items()
              if k != "total"}
    t = result["time_s"]
    m = t >= t[-1] - 0.3 * steady_s
    sink = max((float(np.nanmax(result[f"track_{s_}/element_soil_sinkage_m"][m]))
                for s_ in ("left", "right") if f"track_{s_}/element_soil_sinkage_m" in result.channels), default=0.0)
    return CaseResult(case, elements, settle_wall / max(settle_s, 1e-9), (wall - settle_wall) / steady_s,
                      cpu * (wall - settle_wall) / max(wall, 1e-9) / steady_s,
                      steady_steps / steady_s, (a["newton_iterations"] - settle_newton) / steady_steps,
                      (a["jacobian_evaluations"] - settle_jac) / steady_steps, shares,
                      float(result["chassis/velocity_vehicle_m_per_s"][m, 0].mean()),
                      float(result["chassis/angular_velocity_rad_per_s"][m, 2].mean()), sink, settle_wall,
                      a["build_time_s"], a["settled_state"])


def slow_reference_settings():
    """Solver settings of the slow reference the speed-ups are checked against: the defaults
    before the performance work (full Newton with a Jacobian every iteration, 25 iterations
    before a step is cut, the terrain law in Python)."""
    from bunker_exudyn.simulate import SolverSettings
    return SolverSettings(max_newton_iterations=25, jacobian_once_per_step=False, compiled_contact=False)


def _row(r: CaseResult, ref: float) -> str:
    sh = r.shares
    return (f"{r.case:<11} {r.elements:>4} {r.settle_wall_per_sim:>10.1f} {r.steady_wall_per_sim:>10.1f} "
            f"{r.steady_cpu_per_sim:>9.1f} {r.steady_wall_per_sim / ref:>8.1f} {r.steps_per_s:>8.0f} "
            f"{r.newton_per_step:>9.2f} {r.jacobians_per_step:>7.2f} "
            f"{sh.get('jacobian', 0):>5.0%} {sh.get('factorization', 0):>5.0%} {sh.get('rhs', 0):>5.0%} "
            f"{sh.get('python_pre_step', 0):>5.0%} "
            f"{r.steady_speed_m_per_s:>8.4f} {r.steady_yaw_rate_rad_per_s:>9.4f} {1e3 * r.max_soil_sinkage_m:>8.3f}")


def _relative(a: float, b: float) -> str:
    return f"{(a - b) / abs(b):+.2%}" if abs(b) > 1e-9 else f"{a - b:+.2e} (abs)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="one short case, for CI")
    ap.add_argument("--steady-s", type=float, default=1.0)
    ap.add_argument("--settle-s", type=float, default=0.5)
    ap.add_argument("--elements", type=int, nargs="*", default=[40, 80, 160])
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--reference", action="store_true",
                    help="also run the slow reference settings and print the differences (must stay within 1 %%)")
    ap.add_argument("--settle-cache", action="store_true",
                    help="keep each case's settled state (temporary folder) and time a second run that restores it")
    ap.add_argument("--json", help="also write the table as JSON to this file")
    args = ap.parse_args(argv)
    if args.smoke:
        args.elements, args.cases, args.steady_s, args.settle_s = [40], ["straight"], 0.05, 0.05
    ref = reference_workload(0.2 if args.smoke else 1.0)
    print(f"reference workload (80-body bushing chain, h = 1 ms): {ref:.3f} wall s / sim s", flush=True)
    print("w/s = wall s per simulated s; cpu/s = this process's CPU s per simulated s (less sensitive to other "
          "load); shares = Exudyn wall-time split of the whole run (jac includes the Python contact functions)")
    header = (f"{'case':<11} {'N':>4} {'settle w/s':>10} {'steady w/s':>10} {'cpu/s':>9} {'x ref':>8} {'steps/s':>8} "
              f"{'newton/st':>9} {'jac/st':>7} {'jac':>5} {'fact':>5} {'rhs':>5} {'py':>5} "
              f"{'V [m/s]':>8} {'yaw [1/s]':>9} {'sink[mm]':>8}")
    print(header)
    from bunker_exudyn.settling import SettleCache
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = SettleCache(tmp) if args.settle_cache else None
        for case in args.cases:
            for n in args.elements:
                _bench_point(case, n, args, ref, cache, rows)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"reference_wall_per_sim": ref, "rows": rows}, f, indent=2)
    return 0


def _bench_point(case: str, n: int, args, ref: float, cache, rows: list) -> None:
    """Run, print and collect one case at N = ``n`` (with its slow reference and restored-settling
    runs if asked)."""
    r = run_case(case, n, args.steady_s, args.settle_s, settle_cache=cache)
    rows.append(r.__dict__)
    print(_row(r, ref), flush=True)
    if cache is not None:
        again = run_case(case, n, min(args.steady_s, 0.1), args.settle_s, settle_cache=cache)
        print(f"{'':<16} settling restored from the cache: {again.settle_wall_s:.2f} wall s (computed: "
              f"{r.settle_wall_s:.1f} s); building the model {again.build_s:.2f} s", flush=True)
        rows[-1]["restored"] = again.__dict__
    if args.reference:
        slow = run_case(case, n, args.steady_s, args.settle_s, slow_reference_settings())
        print(_row(slow, ref) + "   <- slow reference", flush=True)
        print(f"{'':<16} vs slow reference: V {_relative(r.steady_speed_m_per_s, slow.steady_speed_m_per_s)}, "
              f"yaw rate {_relative(r.steady_yaw_rate_rad_per_s, slow.steady_yaw_rate_rad_per_s)}, "
              f"sinkage {_relative(r.max_soil_sinkage_m, slow.max_soil_sinkage_m)}, "
              f"steady cpu/s x{slow.steady_cpu_per_sim / max(r.steady_cpu_per_sim, 1e-9):.2f} faster", flush=True)
        rows[-1]["slow_reference"] = slow.__dict__


if __name__ == "__main__":
    sys.exit(main())
