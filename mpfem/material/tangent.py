"""Consistent tangent of the finite-strain von Mises update (Cauchy yield condition).

Principal algorithmic modulus D_ab = d tau_a / d eps_b (eps_b the trial logarithmic strains,
tau_a the principal Kirchhoff stresses, G shear and K bulk modulus, s = 1 - 3 G dgamma / q the
radial scale factor, N = dev tau_trial / |dev tau_trial|, 1 = (1, 1, 1),
I_dev = I - (1/3) 1 (x) 1, H = d sigma_y / d ebar + (d sigma_y / d ebardot) / dt at t_n+1)::

    elastic:  D = K 1 (x) 1 + 2 G I_dev
    plastic:  D = K 1 (x) 1 + 2 G s I_dev + (2 G (1 - s) - 6 G^2 / (3 G + J H)) N (x) N
                + sqrt(6) G J sigma_y / (3 G + J H) N (x) 1

Derivation: dev tau = dev tau_trial - sqrt(6) G dgamma N, and dgamma follows from
r = q(eps) - 3 G dgamma - J(eps) sigma_y = 0 with dq / d eps = sqrt(3/2) 2 G N and
dJ / d eps = J 1 (J = exp(tr eps)), so d dgamma / d eps = (sqrt(3/2) 2 G N - J sigma_y 1) /
(3 G + J H). The first three terms are the classical symmetric von Mises modulus (de Souza Neto,
Peric & Owen ch. 7) with H replaced by J H; the last one, from the volumetric strain entering the
return through J, is non-symmetric. Plane strain uses the in-plane block (a, b = 1, 2), 3D the
full 3 x 3 (:func:`principal_modulus_solid`); both from :func:`modulus_coefficients`.
"""

import math

import numpy as np
from numba import njit

from mpfem.material.flow_stress import flow_stress_and_slopes

# (i, j) of the plane-strain tangent components [11, 22, 12, 21].
_FIRST_INDEX = (0, 1, 0, 1)
_SECOND_INDEX = (0, 1, 1, 0)
# (i, j) of the 3D tangent components [11, 22, 33, 12, 21, 23, 32, 13, 31].
SOLID_FIRST_INDEX = (0, 1, 2, 0, 1, 1, 2, 0, 2)
SOLID_SECOND_INDEX = (0, 1, 2, 1, 0, 2, 1, 2, 0)


@njit(cache=True, inline="always")
def hardening_denominator(params, shear, jacobian, ebar_n, dgamma, dt):
    """3 G + J H (MPa) at the end of a plastic step, H = d sigma_y / d ebar + (d sigma_y /
    d ebardot) / dt at (ebar_n + dgamma, dgamma / dt)."""
    _, strain_slope, rate_slope = flow_stress_and_slopes(params, ebar_n + dgamma, dgamma / dt)
    return 3.0 * shear + jacobian * (strain_slope + rate_slope / dt)


@njit(cache=True, inline="always")
def modulus_coefficients(shear, bulk, plastic, scale, q_trial, three_g_plus_jh):
    """(lambda_s, lambda_s + 2 G s, radial, coupling) of D_ab (module docstring), MPa.

    D_ab = lambda_s + 2 G s delta_ab + (radial N_b + coupling) N_a with lambda_s = K - 2 G s / 3;
    radial = 2 G (1 - s) - 6 G^2 / (3 G + J H) and coupling = sqrt(6) G J sigma_y / (3 G + J H),
    J sigma_y = s q_trial, both 0 for an elastic step. Shared by plane strain and 3D.
    """
    lame = bulk - 2.0 * shear * scale / 3.0
    diagonal = lame + 2.0 * shear * scale
    radial = 0.0
    coupling = 0.0
    if plastic:
        radial = 2.0 * shear * (1.0 - scale) - 6.0 * shear * shear / three_g_plus_jh
        coupling = math.sqrt(6.0) * shear * scale * q_trial / three_g_plus_jh
    return lame, diagonal, radial, coupling


