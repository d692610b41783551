"""Slow NumPy twins of the element kernels (mpfem.element), written from the equations.

The material point update is the numba kernel of mpfem.material (tested on its own); the twins
re-derive everything else: shape functions, Jacobians by matrix inversion, F-bar, B and G
matrices, the F-bar tangent term, mean gradients by Gauss integration, hourglass vectors.
"""

import numpy as np

from mpfem.material.flow_stress import poisson_ratio, youngs_modulus
from mpfem.material.kernels import update_point, update_point_solid

XI = np.array([-1.0, 1.0, 1.0, -1.0])
ETA = np.array([-1.0, -1.0, 1.0, 1.0])
# pairs (i, j) of the component order [11, 22, 12, 21]
PAIRS = [(0, 0), (1, 1), (0, 1), (1, 0)]


def natural_derivatives(xi, eta):
    """(2, 4) derivatives of N_a = (1 + xi_a xi)(1 + eta_a eta) / 4."""
    return 0.25 * np.array([XI * (1 + ETA * eta), ETA * (1 + XI * xi)])


def gradients(xe, xi, eta):
    """dN_a/dx_i (2, 4) and det(dx/dxi) at (xi, eta) for coordinates xe (4, 2)."""
    dn = natural_derivatives(xi, eta)
    jac = dn @ xe  # jac[r, i] = dx_i / dxi_r
    return np.linalg.solve(jac, dn), np.linalg.det(jac)


def gradient_operator(grad):
    """G (4, 8): nodal increments -> grad(du) components [11, 22, 12, 21]."""
    g = np.zeros((4, 8))
    for row, (i, j) in enumerate(PAIRS):
        g[row, i::2] = grad[j]
    return g


def fbar_quad_twin(xe, xne, params, be_n, ebar_n, dt, fbar, volumetric_factor=0.5):
    """One F-bar (or plain) Q4 element: f_int (8,), K (8, 8), sigma (4, 4), be (4, 4), ebar (4,).

    volumetric_factor is c in q = (1/2) a:(I x I) - c sigma x I (c = 1 - 1/d).
    """
    grad0, det0 = gradients(xe, 0.0, 0.0)
    _, det_n0 = gradients(xne, 0.0, 0.0)
    j0 = det0 / det_n0
    f_int = np.zeros(8)
    stiffness = np.zeros((8, 8))
    sigma = np.zeros((4, 4))
    be = np.zeros((4, 4))
    ebar = np.zeros(4)
    delta = np.array([1.0, 1.0, 0.0, 0.0])
    s = 1.0 / np.sqrt(3.0)
    for g, (xi, eta) in enumerate(zip(s * XI, s * ETA, strict=True)):
        grad_n, _ = gradients(xne, xi, eta)
        grad, det = gradients(xe, xi, eta)
        f = np.eye(2) + (xe - xne).T @ grad_n.T
        if fbar:
            f = np.sqrt(j0 / np.linalg.det(f)) * f
        a = np.zeros((4, 4))
        ebar[g] = update_point(params, f, be_n[g], ebar_n[g], dt, True, sigma[g], be[g], a)
        stress = np.array([[sigma[g, 0], sigma[g, 3]], [sigma[g, 3], sigma[g, 1]]])
        f_int += det * (stress @ grad).T.ravel()
        gop = gradient_operator(grad)
        stiffness += det * gop.T @ a @ gop
        if fbar:
            stress_pairs = np.array([stress[i, j] for i, j in PAIRS])
            q = np.outer(0.5 * a @ delta - volumetric_factor * stress_pairs, delta)
            stiffness += det * gop.T @ q @ (gradient_operator(grad0) - gop)
    return f_int, stiffness, sigma, be, ebar


def mean_gradients_twin(xe):
    """(1/A) int dN/dx dA (2, 4) by 2x2 Gauss (exact for the bilinear quad) and the area A."""
    total = np.zeros((2, 4))
    area = 0.0
    s = 1.0 / np.sqrt(3.0)
    for xi, eta in zip(s * XI, s * ETA, strict=True):
        grad, det = gradients(xe, xi, eta)
        total += det * grad
        area += det
    return total / area, area


def onepoint_quad_twin(xe, xne, params, be_n, ebar_n, hourglass_n, work_n, dt, alpha):
    """One one-point quad: nodal forces (4, 2), sigma (4,), be (4,), ebar, Q (2,), work."""
    bn, _ = mean_gradients_twin(xne)
    b, area = mean_gradients_twin(xe)
    f = np.eye(2) + (xe - xne).T @ bn.T
    sigma = np.zeros(4)
    be = np.zeros(4)
    ebar = update_point(params, f, be_n, ebar_n, dt, False, sigma, be, np.zeros((4, 4)))
    stress = np.array([[sigma[0], sigma[3]], [sigma[3], sigma[1]]])
    forces = area * (stress @ b).T
    h = np.array([1.0, -1.0, 1.0, -1.0])
    gamma = 0.25 * (h - (h @ xe) @ b)
    dq = gamma @ (xe - xne)
    young, poisson = youngs_modulus(params), poisson_ratio(params)
    modulus = young * (1 - poisson) / ((1 + poisson) * (1 - 2 * poisson))
    stiffness = alpha * modulus * area * np.sum(b * b)
    # rotation of the polar decomposition f = R U
    u_svd, _, vt = np.linalg.svd(f)
    rotation = u_svd @ vt
    rotated = rotation @ hourglass_n
    hourglass = rotated + stiffness * dq
    work = work_n + 0.5 * (rotated + hourglass) @ dq
    forces += np.outer(gamma, hourglass)
    return forces, sigma, be, ebar, hourglass, work


