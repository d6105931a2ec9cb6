"""Control: LQR problems, periodic and finite-horizon Riccati solvers (seed 004 eqs. 4.65-4.78)."""

from imupipe.control.lqr_problem import LQRProblem, PeriodicLQRProblem
from imupipe.control.riccati import (
    BackwardSweepResult,
    plain_backward_sweep,
    solve_finite_horizon_riccati,
    solve_periodic_riccati,
)
from imupipe.control.riccati_solution import (
    FiniteHorizonRiccatiSolution,
    PeriodicRiccatiSolution,
    RiccatiTrajectory,
    closed_loop_multipliers,
)

__all__ = [
    "BackwardSweepResult",
    "FiniteHorizonRiccatiSolution",
    "LQRProblem",
    "PeriodicLQRProblem",
    "PeriodicRiccatiSolution",
    "RiccatiTrajectory",
    "closed_loop_multipliers",
    "plain_backward_sweep",
    "solve_finite_horizon_riccati",
    "solve_periodic_riccati",
]
