"""Two equal elastic discs pressed together (implicit): two-pass symmetry, penetration bounds."""

import numpy as np

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.contact import (
    AugmentedLagrangianNormal,
    ContactSettings,
    ContactState,
    contact_boundary,
    contact_forces,
)
from mpfem.element import QuadState
from mpfem.material import LinearHardening
from mpfem.mesh import mesh_packing
from mpfem.solver import augmented_lagrangian, newton_solve
from packings.model import Die, Packing

E, NU = 1000.0, 0.3
LAW = LinearHardening(youngs_modulus=E, poisson_ratio=NU, yield_stress=1e6, hardening_modulus=0.0)


def disc_pair(fineness=16):
    """Discs of radius 0.5 mm centred at x = 0.5 and 1.5 (touching at x = 1); the nodes within
    0.12 mm of the outer ends (x < 0.12, x > 1.88) are the grips. The O-grid mesh is mirror
    symmetric, so body 1 is the mirror image of body 0 about x = 1."""
    packing = Packing(Die(2.0, 1.0), [[0.5, 0.5], [1.5, 0.5]], [0.5, 0.5], ["p", "p"])
    mesh = mesh_packing(packing, fineness=fineness)
    left = np.flatnonzero(mesh.nodes[:, 0] < 0.12)
    right = np.flatnonzero(mesh.nodes[:, 0] > 1.88)
    return mesh, left, right


def press(mesh, left, right, squeeze, settings, increments=2):
    """Move the grips towards each other by ``squeeze`` mm each, in increments; returns
    displacements (n, 2), the contact result, the contact boundary and a solver of the last
    increment for given multipliers (for the augmented-Lagrangian loop)."""
    boundary = contact_boundary(mesh, {"p": LAW})
    params = np.tile(LAW.pack(), (mesh.n_elements, 1))
    pattern = sparsity_pattern(mesh.elements, mesh.n_nodes)
    material = QuadState.initial(mesh.n_elements)
    grips = np.concatenate([left, right])
    fixed = np.concatenate([2 * grips, 2 * grips + 1])
    u = np.zeros(mesh.nodes.size)
    state = ContactState.initial(boundary.n_segments, 0)

    def solve_increment(contact_state, u_start, shift):
        nodes_n = mesh.nodes + u_start.reshape(-1, 2)

        def residual(trial):
            x = mesh.nodes + trial.reshape(-1, 2)
            f, k, _ = internal_force_and_tangent(
                x, mesh.nodes, mesh.elements, params, material, 1.0, pattern
            )
            c = contact_forces(boundary, x, nodes_n, [], settings, contact_state, 1.0)
            return f - c.force.ravel(), k + c.stiffness_matrix(), c

        values = np.concatenate(
            [np.full(left.size, shift), np.full(right.size, -shift), np.zeros(grips.size)]
        )
        solution = newton_solve(residual, u_start, fixed, values)
        return solution.auxiliary, solution.displacement

    for k in range(1, increments + 1):
        u_start = u
        result, u = solve_increment(state, u_start, squeeze * k / increments)
        state = result.next_state()
    return u.reshape(-1, 2), result, boundary, lambda s: solve_increment(s, u_start, squeeze)


def mirror_map(mesh):
    """Index of the mirror image (about x = 1, in the other body) of every node."""
    mirrored = mesh.nodes * [-1.0, 1.0] + [2.0, 0.0]
    image = np.empty(mesh.n_nodes, dtype=np.int64)
    for body in (0, 1):
        own, other = mesh.body_nodes(body), mesh.body_nodes(1 - body)
        distance = np.linalg.norm(mirrored[own, None] - mesh.nodes[None, other], axis=2)
        image[own] = other[np.argmin(distance, axis=1)]
    assert np.allclose(mesh.nodes[image], mirrored, atol=1e-12)
    return image


