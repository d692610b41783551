"""Second-order (Quad9) particle meshes: the O-grid, the multi-body mesh and the scene knob.

``[mesh] order = 2`` meshes every disc with the biquadratic Q9 of the same element size
(:func:`mpfem.mesh.disc.structured_unit_disc_quad9`): every boundary edge a parabola through
three points of the circle, so the meshed area converges at order 4 against the polygon's 2.
"""

import numpy as np
import pytest

import packings
from mpfem.compaction.measures import element_fields
from mpfem.compaction.model import build_model
from mpfem.element.measures import jacobian_determinants
from mpfem.element.types import QUAD9, element_type_of
from mpfem.mesh import mesh_packing
from mpfem.mesh.disc import (
    MeshParameterError,
    element_count,
    structured_unit_disc,
    structured_unit_disc_quad9,
)
from mpfem.scene import SceneError, build_scene, paper_material


def parabolic_disc_area(nodes: np.ndarray, boundary: np.ndarray) -> float:
    """The area inside the closed chain of parabolas through (corner, mid-edge, corner) triples
    of ``boundary`` (corners at even positions): the corner polygon (shoelace) plus, per edge,
    the parabolic segment over its chord, 4/3 of the triangle (corner, mid, corner) (Archimedes'
    quadrature of the parabola, the mid node at the edge's parameter 1/2)."""
    loop = nodes[boundary]
    corners, middles = loop[0::2], loop[1::2]
    following = np.roll(corners, -1, axis=0)
    polygon = 0.5 * np.sum(corners[:, 0] * following[:, 1] - following[:, 0] * corners[:, 1])
    d1, d2 = middles - corners, following - corners
    triangles = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    return float(polygon + 4.0 / 3.0 * triangles.sum())


@pytest.mark.parametrize(("m", "k"), [(3, 2), (6, 3), (12, 6)])
def test_quad9_disc_is_the_q4_grid_in_blocks_with_curved_edges(m, k):
    """The (m, k) Q9 disc has the (m, k) Q4 disc's element count, the (2 m, 2 k) Q4 disc's
    nodes, 8 m boundary nodes on the circle (to 1e-12), positive Jacobians at all nine Gauss
    points of every element, every node used, and an area equal to the parabola-bounded area of
    its boundary (to 1e-12: the interior edges cancel, an independent sum of its boundary)."""
    disc = structured_unit_disc_quad9(m, k)
    assert disc.elements.shape == (element_count(m, k), 9)
    assert len(disc.nodes) == len(structured_unit_disc(2 * m, 2 * k).nodes)
    assert len(disc.boundary) == 8 * m
    assert np.allclose(np.hypot(*disc.nodes[disc.boundary].T), 1.0, atol=1e-12)
    assert np.array_equal(np.unique(disc.elements), np.arange(len(disc.nodes)))
    assert jacobian_determinants(QUAD9, disc.nodes, disc.elements, QUAD9.gauss_points).min() > 0
    area = float(
        (
            jacobian_determinants(QUAD9, disc.nodes, disc.elements, QUAD9.gauss_points)
            @ QUAD9.gauss_weights
        ).sum()
    )
    assert area == pytest.approx(parabolic_disc_area(disc.nodes, disc.boundary), abs=1e-12)


