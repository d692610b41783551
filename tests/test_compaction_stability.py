"""Where the compaction solvers fail: each failure is caught, named and left in clean files.

Explicit time steps above the stable one, mass scaling beyond the quasi-static range, implicit
runs with a particle that nothing holds and with increments too large, penalty contact too soft
and too stiff, elements inverted within a step, punch travel beyond full density. Small 2 x 2
tetragonal Cu packings (d = 2 mm, material of cu-packings-2d) on coarse meshes keep each run
to about a second.
"""

import dataclasses
import json
import math
import re
import warnings

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from cu_material import cu_scene

import packings
from mpfem.compaction import CompactionError, LoadingProgram, build_model, run_compaction
from mpfem.compaction import explicit as explicit_solver
from mpfem.compaction.implicit import MERGE_FRACTION
from mpfem.element.mass import lumped_mass
from mpfem.results import MemoryRecorder
from mpfem.results.files import FileRecorder, open_for_resume, read_history
from mpfem.scene import SceneError
from mpfem.scene.solver import ImplicitOptions
from packings.model import Die, Packing

YOUNG, POISSON, DENSITY = 120000.0, 0.3, 8.96e-9  # MPa, -, tonne/mm^3
BULK_LINEAR = 0.06  # the default linear bulk viscosity b1
SAFETY = 0.8  # the default safety factor of the explicit step
# the punch touches the top nodes from the start at fineness 4 (polygon vertices on the disc tops)
SHORT_PRESS = {"punch_displacement": 0.02, "punch_speed": 2000.0, "unload": False}


def _scene(kind, loading, options=None, penalty=10.0, fineness=4, mesh=None, contact=None):
    """The 2 x 2 Cu scene: mu = 0.2 between particles and against the punches, a smooth die
    wall, every step recorded; ``loading``, ``options`` (of the solver ``kind``), ``mesh``
    (keys besides the fineness) and ``contact`` (further keys) as dicts of their scene-file
    keys. Unless given, the contact is faceted and the implicit solver quasi-static
    (dynamics "none"): the paths these stability checks were written and measured on; the
    checks of backward Euler and the smooth surface set them."""
    path = {"dynamics": "none"} if kind == "implicit" else {}
    return cu_scene(
        "unused.json",
        contact={
            "friction": 0.2,
            "wall_friction": 0.0,
            "penalty_factor": penalty,
            "surface": "faceted",
            **(contact or {}),
        },
        mesh={"fineness": fineness, **(mesh or {})},
        loading=loading,
        solver={"kind": kind, **path, **(options or {})},
        output={"record_every": 1, "fields_every": 10, "checkpoint_every": 60.0},
    )


def _tetragonal():
    return packings.tetragonal(n=4, diameter=2.0, material="Cu")


def _run(scene, packing=None, recorder=None, progress=None, resume=None):
    """Run a scene; returns (recorder, summary, CompactionError or None). The summary of a
    failed run is the one handed to the recorder (None for a FileRecorder: read the file)."""
    recorder = MemoryRecorder() if recorder is None else recorder
    packing = _tetragonal() if packing is None else packing
    try:
        summary = run_compaction(scene, packing, recorder, resume=resume, progress=progress)
    except CompactionError as error:
        return recorder, getattr(recorder, "summary", None), error
    return recorder, summary, None


def _stable_step(penalty, fineness, springs=True):
    """Critical explicit step (s) of the undeformed 2 x 2 mesh, from the relation documented in
    mpfem.compaction.dynamics: dt = 2 / sqrt((2 / dt_e)^2 + max_a k_a / m_a) x (sqrt(1 + b1^2)
    - b1), dt_e = min L_e / c_d (L_e = area / longest diagonal, c_d^2 = (lambda + 2 mu) / rho),
    k_a = 2 x penalty_factor x E / (1 - nu^2) at every boundary node, m_a the lumped mass."""
    model = build_model(_scene("explicit", SHORT_PRESS, {}, penalty, fineness), _tetragonal())
    nodes, elements = model.mesh.nodes, model.mesh.elements
    xe = nodes[elements]
    d1, d2 = xe[:, 2] - xe[:, 0], xe[:, 3] - xe[:, 1]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    diagonal = np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))
    p_wave = YOUNG * (1 - POISSON) / ((1 + POISSON) * (1 - 2 * POISSON))
    omega2 = (2.0 / np.min(area / diagonal / math.sqrt(p_wave / DENSITY))) ** 2
    if springs:
        mass = lumped_mass(nodes, elements, DENSITY)[model.boundary.slave_nodes]
        omega2 += np.max(2.0 * penalty * YOUNG / (1.0 - POISSON**2) / mass)
    return float(2.0 / math.sqrt(omega2) * (math.sqrt(1.0 + BULK_LINEAR**2) - BULK_LINEAR))


def _refuse_constant(name):
    raise AssertionError(f"summary.json holds {name}")


