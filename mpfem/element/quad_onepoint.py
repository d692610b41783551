"""Explicit plane-strain one-point quad with Flanagan–Belytschko stiffness hourglass control.

Flanagan & Belytschko (1981, IJNME 17): with the mean gradients b_ia = (1/A) int dN_a/dx_i dA
(exact for the bilinear quad) the incremental deformation gradient is
f = I + sum_a (x_a - x_n,a) (x) b^n_a (b^n at t_n), one stress update per element, and
f_int_ia = A sigma_ij b_ja in the current configuration. The mean gradient makes the element free
of volumetric locking. The hourglass shape vector

    gamma_a = (1/4) (h_a - (h . x_i) b_ia),   h = [1, -1, 1, -1],

is orthogonal to every linear field, so the hourglass generalised displacement
dq_i = sum_a gamma_a (x_ia - x_n,ia) vanishes for rigid motions and homogeneous strain. The
hourglass force (stiffness form) is accumulated in the corotated frame,

    Q_i <- R Q_n + k dq_i,   k = alpha (lambda + 2 mu) A b_ia b_ia,

with R the rotation of the polar decomposition of f, and adds f_hg_ia = Q_i gamma_a. A square
element under full integration has k = (2/3)(lambda + 3 mu) A b:b in this mode, so alpha ~ 0.05
to 0.1 is the usual small fraction. The hourglass work sum 0.5 (R Q_n + Q) . dq is accumulated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from mpfem.element.shape import (
    ElementInversionError,
    check_mesh_arrays,
    check_shape,
    first_failure,
    gather_element,
    mean_gradients,
)
from mpfem.material.flow_stress import POISSON_RATIO, YOUNGS_MODULUS
from mpfem.material.kernels import update_point


@dataclass
class OnePointState:
    """State of one-point quads (one material point per element).

    Attributes
    ----------
    elastic_left_cauchy_green : (m, 4) [b11, b22, b33, b12].
    equivalent_plastic_strain : (m,).
    hourglass_force : (m, 2) Flanagan–Belytschko hourglass force Q, N per mm thickness.
    hourglass_work : (m,) accumulated hourglass work, N mm per mm thickness.
    """

    elastic_left_cauchy_green: np.ndarray
    equivalent_plastic_strain: np.ndarray
    hourglass_force: np.ndarray
    hourglass_work: np.ndarray

    @classmethod
    def initial(cls, n_elements: int) -> OnePointState:
        """The stress-free virgin state of n_elements elements."""
        be = np.zeros((n_elements, 4))
        be[:, :3] = 1.0
        zeros = np.zeros(n_elements)
        return cls(be, zeros, np.zeros((n_elements, 2)), zeros.copy())


@njit(cache=True)
def onepoint_quad_range(
    first,
    last,
    nodes,
    nodes_n,
    elements,
    params,
    be_n,
    ebar_n,
    hourglass_n,
    work_n,
    dt,
    alpha,
    f_global,
    sigma,
    be,
    ebar,
    hourglass,
    work,
):
    """Loop over the one-point quads first..last-1, adding internal + hourglass forces into
    f_global (n, 2).

    f_global is accumulated, not zeroed. Returns -1 on success, 2 e (2 e + 1) if element e has
    a non-positive area at t_n (in the current configuration).
    """
    xe = np.empty((4, 2))
    xne = np.empty((4, 2))
    b = np.empty((2, 4))
    bn = np.empty((2, 4))
    f = np.empty((2, 2))
    unused_tangent = np.empty((4, 4))
    for e in range(first, last):
        gather_element(nodes, nodes_n, elements, e, xe, xne)
        area_n = mean_gradients(xne, bn)
        if area_n <= 0.0:
            return 2 * e
        area = mean_gradients(xe, b)
        if area <= 0.0:
            return 2 * e + 1
        f11 = 1.0
        f12 = 0.0
        f21 = 0.0
        f22 = 1.0
        hx = 0.0
        hy = 0.0
        for a in range(4):
            ux = xe[a, 0] - xne[a, 0]
            uy = xe[a, 1] - xne[a, 1]
            f11 += ux * bn[0, a]
            f12 += ux * bn[1, a]
            f21 += uy * bn[0, a]
            f22 += uy * bn[1, a]
            sign = 1.0 - 2.0 * (a % 2)
            hx += sign * xe[a, 0]
            hy += sign * xe[a, 1]
        f[0, 0] = f11
        f[0, 1] = f12
        f[1, 0] = f21
        f[1, 1] = f22
        sg = sigma[e]
        ebar[e] = update_point(
            params[e], f, be_n[e], ebar_n[e], dt, False, sg, be[e], unused_tangent
        )
        # hourglass: generalised displacement increment and corotated stiffness force
        dqx = 0.0
        dqy = 0.0
        bb = 0.0
        for a in range(4):
            gamma = 0.25 * ((1.0 - 2.0 * (a % 2)) - hx * b[0, a] - hy * b[1, a])
            dqx += gamma * (xe[a, 0] - xne[a, 0])
            dqy += gamma * (xe[a, 1] - xne[a, 1])
            bb += b[0, a] * b[0, a] + b[1, a] * b[1, a]
        young = params[e, YOUNGS_MODULUS]
        poisson = params[e, POISSON_RATIO]
        modulus = young * (1.0 - poisson) / ((1.0 + poisson) * (1.0 - 2.0 * poisson))
        stiffness = alpha * modulus * area * bb
        norm = np.sqrt((f11 + f22) ** 2 + (f21 - f12) ** 2)
        cos = (f11 + f22) / norm
        sin = (f21 - f12) / norm
        rqx = cos * hourglass_n[e, 0] - sin * hourglass_n[e, 1]
        rqy = sin * hourglass_n[e, 0] + cos * hourglass_n[e, 1]
        qx = rqx + stiffness * dqx
        qy = rqy + stiffness * dqy
        hourglass[e, 0] = qx
        hourglass[e, 1] = qy
        work[e] = work_n[e] + 0.5 * ((rqx + qx) * dqx + (rqy + qy) * dqy)
        for a in range(4):
            gamma = 0.25 * ((1.0 - 2.0 * (a % 2)) - hx * b[0, a] - hy * b[1, a])
            node = elements[e, a]
            f_global[node, 0] += area * (sg[0] * b[0, a] + sg[3] * b[1, a]) + qx * gamma
            f_global[node, 1] += area * (sg[3] * b[0, a] + sg[1] * b[1, a]) + qy * gamma
    return -1


@njit(cache=True)
def onepoint_quad_kernel(
    nodes,
    nodes_n,
    elements,
    params,
    be_n,
    ebar_n,
    hourglass_n,
    work_n,
    dt,
    alpha,
    f_global,
    sigma,
    be,
    ebar,
    hourglass,
    work,
):
    """:func:`onepoint_quad_range` over all elements, on one thread (same arguments, codes)."""
    return onepoint_quad_range(
        0,
        elements.shape[0],
        nodes,
        nodes_n,
        elements,
        params,
        be_n,
        ebar_n,
        hourglass_n,
        work_n,
        dt,
        alpha,
        f_global,
        sigma,
        be,
        ebar,
        hourglass,
        work,
    )


@njit(cache=True, parallel=True)
def onepoint_quad_chunks(
    chunks,
    nodes,
    nodes_n,
    elements,
    params,
    be_n,
    ebar_n,
    hourglass_n,
    work_n,
    dt,
    alpha,
    f_global,
    sigma,
    be,
    ebar,
    hourglass,
    work,
):
    """:func:`onepoint_quad_range` over the element chunks chunks[c]..chunks[c + 1] - 1 in
    parallel (numba threads). The chunks must share no node (whole bodies each: see
    :func:`mpfem.element.shape.element_chunks`): each node's force is then summed by one
    thread in element order, the same numbers for any thread count. The code returned is that
    of the first failing element in element order."""
    codes = np.full(chunks.size - 1, -1, dtype=np.int64)
    for c in prange(chunks.size - 1):
        codes[c] = onepoint_quad_range(
            chunks[c],
            chunks[c + 1],
            nodes,
            nodes_n,
            elements,
            params,
            be_n,
            ebar_n,
            hourglass_n,
            work_n,
            dt,
            alpha,
            f_global,
            sigma,
            be,
            ebar,
            hourglass,
            work,
        )
    return first_failure(codes)


def onepoint_quad_forces(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    state_n: OnePointState,
    dt: float,
    hourglass_coefficient: float = 0.05,
    chunks: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, OnePointState]:
    """Global internal force of one-point quads (stress update included) and the new state.

    Parameters
    ----------
    nodes : (n, 2) current nodal coordinates, mm.
    nodes_n : (n, 2) nodal coordinates at t_n, mm.
    elements : (m, 4) node numbers, counter-clockwise.
    params : (m, 9) packed material law per element, MPa.
    state_n : :class:`OnePointState` at t_n.
    dt : time increment, s, > 0.
    hourglass_coefficient : alpha >= 0, dimensionless hourglass stiffness (see module doc).
    chunks : element boundaries (k + 1,) of chunks that share no node, run in parallel
        (:func:`mpfem.element.shape.element_chunks` with the bodies' first elements); None: one
        chunk, one thread.

    Returns
    -------
    f_int : (n, 2) nodal internal forces, N per mm thickness.
    stress : (m, 4) Cauchy stress [s11, s22, s33, s12], MPa.
    state : the new :class:`OnePointState`.

    Raises
    ------
    ElementInversionError if an element has a non-positive area.
    """
    nodes, elements = check_mesh_arrays(nodes, elements)
    nodes_n = check_shape("nodes_n", nodes_n, nodes.shape)
    m = elements.shape[0]
    params = check_shape("params", params, (m, 9))
    be_n = check_shape(
        "state_n.elastic_left_cauchy_green", state_n.elastic_left_cauchy_green, (m, 4)
    )
    ebar_n = check_shape(
        "state_n.equivalent_plastic_strain", state_n.equivalent_plastic_strain, (m,)
    )
    hourglass_n = check_shape("state_n.hourglass_force", state_n.hourglass_force, (m, 2))
    work_n = check_shape("state_n.hourglass_work", state_n.hourglass_work, (m,))
    if not dt > 0.0:
        raise ValueError(f"dt must be a positive time increment in s, got {dt}")
    if not hourglass_coefficient >= 0.0:
        raise ValueError(f"hourglass_coefficient must be >= 0, got {hourglass_coefficient}")
    f_int = np.zeros(nodes.shape)
    sigma = np.empty((m, 4))
    new = OnePointState(np.empty((m, 4)), np.empty(m), np.empty((m, 2)), np.empty(m))
    chunks = np.array([0, m] if chunks is None else chunks, dtype=np.int64)
    if chunks[0] != 0 or chunks[-1] != m or np.any(np.diff(chunks) < 0):
        raise ValueError(f"chunks must ascend from 0 to the {m} elements, got {chunks}")
    code = onepoint_quad_chunks(
        chunks,
        nodes,
        nodes_n,
        elements,
        params,
        be_n,
        ebar_n,
        hourglass_n,
        work_n,
        float(dt),
        float(hourglass_coefficient),
        f_int,
        sigma,
        new.elastic_left_cauchy_green,
        new.equivalent_plastic_strain,
        new.hourglass_force,
        new.hourglass_work,
    )
    if code >= 0:
        raise ElementInversionError(code // 2, "current" if code % 2 else "t_n (reference)")
    return f_int, sigma, new
