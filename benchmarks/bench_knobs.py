"""Speed against accuracy of the solver knobs at a fixed mesh: one point per setting.

Run: ``python -u benchmarks/bench_knobs.py [-o knobs.png] [--only implicit|explicit]
[--rotation R]`` (R: the [mesh] rotation of the implicit runs, default 0).

Implicit knobs, on the 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml
(cu-packings-2d: E = 120 GPa, nu = 0.3, C = 448 MPa, n = 0.126, mu = 0.2 particle-particle
and particle-punch, smooth die wall) at fineness 12, pressed to rho = 0.96 without release:

- penalty stiffness factor eps_N h / E* = 1, 3, 10 (default), 30, 100, against the
  augmented-Lagrangian run (factor 10 with Uzawa updates to a penetration of 1e-3 of the
  element size: the exact-constraint limit);
- largest increment h0/40 (the default), h0/100, h0/200, h0/400, h0/800 (first increment
  h0/400 or the largest, whichever is smaller), against h0/1600.

Explicit knobs, on a 24-disc random Cu packing (gravity deposition, seed 1, the quick size of
studies/cu_packings_2d, rho0 = 0.72) at fineness 6, F-bar elements, pressed to rho = 0.95
without release, against the run at 500 mm/s without mass scaling:

- punch speed 1000, 2000, 4000 mm/s, no mass scaling;
- mass scaling at 1000 mm/s: target time step sqrt(f) x the unscaled stable step for f = 10,
  100, 1000 (element masses about f times; the added-mass fraction is printed);
- friction regularisation v_c (slip_velocity) = 0.1%, 1% (the default), 10%, 100% of the
  punch speed at 2000 mm/s;
- penalty factor 3, 10 (default), 30 at 2000 mm/s (a stiffer penalty lowers the stable step).

Explicit knobs on the tetragonal compact (``--only lattice``; F-bar, fineness 12, pressed to
rho = 0.96), against the implicit run at increments of h0/400 (the quasi-static limit on the same
mesh): punch speed 1000, 2000, 4000 mm/s; mass scaling x10, x100, x1000 at 1000 mm/s; penalty
factor 3 and 30 at 2000 mm/s. The compact does not rearrange, so the rows show the dynamic
error alone; on the random packing the rearrangement path changes with every knob.

Error measures, both printed: the relative error of the punch pressure at rho = 0.80, 0.85,
0.90, 0.95 (interpolated in the history), and the density difference (absolute, in relative
density) at P = 50, 100, 200, 400 MPa, where rho(P) is the density at which the running
maximum of the punch pressure first reaches P (dynamic runs oscillate). The PNG has one panel
per knob, the largest |error| of each setting against its wall time; the dashed line is 2%
(pressure) or 0.005 (density). Wall times are of this process on a shared machine.

Measured 2026-12-13 (2 cores shared by two benchmarks; largest |P error| at rho 0.80-0.95):

- implicit penalty, rotation 0.25: factor 1 / 3 / 10 / 30 / 100: 2.87 / 1.23 / 0.35 / 0.08 /
  0.27% (541-656 Newton iterations); rotation 0: 10.27 / 3.51 / 0.67 / 0.18 / 1.31%. Factor 10
  (the default) is the cheapest within 2% on both meshes; factor 3 is within 2% only turned.
- implicit largest increment, rotation 0.25: h0/40 (the default) / 100 / 200 / 400 / 800:
  1.14 / 0.52 / 0.67 / 0.25 / 0.38% (26.6 / 28.7 / 26.2 / 25.6 / 31.1 s: cutbacks eat the
  saving of large increments); rotation 0: 1.62 / 1.23 / 13.75 / 2.50 / 2.31% (P at rho 0.80
  sits on a step there). The default h0/40 is within 2% turned and unturned.
- explicit, random 24: speeds 1000 / 2000 / 4000 mm/s: 17.3 / 15.3 / 19.2% off 500 mm/s, with
  no trend; v_c 0.1 / 1 / 10 / 100% of the speed: 20.1 / 15.3 / 21.6 / 15.5%; penalty 3 / 10 /
  30: 16.1 / 15.3 / 19.8%. The rearrangement path of 24 discs differs with every knob by about
  15-20% in P at a density (0.02-0.06 in rho at a pressure), so these knobs' own errors are not
  resolved there. Mass scaling x10 / x104 / x1043 at 1000 mm/s: 28.0 / 23.7 / 72.3% (P at rho
  0.95 falls 72% at x1043: dynamics, no longer compaction).
- explicit, tetragonal 16, rotation 0.25, against the implicit run: 1000 / 2000 / 4000 mm/s:
  14.95 / 9.37 / 3.13%, not falling with the speed; mass x10 / x105 / x1049 at 1000 mm/s:
  10.4 / 7.1 / 54.0% (density at a pressure 0.0039 / 0.0184 / 0.0485); penalty 3 / 10 / 30 at
  2000 mm/s: 9.63 / 9.37 / 6.77% in 70,048 / 84,067 / 115,091 steps (the stable step follows
  the penalty springs, so a stiffer penalty costs steps). No explicit setting
  is within 2% of the implicit run on this compact, so none is written into the defaults; the
  explicit solver keeps no mass scaling by default, and x1000 is out of bounds. The difference
  comes with a collective turn of the discs that the explicit runs take and the implicit one
  does not (mean +1.6 degrees at rho 0.85, its sense set by the mesh's turn); on an unturned,
  mirror-symmetric mesh (the compact's column cell, fineness 10) explicit runs at 4000 / 2000 /
  1000 mm/s are within 1.1 / 0.7 / 0.6% of the implicit one, see bench_disc_rotation.py.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from cu_scene import cu_scene, timed_run

import packings
from mpfem.compaction import ExplicitOptions, build_model
from mpfem.compaction.explicit import ExplicitSetup
from mpfem.results import MemoryRecorder
from packings.deposit import deposit
from packings.sizes import monodisperse

DENSITIES = (0.80, 0.85, 0.90, 0.95)
PRESSURES = (50.0, 100.0, 200.0, 400.0)  # MPa
IMPLICIT_FINENESS = 12
EXPLICIT_FINENESS = 6
H0 = 8.0  # mm, height of the tetragonal compact
INCREMENT_DIVISORS = (40, 100, 200, 400, 800)
REFERENCE_DIVISOR = 1600
PENALTY_FACTORS = (1.0, 3.0, 10.0, 30.0, 100.0)
REFERENCE_SPEED = 500.0  # mm/s
SPEEDS = (1000.0, 2000.0, 4000.0)
MASS_FACTORS = (10.0, 100.0, 1000.0)
MASS_SPEED = 1000.0
SLIP_FRACTIONS = (0.001, 0.01, 0.1, 1.0)
EXPLICIT_PENALTIES = (3.0, 30.0)
KNOB_SPEED = 2000.0
DENSITY_TARGET = 0.005
LATTICE_SPEEDS = (1000.0, 2000.0, 4000.0)
LATTICE_MASS_SPEED = 1000.0
# [mesh] rotation of the implicit runs, fraction of the boundary node spacing (--rotation)
ROTATION = 0.0


def tetragonal() -> packings.Packing:
    """The 4 x 4 tetragonal packing of 2 mm Cu discs."""
    return packings.tetragonal(n=16, diameter=2.0, material="Cu")


def random24() -> packings.Packing:
    """24 Cu discs of 2 mm deposited by gravity, seed 1 (studies/cu_packings_2d --quick)."""
    return deposit(monodisperse(24, 2.0), materials=np.full(24, "Cu"), seed=1)


def measures(recorder: MemoryRecorder) -> tuple[np.ndarray, np.ndarray]:
    """P (MPa) at DENSITIES and rho at PRESSURES (first crossing of the running maximum)."""
    rho = recorder.column("relative_density")
    pressure = recorder.column("punch_pressure_MPa")
    at_density = np.interp(DENSITIES, rho, pressure)
    envelope = np.maximum.accumulate(pressure)
    at_pressure = np.full(len(PRESSURES), np.nan)
    for k, level in enumerate(PRESSURES):
        above = np.flatnonzero(envelope >= level)
        if above.size and above[0] > 0:
            i = above[0]
            w = (level - envelope[i - 1]) / (envelope[i] - envelope[i - 1])
            at_pressure[k] = rho[i - 1] + w * (rho[i] - rho[i - 1])
    return at_density, at_pressure


def run(scene, packing: packings.Packing) -> dict:
    """One run: its measures, wall time (s), steps, iterations, statistics; or its failure."""
    recorder, summary, wall = timed_run(scene, packing)
    if recorder is None:
        return {**summary, "wall": wall}
    at_density, at_pressure = measures(recorder)
    stats = summary["statistics"]
    return {
        "pressures": at_density,
        "densities": at_pressure,
        "wall": wall,
        "steps": stats["steps"],
        "iterations": stats["iterations"],
        "cutbacks": stats.get("cutbacks", 0),
        "penetration": stats["max_penetration"],
        "kinetic": stats["max_kinetic_to_internal"],
        "added_mass": stats.get("added_mass_fraction", 0.0),
    }


def errors(result: dict, reference: dict) -> tuple[np.ndarray, np.ndarray]:
    """Relative pressure errors at DENSITIES and density differences at PRESSURES."""
    return (
        result["pressures"] / reference["pressures"] - 1.0,
        result["densities"] - reference["densities"],
    )


def table(title: str, rows: list[tuple[str, dict]], reference: dict) -> list[tuple]:
    """Print one knob's table; returns (label, wall, max |dP/P|, max |drho|) of each row."""
    print(f"\n{title}")
    p_head = "  ".join(f"P@{rho:.2f}%" for rho in DENSITIES)
    r_head = "  ".join(f"rho@{p:g}" for p in PRESSURES)
    print(f"{'setting':>14}  wall (s)   steps  iters  cut  pen/h    {p_head}  max%  {r_head}  max")
    points = []
    for label, result in rows:
        if "failed" in result:
            print(f"{label:>14}  {result['wall']:8.1f}  FAILED: {result['failed']}")
            continue
        de_p, de_rho = errors(result, reference)
        p_cols = "  ".join(f"{100 * e:+7.2f}" for e in de_p)
        r_cols = "  ".join(f"{e:+8.4f}" for e in de_rho)
        worst_p = float(np.nanmax(np.abs(de_p)))
        worst_rho = float(np.nanmax(np.abs(de_rho)))
        print(
            f"{label:>14}  {result['wall']:8.1f}  {result['steps']:6d}  {result['iterations']:5d}  "
            f"{result['cutbacks']:3d}  {result['penetration']:.1e}  {p_cols}  "
            f"{100 * worst_p:5.2f}  {r_cols}  {worst_rho:.4f}"
        )
        points.append((label, result["wall"], worst_p, worst_rho))
    return points