def _assert_clean_files(folder):
    """history.csv and summary.json hold finite numbers only (summary.json strict JSON)."""
    for row in read_history(folder / "history.csv"):
        assert all(math.isfinite(v) for v in row.values() if isinstance(v, float)), row
    return json.loads((folder / "summary.json").read_text(), parse_constant=_refuse_constant)


def test_explicit_step_above_the_stable_one_is_refused_with_the_limit():
    """A fixed time_step twice the stable step is refused before the first step, the message
    giving the stable step the solver computed; it equals the documented relation (elements,
    penalty springs, bulk viscosity; :func:`_stable_step`) to the 4 printed digits."""
    stable = _stable_step(10.0, 4)
    scene = _scene("explicit", SHORT_PRESS, {"time_step": 2.0 * stable})
    _, summary, error = _run(scene)
    assert error is not None
    assert f"exceeds the stable step {stable:.4e} s" in str(error)
    assert str(error).startswith("explicit step 0:") and "force_time_step = true" in str(error)
    assert summary["status"] == "failed" and summary["final"]["step"] == 0


def test_forced_step_breaks_the_energy_balance_and_stops_cleanly(tmp_path):
    """Forced to 3 x the stable step (fineness 6: the punch reaches the particles after some
    270 steps), the run is stopped by the energy balance at the step the message names, with
    the cause and the limit; history.csv and summary.json hold no NaN or infinity, and
    checkpoint.npz holds the state before the failing step. The same scene at 0.9 x the stable
    step runs through with its balance error below 1e-3 of the external work (measured
    3.1e-5), so the forced step, not the scene, broke the balance."""
    stable = _stable_step(10.0, 6)
    loading = {"punch_displacement": 0.05, "punch_speed": 2000.0}
    forced = {"time_step": 3.0 * stable, "force_time_step": True}
    folder = tmp_path / "forced"
    scene = _scene("explicit", loading, forced, fineness=6)
    _, _, error = _run(scene, recorder=FileRecorder(folder))
    match = re.match(
        r"explicit step (\d+) \(t = \S+ s, stage 'load'\): energy balance error (\S+) "
        r"\(limit 0\.05\); the integration is unstable",
        str(error),
    )
    assert match, error
    step, ratio = int(match.group(1)), float(match.group(2))
    assert ratio > 0.05
    summary = _assert_clean_files(folder)
    assert summary["status"] == "failed" and summary["error"] == str(error)
    assert summary["final"]["step"] == step
    with np.load(folder / "checkpoint.npz") as checkpoint:
        assert int(checkpoint["step"]) == step - 1
    _, control, error = _run(_scene("explicit", loading, {"time_step": 0.9 * stable}, fineness=6))
    assert error is None and control["status"] == "completed"
    energies = control["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]


def test_non_finite_values_stop_the_run_and_stay_out_of_the_files(tmp_path, monkeypatch):
    """A NaN entering the contact forces at step 250 (the contact narrow phase can return a
    NaN projection, see mpfem/compaction/model.py; injected here) stops the run at that step
    with "non-finite energies"; summary.json stays strict JSON (null where the failed state
    is NaN), history.csv finite, and checkpoint.npz holds the finite state of step 249."""
    original = explicit_solver.evaluate_contacts
    calls = []

    def poisoned(*args, **kwargs):
        contacts = original(*args, **kwargs)
        calls.append(None)
        if len(calls) == 250:
            force = contacts.force.copy()
            force[0, 0] = np.nan
            return dataclasses.replace(contacts, force=force)
        return contacts

    monkeypatch.setattr(explicit_solver, "evaluate_contacts", poisoned)
    folder = tmp_path / "nan"
    scene = _scene("explicit", SHORT_PRESS)
    _, _, error = _run(scene, recorder=FileRecorder(folder))
    assert error is not None
    assert str(error).startswith("explicit step 250 (") and "non-finite energies" in str(error)
    summary = _assert_clean_files(folder)
    assert summary["status"] == "failed" and summary["energies"]["kinetic"] is None
    assert len(read_history(folder / "history.csv")) == 3  # steps 0, 100, 200
    with np.load(folder / "checkpoint.npz") as checkpoint:
        assert int(checkpoint["step"]) == 249
        assert np.all(np.isfinite(checkpoint["velocity"]))


MASS_SCALED = {"target_density": 0.97, "punch_speed": 2000.0, "unload": False}


def test_heavy_mass_scaling_is_warned_not_quasi_static():
    """Mass scaling 100 at 2 m/s (fineness 4, to rho = 0.97) raises kinetic / internal energy
    above the 5% quasi-static bound (measured 0.185): the run completes (its energy balance
    closed to 1e-3 of the external work, measured 1.3e-5: the large step is stable; before the
    balance floor took in the kinetic energy at the punch speed, the punch's first strike
    stopped this run at step 1) and warns once, in the summary and the
    progress output, at the first judged row above the bound (the warned ratio and step are
    that history row's); max_kinetic_to_internal is the largest ratio of the rows judged (from
    10% of the punch travel on) and quasi_static is false. The same scene unscaled stays at
    0.0016 (test_unscaled_run_of_the_same_scene_is_quasi_static)."""
    lines = []
    recorder, summary, error = _run(
        _scene("explicit", MASS_SCALED, {"mass_scaling": 100}), progress=lines.append
    )
    assert error is None and summary["status"] == "completed"
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]
    warned = [w for w in summary["warnings"] if w.startswith("[quasi-static]")]
    assert len(warned) == 1 and "mass scaling" in warned[0]
    assert [line for line in lines if line.startswith("warning: ")] == [f"warning: {warned[0]}"]
    match = re.search(r"kinetic / internal energy (\S+) above 0\.05 \(step (\d+)\)", warned[0])
    ratio, step = float(match.group(1)), int(match.group(2))
    travel = recorder.column("punch_displacement_mm")
    judged = [r for r in recorder.rows if r["punch_displacement_mm"] >= 0.1 * travel.max()]
    first = next(r for r in judged if r["kinetic_to_internal"] > 0.05)
    assert first["step"] == step and round(first["kinetic_to_internal"], 3) == ratio
    statistics = summary["statistics"]
    assert statistics["max_kinetic_to_internal"] == max(r["kinetic_to_internal"] for r in judged)
    assert statistics["max_kinetic_to_internal"] > 0.05 and statistics["quasi_static"] is False


