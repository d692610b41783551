"""Solvers: quasi-static Newton–Raphson (implicit), its augmented-Lagrangian outer loop, and
central differences (explicit)."""

from mpfem.solver.augmented import augmented_lagrangian
from mpfem.solver.explicit import central_difference, central_difference_step
from mpfem.solver.static import NewtonConvergenceError, NewtonResult, newton_solve

__all__ = [
    "NewtonConvergenceError",
    "NewtonResult",
    "augmented_lagrangian",
    "central_difference",
    "central_difference_step",
    "newton_solve",
]
