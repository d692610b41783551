"""Global assembly of element vectors and matrices (scipy sparse CSR, fixed sparsity pattern).

The pattern of a mesh is built once (COO -> CSR, duplicates summed); each element entry keeps
the index of its CSR slot, so assembling a new tangent is one ``np.bincount``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from mpfem.element.quad_fbar import QuadResult, QuadState, fbar_quad_forces
from mpfem.element.shape import element_dofs


@dataclass(frozen=True)
class SparsityPattern:
    """CSR structure of the global matrix of a mesh and the slot of every element entry.

    Attributes
    ----------
    n_dofs : number of global degrees of freedom (2 per node).
    dofs : (m, 8) global dof numbers per element.
    indptr, indices : CSR structure (n_dofs + 1,), (nnz,).
    slots : (m * 64,) CSR data index of each element-matrix entry, row-major per element.
    """

    n_dofs: int
    dofs: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    slots: np.ndarray


def sparsity_pattern(elements: np.ndarray, n_nodes: int) -> SparsityPattern:
    """Build the CSR pattern of a Q4 mesh.

    Parameters
    ----------
    elements : (m, 4) node numbers.
    n_nodes : number of nodes n (the matrix is (2 n, 2 n)).
    """
    elements = np.asarray(elements)
    if elements.ndim != 2 or elements.shape[1] != 4:
        raise ValueError(f"elements must have shape (m, 4), got {elements.shape}")
    if elements.size and (elements.min() < 0 or elements.max() >= n_nodes):
        raise ValueError(f"elements refer to nodes outside 0..{n_nodes - 1}")
    dofs = element_dofs(elements)
    n_dofs = 2 * n_nodes
    rows = np.repeat(dofs, 8, axis=1).ravel()
    cols = np.tile(dofs, (1, 8)).ravel()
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
    """Sum element matrices (m, 8, 8) into the global CSR matrix (n_dofs, n_dofs)."""
    m = pattern.dofs.shape[0]
    if k_element.shape != (m, 8, 8):
        raise ValueError(f"k_element must have shape {(m, 8, 8)}, got {k_element.shape}")
    data = np.bincount(pattern.slots, weights=k_element.ravel(), minlength=pattern.indices.size)
    return sp.csr_matrix(
        (data, pattern.indices, pattern.indptr), shape=(pattern.n_dofs, pattern.n_dofs)
    )


def assemble_vector(elements: np.ndarray, f_element: np.ndarray, n_nodes: int) -> np.ndarray:
    """Sum element vectors (m, 8) into the global vector (2 n_nodes,), node-major dofs."""
    dofs = element_dofs(elements)
    if f_element.shape != dofs.shape:
        raise ValueError(f"f_element must have shape {dofs.shape}, got {f_element.shape}")
    return np.bincount(dofs.ravel(), weights=f_element.ravel(), minlength=2 * n_nodes)


def internal_force_and_tangent(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    state_n: QuadState,
    dt: float,
    pattern: SparsityPattern,
    fbar: bool = True,
) -> tuple[np.ndarray, sp.csr_matrix, QuadResult]:
    """Global internal force (2 n,) N/mm, tangent (2 n, 2 n) CSR and element results of a Q4 mesh.

    Parameters are those of :func:`mpfem.element.fbar_quad_forces`; ``pattern`` comes from
    :func:`sparsity_pattern` for the same elements.
    """
    result = fbar_quad_forces(nodes, nodes_n, elements, params, state_n, dt, True, fbar)
    f_int = assemble_vector(elements, result.internal_force, nodes.shape[0])
    return f_int, assemble_matrix(pattern, result.stiffness), result
