"""F-bar Hex8 element (mpfem.element.hex_fbar): tangent against finite differences, patch test,
plane-strain consistency with the F-bar Q4, uniaxial flow curves of one element, inversion."""

import numpy as np
import pytest
from element_twin import fbar_hex_twin
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation
from test_element_types import brick_mesh

from mpfem.assembly import assemble_vector, internal_force_and_tangent, sparsity_pattern
from mpfem.element import (
    HEX8,
    ElementInversionError,
    HexState,
    QuadState,
    fbar_hex_forces,
    fbar_quad_forces,
)
from mpfem.material import PerfectlyPlastic, PointState, PowerLaw, stress_update_solid

POWER = PowerLaw(120e3, 0.3, 448.0, 0.126)
PERFECT = PerfectlyPlastic(100e3, 0.3, 250.0)
TURN = Rotation.from_rotvec([0.2, -0.3, 0.25]).as_matrix()


def distorted_cube(seed):
    """One Hex8 with its corners of the unit cube moved randomly by up to 0.15 mm; nodes
    numbered as the element's local nodes (elements = [[0, ..., 7]])."""
    nodes, elements = brick_mesh(1, 1, 1)
    rng = np.random.default_rng(seed)
    nodes = nodes[elements[0]]
    return nodes + 0.15 * rng.uniform(-1, 1, nodes.shape), np.arange(8)[None, :]


def plastic_history(law, nodes, elements, seed):
    """(nodes_n, state_n, nodes) of a second increment after a first plastic one: a compression
    of 1 % with shear and rotation, then a further inhomogeneous compression of 0.3 %."""
    rng = np.random.default_rng(seed)
    params = law.pack()[None, :]
    first = np.diag([1.004, 1.004, 0.99]) + 0.002 * rng.standard_normal((3, 3))
    nodes1 = nodes @ (TURN @ first).T + 2e-4 * rng.standard_normal(nodes.shape)
    state1 = fbar_hex_forces(nodes1, nodes, elements, params, HexState.initial(1), 1e-3).state
    nodes2 = nodes1 @ np.diag([1.001, 1.001, 0.997]).T + 1e-4 * rng.standard_normal(nodes.shape)
    return nodes1, state1, nodes2


@pytest.mark.parametrize("fbar", [True, False], ids=["fbar", "plain"])
@pytest.mark.parametrize("case", ["elastic", "plastic-power", "plastic-perfect"])
def test_hex8_tangent_matches_finite_differences(case, fbar):
    """The element tangent K equals central differences of the internal force with respect to
    the current nodal coordinates, all 24 x 24 entries, for an elastic step (rotation + 0.1 %
    stretch from the virgin state) and plastic second increments (power law, perfect
    plasticity), F-bar and plain. This checks the F-bar correction term with 1 - 1/d = 2/3.

    Tolerance 1e-6 of max|K|: step 1e-6 mm on a 1 mm element gives truncation ~1e-12 and
    round-off ~1e-16 |f| / 1e-6 ~ 1e-10 of |K| (the material tests' budget)."""
    nodes, elements = distorted_cube(5)
    law = POWER if case != "plastic-perfect" else PERFECT
    params = law.pack()[None, :]
    if case == "elastic":
        nodes_n, state_n = nodes, HexState.initial(1)
        current = nodes @ (TURN @ np.diag([1.001, 0.9995, 0.9992])).T
    else:
        nodes_n, state_n, current = plastic_history(law, nodes, elements, 2)
    result = fbar_hex_forces(current, nodes_n, elements, params, state_n, 1e-3, True, fbar)
    if case != "elastic":
        assert np.all(result.state.equivalent_plastic_strain > state_n.equivalent_plastic_strain)
    else:
        assert np.all(result.state.equivalent_plastic_strain == 0.0)
    step = 1e-6
    fd = np.empty((24, 24))
    for column in range(24):
        shift = np.zeros(24)
        shift[column] = step
        plus = fbar_hex_forces(
            current + shift.reshape(8, 3), nodes_n, elements, params, state_n, 1e-3, False, fbar
        )
        minus = fbar_hex_forces(
            current - shift.reshape(8, 3), nodes_n, elements, params, state_n, 1e-3, False, fbar
        )
        fd[:, column] = (plus.internal_force[0] - minus.internal_force[0]) / (2 * step)
    k = result.stiffness[0]
    np.testing.assert_allclose(k, fd, atol=1e-6 * np.abs(k).max(), rtol=0)


