"""Contact forces and consistent tangent: node-to-segment (two-pass, 2D) and node-to-plane
(2D and 3D), particles, walls and punches in one call.

This module's kernels are the faceted contact (``ContactSettings.surface = "faceted"``, the
default). With ``surface = "smooth"`` the 2D body and plane contacts are those of
:mod:`mpfem.contact.smooth` (Gauss points on C1 curves), dispatched from
:func:`unchecked_contact_forces`; state and result arrays keep one shape for both, a column
per Gauss point (the faceted contact fills column 0).

Per active slave s (tributary boundary length L from the start of the increment, pass weight w)
with pressure p (:mod:`mpfem.contact.normal`) and tangential traction t_T
(:mod:`mpfem.contact.friction`), the force on the slave is

    f_s = w L (p n + t_T t),   n = n(xi) the smoothed master normal, t = (-n_y, n_x),

and the master segment a -> b receives -(1 - xi) f_s and -xi f_s. The slip increment over the
step is the tangential motion of the slave relative to the master material point it faced at
t_n: dg_T = t . [(x_s - x_s,n) - ((1 - xi_n)(x_a - x_a,n) + xi_n (x_b - x_b,n))], xi_n the
projection of x_s,n in the configuration at t_n (constant within the increment). A plane's
material points do not move tangentially, so there dg_T = t . (x_s - x_s,n).

Tangent: the residual of one contact depends on 5 nodes (slave, master a, b and their outer
neighbours p, q, which enter through the averaged normals), and its exact derivative is taken
by complex steps, d f / d x_k = Im f(x + i h e_k) / h with h = 1e-30 mm. Complex-step
differentiation has no subtractive cancellation, so the tangent equals the analytic
linearisation (Wriggers, "Computational Contact Mechanics", sec. 4.2 and 5.2) to round-off,
including the projection's dependence on the nodes, the smoothed normals, the stick / slip
branches and the arctan law; tests check it against finite differences.

3D node-to-plane (a slave of tributary area A, penalty element size h = sqrt(A)): f_s =
A (p n + t_T), the slip increment is the tangential part (I - n n)(x_s - x_s,n) of the slave's
motion and t_T the vector arctan law of :func:`mpfem.contact.friction.tangential_traction_3d`
(penalty stick / slip is 2D only). Body-body contact in 3D waits for a quadrilateral facet
kernel (see :data:`mpfem.contact.geometry.FACET_TYPES`); its residual would sit beside
node_segment_residual and its pass beside segment_kernel.

Order of the sums: the particle (node-to-segment) pass runs first into its own force array,
then every surface pair of planes (:mod:`mpfem.contact.rigid`) in the order the pairs first
appear, each into its own array, slave by slave and plane by plane within the pair; the total
force is particles + pair 1 + pair 2 + ..., the COO entries and the penalty energies follow the
same order.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from mpfem.contact.boundary import ContactSurface
from mpfem.contact.coo import COMPLEX_STEP, emit_tangent
from mpfem.contact.friction import (
    stored_tangential_energy,
    tangential_traction,
    tangential_traction_3d,
)
from mpfem.contact.geometry import (
    project_on_segment,
    tributary_areas_kernel,
    tributary_lengths_kernel,
)
from mpfem.contact.normal import normal_pressure, penalty_stiffness
from mpfem.contact.rigid import DEFAULT_PAIR, PackedPlanes, RigidPlane, pack_plane_set
from mpfem.contact.search import unchecked_find_masters
from mpfem.contact.settings import PENALTY_COULOMB, ContactParameterError, ContactSettings
from mpfem.contact.smooth import (
    GAUSS_POINTS,
    GAUSS_WEIGHTS,
    POINTS,
    gauss_plane_kernel,
    gauss_segment_kernel,
)
from mpfem.contact.state import ContactResult, ContactState

# up to this many slave-plane pairs the tangent buffers hold an entry block for every pair (a few
# MB, cheaper than counting the active ones); above it the active pairs are bounded first
FULL_BOUND_PAIRS = 250_000
# layout of the per-contact data vector of the local residuals
DATA_STIFFNESS, DATA_LENGTH, DATA_WEIGHT, DATA_MULTIPLIER, DATA_TRACTION, DATA_DT = range(6)


@njit(cache=True)
def node_segment_residual(x, xn, data, friction, force):
    """Force (5, 2) of one slave-segment contact on [s, p, a, b, q]; returns (xi, g, p, t_T).

    x : (5, 2) current points (float64 or complex128); xn : (5, 2) points at t_n (float64);
    data : [eps_N, L, w, lambda, t_T,n, dt]; friction : packed friction law.
    """
    xi, gap, nx, ny = project_on_segment(x)
    xi_n, _, _, _ = project_on_segment(xn)
    pressure = normal_pressure(gap, data[DATA_MULTIPLIER], data[DATA_STIFFNESS])
    tx = -ny
    ty = nx
    ux = (x[0, 0] - xn[0, 0]) - (1.0 - xi_n) * (x[2, 0] - xn[2, 0]) - xi_n * (x[3, 0] - xn[3, 0])
    uy = (x[0, 1] - xn[0, 1]) - (1.0 - xi_n) * (x[2, 1] - xn[2, 1]) - xi_n * (x[3, 1] - xn[3, 1])
    slip = tx * ux + ty * uy
    traction = tangential_traction(
        friction, pressure, slip, data[DATA_DT], data[DATA_TRACTION], data[DATA_STIFFNESS]
    )
    scale = data[DATA_WEIGHT] * data[DATA_LENGTH]
    fx = scale * (pressure * nx + traction * tx)
    fy = scale * (pressure * ny + traction * ty)
    force[:, :] = 0.0
    force[0, 0] = fx
    force[0, 1] = fy
    force[2, 0] = -(1.0 - xi) * fx
    force[2, 1] = -(1.0 - xi) * fy
    force[3, 0] = -xi * fx
    force[3, 1] = -xi * fy
    return xi, gap, pressure, traction


@njit(cache=True)
def node_plane_residual(x, xn, plane, data, friction, force):
    """Force (1, 2) of one slave-plane contact; returns (g, p, t_T).

    plane : [point_x, point_y, normal_x, normal_y]; other arguments as node_segment_residual.
    """
    nx = plane[2]
    ny = plane[3]
    gap = (x[0, 0] - plane[0]) * nx + (x[0, 1] - plane[1]) * ny
    pressure = normal_pressure(gap, data[DATA_MULTIPLIER], data[DATA_STIFFNESS])
    slip = -ny * (x[0, 0] - xn[0, 0]) + nx * (x[0, 1] - xn[0, 1])
    traction = tangential_traction(
        friction, pressure, slip, data[DATA_DT], data[DATA_TRACTION], data[DATA_STIFFNESS]
    )
    scale = data[DATA_WEIGHT] * data[DATA_LENGTH]
    force[0, 0] = scale * (pressure * nx - traction * ny)
    force[0, 1] = scale * (pressure * ny + traction * nx)
    return gap, pressure, traction


@njit(cache=True)
def node_plane_residual_3d(x, xn, plane, data, friction, force):
    """Force (1, 3) of one slave-plane contact in 3D; returns (g, p, |t_T|).

    x : (1, 3) current slave (float64 or complex128); xn : (1, 3) slave at t_n (float64);
    plane : [point (3), unit normal (3)]; data as node_segment_residual with L the tributary
    area A (mm^2); friction : packed Frictionless or arctan law.
    """
    nx = plane[3]
    ny = plane[4]
    nz = plane[5]
    gap = (x[0, 0] - plane[0]) * nx + (x[0, 1] - plane[1]) * ny + (x[0, 2] - plane[2]) * nz
    pressure = normal_pressure(gap, data[DATA_MULTIPLIER], data[DATA_STIFFNESS])
    ux = x[0, 0] - xn[0, 0]
    uy = x[0, 1] - xn[0, 1]
    uz = x[0, 2] - xn[0, 2]
    normal_motion = ux * nx + uy * ny + uz * nz
    slip = np.empty(3, dtype=x.dtype)
    slip[0] = ux - normal_motion * nx
    slip[1] = uy - normal_motion * ny
    slip[2] = uz - normal_motion * nz
    traction = np.empty(3, dtype=x.dtype)
    tangential_traction_3d(friction, pressure, slip, data[DATA_DT], traction)
    scale = data[DATA_WEIGHT] * data[DATA_LENGTH]
    force[0, 0] = scale * (pressure * nx + traction[0])
    force[0, 1] = scale * (pressure * ny + traction[1])
    force[0, 2] = scale * (pressure * nz + traction[2])
    magnitude = np.sqrt(traction[0] * traction[0] + traction[1] * traction[1]
                        + traction[2] * traction[2])  # fmt: skip
    return gap, pressure, magnitude


@njit(cache=True)
def segment_kernel(
    nodes,
    nodes_n,
    segments,
    segment_previous,
    segment_next,
    segment_body,
    body_modulus,
    lengths,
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
    slave_out,
):
    """Forces (n_nodes, 2) and COO tangent of the 2D body (node-to-segment) contacts.

    multiplier, traction_n : (n_slaves,) lambda and t_T at t_n.
    master : (n_slaves,) master segment per slave or -1 (from the narrow phase).
    slave_out : (n_slaves, 4) [xi, g, p, t_T] of the body contact.
    Returns (entries written to rows/cols/values, max penetration / L, penalty energy).
    """
    x = np.empty((5, 2))
    xn = np.empty((5, 2))
    xc = np.empty((5, 2), dtype=np.complex128)
    local_force = np.empty((5, 2))
    force_c = np.empty((5, 2), dtype=np.complex128)
    work = np.empty((10, 10))
    data = np.empty(6)
    local_nodes = np.empty(5, dtype=np.int64)
    cursor = 0
    worst = 0.0
    energy = 0.0
    for i in range(segments.shape[0]):
        m = master[i]
        if m < 0:
            continue
        s = segments[i, 0]
        body = segment_body[i]
        length = lengths[i]
        local_nodes[0] = s
        local_nodes[1] = segments[segment_previous[m], 0]
        local_nodes[2] = segments[m, 0]
        local_nodes[3] = segments[m, 1]
        local_nodes[4] = segments[segment_next[m], 1]
        for r in range(5):
            for c in range(2):
                x[r, c] = nodes[local_nodes[r], c]
                xn[r, c] = nodes_n[local_nodes[r], c]
        data[DATA_STIFFNESS] = penalty_stiffness(
            normal, body_modulus[body], body_modulus[segment_body[m]], length
        )
        data[DATA_LENGTH] = length
        data[DATA_WEIGHT] = two_pass_weight
        data[DATA_MULTIPLIER] = multiplier[i]
        data[DATA_TRACTION] = traction_n[i]
        data[DATA_DT] = dt
        xi, g, p, t = node_segment_residual(x, xn, data, particle_friction, local_force)
        slave_out[i, 0] = xi
        slave_out[i, 1] = g
        slave_out[i, 2] = p
        slave_out[i, 3] = t
        if not p > 0.0:  # also rejects NaN
            continue
        worst = max(worst, -g / length)
        energy += 0.5 * two_pass_weight * length * p * p / data[DATA_STIFFNESS]
        energy += (
            two_pass_weight
            * length
            * stored_tangential_energy(particle_friction, t, data[DATA_STIFFNESS])
        )
        for r in range(5):
            force[local_nodes[r], 0] += local_force[r, 0]
            force[local_nodes[r], 1] += local_force[r, 1]
        if tangent:
            for column in range(10):
                for r in range(5):
                    xc[r, 0] = x[r, 0]
                    xc[r, 1] = x[r, 1]
                xc[column // 2, column % 2] += 1j * COMPLEX_STEP
                node_segment_residual(xc, xn, data, particle_friction, force_c)
                for row in range(10):
                    work[row, column] = -force_c[row // 2, row % 2].imag / COMPLEX_STEP
            cursor = emit_tangent(local_nodes, 5, 2, work, cursor, rows, cols, values)
    return cursor, worst, energy


@njit(cache=True)
def plane_kernel(
    nodes,
    nodes_n,
    slaves,
    slave_modulus,
    measure,
    size,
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
    """Forces, COO tangent and reactions of all slave-plane contacts in d = 2 or 3.

    slaves : (n_slaves,) node ids; slave_modulus : (n_slaves,) E* of each slave's body, MPa.
    measure : (n_slaves,) tributary length (2D, mm) or area (3D, mm^2) at t_n; size :
    (n_slaves,) penalty element size, mm (2D: the length itself; 3D: sqrt of the area).
    planes : (n_planes, 2 d) packed; plane_friction : (n_planes, 3) packed laws; plane_pair :
    (n_planes,) pair index. multiplier, traction_n : (n_slaves, n_planes) lambda, t_T at t_n.
    cursor : COO entries already written. pair_force : (n_pairs, n_nodes, d) zeros, filled pair
    by pair; pair_energy : (n_pairs,) zeros; reactions : (n_planes, d) zeros.
    plane_out : (n_slaves, n_planes, 3) [g, p, t_T] (3D: |t_T|).
    Returns (entries written in all, max penetration / size).
    """
    dim = nodes.shape[1]
    n_planes = planes.shape[0]
    x = np.empty((1, dim))
    xn = np.empty((1, dim))
    xc = np.empty((1, dim), dtype=np.complex128)
    local_force = np.empty((1, dim))
    force_c = np.empty((1, dim), dtype=np.complex128)
    work = np.empty((dim, dim))
    data = np.empty(6)
    local_nodes = np.empty(1, dtype=np.int64)
    worst = 0.0
    for g in range(pair_force.shape[0]):
        force = pair_force[g]
        energy = 0.0
        for i in range(slaves.shape[0]):
            s = slaves[i]
            for k in range(n_planes):
                if plane_pair[k] != g:
                    continue
                data[DATA_STIFFNESS] = penalty_stiffness(normal, slave_modulus[i], np.inf, size[i])
                data[DATA_LENGTH] = measure[i]
                data[DATA_WEIGHT] = 1.0
                data[DATA_MULTIPLIER] = multiplier[i, k]
                data[DATA_TRACTION] = traction_n[i, k]
                data[DATA_DT] = dt
                for c in range(dim):
                    x[0, c] = nodes[s, c]
                    xn[0, c] = nodes_n[s, c]
                if dim == 2:
                    gap, p, t = node_plane_residual(
                        x, xn, planes[k], data, plane_friction[k], local_force
                    )
                else:
                    gap, p, t = node_plane_residual_3d(
                        x, xn, planes[k], data, plane_friction[k], local_force
                    )
                plane_out[i, k, 0] = gap
                plane_out[i, k, 1] = p
                plane_out[i, k, 2] = t
                if not p > 0.0:  # also rejects NaN
                    continue
                worst = max(worst, -gap / size[i])
                energy += 0.5 * measure[i] * p * p / data[DATA_STIFFNESS]
                energy += measure[i] * stored_tangential_energy(
                    plane_friction[k], t, data[DATA_STIFFNESS]
                )
                for c in range(dim):
                    force[s, c] += local_force[0, c]
                    reactions[k, c] -= local_force[0, c]
                if tangent:
                    local_nodes[0] = s
                    for column in range(dim):
                        for c in range(dim):
                            xc[0, c] = x[0, c]
                        xc[0, column] += 1j * COMPLEX_STEP
                        if dim == 2:
                            node_plane_residual(xc, xn, planes[k], data, plane_friction[k], force_c)
                        else:
                            node_plane_residual_3d(
                                xc, xn, planes[k], data, plane_friction[k], force_c
                            )
                        for row in range(dim):
                            work[row, column] = -force_c[0, row].imag / COMPLEX_STEP
                    cursor = emit_tangent(local_nodes, 1, dim, work, cursor, rows, cols, values)
        pair_energy[g] = energy
    return cursor, worst


def tributary_measures(boundary: ContactSurface, nodes: np.ndarray) -> np.ndarray:
    """Tributary measure of every slave at ``nodes``, (n_slaves,): 2D its length (half its two
    boundary edges, mm), 3D its area (a quarter of each quadrilateral facet at the slave,
    mm^2)."""
    nodes = check_nodes(boundary, nodes, "nodes")
    measure = np.empty(boundary.n_slaves)
    if boundary.facet_type == "segment":
        tributary_lengths_kernel(nodes, boundary.segments, boundary.segment_previous, measure)
    else:
        slave_of_node = np.full(boundary.n_nodes, -1, dtype=np.int64)
        slave_of_node[boundary.slave_nodes] = np.arange(boundary.n_slaves)
        tributary_areas_kernel(nodes, boundary.facets, slave_of_node, measure)
    return measure


def segment_lengths(boundary: ContactSurface, nodes: np.ndarray) -> np.ndarray:
    """Chord length of every boundary segment at ``nodes`` (n_nodes, 2), mm, (n_segments,)."""
    edges = nodes[boundary.segments[:, 1]] - nodes[boundary.segments[:, 0]]
    return np.sqrt(edges[:, 0] ** 2 + edges[:, 1] ** 2)


def tributary_lengths(boundary: ContactSurface, nodes: np.ndarray) -> np.ndarray:
    """Tributary boundary length of every slave (half its two boundary edges), mm, (n_slaves,),
    of a 2D (segment) surface; :func:`tributary_measures` serves 3D too."""
    if boundary.facet_type != "segment":
        raise ContactParameterError(
            f"tributary lengths are those of segment surfaces, this one has "
            f"{boundary.facet_type} facets: use tributary_measures"
        )
    return tributary_measures(boundary, nodes)


def contact_forces(
    boundary: ContactSurface,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    planes: Sequence[RigidPlane] | PackedPlanes,
    settings: ContactSettings,
    state: ContactState,
    dt: float,
    tangent: bool = True,
) -> ContactResult:
    """Search, then contact forces and (optionally) the consistent tangent of all contacts:
    body pairs (2D), and every rigid plane with its own friction law.

    Parameters
    ----------
    boundary : ContactSurface
        Slaves, facets and body moduli (:func:`mpfem.contact.contact_boundary` in 2D,
        :func:`mpfem.contact.quadrilateral_surface` in 3D).
    nodes : (n_nodes, d) current coordinates x, mm (d = boundary.dim).
    nodes_n : (n_nodes, d) coordinates at the start of the increment (explicit: of the step),
        mm; they give the tributary measures, the penalty element sizes and the slip increments.
    planes : RigidPlanes (die walls, punches: :func:`mpfem.contact.die_planes`) in the order of
        the state's columns, or a PackedPlanes. A plane without a friction law takes the
        default plane friction ``settings.plane_friction``.
    settings : ContactSettings (normal law; particle_friction for body pairs).
    state : ContactState at t_n (multipliers, penalty-friction tractions).
    dt : step duration, s, > 0 (arctan friction: v_r = slip increment / dt).
    tangent : also return the tangent entries.

    Returns
    -------
    ContactResult (3D: forces in N, no body contact).
    """
    nodes = check_nodes(boundary, nodes, "nodes")
    nodes_n = check_nodes(boundary, nodes_n, "nodes_n")
    check_time_increment(dt)
    if not isinstance(planes, PackedPlanes):
        planes = pack_plane_set(planes, boundary.dim, settings.plane_friction)
    elif planes.geometry.shape[1:] != (2 * boundary.dim,):
        raise ContactParameterError(f"planes must be packed for {boundary.dim}D")
    n_slaves, n_planes = boundary.n_slaves, planes.n_planes
    if state.body_multiplier.shape != (n_slaves, POINTS) or state.plane_multiplier.shape != (
        n_slaves,
        n_planes,
        POINTS,
    ):
        raise ContactParameterError(
            f"state is for {state.body_multiplier.shape} slaves and "
            f"{state.plane_multiplier.shape[1:]} planes, not {n_slaves} and {n_planes}"
        )
    lengths = tributary_measures(boundary, nodes_n)
    return unchecked_contact_forces(
        boundary, nodes, nodes_n, planes, lengths, settings, state, dt, tangent
    )


def check_time_increment(dt: float) -> None:
    """Refuse a step duration ``dt`` (s) that is not finite and positive."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ContactParameterError(f"dt must be a positive time increment in s, got {dt!r}")


