"""Parts of the compaction driver: options, loading program, die contact, bulk viscosity."""

import numpy as np
import pytest
from cu_material import CU, cu_scene

import packings
from mpfem.compaction import LoadingProgram, build_model, parse_options
from mpfem.compaction.dynamics import bulk_viscosity_force, element_time_steps
from mpfem.compaction.state import SolverState
from mpfem.contact import (
    ArctanCoulomb,
    ContactSettings,
    ContactState,
    Frictionless,
    PenaltyNormal,
    contact_forces,
    die_planes,
    segment_surface,
    tributary_lengths,
)
from mpfem.element import QuadState, fbar_quad_forces
from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4
from mpfem.scene import SceneError


def test_unknown_solver_option_is_refused_by_name():
    """A misspelt [solver] key is a SceneError naming it (no silent default)."""
    with pytest.raises(SceneError, match="'max_incremnt'"):
        parse_options("implicit", {"max_incremnt": 0.1})
    with pytest.raises(SceneError, match="safety_factor"):
        parse_options("explicit", {"safety_factor": 1.5})
    with pytest.raises(SceneError, match="must be an integer"):
        parse_options("implicit", {"max_cutbacks": 2.5})
    options = parse_options("explicit", {"mass_scaling": 4, "force_time_step": True})
    assert options.mass_scaling == 4.0 and options.force_time_step is True


@pytest.mark.parametrize(
    "kind, key",
    [
        ("explicit", "stable_step_every"),
        ("implicit", "max_iterations"),
        ("implicit", "easy_iterations"),
        ("implicit", "hold_increments"),
    ],
)
def test_counts_that_cannot_be_zero_are_refused(kind, key):
    """A count of 0 where the solver divides by it or loops over it (stable_step_every 0 was a
    ZeroDivisionError at the first step; max_iterations 0 runs no Newton iteration; with
    easy_iterations 0 no increment grows; hold_increments 0 holds in no increment) is a
    SceneError saying ">= 1"; 1 is accepted, and counts where 0 means something (max_steps 0:
    no limit, max_cutbacks 0: stop at the first failure) still take 0."""
    with pytest.raises(SceneError, match=f"\\[solver\\] {key} must be an integer >= 1, got 0"):
        parse_options(kind, {key: 0})
    assert getattr(parse_options(kind, {key: 1}), key) == 1
    assert parse_options(kind, {"max_steps": 0}).max_steps == 0
    if kind == "implicit":
        assert parse_options(kind, {"max_cutbacks": 0}).max_cutbacks == 0


def test_explicit_element_choice_is_checked():
    """[solver] element takes "auto" (the default), "fbar" or "onepoint"; anything else is a
    SceneError naming the key and the allowed words (no silent fallback to the default
    element)."""
    assert parse_options("explicit", {}).element == "auto"
    assert parse_options("explicit", {"element": "onepoint"}).element == "onepoint"
    assert parse_options("explicit", {"element": "fbar"}).element == "fbar"
    with pytest.raises(SceneError, match="element must be 'auto' or 'fbar' or 'onepoint'"):
        parse_options("explicit", {"element": "q8"})
    with pytest.raises(SceneError, match="element"):
        parse_options("explicit", {"element": 1})


def test_fbar_element_frequency_is_below_the_stable_step_bound():
    """The stable step's element bound dt_e = L_e / c_d (L_e = area / longest diagonal) is valid
    for the F-bar Q4 the explicit solver may use: for 200 random distorted, stretched and
    rotated quads, the largest eigenvalue of M^-1 K (lumped mass rho A / 4 per node, K the
    element's small-strain tangent) stays below (2 / dt_e)^2, the central-difference limit. By
    the element eigenvalue inequality the assembled mesh's largest frequency is then below the
    largest element bound. A bound, no tolerance (the worst ratio seen is about 0.97)."""
    law = CU.law
    params = law.pack()[None, :]
    elements = np.array([[0, 1, 2, 3]])
    density = 8.96e-9
    rng = np.random.default_rng(7)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    worst = 0.0
    for _ in range(200):
        stretch = np.array([1.0, rng.uniform(0.3, 1.0)])
        angle = rng.uniform(0.0, 2.0 * np.pi)
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        nodes = ((square + rng.uniform(-0.25, 0.25, (4, 2))) * stretch) @ rotation.T
        quad = fbar_quad_forces(nodes, nodes, elements, params, QuadState.initial(1), 1e-9)
        mass = density * element_measures(QUAD4, nodes, elements)[0] / 4.0
        omega2 = np.max(np.linalg.eigvals(quad.stiffness[0] / mass).real)
        dt_element = element_time_steps(nodes, elements, params, np.array([density]))[0]
        worst = max(worst, omega2 * (dt_element / 2.0) ** 2)
    assert worst < 1.0


