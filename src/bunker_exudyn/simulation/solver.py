"""Solver settings of a run (implicit generalized-alpha, Exudyn) and the time bookkeeping of its steps.
"""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import numpy as np

from bunker_exudyn.model.vehicle import FORCE_PATHS
from bunker_exudyn.schema import Range

#: The allowed values of the settings a user sets, declared once: SolverSettings checks them and
#: the run options (simulation/options.py: CLI, sweeps, the stepping API) take their ranges from here.
SOLVER_RANGES: dict[str, Range] = {
    "step_s": Range(1e-5, 0.01, unit="s"),
    "record_interval_s": Range(1e-4, 1.0, unit="s"),
    "newton_relative_tolerance": Range(1e-10, 1e-2),
    "newton_absolute_tolerance": Range(0.0, 1e3),
    "spectral_radius": Range(0.0, 1.0),
    "newton_contractivity": Range(0.0, 1.0),
    "settling_jacobian_reuse_after_s": Range(0.0, 100.0, unit="s"),
    "max_newton_iterations": Range(1, 1000),
    "step_recovery_steps": Range(1, 1000),
    "newton_acceleration_memory": Range(0, 20),
}
#: Which of SOLVER_RANGES are integers.
INTEGER_SETTINGS = ("max_newton_iterations", "step_recovery_steps", "newton_acceleration_memory")


@dataclass(frozen=True)
class SolverSettings:
    """Implicit generalized-alpha settings (see docs/performance.md).

    Attributes
    ----------
    step_s : float
        Fixed time step (the solver may reduce it adaptively on Newton failure). [s]
    newton_relative_tolerance : float
        Newton relative tolerance. [-]
    spectral_radius : float
        Generalized-alpha spectral radius rho_inf. [-]
    modified_newton : bool
        Reuse the Jacobian across steps while Newton converges.
    jacobian_once_per_step : bool
        Modified Newton with a fresh Jacobian at the start of every step (overrides
        ``modified_newton``): the default, 1.45x cheaper than a Jacobian per iteration.
    max_newton_iterations : int
        Iterations before the step is cut and retried. [-]
    record_interval_s : float
        Sampling interval of the result channels. [s]
    force_path : str
        ``"compiled"``: the belt forces in one compiled Exudyn object with its own sparse
        Jacobian (:mod:`bunker_exudyn.model.compiled_forces`); ``"connectors"``: one Exudyn connector
        per bushing, pair and element with the same laws and Exudyn's numerical Jacobian (the
        slow reference).
    """

    # 2 ms: the compiled path converges at it with the Stribeck velocities of data/vehicles
    # (docs/performance.md); the solver halves a step whose Newton fails
    step_s: float = 2e-3
    # 1e-4: the motion is converged (fig15 at 1e-5: yaw rate +0.06 %, 43 % more CPU); the drive
    # power is not (straight driving: 7.7 % more at h = 2 ms than at 1 ms; 1.3 % at 1e-6, which
    # energy studies should use: docs/energy.md)
    newton_relative_tolerance: float = 1e-4
    newton_absolute_tolerance: float = 1e-6
    spectral_radius: float = 0.8
    modified_newton: bool = False  # Jacobian kept across steps: measured 1.7x more steps (contacts change every step)
    record_interval_s: float = 0.01
    # measured: Newton that has not converged in 8 iterations is cycling (a period-4 limit cycle
    # of the roller friction near its Stribeck peak), not converging slowly; failing after 8
    # instead of 25 gives bit-identical results at 1.5x less Newton work (docs/performance.md)
    max_newton_iterations: int = 8
    # modified Newton with one fresh Jacobian at the start of every step (Exudyn's
    # modifiedNewtonJacUpdatePerStep) instead of one per iteration; measured on a 2 s commanded
    # step steer (N = 80): 1.45x less CPU, V +0.001 %, yaw rate +0.009 % (bench --reference)
    jacobian_once_per_step: bool = True
    numerical_ode2_jacobian: bool = True
    force_path: str = "compiled"
    # modified Newton recomputes the Jacobian when an iteration reduces the error by less than
    # this factor (Exudyn's modifiedNewtonContractivity; its default 0.5 gave 1.3-1.5 Jacobians
    # per step at h = 2 ms, 0.8 gives 1.15 at 6 % more Newton iterations: 5-10 % less time)
    newton_contractivity: float = 0.8
    # Exudyn's reuse of the sparse LU's symbolic analysis: off, it gained 6 % (measured) and its
    # safety rests on Exudyn noticing pattern changes by the number of nonzeros alone
    reuse_analyzed_pattern: bool = False
    # compiled path: numerical (True) or Exudyn's analytic (False) Jacobians of the suspension
    # springs, chain and stops; the analytic ones give the same steps and 1 ms less per Jacobian
    numerical_connector_jacobian: bool = False
    # settling: after this time the vehicle is nearly at rest and the solver keeps its Jacobian
    # across steps until the settled state is taken (settling.run_settling; measured on the
    # floor: the last 0.3 s of a 0.5 s settling need 6 Jacobians instead of 99, 19 % less CPU
    # for the settling, the settled state within 2e-8 m); 0 keeps one Jacobian per step [s]
    settling_jacobian_reuse_after_s: float = 0.2
    # steps at the reduced size after a step failed before the solver doubles it again
    # (Exudyn's adaptiveStepRecoverySteps; its default 10 spent a third of the steps at half
    # size; 3 needs 13 % less Jacobian and Newton work on the bench cases, docs/performance.md)
    step_recovery_steps: int = 3
    # the energy account of every run (bunker_exudyn.simulation.energy; compiled path): two evaluations of
    # the belt kernels per step, measured ~3 % of the run time; off for the last bit of speed
    energy_account: bool = True
    # Anderson acceleration of the modified Newton iteration over the last this many increments
    # (bunker_exudyn.simulation.newton.AndersonAcceleration); 0 leaves Exudyn's iteration alone
    newton_acceleration_memory: int = 0

    def __post_init__(self) -> None:
        if self.force_path not in FORCE_PATHS:
            raise ValueError(f"SolverSettings.force_path must be one of {FORCE_PATHS}, got {self.force_path!r}")
        for name, allowed in SOLVER_RANGES.items():
            value = getattr(self, name)
            integer = name in INTEGER_SETTINGS
            kinds = (int,) if integer else (int, float)
            if isinstance(value, bool) or not isinstance(value, kinds) or not allowed.contains(value):
                what = "an integer" if integer else "a number"
                raise ValueError(f"SolverSettings.{name} must be {what} in {allowed.text()}, got {value!r}")