def check_3d_contact(boundary: ContactSurface, planes: PackedPlanes) -> None:
    """Refuse what 3D contact does not implement: body-body contact (a surface of several
    bodies) and the penalty stick / slip friction law."""
    if boundary.n_bodies > 1:
        raise ContactParameterError(
            f"3D body-body contact needs a quadrilateral projection kernel (not implemented): "
            f"the surface has {boundary.n_bodies} bodies, 3D contact takes one"
        )
    if np.any(planes.friction[:, 0] == PENALTY_COULOMB):
        raise ContactParameterError(
            "friction_law 'stick_slip' (penalty stick / slip) is implemented in 2D only: "
            "3D plane contact takes the arctan law or no friction"
        )


def unchecked_contact_forces(
    boundary: ContactSurface,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    planes: PackedPlanes | np.ndarray,
    lengths: np.ndarray,
    settings: ContactSettings,
    state: ContactState,
    dt: float,
    tangent: bool,
) -> ContactResult:
    """:func:`contact_forces` on inputs the caller has validated already (the solvers' fast
    path, every step): ``nodes``, ``nodes_n`` finite contiguous float64 (n_nodes, d) arrays,
    ``planes`` a PackedPlanes (or a bare (n_planes, 2 d) geometry array: one pair, all with the
    default plane friction ``settings.plane_friction``), ``lengths`` the
    :func:`tributary_measures` at ``nodes_n``, ``state`` shaped for them, ``dt`` > 0 s."""
    if not isinstance(planes, PackedPlanes):
        n = planes.shape[0]
        planes = PackedPlanes(
            planes,
            np.tile(settings.plane_friction.pack(), (n, 1)),
            np.zeros(n, dtype=np.int64),
            (DEFAULT_PAIR,) if n else (),
        )
    dim = boundary.dim
    n_slaves, n_planes = boundary.n_slaves, planes.n_planes
    normal = settings.normal.pack()
    smooth = settings.surface == "smooth"
    slave_out = np.zeros((n_slaves, POINTS, 4))
    if dim == 2:
        size = lengths
        # penalty element size of body contact: the slave segment's chord (smooth), the
        # tributary length of the slave node (faceted), at t_n
        body_size = segment_lengths(boundary, nodes_n) if smooth else lengths
        master, _, _ = unchecked_find_masters(
            boundary, nodes, body_size, state.body_multiplier, settings
        )
    else:
        check_3d_contact(boundary, planes)
        size = np.sqrt(lengths)
        master = np.full((n_slaves, POINTS), -1, dtype=np.int64)
    smooth_planes = smooth and dim == 2
    entries = 0
    if tangent:
        if smooth_planes:
            plane_entries = (
                64
                * POINTS
                * _segment_plane_bound(
                    boundary, nodes, body_size, planes.geometry, normal, state.plane_multiplier
                )
            )
        else:
            plane_pairs = n_slaves * n_planes
            if plane_pairs > FULL_BOUND_PAIRS:
                plane_pairs = _plane_contact_bound(
                    boundary, nodes, size, planes.geometry, normal, state.plane_multiplier[..., 0]
                )
            plane_entries = dim * dim * plane_pairs
        per_contact = 256 if smooth else 100
        entries = per_contact * int(np.count_nonzero(master >= 0)) + plane_entries
    rows = np.empty(entries, dtype=np.int64)
    cols = np.empty(entries, dtype=np.int64)
    values = np.empty(entries)
    force = np.zeros((boundary.n_nodes, dim))
    written, worst, energy = 0, 0.0, 0.0
    if dim == 2 and smooth:
        written, worst, energy = gauss_segment_kernel(
            nodes,
            nodes_n,
            boundary.segments,
            boundary.segment_previous,
            boundary.segment_next,
            boundary.segment_body,
            boundary.phantom,
            boundary.body_modulus,
            body_size,
            GAUSS_POINTS,
            GAUSS_WEIGHTS,
            normal,
            settings.particle_friction.pack(),
            float(settings.two_pass_weight),
            float(dt),
            state.body_multiplier,
            state.body_traction,
            master,
            bool(tangent),
            force,
            rows,
            cols,
            values,
            slave_out,
        )
    elif dim == 2:
        node_out = np.zeros((n_slaves, 4))
        written, worst, energy = segment_kernel(
            nodes,
            nodes_n,
            boundary.segments,
            boundary.segment_previous,
            boundary.segment_next,
            boundary.segment_body,
            boundary.body_modulus,
            lengths,
            normal,
            settings.particle_friction.pack(),
            float(settings.two_pass_weight),
            float(dt),
            np.ascontiguousarray(state.body_multiplier[:, 0]),
            np.ascontiguousarray(state.body_traction[:, 0]),
            np.ascontiguousarray(master[:, 0]),
            bool(tangent),
            force,
            rows,
            cols,
            values,
            node_out,
        )
        slave_out[:, 0, :] = node_out
    pair_force = np.zeros((planes.n_pairs, boundary.n_nodes, dim))
    pair_energy = np.zeros(planes.n_pairs)
    reactions = np.zeros((n_planes, dim))
    plane_out = np.zeros((n_slaves, n_planes, POINTS, 3))
    if smooth_planes:
        plane_out[..., 0] = np.inf  # segments out of reach of a plane keep an infinite gap
        written, plane_worst = gauss_plane_kernel(
            nodes,
            nodes_n,
            boundary.segments,
            boundary.segment_previous,
            boundary.segment_next,
            boundary.segment_body,
            boundary.phantom,
            boundary.body_modulus,
            body_size,
            GAUSS_POINTS,
            GAUSS_WEIGHTS,
            planes.geometry,
            planes.friction,
            planes.pair,
            normal,
            float(dt),
            state.plane_multiplier,
            state.plane_traction,
            bool(tangent),
            written,
            rows,
            cols,
            values,
            pair_force,
            pair_energy,
            reactions,
            plane_out,
        )
    else:
        node_plane_out = np.zeros((n_slaves, n_planes, 3))
        written, plane_worst = plane_kernel(
            nodes,
            nodes_n,
            boundary.slave_nodes,
            boundary.slave_modulus,
            lengths,
            size,
            planes.geometry,
            planes.friction,
            planes.pair,
            normal,
            float(dt),
            np.ascontiguousarray(state.plane_multiplier[..., 0]),
            np.ascontiguousarray(state.plane_traction[..., 0]),
            bool(tangent),
            written,
            rows,
            cols,
            values,
            pair_force,
            pair_energy,
            reactions,
            node_plane_out,
        )
        plane_out[..., 0, :] = node_plane_out
    # particles, then each pair in order: the order of the sums is part of the results
    for g in range(planes.n_pairs):
        force = force + pair_force[g]
    energies = [float(energy), *(float(e) for e in pair_energy)]
    active = slave_out[:, :, 2] > 0.0
    return ContactResult(
        force=force,
        rows=rows[:written],
        cols=cols[:written],
        values=values[:written],
        plane_reactions=reactions,
        body_master=np.where(active, master, -1),
        body_gap=np.where(active, slave_out[:, :, 1], np.inf),
        body_pressure=slave_out[:, :, 2],
        body_traction=slave_out[:, :, 3],
        body_coordinate=slave_out[:, :, 0],
        plane_gap=plane_out[..., 0],
        plane_pressure=plane_out[..., 1],
        plane_traction=plane_out[..., 2],
        max_penetration_fraction=max(float(worst), float(plane_worst)),
        penalty_energy=sum(energies),
        state_n=state,
        augmented=settings.augmented,
        pair_names=planes.pair_names,
        pair_energy=tuple(energies[1:]),
    )