def implicit_scene(contact: dict | None = None, divisor: int = 400):
    """The tetragonal scene, implicit, largest increment h0 / divisor; ``contact``: more
    [contact] keys."""
    largest = H0 / divisor
    solver = {
        "kind": "implicit",
        "max_increment": largest,
        "initial_increment": min(H0 / 400.0, largest),
    }
    loading = {"target_density": 0.96, "punch_speed": 1.0, "unload": False}
    return cu_scene(IMPLICIT_FINENESS, loading, solver, contact=contact, rotation=ROTATION)


def explicit_scene(speed: float, solver: dict | None = None, contact: dict | None = None):
    """The random-packing scene, explicit F-bar, at punch ``speed`` mm/s; ``solver``: more
    [solver] keys, ``contact``: more [contact] keys."""
    loading = {"target_density": 0.95, "punch_speed": speed, "unload": False}
    return cu_scene(
        EXPLICIT_FINENESS,
        loading,
        {"kind": "explicit", "element": "fbar", **(solver or {})},
        contact=contact,
    )


def implicit_knobs() -> list[tuple[str, list[tuple]]]:
    """Penalty and increment tables; returns the chart panels' points."""
    packing = tetragonal()
    run(implicit_scene(divisor=40), packing)  # numba loading outside the timings
    augmented = run(implicit_scene({"augmented_lagrangian": True}), packing)
    rows = [
        (f"factor {f:g}", run(implicit_scene({"penalty_factor": f}), packing))
        for f in PENALTY_FACTORS
    ]
    rows.append(("augmented", augmented))
    penalty = table(
        f"implicit, tetragonal 16, fineness 12, rotation {ROTATION:g}, increments <= h0/400: "
        "penalty factor "
        "(errors against the augmented-Lagrangian run)",
        rows,
        augmented,
    )
    reference = run(implicit_scene(divisor=REFERENCE_DIVISOR), packing)
    rows = [(f"h0/{d}", run(implicit_scene(divisor=d), packing)) for d in INCREMENT_DIVISORS]
    rows.append((f"h0/{REFERENCE_DIVISOR}", reference))
    increments = table(
        f"implicit, tetragonal 16, fineness 12, rotation {ROTATION:g}: largest increment "
        f"(against h0/{REFERENCE_DIVISOR})",
        rows,
        reference,
    )
    return [("implicit penalty factor", penalty), ("implicit largest increment", increments)]


