"""3D node-to-plane contact: a cube of quadrilateral facets against rigid planes."""

import numpy as np
import pytest

from mpfem.contact import (
    DIE_PLANE_NAMES_3D,
    ArctanCoulomb,
    ContactParameterError,
    ContactSettings,
    ContactState,
    Frictionless,
    PenaltyCoulomb,
    PenaltyNormal,
    RigidPlane,
    contact_forces,
    die_planes,
    quadrilateral_surface,
    tributary_lengths,
    tributary_measures,
)

MODULUS = 1000.0  # contact modulus E* of the cube, MPa
FACTOR = 10.0  # penalty factor: eps_N = FACTOR E* / sqrt(A)
DT = 0.01  # s
# unit cube, Hex8 node order, and its six faces counter-clockwise seen from outside
CUBE = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=float,
)
FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [3, 7, 6, 2], [0, 4, 7, 3], [1, 2, 6, 5]]
)


def cube_surface():
    """Contact surface of the unit cube (one body)."""
    return quadrilateral_surface(8, FACES, np.zeros(6, dtype=np.int64), np.array([MODULUS]))


def tilted_planes(friction):
    """Two tilted planes cutting the cube's lower and upper corners, each with ``friction``."""
    low = RigidPlane("low", (0.0, 0.1, 0.0), (0.2, 1.0, -0.3), friction=friction, pair="punch")
    high = RigidPlane("high", (0.0, 0.9, 0.0), (0.1, -1.0, 0.2), friction=friction, pair="punch")
    return [low, high]


def twin_forces(x, xn, areas, planes, mu, v_c):
    """NumPy twin of 3D node-to-plane contact: p = <-eps g>, eps = FACTOR E* / sqrt(A),
    t_T = -mu p (2 / pi) arctan(|v| / v_c) v / |v|, v the tangential slip / dt."""
    force = np.zeros_like(x)
    for s in range(len(x)):
        for plane in planes:
            n = plane.normal
            gap = (x[s] - plane.point) @ n
            eps = FACTOR * MODULUS / np.sqrt(areas[s])
            p = max(-eps * gap, 0.0)
            if p == 0.0:
                continue
            du = x[s] - xn[s]
            v = (du - (du @ n) * n) / DT
            speed = np.linalg.norm(v)
            t = (
                np.zeros(3)
                if speed == 0.0
                else -mu * p * 2 / np.pi * np.arctan(speed / v_c) * v / speed
            )
            force[s] += areas[s] * (p * n + t)
    return force


def pressed_cube(slip):
    """The cube squeezed ~0.03 mm into both tilted planes; between t_n and now every node moved
    by ``slip`` times a random vector (zero: no slip, the arctan law at v = 0)."""
    rng = np.random.default_rng(5)
    x = CUBE * 0.98 + [0.0, 0.0, 0.0] + 2e-3 * rng.standard_normal(CUBE.shape)
    x[:, 1] = 0.08 + 0.84 * CUBE[:, 1] + 2e-3 * rng.standard_normal(8)
    xn = x - slip * rng.standard_normal(CUBE.shape)
    return x, xn


@pytest.mark.parametrize(
    ("friction", "mu", "slip"),
    [
        (Frictionless(), 0.0, 0.003),
        (ArctanCoulomb(0.3, sliding_velocity=0.05), 0.3, 0.003),
        (ArctanCoulomb(0.3, sliding_velocity=0.05), 0.3, 0.0),
    ],
)
def test_3d_plane_force_matches_twin_and_tangent_matches_finite_differences(friction, mu, slip):
    """Forces equal the NumPy twin (independent implementation) to 1e-12 relative, and the
    complex-step tangent equals central finite differences (h = 1e-7 mm: truncation
    ~ h^2 |f'''| ~ 1e-12, round-off ~ 1e-16 |f| / h ~ 1e-9 of the largest entry; 1e-5 relative
    is a safe bound, as for the 2D tangent). Slip 0.003 mm over 0.01 s is v ~ 6 v_c (the
    arctan law well into sliding); slip 0 exercises the series of the law at v = 0."""
    surface = cube_surface()
    planes = tilted_planes(friction)
    settings = ContactSettings(normal=PenaltyNormal(stiffness_factor=FACTOR))
    state = ContactState.initial(surface.n_slaves, len(planes))
    x, xn = pressed_cube(slip)
    result = contact_forces(surface, x, xn, planes, settings, state, DT)
    areas = tributary_measures(surface, xn)
    np.testing.assert_allclose(areas.sum(), sum(_face_areas(xn)), rtol=1e-12)
    twin = twin_forces(x, xn, areas, planes, mu, 0.05)
    assert np.count_nonzero(result.plane_pressure > 0.0) >= 4
    np.testing.assert_allclose(result.force, twin, rtol=1e-12, atol=1e-12 * np.abs(twin).max())
    np.testing.assert_allclose(
        result.plane_reactions.sum(axis=0), -twin.sum(axis=0), rtol=1e-12, atol=1e-12
    )
    k = result.stiffness_matrix().toarray()
    h = 1e-7
    numeric = np.zeros_like(k)
    for dof in range(24):
        plus, minus = x.copy(), x.copy()
        plus.flat[dof] += h
        minus.flat[dof] -= h
        f_plus = contact_forces(surface, plus, xn, planes, settings, state, DT).force
        f_minus = contact_forces(surface, minus, xn, planes, settings, state, DT).force
        numeric[:, dof] = -(f_plus - f_minus).ravel() / (2 * h)
    assert np.abs(numeric).max() > 0.0
    np.testing.assert_allclose(k, numeric, rtol=1e-5, atol=1e-5 * np.abs(numeric).max())


