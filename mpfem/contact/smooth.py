"""Smooth body-body contact (2D): Gauss points on the slave curve against the master curve.

Both sides of a particle-particle contact are the C1 Catmull-Rom curves through the boundary
nodes (:func:`mpfem.contact.geometry.spline_weights`) on Quad4 meshes, and the elements' own
parabolic edges on Quad9 meshes (the EDGE_* end codes: each segment is half an edge, its
weights the edge's quadratic shape functions; C1 through the mid-edge nodes, C0 at the element
corners, where two parabolas through points of the circle meet at an angle of O(h^2)). Each
slave segment i (nodes a_s -> b_s,
neighbours p_s, q_s) carries POINTS Gauss points eta_g on [0, 1] with weights omega_g; point g
sits at y_g = sum_k W_k(eta_g) y_k on the slave curve and represents the boundary length
J_g = |c_s'(eta_g)| omega_g (at t_n, constant within the increment). It is projected on the
closest master curve (:func:`mpfem.contact.geometry.project_on_spline`: xi, gap g, normal n),
and carries the pressure p = <lambda - eps_N g> and the friction traction t_T. Its force
F = w J_g (p n + t_T t) goes to the slave nodes with the weights W_k(eta_g) and to the master
nodes p, a, b, q with -w_k(xi): this is Gauss-point-to-segment contact (Fischer & Wriggers
2005; the integration of segment-to-segment and mortar methods without their segmentation),
on curves instead of polygons.

Why: node-to-segment contact lets the master surface pass between two slave nodes unchecked,
so the contact patch grows node by node and P(rho) rises in steps as each node engages. With
Gauss points the gap is enforced along the whole slave curve and the patch grows point by
point (POINTS per segment), and on curves the gap varies smoothly as a point slides from one
master segment to the next.

Energy: the normal force is the gradient of the penalty potential sum_g w J_g eps g^2 / 2 (the
projection is a closest point, so dg/dx = n on the slave and -w_k n on the master), hence
conservative within an increment. The slip increment is the tangential motion of the slave
point relative to the master material point it touches now,
dg_T = t . [sum_k W_k (y_k - y_k,n) - sum_k w_k(xi) (x_k - x_k,n)], exactly the relative motion
the node forces do work on, so the friction dissipates -w J_g t_T dg_T >= 0 for every law that
opposes the slip (work-conjugate friction).

Tangent: the residual of one Gauss point depends on 8 nodes [p_s, a_s, b_s, q_s, p, a, b, q];
its exact derivative is taken by complex steps, like the node-to-segment contact
(:mod:`mpfem.contact.assemble`).

Why the element edges on Quad9: the Catmull-Rom curve through a Quad9 boundary is not the
body's boundary; near the edge of a flattened contact it dips below the parabolic edge the
elements have, so Gauss points engage in groups as the contact spreads. On the elastoplastic
disc flattened between plates (tests/test_disc_plates.py) the Quad9 at fineness 12 was +7.4 /
-6.4% off the reference at 0.9 / 0.8 of the diameter with the Catmull-Rom curve and +0.3 /
-0.1% on the element edges.

3D: the same construction carries over with quadrilateral facets: a C1 surface through the
facet nodes (bicubic Catmull-Rom patches over the structured sphere meshes, the 16 nodes of a
facet and its neighbours), Gauss points on the slave facets (2 x 2 or 3 x 3), Newton
projection on the master patch in two local coordinates, and the same work-conjugate slip;
on second-order hexahedra (Hex27) the facets are the elements' biquadratic faces, as the Quad9
edges here.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from mpfem.contact.coo import COMPLEX_STEP, emit_tangent
from mpfem.contact.friction import stored_tangential_energy, tangential_traction
from mpfem.contact.geometry import (
    project_on_spline,
    project_on_spline_into,
    segment_curve_point,
    segment_curve_point_into,
    spline_weights,
)
from mpfem.contact.normal import normal_pressure, penalty_stiffness

# Gauss points per slave segment; the contact state holds this many columns per slave
POINTS = 2
GAUSS_POINTS = 0.5 + 0.5 * np.polynomial.legendre.leggauss(POINTS)[0]
GAUSS_WEIGHTS = 0.5 * np.polynomial.legendre.leggauss(POINTS)[1]
# the narrow phase's filter, in chord lengths: how far a Catmull-Rom segment may stand off its
# chord and project beyond its ends. On a circle sampled at node angle phi the curve stands off
# the chord by about phi / 8 of its length (0.16 at phi = 75 degrees, the corner angle of
# mpfem.contact.boundary); 0.25 leaves room for uneven spacing. A slave point filtered out
# here is one the brute-force twin of tests/test_contact_kernels.py finds no contact for.
BULGE = 0.25
# layout of the data vector of one Gauss point (as DATA_* of mpfem.contact.assemble)
DATA_STIFFNESS, DATA_LENGTH, DATA_WEIGHT, DATA_MULTIPLIER, DATA_TRACTION, DATA_DT = range(6)


@njit(cache=True)
def gauss_point_residual(x, xn, eta, ends, data, friction, force, xi_start=np.nan):
    """Force (8, 2) of one slave Gauss point against one master segment; returns
    (xi, g, p, t_T).

    x : (8, 2) current points [p_s, a_s, b_s, q_s, p, a, b, q] (float64 or complex128): the
    slave segment a_s -> b_s with its neighbours, then the master segment a -> b with its.
    xn : (8, 2) the same at t_n (float64). eta : the point's coordinate on the slave segment.
    ends : (4,) end treatments (:func:`mpfem.contact.geometry.spline_weights`) of a_s, b_s
    on the slave segment and a, b on the master segment. data : [eps_N, J, w, lambda, t_T,n, dt].
    friction : packed friction law. xi_start : start of the projection's Newton iteration
    (:func:`mpfem.contact.geometry.project_on_spline`).
    """
    ws = np.empty((4, 2))
    dws = np.empty((4, 2))
    ddws = np.empty((4, 2))
    spline_weights(eta, ends[0], ends[1], ws, dws, ddws)
    y = np.empty((5, 2), dtype=x.dtype)
    for c in range(2):
        y[0, c] = ws[0, c] * x[0, c] + ws[1, c] * x[1, c] + ws[2, c] * x[2, c] + ws[3, c] * x[3, c]
    for r in range(4):
        y[r + 1, 0] = x[r + 4, 0]
        y[r + 1, 1] = x[r + 4, 1]
    wm = np.empty((4, 2), dtype=x.dtype)
    xi, gap, nx, ny = project_on_spline(y, ends[2], ends[3], wm, xi_start)
    pressure = normal_pressure(gap, data[DATA_MULTIPLIER], data[DATA_STIFFNESS])
    tx = -ny
    ty = nx
    ux = 0.0 * x[0, 0]
    uy = 0.0 * x[0, 1]
    for k in range(4):
        ux += ws[k, 0] * (x[k, 0] - xn[k, 0]) - wm[k, 0] * (x[k + 4, 0] - xn[k + 4, 0])
        uy += ws[k, 1] * (x[k, 1] - xn[k, 1]) - wm[k, 1] * (x[k + 4, 1] - xn[k + 4, 1])
    slip = tx * ux + ty * uy
    traction = tangential_traction(
        friction, pressure, slip, data[DATA_DT], data[DATA_TRACTION], data[DATA_STIFFNESS]
    )
    scale = data[DATA_WEIGHT] * data[DATA_LENGTH]
    fx = scale * (pressure * nx + traction * tx)
    fy = scale * (pressure * ny + traction * ty)
    for k in range(4):
        force[k, 0] = ws[k, 0] * fx
        force[k, 1] = ws[k, 1] * fy
        force[k + 4, 0] = -wm[k, 0] * fx
        force[k + 4, 1] = -wm[k, 1] * fy
    return xi, gap, pressure, traction


@njit(cache=True)
def slave_point(nodes, segments, segment_previous, segment_next, phantom, i, eta):
    """Position (x, y) and |c_s'| (mm per unit eta) of the slave curve of segment i at eta;
    phantom : (n_segments, 2) end treatments."""
    px, py, tx, ty = segment_curve_point(
        nodes, segments, segment_previous, segment_next, phantom, i, eta
    )
    return px, py, np.sqrt(tx * tx + ty * ty)


@njit(cache=True)
def _gather(nodes, nodes_n, segments, segment_previous, segment_next, i, m, local, x, xn):
    """Local nodes [p_s, a_s, b_s, q_s, p, a, b, q] of slave segment i and master segment m."""
    local[0] = segments[segment_previous[i], 0]
    local[1] = segments[i, 0]
    local[2] = segments[i, 1]
    local[3] = segments[segment_next[i], 1]
    local[4] = segments[segment_previous[m], 0]
    local[5] = segments[m, 0]
    local[6] = segments[m, 1]
    local[7] = segments[segment_next[m], 1]
    for r in range(8):
        for c in range(2):
            x[r, c] = nodes[local[r], c]
            xn[r, c] = nodes_n[local[r], c]


@njit(cache=True)
def gauss_segment_kernel(
    nodes,
    nodes_n,
    segments,
    segment_previous,
    segment_next,
    segment_body,
    phantom,
    body_modulus,
    sizes,
    points,
    point_weights,
    normal,
    particle_friction,
    two_pass_weight,
    dt,
    multiplier,
    traction_n,
    master,
    tangent,
    force,
    rows,
    cols,
    values,
    point_out,
):
    """Forces (n_nodes, 2) and COO tangent of the smooth body contacts.

    phantom : (n_segments, 2) end treatments of every segment's curve.
    sizes : (n_segments,) chord length of each segment at t_n, mm (the penalty element size).
    points, point_weights : (POINTS,) Gauss coordinates and weights on [0, 1].
    multiplier, traction_n : (n_segments, POINTS) lambda and t_T at t_n.
    master : (n_segments, POINTS) master segment of each point or -1 (from the search).
    point_out : (n_segments, POINTS, 4) [xi, g, p, t_T] of every point.
    Returns (entries written to rows/cols/values, max penetration / size, penalty energy).
    """
    n_points = points.size
    x = np.empty((8, 2))
    xn = np.empty((8, 2))
    xc = np.empty((8, 2), dtype=np.complex128)
    local_force = np.empty((8, 2))
    force_c = np.empty((8, 2), dtype=np.complex128)
    work = np.empty((16, 16))
    data = np.empty(6)
    ends = np.empty(4, dtype=np.int64)
    local = np.empty(8, dtype=np.int64)
    cursor = 0
    worst = 0.0
    energy = 0.0
    for i in range(segments.shape[0]):
        for g in range(n_points):
            m = master[i, g]
            if m < 0:
                continue
            _gather(nodes, nodes_n, segments, segment_previous, segment_next, i, m, local, x, xn)
            ends[0] = phantom[i, 0]
            ends[1] = phantom[i, 1]
            ends[2] = phantom[m, 0]
            ends[3] = phantom[m, 1]
            _, _, speed = slave_point(
                nodes_n, segments, segment_previous, segment_next, phantom, i, points[g]
            )
            length = speed * point_weights[g]
            data[DATA_STIFFNESS] = penalty_stiffness(
                normal, body_modulus[segment_body[i]], body_modulus[segment_body[m]], sizes[i]
            )
            data[DATA_LENGTH] = length
            data[DATA_WEIGHT] = two_pass_weight
            data[DATA_MULTIPLIER] = multiplier[i, g]
            data[DATA_TRACTION] = traction_n[i, g]
            data[DATA_DT] = dt
            xi, gap, p, t = gauss_point_residual(
                x, xn, points[g], ends, data, particle_friction, local_force
            )
            point_out[i, g, 0] = xi
            point_out[i, g, 1] = gap
            point_out[i, g, 2] = p
            point_out[i, g, 3] = t
            if not p > 0.0:  # also rejects NaN
                continue
            worst = max(worst, -gap / sizes[i])
            energy += 0.5 * two_pass_weight * length * p * p / data[DATA_STIFFNESS]
            energy += (
                two_pass_weight
                * length
                * stored_tangential_energy(particle_friction, t, data[DATA_STIFFNESS])
            )
            for r in range(8):
                force[local[r], 0] += local_force[r, 0]
                force[local[r], 1] += local_force[r, 1]
            if tangent:
                for column in range(16):
                    for r in range(8):
                        xc[r, 0] = x[r, 0]
                        xc[r, 1] = x[r, 1]
                    xc[column // 2, column % 2] += 1j * COMPLEX_STEP
                    # started from the real root: one Newton iteration gives the derivative
                    gauss_point_residual(
                        xc, xn, points[g], ends, data, particle_friction, force_c, xi
                    )
                    for row in range(16):
                        work[row, column] = -force_c[row // 2, row % 2].imag / COMPLEX_STEP
                cursor = emit_tangent(local, 8, 2, work, cursor, rows, cols, values)
    return cursor, worst, energy


@njit(cache=True)
def _narrow_phase_pass(
    slave_body,
    master_body,
    nodes,
    segments,
    segment_previous,
    segment_next,
    body_segment_start,
    phantom,
    body_modulus,
    boxes,
    sizes,
    multiplier,
    normal,
    depth_limit,
    points,
    master,
    gap,
    x,
    w,
    dw,
    ddw,
    candidates,
):
    """One pass of :func:`gauss_narrow_phase_kernel`: the Gauss points of ``slave_body``'s
    segments against ``master_body``'s segments (x, w, dw, ddw, candidates: scratch)."""
    n_points = points.size
    x_lo = boxes[master_body, 0]
    y_lo = boxes[master_body, 1]
    x_hi = boxes[master_body, 2]
    y_hi = boxes[master_body, 3]
    for i in range(body_segment_start[slave_body], body_segment_start[slave_body + 1]):
        a0 = segments[i, 0]
        b0 = segments[i, 1]
        # the segment's points lie within a tenth of its length of its chord
        if (
            max(nodes[a0, 0], nodes[b0, 0]) < x_lo
            or min(nodes[a0, 0], nodes[b0, 0]) > x_hi
            or max(nodes[a0, 1], nodes[b0, 1]) < y_lo
            or min(nodes[a0, 1], nodes[b0, 1]) > y_hi
        ):
            continue
        stiffness = penalty_stiffness(
            normal, body_modulus[slave_body], body_modulus[master_body], sizes[i]
        )
        # the master segments near this slave segment, found once for its points: a
        # point within reach of segment m (along its chord from -0.5 to 1.5 lengths,
        # off it by at most depth_limit + 0.5 lengths) lies within 1.6 + depth_limit
        # of m's lengths of m's midpoint, and the slave curve within half its own
        # length (plus its bulge) of its chord's midpoint
        sx = 0.5 * (nodes[a0, 0] + nodes[b0, 0])
        sy = 0.5 * (nodes[a0, 1] + nodes[b0, 1])
        own = 0.6 * sizes[i]
        count = 0
        for m in range(body_segment_start[master_body], body_segment_start[master_body + 1]):
            a = segments[m, 0]
            b = segments[m, 1]
            dx = nodes[b, 0] - nodes[a, 0]
            dy = nodes[b, 1] - nodes[a, 1]
            reach = own + (1.6 + depth_limit) * np.sqrt(dx * dx + dy * dy)
            mx = sx - 0.5 * (nodes[a, 0] + nodes[b, 0])
            my = sy - 0.5 * (nodes[a, 1] + nodes[b, 1])
            if mx * mx + my * my <= reach * reach:
                candidates[count] = m
                count += 1
        if count == 0:
            continue
        for g in range(n_points):
            xs, ys, _, _ = segment_curve_point_into(
                nodes, segments, segment_previous, segment_next, phantom, i, points[g],
                w, dw, ddw,
            )  # fmt: skip
            if xs < x_lo or xs > x_hi or ys < y_lo or ys > y_hi:
                continue
            for c in range(count):
                m = candidates[c]
                a = segments[m, 0]
                b = segments[m, 1]
                dx = nodes[b, 0] - nodes[a, 0]
                dy = nodes[b, 1] - nodes[a, 1]
                length2 = dx * dx + dy * dy
                cx = xs - nodes[a, 0]
                cy = ys - nodes[a, 1]
                # a curve segment stays within BULGE of its length off its chord
                # (its boundary turns by less than CORNER_ANGLE at each node), so a
                # point projecting outside the chord widened by that, or standing off
                # it by more (beyond the reach of the multiplier), is not in contact
                along = (cx * dx + cy * dy) / length2
                if along < -BULGE or along > 1.0 + BULGE:
                    continue
                length = np.sqrt(length2)
                off = (cx * dy - cy * dx) / length
                if off > BULGE * length + max(multiplier[i, g], 0.0) / stiffness:
                    continue
                if off < -(depth_limit + BULGE) * length:
                    continue
                x[0, 0] = xs
                x[0, 1] = ys
                x[1, 0] = nodes[segments[segment_previous[m], 0], 0]
                x[1, 1] = nodes[segments[segment_previous[m], 0], 1]
                x[2, 0] = nodes[a, 0]
                x[2, 1] = nodes[a, 1]
                x[3, 0] = nodes[b, 0]
                x[3, 1] = nodes[b, 1]
                x[4, 0] = nodes[segments[segment_next[m], 1], 0]
                x[4, 1] = nodes[segments[segment_next[m], 1], 1]
                xi, gp, _, _ = project_on_spline_into(
                    x, phantom[m, 0], phantom[m, 1], w, dw, ddw, np.nan
                )
                # NaN (no projection) fails every comparison and is rejected
                if not (0.0 <= xi <= 1.0) or not (gp >= -depth_limit * np.sqrt(length2)):
                    continue
                if gp >= gap[i, g]:
                    continue
                if multiplier[i, g] - stiffness * gp <= 0.0:
                    continue
                master[i, g] = m
                gap[i, g] = gp


