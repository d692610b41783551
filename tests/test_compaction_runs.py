"""Whole compaction runs: 2 x 2 tetragonal Cu (cu-packings-2d) with both solvers.

Material and friction of cu-packings-2d: E = 120 GPa, nu = 0.3, C = 448 MPa, n = 0.126,
mu = 0.2 between particles and against the punches, smooth die wall, 8.96 g/cm^3. Coarse
meshes (fineness 8, 48 quads per disc) keep each run to seconds.
"""

import math

import numpy as np
import pytest
from cu_material import cu_scene

import packings
from mpfem.compaction import CompactionError, run_compaction
from mpfem.compaction.implicit import median_element_size
from mpfem.compaction.measures import element_fields
from mpfem.compaction.model import build_model
from mpfem.results import MemoryRecorder

# initial yield stress C eps0^n, eps0 = (C / E)^(1 / (1 - n)), MPa
YIELD = 448.0 * (448.0 / 120000.0) ** (0.126 / (1.0 - 0.126))
# implicit increments small enough to resolve P(rho) for the comparison (h0 / 400)
# on the quasi-static path (dynamics "none"), the reference the backward-Euler default is
# compared with (test_backward_euler_inertia_leaves_a_steady_press_alone)
IMPLICIT_OPTIONS = {"max_increment": 0.01, "dynamics": "none"}
# explicit: 2 m/s punch, ~3.4e-4 s to rho = 0.97, about 100 periods 4 h0 / c (c = 4.6 km/s)
EXPLICIT_LOADING = {"target_density": 0.97, "punch_speed": 2000.0}


def _scene(kind, loading, options=None, fields_every=10, checkpoint_every=60.0, penalty=10):
    """The 2 x 2 Cu scene: mu = 0.2 between particles and against the punches, a smooth die
    wall, fineness 8, every step recorded; ``loading`` and ``options`` (of the solver ``kind``)
    as dicts of their scene-file keys."""
    return cu_scene(
        "unused.json",
        contact={"friction": 0.2, "wall_friction": 0.0, "penalty_factor": penalty},
        mesh={"fineness": 8},
        loading=loading,
        solver={"kind": kind, **(options or {})},
        output={
            "record_every": 1,
            "fields_every": fields_every,
            "checkpoint_every": checkpoint_every,
        },
    )


def _run(
    kind, loading, options=None, fields_every=10, checkpoint_every=60.0, resume=None, penalty=10
):
    scene = _scene(kind, loading, options, fields_every, checkpoint_every, penalty)
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    recorder = MemoryRecorder()
    summary = run_compaction(scene, packing, recorder, resume=resume, progress=None)
    return recorder, summary


@pytest.fixture(scope="module")
def implicit_run():
    return _run("implicit", {"target_density": 0.97, "punch_speed": 1.0}, IMPLICIT_OPTIONS)


@pytest.fixture(scope="module")
def explicit_run():
    return _run("explicit", EXPLICIT_LOADING)


def _pressure_at(recorder, density):
    """Punch pressure at a relative density of the loading stage (linear interpolation)."""
    load = recorder.column("stage") == "load"
    return float(
        np.interp(
            density,
            recorder.column("relative_density")[load],
            recorder.column("punch_pressure_MPa")[load],
        )
    )


# backward-Euler implicit dynamics: the compact's mass x 1e6 (its kinetic energy at the punch
# speed is then about 1e-4 of the work of compaction, mpfem.compaction.quasi_static)
DYNAMIC_OPTIONS = {**IMPLICIT_OPTIONS, "dynamics": "backward_euler", "mass_scaling": 1e6}


@pytest.fixture(scope="module")
def dynamic_run():
    return _run("implicit", {"target_density": 0.97, "punch_speed": 1.0}, DYNAMIC_OPTIONS)


