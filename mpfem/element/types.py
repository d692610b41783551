"""Element descriptors: one frozen object per element type (reference cell, quadrature, shapes).

A descriptor holds what assembly, mass lumping, cell measures and results files need to know
about an isoparametric element type, independent of the constitutive kernel:

- ``dim``, ``nodes_per_element``, ``dofs_per_node`` (= ``dim``, displacement elements);
- ``reference_nodes`` (n, dim): natural coordinates of the nodes in [-1, 1]^dim;
- ``gauss_points`` (p, dim), ``gauss_weights`` (p,): the full tensor-product 2-point Gauss rule
  (2 x 2 for Quad4, 2 x 2 x 2 for Hex8), point g at (1/sqrt 3) times reference node g, so the
  Gauss points are numbered like the nodes; ``centre_point`` (1, dim) and ``centre_weight`` (1,)
  the one-point rule (weight 2^dim);
- ``facets``: boundary facets in local node numbers (edges of Quad4, faces of Hex8), each
  ordered so that its right-hand normal (edge: the tangent turned clockwise; face: counter-
  clockwise seen from outside) points out of the element;
- ``meshio_cell`` and ``vtk_cell_id``: the cell name meshio uses and the VTK cell type number.

The shape functions of ``order`` 1 (Quad4, Hex8) are the multilinear Lagrange polynomials
N_a(xi) = 2^-dim prod_i (1 + xi_a,i xi_i), and their natural derivatives
dN_a / dxi_i = 2^-dim xi_a,i prod_{j != i} (1 + xi_a,j xi_j). Those of order 2 (Quad9) are the
tensor products N_a(xi) = prod_i l_{xi_a,i}(xi_i) of the 1D quadratic Lagrange polynomials
through -1, 0, 1: l_-1(t) = t (t - 1) / 2, l_0(t) = 1 - t^2, l_1(t) = t (t + 1) / 2; their full
Gauss rule has 3 points per direction, sqrt(3/5) times the reference nodes (numbered like the
nodes), weights the products of 5/9 (at +-sqrt(3/5)) and 8/9 (at 0). Degrees of freedom are
node-major: [u_1x, u_1y, (u_1z,) u_2x, ...].

Node order (the meshio / VTK order): Quad4 counter-clockwise from (-1, -1); Hex8 the bottom face
z = -1 counter-clockwise seen from +z, then the top face z = +1 in the same order; Quad9
(VTK_BIQUADRATIC_QUAD) the four corners as Quad4, the mid-edge nodes of the edges 0-1, 1-2, 2-3,
3-0, then the centre.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

_GAUSS = 1.0 / np.sqrt(3.0)
# the 3-point Gauss rule: points 0, +-sqrt(3/5) with weights 8/9, 5/9
_GAUSS3 = np.sqrt(0.6)
_GAUSS3_WEIGHTS = {0.0: 8.0 / 9.0, 1.0: 5.0 / 9.0}


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ElementType:
    """An isoparametric Lagrange element type (see the module docstring).

    Attributes
    ----------
    name : short name ("Quad4", "Hex8", "Quad9").
    dim : spatial dimension, 2 or 3.
    reference_nodes : (n, dim) natural coordinates of the nodes, entries +-1 (and 0, order 2).
    facets : (k, nodes per facet) local node numbers of the boundary facets, outward order.
    meshio_cell : meshio cell block name ("quad", "hexahedron", "quad9").
    vtk_cell_id : VTK cell type number (9 = VTK_QUAD, 12 = VTK_HEXAHEDRON, 28 =
        VTK_BIQUADRATIC_QUAD).
    order : polynomial order of the shape functions in each direction, 1 or 2.
    """

    name: str
    dim: int
    reference_nodes: np.ndarray
    facets: np.ndarray
    meshio_cell: str
    vtk_cell_id: int
    order: int = 1
    gauss_points: np.ndarray = field(init=False)
    gauss_weights: np.ndarray = field(init=False)
    centre_point: np.ndarray = field(init=False)
    centre_weight: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        nodes = np.asarray(self.reference_nodes, dtype=np.float64)
        if self.order not in (1, 2):
            raise ValueError(f"{self.name}: order must be 1 or 2, got {self.order!r}")
        count = (self.order + 1) ** self.dim
        if nodes.ndim != 2 or nodes.shape[1] != self.dim or nodes.shape[0] != count:
            raise ValueError(
                f"{self.name}: reference_nodes must have shape ({count}, {self.dim}), "
                f"got {nodes.shape}"
            )
        object.__setattr__(self, "reference_nodes", _frozen(nodes))
        object.__setattr__(self, "facets", _frozen(np.asarray(self.facets, dtype=np.int64)))
        if self.order == 1:
            points, weights = _GAUSS * nodes, np.ones(nodes.shape[0])
        else:
            points = _GAUSS3 * nodes
            weights = np.prod(np.vectorize(lambda c: _GAUSS3_WEIGHTS[abs(c)])(nodes), axis=1)
        object.__setattr__(self, "gauss_points", _frozen(points))
        object.__setattr__(self, "gauss_weights", _frozen(weights))
        object.__setattr__(self, "centre_point", _frozen(np.zeros((1, self.dim))))
        object.__setattr__(self, "centre_weight", _frozen(np.array([2.0**self.dim])))

    def __repr__(self) -> str:
        return f"ElementType({self.name})"

    @property
    def nodes_per_element(self) -> int:
        """Number of nodes n of one element."""
        return self.reference_nodes.shape[0]

    @property
    def dofs_per_node(self) -> int:
        """Displacement degrees of freedom per node (= dim)."""
        return self.dim

    @property
    def dofs_per_element(self) -> int:
        """nodes_per_element * dofs_per_node."""
        return self.nodes_per_element * self.dofs_per_node

    @property
    def n_gauss(self) -> int:
        """Number of points of the full Gauss rule ((order + 1)^dim)."""
        return self.gauss_points.shape[0]

    def _points(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=np.float64)
        if points.ndim == 1:
            points = points[None, :]
        if points.ndim != 2 or points.shape[1] != self.dim:
            raise ValueError(
                f"{self.name}: points must have shape (p, {self.dim}), got {points.shape}"
            )
        return points

    def shape_functions(self, points: np.ndarray) -> np.ndarray:
        """N_a at natural coordinates ``points`` (p, dim): array (p, n), dimensionless."""
        points = self._points(points)
        if self.order == 2:
            values, _ = _quadratic_factors(self.reference_nodes, points)
            return np.prod(values, axis=2)
        factors = 1.0 + self.reference_nodes[None, :, :] * points[:, None, :]  # (p, n, dim)
        values = 0.5**self.dim * factors[:, :, 0]
        for i in range(1, self.dim):
            values = values * factors[:, :, i]
        return values

    def natural_derivatives(self, points: np.ndarray) -> np.ndarray:
        """dN_a / dxi_i at natural coordinates ``points`` (p, dim): array (p, dim, n)."""
        points = self._points(points)
        if self.order == 2:
            values, slopes = _quadratic_factors(self.reference_nodes, points)
            derivatives = np.empty((points.shape[0], self.dim, self.nodes_per_element))
            for i in range(self.dim):
                product = slopes[:, :, i].copy()
                for j in range(self.dim):
                    if j != i:
                        product *= values[:, :, j]
                derivatives[:, i, :] = product
            return derivatives
        factors = 1.0 + self.reference_nodes[None, :, :] * points[:, None, :]  # (p, n, dim)
        derivatives = np.empty((points.shape[0], self.dim, self.nodes_per_element))
        for i in range(self.dim):
            value = 0.5**self.dim * self.reference_nodes[None, :, i]
            for j in range(self.dim):
                if j != i:
                    value = value * factors[:, :, j]
            derivatives[:, i, :] = value
        return derivatives

    def element_dofs(self, elements: np.ndarray) -> np.ndarray:
        """Global dof numbers (m, n dofs_per_node) of elements (m, n), node-major order."""
        elements = self.check_elements(elements)
        k = self.dofs_per_node
        dofs = np.empty((elements.shape[0], self.dofs_per_element), dtype=np.int64)
        for d in range(k):
            dofs[:, d::k] = k * elements + d
        return dofs

    def check_elements(self, elements: np.ndarray) -> np.ndarray:
        """elements as an integer array (m, nodes_per_element); ValueError naming the problem."""
        elements = np.asarray(elements)
        n = self.nodes_per_element
        if elements.ndim != 2 or elements.shape[1] != n:
            raise ValueError(f"{self.name} elements must have shape (m, {n}), got {elements.shape}")
        if elements.size and not np.issubdtype(elements.dtype, np.integer):
            raise ValueError(f"elements must be integer node numbers, got dtype {elements.dtype}")
        return elements


def _quadratic_factors(nodes: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 1D quadratic Lagrange factors l_{xi_a,i}(xi_i) and their slopes at ``points`` (p, dim)
    for reference ``nodes`` (n, dim) with entries -1, 0, 1: two arrays (p, n, dim)."""
    t = points[:, None, :]
    node = nodes[None, :, :]
    values = np.where(node == 0.0, 1.0 - t * t, 0.5 * t * (t + node))
    slopes = np.where(node == 0.0, -2.0 * t, t + 0.5 * node)
    return values, slopes


