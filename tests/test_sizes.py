"""Diameter samplers: Gaussian fit to D10/D50/D90, truncation by rejection, bimodal, refusals."""

import numpy as np
import pytest
from scipy.stats import norm

from packings.sizes import (
    Z90,
    GaussianSizes,
    bimodal,
    explicit,
    gaussian,
    monodisperse,
)

TI64 = (0.102, 0.152, 0.226)  # mm, ti64-hvc-2d3d Table 1
N_LARGE = 20000
PROBABILITIES = np.array([0.1, 0.5, 0.9])


def _quantile_standard_errors(law: GaussianSizes, n: int) -> np.ndarray:
    """Asymptotic standard error of sample quantiles: sqrt(p (1 - p) / n) / f(x_p)."""
    x = law.quantiles(PROBABILITIES)
    pdf = norm.pdf(x, law.mean, law.std) / law.acceptance
    return np.sqrt(PROBABILITIES * (1.0 - PROBABILITIES) / n) / pdf


def test_fit_is_least_squares_on_three_quantiles():
    """The fit solves the 3x2 least-squares problem [1, z] (mean, std) = D exactly as numpy's
    lstsq does (independent solver); tolerance 1e-12 mm is round-off. For the skewed Ti-6Al-4V
    quantiles the residuals are +-4 um at D10/D90 and +8 um at D50 (mean 160 um)."""
    law = GaussianSizes.from_quantiles(*TI64)
    z = np.array([-Z90, 0.0, Z90])
    solution = np.linalg.lstsq(np.column_stack([np.ones(3), z]), np.array(TI64), rcond=None)[0]
    assert law.mean == pytest.approx(solution[0], abs=1e-12)
    assert law.std == pytest.approx(solution[1], abs=1e-12)
    assert np.allclose(law.fit_residuals(), [-0.004, 0.008, -0.004], atol=1e-12)
    assert law.minimum == pytest.approx(2 * 0.102 - 0.152) and law.maximum == pytest.approx(0.3)


def test_sample_quantiles_match_the_fitted_truncated_law():
    """D10/D50/D90 of 20000 draws of the Ti-6Al-4V law equal the truncated law's quantiles
    within 4 standard errors of a sample quantile (sqrt(p(1-p)/n)/pdf; a correct sampler fails
    this with probability ~1e-4 per quantile)."""
    diameters, law = gaussian(N_LARGE, *TI64, rng=np.random.default_rng(7))
    sample = np.quantile(diameters, PROBABILITIES)
    error = np.abs(sample - law.quantiles(PROBABILITIES))
    assert np.all(error < 4.0 * _quantile_standard_errors(law, N_LARGE)), error


def test_sample_quantiles_match_gaussian_consistent_targets():
    """For targets that are exactly normal (mean 0.1 mm, std 0.02 mm) and cut-offs at +-4.5 std
    (which move the quantiles by < 1e-7 mm), the sample D10/D50/D90 of 20000 draws are the
    targets within 4 standard errors of a sample quantile."""
    targets = 0.1 + 0.02 * np.array([-Z90, 0.0, Z90])
    diameters, law = gaussian(N_LARGE, *targets, np.random.default_rng(3), 0.01, 0.19)
    assert law.mean == pytest.approx(0.1, abs=1e-12)
    assert law.std == pytest.approx(0.02, abs=1e-12)
    error = np.abs(np.quantile(diameters, PROBABILITIES) - targets)
    assert np.all(error < 4.0 * _quantile_standard_errors(law, N_LARGE)), error


def test_truncation_rejects_instead_of_clipping():
    """All draws lie in [minimum, maximum], none sits exactly on a cut-off (clipping would put
    1.3% of the Ti-6Al-4V draws on the lower one), and the count in the first 1% of the range
    matches the truncated law within 5 Poisson standard deviations."""
    diameters, law = gaussian(N_LARGE, *TI64, rng=np.random.default_rng(11))
    assert diameters.min() >= law.minimum and diameters.max() <= law.maximum
    assert not np.any(np.isin(diameters, [law.minimum, law.maximum]))
    edge = law.minimum + 0.01 * (law.maximum - law.minimum)
    expected = (
        N_LARGE
        * (norm.cdf(edge, law.mean, law.std) - norm.cdf(law.minimum, law.mean, law.std))
        / law.acceptance
    )
    assert abs(np.sum(diameters < edge) - expected) < 5.0 * np.sqrt(expected) + 1.0


def test_same_generator_seed_same_diameters():
    """Sampling is a pure function of the generator state: equal seeds give identical arrays,
    different seeds different ones (bimodal order too)."""
    a, _ = gaussian(100, *TI64, rng=np.random.default_rng(5))
    b, _ = gaussian(100, *TI64, rng=np.random.default_rng(5))
    c, _ = gaussian(100, *TI64, rng=np.random.default_rng(6))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    x = bimodal(50, 1.0, 2.0, 0.3, np.random.default_rng(5))
    y = bimodal(50, 1.0, 2.0, 0.3, np.random.default_rng(5))
    z = bimodal(50, 1.0, 2.0, 0.3, np.random.default_rng(6))
    assert np.array_equal(x, y) and not np.array_equal(x, z)


def test_bimodal_and_monodisperse_counts():
    """Bimodal: exactly round(f n) large particles (counting is exact); monodisperse: n equal
    values; explicit: a float copy of the input."""
    d = bimodal(65, 1.0, 2.0, 0.4, np.random.default_rng(0))
    assert np.sum(d == 2.0) == 26 and np.sum(d == 1.0) == 39
    assert np.array_equal(monodisperse(3, 2.0), [2.0, 2.0, 2.0])
    assert np.array_equal(explicit([1, 2]), [1.0, 2.0])


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: monodisperse(0, 1.0), "integer >= 1"),
        (lambda: monodisperse(2.5, 1.0), "integer >= 1"),
        (lambda: monodisperse(3, -1.0), "diameter must be a positive"),
        (lambda: explicit([]), "empty"),
        (lambda: explicit([1.0, np.nan]), "diameter 1 must be positive"),
        (lambda: GaussianSizes.from_quantiles(0.15, 0.15, 0.2), "D10 < D50 < D90"),
        (lambda: GaussianSizes.from_quantiles(0.2, 0.15, 0.1), "D10 < D50 < D90"),
        (lambda: GaussianSizes.from_quantiles(0.1, 0.15, 0.2, 0.2, 0.1), "must be below"),
        (lambda: GaussianSizes.from_quantiles(0.1, 0.15, 0.2, 0.5, 0.6), "keep only"),
        (lambda: bimodal(10, 2.0, 1.0, 0.5, np.random.default_rng(0)), "must be below"),
        (lambda: bimodal(10, 1.0, 2.0, 1.5, np.random.default_rng(0)), r"lie in \[0, 1\]"),
    ],
)
def test_bad_input_is_refused(call, message):
    """Each invalid input raises ValueError with a message naming the problem."""
    with pytest.raises(ValueError, match=message):
        call()
