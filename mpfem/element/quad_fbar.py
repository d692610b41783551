"""Implicit plane-strain F-bar bilinear quad (2x2 Gauss), updated Lagrangian.

The state at t_n is the reference of the increment. At each Gauss point the incremental
deformation gradient f = dx/dx_n is replaced by (de Souza Neto, Peric, Owen, "Computational
Methods for Plasticity", sec. 15.3, plane strain d = 2)

    f_bar = (j0 / j)^(1/2) f,   j = det f,   j0 = det f at the element centre,

and the material kernel returns Cauchy stress sigma and the spatial tangent a. Then

    f_int = int_v B^T sigma dv,
    K     = int_v G^T a G dv + int_v G^T q (G0 - G) dv,
    q_ijkl = (1/d) a_ijmm delta_kl - (1 - 1/d) sigma_ij delta_kl,

with G (G0) the current spatial gradient operator at the Gauss point (centre) in component
order [11, 22, 12, 21]. The factor (1 - 1/d) follows from linearising J sigma(F_bar) : grad_x eta
with det F_bar = J0: it is 2/3 in 3D (the book's value) and 1/2 in plane strain; the element
tangent test checks it against finite differences. With ``fbar=False`` the element is the plain
fully integrated Q4 (q = 0), kept for locking comparisons.

The same kernel integrates the biquadratic Quad9 (``element=QUAD9``: 3 x 3 Gauss points with
their weights). Its F-bar cannot take j0 at the centre, nor the mean dilatation (j0 = v / v_n,
the Q9/P0 constraint): in plane strain f_bar = (j0 / j)^(1/2) f leaves only the in-plane
isochoric part of f to the deviatoric response, and the Q9 space holds two conformal fields,
u + i v = (z - z_c)^2 and i (z - z_c)^2, whose dilatation 4 (x - x_c) (and 4 (y - y_c)) is
linear with zero mean: with one volumetric mode per element they deform at no energy. The
elastic disc between rigid plates (benchmarks/bench_disc_element.py) comes out 58% / 17.5% below
Hertz at fineness 12 / 24 with the mean dilatation. So the Q9 j is projected per element onto
{1, xi, eta} (the dilatation field of the stable Q9/P3 element; Simo, Taylor & Pister 1985,
the F-bar form of de Souza Neto et al. sec. 15.4):

    j_bar(x_g) = sum_q W_gq det_q,   W_gq = w_q p(x_g)^T M^-1 p(x_q),
    M = sum_q w_q det_n,q p(x_q) p(x_q)^T,

with p the basis at the Gauss points and det (det_n) the Jacobians of the current (t_n)
configuration, which reproduces any linear j exactly and gives the mean dilatation for p = {1}.
Then d ln j_bar_g = G0_g . du with G0_g = (1 / j_bar_g) sum_q W_gq det_q G_q, and the tangent
above holds point by point with that G0. Its node and point order is that of
:data:`mpfem.element.types.QUAD9`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from mpfem.element.shape import (
    QUAD4_CENTRE_DERIVATIVES,
    QUAD4_GAUSS_DERIVATIVES,
    ElementInversionError,
    check_mesh_arrays,
    check_shape,
    element_chunks,
    first_failure,
    gather_element,
    spatial_gradients,
)
from mpfem.element.types import QUAD4, QUAD9, ElementType
from mpfem.material.kernels import update_point

# natural derivatives at the Gauss points (g, 2, n) and centre (2, n), and the Gauss weights,
# of each element type this kernel integrates
_TABLES = {
    "Quad4": (QUAD4_GAUSS_DERIVATIVES, QUAD4_CENTRE_DERIVATIVES, np.array(QUAD4.gauss_weights)),
    "Quad9": (
        QUAD9.natural_derivatives(QUAD9.gauss_points),
        QUAD9.natural_derivatives(QUAD9.centre_point)[0],
        np.array(QUAD9.gauss_weights),
    ),
}

#: the dilatation bases of the F-bar, their values at an element type's Gauss points (g, k):
#: "centre" (k = 0) takes j0 at the element centre (Quad4), "mean" ({1}) the mean dilatation,
#: "linear" ({1, xi, eta}) the projection of the Quad9
DILATATIONS = ("centre", "mean", "linear")
DEFAULT_DILATATION = {"Quad4": "centre", "Quad9": "linear"}


def dilatation_basis(element: ElementType, dilatation: str) -> np.ndarray:
    """The F-bar dilatation basis of ``element`` at its Gauss points, (g, k) (dimensionless):
    k = 0 for "centre", 1 for "mean", 1 + dim for "linear"."""
    points = np.asarray(element.gauss_points, dtype=float)
    if dilatation == "centre":
        return np.zeros((points.shape[0], 0))
    if dilatation == "mean":
        return np.ones((points.shape[0], 1))
    if dilatation == "linear":
        return np.hstack([np.ones((points.shape[0], 1)), points])
    raise ValueError(f"dilatation must be one of {DILATATIONS}, got {dilatation!r}")


@dataclass
class QuadState:
    """Material state of plane quads at their Gauss points (4 for Q4, 9 for Q9).

    Attributes
    ----------
    elastic_left_cauchy_green : (m, g, 4) array, [b11, b22, b33, b12] per Gauss point.
    equivalent_plastic_strain : (m, g) array.
    """

    elastic_left_cauchy_green: np.ndarray
    equivalent_plastic_strain: np.ndarray

    @classmethod
    def initial(cls, n_elements: int, points: int = 4) -> QuadState:
        """The stress-free virgin state of n_elements elements with ``points`` Gauss points each
        (b_e = I, ebar = 0)."""
        be = np.zeros((n_elements, points, 4))
        be[:, :, :3] = 1.0
        return cls(be, np.zeros((n_elements, points)))


@dataclass
class QuadResult:
    """Element-level output of :func:`fbar_quad_forces`.

    Attributes
    ----------
    internal_force : (m, 2 n) element internal force vectors, N per unit thickness (mm).
    stiffness : (m, 2 n, 2 n) element tangent stiffness, N/mm per mm thickness (zeros if not
        asked).
    stress : (m, g, 4) Cauchy stress [s11, s22, s33, s12] per Gauss point, MPa.
    state : the new :class:`QuadState` at the current configuration.
    """

    internal_force: np.ndarray
    stiffness: np.ndarray
    stress: np.ndarray
    state: QuadState


@njit(cache=True)
def fbar_quad_range(
    first,
    last,
    nodes,
    nodes_n,
    elements,
    dn,
    dn0,
    weights,
    basis,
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
    """Loop over the F-bar plane quads first..last-1; fill their rows of f_element (m, 2n),
    k_element (m, 2n, 2n), sigma, be, ebar. ``dn`` (g, 2, n), ``dn0`` (2, n), ``weights``
    (g,): the element type's natural derivatives at its Gauss points and centre and its Gauss
    weights. ``basis`` (g, k): the dilatation basis at the Gauss points
    (:func:`dilatation_basis`); k = 0 takes j0 and G0 at the element centre, k > 0 projects j
    onto the basis (module docstring).

    Returns -1 on success, 2 e if element e is not positive at t_n and 2 e + 1 if it is not
    positive in the current configuration (the first such element stops the loop).
    """
    n = dn.shape[2]
    points = dn.shape[0]
    xe = np.empty((n, 2))
    xne = np.empty((n, 2))
    grad = np.empty((2, n))
    grad_n = np.empty((2, n))
    grad0 = np.empty((2, n))
    f = np.empty((2, 2))
    amat = np.zeros((4, 4))
    ag = np.empty((4, 2 * n))
    gv = np.empty(2 * n)
    dvec = np.empty(2 * n)
    v = np.empty(4)
    k_basis = basis.shape[1]
    grads = np.empty((points, 2, n))
    grad_ns = np.empty((points, 2, n))
    dets = np.empty(points)
    det_ns = np.empty(points)
    j0s = np.empty(points)
    grad0s = np.empty((points, 2, n))
    mass = np.empty((k_basis, k_basis))
    for e in range(first, last):
        gather_element(nodes, nodes_n, elements, e, xe, xne)
        if k_basis == 0:
            det_n0 = spatial_gradients(dn0, xne, grad_n)
            if det_n0 <= 0.0:
                return 2 * e
            det0 = spatial_gradients(dn0, xe, grad0)
            if det0 <= 0.0:
                return 2 * e + 1
            for g in range(points):
                j0s[g] = det0 / det_n0
                grad0s[g] = grad0
        else:
            mass[:, :] = 0.0
            for g in range(points):
                det_n = spatial_gradients(dn[g], xne, grad_ns[g])
                if det_n <= 0.0:
                    return 2 * e
                det = spatial_gradients(dn[g], xe, grads[g])
                if det <= 0.0:
                    return 2 * e + 1
                dets[g] = det
                det_ns[g] = det_n
                for i in range(k_basis):
                    for j in range(k_basis):
                        mass[i, j] += weights[g] * det_n * basis[g, i] * basis[g, j]
            coefficients = np.linalg.solve(mass, basis.T.copy())  # (k, g): M^-1 p(x_g)
            for g in range(points):
                j_bar = 0.0
                grad0s[g] = 0.0
                for q in range(points):
                    w_gq = 0.0
                    for i in range(k_basis):
                        w_gq += coefficients[i, g] * basis[q, i]
                    w_gq *= weights[q] * dets[q]
                    j_bar += w_gq
                    for i in range(2):
                        for a in range(n):
                            grad0s[g, i, a] += w_gq * grads[q, i, a]
                if j_bar <= 0.0:
                    return 2 * e + 1
                j0s[g] = j_bar
                for i in range(2):
                    for a in range(n):
                        grad0s[g, i, a] /= j_bar
        f_element[e, :] = 0.0
        k_element[e, :, :] = 0.0
        for g in range(points):
            if k_basis == 0:
                det_n = spatial_gradients(dn[g], xne, grad_n)
                if det_n <= 0.0:
                    return 2 * e
                det = spatial_gradients(dn[g], xe, grad)
                if det <= 0.0:
                    return 2 * e + 1
            else:  # computed for the projection above
                det_n, det = det_ns[g], dets[g]
                grad_n[:, :] = grad_ns[g]
                grad[:, :] = grads[g]
            for i in range(2):
                for j in range(2):
                    s = 1.0 if i == j else 0.0
                    for a in range(n):
                        s += (xe[a, i] - xne[a, i]) * grad_n[j, a]
                    f[i, j] = s
            if fbar:
                scale = np.sqrt(j0s[g] * det_n / det)
                for i in range(2):
                    for j in range(2):
                        f[i, j] *= scale
            sg = sigma[e, g]
            ebar[e, g] = update_point(
                params[e], f, be_n[e, g], ebar_n[e, g], dt, tangent, sg, be[e, g], amat
            )
            wdet = weights[g] * det  # Quad4: weight 1, the same numbers as det
            for a in range(n):
                f_element[e, 2 * a] += wdet * (sg[0] * grad[0, a] + sg[3] * grad[1, a])
                f_element[e, 2 * a + 1] += wdet * (sg[3] * grad[0, a] + sg[1] * grad[1, a])
            if not tangent:
                continue
            for r in range(4):
                for a in range(n):
                    g1 = grad[0, a]
                    g2 = grad[1, a]
                    ag[r, 2 * a] = amat[r, 0] * g1 + amat[r, 2] * g2
                    ag[r, 2 * a + 1] = amat[r, 1] * g2 + amat[r, 3] * g1
            for a in range(n):
                g1 = wdet * grad[0, a]
                g2 = wdet * grad[1, a]
                for c in range(2 * n):
                    k_element[e, 2 * a, c] += g1 * ag[0, c] + g2 * ag[2, c]
                    k_element[e, 2 * a + 1, c] += g2 * ag[1, c] + g1 * ag[3, c]
            if not fbar:
                continue
            v[0] = 0.5 * (amat[0, 0] + amat[0, 1]) - 0.5 * sg[0]
            v[1] = 0.5 * (amat[1, 0] + amat[1, 1]) - 0.5 * sg[1]
            v[2] = 0.5 * (amat[2, 0] + amat[2, 1]) - 0.5 * sg[3]
            v[3] = 0.5 * (amat[3, 0] + amat[3, 1]) - 0.5 * sg[3]
            for a in range(n):
                gv[2 * a] = wdet * (grad[0, a] * v[0] + grad[1, a] * v[2])
                gv[2 * a + 1] = wdet * (grad[1, a] * v[1] + grad[0, a] * v[3])
                dvec[2 * a] = grad0s[g, 0, a] - grad[0, a]
                dvec[2 * a + 1] = grad0s[g, 1, a] - grad[1, a]
            for r in range(2 * n):
                for c in range(2 * n):
                    k_element[e, r, c] += gv[r] * dvec[c]
    return -1


@njit(cache=True)
def fbar_quad_kernel(
    nodes,
    nodes_n,
    elements,
    dn,
    dn0,
    weights,
    basis,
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
    """:func:`fbar_quad_range` over all elements, on one thread (same arguments and codes)."""
    return fbar_quad_range(
        0,
        elements.shape[0],
        nodes,
        nodes_n,
        elements,
        dn,
        dn0,
        weights,
        basis,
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
    )


@njit(cache=True, parallel=True)
def fbar_quad_chunks(
    chunks,
    nodes,
    nodes_n,
    elements,
    dn,
    dn0,
    weights,
    basis,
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
    """:func:`fbar_quad_range` over the element chunks chunks[c]..chunks[c + 1] - 1 in
    parallel (numba threads). Each element's rows depend on that element alone, so the result
    is the same for any chunks and thread count; the code returned is that of the first failing
    element in element order, as on one thread."""
    codes = np.full(chunks.size - 1, -1, dtype=np.int64)
    for c in prange(chunks.size - 1):
        codes[c] = fbar_quad_range(
            chunks[c],
            chunks[c + 1],
            nodes,
            nodes_n,
            elements,
            dn,
            dn0,
            weights,
            basis,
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
        )
    return first_failure(codes)


def fbar_quad_forces(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    state_n: QuadState,
    dt: float,
    tangent: bool = True,
    fbar: bool = True,
    element: ElementType = QUAD4,
    dilatation: str | None = None,
) -> QuadResult:
    """Internal forces, tangents and updated state of plane-strain Q4 (or Q9) elements.

    Parameters
    ----------
    nodes : (n, 2) current nodal coordinates x, mm.
    nodes_n : (n, 2) nodal coordinates at t_n (reference of the increment), mm.
    elements : (m, 4) node numbers, counter-clockwise ((m, 9) for Q9, its descriptor's order).
    params : (m, 9) packed material law per element (``law.pack()``), MPa.
    state_n : state at t_n, arrays (m, g, 4) and (m, g), g = 4 Gauss points (Q9: 9).
    dt : time increment, s, > 0 (used by rate-dependent laws).
    tangent : compute the consistent tangent stiffness.
    fbar : use F-bar (True) or the plain fully integrated element (False).
    element : QUAD4 (default) or QUAD9.
    dilatation : the F-bar's dilatation field, one of :data:`DILATATIONS`; None takes the
        element type's default (Quad4 "centre", Quad9 "linear"; module docstring).

    Returns
    -------
    QuadResult with f_int (m, 2 k) in N per mm thickness, K (m, 2 k, 2 k), stress (m, g, 4) MPa
    and the new state, k the element's node count.

    Raises
    ------
    ElementInversionError if an element has a non-positive Jacobian at a Gauss point or centre.
    """
    if element.name not in _TABLES:
        raise ValueError(f"fbar_quad_forces integrates Quad4 and Quad9, not {element.name}")
    dn, dn0, weights = _TABLES[element.name]
    basis = dilatation_basis(element, dilatation or DEFAULT_DILATATION[element.name])
    nodes, elements = check_mesh_arrays(nodes, elements, element)
    nodes_n = check_shape("nodes_n", nodes_n, nodes.shape)
    m = elements.shape[0]
    k, g = element.nodes_per_element, element.n_gauss
    params = check_shape("params", params, (m, 9))
    be_n = check_shape(
        "state_n.elastic_left_cauchy_green", state_n.elastic_left_cauchy_green, (m, g, 4)
    )
    ebar_n = check_shape(
        "state_n.equivalent_plastic_strain", state_n.equivalent_plastic_strain, (m, g)
    )
    if not dt > 0.0:
        raise ValueError(f"dt must be a positive time increment in s, got {dt}")
    f_element = np.empty((m, 2 * k))
    k_element = np.zeros((m, 2 * k, 2 * k))
    sigma = np.empty((m, g, 4))
    be = np.empty((m, g, 4))
    ebar = np.empty((m, g))
    code = fbar_quad_chunks(
        element_chunks(m),
        nodes,
        nodes_n,
        elements,
        dn,
        dn0,
        weights,
        basis,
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
    return QuadResult(f_element, k_element, sigma, QuadState(be, ebar))
