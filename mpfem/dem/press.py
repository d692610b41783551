"""Die compaction of a 2D packing of rigid discs by quasi-static DEM (plain wrapper).

Scheme: displacement control with relaxation to static equilibrium after each punch increment,
no inertia. The contact law is rate-independent and the comparison is with quasi-static MPFEM
runs, so the quasi-static limit is what is wanted; a damped dynamic DEM would reach it only at
a punch speed small enough to be checked by its kinetic energy, while relaxation reaches force
balance directly, to a stated tolerance, with no mass or time step to choose. Each increment
lowers the top punch by ``strain_increment`` times the initial height and maps the disc
centres affinely with it (a predictor), then relaxes to force balance by FIRE, a damped
pseudo-dynamics with no physical mass (:func:`mpfem.dem.kernels.relax`): the path of the
plastic contact state within an increment is that of the pseudo-motion, which a small
increment keeps short. Contacts are frictionless (no tangential force, so disc rotation plays no
part); no gravity.

The relative density is the disc area over the box ``width x punch height``; overlapping rigid
discs count their overlap twice, so it passes 1. The overlap fraction is the summed lens areas
of overlapping pairs plus the circular segments cut by walls and punches, over the disc area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.dem.kernels import relax
from mpfem.dem.law import DemParameterError, PlasticDiscContact
from packings.model import Packing


@dataclass(frozen=True)
class DemCompaction:
    """One DEM pressing, one row per converged increment (the initial state first).

    Attributes
    ----------
    relative_density : ndarray, shape (m,)
        Disc area over the box, dimensionless.
    punch_pressure, bottom_pressure : ndarray, shape (m,)
        Top / bottom punch force per unit thickness over the die width, MPa.
    overlap_fraction : ndarray, shape (m,)
        Summed overlap area over the disc area, dimensionless.
    iterations : ndarray of int, shape (m,)
        Relaxation iterations of each increment.
    centres : ndarray, shape (N, 2)
        Disc centres at the end, mm.
    """

    relative_density: np.ndarray
    punch_pressure: np.ndarray
    bottom_pressure: np.ndarray
    overlap_fraction: np.ndarray
    iterations: np.ndarray
    centres: np.ndarray


def lens_area(distance: np.ndarray, radius_1: np.ndarray, radius_2: np.ndarray) -> np.ndarray:
    """Area shared by two circles at centre distance ``distance`` (mm), mm^2."""
    d, r1, r2 = (
        np.array(a, dtype=float) for a in np.broadcast_arrays(distance, radius_1, radius_2)
    )
    area = np.zeros(d.shape)
    inside = d <= np.abs(r1 - r2)
    area[inside] = np.pi * np.minimum(r1, r2)[inside] ** 2
    cut = (d < r1 + r2) & ~inside
    d, r1, r2 = d[cut], r1[cut], r2[cut]
    a1 = r1**2 * np.arccos(np.clip((d**2 + r1**2 - r2**2) / (2 * d * r1), -1, 1))
    a2 = r2**2 * np.arccos(np.clip((d**2 + r2**2 - r1**2) / (2 * d * r2), -1, 1))
    kite = 0.5 * np.sqrt(
        np.maximum((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2), 0)
    )
    area[cut] = a1 + a2 - kite
    return area


def segment_area(overlap: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Area of the circular segment a line cuts off a circle it overlaps by ``overlap``, mm^2."""
    h = np.clip(overlap, 0.0, 2.0 * np.asarray(radius))
    r = np.asarray(radius, dtype=float)
    return r**2 * np.arccos(1.0 - h / r) - (r - h) * np.sqrt(np.maximum(2 * r * h - h**2, 0.0))


def overlap_area(centres: np.ndarray, radii: np.ndarray, width: float, top: float) -> float:
    """Summed pair-lens and wall-segment overlap area of discs in the box, mm^2."""
    i, j = np.triu_indices(len(radii), k=1)
    distance = np.linalg.norm(centres[i] - centres[j], axis=1)
    pairs = lens_area(distance, radii[i], radii[j]).sum()
    x, y = centres[:, 0], centres[:, 1]
    walls = np.stack([radii - x, x + radii - width, radii - y, y + radii - top], axis=1)
    return float(pairs + segment_area(walls, radii[:, None]).sum())


