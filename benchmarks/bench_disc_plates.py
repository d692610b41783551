"""A single disc between two rigid plates: elastic against 2D Hertz, elastoplastic to half height.

What: one disc of diameter 2 mm (radius R = 1 mm) in a die 4 mm wide and 2 mm high (the disc
touches both punches at the start and never reaches the side walls: the wall force is printed
and stays 0), pressed by the top punch with the bottom punch fixed, implicit, per mm thickness. Mesh
rotation 0 (default: a boundary node on the load axis at the top and the bottom) or 0.5
(``--rotation 0.5``: a segment's middle there): both mirror-symmetric about the load axis, so
the frictionless disc has no torque. At other rotations a frictionless disc turns (column
``turn``, in node spacings; only the pseudo-viscous stabilisation resists it) until it sits in
an orientation of lower energy (fineness 24, smooth: from 0.125 to 0, from 0.25 and 0.375 to
about 0.5; faceted: to 0.5, a facet flat on each plate), so these two forces are what other
rotations give too there.

(a) ``elastic``: E = 120 GPa, nu = 0.3, yield stress 1e6 MPa (never reached), frictionless
plates, punch travel D = 0.5% of the diameter (0.01 mm) in four increments. The force F
(N/mm, the mean of the top and bottom punch reactions: they differ by the stabilisation's
share, < 0.1%) against the 2D Hertz force of the same D, solved from

    D = (2 F / (pi E*)) (2 ln(4 R / a) - 1),   a = sqrt(4 F R / (pi E*)),   E* = E / (1 - nu^2),

D the approach of the two plates (the change of the disc's diameter between the two contact
centres; each plate approaches the disc centre by D / 2). Derivation (linear, a << R): along
the loaded diameter the stress is the Hertz half-plane field of each contact, sigma_y =
-p0 a / sqrt(a^2 + z^2), plus the uniform biaxial tension F / (pi R) that makes the disc's
rim traction-free (the point-load disc solution); integrating eps_y = (sigma_y -
nu / (1 - nu) sigma_x) / E* over the diameter 2 R, the sigma_x terms integrate to zero (the
half disc's horizontal equilibrium) and what remains is 2 p0 a asinh(2 R / a) / E* - 2 F /
(pi E*) = (2 F / (pi E*)) (2 ln(4 R / a) - 1) + O(a^2 / R^2). This is Johnson's (Contact
Mechanics, sec. 5.6) compression of a cylinder between two plates. The contact half-width
a_FE is measured from the pressures on the bottom punch by their second moment, a = 2 sqrt(<
(x - x0)^2 >) with weights p dL (exact for the Hertz ellipse p = p0 sqrt(1 - x^2 / a^2)),
against the Hertz a of the FE force; ``pts`` is the number of contact points (Gauss points
of the smooth surface, nodes of the faceted one) carrying pressure. With fewer than about 6
points (fineness below 96 here) a_FE says only where those points sit; above, the penalty's
smearing at the patch edges makes it a few percent wide.

(b) ``plastic``: the cu-packings-2d copper (power law C = 448 MPa, n = 0.126, E = 120 GPa,
nu = 0.3), plates with the paper's mu = 0.2 (arctan Coulomb, slip velocity 1% of the punch
speed) unless ``--friction`` says otherwise, flattened to half its height (punch travel R =
1 mm) in increments of at most 0.02 mm. The top punch force per mm thickness at cavity heights
0.9, 0.8, 0.7, 0.6, 0.5 of the diameter (linear interpolation between increments), and each
run's difference to the finest smooth run (the reference; the difference of the two finest
smooth runs shows how converged it is).

Both parts run the contact surface "smooth" (Gauss points on the disc's Catmull-Rom curve
against the plane) and "faceted" (the boundary nodes against the plane).

Measured (tests/test_disc_plates.py keeps the numbers it checks): (a) smooth, penalty factor
10, fineness 24 (boundary segments h = 131 um, Hertz a = 51 um): -11.7% (rotation 0) and +6.7%
(0.5); faceted -11.0% and -23.9%. The penalty's compliance, a penetration of about p0 h / (10
E*) per contact, is about h / (39 a) of the approach (``--augmented`` removes it: smooth -7.3%
and +12.5% at 24, -2.5% and +0.4% at 48, +0.05% and -1.9% at 96); what remains at 24 is the
patch (2 a = 100 um) narrower than one segment, so the force depends on where the patch sits
on the cubic segments. (b) the force rises in steps of up to 10% per 5 um of travel at
fineness 24 (smooth and faceted alike) as the contact edge passes each boundary node; the work
to half height converges smoothly (-3.4, -1.3, -0.7% at fineness 12, 24, 32 against 48).
On gmsh meshes (``--kind gmsh``, 2026-12-17; a boundary node every element size, 38 at fineness
12, 76 at 24) the elastic force is -1.4% (smooth) and -54.1% (faceted) at 12, -11.3% and -17.5%
at 24, -9.2% and -15.3% at 24 with ``--augmented``, -3.5% and -2.3% at 32 augmented: as on the
structured meshes, below fineness 32 the force depends on where the patch (2 a = 100 um) falls
among the boundary nodes.

Command::

    python benchmarks/bench_disc_plates.py elastic [--fineness 12 16 24 32 48] [--augmented]
        [--rotation 0] [--kind structured|gmsh]
    python benchmarks/bench_disc_plates.py plastic [--fineness 8 12 16 24 32] [--friction 0.2]
        [--rotation 0] [--kind structured|gmsh]

(from the repository root with the package importable, e.g. ``PYTHONPATH=.``; ``--augmented``:
augmented Lagrangian normal contact, penetration below 1e-3 element sizes, which removes the
penalty's compliance).

Printout (one row per fineness and surface): elastic: the boundary segment length h, F_FE,
F_FE / F_Hertz - 1, a_FE, a_Hertz(F_FE), contact points, largest penetration / element size,
wall force, turn, wall time; plastic: the force at each height, the punch work W to half
height, wall force, wall time, then a table of the differences to the reference.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.optimize import brentq

import packings
from mpfem.compaction.die_contact import evaluate_contacts
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.model import build_model
from mpfem.compaction.run import run_model
from mpfem.contact import tributary_lengths
from mpfem.results import MemoryRecorder
from mpfem.scene import build_scene, paper_material

RADIUS = 1.0  # mm
DIE_WIDTH = 4.0  # mm: the disc flattened to half height is about 3 mm wide
BOTTOM_PUNCH = 2  # index of the bottom punch among the die planes (DIE_PLANE_NAMES)
ELASTIC = {
    "law": "linear",
    "E": 120000.0,
    "nu": 0.3,
    "sigma_y": 1.0e6,
    "H": 0.0,
    "density": 8.96,
}
COPPER = paper_material("cu-packings-2d", "Cu", label="disc")
ELASTIC_APPROACH = 0.005 * 2 * RADIUS  # mm: 0.5% of the diameter
ELASTIC_INCREMENT = ELASTIC_APPROACH / 4
HEIGHTS = (0.9, 0.8, 0.7, 0.6, 0.5)  # fractions of the diameter
PLASTIC_INCREMENT = 0.02  # mm


def hertz_force(approach: float, radius: float, e_star: float) -> float:
    """2D Hertz force per unit thickness (N/mm) of a disc of ``radius`` (mm) between two rigid
    plates whose approach is ``approach`` (mm; the change of the diameter), plane-strain
    modulus ``e_star`` (MPa): the root of D = (2 F / (pi E*)) (2 ln(4 R / a) - 1)."""

    def excess(force: float) -> float:
        a = hertz_half_width(force, radius, e_star)
        return 2 * force / (math.pi * e_star) * (2 * math.log(4 * radius / a) - 1) - approach

    return brentq(excess, 1e-12 * e_star * radius, e_star * radius, xtol=1e-14, rtol=1e-14)


def hertz_half_width(force: float, radius: float, e_star: float) -> float:
    """Hertz contact half-width a = sqrt(4 F R / (pi E*)), mm (F N/mm, R mm, E* MPa)."""
    return math.sqrt(4 * force * radius / (math.pi * e_star))


def disc_packing(material: str) -> packings.Packing:
    """One disc of radius R touching both punches of a die DIE_WIDTH wide and 2 R high."""
    die = packings.Die(width=DIE_WIDTH, height=2 * RADIUS)
    return packings.Packing(
        die, [[0.5 * DIE_WIDTH, RADIUS]], [RADIUS], [material], {"generator": "bench_disc_plates"}
    ).validate()


def press_disc(
    fineness: float,
    surface: str,
    material: dict | object,
    friction: float,
    travel: float,
    increment: float,
    augmented: bool = False,
    rotation: float = 0.0,
    kind: str = "structured",
):
    """Press the disc (mesh ``fineness``, ``rotation`` and ``kind``, contact ``surface``, plate
    ``friction``) by ``travel`` (mm) in increments of at most ``increment`` (mm); returns
    (history rows, model, final state, wall time s)."""
    scene = build_scene(
        "unused.json",
        {"disc": material},
        contact={
            "friction": friction,
            "wall_friction": 0.0,
            "surface": surface,
            "augmented_lagrangian": augmented,
        },
        mesh={"fineness": fineness, "rotation": rotation, "kind": kind},
        loading={"punch_displacement": travel, "punch_speed": 1.0, "unload": False},
        solver={"kind": "implicit", "initial_increment": increment, "max_increment": increment},
        output={"record_every": 1, "fields_every": 100000},
    )
    model = build_model(scene, disc_packing("disc"))
    program = LoadingProgram.from_scene(
        scene, model.initial_height, model.solid_area, model.width, model.nominal_speed
    )
    recorder = MemoryRecorder()
    start = time.perf_counter()
    state, status, _ = run_model(model, program, scene.solver.options, recorder, fields_every=10**6)
    wall = time.perf_counter() - start
    if status != "completed":
        raise RuntimeError(f"fineness {fineness} {surface}: run ended {status}")
    return recorder.rows, model, state, wall


def contact_half_width(model, state, surface: str) -> tuple[float, int]:
    """Half-width (mm) of the pressure on the bottom punch from its second moment, a = 2 sqrt(
    <(x - x0)^2>) with weights p dL, and the number of contact points carrying pressure (NaN and
    0 without contact)."""
    height = model.initial_height - state.travel
    contacts = evaluate_contacts(
        model, state.nodes, state.nodes, height, state.contacts, 1.0, False
    )
    pressure = contacts.result.plane_pressure[:, BOTTOM_PUNCH]
    boundary = model.boundary
    if surface == "smooth":
        from mpfem.contact.smooth import GAUSS_POINTS, GAUSS_WEIGHTS, slave_point

        segments, points = np.nonzero(pressure > 0.0)
        x = np.empty(segments.size)
        weight = np.empty(segments.size)
        for k, (i, g) in enumerate(zip(segments, points, strict=True)):
            px, _, speed = slave_point(
                state.nodes,
                boundary.segments,
                boundary.segment_previous,
                boundary.segment_next,
                boundary.phantom,
                i,
                GAUSS_POINTS[g],
            )
            x[k] = px
            weight[k] = pressure[i, g] * GAUSS_WEIGHTS[g] * speed
    else:
        nodal = pressure[:, 0] if pressure.ndim == 2 else pressure
        active = np.flatnonzero(nodal > 0.0)
        x = state.nodes[boundary.slave_nodes[active], 0]
        weight = nodal[active] * tributary_lengths(boundary, state.nodes)[active]
    if x.size == 0:
        return math.nan, 0
    centre = np.sum(weight * x) / weight.sum()
    return 2 * math.sqrt(np.sum(weight * (x - centre) ** 2) / weight.sum()), int(x.size)


def segment_length(model) -> float:
    """Mean boundary segment length of the disc mesh, mm."""
    segments = model.boundary.segments
    nodes = model.mesh.nodes
    return float(np.linalg.norm(nodes[segments[:, 1]] - nodes[segments[:, 0]], axis=1).mean())


def disc_turn(model, state) -> float:
    """Rigid turn of the disc's boundary about its centroid, in boundary node spacings
    (counter-clockwise positive)."""
    boundary = model.boundary.slave_nodes
    before = model.mesh.nodes[boundary] - model.mesh.nodes[boundary].mean(axis=0)
    after = state.nodes[boundary] - state.nodes[boundary].mean(axis=0)
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    angle = np.mean(np.arctan2(cross, np.sum(before * after, axis=1)))
    return float(angle / (2 * np.pi / boundary.size))


def elastic(
    finenesses: list[float], augmented: bool, rotation: float, kind: str = "structured"
) -> None:
    """Part (a): print the elastic disc's force and half-width against Hertz."""
    e_star = ELASTIC["E"] / (1 - ELASTIC["nu"] ** 2)
    f_hertz = hertz_force(ELASTIC_APPROACH, RADIUS, e_star)
    print(
        f"elastic disc R = {RADIUS} mm between rigid frictionless plates, approach D = "
        f"{ELASTIC_APPROACH} mm, E* = {e_star:.1f} MPa, {kind} mesh, rotation {rotation:g}, "
        f"augmented Lagrangian {augmented}: "
        f"F_Hertz = {f_hertz:.3f} N/mm, a_Hertz = "
        f"{hertz_half_width(f_hertz, RADIUS, e_star) * 1e3:.2f} um"
    )
    print(
        f"{'fine':>5} {'h um':>5} {'surface':>8} {'F N/mm':>9} {'F/F_H-1':>8} {'a um':>7} "
        f"{'a_H(F) um':>9} {'a/a_H-1':>8} {'pts':>4} {'pen/h':>8} {'wall N':>7} {'turn':>6} "
        f"{'s':>6}"
    )
    for fineness in finenesses:
        for surface in ("smooth", "faceted"):
            rows, model, state, wall = press_disc(
                fineness,
                surface,
                ELASTIC,
                0.0,
                ELASTIC_APPROACH,
                ELASTIC_INCREMENT,
                augmented,
                rotation,
                kind,
            )
            last = rows[-1]
            force = 0.5 * (last["punch_pressure_MPa"] + last["bottom_pressure_MPa"]) * DIE_WIDTH
            a_fe, points = contact_half_width(model, state, surface)
            a_h = hertz_half_width(force, RADIUS, e_star)
            wall_force = max(abs(row["wall_force_N_per_mm"]) for row in rows)
            print(
                f"{fineness:5g} {segment_length(model) * 1e3:5.0f} {surface:>8} {force:9.3f} "
                f"{force / f_hertz - 1:+8.2%} {a_fe * 1e3:7.2f} {a_h * 1e3:9.2f} "
                f"{a_fe / a_h - 1:+8.2%} {points:4d} {last['max_penetration']:8.2e} "
                f"{wall_force:7.1e} {disc_turn(model, state):+6.3f} {wall:6.1f}",
                flush=True,
            )


