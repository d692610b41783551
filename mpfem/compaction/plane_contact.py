"""Node-to-plane contact of rigid planes (die walls, punches), one friction law per call.

:func:`mpfem.contact.contact_forces` gives every rigid plane the one ``wall_friction`` law; in
die compaction the punch faces carry the particle friction (cu-packings-2d: mu = 0.2 between
particles and against the punch, smooth die wall). This module evaluates a group of planes
with its own friction law, with the plane residual of the contact package
(:func:`mpfem.contact.assemble.node_plane_residual`), its penalty scaling and complex-step
tangent:

    f_s = L (p n + t_T t),   p = <lambda - eps_N g>,   eps_N = factor E*_s / L,

L the slave's tributary length at t_n, t = (-n_y, n_x), t_T from the friction law on the slip
increment t . (x_s - x_s,n).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from mpfem.contact.assemble import COMPLEX_STEP, DATA_DT, node_plane_residual
from mpfem.contact.normal import penalty_stiffness


@dataclass(frozen=True, eq=False)
class PlaneContact:
    """Forces and diagnostics of plane contact in one configuration.

    Attributes
    ----------
    force : (n_nodes, 2) force on the nodes, N per mm thickness.
    rows, cols, values : COO entries of -d force / d x (N/mm per mm), duplicates summed.
    reactions : (n_planes, 2) force the bodies exert on each plane, N per mm.
    pressure, traction, gap : (n_slaves, n_planes) p, t_T (MPa) and g (mm) per slave and plane.
    max_penetration_fraction : largest -g / L over active contacts.
    penalty_energy : sum L p^2 / (2 eps_N), N mm per mm.
    """

    force: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    reactions: np.ndarray
    pressure: np.ndarray
    traction: np.ndarray
    gap: np.ndarray
    max_penetration_fraction: float
    penalty_energy: float


@njit(cache=True)
def plane_contact_kernel(
    nodes,
    nodes_n,
    slaves,
    lengths,
    modulus,
    planes,
    normal,
    friction,
    dt,
    multiplier,
    traction_n,
    tangent,
    force,
    rows,
    cols,
    values,
    reactions,
    out,
):
    """Fill force (n_nodes, 2), COO tangent, reactions (n_planes, 2), out (n_slaves, n_planes, 3).

    multiplier, traction_n : (n_slaves, n_planes) lambda and t_T at t_n. out holds [g, p, t_T].
    Returns (COO entries written, max penetration / L, penalty energy).
    """
    x = np.empty((1, 2))
    xn = np.empty((1, 2))
    xc = np.empty((1, 2), dtype=np.complex128)
    local = np.empty((1, 2))
    local_c = np.empty((1, 2), dtype=np.complex128)
    data = np.empty(6)
    cursor = 0
    worst = 0.0
    energy = 0.0
    for i in range(slaves.size):
        s = slaves[i]
        for k in range(planes.shape[0]):
            stiffness = penalty_stiffness(normal, modulus[i], np.inf, lengths[i])
            data[0] = stiffness
            data[1] = lengths[i]
            data[2] = 1.0
            data[3] = multiplier[i, k]
            data[4] = traction_n[i, k]
            data[DATA_DT] = dt
            x[0, 0] = nodes[s, 0]
            x[0, 1] = nodes[s, 1]
            xn[0, 0] = nodes_n[s, 0]
            xn[0, 1] = nodes_n[s, 1]
            g, p, t = node_plane_residual(x, xn, planes[k], data, friction, local)
            out[i, k, 0] = g
            out[i, k, 1] = p
            out[i, k, 2] = t
            if p <= 0.0:
                continue
            worst = max(worst, -g / lengths[i])
            energy += 0.5 * lengths[i] * p * p / stiffness
            force[s, 0] += local[0, 0]
            force[s, 1] += local[0, 1]
            reactions[k, 0] -= local[0, 0]
            reactions[k, 1] -= local[0, 1]
            if not tangent:
                continue
            for column in range(2):
                xc[0, 0] = x[0, 0]
                xc[0, 1] = x[0, 1]
                xc[0, column] += 1j * COMPLEX_STEP
                node_plane_residual(xc, xn, planes[k], data, friction, local_c)
                for row in range(2):
                    rows[cursor] = 2 * s + row
                    cols[cursor] = 2 * s + column
                    values[cursor] = -local_c[0, row].imag / COMPLEX_STEP
                    cursor += 1
    return cursor, worst, energy


def plane_forces(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    slaves: np.ndarray,
    lengths: np.ndarray,
    modulus: np.ndarray,
    planes: np.ndarray,
    normal: np.ndarray,
    friction: np.ndarray,
    dt: float,
    multiplier: np.ndarray,
    traction_n: np.ndarray,
    tangent: bool,
) -> PlaneContact:
    """Contact forces and tangent of a group of planes sharing one friction law.

    Parameters
    ----------
    nodes, nodes_n : (n_nodes, 2) current and t_n coordinates, mm.
    slaves : (n_slaves,) boundary node ids.
    lengths : (n_slaves,) tributary lengths at t_n, mm.
    modulus : (n_slaves,) plane-strain modulus E* of each slave's body, MPa.
    planes : (n_planes, 4) packed planes [point, normal] (``mpfem.contact.rigid.pack_planes``).
    normal, friction : packed normal and friction laws (``.pack()``).
    dt : increment duration, s, > 0.
    multiplier, traction_n : (n_slaves, n_planes) state at t_n, MPa.
    tangent : also build the COO tangent.
    """
    n_slaves, n_planes = slaves.size, planes.shape[0]
    if multiplier.shape != (n_slaves, n_planes) or traction_n.shape != (n_slaves, n_planes):
        raise ValueError(f"plane contact state must have shape {(n_slaves, n_planes)}")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive time increment in s, got {dt!r}")
    entries = 4 * n_slaves * n_planes if tangent else 0
    force = np.zeros(nodes.shape)
    rows = np.empty(entries, dtype=np.int64)
    cols = np.empty(entries, dtype=np.int64)
    values = np.empty(entries)
    reactions = np.zeros((n_planes, 2))
    out = np.zeros((n_slaves, n_planes, 3))
    written, worst, energy = plane_contact_kernel(
        nodes,
        nodes_n,
        slaves,
        lengths,
        modulus,
        planes,
        normal,
        friction,
        float(dt),
        multiplier,
        traction_n,
        bool(tangent),
        force,
        rows,
        cols,
        values,
        reactions,
        out,
    )
    return PlaneContact(
        force,
        rows[:written],
        cols[:written],
        values[:written],
        reactions,
        out[:, :, 1],
        out[:, :, 2],
        out[:, :, 0],
        float(worst),
        float(energy),
    )
