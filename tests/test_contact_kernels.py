"""Contact kernels against their NumPy twins (tests/contact_twin.py); smoothness; bad input."""

import numpy as np
import pytest
from contact_twin import (
    narrow_twin,
    pairs_twin,
    plane_residual_twin,
    project_twin,
    segment_residual_twin,
    smooth_narrow_twin,
    traction_twin,
)

from mpfem.contact import (
    ArctanCoulomb,
    ContactParameterError,
    ContactSettings,
    ContactState,
    Frictionless,
    PenaltyCoulomb,
    PenaltyNormal,
    RigidPlane,
    body_boxes,
    candidate_pairs,
    contact_boundary,
    contact_forces,
    die_planes,
    find_masters,
    tributary_lengths,
)
from mpfem.contact.assemble import node_plane_residual, node_segment_residual, segment_lengths
from mpfem.contact.friction import tangential_traction
from mpfem.contact.geometry import project_on_segment
from mpfem.contact.smooth import GAUSS_POINTS, POINTS
from mpfem.material import LinearHardening
from mpfem.mesh import mesh_packing
from packings import lattice

LAW = LinearHardening(
    youngs_modulus=1000.0, poisson_ratio=0.3, yield_stress=1e6, hardening_modulus=0.0
)
FRICTIONS = [Frictionless(), ArctanCoulomb(0.25, 0.02), PenaltyCoulomb(0.25, 0.5)]


def arc_points(rng, shift):
    """Slave above/below a 4-segment arc p, a, b, q of a circle of radius 1 (body inside)."""
    angles = np.array([-0.3, -0.1, 0.1, 0.3]) + 0.02 * rng.standard_normal(4)
    master = np.column_stack([np.sin(angles), np.cos(angles)])  # clockwise in x: body below
    slave = np.array([rng.uniform(-0.12, 0.12), 1.0 + shift])
    return np.vstack([slave, master])


