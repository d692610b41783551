"""The 3D seams: a Hex8 brick pressed between two rigid planes through the loading driver.

A brick of Hex8 elements (:func:`mpfem.mesh.brick.brick_mesh`, :func:`mpfem.compaction.model.
solid_model`) rests on the frictionless bottom punch z = 0 and is pressed by the frictionless
top punch to a true strain of 0.3, its lateral faces free: uniaxial stress. The x dof of the
nodes on x = 0 and the y dof of those on y = 0 are held (the symmetry planes of a quarter of a
brick twice as wide), so the deformation is homogeneous and the punch pressure follows the
analytic uniaxial flow curve of the material.

Analytic curve (the material's Hencky elasticity and von Mises yield on the Cauchy stress,
monotonic coaxial loading, where the exponential-map return makes the log strains add): at a
true strain eps = ln(h0 / h) the axial Cauchy stress |sigma| satisfies

    |sigma| = sigma_y(ebar),   ebar = eps - J |sigma| / E,   J = exp(-(1 - 2 nu) J |sigma| / E),

J |sigma| = |tau| the Kirchhoff stress (tau = E eps_e in uniaxial Hencky elasticity) and J the
volume ratio of the elastic stretch (plastic flow keeps the volume). Perfect plasticity gives
|sigma| = sigma_y. The FE stress is the punch force over the current cross-section, the top
face's area in the deformed mesh, at the strain ln(h0 / h) of the mean heights of the top and
bottom faces.
"""

import dataclasses

import meshio
import numpy as np
import pytest
import scipy.linalg

from mpfem.compaction.bookkeeping import CompactionError
from mpfem.compaction.dynamics import bulk_viscosity_force_solid, hex_volume_gradients
from mpfem.compaction.explicit import ExplicitStepper
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.measures import von_mises
from mpfem.compaction.model import solid_model
from mpfem.compaction.run import run_model
from mpfem.contact import ContactSettings, PenaltyNormal
from mpfem.element import HEX8, QUAD4, HexState, element_measures, fbar_hex_forces
from mpfem.element.mass import lumped_mass
from mpfem.material.laws import PerfectlyPlastic, PowerLaw
from mpfem.mesh import MultiBodyMesh, brick_mesh
from mpfem.results.files import FileRecorder
from mpfem.results.recorder import MemoryRecorder
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions
from mpfem.solver.explicit import hex_characteristic_lengths

E, NU = 1.0e5, 0.3  # MPa
FLOW_LAWS = {
    "power": PowerLaw(E, NU, strength_coefficient=300.0, hardening_exponent=0.3),
    "perfect": PerfectlyPlastic(E, NU, yield_stress=100.0),
}
DENSITY = 7.8  # g/cm^3
STRAIN = 0.3  # final true strain
TRAVEL = 1.0 - np.exp(-STRAIN)  # mm, of a 1 mm brick


def analytic_stress(law, strain: float) -> float:
    """|sigma| (MPa) of the uniaxial flow curve at true strain ``strain`` (module docstring),
    by fixed-point iteration (a contraction: sigma_y' / E and (1 - 2 nu) sigma / E << 1)."""
    packed = law.pack()
    sigma = float(law.flow_stress(0.0))
    for _ in range(200):
        jacobian = 1.0
        for _ in range(50):
            jacobian = np.exp(-(1.0 - 2.0 * NU) * jacobian * sigma / E)
        ebar = strain - jacobian * sigma / E
        sigma = float(law.flow_stress(ebar)) if packed[0] == 2 else float(packed[3])
    return sigma


class TeeRecorder(MemoryRecorder):
    """Keeps everything in memory and writes the VTU snapshots through a FileRecorder."""

    def __init__(self, files: FileRecorder) -> None:
        super().__init__()
        self.files = files

    def snapshot(self, fields) -> None:
        """Keep the snapshot and write its VTU."""
        super().snapshot(fields)
        self.files.snapshot(fields)