def test_target_density_is_an_exact_punch_travel():
    """rho = A_s / (W h) is the box measure, so rho_target gives h = A_s / (W rho) exactly
    (to round-off, 1e-12 relative)."""
    scene = cu_scene(loading={"target_density": 0.9, "punch_speed": 2.0})
    program = LoadingProgram.from_scene(scene, 4.0, 12.0, 4.0, 2.0)
    height = 4.0 - program.target_displacement
    assert 12.0 / (4.0 * height) == pytest.approx(0.9, rel=1e-12)
    assert program.load_end_time() == pytest.approx(program.target_displacement / 2.0, rel=1e-12)


def test_punch_speed_default_depends_on_the_solver():
    """A scene without punch_speed presses at the solver's default: explicit 2000 mm/s (a
    quasi-static speed of the charts, mpfem.compaction.model.EXPLICIT_PUNCH_SPEED; 10 mm/s made
    a 2 x 2 Cu run need 584,000 steps), implicit the long-standing 10 mm/s (its results stay
    the same); a given speed is kept by both, and the parsed spec says whether one was given
    (None where not)."""
    from mpfem.compaction.model import nominal_speed

    def scene(kind, loading):
        return cu_scene(loading=loading, solver={"kind": kind})

    assert scene("explicit", {"target_density": 0.9}).loading.punch_speed is None
    assert nominal_speed(scene("explicit", {"target_density": 0.9})) == 2000.0
    assert nominal_speed(scene("implicit", {"target_density": 0.9})) == 10.0
    given = {"target_density": 0.9, "punch_speed": 10.0}
    assert nominal_speed(scene("explicit", given)) == 10.0
    assert nominal_speed(scene("implicit", given)) == 10.0


def test_pressure_target_alone_caps_the_travel_at_full_density():
    """With only target_pressure the punch may travel until the solid fills the die:
    h = A_s / W (rho = 1), here 12 / 4 = 3 mm of a 4 mm cavity, so 1 mm of travel (exact)."""
    scene = cu_scene(loading={"target_pressure": 800.0, "punch_speed": 2.0})
    program = LoadingProgram.from_scene(scene, 4.0, 12.0, 4.0, 2.0)
    assert program.target_displacement == pytest.approx(1.0, rel=1e-12)
    assert program.target_pressure == 800.0


def test_displacement_curve_end_time_inverts_the_curve():
    """A piecewise-linear curve reaches the target travel at the linearly interpolated time:
    curve (0, 0), (1 ms, 0.2 mm), (2 ms, 0.525 mm), target 0.4 mm -> t = 1 + 0.2/0.325 ms."""
    loading = {
        "punch_displacement": 0.4,
        "displacement_curve": [[0.0, 0.0], [0.001, 0.2], [0.002, 0.525]],
    }
    scene = cu_scene(loading=loading)
    program = LoadingProgram.from_scene(scene, 2.44, 3.0, 2.0, 0.2625)
    expected = 0.001 + 0.001 * 0.2 / 0.325
    assert program.load_end_time() == pytest.approx(expected, rel=1e-12)
    assert program.load_displacement(expected) == pytest.approx(0.4, rel=1e-12)