def unscaled_step(scene, packing: packings.Packing) -> float:
    """The explicit stable step (s, safety factor included) of the unscaled ``scene`` at the
    start."""
    model = build_model(scene, packing)
    options = ExplicitOptions(element="fbar")
    dt, _ = ExplicitSetup(model, options).time_step(model, model.mesh.nodes, options)
    return float(dt)


def mass_scaling_rows(scene_at, speed: float, packing: packings.Packing, by_speed: dict):
    """(unscaled step s, rows) of the mass-scaling table at punch ``speed`` mm/s: the unscaled
    run of ``by_speed`` and one run per MASS_FACTORS, each with a target step sqrt(f) x the
    unscaled one. ``scene_at(speed, solver)`` builds the scene."""
    dt = unscaled_step(scene_at(speed), packing)
    rows = [(f"{speed:g} mm/s x1", by_speed.get(f"{speed:g} mm/s"))]
    for factor in MASS_FACTORS:
        result = run(scene_at(speed, {"target_time_step": math.sqrt(factor) * dt}), packing)
        if "failed" not in result:
            label = f"mass x{1.0 + result['added_mass']:.0f}"
        else:
            label = f"target x{math.sqrt(factor):.3g}"
        rows.append((label, result))
    return dt, rows


def penalty_rows(scene_at, packing: packings.Packing, by_speed: dict) -> list[tuple]:
    """Rows of the explicit penalty table at KNOB_SPEED: the default factor 10 (the run of
    ``by_speed``) and one run per EXPLICIT_PENALTIES; ``scene_at(speed, contact=)``."""
    rows = [("factor 10", by_speed[f"{KNOB_SPEED:g} mm/s"])]
    for factor in EXPLICIT_PENALTIES:
        scene = scene_at(KNOB_SPEED, contact={"penalty_factor": factor})
        rows.append((f"factor {factor:g}", run(scene, packing)))
    return rows


