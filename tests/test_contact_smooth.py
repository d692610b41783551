"""Smooth contact kernels (mpfem.contact.smooth, the spline parts of mpfem.contact.geometry and
mpfem.contact.boundary): accuracy of the curve, C1 continuity, exact tangent, balance laws,
work-conjugate friction, the area inside the curves and the corner flags."""

import numpy as np
import pytest
from contact_twin import catmull_rom_twin

from mpfem.contact import (
    ArctanCoulomb,
    Frictionless,
    PenaltyCoulomb,
    segment_surface,
    smooth,
)
from mpfem.contact.assemble import node_segment_residual
from mpfem.contact.boundary import body_areas, boundary_corners
from mpfem.contact.geometry import project_on_spline, spline_weights
from mpfem.contact.smooth import gauss_point_residual
from mpfem.material import LinearHardening

LAW = LinearHardening(
    youngs_modulus=1000.0, poisson_ratio=0.3, yield_stress=1e6, hardening_modulus=0.0
)
DT = 0.01
FRICTIONS = {
    "none": Frictionless(),
    "arctan": ArctanCoulomb(0.3, sliding_velocity=0.05),
    "penalty": PenaltyCoulomb(0.3),
}
NO_CORNERS = np.zeros(4, dtype=np.bool_)


def circle(n, radius=1.0, phase=0.0):
    """n nodes counter-clockwise on a circle of ``radius`` mm about the origin."""
    theta = phase + 2 * np.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


def loop_surface(n):
    """Segment surface of one body whose boundary is the closed loop of nodes 0 .. n - 1."""
    index = np.arange(n)
    return segment_surface(
        n,
        np.column_stack([index, (index + 1) % n]),
        (index - 1) % n,
        (index + 1) % n,
        np.zeros(n, dtype=np.int64),
        np.array([0, n]),
        np.array([1000.0]),
    )


def test_spline_weights_are_catmull_rom():
    """spline_weights = the Hermite form of the uniform Catmull-Rom cubic
    (contact_twin.catmull_rom_twin) to 1e-14, with its first derivative; a partition of unity
    (sum w = 1, sum w' = 0) to 1e-15; with corner flags the end tangent is the chord
    (c'(0) = b - a at a corner a)."""
    rng = np.random.default_rng(0)
    points = rng.standard_normal((4, 2))
    w, dw, ddw = np.empty((4, 2)), np.empty((4, 2)), np.empty((4, 2))
    for xi in np.linspace(0.0, 1.0, 11):
        spline_weights(xi, False, False, w, dw, ddw)
        c, t = catmull_rom_twin(points, xi)
        np.testing.assert_allclose(np.sum(w * points, axis=0), c, atol=1e-14)
        np.testing.assert_allclose(np.sum(dw * points, axis=0), t, atol=1e-14)
        assert np.all(abs(w.sum(axis=0) - 1) < 1e-15) and np.all(abs(dw.sum(axis=0)) < 1e-15)
        assert np.all(abs(ddw.sum(axis=0)) < 1e-14)
    _, a, b, _ = points
    spline_weights(0.0, True, False, w, dw, ddw)
    np.testing.assert_allclose(np.sum(dw * points, axis=0), b - a, atol=1e-15)
    spline_weights(1.0, False, True, w, dw, ddw)
    np.testing.assert_allclose(np.sum(dw * points, axis=0), b - a, atol=1e-15)


def circle_gap_error(n, rng):
    """Largest |g - (|y| - R)| and |n - y / |y|| over points y within 1% of R = 1 mm of a circle
    polygon of n nodes, each projected on the Catmull-Rom curve of the segment it faces."""
    nodes = circle(n)
    w = np.empty((4, 2))
    gap_error = normal_error = 0.0
    for k in range(n):
        neighbours = nodes[[(k - 1) % n, k, (k + 1) % n, (k + 2) % n]]
        for _ in range(8):
            phi = 2 * np.pi * (k + rng.uniform()) / n
            y = (1 + rng.uniform(-0.01, 0.01)) * np.array([np.cos(phi), np.sin(phi)])
            xi, gap, nx, ny = project_on_spline(np.vstack([y, neighbours]), False, False, w)
            assert 0.0 <= xi <= 1.0
            radius = np.linalg.norm(y)
            gap_error = max(gap_error, abs(gap - (radius - 1.0)))
            normal_error = max(normal_error, np.hypot(nx - y[0] / radius, ny - y[1] / radius))
    return gap_error, normal_error


