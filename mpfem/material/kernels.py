"""Numba kernels: plane-strain finite-strain von Mises plasticity at integration points.

Multiplicative Hencky plasticity with the exponential-map return mapping in principal
logarithmic strains (de Souza Neto, Peric & Owen, "Computational Methods for Plasticity", ch. 14),
with the yield condition on the Cauchy stress, q(tau) = J sigma_y (the flow curve of MSC Marc and
Abaqus).

Why this formulation rather than a hypoelastic rate form with an objective rate (Hughes-Winget):
it is exactly objective for any rotation in a step (no choice of rate, no drift of the stress
invariants under large rigid rotation, which compacted particles undergo), elastically
hyperelastic (no spurious dissipation in load-unload cycles, which matters for springback and
residual stress after release), and in principal logarithmic space the return is the
small-strain radial return, so its consistent tangent is exact.

The packed law ``params`` (float64, shape (9,)) is laid out in ``mpfem.material.flow_stress``;
the return mapping is in ``mpfem.material.return_mapping``, the consistent tangent in
``mpfem.material.tangent``.

State per point: be = [b11, b22, b33, b12], the elastic left Cauchy-Green tensor (initially
[1, 1, 1, 0]), and ebar, the equivalent plastic strain. Stress vectors are [s11, s22, s33, s12]
(MPa). The tangent a (4, 4) uses the component order [11, 22, 12, 21] for both index pairs.
"""

import math

import numpy as np
from numba import njit

from mpfem.material.flow_stress import POISSON_RATIO, YOUNGS_MODULUS, flow_stress_and_slopes
from mpfem.material.return_mapping import exp_of_small, plastic_multiplier
from mpfem.material.tangent import (
    fill_spatial_tangent,
    fill_spatial_tangent_solid,
    half_log_difference_quotient,
    hardening_denominator,
    principal_modulus,
    principal_modulus_solid,
)

# Relative margin above the flow stress before a trial state counts as plastic: it absorbs the
# round-off (~1e-13 relative) of a state that sits on the yield surface and is only rotated.
YIELD_TOLERANCE = 1e-10


@njit(cache=True, inline="always")
def principal_return(params, shear, bulk, x1, x2, x3, ebar_n, dt):
    """Return mapping in principal logarithmic space, shared by plane strain and 3D.

    From the eigenvalues x_a of be_trial (any order): eps_a = 0.5 ln x_a, dev_a = 2 G dev(eps)_a,
    q = sqrt(3/2) |dev|, J = sqrt(x1 x2 x3); if q > J sigma_y(ebar_n, 0) (1 + YIELD_TOLERANCE)
    solve for dgamma (``mpfem.material.return_mapping``), s = 1 - 3 G dgamma / q and the returned
    eigenvalues y_a = x_a exp(-3 dgamma dev_a / q) of be (y_a = x_a when elastic).

    Returns (volumetric, dev1, dev2, dev3, dev_norm, q_trial, jacobian, dgamma, plastic, scale,
    y1, y2, y3, tau1, tau2, tau3): tr eps, the trial Kirchhoff deviator dev_a (MPa), its norm,
    q (MPa), J, dgamma, whether the step is plastic, s, the y_a and the principal Kirchhoff
    stresses tau_a = s dev_a + K tr eps (MPa).
    """
    eps1 = 0.5 * math.log(x1)
    eps2 = 0.5 * math.log(x2)
    eps3 = 0.5 * math.log(x3)
    volumetric = eps1 + eps2 + eps3
    mean_strain = volumetric * (1.0 / 3.0)
    dev1 = 2.0 * shear * (eps1 - mean_strain)
    dev2 = 2.0 * shear * (eps2 - mean_strain)
    dev3 = 2.0 * shear * (eps3 - mean_strain)
    dev_norm = math.sqrt(dev1 * dev1 + dev2 * dev2 + dev3 * dev3)
    q_trial = math.sqrt(1.5) * dev_norm
    jacobian = math.sqrt(x1 * x2 * x3)
    yield_n, slope_n, _ = flow_stress_and_slopes(params, ebar_n, 0.0)
    dgamma = 0.0
    plastic = q_trial > jacobian * yield_n * (1.0 + YIELD_TOLERANCE)
    scale = 1.0
    y1 = x1
    y2 = x2
    y3 = x3
    if plastic:
        dgamma = plastic_multiplier(
            params, 3.0 * shear, q_trial, jacobian, ebar_n, dt, yield_n, slope_n
        )
        # exp(2 eps_a) = x_a exp(-(1 - s) dev_a / G), (1 - s) / G = 3 dgamma / q: small
        # arguments (series) for small increments
        plastic_factor = -3.0 * dgamma / q_trial
        scale = 1.0 + shear * plastic_factor
        y1 = x1 * exp_of_small(plastic_factor * dev1)
        y2 = x2 * exp_of_small(plastic_factor * dev2)
        y3 = x3 * exp_of_small(plastic_factor * dev3)
    pressure = bulk * volumetric
    tau1 = scale * dev1 + pressure
    tau2 = scale * dev2 + pressure
    tau3 = scale * dev3 + pressure
    return (
        volumetric,
        dev1,
        dev2,
        dev3,
        dev_norm,
        q_trial,
        jacobian,
        dgamma,
        plastic,
        scale,
        y1,
        y2,
        y3,
        tau1,
        tau2,
        tau3,
    )


