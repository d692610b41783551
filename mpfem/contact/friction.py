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


@njit(cache=True)
def stored_tangential_energy(friction, traction, normal_stiffness):
    """Elastic energy per unit contact length held by the tangential penalty spring, N mm / mm^2
    (x length in mm: N mm per mm thickness): t_T^2 / (2 eps_T) for the penalty stick / slip law
    (eps_T = (eps_T / eps_N) x normal_stiffness, MPa/mm; in slip too, t_T being the spring's
    force), 0 for the arctan law and no friction, which store nothing. Adding it to the penalty
    energy leaves the ledger's friction dissipation D_f = W_ext - W_c - E_pen the dissipated part
    of the tangential work alone."""
    if int(friction[0]) != PENALTY_COULOMB:
        return 0.0
    return 0.5 * traction * traction / (friction[2] * normal_stiffness)


# below this (|v| / v_c)^2 the arctan ratio is taken from its series (relative error < 1e-25)
SERIES_LIMIT = 1e-6


@njit(cache=True)
def arctan_ratio(s, v_c):
    """arctan(sqrt(s) / v_c) / sqrt(s) (1 / (mm/s)), with s = |v|^2 (mm^2/s^2) and v_c (mm/s).

    An even analytic function of |v|, hence analytic in s: near s = 0 it is taken from its
    series (1 / v_c)(1 - z / 3 + z^2 / 5 - z^3 / 7), z = s / v_c^2, so that complex steps
    through v = 0 (a node that does not slip) differentiate it exactly."""
    z = s / (v_c * v_c)
    if abs(z.real) < SERIES_LIMIT:
        return (1.0 - z / 3.0 + z * z / 5.0 - z * z * z / 7.0) / v_c
    r = np.sqrt(s)
    return np.arctan(r / v_c) / r


@njit(cache=True)
def tangential_traction_3d(friction, pressure, slip, dt, out):
    """Tangential traction vector (MPa) on the slave: out[:] = t_T for a 3D slip vector.

    Parameters
    ----------
    friction : (3,) packed law [id, mu, v_c (mm/s)]; Frictionless or arctan-regularised
        Coulomb (the penalty stick / slip law is refused before a kernel runs).
    pressure : normal pressure p >= 0, MPa.
    slip : (3,) slip increment over the step in the tangent plane, mm.
    dt : step duration, s (> 0).
    out : (3,) result, t_T = -mu p (2 / pi) arctan(|v| / v_c) v / |v|, v = slip / dt; the
        direct extension of the 2D law, whose traction is the signed scalar of the same formula.
    """
    law = int(friction[0])
    if law == ARCTAN_COULOMB:
        vx = slip[0] / dt
        vy = slip[1] / dt
        vz = slip[2] / dt
        scale = (
            -friction[1]
            * pressure
            * (2.0 / np.pi)
            * arctan_ratio(vx * vx + vy * vy + vz * vz, friction[2])
        )
        out[0] = scale * vx
        out[1] = scale * vy
        out[2] = scale * vz
        return
    out[0] = 0.0 * pressure
    out[1] = 0.0 * pressure
    out[2] = 0.0 * pressure