def explicit_knobs() -> list[tuple[str, list[tuple]]]:
    """Speed, mass scaling, v_c and penalty tables; returns the chart panels' points."""
    packing = random24()
    print(f"\nrandom packing: 24 discs, rho0 = {packing.relative_density():.4f}")
    run(explicit_scene(4000.0, {"max_steps": 200}), packing)  # numba loading
    reference = run(explicit_scene(REFERENCE_SPEED), packing)
    rows = [(f"{s:g} mm/s", run(explicit_scene(s), packing)) for s in SPEEDS]
    by_speed = dict(rows)
    rows.append((f"{REFERENCE_SPEED:g} mm/s", reference))
    speed = table(
        f"explicit, random 24, fineness 6: punch speed, no mass scaling (against "
        f"{REFERENCE_SPEED:g} mm/s)",
        rows,
        reference,
    )
    dt, rows = mass_scaling_rows(explicit_scene, MASS_SPEED, packing, by_speed)
    mass = table(
        f"explicit, random 24: mass scaling at {MASS_SPEED:g} mm/s (unscaled step {dt:.3e} s; "
        f"against {REFERENCE_SPEED:g} mm/s unscaled)",
        rows,
        reference,
    )
    rows = []
    for fraction in SLIP_FRACTIONS:
        if fraction == 0.01:
            result = by_speed[f"{KNOB_SPEED:g} mm/s"]
        else:
            result = run(
                explicit_scene(KNOB_SPEED, contact={"slip_velocity": fraction * KNOB_SPEED}),
                packing,
            )
        rows.append((f"v_c {100 * fraction:g}%", result))
    slip = table(
        f"explicit, random 24: v_c as a fraction of the punch speed {KNOB_SPEED:g} mm/s "
        f"(against {REFERENCE_SPEED:g} mm/s, v_c 1%)",
        rows,
        reference,
    )
    rows = penalty_rows(explicit_scene, packing, by_speed)
    penalty = table(
        f"explicit, random 24: penalty factor at {KNOB_SPEED:g} mm/s (against "
        f"{REFERENCE_SPEED:g} mm/s, factor 10)",
        rows,
        reference,
    )
    return [
        ("explicit punch speed", speed),
        ("explicit mass scaling", mass),
        ("explicit v_c", slip),
        ("explicit penalty factor", penalty),
    ]


