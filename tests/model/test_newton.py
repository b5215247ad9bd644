"""Exudyn's Newton iteration from outside (src/bunker_exudyn/simulation/newton.py), against truths
that do not depend on it:

* the assembled system Jacobian of the driving vehicle equals central differences of the system
  residual it is used for, and a full Newton with it converges quadratically;
* on a one-mass system with a cubic spring (closed-form Jacobian), the Jacobian helpers and the
  finite differences agree, and Anderson acceleration reaches the same solution as Exudyn's own
  modified Newton in fewer iterations.
"""
from __future__ import annotations

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (MarkerNodeCoordinate, NodePoint, NodePointGround, ObjectConnectorCoordinateSpringDamper,
                                  ObjectMassPoint)

from bunker_exudyn.simulation.newton import (
    AndersonAcceleration, JacobianProbe, NewtonFactors, NewtonState, newton_contraction, newton_jacobian,
    newton_jacobian_by_differences, newton_residual)
from bunker_exudyn.simulation.stepping import Simulation

ELEMENTS = 40


@pytest.fixture(scope="module")
def vehicle_probe():
    """The vehicle (N = 40) on the linoleum floor, settled for 0.3 s and driven for 0.05 s into a
    step steer (the belt circulates, the contacts enter and leave their smoothing windows); at
    the next Jacobian of the solver (a step's predictor): Exudyn's J, central differences of the
    residual, the number of active contacts, and the residual norms of a full Newton from there."""
    sim = Simulation.create(elements=ELEMENTS, settle_s=0.3)
    sim.step(0.05, v_m_per_s=0.5, omega_rad_per_s=1.0)
    model, runner = sim.model, sim.runner
    found = {}

    def probe(solver, mbs_, settings):
        start = NewtonState.read(mbs_)
        found["J"] = newton_jacobian(solver, mbs_, settings)
        found["J_fd"] = newton_jacobian_by_differences(solver, mbs_, settings)
        found["pairs"] = int(model.compiled_forces.pairs[0][0])
        found["terrain"] = int(model.compiled_forces.terrain[0][0])
        factors = NewtonFactors.of(solver)
        residual, norm = newton_residual(solver, mbs_, settings)
        norms = [norm]
        for _ in range(6):
            increment = np.linalg.solve(newton_jacobian(solver, mbs_, settings), residual)
            NewtonState.read(mbs_).moved(increment, factors).write(mbs_)
            residual, norm = newton_residual(solver, mbs_, settings)
            norms.append(norm)
        found["norms"] = norms
        start.write(mbs_)
        newton_residual(solver, mbs_, settings)

    JacobianProbe(runner.solver, sim.exudyn_system, runner.sim, probe)
    sim.step(0.002, v_m_per_s=0.5, omega_rad_per_s=1.0)
    sim.close()
    return found


def test_system_jacobian_equals_central_differences_of_the_residual(vehicle_probe):
    """Exudyn's assembled Newton Jacobian (the compiled object's kernels, Exudyn's bodies, joints,
    springs and constraints) against central differences (step 1e-8) of the residual it solves.

    Tolerances, with their reason: Exudyn leaves the derivative of its rigid bodies' mass matrix
    M(q) q_tt out of the Jacobian, which shows in their Euler-parameter columns (measured on the
    running 80-element vehicle: up to 0.2 of such a column), and the compiled contacts' columns
    are forward differences; both together are 5e-6 of the matrix and give a Newton contraction
    of 0.003-0.013 (measured, docs/performance.md). Asked: 1e-4 of the matrix and a contraction
    below 0.05, which still means a Newton iteration gains more than a digit from the Jacobian's
    error alone."""
    found = vehicle_probe
    assert found["pairs"] > 20 and found["terrain"] > 20  # every interaction kind takes part
    error = np.linalg.norm(found["J"] - found["J_fd"]) / np.linalg.norm(found["J_fd"])
    assert error <= 1e-4, error
    assert newton_contraction(found["J"], found["J_fd"]) <= 0.05


def test_full_newton_with_the_system_jacobian_converges_quadratically(vehicle_probe):
    """A Jacobian that is the residual's derivative gives Newton's fast convergence: from the
    step's predictor a full Newton (a new J at every iteration) brings the residual below 1e-10
    of its start within 6 iterations (a linearly converging iteration would need a rate of 0.02;
    the solver's modified Newton contracts by 0.2-0.6), and once below 1e-4 every iteration
    gains more than two digits (measured 3-4; round-off floor 1e-12 of the start)."""
    norms = np.array(vehicle_probe["norms"])
    relative = norms / norms[0]
    assert relative.min() <= 1e-10, relative
    for a, b in zip(relative[1:], relative[2:]):
        if a < 1e-4 and b > 1e-12:
            assert b <= 1e-2 * a, relative


