"""Reported trends of cu-packings-2d, checked on the study's quick size (studies/cu_packings_2d).

The quick size presses 16 tetragonal, 20 HCP, 24 honeycomb and 24 random Cu discs (d = 2 mm,
fineness 6, explicit, 2000 mm/s with mass scaling to a 6e-8 s step) to rho = 0.97. Each test
quotes the statement of the paper it checks (studies/cu_packings_2d/README.md lists them with
the figures and the numbers measured). Statements the quick size does not reproduce are
expected failures with the reason found.
"""

import numpy as np
import pytest

from studies.cu_packings_2d import compute, figures


@pytest.fixture(scope="module")
def study(quick_studies):
    """The quick study, its runs done once per session (conftest.py): (results dict, output
    folder)."""
    return quick_studies.results("cu_packings_2d"), quick_studies.folder("cu_packings_2d")


def case(study, kind: str) -> dict:
    return study[0]["cases"][kind]


def test_every_packing_reaches_the_target_density(study):
    """The quick study presses all four packings to its target rho = 0.97 (the run stops there;
    the recorded final density may overshoot by one recorded interval, 0.005)."""
    for kind in compute.STAGES:
        assert case(study, kind)["final_density"] == pytest.approx(0.97, abs=0.005), kind


def test_pressure_rises_steeply_above_085_in_rearranging_packings(study):
    """'P rises slowly while rho is low and steeply once rho > ~0.85' (Fig. 2). For the random
    and honeycomb packings the mean slope dP/drho from 0.85 to 0.95 is at least twice the mean
    slope from the start to 0.85 (a factor 2 is the least that "steeply" can mean). Tetragonal
    and HCP are excluded: the paper says their pressure 'increases rapidly at the early stage'."""
    for kind in ("random", "honeycomb"):
        c = case(study, kind)
        assert c["slope_085_095"] > 2.0 * c["slope_below_085"], kind


def test_honeycomb_has_the_lowest_double_log_r2(study):
    """'Double-log fit: R^2 ... lowest for honeycomb' (Fig. 3), fitted on the quasi-static part
    of each loading curve (from where kinetic / internal energy stays below 5%)."""
    r2 = {kind: case(study, kind)["fits"]["doublelog"]["R2"] for kind in compute.STAGES}
    assert min(r2, key=r2.get) == "honeycomb", r2


@pytest.mark.xfail(
    reason="with the explicit default stick / slip friction the tetragonal compact's R^2 (0.981) "
    "falls just below the random packing's (0.983); HCP's (0.990) is above (README)",
    # not strict: the random packing's side of the margin depends on its deposit, which another
    # pymunk build or platform lays differently; an XPASS is reported (-ra), not failed
    strict=False,
)
def test_lattices_fit_the_double_log_law_better_than_random(study):
    """'R^2 very high for tetragonal and HCP, high for random': both lattices' double-log R^2
    exceed the random packing's (quasi-static part, as above). Holds on turned meshes (the quick
    size's [mesh] rotation 0.25); unturned, the tetragonal compact's contacts start vertex against
    vertex, P(rho) rises in steps and its R^2 fell to 0.930, below random's 0.982 (README)."""
    r2 = {kind: case(study, kind)["fits"]["doublelog"]["R2"] for kind in compute.STAGES}
    assert r2["tetragonal"] > r2["random"] and r2["hcp"] > r2["random"], r2


def test_lattices_densify_without_sliding_while_random_and_honeycomb_rearrange(study):
    """'Tetragonal and HCP densify by plastic deformation without relative sliding; honeycomb
    slips locally and collapses; random first rearranges by sliding/rolling'. At rho = 0.85 the
    RMS centroid displacement away from uniform compression stays below 5% of a diameter in
    both lattices and is more than three times the larger of the two in random and
    honeycomb packings."""
    lattice = max(
        case(study, k)["non_affine_at_085"]["rms_diameters"] for k in ("tetragonal", "hcp")
    )
    assert lattice < 0.05
    for kind in ("random", "honeycomb"):
        assert case(study, kind)["non_affine_at_085"]["rms_diameters"] > 3.0 * lattice, kind


