"""Reported trends of cu-release-2d, checked on the study's quick size (studies/cu_release_2d).

The quick size presses 20 gravity-deposited Cu discs (d = 1 mm, fineness 6, explicit, 1000 mm/s,
mass scaling to a 3e-8 s step) to 800 MPa and releases them. Each test quotes the statement of
the paper it checks (studies/cu_release_2d/README.md lists them with the numbers measured);
statements the quick size does not reproduce are expected failures with the reason found.
"""

import pytest

from studies.cu_release_2d import figures


@pytest.fixture(scope="module")
def study(quick_studies):
    """The quick study, its runs done once per session (conftest.py): (results dict, output
    folder)."""
    return quick_studies.results("cu_release_2d"), quick_studies.folder("cu_release_2d")


def test_three_densification_stages(study):
    """'Three stages: rearrangement (rho rises quickly at low P), plastic deformation, then
    from rho ~ 0.95 little gain for much pressure': the mean drho/dP falls from stage to stage
    (below 10 MPa, from 10 MPa to rho = 0.95, above 0.95) by at least a factor 2 each time (the
    least that a change of stage can mean)."""
    s = study[0]["stages"]
    assert s["slope_rearrangement"] > 2.0 * s["slope_plastic"]
    assert s["slope_plastic"] > 2.0 * s["slope_bulk"]


def test_double_log_law_fits_with_high_linearity(study):
    """'Double-log law fits the simulated curve with high linearity': R^2 >= 0.95 on the
    quasi-static part of the loading (from where kinetic / internal energy stays below 5%)."""
    assert study[0]["fits"]["doublelog"]["R2"] >= 0.95


def test_release_frees_the_compact_and_interiors_relax_but_keep_residual_stress(study):
    """'After release particle interiors relax; residual stress stays': the release ends at zero
    punch pressure (within 1 MPa: the force criterion of the release stage), the height
    recovers (springback > 0), and the interior elements keep between 30% and 80% of their
    peak-load von Mises stress (neither unchanged nor relaxed to nothing)."""
    r = study[0]
    assert r["final_stage"] == "release"
    assert abs(r["final_punch_pressure_MPa"]) < 1.0
    assert r["springback"]["height_recovered_mm"] > 0.0
    assert 0.3 < r["residual_fraction"]["interior"] < 0.8


@pytest.mark.xfail(
    reason="the surface layer keeps no larger a fraction of its peak stress than the interior: "
    "0.686 vs 0.716 at fineness 6 (stick / slip friction; 0.668 vs 0.678 with arctan), 0.629 vs "
    "0.627 at fineness 12 (arctan, README)",
    strict=True,
)
def test_residual_stress_stays_at_particle_surfaces(study):
    """'Large residual stress stays at contact areas and particle edges; interiors relax': the
    surface-layer elements keep a larger fraction of their peak von Mises stress than the
    interior elements, by at least 10% of the interior fraction."""
    fraction = study[0]["residual_fraction"]
    assert fraction["surface"] > 1.1 * fraction["interior"]


@pytest.mark.xfail(
    reason="20 discs in about four layers with smooth walls form no stress gradient with height "
    "(correlation 0.15 at peak and -0.47 after release, README); the paper's statement rests on "
    "three tracked particles",
    strict=True,
)
def test_particles_near_the_upper_punch_keep_higher_stress(study):
    """'Particles nearer the upper punch keep a higher mean von Mises stress': the correlation of
    particle mean von Mises stress with centroid height is positive (> 0.3) after release."""
    assert study[0]["particle_stress"]["released"]["height_stress_correlation"] > 0.3


def test_figures_are_written(study):
    """The figure script draws rho-P, the fit, nine stress snapshots and the height profile."""
    written = figures.main([str(study[1])])
    assert len(written) == 2 + 9 + 1
    for path in written:
        assert path.stat().st_size > 1000, path


# The paper's size (studies/cu_release_2d/README.md, "Full size"): the same statements judged on
# a finished full-size run, `python -m studies.cu_release_2d.compute -o runs/cu_release_2d`,
# read from $MPFEM_STUDY_RUNS/cu_release_2d (default runs/). Not run by default (-m study).
@pytest.fixture(scope="module")
def full(full_size_study):
    """The full-size results.json as the quick fixture gives it (results, folder), or a skip
    naming the command that makes it."""
    return full_size_study("cu_release_2d", lambda r: r.get("final_stage") == "release")


@pytest.mark.study
def test_full_size_three_densification_stages(full):
    """As test_three_densification_stages, at the paper's size."""
    s = full[0]["stages"]
    assert s["slope_rearrangement"] > 2.0 * s["slope_plastic"]
    assert s["slope_plastic"] > 2.0 * s["slope_bulk"]


@pytest.mark.study
def test_full_size_double_log_law_fits_with_high_linearity(full):
    """As test_double_log_law_fits_with_high_linearity, at the paper's size."""
    assert full[0]["fits"]["doublelog"]["R2"] >= 0.95


@pytest.mark.study
def test_full_size_release_frees_the_compact_and_interiors_keep_residual_stress(full):
    """As test_release_frees_the_compact_and_interiors_relax_but_keep_residual_stress."""
    r = full[0]
    assert r["final_stage"] == "release"
    assert abs(r["final_punch_pressure_MPa"]) < 1.0
    assert r["springback"]["height_recovered_mm"] > 0.0
    assert 0.3 < r["residual_fraction"]["interior"] < 0.8


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size the surface layer keeps 0.667 of its peak stress, the interior "
    "0.665 (1.004 times, asked 1.1): a layer average dilutes the few-element contact spots the "
    "paper shows (README, 'Full size')",
    strict=True,
)
def test_full_size_residual_stress_stays_at_particle_surfaces(full):
    """As test_residual_stress_stays_at_particle_surfaces, at the paper's size."""
    fraction = full[0]["residual_fraction"]
    assert fraction["surface"] > 1.1 * fraction["interior"]


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size the correlation of particle mean stress with height is -0.05 "
    "after release (+0.37 at 800 MPa): the upper particles lose their extra stress on release "
    "(README)",
    strict=True,
)
def test_full_size_particles_near_the_upper_punch_keep_higher_stress(full):
    """As test_particles_near_the_upper_punch_keep_higher_stress, at the paper's size."""
    assert full[0]["particle_stress"]["released"]["height_stress_correlation"] > 0.3
