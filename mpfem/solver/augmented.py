"""The augmented-Lagrangian (Uzawa) outer loop around the solve of one increment.

The increment is solved with the contact multipliers lambda held fixed; lambda <- p (the
contact pressures of the converged solution) and the solve is repeated until the largest
penetration is at most the tolerance (Wriggers, "Computational Contact Mechanics", sec. 6.3.2):
each update shrinks the penetration roughly by the ratio of the local structural compliance to
the penalty compliance. After ``max_updates`` updates the last solution is accepted as it is
(the implicit compaction increment goes on with the penetration it has; its history reports
``max_penetration``). This module knows no mesh and no contact law: the caller's contact
state and result types carry the multipliers.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol


class MultiplierState(Protocol):
    """A contact history whose multipliers can be set to the pressures of a contact result
    (the result has ``max_penetration_fraction``: largest penetration / local element size)."""

    def with_multipliers(self, result: Any) -> MultiplierState:
        """The same history with every multiplier set to the pressures of ``result``."""
        ...


def augmented_lagrangian(
    solve: Callable[[MultiplierState], tuple[Any, Any]],
    state: MultiplierState,
    penetration_tolerance: float,
    max_updates: int,
) -> tuple[Any, Any, int]:
    """Uzawa iterations: solve, update the multipliers, solve again until the penetration fits.

    Parameters
    ----------
    solve : contact state -> (contact result at the converged solution, solution)
        Solves the increment with the multipliers of the given state held fixed.
    state : MultiplierState
        Contact history at the start of the increment (its multipliers are the first guess).
    penetration_tolerance : float
        Largest accepted penetration, as a fraction of the local element size.
    max_updates : int
        Most multiplier updates (0: one solve, the pure penalty).

    Returns
    -------
    (result, solution, updates): the last contact result and solution, and the number of
    multiplier updates made (``max_updates`` where the tolerance was not reached: the last
    solution is accepted).
    """
    if int(max_updates) != max_updates or max_updates < 0:
        raise ValueError(f"max_updates must be an integer >= 0, got {max_updates!r}")
    current = state
    updates = 0
    result, solution = solve(current)
    # "not <=": a NaN penetration is not within the tolerance either
    while updates < max_updates and not result.max_penetration_fraction <= penetration_tolerance:
        current = current.with_multipliers(result)
        updates += 1
        result, solution = solve(current)
    return result, solution, updates