def test_absurd_mass_scaling_is_refused_before_the_first_step():
    """Mass scaling 1e30 "completed" in one step with P = 1.9e6 MPa: the stable step grew past
    the loading time, the punch crossed the compact within the step, and the kinetic ratio of
    its rows stayed 0. It is refused before the first step: the compact's scaled mass moving at
    the punch speed carries 2.8e26 of the estimated work of compaction (1/2 M v^2 / (sigma_0
    A_s ln(h0 / h)), computed here independently: 2.83e-4 unscaled, times the scaling, to 1%),
    above QUASI_STATIC_ESTIMATE_LIMIT 0.1 (message: 3 digits, 2e-3); the message names the
    speed that would pass (2000 mm/s x sqrt(0.1 / 2.8e26), its 3 digits: 1%) and the summary is
    failed at step 0."""
    scene = _scene("explicit", MASS_SCALED, {"mass_scaling": 1e30})
    model = build_model(scene, _tetragonal())
    flow = 448.0 * ((448.0 / YOUNG) ** (1.0 / (1.0 - 0.126))) ** 0.126  # sigma_y(0) of Cu
    height = model.solid_area / (model.width * 0.97)
    work = flow * model.solid_area * math.log(model.initial_height / height)
    unscaled = 0.5 * model.node_mass.sum() * 2000.0**2 / work
    assert unscaled == pytest.approx(2.83e-4, rel=0.01)
    _, summary, error = _run(scene)
    assert error is not None
    match = re.match(
        r"not quasi-static: the compact's mass \(1e\+30 x its own by mass_scaling / "
        r"target_time_step\) moving at the punch speed 2000 mm/s would carry (\S+) of the work "
        r"of compaction \(estimate; at most 0\.1\); lower the mass scaling or the punch speed to "
        r"at most (\S+) mm/s",
        str(error),
    )
    assert match, error
    assert float(match.group(1)) == pytest.approx(unscaled * 1e30, rel=2e-3)  # 3 digits
    assert float(match.group(2)) == pytest.approx(
        2000.0 * math.sqrt(0.1 / float(match.group(1))), rel=1e-2
    )
    assert summary["status"] == "failed" and summary["final"]["step"] == 0


def test_kinetic_energy_at_the_end_of_the_loading_decides():
    """Kinetic energy at the end of the loading above kinetic_ratio_stop times the stored
    (internal + penalty) energy fails the run (status failed, a CompactionError naming the
    ratio, the step and what to change) after the loading rows are recorded. The x100 scene
    ends its loading at a ratio of 0.0100 (measured; with the default stop 0.25 it completes,
    test_heavy_mass_scaling_is_warned_not_quasi_static), so a stop of 0.005 fails it at the
    last loading row (its step, its ratio to the 3 printed digits) at rho 0.97 (1e-9); with
    quasi_static = false the same run is a dynamic one and completes."""
    options = {"mass_scaling": 100, "kinetic_ratio_stop": 0.005}
    recorder, summary, error = _run(_scene("explicit", MASS_SCALED, options))
    assert error is not None
    match = re.match(
        r"not quasi-static: kinetic / stored \(internal \+ penalty\) energy is (\S+) at the end "
        r"of the loading \(step (\d+), limit kinetic_ratio_stop = 0\.005\): .*lower the punch "
        r"speed or the mass scaling",
        str(error),
    )
    assert match, error
    last = recorder.rows[-1]
    ratio = last["kinetic_energy"] / (last["internal_energy"] + last["penalty_energy"])
    assert int(match.group(2)) == last["step"] == summary["final"]["step"]
    assert float(match.group(1)) == pytest.approx(ratio, rel=2e-3)
    assert 0.005 < ratio < 0.25
    assert last["relative_density"] == pytest.approx(0.97, abs=1e-9)
    assert summary["status"] == "failed"
    _, summary, error = _run(_scene("explicit", MASS_SCALED, {**options, "quasi_static": False}))
    assert error is None and summary["status"] == "completed"