def press(law, kind: str, folder=None):
    """Press the brick to STRAIN through :func:`mpfem.compaction.run.run_model` (the loading
    driver with the stepper of the options); returns (model, recorder, state).

    implicit: 2 x 2 x 2 elements, penalty factor 1000 (penetration ~ 2e-6 of the element size,
    so the top face stays flat to ~1e-6 mm), Newton tolerance 1e-8, no stabilisation (the
    point constraints and the planes hold every rigid-body motion).
    explicit: 2 x 2 x 2, F-bar Hex8, penalty factor 1 (the springs would otherwise set the
    step), mass scaling 25, punch speed 500 mm/s after a smooth start (quadratic displacement
    over the first 10% of the travel, 20 segments), so no impact wave is sent through the
    brick; about 3300 steps.
    """
    mesh = brick_mesh((1.0, 1.0, 1.0), (2, 2, 2))
    factor = 1000.0 if kind == "implicit" else 1.0
    speed = 10.0 if kind == "implicit" else 500.0
    settings = ContactSettings(normal=PenaltyNormal(stiffness_factor=factor))
    model = solid_model(mesh, law, density=DENSITY, speed=speed, settings=settings)
    if kind == "implicit":
        program = LoadingProgram(1.0, speed, np.array([]), np.array([]), TRAVEL, np.inf, 0.0, False)
        # the quasi-static path: the analytic curve has no inertia, which backward Euler's
        # automatic mass scaling adds at ~1e-4 of the stress (measured 9e-5, 8e-4 at the end)
        options = ImplicitOptions(residual_tolerance=1e-8, stabilisation=0.0, dynamics="none")
    else:
        ramp = 0.2 * TRAVEL / speed  # s
        total = TRAVEL / speed + 0.5 * ramp
        times = np.concatenate([np.linspace(0.0, ramp, 21), [total]])
        travel = np.where(
            times <= ramp, 0.5 * speed * times**2 / ramp, speed * (times - 0.5 * ramp)
        )
        program = LoadingProgram(1.0, TRAVEL / total, times, travel, TRAVEL, np.inf, 0.0, False)
        options = ExplicitOptions(element="fbar", mass_scaling=25.0)
    recorder = MemoryRecorder() if folder is None else TeeRecorder(FileRecorder(folder))
    state, status, _ = run_model(model, program, options, recorder)
    assert status == "completed"
    return model, recorder, state


def flow_curve(model, recorder):
    """(true strain, |sigma| = punch force / current top-face area, kinetic / internal) of
    every recorded row but the first, from the rows and their snapshots. The last row, the
    end of loading, counts too: the explicit runs follow a displacement curve that ends at the
    target travel, whose last step the stepper ends on the curve's end time (it was 21% low
    when the punch stopped within that step while the nodes moved on)."""
    nodes0 = model.mesh.nodes
    top = np.flatnonzero(nodes0[:, 2] == nodes0[:, 2].max())
    bottom = np.flatnonzero(nodes0[:, 2] == 0.0)
    faces = model.mesh.boundary_segments
    top_faces = faces[np.all(np.isin(faces, top), axis=1)]
    snapshots = {snapshot.step: snapshot for snapshot in recorder.snapshots}
    out = []
    for row in recorder.rows[1:]:
        x = snapshots[row["step"]].nodes
        height = x[top, 2].mean() - x[bottom, 2].mean()
        corners = x[top_faces]
        area = (
            0.5
            * np.abs(
                np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])[:, 2]
            ).sum()
        )
        force = row["punch_pressure_MPa"] * model.punch_area
        out.append((np.log(1.0 / height), force / area, row["kinetic_to_internal"]))
    return np.array(out)


