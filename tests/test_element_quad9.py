"""The biquadratic Quad9 descriptor and its F-bar / full-integration kernel.

Quad9 is not yet a mesh type of the compaction driver; these checks verify the element on the
ladder the Q4 went through: shape functions (partition of unity, interpolation, derivatives
against finite differences), the 3 x 3 Gauss rule (exact to degree 5 per direction), outward
facets, the patch test (small and finite strain), a quadratic field represented exactly
(bending, which Q4 cannot), and the consistent tangent against finite differences.
"""

import numpy as np
import pytest
from test_element_tangent import TANGENT_LAWS

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.element import QuadState, fbar_quad_forces
from mpfem.element.types import QUAD4, QUAD9
from mpfem.material.laws import LinearHardening, PerfectlyPlastic
from mpfem.solver import newton_solve

DT = 1e-3
LAW = LinearHardening(
    youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=250.0, hardening_modulus=1000.0
)
ELASTIC = LinearHardening(
    youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=1e9, hardening_modulus=0.0
)


def test_shape_functions_interpolate_and_sum_to_one():
    """N_a(xi_b) = delta_ab at the nine nodes; sum_a N_a = 1 and sum_a dN_a = 0 anywhere (to
    round-off, 1e-14); the derivatives equal central differences of the values (step 1e-6:
    truncation ~1e-12, cancellation ~1e-10)."""
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 1.0, (20, 2))
    assert np.allclose(QUAD9.shape_functions(QUAD9.reference_nodes), np.eye(9), atol=1e-15)
    assert np.abs(QUAD9.shape_functions(points).sum(axis=1) - 1.0).max() < 1e-14
    derivatives = QUAD9.natural_derivatives(points)
    assert np.abs(derivatives.sum(axis=2)).max() < 1e-14
    step = 1e-6
    for i in range(2):
        shift = np.zeros(2)
        shift[i] = step
        numeric = (
            QUAD9.shape_functions(points + shift) - QUAD9.shape_functions(points - shift)
        ) / (2 * step)
        assert np.abs(numeric - derivatives[:, i, :]).max() < 1e-9


def test_gauss_rule_is_exact_to_degree_five():
    """The 3 x 3 rule integrates xi^p eta^q over [-1, 1]^2 exactly for p, q <= 5 (to 1e-14):
    the integral is 4 / ((p + 1)(q + 1)) for even p and q, 0 otherwise."""
    points, weights = QUAD9.gauss_points, QUAD9.gauss_weights
    for p in range(6):
        for q in range(6):
            exact = 4.0 / ((p + 1) * (q + 1)) if p % 2 == 0 and q % 2 == 0 else 0.0
            value = float(np.sum(weights * points[:, 0] ** p * points[:, 1] ** q))
            assert value == pytest.approx(exact, abs=1e-14)


def test_facets_are_edges_with_outward_normals():
    """Each facet (start corner, end corner, mid-edge node) lies on one edge of the reference
    square, its mid node halfway, and the chord's tangent turned clockwise points out."""
    nodes = QUAD9.reference_nodes
    for start, end, middle in QUAD9.facets:
        assert np.allclose(nodes[middle], 0.5 * (nodes[start] + nodes[end]))
        tangent = nodes[end] - nodes[start]
        normal = np.array([tangent[1], -tangent[0]])
        assert normal @ nodes[middle] > 0.0  # the mid node is on the side the normal points to


def patch():
    """Four Q9 elements on a 5 x 5 node grid of 0.24 x 0.12 mm with every node but the outer
    corners moved by up to 20% of the node spacing (curved, distorted elements). Returns
    nodes (25, 2), elements (4, 9) and the interior nodes (not on the patch's boundary)."""
    x, y = np.meshgrid(np.linspace(0.0, 0.24, 5), np.linspace(0.0, 0.12, 5))
    grid = np.column_stack([x.ravel(), y.ravel()])
    index = np.arange(25).reshape(5, 5)
    rng = np.random.default_rng(11)
    boundary = np.zeros((5, 5), dtype=bool)
    boundary[[0, -1], :] = boundary[:, [0, -1]] = True
    move = 0.2 * np.array([0.06, 0.03]) * rng.uniform(-1.0, 1.0, (25, 2))
    move[boundary.ravel()] = 0.0
    nodes = grid + move
    elements = []
    for i in (0, 2):
        for j in (0, 2):
            corner = [index[i, j], index[i, j + 2], index[i + 2, j + 2], index[i + 2, j]]
            middle = [index[i, j + 1], index[i + 1, j + 2], index[i + 2, j + 1], index[i + 1, j]]
            elements.append([*corner, *middle, index[i + 1, j + 1]])
    return nodes, np.array(elements), index[1:-1, 1:-1].ravel()


