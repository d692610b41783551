"""Reported trends of feal-3d, checked in 2D on the study's quick size (studies/feal_2d).

The quick size presses 32 equal discs (d = 1 mm, 16 soft + 16 hard: 25.5 wt% soft), natural
and vibrated packings of the same seed, fineness 6, explicit (2000 mm/s, mass scaling to a
3e-8 s step), to 200 MPa, holds 0.1 ms and releases. Each test quotes the statement of the
paper it checks (stated for 3D spheres; a 2D study checks what carries over). Statements the
quick size does not reproduce are expected failures with the reason found
(studies/feal_2d/README.md).
"""

import pytest

from studies.feal_2d import figures


@pytest.fixture(scope="module")
def study(quick_studies):
    """The quick study, its runs done once per session (conftest.py): (results dict, output
    folder)."""
    return quick_studies.results("feal_2d"), quick_studies.folder("feal_2d")


def material(study, packing: str, when: str, label: str, field: str) -> dict:
    return study[0][packing][when]["materials"][label][field]


@pytest.mark.xfail(
    reason="packing-to-packing scatter at 32 discs: seed 1's vibrated compact is looser at 50 MPa "
    "(0.7609 against 0.7814) with the explicit default stick / slip friction; seeds 2 and 3 show "
    "the trend at 50 MPa and all three at 100 MPa (README)",
    # not strict: which side of the scatter seed 1 falls on depends on its deposit, which another
    # pymunk build or platform lays differently; an XPASS is reported (-ra), not failed
    strict=False,
)
def test_vibrated_is_denser_at_low_pressure(study):
    """'Vibrated initial packing is denser than the natural one, is denser at low P': at 50 MPa
    (a quarter of the peak pressure, the paper's second stage) the vibrated compact is denser.
    The paper's 7 MPa stage is left out: at the quick size's punch speed it falls in the
    explicit start-up, where kinetic / internal energy is 0.4-0.7 and the punch pressure does
    not measure the compact's resistance (studies/feal_2d/README.md, which also gives 100 MPa
    over three seeds)."""
    natural, vibrated = study[0]["natural"], study[0]["vibrated"]
    assert vibrated["density_at_pressure"]["50.0"] > natural["density_at_pressure"]["50.0"]


def test_final_densities_are_close(study):
    """'... final densities of the two are close': the vibrated packing starts denser, and at
    200 MPa the gap is less than half the initial one (the difference shrinks under load)."""
    natural, vibrated = study[0]["natural"], study[0]["vibrated"]
    start = vibrated["initial_density_mesh"] - natural["initial_density_mesh"]
    end = abs(vibrated["peak_density"] - natural["peak_density"])
    assert start > 0.0 and end < 0.5 * start


@pytest.mark.parametrize(
    "size", ["study", pytest.param("full", marks=pytest.mark.study)], ids=["quick", "full"]
)
def test_soft_particles_deform_more_and_carry_less_stress(size, request):
    """'Soft particles deform far more than hard ones; hard particles carry the stress
    concentrations': at 200 MPa, in both packings, the soft particles' mean plastic strain is
    more than twice the hard particles' ("far more"), their mean von Mises stress is lower, and
    the largest element stress is in a hard particle. ``size``: the quick study, or the
    paper's size (the ``full`` fixture below, -m study)."""
    run = request.getfixturevalue(size)
    for packing in ("natural", "vibrated"):
        strain_soft = material(run, packing, "peak", "soft", "equivalent_plastic_strain")
        strain_hard = material(run, packing, "peak", "hard", "equivalent_plastic_strain")
        stress_soft = material(run, packing, "peak", "soft", "von_mises")
        stress_hard = material(run, packing, "peak", "hard", "von_mises")
        assert strain_soft["mean"] > 2.0 * strain_hard["mean"], packing
        assert stress_soft["mean"] < stress_hard["mean"], packing
        assert stress_hard["maximum"] > stress_soft["maximum"], packing


def test_stress_levels_at_200_mpa_fall_in_the_reported_ranges(study):
    """'At 200 MPa: hard particle von Mises 175-340 MPa, soft 137-240 MPa': the area-weighted
    mean von Mises stress of each material lies inside its reported range (the range is the
    tolerance), in both packings."""
    for packing in ("natural", "vibrated"):
        hard = material(study, packing, "peak", "hard", "von_mises")["mean"]
        soft = material(study, packing, "peak", "soft", "von_mises")["mean"]
        assert 175.0 <= hard <= 340.0, (packing, hard)
        assert 137.0 <= soft <= 240.0, (packing, soft)


def test_residual_stress_levels_after_release_fall_in_the_reported_ranges(study):
    """'After release: hard centre ~80 MPa (range 60-250); soft range 25-175 MPa': the mean
    residual von Mises stress of each material lies inside its reported range."""
    for packing in ("natural", "vibrated"):
        hard = material(study, packing, "released", "hard", "von_mises")["mean"]
        soft = material(study, packing, "released", "soft", "von_mises")["mean"]
        assert 60.0 <= hard <= 250.0, (packing, hard)
        assert 25.0 <= soft <= 175.0, (packing, soft)


@pytest.mark.xfail(
    reason="packing-to-packing scatter at 32 discs: seed 1's natural compact has 75.2 MPa next to "
    "the wall against 102.7 inside; 3 of 6 compacts of seeds 1-3 show the trend (README)",
    strict=False,  # as above: seed 1's side of the scatter depends on its deposit
)
def test_residual_stress_is_higher_next_to_the_die_wall(study):
    """'Residual stress remains high near the die wall after release': after release the
    particles within one diameter of a side wall have a higher mean von Mises stress than the
    interior ones, in both packings."""
    for packing in ("natural", "vibrated"):
        wall = study[0][packing]["released"]["wall"]
        assert wall["near_wall_MPa"] > wall["interior_MPa"], (packing, wall)


