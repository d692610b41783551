"""Newton–Raphson with the consistent F-bar tangent: quadratic convergence, error reporting."""

import itertools

import numpy as np
import pytest
from element_twin import block_mesh

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.element import QuadState
from mpfem.material.laws import LinearHardening
from mpfem.solver import NewtonConvergenceError, newton_solve

DT = 1e-3
LAW = LinearHardening(
    youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=200.0, hardening_modulus=2000.0
)


def punch_problem(depth):
    """Block 3 x 2 mm (12x8 elements), smooth punch on its top-left third pushed down `depth` mm
    in one increment, roller bottom and symmetry side: residual function, fixed dofs, values."""
    nodes, elements = block_mesh(12, 8, 3.0, 2.0, 0.2, seed=2)
    params = np.tile(LAW.pack(), (elements.shape[0], 1))
    pattern = sparsity_pattern(elements, nodes.shape[0])
    punch = np.flatnonzero(np.isclose(nodes[:, 1], 2.0) & (nodes[:, 0] <= 1.0 + 1e-9))
    bottom = np.flatnonzero(np.isclose(nodes[:, 1], 0.0))
    left = np.flatnonzero(np.isclose(nodes[:, 0], 0.0))
    fixed = np.concatenate([2 * left, 2 * bottom + 1, 2 * punch + 1])
    values = np.concatenate([np.zeros(left.size + bottom.size), np.full(punch.size, -depth)])
    state = QuadState.initial(elements.shape[0])

    def residual(u):
        return internal_force_and_tangent(
            nodes + u.reshape(-1, 2), nodes, elements, params, state, DT, pattern
        )

    return residual, nodes.size, fixed, values


def test_newton_converges_quadratically():
    """Plastic punch indentation (non-homogeneous, plastic zone under the punch edge), one
    increment of 10 um: observed rate log(r_k+1/r_k)/log(r_k/r_k-1) >= 1.8 (the issue's figure;
    2 for an exact tangent) for every triple of relative residuals inside (1e-10, 1e-1), the
    asymptotic range above the round-off floor (~3e-12 here, hence the tolerance 1e-11)."""
    residual, n_dofs, fixed, values = punch_problem(0.01)
    solution = newton_solve(residual, np.zeros(n_dofs), fixed, values, residual_tolerance=1e-11)
    assert solution.auxiliary.state.equivalent_plastic_strain.max() > 1e-3
    r = np.array(solution.residual_history)
    asymptotic = r[(r > 1e-10) & (r < 1e-1)]
    rates = np.log(asymptotic[2:] / asymptotic[1:-1]) / np.log(asymptotic[1:-1] / asymptotic[:-2])
    assert rates.size >= 1
    assert rates.min() >= 1.8


def test_non_convergence_raises_with_history():
    """Too few iterations: NewtonConvergenceError carrying the step label and the residuals."""
    residual, n_dofs, fixed, values = punch_problem(0.01)
    with pytest.raises(NewtonConvergenceError, match="step 7") as error:
        newton_solve(residual, np.zeros(n_dofs), fixed, values, max_iterations=2, step=7)
    assert len(error.value.residual_history) == 3
    assert error.value.step == 7


def test_dirichlet_input_checked():
    """Mismatched or repeated prescribed dofs raise ValueError before any solve."""
    residual, n_dofs, fixed, values = punch_problem(0.01)
    with pytest.raises(ValueError, match="same length"):
        newton_solve(residual, np.zeros(n_dofs), fixed, values[:-1])
    with pytest.raises(ValueError, match="repeated"):
        newton_solve(residual, np.zeros(n_dofs), np.r_[fixed, fixed[:1]], np.r_[values, 0.0])


def _guarded(residual, free, limit, calls):
    """The punch problem's residual, not a number wherever a free dof moves by more than
    ``limit`` mm (as contact geometry torn apart by a wild trial returns NaN); ``calls``
    counts the evaluations it spoiled."""

    def wrapped(u):
        r, k, aux = residual(u)
        if np.abs(u[free]).max() > limit:
            calls.append(1)
            r = np.full_like(r, np.nan)
        return r, k, aux

    return wrapped


def test_line_search_rejects_a_trial_that_is_not_finite():
    """A trial whose residual is NaN is rejected like an inverted element: the line search
    halves the step, and Newton reaches the solution of the unguarded problem (to 1e-9 mm)
    when the guard (free dofs beyond 1.01 times their converged largest displacement) spoils
    some trials on the way; a guard that every trial trips (beyond a tenth of it) ends in
    NewtonConvergenceError saying so, not in a solve of a NaN system, as does a start point
    the guard spoils."""
    residual, n_dofs, fixed, values = punch_problem(0.01)
    free = np.setdiff1d(np.arange(n_dofs), fixed)
    plain = newton_solve(residual, np.zeros(n_dofs), fixed, values, residual_tolerance=1e-10)
    largest = np.abs(plain.displacement[free]).max()
    spoiled = []
    guarded = newton_solve(
        _guarded(residual, free, 1.01 * largest, spoiled), np.zeros(n_dofs), fixed, values,
        residual_tolerance=1e-10,
    )  # fmt: skip
    assert spoiled
    assert np.abs(guarded.displacement - plain.displacement).max() < 1e-9
    with pytest.raises(NewtonConvergenceError, match="not finite at every line-search trial"):
        newton_solve(_guarded(residual, free, 0.1 * largest, []), np.zeros(n_dofs), fixed, values)
    start = np.zeros(n_dofs)
    start[free] = largest  # a predictor beyond the guard
    with pytest.raises(NewtonConvergenceError, match="not finite at the start point"):
        newton_solve(_guarded(residual, free, 0.1 * largest, []), start, fixed, values)


def test_step_limit_bounds_every_step_and_keeps_the_solution():
    """With ``step_limit`` no iteration moves a dof by more than the limit (checked on every
    evaluated point, to round-off), and Newton still reaches the solution of the unlimited
    problem (to 1e-9 mm): the limit shortens steps, it does not change the equations. The
    block is pressed by 0.01 mm of prescribed punch travel, so a limit of a fifth of the
    largest converged displacement must cut the first steps. (It took 9 iterations here
    against the unlimited 11: the elastoplastic block's first full step overshoots.)"""
    residual, n_dofs, fixed, values = punch_problem(0.01)
    free = np.setdiff1d(np.arange(n_dofs), fixed)
    plain = newton_solve(residual, np.zeros(n_dofs), fixed, values, residual_tolerance=1e-10)
    limit = 0.2 * np.abs(plain.displacement[free]).max()
    points = []

    def recorded(u):
        points.append(u[free].copy())
        return residual(u)

    limited = newton_solve(
        recorded, np.zeros(n_dofs), fixed, values, residual_tolerance=1e-10, step_limit=limit
    )
    steps = [np.abs(b - a).max() for a, b in itertools.pairwise(points)]
    assert max(steps) <= limit * (1.0 + 1e-12)
    assert max(steps) > 0.99 * limit  # the limit was reached, so this checks something
    assert np.abs(limited.displacement - plain.displacement).max() < 1e-9
