"""The linear solvers of the implicit increments (mpfem.compaction.increment).

regular_direct_solve (backward Euler's tangents, made regular by the inertia M / dt^2) uses
another ordering than scipy's default: it must give the same solution as scipy's spsolve, to
the round-off of a well-conditioned system, and a NaN answer (which Newton reports as a singular
tangent of the attempt) where the matrix is singular, as direct_solve raises
SingularTangentError for the quasi-static path. The Krylov path's near-nullspace must be the
exact nullspace of an elastic body's stiffness (an independent scikit-fem assembly), its solve
must reach its tolerance, and the automatic choice must follow the largest body.
"""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import skfem
from skfem.models.elasticity import lame_parameters, linear_elasticity

from mpfem.compaction.increment import (
    KRYLOV_BODY_DOFS,
    SingularTangentError,
    direct_solve,
    krylov_solver,
    linear_solver_for,
    regular_direct_solve,
    rigid_body_modes,
)
from mpfem.scene import ImplicitOptions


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


def _elastic_stiffness(dim: int):
    """scikit-fem's small-strain stiffness of a unit square (4 x 4 Q4) or cube (2^3 Hex8), E =
    1, nu = 0.3, and its nodes; dofs interleaved (x0, y0, (z0,) x1, ...) as ours."""
    if dim == 2:
        mesh, element = skfem.MeshQuad().refined(2), skfem.ElementQuad1()
    else:
        mesh, element = skfem.MeshHex().refined(1), skfem.ElementHex1()
    basis = skfem.Basis(mesh, skfem.ElementVector(element))
    assert np.array_equal(basis.nodal_dofs.T.ravel(), np.arange(basis.N))  # interleaved
    return skfem.asm(linear_elasticity(*lame_parameters(1.0, 0.3)), basis), mesh.p.T


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_body_modes_are_the_nullspace_of_an_elastic_body(dim):
    """K B = 0 for the 3 (2D) or 6 (3D) rigid-body modes of a free elastic body, to 1e-12 of
    |K| |B| (round-off: the modes are exact in the linear elements' span), and B has full rank."""
    stiffness, nodes = _elastic_stiffness(dim)
    modes = rigid_body_modes(nodes)
    assert modes.shape == (nodes.size, 3 if dim == 2 else 6)
    assert np.linalg.matrix_rank(modes) == modes.shape[1]
    scale = spla.norm(stiffness) * np.linalg.norm(modes)
    assert np.linalg.norm(stiffness @ modes) < 1e-12 * scale


def test_krylov_solve_reaches_its_tolerance_and_the_direct_answer():
    """AMG-GMRES with the rigid-body modes on an elastic body with a backward-Euler mass
    diagonal (M / dt^2 = 1e-3 of the stiffness diagonal, as the automatic mass scaling gives):
    residual <= the tolerance 1e-10 (GMRES's own criterion), and the direct solution within the
    bound cond(K) x relative residual that any solution with that residual meets."""
    stiffness, nodes = _elastic_stiffness(2)
    matrix = (stiffness + 1e-3 * sp.diags(stiffness.diagonal())).tocsc()
    rhs = np.random.default_rng(5).standard_normal(matrix.shape[0])
    x = krylov_solver(1e-10, rigid_body_modes(nodes))(matrix, rhs)
    residual = np.linalg.norm(matrix @ x - rhs) / np.linalg.norm(rhs)
    assert residual <= 1e-10
    reference = spla.spsolve(matrix, rhs)
    bound = np.linalg.cond(matrix.toarray()) * residual
    assert np.linalg.norm(x - reference) <= bound * np.linalg.norm(reference)


class _Mesh:
    def __init__(self, body_nodes, dim=2):
        self.body_node_start = np.concatenate([[0], np.cumsum(body_nodes)])
        self.nodes = np.zeros((int(sum(body_nodes)), dim))


class _Model:
    def __init__(self, body_nodes, dim=2):
        self.mesh = _Mesh(body_nodes, dim)


def test_auto_takes_direct_for_particles_and_krylov_for_one_large_body():
    """'auto': direct for any number of bodies each at most KRYLOV_BODY_DOFS dofs (the
    multi-particle tangent factors about as the largest body), krylov once one body holds
    more; an explicit choice is kept."""
    auto = ImplicitOptions()
    assert auto.linear_solver == "auto"
    per_body = KRYLOV_BODY_DOFS // 2  # nodes of a 2D body at exactly the limit
    assert linear_solver_for(_Model([per_body] * 1000), auto) == "direct"
    assert linear_solver_for(_Model([per_body + 1]), auto) == "krylov"
    assert linear_solver_for(_Model([KRYLOV_BODY_DOFS // 3 + 1], dim=3), auto) == "krylov"
    chosen = ImplicitOptions(linear_solver="direct")
    assert linear_solver_for(_Model([per_body + 1]), chosen) == "direct"
