"""Radial return of von Mises plasticity with the yield condition on the Cauchy stress.

With G the shear modulus, J = sqrt(det be_trial) (unchanged by the isochoric return), q the von
Mises norm of the trial Kirchhoff stress and dgamma = ebar_n+1 - ebar_n, the return solves::

    r(dgamma) = q - 3 G dgamma - J sigma_y(ebar_n + dgamma, dgamma / dt) = 0

so that the returned Cauchy stress sigma = tau / J has von Mises norm sigma_y. Since sigma_y never
decreases with ebar or ebardot, -r' >= 3 G: the root is unique and lies in (0, x_hi],
x_hi = (q - J sigma_y(ebar_n, 0)) / (3 G).

Solver (closed form for the perfectly plastic and linear laws, else safeguarded Halley):

- x_hi is lowered, for rate-dependent laws, to the root of the rate term alone (the rate factor
  of Johnson-Cook, D (dgamma / dt)^k of the power law), also an upper bound;
- first iterate: the root of the linearised rate-independent residual,
  o / (3 G + J sigma_y'(ebar_n)) with o = q - J sigma_y(ebar_n, 0), or x_hi if smaller;
- Halley iterations on u = ln dgamma: g(u) = r(e^u) is concave and its derivative ratios are
  bounded, |g''/g'| <= K and |g'''/g'| <= K^2 with K = max(1, k, 2 n); the log-rate term of
  Johnson-Cook is linear in u, so no logarithm is evaluated per iteration. The Halley factor
  1 / (1 - g g'' / (2 g'^2)) on the Newton step is capped at 2 (iterates far above the root);
- a bracket [lower, upper] from the residual signs: an iterate outside it is replaced by the
  bracket midpoint;
- stop: once a step is below STEP_TOLERANCE / K it is applied and the loop ends (cubic
  convergence leaves a relative error below K^2 (STEP_TOLERANCE / K)^3 <= 1e-15). Near the
  Johnson-Cook kink (dgamma / dt = ebardot0), where g' jumps, the loop goes on until the step is
  below 1e-15;
- powers: (b + x)^n = b^n (1 + x / b)^n and x / (b + x) by their series when x / b <= 1e-3
  (remainders below 1e-18), reusing b^n from the yield check, so that a small (explicit)
  increment evaluates no power and no division in the loop but the one of the Halley step.
"""

import math

from numba import njit

from mpfem.material.flow_stress import (
    LAW_JOHNSON_COOK,
    LAW_LINEAR_HARDENING,
    LAW_PERFECTLY_PLASTIC,
)

STEP_TOLERANCE = 1e-5
_FINAL_TOLERANCE = 1e-15
_SERIES_LIMIT = 1e-3
_MAX_ITERATIONS = 100
# exp() argument bound for the rate-term roots (no overflow to inf, no underflow to 0).
_LARGEST_EXPONENT = 700.0


@njit(cache=True)
def _power_and_share(ratio, exponent):
    """((1 + ratio)^exponent, ratio / (1 + ratio)) for ratio >= 0; series below _SERIES_LIMIT."""
    if ratio > _SERIES_LIMIT:
        return (1.0 + ratio) ** exponent, ratio / (1.0 + ratio)
    # binomial coefficients C(n, j); Estrin's scheme keeps the dependency chain short
    c1 = exponent
    c2 = c1 * (exponent - 1.0) * 0.5
    c3 = c2 * (exponent - 2.0) * (1.0 / 3.0)
    c4 = c3 * (exponent - 3.0) * 0.25
    c5 = c4 * (exponent - 4.0) * 0.2
    z = ratio
    z2 = z * z
    power = 1.0 + z * ((c1 + c2 * z) + z2 * ((c3 + c4 * z) + c5 * z2))
    alternating = 1.0 - z
    share = z * (alternating + z2 * (alternating + z2))
    return power, share


@njit(cache=True)
def exp_of_small(x):
    """exp(x), by its series for |x| <= _SERIES_LIMIT (remainder below 2e-21)."""
    if abs(x) > _SERIES_LIMIT:
        return math.exp(x)
    x2 = x * x
    return (1.0 + x) + x2 * ((0.5 + x * (1.0 / 6.0)) + x2 * ((1.0 / 24.0) + x * (1.0 / 120.0)))


@njit(cache=True)
def _flow_stress_in_log_strain(params, law, inverse_base, power_n, x, log_x, log_rate_scale):
    """sigma_y(ebar_n + x, x / dt) (MPa) and its first two derivatives with respect to u = ln x.

    Power law and Johnson-Cook only. The power term P(x) = P_n (1 + x / b)^n, b = eps0 + ebar_n
    (power law) or ebar_n (Johnson-Cook; ``inverse_base`` = 1 / b, 0 when ebar_n = 0), P_n =
    ``power_n``, has P_u = n P t and P_uu = P_u (1 + (n - 1) t), t = x / (b + x).
    ``log_rate_scale`` is ln dt (power law) or ln(dt ebardot0) (Johnson-Cook).
    """
    if law == LAW_JOHNSON_COOK:
        exponent = params[5]
        if inverse_base > 0.0:
            relative, share = _power_and_share(x * inverse_base, exponent)
            power = power_n * relative
        else:
            power = params[4] * math.exp(exponent * log_x)
            share = 1.0
        power_u = exponent * power * share
        power_uu = power_u * (1.0 + (exponent - 1.0) * share)
        strain_part = params[3] + power
        sensitivity = params[6]
        excess = log_x - log_rate_scale
        if sensitivity == 0.0 or excess <= 0.0:
            return strain_part, power_u, power_uu
        factor = 1.0 + sensitivity * excess
        return (
            strain_part * factor,
            power_u * factor + strain_part * sensitivity,
            power_uu * factor + 2.0 * power_u * sensitivity,
        )
    exponent = params[4]
    relative, share = _power_and_share(x * inverse_base, exponent)
    power = power_n * relative
    power_u = exponent * power * share
    power_uu = power_u * (1.0 + (exponent - 1.0) * share)
    coefficient = params[6]
    if coefficient == 0.0:
        return power, power_u, power_uu
    rate_exponent = params[7]
    rate_part = coefficient * math.exp(rate_exponent * (log_x - log_rate_scale))
    rate_u = rate_exponent * rate_part
    return power + rate_part, power_u + rate_u, power_uu + rate_exponent * rate_u


