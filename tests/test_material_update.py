"""Finite-strain stress update: flow curve, volume, rotation, consistent tangent, NumPy twin."""

import math
from dataclasses import replace

import numpy as np
import pytest
from material_twin import (
    geometric_term,
    kirchhoff_derivative,
    to_tensor,
    update_point_twin,
)
from scipy.optimize import brentq
from test_material_laws import CU, TI64, all_laws

from mpfem.material import (
    InvertedDeformationError,
    JohnsonCook,
    LinearHardening,
    PointState,
    stress_update,
)
from mpfem.material.flow_stress import flow_stress_kernel
from mpfem.material.return_mapping import plastic_multiplier


def rotation(angle):
    """2x2 rotation matrix by ``angle`` radians."""
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


def von_mises(sigma):
    """Equivalent stress of [s11, s22, s33, s12] in MPa."""
    s11, s22, s33, s12 = sigma
    return np.sqrt(0.5 * ((s11 - s22) ** 2 + (s22 - s33) ** 2 + (s33 - s11) ** 2) + 3 * s12**2)


def kirchhoff_of_update(law, state, dt):
    """tau(f) = J sigma for the kernel, J = sqrt(det be_n) det f (3x3 in-plane + 33)."""

    def update(f):
        sigma = stress_update(law, f, state, dt, tangent=False)[0]
        return to_tensor(sigma) * np.sqrt(np.prod(np.linalg.eigvalsh(to_tensor(state.be))))

    return lambda f: update(f) * np.linalg.det(f)


def plane_strain_compression(law, n_increments, true_strain, strain_rate):
    """Compress along 2 to ln(h0/h) = true_strain, sigma_11 = 0 (Newton on the lateral stretch
    with the tangent's a_1111), eps_33 = 0. Returns a list of per-increment records."""
    dt = true_strain / n_increments / strain_rate
    shrink = np.exp(-true_strain / n_increments)
    state = PointState.initial()
    stretch = np.ones(2)
    records = []
    for _ in range(n_increments):
        lateral = 1.0 / shrink
        for _ in range(20):
            f = np.diag([lateral, shrink])
            sigma, a, new_state = stress_update(law, f, state, dt)
            if abs(sigma[0]) <= 1e-9 * abs(sigma[1]):
                break
            lateral *= 1.0 - sigma[0] / a[0, 0]
        stretch *= [lateral, shrink]
        records.append((sigma, new_state, stretch.copy(), state.ebar, dt))
        state = new_state
    return records


