"""Element geometry kernels (Q4 gradients, mean gradients), mesh checks and errors.

The reference cell, Gauss points and shape functions come from the descriptors of
``mpfem.element.types``; this module holds the numba kernels that use them. Q4 node order is
counter-clockwise, natural coordinates of the nodes (-1,-1), (1,-1), (1,1), (-1,1). Degrees of
freedom are node-major: [u1x, u1y, u2x, u2y, ...].
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mpfem.element.types import QUAD4, ElementType

# natural derivatives dN_a/dxi_r of Q4 at its 2x2 Gauss points (4, 2, 4) and at the centre (2, 4)
QUAD4_GAUSS_DERIVATIVES = QUAD4.natural_derivatives(QUAD4.gauss_points)
QUAD4_CENTRE_DERIVATIVES = QUAD4.natural_derivatives(QUAD4.centre_point)[0]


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
    """Copy the current (``xe``) and t_n (``xne``) coordinates (n, dim) of element ``e``, mm."""
    for a in range(xe.shape[0]):
        node = elements[e, a]
        for i in range(xe.shape[1]):
            xe[a, i] = nodes[node, i]
            xne[a, i] = nodes_n[node, i]


@njit(cache=True)
def spatial_gradients(dn: np.ndarray, xe: np.ndarray, grad: np.ndarray) -> float:
    """Fill grad (2, n) with dN_a/dx_i for element coordinates xe (n, 2) and natural derivatives
    dn (2, n) (n = 4: Quad4, 9: Quad9); return det(dx/dxi).

    The gradients are left untouched when the determinant is not positive.
    """
    n = dn.shape[1]
    j11 = 0.0
    j12 = 0.0
    j21 = 0.0
    j22 = 0.0
    for a in range(n):
        j11 += dn[0, a] * xe[a, 0]
        j12 += dn[1, a] * xe[a, 0]
        j21 += dn[0, a] * xe[a, 1]
        j22 += dn[1, a] * xe[a, 1]
    det = j11 * j22 - j12 * j21
    if det <= 0.0:
        return det
    inv = 1.0 / det
    # dN/dx = dN/dxi dxi/dx with dxi/dx = inverse of [[j11, j12], [j21, j22]]
    for a in range(n):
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


def element_dofs(elements: np.ndarray, element: ElementType = QUAD4) -> np.ndarray:
    """Global dof numbers (m, n dim) of elements (m, n) of type ``element``, node-major order.

    For Q4 (the default): (m, 8) from (m, 4).
    """
    return element.element_dofs(elements)


def check_mesh_arrays(
    nodes: np.ndarray, elements: np.ndarray, element: ElementType = QUAD4
) -> tuple[np.ndarray, np.ndarray]:
    """Validate nodes (n, dim) float and elements (m, n_e) int of type ``element`` (default Q4).

    Returns contiguous float64 / int64 copies where needed.
    """
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    dim = element.dim
    if nodes.ndim != 2 or nodes.shape[1] != dim:
        raise ValueError(f"nodes must have shape (n, {dim}), got {nodes.shape}")
    if not np.all(np.isfinite(nodes)):
        raise ValueError("nodes contain NaN or infinite coordinates")
    elements = np.asarray(elements)
    n_e = element.nodes_per_element
    if elements.ndim != 2 or elements.shape[1] != n_e:
        raise ValueError(f"elements must have shape (m, {n_e}), got {elements.shape}")
    if not np.issubdtype(elements.dtype, np.integer):
        raise ValueError(f"elements must be integer node numbers, got dtype {elements.dtype}")
    elements = np.ascontiguousarray(elements, dtype=np.int64)
    if elements.size and (elements.min() < 0 or elements.max() >= nodes.shape[0]):
        raise ValueError(f"elements refer to nodes outside 0..{nodes.shape[0] - 1}")
    return nodes, elements


@njit(cache=True)
def first_failure(codes: np.ndarray) -> int:
    """The first code >= 0 of the chunks' codes (in chunk, hence element, order), else -1:
    what a one-thread loop over all elements returns."""
    for c in range(codes.size):
        if codes[c] >= 0:
            return codes[c]
    return -1


# elements per chunk of the parallel element loops at least (a chunk's fixed cost, the
# kernel's scratch arrays, is then below a percent of its work)
CHUNK_ELEMENTS = 64
# chunks of a parallel element loop at most: a few per thread of a workstation, fixed so that
# the chunks (and what depends on them) do not change with the thread count
MAX_CHUNKS = 64


def element_chunks(n_elements: int, bounds: np.ndarray | None = None) -> np.ndarray:
    """Boundaries (k + 1,) int64 of the chunks of a parallel loop over ``n_elements``
    elements: about equal runs of at least CHUNK_ELEMENTS, at most MAX_CHUNKS of them,
    independent of the thread count. ``bounds`` (ascending, from 0 to n_elements) restricts
    the boundaries to those values, e.g. the bodies' first elements, so that no chunk splits a
    body (elements of two chunks then share no node)."""
    count = max(1, min(MAX_CHUNKS, n_elements // CHUNK_ELEMENTS))
    ideal = np.linspace(0.0, n_elements, count + 1)
    if bounds is None:
        return np.unique(np.round(ideal).astype(np.int64))
    bounds = np.asarray(bounds, dtype=np.int64)
    picked = bounds[np.searchsorted(bounds, ideal, side="left").clip(0, bounds.size - 1)]
    return np.unique(np.concatenate([[0], picked, [n_elements]]).astype(np.int64))


def check_shape(name: str, array: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Return array as contiguous float64 after checking its shape; raise ValueError otherwise."""
    array = np.ascontiguousarray(array, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array