class SimulationDiverged(RuntimeError):
    """The run stopped before its end; ``time_s`` and the reason are in the message."""

    def __init__(self, time_s: float, reason: str) -> None:
        super().__init__(f"diverged at t = {time_s:.4f} s: {reason}")
        self.time_s = time_s
        self.reason = reason


def configure(settings: SolverSettings, end_s: float, start_s: float = 0.0) -> exu.SimulationSettings:
    """Exudyn SimulationSettings for a run from ``start_s`` to ``end_s``."""
    sim = exu.SimulationSettings()
    ti = sim.timeIntegration
    ti.startTime = start_s
    ti.endTime = end_s
    ti.numberOfSteps = max(1, int(round((end_s - start_s) / settings.step_s)))
    ti.newton.useModifiedNewton = settings.modified_newton
    ti.newton.relativeTolerance = settings.newton_relative_tolerance
    ti.newton.absoluteTolerance = settings.newton_absolute_tolerance
    ti.newton.maxIterations = settings.max_newton_iterations
    if settings.jacobian_once_per_step:
        ti.newton.useModifiedNewton = True
        ti.newton.modifiedNewtonJacUpdatePerStep = True
        ti.newton.maxModifiedNewtonIterations = settings.max_newton_iterations
        ti.newton.modifiedNewtonContractivity = settings.newton_contractivity
    ti.generalizedAlpha.spectralRadius = settings.spectral_radius
    # start from zero accelerations: the initial state is a constructed (near-)equilibrium, and
    # accelerations computed from its residual imbalances ruin the first predictor (measured:
    # the first step failed with them)
    ti.generalizedAlpha.computeInitialAccelerations = False
    # numerical Jacobians for all ODE2 objects: with Exudyn's analytic body/spring Jacobians
    # Newton converged only linearly while the belt circulated (8-13 iterations per step, 3.5
    # Jacobians per step, 60 % of steps cut); with numerical ones it takes 2 (measured,
    # bench/NOTES in the README)
    ti.newton.numericalDifferentiation.forODE2 = settings.numerical_ode2_jacobian
    if settings.force_path == "compiled":
        # the compiled object brings its Jacobian, which Exudyn uses only with forODE2 off; the
        # joints and suspension connectors keep numerical Jacobians
        ti.newton.numericalDifferentiation.forODE2 = False
        ti.newton.numericalDifferentiation.forODE2Connectors = settings.numerical_connector_jacobian
    ti.adaptiveStep = True
    ti.adaptiveStepRecoverySteps = settings.step_recovery_steps
    ti.verboseMode = 0
    sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    sim.linearSolver.reuseAnalyzedPattern = settings.reuse_analyzed_pattern
    sim.solution.file.write = False
    sim.show.computationTime = True  # fills the solver's CPU-time split (RunStatistics.timer_s)
    return sim


def state_time(t_step_end_s: float, step_size_s: float) -> float:
    """Time of the state a pre-step function sees. [s]

    Exudyn calls the pre-step function with the END time of the step it is about to compute,
    while the system still holds the state at the step's start (checked in
    tests/model/test_state_time.py); samples taken there belong to ``t - h``.
    """
    return t_step_end_s - step_size_s


def stop_reason(mbs, sim: exu.SimulationSettings) -> str:
    """Why the solver stopped without an error of ours: a non-finite state or Newton failure."""
    try:
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        v = np.asarray(mbs.systemData.GetODE2Coordinates_t())
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return "non-finite state (NaN or inf in positions or velocities)"
    except Exception:
        pass
    return (f"Newton did not converge even at the minimum step size "
            f"({sim.timeIntegration.minimumStepSize:g} s)")