@pytest.mark.parametrize(
    ("law", "minimum_volume_loss"),
    [
        (LinearHardening(100e3, 0.3, 250.0, 1500.0), 0.012),
        (CU, 0.002),
        (TI64, 0.009),
    ],
    ids=["LinearHardening", "PowerLaw", "JohnsonCook"],
)
def test_plane_strain_compression_follows_flow_curve(law, minimum_volume_loss):
    """Homogeneous plane-strain compression to true strain 1.0 in 200 increments (rate 100/s).

    Proves: (a) the von Mises CAUCHY stress equals sigma_y(ebar, d ebar / dt) to 1e-10 relative
    at every plastic increment (the yield condition q(tau) = J sigma_y of MSC Marc / Abaqus; the
    return solves it to < 1e-14, the rest is round-off of ~50 operations; observed <= 1e-15),
    far inside the issue's 0.5%, and the
    elastic volume change J = sqrt(det be) is large enough (1 - J >= minimum_volume_loss at the
    end: 1.2% linear hardening, 0.2% Cu, 0.9% Ti-6Al-4V) that a Kirchhoff yield check
    (q(tau) = sigma_y, Cauchy stress sigma_y / J) would fail the 0.5% for the stiff cases;
    (b) the compression stress |sigma_22| = (2/sqrt 3) sigma_y within 0.5% once ebar > 0.05
    (plane-strain analytic value; the tolerance is the issue's, the residual comes from the
    elastic part of the out-of-plane deviator);
    (c) plastic flow is isochoric: det be = J^2 (J = product of det f) to 1e-10 relative
    (round-off of 200 products); (d) ebar equals the sum of sqrt(2/3)|d eps_p| with
    eps_p = ln(stretch) - 0.5 ln(be) computed from the kinematics, to 1e-10 (round-off), and
    ebar = sqrt(2/3)|eps_p| (the analytic plane-strain value (2/sqrt 3)|ln stretch| minus the
    elastic part) to 1e-3 relative: path length and chord differ only through the change of
    flow direction in the elastic-plastic transition, second order in its angle (estimated
    <= 1e-4 here; 1e-3 keeps a decade of margin).
    """
    records = plane_strain_compression(law, 200, 1.0, 100.0)
    plastic_path = 0.0
    previous_plastic = np.zeros(3)
    n_plastic = 0
    for sigma, state, stretch, ebar_old, dt in records:
        be = state.be
        assert abs(be[3]) <= 1e-14
        jacobian = stretch[0] * stretch[1]
        assert be[0] * be[1] * be[2] == pytest.approx(jacobian**2, rel=1e-10)
        plastic = np.log([stretch[0], stretch[1], 1.0]) - 0.5 * np.log(be[:3])
        plastic_path += np.sqrt(2.0 / 3.0) * np.linalg.norm(plastic - previous_plastic)
        previous_plastic = plastic
        assert state.ebar == pytest.approx(plastic_path, rel=1e-10, abs=1e-14)
        if state.ebar > ebar_old:
            n_plastic += 1
            flow = float(law.flow_stress(state.ebar, (state.ebar - ebar_old) / dt))
            assert von_mises(sigma) == pytest.approx(flow, rel=1e-12)
        if state.ebar > 0.05:
            assert abs(sigma[1]) == pytest.approx(2.0 / np.sqrt(3.0) * flow, rel=5e-3)
    assert n_plastic >= 190
    assert 1.0 - records[-1][2].prod() >= minimum_volume_loss
    assert records[-1][1].ebar == pytest.approx(
        np.sqrt(2.0 / 3.0) * np.linalg.norm(previous_plastic), rel=1e-3
    )
    assert records[-1][2][1] == pytest.approx(np.exp(-1.0), rel=1e-12)


# Time step of the quasi-static rotation test: d ebar / dt stays below JC's ebardot0.
SLOW_STEP = 100.0


def pre_stressed_state(law):
    """A point loaded plastically by shear and compression, ending on the yield surface."""
    state = PointState.initial()
    for _ in range(10):
        f = [[0.9999 / 0.997, 0.004], [0.0, 0.997]]
        sigma, _, state = stress_update(law, f, state, SLOW_STEP, False)
    return sigma, state


@pytest.mark.parametrize(
    "law",
    [CU, TI64],
    ids=lambda law: type(law).__name__,
)
def test_rigid_rotation_rotates_stress(law):
    """A pre-stressed plastic point (on the yield surface) rotated rigidly by 90 degrees in 90
    steps: sigma = R sigma0 R^T and the invariants are unchanged to 1e-8 relative (the
    exponential map is exact for rotations; only round-off accumulates, ~1e-14 per step), and
    ebar does not change at all (no spurious plastic flow: the yield check margin is 1e-10).
    """
    sigma0, state = pre_stressed_state(law)
    ebar0 = state.ebar
    assert ebar0 > 0.01
    assert von_mises(sigma0) == pytest.approx(float(law.flow_stress(ebar0)), rel=1e-10)
    for _ in range(90):
        sigma, _, state = stress_update(law, rotation(np.pi / 180.0), state, SLOW_STEP, False)
    quarter = rotation(np.pi / 2.0)
    expected = quarter @ to_tensor(sigma0)[:2, :2] @ quarter.T
    scale = np.abs(sigma0).max()
    np.testing.assert_allclose(to_tensor(sigma)[:2, :2], expected, atol=1e-8 * scale, rtol=0)
    assert sigma[2] == pytest.approx(sigma0[2], rel=1e-8)
    assert von_mises(sigma) == pytest.approx(von_mises(sigma0), rel=1e-8)
    assert sigma[:3].sum() == pytest.approx(sigma0[:3].sum(), abs=1e-8 * scale)
    third_invariant = np.linalg.det(to_tensor(sigma0))
    assert np.linalg.det(to_tensor(sigma)) == pytest.approx(third_invariant, abs=1e-8 * scale**3)
    assert state.ebar == ebar0


