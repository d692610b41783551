"""Heckel, double-log and Panelli–Ambrozio compaction laws, fitted as straight lines.

rho is the relative density (-), P the compaction pressure (MPa), logarithms ``ln`` natural and
``log`` decimal (log10, as in the papers):

- Heckel (``ti64-hvc-2d3d`` eq. 3): ln(1/(1 - rho)) = K P + A, K in 1/MPa, A dimensionless.
- Double-log (``cu-release-2d`` eq. 5, ``cu-packings-2d``):
  m log ln[(rho_m - rho0) rho / ((rho_m - rho) rho0)] = log P - log M with rho_m = 1 (relative
  densities), rho0 the initial density; fitted as y = log10 ln[...] on x = log10 P, slope 1/m,
  intercept -log10(M)/m. m is dimensionless (hardening index), M in MPa (compaction modulus).
- Panelli–Ambrozio: ln(1/(1 - rho)) = A sqrt(P) + B, A in MPa^-1/2, B dimensionless.

Each is an ordinary least-squares line in its linearising variables (residuals are in y); the
intervals are t intervals with n - 2 degrees of freedom (see :mod:`mpfem.fits.regression`), exact
for Gaussian errors in y for Heckel and Panelli, and by the delta method for the double-log m, M.

Points where a law is undefined are dropped and counted: P <= 0 (the unloaded state; log P and
the compaction laws need a positive pressure), rho >= 1 (ln(1/(1 - rho)) undefined), and for the
double-log law rho <= rho0 (the ln[...] is then <= 0 and has no log).
"""

from __future__ import annotations

import numpy as np

from mpfem.fits.regression import LineFit, fit_line
from mpfem.fits.result import FitError, FitResult, Law, Parameter

EXACT_T = "t interval of the least-squares slope and intercept, n - 2 degrees of freedom"


def _intervals(line: LineFit) -> tuple[tuple[float, float], tuple[float, float]]:
    half_slope = line.t_quantile * line.slope_error
    half_intercept = line.t_quantile * line.intercept_error
    return (
        (line.slope - half_slope, line.slope + half_slope),
        (line.intercept - half_intercept, line.intercept + half_intercept),
    )


def _heckel_parameters(line: LineFit) -> tuple[Parameter, ...]:
    (k_lo, k_hi), (a_lo, a_hi) = _intervals(line)
    return (
        Parameter("K", line.slope, k_lo, k_hi, "1/MPa", "Heckel slope"),
        Parameter("A", line.intercept, a_lo, a_hi, "-", "Heckel intercept"),
    )


def _panelli_parameters(line: LineFit) -> tuple[Parameter, ...]:
    (a_lo, a_hi), (b_lo, b_hi) = _intervals(line)
    return (
        Parameter("A", line.slope, a_lo, a_hi, "MPa^-1/2", "Panelli-Ambrozio slope"),
        Parameter("B", line.intercept, b_lo, b_hi, "-", "Panelli-Ambrozio intercept"),
    )


def _double_log_parameters(line: LineFit) -> tuple[Parameter, ...]:
    b, a, t = line.slope, line.intercept, line.t_quantile
    m = 1.0 / b
    m_error = line.slope_error / b**2
    log_modulus = -a / b
    gradient = np.array([a / b**2, -1.0 / b])  # d(log10 M)/d(slope, intercept)
    log_error = float(np.sqrt(gradient @ line.covariance @ gradient))
    return (
        Parameter("m", m, m - t * m_error, m + t * m_error, "-", "hardening index"),
        Parameter(
            "M",
            10.0**log_modulus,
            10.0 ** (log_modulus - t * log_error),
            10.0 ** (log_modulus + t * log_error),
            "MPa",
            "compaction modulus",
        ),
    )


def _heckel_ordinate(rho: np.ndarray, rho0: float | None) -> np.ndarray:
    return -np.log1p(-rho)


def _heckel_density(y: np.ndarray, rho0: float | None) -> np.ndarray:
    return -np.expm1(-y)


