"""Hertz line contact: an elastic disc pressed on a rigid plane (implicit, quasi-static)."""

import numpy as np
from contact_twin import sector_mesh, single_body_boundary

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.contact import ContactSettings, ContactState, RigidPlane, contact_forces
from mpfem.contact.smooth import GAUSS_POINTS, slave_point
from mpfem.element import QuadState
from mpfem.material import LinearHardening
from mpfem.solver import newton_solve

E, NU, RADIUS = 1000.0, 0.3, 1.0
# elastic: the yield stress is far above any stress reached (p0 ~ 11 MPa)
LAW = LinearHardening(youngs_modulus=E, poisson_ratio=NU, yield_stress=1e6, hardening_modulus=0.0)


def press_sector(h_min, approach, increments=4):
    """Annular sector (radii 0.5..1 mm, +-1 rad around the lowest point) of a disc of radius 1 mm
    resting on the plane y = 0, its inner arc moved down by ``approach`` mm. Returns the
    contact result, the current coordinates and the boundary."""
    nodes, elements, loop, inner = sector_mesh(RADIUS, 0.5 * RADIUS, 1.0, h_min, 1.1)
    boundary = single_body_boundary(nodes, loop, E / (1 - NU**2))
    params = np.tile(LAW.pack(), (len(elements), 1))
    pattern = sparsity_pattern(elements, len(nodes))
    planes = [RigidPlane("floor", (0.0, 0.0), (0.0, 1.0))]
    settings = ContactSettings()
    contact_state = ContactState.initial(boundary.n_segments, 1)
    material_state = QuadState.initial(len(elements))
    fixed = np.concatenate([2 * inner, 2 * inner + 1])
    u = np.zeros(nodes.size)
    for k in range(1, increments + 1):
        values = np.concatenate(
            [np.zeros(inner.size), np.full(inner.size, -approach * k / increments)]
        )
        nodes_n = nodes + u.reshape(-1, 2)

        def residual(trial, nodes_n=nodes_n):
            x = nodes + trial.reshape(-1, 2)
            f, k_int, _ = internal_force_and_tangent(
                x, nodes, elements, params, material_state, 1.0, pattern
            )
            contact = contact_forces(boundary, x, nodes_n, planes, settings, contact_state, 1.0)
            return f - contact.force.ravel(), k_int + contact.stiffness_matrix(), contact

        solution = newton_solve(residual, u, fixed, values, residual_tolerance=1e-7)
        u = solution.displacement
    return solution.auxiliary, nodes + u.reshape(-1, 2), boundary


def pressure_samples(result, x, boundary):
    """x coordinates (mm) and floor pressures (MPa) of the contact's sample points: the slave
    nodes (node-to-plane contact, plane_pressure (n_slaves, n_planes)) or the slave Gauss points
    on the boundary curve (plane_pressure (n_slaves, n_planes, POINTS))."""
    pressure = result.plane_pressure[:, 0]
    if pressure.ndim == 1:
        return x[boundary.slave_nodes, 0], pressure
    position = np.array(
        [
            slave_point(
                x, boundary.segments, boundary.segment_previous, boundary.segment_next,
                boundary.corner, i, eta,
            )[0]
            for i in range(boundary.n_segments)
            for eta in GAUSS_POINTS
        ]
    )  # fmt: skip
    return position, pressure.ravel()


def fitted_half_width(x, pressure):
    """Half-width of the Hertz ellipse p^2 = p0^2 (1 - (x - x0)^2 / a^2) fitted by least
    squares to the sampled pressures above 20% of the peak (the edge samples carry the
    penalty's smearing); returns (a, p0)."""
    mask = pressure > 0.2 * pressure.max()
    c2, c1, c0 = np.polyfit(x[mask], pressure[mask] ** 2, 2)
    peak2 = c0 - c1 * c1 / (4 * c2)
    return np.sqrt(-peak2 / c2), np.sqrt(peak2)


def test_hertz_half_width():
    """Contact half-width within 5% of a = sqrt(4 F R / (pi E*)), E* = E / (1 - nu^2), F the
    plane's reaction per unit thickness. Load: a / R ~ 0.019 (strain p0 / E* ~ 1%), mesh graded
    to 1 um at the contact (~ 20 nodes in contact). The 5% is the issue's figure; what remains
    is the finite-strain and finite-load departure from linear Hertz theory, which scales with
    a / R (measured: -3.3% at a / R = 0.043 and -1.9% at 0.019 with the same mesh; halving the
    mesh size changes it by < 0.5%; -2.4% at 0.019 with the floor contact on the slave Gauss
    points), so the test pins the small-load regime."""
    result, x, boundary = press_sector(h_min=0.001, approach=0.00075)
    force = -result.plane_reactions[0, 1]
    assert force > 0.0
    e_star = E / (1 - NU**2)
    a_hertz = np.sqrt(4 * force * RADIUS / (np.pi * e_star))
    position, pressure = pressure_samples(result, x, boundary)
    assert np.count_nonzero(pressure > 0) >= 15
    a_fit, peak = fitted_half_width(position, pressure)
    assert abs(a_fit / a_hertz - 1) < 0.05
    # the peak pressure of the same ellipse, p0 = 2 F / (pi a), within the same 5%
    assert abs(peak / (2 * force / (np.pi * a_hertz)) - 1) < 0.05
    # penalty default (factor 10): penetration far below the element size
    assert result.max_penetration_fraction < 0.01
