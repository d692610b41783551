"""``mpfem plan``: mesh sizes, steps, wall time and expected accuracy of a scene, not run."""

from __future__ import annotations

import argparse
import textwrap
from typing import TYPE_CHECKING

import packings
from mpfem.mesh.disc import MeshParameterError
from mpfem.scene import SceneError, load_scene

if TYPE_CHECKING:
    from mpfem.plan import Plan


def add_plan_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``mpfem plan``."""
    p = sub.add_parser(
        "plan",
        help="estimate the size, steps and wall time of a scene without running it",
        description="Load a scene (TOML) and its packing, build the mesh sizes and estimate the "
        "steps and wall time of the run (loading and hold; release not included) and the "
        "expected accuracy of its mesh fineness. Nothing is run or written.",
    )
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument(
        "--accuracy",
        type=float,
        default=0.02,
        help="relative pressure error the suggested fineness must stay within (default 0.02)",
    )


def run_plan(args: argparse.Namespace) -> None:
    """Print the plan of a scene."""
    if not 0.0 < args.accuracy < 1.0:
        raise SceneError(f"--accuracy must lie in (0, 1), got {args.accuracy:g}")
    from mpfem import plan  # the solver's modules load only for this command

    scene = load_scene(args.scene)
    packing = packings.load(scene.packing_file)
    _check_model_fits(scene, packing)
    result = plan.plan_scene(scene, packing)
    if packing.cut_sides().any():  # half discs: unturned meshes only
        cheapest = plan.cheapest_fineness(args.accuracy, 0.0)
        same = cheapest is None or cheapest == scene.mesh.fineness
        setting = None if same else (0.0, cheapest)
    else:
        setting = suggested_setting(scene.mesh.fineness, scene.mesh.rotation, args.accuracy)
    suggested, why_not = None, None
    if setting is not None:
        rotation, fineness = setting
        try:
            suggested = plan.plan_scene(plan.with_fineness(scene, fineness, rotation), packing)
        except MeshParameterError:  # e.g. an odd core division count for half discs
            suggested = None
        except SceneError as error:
            # the suggested mesh holds more solid area, so it starts denser: a target density
            # just above the scene's start can lie below the suggestion's. The scene itself
            # (planned above, on its own mesh) is what runs.
            why_not = (
                f"  the suggested fineness {fineness:g}, rotation {rotation:g} is not costed: "
                f"{error}"
            )
    print(format_plan(result, args.accuracy, suggested))
    if why_not:
        print(why_not)
    info = packings.detect_lattice(packing)
    notes = (
        lattice_warning(info, packing, scene.mesh.rotation),
        chirality_note(
            info, scene.mesh.rotation, scene.solver.kind, scene.contact.law_for(scene.solver.kind)
        ),
        cell_note(info, packing),
        order_note(scene.mesh.order),
        dynamics_note(scene),
        surface_note(scene),
    )
    for note in notes:
        if note:
            print(note)


def _check_model_fits(scene, packing: packings.Packing) -> None:
    """An explicit plan builds the model (for its stable step): refuse where the model alone,
    at the explicit solver's measured bytes per element, would not fit in the memory
    available (the sizes come from arithmetic; nothing is built before this check)."""
    from mpfem import plan
    from mpfem.preflight import available_memory

    if scene.solver.kind != "explicit" or packing.dim != 2:
        return
    sizes = plan.mesh_sizes(scene, packing)
    memory, available = plan.memory_bytes("explicit", sizes.n_elements), available_memory()
    if available is not None and memory > available:
        raise SceneError(
            f"planning this explicit run builds its model ({sizes.n_elements} elements) for the "
            f"stable step: about {memory / 1e9:.1f} GB (estimate), and {available / 1e9:.1f} GB "
            "is available; plan a smaller packing or a coarser mesh"
        )


def _short_e(value: float) -> str:
    """``value`` in two-digit scientific notation without exponent padding (2.0e-4)."""
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def cell_note(info: packings.LatticeInfo | None, packing: packings.Packing) -> str | None:
    """The symmetry cell a lattice packing (``info``: its detect_lattice result) reduces to,
    with its measured accuracy and cost (the "column_cell" part of mpfem/data/plan_notes.json,
    written by benchmarks/bench_unit_cell.py); None for anything else, and for a cell."""
    if info is None or "unit_cell_of" in packing.meta:
        return None
    from mpfem import plan

    cell = plan.plan_notes()["column_cell"]
    hcp = f"within {_short_e(cell['hcp_error'])}"
    hcp_cost = f"1/{cell['hcp_wall_ratio']:g}"
    if info.kind == "hcp" and info.variant != "mirror walls":
        return (
            "note: a box-fitted HCP has no symmetry cell (its walls are no mirror planes); the "
            "mirror-walled HCP\n  ('mpfem pack hcp --mirror-walls') reduces to a column of half "
            f"discs: {hcp} of its pressure at {hcp_cost}\n  of the wall time (measured, "
            "benchmarks/bench_unit_cell.py)"
        )
    measured = (
        f"{hcp} of the compact's pressure at {hcp_cost} of its wall time (4 rows of 5)"
        if info.kind == "hcp"
        else f"within {_short_e(cell['tetragonal_error'])} of the compact's pressure at "
        f"1/{cell['tetragonal_wall_ratio']:g} of its wall time (4 x 4)"
    )
    return (
        f"note: the packing is a {info.kind} lattice ({info.variant}); its column cell "
        "('mpfem pack cell PACKING -o cell.json')\n  keeps the friction and ran "
        f"{measured},\n  measured at fineness {cell['fineness']:g}, [mesh] rotation = "
        f"{cell['rotation']:g}, wall_friction = {cell['wall_friction']:g} "
        "(benchmarks/bench_unit_cell.py)"
    )


def dynamics_note(scene) -> str | None:
    """The caveat of an implicit plan with backward Euler (the default; None otherwise): the
    increment and wall-time tables were measured on the quasi-static path, on lattices, and
    a packing that rearranges takes many more increments."""
    if scene.solver.kind != "implicit" or scene.solver.options.dynamics != "backward_euler":
        return None
    text = (
        'note: [solver] dynamics = "backward_euler": the increments and wall time above come '
        "from quasi-static runs of lattices; where particles rearrange, backward Euler cuts "
        "its increments back to follow them: the 65-disc random Cu packing (seed 1, fineness "
        "12, 7020 Quad4, smooth contact, to rho 0.97 and released) plans 15 increments and "
        "about 10 s (up to 185 s) and took 298 increments, 2837 Newton iterations and 469.5 s "
        "(benchmarks/bench_compaction_random65.py)"
    )
    return textwrap.fill(text, width=100, subsequent_indent="  ")


def surface_note(scene) -> str | None:
    """The caveat of a plan with the smooth contact on Quad4 meshes (None otherwise; a Quad9
    plan has its own note): the accuracy and cost tables were measured with faceted contact."""
    if scene.contact.surface != "smooth" or scene.mesh.order != 1:
        return None
    text = (
        'note: [contact] surface = "smooth": the expected accuracy and the cost tables above '
        "were measured with the faceted contact; the smooth one costs 1.6 times per contact "
        "evaluation, 1.16 times per whole explicit step, and an implicit increment took 0.55 "
        "times as long (fineness 12, benchmarks/bench_contact_cost.py)"
    )
    return textwrap.fill(text, width=100, subsequent_indent="  ")


def order_note(order: int) -> str | None:
    """The caveat of a plan of second-order meshes (None for order 1): its wall time and
    memory come from tables measured with Quad4 elements, scaled by the element count."""
    if order == 1:
        return None
    text = (
        "note: [mesh] order = 2: the wall time and memory above are Quad4 figures scaled by the "
        "element count, and they underestimate Quad9 runs by far: the main job "
        "(examples/cu_tetragonal16.toml, 1360 Quad9 with the smooth contact) plans about 2 s "
        "and took 109 s for 50 increments and 471 Newton iterations; a Quad9 (9 Gauss points, "
        "18 DOFs) took 5.7 times the wall time per element of a Quad4 on the 16-disc compact "
        "(benchmarks/bench_mesh_convergence.py: Quad9 at fineness 12, 228.5 s, against Quad4 at "
        "24, 161.1 s for 4 times the elements); an "
        "explicit Quad9 step (F-bar, 9 Gauss points) took 4.9 times a one-point Quad4 step of "
        "as many elements (2 x 2 compact at fineness 6: 1.23 against 0.25 ms; the step count "
        "above is the Quad9's own stable step)"
    )
    return textwrap.fill(text, width=100, subsequent_indent="  ")


def chirality_note(
    info: packings.LatticeInfo | None, rotation: float, kind: str, law: str = "arctan"
) -> str | None:
    """A note for an explicit run of a lattice (``info``: its detect_lattice result) on turned
    meshes with the arctan friction law (``law``: the run's resolved friction law,
    ContactSpec.law_for): the turned meshes are chiral and the explicit run turns the discs
    collectively (the "turned_explicit" and "achiral_explicit" parts of
    mpfem/data/plan_notes.json, written by benchmarks/bench_knobs.py and
    benchmarks/bench_disc_rotation.py --achiral); None otherwise. With the stick / slip law the
    discs do not turn (benchmarks/bench_disc_rotation.py --stick-slip): the turn went with the
    arctan law's chatter."""
    if info is None or kind != "explicit" or rotation == 0.0 or law != "arctan":
        return None
    from mpfem import plan

    notes = plan.plan_notes()
    turned, achiral = notes["turned_explicit"], notes["achiral_explicit"]
    return (
        f"note: explicit run of a {info.kind} lattice on turned meshes: the turn makes every "
        "disc mesh chiral and explicit runs\n  turn the discs collectively, which the implicit "
        f"solver does not (16-disc tetragonal, fineness {turned['fineness']:g}: "
        f"{turned['error']:.1%} off the\n  implicit P at {turned['punch_speed']:g} mm/s, "
        "benchmarks/bench_knobs.py; unturned, mirror-symmetric meshes: within "
        f"{achiral['error']:.1%} at\n  {achiral['slowest_speed']:g}-"
        f"{achiral['fastest_speed']:g} mm/s, benchmarks/bench_disc_rotation.py --achiral)"
    )