def _double_log_ordinate(rho: np.ndarray, rho0: float) -> np.ndarray:
    # ln[(1 - rho0) rho / ((1 - rho) rho0)] as a difference of logits, accurate near rho0
    return np.log10(np.log(rho / (1.0 - rho)) - np.log(rho0 / (1.0 - rho0)))


def _double_log_density(y: np.ndarray, rho0: float) -> np.ndarray:
    # ln Q = 10^y with Q = (1 - rho0) rho / ((1 - rho) rho0), solved for rho without overflow
    return rho0 / (rho0 + (1.0 - rho0) * np.exp(-(10.0**y)))


HECKEL = Law(
    name="heckel",
    equation="ln(1/(1 - rho)) = K P + A",
    x_label="P (MPa)",
    y_label="ln(1/(1 - rho))",
    abscissa=lambda p: p,
    ordinate=_heckel_ordinate,
    density=_heckel_density,
    parameters=_heckel_parameters,
    interval_method=EXACT_T,
)

DOUBLE_LOG = Law(
    name="doublelog",
    equation="m log10 ln[(1 - rho0) rho / ((1 - rho) rho0)] = log10 P - log10 M",
    x_label="log10 P (P in MPa)",
    y_label="log10 ln[(1 - rho0) rho / ((1 - rho) rho0)]",
    abscissa=np.log10,
    ordinate=_double_log_ordinate,
    density=_double_log_density,
    parameters=_double_log_parameters,
    interval_method="delta method from the slope-intercept covariance, t quantile with n - 2 "
    "degrees of freedom: m = 1/slope, se(m) = se(slope)/slope^2, interval m ± t se(m); "
    "log10 M = -intercept/slope with its linearised standard error, interval "
    "10^(log10 M ± t se(log10 M))",
    uses_initial_density=True,
)

PANELLI = Law(
    name="panelli",
    equation="ln(1/(1 - rho)) = A sqrt(P) + B",
    x_label="sqrt(P) (P in MPa)",
    y_label="ln(1/(1 - rho))",
    abscissa=np.sqrt,
    ordinate=_heckel_ordinate,
    density=_heckel_density,
    parameters=_panelli_parameters,
    interval_method=EXACT_T,
)

COMPACTION_LAWS = {law.name: law for law in (HECKEL, DOUBLE_LOG, PANELLI)}


def fit_law(
    law: Law,
    relative_density: np.ndarray,
    pressure: np.ndarray,
    *,
    initial_density: float | None = None,
    rho_min: float | None = None,
    rho_max: float | None = None,
    p_min: float | None = None,
    p_max: float | None = None,
    confidence: float = 0.95,
) -> FitResult:
    """Fit ``law`` to (relative density, pressure) points.

    Parameters
    ----------
    law : Law
        :data:`HECKEL`, :data:`DOUBLE_LOG` or :data:`PANELLI`.
    relative_density : array_like, shape (n,)
        Relative densities (-), finite and > 0.
    pressure : array_like, shape (n,)
        Compaction pressures, MPa, finite.
    initial_density : float, optional
        rho0 of the double-log law, in (0, 1); default the first point's relative density.
        Ignored by the other laws.
    rho_min, rho_max : float, optional
        Fit only points with rho_min <= rho <= rho_max.
    p_min, p_max : float, optional
        Fit only points with p_min <= P <= p_max (MPa).
    confidence : float
        Two-sided confidence level of the intervals, in (0, 1).

    Returns
    -------
    FitResult

    Raises
    ------
    FitError
        Mismatched or empty arrays, non-finite values, rho <= 0, a bad rho0, range or confidence,
        fewer than 3 usable points, or usable points with one pressure or one density only.
    """
    rho = _as_vector(relative_density, "relative_density")
    p = _as_vector(pressure, "pressure")
    if len(rho) != len(p):
        raise FitError(f"relative_density has {len(rho)} values but pressure has {len(p)}")
    if np.any(rho <= 0.0):
        raise FitError(f"relative densities must be > 0 (found {rho.min()!r})")
    if not 0.0 < confidence < 1.0:
        raise FitError(f"confidence must be in (0, 1), got {confidence!r}")
    rho0 = None
    if law.uses_initial_density:
        rho0 = float(rho[0]) if initial_density is None else float(initial_density)
        if not 0.0 < rho0 < 1.0:
            raise FitError(f"the initial density rho0 must be in (0, 1), got {rho0!r}")
    keep, dropped = _select(rho, p, rho0, (rho_min, rho_max), (p_min, p_max))
    rho, p = rho[keep], p[keep]
    if len(p) < 3:
        reasons = ", ".join(f"{k}: {v}" for k, v in dropped.items() if v) or "none"
        raise FitError(
            f"only {len(p)} usable points of {len(keep)} for the {law.name} law "
            f"(dropped: {reasons}); at least 3 are needed"
        )
    if p.max() - p.min() <= 1e-12 * p.max():
        raise FitError(f"all usable points have the same pressure ({p[0]!r} MPa): no slope")
    if rho.max() == rho.min():
        raise FitError(f"all usable points have the same relative density ({rho[0]!r})")
    line = fit_line(law.abscissa(p), law.ordinate(rho, rho0), confidence)
    if line.slope == 0.0:
        raise FitError(f"the {law.name} line has zero slope: its parameters are undefined")
    return FitResult(law, law.parameters(line), line, confidence, rho, p, dropped, rho0)