def tangent_cases():
    """(law, state, f, dt) covering elastic, plastic and (near-)repeated eigenvalue states."""
    turn = rotation(0.7)
    plastic_state = PointState(np.array([1.002, 0.997, 1.0007, 0.0012]), 0.08)
    isotropic_in_plane = PointState(np.array([1.0, 1.0, 1.03, 0.0]), 0.1)
    cases = [
        (all_laws()[2], PointState.initial(), turn @ np.diag([1.0004, 0.9998]), 1e-3),
        (all_laws()[2], PointState.initial(), turn, 1e-3),
        (all_laws()[2], isotropic_in_plane, turn, 1e-3),
        (all_laws()[4], isotropic_in_plane, turn @ np.diag([1.0 + 1e-9, 1.0]), 1e-3),
    ]
    for law in all_laws():
        cases.append((law, plastic_state, turn @ np.array([[0.98, 0.03], [0.01, 1.01]]), 1e-3))
    return cases


@pytest.mark.parametrize("case", range(len(tangent_cases())))
def test_consistent_tangent_matches_finite_differences(case):
    """The analytic tangent a equals central differences of tau = J sigma under
    f -> (I + eps E_kl) f: d tau / d eps = J (a + sigma_il delta_jk), with a finite rotation
    (0.7 rad) in f, for elastic, plastic (all laws) and repeated/near-repeated in-plane
    eigenvalue states (x1 = x2 exactly, and x1 - x2 ~ 1e-9). The plastic increments change the
    volume (det f ~ 0.99), so the non-symmetric term of the Cauchy yield condition (J in
    q = J sigma_y) is exercised: dropping it moves a by 2e-4 to 6e-3 of max|a|.

    Tolerance 1e-6 of max|a|: step 1e-6 gives truncation ~1e-12 and round-off ~1e-16 |tau|/1e-6
    ~1e-10 of |a|; the return's stopping test (< 1e-15 relative) adds less. Observed <= 2e-9.
    """
    law, state, f, dt = tangent_cases()[case]
    sigma, a, new_state = stress_update(law, f, state, dt)
    jacobian = np.sqrt(np.prod(np.linalg.eigvalsh(to_tensor(state.be)))) * np.linalg.det(f)
    derivative = kirchhoff_derivative(kirchhoff_of_update(law, state, dt), f, 1e-6)
    expected = derivative / jacobian - geometric_term(sigma)
    np.testing.assert_allclose(a, expected, atol=1e-6 * np.abs(a).max(), rtol=0)
    if case >= 2:
        assert new_state.ebar > state.ebar


