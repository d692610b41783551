"""Facet geometry: the facet types of contact surfaces and their projection kernels.

FACET_TYPES (end of the module) lists the facet types with their projection kernels: 2D
segments (below) and 3D quadrilaterals (tributary areas only, no projection yet).

2D node-to-segment geometry with a smooth (averaged) normal field.

A boundary is a closed polyline oriented counter-clockwise, the body on the left of each segment
(a -> b), so the outward normal of the segment is n = (t_y, -t_x), t = (b - a) / |b - a|.
Each vertex carries the averaged normal N_a = normalise(n_left + n_right) of its two segments,
and along a segment the normal field is interpolated, n(xi) = normalise((1 - xi) N_a + xi N_b)
(Puso & Laursen 2004, "smoothed node-to-segment"). A slave point x_s is projected along this
field: xi solves

    (x_s - x(xi)) x ((1 - xi) N_a + xi N_b) = 0,   x(xi) = x_a + xi (x_b - x_a),

a quadratic in xi (``x`` is the 2D cross product), and the gap is g = (x_s - x(xi)) . n(xi).
Because the normal at a shared vertex is the same for both segments, xi passes continuously from
1 on one segment to 0 on the next, and the gap and the contact force direction are continuous
when a node slides across a segment end (plain closest-point projection jumps there, or leaves a
blind wedge outside a convex vertex).

The functions are written for float64 and complex128 alike (comparisons on real parts only), so
the assembly can differentiate them by complex steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(cache=True)
def segment_normal(ax, ay, bx, by):
    """Unit outward normal (n_x, n_y) of the segment a -> b (body on the left)."""
    dx = bx - ax
    dy = by - ay
    length = np.sqrt(dx * dx + dy * dy)
    return dy / length, -dx / length


@njit(cache=True)
def vertex_normal(px, py, ax, ay, bx, by):
    """Averaged unit normal at vertex a between segments p -> a and a -> b."""
    n1x, n1y = segment_normal(px, py, ax, ay)
    n2x, n2y = segment_normal(ax, ay, bx, by)
    sx = n1x + n2x
    sy = n1y + n2y
    length = np.sqrt(sx * sx + sy * sy)
    return sx / length, sy / length


@njit(cache=True)
def project_on_segment(x):
    """Project the slave x[0] on segment x[2] -> x[3] along the averaged normal field.

    Parameters
    ----------
    x : (5, 2) array, float64 or complex128
        Points [slave s, p, a, b, q]: p precedes a and q follows b on the master boundary.

    Returns
    -------
    xi : local coordinate of the projection, 0 at a and 1 at b.
    gap : (x_s - x(xi)) . n(xi), mm (negative: penetration).
    nx, ny : unit normal n(xi).
    """
    nax, nay = vertex_normal(x[1, 0], x[1, 1], x[2, 0], x[2, 1], x[3, 0], x[3, 1])
    nbx, nby = vertex_normal(x[2, 0], x[2, 1], x[3, 0], x[3, 1], x[4, 0], x[4, 1])
    dx = x[3, 0] - x[2, 0]
    dy = x[3, 1] - x[2, 1]
    rx = x[0, 0] - x[2, 0]
    ry = x[0, 1] - x[2, 1]
    mx = nbx - nax
    my = nby - nay
    # A xi^2 + B xi + C = 0 from (r - xi d) x (N_a + xi m) = 0
    a = -(dx * my - dy * mx)
    b = (rx * my - ry * mx) - (dx * nay - dy * nax)
    c = rx * nay - ry * nax
    root = np.sqrt(b * b - 4.0 * a * c)
    q = -0.5 * (b + root) if b.real >= 0.0 else -0.5 * (b - root)
    # C / q is the root that tends to -C / B as the normals become parallel (A -> 0); the other
    # one lies about R / h segment lengths away
    xi = c / q
    nx = nax + xi * mx
    ny = nay + xi * my
    length = np.sqrt(nx * nx + ny * ny)
    nx = nx / length
    ny = ny / length
    gap = (rx - xi * dx) * nx + (ry - xi * dy) * ny
    return xi, gap, nx, ny


# Newton iterations of the spline projection: at most this many, stopping one iteration after
# the step in xi falls below PROJECTION_TOLERANCE (Newton converges quadratically, so that last
# iteration also converges the imaginary part of a complex step); a slave whose iterate leaves
# PROJECTION_RANGE has no projection on this segment (its closest point lies on another one)
PROJECTION_ITERATIONS = 30
PROJECTION_TOLERANCE = 1e-12
PROJECTION_RANGE = 1.0


# how the Catmull-Rom curve of a segment treats each of its ends (ContactSurface.phantom):
# through the neighbour node (a smooth boundary), or, at a corner, through a phantom point made
# from the segment's own nodes: on the chord's extension (the curve keeps the corner, a
# straight cut stays straight), or the mirror image of the segment's other node across the
# line x = x_corner (MIRROR_X) or y = y_corner (MIRROR_Y) through the corner: the arc of a half
# disc on a mirror plane then follows the whole disc's curve exactly
SMOOTH_END, LINEAR_END, MIRROR_X_END, MIRROR_Y_END = range(4)
# the segment is half of a biquadratic (Quad9) element's edge, corner -> mid-edge node
# (EDGE_FIRST_HALF: nodes [p, a, b, q] = [-, corner, mid, far corner]) or mid-edge node ->
# corner (EDGE_SECOND_HALF: [near corner, mid, corner, -]): the curve is the element's own
# parabola through its three edge nodes, x(s) = N_1(s) x_1 + N_2(s) x_m + N_3(s) x_3 on
# s in [-1, 0] (first half, s = xi - 1) or [0, 1] (second half, s = xi), N_1 = s (s - 1) / 2,
# N_2 = 1 - s^2, N_3 = s (s + 1) / 2; both ends of the segment carry the code
EDGE_FIRST_HALF, EDGE_SECOND_HALF = 4, 5


@njit(cache=True)
def _fold_phantom(code, v, phantom, corner, other):
    """Fold the weight of the phantom control point (row ``phantom`` of v (4, 2)) into the
    corner node's and the segment's other node's rows, per component."""
    if code == SMOOTH_END:
        return
    for c in range(2):
        weight = v[phantom, c]
        v[phantom, c] = 0.0 * weight
        reflected = (code == MIRROR_X_END and c == 0) or (code == MIRROR_Y_END and c == 1)
        if code == LINEAR_END or reflected:
            v[corner, c] += 2.0 * weight
            v[other, c] -= weight
        else:  # the mirror keeps this component of the other node
            v[other, c] += weight


