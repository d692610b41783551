"""mpfem.preflight: a run's checks and plan before anything is built or written.

Tiny 2 x 2 tetragonal Cu scenes (d = 2 mm, fineness 8) keep every check under a second; the big
packings are only counted, never meshed.
"""

import math
import re

import numpy as np
import pytest
from cu_material import CU_MATERIAL

import packings
from mpfem import plan, preflight
from mpfem.compaction.quasi_static import QUASI_STATIC_ESTIMATE_LIMIT
from mpfem.scene import SceneError, load_scene, parse_scene
from packings.model import Die, Packing

SCENE = (
    """
[packing]
file = "unused.json"
"""
    + CU_MATERIAL
    + """[mesh]
fineness = {fineness}
[loading]
{loading}
[solver]
kind = "{kind}"
{options}
"""
)
GIB = 1024.0**3


def _scene(kind="implicit", loading="target_density = 0.9", options="", fineness=8):
    return parse_scene(SCENE.format(kind=kind, loading=loading, options=options, fineness=fineness))


def _discs(n=2):
    return packings.tetragonal(n=n * n, diameter=2.0, material="Cu")


def _grid(n):
    """n x n touching 2 mm discs in a 2n x 2n mm die, built directly (no lattice search)."""
    x, y = np.meshgrid(np.arange(n) * 2.0 + 1.0, np.arange(n) * 2.0 + 1.0)
    centres = np.stack([x.ravel(), y.ravel()], axis=1)
    return Packing(Die(2.0 * n, 2.0 * n), centres, np.ones(n * n), ["Cu"] * (n * n))


def test_plan_lines_say_sizes_steps_wall_time_and_memory():
    """The lines printed before the first step give the particles, elements, nodes and DOFs,
    the increments, wall time and memory of mpfem.plan's estimate (the same numbers: the
    plan is the planner's), and the memory available."""
    the_scene, packing = _scene(), _discs()
    lines = preflight.preflight(the_scene, packing)
    result = plan.plan_scene(the_scene, packing)
    text = "\n".join(lines)
    mesh = result.mesh
    assert (
        f"plan: 4 particles, {mesh.n_elements} elements, {mesh.n_nodes} nodes, "
        f"{mesh.n_dofs} DOFs" in text
    )
    assert f"implicit: about {result.expected_steps} increments, wall time about" in text
    assert f"memory about {result.memory / 1e6:.0f} MB of " in text and "available" in text
    assert result.memory == pytest.approx(
        plan.MEMORY_BASE_BYTES + plan.IMPLICIT_ELEMENT_BYTES * mesh.n_elements, rel=1e-12
    )


def test_run_that_would_not_fit_in_memory_is_refused_before_anything_is_built(monkeypatch):
    """A million discs at the default fineness 20 (300 elements each; the packing that
    reached 17.7 GB in 60 s) is refused from arithmetic alone, with the estimate (base + 12 kB
    per element implicit: 3600 GB), the memory available (here the issue's 24 GiB machine) and
    --force, before a mesh or model exists (building one fails this test); the explicit
    estimate is the explicit constant's (1.15 kB per element: 345 GB)."""

    def no_building(*args, **kwargs):
        raise AssertionError("preflight built a mesh or a model")

    monkeypatch.setattr(preflight, "available_memory", lambda: 24.0 * GIB)
    monkeypatch.setattr(plan, "build_model", no_building)
    monkeypatch.setattr("mpfem.mesh.multibody.mesh_packing", no_building)
    packing = _grid(1000)
    for kind, per_element in (("implicit", 12.0e3), ("explicit", 1.15e3)):
        expected = plan.MEMORY_BASE_BYTES + per_element * 300 * 10**6
        with pytest.raises(SceneError) as refused:
            preflight.preflight(_scene(kind, fineness=20), packing)
        message = str(refused.value)
        assert message.startswith(
            f"the run would need about {expected / 1e9:.1f} GB of memory (300000000 elements "
            "of 1000000 particles; estimate), and 25.8 GB is available"
        )
        assert "--force" in message


def test_memory_refusal_is_forced_and_uses_the_estimate(monkeypatch):
    """With less memory available than the 2 x 2 scene's estimate (its base alone is 180 MB)
    the run is refused; --force (force=True) runs it anyway, returning its plan; with the
    memory unknown (no /proc/meminfo, no sysconf) nothing is refused on memory."""
    monkeypatch.setattr(preflight, "available_memory", lambda: 1e8)
    with pytest.raises(SceneError, match=r"and 100 MB is available: .* or --force"):
        preflight.preflight(_scene(), _discs())
    assert preflight.preflight(_scene(), _discs(), force=True)[0].startswith("plan: 4 particles")
    monkeypatch.setattr(preflight, "available_memory", lambda: None)
    assert "available" not in "\n".join(preflight.preflight(_scene(), _discs()))


def test_available_memory_reads_meminfo():
    """available_memory is MemAvailable of /proc/meminfo (kB x 1024) where Linux has it."""
    try:
        text = open("/proc/meminfo").read()
    except OSError:
        pytest.skip("no /proc/meminfo")
    kilobytes = float(re.search(r"MemAvailable:\s+(\d+) kB", text).group(1))
    assert preflight.available_memory() == pytest.approx(kilobytes * 1024.0, rel=0.05)