@pytest.mark.parametrize("name", ["power", "perfect"])
def test_implicit_brick_follows_the_analytic_flow_curve(name, tmp_path):
    """Implicit Newton increments (F-bar Hex8, node-to-plane contact in 3D) reproduce the
    analytic uniaxial flow curve (module docstring) at every increment past 2% strain (well
    past yield at 1e-3 and the elastic-plastic knee) to 5e-5 relative. Error budget: Newton
    tolerance 1e-8 of the force; the penalty penetration differs between the top face's corner,
    edge and centre nodes (eps_N = factor E* / sqrt(A)) by ~1e-6 mm at factor 1000, a strain
    error of ~1e-6 (measured: 6e-6 relative stress error at 0.25% strain, where the power
    law is steepest, below 2e-6 past 2%). The run writes VTU snapshots that meshio reads back
    as hexahedra with the stress and plastic-strain fields of the run."""
    law = FLOW_LAWS[name]
    model, recorder, state = press(law, "implicit", tmp_path)
    curve = flow_curve(model, recorder)
    plastic = curve[curve[:, 0] > 0.02]
    assert len(plastic) >= 8 and plastic[-1, 0] > 0.28
    expected = np.array([analytic_stress(law, strain) for strain in plastic[:, 0]])
    np.testing.assert_allclose(plastic[:, 1], expected, rtol=5e-5)
    # the material state at the end agrees: its stress and plastic strain are the curve's
    nodes, top = state.nodes, model.mesh.nodes[:, 2] == 1.0
    strain = np.log(1.0 / (nodes[top, 2].mean() - nodes[model.mesh.nodes[:, 2] == 0.0, 2].mean()))
    sigma = analytic_stress(law, strain)
    np.testing.assert_allclose(von_mises(state.stress), sigma, rtol=5e-5)
    jacobian = np.exp(-(1.0 - 2.0 * NU) * sigma * np.exp(-(1.0 - 2.0 * NU) * sigma / E) / E)
    np.testing.assert_allclose(state.plastic_strain, strain - jacobian * sigma / E, rtol=1e-4)
    # VTU snapshots, read back by meshio
    written = sorted((tmp_path / "fields").glob("snapshot_*.vtu"))
    assert len(written) == len(recorder.snapshots)
    last = meshio.read(written[-1])
    assert [block.type for block in last.cells] == ["hexahedron"]
    np.testing.assert_array_equal(last.cells[0].data, model.mesh.elements)
    np.testing.assert_allclose(last.points, recorder.snapshots[-1].nodes, rtol=0, atol=1e-12)
    for key in ("von_mises", "equivalent_plastic_strain", "pressure"):
        np.testing.assert_allclose(
            last.cell_data[key][0], recorder.snapshots[-1].cell_data[key], rtol=1e-12
        )
    assert last.cell_data["equivalent_plastic_strain"][0].min() > 0.28


@pytest.mark.parametrize("name", ["power", "perfect"])
def test_explicit_brick_follows_the_analytic_flow_curve(name):
    """Central differences (F-bar Hex8, lumped mass, Hex8 stable step and bulk viscosity)
    reproduce the analytic uniaxial flow curve past 10% strain to 2e-3 relative. Error budget:
    the dynamic error (kinetic / internal energy below 2e-3 there, asserted: the stress waves
    the yield sets off have decayed to ~1e-4 of the stress; measured 1.1e-4 perfect, 6e-4
    power law) plus the penalty term (factor 1: the top face's nodes penetrate by up to 7e-4
    mm differently, a strain ambiguity of 1e-3 that the power law's slope n sigma / eps turns
    into ~3e-4 of the stress)."""
    law = FLOW_LAWS[name]
    model, recorder, _ = press(law, "explicit")
    curve = flow_curve(model, recorder)
    late = curve[curve[:, 0] > 0.1]
    assert len(late) >= 8 and late[-1, 0] > 0.28
    assert late[:, 2].max() < 2e-3
    expected = np.array([analytic_stress(law, strain) for strain in late[:, 0]])
    np.testing.assert_allclose(late[:, 1], expected, rtol=2e-3)


def test_brick_mesh_volumes_faces_and_constraints():
    """The brick mesh: every Hex8 has the volume lx ly lz / (nx ny nz) (exact Gauss volume of a
    box), the boundary faces cover the surface 2 (lx ly + ly lz + lx lz) once with outward
    normals (face normal . (face centre - brick centre) > 0), and solid_model holds exactly
    the x dofs of the nodes on x = 0 and the y dofs of those on y = 0."""
    size, divisions = (1.0, 2.0, 3.0), (2, 3, 4)
    mesh = brick_mesh(size, divisions)
    volumes = element_measures(HEX8, mesh.nodes, mesh.elements)
    np.testing.assert_allclose(volumes, 6.0 / 24.0, rtol=1e-14)
    corners = mesh.nodes[mesh.boundary_segments]
    normal = 0.5 * np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1).sum(), 2 * (2 + 6 + 3), rtol=1e-14)
    outward = np.einsum("ki,ki->k", normal, corners.mean(axis=1) - np.array(size) / 2)
    assert np.all(outward > 0.0)
    model = solid_model(mesh, FLOW_LAWS["perfect"], density=DENSITY)
    held = np.zeros(mesh.nodes.shape, dtype=bool)
    held[mesh.nodes[:, 0] == 0.0, 0] = True
    held[mesh.nodes[:, 1] == 0.0, 1] = True
    np.testing.assert_array_equal(model.held_components, held)
    np.testing.assert_array_equal(np.sort(model.symmetry_dofs), np.flatnonzero(held.ravel()))
    assert model.punch_area == 2.0 and model.initial_height == 3.0


