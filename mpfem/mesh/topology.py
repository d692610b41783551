"""Topology helpers for 2D quadrilateral meshes: orientation, areas, boundary loops."""

from __future__ import annotations

import numpy as np

from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4


class MeshTopologyError(ValueError):
    """A mesh whose topology is not what a particle mesh must be (e.g. boundary not one loop)."""


def orient_counter_clockwise(nodes: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Quads reordered (0, 3, 2, 1) where their signed area is negative, shape (n_elements, 4)."""
    flipped = element_measures(QUAD4, nodes, quads) < 0.0
    oriented = quads.copy()
    oriented[flipped] = quads[flipped][:, ::-1][:, [3, 0, 1, 2]]
    return oriented


def boundary_loop(quads: np.ndarray) -> np.ndarray:
    """Boundary nodes of a simply connected quad mesh as one counter-clockwise loop.

    Boundary edges are the edges used by one element only; taken in the direction of their
    (counter-clockwise) element they run counter-clockwise around the mesh. The loop starts at
    the lowest boundary node id.

    Parameters
    ----------
    quads : ndarray of int, shape (n_elements, 4)
        Counter-clockwise connectivity.

    Returns
    -------
    ndarray of int, shape (n_boundary,)
        Node ids; node ``i`` is joined to node ``i + 1`` and the last to the first.

    Raises
    ------
    MeshTopologyError
        If the boundary is not a single closed loop.
    """
    edges = np.stack([quads, np.roll(quads, -1, axis=1)], axis=-1).reshape(-1, 2)
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    if counts.max() > 2:
        raise MeshTopologyError("an edge is shared by more than two elements")
    boundary_edges = edges[counts[inverse.ravel()] == 1]
    starts, ends = boundary_edges[:, 0], boundary_edges[:, 1]
    if len(np.unique(starts)) != len(starts):
        raise MeshTopologyError("a boundary node starts two boundary edges (pinched boundary)")
    successor = dict(zip(starts.tolist(), ends.tolist(), strict=True))
    loop = [int(starts.min())]
    for _ in range(len(starts) - 1):
        loop.append(successor.get(loop[-1], -1))
    if successor.get(loop[-1]) != loop[0] or len(set(loop)) != len(starts):
        raise MeshTopologyError(
            f"the boundary is not one closed loop ({len(starts)} boundary edges)"
        )
    return np.array(loop, dtype=np.int64)