@pytest.mark.slow
def test_unscaled_run_of_the_same_scene_is_quasi_static():
    """Without mass scaling the scene of the test above keeps kinetic / internal energy below
    the 5% bound (measured 0.0016) and warns of nothing (about 20 000 steps, 15 s)."""
    _, summary, error = _run(_scene("explicit", MASS_SCALED))
    assert error is None
    assert summary["statistics"]["max_kinetic_to_internal"] < 0.05
    assert summary["statistics"]["quasi_static"] is True and summary["warnings"] == []


def _pressed_packing(loose_radius=None):
    """2 x 2 discs of radius 1.009 mm in the 4 x 4 mm die: each overlaps its neighbours, the
    walls and the punches by 0.9% of the radius (loading allows 1%), so at fineness 8 (polygon
    vertices on the disc extremes) every disc is in penetrating contact from the start. An
    optional disc of ``loose_radius`` mm sits in the central pore (gap 0.41 mm - radius)."""
    centres = [[1.0, 1.0], [3.0, 1.0], [1.0, 3.0], [3.0, 3.0]]
    radii = [1.009] * 4
    if loose_radius is not None:
        centres.append([2.0, 2.0])
        radii.append(loose_radius)
    return Packing(Die(4.0, 4.0), np.array(centres), np.array(radii), ["Cu"] * len(radii))


LOOSE_LOADING = {"target_density": 0.85, "punch_speed": 1.0, "unload": False}


def test_loose_particle_without_stabilisation_is_a_clear_error():
    """Without stabilisation a disc touching nothing has a free rigid-body motion and the
    tangent is singular: the run stops with a CompactionError naming the increment and exactly
    the particles without contact in the checkpointed state (here the loose disc 4), and
    saying what to set; scipy's MatrixRankWarning does not escape."""
    scene = _scene("implicit", LOOSE_LOADING, {"stabilisation": 0.0}, fineness=8)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        recorder, summary, error = _run(scene, _pressed_packing(0.2))
    assert not [w for w in caught if issubclass(w.category, spla.MatrixRankWarning)]
    match = re.match(
        r"implicit increment (\d+) in stage 'load' at punch travel \S+ mm: singular tangent, "
        r"nothing holds the rigid-body motion of particle\(s\) ([\d, ]+), which touch nothing "
        r"\(stabilisation = 0\); set \[solver\] stabilisation > 0",
        str(error),
    )
    assert match, error
    named = [int(b) for b in match.group(2).split(", ")]
    checkpoint = recorder.checkpoints[-1]
    assert int(checkpoint["step"]) == int(match.group(1)) - 1
    model = build_model(scene, _pressed_packing(0.2))
    force = np.abs(checkpoint["contact_force"]).sum(axis=1)
    untouched = [b for b in range(5) if force[model.mesh.node_body == b].max() == 0.0]
    assert named == untouched == [4]
    assert summary["status"] == "failed" and summary["error"] == str(error)


def _largest_displacements(recorder, bodies):
    """Largest nodal displacement (mm) of each of these bodies in the last snapshot."""
    final = recorder.snapshots[-1]
    body = np.zeros(len(final.nodes), dtype=int)
    body[final.elements.ravel()] = np.repeat(final.cell_data["body_id"], 4)
    displacement = np.abs(final.point_data["displacement"])
    return [float(displacement[body == b].max()) for b in bodies]


def test_default_stabilisation_holds_the_loose_particle_and_reports_its_energy():
    """With the default stabilisation (1e-6) the same run completes: the loose disc, on which
    no force acts, stays where it was to round-off, 1e-12 mm (its dofs decouple: the uniform
    compression that predicts the first increment moves it, and the first Newton iteration,
    linear in its dofs, takes it back; later predictors are zero there), and the summary reports
    the stabilisation energy as a fraction of the internal energy, numerical_dissipation /
    internal (1e-12), below the 1% warning bound (no warning)."""
    scene = _scene("implicit", LOOSE_LOADING, fineness=8)
    recorder, summary, error = _run(scene, _pressed_packing(0.2))
    assert error is None and summary["status"] == "completed"
    loose, pressed = _largest_displacements(recorder, (4, 2))
    assert loose < 1e-12
    assert pressed > 0.1
    energies = summary["energies"]
    fraction = energies["numerical_dissipation"] / energies["internal"]
    assert energies["numerical_to_internal"] == pytest.approx(fraction, rel=1e-12)
    assert 0.0 < energies["numerical_to_internal"] < 0.01
    assert summary["warnings"] == []