def fit_heckel(relative_density: np.ndarray, pressure: np.ndarray, **options) -> FitResult:
    """Heckel fit, ln(1/(1 - rho)) = K P + A; options as in :func:`fit_law`."""
    return fit_law(HECKEL, relative_density, pressure, **options)


def fit_double_log(relative_density: np.ndarray, pressure: np.ndarray, **options) -> FitResult:
    """Double-log fit, m log10 ln[...] = log10 P - log10 M; options as in :func:`fit_law`."""
    return fit_law(DOUBLE_LOG, relative_density, pressure, **options)


def fit_panelli(relative_density: np.ndarray, pressure: np.ndarray, **options) -> FitResult:
    """Panelli–Ambrozio fit, ln(1/(1 - rho)) = A sqrt(P) + B; options as in :func:`fit_law`."""
    return fit_law(PANELLI, relative_density, pressure, **options)


def _as_vector(values, name: str) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FitError(f"{name} must be numbers") from None
    if array.ndim != 1 or len(array) == 0:
        raise FitError(f"{name} must be a non-empty 1-D array, got shape {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array))
    if len(bad):
        raise FitError(f"{name} holds {len(bad)} non-finite values (NaN or inf), first at {bad[0]}")
    return array


def _select(rho, p, rho0, rho_range, p_range) -> tuple[np.ndarray, dict[str, int]]:
    """Mask of usable points and the count dropped per reason (first reason met counts)."""
    for name, (low, high) in (("rho", rho_range), ("P", p_range)):
        for bound in (low, high):
            if bound is not None and not np.isfinite(bound):
                raise FitError(f"the {name} range bounds must be finite, got {bound!r}")
        if low is not None and high is not None and low > high:
            raise FitError(f"{name}_min = {low!r} is above {name}_max = {high!r}")
    tests = {"P <= 0": p <= 0.0, "rho >= 1": rho >= 1.0}
    if rho0 is not None:
        tests["rho <= rho0"] = rho <= rho0
    outside = np.zeros(len(p), dtype=bool)
    for values, (low, high) in ((rho, rho_range), (p, p_range)):
        if low is not None:
            outside |= values < low
        if high is not None:
            outside |= values > high
    tests["outside range"] = outside
    keep = np.ones(len(p), dtype=bool)
    dropped = {}
    for reason, refused in tests.items():
        dropped[reason] = int(np.count_nonzero(keep & refused))
        keep &= ~refused
    return keep, dropped
