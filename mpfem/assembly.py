"""Global assembly of element vectors and matrices (scipy sparse CSR, fixed sparsity pattern).

The pattern of a mesh is built once (COO -> CSR, duplicates summed); each element entry keeps
the index of its CSR slot, so assembling a new tangent is one ``np.bincount``. Every function
takes the element descriptor (``mpfem.element.types``, default Q4): an element has
d = nodes_per_element * dofs_per_node degrees of freedom (8 for Q4, 24 for Hex8), node-major.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from mpfem.element.hex_fbar import HexResult, HexState, fbar_hex_forces
from mpfem.element.quad_fbar import QuadResult, QuadState, fbar_quad_forces
from mpfem.element.types import HEX8, QUAD4, QUAD9, ElementType


@dataclass(frozen=True)
class SparsityPattern:
    """CSR structure of the global matrix of a mesh and the slot of every element entry.

    Attributes
    ----------
    n_dofs : number of global degrees of freedom (dofs_per_node per node).
    dofs : (m, d) global dof numbers per element (d = 8 for Q4, 24 for Hex8).
    indptr, indices : CSR structure (n_dofs + 1,), (nnz,).
    slots : (m * d * d,) CSR data index of each element-matrix entry, row-major per element.
    """

    n_dofs: int
    dofs: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    slots: np.ndarray


def sparsity_pattern(
    elements: np.ndarray, n_nodes: int, element: ElementType = QUAD4
) -> SparsityPattern:
    """Build the CSR pattern of a mesh of one element type.

    Parameters
    ----------
    elements : (m, nodes_per_element) node numbers.
    n_nodes : number of nodes n (the matrix is (k n, k n), k = dofs_per_node).
    element : the element descriptor (default Q4).
    """
    elements = element.check_elements(elements)
    if elements.size and (elements.min() < 0 or elements.max() >= n_nodes):
        raise ValueError(f"elements refer to nodes outside 0..{n_nodes - 1}")
    dofs = element.element_dofs(elements)
    n_dofs = element.dofs_per_node * n_nodes
    d = element.dofs_per_element
    rows = np.repeat(dofs, d, axis=1).ravel()
    cols = np.tile(dofs, (1, d)).ravel()
    # one key per (row, col); np.unique sorts them row-major and gives each entry its CSR slot
    keys = rows * n_dofs + cols
    unique_keys, slots = np.unique(keys, return_inverse=True)
    unique_rows = unique_keys // n_dofs
    indices = (unique_keys % n_dofs).astype(np.int64)
    indptr = np.zeros(n_dofs + 1, dtype=np.int64)
    np.add.at(indptr, unique_rows + 1, 1)
    np.cumsum(indptr, out=indptr)
    return SparsityPattern(n_dofs, dofs, indptr, indices, slots.ravel().astype(np.int64))


def assemble_matrix(pattern: SparsityPattern, k_element: np.ndarray) -> sp.csr_matrix:
    """Sum element matrices (m, d, d) into the global CSR matrix (n_dofs, n_dofs).

    d is the number of dofs per element of the pattern (8 for Q4, 24 for Hex8).
    """
    m, d = pattern.dofs.shape
    if k_element.shape != (m, d, d):
        raise ValueError(f"k_element must have shape {(m, d, d)}, got {k_element.shape}")
    data = np.bincount(pattern.slots, weights=k_element.ravel(), minlength=pattern.indices.size)
    return sp.csr_matrix(
        (data, pattern.indices, pattern.indptr), shape=(pattern.n_dofs, pattern.n_dofs)
    )


def assemble_vector(
    elements: np.ndarray, f_element: np.ndarray, n_nodes: int, element: ElementType = QUAD4
) -> np.ndarray:
    """Sum element vectors (m, d) into the global vector (k n_nodes,), node-major dofs.

    d = nodes_per_element * k, k = dofs_per_node of ``element`` (default Q4: d = 8, k = 2).
    """
    dofs = element.element_dofs(elements)
    if f_element.shape != dofs.shape:
        raise ValueError(f"f_element must have shape {dofs.shape}, got {f_element.shape}")
    return np.bincount(
        dofs.ravel(), weights=f_element.ravel(), minlength=element.dofs_per_node * n_nodes
    )


def internal_force_and_tangent(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    state_n: QuadState | HexState,
    dt: float,
    pattern: SparsityPattern,
    fbar: bool = True,
    element: ElementType = QUAD4,
) -> tuple[np.ndarray, sp.csr_matrix, QuadResult | HexResult]:
    """Global internal force (k n,), tangent (k n, k n) CSR and element results of a mesh.

    Q4 (default) and Q9 (N/mm per mm thickness) call :func:`mpfem.element.fbar_quad_forces`,
    Hex8 (N, N/mm) :func:`mpfem.element.fbar_hex_forces`, with their parameters; ``pattern``
    comes from :func:`sparsity_pattern` for the same elements and descriptor.
    """
    if element is QUAD4 or element is QUAD9:
        result = fbar_quad_forces(
            nodes, nodes_n, elements, params, state_n, dt, True, fbar, element=element
        )
    elif element is HEX8:
        result = fbar_hex_forces(nodes, nodes_n, elements, params, state_n, dt, True, fbar)
    else:
        raise ValueError(f"no F-bar kernel for element type {element.name}")
    f_int = assemble_vector(elements, result.internal_force, nodes.shape[0], element)
    return f_int, assemble_matrix(pattern, result.stiffness), result