def random_increments(seed, n, law):
    """n random (be_n, ebar_n, f): elastic strains and stretches ~0.6 sigma_y / E each, so
    that about half the increments yield; rotations up to 1 rad."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        ebar_n = rng.uniform(0.0, 0.5)
        scale = 0.6 * float(law.flow_stress(ebar_n)) / law.youngs_modulus
        values = np.exp(2.0 * scale * rng.standard_normal(3))
        direction = rotation(rng.uniform(-np.pi, np.pi))
        in_plane = direction @ np.diag(values[:2]) @ direction.T
        be_n = np.array([in_plane[0, 0], in_plane[1, 1], values[2], in_plane[0, 1]])
        stretch = np.eye(2) + scale * rng.standard_normal((2, 2))
        cases.append((be_n, ebar_n, rotation(rng.uniform(-1.0, 1.0)) @ stretch))
    return cases


@pytest.mark.parametrize("law", all_laws(), ids=lambda law: type(law).__name__)
def test_kernel_matches_numpy_twin(law):
    """Kernel vs the independent NumPy twin (3x3 eigh/expm, brentq) on 30 random increments:
    stress to 1e-10 of its size, be to 1e-12, ebar to 1e-12 (float64 round-off through logs and
    exponentials of strains ~1e-3, amplified by E/sigma ~ 1e3). Both elastic and plastic
    increments occur. The kernel's tangent equals central differences of the twin (step 1e-6)
    to 1e-6 of max|a| on the first three increments (error budget as in the FD tangent test).
    """
    dt = 1e-3
    n_plastic = 0
    for index, (be_n, ebar_n, f) in enumerate(random_increments(7, 30, law)):
        state = PointState(be_n, ebar_n)
        sigma, a, new_state = stress_update(law, f, state, dt)
        twin_sigma, twin_be, twin_ebar, _ = update_point_twin(law, f, be_n, ebar_n, dt)
        np.testing.assert_allclose(sigma, twin_sigma, atol=1e-10 * np.abs(twin_sigma).max())
        np.testing.assert_allclose(new_state.be, twin_be, atol=1e-12, rtol=0)
        assert new_state.ebar == pytest.approx(twin_ebar, abs=1e-12)
        n_plastic += twin_ebar > ebar_n
        if index < 3:
            jacobian = np.sqrt(np.linalg.det(to_tensor(be_n))) * np.linalg.det(f)
            derivative = kirchhoff_derivative(
                lambda g, b=be_n, e=ebar_n: update_point_twin(law, g, b, e, dt)[3], f, 1e-6
            )
            expected = derivative / jacobian - geometric_term(twin_sigma)
            np.testing.assert_allclose(a, expected, atol=1e-6 * np.abs(a).max(), rtol=0)
    assert 0 < n_plastic < 30


def return_cases(law, n, rng):
    """n random (q, J, ebar_n, dt) of plastic trial states: ebar_n = 0 (one in five) or
    10^U(-6, 0); dt = 10^U(-9, 1) s; J = exp(U(-0.02, 0.02)); q either built from a chosen root
    dgamma = 10^U(-12, -1) (explicit to implicit increments) or J sigma_y(ebar_n, 0) (1 + 10^U(-9,
    0.5)); for Johnson-Cook also roots on and next to the rate kink dgamma / dt = ebardot0."""
    shear = law.shear_modulus
    cases = []
    while len(cases) < n:
        ebar_n = 0.0 if rng.random() < 0.2 else 10.0 ** rng.uniform(-6.0, 0.0)
        dt = 10.0 ** rng.uniform(-9.0, 1.0)
        jacobian = math.exp(rng.uniform(-0.02, 0.02))
        kind = rng.integers(3)
        if kind == 2 and isinstance(law, JohnsonCook):
            offset = rng.choice([0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7, -1e-7, 1e-5])
            root = dt * law.reference_strain_rate * (1.0 + offset)
        else:
            root = 10.0 ** rng.uniform(-12.0, -1.0)
        flow = float(law.flow_stress(ebar_n + root, root / dt))
        q = 3.0 * shear * root + jacobian * flow
        if kind == 1:
            q = jacobian * float(law.flow_stress(ebar_n)) * (1.0 + 10.0 ** rng.uniform(-9.0, 0.5))
        if q > jacobian * float(law.flow_stress(ebar_n)) * (1.0 + 1e-10):
            cases.append((q, jacobian, ebar_n, dt))
    return cases


@pytest.mark.parametrize(
    "law",
    [
        *all_laws(),
        replace(TI64, yield_stress=300.0, hardening_exponent=2.0, rate_sensitivity=0.1),
        replace(TI64, rate_sensitivity=1e-4),
        replace(CU, rate_coefficient=1.0, rate_exponent=0.01),
    ],
    ids=lambda law: type(law).__name__,
)
def test_return_solves_cauchy_yield_condition(law):
    """The plastic multiplier of the kernel equals the root of
    q - 3 G dgamma - J sigma_y(ebar_n + dgamma, dgamma / dt) = 0 found by scipy's brentq (an
    independent bracketing solver, on the laws' NumPy flow stress) on 300 random plastic states
    per law, from explicit (dgamma ~ 1e-12) to implicit (~0.1) increments, virgin points
    (JC: infinite slope), JC roots on and within 1e-12..1e-5 of the rate kink, a JC law with
    n = 2 (strain part << A at small ebar) and nearly rate-insensitive laws (JC C = 1e-4, power
    law k = 0.01, whose rate-term bounds overflow exp unless capped).

    Tolerance |dgamma - root| <= 1e-14 dgamma + 16 eps q / (3 G): the solver's stopping test
    leaves < 1e-15 relative (module docstring), and each of the two roots is known only to the
    round-off of its residual (a few eps q) over |r'| >= 3 G. Observed: <= 0.14 of it.
    """
    params = law.pack()
    three_shear = 3.0 * law.shear_modulus
    epsilon = np.finfo(float).eps
    for q, jacobian, ebar_n, dt in return_cases(law, 300, np.random.default_rng(11)):
        yield_n, slope_n = flow_stress_kernel(params, ebar_n, 0.0)
        dgamma = plastic_multiplier(params, three_shear, q, jacobian, ebar_n, dt, yield_n, slope_n)

        def residual(x, q=q, jacobian=jacobian, ebar_n=ebar_n, dt=dt):
            return q - three_shear * x - jacobian * float(law.flow_stress(ebar_n + x, x / dt))

        upper = (q - jacobian * yield_n) / three_shear
        root = upper
        if residual(upper) < 0.0:
            root = brentq(residual, 0.0, upper, xtol=1e-300, rtol=4 * epsilon, maxiter=500)
        assert abs(dgamma - root) <= 1e-14 * root + 16.0 * epsilon * q / three_shear


def test_batch_equals_single_points():
    """stress_update on (n, 2, 2) equals n single-point calls exactly (same kernel, same order)."""
    law = TI64
    cases = random_increments(3, 5, law)
    state = PointState(np.array([c[0] for c in cases]), np.array([c[1] for c in cases]))
    f = np.array([c[2] for c in cases])
    sigma, a, new_state = stress_update(law, f, state, 1e-3)
    for point, (be_n, ebar_n, f_point) in enumerate(cases):
        single = stress_update(law, f_point, PointState(be_n, ebar_n), 1e-3)
        np.testing.assert_array_equal(sigma[point], single[0])
        np.testing.assert_array_equal(a[point], single[1])
        np.testing.assert_array_equal(new_state.be[point], single[2].be)
    assert stress_update(law, f, state, 1e-3, tangent=False)[1] is None


def test_johnson_cook_point_update_uses_strain_rate():
    """A JC plastic increment with volume change (J = det f = 0.9894) ends on the
    rate-dependent yield surface: the von Mises Cauchy stress equals
    (A + B ebar^n)(1 + C ln(d ebar / dt / ebardot0)) evaluated by hand to 1e-12 relative (the
    return solves its equation to < 1e-14; the rest is round-off), with d ebar / dt well above
    ebardot0 so the rate term is active.
    """
    law = TI64
    state = PointState.initial()
    dt = 1e-4
    sigma, _, new_state = stress_update(law, np.diag([1.02, 0.97]), state, dt, False)
    rate = new_state.ebar / dt
    assert rate > 100.0 * law.reference_strain_rate
    expected = (870.0 + 632.0 * new_state.ebar**0.45) * (1.0 + 0.032 * np.log(rate / 1e-3))
    assert von_mises(sigma) == pytest.approx(expected, rel=1e-12)


def test_wrapper_refuses_bad_input():
    """Inverted f, wrong shapes, non-positive dt and a non-SPD be are refused with ValueErrors."""
    law = LinearHardening(100e3, 0.3, 250.0, 1500.0)
    state = PointState.initial()
    with pytest.raises(InvertedDeformationError, match=r"det f = -1 <= 0 at point 0"):
        stress_update(law, [[-1.0, 0.0], [0.0, 1.0]], state, 1e-3)
    with pytest.raises(ValueError, match=r"f must have shape \(2, 2\) or \(n, 2, 2\)"):
        stress_update(law, np.eye(3), state, 1e-3)
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        stress_update(law, np.eye(2), state, 0.0)
    with pytest.raises(ValueError, match="state holds 1 be and 1 ebar values for 2"):
        stress_update(law, np.array([np.eye(2)] * 2), state, 1e-3)
    with pytest.raises(ValueError, match="be must be positive definite"):
        stress_update(law, np.eye(2), PointState(np.array([1.0, 1.0, 1.0, 2.0]), 0.0), 1e-3)
    with pytest.raises(TypeError, match="law must be one of"):
        stress_update(law.pack(), np.eye(2), state, 1e-3)
