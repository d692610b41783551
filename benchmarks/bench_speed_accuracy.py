"""Speed against accuracy: mesh fineness (implicit) and punch speed / mass scaling (explicit).

Run: ``python benchmarks/bench_speed_accuracy.py [-o speed_accuracy.png] [--no-explicit]
[--rotation R] [--write-data]``.
The 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml (cu-packings-2d: E = 120 GPa,
nu = 0.3, C = 448 MPa, n = 0.126, mu = 0.2 particle-particle and particle-punch, smooth die wall,
8.96 g/cm^3) is pressed to rho = 0.96 without release by the implicit solver (increments of at
most h0 / 400 = 0.02 mm, so that the history resolves P(rho) alike on every mesh) at fineness
6, 8, 10, 12, 16, 20 and, as the reference, 24 (32 as a check of it). The error of a run is
the relative difference of its punch pressure at rho = 0.80, 0.85, 0.90, 0.95 (interpolated in
the history) to the reference's; the table gives each and their largest magnitude, the PNG the
largest against the wall time (log axes, one point per fineness). A second table gives the
errors at the disc-area density (exact disc areas over the cavity: equal punch travel on every
mesh, where the meshed-area density of a coarse polygonal mesh starts lower). The explicit
rows press the same compact at fineness 12 (one-point element, the default) at punch speeds
1000, 2000, 4000 mm/s without mass scaling and at 1000 mm/s with a target time step sqrt(10)
and 10 times the unscaled step (mass about 10 and 100 times, the added fraction printed), their
errors against the implicit run at fineness 12. The cost figures printed (and the wall time per
explicit step over COST_STEPS steps at fineness 6, 12, 24, 32) are the constants of
:mod:`mpfem.plan`.

``--write-data`` writes what this run measured into the package's data files (atomically,
with this command line, the date and the machine; benchmarks/measured_data.py): the fineness
table of its rotation into mpfem/data/mesh_accuracy.json, and, at rotation 0 with the explicit
rows, the wall-time constants into mpfem/data/plan_costs.json (the implicit cost fit over the 8
implicit runs, the increment growth over the planner's all-easy count, the explicit cost fit
times the ratio of the whole fineness-12 run at 1000 mm/s to its first COST_STEPS steps, the
explicit step growth); the constants it does not measure (the turned-mesh and large-increment
ratios) are kept, each naming the measurement it came from.

``--rotation R`` turns every disc mesh by R boundary node spacings ([mesh] rotation): with 0 (the
default) every contact of the lattice starts vertex against vertex and P(rho) rises in steps
whose densities move with the mesh; 0.25 puts vertices opposite facet middles. A run that fails
(the implicit solver does not converge on turned meshes coarser than fineness 12) is listed
with its error and left off the chart. The fineness tables of :mod:`mpfem.mesh.accuracy`
(mpfem/data/mesh_accuracy.json) are this benchmark's implicit tables at rotation 0 and 0.25.
"""

from __future__ import annotations

import argparse
import math

import measured_data
import numpy as np
from cu_scene import cu_scene, timed_run

import packings
from mpfem.compaction import ExplicitOptions, build_model
from mpfem.compaction.explicit import ExplicitSetup
from mpfem.plan import plan_scene


def loading(speed: float) -> dict:
    """The [loading] table of every run at punch ``speed`` mm/s."""
    return {"target_density": 0.96, "punch_speed": speed, "unload": False}


DENSITIES = (0.80, 0.85, 0.90, 0.95)
FINENESSES = (6, 8, 10, 12, 16, 20)
REFERENCE_FINENESS = 24
CHECK_FINENESS = 32  # convergence check of the reference
EXPLICIT_FINENESS = 12
IMPLICIT_OPTIONS = {"max_increment": 0.02}
SPEEDS = (1000.0, 2000.0, 4000.0)
MASS_FACTORS = (10.0, 100.0)
N_DISCS = 16
COST_FINENESSES = (6, 12, 24, 32)
COST_STEPS = 3000
BENCHMARK = "benchmarks/bench_speed_accuracy.py"
# mesh rotation of every run, fraction of the boundary node spacing (set by --rotation)
ROTATION = 0.0


def packing() -> packings.Packing:
    """The 4 x 4 tetragonal packing of 2 mm Cu discs (examples/cu_tetragonal16.json)."""
    return packings.tetragonal(n=N_DISCS, diameter=2.0, material="Cu")


