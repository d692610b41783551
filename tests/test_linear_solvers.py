"""The direct solvers of the implicit increments (mpfem.compaction.increment).

regular_direct_solve (backward Euler's tangents, made regular by the inertia M / dt^2) uses
another ordering than scipy's default: it must give the same solution as scipy's spsolve, to
the round-off of a well-conditioned system, and a NaN answer (which Newton reports as a singular
tangent of the attempt) where the matrix is singular, as direct_solve raises
SingularTangentError for the quasi-static path.
"""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mpfem.compaction.increment import SingularTangentError, direct_solve, regular_direct_solve


def _tangent(n=400, seed=3):
    """A sparse, non-symmetric, diagonally heavy matrix like an FE tangent with friction and
    inertia: a 2D 5-point Laplacian (SPD) plus a 10% non-symmetric part and a mass diagonal."""
    side = int(np.sqrt(n))
    lap = sp.diags([4.0, -1.0, -1.0, -1.0, -1.0], [0, 1, -1, side, -side], shape=(n, n))
    rng = np.random.default_rng(seed)
    skew = sp.random(n, n, density=4.0 / n, random_state=rng) * 0.1
    return (lap + skew + sp.eye(n) * 0.5).tocsc(), rng.standard_normal(n)


def test_regular_solve_equals_scipys_default():
    """Same solution as spsolve (COLAMD) to 1e-12 relative, residual below 1e-12."""
    matrix, rhs = _tangent()
    x = regular_direct_solve(matrix, rhs)
    reference = spla.spsolve(matrix, rhs)
    np.testing.assert_allclose(x, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    assert np.linalg.norm(matrix @ x - rhs) < 1e-12 * np.linalg.norm(rhs)


def test_singular_matrix_gives_nan_or_the_named_error():
    """A matrix with a zero row and column (a dof that nothing holds): the regular solve
    returns NaN; the quasi-static path's solve raises SingularTangentError."""
    matrix, rhs = _tangent()
    matrix = matrix.tolil()
    matrix[5, :] = 0.0
    matrix[:, 5] = 0.0
    matrix = matrix.tocsc()
    assert np.all(np.isnan(regular_direct_solve(matrix, rhs)))
    with pytest.raises(SingularTangentError):
        direct_solve(matrix, rhs)
