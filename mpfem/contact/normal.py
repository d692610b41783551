"""Normal laws: penalty pressure and the augmented-Lagrangian (Uzawa) outer loop.

p = <lambda - eps_N g>, lambda = 0 for the pure penalty (see mpfem.contact.settings). The Uzawa
loop solves an increment with fixed multipliers, sets lambda <- p from the converged solution and
repeats until the largest penetration is below the tolerance (Wriggers, "Computational Contact
Mechanics", sec. 6.3.2): each update shrinks the penetration roughly by the ratio of the local
structural compliance to the penalty compliance.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import njit

from mpfem.contact.settings import AugmentedLagrangianNormal, ContactParameterError
from mpfem.contact.state import ContactResult, ContactState


@njit(cache=True)
def normal_pressure(gap, multiplier, stiffness):
    """Contact pressure <multiplier - stiffness gap> in MPa (gap mm, stiffness MPa/mm)."""
    pressure = multiplier - stiffness * gap
    if pressure.real > 0.0:
        return pressure
    return 0.0 * pressure


@njit(cache=True)
def penalty_stiffness(normal, modulus_slave, modulus_master, length):
    """Penalty eps_N in MPa/mm: the override normal[1] if > 0, else normal[0] E* / length with
    the Hertz pair modulus 1/E* = 1/E*_slave + 1/E*_master (modulus_master = inf: rigid plane).
    """
    if normal[1] > 0.0:
        return normal[1]
    return normal[0] / (1.0 / modulus_slave + 1.0 / modulus_master) / length


def uzawa_solve(
    solve: Callable[[ContactState], tuple[ContactResult, Any]],
    state: ContactState,
    normal: AugmentedLagrangianNormal,
) -> tuple[ContactResult, Any, int]:
    """Augmented-Lagrangian iterations around a solver of one increment.

    Parameters
    ----------
    solve : ContactState -> (ContactResult at the converged solution, solution)
        Solves the increment with the multipliers of the given state held fixed.
    state : ContactState
        State at the start of the increment (its multipliers are the first guess).
    normal : AugmentedLagrangianNormal
        Tolerance (largest penetration / local element size) and most updates.

    Returns
    -------
    (result, solution, updates): the last converged contact result and solution, and the number
    of multiplier updates made. Raises ContactParameterError if the tolerance is not reached.
    """
    if not isinstance(normal, AugmentedLagrangianNormal):
        raise ContactParameterError("uzawa_solve needs an AugmentedLagrangianNormal law")
    current = state
    for updates in range(normal.max_updates + 1):
        result, solution = solve(current)
        if result.max_penetration_fraction <= normal.penetration_tolerance:
            return result, solution, updates
        current = current.with_multipliers(result)
    raise ContactParameterError(
        f"augmented Lagrangian: penetration {result.max_penetration_fraction:.3e} of the element "
        f"size after {normal.max_updates} updates, above {normal.penetration_tolerance:.3e}"
    )
