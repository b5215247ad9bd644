"""Newton diagnostic (issue 30): is the Jacobian Exudyn assembles the derivative of the residual it
solves, and what makes its modified Newton iteration converge only linearly?

Run ``python bench/newton_diagnostic.py`` (about 3 min; step steer on linoleum and pivot turn on
the sandy loam, N = 80, 0.2 s after the settling). At each of ``--probes`` consecutive Jacobian
evaluations of the running solver (the predictor state of a step) it prints

1. **the Jacobian against the residual**: Exudyn's assembled Newton Jacobian J against central
   differences of its own residual along every Newton unknown
   (:func:`~bunker_exudyn.simulation.newton.newton_jacobian_by_differences`): the relative error
   of the whole matrix and the Newton contraction rho(J^-1 (J - J_fd)) it alone would cause,
   in all and per column block (belt elements, wheels, the other bodies; positions and Euler
   parameters; Lagrange multipliers);
2. **the step solved in Python** from the same predictor: with J kept (modified Newton, what
   the solver does) and with a new J at every iteration (full Newton), the residual norm after
   each iteration;
3. **what changes over the step**: the contraction rho(J0^-1 (J0 - J*)) of J0 (predictor)
   against J* (solution of the full Newton), in all and per part: the compiled object's
   bushings, roller-belt pairs and belt-terrain contacts, and the rest of the system.

The state, the solver's residual and its Jacobian are restored after each probe, so the run goes
on as if nothing had looked. Findings of record: docs/performance.md ("Newton").
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

#: The cases: terrain, commanded V [m/s], commanded omega [rad/s] (the bench's step steer and pivot turn).
CASES = {"step-steer": ("linoleum", 0.5, 1.0), "pivot-turn": ("sandy_loam_paper", 0.0, 1.0)}


def column_blocks(mbs, model) -> dict[str, np.ndarray]:
    """Newton unknowns (columns) by block: belt elements, wheels and the other bodies, each split
    into positions and Euler parameters, and the Lagrange multipliers."""
    cf = model.compiled_forces
    n2 = len(mbs.systemData.GetODE2Coordinates())
    n_ae = len(mbs.systemData.GetAECoordinates())
    label = np.full(n2 + n_ae, "other", dtype=object)
    label[n2:] = "multipliers"
    for k in range(mbs.systemData.NumberOfNodes()):
        try:
            start = mbs.GetNodeODE2Index(k)
        except Exception:  # Exudyn raises for a node without ODE2 coordinates (data nodes)
            continue
        if start < 0:
            continue
        size = len(mbs.GetNode(k)["referenceCoordinates"])
        euler = "EP" in str(mbs.GetNode(k)["nodeType"])
        label[start:start + size] = ["other positions"] * 3 + ["other Euler parameters"] * (size - 3) if euler else \
            ["other"] * size
    n_elements = len(cf.nodes) - sum(len(tm.wheel_object_nodes) for tm in model.tracks.values())
    for k, start in enumerate(cf.index):
        body = "belt elements" if k < n_elements else "wheels"
        label[start:start + 3] = f"{body}: positions"
        label[start + 3:start + 7] = f"{body}: Euler parameters"
    return {name: np.flatnonzero(label == name) for name in dict.fromkeys(label)}


def compiled_part(model, mbs, kind: int, factor_q: float, factor_v: float, size: int) -> np.ndarray:
    """The compiled object's Jacobian of one interaction kind (0 bushings, 1 pairs, 2 terrain)
    in system coordinates, dense (size x size)."""
    cf = model.compiled_forces
    sd = mbs.systemData
    kinds = tuple(k == kind for k in range(3))
    triplets = cf.jacobian_triplets(np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_t()),
                                    factor_q, factor_v, kinds)
    rows, cols = triplets[:, 0].astype(int), triplets[:, 1].astype(int)
    out = np.zeros((size, size))
    np.add.at(out, (cf.index[rows // 7] + rows % 7, cf.index[cols // 7] + cols % 7), triplets[:, 2])
    return out


class Probe:
    """The three diagnostics at one predictor state (see the module docstring)."""

    PARTS = ("bushings", "pairs", "terrain")

    def __init__(self, model, iterations: int = 10) -> None:
        self.model, self.iterations, self.lines = model, iterations, []

    def __call__(self, solver, mbs, sim) -> None:
        from bunker_exudyn.simulation.newton import (NewtonFactors, NewtonState, newton_contraction, newton_jacobian,
                                                     newton_jacobian_by_differences, newton_residual)
        t0 = time.perf_counter()
        h = float(solver.it.currentStepSize)
        factor_q, factor_v = float(solver.newmarkBeta) * h * h, float(solver.newmarkGamma) * h
        start = NewtonState.read(mbs)
        factors = NewtonFactors.of(solver)
        parts_start = [compiled_part(self.model, mbs, k, factor_q, factor_v, len(start.q) + len(start.multipliers))
                       for k in range(3)]
        jacobian = newton_jacobian(solver, mbs, sim)
        exact = newton_jacobian_by_differences(solver, mbs, sim)
        error = jacobian - exact
        size = len(jacobian)
        out = [f"t = {solver.it.currentTime:.4f} s, h = {1e3 * h:.2f} ms, {size} unknowns",
               f"  1. J against central differences of the residual: |J - J_fd| / |J_fd| = "
               f"{np.linalg.norm(error) / np.linalg.norm(exact):.1e}, contraction {newton_contraction(jacobian, exact):.3f}"]
        for name, columns in column_blocks(mbs, self.model).items():
            part = np.zeros_like(error)
            part[:, columns] = error[:, columns]
            worst = (np.linalg.norm(error[:, columns], axis=0) /
                     np.maximum(np.linalg.norm(exact[:, columns], axis=0), 1e-300)).max()
            out.append(f"     {name:<32} {len(columns):5d} columns: contraction {newton_contraction(jacobian, jacobian - part):.3f}, "
                       f"worst column error {worst:.1e}")
        traces, solution = {}, None
        for mode in ("modified", "full"):
            start.write(mbs)
            residual, norm = newton_residual(solver, mbs, sim)
            norms, fixed = [norm], jacobian
            for _ in range(self.iterations):
                matrix = fixed if mode == "modified" else newton_jacobian(solver, mbs, sim)
                NewtonState.read(mbs).moved(np.linalg.solve(matrix, residual), factors).write(mbs)
                residual, norm = newton_residual(solver, mbs, sim)
                norms.append(norm)
                if norm < 1e-9 * norms[0]:
                    break
            traces[mode] = norms
            if mode == "full":
                solution = NewtonState.read(mbs)
        out.append("  2. the step solved from the predictor (residual norm per iteration):")
        for mode, norms in traces.items():
            out.append(f"     {mode + ' Newton':<16} " + " ".join(f"{r:.1e}" for r in norms))
        # 3. the Jacobian at the solution against the predictor's, per part
        solution.write(mbs)
        final = newton_jacobian(solver, mbs, sim)
        parts_final = [compiled_part(self.model, mbs, k, factor_q, factor_v, size) for k in range(3)]
        change = final - jacobian
        rest = change.copy()
        line = f"  3. J at the solution against J at the predictor: contraction {newton_contraction(jacobian, final):.3f}; by part"
        for name, a, b in zip(self.PARTS, parts_start, parts_final):
            rest -= b - a
            line += f" {name} {newton_contraction(jacobian, jacobian - (b - a)):.3f}"
        line += f" rest {newton_contraction(jacobian, jacobian - rest):.3f}"
        out.append(line)
        start.write(mbs)
        newton_residual(solver, mbs, sim)
        out.append(f"  (probe {time.perf_counter() - t0:.1f} s)")
        self.lines.append("\n".join(out))
        print(self.lines[-1], flush=True)


def run_case(case: str, profile: str, drive_s: float, probes: int, cache_dir: str | None) -> list[str]:
    """Drive one case for ``drive_s`` after the settling, then probe the next ``probes`` Jacobians."""
    from bunker_exudyn.simulation.newton import JacobianProbe
    from bunker_exudyn.simulation.settling import SettleCache
    from bunker_exudyn.simulation.stepping import Simulation
    terrain, v, omega = CASES[case]
    sim = Simulation.create(terrain=terrain, elements=80, profile=profile,
                            settle_cache=SettleCache(cache_dir) if cache_dir else None)
    sim.step(drive_s, v_m_per_s=v, omega_rad_per_s=omega)
    probe = Probe(sim.model)
    runner = sim.runner
    JacobianProbe(runner.solver, sim.exudyn_system, runner.sim, probe, probes)
    while len(probe.lines) < probes:
        sim.step(0.002, v_m_per_s=v, omega_rad_per_s=omega)
    sim.close()
    return probe.lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--profile", default="authors", choices=("authors", "physical"))
    ap.add_argument("--drive-s", type=float, default=0.2, help="driving before the first probe [s]")
    ap.add_argument("--probes", type=int, default=3, help="consecutive Jacobian evaluations probed")
    ap.add_argument("--settle-cache", default=None, metavar="DIR", help="keep or restore the settled states here")
    args = ap.parse_args(argv)
    for case in args.cases:
        print(f"# {case} ({CASES[case][0]}), profile {args.profile}, N = 80, probes after {args.drive_s} s of driving",
              flush=True)
        run_case(case, args.profile, args.drive_s, args.probes, args.settle_cache)
    return 0


if __name__ == "__main__":
    sys.exit(main())
