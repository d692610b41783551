"""Rigid-disc DEM (mpfem.dem): contact law, force balance, kernels against NumPy twins."""

import math

import numpy as np
import pytest

import packings
from mpfem.dem import DemParameterError, PlasticDiscContact, lens_area, press, segment_area
from mpfem.dem.kernels import contact_forces, relax
from packings.model import Die, Packing

LAW = PlasticDiscContact.from_flow_stress(120000.0, 0.3, 326.7)


# ---- NumPy twins of the kernels ------------------------------------------------------------
def twin_law(overlap, plastic, stiffness, hardness, chord):
    trial = stiffness * (overlap - plastic)
    if trial > hardness * chord:
        return hardness * chord, overlap - hardness * chord / stiffness
    return max(trial, 0.0), plastic


def twin_forces(centres, radii, box, law, plastic_pair, plastic_wall):
    """Slow twin of contact_forces: force, wall_force, diagonal, largest (state in place)."""
    n = len(radii)
    force, wall_force, diagonal, largest = np.zeros((n, 2)), np.zeros(4), np.zeros(n), 0.0
    pushes = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    for i in range(n):
        c, r = centres[i], radii[i]
        overlaps = [r - c[0], c[0] + r - box[0], r - c[1], c[1] + r - box[1]]
        for k, h in enumerate(overlaps):
            if h <= 0.0:
                continue
            h_in = min(h, r)
            chord = 2.0 * math.sqrt(2.0 * r * h_in - h_in**2)
            f, plastic_wall[i, k] = twin_law(h, plastic_wall[i, k], law[1], law[2], chord)
            if f > 0.0:
                force[i] += f * pushes[k]
                wall_force[k] += f
                diagonal[i] += law[1]
                largest = max(largest, f)
    for i in range(n):
        for j in range(i + 1, n):
            d = np.linalg.norm(centres[j] - centres[i])
            h = radii[i] + radii[j] - d
            if h <= 0.0:
                continue
            x = (d**2 + radii[i] ** 2 - radii[j] ** 2) / (2.0 * d)
            chord = 2.0 * math.sqrt(radii[i] ** 2 - x**2)
            f, plastic_pair[i, j] = twin_law(h, plastic_pair[i, j], law[0], law[2], chord)
            if f > 0.0:
                normal = (centres[j] - centres[i]) / d
                force[i] -= f * normal
                force[j] += f * normal
                diagonal[[i, j]] += law[0]
                largest = max(largest, f)
    return force, wall_force, diagonal, largest


def twin_fire(centres, radii, box, law, plastic_pair, plastic_wall, dt_max, iterations):
    """Slow twin of ``iterations`` FIRE steps of relax (no convergence stop)."""
    velocity = np.zeros_like(centres)
    dt, alpha, positive = 0.1 * dt_max, 0.1, 0
    for _ in range(iterations):
        force, _, diagonal, _ = twin_forces(centres, radii, box, law, plastic_pair, plastic_wall)
        if np.sum(force * velocity) > 0.0:
            mix = alpha * np.linalg.norm(velocity) / np.linalg.norm(force)
            velocity = (1.0 - alpha) * velocity + mix * force
            positive += 1
            if positive > 5:
                dt, alpha = min(1.1 * dt, dt_max), 0.99 * alpha
        else:
            velocity[:] = 0.0
            dt, alpha, positive = 0.5 * dt, 0.1, 0
        velocity += dt * force / np.maximum(diagonal, law[0])[:, None]
        centres += dt * velocity
    return centres


def random_configuration(seed=9, n=9):
    """Discs of radius 0.8..1.2 mm in a 5 x 5 mm box, overlapping each other and the walls, with
    random plastic overlaps (some above the current overlap: elastic unloading and open
    contacts), so that every branch of the law is met."""
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.8, 1.2, n)
    centres = rng.uniform(0.5, 4.5, (n, 2))
    plastic_pair = np.triu(rng.uniform(0.0, 0.3, (n, n)) * (rng.random((n, n)) < 0.5), 1)
    plastic_wall = rng.uniform(0.0, 0.3, (n, 4)) * (rng.random((n, 4)) < 0.5)
    return centres, radii, np.array([5.0, 5.0]), plastic_pair, plastic_wall


def kernel_forces(centres, radii, box, plastic_pair, plastic_wall):
    n = len(radii)
    force, wall_force, diagonal = np.zeros((n, 2)), np.zeros(4), np.zeros(n)
    largest = contact_forces(
        centres, radii, box, LAW.pack(), plastic_pair, plastic_wall, force, wall_force, diagonal
    )
    return force, wall_force, diagonal, largest