def test_two_pass_response_is_mirror_symmetric():
    """Grips squeezed by 0.04 mm each: nodal displacements mirror about the contact line,
    u_x(image) = -u_x, u_y(image) = u_y, to 1e-8 of the largest displacement (Newton converged
    to a relative residual 1e-8; the two passes are mirror images up to round-off), and both
    sides carry the same contact force and the same number of active slave Gauss points.
    Penetration: p / (factor E*_pair) of the local element size (the penalty law, to 1e-9), the
    same on both sides (two-pass, to 1e-8), and below 5% of the element size at this load
    (measured 2.1%: peak pressure 0.21 E*_pair, the 2D Hertz peak 2 F / (pi a) = 0.22 E*_pair
    for F = 20.5 N/mm, R_eff = 0.25 mm)."""
    mesh, left, right = disc_pair()
    u, result, boundary, _ = press(mesh, left, right, 0.04, ContactSettings())
    image = mirror_map(mesh)
    scale = np.abs(u).max()
    np.testing.assert_allclose(u[image, 0], -u[:, 0], atol=1e-8 * scale)
    np.testing.assert_allclose(u[image, 1], u[:, 1], atol=1e-8 * scale)
    active = result.body_pressure > 0  # (n_slaves, POINTS): every slave Gauss point
    slaves_body = np.broadcast_to(boundary.segment_body[:, None], active.shape)[active]
    assert np.count_nonzero(slaves_body == 0) == np.count_nonzero(slaves_body == 1) >= 3
    on_left = result.force[mesh.node_body == 0, 0].sum()
    on_right = result.force[mesh.node_body == 1, 0].sum()
    assert on_left < 0 and abs(on_left + on_right) < 1e-9 * abs(on_left)
    # penalty law: penetration / h = p / (factor E*_pair) per pass, equal on both sides
    e_pair = 0.5 * E / (1 - NU**2)
    expected = result.body_pressure.max() / (10.0 * e_pair)
    assert abs(result.max_penetration_fraction / expected - 1) < 1e-9
    gaps = result.body_gap[active]
    assert abs(gaps[slaves_body == 0].min() / gaps[slaves_body == 1].min() - 1) < 1e-8
    assert result.max_penetration_fraction < 0.05


def test_augmented_lagrangian_bounds_penetration():
    """Uzawa updates of the last increment bring the largest penetration below 1e-4 of the
    element size (the law's tolerance) within its 20 updates, and the contact force rises by
    what removing the penalty's compliance predicts. The penalty is a spring in series with the
    discs: of the grips' approach D = 0.08 mm the penalty solution spends delta (its largest
    penetration, at the centre of the contact) in the penalty, the discs see D - delta. Once
    Uzawa removes delta the discs see D (less the 1e-4 h tolerance, 0.5% of delta), so the force
    rises by (D / (D - delta))^k - 1 with k = dln F / dln D >= 1: k = 1 for a linear body, and
    the 2D Hertz log term makes F super-linear, k <= 1 / (1 - 1 / (2 ln(4 R / a) - 1)) = 1.26
    at a = 0.11 mm, R = 0.5 mm (the bound where all the compliance were the contact's). Hence
    the ratio of the measured rise to delta / (D - delta) lies in [0.99, 1.26] (measured 1.02,
    delta = 2.0e-3 mm, rise 2.7%); a wrong pressure update, or a force that does not follow
    the penetration, falls outside.
    """
    mesh, left, right = disc_pair()
    normal = AugmentedLagrangianNormal(penetration_tolerance=1e-4)
    settings = ContactSettings(normal=normal)
    _, penalty, _, solve = press(mesh, left, right, 0.04, settings)
    assert penalty.max_penetration_fraction > 1e-3
    result, _, updates = augmented_lagrangian(
        solve, penalty.state_n, normal.penetration_tolerance, normal.max_updates
    )
    assert result.max_penetration_fraction <= 1e-4
    assert 1 <= updates <= 20
    before = penalty.force[mesh.node_body == 0, 0].sum()
    after = result.force[mesh.node_body == 0, 0].sum()
    delta = -penalty.body_gap[penalty.body_pressure > 0].min()
    approach = 2 * 0.04
    ratio = (after / before - 1) / (delta / (approach - delta))
    assert 0.99 <= ratio <= 1.26
    # a tolerance out of reach: the runs accept the last solution after max_updates updates
    stuck, _, updates = augmented_lagrangian(solve, penalty.state_n, 1e-12, 1)
    assert updates == 1 and stuck.max_penetration_fraction > 1e-12
