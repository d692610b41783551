"""Contact forces and consistent tangent: node-to-segment (two-pass) and node-to-plane.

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
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from mpfem.contact.boundary import ContactBoundary
from mpfem.contact.friction import tangential_traction
from mpfem.contact.geometry import project_on_segment, tributary_lengths_kernel
from mpfem.contact.normal import normal_pressure, penalty_stiffness
from mpfem.contact.rigid import RigidPlane, pack_planes
from mpfem.contact.search import unchecked_find_contacts
from mpfem.contact.settings import ContactParameterError, ContactSettings
from mpfem.contact.state import ContactResult, ContactState

COMPLEX_STEP = 1e-30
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
def _emit_tangent(local_nodes, count, work, cursor, rows, cols, values):
    """Append the local tangent work (2 count, 2 count) as COO entries in global dofs."""
    n = 2 * count
    for column in range(n):
        for row in range(n):
            rows[cursor] = 2 * local_nodes[row // 2] + row % 2
            cols[cursor] = 2 * local_nodes[column // 2] + column % 2
            values[cursor] = work[row, column]
            cursor += 1
    return cursor


@njit(cache=True)
def contact_kernel(
    nodes,
    nodes_n,
    segments,
    segment_previous,
    segment_next,
    segment_body,
    body_modulus,
    lengths,
    planes,
    normal,
    particle_friction,
    wall_friction,
    two_pass_weight,
    dt,
    state,
    master,
    tangent,
    force,
    rows,
    cols,
    values,
    reactions,
    slave_out,
    plane_out,
):
    """Forces (n_nodes, 2) and COO tangent of all body and plane contacts.

    state : (n_slaves, 2 + 2 n_planes) [body lambda, body t_T,n, plane lambdas, plane t_T,n].
    master : (n_slaves,) master segment per slave or -1 (from the narrow phase).
    slave_out : (n_slaves, 4) [xi, g, p, t_T] of the body contact.
    plane_out : (n_slaves, n_planes, 3) [g, p, t_T] of each plane.
    Returns (entries written to rows/cols/values, max penetration / L, penalty energy).
    """
    n_planes = planes.shape[0]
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
        s = segments[i, 0]
        body = segment_body[i]
        length = lengths[i]
        for k in range(n_planes):
            data[DATA_STIFFNESS] = penalty_stiffness(normal, body_modulus[body], np.inf, length)
            data[DATA_LENGTH] = length
            data[DATA_WEIGHT] = 1.0
            data[DATA_MULTIPLIER] = state[i, 2 + k]
            data[DATA_TRACTION] = state[i, 2 + n_planes + k]
            data[DATA_DT] = dt
            x[0, 0] = nodes[s, 0]
            x[0, 1] = nodes[s, 1]
            xn[0, 0] = nodes_n[s, 0]
            xn[0, 1] = nodes_n[s, 1]
            g, p, t = node_plane_residual(x, xn, planes[k], data, wall_friction, local_force)
            plane_out[i, k, 0] = g
            plane_out[i, k, 1] = p
            plane_out[i, k, 2] = t
            if not p > 0.0:  # also rejects NaN
                continue
            worst = max(worst, -g / length)
            energy += 0.5 * length * p * p / data[DATA_STIFFNESS]
            force[s, 0] += local_force[0, 0]
            force[s, 1] += local_force[0, 1]
            reactions[k, 0] -= local_force[0, 0]
            reactions[k, 1] -= local_force[0, 1]
            if tangent:
                local_nodes[0] = s
                for column in range(2):
                    xc[0, 0] = x[0, 0]
                    xc[0, 1] = x[0, 1]
                    xc[0, column] += 1j * COMPLEX_STEP
                    node_plane_residual(xc, xn, planes[k], data, wall_friction, force_c)
                    for row in range(2):
                        work[row, column] = -force_c[0, row].imag / COMPLEX_STEP
                cursor = _emit_tangent(local_nodes, 1, work, cursor, rows, cols, values)
        m = master[i]
        if m < 0:
            continue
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
        data[DATA_MULTIPLIER] = state[i, 0]
        data[DATA_TRACTION] = state[i, 1]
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
            cursor = _emit_tangent(local_nodes, 5, work, cursor, rows, cols, values)
    return cursor, worst, energy


def tributary_lengths(boundary: ContactBoundary, nodes: np.ndarray) -> np.ndarray:
    """Tributary boundary length of every slave (half its two boundary edges), mm, (n_slaves,)."""
    lengths = np.empty(boundary.n_segments)
    tributary_lengths_kernel(
        check_nodes(boundary, nodes, "nodes"), boundary.segments, boundary.segment_previous, lengths
    )
    return lengths


def contact_forces(
    boundary: ContactBoundary,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    planes: Sequence[RigidPlane],
    settings: ContactSettings,
    state: ContactState,
    dt: float,
    tangent: bool = True,
) -> ContactResult:
    """Search, then contact forces and (optionally) the consistent tangent of all contacts.

    Parameters
    ----------
    boundary : ContactBoundary
        Boundary segments and body moduli (:func:`mpfem.contact.contact_boundary`).
    nodes : (n_nodes, 2) current coordinates x, mm.
    nodes_n : (n_nodes, 2) coordinates at the start of the increment (explicit: of the step),
        mm; they give the tributary lengths, the penalty element sizes and the slip increments.
    planes : sequence of RigidPlane (die walls, punches), in the order of the state's columns.
    settings : ContactSettings
    state : ContactState at t_n (multipliers, penalty-friction tractions).
    dt : step duration, s, > 0 (arctan friction: v_r = slip increment / dt).
    tangent : also return the tangent entries.

    Returns
    -------
    ContactResult
    """
    nodes = check_nodes(boundary, nodes, "nodes")
    nodes_n = check_nodes(boundary, nodes_n, "nodes_n")
    check_time_increment(dt)
    packed_planes = pack_planes(list(planes), 2)
    n_slaves, n_planes = boundary.n_segments, len(planes)
    if state.body_multiplier.shape != (n_slaves,) or state.plane_multiplier.shape != (
        n_slaves,
        n_planes,
    ):
        raise ContactParameterError(
            f"state is for {state.body_multiplier.shape} slaves and "
            f"{state.plane_multiplier.shape[1:]} planes, not {n_slaves} and {n_planes}"
        )
    lengths = tributary_lengths(boundary, nodes_n)
    return unchecked_contact_forces(
        boundary, nodes, nodes_n, packed_planes, lengths, settings, state, dt, tangent
    )


def check_time_increment(dt: float) -> None:
    """Refuse a step duration ``dt`` (s) that is not finite and positive."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ContactParameterError(f"dt must be a positive time increment in s, got {dt!r}")