@pytest.mark.parametrize("fbar", [True, False])
@pytest.mark.parametrize(
    "gradient",
    [np.array([[1.0 + 1e-4, 0.5e-4], [0.2e-4, 1.0 - 0.7e-4]]), np.array([[1.3, 0.4], [-0.1, 0.8]])],
    ids=["small", "large"],
)
def test_patch_homogeneous(fbar, gradient):
    """x = F X on the distorted, curved patch: a linear field is in the Q9 space on any node
    positions, so every Gauss point sees the same f (and j0 = j: F-bar changes nothing). The
    stress is uniform to round-off (1e-9 relative: 100 machine epsilons over the strain 1e-4
    is 2.2e-10; 1e-12 at 30% strain) and the interior nodes carry no force (1e-10 of the
    stress times the patch size)."""
    nodes0, elements, interior = patch()
    nodes = nodes0 @ gradient.T
    m = len(elements)
    result = fbar_quad_forces(
        nodes,
        nodes0,
        elements,
        np.tile(LAW.pack(), (m, 1)),
        QuadState.initial(m, 9),
        DT,
        False,
        fbar,
        element=QUAD9,
    )
    stress = result.stress.reshape(-1, 4)
    strain = np.abs(gradient - np.eye(2)).max()
    roundoff = max(1e-12, 100 * np.finfo(float).eps / strain)
    assert np.abs(stress - stress[0]).max() <= roundoff * np.abs(stress).max()
    forces = np.zeros((len(nodes), 2))
    np.add.at(forces, elements, result.internal_force.reshape(m, 9, 2))
    assert np.abs(forces[interior]).max() < 1e-10 * np.abs(stress).max() * 0.12


def test_pure_bending_is_exact_where_q4_shear_locks():
    """Pure bending in plane strain, u_x = k x y, u_y = -k (x^2 + nu' y^2) / 2 with
    nu' = nu / (1 - nu): sigma_xx = E k y / (1 - nu^2), sigma_yy = sigma_xy = 0, an equilibrium
    field with no body force, of strain energy W = E k^2 L h^3 / (24 (1 - nu^2)) on a beam
    L x h (here 1 x 0.25 mm, k = 1e-7 / mm: small strain, elastic). It is quadratic, so on a
    Q9 mesh (2 x 4 elements) the interpolated field is the exact one: the interior nodes carry
    no force (1e-5 of the largest nodal force: the finite-strain kernel's geometric terms are
    O(k L) relative, measured 6.2e-7) and the energy 1/2 u . f_int is W (1e-5, the same
    reason; measured 2.2e-9). The Q4 mesh of the same nodes (each Q9 split into four Q4) takes
    the same field with parasitic shear strains, and its energy is above W (shear locking:
    measured +10.16% on these 0.125 x 0.0625 mm quads; the check asks for more than 5%)."""
    k, length, height, nu = 1e-7, 1.0, 0.25, 0.3
    x, y = np.meshgrid(np.linspace(0.0, length, 9), np.linspace(-height / 2, height / 2, 5))
    nodes0 = np.column_stack([x.ravel(), y.ravel()])
    index = np.arange(45).reshape(5, 9)
    q9, q4 = [], []
    for i in (0, 2):
        for j in range(0, 8, 2):
            corner = [index[i, j], index[i, j + 2], index[i + 2, j + 2], index[i + 2, j]]
            middle = [index[i, j + 1], index[i + 1, j + 2], index[i + 2, j + 1], index[i + 1, j]]
            q9.append([*corner, *middle, index[i + 1, j + 1]])
    for i in range(4):
        for j in range(8):
            q4.append([index[i, j], index[i, j + 1], index[i + 1, j + 1], index[i + 1, j]])
    q9, q4 = np.array(q9), np.array(q4)
    poisson = nu / (1.0 - nu)
    xs, ys = nodes0[:, 0], nodes0[:, 1]
    u = np.column_stack([k * xs * ys, -0.5 * k * (xs**2 + poisson * ys**2)])
    nodes = nodes0 + u
    interior = index[1:-1, 1:-1].ravel()
    exact = 200e3 * k**2 * length * height**3 / (24.0 * (1.0 - nu**2))

    def forces(elements, element, points):
        m = len(elements)
        result = fbar_quad_forces(
            nodes,
            nodes0,
            elements,
            np.tile(ELASTIC.pack(), (m, 1)),
            QuadState.initial(m, points),
            DT,
            False,
            False,
            element=element,
        )
        total = np.zeros((len(nodes), 2))
        np.add.at(total, elements, result.internal_force.reshape(m, elements.shape[1], 2))
        return total

    f9, f4 = forces(q9, QUAD9, 9), forces(q4, QUAD4, 4)
    assert np.abs(f9[interior]).max() < 1e-5 * np.abs(f9).max()
    assert 0.5 * float(np.sum(u * f9)) == pytest.approx(exact, rel=1e-5)
    assert 0.5 * float(np.sum(u * f4)) > 1.05 * exact


