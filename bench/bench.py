"""Performance benchmark: seconds per simulated second of the standard cases, old and new path
side by side in one process.

Run ``python bench/bench.py`` (step steer on linoleum and pivot turn on sandy loam, N = 80, both
paths; ``--cases straight-sand straight-sand-memory --paths compiled`` for the cost of the soil
memory) or ``python bench/bench.py --smoke`` (one short case, no timing assertions; CI runs it
through tests/integration/test_bench_smoke.py).

Paths (``--paths``):

* ``compiled``: the defaults (belt forces in one compiled Exudyn object, h = 2 ms, the roller
  friction of data/vehicles/bunker_pro.toml);
* ``connectors``: the slow reference, what the toolkit ran before issue 15: one Exudyn
  connector per bushing, pair and element (the same compiled laws), h = 1 ms, the authors'
  roller friction (Stribeck velocities 0.01 / 0.1 m/s), Exudyn's Newton contractivity 0.5 and
  step recovery (10 steps), numerical connector Jacobians, one Jacobian per step also while
  settling;
* ``compiled-old-options``: the compiled path with the connectors' model and solver options,
  which isolates the gain of the path from that of the options (and must give the connectors'
  answers: same laws, same steps);
* ``physical``: the compiled path with the ``physical`` model profile (its laws and its solver
  setting; ``--paths compiled physical`` puts its cost beside the authors' profile);
* ``anderson``: the defaults with Anderson acceleration (memory 3) of the modified Newton
  iteration (``SolverSettings.newton_acceleration_memory``, issue 30).

For each case it prints the settling phase and the steady part separately, the number of steps,
Newton iterations and Jacobian evaluations per step, the share of time in Jacobian,
factorization, RHS and Python, and every wall figure also as a ratio to a fixed reference
workload (a chain of 80 rigid bodies joined by belt bushings, timed in the same run), so numbers
from different machines can be compared. Compare the CPU columns on a shared machine.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from dataclasses import dataclass

import numpy as np


@dataclass
class CaseResult:
    case: str
    path: str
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
    final_position_m: list
    final_rpy_rad: list
    settle_wall_s: float = 0.0
    settle_cpu_s: float = 0.0
    build_s: float = 0.0
    settled_state: str = ""


#: The bench cases: (terrain, commanded V [m/s], commanded omega [rad/s]); straight drives both
#: sprockets at 10 rad/s instead.
CASES = {
    "straight": ("linoleum", None, None),
    "step-steer": ("linoleum", 0.5, 1.0),
    "pivot-turn": ("sandy_loam_paper", 0.0, 1.0),
    # soil memory (issue 17): the same straight run on the elastic and on the remembering sandy loam
    "straight-sand": ("sandy_loam_paper", None, None),
    "straight-sand-memory": ("sandy_loam_paper_plastic", None, None),
}
#: The model options of the reference path (before issue 15): roller friction Stribeck speeds.
OLD_FRICTION = {"roller_contact.friction_v_e1_m_per_s": 0.01, "roller_contact.friction_v_e2_m_per_s": 0.1}
PATHS = ("compiled", "connectors", "compiled-old-options", "physical", "anderson")


def path_setup(path: str):
    """(vehicle parameters, solver settings) of a bench path (see the module docstring)."""
    from bunker_exudyn.params.vehicle import load_vehicle
    from bunker_exudyn.simulation.solver import SolverSettings
    params = load_vehicle()
    if path == "compiled":
        return params, SolverSettings()
    if path == "anderson":  # the defaults with Anderson acceleration of the Newton iteration (issue 30)
        return params, SolverSettings(newton_acceleration_memory=3)
    if path == "physical":  # the physical model profile (issue 29) on the compiled path
        from bunker_exudyn.params.profiles import load_profile
        return params.with_profile("physical"), SolverSettings(**load_profile("physical").solver)
    old = SolverSettings(step_s=1e-3, newton_contractivity=0.5, numerical_connector_jacobian=True,
                         step_recovery_steps=10, settling_jacobian_reuse_after_s=0.0,
                         force_path="connectors" if path == "connectors" else "compiled")
    return params.replace_values(OLD_FRICTION), old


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


def run_case(case: str, path: str, elements: int, steady_s: float, settle_s: float, settle_cache=None) -> CaseResult:
    """Run one bench case on one path and measure it (settling and steady part separately;
    ``settle_cache``: a :class:`~bunker_exudyn.simulation.settling.SettleCache` to keep or restore the
    settled state in)."""
    from bunker_exudyn.simulation.study import Study, step_steer_inputs, straight_inputs
    from bunker_exudyn.params.terrain_files import load_terrain
    soil, v, omega = CASES[case]
    if v is None:
        inputs = straight_inputs(10.0, steady_s, start_s=0.0)
    else:
        inputs = step_steer_inputs(v, omega, steady_s, start_s=0.0)
    params, solver = path_setup(path)
    study = Study(case, params, load_terrain(soil), inputs, steady_s, elements, solver, settle_s=settle_s,
                  record_element_fields=True)
    result = study.run(settle_cache=settle_cache)
    a = result.attributes
    wall, cpu = a["wall_time_s"], a["cpu_time_s"]
    settle_wall, settle_steps, settle_newton, settle_jac = a["settling_effort"]
    settle_cpu = cpu * settle_wall / max(wall, 1e-9)
    steady_steps = max(a["steps"] - settle_steps, 1)
    split = a["solver_time_split_s"]
    shares = {k: round(v_ / split["total"], 3) for k, v_ in split.items() if k != "total" and split["total"] > 0}
    t = result["time_s"]
    m = t >= t[-1] - 0.3 * steady_s
    sink = max((float(np.nanmax(result[f"track_{s_}/element_soil_sinkage_m"][m]))
                for s_ in ("left", "right") if f"track_{s_}/element_soil_sinkage_m" in result.channels), default=0.0)
    return CaseResult(case, path, elements, settle_wall / max(settle_s, 1e-9), (wall - settle_wall) / steady_s,
                      (cpu - settle_cpu) / steady_s, steady_steps / steady_s,
                      (a["newton_iterations"] - settle_newton) / steady_steps,
                      (a["jacobian_evaluations"] - settle_jac) / steady_steps, shares,
                      float(result["chassis/velocity_vehicle_m_per_s"][m, 0].mean()),
                      float(result["chassis/angular_velocity_rad_per_s"][m, 2].mean()), sink,
                      result["chassis/position_m"][-1].tolist(), result["chassis/rpy_rad"][-1].tolist(), settle_wall,
                      settle_cpu, a["build_time_s"], a["settled_state"])


def _row(r: CaseResult, ref: float) -> str:
    sh = r.shares
    return (f"{r.case:<11} {r.path:<20} {r.elements:>4} {r.settle_wall_per_sim:>8.1f} {r.steady_wall_per_sim:>8.1f} "
            f"{r.steady_cpu_per_sim:>8.2f} {r.steady_wall_per_sim / ref:>7.1f} {r.steps_per_s:>7.0f} "
            f"{r.newton_per_step:>7.2f} {r.jacobians_per_step:>6.2f} "
            f"{sh.get('jacobian', 0):>5.0%} {sh.get('factorization', 0):>5.0%} {sh.get('rhs', 0):>5.0%} "
            f"{sh.get('python_pre_step', 0):>5.0%} "
            f"{r.steady_speed_m_per_s:>8.4f} {r.steady_yaw_rate_rad_per_s:>9.4f} {1e3 * r.max_soil_sinkage_m:>8.3f}")


def _relative(a: float, b: float) -> str:
    return f"{(a - b) / abs(b):+.2%}" if abs(b) > 1e-9 else f"{a - b:+.2e} (abs)"


def compare(new: CaseResult, old: CaseResult) -> str:
    """One line: how much cheaper ``new`` is than ``old`` and how its answers differ."""
    dp = float(np.max(np.abs(np.subtract(new.final_position_m, old.final_position_m))))
    da = float(np.max(np.abs(np.subtract(new.final_rpy_rad, old.final_rpy_rad))))
    return (f"{'':<16}{new.path} vs {old.path}: steady CPU {old.steady_cpu_per_sim / max(new.steady_cpu_per_sim, 1e-9):.2f}x "
            f"less; V {_relative(new.steady_speed_m_per_s, old.steady_speed_m_per_s)}, "
            f"yaw rate {_relative(new.steady_yaw_rate_rad_per_s, old.steady_yaw_rate_rad_per_s)}, "
            f"sinkage {_relative(new.max_soil_sinkage_m, old.max_soil_sinkage_m)}; "
            f"final position {1e3 * dp:.3f} mm, attitude {1e3 * da:.3f} mrad apart")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="one short case on the compiled path, for CI")
    ap.add_argument("--steady-s", type=float, default=1.0)
    ap.add_argument("--settle-s", type=float, default=0.5)
    ap.add_argument("--elements", type=int, nargs="*", default=[80])
    ap.add_argument("--cases", nargs="*", default=["step-steer", "pivot-turn"], choices=list(CASES))
    ap.add_argument("--paths", nargs="*", default=["compiled", "connectors"], choices=PATHS)
    ap.add_argument("--settle-cache", action="store_true",
                    help="keep each run's settled state (temporary folder) and time a second run that restores it")
    ap.add_argument("--json", help="also write the table as JSON to this file")
    args = ap.parse_args(argv)
    if args.smoke:
        args.elements, args.cases, args.paths, args.steady_s, args.settle_s = [40], ["straight"], ["compiled"], 0.05, 0.05
    ref = reference_workload(0.2 if args.smoke else 1.0)
    print(f"reference workload (80-body bushing chain, h = 1 ms): {ref:.3f} wall s / sim s", flush=True)
    print("w/s = wall s per simulated s; cpu/s = this process's CPU s per simulated s (less sensitive to other "
          "load); shares = Exudyn wall-time split of the whole run (jac includes the compiled kernels)")
    print(f"{'case':<11} {'path':<20} {'N':>4} {'settle':>8} {'steady':>8} {'cpu/s':>8} {'x ref':>7} {'steps/s':>7} "
          f"{'newton':>7} {'jac':>6} {'jac':>5} {'fact':>5} {'rhs':>5} {'py':>5} "
          f"{'V [m/s]':>8} {'yaw [1/s]':>9} {'sink[mm]':>8}")
    from bunker_exudyn.simulation.settling import SettleCache
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = SettleCache(tmp) if args.settle_cache else None
        for case in args.cases:
            for n in args.elements:
                results = [_bench_point(case, path, n, args, ref, cache, rows) for path in args.paths]
                for other in results[1:]:
                    print(compare(results[0], other), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"reference_wall_per_sim": ref, "rows": rows}, f, indent=2)
    return 0


def _bench_point(case: str, path: str, n: int, args, ref: float, cache, rows: list) -> CaseResult:
    """Run, print and collect one case on one path at N = ``n`` (and its restored-settling run
    if asked)."""
    r = run_case(case, path, n, args.steady_s, args.settle_s, settle_cache=cache)
    rows.append(dataclasses.asdict(r))
    print(_row(r, ref) + f"   settling {r.settle_cpu_s:.1f} CPU s", flush=True)
    if cache is not None:
        again = run_case(case, path, n, min(args.steady_s, 0.1), args.settle_s, settle_cache=cache)
        print(f"{'':<16} settling restored from the cache: {again.settle_wall_s:.2f} wall s (computed: "
              f"{r.settle_wall_s:.1f} s); building the model {again.build_s:.2f} s", flush=True)
        rows[-1]["restored"] = dataclasses.asdict(again)
    return r


if __name__ == "__main__":
    sys.exit(main())