@pytest.mark.parametrize("kind", ["implicit", "explicit"])
def test_pressed_to_density_and_released(kind, implicit_run, explicit_run):
    """Loading stops at rho = 0.97 (a box-measure target is met exactly: 1e-12); release ends
    with zero punch force and the bottom punch unloaded; the final snapshot keeps residual von
    Mises stress above half the initial yield stress somewhere (plastic deformation locks in
    stress; an unloaded elastic compact would be stress-free); springback (height recovered) is
    positive; penetration stays below 1% of the element size (penalty factor 10 at ~600 MPa)."""
    recorder, summary = {"implicit": implicit_run, "explicit": explicit_run}[kind]
    assert summary["status"] == "completed"
    assert summary["peak"]["relative_density"] == pytest.approx(0.97, rel=1e-12)
    assert recorder.rows[-1]["stage"] == "release"
    assert recorder.rows[-1]["punch_pressure_MPa"] == 0.0
    # the compact is free, not merely parted from a punch that outran its springback: the
    # bottom punch carries < 1% of the peak load (the explicit release criterion)
    peak = summary["peak"]["punch_pressure_MPa"]
    assert abs(recorder.rows[-1]["bottom_pressure_MPa"]) < 0.01 * peak
    final = recorder.snapshots[-1]
    assert final.step == recorder.rows[-1]["step"]
    assert final.cell_data["von_mises"].max() > 0.5 * YIELD
    assert summary["springback"]["height_recovered_mm"] > 0.0
    assert summary["statistics"]["max_penetration"] < 0.01
    for row in recorder.rows:
        assert all(math.isfinite(v) for v in row.values() if isinstance(v, float))


def test_implicit_energy_balance_and_stabilisation(implicit_run):
    """Equilibrium makes the contact work equal internal + stabilisation work, W_c = W_int +
    D_num, up to the Newton residual (1e-6 relative) and the trapezoidal rule over increments:
    bounded by 1e-3 of the external work. The stabilisation takes less than 1% of W_int."""
    _, summary = implicit_run
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]
    assert energies["numerical_to_internal"] < 0.01
    assert energies["friction_dissipation"] > 0.0


def test_explicit_run_is_quasi_static(explicit_run):
    """The explicit run's kinetic energy stays below 5% of the internal energy (the quasi-static
    claim) and the central-difference energy balance closes to 1% of the external work."""
    _, summary = explicit_run
    assert summary["statistics"]["quasi_static"]
    assert summary["statistics"]["max_kinetic_to_internal"] < 0.05
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 0.01 * energies["external_work"]


@pytest.mark.parametrize("density", [0.85, 0.90, 0.95])
def test_solvers_agree_on_pressure(implicit_run, explicit_run, density):
    """Implicit (F-bar Q4, quasi-static) and explicit (one-point Q4 + hourglass control,
    dynamic at 2 m/s) punch pressures agree within 5% (the acceptance bound) at rho = 0.85,
    0.90, 0.95: two element formulations and two time integrations of the same problem."""
    implicit = _pressure_at(implicit_run[0], density)
    explicit = _pressure_at(explicit_run[0], density)
    assert explicit == pytest.approx(implicit, rel=0.05)


@pytest.mark.parametrize("density", [0.85, 0.90, 0.95])
def test_backward_euler_inertia_leaves_a_steady_press_alone(implicit_run, dynamic_run, density):
    """The inertia force M a acts on changes of velocity only: on a lattice pressed at a steady
    speed (which the quasi-static path carries through) backward Euler gives the quasi-static
    punch pressure. Measured: within 5e-5 at rho 0.85 / 0.90 / 0.95, the inertia taking 1.3e-4
    of the internal energy (numerical dissipation 2.2e-4 against the stabilisation's 8.4e-5 of
    the quasi-static run). P may depart locally by more than that share (mass x 1e8: 1.2% of
    the internal energy, P +1.1% at 0.90), so the bound is about ten times the share, 0.2%;
    kinetic energy below 1e-3 of the internal energy throughout (measured 5.8e-4)."""
    quasi_static = _pressure_at(implicit_run[0], density)
    assert _pressure_at(dynamic_run[0], density) == pytest.approx(quasi_static, rel=2e-3)
    _, summary = dynamic_run
    assert summary["statistics"]["max_kinetic_to_internal"] < 1e-3
    energies = summary["energies"]
    assert abs(energies["balance_error"]) < 1e-3 * energies["external_work"]
    assert 0.0 < energies["numerical_to_internal"] < 1e-3