def test_projection_matches_twin():
    """Quadratic-formula projection = bisection on the collinearity condition (to 1e-10) for
    slaves above and below smoothly curved and kinked master arcs."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = arc_points(rng, rng.uniform(-0.02, 0.02))
        xi, gap, nx, ny = project_on_segment(x)
        xi_t, gap_t, n_t = project_twin(x)
        assert abs(xi - xi_t) < 1e-10 and abs(gap - gap_t) < 1e-10
        np.testing.assert_allclose([nx, ny], n_t, atol=1e-10)


@pytest.mark.parametrize("friction", FRICTIONS, ids=["none", "arctan", "penalty"])
def test_residuals_match_twin(friction):
    """Node-segment and node-plane contact forces and (xi, g, p, t_T) equal the twins to 1e-10
    relative, for random penetrations and slips (stick and slip branches both visited)."""
    rng = np.random.default_rng(1)
    packed = friction.pack()
    plane = np.array([0.1, -0.2, 0.6, 0.8])
    for _ in range(40):
        x = arc_points(rng, rng.uniform(-0.01, 0.002))
        xn = x + 1e-3 * rng.standard_normal(x.shape)
        data = np.array([2e4, 0.1, 0.5, rng.uniform(0, 50), rng.uniform(-20, 20), 0.01])
        force = np.empty((5, 2))
        info = node_segment_residual(x, xn, data, packed, force)
        force_t, info_t = segment_residual_twin(x, xn, data, packed)
        np.testing.assert_allclose(force, force_t, rtol=1e-10, atol=1e-10 * np.abs(force_t).max())
        np.testing.assert_allclose(info, info_t, rtol=1e-10, atol=1e-12)
        y = x[:1] - [0.0, 1.2]
        yn = xn[:1] - [0.0, 1.2]
        force = np.empty((1, 2))
        info = node_plane_residual(y, yn, plane, data, packed, force)
        force_t, info_t = plane_residual_twin(y[0], yn[0], plane, data, packed)
        np.testing.assert_allclose(force[0], force_t, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(info, info_t, rtol=1e-10, atol=1e-12)


def test_traction_matches_twin():
    """Friction kernel = twin for both laws, across stick and slip (exact formulas, 1e-12)."""
    for friction in FRICTIONS:
        for slip in np.linspace(-0.01, 0.01, 21):
            args = (friction.pack(), 30.0, slip, 0.1, 4.0, 2e3)
            assert abs(tangential_traction(*args) - traction_twin(*args)) < 1e-12 * 30


def compressed_lattice(n, seed):
    """Square lattice of n discs (d = 1 mm), centres drawn together by 2%, nodes jittered."""
    packing = lattice.tetragonal(n)
    mesh = mesh_packing(packing, fineness=8)
    rng = np.random.default_rng(seed)
    centres = mesh.body_centres[mesh.node_body]
    nodes = mesh.nodes - 0.02 * centres + 2e-3 * rng.standard_normal(mesh.nodes.shape)
    return mesh, contact_boundary(mesh, {m: LAW for m in mesh.materials}), nodes


def test_search_matches_brute_force():
    """Cell-grid pairs = all overlapping box pairs; faceted narrow phase (node-to-segment, the
    slave node in column 0 of the (n_slaves, POINTS) result, the other columns unused) = brute
    force over every slave and every segment of every other body (same master, same gap to
    1e-12) on a compressed 16-disc lattice."""
    mesh, boundary, nodes = compressed_lattice(16, 2)
    boxes = body_boxes(boundary, nodes, 0.05)
    found = candidate_pairs(boxes)
    np.testing.assert_array_equal(found[np.lexsort(found.T[::-1])], pairs_twin(boxes))
    rng = np.random.default_rng(5)
    random_boxes = rng.uniform(0, 10, (60, 2))
    random_boxes = np.hstack([random_boxes, random_boxes + rng.uniform(0.1, 2.0, (60, 2))])
    found = candidate_pairs(random_boxes)
    np.testing.assert_array_equal(found[np.lexsort(found.T[::-1])], pairs_twin(random_boxes))
    lengths = tributary_lengths(boundary, mesh.nodes)
    settings = ContactSettings(normal=PenaltyNormal(stiffness=1e4), surface="faceted")
    multiplier = np.zeros((len(lengths), POINTS))
    master, gap, _ = find_masters(boundary, nodes, lengths, multiplier, settings)
    assert master.shape == (boundary.n_segments, POINTS)
    assert np.all(master[:, 1:] == -1) and np.all(gap[:, 1:] == np.inf)
    master, gap = master[:, 0], gap[:, 0]
    master_t, gap_t = narrow_twin(boundary, nodes, settings.depth_limit)
    # not trivial: the lattice's 4 contacts hold at least POINTS active points each (16 with
    # POINTS = 2: two slave segments per side of each contact, two passes)
    assert np.count_nonzero(master >= 0) >= 4 * POINTS
    np.testing.assert_array_equal(master, master_t)
    np.testing.assert_allclose(gap[master >= 0], gap_t[master >= 0], atol=1e-12)


def test_smooth_search_matches_brute_force():
    """Smooth narrow phase (surface "smooth"): for every slave Gauss point on the
    Catmull-Rom curve of a compressed 4-disc lattice, the master segment and the gap equal a
    brute force over every segment of every other body, projecting by bisection on the
    closest-point condition (y - c(xi)) . c'(xi) = 0 of the Hermite-form curve
    (contact_twin.smooth_narrow_twin, independent of the kernels' Newton iteration). Gap to
    1e-12 mm: at the closest point the gap is stationary in xi, so the twin's bisection (60
    halvings of a 0.05 grid cell) leaves round-off only (measured 4e-16)."""
    mesh, boundary, nodes = compressed_lattice(4, 2)
    assert not boundary.corner.any()  # the twin's curve has no corners
    lengths = segment_lengths(boundary, mesh.nodes)
    settings = ContactSettings(normal=PenaltyNormal(stiffness=1e4), surface="smooth")
    multiplier = np.zeros((len(lengths), POINTS))
    master, gap, _ = find_masters(boundary, nodes, lengths, multiplier, settings)
    master_t, gap_t = smooth_narrow_twin(boundary, nodes, GAUSS_POINTS, settings.depth_limit)
    # not trivial: the lattice's 4 contacts hold at least POINTS active points each (16 with
    # POINTS = 2: two slave segments per side of each contact, two passes)
    assert np.count_nonzero(master >= 0) >= 4 * POINTS
    np.testing.assert_array_equal(master, master_t)
    np.testing.assert_allclose(gap[master >= 0], gap_t[master >= 0], atol=1e-12)


def test_tributary_lengths():
    """Tributary length = half the two boundary edges at each slave; they sum to the perimeter."""
    _, boundary, nodes = compressed_lattice(4, 0)
    edges = np.linalg.norm(nodes[boundary.segments[:, 1]] - nodes[boundary.segments[:, 0]], axis=1)
    lengths = tributary_lengths(boundary, nodes)
    np.testing.assert_allclose(lengths, 0.5 * (edges + edges[boundary.segment_previous]))
    per_body = np.bincount(boundary.segment_body, lengths)
    np.testing.assert_allclose(per_body, np.bincount(boundary.segment_body, edges), rtol=1e-13)


def test_force_is_continuous_across_a_vertex():
    """A slave pressed 4-10 um into a polygonal disc (vertices every 18 degrees on radius 0.5 mm,
    counter-clockwise) and slid across the vertex v2 in 4000 steps: on either side the active
    segment is the one with 0 <= xi <= 1, and the force on the slave never jumps by more than
    1e-3 of its size between steps (it turns smoothly with the averaged normal; plain
    closest-point projection would turn it by the full 18 degrees at the vertex, a jump of 31%).
    """
    angles = np.deg2rad(18.0) * np.arange(-2, 4)
    vertices = 0.5 * np.column_stack([np.cos(angles), np.sin(angles)])  # v0 .. v5, v2 at 0 deg
    data = np.array([1e4, 0.1, 1.0, 0.0, 0.0, 1.0])
    force = np.empty((5, 2))
    forces = []
    for angle in np.linspace(-0.1, 0.1, 4001):
        slave = 0.49 * np.array([np.cos(angle), np.sin(angle)])
        for first in (0, 1):  # segment v1 -> v2 (neighbours v0, v3) or v2 -> v3 (v1, v4)
            x = np.vstack([slave, vertices[first : first + 4]])
            xi, gap, _, _ = project_on_segment(x)
            if 0.0 <= xi <= 1.0:
                assert gap < 0
                node_segment_residual(x, x, data, Frictionless().pack(), force)
                forces.append(force[0].copy())
                break
    forces = np.array(forces)
    assert len(forces) == 4001
    jumps = np.linalg.norm(np.diff(forces, axis=0), axis=1)
    assert jumps.max() < 1e-3 * np.linalg.norm(forces, axis=1).min()


def test_bad_input_is_refused():
    """Clear ContactParameterError for bad laws, settings, planes, shapes and time steps."""
    with pytest.raises(ContactParameterError, match="coefficient"):
        ArctanCoulomb(-0.1)
    with pytest.raises(ContactParameterError, match="sliding_velocity"):
        ArctanCoulomb(0.1, 0.0)
    with pytest.raises(ContactParameterError, match="stiffness_factor"):
        PenaltyNormal(stiffness_factor=0.0)
    with pytest.raises(ContactParameterError, match="two_pass_weight"):
        ContactSettings(two_pass_weight=1.5)
    with pytest.raises(ContactParameterError, match="particle_friction"):
        ContactSettings(particle_friction=0.3)
    with pytest.raises(ContactParameterError, match="normal"):
        RigidPlane("p", (0, 0), (0, 0))
    with pytest.raises(ContactParameterError, match="top punch"):
        die_planes(1.0, -1.0)
    mesh, boundary, nodes = compressed_lattice(4, 0)
    planes = die_planes(2.0, 2.0)
    state = ContactState.initial(boundary.n_segments, 4)
    settings = ContactSettings()
    with pytest.raises(ContactParameterError, match="nodes must be"):
        contact_forces(boundary, nodes[:-1], nodes, planes, settings, state, 1.0)
    with pytest.raises(ContactParameterError, match="dt must be"):
        contact_forces(boundary, nodes, nodes, planes, settings, state, 0.0)
    with pytest.raises(ContactParameterError, match="state is for"):
        contact_forces(boundary, nodes, nodes, planes[:2], settings, state, 1.0)
    with pytest.raises(ContactParameterError, match="no material law"):
        contact_boundary(mesh, {})
