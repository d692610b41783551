"""Packed flow-stress laws for the numba kernels: parameter layout, flow stress and its slopes.

Packed parameter vector ``params`` (float64, shape (9,)), written by ``law.pack()``::

    index   0       1        2    3         4    5      6    7         8
            law_id  E (MPa)  nu   p0        p1   p2     p3   p4        p5
    law_id 0  perfectly plastic  p0 = sigma_y0
    law_id 1  linear hardening   p0 = sigma_y0, p1 = H                      (MPa)
    law_id 2  power law          p0 = C, p1 = n, p2 = eps0, p3 = D, p4 = k
              sigma_y = C (eps0 + ebar)^n + D ebardot^k
    law_id 3  Johnson-Cook       p0 = A, p1 = B, p2 = n, p3 = C, p4 = ebardot0
              sigma_y = (A + B ebar^n)(1 + C ln(max(ebardot, ebardot0) / ebardot0))
    unused entries are 0.

Read the fields by name: the index constants ``LAW_ID``, ``YOUNGS_MODULUS``, ``POISSON_RATIO``,
``FIRST_LAW_PARAMETER`` (kernels: ``params[YOUNGS_MODULUS]``), or the accessors
:func:`youngs_modulus`, :func:`poisson_ratio`, :func:`shear_modulus`, :func:`bulk_modulus`,
:func:`p_wave_modulus`, which take one packed vector (9,) or a stack (..., 9) and return a float
or an array (...,).
"""

import math

import numpy as np
from numba import njit

LAW_PERFECTLY_PLASTIC = 0
LAW_LINEAR_HARDENING = 1
LAW_POWER = 2
LAW_JOHNSON_COOK = 3
PARAMETER_COUNT = 9

# field indices of the packed vector
LAW_ID = 0
YOUNGS_MODULUS = 1
POISSON_RATIO = 2
FIRST_LAW_PARAMETER = 3


def _packed(params: np.ndarray) -> np.ndarray:
    params = np.asarray(params, dtype=np.float64)
    if params.ndim == 0 or params.shape[-1] != PARAMETER_COUNT:
        raise ValueError(
            f"packed material parameters must have shape (..., {PARAMETER_COUNT}), "
            f"got {params.shape}"
        )
    return params


def youngs_modulus(params: np.ndarray) -> np.ndarray:
    """Young's modulus E (MPa) of packed parameters (9,) or (..., 9): float array (...,)."""
    return _packed(params)[..., YOUNGS_MODULUS]


def poisson_ratio(params: np.ndarray) -> np.ndarray:
    """Poisson's ratio nu (dimensionless) of packed parameters (9,) or (..., 9)."""
    return _packed(params)[..., POISSON_RATIO]


def shear_modulus(params: np.ndarray) -> np.ndarray:
    """G = E / (2 (1 + nu)) in MPa of packed parameters (9,) or (..., 9) (the kernels' order)."""
    params = _packed(params)
    return params[..., YOUNGS_MODULUS] / (2.0 * (1.0 + params[..., POISSON_RATIO]))


def bulk_modulus(params: np.ndarray) -> np.ndarray:
    """K = E / (3 (1 - 2 nu)) in MPa of packed parameters (9,) or (..., 9) (the kernels' order)."""
    params = _packed(params)
    return params[..., YOUNGS_MODULUS] / (3.0 * (1.0 - 2.0 * params[..., POISSON_RATIO]))


def p_wave_modulus(params: np.ndarray) -> np.ndarray:
    """P-wave (constrained) modulus lambda + 2 mu = E (1 - nu) / ((1 + nu)(1 - 2 nu)), MPa.

    Of packed parameters (9,) or (..., 9). The modulus of uniaxial strain, the same in plane
    strain and in 3D; the explicit solvers' wave speed is sqrt(M / rho). Evaluated as
    ``E * (1 - nu) / ((1 + nu) * (1 - 2 nu))`` in that order, the order of the time-step code.
    """
    params = _packed(params)
    young, poisson = params[..., YOUNGS_MODULUS], params[..., POISSON_RATIO]
    return young * (1.0 - poisson) / ((1.0 + poisson) * (1.0 - 2.0 * poisson))


@njit(cache=True)
def slope_of_power_at_zero(coefficient, exponent):
    """d/dx (coefficient x^exponent) at x = 0 (infinite for 0 < exponent < 1)."""
    if exponent == 0.0:
        return 0.0
    if exponent < 1.0:
        return math.inf
    if exponent == 1.0:
        return coefficient
    return 0.0


@njit(cache=True)
def johnson_cook_strain_part(params, ebar):
    """(A + B ebar^n, d/d ebar) of Johnson-Cook in MPa; one power, slope = n B ebar^n / ebar."""
    hardening = params[4]
    exponent = params[5]
    if ebar > 0.0:
        power = hardening * ebar**exponent
        return params[3] + power, exponent * power / ebar
    return params[3] + (hardening if exponent == 0.0 else 0.0), slope_of_power_at_zero(
        hardening, exponent
    )


@njit(cache=True)
def flow_stress_and_slopes(params, ebar, ebardot):
    """Return (sigma_y, d sigma_y / d ebar, d sigma_y / d ebardot) in MPa, MPa, MPa s."""
    law = int(params[0])
    if law == LAW_PERFECTLY_PLASTIC:
        return params[3], 0.0, 0.0
    if law == LAW_LINEAR_HARDENING:
        return params[3] + params[4] * ebar, params[4], 0.0
    if law == LAW_POWER:
        base = params[5] + ebar
        strain_part = params[3] * base ** params[4]
        slope = params[4] * strain_part / base
        coefficient = params[6]
        exponent = params[7]
        if coefficient == 0.0:
            return strain_part, slope, 0.0
        if ebardot > 0.0:
            rate_part = coefficient * ebardot**exponent
            return strain_part + rate_part, slope, exponent * rate_part / ebardot
        return strain_part, slope, slope_of_power_at_zero(coefficient, exponent)
    strain_part, slope = johnson_cook_strain_part(params, ebar)
    reference_rate = params[7]
    if ebardot > reference_rate:
        factor = 1.0 + params[6] * math.log(ebardot / reference_rate)
        return strain_part * factor, slope * factor, strain_part * params[6] / ebardot
    return strain_part, slope, 0.0


@njit(cache=True)
def flow_stress_kernel(params, ebar, ebardot):
    """Flow stress and its hardening slope.

    Parameters
    ----------
    params : (9,) float64
        Packed law (layout in the module docstring).
    ebar : float
        Equivalent plastic strain, >= 0.
    ebardot : float
        Equivalent plastic strain rate in 1/s, >= 0.

    Returns
    -------
    sigma_y : float
        Flow stress in MPa.
    dsigma_y_debar : float
        d sigma_y / d ebar at fixed ebardot, MPa (infinite at ebar = 0 for JC with 0 < n < 1).
    """
    stress, slope, _ = flow_stress_and_slopes(params, ebar, ebardot)
    return stress, slope
