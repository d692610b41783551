"""Consistent tangent of the F-bar and plain Q4 elements against central finite differences."""

import numpy as np
import pytest
from element_twin import fbar_quad_twin

from mpfem.element import QuadState, fbar_quad_forces
from mpfem.material.laws import LinearHardening, PowerLaw

DT = 1e-3
TANGENT_LAWS = {
    "linear": LinearHardening(
        youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=250.0, hardening_modulus=1000.0
    ),
    "power": PowerLaw(
        youngs_modulus=128e3,
        poisson_ratio=0.33,
        strength_coefficient=575.3,
        hardening_exponent=0.237,
    ),
}


def distorted_rotated_element():
    """A distorted element at t_n and its current position after a 40 degree rotation + strain."""
    rng = np.random.default_rng(7)
    nodes_n = np.array([[0.0, 0.0], [1.1, 0.1], [1.2, 0.9], [-0.1, 1.0]])
    angle = np.deg2rad(40.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    stretch = np.array([[1.05, 0.08], [-0.03, 0.93]])
    nodes = nodes_n @ (rotation @ stretch).T + 0.02 * rng.standard_normal((4, 2))
    return nodes, nodes_n, np.array([[0, 1, 2, 3]])


def plastic_state():
    """A pre-strained state: elastic strain ~1e-3 and ebar = 0.05 at every Gauss point."""
    state = QuadState.initial(1)
    state.elastic_left_cauchy_green[:] = [1.002, 0.997, 1.0, 0.001]
    state.equivalent_plastic_strain[:] = 0.05
    return state


def finite_difference_stiffness(nodes, function, step):
    """Central differences of function(nodes) (8,) with respect to the 8 nodal coordinates."""
    columns = []
    for c in range(8):
        plus = nodes.copy()
        minus = nodes.copy()
        plus.ravel()[c] += step
        minus.ravel()[c] -= step
        columns.append((function(plus) - function(minus)) / (2 * step))
    return np.column_stack(columns)


@pytest.mark.parametrize("law", ["linear", "power"])
@pytest.mark.parametrize("fbar", [True, False])
def test_tangent_matches_finite_differences(law, fbar):
    """K = d f_int / d x to 1e-6 relative (max entry), plastic at all Gauss points.

    Distorted element, 40 degree rotation, ~7% strain in one increment. Step 1e-6 mm on a 1 mm
    element: truncation O(h^2) ~ 1e-12 and cancellation ~ 1e-16 / 1e-6 = 1e-10, so an exact
    tangent gives ~1e-9; 1e-6 (the issue's figure) still exposes any missing term (>= 1e-3).
    """
    nodes, nodes_n, elements = distorted_rotated_element()
    params = TANGENT_LAWS[law].pack()[None, :]
    state = plastic_state()
    result = fbar_quad_forces(nodes, nodes_n, elements, params, state, DT, True, fbar)
    assert np.all(result.state.equivalent_plastic_strain > state.equivalent_plastic_strain)

    def force(x):
        return fbar_quad_forces(x, nodes_n, elements, params, state, DT, False, fbar)

    numeric = finite_difference_stiffness(nodes, lambda x: force(x).internal_force[0], 1e-6)
    error = np.abs(result.stiffness[0] - numeric).max() / np.abs(numeric).max()
    assert error < 1e-6


def test_plane_strain_fbar_factor_is_one_half():
    """The F-bar term q = (1/2) a:(I x I) - c sigma x I needs c = 1 - 1/d = 1/2 in plane strain.

    With c = 1/2 the twin tangent matches finite differences to 1e-6; with c = 1 (the 3D-style
    guess 2/d) it is off by 4.3e-3 relative here (stress ~4.4e3 MPa against moduli ~1e5 MPa,
    so the wrong term is sigma / (2 a) ~ 1e-2 of K): the threshold 1e-4 sits between the two.
    """
    nodes, nodes_n, elements = distorted_rotated_element()
    params = TANGENT_LAWS["power"].pack()
    state = plastic_state()
    xn = nodes_n[elements[0]]
    be_n = state.elastic_left_cauchy_green[0]
    ebar_n = state.equivalent_plastic_strain[0]

    def force(x):
        return fbar_quad_twin(x, xn, params, be_n, ebar_n, DT, True)[0]

    numeric = finite_difference_stiffness(nodes, force, 1e-6)
    scale = np.abs(numeric).max()
    right = fbar_quad_twin(nodes, xn, params, be_n, ebar_n, DT, True, 0.5)[1]
    wrong = fbar_quad_twin(nodes, xn, params, be_n, ebar_n, DT, True, 1.0)[1]
    assert np.abs(right - numeric).max() / scale < 1e-6
    assert np.abs(wrong - numeric).max() / scale > 1e-4
