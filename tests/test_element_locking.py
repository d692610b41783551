"""Locking: plastic plane-strain compression and punch indentation with the implicit quads."""

import numpy as np
import pytest
from element_twin import block_mesh

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.element import QuadState
from mpfem.material.laws import PerfectlyPlastic, PowerLaw
from mpfem.solver import newton_solve

DT = 1e-3
# paper cu-release-2d
COPPER = PowerLaw(
    youngs_modulus=128e3, poisson_ratio=0.33, strength_coefficient=575.3, hardening_exponent=0.237
)


def quasi_static_path(nodes, elements, params, fixed, values_of_step, steps, fbar):
    """Run `steps` Newton increments (updated Lagrangian, previous increment as predictor).

    values_of_step(k) gives the prescribed values of increment k (1..steps). Yields the nodes
    at t_n+1, the internal force vector (reactions on fixed dofs) and the Newton result.
    """
    m = elements.shape[0]
    pattern = sparsity_pattern(elements, nodes.shape[0])
    state = QuadState.initial(m)
    nodes_n = nodes.copy()
    u = np.zeros(nodes.size)
    increment = np.zeros(nodes.size)
    for k in range(1, steps + 1):

        def residual(trial, state=state, nodes_n=nodes_n):
            return internal_force_and_tangent(
                nodes + trial.reshape(-1, 2), nodes_n, elements, params, state, DT, pattern, fbar
            )

        solution = newton_solve(residual, u + increment, fixed, values_of_step(k), step=k)
        increment = solution.displacement - u
        u = solution.displacement
        state = solution.auxiliary.state
        nodes_n = nodes + u.reshape(-1, 2)
        f_int = np.bincount(
            pattern.dofs.ravel(), solution.auxiliary.internal_force.ravel(), minlength=nodes.size
        )
        yield nodes_n, f_int, solution


@pytest.mark.parametrize("distortion", [0.0, 0.3], ids=["regular", "distorted"])
@pytest.mark.parametrize("fbar", [True, False], ids=["fbar", "q4"])
def test_plane_strain_compression_follows_flow_curve(fbar, distortion):
    """10x10 block, frictionless platens, 50% height reduction in 50 increments (Cu power law).

    Platen force = (2/sqrt3) sigma_y(ebar) x current width within 1% for h <= 0.7 h0, with
    ebar = (2/sqrt3) ln(h0/h) (rigid-plastic homogeneous plane strain). The elastic part of the
    strain (~5e-3) shifts sigma_y by n 5e-3 / ebar <= 0.3% there, so 1% is the issue's figure
    with margin for it. The solution is homogeneous and a linear field is in the Q4 space, so
    the plain Q4 must pass too: homogeneous compression cannot reveal locking (see the punch).
    """
    nodes, elements = block_mesh(10, 10, 1.0, 1.0, distortion, seed=1)
    params = np.tile(COPPER.pack(), (elements.shape[0], 1))
    bottom = np.flatnonzero(np.isclose(nodes[:, 1], 0.0))
    top = np.flatnonzero(np.isclose(nodes[:, 1], 1.0))
    left = np.flatnonzero(np.isclose(nodes[:, 0], 0.0))
    fixed = np.concatenate([2 * left, 2 * bottom + 1, 2 * top + 1])
    steps = 50

    def values(k):
        return np.concatenate(
            [np.zeros(left.size + bottom.size), np.full(top.size, -0.5 * k / steps)]
        )

    checked = 0
    for x, f_int, _ in quasi_static_path(nodes, elements, params, fixed, values, steps, fbar):
        height = x[top[0], 1]
        if height > 0.7:
            continue
        width = x[:, 0].max() - x[:, 0].min()
        ebar = 2 / np.sqrt(3) * np.log(1.0 / height)
        expected = 2 / np.sqrt(3) * COPPER.flow_stress(ebar) * width
        assert -f_int[2 * top + 1].sum() == pytest.approx(expected, rel=0.01)
        checked += 1
    assert checked == 21


def punch_pressures(fbar, steps=20):
    """Smooth rigid punch (half-width 1 mm, symmetric half model 3 x 2 mm, 12x8 elements),
    perfectly plastic; mean punch pressure (MPa) after each 4 um increment."""
    nodes, elements = block_mesh(12, 8, 3.0, 2.0)
    law = PerfectlyPlastic(youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=200.0)
    params = np.tile(law.pack(), (elements.shape[0], 1))
    punch = np.flatnonzero(np.isclose(nodes[:, 1], 2.0) & (nodes[:, 0] <= 1.0 + 1e-9))
    bottom = np.flatnonzero(np.isclose(nodes[:, 1], 0.0))
    left = np.flatnonzero(np.isclose(nodes[:, 0], 0.0))
    fixed = np.concatenate([2 * left, 2 * bottom + 1, 2 * punch + 1])

    def values(k):
        return np.concatenate([np.zeros(left.size + bottom.size), np.full(punch.size, -0.004 * k)])

    path = quasi_static_path(nodes, elements, params, fixed, values, steps, fbar)
    return np.array([-f_int[2 * punch + 1].sum() / 1.0 for _, f_int, _ in path])


def test_punch_fbar_reaches_limit_load_q4_locks():
    """Perfect plasticity has a limit load; the locking Q4 does not reach one.

    Between 40 um and 80 um indentation (both well past first yield), geometry change can
    raise the pressure by at most ~ the indentation change over the punch half-width, 4%.
    F-bar must stay below that (observed 0.75%); plain Q4 must exceed it (observed 9.5%: the
    incompressibility constraint locks). Informative comparison, asserted both ways.
    """
    rise_fbar = punch_pressures(True)[[9, 19]]
    rise_q4 = punch_pressures(False)[[9, 19]]
    assert rise_fbar[1] / rise_fbar[0] - 1.0 < 0.04
    assert rise_q4[1] / rise_q4[0] - 1.0 > 0.04
