"""Mesh convergence of the 16-disc compact by mesh kind, contact surface, rotation and solver.

Run: ``python -u benchmarks/bench_mesh_convergence.py FINENESS [FINENESS ...]
[--kind structured|gmsh] [--order 1|2] [--surface faceted|smooth]
[--rotation R] [--solver implicit|explicit] [--speed V]``
(from the repository root with the package importable, e.g. ``PYTHONPATH=.``). The last
fineness given is the reference of the difference table.

The 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml (benchmarks/cu_scene.py:
cu-packings-2d copper, mu = 0.2 between particles and on the punches, smooth wall) is pressed to
rho = 0.96 without release, implicit with increments of at most h0 / 400 = 0.02 mm (as
bench_speed_accuracy.py), or explicit (no mass scaling) at ``--speed`` mm/s (default 2000) with
the F-bar element of the implicit runs (``--element onepoint``: the explicit default, one-point
quads with hourglass control). Printed per run: elements per disc, the punch pressure (MPa) at
rho = 0.80, 0.85, 0.90, 0.95 by the density of the run's own solid area (``P``: the
meshed polygons for the faceted surface, the areas inside the curves for the smooth one) and by
the exact disc areas (``P_disc``: equal punch travel on every mesh), the wall time; then every
run's relative differences to the last one.

What it separates: the two columns differ only by the density each mesh reports, so a
difference that remains in ``P_disc`` between two finenesses is the discretisation of the discs
(the bulk elements and how many boundary nodes carry the contact), not the density measure.

Measured 2026-12-17 (2 shared cores; implicit unless said; P in MPa at rho 0.80 / 0.85 / 0.90 /
0.95; these runs were made with the same scene and loading by scripts that preceded this one):

- structured, rotation 0.25, smooth: fineness 12 (108 elements and 24 boundary nodes per
  disc) 98.0 / 223.5 / 336.3 / 484.4; 16: 114.7 / 238.2 / 349.2 / 496.4; 20: 113.7 / 240.6 /
  354.6 / 506.3; 24 (432 elements, 48 boundary nodes): 114.9 / 242.9 / 362.1 / 511.3; 32:
  117.2 / 246.3 / 362.8 / 518.7. Fineness 12 against 24: -14.7 / -8.0 / -7.1 / -5.3%; 24
  against 32: -2.0 / -1.4 / -0.2 / -1.4%.
- structured, rotation 0.25, faceted: fineness 12 P 112.8 / 247.6 / 373.3 / 534.4, P_disc
  99.7 / 220.9 / 341.8 / 479.7; 24: P 119.0 / 243.1 / 363.5 / 528.0, P_disc 106.8 / 238.8 /
  358.0 / 514.3. At equal punch travel (P_disc) the faceted fineness 12 is 6.6 / 7.5 / 4.5 /
  6.7% below its 24, and within 2.6% of the smooth fineness 12: the contact surface is not what
  moves the answer between 12 and 24. The faceted P at fineness 12 is closer to 24 (-5.2 / +1.9
  / +2.7 / +1.2%) because the polygons' area deficit (1.1% of the disc with 24 boundary nodes)
  raises the density it reports at a given travel, which offsets the soft discs.
- structured, rotation 0, smooth: 6: 134.0 / 244.9 / 283.1 / 314.4; 8: 103.8 / 261.9 / 342.1
  / 408.3; 10: 122.1 / 178.3 / 348.3 / 473.5; 12: 86.3 / 211.6 / 383.5 / 461.3; 16: 129.2 /
  269.0 / 318.4 / 515.0; 20: 122.2 / 237.7 / 371.0 / 537.4; 24: 112.1 / 250.7 / 377.4 / 487.5;
  32: 120.2 / 240.6 / 375.6 / 529.6.
  Vertex-against-vertex contacts still give steps with the smooth surface (the elements'
  boundary segments stay straight, and the patch grows a boundary node at a time).
- gmsh, smooth: fineness 12 (142 elements, 38 boundary nodes per disc) 113.5 / 236.6 / 358.9
  / 505.7; 24 (530 elements, 76 boundary nodes): 115.5 / 245.9 / 365.6 / 525.7. Fineness 12
  against 24: -1.7 / -3.8 / -1.8 / -3.8%; the gmsh 24 run against the structured 32: -1.4 /
  -0.2 / +0.8 / +1.3%.
- gmsh, faceted: fineness 12 P 123.5 / 246.8 / 369.5 / 526.1, P_disc 109.4 / 241.8 / 359.2 /
  509.5; 24: P 120.4 / 247.6 / 371.1 / 529.4, P_disc 117.5 / 245.3 / 368.4 / 524.5. Fineness
  12 against 24: P +2.6 / -0.3 / -0.4 / -0.6%, P_disc -6.9 / -1.4 / -2.5 / -2.9%.
- gmsh, smooth, fineness 12, explicit at 2000 mm/s (``--solver explicit``): with the F-bar
  element 93.9 / 219.5 / 345.0 / 491.3 (1954 s), 17.3 / 7.2 / 3.9 / 2.8% below the implicit run;
  with the one-point element (``--element onepoint``) 93.6 / 211.6 / 335.3 / 483.6 (1051 s),
  17.5 / 10.6 / 6.6 / 4.4% below. The explicit runs' arctan friction chatters
  (bench_friction_chatter.py); whether that or the punch speed lowers P is not separated here.

Measured 2026-12-24 (2 shared cores, two runs at once), Quad9 with the smooth contact on the
elements' own parabolic edges (the Quad9 contact since then):

- implicit, rotation 0.25: fineness 8 121.9 / 244.7 / 357.4 / 509.1 (22.5 s); 12 121.4 /
  246.1 / 371.5 / 515.7 (136.8 s); 16 117.8 / 249.2 / 364.7 / 520.5 (390.9 s); 24 117.3 /
  247.5 / 369.3 / 525.5 (960.5 s). Fineness 12 against 24: +3.5 / -0.5 / +0.6 / -1.9%, within
  2% at rho 0.85 / 0.90 / 0.95; 16 against 24: +0.4 / +0.7 / -1.2 / -0.9%; 8 against 24: +3.9
  / -1.1 / -3.2 / -3.1%. P and P_disc now agree (the solid area is the elements' area).
- explicit (F-bar Q9, stick / slip friction, 2000 mm/s), rotation 0.25: fineness 8 122.4 /
  248.3 / 357.3 / 509.1 (849.7 s), +0.4 / +1.5 / -0.0 / 0.0% off the implicit fineness 8;
  fineness 12 120.0 / 245.5 / 371.4 / 516.7 (2535.9 s), -1.2 / -0.2 / -0.0 / +0.2% off the
  implicit fineness 12 (and +2.3 / -0.8 / +0.6 / -1.7% off the implicit 24; the explicit 24,
  about 8 times the 12's cost, was not run).
- implicit, rotation 0: fineness 8 127.0 / 271.6 / 332.4 / 518.5 (13.0 s); 12 118.1 / 240.0 /
  384.8 / 498.6 (92.7 s); 24 117.1 / 241.0 / 360.8 / 530.2 (476.9 s). Fineness 12 against 24:
  +0.9 / -0.4 / +6.6 / -6.0%: unturned meshes still step where vertex contacts engage, so the
  turn stays needed with curved elements.

Before (2026-12-17), with the Catmull-Rom curve through the Quad9 boundary nodes:

- Quad9 (``--order 2``: biquadratic elements of the same element size, 8 m boundary nodes,
  curved edges), smooth, rotation 0.25: fineness 8 (48 elements per disc) 99.9 / 230.2 / 348.1
  / 517.9 (73.5 s); 10 (85) 109.3 / 251.5 / 356.0 / 503.6 (145.7 s); 12 (108) 125.4 / 246.0 /
  361.7 / 529.8 (228.5 s, beside the suite on the other core); 16 (192) 114.8 / 244.3 / 372.4
  / 521.0 (486.6 s); 24 (432) 116.8 / 249.5 / 372.1 / 533.8 (2114.7 s). Fineness 12 against
  24: +7.4 / -1.4 / -2.8 / -0.7%; 16 against 24: -1.7 / -2.1 / +0.1 / -2.4%. The Quad4 runs of
  this rotation repeated beside them (two runs at once on the 2 cores): fineness 12 30.2 s, 24
  161.1 s, the same pressures as above. Against the Quad9 at 24, the Quad4 at 24 is -1.6 /
  -2.6 / -2.7 / -4.2% and at 32 +0.3 / -1.3 / -2.5 / -2.8%. So the curved discs take fineness
  12 to within 2.8% of 24 where the Quad4 is 5-15% off, at 1.4 times the wall time of the
  Quad4 at 24 (the same node lattice); what is left scatters by 2-3% between finenesses (at
  rho 0.95: 518 / 504 / 530 / 521 / 534 MPa from 8 to 24) rather than falling with the mesh.
- Quad9, smooth, rotation 0: 8: 126.9 / 271.2 / 317.5 / 522.1; 10: 122.1 / 246.5 / 373.7 /
  534.5; 12: 119.2 / 236.7 / 378.4 / 488.6; 16: 120.5 / 256.6 / 383.0 / 523.8: the steps of
  vertex-against-vertex contacts remain (fineness 8 is 17% below 16 at rho 0.90), so curved
  elements do not make the turn unnecessary.

Every implicit run listed converged (with the smooth contact also the turned structured meshes
at fineness 6, 8 and 10, where the faceted contact stalls).

The structured O-grid puts 4 m nodes on the circle for m^2 + 4 m k elements (m about 0.51
fineness): a boundary spacing 1.54 times its nominal element size. gmsh spaces the boundary at
the element size. With a third of the elements of the structured fineness 24, the gmsh fineness
12 mesh comes within 4% of the converged pressures; the structured fineness 12 mesh is 5-15%
off. Neither reaches 2% at fineness 12 with the smooth contact; on both meshes the two contact
surfaces agree within 3.7% at equal punch travel, so what remains is the discretisation of the
discs, not the contact geometry.
"""

