"""The multi-body mesh: every particle of a packing meshed, joined into one set of arrays.

The data model is dimension-generic (nodes of any dimension, any element width, boundary facets
of any width); only the 2D builder (discs, 4-node quads, 2-node boundary segments) exists now.
Body ``b`` owns the contiguous node range ``body_node_start[b]:body_node_start[b + 1]``, and
likewise for elements and boundary segments, so per-body data are plain slices.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mpfem.element.measures import element_measures
from mpfem.element.types import element_type_of
from mpfem.mesh.accuracy import DEFAULT_FINENESS
from mpfem.mesh.disc import (
    DiscMesh,
    MeshParameterError,
    check_area_loss,
    divisions_for_element_count,
    divisions_for_fineness,
    half_unit_disc,
    structured_unit_disc,
    structured_unit_disc_quad9,
)

if TYPE_CHECKING:
    from packings.model import Packing

# Fineness (diameter / element size) accepted per particle: below 2 a disc is not a disc, above
# 200 a single particle has ~30000 elements, far beyond any MPFEM use (the papers use 10-22).
FINENESS_RANGE = (2.0, 200.0)
MESH_KINDS = ("structured", "gmsh")
#: element orders of particle meshes: 1 bilinear Quad4, 2 biquadratic Quad9 (structured only)
MESH_ORDERS = (1, 2)


@dataclass(frozen=True, eq=False)
class MultiBodyMesh:
    """Meshes of all particles, concatenated body by body.

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, dim)
        Node coordinates, mm.
    elements : ndarray of int, shape (n_elements, nodes_per_element)
        Connectivity (2D: 4-node quads, counter-clockwise, or 9-node quads in the order of
        :data:`mpfem.element.types.QUAD9`).
    element_body : ndarray of int, shape (n_elements,)
        Body (particle) index of each element.
    element_material : ndarray of int, shape (n_elements,)
        Index into ``materials`` of each element.
    materials : tuple of str
        Material labels.
    node_body : ndarray of int, shape (n_nodes,)
        Body index of each node.
    boundary_segments : ndarray of int, shape (n_segments, nodes_per_facet)
        Boundary facets (2D: node pairs, oriented counter-clockwise around their body, the body
        on the left of each segment; segment ``i`` of a body ends where segment ``i + 1`` starts).
    segment_body : ndarray of int, shape (n_segments,)
        Body index of each boundary segment.
    body_node_start, body_element_start, body_segment_start : ndarray of int, shape (n_bodies+1,)
        Offsets: body ``b`` owns ``start[b]:start[b + 1]`` of nodes, elements, segments.
    body_centres : ndarray, shape (n_bodies, dim)
        Centre of the disc (sphere) each body meshes, mm.
    body_radii : ndarray, shape (n_bodies,)
        Radius of the disc (sphere) each body meshes, mm.
    body_material : ndarray of int, shape (n_bodies,)
        Index into ``materials`` of each body.
    body_cut : ndarray of int, shape (n_bodies,), optional
        Half discs cut by a mirror plane through their centre (2D): +1 the half x >= centre
        (cut face on the left), -1 the half x <= centre, 0 a whole disc (the default).
    """

    nodes: np.ndarray
    elements: np.ndarray
    element_body: np.ndarray
    element_material: np.ndarray
    materials: tuple[str, ...]
    node_body: np.ndarray
    boundary_segments: np.ndarray
    segment_body: np.ndarray
    body_node_start: np.ndarray
    body_element_start: np.ndarray
    body_segment_start: np.ndarray
    body_centres: np.ndarray
    body_radii: np.ndarray
    body_material: np.ndarray
    body_cut: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.body_cut is None:
            object.__setattr__(self, "body_cut", np.zeros(len(self.body_radii), dtype=np.int64))
        integer = (
            "elements",
            "element_body",
            "element_material",
            "node_body",
            "boundary_segments",
            "segment_body",
            "body_node_start",
            "body_element_start",
            "body_segment_start",
            "body_material",
            "body_cut",
        )
        for name in ("nodes", "body_centres", "body_radii", *integer):
            dtype = np.int64 if name in integer else np.float64
            array = np.array(getattr(self, name), dtype=dtype)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "materials", tuple(str(m) for m in self.materials))
        self._check()

    def _check(self) -> None:
        n_bodies = len(self.body_radii)
        for label, start, per_item, count in (
            ("node", self.body_node_start, self.node_body, len(self.nodes)),
            ("element", self.body_element_start, self.element_body, len(self.elements)),
            ("segment", self.body_segment_start, self.segment_body, len(self.boundary_segments)),
        ):
            if start.shape != (n_bodies + 1,) or start[0] != 0 or start[-1] != count:
                raise MeshParameterError(
                    f"body_{label}_start must have {n_bodies + 1} entries from 0 to {count}"
                )
            if np.any(np.diff(start) < 0) or not np.array_equal(
                per_item, np.repeat(np.arange(n_bodies), np.diff(start))
            ):
                raise MeshParameterError(f"{label}_body disagrees with body_{label}_start")
        if self.body_centres.shape != (n_bodies, self.dim):
            raise MeshParameterError(f"body_centres must have shape ({n_bodies}, {self.dim})")
        if not np.array_equal(self.element_material, self.body_material[self.element_body]):
            raise MeshParameterError("element_material disagrees with body_material")
        if self.elements.size and (self.elements.min() < 0 or self.elements.max() >= self.n_nodes):
            raise MeshParameterError("element connectivity refers to nodes that do not exist")
        if self.body_material.size and self.body_material.max() >= len(self.materials):
            raise MeshParameterError("a material index is beyond the materials tuple")
        if self.body_cut.shape != (n_bodies,) or not np.isin(self.body_cut, (-1, 0, 1)).all():
            raise MeshParameterError(f"body_cut must hold {n_bodies} values of -1, 0 or 1")

    # ---- sizes -------------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """Spatial dimension."""
        return self.nodes.shape[1]

    @property
    def n_bodies(self) -> int:
        """Number of bodies (particles)."""
        return len(self.body_radii)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.nodes)

    @property
    def n_elements(self) -> int:
        """Number of elements."""
        return len(self.elements)

    # ---- per-body access ---------------------------------------------------------------------
    def body_nodes(self, body: int) -> np.ndarray:
        """Node ids of one body, shape (n,)."""
        return np.arange(self.body_node_start[body], self.body_node_start[body + 1])

    def body_elements(self, body: int) -> np.ndarray:
        """Element ids of one body, shape (n,)."""
        return np.arange(self.body_element_start[body], self.body_element_start[body + 1])

    def boundary_nodes(self, body: int) -> np.ndarray:
        """Boundary node ids of one body, counter-clockwise (2D), shape (n,)."""
        first, last = self.body_segment_start[body], self.body_segment_start[body + 1]
        return self.boundary_segments[first:last, 0].copy()

    # ---- derived geometry --------------------------------------------------------------------
    def element_areas(self) -> np.ndarray:
        """Signed element measures, (n_elements,): areas in 2D (mm^2), volumes in 3D (mm^3).

        :func:`mpfem.element.measures.element_measures` of the descriptor of this mesh's
        dimension and element width (Quad4 exact for bilinear quads, Quad9 and Hex8 by their
        Gauss rules, exact for their own geometry).
        """
        element = element_type_of(self.dim, self.elements.shape[1])
        return element_measures(element, self.nodes, self.elements)

    def body_areas(self) -> np.ndarray:
        """Meshed area (2D, mm^2) or volume (3D, mm^3) of each body, shape (n_bodies,)."""
        return np.bincount(self.element_body, self.element_areas(), minlength=self.n_bodies)

    def body_reference_measures(self) -> np.ndarray:
        """Exact area pi R^2 (2D, mm^2; half of it for a half disc) or volume (3D, mm^3) of
        each body, (n_bodies,)."""
        if self.dim == 2:
            return np.pi * self.body_radii**2 * np.where(self.body_cut != 0, 0.5, 1.0)
        return 4.0 / 3.0 * np.pi * self.body_radii**3

    def cut_face_nodes(self) -> np.ndarray:
        """Nodes on the cut faces of half discs (their x equals the disc centre's), sorted ids.

        The symmetry condition of a mirror plane holds their x displacement at zero.
        """
        cut = self.body_cut[self.node_body] != 0
        on_face = self.nodes[:, 0] == self.body_centres[self.node_body, 0]
        return np.flatnonzero(cut & on_face)


def mesh_packing(
    packing: Packing,
    fineness: float | None = None,
    kind: str = "structured",
    element_size: float | None = None,
    target_elements: int | None = None,
    divisions: tuple[int, int] | None = None,
    subdivide: bool = False,
    rotation: float = 0.0,
    order: int = 1,
) -> MultiBodyMesh:
    """Mesh every particle of a 2D packing and join the meshes.

    Give at most one of ``fineness``, ``element_size``, ``target_elements``, ``divisions``;
    with none, ``fineness =`` :data:`mpfem.mesh.accuracy.DEFAULT_FINENESS` (20, the scene's
    default; for a disc the structured (10, 5) mesh, 300 elements and 321 nodes).

    Parameters
    ----------
    packing : packings.model.Packing
        2D packing (discs), centres and radii in mm.
    fineness : float, optional
        Diameter / element size of every particle, in [2, 200]: discs of all sizes get the same
        mesh, scaled (as in the papers).
    kind : {"structured", "gmsh"}
        O-grid quads (:mod:`mpfem.mesh.disc`) or gmsh recombined quads.
    element_size : float, optional
        One element size for all particles, mm; each disc's fineness is then its diameter over
        it and must lie in [2, 200].
    target_elements : int, optional
        Elements per disc, structured only (132, 300 reach the papers' counts exactly).
    divisions : (int, int), optional
        Structured core divisions m and outer layers k directly.
    subdivide : bool
        gmsh only: mesh at twice the size and split every element (all quads guaranteed).
    rotation : float
        Turn of every particle's mesh counter-clockwise, as a fraction of its boundary node
        spacing (angle = rotation x 2 pi / boundary nodes), in [0, 1). 0 leaves a node on the
        circle at 0, 90, 180 and 270 degrees (structured meshes), exactly where the contacts of
        a tetragonal lattice sit (see ``MeshSpec`` in :mod:`mpfem.scene`).
    order : {1, 2}
        Element order: 1 the bilinear Quad4, 2 the biquadratic Quad9 of the same element size
        (:func:`mpfem.mesh.disc.structured_unit_disc_quad9`: twice the boundary nodes, every
        boundary edge a parabola through three points of the circle); 2 is structured only and
        takes whole discs.

    Returns
    -------
    MultiBodyMesh
        Bodies in packing order.
    """
    centres, radii, labels = _validated_discs(packing)
    sides = np.asarray(packing.cut_sides(), dtype=np.int64)
    given = {
        name: value
        for name, value in (
            ("fineness", fineness),
            ("element_size", element_size),
            ("target_elements", target_elements),
            ("divisions", divisions),
        )
        if value is not None
    }
    if len(given) > 1:
        raise MeshParameterError(f"give only one of {', '.join(given)}")
    if kind not in MESH_KINDS:
        raise MeshParameterError(f"unknown mesh kind {kind!r}; choose one of {MESH_KINDS}")
    if kind == "structured" and subdivide:
        raise MeshParameterError("subdivide applies to gmsh meshes only")
    if kind == "gmsh" and (target_elements is not None or divisions is not None):
        raise MeshParameterError("target_elements and divisions apply to structured meshes only")
    if not (math.isfinite(rotation) and 0.0 <= rotation < 1.0):
        raise MeshParameterError(
            f"rotation is a fraction of the boundary node spacing in [0, 1), got {rotation!r}"
        )
    if order not in MESH_ORDERS:
        raise MeshParameterError(f"order must be one of {MESH_ORDERS}, got {order!r}")
    if order == 2 and (kind != "structured" or sides.any()):
        raise MeshParameterError(
            "second-order (Quad9) particle meshes are structured O-grids of whole discs: use "
            "kind = 'structured' and a packing without half discs on mirror walls"
        )
    if divisions is not None and len(divisions) != 2:
        raise MeshParameterError(f"divisions must be a pair (m, k), got {divisions!r}")
    if sides.any() and (kind != "structured" or rotation != 0.0):
        raise MeshParameterError(
            f"the packing has {np.count_nonzero(sides)} half disc(s) on mirror walls: they need "
            "structured meshes (kind = 'structured') that are not turned (rotation = 0), so that "
            "the cut runs along a line of nodes and the mesh keeps the mirror symmetry"
        )
    if target_elements is not None or divisions is not None:
        mk = divisions_for_element_count(target_elements) if divisions is None else divisions
        keys = [tuple(int(v) for v in mk)] * len(radii)
        build = structured_unit_disc if order == 1 else structured_unit_disc_quad9
    else:
        per_particle = _particle_fineness(radii, fineness, element_size)
        if kind == "structured":
            keys = [divisions_for_fineness(f) for f in per_particle]
            build = structured_unit_disc if order == 1 else structured_unit_disc_quad9
        else:
            keys = [(float(f), subdivide) for f in per_particle]
            build = _gmsh_builder()
    keys = [(key, int(side)) for key, side in zip(keys, sides, strict=True)]
    unique_keys = sorted(set(keys))
    lookup = {key: index for index, key in enumerate(unique_keys)}
    units = [
        _rotated(build(*key), rotation) if side == 0 else half_disc(key, side)
        for key, side in unique_keys
    ]
    for (key, side), unit in zip(unique_keys, units, strict=True):
        whole = np.pi * (0.5 if side else 1.0)
        element = element_type_of(2, unit.elements.shape[1])
        loss = 1.0 - float(element_measures(element, unit.nodes, unit.elements).sum()) / whole
        check_area_loss(loss, len(unit.boundary), _setting_name(kind, key, fineness))
    which = np.array([lookup[key] for key in keys], dtype=np.int64)
    return _assemble(centres, radii, labels, units, which, sides)


def _setting_name(kind: str, key: tuple, fineness: float | None) -> str:
    """The mesh setting of a unit mesh ``key`` for the area-loss message."""
    if fineness is not None:
        return f"fineness {fineness:g} ({kind})"
    if kind == "gmsh":
        return f"fineness {key[0]:.4g} (gmsh)"
    return f"the structured mesh (m, k) = {tuple(key)}"


def single_body_mesh(unit: DiscMesh, side: int = 0, label: str = "disc") -> MultiBodyMesh:
    """The multi-body mesh of one particle meshed by ``unit`` as it lies (centre at the
    origin, radius 1 for a unit mesh), cut ``side`` (0 whole, +-1 a half disc)."""
    return _assemble(
        np.zeros((1, 2)),
        np.ones(1),
        np.array([label]),
        [unit],
        np.zeros(1, dtype=np.int64),
        np.array([side], dtype=np.int64),
    )


def half_disc(divisions: tuple[int, int], side: int) -> DiscMesh:
    """The unit half-disc mesh keeping x >= 0 (side +1) or x <= 0 (side -1, the first turned by 180
    degrees, which the O-grid maps onto its own left half)."""
    m, k = divisions
    if m % 2:
        raise MeshParameterError(
            f"half discs need an even number of core divisions; this fineness gives ({m}, {k}): "
            "choose a fineness whose structured mesh has even m (e.g. 8, 12, 16, 20, 24)"
        )
    half = half_unit_disc(m, k)
    if side == 1:
        return half
    return dataclasses.replace(half, nodes=-half.nodes)


def _rotated(unit: DiscMesh, rotation: float) -> DiscMesh:
    """``unit`` turned counter-clockwise by ``rotation`` boundary node spacings."""
    if rotation == 0.0:
        return unit
    angle = rotation * 2.0 * math.pi / len(unit.boundary)
    turn = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    return dataclasses.replace(unit, nodes=unit.nodes @ turn.T)


def _gmsh_builder():
    """The gmsh unit-disc builder, imported only when a gmsh mesh is asked for."""
    from mpfem.mesh.gmsh_disc import gmsh_unit_disc

    return gmsh_unit_disc


def _validated_discs(packing: Packing) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (N, 2), radii (N,), material labels (N,) of a 2D packing, checked."""
    if packing.dim != 2:
        raise MeshParameterError(f"only 2D packings can be meshed so far, got {packing.dim}D")
    centres = np.asarray(packing.centres, dtype=float)
    radii = np.asarray(packing.radii, dtype=float)
    labels = np.asarray(packing.material, dtype=str)
    n = len(radii)
    if n == 0:
        raise MeshParameterError("the packing has no particles")
    if centres.shape != (n, 2) or labels.shape != (n,):
        raise MeshParameterError(
            f"packing arrays disagree: centres {centres.shape}, radii {radii.shape}, "
            f"materials {labels.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(centres).all(axis=1) | ~(radii > 0.0) | ~np.isfinite(radii))
    if bad.size:
        raise MeshParameterError(
            f"particle {bad[0]} has a non-finite centre or a radius that is not positive and finite"
        )
    return centres, radii, labels


def _particle_fineness(
    radii: np.ndarray, fineness: float | None, element_size: float | None
) -> np.ndarray:
    """Fineness of each particle, checked against FINENESS_RANGE, shape (N,)."""
    low, high = FINENESS_RANGE
    if element_size is not None:
        if not np.isfinite(element_size) or element_size <= 0.0:
            raise MeshParameterError(
                f"element_size must be positive and finite, got {element_size}"
            )
        per_particle = 2.0 * radii / element_size
        bad = np.flatnonzero((per_particle < low) | (per_particle > high))
        if bad.size:
            raise MeshParameterError(
                f"element_size {element_size} mm gives particle {bad[0]} (radius "
                f"{radii[bad[0]]:.6g} mm) fineness {per_particle[bad[0]]:.4g}, outside "
                f"[{low:g}, {high:g}]"
            )
        return per_particle
    value = DEFAULT_FINENESS if fineness is None else fineness
    if not np.isfinite(value) or not low <= value <= high:
        raise MeshParameterError(f"fineness must lie in [{low:g}, {high:g}], got {value!r}")
    return np.full(len(radii), float(value))


def _assemble(
    centres: np.ndarray,
    radii: np.ndarray,
    labels: np.ndarray,
    units: list[DiscMesh],
    which: np.ndarray,
    sides: np.ndarray | None = None,
) -> MultiBodyMesh:
    """Scale and translate unit-disc meshes ``units[which[b]]`` onto every particle ``b``."""
    n_bodies = len(radii)
    counts = np.array(
        [[len(u.nodes), len(u.elements), len(u.boundary)] for u in units], dtype=np.int64
    )[which]
    starts = np.zeros((n_bodies + 1, 3), dtype=np.int64)
    starts[1:] = np.cumsum(counts, axis=0)
    nodes = np.empty((starts[-1, 0], 2))
    elements = np.empty((starts[-1, 1], units[0].elements.shape[1]), dtype=np.int64)
    segments = np.empty((starts[-1, 2], 2), dtype=np.int64)
    for index, unit in enumerate(units):
        bodies = np.flatnonzero(which == index)
        node_offset = starts[bodies, 0]
        node_ids = node_offset[:, None] + np.arange(len(unit.nodes))
        nodes[node_ids] = centres[bodies, None, :] + radii[bodies, None, None] * unit.nodes
        element_ids = starts[bodies, 1][:, None] + np.arange(len(unit.elements))
        elements[element_ids] = node_offset[:, None, None] + unit.elements
        loop = np.stack([unit.boundary, np.roll(unit.boundary, -1)], axis=1)
        segment_ids = starts[bodies, 2][:, None] + np.arange(len(unit.boundary))
        segments[segment_ids] = node_offset[:, None, None] + loop
    materials, body_material = np.unique(labels, return_inverse=True)
    body_index = np.arange(n_bodies)
    element_body = np.repeat(body_index, counts[:, 1])
    return MultiBodyMesh(
        nodes=nodes,
        elements=elements,
        element_body=element_body,
        element_material=body_material[element_body],
        materials=tuple(materials.tolist()),
        node_body=np.repeat(body_index, counts[:, 0]),
        boundary_segments=segments,
        segment_body=np.repeat(body_index, counts[:, 2]),
        body_node_start=starts[:, 0],
        body_element_start=starts[:, 1],
        body_segment_start=starts[:, 2],
        body_centres=centres,
        body_radii=radii,
        body_material=body_material,
        body_cut=sides,
    )
