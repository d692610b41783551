"""Cell measures: signed areas of Quad4 (mm^2) and volumes of Hex8 (mm^3) elements.

One function for every element type. Quad4: the shoelace formula
A = (1/2) sum_a (x_a y_a+1 - x_a+1 y_a), exact for bilinear (straight-sided) quads, the terms
added corner by corner (((t_0 + t_1) + t_2) + t_3), the order ``np.sum(terms, axis=1)`` adds
them. Other types: V = sum_g w_g det(dx/dxi)(xi_g) by the full Gauss rule, exact for the
trilinear hexahedron (det J is of degree <= 2 in each natural coordinate; 2-point Gauss
integrates degree 3). Signed: positive for the descriptor's node order, negative when inverted.
"""

from __future__ import annotations

import numpy as np

from mpfem.element.types import QUAD4, ElementType


def jacobian_determinants(
    element: ElementType, nodes: np.ndarray, elements: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """det(dx/dxi) (m, p) of every element at natural ``points`` (p, dim), mm^dim per unit^dim.

    nodes (n, dim) mm, elements (m, nodes_per_element).
    """
    xe = np.asarray(nodes, dtype=np.float64)[elements]  # (m, n, dim)
    dn = element.natural_derivatives(points)  # (p, dim, n)
    det = np.empty((xe.shape[0], dn.shape[0]))
    for g in range(dn.shape[0]):
        jacobian = np.einsum("ra,mai->mri", dn[g], xe)  # dx_i / dxi_r
        if element.dim == 2:
            det[:, g] = (
                jacobian[:, 0, 0] * jacobian[:, 1, 1] - jacobian[:, 0, 1] * jacobian[:, 1, 0]
            )
        else:
            det[:, g] = np.linalg.det(jacobian)
    return det


def element_measures(element: ElementType, nodes: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Signed area (Quad4, mm^2) or volume (Hex8, mm^3) of every element, shape (m,).

    Parameters
    ----------
    element : the descriptor (``mpfem.element.types.QUAD4`` or ``HEX8``).
    nodes : (n, dim) node coordinates, mm.
    elements : (m, nodes_per_element) node numbers.
    """
    nodes = np.asarray(nodes)
    elements = element.check_elements(elements)
    if nodes.ndim != 2 or nodes.shape[1] != element.dim:
        raise ValueError(
            f"{element.name} nodes must have shape (n, {element.dim}), got {nodes.shape}"
        )
    if element is QUAD4:
        x = nodes[elements, 0]
        y = nodes[elements, 1]
        following = np.array([1, 2, 3, 0])
        terms = x * y[:, following] - x[:, following] * y
        return 0.5 * (((terms[:, 0] + terms[:, 1]) + terms[:, 2]) + terms[:, 3])
    det = jacobian_determinants(element, nodes, elements, element.gauss_points)
    return det @ element.gauss_weights