def _particle_means(recorder):
    """Area-weighted particle means of pressure, von Mises and plastic strain at the end of
    loading (the peak-load snapshot)."""
    end_of_load = max(row["step"] for row in recorder.rows if row["stage"] == "load")
    peak = next(s for s in recorder.snapshots if s.step == end_of_load)
    body = peak.cell_data["body_id"]
    xe = peak.nodes[peak.elements]
    area = 0.5 * np.abs(
        (xe[:, 2, 0] - xe[:, 0, 0]) * (xe[:, 3, 1] - xe[:, 1, 1])
        - (xe[:, 2, 1] - xe[:, 0, 1]) * (xe[:, 3, 0] - xe[:, 1, 0])
    )
    names = ("pressure", "von_mises", "equivalent_plastic_strain")
    return {n: np.bincount(body, area * peak.cell_data[n]) / np.bincount(body, area) for n in names}


def test_tetragonal_particles_mirror_left_right(implicit_run):
    """The 2 x 2 tetragonal compact is mirror symmetric about x = W/2: at peak load particles
    0 / 1 (bottom row) and 2 / 3 (top row) have the same mean pressure, von Mises stress and
    plastic strain within 1% (Newton tolerance 1e-5 and the two-pass contact's slave / master
    order are the only asymmetries)."""
    for name, means in _particle_means(implicit_run[0]).items():
        assert abs(means[0] - means[1]) < 0.01 * abs(means[:2].mean()), name
        assert abs(means[2] - means[3]) < 0.01 * abs(means[2:].mean()), name


def test_tetragonal_particles_mirror_top_bottom(implicit_run):
    """The compact is also mirror symmetric about y = h/2 in the quasi-static limit (the
    stabilisation of absolute motion is the only asymmetry, 3e-5 of the internal energy):
    bottom and top rows agree within 1%."""
    for name, means in _particle_means(implicit_run[0]).items():
        assert abs(means[0] - means[2]) < 0.01 * abs(means.mean()), name


def _comparable(rows):
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows]


EXPLICIT_SHORT = {"punch_displacement": 0.03, "punch_speed": 2000.0, "unload": False}


@pytest.mark.parametrize(
    "kind,loading,options,stop",
    [
        ("implicit", {"target_density": 0.9, "punch_speed": 1.0}, {}, {"max_steps": 6}),
        (
            "implicit",
            {"target_density": 0.9, "punch_speed": 1.0},
            {"dynamics": "backward_euler", "mass_scaling": 1e6},
            {"max_steps": 6},
        ),
        ("explicit", EXPLICIT_SHORT, {"element": "fbar"}, {"max_steps": 700}),
        ("explicit", EXPLICIT_SHORT, {"element": "onepoint"}, {"max_steps": 700}),
    ],
)
def test_resume_gives_the_same_history(kind, loading, options, stop):
    """A run stopped after k steps and resumed from its last checkpoint records exactly (bit
    for bit, wall time aside) the rows and summary figures of the run left alone (both
    explicit elements: per Gauss point and per element material state; the backward-Euler
    implicit run carries its velocities through the checkpoint)."""
    whole, whole_summary = _run(kind, loading, options, checkpoint_every=1e-9)
    first, summary = _run(kind, loading, {**options, **stop}, checkpoint_every=1e-9)
    assert summary["status"] == "max_steps"
    checkpoint = first.checkpoints[-1]
    resumed, resumed_summary = _run(
        kind, loading, options, checkpoint_every=1e-9, resume=checkpoint
    )
    done = int(np.asarray(checkpoint["step"]))
    before = [row for row in first.rows if row["step"] <= done]
    assert 0 < done < whole.rows[-1]["step"]
    assert _comparable(before + resumed.rows) == _comparable(whole.rows)
    assert resumed_summary["final"] == whole_summary["final"]