def _face_areas(x):
    """Areas of the cube's six (plane) faces from their diagonals, mm^2."""
    d1 = x[FACES[:, 2]] - x[FACES[:, 0]]
    d2 = x[FACES[:, 3]] - x[FACES[:, 1]]
    return 0.5 * np.linalg.norm(np.cross(d1, d2), axis=1)


@pytest.mark.parametrize("friction", [Frictionless(), ArctanCoulomb(0.5, sliding_velocity=0.01)])
def test_node_pressed_into_tilted_plane_gets_force_along_the_normal(friction):
    """A node pushed straight into a tilted plane (no tangential motion) gets a force along the
    plane normal of magnitude A p, p = eps_N |g| (penalty law, analytic), with or without
    friction (no slip, no friction force); the plane's reaction is its opposite. Round-off
    bound 1e-12 relative."""
    surface = cube_surface()
    # node 2 = (1, 1, 0) is the corner farthest against this normal: only it reaches the plane
    normal = -np.array([0.3, 1.0, -0.4]) / np.linalg.norm([0.3, 1.0, -0.4])
    node = 2
    plane = RigidPlane("tilted", CUBE[node] + 0.01 * normal, normal, friction=friction)
    x = CUBE.copy()
    xn = CUBE.copy()
    x[node] += 0.004 * normal  # still 0.006 mm inside the plane
    settings = ContactSettings(normal=PenaltyNormal(stiffness_factor=FACTOR))
    state = ContactState.initial(surface.n_slaves, 1)
    result = contact_forces(surface, x, xn, [plane], settings, state, DT)
    area = 0.75  # a quarter of three unit faces
    pressure = FACTOR * MODULUS / np.sqrt(area) * 0.006
    np.testing.assert_allclose(result.force[node], area * pressure * normal, rtol=1e-12)
    others = np.delete(result.force, node, axis=0)
    assert np.all(others == 0.0)
    np.testing.assert_allclose(result.plane_reactions[0], -area * pressure * normal, rtol=1e-12)
    assert result.max_penetration_fraction == pytest.approx(0.006 / np.sqrt(area), rel=1e-12)


def test_3d_die_has_six_named_planes_with_their_pairs():
    """die_planes with a depth returns the six planes of DIE_PLANE_NAMES_3D, normals into the
    cavity [0, W] x [0, h] x [0, D] (every cavity point has gap >= 0 to all), walls in pair
    "wall", punches in pair "punch", each with its friction law."""
    rough, smooth = ArctanCoulomb(0.2, 1.0), Frictionless()
    planes = die_planes(2.0, 3.0, depth=4.0, wall_friction=rough, punch_friction=smooth)
    assert tuple(p.name for p in planes) == DIE_PLANE_NAMES_3D
    centre = np.array([1.0, 1.5, 2.0])
    gaps = [(centre - p.point) @ p.normal for p in planes]
    np.testing.assert_allclose(gaps, [1.0, 1.0, 1.5, 1.5, 2.0, 2.0], rtol=1e-15)
    for p in planes:
        punch = p.name.endswith("punch")
        assert p.pair == ("punch" if punch else "wall")
        assert p.friction is (smooth if punch else rough)


def test_3d_refusals_name_the_problem():
    """Penalty stick / slip in 3D is refused naming friction_law; a 3D surface of two bodies
    (body-body contact needs the quadrilateral kernel) and two planes of one pair with
    different friction are refused by name."""
    surface = cube_surface()
    settings = ContactSettings(normal=PenaltyNormal(stiffness_factor=FACTOR))
    state = ContactState.initial(8, 2)
    x, xn = pressed_cube(0.0)
    with pytest.raises(ContactParameterError, match="friction_law"):
        contact_forces(surface, x, xn, tilted_planes(PenaltyCoulomb(0.3)), settings, state, DT)
    two = quadrilateral_surface(8, FACES, np.array([0, 0, 0, 1, 1, 1]), np.array([1.0, 1.0]))
    with pytest.raises(ContactParameterError, match="quadrilateral projection"):
        contact_forces(two, x, xn, tilted_planes(Frictionless()), settings, state, DT)
    low, high = tilted_planes(Frictionless())
    mixed = [low, RigidPlane("high", high.point, high.normal, ArctanCoulomb(0.1, 1.0), "punch")]
    with pytest.raises(ContactParameterError, match="pair 'punch'"):
        contact_forces(surface, x, xn, mixed, settings, state, DT)
    with pytest.raises(ContactParameterError, match="tributary_measures"):
        tributary_lengths(surface, x)
    with pytest.raises(ContactParameterError, match=r"\(8, 3\)"):
        contact_forces(surface, x[:, :2], xn, tilted_planes(Frictionless()), settings, state, DT)


def test_cube_surface_adjacency_and_areas():
    """The cube's quadrilateral surface: its 8 corners are the slaves, every face has a
    neighbour across each of its 4 edges and the relation is symmetric (a closed surface), and
    each corner's tributary area is 3/4 mm^2 (three unit faces, a quarter each; exact)."""
    surface = cube_surface()
    assert surface.dim == 3 and surface.facet_type == "quadrilateral"
    assert np.array_equal(surface.slave_nodes, np.arange(8))
    neighbours = surface.facet_neighbours
    assert np.all(neighbours >= 0)
    for f in range(6):
        for g in neighbours[f]:
            assert f in neighbours[g]
    assert np.array_equal(tributary_measures(surface, CUBE), np.full(8, 0.75))