BACKWARD_EULER = {"dynamics": "backward_euler", "mass_scaling": 1e6}


def test_backward_euler_holds_the_loose_particle_without_stabilisation():
    """Inertia alone removes the singular tangent of the loose disc (the run above that stops
    without stabilisation completes): its dofs have the stiffness M / dt^2, and as no force
    acts on it its velocity stays zero, so it stays where it was to round-off (1e-12 mm) with
    the kinetic energy of the steady press alone (below 1e-3 of the internal energy), while the
    stabilisation-free run's numerical dissipation is backward Euler's own (positive, below
    1e-3 of the internal energy: the press is steady)."""
    options = {"stabilisation": 0.0, **BACKWARD_EULER}
    scene = _scene("implicit", LOOSE_LOADING, options, fineness=8)
    recorder, summary, error = _run(scene, _pressed_packing(0.2))
    assert error is None and summary["status"] == "completed"
    loose, pressed = _largest_displacements(recorder, (4, 2))
    assert loose < 1e-12
    assert pressed > 0.1
    assert 0.0 < summary["energies"]["numerical_to_internal"] < 1e-3
    assert summary["statistics"]["max_kinetic_to_internal"] < 1e-3


def _deposited(seed):
    """Six discs of 2 mm deposited by gravity (pymunk, the CLI's defaults)."""
    from packings.deposit import deposit
    from packings.sizes import monodisperse

    return deposit(monodisperse(6, 2.0), materials=np.full(6, "Cu"), seed=seed)


REARRANGING = {"target_density": 0.95, "punch_speed": 1.0}
SMOOTH = {"surface": "smooth"}


@pytest.mark.parametrize("seed", [2, 3])
def test_quasi_static_path_stops_where_the_deposited_discs_rearrange(seed):
    """What makes the next test one of rearrangement: six deposited discs (seeds 2 and 3,
    smooth contact, fineness 5) slip off one another as the punch comes down, and the
    quasi-static path (dynamics "none") stops with Newton's residual near 1 at 0.08 and 0.07
    mm of travel (rho 0.70 and 0.64), a disc having no nearby equilibrium. (Seed 1 it carries
    through, in 120 increments.)"""
    scene = _scene("implicit", REARRANGING, fineness=5, contact=SMOOTH)
    recorder, _, error = _run(scene, _deposited(seed))
    assert error is not None and "no convergence" in str(error)
    assert recorder.column("relative_density").max() < 0.75


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_backward_euler_carries_deposited_discs_through_rearrangement(seed):
    """With backward-Euler inertia (mass x 1e6) the scenes of the test above reach rho 0.95 and
    are released (57-68 increments, 7-8 cutbacks, about 6 s each): a disc that slips moves
    against its inertia, which a cut-back increment makes stiffer (M / dt^2). Equilibrium
    holds the ledger, W_c = W_int + the inertia's and stabilisation's work, to 1e-3 of the
    external work (measured 1e-11: the Newton residual), and the kinetic energy stays below
    1e-2 of the internal energy from a tenth of the travel on (measured 4.3e-4 to 6.2e-4): the
    pressures recorded are those of a compaction, not of a dynamic event. (Faceted contact is
    not enough: its normals jump at the polygon vertices, and with it the run of seed 1 stops
    at rho 0.92, the residual cycling about 2e-2.)"""
    scene = _scene("implicit", REARRANGING, BACKWARD_EULER, fineness=5, contact=SMOOTH)
    recorder, summary, error = _run(scene, _deposited(seed))
    assert error is None and summary["status"] == "completed"
    assert recorder.rows[-1]["stage"] == "release"
    assert summary["peak"]["relative_density"] == pytest.approx(0.95, rel=1e-9)
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]
    assert summary["statistics"]["max_kinetic_to_internal"] < 1e-2


def test_automatic_mass_scaling_fixes_the_kinetic_estimate_at_any_punch_speed():
    """mass_scaling = 0 scales the compact's mass so that, moving at the punch speed, it would
    carry AUTOMATIC_KINETIC_ESTIMATE of the work of compaction: the scaled estimate equals it
    (to round-off), the factor falls as 1 / v^2 with the punch speed v (so the inertia
    stiffness M v^2 / d^2 at a travel increment d is the same at every speed), and it never
    drops below the real mass (1) for a punch fast enough to need no scaling."""
    from mpfem.compaction.implicit import (
        AUTOMATIC_KINETIC_ESTIMATE,
        _Masses,
        automatic_mass_scaling,
    )
    from mpfem.compaction.quasi_static import kinetic_estimate
    from mpfem.element.measures import element_measures

    def scaling(speed):
        scene = _scene("implicit", {**REARRANGING, "punch_speed": speed}, fineness=5)
        model = build_model(scene, _deposited(1))
        program = LoadingProgram.from_scene(
            scene, model.initial_height, model.solid_area, model.width, speed
        )
        return model, program, automatic_mass_scaling(model, program)

    model, program, slow = scaling(1.0)
    area = element_measures(model.element, model.mesh.nodes, model.mesh.elements)
    scaled = _Masses(model.node_mass * slow, area, slow - 1.0)
    estimate = kinetic_estimate(model, scaled, 1.0, program.target_displacement)
    assert estimate == pytest.approx(AUTOMATIC_KINETIC_ESTIMATE, rel=1e-12)
    assert scaling(10.0)[2] == pytest.approx(slow / 100.0, rel=1e-12)
    assert scaling(1e6)[2] == 1.0


