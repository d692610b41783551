"""A block pressed on a rigid floor and pushed sideways: Coulomb sliding and arctan creep."""

import numpy as np
import pytest
from contact_twin import single_body_boundary
from element_twin import block_mesh

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.contact import (
    ArctanCoulomb,
    ContactSettings,
    ContactState,
    PenaltyCoulomb,
    RigidPlane,
    contact_forces,
)
from mpfem.element import QuadState
from mpfem.material import LinearHardening
from mpfem.solver import newton_solve

E, NU, MU = 1000.0, 0.3, 0.3
LAW = LinearHardening(youngs_modulus=E, poisson_ratio=NU, yield_stress=1e6, hardening_modulus=0.0)
PRESS = 0.002  # mm, top moved down: N ~ 2 N/mm
DT = 1.0  # s per increment


def block_problem(friction):
    """Elastic block 1 x 0.5 mm (8 x 4 quads) on the floor y = 0; returns a function stepping
    it: step(u, state, top_x, push) solves one increment with the top pressed down by PRESS
    and either moved to x = top_x (push None) or loaded by the horizontal force push (N/mm)."""
    nodes, elements = block_mesh(8, 4, 1.0, 0.5)
    index = np.arange(len(nodes)).reshape(5, 9)
    loop = np.concatenate([index[0, :], index[1:, -1], index[-1, -2::-1], index[-2:0:-1, 0]])
    boundary = single_body_boundary(nodes, loop, E / (1 - NU**2))
    params = np.tile(LAW.pack(), (len(elements), 1))
    pattern = sparsity_pattern(elements, len(nodes))
    material = QuadState.initial(len(elements))
    floor = [RigidPlane("floor", (0.0, 0.0), (0.0, 1.0))]
    settings = ContactSettings(plane_friction=friction)
    top = index[-1]
    share = np.full(top.size, 1.0 / (top.size - 1))
    share[[0, -1]] *= 0.5

    def step(u, state, top_x=None, push=0.0):
        nodes_n = nodes + u.reshape(-1, 2)
        f_ext = np.zeros(nodes.size)
        if top_x is None:
            f_ext[2 * top] = push * share
            fixed, values = 2 * top + 1, np.full(top.size, -PRESS)
        else:
            fixed = np.concatenate([2 * top, 2 * top + 1])
            values = np.concatenate([np.full(top.size, top_x), np.full(top.size, -PRESS)])

        def residual(trial):
            x = nodes + trial.reshape(-1, 2)
            f, k, _ = internal_force_and_tangent(x, nodes, elements, params, material, DT, pattern)
            c = contact_forces(boundary, x, nodes_n, floor, settings, state, DT)
            return f - f_ext - c.force.ravel(), k + c.stiffness_matrix(), c

        solution = newton_solve(residual, u, fixed, values)
        return solution.displacement, solution.auxiliary

    start = ContactState.initial(boundary.n_segments, 1)
    return step, start, index[0]


@pytest.mark.parametrize(
    "friction",
    [PenaltyCoulomb(MU), ArctanCoulomb(MU, sliding_velocity=1e-5)],
    ids=["penalty", "arctan"],
)
def test_steady_sliding_friction_is_mu_n(friction):
    """Top dragged at 0.01 mm/s: once sliding, floor tangential reaction = mu N within 1%
    (the issue's figure). Penalty law: exact on the slip branch. Arctan law with v_c = 1e-5
    mm/s: (2/pi) arctan(1000) = 0.99936, so the law itself sits 0.06% below mu N."""
    step, state, _ = block_problem(friction)
    u = np.zeros(2 * 45)
    for k in range(1, 7):
        u, result = step(u, state, top_x=0.01 * k * DT)
        state = result.next_state()
    tangential, vertical = result.plane_reactions[0]
    assert vertical < 0 and tangential > 0  # the floor is pressed down and dragged along +x
    assert abs(tangential / (MU * -vertical) - 1) < 0.01