@njit(cache=True)
def spline_weights(xi, end_a, end_b, w, dw, ddw):
    """Catmull-Rom weights of the master nodes [p, a, b, q] at xi, per coordinate, and their
    first and second derivatives in xi, written into w, dw, ddw (4, 2).

    c(xi) = sum_k w_k(xi) x_k (componentwise) is the cubic Hermite curve from a (xi = 0) to b
    (xi = 1) with the end tangents c'(0) = (x_b - x_p) / 2 and c'(1) = (x_q - x_a) / 2: it
    passes through every boundary node and its tangent is continuous (C1) where two segments
    meet. end_a, end_b : the treatment of each end (SMOOTH_END, LINEAR_END, MIRROR_X_END,
    MIRROR_Y_END; True reads as LINEAR_END): at a corner the phantom replaces x_p (2 x_a - x_b
    on the chord's extension, or x_b mirrored across the line through a), likewise x_q, and
    its weight goes to a and b, so the curve depends on the segment's nodes only there.
    EDGE_FIRST_HALF / EDGE_SECOND_HALF (end_a): the segment is half of a Quad9 edge and the
    weights are those of the element's parabola instead (see the codes' comment).
    """
    code_a = int(end_a)
    if code_a == EDGE_FIRST_HALF or code_a == EDGE_SECOND_HALF:
        _edge_weights(xi, code_a == EDGE_FIRST_HALF, w, dw, ddw)
        return
    x2 = xi * xi
    x3 = x2 * xi
    for c in range(2):
        w[0, c] = 0.5 * (-xi + 2.0 * x2 - x3)
        w[1, c] = 0.5 * (2.0 - 5.0 * x2 + 3.0 * x3)
        w[2, c] = 0.5 * (xi + 4.0 * x2 - 3.0 * x3)
        w[3, c] = 0.5 * (-x2 + x3)
        dw[0, c] = 0.5 * (-1.0 + 4.0 * xi - 3.0 * x2)
        dw[1, c] = 0.5 * (-10.0 * xi + 9.0 * x2)
        dw[2, c] = 0.5 * (1.0 + 8.0 * xi - 9.0 * x2)
        dw[3, c] = 0.5 * (-2.0 * xi + 3.0 * x2)
        ddw[0, c] = 2.0 - 3.0 * xi
        ddw[1, c] = -5.0 + 9.0 * xi
        ddw[2, c] = 4.0 - 9.0 * xi
        ddw[3, c] = -1.0 + 3.0 * xi
    code_b = int(end_b)
    for v in (w, dw, ddw):
        _fold_phantom(code_a, v, 0, 1, 2)
        _fold_phantom(code_b, v, 3, 2, 1)