def test_kinetic_estimate_of_an_elastic_press_takes_the_elastic_stress():
    """A press that stays elastic does the work of the elastic stress, not of the flow stress:
    for a material whose yield stress (1e6 MPa) is far above E ln(h0 / h), the estimate's
    work is E ln(h0 / h) A_s ln(h0 / h), computed here independently from the model's mass,
    solid area and heights (to round-off, 1e-12), so the automatic mass scaling of an elastic
    disc between plates is not 1e3 times too large (tests/test_disc_plates.py: it pressed the
    disc 10-23% above Hertz with the flow stress in the estimate). Cu pressed by the same
    0.01 mm (E ln(h0 / h) = 300 MPa, above its initial flow stress of 200 MPa) keeps the
    flow stress."""
    from mpfem.compaction.implicit import _Masses
    from mpfem.compaction.quasi_static import kinetic_estimate
    from mpfem.element.measures import element_measures
    from mpfem.scene import build_scene

    travel = 0.01
    loading = {"punch_displacement": travel, "punch_speed": 1.0, "unload": False}
    elastic = {"law": "linear", "E": YOUNG, "nu": 0.3, "sigma_y": 1.0e6, "H": 0.0}
    for material, flow in ((elastic, None), (None, 448.0 * (448.0 / YOUNG) ** (0.126 / 0.874))):
        scene = _scene("implicit", loading)
        if material is not None:
            scene = build_scene(
                "unused.json", {"Cu": {**material, "density": 8.96}}, loading=loading
            )
        model = build_model(scene, _tetragonal())
        area = element_measures(model.element, model.mesh.nodes, model.mesh.elements)
        estimate = kinetic_estimate(model, _Masses(model.node_mass, area, 0.0), 1.0, travel)
        strain = math.log(model.initial_height / (model.initial_height - travel))
        # which stress acts: the elastic one below the yield stress, else the flow stress
        assert YOUNG * strain < 1e6 if flow is None else flow < YOUNG * strain
        stress = YOUNG * strain if flow is None else flow
        expected = 0.5 * model.node_mass.sum() / (stress * model.solid_area * strain)
        assert estimate == pytest.approx(expected, rel=1e-12)


def _backward_euler_start(options):
    """(summary, model, loading program) of the first increments of a backward-Euler run of the
    six rearranging discs at 1 mm/s, stopped by ``max_steps`` in ``options``."""
    scene = _scene(
        "implicit", REARRANGING, {"dynamics": "backward_euler", **options}, fineness=5,
        contact=SMOOTH,
    )  # fmt: skip
    _, summary, error = _run(scene, _deposited(1))
    assert error is None and summary["status"] == "max_steps"
    model = build_model(scene, _deposited(1))
    program = LoadingProgram.from_scene(
        scene, model.initial_height, model.solid_area, model.width, 1.0
    )
    return summary, model, program


def test_automatic_mass_scaling_is_reported():
    """A backward-Euler run with the default mass_scaling (0: automatic) names the factor it
    used in the summary's statistics (that of automatic_mass_scaling, about 1.5e7 for these
    six discs at 1 mm/s)."""
    from mpfem.compaction.implicit import automatic_mass_scaling

    summary, model, program = _backward_euler_start({"max_steps": 3})
    expected = automatic_mass_scaling(model, program)
    assert summary["statistics"]["mass_scaling"] == expected
    assert 1e6 < expected < 1e8


def test_kinetic_estimate_sets_the_automatic_factor():
    """[solver] kinetic_estimate replaces AUTOMATIC_KINETIC_ESTIMATE in the automatic factor:
    the factor is proportional to the estimate (to round-off, 1e-12, while above 1), a run
    reports the factor of its own estimate, and the key is refused beside a set mass_scaling
    or the quasi-static path (dynamics = "none"), where it would do nothing."""
    from mpfem.compaction.implicit import AUTOMATIC_KINETIC_ESTIMATE, automatic_mass_scaling
    from mpfem.scene.solver import parse_options

    summary, model, program = _backward_euler_start({"max_steps": 2, "kinetic_estimate": 2.5e-5})
    light = automatic_mass_scaling(model, program, 2.5e-5)
    assert summary["statistics"]["mass_scaling"] == light
    ratio = AUTOMATIC_KINETIC_ESTIMATE / 2.5e-5
    assert automatic_mass_scaling(model, program) == pytest.approx(ratio * light, rel=1e-12)
    for conflict in ({"mass_scaling": 1e4}, {"dynamics": "none"}):
        with pytest.raises(SceneError, match="kinetic_estimate = 2.5e-05 sets the automatic"):
            parse_options("implicit", {"kinetic_estimate": 2.5e-5, **conflict})
    with pytest.raises(SceneError, match=r"kinetic_estimate must lie in \[0.0, 1.0\]"):
        parse_options("implicit", {"kinetic_estimate": 2.0})