@njit(cache=True, parallel=True)
def gauss_narrow_phase_kernel(
    nodes,
    segments,
    segment_previous,
    segment_next,
    body_segment_start,
    phantom,
    body_modulus,
    boxes,
    pairs,
    sizes,
    multiplier,
    normal,
    depth_limit,
    points,
    master,
    gap,
):
    """For every slave Gauss point, the active master segment with the smallest gap
    (two-pass: both bodies of a pair are slave and master).

    master (n_segments, POINTS) must hold -1 and gap +inf on entry; they are overwritten for
    every point that finds an active projection (0 <= xi <= 1, shallower than depth_limit
    master lengths, p > 0).

    The slave bodies run in parallel (numba threads): a pass writes its slave body's points
    alone, and each slave body takes its passes in the order of ``pairs``, so a point sees its
    candidates in the same order on any thread count (ties kept by the first, as on one).
    """
    n_bodies = body_segment_start.size - 1
    longest = 0
    for body in range(n_bodies):
        longest = max(longest, body_segment_start[body + 1] - body_segment_start[body])
    # the passes of each slave body (CSR: first[b]..first[b + 1]), in pair order
    first = np.zeros(n_bodies + 1, dtype=np.int64)
    for k in range(pairs.shape[0]):
        first[pairs[k, 0] + 1] += 1
        first[pairs[k, 1] + 1] += 1
    for body in range(n_bodies):
        first[body + 1] += first[body]
    fill = first[:-1].copy()
    other = np.empty(2 * pairs.shape[0], dtype=np.int64)
    for k in range(pairs.shape[0]):
        for order in range(2):
            slave_body = pairs[k, order]
            other[fill[slave_body]] = pairs[k, 1 - order]
            fill[slave_body] += 1
    for slave_body in prange(n_bodies):
        if first[slave_body] == first[slave_body + 1]:
            continue
        x = np.empty((5, 2))
        w = np.empty((4, 2))
        dw = np.empty((4, 2))
        ddw = np.empty((4, 2))
        candidates = np.empty(longest, dtype=np.int64)
        for j in range(first[slave_body], first[slave_body + 1]):
            _narrow_phase_pass(
                slave_body, other[j], nodes, segments, segment_previous, segment_next,
                body_segment_start, phantom, body_modulus, boxes, sizes, multiplier, normal,
                depth_limit, points, master, gap, x, w, dw, ddw, candidates,
            )  # fmt: skip


