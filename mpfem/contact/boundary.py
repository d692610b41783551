"""Contact surfaces: slave nodes, master facets with their adjacency, the body of each facet and
the body moduli.

A surface has one facet type (:data:`mpfem.contact.geometry.FACET_TYPES`): "segment" in 2D,
where every boundary node starts exactly one boundary segment, so slave node ``i`` is
``facets[i, 0]`` and per-slave data (state, pressures) are indexed like the segments; and
"quadrilateral" in 3D (the faces of Hex8 elements), where the slaves are the facets' nodes in
increasing order and take part in node-to-plane contact only (body-body contact needs the
quadrilateral projection kernel, not implemented).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from mpfem.contact.geometry import (
    EDGE_FIRST_HALF,
    EDGE_SECOND_HALF,
    FACET_TYPES,
    LINEAR_END,
    MIRROR_X_END,
    MIRROR_Y_END,
    SMOOTH_END,
    spline_area_kernel,
)
from mpfem.contact.settings import ContactParameterError
from mpfem.element.types import QUAD9

# a boundary node where the boundary turns by more than this (degrees) in the initial mesh is a
# corner: the smooth contact curve keeps it sharp. A disc meshed with at least 6 boundary nodes
# turns by at most 60 degrees at a node; a half disc's ends on its mirror plane turn by 90
CORNER_ANGLE = 75.0

if TYPE_CHECKING:
    from mpfem.mesh.multibody import MultiBodyMesh


@dataclass(frozen=True, eq=False)
class ContactSurface:
    """The boundary facets of all bodies and what contact needs to know about them.

    Attributes
    ----------
    n_nodes : int
        Nodes of the whole mesh (the force array is (n_nodes, dim)).
    facet_type : str
        Key of FACET_TYPES: "segment" (2D) or "quadrilateral" (3D).
    slave_nodes : (n_slaves,) int
        Node id of every slave (2D: ``facets[:, 0]``).
    slave_body : (n_slaves,) int
        Body of every slave.
    facets : (n_facets, nodes per facet) int
        Master facets, oriented with the body inside (2D: counter-clockwise around each body).
    facet_neighbours : (n_facets, neighbours per facet) int
        Adjacent facet of the same body across each edge (2D: [previous, next] on the loop),
        -1 where there is none.
    facet_body : (n_facets,) int
        Body of each facet.
    body_facet_start : (n_bodies + 1,) int
        Body ``b`` owns facets ``body_facet_start[b]:body_facet_start[b + 1]``.
    body_modulus : (n_bodies,) float
        Contact modulus E* = E / (1 - nu^2) of each body, MPa.
    corner : (n_slaves,) bool
        2D: whether each slave node is a corner of its body's boundary (the smooth master
        curve keeps the corner there, :func:`mpfem.contact.geometry.spline_weights`); default
        none. :func:`contact_boundary` marks the nodes where the boundary turns by more than
        CORNER_ANGLE in the initial mesh.
    phantom : (n_slaves, 2) int
        2D: how the smooth contact curve of each segment treats its start and end
        (:data:`mpfem.contact.geometry.SMOOTH_END` etc.): smooth through the neighbour node,
        or, at a corner, through a phantom point; default LINEAR_END at every corner (the
        chord's extension), SMOOTH_END elsewhere. :func:`contact_boundary` gives the arc
        segment at the corner of a half disc on a mirror plane the mirror phantom, and the
        segments of a Quad9 mesh the edge codes (EDGE_FIRST_HALF, EDGE_SECOND_HALF): their
        curve is the element's parabolic edge.
    """

    n_nodes: int
    facet_type: str
    slave_nodes: np.ndarray
    slave_body: np.ndarray
    facets: np.ndarray
    facet_neighbours: np.ndarray
    facet_body: np.ndarray
    body_facet_start: np.ndarray
    body_modulus: np.ndarray
    corner: np.ndarray | None = None
    phantom: np.ndarray | None = None

    def __post_init__(self) -> None:
        kind = FACET_TYPES.get(self.facet_type)
        if kind is None:
            raise ContactParameterError(
                f"facet_type must be one of {sorted(FACET_TYPES)}, got {self.facet_type!r}"
            )
        n_facets = len(self.facets)
        if self.facets.shape != (n_facets, kind.nodes) or self.facet_neighbours.shape != (
            n_facets,
            kind.neighbours,
        ):
            raise ContactParameterError(
                f"{self.facet_type} facets need {kind.nodes} nodes and {kind.neighbours} "
                f"neighbours each, got facets {self.facets.shape} and neighbours "
                f"{self.facet_neighbours.shape}"
            )
        if self.slave_body.shape != self.slave_nodes.shape or self.facet_body.shape != (n_facets,):
            raise ContactParameterError("slave_body and facet_body must match slaves and facets")
        if self.corner is None:
            object.__setattr__(self, "corner", np.zeros(len(self.slave_nodes), dtype=np.bool_))
        else:
            corner = np.ascontiguousarray(self.corner, dtype=np.bool_)
            if corner.shape != self.slave_nodes.shape:
                raise ContactParameterError("corner must hold one flag per slave node")
            object.__setattr__(self, "corner", corner)
        if self.facet_type == "segment":
            if self.phantom is None:
                ends = np.full((len(self.facets), 2), SMOOTH_END, dtype=np.int64)
                ends[self.corner, 0] = LINEAR_END
                ends[self.corner[self.facet_neighbours[:, 1]], 1] = LINEAR_END
            else:
                ends = np.ascontiguousarray(self.phantom, dtype=np.int64)
                if ends.shape != (len(self.facets), 2):
                    raise ContactParameterError("phantom must hold two end codes per segment")
            object.__setattr__(self, "phantom", ends)
        # the 2D kernels read the neighbour columns as contiguous arrays
        columns = [np.ascontiguousarray(column) for column in self.facet_neighbours.T]
        object.__setattr__(self, "_neighbour_columns", tuple(columns))

    @cached_property
    def slave_modulus(self) -> np.ndarray:
        """Contact modulus E* of every slave's body, MPa, (n_slaves,)."""
        return self.body_modulus[self.slave_body]

    @property
    def dim(self) -> int:
        """Dimension of the space (2 or 3)."""
        return FACET_TYPES[self.facet_type].dim

    @property
    def n_slaves(self) -> int:
        """Number of slave nodes."""
        return len(self.slave_nodes)

    @property
    def n_facets(self) -> int:
        """Number of master facets."""
        return len(self.facets)

    @property
    def n_bodies(self) -> int:
        """Number of bodies."""
        return len(self.body_modulus)

    # the 2D (segment) names the search and the particle kernels use
    @property
    def segments(self) -> np.ndarray:
        """2D: the boundary segments (n_segments, 2), node pairs; slave i is segments[i, 0]."""
        return self.facets

    @property
    def n_segments(self) -> int:
        """2D: number of boundary segments (= slave nodes)."""
        return len(self.facets)

    @property
    def segment_previous(self) -> np.ndarray:
        """2D: the segment before each segment on its body loop, (n_segments,)."""
        return self._neighbour_columns[0]

    @property
    def segment_next(self) -> np.ndarray:
        """2D: the segment after each segment on its body loop, (n_segments,)."""
        return self._neighbour_columns[1]

    @property
    def segment_body(self) -> np.ndarray:
        """2D: body of each segment, (n_segments,)."""
        return self.facet_body

    @property
    def body_segment_start(self) -> np.ndarray:
        """2D: body b owns segments body_segment_start[b]:body_segment_start[b + 1]."""
        return self.body_facet_start


def contact_boundary(mesh: MultiBodyMesh, laws: Mapping[str, object] | Sequence) -> ContactSurface:
    """Contact surface (facet type "segment") of a 2D multi-body mesh.

    Parameters
    ----------
    mesh : MultiBodyMesh
        Bodies with closed counter-clockwise boundary loops.
    laws : mapping from material label to law, or sequence in ``mesh.materials`` order
        Material laws (any object with ``youngs_modulus`` and ``poisson_ratio`` in MPa, as the
        laws of :mod:`mpfem.material`).

    On a Quad9 mesh the smooth contact follows the elements' own parabolic edges
    (:func:`quad9_edge_phantoms`) instead of a Catmull-Rom curve through the boundary nodes:
    the contact then sees the body the elements discretise, and the area inside the curves is
    the elements' area.
    """
    if mesh.dim != 2:
        raise ContactParameterError(
            "contact_boundary builds 2D segment surfaces; a 3D mesh takes quadrilateral_surface"
        )
    if isinstance(laws, Mapping):
        missing = [m for m in mesh.materials if m not in laws]
        if missing:
            raise ContactParameterError(f"no material law for {missing}")
        ordered = [laws[m] for m in mesh.materials]
    else:
        ordered = list(laws)
        if len(ordered) != len(mesh.materials):
            raise ContactParameterError(
                f"{len(ordered)} laws given for {len(mesh.materials)} materials"
            )
    moduli = np.array(
        [law.youngs_modulus / (1.0 - law.poisson_ratio**2) for law in ordered], dtype=float
    )
    segments = np.asarray(mesh.boundary_segments, dtype=np.int64)
    starts = np.asarray(mesh.body_segment_start, dtype=np.int64)
    index = np.arange(len(segments))
    body = np.asarray(mesh.segment_body, dtype=np.int64)
    first, last = starts[body], starts[body + 1]
    previous = np.where(index == first, last - 1, index - 1)
    following = np.where(index == last - 1, first, index + 1)
    if not (
        np.array_equal(segments[previous, 1], segments[:, 0])
        and np.array_equal(segments[following, 0], segments[:, 1])
    ):
        raise ContactParameterError("boundary segments of a body do not form a closed loop")
    nodes = np.asarray(mesh.nodes, dtype=float)
    corner = boundary_corners(nodes, segments, previous)
    phantom = mirror_phantoms(nodes, segments, previous, corner, mesh.cut_face_nodes())
    if np.asarray(mesh.elements).shape[1] == QUAD9.nodes_per_element:
        # curved elements: the contact curve is the elements' own boundary
        phantom = quad9_edge_phantoms(segments, np.asarray(mesh.elements))
    return segment_surface(
        mesh.n_nodes, segments, previous, following, body, starts,
        moduli[np.asarray(mesh.body_material)], corner=corner, phantom=phantom,
    )  # fmt: skip


def quad9_edge_phantoms(segments: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """End codes (n_segments, 2) that put every boundary segment of a Quad9 mesh on its
    element's parabolic edge (:data:`mpfem.contact.geometry.EDGE_FIRST_HALF` for a segment from
    a corner to a mid-edge node, EDGE_SECOND_HALF from a mid-edge node to a corner)."""
    middle = np.zeros(int(max(elements.max(), segments.max())) + 1, dtype=bool)
    middle[elements[:, 4:8].ravel()] = True
    first = middle[segments[:, 1]]
    if not np.array_equal(first, ~middle[segments[:, 0]]):
        raise ContactParameterError(
            "Quad9 boundary segments must alternate corner and mid-edge nodes"
        )
    codes = np.where(first, EDGE_FIRST_HALF, EDGE_SECOND_HALF).astype(np.int64)
    return np.stack([codes, codes], axis=1)


def mirror_phantoms(
    nodes: np.ndarray,
    segments: np.ndarray,
    segment_previous: np.ndarray,
    corner: np.ndarray,
    cut_nodes: np.ndarray,
) -> np.ndarray:
    """End treatments (n_segments, 2) of the smooth contact curves: at a corner between a cut
    face (both nodes in ``cut_nodes``, on a mirror plane) and the body's free boundary, the cut
    segment keeps the chord (LINEAR_END: the cut stays straight) and the free segment takes the
    mirror image of its other node across the cut's line (MIRROR_X_END for a cut along y,
    MIRROR_Y_END along x), so that it follows the whole body's curve; other corners keep the
    chord on both sides, other ends are smooth. ``nodes`` (n_nodes, 2) in mm."""
    n = len(segments)
    ends = np.full((n, 2), SMOOTH_END, dtype=np.int64)
    on_cut = np.zeros(len(nodes), dtype=bool)
    on_cut[np.asarray(cut_nodes, dtype=np.int64)] = True
    cut_segment = on_cut[segments[:, 0]] & on_cut[segments[:, 1]]
    for i in np.flatnonzero(corner):
        incoming, outgoing = int(segment_previous[i]), i  # the segments ending and starting here
        ends[incoming, 1] = ends[outgoing, 0] = LINEAR_END
        if cut_segment[incoming] == cut_segment[outgoing]:
            continue
        cut, free, side = (
            (outgoing, incoming, 1) if cut_segment[outgoing] else (incoming, outgoing, 0)
        )
        dx, dy = np.abs(nodes[segments[cut, 1]] - nodes[segments[cut, 0]])
        ends[free, side] = MIRROR_X_END if dx < dy else MIRROR_Y_END
    return ends


def boundary_corners(
    nodes: np.ndarray, segments: np.ndarray, segment_previous: np.ndarray
) -> np.ndarray:
    """Corner flag of every segment's start node (n_segments,): the boundary turns there by more
    than CORNER_ANGLE degrees between the previous segment and this one (nodes in mm)."""
    incoming = nodes[segments[segment_previous, 1]] - nodes[segments[segment_previous, 0]]
    outgoing = nodes[segments[:, 1]] - nodes[segments[:, 0]]
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    dot = np.sum(incoming * outgoing, axis=1)
    return np.degrees(np.abs(np.arctan2(cross, dot))) > CORNER_ANGLE


def segment_surface(
    n_nodes: int,
    segments: np.ndarray,
    segment_previous: np.ndarray,
    segment_next: np.ndarray,
    segment_body: np.ndarray,
    body_segment_start: np.ndarray,
    body_modulus: np.ndarray,
    corner: np.ndarray | None = None,
    phantom: np.ndarray | None = None,
) -> ContactSurface:
    """Contact surface (facet type "segment") from 2D boundary loops given as arrays.

    segments (n, 2) node pairs counter-clockwise around each body (slave i is segments[i, 0]),
    segment_previous / segment_next (n,) the neighbouring segments on the loop, segment_body
    (n,) the body of each, body_segment_start (n_bodies + 1,) each body's first segment,
    body_modulus (n_bodies,) E* = E / (1 - nu^2) in MPa, corner (n,) the corner flag of
    each segment's start node (default none) and phantom (n, 2) the end treatments of the
    smooth curves (default: the chord at every corner).
    """
    segments = np.asarray(segments, dtype=np.int64)
    body = np.asarray(segment_body, dtype=np.int64)
    return ContactSurface(
        n_nodes=int(n_nodes),
        facet_type="segment",
        slave_nodes=segments[:, 0].copy(),
        slave_body=body,
        facets=segments,
        facet_neighbours=np.stack(
            [np.asarray(segment_previous), np.asarray(segment_next)], axis=1
        ).astype(np.int64),
        facet_body=body,
        body_facet_start=np.asarray(body_segment_start, dtype=np.int64),
        body_modulus=np.asarray(body_modulus, dtype=float),
        corner=corner,
        phantom=phantom,
    )


def quadrilateral_surface(
    n_nodes: int, faces: np.ndarray, face_body: np.ndarray, body_modulus: np.ndarray
) -> ContactSurface:
    """Contact surface (facet type "quadrilateral") of 3D bodies from their boundary faces.

    Parameters
    ----------
    n_nodes : int
        Nodes of the whole mesh.
    faces : (n_faces, 4) int
        Boundary faces (e.g. of Hex8 elements), corners counter-clockwise seen from outside,
        sorted by body.
    face_body : (n_faces,) int
        Body of each face, non-decreasing, bodies 0 .. n_bodies - 1.
    body_modulus : (n_bodies,) float
        Contact modulus E / (1 - nu^2) of each body, MPa.

    The slaves are the faces' nodes in increasing order; each takes the body of its first face.
    """
    faces = np.asarray(faces, dtype=np.int64)
    face_body = np.asarray(face_body, dtype=np.int64)
    body_modulus = np.asarray(body_modulus, dtype=float).ravel()
    if faces.ndim != 2 or faces.shape[1] != 4 or face_body.shape != (len(faces),):
        raise ContactParameterError(
            f"faces must be (n_faces, 4) with one body each, got {faces.shape} and "
            f"{face_body.shape}"
        )
    if faces.size and (faces.min() < 0 or faces.max() >= n_nodes):
        raise ContactParameterError(f"face nodes must lie in 0 .. {n_nodes - 1}")
    n_bodies = len(body_modulus)
    if np.any(np.diff(face_body) < 0) or (
        face_body.size and (face_body[0] < 0 or face_body[-1] >= n_bodies)
    ):
        raise ContactParameterError(
            f"face_body must be non-decreasing in 0 .. {n_bodies - 1} (faces sorted by body)"
        )
    if not np.all(np.isfinite(body_modulus) & (body_modulus > 0.0)):
        raise ContactParameterError("body_modulus must be positive moduli in MPa")
    slaves, first = np.unique(faces.ravel(), return_index=True)
    edges: dict[tuple[int, int], int] = {}
    for f, face in enumerate(faces):
        for k in range(4):
            edges[(int(face[k]), int(face[(k + 1) % 4]))] = f
    neighbours = np.full((len(faces), 4), -1, dtype=np.int64)
    for f, face in enumerate(faces):
        for k in range(4):
            neighbours[f, k] = edges.get((int(face[(k + 1) % 4]), int(face[k])), -1)
    return ContactSurface(
        n_nodes=int(n_nodes),
        facet_type="quadrilateral",
        slave_nodes=slaves,
        slave_body=face_body[first // 4],
        facets=faces,
        facet_neighbours=neighbours,
        facet_body=face_body,
        body_facet_start=np.searchsorted(face_body, np.arange(n_bodies + 1)).astype(np.int64),
        body_modulus=body_modulus,
    )


def body_areas(surface: ContactSurface, nodes: np.ndarray, smooth: bool = True) -> np.ndarray:
    """Area of each body inside its contact boundary, mm^2 (per unit thickness), (n_bodies,):
    inside the Catmull-Rom curve the smooth contact surface follows (``smooth``), or inside the
    boundary polygon. ``nodes`` (n_nodes, 2) coordinates, mm."""
    if surface.facet_type != "segment":
        raise ContactParameterError("body_areas is defined for 2D (segment) surfaces")
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    segments = surface.segments
    if smooth:
        shares = np.empty(surface.n_segments)
        spline_area_kernel(
            nodes, segments, surface.segment_previous, surface.segment_next, surface.phantom,
            shares,
        )  # fmt: skip
    else:
        a, b = nodes[segments[:, 0]], nodes[segments[:, 1]]
        shares = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    return np.add.reduceat(shares, surface.body_segment_start[:-1]) if len(shares) else shares
