"""Unit and column cells vs whole compacts (tetragonal 4 x 4, mirror-walled HCP 4 x 5): P and cost.

Run: ``python benchmarks/bench_unit_cell.py [fineness] [increments] [--explicit]
[--write-data]`` (defaults ``12 400``; HCP needs a fineness whose structured mesh has an even
number of core divisions: 8, 12, 16, 20, 24; ``--explicit`` runs only (e) and (f), explicit at
2000 mm/s, F-bar, no mass scaling). ``--write-data`` (implicit runs only) writes the column
cells' figures that ``mpfem plan`` quotes, the largest relative P difference of (d) to (a) and
of (f) to (e) (two significant digits), the wall-time ratios a / d and e / f (whole numbers),
the fineness, [mesh] rotation and wall_friction, into the "column_cell" part of
mpfem/data/plan_notes.json (atomically, with this command line, the date and the machine;
benchmarks/measured_data.py).
Implicit runs press discs of d = 2 mm with the material of cu-packings-2d (E = 120 GPa,
nu = 0.3, C = 448 MPa, n = 0.126, 8.96 g/cm^3) and a smooth die wall to rho = 0.95, without
release:

Tetragonal, P at rho = 0.80, 0.85, 0.90, 0.95:
(a) the 16-disc 4 x 4 lattice with mu = 0.2 particle-particle and particle-punch (the paper's);
(b) the same lattice with mu = 0 everywhere;
(c) its unit cell (:func:`packings.unit_cell`: one disc in a 2 x 2 mm die), mu = 0 everywhere:
    its walls and punches stand for mirror planes, which carry no shear;
(d) its column cell (:func:`packings.column_cell`: one column of 4 discs, 2 mm wide), mu = 0.2:
    it keeps the punches and their friction.
HCP, P at rho = 0.88, 0.90, 0.92, 0.95:
(e) the mirror-walled HCP (:func:`packings.hcp_mirror`, 4 rows of 5 disc areas, half discs on
    the walls, rho0 = 0.873), mu = 0.2;
(f) its column cell (4 half discs in a 1 mm wide mirror-walled die), mu = 0.2.

The meshes are not turned (``[mesh] rotation = 0``): a turned disc mesh is not mirror-symmetric, so
the compact would no longer be a mirror repetition of the cell. Every run takes punch increments of
its own initial height / ``increments`` (fixed: initial and largest increment equal), so the runs
see the same nominal strain increments and the same recorded densities. Printed: P (MPa,
interpolated in the history) of each run, the relative differences of each cell to its compact,
the wall time and increments of each run (after an untimed warm-up run of the unit cell, so numba
loading is not counted) and the cost ratios.

Running a cell of a scene yourself: write its packing with
``packings.save(packings.column_cell(packing), "cell.json")`` (or ``unit_cell``), copy the scene
(e.g. ``examples/cu_tetragonal16.toml``), point ``[packing] file`` at ``cell.json``, set
``[mesh] rotation = 0`` and, for the one-disc unit cell, ``[contact] friction = 0.0`` and
``wall_friction = 0.0`` (a column cell keeps the compact's friction; only its walls must be
smooth), and scale the length options of ``[solver]`` by the cell's height over the compact's
(a column is as high as its compact; the unit cell's ``max_increment = 0.2`` for the 8 mm
compact becomes ``0.05`` for the 2 mm cell); then ``mpfem run`` as usual. Its history's relative
density and punch pressure stand for the whole compact; forces per unit thickness (N/mm) and
energies are those of the cell (multiply by the compact's width over the cell's). Adaptive
increments grow with easy Newton convergence, so a cell, which converges more easily, takes a
different (coarser) increment sequence than the compact; on coarse meshes P(rho) depends on it
by about 1-2% at rho = 0.95 (fineness 10). For a like-for-like comparison fix the increment
(``initial_increment = max_increment``, scaled), as this benchmark does.

Measured (2 shared cores, defaults: fineness 12, h0/400): the unit cell (c) is within 1.3e-3 of
(b) and 3.5e-2 of (a) (at rho 0.95: the punch friction it cannot carry) at 1/15 of (a)'s wall
time; the column cell (d) is within 2.3e-5 of (a) at 1/5.1 of its wall time (2.28 against
11.71 s); the HCP column (f) is within 2.0e-4 of its compact (e) at 1/11.1 of its wall time (0.75
against 8.38 s). ``--explicit``: the HCP column is within 5.4e-4 of its compact (454.11 against
454.36 MPa at rho 0.95) at 1/4.9 of its wall time (32.25 against 158.59 s; 1/4.5 in another
run), in 47,707 and 47,717 steps (printed as increments): the explicit step follows the element
size, not the particle count, so only the cost per step falls, and by less than the element
count (216 against 2160), the per-step overhead of the solver's loop weighing more on the small
cell. At fineness 10 (tetragonal only) the unit cell was within 1.1e-3 of (b) and 4.8e-3 of (a)
at 1/10 to 1/12 of the wall time. Wall-time ratios vary with the machine's load: a rerun gave
a / c = 12.1, a / d = 4.2, e / f = 11.4.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from cu_scene import cu_scene

import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder

DENSITIES = {"tetragonal": (0.80, 0.85, 0.90, 0.95), "hcp": (0.88, 0.90, 0.92, 0.95)}
DIAMETER = 2.0


EXPLICIT_SPEED = 2000.0  # mm/s, --explicit (F-bar, no mass scaling)


def loading(speed: float) -> dict:
    """The [loading] table at punch ``speed`` mm/s."""
    return {"target_density": 0.95, "punch_speed": speed, "unload": False}


def press(
    packing: packings.Packing,
    friction: float,
    fineness: float,
    increments: int,
    kind: str,
    explicit: bool = False,
):
    """Punch pressures at DENSITIES[kind] (MPa), wall time (s), steps and elements of one run
    (implicit increments of h0 / ``increments``, or explicit at EXPLICIT_SPEED)."""
    increment = packing.die.height / increments
    solver = {"kind": "implicit", "initial_increment": increment, "max_increment": increment}
    if explicit:
        solver = {"kind": "explicit", "element": "fbar"}
    speed = EXPLICIT_SPEED if explicit else 1.0
    scene = cu_scene(fineness, loading(speed), solver, friction=friction)
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    rho = recorder.column("relative_density")
    pressure = np.interp(DENSITIES[kind], rho, recorder.column("punch_pressure_MPa"))
    return pressure, wall, summary["statistics"]["steps"], summary["model"]["elements"]


def report(kind: str, runs: dict, pairs: list[tuple[str, str]]) -> None:
    """Print the pressures of ``runs`` and the differences of each (cell, compact) pair."""
    names = list(runs)
    print("rho   " + "".join(f"  P_{name} (MPa)" for name in names)
          + "".join(f"  ({c} - {a})/{a}" for c, a in pairs))  # fmt: skip
    for k, rho in enumerate(DENSITIES[kind]):
        line = f"{rho:.2f}" + "".join(f"  {runs[name][0][k]:11.3f}" for name in names)
        for c, a in pairs:
            line += f"  {(runs[c][0][k] - runs[a][0][k]) / runs[a][0][k]:+12.2e}"
        print(line)
    for name, (_, wall, steps, elements) in runs.items():
        print(f"({name}) wall time {wall:7.2f} s, {steps} increments, {elements} elements")
    for c, a in pairs:
        print(f"cost ratio {a} / {c} = {runs[a][1] / runs[c][1]:.1f}")


def column_cell_values(tetragonal: dict, hcp: dict, fineness: float, increments: int) -> dict:
    """The "column_cell" figures of mpfem/data/plan_notes.json from the implicit runs
    ``tetragonal`` ({"a", "d": press() results}) and ``hcp`` ({"e", "f"}) at ``fineness`` and
    punch increments of h0 / ``increments``: {name: {"value", "unit", "how"}}."""
    scene = cu_scene(fineness, loading(1.0), {"kind": "implicit"})

    def error(cell, compact, densities):
        largest = float(np.max(np.abs(cell[0] - compact[0]) / compact[0]))
        return {"value": float(f"{largest:.2g}"), "unit": "1", "how": "largest relative "
                f"difference of the punch pressure of the column cell to its compact at rho = "
                f"{', '.join(f'{r:.2f}' for r in densities)}, two significant digits "
                f"({largest:.3e}; increments of h0 / {increments})"}  # fmt: skip

    def ratio(cell, compact):
        return {"value": float(round(compact[1] / cell[1])), "unit": "1", "how": "wall time of "
                f"the compact over its column cell, rounded to a whole number ({compact[1]:.2f} s "
                f"/ {cell[1]:.2f} s)"}  # fmt: skip

    return {
        "tetragonal_error": error(tetragonal["d"], tetragonal["a"], DENSITIES["tetragonal"]),
        "tetragonal_wall_ratio": ratio(tetragonal["d"], tetragonal["a"]),
        "hcp_error": error(hcp["f"], hcp["e"], DENSITIES["hcp"]),
        "hcp_wall_ratio": ratio(hcp["f"], hcp["e"]),
        "fineness": {"value": float(fineness), "unit": "1", "how": "[mesh] fineness of every run"},
        "rotation": {
            "value": float(scene.mesh.rotation),
            "unit": "1",
            "how": "[mesh] rotation of every run",
        },
        "wall_friction": {
            "value": float(scene.contact.wall_friction),
            "unit": "1",
            "how": "[contact] wall_friction of every run",
        },
    }


def write_column_cell(values: dict, path: str | None = None) -> None:
    """Write the "column_cell" ``values`` into mpfem/data/plan_notes.json (or ``path``)."""
    import measured_data

    path = path or measured_data.DATA_DIR / measured_data.PLAN_NOTES_FILE
    measured_data.write_plan_notes_part(
        "column_cell",
        "column cells (packings.column_cell) against their compacts, implicit, fixed "
        "increments: the 16-disc 4 x 4 tetragonal Cu compact and the mirror-walled HCP of 4 rows "
        "of 5, mu = 0.2 particle-particle and particle-punch",
        values,
        measured_data.measured_block("benchmarks/bench_unit_cell.py"),
        path,
    )
    print(f"column cell figures written to {path}")


def main() -> None:
    arguments = [a for a in sys.argv[1:] if a not in ("--explicit", "--write-data")]
    explicit = "--explicit" in sys.argv[1:]
    write_data = "--write-data" in sys.argv[1:]
    if explicit and write_data:
        raise SystemExit("--write-data writes the implicit figures; run it without --explicit")
    fineness = float(arguments[0]) if arguments else 12.0
    increments = int(arguments[1]) if len(arguments) > 1 else 400
    hcp = packings.hcp_mirror(4, 5, DIAMETER, material="Cu")
    if explicit:
        print(f"Cu, d = {DIAMETER:g} mm, fineness {fineness:g}, explicit, {EXPLICIT_SPEED:g} mm/s")
        print("HCP between mirror walls: (e) 4 rows of 5, mu = 0.2  (f) column cell, mu = 0.2")
        runs = {
            "e": press(hcp, 0.2, fineness, increments, "hcp", explicit=True),
            "f": press(packings.column_cell(hcp), 0.2, fineness, increments, "hcp", explicit=True),
        }
        report("hcp", runs, [("f", "e")])
        return
    compact = packings.tetragonal(n=16, diameter=DIAMETER, material="Cu")
    cell = packings.unit_cell(compact)
    press(cell, 0.0, fineness, increments, "tetragonal")  # warm-up: numba loading
    print(f"Cu, d = {DIAMETER:g} mm, fineness {fineness:g}, increments of h0/{increments}")
    print("tetragonal: (a) 4 x 4, mu = 0.2  (b) 4 x 4, mu = 0  (c) unit cell, mu = 0  "
          "(d) column cell, mu = 0.2")  # fmt: skip
    tetragonal = runs = {
        "a": press(compact, 0.2, fineness, increments, "tetragonal"),
        "b": press(compact, 0.0, fineness, increments, "tetragonal"),
        "c": press(cell, 0.0, fineness, increments, "tetragonal"),
        "d": press(packings.column_cell(compact), 0.2, fineness, increments, "tetragonal"),
    }
    report("tetragonal", runs, [("c", "a"), ("c", "b"), ("d", "a")])
    print("HCP between mirror walls: (e) 4 rows of 5, mu = 0.2  (f) column cell, mu = 0.2")
    runs = {
        "e": press(hcp, 0.2, fineness, increments, "hcp"),
        "f": press(packings.column_cell(hcp), 0.2, fineness, increments, "hcp"),
    }
    report("hcp", runs, [("f", "e")])
    if write_data:
        write_column_cell(column_cell_values(tetragonal, runs, fineness, increments))


if __name__ == "__main__":
    main()