def scene(kind: str, fineness: float, speed: float, options: dict):
    """The benchmark scene of one run (``options``: [solver] keys besides kind)."""
    solver = {"kind": kind, **options}
    return cu_scene(fineness, loading(speed), solver, rotation=ROTATION)


def run(kind: str, fineness: float, speed: float, options: dict) -> dict:
    """One run: pressures at DENSITIES (MPa), wall time (s), steps, iterations, sizes; or
    ``{"failed": message, "wall": s}`` when the solver stops with an error."""
    recorder, summary, wall = timed_run(scene(kind, fineness, speed, options), packing())
    if recorder is None:
        return {**summary, "wall": wall}
    pressure = recorder.column("punch_pressure_MPa")
    stats = summary["statistics"]
    return {
        "pressures": np.interp(DENSITIES, recorder.column("relative_density"), pressure),
        "pressures_disc": np.interp(DENSITIES, recorder.column("relative_density_disc"), pressure),
        "wall": wall,
        "steps": stats["steps"],
        "iterations": stats["iterations"],
        "elements": summary["model"]["elements"],
        "added_mass": stats.get("added_mass_fraction", 0.0),
        "kinetic": stats["max_kinetic_to_internal"],
        "planned_steps": plan_scene(scene(kind, fineness, speed, options), packing()).steps,
    }


def errors(result: dict, reference: dict, key: str = "pressures") -> np.ndarray:
    """Relative pressure errors at DENSITIES against the reference (``key``: "pressures" at
    the meshed-area density, "pressures_disc" at the disc-area density)."""
    return result[key] / reference[key] - 1.0


def error_columns(error: np.ndarray) -> str:
    """The four errors and the largest magnitude as table columns (percent)."""
    return "  ".join(f"{100 * e:+7.2f}" for e in error) + f"  {100 * np.abs(error).max():6.2f}"


def implicit_table(png: str) -> tuple[dict | None, dict[float, float], list[dict]]:
    """Run the fineness ladder, print the table, save the chart; returns the fineness-12 run
    (None if it failed), the largest error of each converged fineness below the reference,
    and every converged run (the reference and the check included). Failed runs are listed
    with their error and left off the chart."""
    all_runs = {f: run("implicit", f, 1.0, IMPLICIT_OPTIONS) for f in FINENESSES}
    reference = run("implicit", REFERENCE_FINENESS, 1.0, IMPLICIT_OPTIONS)
    check = run("implicit", CHECK_FINENESS, 1.0, IMPLICIT_OPTIONS)
    if "failed" in reference:
        raise SystemExit(f"the reference run failed: {reference['failed']}")
    header = "  ".join(f"e@{rho:.2f}%" for rho in DENSITIES)
    print(f"implicit, reference fineness {REFERENCE_FINENESS}; errors in percent of it")
    print(f"fineness  el/disc  wall (s)  steps  iters  {header}  max |e|%")
    for fineness, result in all_runs.items():
        if "failed" in result:
            print(f"{fineness:8g}  FAILED after {result['wall']:.1f} s: {result['failed']}")
    runs = {f: r for f, r in all_runs.items() if "failed" not in r}
    worst = {}
    for fineness, result in [*runs.items(), (REFERENCE_FINENESS, reference)]:
        error = errors(result, reference)
        worst[fineness] = float(np.abs(error).max())
        print(
            f"{fineness:8g}  {result['elements'] // N_DISCS:7d}  {result['wall']:8.1f}  "
            f"{result['steps']:5d}  {result['iterations']:5d}  {error_columns(error)}"
        )
    print("reference pressures (MPa): " + ", ".join(f"{p:.2f}" for p in reference["pressures"]))
    finest = max(runs)
    print(
        f"fineness {finest:g} against {REFERENCE_FINENESS:g} (convergence of the reference): "
        f"max {100 * worst[finest]:.2f}%"
    )
    if "failed" in check:
        print(f"check: fineness {CHECK_FINENESS} FAILED: {check['failed']}")
    else:
        print(
            f"check: fineness {CHECK_FINENESS} ({check['elements'] // N_DISCS} el/disc, "
            f"{check['wall']:.1f} s, {check['steps']} steps) against 24: "
            f"{error_columns(errors(check, reference))}"
        )
    print("the same runs at the disc-area density (relative_density_disc, equal punch travel):")
    for fineness, result in [*runs.items(), (CHECK_FINENESS, check)]:
        if "failed" not in result:
            error = errors(result, reference, "pressures_disc")
            print(f"{fineness:8g}  {error_columns(error)}")
    within = [f for f in runs if worst[f] <= 0.02]
    print(f"cheapest fineness within 2% of the reference: {within[0] if within else 'none'}")
    print("cost: wall / (increments x elements), wall / (iterations x elements), s:")
    for fineness, result in [*runs.items(), (REFERENCE_FINENESS, reference)]:
        per_increment = result["wall"] / (result["steps"] * result["elements"])
        per_iteration = result["wall"] / (result["iterations"] * result["elements"])
        print(f"  fineness {fineness:g}: {per_increment:.3e}, {per_iteration:.3e}")
    import charts  # matplotlib loads only for the chart

    walls = [r["wall"] for r in runs.values()]
    charts.plot_speed_accuracy(
        np.array(walls), np.array([worst[f] for f in runs]), [f"{f:g}" for f in runs], png
    )
    print(f"chart written to {png}")
    converged = [*runs.values(), reference] + ([] if "failed" in check else [check])
    return runs.get(EXPLICIT_FINENESS), {f: worst[f] for f in runs}, converged


