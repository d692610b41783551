"""Energy budget from history rows."""

import numpy as np
import pytest

from mpfem.analysis import AnalysisError, energy_budget, energy_per_mass
from mpfem.results import HISTORY_COLUMNS


def _rows(n=5, leak=0.0):
    rows = []
    for k in range(n):
        row = {c: 0.0 for c in HISTORY_COLUMNS}
        internal, kinetic, friction, stabilisation = 3.0 * k, 0.1 * k, 0.5 * k, 0.05 * k
        row.update(
            step=k,
            time_s=0.01 * k,
            stage="load",
            internal_energy=internal,
            kinetic_energy=kinetic,
            friction_dissipation=friction,
            external_work=internal + kinetic + friction + stabilisation + leak * k,
            stabilisation_energy=stabilisation,
            iterations=4,
        )
        rows.append(row)
    return rows


def test_balanced_history_has_zero_residual_with_extra_terms():
    """W = U + K + D + stabilisation row by row: the extra column is found as a term and the
    residual is zero (1e-12, round-off of the sums)."""
    budget = energy_budget(_rows())
    assert list(budget.terms) == [
        "internal_energy",
        "kinetic_energy",
        "friction_dissipation",
        "stabilisation_energy",
    ]
    np.testing.assert_allclose(budget.residual, 0.0, atol=1e-12)
    assert budget.relative_residual() == pytest.approx(0.0, abs=1e-12)


def test_unbalanced_history_residual_is_the_leak():
    """An energy leak of 0.2 per step shows as residual 0.2 k and relative residual
    0.8 / W_max (1e-12)."""
    budget = energy_budget(_rows(leak=0.2))
    np.testing.assert_allclose(budget.residual, 0.2 * np.arange(5), atol=1e-12)
    assert budget.relative_residual() == pytest.approx(0.8 / budget.external_work[-1], rel=1e-12)


def test_energy_per_mass_units_and_errors():
    """1 N mm of work on 1 g (1e-6 tonne) is 1e-3 J/g (unit conversion, 1e-12 rel.); missing energy
    columns and a zero mass are refused."""
    assert energy_per_mass(1.0, 1e-6) == pytest.approx(1e-3, rel=1e-12)
    with pytest.raises(AnalysisError, match="mass"):
        energy_per_mass(1.0, 0.0)
    with pytest.raises(AnalysisError, match="external_work"):
        energy_budget([{"time_s": 0.0}])
    with pytest.raises(AnalysisError, match="no rows"):
        energy_budget([])


def test_balance_error_column_is_not_a_term():
    """A solver's ``energy_balance_error`` column reports the residual, it is not an energy:
    adding one leaves the terms and the zero residual (1e-12) unchanged."""
    rows = [row | {"energy_balance_error": 7.0} for row in _rows()]
    budget = energy_budget(rows)
    assert "energy_balance_error" not in budget.terms
    np.testing.assert_allclose(budget.residual, 0.0, atol=1e-12)