def _count_cutbacks(recorder, options, initial_height):
    """Cutbacks implied by the history: a twin of the increment control of
    mpfem.compaction.implicit. Increment k is planned at the last size (times ``growth``, up to
    max_increment, after an easy one), taken whole when the rest of the stage is within
    MERGE_FRACTION of it, and halved on each failure: size = first try x cutback^c."""
    initial, largest, _ = options.increments(initial_height)
    travel = recorder.column("punch_displacement_mm")
    iterations = recorder.column("iterations")
    target = travel[-1]
    planned, total = initial, 0
    for k in range(1, len(travel)):
        size = travel[k] - travel[k - 1]
        remaining = target - travel[k - 1]
        first_try = remaining if remaining <= planned * (1.0 + MERGE_FRACTION) else planned
        halvings = math.log(first_try / size) / math.log(1.0 / options.cutback)
        assert abs(halvings - round(halvings)) < 1e-9, (k, first_try, size)
        total += round(halvings)
        easy = iterations[k] <= options.easy_iterations
        planned = min(size * options.growth, largest) if easy else size
    return total


def test_increments_too_large_are_cut_back_and_counted():
    """Increments of 1 mm (a quarter of the cavity, 25 times the default largest) do not all
    converge: the run cuts back and still reaches rho = 0.9, and the summary's cutback count
    equals the halvings the history's increment sizes imply (the controller's rules replayed by
    :func:`_count_cutbacks`); with the default increments the same loading needs none. (Since
    the first increment starts from a uniform compression, 0.4 mm converges without cutbacks:
    measured 0 at 0.4 mm, 1 at 0.5, 2 at 0.6, 4 at 1.0.)"""
    loading = {"target_density": 0.9, "punch_speed": 1.0, "unload": False}
    large = {"initial_increment": 1.0, "max_increment": 1.0}
    recorder, summary, error = _run(_scene("implicit", loading, large))
    assert error is None and summary["peak"]["relative_density"] == pytest.approx(0.9, rel=1e-12)
    options = ImplicitOptions(initial_increment=1.0, max_increment=1.0)
    counted = _count_cutbacks(recorder, options, 4.0)
    assert summary["statistics"]["cutbacks"] == counted > 0
    recorder, summary, _ = _run(_scene("implicit", loading))
    counted = _count_cutbacks(recorder, ImplicitOptions(), 4.0)
    assert summary["statistics"]["cutbacks"] == 0 == counted


SOFT_PRESS = {"punch_displacement": 0.2, "punch_speed": 2000.0, "unload": False}


def test_soft_penalty_penetration_is_warned_in_explicit():
    """penalty_factor 0.01 (1000 x softer than the default) lets the explicit run's contacts
    sink in by more than 10% of the element size (measured 0.129 at 0.2 mm of punch travel):
    warned once, in the summary and the progress output, naming the remedy. The bound is the
    option's: with penetration_warning = 0.2, above the largest penetration, nothing is warned
    (the implicit solver's warning: tests/test_compaction_runs.py)."""
    lines = []
    _, summary, error = _run(_scene("explicit", SOFT_PRESS, penalty=0.01), progress=lines.append)
    assert error is None
    penetration = summary["statistics"]["max_penetration"]
    assert 0.1 < penetration < 0.2
    warned = [w for w in summary["warnings"] if w.startswith("[penetration]")]
    assert len(warned) == 1 and "raise [contact] penalty_factor" in warned[0]
    assert f"warning: {warned[0]}" in lines
    _, summary, _ = _run(_scene("explicit", SOFT_PRESS, {"penetration_warning": 0.2}, 0.01))
    assert summary["statistics"]["max_penetration"] == penetration
    assert not [w for w in summary["warnings"] if w.startswith("[penetration]")]


def test_explicit_step_falls_as_the_penalty_stiffens():
    """The step the explicit solver takes is 0.8 x the documented stable step with the penalty
    springs k = 2 x factor x E* (:func:`_stable_step`, to 1e-12): it falls as penalty_factor
    rises from 0.1 to 1000, from the element bound towards dt ~ factor^(-1/2) where the
    springs dominate (a ratio within 10% of sqrt(10) between 100 and 1000: measured 3.08)."""
    factors = [0.1, 1.0, 10.0, 100.0, 1000.0]
    steps = []
    for factor in factors:
        _, summary, _ = _run(_scene("explicit", SHORT_PRESS, {"max_steps": 1}, factor))
        steps.append(summary["statistics"]["time_step_s"])
        assert steps[-1] == pytest.approx(SAFETY * _stable_step(factor, 4), rel=1e-12)
    assert np.all(np.diff(steps) < 0.0)
    assert steps[-2] / steps[-1] == pytest.approx(math.sqrt(10.0), rel=0.1)