def _plane_twin(x, xn, slaves, lengths, modulus, planes, factor, laws, dt):
    """NumPy twin of the plane contact: p = <-eps g>, eps = factor E* / L, arctan friction
    (mu, v_c) per plane."""
    force = np.zeros_like(x)
    for i, s in enumerate(slaves):
        for plane, (mu, v_c) in zip(planes, laws, strict=True):
            gap = (x[s] - plane.point) @ plane.normal
            eps = factor * modulus / lengths[i]
            p = max(-eps * gap, 0.0)
            if p == 0.0:
                continue
            t = np.array([-plane.normal[1], plane.normal[0]])
            slip = t @ (x[s] - xn[s])
            traction = -mu * p * 2.0 / np.pi * np.arctan(slip / (dt * v_c))
            force[s] += lengths[i] * (p * plane.normal + traction * t)
    return force


def test_die_planes_carry_their_own_friction_in_one_contact_call():
    """Walls and punches with different arctan laws in one contact_forces call: the force
    equals the NumPy twin to 1e-12 relative; it equals, bit for bit, the walls alone plus the
    punches alone (each pair sums into its own array, added in order); and the COO tangent
    equals central finite differences (h = 1e-7 mm; truncation ~ h^2 times the third
    derivative and round-off ~ 1e-16 |f| / h: 1e-5 relative is a safe bound)."""
    rng = np.random.default_rng(3)
    angles = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
    xn = 0.5 + np.stack([0.52 * np.cos(angles), 0.52 * np.sin(angles)], axis=1)
    x = xn + rng.uniform(-0.01, 0.01, xn.shape)
    n = len(x)
    index = np.arange(n)
    surface = segment_surface(
        n, np.stack([index, (index + 1) % n], axis=1), (index - 1) % n, (index + 1) % n,
        np.zeros(n, dtype=np.int64), np.array([0, n]), np.array([1.0e5]),
    )  # fmt: skip
    walls, punches = ArctanCoulomb(0.1, 0.3), ArctanCoulomb(0.2, 0.5)
    planes = die_planes(1.0, 1.0, wall_friction=walls, punch_friction=punches)
    settings = ContactSettings(normal=PenaltyNormal(10.0))

    def evaluate(nodes, chosen=planes):
        state = ContactState.initial(n, len(chosen))
        return contact_forces(surface, nodes, xn, chosen, settings, state, 0.1)

    result = evaluate(x)
    lengths = tributary_lengths(surface, xn)
    laws = [(0.1, 0.3)] * 2 + [(0.2, 0.5)] * 2
    twin = _plane_twin(x, xn, index, lengths, 1.0e5, planes, 10.0, laws, 0.1)
    assert np.count_nonzero(result.plane_pressure > 0.0) >= 4  # every plane touches
    # every plane touches (pressures (n_slaves, n_planes, POINTS); the faceted contact fills
    # the node's column 0)
    assert np.all(np.any(result.plane_pressure > 0.0, axis=(0, 2)))
    np.testing.assert_allclose(result.force, twin, rtol=1e-12, atol=1e-12 * np.abs(twin).max())
    np.testing.assert_allclose(result.plane_reactions.sum(axis=0), -twin.sum(axis=0), rtol=1e-12)
    assert result.pair_names == ("wall", "punch")
    separate = evaluate(x, planes[:2]).force + evaluate(x, planes[2:]).force
    assert np.array_equal(result.force, separate)
    tangent = result.stiffness_matrix().toarray()
    h = 1e-7
    numeric = np.zeros_like(tangent)
    for k in range(2 * n):
        plus, minus = x.copy(), x.copy()
        plus.flat[k] += h
        minus.flat[k] -= h
        numeric[:, k] = -(evaluate(plus).force - evaluate(minus).force).ravel() / (2 * h)
    np.testing.assert_allclose(tangent, numeric, rtol=1e-5, atol=1e-5 * np.abs(numeric).max())


