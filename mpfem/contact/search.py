"""Contact search: body bounding boxes on a cell grid (broad phase), projection (narrow phase).

Broad phase: the bounding box of each body's boundary in the current configuration, inflated by
a margin, is entered in every cell of a uniform grid it overlaps (cell size = the largest box
extent, so a box covers at most 2 x 2 cells in 2D); boxes sharing a cell are tested for overlap
and a pair is reported once, by the cell holding the lower corner of the boxes' intersection.
Narrow phase: every slave point of one body inside the other body's box is projected on that
body's segments; both orders are searched (two-pass), and each slave point keeps the active
projection (0 <= xi <= 1, pressure > 0, shallower than the depth limit) with the smallest gap.
The slave points are the Gauss points of every boundary segment projected on the master
curves (smooth surface, :mod:`mpfem.contact.smooth`), or the boundary nodes projected on the
master polygon (faceted, :func:`mpfem.contact.geometry.project_on_segment`). The cost is
linear in the number of bodies for packings of bounded size ratio: each body meets a bounded
number of neighbours.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mpfem.contact.boundary import ContactSurface
from mpfem.contact.geometry import project_on_segment
from mpfem.contact.normal import penalty_stiffness
from mpfem.contact.settings import ContactParameterError, ContactSettings
from mpfem.contact.smooth import GAUSS_POINTS, POINTS, gauss_narrow_phase_kernel


@njit(cache=True)
def body_boxes_kernel(nodes, segments, body_segment_start, margin, boxes):
    """Fill boxes (n_bodies, 4) = [x_min, y_min, x_max, y_max] of each body's boundary nodes,
    inflated by margin (mm)."""
    for body in range(body_segment_start.size - 1):
        x_min = np.inf
        y_min = np.inf
        x_max = -np.inf
        y_max = -np.inf
        for i in range(body_segment_start[body], body_segment_start[body + 1]):
            x = nodes[segments[i, 0], 0]
            y = nodes[segments[i, 0], 1]
            x_min = min(x_min, x)
            y_min = min(y_min, y)
            x_max = max(x_max, x)
            y_max = max(y_max, y)
        boxes[body, 0] = x_min - margin
        boxes[body, 1] = y_min - margin
        boxes[body, 2] = x_max + margin
        boxes[body, 3] = y_max + margin


@njit(cache=True)
def _cell_range(boxes, body, x0, y0, cell, nx, ny):
    """Cells (ix0, iy0, ix1, iy1) covered by a box, clipped to the grid."""
    ix0 = min(nx - 1, max(0, int((boxes[body, 0] - x0) / cell)))
    iy0 = min(ny - 1, max(0, int((boxes[body, 1] - y0) / cell)))
    ix1 = min(nx - 1, max(0, int((boxes[body, 2] - x0) / cell)))
    iy1 = min(ny - 1, max(0, int((boxes[body, 3] - y0) / cell)))
    return ix0, iy0, ix1, iy1


@njit(cache=True)
def _grid_pairs(boxes, items, cell_start, x0, y0, cell, nx, pairs, fill):
    """Count (fill=False) or write (fill=True) the overlapping box pairs, each once."""
    count = 0
    for c in range(cell_start.size - 1):
        cx = c % nx
        cy = c // nx
        for u in range(cell_start[c], cell_start[c + 1]):
            i = items[u]
            for w in range(u + 1, cell_start[c + 1]):
                j = items[w]
                lo_x = max(boxes[i, 0], boxes[j, 0])
                lo_y = max(boxes[i, 1], boxes[j, 1])
                if lo_x > min(boxes[i, 2], boxes[j, 2]) or lo_y > min(boxes[i, 3], boxes[j, 3]):
                    continue
                # report the pair only in the cell holding the intersection's lower corner
                own_x = max(0, int((lo_x - x0) / cell))
                own_y = max(0, int((lo_y - y0) / cell))
                if own_x != cx or own_y != cy:
                    continue
                if fill:
                    pairs[count, 0] = min(i, j)
                    pairs[count, 1] = max(i, j)
                count += 1
    return count


@njit(cache=True)
def candidate_pairs_kernel(boxes):
    """Pairs (k, 2) of bodies whose boxes overlap, i < j, found with a uniform cell grid."""
    n = boxes.shape[0]
    x0 = boxes[:, 0].min()
    y0 = boxes[:, 1].min()
    cell = max((boxes[:, 2] - boxes[:, 0]).max(), (boxes[:, 3] - boxes[:, 1]).max())
    nx = int((boxes[:, 2].max() - x0) / cell) + 1
    ny = int((boxes[:, 3].max() - y0) / cell) + 1
    # sparse scenes: coarsen the grid so it never has many more cells than bodies
    while nx * ny > 4 * n + 16:
        cell *= 2.0
        nx = int((boxes[:, 2].max() - x0) / cell) + 1
        ny = int((boxes[:, 3].max() - y0) / cell) + 1
    cell_count = np.zeros(nx * ny + 1, dtype=np.int64)
    for body in range(n):
        ix0, iy0, ix1, iy1 = _cell_range(boxes, body, x0, y0, cell, nx, ny)
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                cell_count[iy * nx + ix + 1] += 1
    cell_start = np.cumsum(cell_count)
    items = np.empty(cell_start[-1], dtype=np.int64)
    cursor = cell_start[:-1].copy()
    for body in range(n):
        ix0, iy0, ix1, iy1 = _cell_range(boxes, body, x0, y0, cell, nx, ny)
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                items[cursor[iy * nx + ix]] = body
                cursor[iy * nx + ix] += 1
    pairs = np.empty((0, 2), dtype=np.int64)
    count = _grid_pairs(boxes, items, cell_start, x0, y0, cell, nx, pairs, False)
    pairs = np.empty((count, 2), dtype=np.int64)
    _grid_pairs(boxes, items, cell_start, x0, y0, cell, nx, pairs, True)
    return pairs


@njit(cache=True)
def narrow_phase_kernel(
    nodes,
    segments,
    segment_previous,
    segment_next,
    body_segment_start,
    body_modulus,
    boxes,
    pairs,
    lengths,
    multiplier,
    normal,
    depth_limit,
    master,
    gap,
):
    """For every slave, the active master segment with the smallest gap (two-pass).

    master (n_slaves,) must hold -1 and gap (n_slaves,) +inf on entry; they are overwritten for
    every slave that finds an active projection.
    """
    x = np.empty((5, 2))
    for k in range(pairs.shape[0]):
        for order in range(2):
            slave_body = pairs[k, order]
            master_body = pairs[k, 1 - order]
            for i in range(body_segment_start[slave_body], body_segment_start[slave_body + 1]):
                s = segments[i, 0]
                xs = nodes[s, 0]
                ys = nodes[s, 1]
                if (
                    xs < boxes[master_body, 0]
                    or xs > boxes[master_body, 2]
                    or ys < boxes[master_body, 1]
                    or ys > boxes[master_body, 3]
                ):
                    continue
                stiffness = 0.0
                for m in range(
                    body_segment_start[master_body], body_segment_start[master_body + 1]
                ):
                    a = segments[m, 0]
                    b = segments[m, 1]
                    dx = nodes[b, 0] - nodes[a, 0]
                    dy = nodes[b, 1] - nodes[a, 1]
                    length2 = dx * dx + dy * dy
                    mx = xs - 0.5 * (nodes[a, 0] + nodes[b, 0])
                    my = ys - 0.5 * (nodes[a, 1] + nodes[b, 1])
                    if mx * mx + my * my > (1.0 + depth_limit) ** 2 * length2:
                        continue
                    x[0, 0] = xs
                    x[0, 1] = ys
                    for r, node in enumerate(
                        (segments[segment_previous[m], 0], a, b, segments[segment_next[m], 1])
                    ):
                        x[r + 1, 0] = nodes[node, 0]
                        x[r + 1, 1] = nodes[node, 1]
                    xi, g, _, _ = project_on_segment(x)
                    # written so that a NaN projection (no real root on a non-convex face)
                    # is rejected too: every comparison with NaN is false
                    if not (0.0 <= xi <= 1.0) or not (g >= -depth_limit * np.sqrt(length2)):
                        continue
                    if g >= gap[i]:
                        continue
                    if stiffness == 0.0:
                        stiffness = penalty_stiffness(
                            normal, body_modulus[slave_body], body_modulus[master_body], lengths[i]
                        )
                    if multiplier[i] - stiffness * g <= 0.0:
                        continue
                    master[i] = m
                    gap[i] = g


def body_boxes(boundary: ContactSurface, nodes: np.ndarray, margin: float) -> np.ndarray:
    """Bounding boxes of every body's boundary, inflated by ``margin`` mm.

    Returns
    -------
    (n_bodies, 4) array [x_min, y_min, x_max, y_max], mm.
    """
    nodes = _checked_nodes(boundary, nodes)
    if not (np.isfinite(margin) and margin >= 0.0):
        raise ContactParameterError(f"margin must be finite and >= 0 mm, got {margin!r}")
    boxes = np.empty((boundary.n_bodies, 4))
    body_boxes_kernel(nodes, boundary.segments, boundary.body_segment_start, float(margin), boxes)
    return boxes


def candidate_pairs(boxes: np.ndarray) -> np.ndarray:
    """Body pairs (k, 2), i < j, whose boxes (n_bodies, 4) overlap (broad phase, cell grid)."""
    boxes = np.ascontiguousarray(boxes, dtype=np.float64)
    if boxes.ndim != 2 or boxes.shape[1] != 4 or not np.all(np.isfinite(boxes)):
        raise ContactParameterError("boxes must be a finite (n_bodies, 4) array")
    if boxes.shape[0] < 2:
        return np.empty((0, 2), dtype=np.int64)
    return candidate_pairs_kernel(boxes)


def find_masters(
    boundary: ContactSurface,
    nodes: np.ndarray,
    lengths: np.ndarray,
    multiplier: np.ndarray,
    settings: ContactSettings,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Master segment of each slave: broad and narrow phase of particle-particle contact in the
    current configuration.

    Parameters
    ----------
    boundary : ContactSurface
    nodes : (n_nodes, 2) current coordinates, mm.
    lengths : (n_slaves,) penalty element size of each slave, mm: the tributary boundary
        length (faceted) or the chord length of the slave segment (smooth), at t_n.
    multiplier : (n_slaves, POINTS) augmented-Lagrangian multipliers, MPa (zeros for the
        penalty).
    settings : ContactSettings (``surface`` picks the narrow phase)

    Returns
    -------
    master : (n_slaves, POINTS) active master segment of each slave point, -1 if none (faceted:
        column 0 holds the slave node's, the others -1).
    gap : (n_slaves, POINTS) its gap, mm (+inf if none).
    pairs : (k, 2) body pairs of the broad phase.
    """
    return unchecked_find_masters(
        boundary, _checked_nodes(boundary, nodes), lengths, multiplier, settings
    )


