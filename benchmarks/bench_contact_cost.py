"""Cost of the smooth contact against the faceted one, per contact evaluation and per run.

Run: ``python -u benchmarks/bench_contact_cost.py [fineness ...] [--repeats R]`` (default
fineness 12 and 24, R = 20).

The 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml (benchmarks/cu_scene.py:
mu = 0.2 between particles and on the punches, smooth wall, meshes turned by a quarter node
spacing) is pressed by the implicit solver to rho = 0.90 (increments of at most h0 / 400 =
0.02 mm) once with ``[contact] surface = "smooth"`` and once with ``"faceted"``. For each, at
the last two recorded configurations (x_n, x of the last increment) it times, best of R calls:

- ``contact + tangent``: :func:`mpfem.compaction.die_contact.evaluate_contacts` with the
  tangent (search, forces and COO tangent of particles, walls and punches: what one implicit
  Newton iteration spends on contact);
- ``contact forces``: the same without the tangent (what one explicit step spends);
- ``element + tangent``: the F-bar internal force and tangent of all elements, for scale (the
  other half of an implicit iteration, before the linear solve).

It prints these per-call times, the ratio smooth / faceted of each, the number of active
contact points, and each run's whole wall time and increments. Then the cost of whole steps:
the wall time per implicit increment of those runs (everything: contact, elements, linear
solves, cutbacks), and the wall time per explicit step of the same compact pressed at 1000
mm/s (one-point elements, no mass scaling) for EXPLICIT_STEPS steps from the start, best of
two runs per surface, with their ratios smooth / faceted.

Measured 2026-12-17 at fineness 12 (``python -u benchmarks/bench_contact_cost.py 12``; 2
shared cores, another run on the second core): contact forces 1.23 ms faceted, 1.98 ms smooth
(1.62 x); with the tangent 3.27 ms against 10.50 ms (3.21 x); contact and element tangents of
one Newton iteration 1.69 x. Whole steps: an implicit increment 1.754 s faceted, 0.967 s smooth
(0.55 x; the runs took 70 and 51 increments to rho 0.90, cutbacks counted in the time, not in
the increments), an explicit step 6.99 ms against 8.11 ms (1.16 x).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from bench_contact_search import best_time
from cu_scene import cu_scene

import packings
from mpfem.compaction import build_model, run_compaction
from mpfem.compaction.die_contact import evaluate_contacts
from mpfem.contact import ContactState
from mpfem.element import QuadState, fbar_quad_forces
from mpfem.results import MemoryRecorder

TARGET = 0.90
ROTATION = 0.25
EXPLICIT_STEPS = 2000


def measure(fineness: float, surface: str, repeats: int) -> dict:
    """Per-call times (s) and run figures of one surface at one fineness."""
    packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
    increment = packing.die.height / 400.0
    solver = {"kind": "implicit", "initial_increment": increment, "max_increment": increment}
    scene = cu_scene(
        fineness,
        {"target_density": TARGET, "punch_speed": 1.0, "unload": False},
        solver,
        {"record_every": 1, "fields_every": 1},
        rotation=ROTATION,
        contact={"surface": surface},
    )
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    model = build_model(scene, packing)
    before, last = recorder.snapshots[-2], recorder.snapshots[-1]
    height = float(recorder.column("cavity_height_mm")[-1])
    states = ContactState.initial(model.boundary.n_slaves, len(model.plane_names))
    dt = 1e-2

    def contact(tangent: bool):
        return evaluate_contacts(model, last.nodes, before.nodes, height, states, dt, tangent)

    quad_state = QuadState.initial(len(model.mesh.elements))

    def elements():
        return fbar_quad_forces(
            last.nodes, before.nodes, model.mesh.elements, model.params, quad_state, dt, True
        )

    contact(True)
    elements()
    evaluation = contact(False).result
    return {
        "tangent": best_time(lambda: contact(True), repeats),
        "forces": best_time(lambda: contact(False), repeats),
        "elements": best_time(elements, repeats),
        "body_points": int(np.count_nonzero(evaluation.body_pressure > 0.0)),
        "plane_points": int(np.count_nonzero(evaluation.plane_pressure > 0.0)),
        "wall": wall,
        "steps": int(summary["statistics"]["steps"]),
    }


def explicit_step(fineness: float, surface: str) -> float:
    """Wall time per explicit step (s), best of two runs of EXPLICIT_STEPS steps from the start
    (the first run also compiles nothing new: the kernels are cached by then)."""
    best = np.inf
    for _ in range(2):
        scene = cu_scene(
            fineness,
            {"target_density": 0.96, "punch_speed": 1000.0, "unload": False},
            {"kind": "explicit", "max_steps": EXPLICIT_STEPS},
            {"record_every": 100 * EXPLICIT_STEPS, "fields_every": 100 * EXPLICIT_STEPS},
            rotation=ROTATION,
            contact={"surface": surface},
        )
        packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
        start = time.perf_counter()
        summary = run_compaction(scene, packing, MemoryRecorder(), progress=None)
        best = min(best, (time.perf_counter() - start) / summary["statistics"]["steps"])
    return best


def main(argv: list[str]) -> None:
    """Print the table for the finenesses on the command line."""
    repeats = 20
    if "--repeats" in argv:
        k = argv.index("--repeats")
        repeats = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    finenesses = [float(a) for a in argv] or [12.0, 24.0]
    print(
        f"16-disc tetragonal Cu, rotation {ROTATION}, implicit to rho {TARGET}; best of "
        f"{repeats} calls at the last increment"
    )
    header = (
        f"{'fineness':>8} {'surface':>8} {'contact+K ms':>12} {'forces ms':>10} "
        f"{'elements+K ms':>13} {'points':>12} {'run s':>7} {'incr':>5}"
    )
    print(header)
    for fineness in finenesses:
        rows = {s: measure(fineness, s, repeats) for s in ("faceted", "smooth")}
        for surface, r in rows.items():
            points = f"{r['body_points']}+{r['plane_points']}"
            print(
                f"{fineness:8g} {surface:>8} {1e3 * r['tangent']:12.2f} {1e3 * r['forces']:10.2f} "
                f"{1e3 * r['elements']:13.2f} {points:>12} {r['wall']:7.1f} {r['steps']:5d}"
            )
        ratio = {k: rows["smooth"][k] / rows["faceted"][k] for k in ("tangent", "forces", "wall")}
        step_old = rows["faceted"]["tangent"] + rows["faceted"]["elements"]
        step_new = rows["smooth"]["tangent"] + rows["smooth"]["elements"]
        print(
            f"{'':8} {'ratio':>8} {ratio['tangent']:12.2f} {ratio['forces']:10.2f} "
            f"{'':13} {'':12} {ratio['wall']:7.2f}   (contact+K + elements+K per iteration: "
            f"{step_new / step_old:.2f})"
        )
        per_increment = {s: r["wall"] / r["steps"] for s, r in rows.items()}
        per_step = {s: explicit_step(fineness, s) for s in rows}
        print(
            f"{'':8} whole steps: implicit increment {per_increment['faceted']:.3f} s faceted, "
            f"{per_increment['smooth']:.3f} s smooth "
            f"({per_increment['smooth'] / per_increment['faceted']:.2f} x); explicit step "
            f"{1e3 * per_step['faceted']:.2f} ms faceted, {1e3 * per_step['smooth']:.2f} ms "
            f"smooth ({per_step['smooth'] / per_step['faceted']:.2f} x)"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
