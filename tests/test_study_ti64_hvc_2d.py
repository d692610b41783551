"""Reported trends of ti64-hvc-2d3d (2D part), checked on the quick size of studies/ti64_hvc_2d.

The quick size presses 40 gravity-deposited Ti-6Al-4V discs (Gaussian D10/D50/D90 =
102/152/226 um, die 1.0 mm, fineness 5, explicit, mass scaling to a 2e-7 s step) to the paper's
true strain 0.2423 in 2.0 ms, at frictions 0.01, 0.10 and 0.30; pressures are the bottom punch's
(the paper's). Each test quotes the statement of the paper it checks. Statements the quick size
does not reproduce are expected failures with the reason found (studies/ti64_hvc_2d/README.md
has the numbers and the finer and longer runs behind them).
"""

import math

import numpy as np
import pytest

from studies import common
from studies.ti64_hvc_2d import compute, figures

NEAR_FULL = 0.97  # "nearly fully dense" (the paper's final state is rho0 e^0.2423 = 0.99)
STRAIN_TOLERANCE = 0.03  # on "true strain ~ 0.24"
ENERGY_TOLERANCE = 0.30  # on "E_m ~ 56 J/g"


@pytest.fixture(scope="module")
def study(quick_studies):
    """The quick study, its runs done once per session (conftest.py): (results dict, output
    folder)."""
    return quick_studies.results("ti64_hvc_2d"), quick_studies.folder("ti64_hvc_2d")


def cases(study) -> list[dict]:
    """The quick runs in rising friction."""
    return sorted(study[0]["cases"].values(), key=lambda case: case["friction"])


def strain_at_density(case: dict, density: float) -> float | None:
    """True strain where a run's loading first reaches ``density`` (None: never)."""
    curve = case["curve"]
    strain, rho = np.array(curve["true_strain"]), np.array(curve["relative_density"])
    return common.pressure_at(rho, strain, [density])[0]


def test_paper_size_packing_starts_near_078(study):
    """'2D: 174 discs, rho0 ~ 0.78'. The packing of the paper's size (174 discs, die 2.0 mm,
    deposited as in the study) has an initial relative density, disc areas over the box as the
    paper measures it, within 0.02 of 0.78 (the paper gives two digits, 'about 0.78')."""
    assert study[0]["paper_size_packing"]["initial_density_discs"] == pytest.approx(0.78, abs=0.02)


def test_paper_size_packing_is_nearly_dense_at_true_strain_024(study):
    """'Near full density at true strain ~ 0.24'. Under displacement control the box density is
    rho0 exp(true strain) exactly, so the paper-size packing (the polygons' area at the full
    size's fineness 12, 0.762, the lower bound: the full runs' smooth contact measures the
    curved solid, 0.770) reaches rho = 0.97 at ln(0.97 / rho0): within 0.03 of 0.24 (0.03 is a
    shift of rho0 by 3%, the precision of 'about 0.78')."""
    rho0 = study[0]["paper_size_packing"]["initial_density_mesh"]
    assert math.log(NEAR_FULL / rho0) == pytest.approx(
        compute.REPORTED_STRAIN, abs=STRAIN_TOLERANCE
    )


@pytest.mark.xfail(
    reason="the quick packing starts looser (rho0 = 0.700 meshed, 0.733 by disc areas, against "
    "0.78): a 40-disc packing has relatively more loose wall and surface layers and the 12-sided "
    "fineness-5 discs lose 4.5% of their area, so rho reaches only 0.889 at true strain 0.24",
    strict=True,
)
def test_quick_runs_are_nearly_dense_at_true_strain_024(study):
    """'Near full density at true strain ~ 0.24', in the simulation itself: every quick run
    first reaches rho = 0.97 at a true strain within 0.03 of 0.24 (tolerance as above)."""
    for case in cases(study):
        strain = strain_at_density(case, NEAR_FULL)
        assert strain is not None, f"mu = {case['friction']}: rho = {NEAR_FULL} never reached"
        assert strain == pytest.approx(compute.REPORTED_STRAIN, abs=STRAIN_TOLERANCE)


@pytest.mark.xfail(
    reason="on the range the quick runs share (rho 0.822-0.891) K rises with friction (0.69, "
    "0.85, 0.95 1/GPa); fitted up to rho = 0.983 (the quick packing pressed to strain 0.34) it "
    "falls as in the paper (1.044, 1.024, 0.916 1/GPa), see the README",
    strict=True,
)
def test_heckel_slope_decreases_as_friction_rises(study):
    """'K decreases as friction rises' (Fig. 6(b)): the Heckel slopes, fitted on the density range
    common to all frictions where every run is quasi-static (KE / IE <= 5%), fall strictly
    from mu = 0.01 to 0.10 to 0.30."""
    slopes = [case["heckel"]["K_per_MPa"] for case in cases(study)]
    assert np.all(np.diff(slopes) < 0.0), slopes


