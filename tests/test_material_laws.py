"""Flow-stress laws: parameter validation, closed-form flow stress, kernel vs NumPy."""

import math
from dataclasses import replace

import numpy as np
import pytest
from cu_material import CU as CU_MATERIAL

from mpfem.material import (
    JohnsonCook,
    LinearHardening,
    MaterialParameterError,
    PerfectlyPlastic,
    PowerLaw,
    flow_stress_kernel,
)
from mpfem.scene import paper_material

# The papers' laws, from their one copy (mpfem/data/materials.toml; MPa, 1/s): the Cu of
# cu-packings-2d (power law) and the Ti-6Al-4V of ti64-hvc-2d3d (Johnson-Cook).
CU = CU_MATERIAL.law
TI64 = paper_material("ti64-hvc-2d3d", "Ti64").law


def all_laws():
    """One instance of every law, the rate-dependent power law included."""
    return [
        PerfectlyPlastic(100e3, 0.3, 250.0),
        LinearHardening(100e3, 0.3, 250.0, 1500.0),
        CU,
        replace(CU, rate_coefficient=20.0, rate_exponent=0.2),
        TI64,
    ]


@pytest.mark.parametrize(
    ("law_type", "arguments", "message"),
    [
        (PerfectlyPlastic, (0.0, 0.3, 250.0), r"youngs_modulus \(E\) must satisfy E > 0"),
        (PerfectlyPlastic, (1e5, 0.5, 250.0), r"poisson_ratio \(nu\) must satisfy -1 < nu < 0.5"),
        (PerfectlyPlastic, (1e5, -1.0, 250.0), r"poisson_ratio \(nu\) must satisfy"),
        (PerfectlyPlastic, (math.nan, 0.3, 250.0), r"youngs_modulus \(E\) must be finite"),
        (PerfectlyPlastic, (1e5, 0.3, math.inf), r"yield_stress \(sigma_y0\) must be finite"),
        (PerfectlyPlastic, (1e5, 0.3, "250"), r"yield_stress \(sigma_y0\) must be a real number"),
        (PerfectlyPlastic, (1e5, 0.3, True), r"yield_stress \(sigma_y0\) must be a real number"),
        (PerfectlyPlastic, (1e5, 0.3, 0.0), r"yield_stress \(sigma_y0\) must satisfy sigma_y0 > 0"),
        (LinearHardening, (1e5, 0.3, -1.0, 10.0), r"yield_stress \(sigma_y0\) must satisfy"),
        (LinearHardening, (1e5, 0.3, 250.0, -10.0), r"hardening_modulus \(H\) must satisfy H >= 0"),
        (PowerLaw, (1e5, 0.3, 0.0, 0.2), r"strength_coefficient \(C\) must satisfy C > 0"),
        (PowerLaw, (1e5, 0.3, 448.0, 1.0), r"hardening_exponent \(n\) must satisfy 0 <= n < 1"),
        (PowerLaw, (1e5, 0.3, 448.0, -0.1), r"hardening_exponent \(n\) must satisfy 0 <= n < 1"),
        (PowerLaw, (1e5, 0.3, 448.0, 0.2, -1.0), r"rate_coefficient \(D\) must satisfy D >= 0"),
        (PowerLaw, (1e5, 0.3, 448.0, 0.2, 1.0, 0.0), r"rate_exponent \(k\) must satisfy k > 0"),
        (JohnsonCook, (1e5, 0.3, -1.0, 632.0, 0.45, 0.032, 1e-3), r"yield_stress \(A\) must"),
        (JohnsonCook, (1e5, 0.3, 870.0, -1.0, 0.45, 0.032, 1e-3), r"\(B\) must satisfy B >= 0"),
        (JohnsonCook, (1e5, 0.3, 0.0, 0.0, 0.45, 0.032, 1e-3), r"\(B\) must satisfy A \+ B > 0"),
        (JohnsonCook, (1e5, 0.3, 870.0, 632.0, -0.5, 0.032, 1e-3), r"\(n\) must satisfy n >= 0"),
        (JohnsonCook, (1e5, 0.3, 870.0, 632.0, 0.45, -0.1, 1e-3), r"\(C\) must satisfy C >= 0"),
        (JohnsonCook, (1e5, 0.3, 870.0, 632.0, 0.45, 0.032, 0.0), r"\(ebardot0\) must satisfy"),
    ],
)
def test_refused_parameters_name_the_parameter(law_type, arguments, message):
    """Each inadmissible value raises MaterialParameterError (a ValueError) naming the parameter.

    Exact message match; no tolerance.
    """
    with pytest.raises(MaterialParameterError, match=message):
        law_type(*arguments)
    assert issubclass(MaterialParameterError, ValueError)


def test_power_law_initial_yield_strain_meets_elastic_line():
    """eps0 = (C/E)^(1/(1-n)) is where the elastic line E eps meets C eps^n (MSC Marc form).

    Tolerance 1e-12 relative: one power and one division in float64.
    """
    law = CU
    eps0 = law.initial_yield_strain
    assert law.youngs_modulus * eps0 == pytest.approx(448.0 * eps0**0.126, rel=1e-12)
    assert float(law.flow_stress(0.0)) == pytest.approx(law.youngs_modulus * eps0, rel=1e-12)


