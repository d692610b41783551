"""Particle diameter samplers (mm): monodisperse, Gaussian fitted to D10/D50/D90, bimodal, explicit.

Every sampler that draws random numbers takes a :class:`numpy.random.Generator`, so the same
generator state gives the same diameters. Quantiles are number-based (the fraction of particles,
not of mass, finer than the given diameter), as in ti64-hvc-2d3d, Table 1.

Gaussian fit: the three quantiles D10, D50, D90 of a normal distribution N(mean, std) are
``mean + z * std`` with ``z = (-1.2816, 0, +1.2816)``. Least squares on the three equations gives
``mean = (D10 + D50 + D90) / 3`` and ``std = (D90 - D10) / (2 * 1.2816)`` (the z values sum to 0).
A skewed powder (ti64-hvc-2d3d: 102/152/226 um, D90 - D50 > D50 - D10) cannot match all three;
the fit residuals are reported. Samples are drawn from the normal law truncated to
[minimum, maximum] by rejection (drawing again), never by clipping, which would pile particles up
at the cut-offs. Default cut-offs: ``minimum = max(2 D10 - D50, D10 / 2)`` (one D10-to-D50 span
below D10, but never below D10 / 2 so that diameters stay positive and no tiny particle appears,
as the paper's "low cut-off"), ``maximum = 2 D90 - D50`` (one D50-to-D90 span above D90).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr, ndtri

# Standard normal quantile of 0.9: D10 and D90 lie 1.2816 standard deviations from the median.
Z90 = float(ndtri(0.9))
_MAX_REJECTION_ROUNDS = 1000


def _check_count(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the number of particles must be an integer >= 1, got {n!r}")
    return int(n)


def _check_length(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite diameter (mm), got {value}")
    return value


def monodisperse(n: int, diameter: float) -> np.ndarray:
    """``n`` equal diameters (mm), shape (n,)."""
    n = _check_count(n)
    return np.full(n, _check_length("diameter", diameter))


def explicit(diameters: np.ndarray | list[float]) -> np.ndarray:
    """Validated copy of a given list of diameters (mm), shape (N,)."""
    d = np.array(diameters, dtype=float).ravel()
    if d.size == 0:
        raise ValueError("the list of diameters is empty")
    bad = np.flatnonzero(~np.isfinite(d) | (d <= 0.0))
    if bad.size:
        raise ValueError(f"diameter {bad[0]} must be positive and finite, got {d[bad[0]]}")
    return d


def bimodal(
    n: int,
    small_diameter: float,
    large_diameter: float,
    large_number_fraction: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Two diameters (mm) with a given number fraction of large particles, in random order.

    The count of large particles is ``round(large_number_fraction * n)``; the order is a
    permutation drawn from ``rng``. Returns shape (n,).
    """
    n = _check_count(n)
    small = _check_length("small_diameter", small_diameter)
    large = _check_length("large_diameter", large_diameter)
    if not small < large:
        raise ValueError(f"small_diameter {small} must be below large_diameter {large}")
    fraction = float(large_number_fraction)
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"large_number_fraction must lie in [0, 1], got {fraction}")
    n_large = round(fraction * n)
    d = np.where(np.arange(n) < n_large, large, small)
    return d[rng.permutation(n)]


