"""Ordinary least squares of a straight line y = slope x + intercept, with t-based intervals.

All three compaction laws of :mod:`mpfem.fits` are straight lines in transformed variables; this
module fits that line and gives the parameter covariance

    s^2 = SS_res / (n - 2),   var(slope) = s^2 / Sxx,   var(intercept) = s^2 (1/n + x̄^2 / Sxx),
    cov(slope, intercept) = -x̄ s^2 / Sxx,   Sxx = Σ (x - x̄)^2,

and the Student-t quantile with n - 2 degrees of freedom for two-sided intervals. Under
independent Gaussian errors in y of equal variance these intervals are exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class LineFit:
    """A least-squares straight line and its statistics.

    Attributes
    ----------
    slope, intercept : float
        The fitted line y = slope x + intercept (units of y/x and of y).
    covariance : ndarray, shape (2, 2)
        Covariance of (slope, intercept), estimated from the residual variance.
    residuals : ndarray, shape (n,)
        y - (slope x + intercept).
    r_squared : float
        1 - SS_res / SS_tot.
    t_quantile : float
        Two-sided Student-t quantile for the confidence level, n - 2 degrees of freedom.
    """

    slope: float
    intercept: float
    covariance: np.ndarray
    residuals: np.ndarray
    r_squared: float
    t_quantile: float

    @property
    def slope_error(self) -> float:
        """Standard error of the slope."""
        return float(np.sqrt(self.covariance[0, 0]))

    @property
    def intercept_error(self) -> float:
        """Standard error of the intercept."""
        return float(np.sqrt(self.covariance[1, 1]))


def fit_line(x: np.ndarray, y: np.ndarray, confidence: float) -> LineFit:
    """Least-squares line through (x, y) with its covariance and t quantile.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
        Finite abscissae (not all equal) and ordinates (not all equal), n >= 3; the caller
        checks this.
    confidence : float
        Two-sided confidence level in (0, 1), e.g. 0.95.

    Returns
    -------
    LineFit
    """
    n = len(x)
    x_mean, y_mean = x.mean(), y.mean()
    dx = x - x_mean
    sxx = float(dx @ dx)
    slope = float(dx @ (y - y_mean)) / sxx
    intercept = float(y_mean - slope * x_mean)
    residuals = y - (slope * x + intercept)
    ss_res = float(residuals @ residuals)
    ss_tot = float((y - y_mean) @ (y - y_mean))
    s2 = ss_res / (n - 2)
    covariance = s2 * np.array(
        [[1.0 / sxx, -x_mean / sxx], [-x_mean / sxx, 1.0 / n + x_mean**2 / sxx]]
    )
    t_quantile = float(stats.t.ppf(0.5 + 0.5 * confidence, n - 2))
    return LineFit(slope, intercept, covariance, residuals, 1.0 - ss_res / ss_tot, t_quantile)
