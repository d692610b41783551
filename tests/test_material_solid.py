"""3D stress update (mpfem.material.update_point_solid): consistent tangent against finite
differences, the NumPy twin, objectivity, and the plane-strain update as its special case."""

import numpy as np
import pytest
from material_twin import (
    SOLID_COMPONENT_INDICES,
    geometric_term_solid,
    kirchhoff_derivative_solid,
    to_tensor_solid,
    update_point_solid_twin,
)
from scipy.spatial.transform import Rotation
from test_material_laws import all_laws

from mpfem.material import PointState, stress_update, stress_update_solid
from mpfem.material.flow_stress import (
    YOUNGS_MODULUS,
    bulk_modulus,
    poisson_ratio,
    shear_modulus,
    youngs_modulus,
)

LAW_IDS = [type(law).__name__ for law in all_laws()]
LAW_IDS[3] = "PowerLawRate"
TURN = Rotation.from_rotvec([0.3, -0.5, 0.4]).as_matrix()
PLASTIC_STATE = PointState(np.array([1.002, 0.997, 1.0007, 0.0012, -0.0008, 0.0005]), 0.08)
STRAIN = np.array([[0.98, 0.03, 0.01], [0.01, 1.01, -0.02], [0.015, 0.0, 0.995]])


def kirchhoff_of_update(law, state, dt):
    """tau(f) = J sigma of the kernel, J = sqrt(det be_n) det f."""
    root_det = np.sqrt(np.linalg.det(to_tensor_solid(state.be)))

    def update(f):
        sigma = stress_update_solid(law, f, state, dt, tangent=False)[0]
        return to_tensor_solid(sigma) * root_det * np.linalg.det(f)

    return update


def tangent_cases():
    """(law, state, f): an elastic step with a finite rotation for every law, a plastic step
    (rotation + stretch changing the volume) for every law, and repeated eigenvalues (rigid
    rotation of the virgin state: x1 = x2 = x3; and of an axisymmetric be: x1 = x2)."""
    cases = []
    for law in all_laws():
        cases.append((law, PointState.initial_solid(), TURN @ np.diag([1.0004, 0.9998, 1.0001])))
        cases.append((law, PLASTIC_STATE, TURN @ STRAIN))
    axisymmetric = PointState(np.array([1.0, 1.0, 1.03, 0.0, 0.0, 0.0]), 0.1)
    cases.append((all_laws()[2], PointState.initial_solid(), TURN))
    cases.append((all_laws()[2], axisymmetric, TURN))
    return cases


@pytest.mark.parametrize("case", range(len(tangent_cases())))
def test_solid_tangent_matches_finite_differences(case):
    """The analytic 3D tangent a equals central differences of tau = J sigma under
    f -> (I + eps E_kl) f: d tau / d eps = J (a + sigma_il delta_jk), all 9 x 9 components, for
    elastic and plastic steps of every law (perfect, linear, power, rate power, Johnson-Cook)
    and repeated eigenvalues.

    Tolerance 1e-6 of max|a| (as the plane-strain test): step 1e-6 gives truncation ~1e-12 and
    round-off ~1e-16 |tau| / 1e-6 ~ 1e-10 of |a|; the return's stopping test adds less."""
    law, state, f = tangent_cases()[case]
    dt = 1e-3
    sigma, a, new_state = stress_update_solid(law, f, state, dt)
    jacobian = np.sqrt(np.linalg.det(to_tensor_solid(state.be))) * np.linalg.det(f)
    derivative = kirchhoff_derivative_solid(kirchhoff_of_update(law, state, dt), f, 1e-6)
    expected = derivative / jacobian - geometric_term_solid(sigma)
    np.testing.assert_allclose(a, expected, atol=1e-6 * np.abs(a).max(), rtol=0)
    if state is PLASTIC_STATE:
        assert new_state.ebar > state.ebar
    elif case < 10:
        assert new_state.ebar == state.ebar


