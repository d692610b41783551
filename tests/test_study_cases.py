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


def test_cases_run_side_by_side_give_the_runs_one_by_one(tmp_path):
    """common.run_cases with jobs = 2 (two spawned processes, one numba thread each) writes
    the same histories as jobs = 1: the runs are deterministic and independent, so every
    recorded pressure agrees bitwise (the element chunks do not depend on the thread count,
    tests/test_threads.py)."""
    import packings
    from mpfem.results.files import read_history
    from mpfem.scene import ContactSpec, LoadingSpec, MeshSpec, OutputSpec, paper_material
    from studies import common

    scene = common.study_scene(
        {"Cu": paper_material("cu-packings-2d", "Cu")},
        contact=ContactSpec(friction=0.2, wall_friction=0.0),
        mesh=MeshSpec(fineness=6),
        loading=LoadingSpec(target_density=0.82, punch_speed=1.0, unload=False),
        solver=common.solver_and_surface("default", 0.0)[0],
        output=OutputSpec(record_every=1, fields_every=1000),
    )
    lattices = {"square": packings.tetragonal(n=4, diameter=2.0, material="Cu")}
    lattices["hcp"] = packings.hcp(n=5, diameter=2.0, material="Cu")

    def pressures(out, jobs):
        cases = {name: (out / name, scene, p) for name, p in lattices.items()}
        summaries = common.run_cases(cases, jobs, progress=None)
        assert all(s["status"] == "completed" for s in summaries.values())
        return {
            name: [r["punch_pressure_MPa"] for r in read_history(out / name / "history.csv")]
            for name in lattices
        }

    one = pressures(tmp_path / "one", 1)
    assert all(len(rows) > 3 and max(rows) > 0.0 for rows in one.values())
    assert one == pressures(tmp_path / "two", 2)
