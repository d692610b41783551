"""Multi-body meshes of packings (mpfem.mesh.multibody) and their quality report."""

import numpy as np
import pytest
from skfem import Basis, ElementQuad1, Functional, MeshQuad

from mpfem.mesh import (
    MeshParameterError,
    MultiBodyMesh,
    divisions_for_fineness,
    element_count,
    mesh_packing,
    mesh_quality,
)
from packings.model import Die, Packing


def small_packing() -> Packing:
    """Four discs of three sizes and two materials, labels not in sorted order."""
    return Packing(
        die=Die(width=10.0, height=6.0),
        centres=np.array([[1.0, 1.0], [3.5, 1.5], [6.0, 2.0], [8.5, 3.5]]),
        radii=np.array([1.0, 1.5, 0.5, 1.5]),
        material=np.array(["ti", "cu", "ti", "cu"]),
    )


def test_bodies_materials_and_offsets_match_packing():
    """Body, material and offset arrays agree with the packing, body by body (exact).

    Offsets are cumulative counts; each body's boundary nodes lie on its own circle (1e-12
    relative: centre + r (cos, sin), round-off); labels map back through ``materials``.
    """
    packing = small_packing()
    mesh = mesh_packing(packing, fineness=12.0)
    assert mesh.n_bodies == 4
    assert mesh.materials == ("cu", "ti")
    assert np.array_equal(np.array(mesh.materials)[mesh.body_material], packing.material)
    for body in range(mesh.n_bodies):
        nodes, elements = mesh.body_nodes(body), mesh.body_elements(body)
        assert np.all(mesh.node_body[nodes] == body)
        assert np.all(mesh.element_body[elements] == body)
        assert np.all(np.isin(mesh.elements[elements], nodes))
        assert np.all(mesh.element_material[elements] == mesh.body_material[body])
        ring = mesh.nodes[mesh.boundary_nodes(body)] - packing.centres[body]
        distance = np.linalg.norm(ring, axis=1) / packing.radii[body]
        assert np.abs(distance - 1.0).max() < 1e-12
    assert np.array_equal(mesh.body_centres, packing.centres)
    assert np.array_equal(mesh.body_radii, packing.radii)


@pytest.mark.parametrize("kind", ["structured", "gmsh"])
def test_boundary_segments_form_one_counter_clockwise_loop_per_body(kind):
    """Each body's segments chain end-to-start into one closed loop enclosing the body's area.

    The loop's shoelace area is positive (counter-clockwise, body on the left) and equals the
    sum of the body's element areas to 1e-12 relative (exact tiling; round-off).
    """
    mesh = mesh_packing(small_packing(), fineness=10.0, kind=kind)
    areas = mesh.body_areas()
    for body in range(mesh.n_bodies):
        first, last = mesh.body_segment_start[body], mesh.body_segment_start[body + 1]
        segments = mesh.boundary_segments[first:last]
        assert np.all(mesh.segment_body[first:last] == body)
        assert np.array_equal(segments[:, 1], np.roll(segments[:, 0], -1))
        assert len(np.unique(segments[:, 0])) == len(segments)
        x, y = mesh.nodes[segments[:, 0]].T
        loop_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        assert loop_area > 0.0
        assert loop_area == pytest.approx(areas[body], rel=1e-12)


@pytest.mark.parametrize("kind", ["structured", "gmsh"])
def test_fineness_per_particle_gives_equal_counts(kind):
    """With a fineness, discs of radius 0.5, 1, 1.5 mm all get the same mesh (exact counts)."""
    mesh = mesh_packing(small_packing(), fineness=14.0, kind=kind)
    for start in (mesh.body_node_start, mesh.body_element_start, mesh.body_segment_start):
        assert len(set(np.diff(start).tolist())) == 1


def test_element_size_mode_counts_scale_with_radius_squared():
    """One element size for all: elements per disc ~ (r / h)^2, fitted exponent 2 +- 0.1.

    Radii 0.25..2 mm at h = 0.05 mm (fineness 10..80). The count m^2 + 4mk is pi f^2 / 4 up to
    rounding m and k to integers, which moves a count by up to ~8 % at the coarsest (85 for
    78.5 at f = 10) and shifts the exponent fitted over a factor 8 in r by about
    0.08 / ln 8 ~ 0.04; the band is 0.1. Counts are also checked exactly against the formula.
    """
    radii = np.array([0.25, 0.5, 1.0, 2.0])
    packing = Packing(
        die=Die(width=20.0, height=5.0),
        centres=np.stack([np.array([1.0, 3.0, 6.0, 11.0]), np.full(4, 2.5)], axis=1),
        radii=radii,
        material=np.full(4, "cu"),
    )
    mesh = mesh_packing(packing, element_size=0.05)
    counts = np.diff(mesh.body_element_start)
    expected = [element_count(*divisions_for_fineness(2.0 * r / 0.05)) for r in radii]
    assert np.array_equal(counts, expected)
    exponent = np.polyfit(np.log(radii), np.log(counts), 1)[0]
    assert exponent == pytest.approx(2.0, abs=0.1)