@njit(cache=True)
def _edge_weights(xi, first, w, dw, ddw):
    """Weights (4, 2) of [p, a, b, q] on the parabola of a Quad9 edge half (spline_weights'
    EDGE_* codes), with their first and second derivatives in xi."""
    s = xi - 1.0 if first else xi
    n1, n2, n3 = 0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)
    d1, d2, d3 = s - 0.5, -2.0 * s, s + 0.5
    # rows of the three edge nodes: [a, b, q] for the first half, [p, a, b] for the second
    low = 1 if first else 0
    for c in range(2):
        for r in range(4):
            w[r, c] = 0.0 * xi
            dw[r, c] = 0.0 * xi
            ddw[r, c] = 0.0 * xi
        w[low, c] = n1
        w[low + 1, c] = n2
        w[low + 2, c] = n3
        dw[low, c] = d1
        dw[low + 1, c] = d2
        dw[low + 2, c] = d3
        ddw[low, c] = 1.0 + 0.0 * xi
        ddw[low + 1, c] = -2.0 + 0.0 * xi
        ddw[low + 2, c] = 1.0 + 0.0 * xi


@njit(cache=True)
def _curve(x, w, dw, ddw):
    """Point, tangent and second derivative (c, c', c'') of the curve with weights (4, 2) of
    the control rows 1-4 of x (5, 2)."""
    cx = w[0, 0] * x[1, 0] + w[1, 0] * x[2, 0] + w[2, 0] * x[3, 0] + w[3, 0] * x[4, 0]
    cy = w[0, 1] * x[1, 1] + w[1, 1] * x[2, 1] + w[2, 1] * x[3, 1] + w[3, 1] * x[4, 1]
    tx = dw[0, 0] * x[1, 0] + dw[1, 0] * x[2, 0] + dw[2, 0] * x[3, 0] + dw[3, 0] * x[4, 0]
    ty = dw[0, 1] * x[1, 1] + dw[1, 1] * x[2, 1] + dw[2, 1] * x[3, 1] + dw[3, 1] * x[4, 1]
    kx = ddw[0, 0] * x[1, 0] + ddw[1, 0] * x[2, 0] + ddw[2, 0] * x[3, 0] + ddw[3, 0] * x[4, 0]
    ky = ddw[0, 1] * x[1, 1] + ddw[1, 1] * x[2, 1] + ddw[2, 1] * x[3, 1] + ddw[3, 1] * x[4, 1]
    return cx, cy, tx, ty, kx, ky


@njit(cache=True)
def project_on_spline(x, end_a, end_b, w, xi_start=np.nan):
    """Closest-point projection of the slave x[0] on the Catmull-Rom curve of segment a -> b.

    Parameters
    ----------
    x : (5, 2) array, float64 or complex128
        Points [slave s, p, a, b, q] as :func:`project_on_segment`.
    end_a, end_b : the end treatments of the segment (see :func:`spline_weights`).
    w : (4, 2) array of x's dtype, filled with the weights of [p, a, b, q] at the projection.
    xi_start : where Newton starts (NaN, the default: the projection on the chord). A complex
        step started from the converged real root needs one iteration: its first-order
        imaginary part is then exact (the assembly passes the real solution).

    Returns
    -------
    xi : local coordinate of the closest point c(xi) (NaN if Newton's iterate leaves
        [-PROJECTION_RANGE, 1 + PROJECTION_RANGE] or does not converge).
    gap : (x_s - c(xi)) . n(xi), mm (negative: penetration).
    nx, ny : unit outward normal n = (c'_y, -c'_x) / |c'| at xi.

    Solves (x_s - c(xi)) . c'(xi) = 0 by Newton from the projection on the chord. At the
    solution n is normal to the curve, so the normal force p n is the gradient of the penalty
    potential (conservative) and the gap, the normal and xi vary continuously (C1 curve) as a
    slave slides from one segment to the next.
    """
    return project_on_spline_into(x, end_a, end_b, w, np.empty_like(w), np.empty_like(w), xi_start)


