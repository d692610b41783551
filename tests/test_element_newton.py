"""Newton–Raphson with the consistent F-bar tangent: quadratic convergence, error reporting."""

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