def test_quad9_disc_area_converges_at_order_four():
    """The area lost to the parabolic edges falls as h^4 (halving h divides it by ~16; measured
    15.90 and 15.98 from m = 3 to 12), the Q4 polygon's as h^2 (measured 3.96 and 3.99): the
    observed orders lie within 0.2 of 4 and of 2."""
    losses, polygon = [], []
    for m in (3, 6, 12):
        disc = structured_unit_disc_quad9(m, m // 2 + 1)
        losses.append(np.pi - parabolic_disc_area(disc.nodes, disc.boundary))
        q4 = structured_unit_disc(m, m // 2 + 1)
        polygon.append(np.pi - parabolic_disc_area(q4.nodes, np.repeat(q4.boundary, 2)))
    orders = np.log2(np.array(losses[:-1]) / np.array(losses[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.2)
    orders = np.log2(np.array(polygon[:-1]) / np.array(polygon[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.2)


def test_order_two_packing_mesh():
    """mesh_packing(order=2) gives every disc the Q9 disc of its fineness: the Q4 mesh's
    element count, 9-node elements of the Quad9 descriptor, twice the boundary segments (one
    loop through corners and mid-edge nodes), and the same total area as its descriptor's
    measure (the multi-body assembly keeps the element order)."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    linear = mesh_packing(packing, fineness=8)
    quadratic = mesh_packing(packing, fineness=8, order=2, rotation=0.25)
    assert quadratic.elements.shape == (linear.n_elements, 9)
    assert element_type_of(2, quadratic.elements.shape[1]) is QUAD9
    assert len(quadratic.boundary_segments) == 2 * len(linear.boundary_segments)
    for body in range(quadratic.n_bodies):
        loop = quadratic.boundary_nodes(body)
        centre, radius = quadratic.body_centres[body], quadratic.body_radii[body]
        assert np.allclose(np.hypot(*(quadratic.nodes[loop] - centre).T), radius, atol=1e-12)
    assert quadratic.element_areas().sum() == pytest.approx(4 * np.pi, rel=1e-4)


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"order": 3}, "order must be one of"),
        ({"order": 2, "kind": "gmsh"}, "structured"),
    ],
)
def test_order_two_settings_are_checked(settings, message):
    """An element order other than 1 or 2, and order 2 with gmsh meshes, are refused."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    with pytest.raises(MeshParameterError, match=message):
        mesh_packing(packing, fineness=8, **settings)


@pytest.mark.parametrize(
    ("mesh", "solver", "message"),
    [
        ({"order": 3}, "implicit", "element order, 1"),
        ({"order": True}, "implicit", "element order, 1"),
        ({"order": 2, "kind": "gmsh"}, "implicit", "structured"),
        ({"order": 2, "accuracy": 0.05}, "implicit", "measured with Quad4"),
    ],
)
def test_scene_refuses_what_order_two_cannot_do(mesh, solver, message):
    """The scene names what an order-2 mesh cannot do: another order, gmsh, the Quad4 accuracy
    charts."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    with pytest.raises(SceneError, match=message):
        scene = build_scene(
            "unused.json",
            {"Cu": paper_material("cu-packings-2d", "Cu")},
            mesh={"fineness": 8, **mesh},
            loading={"target_density": 0.9},
            solver={"kind": solver},
        )
        build_model(scene, packing)


def test_element_fields_average_with_the_gauss_weights():
    """Q9 element fields are the Gauss-weighted means of the nine points (the element mean in
    the reference element): the field xi^2 gives 1/3, its exact mean (the rule is exact to
    degree 5), where the unweighted mean of the nine points would give 0.4."""
    xi = QUAD9.gauss_points[:, 0]
    plastic = np.tile(xi**2, (2, 1))
    stress = np.zeros((2, 9, 4))
    fields = element_fields(stress, plastic, QUAD9.gauss_weights)
    assert fields["equivalent_plastic_strain"] == pytest.approx([1 / 3, 1 / 3], abs=1e-14)
    assert element_fields(stress, plastic)["equivalent_plastic_strain"] == pytest.approx(
        [0.4, 0.4], abs=1e-14
    )


def test_plan_counts_the_quad9_mesh():
    """mpfem plan's arithmetic on the unit meshes (no meshing) gives the element, node and
    boundary segment counts and the solid area of the packing meshed with order 2 (exact
    counts; the area to 1e-12 relative, the same element measures summed in another order)."""
    from mpfem import plan

    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    scene = build_scene(
        "unused.json",
        {"Cu": paper_material("cu-packings-2d", "Cu")},
        mesh={"fineness": 8, "order": 2},
        loading={"target_density": 0.9},
    )
    sizes = plan.mesh_sizes(scene, packing)
    mesh = mesh_packing(packing, fineness=8, order=2, rotation=scene.mesh.rotation)
    assert (sizes.n_elements, sizes.n_nodes) == (mesh.n_elements, mesh.n_nodes)
    assert int(sizes.segments.sum()) == len(mesh.boundary_segments)
    assert sizes.solid_area == pytest.approx(mesh.element_areas().sum(), rel=1e-12)