@njit(cache=True)
def project_on_spline_into(x, end_a, end_b, w, dw, ddw, xi_start):
    """:func:`project_on_spline` with the caller's scratch arrays dw, ddw (4, 2) of x's dtype
    for the weights' derivatives (the narrow phase calls it many times per contact search)."""
    dx = x[3, 0] - x[2, 0]
    dy = x[3, 1] - x[2, 1]
    if np.isnan(xi_start):
        xi = ((x[0, 0] - x[2, 0]) * dx + (x[0, 1] - x[2, 1]) * dy) / (dx * dx + dy * dy)
    else:
        xi = xi_start + 0.0 * dx
    converged = -1
    for _ in range(PROJECTION_ITERATIONS):
        spline_weights(xi, end_a, end_b, w, dw, ddw)
        cx, cy, tx, ty, kx, ky = _curve(x, w, dw, ddw)
        rx = x[0, 0] - cx
        ry = x[0, 1] - cy
        f = rx * tx + ry * ty
        df = rx * kx + ry * ky - (tx * tx + ty * ty)
        if not df.real < 0.0:  # not a distance minimum (also rejects NaN)
            break
        step = -f / df
        xi = xi + step
        if not (-PROJECTION_RANGE <= xi.real <= 1.0 + PROJECTION_RANGE):
            break
        if converged >= 0:
            converged += 1
            break
        if abs(step.real) < PROJECTION_TOLERANCE:
            converged = 0
    if converged < 1:
        return np.nan + 0.0 * xi, np.nan + 0.0 * xi, np.nan + 0.0 * xi, np.nan + 0.0 * xi
    spline_weights(xi, end_a, end_b, w, dw, ddw)
    cx, cy, tx, ty, _, _ = _curve(x, w, dw, ddw)
    length = np.sqrt(tx * tx + ty * ty)
    nx = ty / length
    ny = -tx / length
    gap = (x[0, 0] - cx) * nx + (x[0, 1] - cy) * ny
    return xi, gap, nx, ny


@njit(cache=True)
def segment_curve_point(nodes, segments, segment_previous, segment_next, phantom, i, eta):
    """Point (c_x, c_y) and tangent (c'_x, c'_y) (mm, mm per unit eta) of the Catmull-Rom
    curve of boundary segment i at eta; phantom : (n_segments, 2) end treatments
    (:func:`spline_weights`)."""
    w = np.empty((4, 2))
    return segment_curve_point_into(
        nodes, segments, segment_previous, segment_next, phantom, i, eta, w, np.empty_like(w),
        np.empty_like(w),
    )  # fmt: skip


@njit(cache=True)
def segment_curve_point_into(
    nodes, segments, segment_previous, segment_next, phantom, i, eta, w, dw, ddw
):
    """:func:`segment_curve_point` with the caller's scratch arrays w, dw, ddw (4, 2)."""
    spline_weights(eta, phantom[i, 0], phantom[i, 1], w, dw, ddw)
    local = (
        segments[segment_previous[i], 0],
        segments[i, 0],
        segments[i, 1],
        segments[segment_next[i], 1],
    )
    cx = 0.0
    cy = 0.0
    tx = 0.0
    ty = 0.0
    for k in range(4):
        cx += w[k, 0] * nodes[local[k], 0]
        cy += w[k, 1] * nodes[local[k], 1]
        tx += dw[k, 0] * nodes[local[k], 0]
        ty += dw[k, 1] * nodes[local[k], 1]
    return cx, cy, tx, ty


