"""Implicit F-bar trilinear hexahedron (Hex8, 2x2x2 Gauss), updated Lagrangian.

The 3D counterpart of ``mpfem.element.quad_fbar``. The state at t_n is the reference of the
increment. At each Gauss point the incremental deformation gradient f = dx/dx_n is replaced by
(de Souza Neto, Peric, Owen, "Computational Methods for Plasticity", sec. 15.3, d = 3)

    f_bar = (j0 / j)^(1/3) f,   j = det f,   j0 = det f at the element centre,

and the 3D material kernel (``mpfem.material.kernels.update_point_solid``) returns the Cauchy
stress sigma and the spatial tangent a. Then

    f_int = int_v B^T sigma dv,
    K     = int_v G^T a G dv + int_v G^T q (G0 - G) dv,
    q_ijkl = (1/d) a_ijmm delta_kl - (1 - 1/d) sigma_ij delta_kl,   1 - 1/d = 2/3,

with G (G0) the current spatial gradient operator at the Gauss point (centre) in the component
order [11, 22, 33, 12, 21, 23, 32, 13, 31] (component ij = d du_i / dx_j). With ``fbar=False``
the element is the plain fully integrated Hex8 (q = 0). Node order: the VTK hexahedron
(``mpfem.element.types.HEX8``); dofs node-major [u1x, u1y, u1z, u2x, ...].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from mpfem.element.shape import (
    ElementInversionError,
    check_mesh_arrays,
    check_shape,
    gather_element,
)
from mpfem.element.types import HEX8
from mpfem.material.kernels import update_point_solid

# natural derivatives dN_a/dxi_r of Hex8 at its 2x2x2 Gauss points (8, 3, 8) and centre (3, 8)
HEX8_GAUSS_DERIVATIVES = HEX8.natural_derivatives(HEX8.gauss_points)
HEX8_CENTRE_DERIVATIVES = HEX8.natural_derivatives(HEX8.centre_point)[0]
HEX8_GAUSS_WEIGHTS = np.array(HEX8.gauss_weights)
# (i, j) of the gradient components [11, 22, 33, 12, 21, 23, 32, 13, 31]
_FIRST = np.array([0, 1, 2, 0, 1, 1, 2, 0, 2])
_SECOND = np.array([0, 1, 2, 1, 0, 2, 1, 2, 0])
# index of the symmetric stress component [11, 22, 33, 12, 23, 13] of the pair (i, j)
_SYMMETRIC = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2]])


@dataclass
class HexState:
    """Material state of Hex8 elements at their eight Gauss points.

    Attributes
    ----------
    elastic_left_cauchy_green : (m, 8, 6) array, [b11, b22, b33, b12, b23, b13] per point.
    equivalent_plastic_strain : (m, 8) array.
    """

    elastic_left_cauchy_green: np.ndarray
    equivalent_plastic_strain: np.ndarray

    @classmethod
    def initial(cls, n_elements: int) -> HexState:
        """The stress-free virgin state of n_elements elements (b_e = I, ebar = 0)."""
        be = np.zeros((n_elements, 8, 6))
        be[:, :, :3] = 1.0
        return cls(be, np.zeros((n_elements, 8)))


@dataclass
class HexResult:
    """Element-level output of :func:`fbar_hex_forces`.

    Attributes
    ----------
    internal_force : (m, 24) element internal force vectors, N.
    stiffness : (m, 24, 24) element tangent stiffness, N/mm (zeros if not asked).
    stress : (m, 8, 6) Cauchy stress [s11, s22, s33, s12, s23, s13] per Gauss point, MPa.
    state : the new :class:`HexState` at the current configuration.
    """

    internal_force: np.ndarray
    stiffness: np.ndarray
    stress: np.ndarray
    state: HexState


@njit(cache=True)
def spatial_gradients_3d(dn, xe, grad):
    """Fill grad (3, 8) with dN_a/dx_i for coordinates xe (8, 3); return det(dx/dxi).

    dn (3, 8) holds the natural derivatives dN_a/dxi_r. The gradients are left untouched when
    the determinant is not positive.
    """
    jac = np.zeros((3, 3))  # jac[i, r] = dx_i / dxi_r
    for a in range(8):
        for i in range(3):
            for r in range(3):
                jac[i, r] += dn[r, a] * xe[a, i]
    c00 = jac[1, 1] * jac[2, 2] - jac[1, 2] * jac[2, 1]
    c01 = jac[1, 2] * jac[2, 0] - jac[1, 0] * jac[2, 2]
    c02 = jac[1, 0] * jac[2, 1] - jac[1, 1] * jac[2, 0]
    det = jac[0, 0] * c00 + jac[0, 1] * c01 + jac[0, 2] * c02
    if det <= 0.0:
        return det
    inv = np.empty((3, 3))  # inv[r, i] = dxi_r / dx_i
    inv[0, 0] = c00
    inv[1, 0] = c01
    inv[2, 0] = c02
    inv[0, 1] = jac[0, 2] * jac[2, 1] - jac[0, 1] * jac[2, 2]
    inv[1, 1] = jac[0, 0] * jac[2, 2] - jac[0, 2] * jac[2, 0]
    inv[2, 1] = jac[0, 1] * jac[2, 0] - jac[0, 0] * jac[2, 1]
    inv[0, 2] = jac[0, 1] * jac[1, 2] - jac[0, 2] * jac[1, 1]
    inv[1, 2] = jac[0, 2] * jac[1, 0] - jac[0, 0] * jac[1, 2]
    inv[2, 2] = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
    scale = 1.0 / det
    for a in range(8):
        for i in range(3):
            value = 0.0
            for r in range(3):
                value += dn[r, a] * inv[r, i]
            grad[i, a] = value * scale
    return det


@njit(cache=True)
def fbar_hex_kernel(
    nodes,
    nodes_n,
    elements,
    params,
    be_n,
    ebar_n,
    dt,
    tangent,
    fbar,
    f_element,
    k_element,
    sigma,
    be,
    ebar,
):
    """Loop over F-bar Hex8 elements; fill f_element (m,24), k_element (m,24,24), sigma, be, ebar.

    Returns -1 on success, 2 e if element e is not positive at t_n and 2 e + 1 if it is not
    positive in the current configuration (the first such element stops the loop).
    """
    dn = HEX8_GAUSS_DERIVATIVES.copy()
    dn0 = HEX8_CENTRE_DERIVATIVES.copy()
    weights = HEX8_GAUSS_WEIGHTS.copy()
    first = _FIRST.copy()
    second = _SECOND.copy()
    symmetric = _SYMMETRIC.copy()
    xe = np.empty((8, 3))
    xne = np.empty((8, 3))
    grad = np.empty((3, 8))
    grad_n = np.empty((3, 8))
    grad0 = np.empty((3, 8))
    f = np.empty((3, 3))
    amat = np.zeros((9, 9))
    gop = np.zeros((9, 24))
    ag = np.empty((9, 24))
    gv = np.empty(24)
    dvec = np.empty(24)
    v = np.empty(9)
    for e in range(elements.shape[0]):
        gather_element(nodes, nodes_n, elements, e, xe, xne)
        det_n0 = spatial_gradients_3d(dn0, xne, grad_n)
        if det_n0 <= 0.0:
            return 2 * e
        det0 = spatial_gradients_3d(dn0, xe, grad0)
        if det0 <= 0.0:
            return 2 * e + 1
        j0 = det0 / det_n0
        f_element[e, :] = 0.0
        k_element[e, :, :] = 0.0
        for g in range(8):
            det_n = spatial_gradients_3d(dn[g], xne, grad_n)
            if det_n <= 0.0:
                return 2 * e
            det = spatial_gradients_3d(dn[g], xe, grad)
            if det <= 0.0:
                return 2 * e + 1
            for i in range(3):
                for j in range(3):
                    s = 1.0 if i == j else 0.0
                    for a in range(8):
                        s += (xe[a, i] - xne[a, i]) * grad_n[j, a]
                    f[i, j] = s
            if fbar:
                scale = np.cbrt(j0 * det_n / det)
                for i in range(3):
                    for j in range(3):
                        f[i, j] *= scale
            sg = sigma[e, g]
            ebar[e, g] = update_point_solid(
                params[e], f, be_n[e, g], ebar_n[e, g], dt, tangent, sg, be[e, g], amat
            )
            dv = det * weights[g]
            for a in range(8):
                for i in range(3):
                    value = 0.0
                    for j in range(3):
                        value += sg[symmetric[i, j]] * grad[j, a]
                    f_element[e, 3 * a + i] += dv * value
            if not tangent:
                continue
            # gradient operator: row (i, j) of grad(du), column 3 a + i holds dN_a / dx_j
            for r in range(9):
                for a in range(8):
                    for c in range(3):
                        gop[r, 3 * a + c] = grad[second[r], a] if c == first[r] else 0.0
            for r in range(9):
                for c in range(24):
                    value = 0.0
                    for t in range(9):
                        value += amat[r, t] * gop[t, c]
                    ag[r, c] = value
            for rr in range(24):
                for c in range(24):
                    value = 0.0
                    for r in range(9):
                        value += gop[r, rr] * ag[r, c]
                    k_element[e, rr, c] += dv * value
            if not fbar:
                continue
            # q = v (x) delta, v_ij = (1/3) a_ijmm - (2/3) sigma_ij
            for r in range(9):
                v[r] = (amat[r, 0] + amat[r, 1] + amat[r, 2]) / 3.0 - (2.0 / 3.0) * sg[
                    symmetric[first[r], second[r]]
                ]
            for c in range(24):
                value = 0.0
                for r in range(9):
                    value += gop[r, c] * v[r]
                gv[c] = dv * value
            for a in range(8):
                for j in range(3):
                    dvec[3 * a + j] = grad0[j, a] - grad[j, a]
            for rr in range(24):
                for c in range(24):
                    k_element[e, rr, c] += gv[rr] * dvec[c]
    return -1


def fbar_hex_forces(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    state_n: HexState,
    dt: float,
    tangent: bool = True,
    fbar: bool = True,
) -> HexResult:
    """Internal forces, tangents and updated state of F-bar Hex8 elements.

    Parameters
    ----------
    nodes : (n, 3) current nodal coordinates x, mm.
    nodes_n : (n, 3) nodal coordinates at t_n (reference of the increment), mm.
    elements : (m, 8) node numbers in the VTK hexahedron order (positive volume).
    params : (m, 9) packed material law per element (``law.pack()``), MPa.
    state_n : state at t_n, arrays (m, 8, 6) and (m, 8).
    dt : time increment, s, > 0 (used by rate-dependent laws).
    tangent : compute the consistent tangent stiffness.
    fbar : use F-bar (True) or the plain fully integrated Hex8 (False).

    Returns
    -------
    HexResult with f_int (m, 24) in N, K (m, 24, 24) in N/mm, stress (m, 8, 6) MPa and the new
    state.

    Raises
    ------
    ElementInversionError if an element has a non-positive Jacobian at a Gauss point or centre.
    """
    nodes, elements = check_mesh_arrays(nodes, elements, HEX8)
    nodes_n = check_shape("nodes_n", nodes_n, nodes.shape)
    m = elements.shape[0]
    params = check_shape("params", params, (m, 9))
    be_n = check_shape(
        "state_n.elastic_left_cauchy_green", state_n.elastic_left_cauchy_green, (m, 8, 6)
    )
    ebar_n = check_shape(
        "state_n.equivalent_plastic_strain", state_n.equivalent_plastic_strain, (m, 8)
    )
    if not dt > 0.0:
        raise ValueError(f"dt must be a positive time increment in s, got {dt}")
    f_element = np.empty((m, 24))
    k_element = np.zeros((m, 24, 24))
    sigma = np.empty((m, 8, 6))
    be = np.empty((m, 8, 6))
    ebar = np.empty((m, 8))
    code = fbar_hex_kernel(
        nodes,
        nodes_n,
        elements,
        params,
        be_n,
        ebar_n,
        float(dt),
        bool(tangent),
        bool(fbar),
        f_element,
        k_element,
        sigma,
        be,
        ebar,
    )
    if code >= 0:
        raise ElementInversionError(code // 2, "current" if code % 2 else "t_n (reference)")
    return HexResult(f_element, k_element, sigma, HexState(be, ebar))