def test_stiff_penalty_runs_at_its_own_step_not_the_element_step():
    """With penalty_factor 1000 the element bound alone (springs left out) is 13.3 x the stable
    step: refused unforced; forced, the first step, in which the punch strikes the top nodes,
    breaks the energy balance. The automatic step (springs included) presses the same 0.02 mm
    with the balance closed to 1e-3 of the external work (measured 1.8e-5)."""
    element_only = _stable_step(1000.0, 4, springs=False)
    refused = _scene("explicit", SHORT_PRESS, {"time_step": element_only}, 1000.0)
    _, _, error = _run(refused)
    assert f"exceeds the stable step {_stable_step(1000.0, 4):.4e} s" in str(error)
    forced = {"time_step": element_only, "force_time_step": True}
    _, _, error = _run(_scene("explicit", SHORT_PRESS, forced, 1000.0))
    assert str(error).startswith("explicit step 1 (") and "energy balance error" in str(error)
    _, summary, error = _run(_scene("explicit", SHORT_PRESS, {}, 1000.0))
    assert error is None and summary["status"] == "completed"
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]


def test_inverted_element_stops_the_run_with_particle_and_checkpoint(tmp_path):
    """A step 8 x the stable one with the energy monitor switched off (energy_balance_limit
    1e300) drives the struck elements through themselves within a few steps: the run stops
    naming the step, the element and its particle (the particle the mesh gives that element),
    and checkpoint.npz in the output folder holds the state before that step: resumed from it,
    the run fails again at the same step and element (the resume is exact)."""
    options = {
        "time_step": 8.0 * _stable_step(10.0, 4),
        "force_time_step": True,
        "energy_balance_limit": 1e300,
    }
    scene = _scene("explicit", SHORT_PRESS, options)
    folder = tmp_path / "inverted"
    _, _, error = _run(scene, recorder=FileRecorder(folder))
    match = re.match(r"explicit step (\d+): element (\d+) of particle (\d+) inverted", str(error))
    assert match, error
    step, element, particle = (int(g) for g in match.groups())
    model = build_model(scene, _tetragonal())
    assert particle == int(model.mesh.element_body[element])
    assert _assert_clean_files(folder)["error"] == str(error)
    recorder, state = open_for_resume(folder)
    assert int(state["step"]) == step - 1
    _, _, again = _run(scene, recorder=recorder, resume=state)
    assert str(again) == str(error)


def test_punch_travel_beyond_full_density_is_refused():
    """Beyond full density (rho = A_s / (W h) = 1) plastic flow leaves the particles no room
    but to pass through one another, unseen by the contact (a 1.5 mm press of the 2 x 2
    packing at fineness 4 used to complete at rho = 1.13): a punch_displacement past
    h0 - A_s / W is a SceneError naming both travels; up to full density is accepted (h0 = 4,
    A_s = 12, W = 4: 1 mm, exact)."""
    scene = _scene("implicit", {"punch_displacement": 1.0, "punch_speed": 1.0})
    program = LoadingProgram.from_scene(scene, 4.0, 12.0, 4.0, 1.0)
    assert program.target_displacement == 1.0
    scene = _scene("implicit", {"punch_displacement": 1.2, "punch_speed": 1.0})
    with pytest.raises(SceneError, match=r"travel 1\.2 mm, beyond full density .* at 1 mm"):
        LoadingProgram.from_scene(scene, 4.0, 12.0, 4.0, 1.0)


def test_first_increment_of_a_vertex_contact_lattice_converges():
    """The box-fitted 20-disc HCP Cu compact on unturned fineness-12 meshes starts with every
    contact vertex against vertex (15-degree node spacing puts nodes at 0, 60, 120 degrees). Its
    first implicit increment starts Newton from a uniform vertical compression by the punch
    travel (nothing earlier to scale) and converges, as do the next ones: status "max_steps"
    after 3 increments (one cutback on the way, measured). From a zero start the first increment
    fails after every cutback (checked by replacing the predictor: CompactionError, the relative
    residual staying near 1).
    """
    loading = {"target_density": 0.95, "punch_speed": 1.0, "unload": False}
    options = {"initial_increment": 0.018, "max_increment": 0.018, "max_steps": 3}
    scene = _scene("implicit", loading, options, fineness=12, mesh={"rotation": 0.0})
    assert scene.mesh.rotation == 0.0
    _, summary, error = _run(scene, packings.hcp(20, 2.0, material="Cu"))
    assert error is None and summary["status"] == "max_steps"
    assert summary["statistics"]["steps"] == 3