def test_gap_on_a_circle_converges_at_fourth_order():
    """Gap of points near a circle projected on the Catmull-Rom curve of its n-gon, against the
    exact distance |y| - R: the error falls like h^4 (measured orders 3.99 from n = 16 to 32
    and 4.00 from 32 to 64; errors 5.5e-4, 3.5e-5, 2.2e-6 mm at R = 1 mm), the normal's like
    h^3 (measured 2.99, 2.99). Uniform Catmull-Rom on uniform nodes of a circle is symmetric
    about each segment's midpoint, so the odd h^3 radial term cancels; a polygon (faceted
    surface) would give h^2. Asserted: orders within 0.2 of 4 and 3 (the departure from 4 is
    1e-2 here and 6e-2 from n = 8 to 16, where the mesh is pre-asymptotic)."""
    rng = np.random.default_rng(1)
    errors = np.array([circle_gap_error(n, rng) for n in (16, 32, 64)])
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all(np.abs(orders[:, 0] - 4.0) < 0.2), orders
    assert np.all(np.abs(orders[:, 1] - 3.0) < 0.2), orders


def test_projection_is_continuous_across_a_node():
    """A slave point on the normal line of a shared node of a randomly perturbed 12-node loop
    (node jitter 5% of the radius), at distances -2% .. +2% of R: projected on the segment
    ending at the node it finds xi = 1, on the segment starting there xi = 0, and both give the
    same gap and normal. The curve is C1 (both pieces have the tangent (x_q - x_p) / 2 at the
    node), so the two projections are the same point: agreement to 1e-13 mm / 1e-13 (round-off
    of a Newton solve converged to 1e-12 steps, which then takes one more, quadratic, step).
    Then the point slides along the curve's tangent through the node: xi runs up to 1 on the
    first segment and on from 0 on the next, and the gap changes across the switch by no more
    than between any two other neighbouring positions (no jump)."""
    rng = np.random.default_rng(2)
    n = 12
    nodes = circle(n) + 0.05 * rng.standard_normal((n, 2))
    w = np.empty((4, 2))
    for k in range(n):
        before = nodes[[(k - 2) % n, (k - 1) % n, k, (k + 1) % n]]  # segment k-1 -> k
        after = nodes[[(k - 1) % n, k, (k + 1) % n, (k + 2) % n]]  # segment k -> k+1
        tangent = 0.5 * (nodes[(k + 1) % n] - nodes[(k - 1) % n])
        tangent /= np.linalg.norm(tangent)
        normal = np.array([tangent[1], -tangent[0]])
        for distance in (-0.02, -0.005, 0.005, 0.02):
            y = nodes[k] + distance * normal
            xi_1, gap_1, *n_1 = project_on_spline(np.vstack([y, before]), False, False, w)
            xi_0, gap_0, *n_0 = project_on_spline(np.vstack([y, after]), False, False, w)
            assert abs(xi_1 - 1) < 1e-13 and abs(xi_0) < 1e-13
            assert abs(gap_1 - distance) < 1e-13 and abs(gap_0 - distance) < 1e-13
            np.testing.assert_allclose(n_1, normal, atol=1e-13)
            np.testing.assert_allclose(n_0, normal, atol=1e-13)
        gaps, sides = [], []
        # 200 positions: s = 0 (exactly on the node's normal line) is left out, where round-off
        # may put xi at 1 + 1e-16 on one segment and -1e-17 on the other
        for s in np.linspace(-0.01, 0.01, 200):
            y = nodes[k] + s * tangent - 0.01 * normal
            xi, gap, _, _ = project_on_spline(np.vstack([y, before]), False, False, w)
            side = 0
            if not 0.0 <= xi <= 1.0:
                xi, gap, _, _ = project_on_spline(np.vstack([y, after]), False, False, w)
                side = 1
            assert 0.0 <= xi <= 1.0
            gaps.append(gap)
            sides.append(side)
        sides = np.array(sides)
        assert sides[0] == 0 and sides[-1] == 1 and np.all(np.diff(sides) >= 0)
        jumps = np.abs(np.diff(gaps))
        switch = np.flatnonzero(np.diff(sides))[0]
        assert jumps[switch] <= 1.01 * np.delete(jumps, switch).max() + 1e-15