# ------------------------------------------------------------------------------------------
# one mass on a cubic spring: Exudyn's modified Newton, the helpers, Anderson acceleration
# ------------------------------------------------------------------------------------------
def cubic_oscillator(acceleration: int = 0, tolerance: float = 1e-8, steps: int = 200):
    """A 1 kg mass point on a spring F = -k x - k3 x^3 (k = 1e4 N/m, k3 = 1e10 N/m^3: stiffening
    hard within the 1 cm amplitude), h = 1 ms, Exudyn's modified Newton with one Jacobian per
    step. Returns (mbs, settings, solver, node, the acceleration or None)."""
    k, k3 = 1e4, 1e10
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    node = mbs.AddNode(NodePoint(referenceCoordinates=[0.0, 0.0, 0.0], initialCoordinates=[0.01, 0.0, 0.0]))
    mbs.AddObject(ObjectMassPoint(mass=1.0, nodeNumber=node))
    ground_node = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    mass_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    ground_coordinate = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground_node, coordinate=0))

    def spring(mbs_, t, item, u, v, stiffness, damping, offset):
        return k * u + k3 * u ** 3

    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground_coordinate, mass_marker],
                                                        stiffness=k, springForceUserFunction=spring))
    for c in (1, 2):  # hold the other directions
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground_node, coordinate=c)),
                           mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=c))], stiffness=k))
    mbs.Assemble()
    sim = exu.SimulationSettings()
    ti = sim.timeIntegration
    ti.endTime, ti.numberOfSteps = steps * 1e-3, steps
    ti.newton.useModifiedNewton = True
    ti.newton.modifiedNewtonJacUpdatePerStep = True
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = tolerance, 1e-14
    ti.newton.maxIterations = ti.newton.maxModifiedNewtonIterations = 50
    ti.newton.modifiedNewtonContractivity = 1.0  # keep the Jacobian: the iteration is what is compared
    ti.adaptiveStep = False
    ti.verboseMode = 0
    sim.solution.file.write = False
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, sim)
    accelerated = AndersonAcceleration(solver, mbs, sim, acceleration) if acceleration else None
    return mbs, sim, solver, node, accelerated


def run_oscillator(acceleration: int = 0, tolerance: float = 1e-8, steps: int = 200):
    """(final x [m], Newton iterations, the acceleration or None) of :func:`cubic_oscillator`."""
    mbs, sim, solver, node, accelerated = cubic_oscillator(acceleration, tolerance, steps)
    solver.SolveSteps(mbs, sim)
    x = float(mbs.GetNodeOutput(node, exu.OutputVariableType.Position)[0])
    return x, int(solver.it.newtonStepsCount), accelerated


def test_helpers_match_a_closed_form_jacobian():
    """On the oscillator the Newton Jacobian's x-entry is beta h^2 (beta' m + k + 3 k3 x^2) (the
    spring's tangent at the state; Exudyn's scaling of the ODE2 rows); Exudyn's assembled value
    and the central difference of the residual both equal it (1e-6: the difference step 1e-8 m
    against x ~ 1 cm)."""
    mbs, sim, solver, node, _ = cubic_oscillator(steps=1)
    found = {}

    def probe(solver_, mbs_, sim_):
        found["J"] = newton_jacobian(solver_, mbs_, sim_)
        found["J_fd"] = newton_jacobian_by_differences(solver_, mbs_, sim_)
        found["x"] = float(NewtonState.read(mbs_).q[0])
        found["factors"] = NewtonFactors.of(solver_)
        found["scale"] = float(solver_.newmarkBeta) * float(solver_.it.currentStepSize) ** 2

    JacobianProbe(solver, mbs, sim, probe)
    solver.SolveSteps(mbs, sim)
    x, f = found["x"], found["factors"]
    want = found["scale"] * (f.acceleration * 1.0 + 1e4 + 3e10 * x * x)
    assert found["J"][0, 0] == pytest.approx(want, rel=1e-6)
    assert found["J_fd"][0, 0] == pytest.approx(want, rel=1e-6)


def test_anderson_acceleration_reaches_the_same_solution_in_fewer_iterations():
    """Modified Newton on the stiffening spring contracts linearly (the tangent changes within a
    step); Anderson acceleration (memory 2) takes fewer iterations to the same tolerance, and
    both agree with a reference solved to 1e-12 within what the tolerance 1e-8 allows (1e-7 of the
    1 cm amplitude after 200 steps)."""
    reference, _, _ = run_oscillator(tolerance=1e-12)
    plain, plain_iterations, _ = run_oscillator()
    fast, fast_iterations, accelerated = run_oscillator(acceleration=2)
    assert accelerated.accelerated_iterations > 0
    assert fast_iterations < 0.8 * plain_iterations, (fast_iterations, plain_iterations)
    assert abs(plain - reference) <= 1e-8 and abs(fast - reference) <= 1e-8, (plain, fast, reference)
    assert abs(reference) > 1e-3  # the mass still swings (the comparison is not of zeros)