def test_hex8_stable_step_bounds_the_largest_eigenvalue():
    """L_e = V / (sqrt 3 A_max) bounds the lumped-mass Hex8 frequency: omega_max <= 2 c_d / L_e
    for cubes, flat and distorted hexahedra and nu from 0 to 0.499 (the eigenvalues of
    M^-1 K of one free element, which bound those of any mesh of them). It is tight: at nu = 0
    the cube's omega_max is the 1D bar's 2 c / h (c dt / h = 1 with V / A_max = h), and as
    nu -> 1/2 it tends to 2 c sqrt 3 / h, within 0.2% of the bound at nu = 0.499."""
    rng = np.random.default_rng(3)
    density = 1e-9
    worst = 0.0
    for nu in (0.0, 0.3, 0.45, 0.499):
        for trial in range(12):
            shape = np.ones(3) if trial == 0 else rng.uniform(0.2, 1.0, 3)
            x = (0.5 * HEX8.reference_nodes + 0.5) * shape
            if trial > 4:
                x = x + rng.uniform(-0.12, 0.12, x.shape) * shape.min()
            elements = np.arange(8)[None, :]
            params = PerfectlyPlastic(E, nu, 1e12).pack()[None, :]
            k = fbar_hex_forces(x, x, elements, params, HexState.initial(1), 1.0).stiffness[0]
            mass = np.repeat(lumped_mass(x, elements, density, HEX8), 3)
            omega = np.sqrt(
                scipy.linalg.eigh(0.5 * (k + k.T), np.diag(mass), eigvals_only=True)[-1]
            )
            modulus = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
            c = np.sqrt(modulus / density)
            ratio = omega * hex_characteristic_lengths(x, elements)[0] / (2.0 * c)
            worst = max(worst, ratio)
            assert ratio <= 1.0
            if trial == 0 and nu == 0.0:
                np.testing.assert_allclose(ratio * np.sqrt(3.0), 1.0, rtol=1e-12)
    assert worst > 0.998


def test_hex_volume_gradient_matches_finite_differences():
    """dV/dx of the bulk viscosity (the exact derivative of the Gauss-integrated volume)
    equals central differences of element_measures on a distorted two-element mesh (h = 1e-6
    mm: V is cubic in x, so the truncation error is h^2 |V'''| ~ 1e-12; 1e-8 relative)."""
    mesh = brick_mesh((1.0, 2.0, 3.0), (2, 1, 1))
    x = mesh.nodes + 0.05 * np.random.default_rng(1).standard_normal(mesh.nodes.shape)
    volume, gradient = hex_volume_gradients(x, mesh.elements)
    np.testing.assert_allclose(volume, element_measures(HEX8, x, mesh.elements), rtol=1e-14)
    h = 1e-6
    for e in range(2):
        for a in range(8):
            for i in range(3):
                plus, minus = x.copy(), x.copy()
                plus[mesh.elements[e, a], i] += h
                minus[mesh.elements[e, a], i] -= h
                numeric = (
                    element_measures(HEX8, plus, mesh.elements)[e]
                    - element_measures(HEX8, minus, mesh.elements)[e]
                ) / (2 * h)
                np.testing.assert_allclose(gradient[e, a, i], numeric, rtol=1e-8, atol=1e-10)


def test_3d_refusals_name_what_is_missing():
    """What 3D lacks is refused by name: the one-point element (no hexahedron counterpart),
    a 3D die with side walls, several bodies (3D body-body contact); a model whose element
    does not fit its mesh."""
    mesh = brick_mesh((1.0, 1.0, 1.0), (1, 1, 1))
    model = solid_model(mesh, FLOW_LAWS["perfect"], density=DENSITY)
    with pytest.raises(CompactionError, match="one-point hexahedron"):
        ExplicitStepper(model, ExplicitOptions(element="onepoint"))
    with pytest.raises(NotImplementedError, match="3D die with side walls"):
        dataclasses.replace(model, side_walls=True)
    with pytest.raises(ValueError, match="Quad4 takes 2D nodes"):
        dataclasses.replace(model, element=QUAD4)
    two = MultiBodyMesh(
        nodes=np.concatenate([mesh.nodes, mesh.nodes + np.array([2.0, 0.0, 0.0])]),
        elements=np.concatenate([mesh.elements, mesh.elements + 8]),
        element_body=np.array([0, 1]),
        element_material=np.array([0, 0]),
        materials=("brick",),
        node_body=np.repeat([0, 1], 8),
        boundary_segments=np.concatenate([mesh.boundary_segments, mesh.boundary_segments + 8]),
        segment_body=np.repeat([0, 1], 6),
        body_node_start=np.array([0, 8, 16]),
        body_element_start=np.array([0, 1, 2]),
        body_segment_start=np.array([0, 6, 12]),
        body_centres=np.array([[0.5, 0.5, 0.5], [2.5, 0.5, 0.5]]),
        body_radii=np.array([0.87, 0.87]),
        body_material=np.array([0, 0]),
    )
    with pytest.raises(NotImplementedError, match="body-body contact"):
        solid_model(two, FLOW_LAWS["perfect"])


