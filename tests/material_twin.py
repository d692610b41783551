"""Slow NumPy twins of mpfem.material.kernels.update_point and update_point_solid (tests only).

Independent of the kernel: full 3x3 tensors, numpy.linalg.eigh for the logarithm,
scipy.linalg.expm for the exponential and scipy.optimize.brentq for the plastic multiplier of the
Cauchy yield condition q(tau) = J sigma_y, J = sqrt(det be_trial); the flow stress comes from the
laws' NumPy ``flow_stress``. The tangent is obtained by central
finite differences of this twin.
"""

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from mpfem.material.kernels import YIELD_TOLERANCE

# Tangent component order [11, 22, 12, 21].
COMPONENT_INDICES = ((0, 0), (1, 1), (0, 1), (1, 0))


def to_tensor(vector):
    """[v11, v22, v33, v12] -> symmetric 3x3."""
    v11, v22, v33, v12 = vector
    return np.array([[v11, v12, 0.0], [v12, v22, 0.0], [0.0, 0.0, v33]])


def to_vector(tensor):
    """Symmetric 3x3 -> [t11, t22, t33, t12]."""
    return np.array([tensor[0, 0], tensor[1, 1], tensor[2, 2], 0.5 * (tensor[0, 1] + tensor[1, 0])])


# 3D tangent component order [11, 22, 33, 12, 21, 23, 32, 13, 31]
SOLID_COMPONENT_INDICES = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 0), (1, 2), (2, 1), (0, 2), (2, 0))


def to_tensor_solid(vector):
    """[v11, v22, v33, v12, v23, v13] -> symmetric 3x3."""
    v11, v22, v33, v12, v23, v13 = vector
    return np.array([[v11, v12, v13], [v12, v22, v23], [v13, v23, v33]])


def to_vector_solid(tensor):
    """Symmetric 3x3 -> [t11, t22, t33, t12, t23, t13] (off-diagonals averaged)."""
    t = 0.5 * (tensor + tensor.T)
    return np.array([t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[1, 2], t[0, 2]])


def update_point_twin(law, f, be_n, ebar_n, dt):
    """Return (sigma (4,), be (4,), ebar, kirchhoff (3, 3)) after one increment f (2, 2)."""
    f3 = np.eye(3)
    f3[:2, :2] = f
    kirchhoff, be_new, ebar, jacobian = _tensor_update_twin(law, f3, to_tensor(be_n), ebar_n, dt)
    return to_vector(kirchhoff / jacobian), to_vector(be_new), ebar, kirchhoff


def update_point_solid_twin(law, f, be_n, ebar_n, dt):
    """Return (sigma (6,), be (6,), ebar, kirchhoff (3, 3)) after one 3D increment f (3, 3)."""
    kirchhoff, be_new, ebar, jacobian = _tensor_update_twin(
        law, np.asarray(f), to_tensor_solid(be_n), ebar_n, dt
    )
    return to_vector_solid(kirchhoff / jacobian), to_vector_solid(be_new), ebar, kirchhoff


def _tensor_update_twin(law, f3, be_n_tensor, ebar_n, dt):
    """(tau, be, ebar, J) after one increment f3 (3, 3) from be_n (3, 3), all 3x3 tensors."""
    shear, bulk = law.shear_modulus, law.bulk_modulus
    be_trial = f3 @ be_n_tensor @ f3.T
    values, vectors = np.linalg.eigh(be_trial)
    eps = 0.5 * vectors @ np.diag(np.log(values)) @ vectors.T
    volumetric = np.trace(eps)
    deviator = 2.0 * shear * (eps - volumetric / 3.0 * np.eye(3))
    q_trial = np.sqrt(1.5 * np.sum(deviator * deviator))
    jacobian = np.sqrt(np.linalg.det(be_trial))
    yield_n = float(law.flow_stress(ebar_n, 0.0))
    dgamma = 0.0
    if q_trial > jacobian * yield_n * (1.0 + YIELD_TOLERANCE):

        def residual(x):
            flow = float(law.flow_stress(ebar_n + x, x / dt))
            return q_trial - 3.0 * shear * x - jacobian * flow

        upper = (q_trial - jacobian * yield_n) / (3.0 * shear)
        if residual(upper) >= 0.0:  # no hardening: the bracket end is the root
            dgamma = upper
        else:
            dgamma = brentq(
                residual, 0.0, upper, xtol=1e-300, rtol=4.0 * np.finfo(float).eps, maxiter=500
            )
    if dgamma > 0.0:
        deviator *= 1.0 - 3.0 * shear * dgamma / q_trial
    eps_new = deviator / (2.0 * shear) + volumetric / 3.0 * np.eye(3)
    be_new = expm(2.0 * eps_new)
    kirchhoff = deviator + bulk * volumetric * np.eye(3)
    return kirchhoff, be_new, ebar_n + dgamma, jacobian


def kirchhoff_derivative(update, f, step):
    """Central differences d tau_ij / d eps for f -> (I + eps E_kl) f, shape (4, 4).

    ``update(f)`` returns the 3x3 Kirchhoff stress; rows and columns are [11, 22, 12, 21].
    """
    derivative = np.empty((4, 4))
    for column, (k, m) in enumerate(COMPONENT_INDICES):
        perturbation = np.zeros((2, 2))
        perturbation[k, m] = step
        plus = update((np.eye(2) + perturbation) @ f)
        minus = update((np.eye(2) - perturbation) @ f)
        for row, (i, j) in enumerate(COMPONENT_INDICES):
            derivative[row, column] = (plus[i, j] - minus[i, j]) / (2.0 * step)
    return derivative


def geometric_term(sigma):
    """sigma_il delta_jk in the order [11, 22, 12, 21] for sigma = [s11, s22, s33, s12]."""
    tensor = to_tensor(sigma)
    term = np.zeros((4, 4))
    for row, (i, j) in enumerate(COMPONENT_INDICES):
        for column, (k, m) in enumerate(COMPONENT_INDICES):
            term[row, column] = tensor[i, m] * (j == k)
    return term


def kirchhoff_derivative_solid(update, f, step):
    """Central differences d tau_ij / d eps for f -> (I + eps E_kl) f (3D), shape (9, 9).

    ``update(f)`` returns the 3x3 Kirchhoff stress; order [11, 22, 33, 12, 21, 23, 32, 13, 31].
    """
    derivative = np.empty((9, 9))
    for column, (k, m) in enumerate(SOLID_COMPONENT_INDICES):
        perturbation = np.zeros((3, 3))
        perturbation[k, m] = step
        plus = update((np.eye(3) + perturbation) @ f)
        minus = update((np.eye(3) - perturbation) @ f)
        for row, (i, j) in enumerate(SOLID_COMPONENT_INDICES):
            derivative[row, column] = (plus[i, j] - minus[i, j]) / (2.0 * step)
    return derivative


def geometric_term_solid(sigma):
    """sigma_il delta_jk (9, 9) in the 3D order for sigma = [s11, s22, s33, s12, s23, s13]."""
    tensor = to_tensor_solid(sigma)
    term = np.zeros((9, 9))
    for row, (i, j) in enumerate(SOLID_COMPONENT_INDICES):
        for column, (k, m) in enumerate(SOLID_COMPONENT_INDICES):
            term[row, column] = tensor[i, m] * (j == k)
    return term