def test_time_step_far_below_the_stable_one_is_refused_with_its_step_count():
    """time_step = 1e-300 s ran forever: it is refused with the step count it implies (loading
    time / step, the plan's: about 4e296), the wall-time estimate against the one-day limit
    and the stable step (the solver's, to its 5 printed digits); --force lets it through."""
    the_scene = _scene(
        "explicit", "target_density = 0.9\npunch_speed = 2000.0", "time_step = 1e-300"
    )
    free = plan.plan_scene(
        _scene("explicit", "target_density = 0.9\npunch_speed = 2000.0"), _discs()
    )
    with pytest.raises(SceneError) as refused:
        preflight.preflight(the_scene, _discs())
    message = str(refused.value)
    match = re.match(
        r"the run would take about (\S+) explicit steps of 1e-300 s \(stable step (\S+) s\), wall "
        r"time about \S+ h \(estimate, mpfem plan; limit 24\.0 h\): \[solver\] time_step 1e-300 s "
        r"is \S+ of the stable step; raise it \(0: 0\.8 x the stable step\), or --force",
        message,
    )
    assert match, message
    steps = free.loading_time / 1e-300 * plan.EXPLICIT_STEP_GROWTH
    assert float(match.group(1)) == pytest.approx(steps, rel=5e-3)  # 3 printed digits
    assert float(match.group(2)) == pytest.approx(free.stable_step, rel=1e-4)
    assert preflight.preflight(the_scene, _discs(), force=True)


def test_wall_time_limit_is_one_day_and_names_a_speed_that_fits():
    """WALL_TIME_LIMIT is 24 h. An explicit scene pressed at 0.01 mm/s plans beyond it and is
    refused, naming the speed whose estimate is exactly the limit (wall time scales as 1 /
    speed: 0.01 x estimate / limit, 3 printed digits); the same scene without a punch speed
    gets the explicit default 2000 mm/s (said in the plan) and is planned well within it."""
    assert preflight.WALL_TIME_LIMIT == 24.0 * 3600.0
    slow = _scene("explicit", "target_density = 0.9\npunch_speed = 0.01")
    estimate = plan.plan_scene(slow, _discs()).wall_time
    assert estimate > preflight.WALL_TIME_LIMIT
    with pytest.raises(SceneError, match=r"a punch speed of at least (\S+) mm/s fits") as refused:
        preflight.preflight(slow, _discs())
    speed = float(re.search(r"at least (\S+) mm/s", str(refused.value)).group(1))
    assert speed == pytest.approx(0.01 * estimate / preflight.WALL_TIME_LIMIT, rel=5e-3)
    lines = preflight.preflight(_scene("explicit"), _discs())
    assert "at 2000 mm/s (the explicit default)" in lines[0]
    assert (
        plan.plan_scene(_scene("explicit"), _discs()).wall_time < 0.01 * preflight.WALL_TIME_LIMIT
    )


def test_implicit_increments_beyond_the_limit_are_refused():
    """max_increment = initial_increment = 1e-8 mm makes about 7e7 increments of the 2 x 2
    scene (its travel 0.71 mm / 1e-8 mm): beyond one day by the measured increment cost, so
    refused with the count and what to raise."""
    options = "initial_increment = 1e-8\nmax_increment = 1e-8\nmin_increment = 1e-9"
    with pytest.raises(SceneError, match=r"about \S+ implicit increments, .* raise \[solver\] "):
        preflight.preflight(_scene(options=options), _discs())


def test_absurd_mass_scaling_is_refused_by_the_estimate():
    """mass_scaling = 1e30 is refused before the folder exists: the plan's kinetic estimate
    (the solver's own function; 1e30 x the unscaled one to round-off) is above
    QUASI_STATIC_ESTIMATE_LIMIT; quasi_static = false (a dynamic run) is not refused on it."""
    loading = "target_density = 0.9\npunch_speed = 2000.0"
    unscaled = plan.plan_scene(_scene("explicit", loading), _discs()).kinetic_estimate
    heavy = _scene("explicit", loading, "mass_scaling = 1e30")
    assert plan.plan_scene(heavy, _discs()).kinetic_estimate == pytest.approx(
        1e30 * unscaled, rel=1e-9
    )
    assert 1e30 * unscaled > QUASI_STATIC_ESTIMATE_LIMIT
    with pytest.raises(SceneError, match=r"not quasi-static: .* would carry \S+ of the work"):
        preflight.preflight(heavy, _discs())
    dynamic = _scene("explicit", loading, "mass_scaling = 1e30\nquasi_static = false")
    assert math.isfinite(plan.plan_scene(dynamic, _discs()).wall_time)
    assert preflight.preflight(dynamic, _discs())


def test_main_example_passes_and_bad_labels_are_still_named():
    """The README's main job passes preflight unchanged; a packing label missing from
    [materials] is still named (the stub's check)."""
    scene = load_scene("examples/cu_tetragonal16.toml")
    lines = preflight.preflight(scene, packings.load(scene.packing_file))
    assert lines[0].startswith("plan: 16 particles")
    other = packings.tetragonal(n=4, diameter=2.0, material="Fe")
    with pytest.raises(SceneError, match="'Fe' that \\[materials\\] does not define"):
        preflight.preflight(_scene(), other)