def test_higher_friction_needs_higher_pressure(study):
    """'Higher interparticle friction needs higher pressure for the same density' (Fig. 5(b)):
    the mean bottom pressure over the common quasi-static density range (the mean over density
    of P(rho), which smooths the pressure's step-to-step noise) rises strictly with friction.
    Holds with the explicit default friction law, penalty stick / slip (808 < 880 < 953 MPa,
    README); with the arctan law, whose traction reverses every explicit step, mu = 0.30 came
    out below 0.10 (862 against 928 MPa)."""
    pressures = [case["mean_pressure_MPa"] for case in cases(study)]
    assert np.all(np.diff(pressures) > 0.0), pressures


def test_higher_friction_needs_higher_energy(study):
    """'... and higher E_m for the same density' (Fig. 7(b)): the impact energy per unit mass at
    rho = 0.80, at rho = 0.85 and at the final density (the same for every friction) rises
    strictly with friction."""
    runs = cases(study)
    for level in ("0.8", "0.85"):
        energies = [case["energy_at"][level] for case in runs]
        assert np.all(np.diff(energies) > 0.0), (level, energies)
    finals = [case["final_energy_J_per_g"] for case in runs]
    assert np.all(np.diff(finals) > 0.0), finals


def test_two_stages_rearrangement_then_densification(study):
    """'Two stages: rearrangement (pressure nearly flat while rho rises) then densification'
    (Fig. 5). For every friction the density rises by at least 0.02 (a tenth of the paper's
    densification from 0.78 to ~0.99) while the bottom pressure stays below 5% of the yield
    stress A = 870 MPa; pressing by 0.02 without rearrangement, by plastic flow at the contacts
    of a square lattice, takes 0.3-0.7 A. The pressure then rises above A (more than twenty
    times that ceiling): the densification stage."""
    for case in cases(study):
        stages = case["two_stages"]
        assert stages["rearrangement_gain"] >= 0.02, case["friction"]
        assert stages["final_pressure_to_yield_stress"] > 1.0, case["friction"]


@pytest.mark.xfail(
    reason="the quick runs end at rho = 0.891 (looser start, see above) and never reach 0.95; "
    "a quick run pressed further (true strain 0.34) gives E_m(0.95) in the README",
    strict=True,
)
def test_energy_per_mass_near_full_density_is_about_56(study):
    """'Near full density at E_m ~ 56 J/g': at rho = 0.95 every run's impact energy per unit
    mass lies within 30% of 56 J/g. The upper end, 73 J/g, is the lowest E_m of the experiment
    (73.5 J/g, rho = 0.839): the paper's point is that the 2D model needs less than that."""
    for case in cases(study):
        energy = case["energy_at"]["0.95"]
        assert energy is not None, f"mu = {case['friction']}: rho = 0.95 never reached"
        assert energy == pytest.approx(56.0, rel=ENERGY_TOLERANCE), case["friction"]


def test_2d_model_densifies_with_less_energy_than_the_experiment(study):
    """'2D predictions much less than the experimental results' (Fig. 7(b)): at every density of
    an experimental compact that a quick run reaches, the run's E_m is below half the
    experiment's (73.5-122.5 J/g there; half is the least that 'much less' can mean)."""
    for case in cases(study):
        rho = np.array(case["curve"]["relative_density"])
        energy = np.array(case["curve"]["energy_J_per_g"])
        reached = [row for row in study[0]["experiment"] if row["relative_density"] <= rho[-1]]
        assert reached, "the run reaches no experimental density"
        levels = [row["relative_density"] for row in reached]
        for row, simulated in zip(reached, common.pressure_at(rho, energy, levels), strict=True):
            assert simulated < 0.5 * row["E_m_J_per_g"], (case["friction"], row)


def test_figures_are_written(study):
    """The figure script draws every figure from the compute script's output (a PNG each):
    density-strain, density-pressure, Heckel slope against friction, one Heckel fit per
    friction and density-energy."""
    written = figures.main([str(study[1])])
    assert len(written) == 4 + len(cases(study))
    for path in written:
        assert path.stat().st_size > 1000, path