def test_johnson_cook_rate_factor_and_floor():
    """JC at ebardot = 10 ebardot0 equals (A + B ebar^n)(1 + C ln 10); below ebardot0 the rate
    factor is floored at 1. Numbers evaluated by hand from the Ti-6Al-4V parameters.

    Tolerance 1e-13 relative: a handful of float64 operations.
    """
    law = TI64
    ebar = 0.3
    static = 870.0 + 632.0 * 0.3**0.45
    expected_fast = static * (1.0 + 0.032 * math.log(10.0))
    for stress in (law.flow_stress(ebar, 1e-2), flow_stress_kernel(law.pack(), ebar, 1e-2)[0]):
        assert float(stress) == pytest.approx(expected_fast, rel=1e-13)
    for rate in (0.0, 1e-4, 1e-3):
        assert float(law.flow_stress(ebar, rate)) == pytest.approx(static, rel=1e-13)
        assert flow_stress_kernel(law.pack(), ebar, rate)[0] == pytest.approx(static, rel=1e-13)


def test_power_law_rate_term():
    """Power law with D: sigma_y = C (eps0 + ebar)^n + D ebardot^k, evaluated by hand.

    Tolerance 1e-13 relative: a handful of float64 operations.
    """
    law = replace(CU, rate_coefficient=20.0, rate_exponent=0.2)
    eps0 = (448.0 / 120e3) ** (1.0 / (1.0 - 0.126))
    expected = 448.0 * (eps0 + 0.2) ** 0.126 + 20.0 * 50.0**0.2
    assert float(law.flow_stress(0.2, 50.0)) == pytest.approx(expected, rel=1e-13)
    assert flow_stress_kernel(law.pack(), 0.2, 50.0)[0] == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize("law", all_laws(), ids=lambda law: type(law).__name__)
def test_flow_stress_kernel_matches_numpy_and_its_slope(law):
    """The numba flow stress equals the NumPy one, and its slope d sigma_y / d ebar equals a
    central finite difference of the NumPy flow stress.

    Tolerances: 1e-13 relative for the value (same formula, different code); 1e-7 relative for
    the slope (central difference with step 1e-6: truncation ~ (1e-6)^2 |sigma'''| / 6 and
    round-off ~ 1e-16 sigma / 1e-6, both below 1e-8 of sigma'; 1e-7 leaves margin).
    """
    params = law.pack()
    step = 1e-6
    for ebar in (0.01, 0.2, 1.5):
        for rate in (0.0, 0.5, 300.0):
            stress, slope = flow_stress_kernel(params, ebar, rate)
            assert stress == pytest.approx(float(law.flow_stress(ebar, rate)), rel=1e-13)
            difference = law.flow_stress(ebar + step, rate) - law.flow_stress(ebar - step, rate)
            assert slope == pytest.approx(float(difference) / (2.0 * step), rel=1e-7, abs=1e-6)


def test_pack_layout():
    """pack() writes [law_id, E, nu, p0..p5] as documented in kernels.py; exact values."""
    law = TI64
    expected = [3.0, 112e3, 0.34, 870.0, 632.0, 0.45, 0.032, 1e-3, 0.0]
    np.testing.assert_array_equal(law.pack(), expected)
    power = CU
    packed = power.pack()
    assert packed.shape == (9,) and packed.dtype == np.float64
    np.testing.assert_array_equal(
        packed[[0, 3, 4, 5, 6, 7]], [2, 448, 0.126, power.initial_yield_strain, 0, 1]
    )
    np.testing.assert_array_equal(
        LinearHardening(1e5, 0.3, 250.0, 1500.0).pack()[:5], [1, 1e5, 0.3, 250, 1500]
    )
    np.testing.assert_array_equal(PerfectlyPlastic(1e5, 0.3, 250.0).pack()[:4], [0, 1e5, 0.3, 250])


def test_flow_stress_refuses_negative_strain():
    """Negative ebar or ebardot is refused with a ValueError naming the quantity."""
    law = TI64
    with pytest.raises(ValueError, match="equivalent plastic strain ebar"):
        law.flow_stress(-0.1)
    with pytest.raises(ValueError, match="strain rate ebardot"):
        law.flow_stress(0.1, -1.0)


def test_p_wave_modulus_matches_the_lame_constants():
    """p_wave_modulus (the explicit time step's modulus, the only implementation) equals
    lambda + 2 mu and K + 4 G / 3 of the Lame constants computed independently; rel 1e-14
    allows the rounding of the few operations of each route (a few ulp), far below a wrong
    formula's error."""
    from mpfem.material.flow_stress import bulk_modulus, p_wave_modulus, shear_modulus

    stack = np.array(
        [
            TI64.pack(),
            CU.pack(),
            LinearHardening(1e5, 0.3, 250.0, 1500.0).pack(),
            PerfectlyPlastic(2.1e5, 0.49, 250.0).pack(),
        ]
    )
    modulus = p_wave_modulus(stack)
    young, nu = stack[:, 1], stack[:, 2]
    lame = young * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    mu = young / (2.0 * (1.0 + nu))
    np.testing.assert_allclose(modulus, lame + 2.0 * mu, rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(
        modulus, bulk_modulus(stack) + 4.0 / 3.0 * shear_modulus(stack), rtol=1e-14, atol=0.0
    )
    assert p_wave_modulus(stack[1]) == modulus[1]  # one packed vector: a scalar
    with pytest.raises(ValueError, match="packed material parameters"):
        p_wave_modulus(np.zeros(8))
