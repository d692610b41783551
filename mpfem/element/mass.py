"""Lumped (row-sum) nodal masses of isoparametric elements (Quad4 and Quad9 plane strain, Hex8).

m_a = sum_e int_e rho N_a dV, by the full Gauss rule of the element descriptor (exact for the
row sums of the multilinear consistent mass matrix). Quad4 masses are per unit thickness. For a
parallelogram (parallelepiped) every node receives a quarter (an eighth) of the element mass.
Densities are in tonne/mm^3 (1 g/cm^3 = 1e-9 tonne/mm^3), so masses are in tonne (per mm
thickness in 2D) and m a is in N (per mm) with a in mm/s^2.
"""

from __future__ import annotations

import numpy as np

from mpfem.element.measures import jacobian_determinants
from mpfem.element.shape import check_mesh_arrays
from mpfem.element.types import QUAD4, ElementType

# 1 g/cm^3 in tonne/mm^3
GRAM_PER_CUBIC_CENTIMETRE = 1e-9


def element_lumped_masses(
    nodes: np.ndarray,
    elements: np.ndarray,
    density: float | np.ndarray,
    element: ElementType = QUAD4,
) -> np.ndarray:
    """Row-sum lumped masses of every element at its own nodes, (m, nodes_per_element), tonne
    (per mm thickness in 2D): m_a^e = int_e rho N_a dV. Their sum over the elements of a node is
    :func:`lumped_mass`; the element eigenvalue bound of the stable step
    (:func:`mpfem.solver.explicit.element_frequencies`) takes them element by element.

    nodes (n, dim) mm, elements (m, nodes_per_element), density float or (m,) tonne/mm^3 > 0.
    """
    nodes, elements = check_mesh_arrays(nodes, elements, element)
    m = elements.shape[0]
    rho = np.broadcast_to(np.asarray(density, dtype=np.float64), (m,))
    if not np.all(np.isfinite(rho)) or np.any(rho <= 0.0):
        raise ValueError("density must be finite and > 0 (tonne/mm^3) for every element")
    masses = np.zeros((m, element.nodes_per_element))
    points = element.gauss_points
    shapes = element.shape_functions(points)
    dets = jacobian_determinants(element, nodes, elements, points)  # (m, p)
    for g in range(points.shape[0]):
        det = dets[:, g]
        if np.any(det <= 0.0):
            raise ValueError(f"element {int(np.argmin(det))} has a non-positive Jacobian")
        weight = element.gauss_weights[g]
        masses += (rho * det * weight)[:, None] * shapes[g][None, :]
    return masses


def lumped_mass(
    nodes: np.ndarray,
    elements: np.ndarray,
    density: float | np.ndarray,
    element: ElementType = QUAD4,
) -> np.ndarray:
    """Row-sum lumped mass of every node.

    Parameters
    ----------
    nodes : (n, dim) coordinates, mm.
    elements : (m, nodes_per_element) node numbers in the descriptor's order.
    density : float or (m,) array
        Mass density per element, tonne/mm^3, > 0.
    element : the element descriptor (default Quad4).

    Returns
    -------
    (n,) nodal masses, tonne (per mm thickness in 2D).
    """
    masses = element_lumped_masses(nodes, elements, density, element)
    corners = np.asarray(elements, dtype=np.int64).ravel()
    return np.bincount(corners, weights=masses.ravel(), minlength=np.shape(nodes)[0])