def test_arctan_creep_rate_below_mu_n():
    """Horizontal force F_T = 0.5 and 0.9 mu N on the top: the block creeps at the arctan law's
    v = v_c tan(pi F_T / (2 mu N)) (v_c = 1e-3 mm/s): every bottom node slides at the same
    steady rate, so the sum of the nodal laws is the law itself. N is the measured floor
    reaction. Tolerance 1e-3 relative: the start-up transient (non-uniform slip while the
    elastic shear builds up) decays geometrically: at the 8th increment measured 3.6e-7 (0.5) and
    5e-13 (0.9) with node-to-plane contact, 3.5e-7 and 1.4e-13 with the floor contact on the
    slave Gauss points (the block's corners flagged, single_body_boundary: unflagged, the curve
    rounds them and the transient at 0.5 decays 2x per increment, 2.6e-3 at the 8th); 1e-3
    leaves room while still failing for any other creep law or sign."""
    v_c = 1e-3
    for ratio in (0.5, 0.9):
        step, state, bottom = block_problem(ArctanCoulomb(MU, sliding_velocity=v_c))
        u = np.zeros(2 * 45)
        positions = []
        normal_force = None
        for _ in range(8):
            push = 0.0 if normal_force is None else ratio * MU * normal_force
            u, result = step(u, state, push=push)
            normal_force = -result.plane_reactions[0, 1]
            positions.append(u[2 * bottom].mean())
        velocity = (positions[-1] - positions[-2]) / DT
        expected = v_c * np.tan(np.pi * push / (2 * MU * normal_force))
        assert abs(velocity / expected - 1) < 1e-3
        assert abs(push / (MU * normal_force) - ratio) < 1e-2


def test_stick_spring_energy_is_stored_not_dissipated():
    """Penalty stick / slip with mu = 1 (with MU the pressing alone makes the corners slip: their
    Poisson expansion needs 1.0 MU p): the block is pressed, then pushed sideways by 0.04-0.2
    mu N in five increments, every floor contact sticking, and the tangential springs store what
    the contact's tangential forces took. Conservation law: the penalty energy's tangential part
    (the result with the law less the frictionless evaluation of the same configuration and
    history, whose normal part is the same) equals the tangential work, the trapezoidal sum of
    -f_T . dx over the increments. That is exact for a spring of fixed stiffness and length;
    here the tributary length L and eps_T (proportional to 1 / L) are taken at each increment's
    start and change with the block's elastic strain, and the spring's energy goes with
    L / eps_T ~ L^2: the tolerance is twice the largest relative change of L over the run
    (0.53%; the two differ by 0.14%). Without the tangential part the stored energy would be 0.
    So the ledger's D_f = W_ext - W_c - E_pen, which subtracts it, counts no dissipation in
    stick."""
    from mpfem.contact import Frictionless, tributary_lengths

    mu = 1.0
    step, state, bottom = block_problem(PenaltyCoulomb(mu))
    nodes, _ = block_mesh(8, 4, 1.0, 0.5)
    index = np.arange(len(nodes)).reshape(5, 9)
    loop = np.concatenate([index[0, :], index[1:, -1], index[-1, -2::-1], index[-2:0:-1, 0]])
    boundary = single_body_boundary(nodes, loop, E / (1 - NU**2))
    frictionless = ContactSettings(plane_friction=Frictionless())
    floor = [RigidPlane("floor", (0.0, 0.0), (0.0, 1.0))]
    u, normal_force = np.zeros(2 * 45), 0.0
    work, f_before = 0.0, np.zeros(len(bottom))
    lengths = [tributary_lengths(boundary, nodes)]
    for k in range(6):  # pressed (the springs take the Poisson expansion), then pushed
        u_n = u
        u, result = step(u_n, state, push=0.04 * k * mu * normal_force)
        normal_force = normal_force or -result.plane_reactions[0, 1]
        x, x_n = nodes + u.reshape(-1, 2), nodes + u_n.reshape(-1, 2)
        plain = contact_forces(boundary, x, x_n, floor, frictionless, state, DT)
        f_tangential = (result.force - plain.force)[bottom, 0]
        work -= 0.5 * float(np.sum((f_before + f_tangential) * (u[2 * bottom] - u_n[2 * bottom])))
        f_before = f_tangential
        state = result.next_state()
        lengths.append(tributary_lengths(boundary, x))
        pressure, traction = result.plane_pressure[:, 0, 0], result.plane_traction[:, 0, 0]
        active = pressure > 0.0
        assert active.sum() == len(bottom)
        assert np.all(np.abs(traction[active]) < mu * pressure[active])  # nothing slips
    stored = result.penalty_energy - plain.penalty_energy
    assert work > 0.0
    change = float(np.max(np.abs(np.array(lengths) / lengths[0] - 1.0)))
    assert stored == pytest.approx(work, rel=2.0 * change)