# ---- tests ---------------------------------------------------------------------------------
def test_two_discs_elastic_then_plastic_then_elastic_unloading():
    """Two equal discs (R = 1 mm) pushed together and pulled back: F = k delta up to the yield
    overlap delta_y (k delta_y = H w(delta_y), w = 2 sqrt(R^2 - (R - delta/2)^2) the shared
    chord), F = H w beyond it, and on unloading F = k (delta - delta_p) with delta_p = delta_max
    - H w(delta_max) / k, zero once delta < delta_p. The law is evaluated in closed form here,
    so the tolerance is round-off (1e-12 relative)."""
    k, hardness = LAW.pair_stiffness, LAW.hardness

    def chord(delta):
        return 2.0 * math.sqrt(1.0 - (1.0 - 0.5 * delta) ** 2)

    low, high = 1e-8, 0.1  # bisection for delta_y
    for _ in range(200):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if k * mid < hardness * chord(mid) else (low, mid)
    delta_y = 0.5 * (low + high)
    assert 1e-4 < delta_y < 1e-2  # Cu: the elastic branch is short but exists
    radii, box = np.ones(2), np.array([100.0, 100.0])
    plastic_pair, plastic_wall = np.zeros((2, 2)), np.zeros((2, 4))
    loading = [0.5 * delta_y, 0.99 * delta_y, 1.01 * delta_y, 3 * delta_y, 0.05, 0.2]
    unloading = [0.19, 0.2 - 0.5 * hardness * chord(0.2) / k, 0.15]
    expected_plastic = 0.2 - hardness * chord(0.2) / k
    for delta in loading + unloading:
        centres = np.array([[50.0, 50.0], [52.0 - delta, 50.0]])
        force, _, _, _ = kernel_forces(centres, radii, box, plastic_pair, plastic_wall)
        if delta in unloading:
            expected = max(k * (delta - expected_plastic), 0.0)
        elif delta < delta_y:
            expected = k * delta
        else:
            expected = hardness * chord(delta)
        assert force[1, 0] == pytest.approx(expected, rel=1e-12, abs=1e-9)
        assert force[0, 0] == pytest.approx(-expected, rel=1e-12, abs=1e-9)
    assert plastic_pair[0, 1] == pytest.approx(expected_plastic, rel=1e-12)


def test_static_column_force_balance():
    """A column of three equal discs (R = 1 mm) in a die of width 2 mm, started with gaps and
    pressed to rho = 0.80. Force balance of the series column: the top and bottom punch forces
    are equal; the disc-punch (R* = R) and disc-disc (R* = R/2) chords are equal exactly when a
    disc-disc overlap is twice a disc-punch one, so the fully plastic equilibrium is the
    uniformly spaced column, centres at (1, 3, 5) R h / 6R, and P = H w / W with w = 2 sqrt(R^2 -
    (h / 6)^2). Pressed in increments of 1e-4 h0 to force balance 1e-10: tolerance 1e-9
    relative. (With 1e-3 increments the error is 2.5e-5 whatever the force tolerance: the affine
    predictor overloads some contacts, the relaxation unloads them elastically, and they end
    short of the yield surface; a finer increment removes it.)"""
    centres = np.array([[1.0, 1.0], [1.0, 3.25], [1.0, 5.6]])
    packing = Packing(Die(2.0, 6.7), centres, np.ones(3), np.full(3, "Cu"))
    result = press(packing, LAW, target_density=0.80, strain_increment=1e-4, tolerance=1e-10)
    h = 3.0 * math.pi / (2.0 * 0.80)
    np.testing.assert_allclose(result.punch_pressure[-1], result.bottom_pressure[-1], rtol=1e-9)
    np.testing.assert_allclose(result.centres[:, 1], np.array([1.0, 3.0, 5.0]) * h / 6.0, rtol=1e-9)
    width = 2.0 * math.sqrt(1.0 - (h / 6.0) ** 2)
    assert result.punch_pressure[-1] == pytest.approx(LAW.hardness * width / 2.0, rel=1e-9)
    np.testing.assert_allclose(result.centres[:, 0], 1.0, atol=1e-12)


def test_tetragonal_packing_follows_the_closed_form_curve():
    """The 4 x 4 tetragonal packing is a set of such columns: with every contact plastic,
    P = H sqrt(1 - (rho0 / rho)^2) (rho0 = pi / 4). Checked from rho = 0.80 (well past the
    elastic start) to 0.95; the predictor is exact for this lattice, tolerance 1e-9 relative
    (round-off over a thousand increments)."""
    packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
    result = press(packing, LAW, target_density=0.95)
    rho = result.relative_density
    later = rho >= 0.80
    expected = LAW.hardness * np.sqrt(1.0 - (math.pi / 4.0 / rho[later]) ** 2)
    np.testing.assert_allclose(result.punch_pressure[later], expected, rtol=1e-9)
    assert rho[-1] == pytest.approx(0.95, rel=1e-12)


