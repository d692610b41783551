"""Is an explicit run quasi-static? The checks that decide, before the first step and at the end
of the loading ([solver] quasi_static = true, the default).

:func:`kinetic_estimate` compares the kinetic energy of the compact's scaled mass at the punch
speed with the work of compaction; :func:`check_quasi_static` refuses a run whose estimate
exceeds QUASI_STATIC_ESTIMATE_LIMIT; :func:`check_end_of_loading` fails a run whose kinetic
energy at the end of the loading exceeds ``kinetic_ratio_stop`` times its stored energy.
Energies per mm thickness (N mm / mm), speeds mm/s.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from mpfem.compaction.bookkeeping import CompactionError
from mpfem.compaction.model import CompactionModel
from mpfem.compaction.state import SolverState
from mpfem.material.flow_stress import YOUNGS_MODULUS, flow_stress_kernel
from mpfem.scene.solver import ExplicitOptions


class ExplicitMasses(Protocol):
    """What the checks read of an explicit run's setup (mpfem.compaction.explicit.ExplicitSetup,
    which imports this module)."""

    mass: np.ndarray  # scaled lumped nodal masses, tonne / mm
    area0: np.ndarray  # initial element areas, mm^2 (3D: volumes, mm^3)
    added_mass_fraction: float  # mass added by scaling / the model's own mass


# Quasi-static checks that decide ([solver] quasi_static = true, the default). Measured on the
# 2 x 2 Cu scene of tests/test_compaction_stability.py (fineness 4, 2000 mm/s to rho 0.97, no
# release) at mass scaling 1 / 10 / 100 / 1e3 / 1e4 / 1e6 / 1e30:
# - kinetic_estimate (the kinetic energy of the compact's scaled mass at the punch speed over
#   an estimate of the work of compaction) was 2.8e-4 times the scaling; P at rho 0.95 was
#   645 / 548 / 535 / 679 / 961 / 3.9e4 MPa (the coarse mesh's vertex contacts make P jump by
#   up to 20% between the first three), and x1e30 "completed" in one step with P = 1.9e6 MPa
#   (the stable step outgrew the loading time, the punch crossed the compact within the step
#   and the kinetic ratio of its rows stayed 0). On the 16-disc tetragonal compact at
#   1000 mm/s (benchmarks/bench_knobs.py --only lattice) mass x1 / x105 / x1049 were 15.0 /
#   7.1 / 54.0% off the implicit P; the estimates of the last two are about 0.011 and 0.11.
#   A run whose estimate exceeds QUASI_STATIC_ESTIMATE_LIMIT = 0.1 is refused before its
#   first step; the studies' quick scenes (mass scaled by target_time_step) estimate 1.5e-3
#   to 6.9e-3, the full cu_packings_2d lattices 2.4e-5.
# - kinetic energy over the stored (internal + penalty) energy at the end of the loading was
#   <= 8.2e-5 / <= 1.0e-3 / 0.010 / 0.10 / 0.85 / 4.0 (x1e30: 7e-23, caught by the estimate);
#   above the option kinetic_ratio_stop (default 0.25: between x1e3, refused by the estimate
#   already, and x1e4) the run fails with a CompactionError. Not judged where the punch work is
#   below the elastic energy of the solid at BALANCE_FLOOR_STRAIN (a press that has hardly
#   touched the compact: 0.05 mm on 2 x 2 discs at fineness 6 put 0.39 of its 0.41 N mm of work
#   into kinetic energy). The studies' quick runs keep kinetic / internal energy below 0.05
#   from rho 0.77-0.82 on (their READMEs), far from their ends.
QUASI_STATIC_ESTIMATE_LIMIT = 0.1


def kinetic_estimate(
    model: CompactionModel, setup: ExplicitMasses, speed: float, travel: float
) -> float:
    """Kinetic energy of the compact at the punch speed over the work of compaction, estimated.

    ``1/2 M v^2 / (sigma_0 A_s ln(h0 / (h0 - d)))``: M the scaled lumped mass (tonne / mm),
    v ``speed`` (mm/s), sigma_0 the area-weighted initial flow stress (MPa), A_s the solid
    area (mm^2), d the punch ``travel`` (mm, capped at full density in a die with side walls).
    3D: volumes (mm^3) for areas, energies in N mm. The numerator bounds the
    kinetic energy of the compact moving with the punch, the denominator is the plastic work of
    a true strain of the cavity at the initial flow stress (per mm thickness both), or at the
    elastic stress E ln(h0 / (h0 - d)) where that is lower: a press that stays elastic (a disc
    between plates at a small approach) does not do the work of the flow stress.
    """
    if model.side_walls:  # in a die: at most to full density
        travel = min(travel, model.initial_height - model.solid_area / model.punch_area)
    strain = np.log(model.initial_height / (model.initial_height - travel))
    laws, which = np.unique(model.params, axis=0, return_inverse=True)
    flow = np.array(
        [min(flow_stress_kernel(law, 0.0, 0.0)[0], law[YOUNGS_MODULUS] * strain) for law in laws]
    )[which.ravel()]
    area = setup.area0
    work = float(np.sum(flow * area) / np.sum(area)) * model.solid_area * float(strain)
    kinetic = 0.5 * float(setup.mass.sum()) * speed**2
    return kinetic / work if work > 0.0 else np.inf


def check_quasi_static(model: CompactionModel, setup: ExplicitMasses, program) -> None:
    """Refuse, before the first step, a run whose kinetic_estimate exceeds
    QUASI_STATIC_ESTIMATE_LIMIT, naming the estimate, the mass scaling and the speed to use."""
    estimate = kinetic_estimate(model, setup, program.speed, program.target_displacement)
    if estimate <= QUASI_STATIC_ESTIMATE_LIMIT:
        return
    speed = program.speed * np.sqrt(QUASI_STATIC_ESTIMATE_LIMIT / estimate)
    raise CompactionError(
        f"not quasi-static: the compact's mass ({1.0 + setup.added_mass_fraction:.3g} x its "
        "own by mass_scaling / target_time_step) moving at the punch speed "
        f"{program.speed:g} mm/s would carry {estimate:.3g} of the work of compaction "
        f"(estimate; at most {QUASI_STATIC_ESTIMATE_LIMIT:g}); lower the mass scaling or the "
        f"punch speed to at most {speed:.3g} mm/s (or set [solver] quasi_static = false for "
        "a dynamic run)"
    )


def check_end_of_loading(state: SolverState, options: ExplicitOptions, floor: float) -> None:
    """Fail a quasi-static run whose kinetic energy at the end of the loading is above
    ``options.kinetic_ratio_stop`` times the energy it stores (internal energy plus the penalty
    springs' energy: soft contacts store the work there): its pressures are those of a dynamic
    event. Not judged where the punch did less work than ``floor`` (N mm / mm: the elastic
    energy of the solid at the explicit solver's BALANCE_FLOOR_STRAIN): a press that has hardly
    touched the compact has no stored energy to compare with."""
    energy = state.energy
    if energy.external <= floor:
        return
    stored = energy.internal + energy.penalty
    ratio = energy.kinetic / stored if stored > 0.0 else np.inf
    if ratio <= options.kinetic_ratio_stop:
        return
    raise CompactionError(
        f"not quasi-static: kinetic / stored (internal + penalty) energy is {ratio:.3g} at the "
        f"end of the loading (step {state.step}, limit kinetic_ratio_stop = "
        f"{options.kinetic_ratio_stop:g}): the pressures are not those of a compaction; lower "
        "the punch speed or the mass scaling (mass_scaling, target_time_step), or set [solver] "
        "quasi_static = false for a dynamic run"
    )