def test_random_coordination_shifts_up_and_five_six_dominate(study):
    """'Coordination number (walls counted) shifts up with rho; near full density CN = 5 and 6
    dominate' (Fig. 6, random packing): the mean CN grows from stage to stage and at the final
    density more than half the particles have CN 5 or 6."""
    c = case(study, "random")
    histograms = [s["coordination"] for s in c["coordination_at_stages"].values()]
    histograms.append(c["final_coordination"])
    means = [np.dot(np.arange(len(h)), h) / np.sum(h) for h in histograms]
    assert np.all(np.diff(means) > 0.0), means
    assert c["final_fraction_cn_5_6"] > 0.5


@pytest.mark.xfail(
    reason="a coarse-mesh effect: at fineness 6 P(0.95) spreads 556-745 MPa; at fineness 12 "
    "tetragonal and HCP agreed within 5% (503.8, 529.4 MPa, arctan law; study README)",
    strict=True,
)
def test_curves_nearly_coincide_above_095(study):
    """'Above rho ~ 0.95 the curves of the different packings nearly coincide': P(0.95) of each
    packing lies within 20% of the four packings' mean (20% is what 'nearly' is read as; the
    paper's Fig. 2 shows no scatter band)."""
    p = np.array([case(study, k)["pressure_at"]["0.95"] for k in compute.STAGES])
    assert np.all(np.abs(p - p.mean()) <= 0.2 * p.mean()), p


def test_figures_are_written(study):
    """The figure script draws every figure from the compute script's output (a PNG each)."""
    written = figures.main([str(study[1])])
    assert len(written) >= 4 + 4 + 1
    for path in written:
        assert path.stat().st_size > 1000, path


def test_full_size_packings_start_at_the_papers_densities():
    """The paper's size starts from the paper's packings (no run here): the mirror-walled HCP
    4 x 5 has the analytic box density 20 (pi/4) d^2 / (5 d (1 + 3 sqrt(3) / 2) d) = 0.8731
    (paper 0.876; round-off 1e-12), and the random packing's recipe (friction 0.7, rolling
    resistance 0.5, seed 8) deposits 65 discs at 0.6893, the value compute.FULL documents
    (paper 0.691; pymunk is deterministic on one platform, 1e-3 allows another build's
    deposit, a twentieth of the seed-to-seed scatter 0.022)."""
    size = compute.FULL
    hcp = compute.build_packing("hcp", size.discs["hcp"], size)
    analytic = 20 * np.pi / 4 / (5 * (1 + 3 * np.sqrt(3) / 2))
    assert hcp.die.mirror_walls
    assert hcp.relative_density() == pytest.approx(analytic, abs=1e-12)
    assert analytic == pytest.approx(0.8731, abs=5e-5)
    random = compute.build_packing("random", size.discs["random"], size)
    assert random.n_particles == 65
    assert random.relative_density() == pytest.approx(0.6893, abs=1e-3)


# The paper's size (studies/cu_packings_2d/README.md, "Full size"): the same statements judged
# on a finished full-size run, `python -m studies.cu_packings_2d.compute -o runs/cu_packings_2d`
# (about 80 minutes here), read from $MPFEM_STUDY_RUNS/cu_packings_2d (default runs/). Not run
# by default (-m study).
@pytest.fixture(scope="module")
def full(full_size_study):
    """The full-size cases, or a skip naming the command that makes them."""
    results, _ = full_size_study("cu_packings_2d", lambda r: set(r["cases"]) == set(compute.STAGES))
    return results["cases"]


@pytest.mark.study
def test_full_size_reaches_099_from_the_papers_packings(full):
    """Every packing reaches the target 0.99 (within one increment's 0.005); HCP starts at the
    mirror lattice's 0.8731 and random at its deposit's 0.6893 (1e-3: the meshed area)."""
    for kind in compute.STAGES:
        assert full[kind]["final_density"] == pytest.approx(0.99, abs=0.005), kind
    assert full["hcp"]["initial_density_mesh"] == pytest.approx(0.8731, abs=1e-3)
    assert full["random"]["initial_density_mesh"] == pytest.approx(0.6893, abs=1e-3)


