"""Disc rotation in explicit and implicit runs of the turned tetragonal compact.

Run: ``python -u benchmarks/bench_disc_rotation.py [speed] [--tangent] [--achiral]
[--write-data] [--stick-slip]`` (default 2000 mm/s; ``--achiral`` instead runs the control below;
``--tangent`` also prints, every 6th implicit increment from the 24th, the four lowest
eigenvalues of the symmetric part of the converged increment's tangent without stabilisation,
over the median of its diagonal; ``--stick-slip``: the explicit runs with the penalty stick /
slip friction law). ``--write-data`` writes the figures ``mpfem plan`` quotes into
mpfem/data/plan_notes.json (atomically, with this command line, the date and the machine;
benchmarks/measured_data.py): the largest relative difference of the explicit P (rotation
0.25) to the implicit one at rho = 0.80, 0.85, 0.90, 0.95 (two significant digits), the speed
and the fineness as its "turned_explicit" part, or with ``--achiral`` the largest over the
control's speeds, the slowest and fastest speed and its fineness as "achiral_explicit". The
shipped "turned_explicit" figure (9.37%) is bench_knobs.py's (``--only lattice``), whose runs
press to rho = 0.96; these press to 0.95, so their 0.95 row depends on the last step. Three
runs press the 16-disc 4 x 4 Cu compact of examples/cu_tetragonal16.toml (cu-packings-2d material,
mu = 0.2 particle-particle and particle-punch, smooth wall) at fineness 12 to rho = 0.95:

- implicit, increments of h0/400, meshes turned by ``rotation = 0.25`` (counter-clockwise);
- explicit (F-bar, no mass scaling) at ``speed``, the same meshes;
- explicit, meshes turned by 0.75 of a node spacing: on the circle the same nodes as a turn by
  -0.25, the mirror image of the 0.25 turn about the disc's vertical diameter (the unturned
  O-grid is mirror symmetric); inside, the core differs, being invariant under quarter turns
  only ([mesh] rotation lies in [0, 1)).

A turned mesh is chiral: its facets sit a quarter of a node spacing off the lattice axes, all
the same way round. Printed for each run: P (MPa) at rho = 0.80-0.95 in steps of 0.01, and at
snapshots every ``SNAPSHOT_TRAVEL`` of punch travel the mean and largest rotation of the discs
(degrees, counter-clockwise positive), each the angle of the least-squares rotation of the
disc's nodes about their centroid (polar part of the cross-covariance of initial and current
positions).

Measured 2026-12-13 (2 shared cores; 2000 mm/s): the explicit run turns the discs
collectively, the implicit one does not. Implicit: mean rotation within +-0.3 degrees from
rho 0.80 on, largest 0.61 (up to 1.7 in the first rearrangement, rho 0.78-0.80). Explicit,
rotation 0.25: mean +0.78 / +1.16 / +1.58 / +1.88 / +2.05 degrees at rho 0.835 / 0.841 /
0.848 / 0.854 / 0.867, largest single disc 6.1 degrees at 0.90; explicit, rotation 0.75:
mean -0.76 / -1.09 / -1.49 / -1.81 / -2.06 at the same densities, largest 7.0 at 0.895: the
sense follows the mesh's turn. The explicit punch pressure rises above the implicit one where
the rotation sets in (226.0 / 267.3 MPa against 219.7 / 247.6 at rho 0.84 / 0.85), and the
two explicit runs agree to 0.9% at rho 0.80-0.94 (these runs ended their loading with the
punch stopped within a full step, which lowered the last row's pressure; P at 0.95 is left
out here). The implicit tangent at these states (symmetric part, no stabilisation, ``--tangent``)
has positive lowest eigenvalues, 4.4e-5 to 1.2e-4 of its median diagonal from rho 0.81 to
0.94 (-3.7e-5 at 0.80, in the first rearrangement): the discs' rotation is a soft mode, which
the explicit run drifts along and the quasi-static path does not take; which of the two a
real compact follows is not settled here. This is the explicit-implicit difference of 9.4% at
2000 mm/s that bench_knobs.py charts.

Friction law (``--stick-slip``, measured 2026-12-17, ``python -u
benchmarks/bench_disc_rotation.py 2000 --stick-slip``): the explicit runs' arctan law chatters
(bench_friction_chatter.py: about half the contact points reverse their traction every step).
With the penalty stick / slip law the explicit run (rotation 0.25, 2000 mm/s, 79267 steps, 580 s)
gives 112.1 / 248.0 / 373.8 / 536.1 MPa at rho 0.80 / 0.85 / 0.90 / 0.95 against the implicit
arctan run's 112.8 / 247.6 / 373.3 / 534.7 (-0.6 / +0.2 / +0.1 / +0.3%; at most +0.9%, at rho
0.81, over the 0.01 grid), and the discs do not turn collectively: mean rotation within +-0.32
degrees from rho 0.79 to 0.95, largest single disc 1.03 degrees, as in the implicit run. The
arctan run's drift and its 9.4% go with the chattering friction.

Control (``--achiral``): the compact's column cell (packings.column_cell: 4 discs between
smooth walls, exact for unturned meshes by mirror symmetry) at fineness 10, unturned: a mesh
with the square's mirror symmetry, which cannot turn the discs one way rather than the other.
Explicit (F-bar) at 4000 / 2000 / 1000 mm/s against the implicit run (h0/400), P at rho 0.80 /
0.85 / 0.90 / 0.95: -1.1 / -0.5 / +0.0 / +1.0%, -0.3 / +0.0 / -0.3 / +0.7%, -0.0 / -0.0 /
-0.4 / +0.6%: the explicit solver reaches the quasi-static limit, within 1.1% and closer as the
punch slows, where the turned compact stays 9.4% off at 2000 mm/s (32.2 / 71.8 / 131.5 s
against 1.8 s implicit).
"""