@njit(cache=True)
def plastic_multiplier(params, three_shear, q_trial, jacobian, ebar_n, dt, yield_n, slope_n):
    """Solve q_trial - 3 G dgamma = J sigma_y(ebar_n + dgamma, dgamma / dt) for dgamma > 0.

    Parameters
    ----------
    params : (9,) float64
        Packed law (``mpfem.material.flow_stress``).
    three_shear : float
        3 G in MPa.
    q_trial : float
        von Mises norm of the trial Kirchhoff stress in MPa, > J yield_n.
    jacobian : float
        J = sqrt(det be_trial).
    ebar_n : float
        Equivalent plastic strain at t_n.
    dt : float
        Time increment in s, > 0.
    yield_n, slope_n : float
        sigma_y(ebar_n, 0) (MPa) and d sigma_y / d ebar there (MPa, may be infinite).

    Returns
    -------
    float
        dgamma, the equivalent plastic strain increment (algorithm in the module docstring).
    """
    law = int(params[0])
    overstress = q_trial - jacobian * yield_n
    if law == LAW_PERFECTLY_PLASTIC:
        return overstress / three_shear
    if law == LAW_LINEAR_HARDENING:
        return overstress / (three_shear + jacobian * params[4])
    lower = 0.0
    upper = overstress / three_shear
    if law == LAW_JOHNSON_COOK:
        exponent = params[5]
        inverse_base = 1.0 / ebar_n if ebar_n > 0.0 else 0.0
        # B ebar_n^n from the slope n B ebar_n^n / ebar_n: yield_n - A would cancel when A >> B
        power_n = params[4]
        if ebar_n > 0.0 and exponent > 0.0:
            power_n = slope_n * ebar_n / exponent
        log_rate_scale = math.log(dt * params[7])
        curvature = max(1.0, 2.0 * exponent)
        if params[6] > 0.0:
            # root of the rate factor alone, J yield_n C ln(x / (dt ebardot0)) = overstress
            exponent_of_root = log_rate_scale + overstress / (jacobian * yield_n * params[6])
            rate_root = math.exp(min(exponent_of_root, _LARGEST_EXPONENT))
            upper = min(upper, rate_root)
    else:
        inverse_base = 1.0 / (params[5] + ebar_n)
        power_n = yield_n
        log_rate_scale = math.log(dt)
        curvature = max(1.0, params[7])
        if params[6] > 0.0:
            # root of the rate term alone, J D (x / dt)^k = overstress
            exponent_of_root = math.log(overstress / (jacobian * params[6])) / params[7]
            if exponent_of_root < -_LARGEST_EXPONENT:
                return 0.0  # dgamma < dt e^-700: zero to float64 precision
            rate_root = dt * math.exp(min(exponent_of_root, _LARGEST_EXPONENT))
            upper = min(upper, rate_root)
    x = upper
    if slope_n < math.inf:
        x = min(upper, overstress / (three_shear + jacobian * slope_n))
    tolerance = STEP_TOLERANCE / curvature
    log_x = math.log(x)
    for _ in range(_MAX_ITERATIONS):
        stress, stress_u, stress_uu = _flow_stress_in_log_strain(
            params, law, inverse_base, power_n, x, log_x, log_rate_scale
        )
        linear = three_shear * x
        residual = q_trial - linear - jacobian * stress
        if residual > 0.0:
            lower = x
        else:
            upper = x
        slope = linear + jacobian * stress_u  # -g'(u)
        # Halley: 2 g g' / (2 g'^2 - g g''), its factor on the Newton step g / g' capped at 2
        denominator = 2.0 * slope * slope + residual * (linear + jacobian * stress_uu)
        if denominator >= slope * slope:
            step = 2.0 * residual * slope / denominator
        else:
            step = 2.0 * residual / slope
        candidate = x * exp_of_small(step)
        if candidate < lower or candidate > upper or candidate == 0.0:
            candidate = 0.5 * (lower + upper)
            step = math.inf
            log_x = math.log(candidate)
        else:
            log_x += step
        x = candidate
        if upper - lower <= _FINAL_TOLERANCE * upper:
            break
        if abs(step) <= tolerance:
            if law != LAW_JOHNSON_COOK or abs(log_x - log_rate_scale) > 4.0 * tolerance:
                break
            if abs(step) <= _FINAL_TOLERANCE:
                break
    return x
