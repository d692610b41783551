"""Measured quantities of a compaction (DESIGN.md section 2) and the energy ledger.

- relative density rho = A_s / (W h): A_s the initial meshed particle area (the solid), W the die
  width, h the current top punch height; the current-mesh area gives ``relative_density_mesh``
  (they differ by the elastic volume change only); in 3D V_s / (A_p h), V_s the solid volume
  and A_p the punch area;
- punch pressure = vertical force of the compact on the top punch / W (MPa, 2D per unit
  thickness), bottom pressure likewise on the bottom punch;
- true strain ln(h0 / h);
- energies per unit thickness (N mm / mm), accumulated by the trapezoidal rule over each step
  dx = x_{n+1} - x_n:
  internal W_int += 1/2 (f_int,n + f_int,n+1) . dx (stress power: elastic + plastic, plus
  hourglass in the explicit element), contact work on the nodes W_c += 1/2 (f_c,n + f_c,n+1) . dx,
  external (punch) work W_ext += 1/2 (F_n + F_n+1) dd (F the top punch force, dd its travel),
  penalty energy (stored in the penalty springs, normal and the stick / slip law's tangential
  one, current), friction dissipation
  D_f = W_ext - W_c - E_pen (the contact interaction, punch included, stores E_pen and
  dissipates D_f), kinetic 1/2 v . M v. Balance: W_c = W_int + E_kin + D_num, D_num the energy
  taken by the stabilisation (implicit) or bulk viscosity (explicit); its residual is reported.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4, ElementType


def relative_density(solid_area: float, width: float, height: float) -> float:
    """Box relative density A_s / (W h) (mm^2, mm, mm)."""
    return solid_area / (width * height)


def mesh_area(nodes: np.ndarray, elements: np.ndarray, element: ElementType = QUAD4) -> float:
    """Current meshed solid measure: area (Quad4, mm^2) or volume (Hex8, mm^3)."""
    return float(element_measures(element, nodes, elements).sum())


def von_mises(stress: np.ndarray) -> np.ndarray:
    """Von Mises stress (MPa) of plane-strain stresses [s11, s22, s33, s12], shape (..., 4),
    or of 3D stresses [s11, s22, s33, s12, s23, s13], shape (..., 6)."""
    if stress.shape[-1] == 6:
        s11, s22, s33, s12, s23, s13 = np.moveaxis(stress, -1, 0)
        shear = s12**2 + s23**2 + s13**2
        return np.sqrt(0.5 * ((s11 - s22) ** 2 + (s22 - s33) ** 2 + (s33 - s11) ** 2) + 3.0 * shear)
    s11, s22, s33, s12 = np.moveaxis(stress, -1, 0)
    return np.sqrt(0.5 * ((s11 - s22) ** 2 + (s22 - s33) ** 2 + (s33 - s11) ** 2) + 3.0 * s12**2)


def mean_pressure(stress: np.ndarray) -> np.ndarray:
    """Pressure -trace(sigma) / 3 (MPa) of stresses [s11, s22, s33, ...], shape (..., 4) or
    (..., 6)."""
    return -(stress[..., 0] + stress[..., 1] + stress[..., 2]) / 3.0


def element_fields(
    stress: np.ndarray, plastic_strain: np.ndarray, weights: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """Element averages over Gauss points of von Mises, pressure and plastic strain.

    Parameters
    ----------
    stress : (m, c) or (m, g, c) Cauchy stress per element (Gauss point), MPa, c = 4
        (plane strain) or 6 (3D).
    plastic_strain : (m,) or (m, g) equivalent plastic strain.
    weights : (g,) the element type's Gauss weights (the average in the reference element);
        None, or a stress of one point per element (the explicit one-point quad): equal
        weights, exact for Quad4 and Hex8, whose weights are all 1.
    """
    if stress.ndim == 2:
        stress = stress[:, None, :]
        plastic_strain = plastic_strain[:, None]
    if weights is None or len(weights) != stress.shape[1]:
        weights = np.ones(stress.shape[1])
    share = np.asarray(weights, dtype=float) / np.sum(weights)
    return {
        "von_mises": von_mises(stress) @ share,
        "equivalent_plastic_strain": plastic_strain @ share,
        "pressure": mean_pressure(stress) @ share,
    }


@dataclass
class EnergyLedger:
    """Accumulated energies per unit thickness, N mm / mm (see the module docstring)."""

    internal: float = 0.0
    contact_work: float = 0.0
    external: float = 0.0
    numerical: float = 0.0
    kinetic: float = 0.0
    penalty: float = 0.0

    @property
    def friction(self) -> float:
        """Friction dissipation D_f = W_ext - W_c - E_pen."""
        return self.external - self.contact_work - self.penalty

    @property
    def balance_error(self) -> float:
        """W_c - W_int - E_kin - D_num (zero up to the time integration error)."""
        return self.contact_work - self.internal - self.kinetic - self.numerical

    def advance(
        self,
        displacement: np.ndarray,
        internal: tuple[np.ndarray, np.ndarray],
        contact: tuple[np.ndarray, np.ndarray],
        punch: tuple[float, float],
        punch_travel: float,
        numerical: float,
        kinetic: float,
        penalty: float,
    ) -> None:
        """Add one step: dx (n, 2) mm, (f_n, f_n+1) pairs of internal and contact forces (n, 2),
        top punch forces (F_n, F_n+1) N/mm, punch travel increment mm, the numerical dissipation
        of the step, and the current kinetic and penalty energies."""
        self.internal += 0.5 * float(np.sum((internal[0] + internal[1]) * displacement))
        self.contact_work += 0.5 * float(np.sum((contact[0] + contact[1]) * displacement))
        self.external += 0.5 * (punch[0] + punch[1]) * punch_travel
        self.numerical += numerical
        self.kinetic = kinetic
        self.penalty = penalty

    def to_dict(self) -> dict[str, float]:
        """The stored fields (for checkpoints)."""
        return asdict(self)
