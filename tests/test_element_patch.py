"""Patch tests (small and finite strain) and hourglass behaviour of both quad elements."""

import numpy as np
import pytest

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.element import OnePointState, QuadState, fbar_quad_forces, onepoint_quad_forces
from mpfem.material.laws import LinearHardening
from mpfem.solver import newton_solve

DT = 1e-3
LAW = LinearHardening(
    youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=250.0, hardening_modulus=1000.0
)
# MacNeal & Harder (1985) five-element patch, 0.24 x 0.12 mm; nodes 4..7 are interior.
PATCH_NODES = np.array(
    [
        [0.0, 0.0],
        [0.24, 0.0],
        [0.24, 0.12],
        [0.0, 0.12],
        [0.04, 0.02],
        [0.18, 0.03],
        [0.16, 0.08],
        [0.08, 0.08],
    ]
)
PATCH_ELEMENTS = np.array([[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7], [4, 5, 6, 7]])
INTERIOR = [4, 5, 6, 7]
SMALL = np.array([[1.0 + 1e-4, 0.5e-4], [0.2e-4, 1.0 - 0.7e-4]])  # elastic, |strain| ~ 1e-4
LARGE = np.array([[1.3, 0.4], [-0.1, 0.8]])  # det 1.08, strain ~ 30%: plastic


def params(m):
    """The same linear-hardening law (E 200 GPa, sigma_y 250 MPa) for m elements."""
    return np.tile(LAW.pack(), (m, 1))


def stress_roundoff(gradient):
    """Relative round-off of a homogeneous stress.

    100 machine epsilons on the coordinates, amplified by |x| / |u| ~ 1 / |F - I| at small
    strain (2.2e-10 for SMALL); never below 1e-12, ten times the relative stop (1e-13 on
    dgamma) of the material kernel's return-mapping iteration.
    """
    strain = np.abs(gradient - np.eye(2)).max()
    return max(1e-12, 100 * np.finfo(float).eps / strain)


def force_scale(stress):
    """Typical nodal force: |sigma| max times the patch size 0.12 mm (N per mm thickness)."""
    return np.abs(stress).max() * 0.12


@pytest.mark.parametrize("fbar", [True, False])
@pytest.mark.parametrize("gradient", [SMALL, LARGE], ids=["small", "large"])
def test_quad_patch_homogeneous(fbar, gradient):
    """x = F X on the distorted patch: uniform stress and zero interior force (round-off).

    A linear field is in the Q4 space, so every Gauss point sees the same f (and j0 = j, so
    F-bar changes nothing): stress equal to round-off (stress_roundoff: 2.2e-10 relative for
    strain 1e-4, 1e-12 for 30%), interior |f| / force < 1e-10 (the issue's figure).
    """
    nodes = PATCH_NODES @ gradient.T
    m = PATCH_ELEMENTS.shape[0]
    result = fbar_quad_forces(
        nodes, PATCH_NODES, PATCH_ELEMENTS, params(m), QuadState.initial(m), DT, False, fbar
    )
    stress = result.stress.reshape(-1, 4)
    assert np.abs(stress - stress[0]).max() <= stress_roundoff(gradient) * np.abs(stress).max()
    f_int = np.zeros((nodes.shape[0], 2))
    np.add.at(f_int, PATCH_ELEMENTS, result.internal_force.reshape(m, 4, 2))
    assert np.abs(f_int[INTERIOR]).max() < 1e-10 * force_scale(stress)
    plastic = result.state.equivalent_plastic_strain
    assert (plastic > 0).all() if gradient is LARGE else (plastic == 0).all()


@pytest.mark.parametrize("gradient", [SMALL, LARGE], ids=["small", "large"])
def test_onepoint_patch_homogeneous(gradient):
    """Same patch test for the one-point quad: uniform stress (to stress_roundoff), zero
    hourglass force and zero interior force (1e-10 of the typical force, round-off)."""
    nodes = PATCH_NODES @ gradient.T
    m = PATCH_ELEMENTS.shape[0]
    f_int, stress, state = onepoint_quad_forces(
        nodes, PATCH_NODES, PATCH_ELEMENTS, params(m), OnePointState.initial(m), DT, 0.1
    )
    assert np.abs(stress - stress[0]).max() <= stress_roundoff(gradient) * np.abs(stress).max()
    assert np.abs(f_int[INTERIOR]).max() < 1e-10 * force_scale(stress)
    assert np.abs(state.hourglass_force).max() < 1e-10 * force_scale(stress)


@pytest.mark.parametrize("fbar", [True, False])
def test_patch_solved_by_newton(fbar):
    """Boundary nodes on x = F X (30% strain, plastic), interior free from the wrong place:
    Newton recovers the linear field at the interior nodes to 1e-10 mm (round-off of the solve
    on a 0.24 mm patch with residual tolerance 1e-12)."""
    m = PATCH_ELEMENTS.shape[0]
    exact = PATCH_NODES @ LARGE.T - PATCH_NODES
    boundary = np.array([0, 1, 2, 3])
    dofs = np.column_stack([2 * boundary, 2 * boundary + 1]).ravel()
    pattern = sparsity_pattern(PATCH_ELEMENTS, 8)
    state = QuadState.initial(m)

    def residual(u):
        x = PATCH_NODES + u.reshape(-1, 2)
        return internal_force_and_tangent(
            x, PATCH_NODES, PATCH_ELEMENTS, params(m), state, DT, pattern, fbar
        )

    start = exact.ravel() * 0.5
    solution = newton_solve(residual, start, dofs, exact.ravel()[dofs], residual_tolerance=1e-12)
    assert np.abs(solution.displacement - exact.ravel()).max() < 1e-10


def hourglass_mode(nodes):
    """Nodal x-displacements h = [1, -1, 1, -1] times 1e-3 mm (the Q4 hourglass pattern)."""
    u = np.zeros_like(nodes)
    u[:, 0] = 1e-3 * np.array([1.0, -1.0, 1.0, -1.0])
    return u


def test_hourglass_energy():
    """One-point quad: hourglass work > 0 for the hourglass mode (and restoring force), = 0 for a
    rigid motion (30 degree rotation + translation) and a linear field (to round-off 1e-12 of the
    hourglass value).

    The hourglass shape vector is orthogonal to linear fields by construction (Flanagan &
    Belytschko 1981), so the zero cases hold to round-off.
    """
    nodes_n = np.array([[0.0, 0.0], [1.0, 0.1], [1.1, 0.9], [0.1, 1.2]])
    elements = np.array([[0, 1, 2, 3]])
    angle = np.deg2rad(30.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    fields = {
        "hourglass": nodes_n + hourglass_mode(nodes_n),
        "rigid": nodes_n @ rotation.T + [0.3, -0.2],
        "linear": nodes_n @ SMALL.T,
    }
    work = {}
    for name, nodes in fields.items():
        f_int, _, state = onepoint_quad_forces(
            nodes, nodes_n, elements, params(1), OnePointState.initial(1), DT, 0.1
        )
        work[name] = state.hourglass_work[0]
        if name == "hourglass":
            # internal force opposes the hourglass displacement: positive work f . u
            assert float(np.sum(f_int * hourglass_mode(nodes_n))) > 0
    assert work["hourglass"] > 0
    assert abs(work["rigid"]) <= 1e-12 * work["hourglass"]
    assert abs(work["linear"]) <= 1e-12 * work["hourglass"]