@njit(cache=True)
def gauss_plane_residual(x, xn, eta, ends, plane, data, friction, force):
    """Force (4, 2) of one slave Gauss point against a rigid plane (line); returns (g, p, t_T).

    x, xn : (4, 2) slave segment nodes [p_s, a_s, b_s, q_s] now and at t_n; eta, ends[:2]:
    the point on the segment and the end treatments of a_s, b_s; plane : [point (2), normal (2)];
    data and friction as :func:`gauss_point_residual`. The slip increment is the tangential
    motion of the point, t . sum_k W_k (y_k - y_k,n) (the plane does not move tangentially).
    """
    ws = np.empty((4, 2))
    dws = np.empty((4, 2))
    ddws = np.empty((4, 2))
    spline_weights(eta, ends[0], ends[1], ws, dws, ddws)
    nx = plane[2]
    ny = plane[3]
    yx = ws[0, 0] * x[0, 0] + ws[1, 0] * x[1, 0] + ws[2, 0] * x[2, 0] + ws[3, 0] * x[3, 0]
    yy = ws[0, 1] * x[0, 1] + ws[1, 1] * x[1, 1] + ws[2, 1] * x[2, 1] + ws[3, 1] * x[3, 1]
    gap = (yx - plane[0]) * nx + (yy - plane[1]) * ny
    pressure = normal_pressure(gap, data[DATA_MULTIPLIER], data[DATA_STIFFNESS])
    ux = 0.0 * x[0, 0]
    uy = 0.0 * x[0, 1]
    for k in range(4):
        ux += ws[k, 0] * (x[k, 0] - xn[k, 0])
        uy += ws[k, 1] * (x[k, 1] - xn[k, 1])
    slip = -ny * ux + nx * uy
    traction = tangential_traction(
        friction, pressure, slip, data[DATA_DT], data[DATA_TRACTION], data[DATA_STIFFNESS]
    )
    scale = data[DATA_WEIGHT] * data[DATA_LENGTH]
    fx = scale * (pressure * nx - traction * ny)
    fy = scale * (pressure * ny + traction * nx)
    for k in range(4):
        force[k, 0] = ws[k, 0] * fx
        force[k, 1] = ws[k, 1] * fy
    return gap, pressure, traction


