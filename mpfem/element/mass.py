"""Lumped (row-sum) nodal masses of plane-strain bilinear quads.

m_a = sum_e int_e rho N_a dA, by 2 x 2 Gauss quadrature (exact for the bilinear mass matrix
row sums), per unit thickness. For a parallelogram every node receives a quarter of the element
mass. Densities are in tonne/mm^3 (1 g/cm^3 = 1e-9 tonne/mm^3), so masses are in tonne per mm
thickness and m a is in N per mm thickness with a in mm/s^2.
"""

from __future__ import annotations

import numpy as np

from mpfem.element.shape import check_mesh_arrays

# 1 g/cm^3 in tonne/mm^3
GRAM_PER_CUBIC_CENTIMETRE = 1e-9

_XI = np.array([-1.0, 1.0, 1.0, -1.0])
_ETA = np.array([-1.0, -1.0, 1.0, 1.0])


def lumped_mass(nodes: np.ndarray, elements: np.ndarray, density: float | np.ndarray) -> np.ndarray:
    """Row-sum lumped mass of every node.

    Parameters
    ----------
    nodes : (n, 2) coordinates, mm.
    elements : (m, 4) node numbers, counter-clockwise.
    density : float or (m,) array
        Mass density per element, tonne/mm^3, > 0.

    Returns
    -------
    (n,) nodal masses, tonne per mm thickness.
    """
    nodes, elements = check_mesh_arrays(nodes, elements)
    m = elements.shape[0]
    rho = np.broadcast_to(np.asarray(density, dtype=np.float64), (m,))
    if not np.all(np.isfinite(rho)) or np.any(rho <= 0.0):
        raise ValueError("density must be finite and > 0 (tonne/mm^3) for every element")
    xe = nodes[elements]  # (m, 4, 2)
    masses = np.zeros((m, 4))
    gauss = 1.0 / np.sqrt(3.0)
    for xi, eta in zip(gauss * _XI, gauss * _ETA, strict=True):
        shape = 0.25 * (1.0 + _XI * xi) * (1.0 + _ETA * eta)
        dn = 0.25 * np.array([_XI * (1.0 + _ETA * eta), _ETA * (1.0 + _XI * xi)])  # (2, 4)
        jacobian = np.einsum("ra,mai->mri", dn, xe)
        det = jacobian[:, 0, 0] * jacobian[:, 1, 1] - jacobian[:, 0, 1] * jacobian[:, 1, 0]
        if np.any(det <= 0.0):
            raise ValueError(f"element {int(np.argmin(det))} has a non-positive Jacobian")
        masses += (rho * det)[:, None] * shape[None, :]
    return np.bincount(elements.ravel(), weights=masses.ravel(), minlength=nodes.shape[0])