def test_explicit_refuses_a_step_above_the_stable_one():
    """A fixed time step above the stable step (penalty included) is refused with a message
    naming both steps; forced, a step 3x the stable one blows up and is stopped with a clear
    error, nothing non-finite recorded."""
    loading = {"punch_displacement": 0.05, "punch_speed": 2000.0}
    with pytest.raises(CompactionError, match="exceeds the stable step"):
        _run("explicit", loading, {"time_step": 1e-6})
    recorder = MemoryRecorder()
    scene = _scene("explicit", loading, {"time_step": 6e-8, "force_time_step": True})
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    with pytest.raises(CompactionError, match="explicit step"):
        run_compaction(scene, packing, recorder, progress=None)
    assert recorder.summary["status"] == "failed"
    for row in recorder.rows:
        assert all(math.isfinite(v) for v in row.values() if isinstance(v, float))


def test_implicit_gives_up_with_advice_and_a_checkpoint():
    """With one Newton iteration allowed no increment converges: after max_cutbacks the run
    stops with a CompactionError naming the increment and what to change, and the last good
    state is checkpointed."""
    recorder = MemoryRecorder()
    options = {
        "max_iterations": 1,
        "max_cutbacks": 2,
        "residual_tolerance": 1e-14,
        "dynamics": "none",  # the quasi-static path's advice names backward Euler
    }
    scene = _scene("implicit", {"target_density": 0.9, "punch_speed": 1.0}, options)
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    advice = r"implicit increment 1 .*Try a smaller.*rearrange, \[solver\] dynamics = \"backward_eu"
    with pytest.raises(CompactionError, match=advice):
        run_compaction(scene, packing, recorder, progress=None)
    assert len(recorder.checkpoints) == 1
    assert recorder.summary["status"] == "failed"
    assert recorder.summary["statistics"]["cutbacks"] == 3


def test_snapshots_carry_the_fields(implicit_run):
    """Snapshots (start, periodic, peak, end) hold the required cell and point fields with the
    mesh's sizes; the start one is stress-free and the element averages match the state."""
    recorder, _ = implicit_run
    first = recorder.snapshots[0]
    assert first.step == 0
    n_elements = first.elements.shape[0]
    for snapshot in recorder.snapshots:
        for name in ("von_mises", "equivalent_plastic_strain", "pressure", "body_id"):
            assert snapshot.cell_data[name].shape == (n_elements,)
        assert snapshot.point_data["displacement"].shape == snapshot.nodes.shape
    assert np.all(first.cell_data["von_mises"] == 0.0)
    zero = element_fields(np.zeros((n_elements, 4, 4)), np.zeros((n_elements, 4)))
    np.testing.assert_array_equal(zero["pressure"], first.cell_data["pressure"])


def test_krylov_linear_solver_matches_direct():
    """The pyamg-preconditioned GMRES option (tolerance 1e-10) reproduces the direct solver's
    history: Newton converges to the same tolerance from either, so the pressures agree to the
    residual tolerance (1e-5 relative; 1e-4 allows the differing last iterates) at every punch
    travel both runs reach (to 1e-12 mm). Increments do not grow (growth = 1), so a Newton
    iteration more or less in one solver cannot change the increment sequence, and an increment
    cut back in one solver only (Newton failing in it on some machine) halves the later ones,
    whose travels still include every travel of the other run: asserted, the common travels
    are no further apart than the largest increment of either run, at least 10 of them."""
    loading = {"punch_displacement": 0.1, "punch_speed": 1.0, "unload": False}
    direct, _ = _run("implicit", loading, {"growth": 1.0})
    krylov, _ = _run("implicit", loading, {"growth": 1.0, "linear_solver": "krylov"})
    travel = direct.column("punch_displacement_mm")
    travel_krylov = krylov.column("punch_displacement_mm")
    common = travel[np.abs(travel[:, None] - travel_krylov[None, :]).min(axis=1) <= 1e-12]
    largest = max(np.diff(travel).max(), np.diff(travel_krylov).max())
    assert common.size >= 10 and np.diff(common).max() <= largest * (1.0 + 1e-9)
    p_direct = np.interp(common, travel, direct.column("punch_pressure_MPa"))
    p_krylov = np.interp(common, travel_krylov, krylov.column("punch_pressure_MPa"))
    np.testing.assert_allclose(p_krylov, p_direct, rtol=1e-4, atol=1e-4 * p_direct.max())