@njit(cache=True)
def gauss_plane_kernel(
    nodes,
    nodes_n,
    segments,
    segment_previous,
    segment_next,
    segment_body,
    phantom,
    body_modulus,
    sizes,
    points,
    point_weights,
    planes,
    plane_friction,
    plane_pair,
    normal,
    dt,
    multiplier,
    traction_n,
    tangent,
    cursor,
    rows,
    cols,
    values,
    pair_force,
    pair_energy,
    reactions,
    plane_out,
):
    """Forces, COO tangent and reactions of the slave Gauss points against rigid planes (2D).

    Arguments as :func:`gauss_segment_kernel` and :func:`mpfem.contact.assemble.plane_kernel`;
    multiplier, traction_n : (n_segments, n_planes, POINTS); plane_out : (n_segments,
    n_planes, POINTS, 3) [g, p, t_T]. Pairs are summed pair by pair, segment by segment, plane
    by plane, point by point. Returns (entries written in all, max penetration / size).
    """
    n_points = points.size
    n_planes = planes.shape[0]
    x = np.empty((4, 2))
    xn = np.empty((4, 2))
    xc = np.empty((4, 2), dtype=np.complex128)
    local_force = np.empty((4, 2))
    force_c = np.empty((4, 2), dtype=np.complex128)
    work = np.empty((8, 8))
    data = np.empty(6)
    ends = np.empty(2, dtype=np.int64)
    local = np.empty(4, dtype=np.int64)
    lengths = np.empty(n_points)
    worst = 0.0
    for pair in range(pair_force.shape[0]):
        force = pair_force[pair]
        energy = 0.0
        for i in range(segments.shape[0]):
            local[0] = segments[segment_previous[i], 0]
            local[1] = segments[i, 0]
            local[2] = segments[i, 1]
            local[3] = segments[segment_next[i], 1]
            ends[0] = phantom[i, 0]
            ends[1] = phantom[i, 1]
            lengths_ready = False
            for k in range(n_planes):
                if plane_pair[k] != pair:
                    continue
                # the curve stays within a tenth of the chord's length of the chord: a segment
                # whose nodes both stand off the plane by more than half its length cannot touch
                off = 0.5 * sizes[i]
                gap_a = (nodes[local[1], 0] - planes[k, 0]) * planes[k, 2] + (
                    nodes[local[1], 1] - planes[k, 1]
                ) * planes[k, 3]
                gap_b = (nodes[local[2], 0] - planes[k, 0]) * planes[k, 2] + (
                    nodes[local[2], 1] - planes[k, 1]
                ) * planes[k, 3]
                stiffness = penalty_stiffness(
                    normal, body_modulus[segment_body[i]], np.inf, sizes[i]
                )
                reach = off
                for g in range(n_points):
                    reach = max(reach, off + multiplier[i, k, g] / stiffness)
                if gap_a > reach and gap_b > reach:
                    continue
                for r in range(4):
                    for c in range(2):
                        x[r, c] = nodes[local[r], c]
                        xn[r, c] = nodes_n[local[r], c]
                if not lengths_ready:
                    for g in range(n_points):
                        _, _, speed = slave_point(
                            nodes_n, segments, segment_previous, segment_next, phantom, i, points[g]
                        )
                        lengths[g] = speed * point_weights[g]
                    lengths_ready = True
                for g in range(n_points):
                    data[DATA_STIFFNESS] = stiffness
                    data[DATA_LENGTH] = lengths[g]
                    data[DATA_WEIGHT] = 1.0
                    data[DATA_MULTIPLIER] = multiplier[i, k, g]
                    data[DATA_TRACTION] = traction_n[i, k, g]
                    data[DATA_DT] = dt
                    gap, p, t = gauss_plane_residual(
                        x, xn, points[g], ends, planes[k], data, plane_friction[k], local_force
                    )
                    plane_out[i, k, g, 0] = gap
                    plane_out[i, k, g, 1] = p
                    plane_out[i, k, g, 2] = t
                    if not p > 0.0:  # also rejects NaN
                        continue
                    worst = max(worst, -gap / sizes[i])
                    energy += 0.5 * lengths[g] * p * p / stiffness
                    energy += lengths[g] * stored_tangential_energy(plane_friction[k], t, stiffness)
                    for r in range(4):
                        for c in range(2):
                            force[local[r], c] += local_force[r, c]
                            reactions[k, c] -= local_force[r, c]
                    if tangent:
                        for column in range(8):
                            for r in range(4):
                                xc[r, 0] = x[r, 0]
                                xc[r, 1] = x[r, 1]
                            xc[column // 2, column % 2] += 1j * COMPLEX_STEP
                            gauss_plane_residual(
                                xc, xn, points[g], ends, planes[k], data, plane_friction[k],
                                force_c,
                            )  # fmt: skip
                            for row in range(8):
                                work[row, column] = -force_c[row // 2, row % 2].imag / COMPLEX_STEP
                        cursor = emit_tangent(local, 4, 2, work, cursor, rows, cols, values)
        pair_energy[pair] = energy
    return cursor, worst
