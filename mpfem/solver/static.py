"""Newton–Raphson for one quasi-static increment with prescribed displacements.

The caller supplies the residual r(u) = f_int(u) - f_ext and its tangent K(u) as one function;
contact or load stepping are layered on top by the caller (this module knows no mesh).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mpfem.element.shape import ElementInversionError

ResidualFunction = Callable[[np.ndarray], tuple[np.ndarray, sp.spmatrix, Any]]
# (free-dof tangent CSC, right-hand side) -> solution
LinearSolver = Callable[[sp.csc_matrix, np.ndarray], np.ndarray]


class NewtonConvergenceError(RuntimeError):
    """Newton's method did not converge; carries the step label and the residual history."""

    def __init__(self, message: str, step: object, residual_history: list[float]) -> None:
        self.step = step
        self.residual_history = residual_history
        history = ", ".join(f"{r:.3e}" for r in residual_history)
        super().__init__(f"step {step}: {message}; relative residual history [{history}]")


@dataclass
class NewtonResult:
    """Converged solution of :func:`newton_solve`.

    Attributes
    ----------
    displacement : (n_dofs,) solution u (mm).
    residual_history : relative residual norms |r_free| / f_ref, one per evaluation.
    energy_history : relative energy norms |du . r| / |du_1 . r_0|, one per iteration.
    iterations : number of Newton iterations (linear solves).
    auxiliary : the third item returned by the residual function at the solution (for example
        the element results holding the new material state).
    """

    displacement: np.ndarray
    residual_history: list[float]
    energy_history: list[float]
    iterations: int
    auxiliary: Any


def _check_dirichlet(n_dofs, prescribed_dofs, prescribed_values):
    prescribed_dofs = np.asarray(prescribed_dofs, dtype=np.int64).ravel()
    prescribed_values = np.asarray(prescribed_values, dtype=np.float64).ravel()
    if prescribed_dofs.shape != prescribed_values.shape:
        raise ValueError("prescribed_dofs and prescribed_values must have the same length")
    if prescribed_dofs.size and (prescribed_dofs.min() < 0 or prescribed_dofs.max() >= n_dofs):
        raise ValueError(f"prescribed_dofs must lie in 0..{n_dofs - 1}")
    if np.unique(prescribed_dofs).size != prescribed_dofs.size:
        raise ValueError("prescribed_dofs contains repeated dofs")
    return prescribed_dofs, prescribed_values