# The paper's size (studies/ti64_hvc_2d/README.md, "Full size"): the same statements judged on
# a finished full-size run, `python -m studies.ti64_hvc_2d.compute -o runs/ti64_hvc_2d --jobs 2`,
# read from $MPFEM_STUDY_RUNS/ti64_hvc_2d (default runs/). Not run by default (-m study).
@pytest.fixture(scope="module")
def full(full_size_study):
    """The full-size results.json, or a skip naming the command that makes it."""
    results, _ = full_size_study(
        "ti64_hvc_2d",
        lambda r: {c["friction"] for c in r["cases"].values()} == set(compute.FULL.frictions),
        "--jobs 2",
    )
    return results


def full_cases(full) -> list[dict]:
    """The full-size runs in rising friction."""
    return sorted(full["cases"].values(), key=lambda case: case["friction"])


@pytest.mark.study
def test_full_size_runs_are_nearly_dense_at_true_strain_024(full):
    """As test_quick_runs_are_nearly_dense_at_true_strain_024, at the paper's size."""
    for case in full_cases(full):
        strain = strain_at_density(case, NEAR_FULL)
        assert strain is not None, f"mu = {case['friction']}: rho = {NEAR_FULL} never reached"
        assert strain == pytest.approx(compute.REPORTED_STRAIN, abs=STRAIN_TOLERANCE)


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size, on the common range rho 0.830-0.982, K rises with friction: "
    "1.056, 1.184, 1.214, 1.217 1/GPa (mu 0.01-0.30; the last two inside each other's 95% "
    "intervals); not explained (README, 'Full size')",
    strict=True,
)
def test_full_size_heckel_slope_decreases_as_friction_rises(full):
    """As test_heckel_slope_decreases_as_friction_rises, over the four frictions."""
    slopes = [case["heckel"]["K_per_MPa"] for case in full_cases(full)]
    assert np.all(np.diff(slopes) < 0.0), slopes


@pytest.mark.study
def test_full_size_higher_friction_needs_higher_pressure(full):
    """As test_higher_friction_needs_higher_pressure, over the four frictions."""
    pressures = [case["mean_pressure_MPa"] for case in full_cases(full)]
    assert np.all(np.diff(pressures) > 0.0), pressures


@pytest.mark.study
def test_full_size_higher_friction_needs_higher_energy(full):
    """As test_higher_friction_needs_higher_energy, over the four frictions."""
    runs = full_cases(full)
    for level in ("0.8", "0.85"):
        energies = [case["energy_at"][level] for case in runs]
        assert np.all(np.diff(energies) > 0.0), (level, energies)
    finals = [case["final_energy_J_per_g"] for case in runs]
    assert np.all(np.diff(finals) > 0.0), finals


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size the packing starts denser (0.770 against the quick 0.733) and "
    "gains 0.0242, 0.0180, 0.0176, 0.0162 (mu 0.01-0.30) below 5% of A, under the 0.02 asked "
    "for all but mu 0.01; the pressure then reaches 2.25-2.45 A (README)",
    strict=True,
)
def test_full_size_two_stages_rearrangement_then_densification(full):
    """As test_two_stages_rearrangement_then_densification, at the paper's size."""
    for case in full_cases(full):
        stages = case["two_stages"]
        assert stages["rearrangement_gain"] >= 0.02, case["friction"]
        assert stages["final_pressure_to_yield_stress"] > 1.0, case["friction"]


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size E_m(0.95) is 26.0-36.6 J/g, under 56 - 30%; the runs end at "
    "rho 0.982 with 38.7-50.6 J/g, and the paper's own end state, 0.78 exp(0.2423) = 0.99, "
    "lies beyond them (README)",
    strict=True,
)
def test_full_size_energy_per_mass_near_full_density_is_about_56(full):
    """As test_energy_per_mass_near_full_density_is_about_56, at the paper's size."""
    for case in full_cases(full):
        energy = case["energy_at"]["0.95"]
        assert energy is not None, f"mu = {case['friction']}: rho = 0.95 never reached"
        assert energy == pytest.approx(56.0, rel=ENERGY_TOLERANCE), case["friction"]


@pytest.mark.study
def test_full_size_2d_model_densifies_with_less_energy_than_the_experiment(full):
    """As test_2d_model_densifies_with_less_energy_than_the_experiment, at the paper's size."""
    for case in full_cases(full):
        rho = np.array(case["curve"]["relative_density"])
        energy = np.array(case["curve"]["energy_J_per_g"])
        reached = [row for row in full["experiment"] if row["relative_density"] <= rho[-1]]
        assert reached, "the run reaches no experimental density"
        levels = [row["relative_density"] for row in reached]
        for row, simulated in zip(reached, common.pressure_at(rho, energy, levels), strict=True):
            assert simulated < 0.5 * row["E_m_J_per_g"], (case["friction"], row)