@njit(cache=True, inline="always")
def update_point(params, f, be_n, ebar_n, dt, tangent, sigma, be, a):
    """Stress update of one plane-strain point over one increment (exponential-map return).

    Equations (principal logarithmic space, G shear and K bulk modulus)::

        be_trial = f be_n f^T (in-plane; b33 unchanged),  be_trial = sum_a x_a n_a n_a
        eps_a = 0.5 ln x_a,  tau_a = 2 G dev(eps)_a + K tr(eps),  q = sqrt(3/2) |dev tau|
        J = sqrt(det be_trial) = exp(tr eps) (kept by the isochoric return)
        elastic if q <= J sigma_y(ebar_n, 0) (1 + YIELD_TOLERANCE), else solve for dgamma
            q - 3 G dgamma = J sigma_y(ebar_n + dgamma, dgamma / dt)
        dev tau <- s dev tau,  s = 1 - 3 G dgamma / q,  eps_a <- dev tau_a / (2 G) + tr(eps) / 3
        be = sum_a exp(2 eps_a) n_a n_a,  sigma = tau / J

    so that the von Mises Cauchy stress equals sigma_y(ebar_n+1, dgamma / dt) at a plastic step.
    The consistent tangent is derived in ``mpfem.material.tangent``. Inlined into its callers
    (the call of a non-inlined function with array arguments costs more than an elastic update).

    Parameters
    ----------
    params : (9,) float64
        Packed law (``mpfem.material.flow_stress``).
    f : (2, 2) float64
        In-plane incremental deformation gradient from t_n to t_n+1 (f33 = 1), det f > 0.
    be_n : (4,) float64
        Elastic left Cauchy-Green tensor at t_n, [b11, b22, b33, b12].
    ebar_n : float
        Equivalent plastic strain at t_n.
    dt : float
        Time increment in s, > 0 (rate terms use ebardot = dgamma / dt).
    tangent : bool
        Fill ``a`` with the consistent spatial tangent; ``a`` is not touched when False.
    sigma : (4,) float64
        Output: Cauchy stress [s11, s22, s33, s12] in MPa.
    be : (4,) float64
        Output: elastic left Cauchy-Green tensor at t_n+1.
    a : (4, 4) float64
        Output when ``tangent``: spatial tangent modulus in MPa, a_ijkl =
        (1/J) (d tau_ij / d F_km) F_lm - sigma_il delta_jk, order [11, 22, 12, 21] for ij and kl.

    Returns
    -------
    float
        Equivalent plastic strain at t_n+1.
    """
    shear = params[YOUNGS_MODULUS] / (2.0 * (1.0 + params[POISSON_RATIO]))
    bulk = params[YOUNGS_MODULUS] / (3.0 * (1.0 - 2.0 * params[POISSON_RATIO]))
    f11 = f[0, 0]
    f12 = f[0, 1]
    f21 = f[1, 0]
    f22 = f[1, 1]
    # t = f be_n; be_trial = t f^T
    t11 = f11 * be_n[0] + f12 * be_n[3]
    t12 = f11 * be_n[3] + f12 * be_n[1]
    t21 = f21 * be_n[0] + f22 * be_n[3]
    t22 = f21 * be_n[3] + f22 * be_n[1]
    b11 = t11 * f11 + t12 * f12
    b22 = t21 * f21 + t22 * f22
    b12 = t11 * f21 + t12 * f22
    b33 = be_n[2]
    half_difference = 0.5 * (b11 - b22)
    # |be - mean I| ~ 1: no overflow or underflow, so no need for the slower math.hypot
    radius = math.sqrt(half_difference * half_difference + b12 * b12)
    mean = 0.5 * (b11 + b22)
    x1 = mean + radius
    x2 = mean - radius
    # n1 = (cos t, sin t) with cos 2t = half_difference / radius, sin 2t = b12 / radius;
    # a repeated in-plane eigenvalue (radius = 0) takes the coordinate axes.
    cos_2t = 1.0
    sin_2t = 0.0
    if radius > 0.0:
        inverse_radius = 1.0 / radius
        cos_2t = half_difference * inverse_radius
        sin_2t = b12 * inverse_radius
    cc = 0.5 * (1.0 + cos_2t)
    ss = 0.5 * (1.0 - cos_2t)
    cs = 0.5 * sin_2t
    (
        _,
        dev1,
        dev2,
        _,
        dev_norm,
        q_trial,
        jacobian,
        dgamma,
        plastic,
        scale,
        y1,
        y2,
        y3,
        tau1,
        tau2,
        tau3,
    ) = principal_return(params, shear, bulk, x1, x2, b33, ebar_n, dt)
    if plastic:
        be[0] = y1 * cc + y2 * ss
        be[1] = y1 * ss + y2 * cc
        be[2] = y3
        be[3] = (y1 - y2) * cs
    else:
        be[0] = b11
        be[1] = b22
        be[2] = b33
        be[3] = b12
    inverse_jacobian = 1.0 / jacobian
    sigma[0] = (tau1 * cc + tau2 * ss) * inverse_jacobian
    sigma[1] = (tau1 * ss + tau2 * cc) * inverse_jacobian
    sigma[2] = tau3 * inverse_jacobian
    sigma[3] = (tau1 - tau2) * cs * inverse_jacobian
    if tangent:
        three_g_plus_jh = 0.0
        n1 = 0.0
        n2 = 0.0
        if plastic:
            three_g_plus_jh = hardening_denominator(params, shear, jacobian, ebar_n, dgamma, dt)
            n1 = dev1 / dev_norm
            n2 = dev2 / dev_norm
        principal = principal_modulus(shear, bulk, plastic, scale, q_trial, three_g_plus_jh, n1, n2)
        shear_term = 2.0 * shear * scale * half_log_difference_quotient(x1, x2)
        # cos t >= 0 (t in [-pi/2, pi/2]); take the root of the larger of cc, ss for accuracy.
        if cos_2t >= 0.0:
            cos_t = math.sqrt(cc)
            sin_t = cs / cos_t
        else:
            sin_t = math.copysign(math.sqrt(ss), sin_2t)
            cos_t = cs / sin_t
        fill_spatial_tangent(
            a, principal, shear_term, x1, x2, cos_t, sin_t, jacobian, sigma[0], sigma[1], sigma[3]
        )
    return ebar_n + dgamma