from __future__ import annotations

import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from cu_scene import cu_scene

import packings
from mpfem.assembly import assemble_matrix
from mpfem.compaction import build_model, implicit, run_compaction
from mpfem.compaction.die_contact import evaluate_contacts
from mpfem.element import fbar_quad_forces
from mpfem.results import MemoryRecorder

GRID = np.round(np.arange(0.80, 0.951, 0.01), 2)
SNAPSHOT_TRAVEL = 0.04  # mm of punch travel between rotation snapshots
ACHIRAL_DENSITIES = (0.80, 0.85, 0.90, 0.95)
ACHIRAL_FINENESS = 10
TURNED_DENSITIES = (0.80, 0.85, 0.90, 0.95)  # the densities of the written turned figure
FINENESS = 12
# friction law of the explicit runs (--stick-slip: the penalty stick / slip law; the implicit run
# keeps the arctan law, on which the stick / slip law's Newton iteration stalls here)
EXPLICIT_LAW = "arctan"


def loading(speed: float) -> dict:
    """The [loading] table at punch ``speed`` mm/s."""
    return {"target_density": 0.95, "punch_speed": speed, "unload": False}


def disc_rotations(mesh, nodes: np.ndarray) -> np.ndarray:
    """Least-squares rotation of every disc's nodes from the initial mesh, degrees (n_bodies,)."""
    angles = np.empty(mesh.n_bodies)
    for body in range(mesh.n_bodies):
        ids = mesh.body_nodes(body)
        before = mesh.nodes[ids] - mesh.nodes[ids].mean(axis=0)
        after = nodes[ids] - nodes[ids].mean(axis=0)
        h = before.T @ after
        angles[body] = np.degrees(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
    return angles


def lowest_eigenvalues(model, inc, nodes_n, quad_state, states, height, dt, pattern, options):
    """Four lowest eigenvalues of sym(K) / median |diag K| at a converged increment, K the
    tangent of the increment without stabilisation (elements and contacts)."""
    n = model.mesh.n_nodes
    quad = fbar_quad_forces(
        inc.nodes, nodes_n, model.mesh.elements, model.params, quad_state, dt, True, options.fbar
    )
    contacts = evaluate_contacts(model, inc.nodes, nodes_n, height, states, dt, True)
    k = assemble_matrix(pattern, quad.stiffness) + sp.csr_matrix(
        (contacts.values, (contacts.rows, contacts.cols)), shape=(2 * n, 2 * n)
    )
    symmetric = (0.5 * (k + k.T)).tocsc()
    values = spla.eigsh(symmetric, k=4, sigma=-1.0, which="LM", return_eigenvectors=False)
    return np.sort(values) / np.median(np.abs(symmetric.diagonal()))


def instrument_tangent() -> None:
    """Wrap the implicit increment so that every 6th from the 24th prints its lowest
    eigenvalues (instrumentation of this benchmark only)."""
    solve = implicit.solve_increment

    def wrapped(
        model, nodes_n, quad_state, states, height, dt, start, stab, pattern, options, step
    ):
        inc = solve(
            model, nodes_n, quad_state, states, height, dt, start, stab, pattern, options, step
        )
        if step >= 24 and step % 6 == 0:
            values = lowest_eigenvalues(
                model, inc, nodes_n, quad_state, states, height, dt, pattern, options
            )
            rho = model.solid_area / (model.width * height)
            print(f"  increment {step}, rho {rho:.3f}: lowest eigenvalues of sym(K) / median "
                  "diagonal " + " ".join(f"{v:.2e}" for v in values))  # fmt: skip
        return inc

    implicit.solve_increment = wrapped


def run(kind: str, rotation: float, speed: float) -> np.ndarray:
    """One run: prints its pressures on GRID and the disc rotations at its snapshots; returns
    the pressures on GRID (MPa)."""
    packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
    increment = packing.die.height / 400.0
    if kind == "implicit":
        solver = {"kind": "implicit", "initial_increment": increment, "max_increment": increment}
        every = max(1, round(SNAPSHOT_TRAVEL / increment))
        output, speed = {"record_every": 1, "fields_every": every}, 1.0
    else:
        solver = {"kind": "explicit", "element": "fbar"}
        output = {"record_every": 1, "fields_every": 10}  # explicit rows every 100 steps
    law = EXPLICIT_LAW if kind == "explicit" else "arctan"
    scene = cu_scene(
        FINENESS, loading(speed), solver, output, rotation=rotation, contact={"friction_law": law}
    )
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    rho, pressure = recorder.column("relative_density"), recorder.column("punch_pressure_MPa")
    steps = recorder.column("step")
    print(
        f"{kind}, rotation {rotation:g}, {speed:g} mm/s, {law} friction: "
        f"{summary['statistics']['steps']} steps, {wall:.1f} s"
    )
    on_grid = np.interp(GRID, rho, pressure)
    print("  P (MPa): " + " ".join(f"{r:.2f}:{p:.1f}" for r, p in zip(GRID, on_grid, strict=True)))
    mesh = build_model(scene, packing).mesh
    travel, last = recorder.column("punch_displacement_mm"), -np.inf
    for snapshot in recorder.snapshots:
        k = min(int(np.searchsorted(steps, snapshot.step)), len(rho) - 1)
        if travel[k] - last < SNAPSHOT_TRAVEL * 0.999 and snapshot is not recorder.snapshots[-1]:
            continue
        last = travel[k]
        angles = disc_rotations(mesh, snapshot.nodes)
        print(
            f"  rho {rho[k]:.3f}: disc rotation mean {angles.mean():+.2f}, largest "
            f"{np.abs(angles).max():.2f} degrees"
        )
    return on_grid


def achiral_control() -> dict[float, np.ndarray]:
    """Explicit at 4000, 2000, 1000 mm/s against implicit on the unturned column cell; returns
    {speed: relative P difference to the implicit run at ACHIRAL_DENSITIES}."""
    column = packings.column_cell(packings.tetragonal(n=16, diameter=2.0, material="Cu"))
    increment = column.die.height / 400.0
    densities = ACHIRAL_DENSITIES
    reference, differences = None, {}
    for speed in (None, 4000.0, 2000.0, 1000.0):
        if speed is None:
            solver = {
                "kind": "implicit",
                "initial_increment": increment,
                "max_increment": increment,
            }
        else:
            solver = {"kind": "explicit", "element": "fbar"}
        table = loading(1.0 if speed is None else speed)
        scene = cu_scene(
            ACHIRAL_FINENESS, table, solver, {"record_every": 1, "fields_every": 1000000}
        )
        recorder = MemoryRecorder()
        start = time.perf_counter()
        run_compaction(scene, column, recorder, progress=None)
        rho, pressure = recorder.column("relative_density"), recorder.column("punch_pressure_MPa")
        values = np.interp(densities, rho, pressure)
        name = "implicit h0/400" if speed is None else f"explicit {speed:g} mm/s"
        line = f"{name:>20}: P " + " / ".join(f"{v:.1f}" for v in values) + " MPa"
        if reference is None:
            reference = values
        else:
            differences[speed] = values / reference - 1.0
            line += (
                ", against implicit "
                + " / ".join(
                    f"{100 * (v / r - 1):+.1f}" for v, r in zip(values, reference, strict=True)
                )
                + "%"
            )
        print(line + f" ({time.perf_counter() - start:.1f} s)")
    return differences


def _largest(differences: np.ndarray) -> tuple[float, str]:
    """The largest |relative difference| to two significant digits, and it to four."""
    largest = float(np.max(np.abs(differences)))
    return float(f"{largest:.2g}"), f"{largest:.4f}"


def turned_values(implicit_p: np.ndarray, explicit_p: np.ndarray, speed: float) -> dict:
    """The "turned_explicit" figures of mpfem/data/plan_notes.json from the implicit and the
    explicit (rotation 0.25) pressures on GRID (MPa) at punch ``speed`` (mm/s)."""
    pick = [int(np.argmin(np.abs(GRID - r))) for r in TURNED_DENSITIES]
    value, exact = _largest(explicit_p[pick] / implicit_p[pick] - 1.0)
    rhos = ", ".join(f"{r:.2f}" for r in TURNED_DENSITIES)
    return {
        "error": {"value": value, "unit": "1", "how": "largest relative difference of the "
                  f"explicit punch pressure to the implicit one at rho = {rhos} ({exact}), "
                  "two significant digits"},
        "punch_speed": {"value": float(speed), "unit": "mm/s", "how": "explicit punch speed"},
        "fineness": {"value": float(FINENESS), "unit": "1", "how": "[mesh] fineness of both runs"},
    }  # fmt: skip


def achiral_values(differences: dict[float, np.ndarray]) -> dict:
    """The "achiral_explicit" figures of mpfem/data/plan_notes.json from the control's relative
    P differences ({speed mm/s: at ACHIRAL_DENSITIES})."""
    value, exact = _largest(np.concatenate(list(differences.values())))
    return {
        "error": {"value": value, "unit": "1", "how": "largest relative difference of the "
                  "explicit punch pressure to the implicit one at rho = "
                  f"{', '.join(f'{r:.2f}' for r in ACHIRAL_DENSITIES)} over the speeds "
                  f"{' / '.join(f'{v:g}' for v in differences)} mm/s ({exact}), two significant "
                  "digits"},
        "slowest_speed": {"value": float(min(differences)), "unit": "mm/s",
                          "how": "the slowest explicit punch speed"},
        "fastest_speed": {"value": float(max(differences)), "unit": "mm/s",
                          "how": "the fastest explicit punch speed"},
        "fineness": {"value": float(ACHIRAL_FINENESS), "unit": "1",
                     "how": "[mesh] fineness of every run"},
    }  # fmt: skip


DESCRIPTIONS = {
    "turned_explicit": "explicit runs (F-bar, no mass scaling) of the 16-disc 4 x 4 tetragonal "
    "Cu compact on turned meshes ([mesh] rotation 0.25) against the implicit run (increments "
    "of h0 / 400) on the same meshes, mu = 0.2 particle-particle and particle-punch, smooth "
    "wall, arctan friction law",
    "achiral_explicit": "explicit runs (F-bar, no mass scaling) of the column cell of the "
    "16-disc tetragonal Cu compact (4 discs between smooth walls) on unturned, mirror-symmetric "
    "meshes against the implicit run (increments of h0 / 400), mu = 0.2",
}


def write_part(part: str, values: dict, path: str | None = None) -> None:
    """Write ``values`` as the ``part`` ("turned_explicit" or "achiral_explicit") of
    mpfem/data/plan_notes.json (or ``path``)."""
    import measured_data

    path = path or measured_data.DATA_DIR / measured_data.PLAN_NOTES_FILE
    measured_data.write_plan_notes_part(
        part,
        DESCRIPTIONS[part],
        values,
        measured_data.measured_block("benchmarks/bench_disc_rotation.py"),
        path,
    )
    print(f"{part} figures written to {path}")


def main() -> None:
    write_data = "--write-data" in sys.argv[1:]
    if "--achiral" in sys.argv[1:]:
        print("column cell of the 4 x 4 tetragonal Cu compact, fineness 10, unturned, mu = 0.2")
        differences = achiral_control()
        if write_data:
            write_part("achiral_explicit", achiral_values(differences))
        return
    flags = ("--tangent", "--achiral", "--write-data", "--stick-slip")
    arguments = [a for a in sys.argv[1:] if a not in flags]
    if "--stick-slip" in sys.argv[1:]:
        if write_data:
            raise SystemExit("--write-data records the arctan runs; drop --stick-slip")
        global EXPLICIT_LAW
        EXPLICIT_LAW = "stick_slip"
    speed = float(arguments[0]) if arguments else 2000.0
    if "--tangent" in sys.argv[1:]:
        instrument_tangent()
    implicit_p = run("implicit", 0.25, speed)
    explicit_p = run("explicit", 0.25, speed)
    run("explicit", 0.75, speed)
    if write_data:
        write_part("turned_explicit", turned_values(implicit_p, explicit_p, speed))


if __name__ == "__main__":
    main()