@njit(cache=True, inline="always")
def modulus_entry(base, plastic, radial, coupling, n_row, n_column):
    """D_ab = base + (radial N_b + coupling) N_a (base: lambda_s or lambda_s + 2 G s), MPa."""
    if plastic:
        return base + (radial * n_column + coupling) * n_row
    return base


@njit(cache=True)
def principal_modulus(shear, bulk, plastic, scale, q_trial, three_g_plus_jh, n1, n2):
    """In-plane block (D11, D12, D21, D22) of the principal modulus (module docstring), MPa.

    ``scale`` is s, ``q_trial`` the trial von Mises Kirchhoff stress (MPa), ``three_g_plus_jh``
    3 G + J H (MPa, read only when ``plastic``) and (n1, n2) the in-plane components of N; the
    coupling term uses J sigma_y = s q_trial (the return ends on the yield surface).
    """
    lame, diagonal, radial, coupling = modulus_coefficients(
        shear, bulk, plastic, scale, q_trial, three_g_plus_jh
    )
    d11 = modulus_entry(diagonal, plastic, radial, coupling, n1, n1)
    d12 = modulus_entry(lame, plastic, radial, coupling, n1, n2)
    d21 = modulus_entry(lame, plastic, radial, coupling, n2, n1)
    d22 = modulus_entry(diagonal, plastic, radial, coupling, n2, n2)
    return d11, d12, d21, d22


@njit(cache=True)
def principal_modulus_solid(shear, bulk, plastic, scale, q_trial, three_g_plus_jh, n, d):
    """Fill d (3, 3) with the full principal modulus D_ab (module docstring), MPa.

    Arguments as :func:`principal_modulus`, with ``n`` (3,) the principal components of N.
    """
    lame, diagonal, radial, coupling = modulus_coefficients(
        shear, bulk, plastic, scale, q_trial, three_g_plus_jh
    )
    for row in range(3):
        for column in range(3):
            base = diagonal if row == column else lame
            d[row, column] = modulus_entry(base, plastic, radial, coupling, n[row], n[column])


@njit(cache=True)
def half_log_difference_quotient(x1, x2):
    """(0.5 ln x1 - 0.5 ln x2) / (x1 - x2) for x1 >= x2 > 0, exact in the limit x1 -> x2."""
    ratio = (x1 - x2) / x2
    if ratio < 1e-5:
        log_ratio_over_ratio = 1.0 - ratio * (0.5 - ratio * (1.0 / 3.0 - 0.25 * ratio))
    else:
        log_ratio_over_ratio = math.log1p(ratio) / ratio
    return 0.5 * log_ratio_over_ratio / x2


@njit(cache=True)
def fill_spatial_tangent(a, principal, shear_term, x1, x2, cos_t, sin_t, jacobian, s11, s22, s12):
    """Fill a (4, 4) with a_ijkl = (1/J) (d tau_ij / d F_km) F_lm - sigma_il delta_jk.

    The perturbation f -> (I + E_kl) f is rotated into the eigenbasis of be_trial
    (n1 = (cos_t, sin_t), n2 = (-sin_t, cos_t)): W_ab = n_a,k n_b,l. There the principal Kirchhoff
    stresses change by D_ab W_bb (D = principal algorithmic modulus d tau_a / d eps_b, in-plane
    block ``principal`` = (D11, D12, D21, D22)) and the shear component by
    (tau1 - tau2) / (x1 - x2) (x2 W12 + x1 W21) = shear_term (x2 W12 + x1 W21), which stays
    finite at x1 = x2. This is (1/2) D : L : B of de Souza Neto et al. ch. 14 written out in the
    eigenbasis; the last term is the geometric stress term.
    """
    d11, d12, d21, d22 = principal
    cc = cos_t * cos_t
    ss = sin_t * sin_t
    cs = cos_t * sin_t
    n1 = (cos_t, sin_t)
    n2 = (-sin_t, cos_t)
    for column in range(4):
        k = _FIRST_INDEX[column]
        m = _SECOND_INDEX[column]
        w11 = n1[k] * n1[m]
        w22 = n2[k] * n2[m]
        p11 = d11 * w11 + d12 * w22
        p22 = d21 * w11 + d22 * w22
        p12 = shear_term * (x2 * n1[k] * n2[m] + x1 * n2[k] * n1[m])
        t12 = (cs * (p11 - p22) + (cc - ss) * p12) / jacobian
        a[0, column] = (cc * p11 + ss * p22 - 2.0 * cs * p12) / jacobian
        a[1, column] = (ss * p11 + cc * p22 + 2.0 * cs * p12) / jacobian
        a[2, column] = t12
        a[3, column] = t12
        for row in range(4):
            i = _FIRST_INDEX[row]
            if _SECOND_INDEX[row] == k:
                if i != m:
                    a[row, column] -= s12
                elif i == 0:
                    a[row, column] -= s11
                else:
                    a[row, column] -= s22


