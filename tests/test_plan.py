"""``mpfem plan``: mesh sizes, travel, step counts and the explicit step agree with the solver."""

import math
import sys

import numpy as np
import pytest
import tomli_w
from cu_material import cu_scene

import packings
from mpfem import plan
from mpfem.cli import main
from mpfem.compaction import LoadingProgram, build_model, parse_options, run_compaction
from mpfem.compaction.dynamics import element_time_steps
from mpfem.results import MemoryRecorder

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def scene(
    kind="implicit", fineness=8, target=None, hold=0.0, options=None, mesh="structured",
    rotation=None, packing="p.json", law="auto", surface="smooth",
):  # fmt: skip
    """The Cu test scene: friction 0.2 (friction_law ``law``, contact ``surface``), ``target``
    (a [loading] stop, default target density 0.85) at 1000 mm/s, ``hold`` s, no unloading;
    ``options`` the solver's keys."""
    mesh_table = {"fineness": fineness, "kind": mesh}
    if rotation is not None:
        mesh_table["rotation"] = rotation
    loading = {"punch_speed": 1000.0, "hold_time": hold, "unload": False}
    return cu_scene(
        packing,
        contact={"friction": 0.2, "friction_law": law, "surface": surface},
        mesh=mesh_table,
        loading={**(target or {"target_density": 0.85}), **loading},
        solver={"kind": kind, **(options or {})},
    )


def mixed_packing() -> packings.Packing:
    """Two 2 mm discs and two 1 mm discs side by side in a 6 x 2.5 mm die (sizes differ, so
    per-particle counts and the smallest element size follow the small discs)."""
    return packings.Packing(
        centres=np.array([[1.0, 1.0], [3.0, 1.0], [4.5, 0.5], [5.5, 0.5]]),
        radii=np.array([1.0, 1.0, 0.5, 0.5]),
        material=np.array(["Cu"] * 4),
        die=packings.Die(width=6.0, height=2.5),
    )


@pytest.mark.parametrize(
    "mesh_kind, fineness", [("structured", 6), ("structured", 8), ("structured", 13), ("gmsh", 8)]
)
def test_mesh_sizes_equal_the_solver_model(mesh_kind, fineness):
    """The counts (elements, nodes, DOFs, segments, per particle and in total; by arithmetic for
    structured meshes, by meshing for gmsh), the meshed area and the smallest element length
    equal those of the model the solver builds; counts exactly, areas and lengths to 1e-12
    (round-off of summing in another order)."""
    if mesh_kind == "gmsh":
        pytest.importorskip("gmsh")
    the_scene, packing = scene(fineness=fineness, mesh=mesh_kind), mixed_packing()
    sizes = plan.mesh_sizes(the_scene, packing)
    model = build_model(the_scene, packing)
    mesh = model.mesh
    np.testing.assert_array_equal(sizes.elements, np.diff(mesh.body_element_start))
    np.testing.assert_array_equal(sizes.nodes, np.diff(mesh.body_node_start))
    np.testing.assert_array_equal(sizes.segments, np.diff(mesh.body_segment_start))
    assert (sizes.n_elements, sizes.n_nodes) == (mesh.n_elements, mesh.n_nodes)
    assert (sizes.n_dofs, sizes.n_segments) == (model.n_dofs, model.boundary.n_segments)
    assert sizes.solid_area == pytest.approx(model.solid_area, rel=1e-12)
    # element_time_steps is L_e / c_d: times c_d it is the solver's element length
    c_d = np.sqrt(120000.0 * 0.7 / (1.3 * 0.4) / model.element_density)
    length = element_time_steps(mesh.nodes, mesh.elements, model.params, model.element_density)
    assert sizes.smallest_element_size == pytest.approx((length * c_d).min(), rel=1e-12)


