"""Smooth contact on the parabolic edges of Quad9 meshes (mpfem.contact.geometry EDGE_* codes,
mpfem.contact.boundary.quad9_edge_phantoms).

On a Quad9 mesh every boundary segment is half of an element edge, and the contact curve is the
element's own parabola through the edge's three nodes: these tests check it against the element
descriptor's shape functions (an independent implementation of the same map), its continuity,
the area it encloses against the elements' Gauss-integrated area, and the exact (complex-step)
tangent of a Gauss point on it against finite differences.
"""

import numpy as np
import pytest
from test_contact_smooth import FRICTIONS, facing_arcs, point_data

import packings
from mpfem.contact.boundary import body_areas, contact_boundary, quad9_edge_phantoms
from mpfem.contact.geometry import (
    EDGE_FIRST_HALF,
    EDGE_SECOND_HALF,
    segment_curve_point,
    spline_weights,
)
from mpfem.contact.smooth import gauss_point_residual
from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD9
from mpfem.mesh import mesh_packing
from mpfem.scene import paper_material

CU = paper_material("cu-packings-2d", "Cu")


def quad9_compact(fineness=6, rotation=0.25):
    """The 2 x 2 tetragonal Cu compact meshed with Quad9 and its contact boundary."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    mesh = mesh_packing(packing, fineness=fineness, order=2, rotation=rotation)
    return mesh, contact_boundary(mesh, {"Cu": CU.law})


def test_every_quad9_boundary_segment_is_an_edge_half():
    """contact_boundary gives a Quad9 mesh's segments the edge codes, alternating first and
    second halves (corner -> mid-edge node -> corner around each disc), and a segment from
    corner to corner (a boundary that is not made of whole Q9 edges) is refused."""
    mesh, boundary = quad9_compact()
    codes = boundary.phantom
    assert np.array_equal(codes[:, 0], codes[:, 1])
    assert set(np.unique(codes[:, 0])) == {EDGE_FIRST_HALF, EDGE_SECOND_HALF}
    assert np.all(codes[boundary.segment_next, 0] != codes[:, 0])
    segments = boundary.segments.copy()
    segments[0, 1] = segments[1, 1]
    with pytest.raises(ValueError, match="alternate corner and mid-edge"):
        quad9_edge_phantoms(segments, np.asarray(mesh.elements))


def test_contact_curve_is_the_element_edge():
    """At any eta on either half of a boundary edge, the contact curve's point is the Quad9
    element's isoparametric map (QUAD9.shape_functions at the edge's natural coordinate) and
    its tangent the map's derivative along the edge (scaled by 1/2: eta runs over half the
    edge), to 1e-13 mm, on a turned disc mesh with randomly moved nodes (the map of a
    distorted element)."""
    mesh, boundary = quad9_compact(rotation=0.3)
    rng = np.random.default_rng(2)
    nodes = np.asarray(mesh.nodes) + 0.01 * rng.standard_normal(np.shape(mesh.nodes))
    elements = np.asarray(mesh.elements)
    # the element and local edge (start corner, end corner, mid node) of every mid-edge node
    edge_of = {}
    for e, element in enumerate(elements):
        for start, end, middle in QUAD9.facets:
            edge_of[element[middle]] = (e, start, end)
    corners = np.asarray(QUAD9.reference_nodes)
    checked = 0
    for i, (a, b) in enumerate(boundary.segments):
        first = boundary.phantom[i, 0] == EDGE_FIRST_HALF
        middle = b if first else a
        e, start, end = edge_of[middle]
        element = elements[e]
        if first and element[start] != a:  # the edge runs the other way in this element
            start, end = end, start
        for eta in (0.0, 0.3, 0.8, 1.0):
            s = eta - 1.0 if first else eta  # -1 .. 1 from the segment's first corner
            natural = 0.5 * (1 - s) * corners[start] + 0.5 * (1 + s) * corners[end]
            shapes = QUAD9.shape_functions(natural[None, :])[0]
            derivatives = QUAD9.natural_derivatives(natural[None, :])[0]  # (2, 9)
            direction = 0.5 * (corners[end] - corners[start])
            point = shapes @ nodes[element]
            tangent = direction @ derivatives @ nodes[element]
            px, py, tx, ty = segment_curve_point(
                nodes, boundary.segments, boundary.segment_previous, boundary.segment_next,
                boundary.phantom, i, eta,
            )  # fmt: skip
            np.testing.assert_allclose([px, py], point, atol=1e-13)
            np.testing.assert_allclose([tx, ty], tangent, atol=1e-13)
            checked += 1
    assert checked == 4 * len(boundary.segments)


def test_edge_weights_partition_unity_and_join_smoothly_at_the_mid_node():
    """The edge weights are a partition of unity (sum w = 1, sum w' = sum w'' = 0, 1e-15); the
    first half ends where the second begins with the same tangent (the parabola is smooth
    through its mid node), while at the element corners the curve is only continuous (the
    two elements' parabolas meet at an angle there)."""
    w, dw, ddw = np.empty((4, 2)), np.empty((4, 2)), np.empty((4, 2))
    for code in (EDGE_FIRST_HALF, EDGE_SECOND_HALF):
        for xi in np.linspace(0.0, 1.0, 7):
            spline_weights(xi, code, code, w, dw, ddw)
            assert np.all(abs(w.sum(axis=0) - 1) < 1e-15)
            assert np.all(abs(dw.sum(axis=0)) < 1e-15) and np.all(abs(ddw.sum(axis=0)) < 1e-15)
    rng = np.random.default_rng(5)
    corner, middle, far = rng.standard_normal((3, 2))
    spline_weights(1.0, EDGE_FIRST_HALF, EDGE_FIRST_HALF, w, dw, ddw)
    first = np.array([[0, 0], corner, middle, far])
    end_point, end_tangent = np.sum(w * first, axis=0), np.sum(dw * first, axis=0)
    spline_weights(0.0, EDGE_SECOND_HALF, EDGE_SECOND_HALF, w, dw, ddw)
    second = np.array([corner, middle, far, [0, 0]])
    np.testing.assert_allclose(np.sum(w * second, axis=0), end_point, atol=1e-15)
    np.testing.assert_allclose(np.sum(dw * second, axis=0), end_tangent, atol=1e-15)
    np.testing.assert_allclose(end_point, middle, atol=1e-15)


@pytest.mark.parametrize("fineness", [4, 6, 12])
def test_area_inside_the_edges_is_the_elements_area(fineness):
    """The relative density's solid area (body_areas inside the contact curves) of a Quad9 mesh
    is the area of its elements (element_measures, the 3 x 3 Gauss rule, exact for the
    biquadratic map): the boundary integral of the parabolic edges and the area integral
    of the elements are the same number, to 1e-13 relative, per disc."""
    mesh, boundary = quad9_compact(fineness)
    areas = body_areas(boundary, np.asarray(mesh.nodes))
    cells = element_measures(QUAD9, np.asarray(mesh.nodes), np.asarray(mesh.elements))
    per_body = np.bincount(np.asarray(mesh.element_body), cells)
    np.testing.assert_allclose(areas, per_body, rtol=1e-13)


@pytest.mark.parametrize("law", ["none", "arctan", "penalty"])
def test_gauss_point_tangent_on_edges_matches_finite_differences(law):
    """The complex-step derivative of a Gauss point's force with both curves on element edges
    (slave a second half, master a first half) equals central differences (step 1e-7 mm) to
    1e-6 of its largest entry, as for the Catmull-Rom curves (tests/test_contact_smooth.py:
    truncation and round-off near 1e-9 relative, so 1e-6 fails only a wrong derivative)."""
    rng = np.random.default_rng(8)
    friction = FRICTIONS[law]
    x = facing_arcs(rng)
    xn = x.copy()
    xn[:4, 0] -= 0.01
    data = point_data()
    ends = np.array([EDGE_SECOND_HALF, EDGE_SECOND_HALF, EDGE_FIRST_HALF, EDGE_FIRST_HALF])

    def residual(points):
        force = np.empty((8, 2), dtype=points.dtype)
        info = gauss_point_residual(points, xn, 0.4, ends, data, friction.pack(), force)
        return force, info

    _, (xi, gap, pressure, _) = residual(x)
    assert -0.5 <= xi <= 1.5 and gap < 0.0 and pressure > 0.0
    exact = np.empty((16, 16))
    numeric = np.empty((16, 16))
    step = 1e-7
    for column in range(16):
        xc = x.astype(np.complex128)
        xc[column // 2, column % 2] += 1e-30j
        exact[:, column] = -residual(xc)[0].imag.ravel() / 1e-30
        plus, minus = x.copy(), x.copy()
        plus[column // 2, column % 2] += step
        minus[column // 2, column % 2] -= step
        numeric[:, column] = -(residual(plus)[0] - residual(minus)[0]).ravel() / (2 * step)
    assert np.abs(exact - numeric).max() < 1e-6 * np.abs(exact).max()