@pytest.mark.parametrize("fbar", [True, False], ids=["fbar", "plain"])
def test_hex8_patch_test(fbar):
    """Patch test: a homogeneous deformation x = F X (rotation, stretch and shear, plastic) of
    a 2x2x2 block with a displaced interior node gives the same stress at all 64 Gauss points,
    equal to the material point update of f = F, and zero assembled force at the interior node.

    Tolerances: stress 1e-10 of its size (round-off of gradients on a distorted element, the
    F-bar factor (j0/j)^(1/3) = 1 to round-off); interior force 1e-10 of the largest nodal
    force (sums of eight element contributions of that size)."""
    nodes, elements = brick_mesh(2, 2, 2, distortion=0.3, seed=1)
    deformation = TURN @ np.array([[1.01, 0.004, 0.0], [0.002, 1.006, -0.003], [0.0, 0.001, 0.985]])
    params = np.tile(POWER.pack(), (len(elements), 1))
    result = fbar_hex_forces(
        nodes @ deformation.T, nodes, elements, params, HexState.initial(8), 1e-3, False, fbar
    )
    sigma, _, state = stress_update_solid(POWER, deformation, PointState.initial_solid(), 1e-3)
    assert state.ebar > 0.0
    size = np.abs(sigma).max()
    np.testing.assert_allclose(
        result.stress.reshape(-1, 6), np.broadcast_to(sigma, (64, 6)), atol=1e-10 * size, rtol=0
    )
    forces = assemble_vector(elements, result.internal_force, len(nodes), HEX8).reshape(-1, 3)
    interior = np.flatnonzero(np.all((nodes > 1e-9) & (nodes < 1 - 1e-9), axis=1))
    assert interior.size == 1
    assert np.abs(forces[interior]).max() <= 1e-10 * np.abs(forces).max()


@pytest.mark.parametrize("law", [POWER, PERFECT], ids=["power", "perfect"])
def test_hex8_with_plane_strain_motion_gives_the_q4_stress(law):
    """A Hex8 prism (thickness 1 mm) over a distorted quad, moved by a homogeneous in-plane
    deformation with w = 0 out of plane, gives the F-bar Q4 stress [s11, s22, s33, s12] at all
    its Gauss points (s23 = s13 = 0), and the x, y forces of each vertical node pair sum to the
    Q4 nodal force per mm thickness. Tolerance 1e-10 relative: the two elements take different
    arithmetic (3D eigh vs the closed-form 2D decomposition) to the same values."""
    quad = np.array([[0.0, 0.0], [1.2, 0.1], [1.1, 0.9], [-0.1, 1.0]])
    prism = np.vstack([np.column_stack([quad, np.zeros(4)]), np.column_stack([quad, np.ones(4)])])
    f2 = Rotation.from_rotvec([0, 0, 0.4]).as_matrix()[:2, :2] @ np.array(
        [[1.008, 0.003], [0.001, 0.99]]
    )
    f3 = np.eye(3)
    f3[:2, :2] = f2
    params = law.pack()[None, :]
    q4 = fbar_quad_forces(quad @ f2.T, quad, np.arange(4)[None], params, QuadState.initial(1), 1e-3)
    hex8 = fbar_hex_forces(
        prism @ f3.T, prism, np.arange(8)[None], params, HexState.initial(1), 1e-3
    )
    assert np.all(q4.state.equivalent_plastic_strain > 0.0)
    size = np.abs(q4.stress).max()
    for g in range(8):
        np.testing.assert_allclose(
            hex8.stress[0, g, :4], q4.stress[0, 0], atol=1e-10 * size, rtol=0
        )
        assert np.all(np.abs(hex8.stress[0, g, 4:]) <= 1e-10 * size)
    in_plane = hex8.internal_force[0].reshape(8, 3)[:, :2]
    np.testing.assert_allclose(
        in_plane[:4] + in_plane[4:],
        q4.internal_force[0].reshape(4, 2),
        atol=1e-10 * np.abs(q4.internal_force).max(),
        rtol=0,
    )