@pytest.mark.parametrize("options", [{}, {"target_time_step": 5e-8}, {"mass_scaling": 4.0}])
def test_explicit_step_is_the_solvers_first_step(options):
    """The planned explicit step equals the step the solver takes first (same function on the
    same model, mass scaling included): equal to 1e-12."""
    the_scene = scene(kind="explicit", fineness=6, options=options)
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    result = plan.plan_scene(the_scene, packing)
    recorder = MemoryRecorder()
    changed = scene(kind="explicit", fineness=6, options={**options, "max_steps": 1})
    summary = run_compaction(changed, packing, recorder, progress=None)
    assert summary["final"]["step"] == 1
    assert result.time_step == pytest.approx(summary["final"]["time_s"], rel=1e-12)


def test_travel_and_explicit_step_count():
    """Target density: travel = h0 - A_s / (W rho) exactly (1e-12); steps = ceil((loading time
    + hold) / dt) with loading time = travel / speed; expected steps and wall time follow by the
    module's constants."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    the_scene = scene(kind="explicit", fineness=6, hold=1e-4)
    result = plan.plan_scene(the_scene, packing)
    travel = 4.0 - result.mesh.solid_area / (4.0 * 0.85)
    assert result.travel == pytest.approx(travel, rel=1e-12)
    assert result.loading_time == pytest.approx(travel / 1000.0, rel=1e-12)
    assert result.steps == math.ceil((travel / 1000.0 + 1e-4) / result.time_step)
    assert result.expected_steps == math.ceil(result.steps * plan.EXPLICIT_STEP_GROWTH)
    assert result.wall_time == pytest.approx(
        result.expected_steps * plan.explicit_step_seconds(result.mesh.n_elements), rel=1e-12
    )


def test_travel_of_pressure_and_curve_targets():
    """A pressure target travels at most to full density, h0 - A_s / W (upper bound); a
    displacement curve that stops short of it ends at its last point (0.3 mm at 2e-3 s)."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    pressure = plan.plan_scene(scene(target={"target_pressure": 300.0}), packing)
    assert pressure.travel == pytest.approx(4.0 - pressure.mesh.solid_area / 4.0, rel=1e-12)
    assert "upper bound" in pressure.travel_basis
    curve = scene(
        target={"punch_displacement": 0.5, "displacement_curve": [[0.0, 0.0], [2e-3, 0.3]]}
    )
    result = plan.plan_scene(curve, packing)
    assert (result.travel, result.loading_time) == pytest.approx((0.3, 2e-3), rel=1e-12)


def test_implicit_increment_count():
    """Increments 0.02, 0.03, 0.045, 0.0675, 0.10125, 0.151875, then 0.2 (largest): 1.0 mm needs
    9 (8 reach 0.815625); 0.615625 mm exactly 7; a remainder below 1% of an increment is merged
    (0.615625 + 0.001 mm still 7). Counted by hand from the solver's increment rule."""
    options = parse_options("implicit", {"initial_increment": 0.02, "max_increment": 0.2})
    assert plan.implicit_increments(options, 8.0, 1.0) == 9
    assert plan.implicit_increments(options, 8.0, 0.615625) == 7
    assert plan.implicit_increments(options, 8.0, 0.615625 + 0.001) == 7


def test_turned_meshes_cost_the_measured_iteration_ratio_more():
    """Implicit on a turned mesh: the same increments and sizes, the wall time times
    TURNED_MESH_ITERATION_RATIO (1e-12; its Newton iterations, measured)."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    turned = plan.plan_scene(scene(fineness=12), packing)
    plain = plan.plan_scene(plan.with_fineness(turned.scene, 12.0, rotation=0.0), packing)
    assert (plain.scene.mesh.rotation, turned.scene.mesh.rotation) == (0.0, 0.25)
    assert turned.steps == plain.steps and turned.mesh.n_elements == plain.mesh.n_elements
    assert turned.wall_time == pytest.approx(
        plain.wall_time * plan.TURNED_MESH_ITERATION_RATIO, rel=1e-12
    )


def test_upper_wall_time_for_large_increments():
    """Implicit increments larger than the calibration's h0 / 400 (the default h0 / 40) give an
    upper wall time of LARGE_INCREMENT_WALL_RATIO x the estimate; at h0 / 400 there is none."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    default = plan.plan_scene(scene(), packing)
    assert default.wall_time_upper == pytest.approx(
        default.wall_time * plan.LARGE_INCREMENT_WALL_RATIO, rel=1e-12
    )
    small = plan.plan_scene(scene(options={"max_increment": 0.01}), packing)  # h0 = 4 mm
    assert small.wall_time_upper is None


