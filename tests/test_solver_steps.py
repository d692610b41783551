"""The solver steps the compaction runs take: mpfem.solver.central_difference_step (the explicit
runs' step) and mpfem.solver.augmented_lagrangian (the implicit runs' multiplier loop), each
against an analytic solution."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from mpfem.solver import augmented_lagrangian, central_difference_step


def test_central_difference_step_follows_the_discrete_oscillator_exactly():
    """Central differences on m x'' = -k x from rest at x_0 = A give x_n = A cos(n theta) with
    cos(theta) = 1 - (omega dt)^2 / 2 exactly (the recurrence x_{n+1} - 2 x_n + x_{n-1} =
    -(omega dt)^2 x_n and the velocity-Verlet start x_1 = x_0 + dt^2/2 a_0); 400 steps agree to
    1e-12 of A (round-off of ~400 operations). A held component keeps its place and zero
    velocity though the spring pulls it; no input array is written into."""
    stiffness, mass, dt, amplitude = 4.0, np.array([2.0, 2.0, 2.0]), 0.3, 1.5
    omega_dt = math.sqrt(stiffness / mass[0]) * dt
    theta = math.acos(1.0 - 0.5 * omega_dt**2)
    held = np.zeros((3, 2), dtype=bool)
    held[2, 0] = True

    def force(x, x_n, calls):
        return -stiffness * x, calls + 1, float(x[0, 0])

    x = np.full((3, 2), amplitude)
    v = np.zeros((3, 2))
    f = -stiffness * x
    inputs = (x.copy(), v.copy(), f.copy())
    calls = 0
    for n in range(1, 401):
        x_before, v_before, f_before = x, v, f
        x, v, f, calls, record = central_difference_step(force, x, v, f, mass, dt, calls, held)
        if n == 1:
            assert all(
                np.array_equal(a, b)
                for a, b in zip(inputs, (x_before, v_before, f_before), strict=True)
            )
        assert record == x[0, 0]
        assert abs(x[0, 0] - amplitude * math.cos(n * theta)) < 1e-12 * amplitude
    assert calls == 400
    # the free components take the same arithmetic, so they agree bit for bit
    assert np.all(x[:2] == x[0, 0]) and x[2, 1] == x[0, 0]
    assert x[2, 0] == amplitude and v[2, 0] == 0.0


@dataclass(frozen=True)
class SpringContact:
    """Penetration g of a node pushed d into a rigid wall through a spring k (element size 1),
    with the penalty eps and the multiplier lambda: equilibrium k (d - g) = lambda + eps g."""

    multiplier: float

    def with_multipliers(self, result: SpringResult) -> SpringContact:
        return SpringContact(result.pressure)


@dataclass(frozen=True)
class SpringResult:
    max_penetration_fraction: float
    pressure: float


def _solver(stiffness=1.0, penalty=3.0, push=1.0, calls=None):
    def solve(state: SpringContact):
        gap = (stiffness * push - state.multiplier) / (stiffness + penalty)
        if calls is not None:
            calls.append(state.multiplier)
        return SpringResult(gap, state.multiplier + penalty * gap), gap

    return solve


def test_augmented_lagrangian_shrinks_the_penetration_by_the_compliance_ratio():
    """Uzawa on the spring: g_j = g_0 r^j with r = k / (k + eps) = 1/4 and g_0 = k d / (k +
    eps) = 1/4, so the tolerance 1e-3 needs 4 updates (g = 4^-5 = 9.8e-4; 4^-4 = 3.9e-3 is
    above it); the last result and solution are returned (to round-off, 1e-15)."""
    calls = []
    result, gap, updates = augmented_lagrangian(_solver(calls=calls), SpringContact(0.0), 1e-3, 20)
    assert updates == 4 and len(calls) == 5 and calls[0] == 0.0
    assert gap == result.max_penetration_fraction
    assert abs(gap - 0.25**5) < 1e-15


def test_augmented_lagrangian_takes_the_last_solution_after_max_updates():
    """max_updates = 2 stops after two updates with g = 4^-3 (above the tolerance: the loop
    hands it back rather than raising, as the implicit increment takes it); 0 is one solve,
    the pure penalty (g = 1/4); a NaN penetration is not within the tolerance (the loop goes
    on to max_updates); a negative or fractional max_updates is refused."""
    result, _, updates = augmented_lagrangian(_solver(), SpringContact(0.0), 1e-3, 2)
    assert updates == 2 and abs(result.max_penetration_fraction - 0.25**3) < 1e-15
    result, _, updates = augmented_lagrangian(_solver(), SpringContact(0.0), 1e-3, 0)
    assert updates == 0 and result.max_penetration_fraction == 0.25

    def nan_solve(state):
        return SpringResult(math.nan, 0.0), None

    assert augmented_lagrangian(nan_solve, SpringContact(0.0), 1e-3, 3)[2] == 3
    for bad in (-1, 1.5):
        with pytest.raises(ValueError, match="max_updates"):
            augmented_lagrangian(_solver(), SpringContact(0.0), 1e-3, bad)
