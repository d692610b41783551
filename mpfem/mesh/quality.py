"""Element quality of a multi-body quad mesh: scaled Jacobian, aspect ratio, area error."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.mesh.multibody import MultiBodyMesh


@dataclass(frozen=True)
class MeshQuality:
    """Quality figures of a multi-body mesh.

    Parameters
    ----------
    n_bodies, n_elements, n_nodes : int
        Sizes of the mesh.
    min_elements_per_body, max_elements_per_body : int
        Smallest and largest element count of a body.
    min_scaled_jacobian : float
        Smallest corner scaled Jacobian over all quads: ``cross(e1, e2) / (|e1| |e2|)`` with
        ``e1, e2`` the two edges leaving a corner (1 for a rectangle, <= 0 for an inverted or
        non-convex quad); dimensionless.
    max_aspect_ratio : float
        Largest ratio of longest to shortest edge of one quad; dimensionless.
    max_relative_area_error : float
        Largest ``|A_mesh - pi R^2| / (pi R^2)`` over the bodies; dimensionless.
    total_relative_area_error : float
        ``(sum A_mesh - sum pi R^2) / sum pi R^2`` (negative: the mesh is smaller), signed.
    """

    n_bodies: int
    n_elements: int
    n_nodes: int
    min_elements_per_body: int
    max_elements_per_body: int
    min_scaled_jacobian: float
    max_aspect_ratio: float
    max_relative_area_error: float
    total_relative_area_error: float


def corner_scaled_jacobians(nodes: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Scaled Jacobian at the four corners of every quad, shape (n_elements, 4).

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, 2)
        Node coordinates, mm.
    quads : ndarray of int, shape (n_elements, 4)
        Connectivity.
    """
    x = nodes[quads]
    forward = np.roll(x, -1, axis=1) - x
    backward = np.roll(x, 1, axis=1) - x
    cross = forward[..., 0] * backward[..., 1] - forward[..., 1] * backward[..., 0]
    lengths = np.linalg.norm(forward, axis=-1) * np.linalg.norm(backward, axis=-1)
    return cross / lengths


def edge_aspect_ratios(nodes: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Longest over shortest edge of every quad, shape (n_elements,).

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, 2)
        Node coordinates, mm.
    quads : ndarray of int, shape (n_elements, 4)
        Connectivity.
    """
    x = nodes[quads]
    lengths = np.linalg.norm(np.roll(x, -1, axis=1) - x, axis=-1)
    return lengths.max(axis=1) / lengths.min(axis=1)


def mesh_quality(mesh: MultiBodyMesh) -> MeshQuality:
    """Quality report of a 2D multi-body quad mesh (see :class:`MeshQuality`)."""
    if mesh.dim != 2 or mesh.elements.shape[1] != 4:
        raise NotImplementedError("mesh quality is implemented for 2D quad meshes only")
    per_body = np.diff(mesh.body_element_start)
    areas = mesh.body_areas()
    exact = mesh.body_reference_measures()
    return MeshQuality(
        n_bodies=mesh.n_bodies,
        n_elements=mesh.n_elements,
        n_nodes=mesh.n_nodes,
        min_elements_per_body=int(per_body.min()),
        max_elements_per_body=int(per_body.max()),
        min_scaled_jacobian=float(corner_scaled_jacobians(mesh.nodes, mesh.elements).min()),
        max_aspect_ratio=float(edge_aspect_ratios(mesh.nodes, mesh.elements).max()),
        max_relative_area_error=float((np.abs(areas - exact) / exact).max()),
        total_relative_area_error=float((areas.sum() - exact.sum()) / exact.sum()),
    )
