"""Friction laws as kernels: tangential traction from pressure and slip increment.

Both laws are written for float64 and complex128 (comparisons on real parts), so the assembly
differentiates them by complex steps. Sign convention: the slip increment dg_T is the motion of
the slave relative to the master along the master tangent t; the traction t_T acts on the slave
along t and opposes the slip.

- arctan (MSC Marc): t_T = -mu p (2/pi) arctan(v_r / v_c), v_r = dg_T / dt. In 2D the slip is a
  signed scalar and arctan(|v_r|/v_c) v_r/|v_r| = arctan(v_r/v_c), smooth through v_r = 0.
- penalty stick / slip: trial t_T* = t_T,n - eps_T dg_T; stick if |t_T*| <= mu p, else slip with
  t_T = mu p sign(t_T*) (radial return; Wriggers, "Computational Contact Mechanics", 5.2).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mpfem.contact.settings import ARCTAN_COULOMB, PENALTY_COULOMB


@njit(cache=True)
def tangential_traction(friction, pressure, slip, dt, previous, normal_stiffness):
    """Tangential traction t_T (MPa) on the slave along the master tangent.

    Parameters
    ----------
    friction : (3,) packed law [id, mu, v_c (mm/s) or eps_T / eps_N].
    pressure : normal pressure p >= 0, MPa.
    slip : slip increment dg_T over the step, mm.
    dt : step duration, s (> 0).
    previous : t_T at the start of the step (penalty law), MPa.
    normal_stiffness : eps_N, MPa/mm (the penalty law scales eps_T from it).
    """
    law = int(friction[0])
    mu = friction[1]
    if law == ARCTAN_COULOMB:
        return -mu * pressure * (2.0 / np.pi) * np.arctan(slip / (dt * friction[2]))
    if law == PENALTY_COULOMB:
        trial = previous - friction[2] * normal_stiffness * slip
        limit = mu * pressure
        if abs(trial.real) <= limit.real:
            return trial
        if trial.real > 0.0:
            return limit
        return -limit
    return 0.0 * pressure