def compress_one_element(law, final_strain, n_increments):
    """Compress a unit-cube Hex8 along z to ln(h/h0) = -final_strain between rollers (u_x = 0 on
    x = 0, u_y = 0 on y = 0, u_z = 0 on z = 0, u_z prescribed on z = 1), Newton on the free dofs
    with the assembled F-bar tangent to |r| <= 1e-11 of the reaction. Returns per increment
    (h, lateral stretch, stress (8, 6), ebar (8,), Newton iterations)."""
    nodes0, elements = brick_mesh(1, 1, 1)
    params = law.pack()[None, :]
    pattern = sparsity_pattern(elements, 8, HEX8)
    fixed = np.zeros((8, 3), dtype=bool)
    fixed[:, 0] = nodes0[:, 0] == 0.0
    fixed[:, 1] = nodes0[:, 1] == 0.0
    fixed[:, 2] = True
    free = np.flatnonzero(~fixed.ravel())
    top = nodes0[:, 2] == 1.0
    state = HexState.initial(1)
    nodes_n = nodes0.copy()
    records = []
    for h in np.exp(-final_strain * np.arange(1, n_increments + 1) / n_increments):
        nodes = nodes_n.copy()
        nodes[top, 2] = h
        for iteration in range(1, 30):  # noqa: B007 (used after the loop)
            f_int, k, result = internal_force_and_tangent(
                nodes, nodes_n, elements, params, state, 1e-3, pattern, True, HEX8
            )
            reaction = np.abs(f_int.reshape(8, 3)[top, 2]).sum()
            if np.abs(f_int[free]).max() <= 1e-11 * reaction:
                break
            du = np.linalg.solve(k.toarray()[np.ix_(free, free)], -f_int[free])
            nodes.ravel()[free] += du
        else:
            raise AssertionError("Newton did not converge")
        state = result.state
        nodes_n = nodes
        records.append(
            (h, nodes[1, 0], result.stress[0], state.equivalent_plastic_strain[0], iteration)
        )
    return records


def test_hex8_uniaxial_compression_follows_the_power_law():
    """Uniaxial compression of one F-bar Hex8 to 30 % true strain reproduces the analytic flow
    curve of the power law: |sigma_zz| = C (eps0 + ebar)^n with ebar = |ln(h/h0)| - J |sigma| / E
    (Hencky: the axial elastic log strain is tau_zz / E, tau = J sigma, J = h w^2 the volume
    ratio), the root taken by brentq; the lateral stresses vanish and the stress is uniform.

    Tolerance 1e-9 relative: Newton stops at |r| <= 1e-11 of the reaction, the return at 1e-15;
    the 1e-9 covers the amplification E / sigma ~ 300 of a stress error into ebar; the stress is
    uniform to 1e-10 (round-off, as the patch test). The Newton
    iteration converges within 6 iterations per increment (consistent tangent)."""
    law = POWER
    for h, w, stress, ebar, iterations in compress_one_element(law, 0.3, 15):
        axial = -stress[:, 2]
        jacobian = h * w * w
        size = axial.max()
        assert np.all(np.abs(stress[:, [0, 1, 3, 4, 5]]) <= 1e-9 * size)
        np.testing.assert_allclose(axial, axial[0], rtol=1e-10)

        def residual(e, h=h, jacobian=jacobian):
            return e - (-np.log(h) - jacobian * float(law.flow_stress(e)) / law.youngs_modulus)

        analytic_ebar = brentq(residual, 0.0, 1.0, xtol=1e-15)
        assert ebar == pytest.approx(np.full(8, analytic_ebar), rel=1e-9)
        assert axial[0] == pytest.approx(float(law.flow_stress(analytic_ebar)), rel=1e-9)
        assert iterations <= 6