@njit(cache=True)
def fill_spatial_tangent_solid(a, d, x, vectors, scale_2g, jacobian, sigma):
    """Fill a (9, 9) with a_ijkl = (1/J) (d tau_ij / d F_km) F_lm - sigma_il delta_jk (3D).

    Component order [11, 22, 33, 12, 21, 23, 32, 13, 31] for ij and kl. ``d`` (3, 3) is the
    principal modulus, ``x`` (3,) the eigenvalues of be_trial and ``vectors`` (3, 3) its
    eigenvectors (column a = n_a), ``scale_2g`` = 2 G s, ``sigma`` (6,) the Cauchy stress
    [s11, s22, s33, s12, s23, s13] (MPa). The perturbation f -> (I + E_kl) f gives, in the
    eigenbasis, W_ab = n_a,k n_b,l; the principal Kirchhoff stresses change by D_ab W_bb and the
    off-diagonal components by (tau_a - tau_b) / (x_a - x_b) (x_b W_ab + x_a W_ba), with
    (tau_a - tau_b) / (x_a - x_b) = 2 G s (0.5 ln x_a - 0.5 ln x_b) / (x_a - x_b), finite at
    x_a = x_b (:func:`half_log_difference_quotient`). The plane-strain
    :func:`fill_spatial_tangent` is the same construction for one in-plane pair.
    """
    quotient = np.empty((3, 3))
    for p in range(3):
        for r in range(p + 1, 3):
            high = max(x[p], x[r])
            low = min(x[p], x[r])
            value = scale_2g * half_log_difference_quotient(high, low)
            quotient[p, r] = value
            quotient[r, p] = value
    stress = np.empty((3, 3))
    stress[0, 0] = sigma[0]
    stress[1, 1] = sigma[1]
    stress[2, 2] = sigma[2]
    stress[0, 1] = stress[1, 0] = sigma[3]
    stress[1, 2] = stress[2, 1] = sigma[4]
    stress[0, 2] = stress[2, 0] = sigma[5]
    w = np.empty((3, 3))
    p_matrix = np.empty((3, 3))
    t = np.empty((3, 3))
    inverse_jacobian = 1.0 / jacobian
    for column in range(9):
        k = SOLID_FIRST_INDEX[column]
        m = SOLID_SECOND_INDEX[column]
        for p in range(3):
            for r in range(3):
                w[p, r] = vectors[k, p] * vectors[m, r]
        for p in range(3):
            value = 0.0
            for r in range(3):
                value += d[p, r] * w[r, r]
            p_matrix[p, p] = value
            for r in range(p + 1, 3):
                value = quotient[p, r] * (x[r] * w[p, r] + x[p] * w[r, p])
                p_matrix[p, r] = value
                p_matrix[r, p] = value
        # t = V P V^T
        for i in range(3):
            for j in range(3):
                value = 0.0
                for p in range(3):
                    for r in range(3):
                        value += vectors[i, p] * p_matrix[p, r] * vectors[j, r]
                t[i, j] = value
        for row in range(9):
            i = SOLID_FIRST_INDEX[row]
            j = SOLID_SECOND_INDEX[row]
            value = t[i, j] * inverse_jacobian
            if j == k:
                value -= stress[i, m]
            a[row, column] = value