def distorted_rotated_q9():
    """A curved, distorted Q9 at t_n and its current position after a 40 degree rotation, a
    stretch and a random perturbation (as the Q4 tangent test's element)."""
    rng = np.random.default_rng(7)
    corners = np.array([[0.0, 0.0], [1.1, 0.1], [1.2, 0.9], [-0.1, 1.0]])
    middles = 0.5 * (corners + np.roll(corners, -1, axis=0))
    nodes_n = np.vstack([corners, middles, corners.mean(axis=0)])
    nodes_n[4:] += 0.05 * rng.standard_normal((5, 2))
    angle = np.deg2rad(40.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    stretch = np.array([[1.05, 0.08], [-0.03, 0.93]])
    nodes = nodes_n @ (rotation @ stretch).T + 0.02 * rng.standard_normal((9, 2))
    return nodes, nodes_n, np.arange(9)[None, :]


@pytest.mark.parametrize("law", ["linear", "power"])
@pytest.mark.parametrize(("fbar", "dilatation"), [(True, "linear"), (True, "mean"), (False, None)])
def test_tangent_matches_finite_differences(law, fbar, dilatation):
    """K = d f_int / d x to 1e-6 relative (max entry) with every Gauss point plastic, as for Q4
    (tests/test_element_tangent.py: step 1e-6 mm, an exact tangent gives ~1e-9, a missing term
    >= 1e-3), for the default linear dilatation projection and the mean dilatation."""
    nodes, nodes_n, elements = distorted_rotated_q9()
    params = TANGENT_LAWS[law].pack()[None, :]
    state = QuadState.initial(1, 9)
    state.elastic_left_cauchy_green[:] = [1.002, 0.997, 1.0, 0.001]
    state.equivalent_plastic_strain[:] = 0.05

    def run(x, tangent):
        return fbar_quad_forces(
            x, nodes_n, elements, params, state, DT, tangent, fbar, QUAD9, dilatation
        )

    result = run(nodes, True)
    assert np.all(result.state.equivalent_plastic_strain > state.equivalent_plastic_strain)
    step = 1e-6
    columns = []
    for c in range(18):
        plus, minus = nodes.copy(), nodes.copy()
        plus.ravel()[c] += step
        minus.ravel()[c] -= step
        difference = run(plus, False).internal_force[0] - run(minus, False).internal_force[0]
        columns.append(difference / (2 * step))
    numeric = np.column_stack(columns)
    assert np.abs(result.stiffness[0] - numeric).max() / np.abs(numeric).max() < 1e-6


@pytest.mark.parametrize(("dilatation", "zero_modes"), [("linear", 3), ("mean", 5), (None, 3)])
def test_no_spurious_zero_energy_modes(dilatation, zero_modes):
    """The elastic stiffness of one Q9 at rest (a sheared, turned parallelogram, so that
    polynomials of x, y of degree 2 lie in its space) has the three rigid-body modes as its
    only zero eigenvalues with the linear dilatation projection (as the plain Q9, ``None``),
    and two more with the mean dilatation: the conformal fields (z - z_c)^2 and i (z - z_c)^2
    keep f_bar = f (j0 / j)^(1/2) isochoric at every point while their mean dilatation is zero
    (mpfem.element.quad_fbar). Zero: below 1e-8 of the largest eigenvalue (round-off ~1e-16;
    the smallest true stiffness here is above 1e-3 of the largest; on the curved element of
    the tangent test the two modes are not exact and cost 4e-4 of it)."""
    shape = np.array([[1.2, 0.3], [-0.2, 0.9]])
    nodes = QUAD9.reference_nodes @ shape.T + [0.4, -0.1]
    result = fbar_quad_forces(
        nodes, nodes, np.arange(9)[None, :], ELASTIC.pack()[None, :], QuadState.initial(1, 9),
        DT, True, dilatation is not None, QUAD9, dilatation,
    )  # fmt: skip
    stiffness = result.stiffness[0]
    eigenvalues = np.linalg.eigvalsh(0.5 * (stiffness + stiffness.T))
    assert np.count_nonzero(np.abs(eigenvalues) < 1e-8 * eigenvalues.max()) == zero_modes


def test_wrong_state_shape_is_refused():
    """A Q4 state (4 Gauss points) given to Q9 elements is a ValueError naming the array."""
    nodes, nodes_n, elements = distorted_rotated_q9()
    with pytest.raises(ValueError, match="elastic_left_cauchy_green"):
        fbar_quad_forces(
            nodes, nodes_n, elements, LAW.pack()[None, :], QuadState.initial(1), DT,
            element=QUAD9,
        )  # fmt: skip


def q9_block(columns, rows, width, height):
    """Structured Q9 mesh of [0, width] x [0, height]: nodes (n, 2) on the (2 columns + 1) x
    (2 rows + 1) lattice, elements (columns rows, 9) in the descriptor's order."""
    x, y = np.meshgrid(np.linspace(0, width, 2 * columns + 1), np.linspace(0, height, 2 * rows + 1))
    index = np.arange(x.size).reshape(x.shape)
    elements = []
    for i in range(0, 2 * rows, 2):
        for j in range(0, 2 * columns, 2):
            corner = [index[i, j], index[i, j + 2], index[i + 2, j + 2], index[i + 2, j]]
            middle = [index[i, j + 1], index[i + 1, j + 2], index[i + 2, j + 1], index[i + 1, j]]
            elements.append([*corner, *middle, index[i + 1, j + 1]])
    return np.column_stack([x.ravel(), y.ravel()]), np.array(elements)


def q9_punch_pressures(fbar, steps=40):
    """The punch of tests/test_element_locking.py (smooth rigid punch of half-width 1 mm on the
    symmetric half model 3 x 2 mm, perfectly plastic, sigma_y 200 MPa) on 6 x 4 Q9 elements
    (the node lattice of the Q4 test's 12 x 8); mean punch pressure (MPa) after each 2 um
    increment, Newton increments with the previous increment as predictor. (Newton does not
    converge in the first increment of 4 um, the Q4 test's, where the punch edge's corner node
    takes a large plastic step at once: a robustness point for the driver's cutbacks.)"""
    nodes, elements = q9_block(6, 4, 3.0, 2.0)
    law = PerfectlyPlastic(youngs_modulus=200e3, poisson_ratio=0.3, yield_stress=200.0)
    params = np.tile(law.pack(), (len(elements), 1))
    punch = np.flatnonzero(np.isclose(nodes[:, 1], 2.0) & (nodes[:, 0] <= 1.0 + 1e-9))
    bottom = np.flatnonzero(np.isclose(nodes[:, 1], 0.0))
    left = np.flatnonzero(np.isclose(nodes[:, 0], 0.0))
    fixed = np.concatenate([2 * left, 2 * bottom + 1, 2 * punch + 1])
    pattern = sparsity_pattern(elements, len(nodes), QUAD9)
    state, nodes_n = QuadState.initial(len(elements), 9), nodes.copy()
    u, increment, pressures = np.zeros(nodes.size), np.zeros(nodes.size), []
    for k in range(1, steps + 1):

        def residual(trial, state=state, nodes_n=nodes_n):
            return internal_force_and_tangent(
                nodes + trial.reshape(-1, 2), nodes_n, elements, params, state, DT, pattern,
                fbar, QUAD9,
            )  # fmt: skip

        travel = np.full(punch.size, -0.002 * k)
        values = np.concatenate([np.zeros(left.size + bottom.size), travel])
        solution = newton_solve(residual, u + increment, fixed, values, step=k)
        increment, u = solution.displacement - u, solution.displacement
        state, nodes_n = solution.auxiliary.state, nodes + u.reshape(-1, 2)
        f_int = np.bincount(
            pattern.dofs.ravel(), solution.auxiliary.internal_force.ravel(), minlength=nodes.size
        )
        pressures.append(-f_int[2 * punch + 1].sum() / 1.0)
    return np.array(pressures)


def test_punch_fbar_q9_reaches_a_limit_load():
    """Perfect plasticity has a limit load: between 40 and 80 um of indentation the F-bar Q9's
    punch pressure rises by less than the 4% that geometry change alone allows (the Q4 test's
    bound, tests/test_element_locking.py; measured 0.89%, against 0.75% for the F-bar Q4 and
    9.5% for the locking plain Q4 on the same node lattice; the plain Q9 rises 2.4%). Measured
    besides, not asserted: the Q9 limit pressure at 80 um, 309.5 MPa, is that of the F-bar Q4 on
    the same node lattice (12 x 8: 309.4; 24 x 16: 296.6, 48 x 32: 290.2 MPa); with the mean
    dilatation instead of the linear projection it was 269.3 MPa, 7.2% below the 48 x 32 Q4
    (mpfem.element.quad_fbar: two zero-energy modes)."""
    pressures = q9_punch_pressures(True)[[19, 39]]
    assert pressures[1] / pressures[0] - 1.0 < 0.04