def facing_arcs(rng, overlap=0.01, jitter=1e-3, spacing=0.2):
    """Points [p_s, a_s, b_s, q_s, p, a, b, q] (8, 2) of a slave segment on the bottom of a
    disc of radius 1 mm centred at (0, 2 - overlap) and a master segment on the top of the disc
    of radius 1 mm at the origin, both counter-clockwise around their own body, ``spacing`` rad
    apart, jittered by ``jitter`` mm: the slave's Gauss points project inside a -> b."""
    steps = spacing * np.array([-1.5, -0.5, 0.5, 1.5])
    slave = np.column_stack(
        [np.cos(1.5 * np.pi + steps), 2 - overlap + np.sin(1.5 * np.pi + steps)]
    )
    master = np.column_stack([np.cos(0.5 * np.pi + steps), np.sin(0.5 * np.pi + steps)])
    return np.vstack([slave, master]) + jitter * rng.standard_normal((8, 2))


def point_data(traction_n=0.0):
    """Data vector [eps_N (MPa/mm), J (mm), w, lambda (MPa), t_T,n (MPa), dt (s)]."""
    return np.array([2e4, 0.05, 0.5, 0.0, traction_n, DT])


def residual(x, xn, eta, friction, data):
    """Force (8, 2) of one Gauss point and (xi, g, p, t_T), float64 or complex128 x."""
    force = np.empty((8, 2), dtype=x.dtype)
    info = gauss_point_residual(x, xn, eta, NO_CORNERS, data, friction.pack(), force)
    return force, info


