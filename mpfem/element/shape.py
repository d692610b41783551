"""Bilinear quadrilateral (Q4) geometry: shape-function gradients, Gauss points, errors.

Node order is counter-clockwise, natural coordinates of the nodes (-1,-1), (1,-1), (1,1),
(-1,1). Degrees of freedom are node-major: [u1x, u1y, u2x, u2y, ...].
"""

from __future__ import annotations

import numpy as np
from numba import njit

GAUSS = 1.0 / np.sqrt(3.0)
NODE_XI = np.array([-1.0, 1.0, 1.0, -1.0])
NODE_ETA = np.array([-1.0, -1.0, 1.0, 1.0])
GAUSS_XI = GAUSS * NODE_XI
GAUSS_ETA = GAUSS * NODE_ETA


class ElementInversionError(ValueError):
    """An element has a non-positive Jacobian determinant (inverted, degenerate or clockwise)."""

    def __init__(self, element: int, where: str) -> None:
        self.element = element
        super().__init__(
            f"element {element} has a non-positive Jacobian determinant in the {where}"
            " configuration (inverted, degenerate or clockwise node order)"
        )


@njit(cache=True, inline="always")
def gather_element(nodes, nodes_n, elements, e, xe, xne):
    """Copy the current (``xe``) and t_n (``xne``) coordinates of element ``e``'s 4 nodes, mm."""
    for a in range(4):
        node = elements[e, a]
        xe[a, 0] = nodes[node, 0]
        xe[a, 1] = nodes[node, 1]
        xne[a, 0] = nodes_n[node, 0]
        xne[a, 1] = nodes_n[node, 1]


@njit(cache=True)
def natural_derivatives(xi: float, eta: float, dn: np.ndarray) -> None:
    """Fill dn (2, 4) with dN_a/dxi (row 0) and dN_a/deta (row 1) at (xi, eta)."""
    for a in range(4):
        dn[0, a] = 0.25 * NODE_XI[a] * (1.0 + NODE_ETA[a] * eta)
        dn[1, a] = 0.25 * NODE_ETA[a] * (1.0 + NODE_XI[a] * xi)


@njit(cache=True)
def spatial_gradients(dn: np.ndarray, xe: np.ndarray, grad: np.ndarray) -> float:
    """Fill grad (2, 4) with dN_a/dx_i for element coordinates xe (4, 2); return det(dx/dxi).

    The gradients are left untouched when the determinant is not positive.
    """
    j11 = 0.0
    j12 = 0.0
    j21 = 0.0
    j22 = 0.0
    for a in range(4):
        j11 += dn[0, a] * xe[a, 0]
        j12 += dn[1, a] * xe[a, 0]
        j21 += dn[0, a] * xe[a, 1]
        j22 += dn[1, a] * xe[a, 1]
    det = j11 * j22 - j12 * j21
    if det <= 0.0:
        return det
    inv = 1.0 / det
    # dN/dx = dN/dxi dxi/dx with dxi/dx = inverse of [[j11, j12], [j21, j22]]
    for a in range(4):
        grad[0, a] = (dn[0, a] * j22 - dn[1, a] * j21) * inv
        grad[1, a] = (-dn[0, a] * j12 + dn[1, a] * j11) * inv
    return det


@njit(cache=True)
def mean_gradients(xe: np.ndarray, grad: np.ndarray) -> float:
    """Fill grad (2, 4) with the Flanagan–Belytschko mean gradients (1/A) int dN_a/dx_i dA.

    Returns the element area A (mm^2); the gradients are left untouched when A <= 0. For the
    bilinear quad the mean gradient is exact: b_a = (1/2A) [y_{a+1} - y_{a-1}, x_{a-1} - x_{a+1}].
    """
    area = 0.5 * (
        (xe[0, 0] - xe[2, 0]) * (xe[1, 1] - xe[3, 1])
        + (xe[1, 0] - xe[3, 0]) * (xe[2, 1] - xe[0, 1])
    )
    if area <= 0.0:
        return area
    inv = 0.5 / area
    for a in range(4):
        nxt = (a + 1) % 4
        prv = (a + 3) % 4
        grad[0, a] = (xe[nxt, 1] - xe[prv, 1]) * inv
        grad[1, a] = (xe[prv, 0] - xe[nxt, 0]) * inv
    return area


def element_dofs(elements: np.ndarray) -> np.ndarray:
    """Global degree-of-freedom numbers (m, 8) of Q4 elements (m, 4), node-major order."""
    elements = np.asarray(elements)
    dofs = np.empty((elements.shape[0], 8), dtype=np.int64)
    dofs[:, 0::2] = 2 * elements
    dofs[:, 1::2] = 2 * elements + 1
    return dofs


def check_mesh_arrays(nodes: np.ndarray, elements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate nodes (n, 2) float and elements (m, 4) int; return contiguous copies if needed."""
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    if nodes.ndim != 2 or nodes.shape[1] != 2:
        raise ValueError(f"nodes must have shape (n, 2), got {nodes.shape}")
    if not np.all(np.isfinite(nodes)):
        raise ValueError("nodes contain NaN or infinite coordinates")
    elements = np.asarray(elements)
    if elements.ndim != 2 or elements.shape[1] != 4:
        raise ValueError(f"elements must have shape (m, 4), got {elements.shape}")
    if not np.issubdtype(elements.dtype, np.integer):
        raise ValueError(f"elements must be integer node numbers, got dtype {elements.dtype}")
    elements = np.ascontiguousarray(elements, dtype=np.int64)
    if elements.size and (elements.min() < 0 or elements.max() >= nodes.shape[0]):
        raise ValueError(f"elements refer to nodes outside 0..{nodes.shape[0] - 1}")
    return nodes, elements


def check_shape(name: str, array: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Return array as contiguous float64 after checking its shape; raise ValueError otherwise."""
    array = np.ascontiguousarray(array, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array