def test_hex_bulk_viscosity_is_the_pressure_q_on_the_faces():
    """A brick squeezed uniformly along z over dt gets the bulk-viscosity pressure
    q = b1 rho c L eps_v' + rho (b2 L eps_v')^2 (L = V^(1/3), eps_v' = (V - V_n) / (V_mid dt),
    rho the current density) as a uniform mean-stress addition: the force on the top face's
    nodes sums to -q A_top along z and to zero in x and y (f = -q dV/dx, the internal-force
    convention), and the force on the whole brick sums to zero (a pressure is self-equilibrated).
    Round-off only: 1e-12 relative."""
    mesh = brick_mesh((1.0, 2.0, 1.5), (1, 1, 1))
    squeeze = 0.01
    nodes = mesh.nodes * np.array([1.0, 1.0, 1.0 - squeeze])
    dt, b1, b2 = 1e-6, 0.06, 1.2
    density = np.array([7.8e-9])
    volume0 = np.array([3.0])
    modulus = np.array([1.3e5])
    force, volume = bulk_viscosity_force_solid(
        nodes, mesh.nodes, mesh.elements, density, volume0, modulus, dt, b1, b2
    )
    v_n, v = 3.0, 3.0 * (1.0 - squeeze)
    rate = (v - v_n) / (0.5 * (v + v_n) * dt)
    rho = density[0] * v_n / v
    length = v ** (1.0 / 3.0)
    q = -b1 * rho * np.sqrt(modulus[0] / rho) * length * rate + rho * (b2 * length * rate) ** 2
    assert q > 0.0
    np.testing.assert_allclose(volume, v, rtol=1e-14)
    top = mesh.nodes[:, 2] == 1.5
    np.testing.assert_allclose(force[top].sum(axis=0), [0.0, 0.0, -q * 2.0], atol=1e-12 * q)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-12 * q)


def test_implicit_brick_hold_and_release_spring_back_elastically():
    """Pressed to 5% strain (perfect plasticity), held, released: the hold keeps the punch
    force (a rate-independent law at a fixed punch, on the quasi-static path; to the Newton
    residual tolerance 1e-5 of the default options, measured 4e-9), and once the punch has let
    go the brick has recovered exactly its elastic axial strain, h = h_peak exp(J sigma_y / E)
    (Hencky unloading of the Kirchhoff stress J sigma_y, J = exp(-(1 - 2 nu) J sigma_y / E)),
    h_peak the brick's height at the peak load (the punch's penalty penetration included). The
    default stabilisation (1e-6) holds the rigid-body motion along z once the punch is gone;
    its pseudo-viscous force biases the height by ~beta (measured 5e-7 relative): 5e-6."""
    law = FLOW_LAWS["perfect"]
    model = solid_model(brick_mesh((1.0, 1.0, 1.0), (2, 2, 2)), law, density=DENSITY)
    program = LoadingProgram(1.0, 10.0, np.array([]), np.array([]), 0.05, np.inf, 0.001, True)
    recorder = MemoryRecorder()
    # quasi-static: under backward Euler the brick's momentum at the punch stop moves the hold
    options = ImplicitOptions(dynamics="none")
    state, status, log = run_model(model, program, options, recorder)
    assert status == "completed" and state.stage == "done"
    hold = np.array([row["punch_pressure_MPa"] for row in recorder.rows if row["stage"] == "hold"])
    assert len(hold) >= 2
    np.testing.assert_allclose(hold, hold[0], rtol=1e-5)  # the Newton residual tolerance
    assert recorder.rows[-1]["stage"] == "release" and recorder.rows[-1]["punch_pressure_MPa"] == 0
    sigma = float(law.yield_stress)
    jacobian = 1.0
    for _ in range(50):
        jacobian = np.exp(-(1.0 - 2.0 * NU) * jacobian * sigma / E)
    expected = log.stats.peak_compact_height * np.exp(jacobian * sigma / E)
    np.testing.assert_allclose(np.ptp(state.nodes[:, 2]), expected, rtol=5e-6)
