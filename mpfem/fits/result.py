"""The outcome of a compaction-law fit: :class:`Parameter`, :class:`Law`, :class:`FitResult`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mpfem.fits.regression import LineFit


class FitError(ValueError):
    """Input that a compaction law cannot be fitted to (named in the message)."""


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter and its two-sided confidence interval.

    Attributes
    ----------
    name : str
        Symbol as in the law's equation (``K``, ``A``, ``m``, ``M``, ``B``).
    value : float
        Estimate, in ``unit``.
    lower, upper : float
        Confidence interval bounds, in ``unit``.
    unit : str
        ``"1/MPa"``, ``"MPa"``, ``"MPa^-1/2"`` or ``"-"`` (dimensionless).
    description : str
        What the parameter is.
    """

    name: str
    value: float
    lower: float
    upper: float
    unit: str
    description: str

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "value": self.value,
            "confidence_interval": [self.lower, self.upper],
            "unit": self.unit,
            "description": self.description,
        }


@dataclass(frozen=True)
class Law:
    """A compaction law written as a straight line y = slope x + intercept.

    Attributes
    ----------
    name : str
        Short name (``heckel``, ``doublelog``, ``panelli``).
    equation : str
        The law as written in the papers.
    x_label, y_label : str
        The linearising variables.
    abscissa : callable
        ``abscissa(P)``: pressure (MPa, > 0) -> x.
    ordinate : callable
        ``ordinate(rho, rho0)``: relative density -> y (``rho0`` unused by some laws).
    density : callable
        ``density(y, rho0)``: the inverse of ``ordinate``.
    parameters : callable
        ``parameters(line)``: the law's parameters with intervals from a :class:`LineFit`.
    interval_method : str
        How the parameters' intervals follow from the line's.
    uses_initial_density : bool
        Whether the law contains rho0 (and so refuses rho <= rho0).
    """

    name: str
    equation: str
    x_label: str
    y_label: str
    abscissa: Callable[[np.ndarray], np.ndarray]
    ordinate: Callable[[np.ndarray, float], np.ndarray]
    density: Callable[[np.ndarray, float], np.ndarray]
    parameters: Callable[[LineFit], tuple[Parameter, ...]]
    interval_method: str
    uses_initial_density: bool = False


@dataclass(frozen=True)
class FitResult:
    """A compaction law fitted to (relative density, pressure) points.

    Attributes
    ----------
    law : Law
        The law fitted.
    parameters : tuple of Parameter
        The law's parameters with ``confidence`` intervals.
    line : LineFit
        The underlying straight-line fit of y on x (see ``law.x_label``, ``law.y_label``).
    confidence : float
        Confidence level of the intervals (0.95 by default).
    relative_density : ndarray, shape (n_used,)
        Relative densities of the points used (-).
    pressure : ndarray, shape (n_used,)
        Pressures of the points used, MPa.
    dropped : dict of str to int
        Number of points dropped for each reason (``"P <= 0"``, ``"rho >= 1"``,
        ``"rho <= rho0"`` for the double-log law, ``"outside range"``), each point counted once,
        under the first reason it meets in that order.
    initial_density : float or None
        rho0 of the double-log law (None for the others).
    """

    law: Law
    parameters: tuple[Parameter, ...]
    line: LineFit
    confidence: float
    relative_density: np.ndarray
    pressure: np.ndarray
    dropped: dict[str, int]
    initial_density: float | None

    @property
    def r_squared(self) -> float:
        """Coefficient of determination of the linearised fit."""
        return self.line.r_squared

    @property
    def residuals(self) -> np.ndarray:
        """Residuals y - ŷ of the linearised fit, shape (n_used,), in units of ``law.y_label``."""
        return self.line.residuals

    @property
    def n_used(self) -> int:
        """Number of points fitted."""
        return len(self.pressure)

    @property
    def n_dropped(self) -> int:
        """Number of points left out (all reasons)."""
        return sum(self.dropped.values())

    def parameter(self, name: str) -> Parameter:
        """The parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        names = ", ".join(p.name for p in self.parameters)
        raise KeyError(f"the {self.law.name} law has no parameter {name!r} (it has {names})")

    def predict(self, pressure: float | np.ndarray) -> float | np.ndarray:
        """Relative density the fitted law gives at ``pressure`` (MPa, >= 0; scalar or array)."""
        p = np.asarray(pressure, dtype=float)
        if not np.all(np.isfinite(p)) or np.any(p < 0.0):
            raise FitError("predict needs finite pressures >= 0 MPa")
        with np.errstate(divide="ignore"):  # log10(0) = -inf is the P -> 0 limit of doublelog
            y = self.line.slope * self.law.abscissa(p) + self.line.intercept
        rho = self.law.density(y, self.initial_density)
        return float(rho) if rho.ndim == 0 else rho

    def to_dict(self) -> dict:
        """JSON-ready form: parameters with intervals and units, R^2, counts, ranges, residuals."""
        line = self.line
        return {
            "law": self.law.name,
            "equation": self.law.equation,
            "parameters": {p.name: p.to_dict() for p in self.parameters},
            "confidence_level": self.confidence,
            "interval_method": self.law.interval_method,
            "r_squared": line.r_squared,
            "n_used": self.n_used,
            "n_dropped": self.n_dropped,
            "dropped": dict(self.dropped),
            "initial_density": self.initial_density,
            "relative_density_range": [
                float(self.relative_density.min()),
                float(self.relative_density.max()),
            ],
            "pressure_range_MPa": [float(self.pressure.min()), float(self.pressure.max())],
            "regression": {
                "x": self.law.x_label,
                "y": self.law.y_label,
                "slope": line.slope,
                "intercept": line.intercept,
                "covariance_slope_intercept": line.covariance.tolist(),
                "t_quantile": line.t_quantile,
                "degrees_of_freedom": self.n_used - 2,
            },
            "points": {
                "relative_density": self.relative_density.tolist(),
                "pressure_MPa": self.pressure.tolist(),
                "residuals": line.residuals.tolist(),
            },
        }
