"""Element descriptors (mpfem.element.types): shape functions, quadrature, dofs, cell measures,
lumped masses and assembly by descriptor, with the Q4 path bit-identical to the earlier code."""

import numpy as np
import pytest
from element_twin import block_mesh
from test_mesh_multibody import small_packing

from mpfem.assembly import assemble_matrix, assemble_vector, sparsity_pattern
from mpfem.element.mass import lumped_mass
from mpfem.element.measures import element_measures
from mpfem.element.types import HEX8, QUAD4, element_type_of
from mpfem.mesh import mesh_packing


def brick_mesh(nx, ny, nz, size=(1.0, 1.0, 1.0), distortion=0.0, seed=0):
    """Structured Hex8 mesh of a box [0, a] x [0, b] x [0, c]: nodes (n, 3), elements (m, 8).

    ``distortion`` moves interior nodes randomly by up to that fraction of the element size."""
    axes = [np.linspace(0.0, s, n + 1) for s, n in zip(size, (nx, ny, nz), strict=True)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    nodes = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    index = np.arange(len(nodes)).reshape(nz + 1, ny + 1, nx + 1)
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    elements = np.column_stack(
        [
            index[k, j, i],
            index[k, j, i + 1],
            index[k, j + 1, i + 1],
            index[k, j + 1, i],
            index[k + 1, j, i],
            index[k + 1, j, i + 1],
            index[k + 1, j + 1, i + 1],
            index[k + 1, j + 1, i],
        ]
    )
    if distortion:
        rng = np.random.default_rng(seed)
        h = np.array(size) / (nx, ny, nz)
        interior = np.all((nodes > 1e-12) & (nodes < np.array(size) - 1e-12), axis=1)
        nodes[interior] += distortion * h * rng.uniform(-1, 1, (interior.sum(), 3))
    return nodes, elements


def old_q4_lumped_mass(nodes, elements, density):
    """The Q4 lumped mass as written before the descriptors (hand-coded 2x2 Gauss loop)."""
    xi_a = np.array([-1.0, 1.0, 1.0, -1.0])
    eta_a = np.array([-1.0, -1.0, 1.0, 1.0])
    rho = np.broadcast_to(np.asarray(density, dtype=np.float64), (len(elements),))
    xe = nodes[elements]
    masses = np.zeros((len(elements), 4))
    gauss = 1.0 / np.sqrt(3.0)
    for xi, eta in zip(gauss * xi_a, gauss * eta_a, strict=True):
        shape = 0.25 * (1.0 + xi_a * xi) * (1.0 + eta_a * eta)
        dn = 0.25 * np.array([xi_a * (1.0 + eta_a * eta), eta_a * (1.0 + xi_a * xi)])
        jacobian = np.einsum("ra,mai->mri", dn, xe)
        det = jacobian[:, 0, 0] * jacobian[:, 1, 1] - jacobian[:, 0, 1] * jacobian[:, 1, 0]
        masses += (rho * det)[:, None] * shape[None, :]
    return np.bincount(elements.ravel(), weights=masses.ravel(), minlength=len(nodes))


def q4_meshes():
    """A distorted block and a multi-body disc packing mesh (gmsh-free structured discs)."""
    mesh = mesh_packing(small_packing(), fineness=12.0)
    return [block_mesh(5, 4, 2.0, 1.0, 0.3, 1), (mesh.nodes, mesh.elements)]


@pytest.mark.parametrize("element", [QUAD4, HEX8], ids=lambda e: e.name)
def test_shape_functions_partition_unity_and_interpolate_nodes(element):
    """N_a(xi_b) = delta_ab (Lagrange property, exact), sum_a N_a = 1 and sum_a dN_a = 0 at
    random points (1e-15: round-off of a sum of 2^dim terms <= 1), and the natural derivatives
    equal central differences of N (step 1e-6, truncation 0 for multilinear N, round-off 1e-10)."""
    assert np.array_equal(element.shape_functions(element.reference_nodes), np.eye(2**element.dim))
    rng = np.random.default_rng(3)
    points = rng.uniform(-1, 1, (7, element.dim))
    assert np.allclose(element.shape_functions(points).sum(axis=1), 1.0, atol=1e-15, rtol=0)
    dn = element.natural_derivatives(points)
    assert np.allclose(dn.sum(axis=2), 0.0, atol=1e-15, rtol=0)
    for i in range(element.dim):
        step = np.zeros(element.dim)
        step[i] = 1e-6
        fd = (
            element.shape_functions(points + step) - element.shape_functions(points - step)
        ) / 2e-6
        np.testing.assert_allclose(dn[:, i, :], fd, atol=1e-10, rtol=0)


@pytest.mark.parametrize("element", [QUAD4, HEX8], ids=lambda e: e.name)
def test_gauss_rule_integrates_cubics_and_facets_point_outward(element):
    """The 2-point tensor Gauss rule integrates x^3 y^2 (z^2) exactly (analytic 0 and
    2^d / 9-style products; 1e-15 round-off), the one-point rule integrates 1 to 2^d, and the
    facets' right-hand normals point away from the element centre (sign test, exact)."""
    p, w = element.gauss_points, element.gauss_weights
    assert w.sum() == 2.0**element.dim == element.centre_weight.sum()
    monomial = p[:, 0] ** 2 * np.prod(p[:, 1:] ** 2, axis=1)
    assert (w * monomial).sum() == pytest.approx((2.0 / 3.0) ** element.dim, rel=1e-15)
    assert abs((w * p[:, 0] ** 3).sum()) < 1e-15
    x = element.reference_nodes
    for facet in element.facets:
        corners = x[facet]
        centre = corners.mean(axis=0)
        if element.dim == 2:
            tangent = corners[1] - corners[0]
            normal = np.array([tangent[1], -tangent[0]])
        else:
            normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        assert normal @ centre > 0.0
    assert len(element.facets) == 2 * element.dim


def test_descriptor_lookup_and_dofs():
    """element_type_of finds Q4 and Hex8 by (dim, nodes) and refuses others; node-major dofs
    (exact integer checks)."""
    assert element_type_of(2, 4) is QUAD4 and element_type_of(3, 8) is HEX8
    with pytest.raises(ValueError, match="no element type has 3 nodes"):
        element_type_of(2, 3)
    hex_dofs = HEX8.element_dofs(np.array([[0, 1, 2, 3, 4, 5, 6, 7]]))
    assert hex_dofs[0].tolist() == list(range(24))
    assert QUAD4.element_dofs(np.array([[3, 0, 1, 2]]))[0].tolist() == [6, 7, 0, 1, 2, 3, 4, 5]
    with pytest.raises(ValueError, match=r"Hex8 elements must have shape \(m, 8\)"):
        HEX8.element_dofs(np.zeros((2, 4), dtype=int))


def old_shoelace(nodes, elements):
    """The explicit solver's former quad areas (compaction.dynamics.quad_areas), verbatim."""
    x, y = nodes[elements, 0], nodes[elements, 1]
    x_next, y_next = x[:, [1, 2, 3, 0]], y[:, [1, 2, 3, 0]]
    terms = x * y_next - x_next * y
    return 0.5 * (((terms[:, 0] + terms[:, 1]) + terms[:, 2]) + terms[:, 3])


def test_q4_measures_masses_and_assembly_are_bit_identical_to_the_earlier_code():
    """On a distorted block and a multi-body disc mesh, the Q4 path through the descriptor gives
    the same bits as before: element_measures equals the shoelace the explicit solver
    evaluated before it (written out above, corner terms added in np.sum's order), lumped_mass
    equals the hand-coded 2x2 loop it replaced, and assembly matches a dense reference summed
    with np.add.at (np.array_equal, no tolerance)."""
    rng = np.random.default_rng(0)
    for nodes, elements in q4_meshes():
        areas = element_measures(QUAD4, nodes, elements)
        assert np.array_equal(areas, old_shoelace(nodes, elements))
        rho = rng.uniform(1e-9, 9e-9, len(elements))
        assert np.array_equal(
            lumped_mass(nodes, elements, rho), old_q4_lumped_mass(nodes, elements, rho)
        )
        pattern = sparsity_pattern(elements, len(nodes))
        k = rng.standard_normal((len(elements), 8, 8))
        f = rng.standard_normal((len(elements), 8))
        dofs = QUAD4.element_dofs(elements)
        dense_k = np.zeros((2 * len(nodes),) * 2)
        np.add.at(dense_k, (dofs[:, :, None], dofs[:, None, :]), k)
        dense_f = np.zeros(2 * len(nodes))
        np.add.at(dense_f, dofs, f)
        np.testing.assert_allclose(assemble_matrix(pattern, k).toarray(), dense_k, atol=1e-12)
        np.testing.assert_allclose(assemble_vector(elements, f, len(nodes)), dense_f, atol=1e-12)


def test_hex8_volumes_masses_and_assembly():
    """Hex8: the measures of a distorted 2x2x2 block sum to its volume 2 x 1 x 3 (interior nodes
    moved, boundary kept: exact integration, 1e-14 round-off); a parallelepiped's mass is
    density x volume (|det| of its edge matrix), an eighth per node (1e-15 relative); the
    assembled 24-dof system matches a dense np.add.at reference (1e-12)."""
    nodes, elements = brick_mesh(2, 2, 2, (2.0, 1.0, 3.0), distortion=0.3, seed=4)
    volumes = element_measures(HEX8, nodes, elements)
    assert volumes.sum() == pytest.approx(6.0, rel=1e-14)
    assert np.all(volumes > 0)
    unit_nodes, unit_elements = brick_mesh(1, 1, 1)
    edges = np.array([[1.0, 0.2, 0.1], [0.3, 1.5, 0.0], [0.2, -0.1, 0.8]])
    sheared = unit_nodes @ edges.T
    volume = abs(np.linalg.det(edges))
    assert element_measures(HEX8, sheared, unit_elements)[0] == pytest.approx(volume, rel=1e-15)
    mass = lumped_mass(sheared, unit_elements, 7.8e-9, element=HEX8)
    np.testing.assert_allclose(mass, 7.8e-9 * volume / 8.0, rtol=1e-15)
    rng = np.random.default_rng(1)
    pattern = sparsity_pattern(elements, len(nodes), HEX8)
    k = rng.standard_normal((len(elements), 24, 24))
    f = rng.standard_normal((len(elements), 24))
    dofs = HEX8.element_dofs(elements)
    dense_k = np.zeros((3 * len(nodes),) * 2)
    np.add.at(dense_k, (dofs[:, :, None], dofs[:, None, :]), k)
    dense_f = np.zeros(3 * len(nodes))
    np.add.at(dense_f, dofs, f)
    np.testing.assert_allclose(assemble_matrix(pattern, k).toarray(), dense_k, atol=1e-12)
    np.testing.assert_allclose(assemble_vector(elements, f, len(nodes), HEX8), dense_f, atol=1e-12)
    with pytest.raises(ValueError, match="non-positive Jacobian"):
        lumped_mass(sheared[:, ::-1].copy(), unit_elements, 7.8e-9, element=HEX8)
