"""Material assignment by mass fraction: accuracy, optimality, determinism, refusals."""

import numpy as np
import pytest

from packings.deposit import deposit
from packings.mix import assign_by_mass
from packings.sizes import gaussian, monodisperse

FEAL = {"soft": 2.70, "hard": 7.87}  # g/cm^3, reference/materials.toml (feal_3d)
TARGET = {"soft": 0.25, "hard": 0.75}  # feal-3d: 25 wt% soft


def _masses(diameters, assignment, dim=2):
    rho = np.array([assignment.densities[m] for m in assignment.material])
    return rho * diameters**dim


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_two_materials_within_half_a_particle_and_optimal(seed):
    """For polydisperse discs the soft mass M_s differs from 0.25 M by at most half the heaviest
    particle's mass (the bound proven in packings.mix), and no other number of soft particles
    taken from the same random order does better (brute force over every count: an independent
    check of the optimality; 1e-12 relative slack for round-off)."""
    d, _ = gaussian(80, 0.102, 0.152, 0.226, np.random.default_rng(seed))
    a = assign_by_mass(d, TARGET, FEAL, np.random.default_rng(seed))
    mass = _masses(d, a)
    error = mass[a.material == "soft"].sum() - 0.25 * mass.sum()
    assert abs(error) <= 0.5 * mass.max()
    assert a.realised_fractions["soft"] == pytest.approx(
        mass[a.material == "soft"].sum() / mass.sum(), rel=1e-12
    )
    # "hard" sorts first: it takes the first k particles of the random order.
    order = np.random.default_rng(seed).permutation(d.size)
    errors = []
    for k in range(d.size + 1):
        hard = np.zeros(d.size, dtype=bool)
        hard[order[:k]] = True
        m = np.where(hard, FEAL["hard"], FEAL["soft"]) * d**2
        errors.append(abs(m[~hard].sum() - 0.25 * m.sum()))
    assert abs(error) <= min(errors) * (1 + 1e-12)
    assert a.counts["hard"] == int(np.sum(a.material == "hard"))


def test_three_materials_within_one_particle_mass():
    """With three materials (3D spheres, different densities), every material's mass is within
    one heaviest-particle mass of its target share of the total (each run boundary is within
    half a particle)."""
    d = monodisperse(120, 1.0) * np.random.default_rng(4).uniform(0.8, 1.2, 120)
    fractions = {"a": 0.2, "b": 0.3, "c": 0.5}
    densities = {"a": 2.7, "b": 4.42, "c": 7.87}
    a = assign_by_mass(d, fractions, densities, np.random.default_rng(9), dim=3)
    mass = _masses(d, a, dim=3)
    for name, f in fractions.items():
        assert abs(mass[a.material == name].sum() - f * mass.sum()) <= mass.max()


def test_assignment_is_deterministic_and_seed_dependent():
    """Same generator seed, same labels; another seed, another order (64 equal discs have
    64!/(32!32!) ~ 1.8e18 orders: a coincidence is impossible in practice)."""
    d = monodisperse(64, 1.0)
    first = assign_by_mass(d, TARGET, FEAL, np.random.default_rng(1)).material
    again = assign_by_mass(d, TARGET, FEAL, np.random.default_rng(1)).material
    other = assign_by_mass(d, TARGET, FEAL, np.random.default_rng(2)).material
    assert np.array_equal(first, again) and not np.array_equal(first, other)


def test_deposit_reports_the_realised_mass_fractions():
    """A deposited 64-disc 25 wt% soft mixture keeps its labels and reports in meta exactly
    the mass fractions the assignment realised (same formula, round-off 1e-12)."""
    d = monodisperse(64, 1.0)
    a = assign_by_mass(d, TARGET, FEAL, np.random.default_rng(1))
    packing = deposit(d, materials=a.material, densities=a.densities, seed=1)
    assert np.array_equal(packing.material, a.material)
    for name, value in a.realised_fractions.items():
        assert packing.meta["mass_fractions"][name] == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize(
    ("fractions", "densities", "message"),
    [
        ({"soft": 0.3, "hard": 0.75}, FEAL, "must sum to 1"),
        ({"soft": 0.25 + 2e-6, "hard": 0.75}, FEAL, "must sum to 1"),
        ({"soft": -0.25, "hard": 1.25}, FEAL, "non-negative"),
        ({"soft": 0.25, "hard": 0.75}, {"soft": 2.7}, "no density given for material"),
        ({"soft": 0.25, "hard": 0.75}, {"soft": 2.7, "hard": 0.0}, "positive"),
        ({}, FEAL, "no mass fractions"),
    ],
)
def test_bad_fractions_are_refused(fractions, densities, message):
    """Each invalid mixture raises ValueError naming the problem."""
    with pytest.raises(ValueError, match=message):
        assign_by_mass(monodisperse(10, 1.0), fractions, densities, np.random.default_rng(0))


def test_fractions_within_tolerance_are_accepted():
    """A sum off by 5e-7 (inside the 1e-6 tolerance) is accepted."""
    a = assign_by_mass(
        monodisperse(10, 1.0), {"soft": 0.25 + 5e-7, "hard": 0.75}, FEAL, np.random.default_rng(0)
    )
    assert sum(a.counts.values()) == 10