def newton_solve(
    residual_and_tangent: ResidualFunction,
    displacement_start: np.ndarray,
    prescribed_dofs: np.ndarray,
    prescribed_values: np.ndarray,
    *,
    residual_tolerance: float = 1e-8,
    energy_tolerance: float = 1e-16,
    max_iterations: int = 25,
    line_search: bool = True,
    max_backtracks: int = 8,
    force_floor: float = 1e-12,
    step: object = None,
    reference_force: Callable[[np.ndarray, Any], float] | None = None,
    linear_solver: LinearSolver | None = None,
    step_limit: float = 0.0,
) -> NewtonResult:
    """Solve r(u) = 0 on the free dofs with u fixed to prescribed values on the others.

    Converged when |r_free| <= residual_tolerance f_ref (f_ref = max(|f_int incl. reactions|,
    force_floor), the norm of the full residual vector, which on the prescribed dofs holds the
    reactions) and the energy norm |du . r| <= energy_tolerance |du_1 . r_0| (unless the start
    point already met the residual tolerance, when the residual alone decides). A simple
    backtracking line search halves the step while the residual norm grows, an element inverts
    or the residual or tangent is not finite. A Newton step whose largest entry exceeds
    ``step_limit`` is first shortened to it (a trust region on the displacement).

    Parameters
    ----------
    residual_and_tangent : u (n_dofs,) -> (r (n_dofs,) N, K (n_dofs, n_dofs) sparse N/mm, aux).
    displacement_start : (n_dofs,) starting guess, mm; prescribed entries are overwritten.
    prescribed_dofs, prescribed_values : (p,) dof numbers and their displacement values (mm).
    residual_tolerance, energy_tolerance : relative convergence tolerances.
    max_iterations : most Newton iterations before NewtonConvergenceError.
    line_search : enable backtracking (step halved up to max_backtracks times).
    force_floor : smallest force scale f_ref (N), guarding a zero-load increment.
    step : label of the increment, used in error messages.
    reference_force : optional (r, aux) -> force scale N replacing |r| in f_ref, for problems
        without prescribed dofs (where |r_free| / |r| would always be 1), e.g. the norm of the
        internal or contact forces held in aux.
    linear_solver : optional (K_free CSC, rhs) -> du replacing scipy's sparse direct spsolve
        (e.g. a preconditioned Krylov method for large systems).
    step_limit : largest displacement change of one dof in one iteration, mm; a longer
        Newton step is scaled down to it, direction kept, before the line search (0: none).

    Returns
    -------
    NewtonResult
    """
    u = np.array(displacement_start, dtype=np.float64)
    if u.ndim != 1:
        raise ValueError(f"displacement_start must be 1-D, got shape {u.shape}")
    fixed, values = _check_dirichlet(u.size, prescribed_dofs, prescribed_values)
    free = np.setdiff1d(np.arange(u.size), fixed)
    u[fixed] = values
    try:
        r, k, aux = residual_and_tangent(u)
    except ElementInversionError as error:
        raise NewtonConvergenceError(f"start point invalid ({error})", step, []) from error
    if not _finite(r, k):
        raise NewtonConvergenceError("residual or tangent not finite at the start point", step, [])
    residuals: list[float] = []
    energies: list[float] = []
    energy_first = None
    for iteration in range(max_iterations + 1):
        scale = np.linalg.norm(r) if reference_force is None else reference_force(r, aux)
        f_ref = max(float(scale), force_floor)
        r_free = r[free]
        r_norm = float(np.linalg.norm(r_free))
        residuals.append(r_norm / f_ref)
        if iteration > 0 and residuals[-1] <= residual_tolerance:
            # a start point already in equilibrium makes the first energy round-off, so the
            # energy norm relative to it means nothing: the residual alone decides then
            if energies[-1] <= energy_tolerance or residuals[0] <= residual_tolerance:
                return NewtonResult(u, residuals, energies, iteration, aux)
        if iteration == max_iterations:
            break
        k_free = k.tocsr()[free][:, free]
        solve = spla.spsolve if linear_solver is None else linear_solver
        du = solve(k_free.tocsc(), -r_free)
        if not np.all(np.isfinite(du)):
            raise NewtonConvergenceError("singular tangent", step, residuals)
        energy = abs(float(du @ r_free))
        energy_first = energy if energy_first is None else energy_first
        energies.append(energy / energy_first if energy_first > 0.0 else 0.0)
        # the energy norm is the full Newton step's (the distance to the solution it
        # measures); only the step taken is shortened
        largest = float(np.abs(du).max()) if du.size else 0.0
        if 0.0 < step_limit < largest:
            du = du * (step_limit / largest)
        u, r, k, aux = _line_search(
            residual_and_tangent, u, free, du, r_norm, line_search, max_backtracks, step, residuals
        )
    raise NewtonConvergenceError(f"no convergence in {max_iterations} iterations", step, residuals)


def _finite(r: np.ndarray, k: sp.spmatrix) -> bool:
    """Whether every entry of the residual and the tangent is a finite number."""
    return bool(np.all(np.isfinite(r)) and np.all(np.isfinite(k.data)))


def _line_search(residual_and_tangent, u, free, du, r_norm, enabled, max_backtracks, step, history):
    """Try u + s du for s = 1, 1/2, ...; accept the first that lowers |r_free| (or the last);
    a trial with an inverted element or a residual or tangent that is not finite is rejected
    (at the last trial: NewtonConvergenceError)."""
    scale = 1.0
    attempt = 0
    while True:
        trial = u.copy()
        trial[free] += scale * du
        last = not enabled or attempt == max_backtracks
        try:
            r, k, aux = residual_and_tangent(trial)
        except ElementInversionError as error:
            if last:
                raise NewtonConvergenceError(str(error), step, history) from error
        else:
            if _finite(r, k) and (last or np.linalg.norm(r[free]) < r_norm):
                return trial, r, k, aux
            if last:
                # a trial so far off that the residual is not a number (contact geometry
                # torn apart): the increment has failed, not the linear algebra
                message = "residual or tangent not finite at every line-search trial"
                raise NewtonConvergenceError(message, step, history)
        scale *= 0.5
        attempt += 1
