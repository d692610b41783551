"""Consistent contact tangent against central finite differences of the contact forces."""

import numpy as np
import pytest

from mpfem.contact import (
    ArctanCoulomb,
    ContactSettings,
    ContactState,
    Frictionless,
    PenaltyCoulomb,
    contact_boundary,
    contact_forces,
    die_planes,
)
from mpfem.material import LinearHardening
from mpfem.mesh import mesh_packing
from packings.model import Die, Packing

LAW = LinearHardening(
    youngs_modulus=1000.0, poisson_ratio=0.3, yield_stress=1e6, hardening_modulus=0.0
)
DT = 0.01


def pressed_pair(slide):
    """Two discs (R = 0.5 mm, 20 boundary nodes) whose polygons overlap by ~0.02 mm, ~0.004 mm
    into the floor and the side walls, nodes jittered by 2e-4 mm; between t_n and now the right
    disc slid up by ``slide`` mm and the left one down, so every contact slips."""
    packing = Packing(Die(1.96, 1.0), [[0.5, 0.5], [1.46, 0.5]], [0.5, 0.5], ["p", "p"])
    mesh = mesh_packing(packing, fineness=10)
    boundary = contact_boundary(mesh, {"p": LAW})
    rng = np.random.default_rng(3)
    x = mesh.nodes + 2e-4 * rng.standard_normal(mesh.nodes.shape) - [0.0, 0.01]
    x[:, 0] -= np.where(mesh.node_body == 0, 0.01, 0.0)
    x_n = x.copy()
    x_n[:, 1] -= np.where(mesh.node_body == 1, slide, -slide)
    return boundary, x, x_n, die_planes(1.95, 2.0)


def finite_difference_check(boundary, x, x_n, planes, settings, state):
    """Largest |K - K_fd| / max |K| over the columns the tangent touches."""
    result = contact_forces(boundary, x, x_n, planes, settings, state, DT)
    k = result.stiffness_matrix().toarray()
    step = 1e-7
    worst = 0.0
    for dof in np.unique(result.cols):
        plus, minus = x.copy().ravel(), x.copy().ravel()
        plus[dof] += step
        minus[dof] -= step
        f_plus = contact_forces(boundary, plus.reshape(-1, 2), x_n, planes, settings, state, DT)
        f_minus = contact_forces(boundary, minus.reshape(-1, 2), x_n, planes, settings, state, DT)
        column = -(f_plus.force.ravel() - f_minus.force.ravel()) / (2 * step)
        worst = max(worst, np.abs(column - k[:, dof]).max())
    return result, worst / np.abs(k).max()


@pytest.mark.parametrize("surface", ["smooth", "faceted"])
@pytest.mark.parametrize(
    "friction",
    [Frictionless(), ArctanCoulomb(0.3, sliding_velocity=0.05), PenaltyCoulomb(0.3)],
    ids=["frictionless", "arctan", "penalty-slip"],
)
def test_tangent_matches_finite_differences(friction, surface):
    """Body-body contact (two-pass; smooth: Gauss points on the slave's Catmull-Rom curve
    against the master's, the default; faceted: node-to-segment with averaged normals) and
    node-to-plane contacts with friction, through contact_forces: the complex-step tangent
    (stiffness_matrix) equals central differences of the force (step 1e-7 mm) to 1e-6 of its
    largest entry. Central differences carry an O(step^2 f''') truncation (~1e-9 relative
    here) and a round-off 1e-16 |f| / step (~1e-9), so 1e-6 leaves margin only for a wrong
    linearisation."""
    boundary, x, x_n, planes = pressed_pair(slide=0.01)
    settings = ContactSettings(particle_friction=friction, plane_friction=friction, surface=surface)
    state = ContactState.initial(boundary.n_segments, len(planes))
    result, error = finite_difference_check(boundary, x, x_n, planes, settings, state)
    assert np.count_nonzero(result.body_master >= 0) >= 4
    assert np.count_nonzero(result.plane_pressure > 0) >= 4
    if isinstance(friction, PenaltyCoulomb):
        active = result.body_pressure > 0
        # every particle contact is on the slip branch |t_T| = mu p
        np.testing.assert_allclose(
            np.abs(result.body_traction[active]), 0.3 * result.body_pressure[active], rtol=1e-12
        )
    assert error < 1e-6


def test_tangent_penalty_stick():
    """Penalty friction on the stick branch (slip 1e-6 mm, |t_T| < mu p at every contact;
    default smooth body contact): complex-step tangent against central differences to 1e-6 (as
    above)."""
    boundary, x, x_n, planes = pressed_pair(slide=1e-6)
    friction = PenaltyCoulomb(0.3)
    settings = ContactSettings(particle_friction=friction, plane_friction=friction)
    state = ContactState.initial(boundary.n_segments, len(planes))
    result, error = finite_difference_check(boundary, x, x_n, planes, settings, state)
    active = result.body_pressure > 0
    assert np.all(np.abs(result.body_traction[active]) < 0.3 * result.body_pressure[active])
    assert np.any(np.abs(result.body_traction[active]) > 0)
    assert error < 1e-6