def lattice_warning(
    info: packings.LatticeInfo | None, packing: packings.Packing, rotation: float
) -> str | None:
    """A note for a lattice packing (``info``: its detect_lattice result) meshed unturned (its
    contacts start vertex against vertex, so P(rho) rises in steps); None otherwise."""
    if info is None or rotation != 0.0:
        return None
    remedy = (
        "half discs on mirror walls cannot be turned,\n  so this packing keeps them"
        if packing.cut_sides().any()
        else "rotation = 0.25 removes them (the implicit solver\n  needs fineness >= 12 on "
        "turned meshes)"
    )
    return (
        f"note: the packing is a {info.kind} lattice and [mesh] rotation is 0: its contacts start "
        "vertex against vertex and P(rho) rises\n  in steps of up to 50% whose densities move "
        f"with the mesh; {remedy}"
    )


def suggested_setting(
    fineness: float, rotation: float, accuracy: float
) -> tuple[float, float] | None:
    """(rotation, fineness) to suggest instead of the scene's: the cheapest charted setting
    within ``accuracy`` (relative) when it differs from the scene's; None otherwise."""
    from mpfem import plan

    best = plan.best_charted(accuracy)
    if best is None:
        return None
    best_rotation, best_fineness, _ = best
    if (best_rotation, best_fineness) == (rotation, fineness):
        return None
    return best_rotation, best_fineness


