"""Numba kernels of the rigid-disc DEM: contact forces and FIRE relaxation to force balance.

Shared array layout:

- ``centres`` (N, 2) mm, ``radii`` (N,) mm;
- ``box = [width, top]`` mm: walls x = 0 and x = width, bottom punch y = 0, top punch y = top;
- ``law = [k_pair, k_wall, H]`` MPa (:meth:`PlasticDiscContact.pack`);
- ``plastic_pair`` (N, N) mm, plastic overlap of pair (i, j) stored at [min, max];
- ``plastic_wall`` (N, 4) mm, plastic overlap with the left wall, right wall, bottom punch and
  top punch, in that order (the column order of ``Packing.wall_gaps``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mpfem.dem.law import normal_force, pair_chord, wall_chord


@njit(cache=True)
def _wall_contact(k, i, overlap, radius, law, plastic_wall):
    """Force magnitude of disc i on wall k (N/mm); updates plastic_wall[i, k]."""
    if overlap <= 0.0:
        return 0.0
    chord = wall_chord(overlap, radius)
    f, plastic_wall[i, k] = normal_force(overlap, plastic_wall[i, k], law[1], law[2], chord)
    return f


@njit(cache=True)
def contact_forces(
    centres, radii, box, law, plastic_pair, plastic_wall, force, wall_force, diagonal
):
    """Net contact force on each disc, total force on each wall, elastic stiffness per disc.

    Fills ``force`` (N, 2) N/mm, ``wall_force`` (4,) N/mm (magnitudes, left, right, bottom,
    top) and ``diagonal`` (N,) MPa (sum of the elastic stiffnesses of the disc's active
    contacts); updates the plastic overlaps. Returns the largest contact force, N/mm.
    """
    n = radii.shape[0]
    width, top = box[0], box[1]
    force[:, :] = 0.0
    wall_force[:] = 0.0
    diagonal[:] = 0.0
    largest = 0.0
    for i in range(n):
        r = radii[i]
        x, y = centres[i, 0], centres[i, 1]
        # wall k pushes along +x, -x, +y, -y
        overlaps = (r - x, x + r - width, r - y, y + r - top)
        for k in range(4):
            f = _wall_contact(k, i, overlaps[k], r, law, plastic_wall)
            if f > 0.0:
                axis = k // 2
                sign = 1.0 if k % 2 == 0 else -1.0
                force[i, axis] += sign * f
                wall_force[k] += f
                diagonal[i] += law[1]
                largest = max(largest, f)
        for j in range(i + 1, n):
            dx = centres[j, 0] - x
            dy = centres[j, 1] - y
            d = math.sqrt(dx * dx + dy * dy)
            overlap = r + radii[j] - d
            if overlap <= 0.0 or d == 0.0:
                continue
            chord = pair_chord(d, r, radii[j])
            f, plastic_pair[i, j] = normal_force(overlap, plastic_pair[i, j], law[0], law[2], chord)
            if f > 0.0:
                nx, ny = dx / d, dy / d
                force[i, 0] -= f * nx
                force[i, 1] -= f * ny
                force[j, 0] += f * nx
                force[j, 1] += f * ny
                diagonal[i] += law[0]
                diagonal[j] += law[0]
                largest = max(largest, f)
    return largest


@njit(cache=True)
def relax(
    centres, radii, box, law, plastic_pair, plastic_wall, settings, force, wall_force, diagonal
):
    """FIRE relaxation to force balance at fixed walls; returns the iterations done.

    Fast inertial relaxation (Bitzek et al., Phys. Rev. Lett. 97, 170201, 2006) with each disc's
    "mass" its contact stiffness ``K_i`` (``diagonal``, at least ``k_pair``), so the pseudo time
    step is dimensionless: ``v += dt f / K``, ``x += dt v``; velocity mixed towards the force
    direction, reset when the power ``f . v`` turns negative. Stops when the largest net disc
    force is at most ``tolerance`` times the largest contact force plus ``floor`` (N/mm, for
    nearly unloaded states). ``settings = [dt_max, tolerance, max_iterations, floor]``. A
    negative return value (minus the iterations) says the tolerance was not reached.
    ``centres`` and the plastic overlaps are updated in place; ``force``, ``wall_force``,
    ``diagonal`` hold the last evaluation.
    """
    dt_max, tolerance, max_iterations = settings[0], settings[1], int(settings[2])
    floor = settings[3]
    n = radii.shape[0]
    velocity = np.zeros((n, 2))
    dt, alpha, positive = 0.1 * dt_max, 0.1, 0
    for iteration in range(max_iterations + 1):
        largest = contact_forces(
            centres, radii, box, law, plastic_pair, plastic_wall, force, wall_force, diagonal
        )
        residual, power, v_norm, f_norm = 0.0, 0.0, 0.0, 0.0
        for i in range(n):
            f2 = force[i, 0] ** 2 + force[i, 1] ** 2
            residual = max(residual, math.sqrt(f2))
            power += force[i, 0] * velocity[i, 0] + force[i, 1] * velocity[i, 1]
            v_norm += velocity[i, 0] ** 2 + velocity[i, 1] ** 2
            f_norm += f2
        if residual <= tolerance * largest + floor:
            return iteration
        if iteration == max_iterations:
            break
        if power > 0.0:
            mix = alpha * math.sqrt(v_norm / f_norm)
            for i in range(n):
                for a in range(2):
                    velocity[i, a] = (1.0 - alpha) * velocity[i, a] + mix * force[i, a]
            positive += 1
            if positive > 5:
                dt, alpha = min(1.1 * dt, dt_max), 0.99 * alpha
        else:
            velocity[:, :] = 0.0
            dt, alpha, positive = 0.5 * dt, 0.1, 0
        for i in range(n):
            mass = max(diagonal[i], law[0])
            for a in range(2):
                velocity[i, a] += dt * force[i, a] / mass
                centres[i, a] += dt * velocity[i, a]
    return -max_iterations