def random_solid_increments(seed, n, law):
    """n random 3D (be_n, ebar_n, f): elastic strains and stretches ~0.6 sigma_y / E, so that
    about half the increments yield; random rotations."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        ebar_n = rng.uniform(0.0, 0.5)
        scale = 0.6 * float(law.flow_stress(ebar_n)) / law.youngs_modulus
        values = np.exp(2.0 * scale * rng.standard_normal(3))
        direction = Rotation.random(random_state=rng).as_matrix()
        b = direction @ np.diag(values) @ direction.T
        be_n = np.array([b[0, 0], b[1, 1], b[2, 2], b[0, 1], b[1, 2], b[0, 2]])
        stretch = np.eye(3) + scale * rng.standard_normal((3, 3))
        turn = Rotation.from_rotvec(rng.uniform(-0.6, 0.6, 3)).as_matrix()
        cases.append((be_n, ebar_n, turn @ stretch))
    return cases


@pytest.mark.parametrize("law", all_laws(), ids=LAW_IDS)
def test_solid_kernel_matches_numpy_twin(law):
    """Kernel vs the independent NumPy twin (eigh/expm on 3x3, brentq) on 30 random 3D
    increments: stress to 1e-10 of its size, be and ebar to 1e-12 (the plane-strain twin test's
    tolerances: round-off through logs and exponentials of strains ~1e-3 amplified by E/sigma).
    Elastic and plastic increments both occur. The tangent equals central differences of the
    twin (step 1e-6) to 1e-6 of max|a| on the first two increments."""
    dt = 1e-3
    n_plastic = 0
    for index, (be_n, ebar_n, f) in enumerate(random_solid_increments(11, 30, law)):
        sigma, a, new_state = stress_update_solid(law, f, PointState(be_n, ebar_n), dt)
        twin_sigma, twin_be, twin_ebar, _ = update_point_solid_twin(law, f, be_n, ebar_n, dt)
        np.testing.assert_allclose(sigma, twin_sigma, atol=1e-10 * np.abs(twin_sigma).max())
        np.testing.assert_allclose(new_state.be, twin_be, atol=1e-12, rtol=0)
        assert new_state.ebar == pytest.approx(twin_ebar, abs=1e-12)
        n_plastic += twin_ebar > ebar_n
        if index < 2:
            jacobian = np.sqrt(np.linalg.det(to_tensor_solid(be_n))) * np.linalg.det(f)
            derivative = kirchhoff_derivative_solid(
                lambda g, b=be_n, e=ebar_n: update_point_solid_twin(law, g, b, e, dt)[3], f, 1e-6
            )
            expected = derivative / jacobian - geometric_term_solid(twin_sigma)
            np.testing.assert_allclose(a, expected, atol=1e-6 * np.abs(a).max(), rtol=0)
    assert 0 < n_plastic < 30


@pytest.mark.parametrize("law", all_laws(), ids=LAW_IDS)
def test_plane_strain_update_is_the_solid_update_with_a_block_f(law):
    """With f = [[f2d, 0], [0, 1]] and be_n = [b11, b22, b33, b12, 0, 0] the 3D update
    reproduces the plane-strain update (stress, be, ebar, and the tangent entries of the
    components [11, 22, 12, 21]) to 1e-12 relative: both run the same principal return; they
    differ only in the spectral decomposition (closed form vs eigh), i.e. by round-off ~1e-15.
    The out-of-plane shear stresses and be components are zero to 1e-15 of the stress."""
    f2 = np.array([[0.98, 0.03], [0.01, 1.01]])
    state2 = PointState(np.array([1.002, 0.997, 1.0007, 0.0012]), 0.08)
    f3 = np.eye(3)
    f3[:2, :2] = f2
    state3 = PointState(np.array([1.002, 0.997, 1.0007, 0.0012, 0.0, 0.0]), 0.08)
    for f_2d, f_3d in ((f2, f3), (np.diag([1.0002, 0.9999]), np.diag([1.0002, 0.9999, 1.0]))):
        sigma2, a2, new2 = stress_update(law, f_2d, state2, 1e-3)
        sigma3, a3, new3 = stress_update_solid(law, f_3d, state3, 1e-3)
        size = np.abs(sigma2).max()
        np.testing.assert_allclose(sigma3[:4], sigma2, atol=1e-12 * size, rtol=0)
        assert np.all(np.abs(sigma3[4:]) <= 1e-15 * size)
        np.testing.assert_allclose(new3.be[:4], new2.be, atol=1e-12, rtol=0)
        assert new3.ebar == pytest.approx(new2.ebar, rel=1e-12, abs=1e-15)
        in_plane = [
            SOLID_COMPONENT_INDICES.index(pair) for pair in ((0, 0), (1, 1), (0, 1), (1, 0))
        ]
        np.testing.assert_allclose(
            a3[np.ix_(in_plane, in_plane)], a2, atol=1e-12 * np.abs(a2).max(), rtol=0
        )


@pytest.mark.parametrize("law", [all_laws()[0], all_laws()[4]], ids=["Perfect", "JohnsonCook"])
def test_solid_update_is_objective(law):
    """Objectivity: sigma(R f) = R sigma(f) R^T and the same be rotation and ebar for a finite
    rotation R (1e-12 of the stress: round-off through the eigen-decomposition)."""
    sigma, _, state = stress_update_solid(law, STRAIN, PLASTIC_STATE, 1e-3, tangent=False)
    rotated, _, rotated_state = stress_update_solid(
        law, TURN @ STRAIN, PLASTIC_STATE, 1e-3, tangent=False
    )
    expected = TURN @ to_tensor_solid(sigma) @ TURN.T
    np.testing.assert_allclose(
        to_tensor_solid(rotated), expected, atol=1e-12 * np.abs(sigma).max(), rtol=0
    )
    np.testing.assert_allclose(
        to_tensor_solid(rotated_state.be),
        TURN @ to_tensor_solid(state.be) @ TURN.T,
        atol=1e-13,
        rtol=0,
    )
    assert rotated_state.ebar == pytest.approx(state.ebar, rel=1e-12)


def test_named_parameter_fields_and_bad_input():
    """The accessors read E and nu by name and give G, K as the kernels compute them (exact
    equality); bad shapes are refused with a message naming the problem."""
    law = all_laws()[2]
    packed = law.pack()
    assert youngs_modulus(packed) == packed[YOUNGS_MODULUS] == law.youngs_modulus
    assert poisson_ratio(packed) == law.poisson_ratio
    stack = np.stack([packed, all_laws()[4].pack()])
    assert youngs_modulus(stack).tolist() == [120e3, 112e3]
    assert shear_modulus(packed) == law.shear_modulus and bulk_modulus(packed) == law.bulk_modulus
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 9\)"):
        youngs_modulus(np.zeros(4))
    with pytest.raises(ValueError, match=r"f must have shape \(3, 3\)"):
        stress_update_solid(law, np.eye(2), PointState.initial_solid(), 1e-3)
    with pytest.raises(ValueError, match="6 components"):
        stress_update_solid(law, np.eye(3), PointState.initial(), 1e-3)
    with pytest.raises(ValueError, match="positive definite"):
        stress_update_solid(law, np.eye(3), PointState(np.array([1, 1, 1, 2, 0, 0.0]), 0.0), 1e-3)