def stable_time_step(fineness: float) -> float:
    """The explicit step (s, safety factor included) of the unscaled model at the start."""
    the_scene = scene("explicit", fineness, SPEEDS[0], {})
    model = build_model(the_scene, packing())
    options = ExplicitOptions()
    dt, _ = ExplicitSetup(model, options).time_step(model, model.mesh.nodes, options)
    return float(dt)


def explicit_table(implicit: dict) -> dict:
    """Explicit runs at fineness 12 against the implicit run at the same fineness; returns
    the run at SPEEDS[0] without mass scaling."""
    dt = stable_time_step(EXPLICIT_FINENESS)
    cases = [(speed, {}, 1.0) for speed in SPEEDS]
    for factor in MASS_FACTORS:
        cases.append((SPEEDS[0], {"target_time_step": float(math.sqrt(factor) * dt)}, factor))
    print(f"\nexplicit, fineness {EXPLICIT_FINENESS}, against the implicit run at the same "
          f"fineness; unscaled step {dt:.4e} s")  # fmt: skip
    header = "  ".join(f"e@{rho:.2f}%" for rho in DENSITIES)
    print(f"speed (mm/s)  mass x  wall (s)   steps  max KE/IE  {header}  max |e|%")
    whole = {}
    for speed, options, _ in cases:
        result = run("explicit", EXPLICIT_FINENESS, speed, options)
        print(
            f"{speed:12g}  {1.0 + result['added_mass']:6.2f}  {result['wall']:8.1f}  "
            f"{result['steps']:6d}  {result['kinetic']:9.2e}  "
            f"{error_columns(errors(result, implicit))}"
        )
        per_step = result["wall"] / (result["steps"] * result["elements"])
        print(f"              cost: wall / (steps x elements) = {per_step:.3e} s")
        if options == "" and speed == SPEEDS[0]:
            whole = result
    return whole


def explicit_cost() -> dict[int, tuple[int, float]]:
    """Wall time per explicit step at several model sizes (COST_STEPS steps at the start):
    {fineness: (elements, s per step)}."""
    print(f"\nexplicit cost, {COST_STEPS} steps at {SPEEDS[0]:g} mm/s from the start:")
    print("fineness  elements  s per step  s per element-step")
    rows = {}
    for fineness in COST_FINENESSES:
        result = run("explicit", fineness, SPEEDS[0], {"max_steps": COST_STEPS})
        per_step = result["wall"] / result["steps"]
        print(
            f"{fineness:8g}  {result['elements']:8d}  {per_step:10.3e}  "
            f"{per_step / result['elements']:18.3e}"
        )
        rows[fineness] = (result["elements"], per_step)
    return rows


