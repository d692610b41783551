"""Structured quadrilateral mesh of a disc: the O-grid ("butterfly") topology.

A square core of ``m x m`` elements is surrounded by four curved blocks of ``m x k`` elements
reaching out to the circle, so a disc has ``m^2 + 4 m k`` elements and ``(m + 1)^2 + 4 m k``
nodes, of which ``4 m`` lie on the circle. The papers' meshes: ``(m, k) = (10, 5)`` gives exactly
the 300 elements and 321 nodes of cu-packings-2d; ``(6, 4)`` gives the 132 elements of
cu-release-2d (with 145 nodes, not the paper's 169); 414 (ti64-hvc-2d3d) is not of the form
``m^2 + 4 m k``; the nearest well-shaped mesh is ``(10, 8)`` with 420 elements and 441 nodes.

Geometry. The core edges are circular arcs bulging outwards so that they meet the diagonals at
the core corners with a 120 degree interior angle (three elements of 120 degrees each at the
corner node, scaled Jacobian sin 120 = 0.87 there instead of sin 135 = 0.71 for a straight
square). The core interior is a Coons (linear transfinite) patch of its four edges. Each outer
block blends its nodes along straight rays from the core edge point to the circle point of the
same angle, with layer thicknesses growing linearly from the core element size to the element
size on the circle; the circle is divided uniformly in angle, so circle nodes lie on it exactly.
Everything is built by index arithmetic (no tolerance merging), element nodes counter-clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

# Each core edge is a circular arc whose tangent at the corners turns outwards by this angle:
# the core corner angle becomes 90 + 2 x 15 = 120 degrees, the two block corners 120 degrees too.
CORE_BULGE_ANGLE = np.pi / 12.0
# Admissible ratio k / m of outer-block layers to core divisions, m >= 2: inside it the edge aspect
# ratio stays <= 1.7 for m = 3..40 (measured); outside the layers stretch, e.g. (9, 9) gives 2.0
# and (8, 11) gives 2.7.
LAYER_RATIO_RANGE = (0.35, 0.8)
# Preferred ratio k / m (the cu-packings-2d mesh, m = 10, k = 5); ties in element count go to it.
PREFERRED_LAYER_RATIO = 0.5
# Largest share of the disc area a particle mesh may lose to its polygon (1 - meshed area / pi R^2,
# refused above it by mesh_packing and the scene parser). Measured losses (structured: exact for
# the 4 m-gon, polygon_area_loss; gmsh: the meshed unit disc): structured fineness < 2.93 is the
# square (m = 1, 36.3%: rho 0.90 by the meshed area is 1.41 by the disc areas), 2.93-4.89 the
# octagon (9.97%), 4.9-6 12 sides (4.5%), 8: 2.6%, 10: 1.6%, 20: 0.41%; gmsh fineness 2-2.5 an
# octagon (9.97%), 3: 6.5%, 4: 3.3%, 8: 0.97%. The bound keeps the coarsest mesh the tests use
# (structured fineness 4, tests/test_compaction_stability.py, tests/test_sweep.py: the octagon)
# with some margin and refuses the square; the papers' meshes (fineness 10-22) lose < 1.7%.
MAX_AREA_LOSS = 0.12


class MeshParameterError(ValueError):
    """Mesh parameters that cannot give a valid mesh (bad fineness, divisions, counts)."""


@dataclass(frozen=True)
class DiscMesh:
    """A mesh of one disc (unit radius or scaled), shared by all particles of equal parameters.

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, 2)
        Node coordinates (unit disc centred at the origin for cached meshes).
    elements : ndarray of int, shape (n_elements, 4) or (n_elements, 9)
        Quadrilateral connectivity, counter-clockwise (Quad4, or Quad9 in the order of
        :data:`mpfem.element.types.QUAD9`).
    boundary : ndarray of int, shape (n_boundary,)
        Nodes on the circle in counter-clockwise order (closed loop: last connects to first).
    """

    nodes: np.ndarray
    elements: np.ndarray
    boundary: np.ndarray


def element_count(divisions: int, layers: int) -> int:
    """Number of elements of the O-grid disc mesh, ``m^2 + 4 m k``."""
    return divisions * divisions + 4 * divisions * layers


def node_count(divisions: int, layers: int) -> int:
    """Number of nodes of the O-grid disc mesh, ``(m + 1)^2 + 4 m k``."""
    return (divisions + 1) ** 2 + 4 * divisions * layers


def divisions_for_element_count(target_elements: int) -> tuple[int, int]:
    """The ``(m, k)`` whose element count ``m^2 + 4 m k`` is nearest ``target_elements``.

    Only well-shaped meshes are considered (``k / m`` in ``LAYER_RATIO_RANGE``, or ``m = k = 1``
    for the coarsest); ties go to the ratio nearest ``PREFERRED_LAYER_RATIO``, then to smaller m.

    Parameters
    ----------
    target_elements : int
        Wanted elements per disc, >= 1.

    Returns
    -------
    (m, k) : tuple of int
        Core divisions per side and element layers in each outer block.
    """
    if int(target_elements) != target_elements or target_elements < 1:
        raise MeshParameterError(
            f"target_elements must be a positive integer, got {target_elements!r}"
        )
    target = int(target_elements)
    best: tuple[float, float, int, int] = (float(abs(element_count(1, 1) - target)), 0.0, 1, 1)
    m_max = int(np.sqrt(target)) + 2
    for m in range(2, m_max + 1):
        low = max(1, int(np.ceil(LAYER_RATIO_RANGE[0] * m)))
        high = int(np.floor(LAYER_RATIO_RANGE[1] * m))
        for k in range(low, high + 1):
            score = (
                float(abs(element_count(m, k) - target)),
                abs(k / m - PREFERRED_LAYER_RATIO),
                m,
                k,
            )
            best = min(best, score)
    return best[2], best[3]


def divisions_for_fineness(fineness: float) -> tuple[int, int]:
    """The ``(m, k)`` whose typical element size is ``diameter / fineness``.

    Typical element size is ``sqrt(disc area / n_elements)``, so the mesh should have about
    ``pi fineness^2 / 4`` elements. With ``k = m / 2`` the count is ``3 m^2``, hence
    ``m = fineness sqrt(pi / 12)`` rounded half up; k is ``m / 2`` rounded down or up, whichever
    count is nearer ``pi fineness^2 / 4`` (ties: down). The count is non-decreasing in fineness.
    Fineness 20 -> (10, 5), 300 elements; fineness 22 -> (11, 6), 385 elements (ti64-hvc-2d3d
    reports 414 at 22).

    Parameters
    ----------
    fineness : float
        Disc diameter over typical element size, > 0.
    """
    if not np.isfinite(fineness) or fineness <= 0.0:
        raise MeshParameterError(f"fineness must be a positive finite number, got {fineness!r}")
    divisions = max(1, int(np.floor(fineness * np.sqrt(np.pi / 12.0) + 0.5)))
    target = np.pi * fineness**2 / 4.0
    candidates = sorted({max(1, divisions // 2), max(1, (divisions + 1) // 2)})
    layers = min(candidates, key=lambda k: abs(element_count(divisions, k) - target))
    return divisions, layers


def polygon_area_loss(sides: int) -> float:
    """Share of a circle's area outside its inscribed regular polygon of ``sides`` vertices,
    ``1 - sides / (2 pi) sin(2 pi / sides)`` (the structured mesh's loss: its 4 m boundary
    nodes lie evenly on the circle and its edges are straight)."""
    return 1.0 - sides / (2.0 * np.pi) * np.sin(2.0 * np.pi / sides)


def structured_area_loss(fineness: float) -> float:
    """Share of the disc area the structured mesh of ``fineness`` loses (its 4 m-gon)."""
    divisions, _ = divisions_for_fineness(fineness)
    return polygon_area_loss(4 * divisions)


def smallest_structured_fineness(max_loss: float = MAX_AREA_LOSS) -> float:
    """The smallest fineness whose structured mesh loses at most ``max_loss`` of the disc area:
    the fineness at which the core divisions m = round(fineness sqrt(pi / 12)) reach the
    smallest m whose 4 m-gon is within the bound (2.93 for MAX_AREA_LOSS: m = 2)."""
    divisions = 1
    while polygon_area_loss(4 * divisions) > max_loss:
        divisions += 1
    return (divisions - 0.5) / np.sqrt(np.pi / 12.0)


def check_area_loss(loss: float, sides: int, what: str) -> None:
    """Refuse a particle mesh whose polygon (``sides`` boundary segments) loses ``loss`` (a share)
    of the disc area above MAX_AREA_LOSS; ``what`` names the mesh setting in the message."""
    if loss > MAX_AREA_LOSS:
        raise MeshParameterError(
            f"{what} meshes each disc as a {sides}-sided polygon that loses {loss:.1%} of the "
            f"disc area (at most {MAX_AREA_LOSS:.0%}); the smallest allowed structured fineness "
            f"is {np.ceil(100.0 * smallest_structured_fineness()) / 100.0:g}"
        )


def _core_half_width(divisions: int, layers: int) -> float:
    """Core half-width (unit disc) balancing core, radial and circumferential element sizes.

    With core element size ~ 2.2 a / m and circle element size pi / (2 m), layers of linearly
    growing thickness fill the mid-edge ray of length 1 - 1.13 a when
    ``1 - 1.13 a = k (2.2 a / m + pi / (2 m)) / 2``; clipped to [0.3, 0.6].
    """
    ratio = layers / divisions
    bulge = 1.0 + (1.0 - np.cos(CORE_BULGE_ANGLE)) / np.sin(CORE_BULGE_ANGLE)
    half_width = (1.0 - np.pi / 4.0 * ratio) / (bulge + 1.1 * ratio)
    return float(np.clip(half_width, 0.3, 0.6))


def _core_edge(half_width: float, t: np.ndarray) -> np.ndarray:
    """Points of the right core edge (x > 0) at parameters t in [-1, 1], shape (len(t), 2)."""
    radius = half_width / np.sin(CORE_BULGE_ANGLE)
    centre_x = half_width - radius * np.cos(CORE_BULGE_ANGLE)
    angle = t * CORE_BULGE_ANGLE
    return np.stack([centre_x + radius * np.cos(angle), radius * np.sin(angle)], axis=-1)


def _rotate(points: np.ndarray, quarter_turns: int) -> np.ndarray:
    """Rotate points, shape (..., 2), by quarter_turns x 90 degrees counter-clockwise."""
    x, y = points[..., 0], points[..., 1]
    for _ in range(quarter_turns % 4):
        x, y = -y, x
    return np.stack([x, y], axis=-1)


def _core_nodes(m: int, half_width: float) -> np.ndarray:
    """Coons patch of the four arc edges, nodes in grid order i + (m + 1) j, shape (n, 2)."""
    t = np.linspace(-1.0, 1.0, m + 1)
    right = _core_edge(half_width, t)  # x = +a side, running upwards (index j)
    top = _rotate(_core_edge(half_width, t), 1)[::-1]  # y = +a side, running rightwards (i)
    left = _rotate(_core_edge(half_width, t), 2)[::-1]  # x = -a side, upwards (j)
    bottom = _rotate(_core_edge(half_width, t), 3)  # y = -a side, rightwards (i)
    u = ((t + 1.0) / 2.0)[None, :, None]  # along i (x), axis 1
    v = ((t + 1.0) / 2.0)[:, None, None]  # along j (y), axis 0
    corner = {
        (0, 0): bottom[0],
        (1, 0): bottom[-1],
        (0, 1): top[0],
        (1, 1): top[-1],
    }
    patch = (
        (1.0 - u) * left[:, None, :]
        + u * right[:, None, :]
        + (1.0 - v) * bottom[None, :, :]
        + v * top[None, :, :]
        - (1.0 - u) * (1.0 - v) * corner[0, 0]
        - u * (1.0 - v) * corner[1, 0]
        - (1.0 - u) * v * corner[0, 1]
        - u * v * corner[1, 1]
    )
    return patch.reshape(-1, 2)


def _core_boundary_ids(m: int) -> np.ndarray:
    """Core boundary node ids counter-clockwise from the corner (a, -a), shape (4 m,)."""
    steps = np.arange(m)
    i = np.concatenate([np.full(m, m), m - steps, np.zeros(m, dtype=int), steps])
    j = np.concatenate([steps, np.full(m, m), m - steps, np.zeros(m, dtype=int)])
    return i + (m + 1) * j


def _layer_fractions(m: int, k: int, half_width: float) -> np.ndarray:
    """Blend fractions s_0 = 0 < ... < s_k = 1 of the layers, thickness growing linearly."""
    inner_size = 2.2 * half_width / m
    outer_size = np.pi / (2.0 * m)
    thickness = inner_size + (outer_size - inner_size) * (np.arange(k) + 0.5) / k
    return np.concatenate([[0.0], np.cumsum(thickness) / thickness.sum()])


@lru_cache(maxsize=1024)
def structured_unit_disc(divisions: int, layers: int) -> DiscMesh:
    """O-grid quadrilateral mesh of the unit disc (radius 1, centre 0), cached, read-only.

    Parameters
    ----------
    divisions : int
        m, elements along each side of the core square (>= 1).
    layers : int
        k, element layers between the core and the circle (>= 1).

    Returns
    -------
    DiscMesh
        ``m^2 + 4 m k`` counter-clockwise quads, ``(m + 1)^2 + 4 m k`` nodes, ``4 m`` of them on
        the circle (the last ``4 m`` node ids, in counter-clockwise order).
    """
    m, k = int(divisions), int(layers)
    if m != divisions or k != layers or m < 1 or k < 1:
        raise MeshParameterError(
            f"divisions and layers must be positive integers, got {divisions!r}, {layers!r}"
        )
    half_width = _core_half_width(m, k)
    core = _core_nodes(m, half_width)
    n_core, n_ring = (m + 1) ** 2, 4 * m

    t = np.linspace(-1.0, 1.0, m + 1)[:-1]
    inner = np.concatenate([_rotate(_core_edge(half_width, t), q) for q in range(4)])
    angle = -np.pi / 4.0 + (np.pi / 2.0) * np.arange(n_ring) / m
    outer = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    s = _layer_fractions(m, k, half_width)[1:, None, None]
    rings = (1.0 - s) * inner[None] + s * outer[None]
    rings[-1] = outer  # exactly on the circle, not a round-off blend
    nodes = np.concatenate([core, rings.reshape(-1, 2)])

    i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="xy")
    first = (i + (m + 1) * j).ravel()
    core_elements = np.stack([first, first + 1, first + m + 2, first + m + 1], axis=1)

    # ring_ids[l, p]: node at layer l (0 = core boundary) and angular position p
    ring_ids = np.empty((k + 1, n_ring), dtype=np.int64)
    ring_ids[0] = _core_boundary_ids(m)
    ring_ids[1:] = n_core + np.arange(k * n_ring).reshape(k, n_ring)
    nxt = np.roll(ring_ids, -1, axis=1)
    block_elements = np.stack([ring_ids[:-1], ring_ids[1:], nxt[1:], nxt[:-1]], axis=-1).reshape(
        -1, 4
    )

    elements = np.concatenate([core_elements, block_elements]).astype(np.int64)
    boundary = ring_ids[-1].copy()
    for array in (nodes, elements, boundary):
        array.setflags(write=False)
    return DiscMesh(nodes=nodes, elements=elements, boundary=boundary)


@lru_cache(maxsize=256)
def structured_unit_disc_quad9(divisions: int, layers: int) -> DiscMesh:
    """The O-grid of :func:`structured_unit_disc` with biquadratic elements, cached, read-only.

    The Q4 O-grid of ``(2 m, 2 k)`` divisions, its elements grouped in 2 x 2 blocks: the
    ``m^2 + 4 m k`` elements of the (m, k) Q4 mesh, each with nine nodes in the order of
    :data:`mpfem.element.types.QUAD9` (corners counter-clockwise, mid-edge nodes, centre), and
    ``8 m`` nodes on the circle, so that every element edge on it is a parabola through three
    points of the circle. The element size, hence the fineness, is that of the (m, k) mesh.

    Returns
    -------
    DiscMesh
        ``elements`` (m^2 + 4 m k, 9); ``boundary`` the 8 m circle nodes counter-clockwise,
        corners and mid-edge nodes alternating (the corner first).
    """
    m, k = int(divisions), int(layers)
    if m != divisions or k != layers or m < 1 or k < 1:
        raise MeshParameterError(
            f"divisions and layers must be positive integers, got {divisions!r}, {layers!r}"
        )
    fine = structured_unit_disc(2 * m, 2 * k)
    side, n_ring = 2 * m, 8 * m
    i, j = np.meshgrid(np.arange(0, side, 2), np.arange(0, side, 2), indexing="xy")
    first = (i + (side + 1) * j).ravel()
    row = side + 1
    core = np.stack(
        [
            first, first + 2, first + 2 + 2 * row, first + 2 * row,
            first + 1, first + 2 + row, first + 1 + 2 * row, first + row,
            first + 1 + row,
        ],
        axis=1,
    )  # fmt: skip
    rings = np.empty((2 * k + 1, n_ring), dtype=np.int64)
    rings[0] = _core_boundary_ids(side)
    rings[1:] = row**2 + np.arange(2 * k * n_ring).reshape(2 * k, n_ring)
    p = np.arange(0, n_ring, 2)
    q, r = (p + 1) % n_ring, (p + 2) % n_ring
    layer = np.arange(0, 2 * k, 2)[:, None]
    blocks = np.stack(
        [
            rings[layer, p], rings[layer + 2, p], rings[layer + 2, r], rings[layer, r],
            rings[layer + 1, p], rings[layer + 2, q], rings[layer + 1, r], rings[layer, q],
            rings[layer + 1, q],
        ],
        axis=-1,
    ).reshape(-1, 9)  # fmt: skip
    elements = np.concatenate([core, blocks]).astype(np.int64)
    boundary = fine.boundary.copy()
    elements.setflags(write=False)
    boundary.setflags(write=False)
    return DiscMesh(nodes=fine.nodes, elements=elements, boundary=boundary)


@lru_cache(maxsize=256)
def half_unit_disc(divisions: int, layers: int) -> DiscMesh:
    """The half x >= 0 of :func:`structured_unit_disc`: the mesh a mirror plane x = 0 cuts.

    The elements right of the vertical diameter, with the nodes they use. The O-grid is mirror
    symmetric about x = 0 and, for even ``divisions``, has a straight line of nodes there (the
    middle grid line of the core and the radial lines at 90 and 270 degrees), so the cut runs
    along element edges and the half mesh is exactly the full mesh's half: a compact meshed
    with whole discs and one meshed with halves on its mirror planes discretise the same
    solid. Nodes on the cut get x = 0 exactly (the core patch leaves round-off of 1e-17).

    Parameters
    ----------
    divisions : int
        m, core divisions; must be even.
    layers : int
        k, outer layers.

    Returns
    -------
    DiscMesh
        ``(m^2 + 4 m k) / 2`` counter-clockwise quads; ``boundary`` runs counter-clockwise from
        (0, -1) along the arc to (0, 1) and down the cut face back towards (0, -1).
    """
    m = int(divisions)
    if m != divisions or m < 2 or m % 2:
        raise MeshParameterError(
            f"a half-disc mesh needs an even number of core divisions (>= 2), got {divisions!r}"
        )
    full = structured_unit_disc(m, layers)
    centroid_x = full.nodes[full.elements, 0].mean(axis=1)
    kept = full.elements[centroid_x > 0.0]
    used = np.unique(kept)
    renumber = np.full(len(full.nodes), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    nodes = full.nodes[used].copy()
    elements = renumber[kept]
    scale = 1.0 / m
    on_cut = np.abs(nodes[:, 0]) < 1e-9 * scale
    nodes[on_cut, 0] = 0.0
    # the arc from 270 degrees (node angle -pi/2) counter-clockwise to 90 degrees
    angle = np.arctan2(full.nodes[full.boundary, 1], full.nodes[full.boundary, 0])
    arc = full.boundary[np.abs(angle) <= 0.5 * np.pi + 1e-12]
    arc = arc[np.argsort(angle[np.abs(angle) <= 0.5 * np.pi + 1e-12])]
    arc = renumber[arc]
    cut = np.flatnonzero(on_cut)
    cut = cut[np.argsort(-nodes[cut, 1])][1:-1]  # top to bottom, without the two arc ends
    boundary = np.concatenate([arc, cut]).astype(np.int64)
    if len(np.unique(boundary)) != len(boundary) or not np.allclose(
        np.hypot(*nodes[arc].T), 1.0, atol=1e-12
    ):
        raise MeshParameterError(f"half-disc mesh ({m}, {layers}): the cut missed the node lines")
    for array in (nodes, elements, boundary):
        array.setflags(write=False)
    return DiscMesh(nodes=nodes, elements=elements, boundary=boundary)
