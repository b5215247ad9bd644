"""The time label of samples taken in the pre-step function (simulate.state_time).

Independent truth: a free mass point moving at 1 m/s, whose position is exactly the time of its
state; the same solver class and pre-step mechanism as the vehicle runs.
"""
from __future__ import annotations

import exudyn as exu
import pytest
from exudyn.itemInterface import MassPoint, NodePoint

from bunker_exudyn.simulation.solver import state_time


@pytest.mark.parametrize("step_s", [1e-3, 2.5e-4])
def test_pre_step_samples_are_labelled_with_the_time_of_their_state(step_s):
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    node = mbs.AddNode(NodePoint(referenceCoordinates=[0, 0, 0], initialVelocities=[1.0, 0, 0]))
    mbs.AddObject(MassPoint(nodeNumber=node, mass=1.0))
    solver = exu.MainSolverImplicitSecondOrder()
    samples = []

    def pre_step(mbs_, t):
        samples.append((state_time(t, solver.it.currentStepSize),
                        mbs_.GetNodeOutput(node, exu.OutputVariableType.Position)[0]))
        return True

    mbs.SetPreStepUserFunction(pre_step)
    mbs.Assemble()
    sim = exu.SimulationSettings()
    sim.timeIntegration.endTime = 20 * step_s
    sim.timeIntegration.numberOfSteps = 20
    sim.solution.file.write = False
    sim.timeIntegration.verboseMode = 0
    solver.SolveSystem(mbs, sim)
    assert len(samples) == 20
    for t, x in samples:
        assert x == pytest.approx(t, abs=1e-12)  # x = 1 m/s * t
