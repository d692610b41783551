"""Mixtures: assign materials to particles by mass fraction (densities in g/cm^3).

Exact mass fractions F_j hold when each material's solid measure (area in 2D, volume in 3D) is
V_j = V phi_j with the volume fractions phi_j = (F_j / rho_j) / sum_k (F_k / rho_k). The particles
are put in a random (seeded) order, and material j takes the consecutive run of them whose
cumulative measure ends nearest V (phi_1 + ... + phi_j); materials go in sorted name order.
Each run boundary is then off by at most half a particle. For two materials A, B this is the best
possible count: the mass error g = M_A - F_A M grows by (1 - F_A) m_A + F_A m_B <= max particle
mass per particle moved from B to A, and nearest-boundary minimises |g|, so
|M_A - F_A M| <= half the heaviest particle's mass. With more materials each boundary is still
within half a particle, so each material's mass is within about one particle's mass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FRACTION_SUM_TOLERANCE = 1e-6


@dataclass(frozen=True)
class MaterialAssignment:
    """Result of :func:`assign_by_mass`.

    Parameters
    ----------
    material : ndarray of str, shape (N,)
        Material of each particle, in the order of the diameters given.
    target_fractions, realised_fractions : dict
        Mass fractions asked for and obtained, per material.
    counts : dict
        Number of particles of each material.
    densities : dict
        Density of each material, g/cm^3.
    """

    material: np.ndarray
    target_fractions: dict[str, float]
    realised_fractions: dict[str, float]
    counts: dict[str, int]
    densities: dict[str, float]

    def to_meta(self) -> dict[str, object]:
        """JSON-ready description of the mixture."""
        return {
            "target_mass_fractions": dict(self.target_fractions),
            "realised_mass_fractions": dict(self.realised_fractions),
            "counts": dict(self.counts),
            "densities_g_cm3": dict(self.densities),
        }


def _check_fractions(
    mass_fractions: dict[str, float], densities: dict[str, float]
) -> tuple[list[str], np.ndarray, np.ndarray]:
    if not mass_fractions:
        raise ValueError("no mass fractions given")
    names = sorted(mass_fractions)
    if any(not isinstance(name, str) or not name for name in names):
        raise ValueError("material names must be non-empty strings")
    fractions = np.array([float(mass_fractions[m]) for m in names])
    if np.any(~np.isfinite(fractions)) or np.any(fractions < 0.0):
        raise ValueError(f"mass fractions must be non-negative, got {mass_fractions}")
    if abs(fractions.sum() - 1.0) > FRACTION_SUM_TOLERANCE:
        raise ValueError(
            f"mass fractions must sum to 1 (within {FRACTION_SUM_TOLERANCE:g}), "
            f"they sum to {fractions.sum():.9g}"
        )
    missing = [m for m in names if m not in densities]
    if missing:
        raise ValueError(f"no density given for material(s) {', '.join(missing)}")
    rho = np.array([float(densities[m]) for m in names])
    if np.any(~np.isfinite(rho)) or np.any(rho <= 0.0):
        raise ValueError(f"densities must be positive and finite (g/cm^3), got {densities}")
    return names, fractions, rho


def assign_by_mass(
    diameters: np.ndarray | list[float],
    mass_fractions: dict[str, float],
    densities: dict[str, float],
    rng: np.random.Generator,
    dim: int = 2,
) -> MaterialAssignment:
    """Give each particle a material so the mass fractions come as close as counts allow.

    Parameters
    ----------
    diameters : array_like, shape (N,)
        Particle diameters, mm.
    mass_fractions : dict
        Target mass fraction of each material, non-negative, summing to 1 (within 1e-6).
    densities : dict
        Density of each material, g/cm^3 (every material of ``mass_fractions`` needs one).
    rng : numpy.random.Generator
        Draws the random order of the particles.
    dim : int
        2: particle measure is the disc area (mass per unit thickness); 3: the sphere volume.

    Returns
    -------
    MaterialAssignment
        Labels, target and realised mass fractions, counts, densities.
    """
    d = np.asarray(diameters, dtype=float).ravel()
    if d.size == 0 or np.any(~np.isfinite(d)) or np.any(d <= 0.0):
        raise ValueError("diameters must be a non-empty list of positive finite numbers (mm)")
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    names, fractions, rho = _check_fractions(mass_fractions, densities)
    measure = d**dim
    phi = fractions / rho / np.sum(fractions / rho)
    order = rng.permutation(d.size)
    cumulative = np.concatenate([[0.0], np.cumsum(measure[order])])
    targets = np.cumsum(phi)[:-1] * cumulative[-1]
    # Nearest boundary in cumulative measure (ties to the lower count).
    upper = np.clip(np.searchsorted(cumulative, targets), 1, d.size)
    nearer_lower = targets - cumulative[upper - 1] <= cumulative[upper] - targets
    bounds = np.concatenate([[0], np.where(nearer_lower, upper - 1, upper), [d.size]])
    index = np.empty(d.size, dtype=int)
    for k in range(len(names)):
        index[order[bounds[k] : bounds[k + 1]]] = k
    material = np.array(names)[index]
    mass = rho[index] * measure
    realised = {m: float(mass[index == k].sum() / mass.sum()) for k, m in enumerate(names)}
    return MaterialAssignment(
        material=material,
        target_fractions={m: float(f) for m, f in zip(names, fractions, strict=True)},
        realised_fractions=realised,
        counts={m: int(np.sum(index == k)) for k, m in enumerate(names)},
        densities={m: float(r) for m, r in zip(names, rho, strict=True)},
    )
