"""Slow NumPy twins of the contact kernels (mpfem.contact) and meshes for the contact tests.

The twins are written from the equations independently of the kernels: the projection solves
the collinearity condition by bisection instead of the quadratic formula, the search is brute
force over all boxes and all slave / segment combinations.
"""

import numpy as np

from mpfem.contact import segment_surface
from mpfem.contact.boundary import boundary_corners


def unit(v):
    return v / np.linalg.norm(v)


def outward_normal(a, b):
    t = unit(b - a)
    return np.array([t[1], -t[0]])


def project_twin(x):
    """(xi, gap, n) of slave x[0] on segment x[2] -> x[3] with averaged vertex normals."""
    s, p, a, b, q = x
    na = unit(outward_normal(p, a) + outward_normal(a, b))
    nb = unit(outward_normal(a, b) + outward_normal(b, q))

    def condition(xi):
        xi = np.asarray(xi)[..., None]
        r = s - (a + xi * (b - a))
        n = (1 - xi) * na + xi * nb
        return r[..., 0] * n[..., 1] - r[..., 1] * n[..., 0]

    grid = np.linspace(-1.0, 2.0, 301)
    values = condition(grid)
    roots = []
    for k in np.flatnonzero(values[:-1] * values[1:] <= 0):
        lo, hi = grid[k], grid[k + 1]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if condition(lo) * condition(mid) <= 0 else (mid, hi)
        roots.append(0.5 * (lo + hi))
    if not roots:
        return np.nan, np.nan, np.full(2, np.nan)
    xi = min(roots, key=lambda r: abs(r - 0.5))
    n = unit((1 - xi) * na + xi * nb)
    return xi, float((s - (a + xi * (b - a))) @ n), n


def traction_twin(friction, pressure, slip, dt, previous, normal_stiffness):
    """Tangential traction of the packed friction law (see mpfem.contact.friction)."""
    law, mu, c = friction
    if law == 1:
        return -mu * pressure * 2 / np.pi * np.arctan(slip / (dt * c))
    if law == 2:
        trial = previous - c * normal_stiffness * slip
        return trial if abs(trial) <= mu * pressure else mu * pressure * np.sign(trial)
    return 0.0


def segment_residual_twin(x, xn, data, friction):
    """Force (5, 2) of one node-segment contact; data = [eps, L, w, lambda, t_n, dt]."""
    eps, length, weight, lam, previous, dt = data
    xi, gap, n = project_twin(x)
    xi_n, _, _ = project_twin(xn)
    pressure = max(0.0, lam - eps * gap)
    t = np.array([-n[1], n[0]])
    du = x - xn
    slip = t @ (du[0] - (1 - xi_n) * du[2] - xi_n * du[3])
    traction = traction_twin(friction, pressure, slip, dt, previous, eps)
    f = weight * length * (pressure * n + traction * t)
    force = np.zeros((5, 2))
    force[0], force[2], force[3] = f, -(1 - xi) * f, -xi * f
    return force, (xi, gap, pressure, traction)


def plane_residual_twin(x, xn, plane, data, friction):
    """Force (2,) of one node-plane contact."""
    eps, length, weight, lam, previous, dt = data
    n = plane[2:]
    gap = (x - plane[:2]) @ n
    pressure = max(0.0, lam - eps * gap)
    t = np.array([-n[1], n[0]])
    traction = traction_twin(friction, pressure, t @ (x - xn), dt, previous, eps)
    return weight * length * (pressure * n + traction * t), (gap, pressure, traction)


def pairs_twin(boxes):
    """All overlapping box pairs (i < j) by brute force."""
    found = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            if np.all(
                np.maximum(boxes[i, :2], boxes[j, :2]) <= np.minimum(boxes[i, 2:], boxes[j, 2:])
            ):
                found.append((i, j))
    return np.array(found, dtype=np.int64).reshape(-1, 2)


def narrow_twin(boundary, nodes, depth_limit):
    """Brute-force master segment of every slave (any other body, smallest active gap)."""
    seg = boundary.segments
    master = np.full(boundary.n_segments, -1)
    best = np.full(boundary.n_segments, np.inf)
    midpoints = 0.5 * (nodes[seg[:, 0]] + nodes[seg[:, 1]])
    lengths = np.linalg.norm(nodes[seg[:, 1]] - nodes[seg[:, 0]], axis=1)
    for i in range(boundary.n_segments):
        near = np.linalg.norm(midpoints - nodes[seg[i, 0]], axis=1) <= 2.0 * lengths
        other = boundary.segment_body != boundary.segment_body[i]
        for m in np.flatnonzero(near & other):
            ids = [
                seg[i, 0],
                seg[boundary.segment_previous[m], 0],
                seg[m, 0],
                seg[m, 1],
                seg[boundary.segment_next[m], 1],
            ]
            xi, gap, _ = project_twin(nodes[ids])
            if 0 <= xi <= 1 and -depth_limit * lengths[m] <= gap < min(best[i], 0.0):
                master[i], best[i] = m, gap
    return master, best