@njit(cache=True)
def update_points(params, f, be_n, ebar_n, dt, tangent, sigma, be, ebar, a):
    """Apply ``update_point`` to n points sharing one law.

    Parameters
    ----------
    params : (9,) float64
        Packed law.
    f : (n, 2, 2) float64
        Incremental deformation gradients.
    be_n : (n, 4) float64
        Elastic left Cauchy-Green tensors at t_n.
    ebar_n : (n,) float64
        Equivalent plastic strains at t_n.
    dt : float
        Time increment in s, > 0.
    tangent : bool
        Fill ``a``; when False ``a`` is not touched and may have shape (0, 4, 4).
    sigma, be : (n, 4) float64
        Outputs: Cauchy stress (MPa) and elastic left Cauchy-Green tensor at t_n+1.
    ebar : (n,) float64
        Output: equivalent plastic strain at t_n+1.
    a : (n, 4, 4) float64
        Output when ``tangent``: spatial tangent moduli (MPa).
    """
    unused = np.empty((4, 4))
    for point in range(f.shape[0]):
        if tangent:
            ebar[point] = update_point(
                params,
                f[point],
                be_n[point],
                ebar_n[point],
                dt,
                True,
                sigma[point],
                be[point],
                a[point],
            )
        else:
            ebar[point] = update_point(
                params,
                f[point],
                be_n[point],
                ebar_n[point],
                dt,
                False,
                sigma[point],
                be[point],
                unused,
            )


# (i, j) of the symmetric 3D vectors [11, 22, 33, 12, 23, 13] (stress, be)
_SYMMETRIC_FIRST = (0, 1, 2, 0, 1, 0)
_SYMMETRIC_SECOND = (0, 1, 2, 1, 2, 2)


