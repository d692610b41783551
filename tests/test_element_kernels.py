"""Element numba kernels against their NumPy twins (tests/element_twin.py), and input checks."""

import numpy as np
import pytest
from element_twin import fbar_quad_twin, onepoint_quad_twin

from mpfem.element import (
    ElementInversionError,
    OnePointState,
    QuadState,
    fbar_quad_forces,
    onepoint_quad_forces,
)
from mpfem.material.laws import LinearHardening, PowerLaw

# Twin and kernel evaluate the same formulas in a different order: round-off ~1e-13 relative to
# the largest entry; 1e-10 leaves margin while catching any wrong term (those are O(1)).
TOLERANCE = 1e-10
DT = 1e-3


def random_elements(m, seed):
    """m disconnected distorted, rotated, strained elements with random elastic-plastic states."""
    rng = np.random.default_rng(seed)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    nodes_n = np.empty((4 * m, 2))
    nodes = np.empty((4 * m, 2))
    for e in range(m):
        xn = 0.1 * (square + 0.2 * rng.uniform(-1, 1, (4, 2))) + rng.uniform(-1, 1, 2)
        angle = rng.uniform(-np.pi, np.pi)
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        stretch = np.eye(2) + 0.05 * rng.uniform(-1, 1, (2, 2))
        x = xn @ (rotation @ stretch).T + 0.003 * rng.uniform(-1, 1, (4, 2))
        nodes_n[4 * e : 4 * e + 4] = xn
        nodes[4 * e : 4 * e + 4] = x
    elements = np.arange(4 * m).reshape(m, 4)
    laws = [
        LinearHardening(
            youngs_modulus=110e3, poisson_ratio=0.3, yield_stress=300.0, hardening_modulus=2000.0
        ),
        PowerLaw(
            youngs_modulus=128e3,
            poisson_ratio=0.33,
            strength_coefficient=575.3,
            hardening_exponent=0.237,
        ),
    ]
    params = np.array([laws[e % 2].pack() for e in range(m)])
    return rng, nodes, nodes_n, elements, params


def random_be(rng, shape):
    """Elastic left Cauchy-Green states near identity (elastic strains ~3e-3), det > 0."""
    be = np.empty((*shape, 4))
    be[..., 0] = 1.0 + 0.006 * rng.uniform(-1, 1, shape)
    be[..., 1] = 1.0 + 0.006 * rng.uniform(-1, 1, shape)
    be[..., 2] = 1.0 + 0.006 * rng.uniform(-1, 1, shape)
    be[..., 3] = 0.003 * rng.uniform(-1, 1, shape)
    return be


@pytest.mark.parametrize("fbar", [True, False])
def test_fbar_kernel_matches_twin(fbar):
    """F-bar / plain Q4 kernel = NumPy twin for 40 random elements and states, to 1e-10 rel."""
    m = 40
    rng, nodes, nodes_n, elements, params = random_elements(m, seed=3)
    state = QuadState(random_be(rng, (m, 4)), rng.uniform(0, 0.3, (m, 4)))
    result = fbar_quad_forces(nodes, nodes_n, elements, params, state, DT, True, fbar)
    for e in range(m):
        f, k, sigma, be, ebar = fbar_quad_twin(
            nodes[elements[e]],
            nodes_n[elements[e]],
            params[e],
            state.elastic_left_cauchy_green[e],
            state.equivalent_plastic_strain[e],
            DT,
            fbar,
        )
        scale_f = np.abs(f).max()
        assert np.abs(result.internal_force[e] - f).max() <= TOLERANCE * scale_f
        assert np.abs(result.stiffness[e] - k).max() <= TOLERANCE * np.abs(k).max()
        assert np.abs(result.stress[e] - sigma).max() <= TOLERANCE * np.abs(sigma).max()
        assert np.abs(result.state.elastic_left_cauchy_green[e] - be).max() <= TOLERANCE
        assert np.abs(result.state.equivalent_plastic_strain[e] - ebar).max() <= TOLERANCE
    assert result.state.equivalent_plastic_strain.max() > state.equivalent_plastic_strain.max()


def test_onepoint_kernel_matches_twin():
    """One-point kernel (forces, stress, state, hourglass force and work) = twin to 1e-10 rel."""
    m = 40
    rng, nodes, nodes_n, elements, params = random_elements(m, seed=4)
    state = OnePointState(
        random_be(rng, (m,)),
        rng.uniform(0, 0.3, m),
        rng.uniform(-5, 5, (m, 2)),
        rng.uniform(0, 1, m),
    )
    alpha = 0.1
    f_int, sigma, new = onepoint_quad_forces(nodes, nodes_n, elements, params, state, DT, alpha)
    for e in range(m):
        forces, s, be, ebar, q, work = onepoint_quad_twin(
            nodes[elements[e]],
            nodes_n[elements[e]],
            params[e],
            state.elastic_left_cauchy_green[e],
            state.equivalent_plastic_strain[e],
            state.hourglass_force[e],
            state.hourglass_work[e],
            DT,
            alpha,
        )
        assert np.abs(f_int[elements[e]] - forces).max() <= TOLERANCE * np.abs(forces).max()
        assert np.abs(sigma[e] - s).max() <= TOLERANCE * np.abs(s).max()
        assert np.abs(new.elastic_left_cauchy_green[e] - be).max() <= TOLERANCE
        assert abs(new.equivalent_plastic_strain[e] - ebar) <= TOLERANCE
        assert np.abs(new.hourglass_force[e] - q).max() <= TOLERANCE * np.abs(q).max()
        assert abs(new.hourglass_work[e] - work) <= TOLERANCE * abs(work)


def test_inverted_element_names_the_element():
    """A clockwise (inverted) element raises ElementInversionError naming it, for both kernels."""
    m = 5
    _, nodes, nodes_n, elements, params = random_elements(m, seed=5)
    elements[3] = elements[3, ::-1]
    with pytest.raises(ElementInversionError, match="element 3 "):
        fbar_quad_forces(nodes, nodes_n, elements, params, QuadState.initial(m), DT)
    with pytest.raises(ElementInversionError, match="element 3 "):
        onepoint_quad_forces(nodes, nodes_n, elements, params, OnePointState.initial(m), DT)


def test_bad_input_is_a_value_error():
    """Wrong shapes, node numbers and time steps raise ValueError with the argument's name."""
    m = 2
    _, nodes, nodes_n, elements, params = random_elements(m, seed=6)
    state = QuadState.initial(m)
    with pytest.raises(ValueError, match="params"):
        fbar_quad_forces(nodes, nodes_n, elements, params[:1], state, DT)
    with pytest.raises(ValueError, match="outside"):
        fbar_quad_forces(nodes, nodes_n, elements + 100, params, state, DT)
    with pytest.raises(ValueError, match="dt"):
        fbar_quad_forces(nodes, nodes_n, elements, params, state, 0.0)
    with pytest.raises(ValueError, match="nodes_n"):
        onepoint_quad_forces(nodes, nodes_n[:3], elements, params, OnePointState.initial(m), DT)