def test_step_limit_reaches_newton_and_leaves_the_equilibrium(monkeypatch):
    """``[solver] step_limit`` reaches every Newton solve as max(step_limit x the median element
    size, the increment's punch travel) in mm (a spy on newton_solve), and only shortens
    steps: the converged pressures equal the unlimited run's to the residual tolerance (1e-5
    relative; 1e-4 allows the differing last iterates, as the Krylov test above) at every
    punch travel, the increments fixed (growth 1: measured, the same 10 increments, P within
    4e-10 MPa of 112 MPa, one Newton iteration more in all)."""
    import mpfem.compaction.increment as increment

    limits = []
    newton = increment.newton_solve

    def spy(*args, **kwargs):
        limits.append(kwargs["step_limit"])
        return newton(*args, **kwargs)

    loading = {"punch_displacement": 0.1, "punch_speed": 1.0, "unload": False}
    plain, _ = _run("implicit", loading, {"growth": 1.0})
    monkeypatch.setattr(increment, "newton_solve", spy)
    limited, _ = _run("implicit", loading, {"growth": 1.0, "step_limit": 0.01})
    scene = _scene("implicit", loading, {"growth": 1.0, "step_limit": 0.01})
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    size = median_element_size(build_model(scene, packing))
    travel = limited.column("punch_displacement_mm")
    expected = np.maximum(0.01 * size, np.diff(travel))
    assert min(limits) >= 0.01 * size > 0.0
    # each converged increment was solved under its own limit (a cut-back attempt, on some
    # machine, adds its own entry)
    assert np.isclose(np.array(limits)[:, None], expected[None, :], rtol=1e-9).any(axis=0).all()
    t_plain = plain.column("punch_displacement_mm")
    assert np.abs(travel - t_plain).max() <= 1e-12 * t_plain.max()
    p_plain = plain.column("punch_pressure_MPa")
    np.testing.assert_allclose(
        limited.column("punch_pressure_MPa"), p_plain, rtol=1e-4, atol=1e-4 * p_plain.max()
    )


def test_hold_keeps_the_punch_in_place():
    """A hold of 0.5 s in 2 increments keeps the punch at its final travel (the hold is at
    constant position) and ends exactly hold_time later; the material being rate-independent,
    the pressure can only relax (the arctan friction creeps below v_c and the pseudo-viscous
    stabilisation lets go of its force): it does not rise during the hold. This holds on the
    quasi-static path; under backward Euler the compact's momentum at the stop makes the
    pressure swing back up by 1.1e-4 of it in the hold's second increment (measured)."""
    loading = {"punch_displacement": 0.1, "punch_speed": 1.0, "hold_time": 0.5, "unload": False}
    recorder, summary = _run("implicit", loading, {"hold_increments": 2, "dynamics": "none"})
    stages = recorder.column("stage")
    hold = stages == "hold"
    assert np.count_nonzero(hold) == 2
    end_of_load = np.flatnonzero(stages == "load")[-1]
    travel = recorder.column("punch_displacement_mm")
    assert np.all(travel[hold] == travel[end_of_load])
    pressure = recorder.column("punch_pressure_MPa")
    assert np.all(np.diff(pressure[end_of_load:]) <= 1e-9 * pressure[end_of_load])
    assert recorder.column("time_s")[-1] == pytest.approx(0.1 + 0.5, rel=1e-12)
    assert summary["final"]["stage"] == "done"