def _range(values) -> str:
    low, high = int(values.min()), int(values.max())
    return f"{low}" if low == high else f"{low}-{high}"


def format_plan(result: Plan, accuracy: float, suggested: Plan | None = None) -> str:
    """The plan as text: sizes, the labelled estimate and its basis, accuracy, suggestion
    (``suggested``: the plan of the same scene at the suggested fineness, if another)."""
    from mpfem import plan
    from mpfem.compaction.quasi_static import QUASI_STATIC_ESTIMATE_LIMIT

    mesh, scene = result.mesh, result.scene
    lines = [
        f"mesh: fineness {scene.mesh.fineness:g} ({scene.mesh.kind}), {len(mesh.elements)} "
        "particles",
        f"  per particle: {_range(mesh.elements)} elements, {_range(mesh.nodes)} nodes, "
        f"{_range(2 * mesh.nodes)} DOFs, {_range(mesh.segments)} boundary segments",
        f"  in total:     {mesh.n_elements} elements, {mesh.n_nodes} nodes, {mesh.n_dofs} DOFs, "
        f"{mesh.n_segments} boundary segments",
        f"  smallest element size (area / longest diagonal): {mesh.smallest_element_size:.4g} mm",
        f"punch travel {result.travel:.6g} mm ({result.travel_basis}), loading time "
        f"{result.loading_time:.6g} s, hold {scene.loading.hold_time:g} s",
    ]
    if result.time_step is not None:
        seconds = plan.explicit_step_seconds(mesh.n_elements)
        lines += [
            f"ESTIMATE (explicit): about {result.expected_steps} steps, wall time about "
            f"{_duration(result.wall_time)}",
            f"  basis: {result.steps} steps of the first stable step {result.time_step:.4e} s "
            "(the solver's,",
            f"  mass scaling included) x {plan.EXPLICIT_STEP_GROWTH:g} as the step shrinks; "
            f"{seconds:.3g} s per step =",
            f"  {plan.EXPLICIT_STEP_SECONDS:.3g} s + {plan.EXPLICIT_ELEMENT_STEP_COST:.3g} s x "
            "elements (measured, 2 cores)",
        ]
    else:
        seconds = plan.implicit_increment_seconds(mesh.n_elements)
        lines += [
            f"ESTIMATE (implicit): about {result.expected_steps} increments, wall time about "
            f"{_duration(result.wall_time)}",
            f"  basis: {result.steps} increments if all converge easily x "
            f"{plan.IMPLICIT_INCREMENT_GROWTH:g} (cutbacks);",
            f"  {seconds:.3g} s per increment = {plan.IMPLICIT_INCREMENT_COST:.3g} s x "
            f"(elements / 1000)^{plan.IMPLICIT_COST_EXPONENT:.2f}",
            "  (measured, 2 cores, increments <= h0 / 400)",
        ]
        if scene.mesh.rotation != 0.0:
            lines.append(
                f"  x {plan.TURNED_MESH_ITERATION_RATIO:g} for the turned mesh (its Newton "
                "iterations, measured)"
            )
        if result.wall_time_upper is not None:
            lines.append(
                "  larger increments cut back: measured up to "
                f"{plan.LARGE_INCREMENT_WALL_RATIO:g}x this (h0 / 40, fineness 20): about "
                f"{_duration(result.wall_time_upper)}"
            )
    lines.append("  release not included (its travel is the springback)")
    per_element = (
        plan.EXPLICIT_ELEMENT_BYTES if result.time_step is not None else plan.IMPLICIT_ELEMENT_BYTES
    )
    lines.append(
        f"memory: about {result.memory / 1e6:.0f} MB (estimate: {plan.MEMORY_BASE_BYTES / 1e6:.0f}"
        f" MB + {per_element / 1e3:.3g} kB x elements, measured peaks)"
    )
    if result.kinetic_estimate is not None:
        lines.append(
            f"quasi-static: the scaled mass at the punch speed carries about "
            f"{result.kinetic_estimate:.2g} of the work of compaction (estimate; refused above "
            f"{QUASI_STATIC_ESTIMATE_LIMIT:g})"
        )
    lines += _accuracy_lines(result, accuracy)
    if suggested is not None:
        lines.append(
            f"  at fineness {suggested.scene.mesh.fineness:g}, rotation "
            f"{suggested.scene.mesh.rotation:g}: {suggested.mesh.n_elements} elements, wall time "
            f"about {_duration(suggested.wall_time)} (estimate)"
        )
    return "\n".join(lines)