def _segment_plane_bound(boundary, nodes, sizes, planes, normal, multiplier) -> int:
    """Upper bound on the (segment, plane) pairs with an active Gauss point: a segment can touch
    a plane only where one of its nodes stands off it by less than half the segment's length
    plus the multiplier's reach (the test of gauss_plane_kernel)."""
    segments = boundary.segments
    gaps = []
    for end in (0, 1):
        x = nodes[segments[:, end]]
        gaps.append(np.sum((x[:, None, :] - planes[None, :, :2]) * planes[None, :, 2:], axis=2))
    modulus = boundary.body_modulus[boundary.segment_body][:, None]
    stiffness = normal[1] if normal[1] > 0.0 else normal[0] * modulus / sizes[:, None]
    reach = 0.5 * sizes[:, None] + np.maximum(multiplier.max(axis=2), 0.0) / stiffness
    near = (gaps[0] <= reach * (1 + 1e-9)) | (gaps[1] <= reach * (1 + 1e-9))
    return int(np.count_nonzero(near))


def _plane_contact_bound(boundary, nodes, size, planes, normal, multiplier) -> int:
    """Upper bound on active slave-plane contacts (a relative 1e-9 allowance for round-off)."""
    dim = nodes.shape[1]
    x = nodes[boundary.slave_nodes]
    gap = (x[:, None, :] - planes[None, :, :dim]) * planes[None, :, dim:]
    gap = gap.sum(axis=2)
    modulus = boundary.slave_modulus[:, None]
    stiffness = normal[1] if normal[1] > 0.0 else normal[0] * modulus / size[:, None]
    pressure = multiplier - stiffness * gap
    return int(
        np.count_nonzero(pressure > -1e-9 * (np.abs(multiplier) + stiffness * size[:, None]))
    )


def check_nodes(boundary: ContactSurface, nodes: np.ndarray, name: str) -> np.ndarray:
    """``nodes`` as a contiguous float64 array after checking that it is a finite
    (n_nodes, dim) array of coordinates (mm); ContactParameterError naming ``name`` otherwise."""
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    shape = (boundary.n_nodes, boundary.dim)
    if nodes.shape != shape or not np.all(np.isfinite(nodes)):
        raise ContactParameterError(
            f"{name} must be a finite {shape} array, got shape {nodes.shape}"
        )
    return nodes
