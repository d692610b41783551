"""Whole compaction runs on second-order (Quad9) particle meshes, implicit and explicit.

The 2 x 2 tetragonal Cu compact of tests/test_compaction_runs.py (cu-packings-2d copper, mu =
0.2 between particles and on the punches, smooth die wall) with ``[mesh] order = 2`` at fineness
6 (33 Q9 per disc, 24 boundary nodes) and the smooth contact, pressed to rho = 0.95 and
released: the driver, the F-bar Q9 (mpfem.element.quad_fbar), its lumped masses, fields and
snapshots carry the nine-node elements end to end. The same compact pressed explicitly (F-bar
Q9, the element-eigenvalue stable step and Gauss-integrated bulk viscosity of
mpfem.compaction.dynamics) checks the explicit path against the implicit one.
"""

import numpy as np
import pytest
from cu_material import cu_scene

import packings
from mpfem.analysis import snapshot_from_fields
from mpfem.compaction import run_compaction
from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD9
from mpfem.mesh import mesh_packing
from mpfem.results import MemoryRecorder

PACKING = packings.tetragonal(n=4, diameter=2.0, material="Cu")


def _run(loading, solver, fields_every):
    """The 2 x 2 Quad9 compact (fineness 6, unturned, smooth contact) run with ``loading`` and
    ``solver`` (dicts of their scene keys): (recorder, summary)."""
    scene = cu_scene(
        "unused.json",
        contact={"friction": 0.2, "wall_friction": 0.0, "surface": "smooth"},
        mesh={"fineness": 6, "order": 2, "rotation": 0.0},
        loading={"target_density": 0.95, **loading},
        solver=solver,
        output={"record_every": 1, "fields_every": fields_every},
    )
    recorder = MemoryRecorder()
    summary = run_compaction(scene, PACKING, recorder, progress=None)
    return recorder, summary


@pytest.fixture(scope="module")
def quad9_run():
    return _run({"punch_speed": 1.0}, {"kind": "implicit", "max_increment": 0.02}, 10)


@pytest.fixture(scope="module")
def quad9_explicit_run():
    return _run({"punch_speed": 2000.0, "unload": False}, {"kind": "explicit"}, 100000)


def _load_pressure(recorder, density):
    """Punch pressure (MPa) at a relative density of the loading stage (interpolated)."""
    load = recorder.column("stage") == "load"
    rho = recorder.column("relative_density")[load]
    return float(np.interp(density, rho, recorder.column("punch_pressure_MPa")[load]))


def test_explicit_quad9_agrees_with_implicit(quad9_run, quad9_explicit_run):
    """The explicit F-bar Q9 at 2 m/s (the stable step from the element eigenvalue bound; auto
    element and friction: F-bar, penalty stick / slip) and the implicit one (quasi-static,
    arctan friction) give the same punch pressure within the 2% issue 16 asks of explicit
    against implicit in the quasi-static limit, at rho 0.85 / 0.88 / 0.93 / 0.95 (measured,
    against implicit increments of 0.01 mm: 0.0 / +0.1 / +0.2 / +0.0%). Not at 0.87 and 0.90:
    on this coarse unturned mesh P jumps there by 20-30% within 0.01 of rho as vertex contacts
    engage, and a value there is decided by where the implicit increments fall (+0.4% at 0.90
    with 0.01 mm increments, -3.4% with the fixture's 0.02). The explicit run is quasi-static
    by its own monitor and closes its energy balance (W_c = W_int + E_kin + D_bv + D_f +
    penalty) to 1e-3 of the work (measured 9e-9) with friction dissipating."""
    explicit_recorder, summary = quad9_explicit_run
    assert summary["status"] == "completed"
    assert summary["statistics"]["quasi_static"]
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]
    assert energies["friction_dissipation"] > 0.0
    implicit_recorder, _ = quad9_run
    for density in (0.85, 0.88, 0.93, 0.95):
        implicit = _load_pressure(implicit_recorder, density)
        assert _load_pressure(explicit_recorder, density) == pytest.approx(implicit, rel=0.02)


def test_quad9_compact_is_pressed_released_and_balanced(quad9_run):
    """Loading stops at rho = 0.95 (a density target is met exactly: 1e-12) and release ends
    with zero punch force; the start density is that of the discs inside the contact curves,
    which on Quad9 are the elements' edges: the elements' area over the die's (1e-12), 1.2e-4
    below pi / 4 with 12 parabolic edges per disc;
    equilibrium closes the energy balance W_c = W_int + D_num to 1e-3 of the external work (the
    Newton residual and the trapezoidal rule, as for Q4 in tests/test_compaction_runs.py) with
    friction dissipating (> 0)."""
    recorder, summary = quad9_run
    assert summary["status"] == "completed"
    assert summary["model"]["elements"] == 4 * 33
    assert summary["peak"]["relative_density"] == pytest.approx(0.95, rel=1e-12)
    mesh = mesh_packing(PACKING, fineness=6, order=2, rotation=0.0)
    solid = element_measures(QUAD9, mesh.nodes, mesh.elements).sum()
    die = PACKING.die.width * PACKING.die.height
    assert recorder.rows[0]["relative_density"] == pytest.approx(solid / die, rel=1e-12)
    assert recorder.rows[0]["relative_density"] == pytest.approx(np.pi / 4, abs=2e-4)
    assert recorder.rows[-1]["stage"] == "release"
    assert recorder.rows[-1]["punch_pressure_MPa"] == 0.0
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]
    assert energies["friction_dissipation"] > 0.0


def test_quad9_compact_mirrors_left_right(quad9_run):
    """The compact is mirror symmetric about x = W / 2 (the unturned O-grid is too): at peak
    load the particle mean pressures (area-weighted over the linear refinement of the Q9,
    mpfem.analysis.snapshots.linear_cells) of particles 0 / 1 and 2 / 3 agree within 1% (the
    Q4 test's bound: the Newton tolerance and the two-pass contact's slave / master order)."""
    recorder, _ = quad9_run
    end_of_load = max(row["step"] for row in recorder.rows if row["stage"] == "load")
    peak = snapshot_from_fields(next(s for s in recorder.snapshots if s.step == end_of_load))
    assert peak.quads.shape == (4 * 33 * 4, 4)
    area = peak.element_areas
    body = peak.element_body
    means = np.bincount(body, area * peak.cell_data["pressure"]) / np.bincount(body, area)
    assert abs(means[0] - means[1]) < 0.01 * abs(means[:2].mean())
    assert abs(means[2] - means[3]) < 0.01 * abs(means[2:].mean())