@pytest.mark.parametrize(
    ("law", "slide"),
    [("none", 0.01), ("arctan", 2e-4), ("arctan", 0.01), ("penalty", 1e-6), ("penalty", 0.01)],
    ids=["frictionless", "arctan-creep", "arctan-sliding", "penalty-stick", "penalty-slip"],
)
def test_gauss_point_tangent_matches_finite_differences(law, slide):
    """The complex-step derivative of gauss_point_residual (what the kernel assembles) equals
    central differences (step 1e-7 mm) to 1e-6 of its largest entry, for every 16 x 16 entry,
    at all POINTS-independent eta = 0.2 and 0.7: truncation O(step^2 f''') ~ 1e-9 and round-off
    1e-16 |f| / step ~ 1e-9 relative, so 1e-6 fails only a wrong linearisation. The slave
    moved by ``slide`` mm along x since t_n: the arctan law in its creep (slip / (dt v_c) =
    0.4) and sliding (20) ranges, the penalty law on its stick (trial |t_T| < mu p) and slip
    branches (checked)."""
    rng = np.random.default_rng(3)
    friction = FRICTIONS[law]
    x = facing_arcs(rng)
    xn = x.copy()
    xn[:4, 0] -= slide
    data = point_data()
    step = 1e-7
    for eta in (0.2, 0.7):
        _, (xi, gap, pressure, traction) = residual(x, xn, eta, friction, data)
        assert 0.0 <= xi <= 1.0 and gap < 0.0 and pressure > 0.0
        if law == "penalty":
            assert (abs(traction) < 0.3 * pressure) == (slide < 1e-3)
        exact = np.empty((16, 16))
        numeric = np.empty((16, 16))
        for column in range(16):
            xc = x.astype(np.complex128)
            xc[column // 2, column % 2] += 1e-30j
            exact[:, column] = -residual(xc, xn, eta, friction, data)[0].imag.ravel() / 1e-30
            plus, minus = x.copy(), x.copy()
            plus[column // 2, column % 2] += step
            minus[column // 2, column % 2] -= step
            difference = (
                residual(plus, xn, eta, friction, data)[0]
                - residual(minus, xn, eta, friction, data)[0]
            )
            numeric[:, column] = -difference.ravel() / (2 * step)
        assert np.abs(exact - numeric).max() < 1e-6 * np.abs(exact).max()


@pytest.mark.parametrize("law", ["none", "arctan"])
def test_gauss_point_forces_balance(law):
    """One Gauss point's forces on its 8 nodes: they sum to zero (both weight sets are a
    partition of unity: the slave gets W_k f, the master -w_k f), to 1e-13 of |f|. Moment about
    the origin: sum x_k x F_k = (y - c(xi)) x f, and at a closest point y - c = g n, so it is
    g n x f = w J g t_T (n x t = 1): zero for frictionless contact (to 1e-13 |x| |f|), and for
    friction exactly the gap times the friction force (to 1e-12 relative), not zero: the slave
    is pushed at y, the master at c(xi), a gap apart along the normal; the net torque vanishes
    as the penalty gap does."""
    rng = np.random.default_rng(4)
    friction = FRICTIONS[law]
    for _ in range(20):
        x = facing_arcs(rng, overlap=rng.uniform(0.015, 0.03))
        xn = x.copy()
        xn[:4] -= 1e-3 * rng.standard_normal(2)
        data = point_data()
        force, (_, gap, pressure, traction) = residual(x, xn, rng.uniform(), friction, data)
        assert pressure > 0.0
        size = np.abs(force).max()
        assert np.abs(force.sum(axis=0)).max() < 1e-13 * size
        moment = np.sum(x[:, 0] * force[:, 1] - x[:, 1] * force[:, 0])
        expected = data[2] * data[1] * gap * traction
        if law == "none":
            assert abs(moment) < 1e-13 * 2 * size
        else:
            assert abs(expected) > 1e-6 * size
            assert abs(moment - expected) < 1e-12 * abs(expected)


def friction_work(kernel, x, xn, arctan):
    """Work over the step of the friction part of one contact's node forces,
    sum_k (F_k(arctan) - F_k(frictionless)) . (x_k - x_k,n) (N mm / mm; the pressure does not
    depend on the friction law, so the difference is the friction force alone), and the
    kernel's (xi, g, p, t_T)."""
    with_friction, info = kernel(x, xn, arctan)
    frictionless, _ = kernel(x, xn, Frictionless())
    return np.sum((with_friction - frictionless) * (x - xn)), info


def random_motion(rng, x):
    """x at t_n: every node moved back by a random offset of random size 1e-4 .. 3e-2 mm."""
    return x - 10 ** rng.uniform(-4, -1.5) * rng.standard_normal(x.shape)


def test_smooth_friction_is_work_conjugate():
    """Random motions of the 8 nodes of one Gauss point (offsets 1e-4 .. 3e-2 mm, a tenth of a
    segment) with the arctan law: the friction part of the node forces does the work
    w J t_T dg_T over the step, dg_T = t . (sum W_k dy_k - sum w_k(xi) dx_k) the slip the law
    sees (recomputed here from the Hermite form of the curve, contact_twin.catmull_rom_twin,
    to 1e-10 relative), and
    t_T = -mu p (2/pi) arctan(dg_T / (dt v_c)) opposes it, so the dissipation, minus that
    work, is >= 0 for every sample (none may fail: it is an identity of the kernel, not a
    statistical property). The faceted counterpart is the next test."""
    rng = np.random.default_rng(6)
    arctan = ArctanCoulomb(0.3, sliding_velocity=1e-3)
    data = point_data()
    checked = 0
    for _ in range(2000):
        x = facing_arcs(rng, overlap=0.02)
        xn = random_motion(rng, x)
        eta = rng.uniform()

        def kernel(x, xn, friction, eta=eta):
            return residual(x, xn, eta, friction, data)

        work, (xi, _, pressure, traction) = friction_work(kernel, x, xn, arctan)
        if not (0.0 <= xi <= 1.0 and pressure > 0.0):
            continue
        checked += 1
        slave_motion, _ = catmull_rom_twin(x[:4] - xn[:4], eta)
        master_motion, _ = catmull_rom_twin(x[4:] - xn[4:], xi)
        _, tangent = catmull_rom_twin(x[4:], xi)
        slip = (tangent / np.linalg.norm(tangent)) @ (slave_motion - master_motion)
        law = -0.3 * pressure * (2 / np.pi) * np.arctan(slip / (DT * 1e-3))
        assert abs(traction - law) <= 1e-10 * abs(law)
        assert abs(work - data[2] * data[1] * traction * slip) <= 1e-10 * abs(work) + 1e-18
        assert work <= 0.0
    assert checked > 1500


def test_faceted_friction_can_create_energy():
    """The faceted (node-to-segment) friction is not work-conjugate: its slip is measured
    against the master material point the slave faced at t_n (xi_n), while its force acts at
    the current xi, so for some motions the friction part of the node forces does positive work
    (negative dissipation), which the work-conjugate smooth contact excludes (test above). On a
    straight master moving along itself the two slips differ only by the factor L / L_n and
    keep their sign; it takes rotating or bending master motions: among 20000 random motions
    (the distribution above, a slave node 3 um deep under the chord of the same master arc)
    more than one gives positive friction work (measured 8 of 20000, the largest +4.6e-4
    N mm / mm against a median friction work of 5.4e-4). This test documents the defect the smooth
    surface removes; it fails if the faceted kernel becomes work-conjugate."""
    rng = np.random.default_rng(6)
    arctan = ArctanCoulomb(0.3, sliding_velocity=1e-3)
    data = point_data()
    master = facing_arcs(rng, overlap=0.005, jitter=0.0)[4:]
    created = 0
    for _ in range(20000):
        x = np.vstack([[rng.uniform(-0.09, 0.09), 0.992], master])
        xn = random_motion(rng, x)

        def kernel(x, xn, friction):
            force = np.empty((5, 2))
            info = node_segment_residual(x, xn, data, friction.pack(), force)
            return force, info

        work, (xi, _, pressure, _) = friction_work(kernel, x, xn, arctan)
        if 0.0 <= xi <= 1.0 and pressure > 0.0 and work > 0.0:
            created += 1
    assert created > 1


def test_area_inside_the_curve_converges_at_fourth_order():
    """body_areas of an n-gon inscribed in a circle of radius R = 1 mm: inside the polygon
    (smooth=False) it is the polygon's area n R^2 sin(2 pi / n) / 2 to 1e-14 (shoelace, exact
    up to round-off); inside the Catmull-Rom curve it converges to pi R^2 like h^4 (measured
    orders 3.99 from n = 16 to 32, 4.00 from 32 to 64; errors 1.9e-3, 1.2e-4, 7.3e-6 mm^2, the
    polygon's 8.0e-2, 2.0e-2, 5.0e-3 at order 2). The area's error is the integral of the radial
    error, h^4 as the gap's (test above). Asserted: orders within 0.1 of 4 (three-point Gauss
    quadrature is exact for the degree-5 integrand, so nothing but the curve limits it), and
    the curve's area beats the polygon's at every n."""
    errors = []
    for n in (16, 32, 64):
        nodes = circle(n, phase=0.3)
        surface = loop_surface(n)
        polygon = body_areas(surface, nodes, smooth=False)[0]
        assert abs(polygon - 0.5 * n * np.sin(2 * np.pi / n)) < 1e-14
        errors.append(abs(body_areas(surface, nodes)[0] - np.pi))
        assert errors[-1] < 0.05 * (np.pi - polygon)
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(np.abs(orders - 4.0) < 0.1), orders


def half_disc(arc, cut):
    """Upper half disc of radius 1 mm: ``arc`` + 1 nodes counter-clockwise from (1, 0) over the
    top to (-1, 0), then ``cut`` - 1 interior nodes back along the diameter y = 0."""
    theta = np.pi * np.arange(arc + 1) / arc
    top = np.column_stack([np.cos(theta), np.sin(theta)])
    line = np.column_stack([np.linspace(-1.0, 1.0, cut + 1)[1:-1], np.zeros(cut - 1)])
    return np.vstack([top, line])


def spline_points(surface, nodes, corner, segment, xi):
    """Point of the Catmull-Rom curve of ``segment`` at xi with the given corner flags."""
    w, dw, ddw = np.empty((4, 2)), np.empty((4, 2)), np.empty((4, 2))
    following = surface.segment_next[segment]
    spline_weights(xi, corner[segment], corner[following], w, dw, ddw)
    local = [
        surface.segments[surface.segment_previous[segment], 0],
        surface.segments[segment, 0],
        surface.segments[segment, 1],
        surface.segments[following, 1],
    ]
    return np.sum(w * nodes[local], axis=0)


def test_corner_flags_keep_a_cut_straight():
    """Half disc (16 arc segments, 8 on the cut): boundary_corners flags exactly the two ends of
    the diameter (90-degree turns, above CORNER_ANGLE; the arc turns by 11.25 degrees). With the
    flags the curve of every segment on the cut stays on the line y = 0 (to 1e-15 mm: the
    phantom neighbour 2 x_a - x_b of a corner lies on the line, as do all the real ones);
    without them the end segments of the cut bulge off it (measured 1.4e-2 mm; asserted
    > 1e-3: the Catmull-Rom tangent at the corner points between the cut and the arc). The
    area inside the flagged curve converges to pi / 2 at order 3 only (errors -5.9e-3,
    -6.9e-4, -8.2e-5, -1.0e-5 mm^2 at 8, 16, 32, 64 arc segments, orders 3.10, 3.06, 3.03),
    not 4 as for the whole disc: at a corner the arc's end tangent is the chord, an O(h)
    error of direction over the corner segment. Asserted: orders within 0.2 of 3 from 16 to 64
    (so a half disc's curve area is not half its whole disc's at the same spacing)."""
    arc, cut = 16, 8
    nodes = half_disc(arc, cut)
    n = len(nodes)
    index = np.arange(n)
    segments = np.column_stack([index, (index + 1) % n])
    corner = boundary_corners(nodes, segments, (index - 1) % n)
    assert np.array_equal(np.flatnonzero(corner), [0, arc])
    surface = segment_surface(
        n, segments, (index - 1) % n, (index + 1) % n, np.zeros(n, dtype=np.int64),
        np.array([0, n]), np.array([1000.0]), corner=corner,
    )  # fmt: skip
    on_cut = range(arc, n)
    samples = np.linspace(0.0, 1.0, 21)
    flagged = [spline_points(surface, nodes, corner, i, xi)[1] for i in on_cut for xi in samples]
    assert np.abs(flagged).max() < 1e-15
    plain = np.zeros(n, dtype=np.bool_)
    bulge = [spline_points(surface, nodes, plain, i, xi)[1] for i in on_cut for xi in samples]
    assert np.abs(bulge).max() > 1e-3
    errors = []
    for arc in (16, 32, 64):
        nodes = half_disc(arc, arc // 2)
        n = len(nodes)
        index = np.arange(n)
        segments = np.column_stack([index, (index + 1) % n])
        surface = segment_surface(
            n, segments, (index - 1) % n, (index + 1) % n, np.zeros(n, dtype=np.int64),
            np.array([0, n]), np.array([1000.0]),
            corner=boundary_corners(nodes, segments, (index - 1) % n),
        )  # fmt: skip
        errors.append(body_areas(surface, nodes)[0] - 0.5 * np.pi)
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(np.abs(orders - 3.0) < 0.2), orders


gauss_plane_residual = smooth.gauss_plane_residual  # Gauss points against rigid planes (2D)
FLOOR = np.array([0.0, 0.0, 0.0, 1.0])  # the plane y = 0, normal +y


def floor_arc(rng, overlap=0.01, jitter=1e-3, spacing=0.2):
    """Nodes [p_s, a_s, b_s, q_s] (4, 2) of a slave segment at the bottom of a disc of radius
    1 mm centred at (0, 1 - overlap), counter-clockwise, jittered by ``jitter`` mm."""
    angles = 1.5 * np.pi + spacing * np.array([-1.5, -0.5, 0.5, 1.5])
    arc = np.column_stack([np.cos(angles), 1 - overlap + np.sin(angles)])
    return arc + jitter * rng.standard_normal((4, 2))


def plane_residual(x, xn, eta, friction, data):
    """Force (4, 2) of one Gauss point on the floor and (g, p, t_T)."""
    force = np.empty((4, 2), dtype=x.dtype)
    info = gauss_plane_residual(x, xn, eta, NO_CORNERS, FLOOR, data, friction.pack(), force)
    return force, info


@pytest.mark.parametrize(
    ("law", "slide"),
    [("none", 0.01), ("arctan", 2e-4), ("arctan", 0.01), ("penalty", 1e-6), ("penalty", 0.01)],
    ids=["frictionless", "arctan-creep", "arctan-sliding", "penalty-stick", "penalty-slip"],
)
def test_gauss_plane_tangent_matches_finite_differences(law, slide):
    """gauss_plane_residual: complex-step derivative against central differences (step 1e-7 mm)
    to 1e-6 of its largest entry, every 8 x 8 entry, eta = 0.2 and 0.7, the laws and branches
    of the body-body test above (same error budget: ~1e-9 truncation and round-off). The gap
    is the plane distance of the Gauss point on the Hermite-form curve (to 1e-14 mm)."""
    rng = np.random.default_rng(7)
    friction = FRICTIONS[law]
    x = floor_arc(rng)
    xn = x.copy()
    xn[:, 0] -= slide
    data = point_data()
    step = 1e-7
    for eta in (0.2, 0.7):
        _, (gap, pressure, traction) = plane_residual(x, xn, eta, friction, data)
        point, _ = catmull_rom_twin(x, eta)
        assert abs(gap - point[1]) < 1e-14 and pressure > 0.0
        if law == "penalty":
            assert (abs(traction) < 0.3 * pressure) == (slide < 1e-3)
        exact = np.empty((8, 8))
        numeric = np.empty((8, 8))
        for column in range(8):
            xc = x.astype(np.complex128)
            xc[column // 2, column % 2] += 1e-30j
            exact[:, column] = -plane_residual(xc, xn, eta, friction, data)[0].imag.ravel() / 1e-30
            plus, minus = x.copy(), x.copy()
            plus[column // 2, column % 2] += step
            minus[column // 2, column % 2] -= step
            difference = (
                plane_residual(plus, xn, eta, friction, data)[0]
                - plane_residual(minus, xn, eta, friction, data)[0]
            )
            numeric[:, column] = -difference.ravel() / (2 * step)
        assert np.abs(exact - numeric).max() < 1e-6 * np.abs(exact).max()


def test_gauss_plane_friction_is_work_conjugate():
    """Random motions of the 4 slave nodes (1e-4 .. 3e-2 mm) against the floor with the arctan
    law: the friction part of the node forces does the work w J t_T dg_T, dg_T = t . sum W_k
    dy_k (the plane does not move), to 1e-10 relative, t_T follows the law to 1e-10, and the
    work is <= 0 in every sample (the identity of the body-body test above); the forces sum to
    w J (p n + t_T t) (what the plane's reaction takes back, to 1e-13)."""
    rng = np.random.default_rng(8)
    arctan = ArctanCoulomb(0.3, sliding_velocity=1e-3)
    data = point_data()
    checked = 0
    for _ in range(2000):
        x = floor_arc(rng, overlap=0.02)
        xn = random_motion(rng, x)
        eta = rng.uniform()
        with_friction, (_, pressure, traction) = plane_residual(x, xn, eta, arctan, data)
        frictionless, _ = plane_residual(x, xn, eta, Frictionless(), data)
        if not pressure > 0.0:
            continue
        checked += 1
        motion, _ = catmull_rom_twin(x - xn, eta)
        slip = -motion[0]  # t = (-n_y, n_x) = (-1, 0) for n = (0, 1)
        law = -0.3 * pressure * (2 / np.pi) * np.arctan(slip / (DT * 1e-3))
        assert abs(traction - law) <= 1e-10 * abs(law)
        work = np.sum((with_friction - frictionless) * (x - xn))
        assert abs(work - data[2] * data[1] * traction * slip) <= 1e-10 * abs(work) + 1e-18
        assert work <= 0.0
        total = data[2] * data[1] * np.array([-traction, pressure])
        np.testing.assert_allclose(with_friction.sum(axis=0), total, atol=1e-13 * abs(total).max())
    assert checked > 1500