def press(
    packing: Packing,
    law: PlasticDiscContact,
    target_density: float,
    strain_increment: float = 1.25e-4,
    tolerance: float = 1e-6,
    time_step: float = 0.5,
    max_iterations: int = 200_000,
) -> DemCompaction:
    """Press a 2D packing of rigid discs with the top punch to ``target_density``.

    Parameters
    ----------
    packing : Packing
        2D packing; its die gives the width and the initial punch height (mm).
    law : PlasticDiscContact
        Contact law of every disc pair and disc-wall contact.
    target_density : float
        Final disc area over box area, above the packing's initial density.
    strain_increment : float
        Punch travel per increment over the initial height, dimensionless. The plastic path
        depends on it (the predictor overloads contacts that the relaxation then unloads
        elastically): for the 24-disc Cu deposit the pressures at rho = 0.80 ... 0.95 change
        by < 1% from 1.25e-4 to 6.25e-5, but halve at rho = 0.90 from 1e-3 to 5e-4.
    tolerance : float
        Force balance: largest net disc force over the largest contact force; an absolute
        floor ``tolerance x H x mean radius`` (N/mm) serves nearly unloaded states.
    time_step : float
        Largest FIRE pseudo time step (dimensionless: mass = contact stiffness), in (0, 1].
    max_iterations : int
        Relaxation iterations allowed per increment; exceeding them raises.

    Returns
    -------
    DemCompaction
    """
    if packing.dim != 2:
        raise DemParameterError(f"the DEM presses 2D packings only, got {packing.dim}D")
    if not packing.relative_density() < target_density:
        raise DemParameterError(
            f"target density {target_density} is not above the initial "
            f"{packing.relative_density():.4f}"
        )
    if not 0.0 < strain_increment < 0.1:
        raise DemParameterError(f"strain increment must be in (0, 0.1), got {strain_increment}")
    if not 0.0 < time_step <= 1.0:
        raise DemParameterError(f"FIRE time step must be in (0, 1], got {time_step}")
    if not 0.0 < tolerance < 1.0:
        raise DemParameterError(f"tolerance must be in (0, 1), got {tolerance}")
    width, height0 = float(packing.die.width), float(packing.die.height)
    solid = packing.solid_measure()
    final_height = solid / (width * target_density)
    n = packing.n_particles
    centres, radii = packing.centres.copy(), packing.radii.copy()
    parameters = law.pack()
    plastic_pair, plastic_wall = np.zeros((n, n)), np.zeros((n, 4))
    force, wall_force, diagonal = np.zeros((n, 2)), np.zeros(4), np.zeros(n)
    floor = tolerance * law.hardness * float(radii.mean())
    settings = np.array([time_step, tolerance, float(max_iterations), floor])
    steps = int(np.ceil((height0 - final_height) / (strain_increment * height0)))
    heights = np.linspace(height0, final_height, steps + 1)
    rows = []
    for k, top in enumerate(heights):
        if k > 0:
            centres[:, 1] *= top / heights[k - 1]
        box = np.array([width, top])
        done = relax(
            centres, radii, box, parameters, plastic_pair, plastic_wall, settings,
            force, wall_force, diagonal,
        )  # fmt: skip
        if done < 0:
            raise DemParameterError(
                f"relaxation did not reach force balance {tolerance:g} in {max_iterations} "
                f"iterations at punch height {top:.5g} mm: raise max_iterations or lower "
                "strain_increment"
            )
        rows.append(
            (
                solid / (width * top),
                wall_force[3] / width,
                wall_force[2] / width,
                overlap_area(centres, radii, width, top) / solid,
                done,
            )
        )
    table = np.array(rows)
    return DemCompaction(
        relative_density=table[:, 0],
        punch_pressure=table[:, 1],
        bottom_pressure=table[:, 2],
        overlap_fraction=table[:, 3],
        iterations=table[:, 4].astype(int),
        centres=centres,
    )