def test_quality_report_of_structured_packing_mesh():
    """Report figures: counts exact; area error = inscribed-polygon error (1e-12 relative).

    Fineness 20 is the (10, 5) mesh (300 elements, 40 circle nodes), the same for every body, so
    the per-body and total relative area errors both equal sin(2 pi / 40) / (2 pi / 40) - 1.
    Scaled Jacobian and aspect ratio thresholds are the specification's (> 0.5, < 3).
    """
    mesh = mesh_packing(small_packing(), fineness=20.0)
    quality = mesh_quality(mesh)
    assert (quality.n_bodies, quality.n_elements, quality.n_nodes) == (4, 1200, 4 * 321)
    assert quality.min_elements_per_body == quality.max_elements_per_body == 300
    polygon_error = np.sin(2.0 * np.pi / 40) / (2.0 * np.pi / 40) - 1.0
    assert quality.total_relative_area_error == pytest.approx(polygon_error, rel=1e-12)
    assert quality.max_relative_area_error == pytest.approx(-polygon_error, rel=1e-12)
    assert quality.min_scaled_jacobian > 0.5
    assert quality.max_aspect_ratio < 3.0


def test_element_areas_agree_with_scikit_fem():
    """Total and per-element areas equal scikit-fem's Q1 quadrature of 1 (independent code).

    scikit-fem integrates det J of the bilinear map with Gauss points, exact for the bilinear
    quad (det J is linear in each coordinate), so the two agree to round-off (1e-12 relative).
    """
    mesh = mesh_packing(small_packing(), fineness=8.0)
    skfem_mesh = MeshQuad(mesh.nodes.T, mesh.elements.T)
    basis = Basis(skfem_mesh, ElementQuad1())
    per_element = Functional(lambda w: 1.0 + 0.0 * w.x[0]).elemental(basis)
    assert np.allclose(per_element, mesh.element_areas(), rtol=1e-12, atol=0.0)


def test_element_areas_are_the_shoelace_bits_in_2d_and_brick_volumes_in_3d():
    """2D: element_areas holds the bits of the shoelace sum written out here (the code it
    replaced, np.roll and sum over the corners; np.array_equal). 3D: a brick of two
    undistorted Hex8 elements (a descriptor chosen from dim and element width) has the exact
    volumes a b c and body volume their sum; rel 1e-14 is the rounding of a 2x2x2 Gauss sum
    of det J (a few ulp), far below a wrong volume's error."""
    mesh = mesh_packing(small_packing(), fineness=8.0)
    x, y = mesh.nodes[mesh.elements, 0], mesh.nodes[mesh.elements, 1]
    shoelace = 0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)
    assert np.array_equal(mesh.element_areas(), shoelace)

    xs, ys, zs = (0.0, 0.7, 2.0), (0.0, 3.0), (0.0, 4.0)
    nodes = np.array([[a, b, c] for c in zs for b in ys for a in xs])

    def node(i: int, j: int, k: int) -> int:
        return i + 3 * j + 6 * k

    hexes = [
        [node(i + di, j, k) for k in (0, 1) for (di, j) in ((0, 0), (1, 0), (1, 1), (0, 1))]
        for i in (0, 1)
    ]
    brick = MultiBodyMesh(
        nodes=nodes,
        elements=np.array(hexes),
        element_body=[0, 0],
        element_material=[0, 0],
        materials=("cu",),
        node_body=np.zeros(len(nodes)),
        boundary_segments=np.zeros((0, 4)),
        segment_body=np.zeros(0),
        body_node_start=[0, len(nodes)],
        body_element_start=[0, 2],
        body_segment_start=[0, 0],
        body_centres=[[1.0, 1.5, 2.0]],
        body_radii=[1.0],
        body_material=[0],
    )
    np.testing.assert_allclose(brick.element_areas(), [0.7 * 12.0, 1.3 * 12.0], rtol=1e-14)
    np.testing.assert_allclose(brick.body_areas(), [24.0], rtol=1e-14)


def test_deterministic():
    """Same packing and settings give bit-identical arrays (both kinds)."""
    for kind in ("structured", "gmsh"):
        first = mesh_packing(small_packing(), fineness=9.0, kind=kind)
        second = mesh_packing(small_packing(), fineness=9.0, kind=kind)
        for name in ("nodes", "elements", "boundary_segments", "element_material"):
            assert np.array_equal(getattr(first, name), getattr(second, name))


def test_mesh_arrays_are_read_only():
    """The frozen mesh's arrays cannot be modified in place."""
    mesh = mesh_packing(small_packing(), fineness=6.0)
    with pytest.raises(ValueError):
        mesh.nodes[0, 0] = 0.0