def unchecked_contact_forces(
    boundary: ContactBoundary,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    packed_planes: np.ndarray,
    lengths: np.ndarray,
    settings: ContactSettings,
    state: ContactState,
    dt: float,
    tangent: bool,
) -> ContactResult:
    """:func:`contact_forces` on inputs the caller has validated already (the solvers' fast
    path, every step): ``nodes``, ``nodes_n`` finite contiguous float64 (n_nodes, 2) arrays,
    ``packed_planes`` (n_planes, 4) from :func:`pack_planes`, ``lengths`` the
    :func:`tributary_lengths` at ``nodes_n``, ``state`` shaped for them, ``dt`` > 0 s."""
    n_slaves, n_planes = boundary.n_segments, packed_planes.shape[0]
    normal = settings.normal.pack()
    master, _, _ = unchecked_find_contacts(
        boundary, nodes, lengths, state.body_multiplier, settings
    )
    packed_state = np.concatenate(
        [
            state.body_multiplier[:, None],
            state.body_traction[:, None],
            state.plane_multiplier,
            state.plane_traction,
        ],
        axis=1,
    )
    entries = 0
    if tangent:
        entries = 100 * int(np.count_nonzero(master >= 0)) + 4 * _plane_contact_bound(
            boundary, nodes, lengths, packed_planes, normal, state.plane_multiplier
        )
    force = np.zeros((boundary.n_nodes, 2))
    rows = np.empty(entries, dtype=np.int64)
    cols = np.empty(entries, dtype=np.int64)
    values = np.empty(entries)
    reactions = np.zeros((n_planes, 2))
    slave_out = np.zeros((n_slaves, 4))
    plane_out = np.zeros((n_slaves, n_planes, 3))
    written, worst, energy = contact_kernel(
        nodes,
        nodes_n,
        boundary.segments,
        boundary.segment_previous,
        boundary.segment_next,
        boundary.segment_body,
        boundary.body_modulus,
        lengths,
        packed_planes,
        normal,
        settings.particle_friction.pack(),
        settings.wall_friction.pack(),
        float(settings.two_pass_weight),
        float(dt),
        packed_state,
        master,
        bool(tangent),
        force,
        rows,
        cols,
        values,
        reactions,
        slave_out,
        plane_out,
    )
    active = slave_out[:, 2] > 0.0
    return ContactResult(
        force=force,
        rows=rows[:written],
        cols=cols[:written],
        values=values[:written],
        plane_reactions=reactions,
        body_master=np.where(active, master, -1),
        body_gap=np.where(active, slave_out[:, 1], np.inf),
        body_pressure=slave_out[:, 2],
        body_traction=slave_out[:, 3],
        body_coordinate=slave_out[:, 0],
        plane_gap=plane_out[:, :, 0],
        plane_pressure=plane_out[:, :, 1],
        plane_traction=plane_out[:, :, 2],
        max_penetration_fraction=float(worst),
        penalty_energy=float(energy),
        state_n=state,
        augmented=settings.augmented,
    )


def _plane_contact_bound(boundary, nodes, lengths, planes, normal, multiplier) -> int:
    """Upper bound on active slave-plane contacts (a relative 1e-9 allowance for round-off)."""
    x = nodes[boundary.slave_nodes]
    gap = (x[:, None, :] - planes[None, :, :2]) * planes[None, :, 2:]
    gap = gap.sum(axis=2)
    modulus = boundary.body_modulus[boundary.segment_body][:, None]
    stiffness = normal[1] if normal[1] > 0.0 else normal[0] * modulus / lengths[:, None]
    pressure = multiplier - stiffness * gap
    return int(
        np.count_nonzero(pressure > -1e-9 * (np.abs(multiplier) + stiffness * lengths[:, None]))
    )


def check_nodes(boundary: ContactBoundary, nodes: np.ndarray, name: str) -> np.ndarray:
    """``nodes`` as a contiguous float64 array after checking that it is a finite
    (n_nodes, 2) array of coordinates (mm); ContactParameterError naming ``name`` otherwise."""
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    if nodes.shape != (boundary.n_nodes, 2) or not np.all(np.isfinite(nodes)):
        raise ContactParameterError(
            f"{name} must be a finite ({boundary.n_nodes}, 2) array, got shape {nodes.shape}"
        )
    return nodes