def plastic(
    finenesses: list[float], friction: float, rotation: float, kind: str = "structured"
) -> None:
    """Part (b): print the plate force at HEIGHTS, the punch work to half height and the
    differences of each to the finest smooth run."""
    print(
        f"elastoplastic Cu disc (cu-packings-2d) R = {RADIUS} mm flattened to half its height, "
        f"plate friction mu = {friction}, {kind} mesh, rotation {rotation:g}; top punch force "
        "N/mm at cavity height / diameter, punch work W to half height N mm/mm:"
    )
    print(
        f"{'fine':>5} {'surface':>8} "
        + " ".join(f"{h:>8g}" for h in HEIGHTS)
        + f" {'W':>8} {'wall N':>7} {'s':>6}"
    )
    results = {}
    for fineness in finenesses:
        for surface in ("smooth", "faceted"):
            rows, _, _, wall = press_disc(
                fineness, surface, COPPER, friction, RADIUS, PLASTIC_INCREMENT, rotation=rotation,
                kind=kind,
            )  # fmt: skip
            height = np.array([row["cavity_height_mm"] for row in rows])
            travel = np.array([row["punch_displacement_mm"] for row in rows])
            top = np.array([row["punch_pressure_MPa"] for row in rows]) * DIE_WIDTH
            wall_force = max(abs(row["wall_force_N_per_mm"]) for row in rows)
            at = np.interp(np.array(HEIGHTS) * 2 * RADIUS, height[::-1], top[::-1])
            work = float(np.sum(0.5 * (top[1:] + top[:-1]) * np.diff(travel)))
            results[fineness, surface] = np.append(at, work)
            print(
                f"{fineness:5g} {surface:>8} "
                + " ".join(f"{f:8.2f}" for f in at)
                + f" {work:8.2f} {wall_force:7.1e} {wall:6.1f}",
                flush=True,
            )
    reference = results[max(finenesses), "smooth"]
    print(f"difference to the reference (smooth, fineness {max(finenesses):g}):")
    for (fineness, surface), values in results.items():
        print(
            f"{fineness:5g} {surface:>8} " + " ".join(f"{d:+8.2%}" for d in values / reference - 1)
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", choices=("elastic", "plastic"))
    parser.add_argument("--fineness", type=float, nargs="+")
    parser.add_argument("--augmented", action="store_true", help="elastic: Uzawa multipliers")
    parser.add_argument("--friction", type=float, default=0.2, help="plastic: plate mu")
    parser.add_argument("--rotation", type=float, default=0.0, help="mesh turn (node spacings)")
    parser.add_argument("--kind", default="structured", choices=("structured", "gmsh"))
    args = parser.parse_args()
    if args.part == "elastic":
        elastic(args.fineness or [12, 16, 24, 32, 48], args.augmented, args.rotation, args.kind)
    else:
        plastic(args.fineness or [8, 12, 16, 24, 32], args.friction, args.rotation, args.kind)


if __name__ == "__main__":
    main()