def test_contact_kernel_matches_numpy_twin():
    """contact_forces against its NumPy twin on a random overlapping configuration with random
    plastic states: forces, wall forces, stiffness diagonal, largest force and updated plastic
    overlaps agree to round-off (1e-12 relative)."""
    centres, radii, box, plastic_pair, plastic_wall = random_configuration()
    pair_twin, wall_twin = plastic_pair.copy(), plastic_wall.copy()
    got = kernel_forces(centres, radii, box, plastic_pair, plastic_wall)
    want = twin_forces(centres, radii, box, LAW.pack(), pair_twin, wall_twin)
    assert got[3] > 0.0 and np.count_nonzero(got[1]) == 4  # loaded, all four walls touched
    start = random_configuration()[3]
    assert (pair_twin != start).any()  # some pairs yield
    assert ((pair_twin == start) & (got[2] > 0.0)[:, None]).any()  # and some stay elastic
    for a, b in zip(got, want, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(plastic_pair, pair_twin, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(plastic_wall, wall_twin, rtol=1e-12, atol=1e-15)


def test_relaxation_kernel_matches_numpy_twin():
    """40 FIRE steps of relax against the NumPy twin from the same random configuration: the
    centres agree to 1e-9 mm (the twin sums forces in another order; round-off grows mildly
    over the steps)."""
    centres, radii, box, plastic_pair, plastic_wall = random_configuration()
    twin_centres = twin_fire(
        centres.copy(), radii, box, LAW.pack(), plastic_pair.copy(), plastic_wall.copy(), 0.5, 40
    )
    n = len(radii)
    settings = np.array([0.5, 1e-300, 40.0, 0.0])
    done = relax(
        centres, radii, box, LAW.pack(), plastic_pair, plastic_wall, settings,
        np.zeros((n, 2)), np.zeros(4), np.zeros(n),
    )  # fmt: skip
    assert done == -40
    np.testing.assert_allclose(centres, twin_centres, atol=1e-9)


def test_compressed_random_configuration_is_in_force_balance():
    """The random configuration (plastic states reset) compressed by lowering the top punch in
    twenty 2% affine steps, relaxed to force balance 1e-8 after each (its deep initial overlaps
    flatten plastically and leave it unloaded until about the 15th): at the end it is loaded
    and every
    disc's net force is at most 1e-8 of the largest contact force (the floor is 0 here), so the
    left and right wall forces, and the bottom and top punch forces, agree to N x 1e-8 of it."""
    centres, radii, box, plastic_pair, plastic_wall = random_configuration()
    plastic_pair[:], plastic_wall[:] = 0.0, 0.0
    n = len(radii)
    force, wall_force, diagonal = np.zeros((n, 2)), np.zeros(4), np.zeros(n)
    settings = np.array([0.5, 1e-8, 1e6, 0.0])
    for _ in range(20):
        box[1] *= 0.98
        centres[:, 1] *= 0.98
        done = relax(
            centres, radii, box, LAW.pack(), plastic_pair, plastic_wall, settings,
            force, wall_force, diagonal,
        )  # fmt: skip
        assert done >= 0
    largest = kernel_forces(centres, radii, box, plastic_pair.copy(), plastic_wall.copy())[3]
    assert largest > 0.01 * LAW.hardness and wall_force.min() > 0.0
    assert np.abs(force).max() <= 1e-8 * largest
    assert abs(wall_force[0] - wall_force[1]) <= n * 1e-8 * largest
    assert abs(wall_force[2] - wall_force[3]) <= n * 1e-8 * largest


def test_overlap_areas_match_closed_forms():
    """Lens and segment areas against closed forms: equal circles at d = r share
    (2 pi / 3 - sqrt(3) / 2) r^2, at d = 0 all of pi r^2, at d = 2r nothing; a line through the
    centre cuts pi r^2 / 2. Round-off tolerance."""
    r = 1.3
    got = lens_area(np.array([r, 0.0, 2 * r]), r, r)
    np.testing.assert_allclose(got, [(2 * np.pi / 3 - np.sqrt(3) / 2) * r**2, np.pi * r**2, 0.0])
    assert segment_area(np.array(r), np.array(r)) == pytest.approx(np.pi * r**2 / 2, rel=1e-14)


def test_bad_inputs_are_refused_by_name():
    """Non-physical parameters and a target density below the start raise DemParameterError."""
    with pytest.raises(DemParameterError, match="hardness"):
        PlasticDiscContact(120000.0, 0.3, -1.0)
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    with pytest.raises(DemParameterError, match="target density"):
        press(packing, LAW, target_density=0.5)
    with pytest.raises(DemParameterError, match="strain increment"):
        press(packing, LAW, target_density=0.9, strain_increment=0.0)
