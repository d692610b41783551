"""Flow-stress laws for von Mises plasticity: parameter dataclasses, validation, NumPy flow stress.

All stresses and the Young's modulus are in MPa, strain rates in 1/s. Each law is a frozen
dataclass that validates itself on construction (``MaterialParameterError`` naming the
parameter), evaluates its flow stress ``sigma_y(ebar, ebardot)`` in NumPy and packs itself into
the float64 parameter vector read by the numba kernels (layout documented in
``mpfem.material.flow_stress``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from mpfem.material.flow_stress import (
    LAW_JOHNSON_COOK,
    LAW_LINEAR_HARDENING,
    LAW_PERFECTLY_PLASTIC,
    LAW_POWER,
    PARAMETER_COUNT,
)


class MaterialParameterError(ValueError):
    """A material parameter is missing, not a finite number or out of its admissible range."""


def _check_number(law: object, name: str, symbol: str) -> float:
    value = getattr(law, name)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise MaterialParameterError(
            f"{type(law).__name__}: {name} ({symbol}) must be a real number, got {value!r}"
        )
    value = float(value)
    if not math.isfinite(value):
        raise MaterialParameterError(
            f"{type(law).__name__}: {name} ({symbol}) must be finite, got {value}"
        )
    return value


def _refuse(law: object, name: str, symbol: str, condition: str, value: float) -> None:
    raise MaterialParameterError(
        f"{type(law).__name__}: {name} ({symbol}) must satisfy {condition}, got {value!r}"
    )


def _as_strain_arrays(ebar, ebardot) -> tuple[np.ndarray, np.ndarray]:
    ebar = np.asarray(ebar, dtype=np.float64)
    ebardot = np.asarray(ebardot, dtype=np.float64)
    if not (np.all(np.isfinite(ebar)) and np.all(ebar >= 0.0)):
        raise ValueError("equivalent plastic strain ebar must be finite and >= 0")
    if not (np.all(np.isfinite(ebardot)) and np.all(ebardot >= 0.0)):
        raise ValueError("equivalent plastic strain rate ebardot must be finite and >= 0 (1/s)")
    return ebar, ebardot


@dataclass(frozen=True)
class _IsotropicElasticBase:
    """Isotropic (Hencky) elasticity shared by every law.

    Parameters
    ----------
    youngs_modulus : float
        E in MPa, > 0.
    poisson_ratio : float
        nu, -1 < nu < 0.5.
    """

    youngs_modulus: float = field(metadata={"symbol": "E"})
    poisson_ratio: float = field(metadata={"symbol": "nu"})

    def __post_init__(self) -> None:
        for parameter in fields(self):
            _check_number(self, parameter.name, parameter.metadata["symbol"])
        if not self.youngs_modulus > 0.0:
            _refuse(self, "youngs_modulus", "E", "E > 0", self.youngs_modulus)
        if not -1.0 < self.poisson_ratio < 0.5:
            _refuse(self, "poisson_ratio", "nu", "-1 < nu < 0.5", self.poisson_ratio)
        self._validate()

    def _validate(self) -> None:
        """Law-specific range checks (overridden by each law)."""

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) in MPa."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def bulk_modulus(self) -> float:
        """K = E / (3 (1 - 2 nu)) in MPa."""
        return self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    def _pack(self, law_id: int, *law_parameters: float) -> np.ndarray:
        packed = np.zeros(PARAMETER_COUNT, dtype=np.float64)
        packed[0] = law_id
        packed[1] = self.youngs_modulus
        packed[2] = self.poisson_ratio
        packed[3 : 3 + len(law_parameters)] = law_parameters
        return packed


@dataclass(frozen=True)
class PerfectlyPlastic(_IsotropicElasticBase):
    """Perfect plasticity, sigma_y = sigma_y0.

    Parameters
    ----------
    youngs_modulus, poisson_ratio : float
        E (MPa) and nu.
    yield_stress : float
        sigma_y0 in MPa, > 0.
    """

    yield_stress: float = field(metadata={"symbol": "sigma_y0"})

    def _validate(self) -> None:
        if not self.yield_stress > 0.0:
            _refuse(self, "yield_stress", "sigma_y0", "sigma_y0 > 0", self.yield_stress)

    def flow_stress(self, ebar, ebardot=0.0) -> np.ndarray:
        """Flow stress in MPa for equivalent plastic strain ebar and rate ebardot (1/s)."""
        ebar, ebardot = _as_strain_arrays(ebar, ebardot)
        return np.broadcast_to(float(self.yield_stress), np.broadcast(ebar, ebardot).shape).copy()

    def pack(self) -> np.ndarray:
        """Packed (9,) float64 parameter vector [0, E, nu, sigma_y0, 0, 0, 0, 0, 0]."""
        return self._pack(LAW_PERFECTLY_PLASTIC, self.yield_stress)


@dataclass(frozen=True)
class LinearHardening(_IsotropicElasticBase):
    """Linear isotropic hardening, sigma_y = sigma_y0 + H ebar.

    Parameters
    ----------
    youngs_modulus, poisson_ratio : float
        E (MPa) and nu.
    yield_stress : float
        sigma_y0 in MPa, > 0.
    hardening_modulus : float
        H in MPa, >= 0 (softening is not supported).
    """

    yield_stress: float = field(metadata={"symbol": "sigma_y0"})
    hardening_modulus: float = field(metadata={"symbol": "H"})

    def _validate(self) -> None:
        if not self.yield_stress > 0.0:
            _refuse(self, "yield_stress", "sigma_y0", "sigma_y0 > 0", self.yield_stress)
        if not self.hardening_modulus >= 0.0:
            _refuse(self, "hardening_modulus", "H", "H >= 0", self.hardening_modulus)

    def flow_stress(self, ebar, ebardot=0.0) -> np.ndarray:
        """Flow stress in MPa for equivalent plastic strain ebar and rate ebardot (1/s)."""
        ebar, ebardot = _as_strain_arrays(ebar, ebardot)
        stress = self.yield_stress + self.hardening_modulus * ebar
        return np.broadcast_to(stress, np.broadcast(ebar, ebardot).shape).copy()

    def pack(self) -> np.ndarray:
        """Packed (9,) float64 parameter vector [1, E, nu, sigma_y0, H, 0, 0, 0, 0]."""
        return self._pack(LAW_LINEAR_HARDENING, self.yield_stress, self.hardening_modulus)


@dataclass(frozen=True)
class PowerLaw(_IsotropicElasticBase):
    """MSC Marc power law, sigma_y = C (eps0 + ebar)^n + D ebardot^k, eps0 = (C/E)^(1/(1-n)).

    eps0 is where the elastic line E eps meets C eps^n (papers cu-*, feal-3d).

    Parameters
    ----------
    youngs_modulus, poisson_ratio : float
        E (MPa) and nu.
    strength_coefficient : float
        C in MPa, > 0.
    hardening_exponent : float
        n, 0 <= n < 1.
    rate_coefficient : float
        D in MPa s^k, >= 0 (0: rate-insensitive, the default).
    rate_exponent : float
        k, > 0.
    """

    strength_coefficient: float = field(metadata={"symbol": "C"})
    hardening_exponent: float = field(metadata={"symbol": "n"})
    rate_coefficient: float = field(default=0.0, metadata={"symbol": "D"})
    rate_exponent: float = field(default=1.0, metadata={"symbol": "k"})

    def _validate(self) -> None:
        if not self.strength_coefficient > 0.0:
            _refuse(self, "strength_coefficient", "C", "C > 0", self.strength_coefficient)
        if not 0.0 <= self.hardening_exponent < 1.0:
            _refuse(self, "hardening_exponent", "n", "0 <= n < 1", self.hardening_exponent)
        if not self.rate_coefficient >= 0.0:
            _refuse(self, "rate_coefficient", "D", "D >= 0", self.rate_coefficient)
        if not self.rate_exponent > 0.0:
            _refuse(self, "rate_exponent", "k", "k > 0", self.rate_exponent)

    @property
    def initial_yield_strain(self) -> float:
        """eps0 = (C / E)^(1 / (1 - n)), dimensionless."""
        ratio = self.strength_coefficient / self.youngs_modulus
        return ratio ** (1.0 / (1.0 - self.hardening_exponent))

    def flow_stress(self, ebar, ebardot=0.0) -> np.ndarray:
        """Flow stress in MPa for equivalent plastic strain ebar and rate ebardot (1/s)."""
        ebar, ebardot = _as_strain_arrays(ebar, ebardot)
        strain_part = self.strength_coefficient * (self.initial_yield_strain + ebar) ** (
            self.hardening_exponent
        )
        return strain_part + self.rate_coefficient * ebardot**self.rate_exponent

    def pack(self) -> np.ndarray:
        """Packed (9,) float64 parameter vector [2, E, nu, C, n, eps0, D, k, 0]."""
        return self._pack(
            LAW_POWER,
            self.strength_coefficient,
            self.hardening_exponent,
            self.initial_yield_strain,
            self.rate_coefficient,
            self.rate_exponent,
        )


@dataclass(frozen=True)
class JohnsonCook(_IsotropicElasticBase):
    """Johnson-Cook without temperature, sigma_y = (A + B ebar^n)(1 + C ln(ebardot / ebardot0)).

    ebardot is floored at ebardot0, so the rate factor is never below 1 (paper ti64-hvc-2d3d).

    Parameters
    ----------
    youngs_modulus, poisson_ratio : float
        E (MPa) and nu.
    yield_stress : float
        A in MPa, >= 0.
    hardening_coefficient : float
        B in MPa, >= 0; A + B > 0.
    hardening_exponent : float
        n, >= 0.
    rate_sensitivity : float
        C, >= 0 (dimensionless).
    reference_strain_rate : float
        ebardot0 in 1/s, > 0.
    """

    yield_stress: float = field(metadata={"symbol": "A"})
    hardening_coefficient: float = field(metadata={"symbol": "B"})
    hardening_exponent: float = field(metadata={"symbol": "n"})
    rate_sensitivity: float = field(metadata={"symbol": "C"})
    reference_strain_rate: float = field(metadata={"symbol": "ebardot0"})

    def _validate(self) -> None:
        if not self.yield_stress >= 0.0:
            _refuse(self, "yield_stress", "A", "A >= 0", self.yield_stress)
        if not self.hardening_coefficient >= 0.0:
            _refuse(self, "hardening_coefficient", "B", "B >= 0", self.hardening_coefficient)
        if not self.yield_stress + self.hardening_coefficient > 0.0:
            _refuse(self, "hardening_coefficient", "B", "A + B > 0", self.hardening_coefficient)
        if not self.hardening_exponent >= 0.0:
            _refuse(self, "hardening_exponent", "n", "n >= 0", self.hardening_exponent)
        if not self.rate_sensitivity >= 0.0:
            _refuse(self, "rate_sensitivity", "C", "C >= 0", self.rate_sensitivity)
        if not self.reference_strain_rate > 0.0:
            _refuse(
                self,
                "reference_strain_rate",
                "ebardot0",
                "ebardot0 > 0",
                self.reference_strain_rate,
            )

    def flow_stress(self, ebar, ebardot=0.0) -> np.ndarray:
        """Flow stress in MPa for equivalent plastic strain ebar and rate ebardot (1/s)."""
        ebar, ebardot = _as_strain_arrays(ebar, ebardot)
        rate_ratio = np.maximum(ebardot, self.reference_strain_rate) / self.reference_strain_rate
        strain_part = self.yield_stress + self.hardening_coefficient * ebar**self.hardening_exponent
        return strain_part * (1.0 + self.rate_sensitivity * np.log(rate_ratio))

    def pack(self) -> np.ndarray:
        """Packed (9,) float64 parameter vector [3, E, nu, A, B, n, C, ebardot0, 0]."""
        return self._pack(
            LAW_JOHNSON_COOK,
            self.yield_stress,
            self.hardening_coefficient,
            self.hardening_exponent,
            self.rate_sensitivity,
            self.reference_strain_rate,
        )


FlowStressLaw = PerfectlyPlastic | LinearHardening | PowerLaw | JohnsonCook
"""Any of the supported von Mises flow-stress laws."""