def _accuracy_lines(result: Plan, accuracy: float) -> list[str]:
    from mpfem import plan

    rotation = result.scene.mesh.rotation
    table = plan.accuracy_table(rotation)
    if not table:
        lines = [f"expected accuracy: mesh rotation {rotation:g} was not charted"]
    else:
        measured = sorted(table)
        where = (
            f"  (measured on the 16-disc tetragonal Cu compact, implicit, increments <= 0.02 mm, "
            f"rotation {rotation:g},\n  fineness {measured[0]:g}-{measured[-1]:g} against "
            f"{plan.REFERENCE_FINENESS:g})"
        )
        if result.expected_error is None:
            lines = ["expected accuracy: outside the measured range", where]
        else:
            lines = [
                f"expected accuracy: largest punch-pressure error about "
                f"{result.expected_error:.1%} at rho = 0.80-0.95, interpolated",
                where,
            ]
        cheapest = plan.cheapest_fineness(accuracy, rotation)
        if cheapest is None:
            lines.append(f"no measured fineness at rotation {rotation:g} is within {accuracy:.1%}")
        else:
            lines.append(
                f"cheapest measured fineness within {accuracy:.1%} at rotation {rotation:g}: "
                f"{cheapest:g} (error {table[cheapest]:.1%} there)"
            )
    best = plan.best_charted(accuracy)
    if best is not None and best[0] != rotation:
        lines.append(
            f"cheapest measured setting within {accuracy:.1%}: [mesh] rotation = {best[0]:g}, "
            f"fineness = {best[1]:g} (error {best[2]:.1%})"
        )
    return lines


def _duration(seconds: float) -> str:
    if seconds < 120.0:
        return f"{seconds:.0f} s"
    if seconds < 7200.0:
        return f"{seconds / 60.0:.0f} min"
    return f"{seconds / 3600.0:.1f} h"
