"""COO assembly of local contact tangents, shared by the faceted and the smooth contact kernels.

Both take the local tangent by complex steps, d f / d x_k = Im f(x + i h e_k) / h with
h = COMPLEX_STEP mm (no subtractive cancellation: exact to round-off), and append it to the
global COO arrays with :func:`emit_tangent`.
"""

from __future__ import annotations

from numba import njit

COMPLEX_STEP = 1e-30


@njit(cache=True)
def emit_tangent(local_nodes, count, dim, work, cursor, rows, cols, values):
    """Append the local tangent work (dim count, dim count) as COO entries in global dofs."""
    n = dim * count
    for column in range(n):
        for row in range(n):
            rows[cursor] = dim * local_nodes[row // dim] + row % dim
            cols[cursor] = dim * local_nodes[column // dim] + column % dim
            values[cursor] = work[row, column]
            cursor += 1
    return cursor
