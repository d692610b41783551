"""Energy budget of a run from its history: where the punch work went, and what is unaccounted.

Balance: external work W = internal energy (elastic + plastic) + kinetic energy + frictional
dissipation + any further energy or dissipation columns the solver writes (e.g. a stabilisation
or contact energy: numeric extra columns whose name contains ``energy`` or ``dissipation``,
except ``*_error`` columns such as the solver's energy-balance error).
The residual W - sum(terms) measures how well the run conserves energy. Units as the history:
N mm per mm of thickness in 2D (mJ/mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.analysis.snapshots import AnalysisError
from mpfem.results.recorder import HISTORY_COLUMNS

CORE_TERMS = ("internal_energy", "kinetic_energy", "friction_dissipation")
# 1 N mm / 1 tonne = 1e-3 J / 1e6 g
J_PER_G_PER_N_MM_PER_TONNE = 1e-9


@dataclass(frozen=True, eq=False)
class EnergyBudget:
    """Energy terms against time.

    Attributes
    ----------
    time_s : ndarray, shape (n_rows,)
        Time, s.
    stage : tuple of str
        Stage of each row.
    external_work : ndarray, shape (n_rows,)
        Work done by the punches, history units.
    terms : dict of str -> ndarray (n_rows,)
        Each stored or dissipated energy, history units (core terms first, then extras).
    """

    time_s: np.ndarray
    stage: tuple[str, ...]
    external_work: np.ndarray
    terms: dict[str, np.ndarray]

    @property
    def residual(self) -> np.ndarray:
        """External work minus the sum of all terms, history units, shape (n_rows,)."""
        return self.external_work - sum(self.terms.values())

    def relative_residual(self) -> float:
        """Largest |residual| over the largest |external work| (NaN when no work is done)."""
        scale = float(np.max(np.abs(self.external_work), initial=0.0))
        if scale == 0.0:
            return float("nan")
        return float(np.max(np.abs(self.residual)) / scale)


def energy_budget(rows: list[dict]) -> EnergyBudget:
    """The energy budget of history rows (as from :func:`mpfem.results.files.read_history`)."""
    if not rows:
        raise AnalysisError("the history has no rows")
    needed = ("time_s", "external_work", *CORE_TERMS)
    missing = [c for c in needed if c not in rows[0]]
    if missing:
        raise AnalysisError(f"the history lacks the energy columns {missing}")
    extras = [
        name
        for name in rows[0]
        if name not in HISTORY_COLUMNS
        and ("energy" in name or "dissipation" in name)
        and not name.endswith("_error")  # a solver's own balance check is not an energy
        and all(isinstance(row.get(name), (int, float)) for row in rows)
    ]

    def column(name):
        values = [row.get(name) for row in rows]
        if any(isinstance(v, str) or v is None for v in values):
            raise AnalysisError(f"history column {name!r} holds non-numeric cells")
        return np.array(values, dtype=float)

    return EnergyBudget(
        time_s=column("time_s"),
        stage=tuple(str(row.get("stage", "")) for row in rows),
        external_work=column("external_work"),
        terms={name: column(name) for name in (*CORE_TERMS, *extras)},
    )


def energy_per_mass(work: float | np.ndarray, mass: float) -> float | np.ndarray:
    """Energy per unit mass E_m, J/g, from work (N mm) and mass (tonne), both per unit thickness
    in 2D (the thickness cancels)."""
    if not mass > 0.0:
        raise AnalysisError(f"mass must be positive, got {mass}")
    return np.asarray(work, dtype=float) * J_PER_G_PER_N_MM_PER_TONNE / mass