@pytest.mark.xfail(
    reason="packing-to-packing scatter at 32 discs with smooth walls: seed 1's vibrated compact "
    "has bottom 0.8884 against top 0.8883; 4 of 6 compacts of seeds 1-3 show the trend (README)",
    strict=False,  # as above: seed 1's side of the scatter depends on its deposit
)
def test_density_is_lower_at_the_bottom_than_at_the_top(study):
    """'Density is lower at the bottom of the compact than at the top (single-action pressing)':
    at 200 MPa the bottom third is less dense than the top third, in both packings."""
    for packing in ("natural", "vibrated"):
        layers = study[0][packing]["layers_at_peak"]
        assert layers["bottom"] < layers["top"], (packing, layers)


def test_figures_are_written(study):
    """The figure script draws rho-P, 2 x 6 stress snapshots, soft/hard and layer figures."""
    written = figures.main([str(study[1])])
    assert len(written) == 1 + 2 * 6 + 2 + 1
    for path in written:
        assert path.stat().st_size > 1000, path


# The paper's size (studies/feal_2d/README.md, "Full size"): the same statements judged on a
# finished full-size run, `python -m studies.feal_2d.compute -o runs/feal_2d --jobs 2`, read
# from $MPFEM_STUDY_RUNS/feal_2d (default runs/). Not run by default (-m study).
@pytest.fixture(scope="module")
def full(full_size_study):
    """The full-size results.json as the quick fixture gives it (results, folder), or a skip
    naming the command that makes it."""
    return full_size_study("feal_2d", lambda r: {"natural", "vibrated"} <= set(r), "--jobs 2")


@pytest.mark.study
def test_full_size_vibrated_is_denser_at_low_pressure(full):
    """As test_vibrated_is_denser_at_low_pressure (50 MPa), at the paper's size. It holds at
    7 MPa too, but the natural packing is still rearranging there (kinetic / internal energy
    above 5% up to rho 0.808, 15.8 MPa), so that stage is left out as at the quick size."""
    natural, vibrated = full[0]["natural"], full[0]["vibrated"]
    assert vibrated["density_at_pressure"]["50.0"] > natural["density_at_pressure"]["50.0"]


@pytest.mark.study
def test_full_size_final_densities_are_close(full):
    """As test_final_densities_are_close, at the paper's size."""
    natural, vibrated = full[0]["natural"], full[0]["vibrated"]
    start = vibrated["initial_density_mesh"] - natural["initial_density_mesh"]
    end = abs(vibrated["peak_density"] - natural["peak_density"])
    assert start > 0.0 and end < 0.5 * start


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size the soft particles' mean von Mises stress at 200 MPa is 134.0 "
    "(natural) and 129.2 MPa (vibrated), below the paper's 137-240; the hard means (218.9, "
    "221.6) lie in 175-340 (README, 'Full size')",
    strict=True,
)
def test_full_size_stress_levels_at_200_mpa_fall_in_the_reported_ranges(full):
    """As test_stress_levels_at_200_mpa_fall_in_the_reported_ranges, at the paper's size."""
    for packing in ("natural", "vibrated"):
        hard = material(full, packing, "peak", "hard", "von_mises")["mean"]
        soft = material(full, packing, "peak", "soft", "von_mises")["mean"]
        assert 175.0 <= hard <= 340.0, (packing, hard)
        assert 137.0 <= soft <= 240.0, (packing, soft)


@pytest.mark.study
def test_full_size_residual_stress_levels_fall_in_the_reported_ranges(full):
    """As test_residual_stress_levels_after_release_fall_in_the_reported_ranges, at the paper's
    size."""
    for packing in ("natural", "vibrated"):
        hard = material(full, packing, "released", "hard", "von_mises")["mean"]
        soft = material(full, packing, "released", "soft", "von_mises")["mean"]
        assert 60.0 <= hard <= 250.0, (packing, hard)
        assert 25.0 <= soft <= 175.0, (packing, soft)


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size the particles next to the (smooth) die walls keep less residual "
    "von Mises stress than the interior ones: 85.9 against 88.5 MPa (natural), 82.6 against "
    "89.0 (vibrated); at 200 MPa they carried 186.3 / 175.5 and 175.6 / 175.9 (README)",
    strict=True,
)
def test_full_size_residual_stress_is_higher_next_to_the_die_wall(full):
    """As test_residual_stress_is_higher_next_to_the_die_wall, at the paper's size."""
    for packing in ("natural", "vibrated"):
        wall = full[0][packing]["released"]["wall"]
        assert wall["near_wall_MPa"] > wall["interior_MPa"], (packing, wall)


@pytest.mark.study
@pytest.mark.xfail(
    reason="the deposits' top thirds start loose (0.673 against 0.771 at the bottom, natural; "
    "0.763 against 0.841, vibrated: the free surface of the fill) and, with smooth die walls, "
    "stay looser at 200 MPa (0.917 against 0.922; 0.901 against 0.924) (README)",
    strict=True,
)
def test_full_size_density_is_lower_at_the_bottom_than_at_the_top(full):
    """As test_density_is_lower_at_the_bottom_than_at_the_top, at the paper's size."""
    for packing in ("natural", "vibrated"):
        layers = full[0][packing]["layers_at_peak"]
        assert layers["bottom"] < layers["top"], (packing, layers)