@njit(cache=True)
def spline_area_kernel(nodes, segments, segment_previous, segment_next, phantom, areas):
    """Fill areas (n_segments,) with each segment's share 1/2 int (c x c') dxi (mm^2) of the
    area inside its body's Catmull-Rom curve (Green's theorem; 3-point Gauss quadrature is exact,
    the integrand being a polynomial of degree 5); summed over a closed counter-clockwise loop
    they give the area the curve encloses. phantom : (n_segments, 2) end treatments of each
    segment (:func:`spline_weights`)."""
    gauss = np.array([0.5 - 0.5 * np.sqrt(0.6), 0.5, 0.5 + 0.5 * np.sqrt(0.6)])
    weight = np.array([5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0])
    for i in range(segments.shape[0]):
        total = 0.0
        for g in range(3):
            cx, cy, tx, ty = segment_curve_point(
                nodes, segments, segment_previous, segment_next, phantom, i, gauss[g]
            )
            total += weight[g] * (cx * ty - cy * tx)
        areas[i] = 0.5 * total


@njit(cache=True)
def tributary_lengths_kernel(nodes, segments, segment_previous, lengths):
    """Fill lengths[i] (n_segments,) with half the summed lengths of the two boundary edges at
    the start node of segment i (its tributary boundary length, mm)."""
    for i in range(segments.shape[0]):
        j = segment_previous[i]
        total = 0.0
        for s in (i, j):
            dx = nodes[segments[s, 1], 0] - nodes[segments[s, 0], 0]
            dy = nodes[segments[s, 1], 1] - nodes[segments[s, 0], 1]
            total += np.sqrt(dx * dx + dy * dy)
        lengths[i] = 0.5 * total


@njit(cache=True)
def tributary_areas_kernel(nodes, facets, slave_of_node, areas):
    """Fill areas[i] (n_slaves,) with the tributary area (mm^2) of slave i: a quarter of the
    area of every quadrilateral facet (n_facets, 4) it is a corner of. A facet's area is
    |d1 x d2| / 2 from its diagonals (exact for a plane quadrilateral); slave_of_node maps a
    node id to its slave index."""
    areas[:] = 0.0
    for f in range(facets.shape[0]):
        a, b, c, d = facets[f, 0], facets[f, 1], facets[f, 2], facets[f, 3]
        d1x = nodes[c, 0] - nodes[a, 0]
        d1y = nodes[c, 1] - nodes[a, 1]
        d1z = nodes[c, 2] - nodes[a, 2]
        d2x = nodes[d, 0] - nodes[b, 0]
        d2y = nodes[d, 1] - nodes[b, 1]
        d2z = nodes[d, 2] - nodes[b, 2]
        cx = d1y * d2z - d1z * d2y
        cy = d1z * d2x - d1x * d2z
        cz = d1x * d2y - d1y * d2x
        quarter = 0.125 * np.sqrt(cx * cx + cy * cy + cz * cz)
        for k in range(4):
            areas[slave_of_node[facets[f, k]]] += quarter


@dataclass(frozen=True)
class FacetType:
    """What the contact code needs to know about one kind of master facet.

    Attributes
    ----------
    name : key in FACET_TYPES (the ``facet_type`` of a ContactSurface).
    dim : dimension of the space (2: facets are segments of a boundary curve; 3: faces).
    nodes : nodes per facet.
    neighbours : facets adjacent to each facet (one per facet edge or vertex end): the columns
        of a surface's ``facet_neighbours``; a smoothed normal field reads them.
    projection : njit kernel projecting a slave on a facet (slave, facet nodes, neighbour nodes)
        -> (local coordinates, gap, normal); None where it is not implemented yet.
    """

    name: str
    dim: int
    nodes: int
    neighbours: int
    projection: object | None


FACET_TYPES = {
    # 2D: segment a -> b, neighbours [previous, next] (the segment ending at a, the one starting
    # at b); project_on_segment takes [slave, p, a, b, q]
    "segment": FacetType("segment", 2, 2, 2, project_on_segment),
    # 3D: bilinear quadrilateral a, b, c, d (counter-clockwise seen from outside), neighbours
    # across its edges ab, bc, cd, da. Node-to-plane contact uses only its tributary areas;
    # body-body contact needs a project_on_quadrilateral kernel here (Newton on the bilinear
    # map along a smoothed normal field, written for complex steps like project_on_segment)
    # and a node_quadrilateral_residual beside node_segment_residual in assemble.py
    "quadrilateral": FacetType("quadrilateral", 3, 4, 4, None),
}