def test_implicit_count_matches_an_easy_run():
    """On a run whose increments all converge easily (no cutbacks), the solver takes exactly the
    planned number of increments (hold increments included). "Easy" is made to hold with a
    margin rather than by luck: this run's increments take at most 7 Newton iterations here, one
    above the default easy limit of 6, so the scene sets easy_iterations = 10 and the test checks
    that every increment stayed within it (another BLAS may change an iteration or two)."""
    the_scene = scene(
        fineness=6, target={"target_density": 0.80}, hold=0.01, options={"easy_iterations": 10}
    )
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    result = plan.plan_scene(the_scene, packing)
    recorder = MemoryRecorder()
    summary = run_compaction(the_scene, packing, recorder, progress=None)
    assert summary["statistics"]["cutbacks"] == 0
    assert max(row["iterations"] for row in recorder.rows) <= 10
    assert summary["statistics"]["steps"] == result.steps


@pytest.mark.parametrize("rotation", sorted(plan.ACCURACY_TABLES))
def test_accuracy_table_lookup(rotation):
    """Inside the measured range the error is interpolated linearly between neighbours, outside
    it (and for an unmeasured rotation) it is None; the cheapest fineness within a target is the
    smallest measured one meeting it, and none below the best measured error."""
    table = plan.accuracy_table(rotation)
    measured = sorted(table)
    low, high = measured[0], measured[1]
    assert plan.expected_error(0.5 * (low + high), rotation) == pytest.approx(
        0.5 * (table[low] + table[high])
    )
    assert plan.expected_error(measured[0] - 1.0, rotation) is None
    assert plan.expected_error(measured[-1] + 1.0, rotation) is None
    assert plan.expected_error(measured[0], 0.123) is None
    smallest = min(table.values())
    best = plan.cheapest_fineness(smallest, rotation)
    assert table[best] == smallest
    assert all(table[f] > smallest for f in measured if f < best)
    assert plan.cheapest_fineness(0.5 * smallest, rotation) is None


def test_best_charted_setting_is_the_smallest_fineness_over_all_rotations():
    """best_charted picks, among the tables' cheapest fineness within the target, the smallest
    fineness, and reports its rotation and error; below every table's best error it is None."""
    for target in (0.02, 0.05, 0.10, 0.25, 0.5):
        candidates = [
            (plan.cheapest_fineness(target, r), r)
            for r in plan.ACCURACY_TABLES
            if plan.cheapest_fineness(target, r) is not None
        ]
        best = plan.best_charted(target)
        if not candidates:
            assert best is None
            continue
        fineness, rotation = min(candidates)
        assert best == (rotation, fineness, plan.ACCURACY_TABLES[rotation][fineness])
    floor = min(min(t.values()) for t in plan.ACCURACY_TABLES.values())
    assert plan.best_charted(0.5 * floor) is None


