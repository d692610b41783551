"""Solvers: quasi-static Newton–Raphson (implicit)."""

from mpfem.solver.static import NewtonConvergenceError, NewtonResult, newton_solve

__all__ = ["NewtonConvergenceError", "NewtonResult", "newton_solve"]