def test_inconsistent_offsets_are_refused():
    """Building a MultiBodyMesh whose offsets disagree with node_body raises MeshParameterError."""
    mesh = mesh_packing(small_packing(), fineness=6.0)
    fields = {name: getattr(mesh, name) for name in mesh.__dataclass_fields__}
    fields["body_node_start"] = mesh.body_node_start + np.r_[0, 1, 1, 1, 0]
    with pytest.raises(MeshParameterError, match="node_body"):
        MultiBodyMesh(**fields)


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"fineness": 1.0}, "fineness"),
        ({"fineness": 201.0}, "fineness"),
        ({"fineness": float("nan")}, "fineness"),
        ({"kind": "delaunay"}, "unknown mesh kind"),
        ({"fineness": 10.0, "element_size": 0.1}, "only one"),
        ({"element_size": 2.0}, "particle 0"),
        ({"element_size": -1.0}, "element_size"),
        ({"kind": "gmsh", "target_elements": 300}, "structured"),
        ({"divisions": (3,)}, "pair"),
        ({"subdivide": True}, "gmsh"),
    ],
)
def test_bad_settings_raise(settings, message):
    """Bad settings raise MeshParameterError naming the problem, before any meshing."""
    with pytest.raises(MeshParameterError, match=message):
        mesh_packing(small_packing(), **settings)


def test_three_dimensional_and_broken_packings_raise():
    """A 3D packing or a non-positive radius is refused with MeshParameterError."""
    spheres = Packing(Die(2.0, 2.0, 2.0), np.ones((1, 3)), np.array([0.5]), np.array(["cu"]))
    with pytest.raises(MeshParameterError, match="2D"):
        mesh_packing(spheres)
    broken = Packing(Die(2.0, 2.0), np.ones((1, 2)), np.array([0.0]), np.array(["cu"]))
    with pytest.raises(MeshParameterError, match="particle 0"):
        mesh_packing(broken)


@pytest.mark.parametrize("kind", ["structured", "gmsh"])
def test_rotation_turns_every_particle_mesh_about_its_centre(kind):
    """``rotation`` turns each body's mesh rigidly by rotation x 2 pi / (its boundary nodes).

    Proves: node for node, (x - c) of the turned mesh equals the turn matrix applied to the
    unturned mesh's (x - c) to 1e-12 relative (round-off); connectivity and segments are
    unchanged, so element areas agree to 1e-12 relative and boundary nodes stay on the circle.
    """
    packing = small_packing()
    plain = mesh_packing(packing, fineness=9.0, kind=kind)
    turned = mesh_packing(packing, fineness=9.0, kind=kind, rotation=0.25)
    assert np.array_equal(plain.elements, turned.elements)
    assert np.array_equal(plain.boundary_segments, turned.boundary_segments)
    for body in range(plain.n_bodies):
        nodes = plain.body_nodes(body)
        angle = 0.25 * 2.0 * np.pi / len(plain.boundary_nodes(body))
        turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        centre, radius = packing.centres[body], packing.radii[body]
        expected = (plain.nodes[nodes] - centre) @ turn.T
        assert np.abs(turned.nodes[nodes] - centre - expected).max() < 1e-12 * radius
        ring = turned.nodes[turned.boundary_nodes(body)] - centre
        assert np.abs(np.linalg.norm(ring, axis=1) / radius - 1.0).max() < 1e-12
    assert np.allclose(turned.body_areas(), plain.body_areas(), rtol=1e-12, atol=0.0)


def test_rotation_moves_the_nodes_off_the_lattice_contact_points():
    """Unturned structured discs have a boundary node at 0 and 90 degrees (where tetragonal
    contacts sit); a quarter-spacing turn puts the nearest node a quarter spacing away (exact
    geometry, 1e-12 rad)."""
    packing = small_packing()
    for rotation, offset in ((0.0, 0.0), (0.25, 0.25)):
        mesh = mesh_packing(packing, fineness=12.0, rotation=rotation)
        ring = mesh.nodes[mesh.boundary_nodes(0)] - packing.centres[0]
        angles = np.arctan2(ring[:, 1], ring[:, 0])
        spacing = 2.0 * np.pi / len(angles)
        for direction in (0.0, 0.5 * np.pi):
            gap = np.abs(np.angle(np.exp(1j * (angles - direction)))).min()
            assert abs(gap - offset * spacing) < 1e-12


@pytest.mark.parametrize("rotation", [-0.1, 1.0, float("nan")])
def test_rotation_outside_the_node_spacing_is_refused(rotation):
    """A turn outside [0, 1) node spacings (or not a number) is refused, naming rotation."""
    with pytest.raises(MeshParameterError, match="rotation"):
        mesh_packing(small_packing(), fineness=8.0, rotation=rotation)
