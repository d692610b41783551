"""Energy ledger of the smooth contact on a rearranging random packing (issue 16's acceptance).

The packing and scene are the Ti-6Al-4V study's quick size (studies/ti64_hvc_2d/compute.py:
40 gravity-deposited discs, fineness 5, explicit F-bar with mass scaling, particle and punch
friction mu, smooth walls), pressed to a true strain of SHORT_STRAIN only, so that a case runs
in well under a minute: the discs fall into the pores and slide over each other (the density
rises from 0.73 to about 0.75 at nearly zero pressure, kinetic energy a large part of the
punch work), which is where the faceted node-to-segment contact created energy (its friction
dissipation was -10.4% of the punch work at mu = 0.01 at full strain).
benchmarks/bench_contact_energy.py runs the full strain, both solvers and both surfaces, and
measures the friction dissipation independently (the work of the tangential forces alone).

Measured on this short press (``python -u benchmarks/bench_contact_energy.py --solver explicit
--true-strain 0.02``, 2026-12-17): smooth mu = 0.01 / 0.1: D_f / W_ext 3.38% / 19.77% at the
end, its history minimum 0.73% / 4.01%, closure 0.056% / 0.031%; the faceted surface fails the
same checks (D_f / W_ext -8.96% at mu = 0.01, history minimum -12.54% / -0.76%), so the test
tells the two contacts apart.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mpfem.results.files import read_history
from mpfem.scene import SolverSpec
from studies import common
from studies.ti64_hvc_2d import compute as study

SHORT_STRAIN = 0.02  # about 900 explicit steps
# issue 16's acceptance numbers: friction dissipation >= -0.5% of the punch work, energy balance
# closed within 1% of it
FRICTION_FLOOR = -0.005
CLOSURE = 0.01
MIN_FROM = 0.05  # the history's ratio counts from W_ext >= 5% of its final value


def _short_run(tmp_path, friction: float) -> list[dict]:
    """Loading rows of the study's quick packing pressed to SHORT_STRAIN at ``friction``."""
    size = dataclasses.replace(study.QUICK, true_strain=SHORT_STRAIN)
    packing = study.build_packing(size.discs, size.width, size.seed)
    scene = study.scene_for(size, friction, packing.die.height)
    # a run this short ends in the dynamic rearrangement: no end-of-loading quasi-static check
    options = dataclasses.replace(scene.solver.options, quasi_static=False)
    contact = dataclasses.replace(scene.contact, surface="smooth")
    scene = dataclasses.replace(scene, solver=SolverSpec(options=options), contact=contact)
    folder = tmp_path / f"mu_{friction:g}"
    common.run_case(folder, scene, packing, progress=None)
    return [r for r in read_history(folder / "history.csv") if r["stage"] == "load"]


@pytest.mark.slow
@pytest.mark.parametrize("friction", [0.01, 0.1])
def test_smooth_contact_friction_dissipates_and_balance_closes(tmp_path, friction):
    """Conservation law: the punch work W_ext goes into internal, kinetic and penalty energy and
    into the friction and numerical dissipation; friction (arctan Coulomb, opposing the slip it
    is work-conjugate to) cannot create energy. The ledger's D_f is W_ext - W_c - E_pen (W_c the
    work of the contact forces on the nodes), so a normal contact that is not conservative
    (penalty energy appearing without work) shows as negative D_f; the closure is the balance
    W_c = W_int + E_kin + D_num. Tolerances: issue 16's acceptance numbers, D_f / W_ext >=
    -0.5% at every history row past the first 5% of the work (earlier rows divide by almost
    nothing) and |W_ext - (W_int + E_kin + D_f + E_pen + D_num)| / W_ext <= 1% at the end."""
    rows = _short_run(tmp_path, friction)
    column = {
        c: np.array([float(r[c]) for r in rows])
        for c in (
            "external_work",
            "internal_energy",
            "kinetic_energy",
            "friction_dissipation",
            "penalty_energy",
            "numerical_dissipation",
        )
    }
    work = column["external_work"]
    assert work[-1] > 0.0
    later = work >= MIN_FROM * work[-1]
    ratio = column["friction_dissipation"][later] / work[later]
    assert ratio.min() >= FRICTION_FLOOR, (
        f"mu = {friction}: D_f / W_ext down to {ratio.min():.4f} (row {np.argmin(ratio)})"
    )
    total = sum(column[c][-1] for c in column if c != "external_work")
    closure = abs(work[-1] - total) / work[-1]
    assert closure <= CLOSURE, f"mu = {friction}: energy balance open by {closure:.4f} of W_ext"