@pytest.mark.study
def test_full_size_honeycomb_has_the_lowest_double_log_r2(full):
    """As test_honeycomb_has_the_lowest_double_log_r2, at the paper's size."""
    r2 = {kind: full[kind]["fits"]["doublelog"]["R2"] for kind in compute.STAGES}
    assert min(r2, key=r2.get) == "honeycomb", r2


@pytest.mark.study
def test_full_size_honeycomb_pressure_rises_steeply_above_085(full):
    """As test_pressure_rises_steeply_above_085_in_rearranging_packings, for the honeycomb
    packing at the paper's size (the random packing: the expected failure below)."""
    c = full["honeycomb"]
    assert c["slope_085_095"] > 2.0 * c["slope_below_085"]


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size the random packing's mean slope from rho0 0.689 to 0.85 is 1308 "
    "MPa against 2379 from 0.85 to 0.95 (ratio 1.82, asked 2): past its loose start (10 MPa "
    "first at 0.713) its pressure climbs at once (README, 'Full size')",
    strict=True,
)
def test_full_size_random_pressure_rises_steeply_above_085(full):
    """The random half of test_pressure_rises_steeply_above_085_in_rearranging_packings."""
    c = full["random"]
    assert c["slope_085_095"] > 2.0 * c["slope_below_085"]


@pytest.mark.study
@pytest.mark.xfail(
    reason="at the paper's size tetragonal (0.9963) fits better than random (0.9934), the "
    "mirror HCP (0.9907, 23 increments from 0.873 to 0.99) does not; not investigated",
    strict=True,
)
def test_full_size_lattices_fit_the_double_log_law_better_than_random(full):
    """As test_lattices_fit_the_double_log_law_better_than_random, at the paper's size."""
    r2 = {kind: full[kind]["fits"]["doublelog"]["R2"] for kind in compute.STAGES}
    assert r2["tetragonal"] > r2["random"] and r2["hcp"] > r2["random"], r2


@pytest.mark.study
def test_full_size_lattices_do_not_slide_while_random_and_honeycomb_rearrange(full):
    """As test_lattices_densify_without_sliding_while_random_and_honeycomb_rearrange."""
    lattice = max(full[k]["non_affine_at_085"]["rms_diameters"] for k in ("tetragonal", "hcp"))
    assert lattice < 0.05
    for kind in ("random", "honeycomb"):
        assert full[kind]["non_affine_at_085"]["rms_diameters"] > 3.0 * lattice, kind


@pytest.mark.study
def test_full_size_random_coordination_shifts_up_and_five_six_dominate(full):
    """As test_random_coordination_shifts_up_and_five_six_dominate, at the paper's size, where
    the last stage (0.990) is the final snapshot itself, so the final mean only has to hold."""
    c = full["random"]
    histograms = [s["coordination"] for s in c["coordination_at_stages"].values()]
    means = [np.dot(np.arange(len(h)), h) / np.sum(h) for h in histograms]
    final = np.dot(np.arange(len(c["final_coordination"])), c["final_coordination"])
    assert np.all(np.diff(means) > 0.0), means
    assert final / np.sum(c["final_coordination"]) >= means[-1]
    assert c["final_fraction_cn_5_6"] > 0.5


@pytest.mark.study
def test_full_size_curves_nearly_coincide_above_095(full):
    """The statement the quick size fails (test_curves_nearly_coincide_above_095, a coarse-mesh
    effect there) holds at the paper's size: P(0.95) of each packing within 20% of the mean."""
    p = np.array([full[k]["pressure_at"]["0.95"] for k in compute.STAGES])
    assert np.all(np.abs(p - p.mean()) <= 0.2 * p.mean()), p