def unchecked_find_masters(
    boundary: ContactSurface,
    nodes: np.ndarray,
    lengths: np.ndarray,
    multiplier: np.ndarray,
    settings: ContactSettings,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`find_masters` on ``nodes`` the caller has validated already (a finite,
    contiguous float64 (n_nodes, 2) array: the solvers' fast path, every step)."""
    edges = nodes[boundary.segments[:, 1]] - nodes[boundary.segments[:, 0]]
    squares = edges**2
    # the root of the largest squared length: the same number as the largest root (sqrt is
    # correctly rounded, hence monotone), one root instead of one per segment
    longest = float(np.sqrt((squares[:, 0] + squares[:, 1]).max()))
    margin = max(settings.search_margin, settings.depth_limit) * longest
    if not (np.isfinite(margin) and margin >= 0.0):
        raise ContactParameterError(f"margin must be finite and >= 0 mm, got {margin!r}")
    boxes = np.empty((boundary.n_bodies, 4))
    body_boxes_kernel(nodes, boundary.segments, boundary.body_segment_start, float(margin), boxes)
    if boxes.shape[0] < 2:
        pairs = np.empty((0, 2), dtype=np.int64)
    else:
        pairs = candidate_pairs_kernel(boxes)
    master = np.full((boundary.n_segments, POINTS), -1, dtype=np.int64)
    gap = np.full((boundary.n_segments, POINTS), np.inf)
    lengths = np.ascontiguousarray(lengths, dtype=np.float64)
    multiplier = np.ascontiguousarray(multiplier, dtype=np.float64)
    if settings.surface == "smooth":
        gauss_narrow_phase_kernel(
            nodes,
            boundary.segments,
            boundary.segment_previous,
            boundary.segment_next,
            boundary.body_segment_start,
            boundary.corner,
            boundary.body_modulus,
            boxes,
            pairs,
            lengths,
            multiplier,
            settings.normal.pack(),
            float(settings.depth_limit),
            GAUSS_POINTS,
            master,
            gap,
        )
        return master, gap, pairs
    node_master = master[:, 0].copy()
    node_gap = gap[:, 0].copy()
    narrow_phase_kernel(
        nodes,
        boundary.segments,
        boundary.segment_previous,
        boundary.segment_next,
        boundary.body_segment_start,
        boundary.body_modulus,
        boxes,
        pairs,
        lengths,
        np.ascontiguousarray(multiplier[:, 0]),
        settings.normal.pack(),
        float(settings.depth_limit),
        node_master,
        node_gap,
    )
    master[:, 0] = node_master
    gap[:, 0] = node_gap
    return master, gap, pairs


def _checked_nodes(boundary: ContactSurface, nodes: np.ndarray) -> np.ndarray:
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    if nodes.shape != (boundary.n_nodes, 2):
        raise ContactParameterError(
            f"nodes must have shape ({boundary.n_nodes}, 2), got {nodes.shape}"
        )
    if not np.all(np.isfinite(nodes)):
        raise ContactParameterError("nodes contain non-finite coordinates")
    return nodes