def block_mesh(columns, rows, width, height, distortion=0.0, seed=0):
    """Structured Q4 mesh of a rectangle [0, width] x [0, height]: nodes (n, 2), elements (m, 4).

    distortion moves interior nodes randomly by up to that fraction of the element size and
    boundary nodes along their edge, keeping the boundary straight.
    """
    x, y = np.meshgrid(np.linspace(0, width, columns + 1), np.linspace(0, height, rows + 1))
    nodes = np.column_stack([x.ravel(), y.ravel()])
    rng = np.random.default_rng(seed)
    shift = distortion * rng.uniform(-1, 1, nodes.shape) * [width / columns, height / rows]
    on_x_edge = np.isclose(nodes[:, 0], 0) | np.isclose(nodes[:, 0], width)
    on_y_edge = np.isclose(nodes[:, 1], 0) | np.isclose(nodes[:, 1], height)
    shift[on_x_edge, 0] = 0.0
    shift[on_y_edge, 1] = 0.0
    nodes = nodes + shift
    index = np.arange(nodes.shape[0]).reshape(rows + 1, columns + 1)
    elements = np.column_stack(
        [
            index[:-1, :-1].ravel(),
            index[:-1, 1:].ravel(),
            index[1:, 1:].ravel(),
            index[1:, :-1].ravel(),
        ]
    )
    return nodes, elements


HEX_NODES = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)
# pairs (i, j) of the 3D component order [11, 22, 33, 12, 21, 23, 32, 13, 31]
SOLID_PAIRS = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 0), (1, 2), (2, 1), (0, 2), (2, 0)]


def hex_gradients(xe, point):
    """dN_a/dx_i (3, 8) and det(dx/dxi) at natural ``point`` (3,) for coordinates xe (8, 3)."""
    factors = 1.0 + HEX_NODES * point  # (8, 3)
    dn = np.empty((3, 8))
    for i in range(3):
        others = [j for j in range(3) if j != i]
        dn[i] = 0.125 * HEX_NODES[:, i] * factors[:, others[0]] * factors[:, others[1]]
    jac = dn @ xe  # jac[r, i] = dx_i / dxi_r
    return np.linalg.solve(jac, dn), np.linalg.det(jac)


def fbar_hex_twin(xe, xne, params, be_n, ebar_n, dt, fbar):
    """One F-bar (or plain) Hex8: f_int (24,), K (24, 24), sigma (8, 6), be (8, 6), ebar (8,).

    Matrix form of the equations of mpfem.element.hex_fbar: f_bar = (j0 / j)^(1/3) f,
    K = sum det (G^T a G + G^T q (G0 - G)), q = ((1/3) a : (I x I) - (2/3) sigma x I)."""
    grad0, det0 = hex_gradients(xe, np.zeros(3))
    _, det_n0 = hex_gradients(xne, np.zeros(3))
    j0 = det0 / det_n0
    f_int = np.zeros(24)
    stiffness = np.zeros((24, 24))
    sigma = np.zeros((8, 6))
    be = np.zeros((8, 6))
    ebar = np.zeros(8)
    delta = np.array([1.0, 1.0, 1.0, 0, 0, 0, 0, 0, 0])

    def operator(grad):
        g = np.zeros((9, 24))
        for row, (i, j) in enumerate(SOLID_PAIRS):
            g[row, i::3] = grad[j]
        return g

    for g, point in enumerate(HEX_NODES / np.sqrt(3.0)):
        grad_n, _ = hex_gradients(xne, point)
        grad, det = hex_gradients(xe, point)
        f = np.eye(3) + (xe - xne).T @ grad_n.T
        if fbar:
            f = np.cbrt(j0 / np.linalg.det(f)) * f
        a = np.zeros((9, 9))
        ebar[g] = update_point_solid(params, f, be_n[g], ebar_n[g], dt, True, sigma[g], be[g], a)
        s = sigma[g]
        stress = np.array([[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]])
        f_int += det * (stress @ grad).T.ravel()
        gop = operator(grad)
        stiffness += det * gop.T @ a @ gop
        if fbar:
            pairs = np.array([stress[i, j] for i, j in SOLID_PAIRS])
            q = np.outer(a @ delta / 3.0 - 2.0 / 3.0 * pairs, delta)
            stiffness += det * gop.T @ q @ (operator(grad0) - gop)
    return f_int, stiffness, sigma, be, ebar
