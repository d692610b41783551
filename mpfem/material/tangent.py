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
return through J, is non-symmetric. Plane strain uses the in-plane block (a, b = 1, 2).
"""

import math

from numba import njit

# (i, j) of the tangent components [11, 22, 12, 21].
_FIRST_INDEX = (0, 1, 0, 1)
_SECOND_INDEX = (0, 1, 1, 0)


@njit(cache=True)
def principal_modulus(shear, bulk, plastic, scale, q_trial, three_g_plus_jh, n1, n2):
    """In-plane block (D11, D12, D21, D22) of the principal modulus (module docstring), MPa.

    ``scale`` is s, ``q_trial`` the trial von Mises Kirchhoff stress (MPa), ``three_g_plus_jh``
    3 G + J H (MPa, read only when ``plastic``) and (n1, n2) the in-plane components of N; the
    coupling term uses J sigma_y = s q_trial (the return ends on the yield surface).
    """
    lame = bulk - 2.0 * shear * scale / 3.0
    d11 = lame + 2.0 * shear * scale
    d12 = lame
    d21 = lame
    d22 = d11
    if plastic:
        radial = 2.0 * shear * (1.0 - scale) - 6.0 * shear * shear / three_g_plus_jh
        coupling = math.sqrt(6.0) * shear * scale * q_trial / three_g_plus_jh
        d11 += (radial * n1 + coupling) * n1
        d12 += (radial * n2 + coupling) * n1
        d21 += (radial * n1 + coupling) * n2
        d22 += (radial * n2 + coupling) * n2
    return d11, d12, d21, d22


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
