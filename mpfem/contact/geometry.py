"""2D node-to-segment geometry with a smooth (averaged) normal field.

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