@dataclass(frozen=True)
class GaussianSizes:
    """Normal diameter distribution truncated to [minimum, maximum] (all in mm).

    Parameters
    ----------
    mean, std : float
        Mean and standard deviation of the untruncated normal law, mm.
    minimum, maximum : float
        Cut-offs, mm; samples outside are drawn again.
    targets : tuple of float or None
        The (D10, D50, D90) the law was fitted to, mm, when built by :meth:`from_quantiles`.
    """

    mean: float
    std: float
    minimum: float
    maximum: float
    targets: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("mean", "std", "minimum", "maximum"):
            _check_length(name, getattr(self, name))
        if not self.minimum < self.maximum:
            raise ValueError(
                f"cut-off minimum {self.minimum} must be below maximum {self.maximum} (mm)"
            )
        if self.acceptance < 1e-3:
            raise ValueError(
                f"the cut-offs [{self.minimum}, {self.maximum}] mm keep only "
                f"{self.acceptance:.2g} of the normal law N({self.mean}, {self.std}): "
                "widen them"
            )

    @classmethod
    def from_quantiles(
        cls,
        d10: float,
        d50: float,
        d90: float,
        minimum: float | None = None,
        maximum: float | None = None,
    ) -> GaussianSizes:
        """Least-squares normal fit to number-based D10 < D50 < D90 (mm); see module docstring."""
        d10, d50, d90 = (_check_length(k, v) for k, v in (("D10", d10), ("D50", d50), ("D90", d90)))
        if not d10 < d50 < d90:
            raise ValueError(f"need D10 < D50 < D90, got {d10}, {d50}, {d90} mm")
        mean = (d10 + d50 + d90) / 3.0
        std = (d90 - d10) / (2.0 * Z90)
        lo = max(2.0 * d10 - d50, 0.5 * d10) if minimum is None else float(minimum)
        hi = 2.0 * d90 - d50 if maximum is None else float(maximum)
        return cls(mean=mean, std=std, minimum=lo, maximum=hi, targets=(d10, d50, d90))

    @property
    def acceptance(self) -> float:
        """Probability that a normal draw lies within the cut-offs."""
        a, b = (np.array([self.minimum, self.maximum]) - self.mean) / self.std
        return float(ndtr(b) - ndtr(a))

    def quantiles(self, probabilities: np.ndarray | list[float]) -> np.ndarray:
        """Quantiles (mm) of the truncated law at number fractions ``probabilities`` in [0, 1]."""
        p = np.asarray(probabilities, dtype=float)
        if np.any((p < 0.0) | (p > 1.0)):
            raise ValueError("probabilities must lie in [0, 1]")
        lo = ndtr((self.minimum - self.mean) / self.std)
        return self.mean + self.std * ndtri(lo + p * self.acceptance)

    def fit_residuals(self) -> tuple[float, float, float] | None:
        """Fitted minus target (D10, D50, D90) of the untruncated law, mm (None without targets)."""
        if self.targets is None:
            return None
        z = np.array([-Z90, 0.0, Z90])
        return tuple(float(v) for v in self.mean + z * self.std - np.array(self.targets))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``n`` diameters (mm) from the truncated law, shape (n,)."""
        n = _check_count(n)
        out = np.empty(0)
        for _ in range(_MAX_REJECTION_ROUNDS):
            need = n - out.size
            if need <= 0:
                break
            draw = rng.normal(self.mean, self.std, size=int(need / self.acceptance) + 16)
            keep = draw[(draw >= self.minimum) & (draw <= self.maximum)]
            out = np.concatenate([out, keep[:need]])
        if out.size < n:
            raise RuntimeError(f"rejection sampling drew only {out.size} of {n} diameters")
        return out

    def to_meta(self) -> dict[str, object]:
        """JSON-ready description: law, fitted mean/std, cut-offs, targets and fit residuals."""
        meta: dict[str, object] = {
            "law": "gaussian_truncated",
            "mean_mm": self.mean,
            "std_mm": self.std,
            "minimum_mm": self.minimum,
            "maximum_mm": self.maximum,
        }
        if self.targets is not None:
            meta["target_D10_D50_D90_mm"] = list(self.targets)
            meta["fit_residuals_mm"] = list(self.fit_residuals())
        return meta


def gaussian(
    n: int,
    d10: float,
    d50: float,
    d90: float,
    rng: np.random.Generator,
    minimum: float | None = None,
    maximum: float | None = None,
) -> tuple[np.ndarray, GaussianSizes]:
    """``n`` diameters (mm) from the truncated normal fitted to D10/D50/D90, and the fitted law."""
    law = GaussianSizes.from_quantiles(d10, d50, d90, minimum=minimum, maximum=maximum)
    return law.sample(n, rng), law