def sector_mesh(radius, inner, half_angle, h_min, growth):
    """Annular sector under the centre (0, radius), graded towards its lowest point (0, 0).

    Angles -pi/2 -+ half_angle, radii inner..radius; element sizes h_min at the bottom point,
    growing geometrically by ``growth`` along the arc and inwards. Returns nodes (n, 2),
    elements (m, 4) CCW, the CCW boundary loop (closed) and the inner-arc nodes.
    """
    steps = [h_min]
    while sum(steps) < radius * half_angle:
        steps.append(steps[-1] * growth)
    arc = np.cumsum([0.0, *steps])
    arc *= radius * half_angle / arc[-1]
    theta = -np.pi / 2 + np.concatenate([-arc[::-1], arc[1:]]) / radius
    steps = [h_min]
    while sum(steps) < radius - inner:
        steps.append(steps[-1] * growth)
    depth = np.cumsum([0.0, *steps])
    r = radius - depth * (radius - inner) / depth[-1]
    nt, nr = theta.size, r.size
    tt, rr = np.meshgrid(theta, r, indexing="ij")
    nodes = np.stack([rr * np.cos(tt), radius + rr * np.sin(tt)], axis=-1).reshape(-1, 2)
    index = np.arange(nt * nr).reshape(nt, nr)
    elements = np.stack(
        [index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]], axis=-1
    ).reshape(-1, 4)
    xe = nodes[elements]
    d1, d2 = xe[:, 2] - xe[:, 0], xe[:, 3] - xe[:, 1]
    if np.any(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < 0):
        elements = elements[:, ::-1]
    loop = np.concatenate([index[:, 0], index[-1, 1:], index[-2::-1, -1], index[0, -2:0:-1]])
    return nodes, elements, loop, index[:, -1]


def single_body_boundary(nodes, loop, modulus):
    """Contact surface (segments) of one body with the closed CCW loop of node ids, nodes
    (n_nodes, 2) in mm; its corners (turns above CORNER_ANGLE, as contact_boundary marks them
    on meshes) keep the smooth contact curve sharp, so a block's straight bottom stays straight
    up to its corners."""
    segments = np.stack([loop, np.roll(loop, -1)], axis=1)
    n = len(loop)
    index = np.arange(n)
    return segment_surface(
        len(nodes),
        segments,
        (index - 1) % n,
        (index + 1) % n,
        np.zeros(n, dtype=np.int64),
        np.array([0, n]),
        np.array([modulus]),
        corner=boundary_corners(np.asarray(nodes, dtype=float), segments, (index - 1) % n),
    )


def catmull_rom_twin(points, xi):
    """Point and tangent of the uniform Catmull-Rom cubic through [p, a, b, q] (4, 2) at xi,
    from its Hermite form (end tangents (b - p) / 2 and (q - a) / 2; no corners)."""
    p, a, b, q = points
    h = (2 * xi**3 - 3 * xi**2 + 1, xi**3 - 2 * xi**2 + xi, -2 * xi**3 + 3 * xi**2, xi**3 - xi**2)
    dh = (6 * xi**2 - 6 * xi, 3 * xi**2 - 4 * xi + 1, -6 * xi**2 + 6 * xi, 3 * xi**2 - 2 * xi)
    ta, tb = 0.5 * (b - p), 0.5 * (q - a)
    return (
        h[0] * a + h[1] * ta + h[2] * b + h[3] * tb,
        dh[0] * a + dh[1] * ta + dh[2] * b + dh[3] * tb,
    )


def spline_project_twin(y, points):
    """(xi, gap) of the closest point to y on the Catmull-Rom curve of [p, a, b, q] over
    xi in [-0.5, 1.5]: sign changes of (y - c) . c' on a grid, refined by bisection, keeping the
    minima of the distance (the function falls through zero) and the nearest of them."""

    def condition(xi):
        c, t = catmull_rom_twin(points, xi)
        return (y - c) @ t

    grid = np.linspace(-0.5, 1.5, 41)
    values = np.array([condition(xi) for xi in grid])
    best = (np.nan, np.inf, np.nan)
    for k in np.flatnonzero((values[:-1] > 0) & (values[1:] <= 0)):
        lo, hi = grid[k], grid[k + 1]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if condition(mid) > 0 else (lo, mid)
        xi = 0.5 * (lo + hi)
        c, t = catmull_rom_twin(points, xi)
        distance = np.linalg.norm(y - c)
        if distance < best[1]:
            normal = np.array([t[1], -t[0]]) / np.linalg.norm(t)
            best = (xi, distance, float((y - c) @ normal))
    return best[0], best[2]


def smooth_narrow_twin(boundary, nodes, points, depth_limit):
    """Brute-force master segment (n_segments, len(points)) and gap of every slave Gauss point
    of a surface without corners: any segment of any other body near it, 0 <= xi <= 1, gap
    between -depth_limit master lengths and 0, the smallest gap."""
    seg = boundary.segments
    previous, following = boundary.segment_previous, boundary.segment_next

    def local(m):
        return nodes[[seg[previous[m], 0], seg[m, 0], seg[m, 1], seg[following[m], 1]]]

    master = np.full((boundary.n_segments, len(points)), -1)
    best = np.full((boundary.n_segments, len(points)), np.inf)
    midpoints = 0.5 * (nodes[seg[:, 0]] + nodes[seg[:, 1]])
    lengths = np.linalg.norm(nodes[seg[:, 1]] - nodes[seg[:, 0]], axis=1)
    for i in range(boundary.n_segments):
        for g, eta in enumerate(points):
            y, _ = catmull_rom_twin(local(i), eta)
            near = np.linalg.norm(midpoints - y, axis=1) <= 2.0 * lengths
            other = boundary.segment_body != boundary.segment_body[i]
            for m in np.flatnonzero(near & other):
                xi, gap = spline_project_twin(y, local(m))
                if 0 <= xi <= 1 and -depth_limit * lengths[m] <= gap < min(best[i, g], 0.0):
                    master[i, g], best[i, g] = m, gap
    return master, best