def test_hex8_uniaxial_compression_of_perfect_plasticity():
    """J2 perfect plasticity: after yield |sigma_zz| = sigma_y exactly (the Cauchy yield
    condition), before it sigma_zz = E ln(h/h0) / J (Hencky elasticity, tau = J sigma); lateral
    stresses zero. Tolerance 1e-9 relative (the Newton residual 1e-11 of the reaction)."""
    law = PERFECT
    records = compress_one_element(law, 0.1, 100)
    yielded = 0
    for h, w, stress, ebar, _ in records:
        axial = -stress[:, 2]
        assert np.all(np.abs(stress[:, [0, 1, 3, 4, 5]]) <= 1e-9 * axial.max())
        if ebar[0] > 0.0:
            yielded += 1
            np.testing.assert_allclose(axial, law.yield_stress, rtol=1e-9)
            assert ebar[0] == pytest.approx(
                -np.log(h) - h * w * w * law.yield_stress / law.youngs_modulus, rel=1e-9
            )
        else:
            np.testing.assert_allclose(
                axial, -law.youngs_modulus * np.log(h) / (h * w * w), rtol=1e-9
            )
    # E |ln h| / J reaches sigma_y at |ln h| ~ 0.0025: increments 1 and 2 (0.001, 0.002) elastic
    assert yielded == 98


def test_hex8_refuses_inverted_elements_and_bad_shapes():
    """A Hex8 with its top and bottom faces swapped (negative volume) raises
    ElementInversionError naming the configuration; wrong array shapes raise ValueError."""
    nodes, elements = brick_mesh(1, 1, 1)
    params = POWER.pack()[None, :]
    flipped = elements[:, [4, 5, 6, 7, 0, 1, 2, 3]]
    with pytest.raises(ElementInversionError, match="t_n"):
        fbar_hex_forces(nodes, nodes, flipped, params, HexState.initial(1), 1e-3)
    squashed = nodes.copy()
    squashed[4:, 2] = -0.5
    with pytest.raises(ElementInversionError, match="current"):
        fbar_hex_forces(squashed, nodes, elements, params, HexState.initial(1), 1e-3)
    with pytest.raises(ValueError, match=r"elements must have shape \(m, 8\)"):
        fbar_hex_forces(nodes, nodes, elements[:, :4], params, HexState.initial(1), 1e-3)
    with pytest.raises(ValueError, match=r"state_n.elastic_left_cauchy_green must have shape"):
        fbar_hex_forces(nodes, nodes, elements, params, QuadState.initial(1), 1e-3)


@pytest.mark.parametrize("fbar", [True, False], ids=["fbar", "plain"])
def test_hex8_kernel_matches_numpy_twin(fbar):
    """Kernel vs the NumPy twin (shape functions and Jacobians by matrix inversion, G matrices,
    F-bar term as matrix products) on a plastic second increment of a distorted element:
    forces, tangent and stress to 1e-10 of their size, be and ebar to 1e-12 (round-off of two
    arithmetic orders of the same equations)."""
    nodes, elements = distorted_cube(9)
    nodes_n, state_n, current = plastic_history(POWER, nodes, elements, 4)
    params = POWER.pack()[None, :]
    result = fbar_hex_forces(current, nodes_n, elements, params, state_n, 1e-3, True, fbar)
    f_int, k, sigma, be, ebar = fbar_hex_twin(
        current,
        nodes_n,
        params[0],
        state_n.elastic_left_cauchy_green[0],
        state_n.equivalent_plastic_strain[0],
        1e-3,
        fbar,
    )
    assert np.all(ebar > state_n.equivalent_plastic_strain[0])
    np.testing.assert_allclose(result.internal_force[0], f_int, atol=1e-10 * np.abs(f_int).max())
    np.testing.assert_allclose(result.stiffness[0], k, atol=1e-10 * np.abs(k).max())
    np.testing.assert_allclose(result.stress[0], sigma, atol=1e-10 * np.abs(sigma).max())
    np.testing.assert_allclose(result.state.elastic_left_cauchy_green[0], be, atol=1e-12)
    np.testing.assert_allclose(result.state.equivalent_plastic_strain[0], ebar, atol=1e-12)
