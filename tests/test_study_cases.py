"""Every run of the quick studies completes; each run is a test here so that the xdist workers
share them (conftest.py schedules these first, longest first, and runs each once per session:
the study tests in test_study_*.py then only analyse the finished runs)."""

import math

import pytest

# (study, case), longest first (measured wall times of the quick runs), so that the workers
# finish together
CASES = [
    ("cu_release_2d", "compact"),
    ("feal_2d", "natural"),
    ("feal_2d", "vibrated"),
    ("cu_packings_2d", "random"),
    ("cu_packings_2d", "honeycomb"),
    ("cu_packings_2d", "hcp"),
    ("cu_packings_2d", "tetragonal"),
    ("ti64_hvc_2d", "mu_0.01"),
    ("ti64_hvc_2d", "mu_0.10"),
    ("ti64_hvc_2d", "mu_0.30"),
]


def test_cases_are_the_studies_runs():
    """The list names every run of the four quick studies, each once."""
    from conftest import study_cases

    studies = sorted({study for study, _ in CASES})
    assert studies == ["cu_packings_2d", "cu_release_2d", "feal_2d", "ti64_hvc_2d"]
    expected = sorted((study, case) for study in studies for case in study_cases(study))
    assert sorted(CASES) == expected


@pytest.mark.parametrize(("study", "case"), CASES, ids=[f"{s}-{c}" for s, c in CASES])
def test_quick_study_run_completes(quick_studies, study, case):
    """The run ends with status "completed" (a failed run raises its CompactionError) and
    finite final density and punch pressure, its summary written."""
    summary = quick_studies.run_case(study, case)
    assert summary["status"] == "completed"
    final = summary["final"]
    assert math.isfinite(final["relative_density"]) and math.isfinite(final["punch_pressure_MPa"])