from __future__ import annotations

import argparse

import numpy as np
from cu_scene import QUIET_OUTPUT, cu_scene, timed_run

import packings

DENSITIES = (0.80, 0.85, 0.90, 0.95)
N_DISCS = 16


def run(fineness: float, args: argparse.Namespace) -> dict:
    """One run: pressures (MPa) at DENSITIES by the run's own density and the disc-area density,
    wall time (s), sizes; or ``{"failed": message}``."""
    solver = {"kind": args.solver}
    if args.solver == "implicit":
        solver["max_increment"] = 0.02
    else:
        solver["element"] = args.element
    scene = cu_scene(
        fineness,
        {"target_density": 0.96, "punch_speed": args.speed, "unload": False},
        solver,
        QUIET_OUTPUT,
        rotation=args.rotation,
        contact={"surface": args.surface},
        kind=args.kind,
        order=args.order,
    )
    packing = packings.tetragonal(n=N_DISCS, diameter=2.0, material="Cu")
    recorder, summary, wall = timed_run(scene, packing)
    if recorder is None:
        return {**summary, "wall": wall}
    pressure = recorder.column("punch_pressure_MPa")
    return {
        "P": np.interp(DENSITIES, recorder.column("relative_density"), pressure),
        "P_disc": np.interp(DENSITIES, recorder.column("relative_density_disc"), pressure),
        "wall": wall,
        "elements": summary["model"]["elements"] // N_DISCS,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fineness", type=float, nargs="+", help="last one: the reference")
    parser.add_argument("--kind", default="structured", choices=("structured", "gmsh"))
    parser.add_argument("--surface", default="faceted", choices=("faceted", "smooth"))
    parser.add_argument("--rotation", type=float, default=0.0)
    parser.add_argument("--order", type=int, default=1, choices=(1, 2), help="element order")
    parser.add_argument("--solver", default="implicit", choices=("implicit", "explicit"))
    parser.add_argument("--speed", type=float, default=None, help="explicit punch speed, mm/s")
    parser.add_argument(
        "--element", default="fbar", choices=("fbar", "onepoint"), help="explicit element"
    )
    args = parser.parse_args()
    if args.speed is None:
        args.speed = 2000.0 if args.solver == "explicit" else 1.0
    print(
        f"16-disc tetragonal Cu, {args.kind} meshes of order {args.order}, rotation "
        f"{args.rotation:g}, "
        f"{args.surface} contact, {args.solver}"
        + (f" ({args.element}) at {args.speed:g} mm/s" if args.solver == "explicit" else "")
    )
    columns = "  ".join(f"{rho:.2f}" for rho in DENSITIES)
    print(f"fineness  el/disc  P at rho {columns}  |  P_disc at rho {columns}  wall s")
    runs = {}
    for fineness in args.fineness:
        result = run(fineness, args)
        if "failed" in result:
            print(f"{fineness:8g}  FAILED after {result['wall']:.1f} s: {result['failed']}")
            continue
        runs[fineness] = result
        own = "  ".join(f"{p:6.1f}" for p in result["P"])
        disc = "  ".join(f"{p:6.1f}" for p in result["P_disc"])
        print(
            f"{fineness:8g}  {result['elements']:7d}  {own}  |  {disc}  {result['wall']:7.1f}",
            flush=True,
        )
    reference = args.fineness[-1]
    if reference not in runs:
        raise SystemExit("the reference run failed")
    print(f"differences to fineness {reference:g}, percent: P | P_disc")
    for fineness, result in runs.items():
        own = result["P"] / runs[reference]["P"] - 1.0
        disc = result["P_disc"] / runs[reference]["P_disc"] - 1.0
        print(
            f"{fineness:8g}  "
            + "  ".join(f"{100 * e:+6.2f}" for e in own)
            + "  |  "
            + "  ".join(f"{100 * e:+6.2f}" for e in disc)
        )


if __name__ == "__main__":
    main()