@njit(cache=True)
def update_point_solid(params, f, be_n, ebar_n, dt, tangent, sigma, be, a):
    """Stress update of one 3D point over one increment, the return of :func:`update_point`.

    Same equations as the plane-strain :func:`update_point` (the principal return
    :func:`principal_return` and the principal modulus of ``mpfem.material.tangent`` are shared);
    only the trial tensor be_trial = f be_n f^T (full 3 x 3), its spectral decomposition
    (``numpy.linalg.eigh``) and the reconstruction be = sum_a y_a n_a n_a,
    sigma = sum_a tau_a n_a n_a / J differ.

    Parameters
    ----------
    params : (9,) float64
        Packed law (``mpfem.material.flow_stress``).
    f : (3, 3) float64
        Incremental deformation gradient from t_n to t_n+1, det f > 0.
    be_n : (6,) float64
        Elastic left Cauchy-Green tensor at t_n, [b11, b22, b33, b12, b23, b13].
    ebar_n : float
        Equivalent plastic strain at t_n.
    dt : float
        Time increment in s, > 0.
    tangent : bool
        Fill ``a`` with the consistent spatial tangent; ``a`` is not touched when False.
    sigma : (6,) float64
        Output: Cauchy stress [s11, s22, s33, s12, s23, s13] in MPa.
    be : (6,) float64
        Output: elastic left Cauchy-Green tensor at t_n+1, same order.
    a : (9, 9) float64
        Output when ``tangent``: spatial tangent modulus in MPa, a_ijkl =
        (1/J) (d tau_ij / d F_km) F_lm - sigma_il delta_jk, component order
        [11, 22, 33, 12, 21, 23, 32, 13, 31] for ij and kl.

    Returns
    -------
    float
        Equivalent plastic strain at t_n+1.
    """
    shear = params[YOUNGS_MODULUS] / (2.0 * (1.0 + params[POISSON_RATIO]))
    bulk = params[YOUNGS_MODULUS] / (3.0 * (1.0 - 2.0 * params[POISSON_RATIO]))
    b_n = np.empty((3, 3))
    for c in range(6):
        i = _SYMMETRIC_FIRST[c]
        j = _SYMMETRIC_SECOND[c]
        b_n[i, j] = be_n[c]
        b_n[j, i] = be_n[c]
    t = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                t[i, j] += f[i, k] * b_n[k, j]
    trial = np.zeros((3, 3))
    for i in range(3):
        for j in range(i, 3):
            value = 0.0
            for k in range(3):
                value += t[i, k] * f[j, k]
            trial[i, j] = value
            trial[j, i] = value
    x, vectors = np.linalg.eigh(trial)
    (
        _,
        dev1,
        dev2,
        dev3,
        dev_norm,
        q_trial,
        jacobian,
        dgamma,
        plastic,
        scale,
        y1,
        y2,
        y3,
        tau1,
        tau2,
        tau3,
    ) = principal_return(params, shear, bulk, x[0], x[1], x[2], ebar_n, dt)
    inverse_jacobian = 1.0 / jacobian
    for c in range(6):
        i = _SYMMETRIC_FIRST[c]
        j = _SYMMETRIC_SECOND[c]
        p1 = vectors[i, 0] * vectors[j, 0]
        p2 = vectors[i, 1] * vectors[j, 1]
        p3 = vectors[i, 2] * vectors[j, 2]
        if plastic:
            be[c] = y1 * p1 + y2 * p2 + y3 * p3
        else:
            be[c] = trial[i, j]
        sigma[c] = (tau1 * p1 + tau2 * p2 + tau3 * p3) * inverse_jacobian
    if tangent:
        three_g_plus_jh = 0.0
        n = np.zeros(3)
        if plastic:
            three_g_plus_jh = hardening_denominator(params, shear, jacobian, ebar_n, dgamma, dt)
            n[0] = dev1 / dev_norm
            n[1] = dev2 / dev_norm
            n[2] = dev3 / dev_norm
        d = np.empty((3, 3))
        principal_modulus_solid(shear, bulk, plastic, scale, q_trial, three_g_plus_jh, n, d)
        fill_spatial_tangent_solid(a, d, x, vectors, 2.0 * shear * scale, jacobian, sigma)
    return ebar_n + dgamma


@njit(cache=True)
def update_points_solid(params, f, be_n, ebar_n, dt, tangent, sigma, be, ebar, a):
    """Apply :func:`update_point_solid` to n points sharing one law.

    f (n, 3, 3), be_n (n, 6), ebar_n (n,); outputs sigma, be (n, 6), ebar (n,) and, when
    ``tangent``, a (n, 9, 9) (may have shape (0, 9, 9) otherwise). Units as the point update.
    """
    unused = np.empty((9, 9))
    for point in range(f.shape[0]):
        target = a[point] if tangent else unused
        ebar[point] = update_point_solid(
            params,
            f[point],
            be_n[point],
            ebar_n[point],
            dt,
            tangent,
            sigma[point],
            be[point],
            target,
        )
