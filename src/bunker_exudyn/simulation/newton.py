"""Exudyn's Newton iteration seen from outside: its unknowns, its residual and Jacobian, a check of
the one against the other, and Anderson acceleration of the modified Newton iteration.

Exudyn's implicit generalized-alpha solver (Arnold and Bruls 2007, Algorithm 1, as Exudyn 1.13
implements it) iterates on one increment vector ``x`` per step: the ODE2 part moves the positions,
velocities and accelerations together, q -= x, q_t -= gamma' x, q_tt -= beta' x
(gamma' = gamma / (beta h), beta' = (1 - alpha_m) / (beta h^2 (1 - alpha_f))), and the algebraic
part moves the Lagrange multipliers, lambda -= x / (beta h^2). Its residual is
r = [beta h^2 (M q_tt - f(q, q_t) + C_q^T lambda); C(q)] and its Jacobian J = -dr/dx; the Newton
update is x = J^{-1} r. :func:`newton_jacobian_by_differences` forms -dr/dx by central differences
of Exudyn's own residual, so the Jacobian Exudyn assembles can be checked against the residual it is
used for (docs/performance.md, "Newton").

Hooks. Exudyn calls a Python function in place of a step of its Newton method when one is set
(``SetUserFunctionComputeNewton*``); the function must unset itself before it calls the solver's
own version, or the call recurses. Exudyn 1.13 dispatches ``PostNewton`` to the Python post-Newton
function whenever a residual function is set, so a residual hook needs a post-Newton hook beside
it (:class:`JacobianProbe` sets neither).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import exudyn as exu
import numpy as np


# ------------------------------------------------------------------------------------------
# the Newton unknowns
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NewtonFactors:
    """The integration factors that tie Exudyn's Newton increment to the state at step size h.

    ``velocity`` = gamma' = gamma / (beta h) [1/s], ``acceleration`` = beta' = (1 - alpha_m) /
    (beta h^2 (1 - alpha_f)) [1/s^2], ``multiplier`` = 1 / (beta h^2) [1/s^2] (Exudyn's scaling of
    the algebraic part).
    """

    velocity: float
    acceleration: float
    multiplier: float

    @classmethod
    def of(cls, solver) -> "NewtonFactors":
        """The factors of the step the solver is taking."""
        h, beta = float(solver.it.currentStepSize), float(solver.newmarkBeta)
        return cls(velocity=float(solver.newmarkGamma) / (h * beta),
                   acceleration=(1.0 - float(solver.alphaM)) / (h * h * beta * (1.0 - float(solver.alphaF))),
                   multiplier=1.0 / (beta * h * h))


@dataclass
class NewtonState:
    """The current state the Newton residual reads: positions, velocities, accelerations of the
    ODE2 coordinates and the Lagrange multipliers (copies)."""

    q: np.ndarray
    q_t: np.ndarray
    q_tt: np.ndarray
    multipliers: np.ndarray

    @classmethod
    def read(cls, mbs) -> "NewtonState":
        """The current state of ``mbs``."""
        sd = mbs.systemData
        return cls(np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_t()),
                   np.array(sd.GetODE2Coordinates_tt()), np.array(sd.GetAECoordinates()))

    def write(self, mbs) -> None:
        """Make this the current state of ``mbs``."""
        sd = mbs.systemData
        sd.SetODE2Coordinates(self.q)
        sd.SetODE2Coordinates_t(self.q_t)
        sd.SetODE2Coordinates_tt(self.q_tt)
        sd.SetAECoordinates(self.multipliers)

    def moved(self, increment: np.ndarray, factors: NewtonFactors) -> "NewtonState":
        """The state after Exudyn's update with the Newton increment ``increment`` (ODE2 part
        first, then the algebraic part)."""
        n = len(self.q)
        x, y = increment[:n], increment[n:]
        return NewtonState(self.q - x, self.q_t - factors.velocity * x, self.q_tt - factors.acceleration * x,
                           self.multipliers - factors.multiplier * y)


def _unset(solver, mbs, name: str) -> None:
    getattr(solver, f"SetUserFunction{name}")(mbs, None)


def newton_residual(solver, mbs, sim: exu.SimulationSettings) -> tuple[np.ndarray, float]:
    """Exudyn's scaled Newton residual r at the current state (a copy) and the norm its
    convergence test reads (the L2 norm before the scaling: N, N m and m mixed)."""
    norm = float(solver.ComputeNewtonResidual(mbs, sim))
    return np.array(solver.GetSystemResidual()), norm


def newton_jacobian(solver, mbs, sim: exu.SimulationSettings) -> np.ndarray:
    """The Newton Jacobian J Exudyn assembles at the current state (its dense export, about
    22 MB for the 80-element vehicle: a diagnostic, not for every step)."""
    solver.ComputeNewtonJacobian(mbs, sim)
    return np.array(solver.GetSystemJacobian())


def newton_jacobian_by_differences(solver, mbs, sim: exu.SimulationSettings, step: float = 1e-8,
                                   columns: np.ndarray | None = None) -> np.ndarray:
    """-dr/dx by central differences of Exudyn's residual along each Newton unknown x_i [same
    units as J]; only ``columns`` if given (the others stay zero). The state is restored.

    ``step`` 1e-8 m: small against the contact laws' length scales (1 mm smoothing, 0.2 mm shear
    modulus of the floor) also after the velocity factor gamma' ~ 1000 1/s (1e-5 m/s against the
    1 cm/s slip regularisation), large against the residual's round-off.
    """
    base = NewtonState.read(mbs)
    factors = NewtonFactors.of(solver)
    n = len(base.q) + len(base.multipliers)
    columns = np.arange(n) if columns is None else np.asarray(columns)
    out = np.zeros((n, n))
    unit = np.zeros(n)
    try:
        for i in columns:
            unit[i] = step
            base.moved(unit, factors).write(mbs)
            plus = newton_residual(solver, mbs, sim)[0]
            base.moved(-unit, factors).write(mbs)
            minus = newton_residual(solver, mbs, sim)[0]
            unit[i] = 0.0
            out[:, i] = -(plus - minus) / (2.0 * step)
    finally:
        base.write(mbs)
        newton_residual(solver, mbs, sim)  # the solver's residual of the restored state
    return out


def newton_contraction(jacobian: np.ndarray, exact: np.ndarray) -> float:
    """Spectral radius of J^{-1} (J - J_exact): the factor by which the error of a Newton
    iterate shrinks per iteration of a Newton method that uses ``jacobian`` where ``exact`` is
    the derivative (0 for an exact Jacobian, quadratic convergence; near 1: slow) [-]."""
    import scipy.linalg

    factor = scipy.linalg.lu_factor(jacobian)
    return float(np.abs(np.linalg.eigvals(scipy.linalg.lu_solve(factor, jacobian - exact))).max())


class JacobianProbe:
    """Runs ``probe(solver, mbs, sim)`` at the next ``count`` Jacobian evaluations of a running
    solver, then lets Exudyn compute the Jacobian as usual (the state and the solver's residual
    are restored by the probe's own functions). Install before a ``SolveSteps``; it removes
    itself after the last call."""

    def __init__(self, solver, mbs, sim: exu.SimulationSettings,
                 probe: Callable[[object, object, exu.SimulationSettings], None], count: int = 1) -> None:
        self.solver, self.mbs, self.sim, self.probe, self.remaining = solver, mbs, sim, probe, int(count)
        solver.SetUserFunctionComputeNewtonJacobian(mbs, self._hook)

    def _hook(self, solver_, mbs_, settings_) -> bool:
        _unset(self.solver, self.mbs, "ComputeNewtonJacobian")
        self.remaining -= 1
        try:
            self.probe(self.solver, self.mbs, self.sim)
        finally:
            self.solver.ComputeNewtonJacobian(self.mbs, self.sim)
            if self.remaining > 0:
                self.solver.SetUserFunctionComputeNewtonJacobian(self.mbs, self._hook)
        return True


# ------------------------------------------------------------------------------------------
# Anderson acceleration of the modified Newton iteration
# ------------------------------------------------------------------------------------------
class AndersonAcceleration:
    """Anderson acceleration (type II; Walker and Ni, SIAM J. Numer. Anal. 49 (2011) 1715) of
    Exudyn's modified Newton iteration, through its Newton-update hook.

    Modified Newton is the fixed-point iteration s_{k+1} = G(s_k) = s_k + dx(s_k), where s is the
    sum of the Newton increments taken since the step's predictor and dx = J0^{-1} r the
    increment Exudyn solves with the Jacobian J0 it keeps. It contracts linearly, by the change
    of the Jacobian between J0's state and the solution (docs/performance.md). With the last
    ``memory`` increments the accelerated iterate is s_{k+1} = G(s_k) - dG gamma, gamma the
    least-squares solution of dF gamma = dx_k (dF, dG the differences of the increments and of
    the G values). The history starts anew with each step, with each restart of Newton, with
    each new Jacobian (the fixed-point map changes) and where an increment is larger than the one
    before (the mixing does not contract there: the plain update follows). The converged state is a root of Exudyn's
    residual as before; only the path to it changes.

    Python cost per iteration: reading the increment and rewriting the state (about 0.1 ms for
    the 80-element vehicle, against about 0.9 ms of the residual and back-substitution).
    """

    def __init__(self, solver, mbs, sim: exu.SimulationSettings, memory: int = 3) -> None:
        if isinstance(memory, bool) or not isinstance(memory, int) or not 1 <= memory <= 20:
            raise ValueError(f"AndersonAcceleration: memory must be an integer in [1, 20], got {memory!r}")
        self.solver, self.mbs, self.sim, self.memory = solver, mbs, sim, memory
        self._sums: list[np.ndarray] = []
        self._increments: list[np.ndarray] = []
        self._sum: np.ndarray | None = None
        self._jacobians = -1
        self.accelerated_iterations = 0  # iterations whose update was mixed (statistics)
        self.restarts = 0  # histories dropped because the increment grew (statistics)
        solver.SetUserFunctionComputeNewtonUpdate(mbs, self._hook)

    def remove(self) -> None:
        """Give the update back to Exudyn."""
        _unset(self.solver, self.mbs, "ComputeNewtonUpdate")

    def _hook(self, solver_, mbs_, settings_, initial: bool) -> None:
        solver, mbs = self.solver, self.mbs
        _unset(solver, mbs, "ComputeNewtonUpdate")
        try:
            if initial:  # a step starts (or Newton restarts): the predictor, a new history
                self._sum, self._sums, self._increments = None, [], []
                solver.ComputeNewtonUpdate(mbs, self.sim, True)
                return
            self._update(np.array(solver.GetNewtonSolution()))
        finally:
            solver.SetUserFunctionComputeNewtonUpdate(mbs, self._hook)

    def _update(self, increment: np.ndarray) -> None:
        jacobians = int(self.solver.it.newtonJacobiCount)
        if self._sum is None:
            self._sum = np.zeros_like(increment)
        if jacobians != self._jacobians:  # a new Jacobian: a new fixed-point map
            self._sums, self._increments, self._jacobians = [], [], jacobians
        elif self._increments and np.linalg.norm(increment) > np.linalg.norm(self._increments[-1]):
            # the mixing made the increment grow: start the history anew from this iterate, so
            # that the next update is the plain modified Newton one (a restart safeguard; without
            # it, fig21's drop in the physical profile failed at every step size down to 1e-8 s)
            self._sums, self._increments = [], []
            self.restarts += 1
        self._sums.append(self._sum)
        self._increments.append(increment)
        if len(self._sums) > self.memory + 1:
            del self._sums[0], self._increments[0]
        target = self._sum + increment
        if len(self._increments) > 1:
            f = np.array(self._increments)
            g = np.array(self._sums) + f
            gamma, *_ = np.linalg.lstsq((f[1:] - f[:-1]).T, increment, rcond=1e-10)
            target = target - (g[1:] - g[:-1]).T @ gamma
            self.accelerated_iterations += 1
        state = NewtonState.read(self.mbs)
        state.moved(target - self._sum, NewtonFactors.of(self.solver)).write(self.mbs)
        self._sum = target