def test_command_prints_and_refuses_bad_scenes(tmp_path, capsys):
    """The command prints the sizes and the labelled estimate and exits 0; an unknown key, a
    missing file and a bad --accuracy are one-line errors with exit status 2."""
    packings.save(packings.tetragonal(n=4, diameter=2.0, material="Cu"), tmp_path / "p.json")
    good = tmp_path / "s.toml"
    good.write_text(scene(fineness=8, packing=tmp_path / "p.json").to_toml(base=tmp_path))
    assert main(["plan", str(good)]) == 0
    out = capsys.readouterr().out
    assert "4 particles" in out and "ESTIMATE (implicit)" in out and "basis:" in out
    memory = plan.plan_scene(scene(fineness=8), packings.load(tmp_path / "p.json")).memory
    assert f"memory: about {memory / 1e6:.0f} MB (estimate: 180 MB + 12 kB x elements" in out
    assert "expected accuracy" in out
    # fineness 8 gets rotation 0: the lattice note is printed; a turned mesh gets none
    assert "is a tetragonal lattice and [mesh] rotation is 0" in out
    turned = tmp_path / "t.toml"
    turned_scene = scene(fineness=8, rotation=0.25, packing=tmp_path / "p.json")
    turned.write_text(turned_scene.to_toml(base=tmp_path))
    assert main(["plan", str(turned)]) == 0
    out = capsys.readouterr().out
    assert "lattice and [mesh] rotation" not in out
    # the default backward Euler is told that the implicit tables are quasi-static lattice runs
    assert 'note: [solver] dynamics = "backward_euler": the increments' in out
    assert "took 298 increments" in out
    assert 'note: [contact] surface = "smooth": the expected accuracy' in out
    quasi_static = tmp_path / "q.toml"
    quasi_scene = scene(fineness=8, packing=tmp_path / "p.json", options={"dynamics": "none"})
    quasi_static.write_text(quasi_scene.to_toml(base=tmp_path))
    assert main(["plan", str(quasi_static)]) == 0
    assert "backward_euler" not in capsys.readouterr().out
    faceted = tmp_path / "f.toml"
    faceted.write_text(
        scene(fineness=8, packing=tmp_path / "p.json", surface="faceted").to_toml(base=tmp_path)
    )
    assert main(["plan", str(faceted)]) == 0
    assert "surface = " not in capsys.readouterr().out
    # a lattice gets its symmetry cell offered, with the measured accuracy and cost
    assert "its column cell ('mpfem pack cell PACKING -o cell.json')" in out
    assert "within 2.3e-5 of the compact's pressure" in out
    # turned lattice meshes are chiral: said for an explicit run with the arctan law only (the
    # turn goes with its chatter; the explicit default, stick / slip, does not turn the discs)
    assert "turn the discs collectively" not in out
    explicit = tmp_path / "e.toml"
    for law, noted in (("auto", False), ("arctan", True)):
        explicit_scene = scene(
            kind="explicit", fineness=8, rotation=0.25, packing=tmp_path / "p.json", law=law
        )
        explicit.write_text(explicit_scene.to_toml(base=tmp_path))
        assert main(["plan", str(explicit)]) == 0
        out = capsys.readouterr().out
        assert ("explicit runs\n  turn the discs collectively" in out) is noted, law
    bad = tmp_path / "bad.toml"
    # an unknown key only a scene file can hold: written into the built scene's tables
    tables = tomllib.loads(scene(packing=tmp_path / "p.json").to_toml(base=tmp_path))
    tables["mesh"]["resolution"] = 3
    bad.write_text(tomli_w.dumps(tables))
    for argv in (["plan", str(bad)], ["plan", str(tmp_path / "none.toml")],
                 ["plan", str(good), "--accuracy", "2"]):  # fmt: skip
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("mpfem: error:") and err.count("\n") == 1


