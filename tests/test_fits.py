"""Compaction-law fits (mpfem.fits): recovery of known parameters, interval coverage, dropped
points, degenerate input, the history reader.

Synthetic data are generated from each law by its own algebra written out here (not the
library's inverse), with Gaussian noise added to the law's linearised variable y, where the
least-squares intervals are exact (Heckel, Panelli) or first-order (delta method, double-log).
"""

import json

import numpy as np
import pytest
from scipy import stats

from mpfem.fits import (
    DOUBLE_LOG,
    HECKEL,
    PANELLI,
    FitError,
    fit_double_log,
    fit_heckel,
    fit_history,
    fit_law,
    fit_panelli,
)

RHO0 = 0.7
TRUE = {
    "heckel": {"K": 3.0e-3, "A": 0.9},  # K in 1/MPa
    "panelli": {"A": 0.08, "B": 0.9},  # A in MPa^-1/2
    "doublelog": {"m": 2.5, "M": 300.0},  # M in MPa
}
LAW = {"heckel": HECKEL, "panelli": PANELLI, "doublelog": DOUBLE_LOG}


def synthetic(law: str, pressure: np.ndarray, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """Relative densities from ``law``'s true parameters at ``pressure`` (MPa), noise in y."""
    eps = noise * np.random.default_rng(seed).standard_normal(len(pressure))
    p = TRUE[law]
    if law == "heckel":
        return 1.0 - np.exp(-(p["K"] * pressure + p["A"] + eps))
    if law == "panelli":
        return 1.0 - np.exp(-(p["A"] * np.sqrt(pressure) + p["B"] + eps))
    # m log10 ln Q = log10 P - log10 M, Q = (1 - rho0) rho / ((1 - rho) rho0), solved for rho
    y = (np.log10(pressure) - np.log10(p["M"])) / p["m"] + eps
    q = np.exp(10.0**y)
    return q * RHO0 / (1.0 - RHO0 + q * RHO0)


@pytest.mark.parametrize("law", sorted(TRUE))
def test_noise_free_data_recover_parameters(law):
    """Exact data from each law: parameters to 1e-10 (relative), R^2 = 1 and zero residuals
    to 1e-12, and predict() gives back the densities to 1e-12.

    Tolerances: the data carry only rounding error (~1e-16 relative in y); the least-squares
    solution amplifies it by the conditioning of the 2x2 normal equations (~1e3 here for P up to
    800 MPa), leaving several orders of margin below 1e-10; 1e-12 for R^2 and residuals, which
    are sums of squares of those rounding errors."""
    pressure = np.linspace(20.0, 800.0, 25)
    rho = synthetic(law, pressure)
    result = fit_law(LAW[law], rho, pressure, initial_density=RHO0)
    for name, value in TRUE[law].items():
        p = result.parameter(name)
        assert p.value == pytest.approx(value, rel=1e-10)
        assert p.lower <= p.value <= p.upper
    assert result.r_squared == pytest.approx(1.0, abs=1e-12)
    assert np.max(np.abs(result.residuals)) < 1e-12
    assert result.n_used == 25 and result.n_dropped == 0
    np.testing.assert_allclose(result.predict(pressure), rho, rtol=1e-12)


@pytest.mark.parametrize("law", sorted(TRUE))
def test_noisy_data_recover_parameters_within_intervals(law):
    """Data from each law with Gaussian noise (sd 0.02 in y, seed 1, 30 points between 20 and
    800 MPa): each true parameter lies in its 95% interval, and R^2 is below 1 but high.

    A single seed is a fixed, reproducible draw; that the intervals hold 95% of the time is
    what the coverage test proves. R^2 > 0.95: with sd 0.02 against a spread of y of ~0.4 to 2
    over the range, 1 - R^2 is about (0.02/0.4)^2 = 0.0025 at worst."""
    pressure = np.linspace(20.0, 800.0, 30)
    rho = synthetic(law, pressure, noise=0.02, seed=1)
    result = fit_law(LAW[law], rho, pressure, initial_density=RHO0)
    for name, value in TRUE[law].items():
        p = result.parameter(name)
        assert p.lower < value < p.upper, (name, p)
    assert 0.95 < result.r_squared < 1.0


@pytest.mark.parametrize("law", sorted(TRUE))
def test_interval_coverage(law):
    """Over 200 seeds the 95% intervals hold the true parameters between 180 and 198 times.

    Binomial reasoning: if the coverage is exactly 95%, the count is Binomial(200, 0.95), mean
    190, sd 3.1; P(count < 180) + P(count > 198) = 0.0016, so a correct interval passes with
    probability 99.8% (the seeds are fixed, so the test is deterministic). Few points (5, i.e.
    3 degrees of freedom) make the test discriminate: with a normal quantile 1.96 instead of
    t(3) = 3.18 the coverage would be 85.5% and the test would pass with probability 4%. For
    Heckel and Panelli the t intervals are exact; for the double-log m and M (delta method) the
    relative standard error of the slope is ~2% (median over the seeds) at this noise (sd 0.01
    in log10 units), small enough for the linearisation to hold."""
    pressure = np.linspace(50.0, 800.0, 5)
    noise = 0.01 if law == "doublelog" else 0.02
    hits = dict.fromkeys(TRUE[law], 0)
    for seed in range(200):
        rho = synthetic(law, pressure, noise=noise, seed=seed)
        result = fit_law(LAW[law], rho, pressure, initial_density=RHO0)
        for name, value in TRUE[law].items():
            p = result.parameter(name)
            hits[name] += p.lower <= value <= p.upper
    for name, count in hits.items():
        assert 180 <= count <= 198, (name, count)


@pytest.mark.parametrize("law", ["heckel", "panelli"])
def test_line_statistics_match_scipy_linregress(law):
    """Independent implementation: slope, intercept, their standard errors and R^2 equal
    scipy.stats.linregress on the same transformed data, to 1e-12 (rounding only); the interval
    half-width is t(0.975, n-2) times the standard error."""
    pressure = np.linspace(20.0, 800.0, 12)
    rho = synthetic(law, pressure, noise=0.03, seed=7)
    result = fit_law(LAW[law], rho, pressure)
    x = pressure if law == "heckel" else np.sqrt(pressure)
    reference = stats.linregress(x, np.log(1.0 / (1.0 - rho)))
    line = result.line
    assert line.slope == pytest.approx(reference.slope, rel=1e-12)
    assert line.intercept == pytest.approx(reference.intercept, rel=1e-12)
    assert line.slope_error == pytest.approx(reference.stderr, rel=1e-12)
    assert line.intercept_error == pytest.approx(reference.intercept_stderr, rel=1e-12)
    assert result.r_squared == pytest.approx(reference.rvalue**2, rel=1e-12)
    slope = result.parameters[0]
    half = stats.t.ppf(0.975, 10) * reference.stderr
    assert slope.upper - slope.value == pytest.approx(half, rel=1e-12)


def test_double_log_delta_method_intervals():
    """The double-log intervals are the delta method written out independently: m = 1/b,
    se(m) = se(b)/b^2; log10 M = -a/b with var = (a/b^2)^2 var(b) + var(a)/b^2
    - 2 a/b^3 cov(a, b). Agreement to 1e-12 (rounding only)."""
    pressure = np.linspace(20.0, 800.0, 12)
    rho = synthetic("doublelog", pressure, noise=0.02, seed=3)
    result = fit_double_log(rho, pressure, initial_density=RHO0)
    line = result.line
    b, a = line.slope, line.intercept
    (vb, cab), (_, va) = line.covariance
    t = stats.t.ppf(0.975, 10)
    se_m = np.sqrt(vb) / b**2
    se_log_m = np.sqrt((a / b**2) ** 2 * vb + va / b**2 - 2.0 * a / b**3 * cab)
    m, M = result.parameters
    assert (m.lower, m.upper) == pytest.approx((1 / b - t * se_m, 1 / b + t * se_m), rel=1e-12)
    expected = (10 ** (-a / b - t * se_log_m), 10 ** (-a / b + t * se_log_m))
    assert (M.lower, M.upper) == pytest.approx(expected, rel=1e-12)
    assert M.value == pytest.approx(10 ** (-a / b), rel=1e-12)


def test_double_log_initial_density_defaults_to_first_point():
    """Without rho0 the first point's density is rho0: that point is dropped (rho <= rho0, its
    ln[...] is 0) and the fit equals the one given rho0 explicitly (same arithmetic: exact)."""
    pressure = np.linspace(20.0, 800.0, 10)
    rho = np.concatenate([[RHO0], synthetic("doublelog", pressure)])
    pressure = np.concatenate([[5.0], pressure])
    result = fit_double_log(rho, pressure)
    assert result.initial_density == RHO0
    assert result.dropped["rho <= rho0"] == 1 and result.n_used == 10
    explicit = fit_double_log(rho[1:], pressure[1:], initial_density=RHO0)
    assert result.to_dict()["parameters"] == explicit.to_dict()["parameters"]


def test_dropped_point_counts():
    """Each refused point is counted once under its first reason, in the order P <= 0,
    rho >= 1, rho <= rho0, outside range: exact integer counts built into the data."""
    pressure = np.linspace(20.0, 800.0, 8)
    rho = synthetic("doublelog", pressure)
    extra_p = [0.0, -3.0, 100.0, 200.0, 300.0, 10.0, 20.0, 0.0]
    extra_rho = [0.75, 0.8, 1.0, 1.2, 0.6, RHO0, 0.65, 1.0]  # the last: P <= 0 first
    all_rho = np.concatenate([rho, extra_rho])
    all_p = np.concatenate([pressure, extra_p])
    result = fit_double_log(all_rho, all_p, initial_density=RHO0)
    assert result.dropped == {"P <= 0": 3, "rho >= 1": 2, "rho <= rho0": 3, "outside range": 0}
    assert result.n_used == 8 and result.n_dropped == 8
    assert result.to_dict()["parameters"]["m"]["value"] == pytest.approx(2.5, rel=1e-10)
    heckel = fit_heckel(all_rho, all_p)
    assert heckel.dropped == {"P <= 0": 3, "rho >= 1": 2, "outside range": 0}
    assert heckel.n_used == 11


def test_range_options_select_points():
    """rho_min/rho_max/p_min/p_max keep exactly the points inside (bounds inclusive), the rest
    count as 'outside range'; the reported ranges are those of the points used (exact)."""
    pressure = np.arange(100.0, 1100.0, 100.0)  # 100 ... 1000 MPa, 10 points
    rho = synthetic("heckel", pressure)
    result = fit_heckel(rho, pressure, p_min=200.0, p_max=900.0)
    assert result.n_used == 8 and result.dropped["outside range"] == 2
    assert result.to_dict()["pressure_range_MPa"] == [200.0, 900.0]
    result = fit_panelli(rho, pressure, rho_min=rho[1], rho_max=rho[6])
    assert result.n_used == 6
    assert result.to_dict()["relative_density_range"] == [rho[1], rho[6]]


GOOD_P = np.linspace(20.0, 800.0, 6)
GOOD_RHO = synthetic("heckel", GOOD_P)


@pytest.mark.parametrize(
    ("rho", "pressure", "options", "match"),
    [
        (GOOD_RHO[:2], GOOD_P[:2], {}, "only 2 usable points of 2"),
        (
            GOOD_RHO,
            np.r_[GOOD_P[:2], -1.0, -2.0, 0.0, 0.0],
            {},
            r"only 2 usable .* of 6 .*P <= 0: 4",
        ),
        (GOOD_RHO, np.full(6, 100.0), {}, "same pressure"),
        (np.full(6, 0.8), GOOD_P, {}, "same relative density"),
        (np.r_[GOOD_RHO[:5], np.nan], GOOD_P, {}, "relative_density holds 1 non-finite"),
        (GOOD_RHO, np.r_[np.inf, GOOD_P[1:]], {}, "pressure holds 1 non-finite"),
        (GOOD_RHO, GOOD_P[:5], {}, "relative_density has 6 values but pressure has 5"),
        ([], [], {}, "non-empty 1-D"),
        (np.r_[0.0, GOOD_RHO[1:]], GOOD_P, {}, "must be > 0"),
        (GOOD_RHO, GOOD_P, {"rho_min": 0.9, "rho_max": 0.8}, "rho_min = 0.9 is above"),
        (GOOD_RHO, GOOD_P, {"p_max": np.nan}, "bounds must be finite"),
        (GOOD_RHO, GOOD_P, {"confidence": 95.0}, r"confidence must be in \(0, 1\)"),
    ],
)
def test_degenerate_input_is_refused(rho, pressure, options, match):
    """Unusable input raises FitError (a ValueError) whose message names the problem."""
    with pytest.raises(FitError, match=match):
        fit_heckel(rho, pressure, **options)


@pytest.mark.parametrize("rho0", [0.0, 1.0, 1.5])
def test_double_log_initial_density_out_of_range(rho0):
    """rho0 outside (0, 1) makes the double-log law meaningless: FitError naming rho0."""
    with pytest.raises(FitError, match="rho0 must be in"):
        fit_double_log(GOOD_RHO, GOOD_P, initial_density=rho0)


def test_double_log_all_points_below_initial_density():
    """Densities that never exceed rho0 leave nothing to fit: the message says why."""
    with pytest.raises(FitError, match=r"rho <= rho0: 5"):
        fit_double_log(GOOD_RHO[::-1][:5], GOOD_P[:5], initial_density=0.99)


def test_to_dict_is_json_and_predict_checks_pressure():
    """to_dict() survives json round trip unchanged (plain floats, lists, str); predict refuses
    negative pressures and returns a float for a scalar."""
    pressure = np.linspace(20.0, 800.0, 10)
    result = fit_panelli(synthetic("panelli", pressure, 0.01, 2), pressure)
    d = result.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["parameters"]["A"]["unit"] == "MPa^-1/2" and d["n_used"] == 10
    assert len(d["points"]["residuals"]) == 10
    assert isinstance(result.predict(100.0), float)
    with pytest.raises(FitError, match="pressures >= 0"):
        result.predict(-1.0)
    with pytest.raises(KeyError, match="no parameter 'K'"):
        result.parameter("K")


def _rows(stages, rho, pressure):
    return [
        {"step": i, "stage": s, "relative_density": r, "punch_pressure_MPa": p}
        for i, (s, r, p) in enumerate(zip(stages, rho, pressure, strict=True))
    ]


def test_history_fits_load_rows_only():
    """Only 'load' rows are fitted by default: hold/release rows with other densities would
    change the fit, yet the parameters equal the load-only data's to 1e-10."""
    pressure = np.linspace(20.0, 800.0, 8)
    rho = synthetic("heckel", pressure)
    stages = ["load"] * 8 + ["hold"] * 2 + ["release"] * 3
    rows = _rows(
        stages, np.r_[rho, 0.97, 0.97, 0.96, 0.95, 0.94], np.r_[pressure, 800, 790, 400, 100, 0]
    )
    result = fit_history(rows, HECKEL)
    assert result.n_used == 8
    assert result.parameter("K").value == pytest.approx(TRUE["heckel"]["K"], rel=1e-10)
    assert fit_history(rows, HECKEL, stage=None).n_used == 12  # all stages, P = 0 dropped


@pytest.mark.parametrize(
    ("rows", "stage", "match"),
    [
        (_rows(["hold"] * 3, [0.8] * 3, [1.0] * 3), "load", r"no 'load' rows .*\['hold'\]"),
        ([{"stage": "load", "relative_density": 0.8}], "load", "no column 'punch_pressure_MPa'"),
        (_rows(["load"], [""], [1.0]), "load", "row 0 .*relative_density = ''"),
    ],
)
def test_history_errors(rows, stage, match):
    """A history without rows of the stage, without a column, or with blank cells: FitError."""
    with pytest.raises(FitError, match=match):
        fit_history(rows, HECKEL, stage=stage)