def test_excessive_penetration_is_warned():
    """A penalty 1000 times softer than the default lets contacts sink in by more than 10% of
    the element size at ~100 MPa (penetration ~ p h / (factor E*)); the run warns once, naming
    the penetration and the remedy."""
    loading = {"punch_displacement": 0.1, "punch_speed": 1.0, "unload": False}
    _, summary = _run("implicit", loading, penalty=0.01)
    assert summary["statistics"]["max_penetration"] > 0.1
    warned = [w for w in summary["warnings"] if w.startswith("[penetration]")]
    assert len(warned) == 1 and "penalty_factor" in warned[0]


def test_snapshots_carry_contact_forces_for_the_force_network(implicit_run):
    """The peak-load snapshot holds the nodal contact forces. Two checks with known answers:
    each particle is in equilibrium under its contact forces alone (the internal forces of a body
    sum to zero for any stress field, so the sum is the Newton residual plus the stabilisation:
    below 1e-4 of the sum of magnitudes, ten times the Newton tolerance 1e-5), and in the 2 x 2
    compact every particle carries load at 4 contacts (one horizontal and one vertical
    neighbour, one die wall, one punch)."""
    from mpfem.analysis import contact_network, snapshot_from_fields

    recorder, _ = implicit_run
    end_of_load = max(row["step"] for row in recorder.rows if row["stage"] == "load")
    peak = next(s for s in recorder.snapshots if s.step == end_of_load)
    force = peak.point_data["contact_force"]
    body = np.zeros(len(peak.nodes), dtype=int)
    body[peak.elements.ravel()] = np.repeat(peak.cell_data["body_id"], 4)
    for b in range(4):
        on_body = force[body == b]
        assert np.linalg.norm(on_body.sum(axis=0)) < 1e-4 * np.linalg.norm(on_body, axis=1).sum()
    height = next(r for r in recorder.rows if r["step"] == end_of_load)["cavity_height_mm"]
    contacts = contact_network(snapshot_from_fields(peak, die_width=4.0, cavity_height=height))
    assert contacts.force_source == "contact_force"
    assert contacts.coordination_numbers(walls=True, load_carrying=True).tolist() == [4, 4, 4, 4]


def test_explicit_release_waits_for_the_compact_to_unload():
    """With heavy mass scaling (target step 6e-8 s, about 10x the mass) the compact springs back
    more slowly than the punch retracts at 2000 mm/s, so the punch parts from a still-loaded
    compact; the release stage must go on until the bottom punch carries < 1% of the peak load
    (the compact is free), and the height recovered must be positive."""
    recorder, summary = _run(
        "explicit",
        {"target_density": 0.9, "punch_speed": 2000.0},
        {"target_time_step": 6e-8, "element": "fbar"},
    )
    peak = summary["peak"]["punch_pressure_MPa"]
    assert recorder.rows[-1]["stage"] == "release"
    assert recorder.rows[-1]["punch_pressure_MPa"] == 0.0
    assert abs(recorder.rows[-1]["bottom_pressure_MPa"]) < 0.01 * peak
    assert summary["springback"]["height_recovered_mm"] > 0.0


def test_explicit_run_with_arctan_friction_warns_that_it_chatters():
    """An explicit run given the arctan law warns, before its first step, that the traction
    reverses every step above a contact pressure it names (here m / dt is far below the law's
    viscous slope: the pressure is under 100 MPa, arctan_chatter_pressure); the default law of
    the explicit solver (stick / slip) does not warn."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    loading = {"punch_displacement": 0.05, "punch_speed": 2000.0}
    warnings = {}
    for law in ("arctan", "auto"):
        scene = _scene("explicit", loading, {"max_steps": 20})
        scene = cu_scene(
            "unused.json",
            contact={"friction": 0.2, "friction_law": law},
            mesh=scene.mesh,
            loading=scene.loading,
            solver=scene.solver,
            output=scene.output,
        )
        recorder = MemoryRecorder()
        summary = run_compaction(scene, packing, recorder, progress=None)
        warnings[law] = [w for w in summary["warnings"] if w.startswith("[friction]")]
    assert len(warnings["arctan"]) == 1 and "reverses its traction" in warnings["arctan"][0]
    assert warnings["auto"] == []