def test_checkpoint_of_separate_wall_and_punch_history_is_read():
    """A checkpoint with the walls' and punches' contact history in arrays of their own (as
    written before the die planes shared one state) is read into the one state, columns in
    DIE_PLANE_NAMES order; and a checkpoint round trip returns the same arrays exactly."""
    state = SolverState.at_rest(
        np.zeros((3, 2)), 3, (np.zeros((1, 4)), np.zeros(1)), np.zeros((1, 4)), 1e-3
    )
    multiplier = np.arange(12.0).reshape(3, 4)
    state.contacts = ContactState(np.ones(3), np.zeros(3), multiplier, -multiplier)
    checkpoint = state.to_checkpoint()
    again = SolverState.from_checkpoint(checkpoint)
    assert np.array_equal(again.contacts.plane_multiplier, multiplier)
    assert np.array_equal(again.contacts.plane_traction, -multiplier)
    legacy = {k: v for k, v in checkpoint.items() if not k.startswith("contacts.plane")}
    legacy["contacts.wall_multiplier"] = multiplier[:, :2]
    legacy["contacts.punch_multiplier"] = multiplier[:, 2:]
    legacy["contacts.wall_traction"] = -multiplier[:, :2]
    legacy["contacts.punch_traction"] = -multiplier[:, 2:]
    old = SolverState.from_checkpoint(legacy)
    assert np.array_equal(old.contacts.plane_multiplier, multiplier)
    assert np.array_equal(old.contacts.plane_traction, -multiplier)
    assert np.array_equal(old.contacts.body_multiplier, np.ones(3))


def test_bulk_viscosity_of_uniform_compression():
    """A unit square compressed uniformly at volumetric rate eps_v' < 0 carries the pressure
    q = b1 rho c L |eps_v'| + rho (b2 L eps_v')^2 (L = sqrt(A)); its internal nodal force is
    -q A b_a = -q (1/2)(y_{a+1} - y_{a-1}, x_{a-1} - x_{a+1}) (the pressure on half of each
    adjoining edge, resisting the compression) and sums to zero. Exact to round-off (1e-12)."""
    nodes_n = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    shrink = 0.999
    nodes = nodes_n * shrink
    elements = np.array([[0, 1, 2, 3]])
    dt, rho0, modulus = 1e-6, 8.96e-9, 1.9e5
    force = bulk_viscosity_force(
        nodes, nodes_n, elements, np.array([rho0]), np.array([1.0]), np.array([modulus]), dt,
        0.06, 1.2,
    )  # fmt: skip
    area = shrink**2
    rate = (area - 1.0) / (0.5 * (area + 1.0) * dt)
    rho = rho0 / area
    length = np.sqrt(area)
    q = 0.06 * rho * np.sqrt(modulus / rho) * length * -rate + rho * (1.2 * length * rate) ** 2
    # node 0 at the origin: (y_1 - y_3)/2 = -s/2, (x_3 - x_1)/2 = -s/2
    expected = -q * 0.5 * shrink * np.array([-1.0, -1.0])
    np.testing.assert_allclose(force[0], expected, rtol=1e-12)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-12 * abs(expected[0]))
    assert element_measures(QUAD4, nodes, elements)[0] == pytest.approx(area, rel=1e-12)


def test_scene_material_missing_from_packing_materials_is_named():
    """A packing label without a [materials] table is a SceneError naming the label."""
    scene = cu_scene(loading={"target_density": 0.9})
    packing = packings.tetragonal(n=4, diameter=2.0, material="Fe")
    with pytest.raises(SceneError, match="'Fe'"):
        build_model(scene, packing)


def test_punch_friction_is_its_own_pair(tmp_path):
    """[contact] punch_friction sets the particle-punch law alone (a smooth punch on rough
    particles is expressible); without it the punches take the particle friction, as before."""
    packings.save(
        packings.lattice.tetragonal(n=1, diameter=2.0, material="Cu"), tmp_path / "p.json"
    )
    loading = {"target_density": 0.9}
    rough = cu_scene(tmp_path / "p.json", loading=loading, contact={"friction": 0.3})
    smooth = cu_scene(
        tmp_path / "p.json", loading=loading, contact={"friction": 0.3, "punch_friction": 0.0}
    )
    packing = packings.load(tmp_path / "p.json")
    model = build_model(rough, packing)
    # the same law (ContactSpec stores the particle coefficient as the punch's: an equal law,
    # not the same object)
    assert model.punch_friction == model.settings.particle_friction
    model = build_model(smooth, packing)
    assert model.settings.particle_friction.pack()[1] == 0.3  # the particles stay rough
    assert isinstance(model.punch_friction, Frictionless)
    # the packed die: walls take wall_friction (default 0), punches the punch law
    die = model.packed_die(2.0)
    assert np.array_equal(die.friction, np.stack([Frictionless().pack()] * 4))
    names = [plane.name for plane in model.die_planes(2.0)]
    assert names == ["left_wall", "right_wall", "bottom_punch", "top_punch"]
    assert [die.pair_names[k] for k in die.pair] == ["wall", "wall", "punch", "punch"]
    with pytest.raises(SceneError, match="punch_friction"):
        cu_scene(tmp_path / "p.json", loading=loading, contact={"punch_friction": -0.1})