def plan_costs(converged: list[dict], cost_rows: dict, whole: dict) -> dict[str, dict]:
    """The wall-time constants of mpfem.plan from this run's implicit runs (``converged``),
    explicit cost rows and whole explicit run at fineness EXPLICIT_FINENESS, SPEEDS[0]."""
    elements = np.array([r["elements"] for r in converged], dtype=float)
    per_increment = np.array([r["wall"] / r["steps"] for r in converged])
    exponent, log_cost = np.polyfit(np.log(elements / 1000.0), np.log(per_increment), 1)
    growth = np.mean([r["steps"] / r["planned_steps"] for r in converged])
    sizes = np.array([e for e, _ in cost_rows.values()], dtype=float)
    per_step = np.array([t for _, t in cost_rows.values()])
    slope, fixed = np.polyfit(sizes, per_step, 1)
    closing = (whole["wall"] / whole["steps"]) / cost_rows[EXPLICIT_FINENESS][1]
    n = len(converged)
    fit = f"least squares over the {n} implicit runs ({IMPLICIT_OPTIONS} mm)"
    explicit = (
        f"least squares over the explicit cost rows ({COST_STEPS} steps from the start, "
        f"fineness {', '.join(f'{f:g}' for f in cost_rows)}: {fixed:.3g} s + {slope:.3g} s x "
        f"elements) times {closing:.3g}, the ratio of the whole fineness-{EXPLICIT_FINENESS} run "
        f"at {SPEEDS[0]:g} mm/s to its first {COST_STEPS} steps"
    )
    return {
        "implicit_increment_cost": {"value": round(float(np.exp(log_cost)), 4), "unit": "s",
            "how": f"implicit wall time per increment at 1000 elements, {fit} (log-log)"},
        "implicit_cost_exponent": {"value": round(float(exponent), 2), "unit": "1",
            "how": f"growth exponent of the implicit wall time per increment, {fit}"},
        "implicit_increment_growth": {"value": round(float(growth), 2), "unit": "1",
            "how": f"mean measured increments / mpfem.plan's all-easy count over the {n} runs"},
        "calibrated_largest_increment": {"value": 0.02 / 8.0, "unit": "h0",
            "how": "the largest increment (/ h0) of the implicit calibration (0.02 mm of 8 mm)"},
        "explicit_step_seconds": {"value": float(f"{fixed * closing:.3g}"), "unit": "s",
            "how": f"fixed explicit wall time per step: {explicit}"},
        "explicit_element_step_cost": {"value": float(f"{slope * closing:.3g}"), "unit": "s",
            "how": f"explicit wall time per element-step: {explicit}"},
        "explicit_step_growth": {"value": round(whole["steps"] / whole["planned_steps"], 4),
            "unit": "1", "how": f"measured explicit steps / planned steps at the first step, "
            f"fineness {EXPLICIT_FINENESS}, {SPEEDS[0]:g} mm/s"},
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="speed_accuracy.png", help="chart (PNG)")
    parser.add_argument("--no-explicit", action="store_true", help="skip the explicit rows")
    parser.add_argument(
        "--rotation", type=float, default=0.0, help="[mesh] rotation of every run (default 0)"
    )
    parser.add_argument(
        "--write-data",
        action="store_true",
        help="write the measured tables into mpfem/data (benchmarks/measured_data.py)",
    )
    args = parser.parse_args()
    global ROTATION
    ROTATION = args.rotation
    print(f"mesh rotation {ROTATION:g} of the boundary node spacing")
    run("implicit", 12, 1.0, {"max_steps": 5})  # numba compilation outside the timings
    implicit, worst, converged = implicit_table(args.output)
    if args.write_data:
        measured = measured_data.measured_block(BENCHMARK)
        measured_data.write_accuracy_table(ROTATION, worst, REFERENCE_FINENESS, measured)
        print(f"accuracy table of rotation {ROTATION:g} written to mpfem/data")
    if not args.no_explicit and implicit is not None:
        run("explicit", 6, 4000.0, {})
        cost_rows = explicit_cost()
        whole = explicit_table(implicit)
        if args.write_data and ROTATION == 0.0:
            measured_data.write_measured_values(
                measured_data.DATA_DIR / measured_data.PLAN_COSTS_FILE,
                "plan_costs",
                "wall-time constants of mpfem.plan (the 16-disc tetragonal Cu compact of "
                "examples/cu_tetragonal16.toml pressed to rho = 0.96)",
                plan_costs(converged, cost_rows, whole),
                measured_data.measured_block(BENCHMARK),
            )
            print("plan costs written to mpfem/data")


if __name__ == "__main__":
    main()