QUAD4 = ElementType(
    name="Quad4",
    dim=2,
    reference_nodes=np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]),
    facets=np.array([[0, 1], [1, 2], [2, 3], [3, 0]]),
    meshio_cell="quad",
    vtk_cell_id=9,
)
"""Bilinear quadrilateral, counter-clockwise nodes; facets are its four edges."""

HEX8 = ElementType(
    name="Hex8",
    dim=3,
    reference_nodes=np.array(
        [
            [-1.0, -1.0, -1.0],
            [1.0, -1.0, -1.0],
            [1.0, 1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
            [1.0, -1.0, 1.0],
            [1.0, 1.0, 1.0],
            [-1.0, 1.0, 1.0],
        ]
    ),
    # outward (counter-clockwise seen from outside): z-, z+, y-, x+, y+, x-
    facets=np.array(
        [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ]
    ),
    meshio_cell="hexahedron",
    vtk_cell_id=12,
)
"""Trilinear hexahedron (VTK node order); facets are its six faces."""

QUAD9 = ElementType(
    name="Quad9",
    dim=2,
    reference_nodes=np.array(
        [
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
            [0.0, -1.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [-1.0, 0.0],
            [0.0, 0.0],
        ]
    ),
    facets=np.array([[0, 1, 4], [1, 2, 5], [2, 3, 6], [3, 0, 7]]),
    meshio_cell="quad9",
    vtk_cell_id=28,
    order=2,
)
"""Biquadratic (Lagrange) quadrilateral, VTK_BIQUADRATIC_QUAD node order; facets are its four
edges as (start corner, end corner, mid-edge node). Its kernel is
:func:`mpfem.element.fbar_quad_forces` with ``element=QUAD9``; particle meshes of it come from
``[mesh] order = 2`` (implicit and explicit solvers)."""

ELEMENT_TYPES = (QUAD4, QUAD9, HEX8)


def element_type_of(dim: int, nodes_per_element: int) -> ElementType:
    """The descriptor of a mesh with ``dim``-dimensional nodes and elements of that many nodes.

    Raises ValueError for a combination no descriptor covers.
    """
    for element in ELEMENT_TYPES:
        if element.dim == dim and element.nodes_per_element == nodes_per_element:
            return element
    raise ValueError(
        f"no element type has {nodes_per_element} nodes in {dim}D (known: "
        + ", ".join(f"{e.name} ({e.nodes_per_element} nodes, {e.dim}D)" for e in ELEMENT_TYPES)
        + ")"
    )