def test_auto_friction_law_is_arctan_implicit_and_stick_slip_explicit(tmp_path):
    """[contact] friction_law "auto" (the default) gives each solver the law it integrates: the
    arctan law under the implicit solver, penalty stick / slip under the explicit one (whose
    steps chatter with the arctan law, benchmarks/bench_friction_chatter.py); a law given by
    name is kept by both solvers."""
    from mpfem.contact import PenaltyCoulomb

    packings.save(
        packings.lattice.tetragonal(n=1, diameter=2.0, material="Cu"), tmp_path / "p.json"
    )
    packing = packings.load(tmp_path / "p.json")

    def laws(kind, contact):
        scene = cu_scene(
            tmp_path / "p.json",
            loading={"target_density": 0.9},
            solver={"kind": kind},
            contact={"friction": 0.2, **contact},
        )
        model = build_model(scene, packing)
        return type(model.settings.particle_friction), type(model.punch_friction)

    assert laws("implicit", {}) == (ArctanCoulomb, ArctanCoulomb)
    assert laws("explicit", {}) == (PenaltyCoulomb, PenaltyCoulomb)
    assert laws("explicit", {"friction_law": "arctan"}) == (ArctanCoulomb, ArctanCoulomb)
    assert laws("implicit", {"friction_law": "stick_slip"}) == (PenaltyCoulomb, PenaltyCoulomb)


def test_arctan_chatter_pressure_is_where_one_step_reverses_the_slip(tmp_path):
    """arctan_chatter_pressure gives p_1 = pi m v_c / (2 mu L dt) from the closed form of the
    law's slope. Independent check: the traction kernel's own slope at zero slip (central
    difference of tangential_traction), times the tributary length L, is the damper c; the
    explicit update v <- v + dt c_v / m of a sliding node keeps the sign of v exactly while
    c dt / m < 1, so at p_1 the factor 1 - c dt / m is 0 (to the 1e-6 of the difference)."""
    from mpfem.compaction.explicit import arctan_chatter_pressure
    from mpfem.contact.friction import tangential_traction

    packings.save(
        packings.lattice.tetragonal(n=1, diameter=2.0, material="Cu"), tmp_path / "p.json"
    )
    packing = packings.load(tmp_path / "p.json")
    scene = cu_scene(
        tmp_path / "p.json",
        loading={"target_density": 0.9},
        solver={"kind": "explicit"},
        contact={"friction": 0.2, "friction_law": "arctan", "slip_velocity": 10.0},
    )
    model = build_model(scene, packing)
    dt = 1e-8
    mass = model.node_mass
    pressure = arctan_chatter_pressure(model, mass, dt)
    # the median m / L of the slaves, the one the function uses
    lengths = tributary_lengths(model.boundary, model.mesh.nodes)
    ratio = mass[model.boundary.slave_nodes] / lengths
    m_over_l = float(np.median(ratio))
    law = model.settings.particle_friction.pack()
    speed = 1e-6 * law[2]  # far inside the linear range of arctan
    slope = -(
        tangential_traction(law, pressure, speed * dt, dt, 0.0, 1.0)
        - tangential_traction(law, pressure, -speed * dt, dt, 0.0, 1.0)
    ) / (2.0 * speed)  # MPa s / mm, per unit tributary length
    assert 1.0 - slope * dt / m_over_l == pytest.approx(0.0, abs=1e-6)
    # no arctan law, nothing to warn about
    stick = cu_scene(
        tmp_path / "p.json",
        loading={"target_density": 0.9},
        solver={"kind": "explicit"},
        contact={"friction": 0.2},
    )
    assert arctan_chatter_pressure(build_model(stick, packing), mass, dt) is None
