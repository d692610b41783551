"""Normal laws: penalty pressure and penalty stiffness.

p = <lambda - eps_N g>, lambda = 0 for the pure penalty (see mpfem.contact.settings). The
augmented-Lagrangian (Uzawa) outer loop that updates lambda is a solver algorithm:
:func:`mpfem.solver.augmented_lagrangian`.
"""

from __future__ import annotations

from numba import njit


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