def test_plan_of_a_mirror_walled_packing(tmp_path, capsys):
    """Half discs are counted by meshing them: sizes, meshed area and smallest element equal
    the solver's model (exact counts, 1e-12), the HCP's mirror cell is offered, and the lattice
    note says half discs cannot be turned (no rotation suggested for them); an odd core
    division count is a one-line error naming the even choices."""
    packing = packings.hcp_mirror(2, 2, 2.0, material="Cu")
    the_scene = scene(fineness=12, rotation=0.0)
    sizes, model = plan.mesh_sizes(the_scene, packing), build_model(the_scene, packing)
    assert (sizes.n_elements, sizes.n_nodes) == (model.mesh.n_elements, model.mesh.n_nodes)
    assert sizes.solid_area == pytest.approx(model.solid_area, rel=1e-12)
    packings.save(packing, tmp_path / "p.json")
    dense = {"target_density": 0.95}
    dense_scene = scene(fineness=12, rotation=0.0, target=dense, packing=tmp_path / "p.json")
    (tmp_path / "s.toml").write_text(dense_scene.to_toml(base=tmp_path))
    assert main(["plan", str(tmp_path / "s.toml")]) == 0
    out = capsys.readouterr().out
    assert "half discs on mirror walls cannot be turned" in out
    assert "is a hcp lattice (mirror walls); its column cell" in out
    assert "rotation 0.25:" not in out
    odd = scene(fineness=10, rotation=0.0, target=dense, packing=tmp_path / "p.json")
    (tmp_path / "odd.toml").write_text(odd.to_toml(base=tmp_path))
    assert main(["plan", str(tmp_path / "odd.toml")]) == 2
    assert "even m (e.g. 8, 12, 16, 20, 24)" in capsys.readouterr().err


def test_target_just_above_the_start_of_the_scenes_mesh_is_planned(tmp_path, capsys):
    """A target density between the start of the scene's mesh and that of the suggested one
    (4 tetragonal discs, faceted contact, whose solid is the polygons: fineness 8 starts at
    pi/4 x (1 - 2.55%) = 0.7654, the suggested fineness 20 at 0.7822) is a scene ``mpfem run``
    accepts; the plan measured the start on its suggested mesh and refused it. Now it plans
    the scene (exit 0, its own travel to 0.77 exactly: h0 - A_s / (W 0.77), 1e-9 relative)
    and says why no suggestion is costed."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    packings.save(packing, tmp_path / "p.json")
    target = {"target_density": 0.77}
    the_scene = scene(fineness=8, target=target, packing=tmp_path / "p.json", surface="faceted")
    model = build_model(the_scene, packing)
    start = model.solid_area / (model.width * model.initial_height)
    assert 0.765 < start < 0.77
    LoadingProgram.from_scene(the_scene, model.initial_height, model.solid_area, model.width, 1.0)
    (tmp_path / "s.toml").write_text(the_scene.to_toml(base=tmp_path))
    assert main(["plan", str(tmp_path / "s.toml")]) == 0
    out = capsys.readouterr().out
    travel = model.initial_height - model.solid_area / (model.width * 0.77)
    assert f"punch travel {travel:.6g} mm (exact: target density 0.77)" in out
    assert "not costed: [loading] target_density 0.77 is below the initial" in out


def test_explicit_plan_of_a_huge_packing_is_refused_before_building(tmp_path, capsys, monkeypatch):
    """The explicit plan builds the model for its stable step: with less memory available
    than the model's estimate (monkeypatched to 100 MB: below the 180 MB base), `mpfem plan`
    exits 2 with one line naming the element count and both sizes, and builds nothing (a
    build fails this test); the implicit plan needs no model and is printed."""
    import mpfem.preflight

    def no_building(*args, **kwargs):
        raise AssertionError("the plan built a model")

    monkeypatch.setattr(mpfem.preflight, "available_memory", lambda: 1e8)
    monkeypatch.setattr(plan, "build_model", no_building)
    packings.save(packings.tetragonal(n=4, diameter=2.0, material="Cu"), tmp_path / "p.json")
    folder = {"packing": tmp_path / "p.json"}
    (tmp_path / "e.toml").write_text(scene(kind="explicit", **folder).to_toml(base=tmp_path))
    assert main(["plan", str(tmp_path / "e.toml")]) == 2
    err = capsys.readouterr().err
    assert "planning this explicit run builds its model (192 elements)" in err
    assert "and 0.1 GB is available" in err and err.count("\n") == 1
    (tmp_path / "i.toml").write_text(scene(**folder).to_toml(base=tmp_path))
    assert main(["plan", str(tmp_path / "i.toml")]) == 0