def lattice_scene(speed: float, solver: dict | None = None, contact: dict | None = None):
    """The tetragonal scene, explicit F-bar at fineness 12, at punch ``speed`` mm/s."""
    loading = {"target_density": 0.96, "punch_speed": speed, "unload": False}
    return cu_scene(
        IMPLICIT_FINENESS,
        loading,
        {"kind": "explicit", "element": "fbar", **(solver or {})},
        contact=contact,
        rotation=ROTATION,
    )


def lattice_knobs() -> list[tuple[str, list[tuple]]]:
    """Explicit knobs on the tetragonal compact against the implicit (quasi-static) run."""
    packing = tetragonal()
    run(lattice_scene(4000.0, {"max_steps": 200}), packing)  # numba loading
    reference = run(implicit_scene(divisor=400), packing)
    rows = [(f"{s:g} mm/s", run(lattice_scene(s), packing)) for s in LATTICE_SPEEDS]
    by_speed = dict(rows)
    speed = table(
        f"explicit, tetragonal 16, fineness 12, rotation {ROTATION:g}: punch speed, no mass "
        "scaling (against the implicit run, increments h0/400)",
        rows,
        reference,
    )
    dt, rows = mass_scaling_rows(lattice_scene, LATTICE_MASS_SPEED, packing, by_speed)
    mass = table(
        f"explicit, tetragonal 16: mass scaling at {LATTICE_MASS_SPEED:g} mm/s (unscaled step "
        f"{dt:.3e} s; against the implicit run)",
        rows,
        reference,
    )
    rows = penalty_rows(explicit_scene, packing, by_speed)
    penalty = table(
        f"explicit, tetragonal 16: penalty factor at {KNOB_SPEED:g} mm/s (against the implicit "
        "run)",
        rows,
        reference,
    )
    return [
        ("lattice explicit punch speed", speed),
        ("lattice explicit mass scaling", mass),
        ("lattice explicit penalty factor", penalty),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="knobs.png", help="chart (PNG)")
    parser.add_argument(
        "--only", choices=("implicit", "explicit", "lattice"), help="one section only"
    )
    parser.add_argument(
        "--rotation",
        type=float,
        default=0.0,
        help="[mesh] rotation of the tetragonal (implicit and lattice) runs",
    )
    args = parser.parse_args()
    global ROTATION
    ROTATION = args.rotation
    print(f"implicit runs: mesh rotation {ROTATION:g} of the boundary node spacing")
    groups = []
    if args.only in (None, "implicit"):
        groups += implicit_knobs()
    if args.only in (None, "explicit"):
        groups += explicit_knobs()
    if args.only in (None, "lattice"):
        groups += lattice_knobs()
    import charts  # matplotlib loads only for the chart

    panels, density_panels = [], []
    for title, points in groups:
        labels = [p[0] for p in points]
        walls = np.array([p[1] for p in points])
        pressure = np.array([p[2] for p in points])
        density = np.array([p[3] for p in points])
        panels.append((f"{title}: pressure", "max |P / P_ref - 1| at rho", walls, pressure, labels))
        density_panels.append(
            (f"{title}: density", "max |rho - rho_ref| at P", walls, density, labels)
        )
    charts.plot_knob_panels(panels, args.output)
    density_path = args.output.replace(".png", "_density.png")
    charts.plot_knob_panels(density_panels, density_path, target=DENSITY_TARGET)
    print(f"\ncharts written to {args.output} and {density_path}")


if __name__ == "__main__":
    main()
