"""What a scene will cost before it runs: mesh sizes, steps, wall time, expected accuracy.

:func:`plan_scene` builds the mesh sizes of a scene's packing without running the solver,
then estimates the number of steps and the wall time of the run:

- explicit: the solver's own stable step (:class:`mpfem.compaction.explicit.ExplicitSetup`,
  mass scaling and target_time_step included) on the built model at the start, the loading
  (and hold) time, steps = time / step; expected steps = steps x ``EXPLICIT_STEP_GROWTH`` (the
  step shrinks as the particles flatten), wall time = expected steps x
  :func:`explicit_step_seconds` (a fixed cost per step plus a cost per element-step);
- implicit: the increments the increment control takes if every increment converges easily
  (initial increment, growth up to the largest; plus the hold increments); expected
  increments = that x ``IMPLICIT_INCREMENT_GROWTH`` (cutbacks, slow increments), wall time =
  expected increments x :func:`implicit_increment_seconds` (a power of the element count: the
  sparse direct solve grows faster than the element loops), calibrated with increments of at
  most h0 / 400; larger increments cut back (``wall_time_upper``, the largest measured ratio).

Release is not estimated (its travel is the springback, unknown before the run). The expected
accuracy of the mesh fineness is interpolated in the table of its mesh rotation
(:mod:`mpfem.mesh.accuracy`), measured on the 16-disc tetragonal Cu compact only. Units: mm, s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import packings
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.model import build_model, nominal_speed
from mpfem.contact.boundary import body_areas, contact_boundary
from mpfem.element.measures import element_measures
from mpfem.element.types import element_type_of
from mpfem.mesh import accuracy
from mpfem.mesh.accuracy import (  # noqa: F401 (the accuracy figures are part of a plan)
    DATA_DIR,
    MeasuredDataError,
    accuracy_table,
    best_charted,
    cheapest_fineness,
    expected_error,
    load_values,
    measured_values,
    read_measured,
)
from mpfem.mesh.disc import (
    DiscMesh,
    MeshParameterError,
    divisions_for_fineness,
    structured_unit_disc,
    structured_unit_disc_quad9,
)
from mpfem.mesh.multibody import half_disc, single_body_mesh
from mpfem.scene import Scene, SceneError
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions

# The measured constants (benchmark results, shipped as data files of mpfem/data that name the
# benchmark, its command line, the date and the machine; read once, on first use):
# plan_costs.json (benchmarks/bench_speed_accuracy.py, the 16-disc tetragonal Cu compact of
# examples/cu_tetragonal16.toml pressed to rho = 0.96, implicit increments <= 0.02 mm):
#   IMPLICIT_INCREMENT_COST, s, and IMPLICIT_COST_EXPONENT: implicit wall time per increment
#     t = IMPLICIT_INCREMENT_COST (elements / 1000)^IMPLICIT_COST_EXPONENT;
#   IMPLICIT_INCREMENT_GROWTH: measured implicit increments / the all-easy count;
#   CALIBRATED_LARGEST_INCREMENT (/ h0) of that calibration, and LARGE_INCREMENT_WALL_RATIO,
#     the largest measured wall-time ratio with larger increments (cutbacks);
#   TURNED_MESH_ITERATION_RATIO: Newton iterations on turned meshes over unturned ones;
#   EXPLICIT_STEP_SECONDS + EXPLICIT_ELEMENT_STEP_COST x elements: explicit wall time per step;
#   EXPLICIT_STEP_GROWTH: measured explicit steps / (loading time / first step);
# memory_costs.json (benchmarks/bench_memory.py): peak memory of a run, bytes,
#   MEMORY_BASE_BYTES + EXPLICIT_ELEMENT_BYTES or IMPLICIT_ELEMENT_BYTES x elements.
# Each file's "how" entries give the measurement behind each number.
PLAN_COSTS = (
    "IMPLICIT_INCREMENT_COST",
    "IMPLICIT_COST_EXPONENT",
    "IMPLICIT_INCREMENT_GROWTH",
    "CALIBRATED_LARGEST_INCREMENT",
    "LARGE_INCREMENT_WALL_RATIO",
    "TURNED_MESH_ITERATION_RATIO",
    "EXPLICIT_STEP_SECONDS",
    "EXPLICIT_ELEMENT_STEP_COST",
    "EXPLICIT_STEP_GROWTH",
)
MEMORY_COSTS = ("MEMORY_BASE_BYTES", "EXPLICIT_ELEMENT_BYTES", "IMPLICIT_ELEMENT_BYTES")
PLAN_COSTS_FILE = "plan_costs.json"
MEMORY_COSTS_FILE = "memory_costs.json"
# plan_notes.json: the figures the notes of ``mpfem plan`` quote, one part per measurement
# (benchmarks/bench_unit_cell.py: column cells against their compacts; bench_disc_rotation.py:
# explicit against implicit lattice runs on turned and on unturned meshes), the names of each:
PLAN_NOTES_FILE = "plan_notes.json"
PLAN_NOTE_PARTS = {
    "column_cell": (
        "tetragonal_error",
        "tetragonal_wall_ratio",
        "hcp_error",
        "hcp_wall_ratio",
        "fineness",
        "rotation",
        "wall_friction",
    ),
    "turned_explicit": ("error", "punch_speed", "fineness"),
    "achiral_explicit": ("error", "slowest_speed", "fastest_speed", "fineness"),
}


def measured_costs() -> dict[str, float]:
    """The measured constants of the plan by their names (PLAN_COSTS, MEMORY_COSTS), read
    once from mpfem/data/plan_costs.json and memory_costs.json; MeasuredDataError (a
    ValueError) naming the file if one is missing or malformed."""
    costs = load_values(
        DATA_DIR / PLAN_COSTS_FILE, "plan_costs", tuple(n.lower() for n in PLAN_COSTS)
    )
    memory = load_values(
        DATA_DIR / MEMORY_COSTS_FILE, "memory_costs", tuple(n.lower() for n in MEMORY_COSTS)
    )
    return {name.upper(): value for name, value in {**costs, **memory}.items()}


def parse_plan_notes(
    data: dict, path: str | Path, complete: bool = True
) -> dict[str, dict[str, float]]:
    """{part: {name: value}} of the content of a plan notes file (:func:`read_measured` of
    kind "plan_notes": "tables" of {"part", "measured", "values"}); MeasuredDataError naming
    the file for an unknown part, a part twice, a missing value or a non-number, and (with
    ``complete``) a missing part of PLAN_NOTE_PARTS. Errors, ratios and speeds must be >= 0."""
    tables = data.get("tables")
    if not isinstance(tables, list):
        raise MeasuredDataError(f"measured data file {path}: 'tables' must be a list")
    parts: dict[str, dict[str, float]] = {}
    for table in tables:
        part = table.get("part")
        if part not in PLAN_NOTE_PARTS:
            raise MeasuredDataError(
                f"measured data file {path}: unknown part {part!r} (expected one of "
                f"{', '.join(PLAN_NOTE_PARTS)})"
            )
        if part in parts:
            raise MeasuredDataError(f"measured data file {path}: part {part!r} twice")
        values = measured_values(table, PLAN_NOTE_PARTS[part], path)
        negative = [name for name, value in values.items() if value < 0.0]
        if negative:
            raise MeasuredDataError(
                f"measured data file {path}: part {part!r} has negative {', '.join(negative)}"
            )
        parts[part] = values
    missing = [part for part in PLAN_NOTE_PARTS if part not in parts]
    if complete and missing:
        raise MeasuredDataError(f"measured data file {path} lacks the parts {', '.join(missing)}")
    return parts


@functools.cache
def plan_notes(path: str | Path = DATA_DIR / PLAN_NOTES_FILE) -> dict[str, dict[str, float]]:
    """The measured figures of the notes of ``mpfem plan``, read once from ``path`` (default:
    mpfem/data/plan_notes.json): {part: {name: value}} with the parts and names of
    PLAN_NOTE_PARTS (errors relative, speeds mm/s, ratios and settings dimensionless);
    MeasuredDataError (a ValueError) naming the file if it is missing or malformed."""
    return parse_plan_notes(read_measured(path, "plan_notes"), path)


def __getattr__(name: str) -> object:
    """The measured constants as module attributes (``plan.EXPLICIT_STEP_GROWTH``), read on
    first use; the accuracy tables of mpfem.mesh.accuracy likewise."""
    if name in PLAN_COSTS or name in MEMORY_COSTS:
        return measured_costs()[name]
    if name in ("ACCURACY_TABLES", "REFERENCE_FINENESS"):
        return getattr(accuracy, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class MeshSizes:
    """Sizes of the multi-body mesh of a scene.

    Attributes
    ----------
    elements, nodes, segments : (N,) per particle: quads, nodes, boundary segments.
    solid_area : meshed particle area, mm^2 (the area the relative density divides).
    smallest_element_size : smallest area / longest diagonal of any element, mm (the length of
        the explicit element step).
    """

    elements: np.ndarray
    nodes: np.ndarray
    segments: np.ndarray
    solid_area: float
    smallest_element_size: float

    @property
    def n_elements(self) -> int:
        """Elements in total."""
        return int(self.elements.sum())

    @property
    def n_nodes(self) -> int:
        """Nodes in total."""
        return int(self.nodes.sum())

    @property
    def n_dofs(self) -> int:
        """Degrees of freedom in total (2 per node)."""
        return 2 * self.n_nodes

    @property
    def n_segments(self) -> int:
        """Contact boundary segments in total."""
        return int(self.segments.sum())


@dataclass(frozen=True)
class Plan:
    """The estimate of one run (see the module docstring for its basis).

    Attributes
    ----------
    scene : the scene planned.
    mesh : its mesh sizes.
    travel : punch travel of the loading, mm; travel_basis says where it comes from.
    loading_time : s of loading (travel / speed, or the curve's time to the travel).
    time_step : explicit: the solver's first step, s (safety factor included); implicit: None.
    steps : explicit steps at the first step, or implicit increments if every increment
        converges easily (loading and hold).
    expected_steps : steps x the measured ratio of real to planned steps (the explicit step
        shrinks during the run; implicit increments are cut back).
    wall_time : estimated wall time, s (expected_steps x the cost of a step).
    wall_time_upper : implicit with increments larger than those of the calibration: the wall
        time x LARGE_INCREMENT_WALL_RATIO (the largest ratio measured), s; else None.
    expected_error : interpolated largest relative pressure error of the fineness, or None
        outside the measured range.
    stable_step : explicit: the stable step at the start, s; implicit: None.
    kinetic_estimate : explicit: mpfem.compaction.quasi_static.kinetic_estimate (the kinetic energy
        of the scaled mass at the punch speed over the work of compaction); implicit: None.
    memory : estimated peak memory, bytes (memory_bytes).
    """

    scene: Scene
    mesh: MeshSizes
    travel: float
    travel_basis: str
    loading_time: float
    time_step: float | None
    steps: int
    expected_steps: int
    wall_time: float
    wall_time_upper: float | None
    expected_error: float | None
    stable_step: float | None = None
    kinetic_estimate: float | None = None
    memory: float = 0.0


def mesh_sizes(scene: Scene, packing: packings.Packing) -> MeshSizes:
    """Mesh sizes of a scene's packing by arithmetic on its particles' unit meshes (one per
    mesh kind, fineness and cut side, each built once and scaled as mesh_packing scales it),
    without meshing the packing: the counts and the smallest element length of every particle
    are its unit mesh's, its area the unit area times R^2."""
    radii = np.asarray(packing.radii, dtype=float)
    sides, which = np.unique(np.asarray(packing.cut_sides(), dtype=np.int64), return_inverse=True)
    units = [_unit_mesh(scene, int(side)) for side in sides]
    per_unit = np.array(
        [
            (
                len(u.elements),
                len(u.nodes),
                len(u.boundary),
                _unit_solid_area(scene, u, int(side)),
                _element_lengths(u.nodes[u.elements[:, :4]]).min(),
            )
            for u, side in zip(units, sides, strict=True)
        ]
    )[which.ravel()]
    return MeshSizes(
        elements=per_unit[:, 0].astype(np.int64),
        nodes=per_unit[:, 1].astype(np.int64),
        segments=per_unit[:, 2].astype(np.int64),
        solid_area=float(np.sum(radii**2 * per_unit[:, 3])),
        smallest_element_size=float(np.min(per_unit[:, 4] * radii)),
    )


def _unit_solid_area(scene: Scene, unit: DiscMesh, side: int) -> float:
    """The solid area of a unit particle as the model measures it (mpfem.compaction.model):
    inside the Catmull-Rom curves of the smooth contact on Quad4 meshes, else the elements'
    area (a Quad9's smooth contact follows its own edges)."""
    if scene.contact.surface == "smooth" and unit.elements.shape[1] == 4:
        mesh = single_body_mesh(unit, side)
        law = next(iter(scene.materials.values())).law
        return float(body_areas(contact_boundary(mesh, [law]), mesh.nodes)[0])
    element = element_type_of(2, unit.elements.shape[1])
    return float(element_measures(element, unit.nodes, unit.elements).sum())


def _unit_mesh(scene: Scene, side: int) -> DiscMesh:
    """The unit-radius mesh mesh_packing scales onto a particle of cut ``side`` (0 whole)."""
    if scene.mesh.kind == "gmsh":
        if side:
            raise MeshParameterError("half discs on mirror walls need structured meshes")
        from mpfem.mesh.gmsh_disc import gmsh_unit_disc

        return gmsh_unit_disc(float(scene.mesh.fineness), False)
    divisions = divisions_for_fineness(scene.mesh.fineness)
    if side:
        return half_disc(divisions, side)
    if scene.mesh.order == 2:
        return structured_unit_disc_quad9(*divisions)
    return structured_unit_disc(*divisions)


def _element_lengths(xe: np.ndarray) -> np.ndarray:
    """Area / longest diagonal of quads given by their corner coordinates (m, 4, 2), mm."""
    x, y = xe[..., 0], xe[..., 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    d1, d2 = xe[:, 2] - xe[:, 0], xe[:, 3] - xe[:, 1]
    return area / np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))


def loading_travel(
    scene: Scene, packing: packings.Packing, solid_area: float
) -> tuple[float, float, str]:
    """(travel mm, loading time s, basis) of the loading stage, by the solver's own program."""
    program = LoadingProgram.from_scene(
        scene, float(packing.die.height), solid_area, float(packing.die.width), nominal_speed(scene)
    )
    loading = scene.loading
    if loading.target_density is not None:
        basis = f"exact: target density {loading.target_density:g}"
    elif loading.punch_displacement is not None:
        basis = f"exact: punch displacement {loading.punch_displacement:g} mm"
    else:
        basis = f"upper bound: full density (target pressure {loading.target_pressure:g} MPa)"
    time = program.load_end_time()
    travel = program.load_displacement(time)
    if program.curve_times.size and travel < program.target_displacement:
        basis = "exact: the end of the displacement curve"
    return travel, time, basis


def implicit_increments(options: ImplicitOptions, initial_height: float, travel: float) -> int:
    """Loading increments of the increment control when every increment converges easily.

    The first increment is the initial one; each next grows by ``growth`` up to the largest;
    the last one takes the remainder (merged when below 1% of an increment, as the solver does).
    """
    initial, largest, _ = options.increments(initial_height)
    covered, increment, count = 0.0, initial, 0
    while travel - covered > 0.01 * increment and increment < largest and options.growth > 1.0:
        covered += increment
        count += 1
        increment = min(increment * options.growth, largest)
    # then constant increments: counted, not looped (1e-300 mm increments would never end)
    rest = math.ceil(min((travel - covered) / increment - 0.01, 1e300))
    return max(count + max(rest, 0), 1)


def explicit_time_steps(
    scene: Scene, packing: packings.Packing, options: ExplicitOptions, travel: float, speed: float
) -> tuple[float, float, float]:
    """The explicit solver's first time step and stable step (s) for the scene (built model,
    mass scaling included), and its kinetic_estimate for ``travel`` mm at ``speed`` mm/s.

    Raises TimeStepError (a ValueError) for a fixed time_step above the stable one, unforced."""
    from mpfem.compaction.explicit import ExplicitSetup
    from mpfem.compaction.quasi_static import kinetic_estimate

    model = build_model(scene, packing)
    setup = ExplicitSetup(model, options)
    dt, stable = setup.time_step(model, model.mesh.nodes, options)
    return float(dt), float(stable), kinetic_estimate(model, setup, speed, travel)


def memory_bytes(kind: str, elements: int) -> float:
    """Estimated peak memory (bytes) of a run of solver ``kind`` on ``elements`` quads."""
    costs = measured_costs()
    per_element = costs[
        "EXPLICIT_ELEMENT_BYTES" if kind == "explicit" else "IMPLICIT_ELEMENT_BYTES"
    ]
    return costs["MEMORY_BASE_BYTES"] + per_element * elements


def explicit_step_seconds(elements: int) -> float:
    """Measured wall time (s) of one explicit step of a model of ``elements`` quads."""
    costs = measured_costs()
    return costs["EXPLICIT_STEP_SECONDS"] + costs["EXPLICIT_ELEMENT_STEP_COST"] * elements


def implicit_increment_seconds(elements: int) -> float:
    """Measured wall time (s) of one implicit increment of a model of ``elements`` quads."""
    costs = measured_costs()
    return costs["IMPLICIT_INCREMENT_COST"] * (elements / 1000.0) ** costs["IMPLICIT_COST_EXPONENT"]


def plan_scene(scene: Scene, packing: packings.Packing) -> Plan:
    """Estimate the run of ``scene`` on ``packing`` without running it (see the module doc)."""
    options = scene.solver.options
    costs = measured_costs()
    if packing.dim != 2:
        raise SceneError("only 2D packings can be compacted so far")
    sizes = mesh_sizes(scene, packing)
    travel, time, basis = loading_travel(scene, packing, sizes.solid_area)
    hold = scene.loading.hold_time
    upper = None
    stable = kinetic = None
    if isinstance(options, ExplicitOptions):
        dt, stable, kinetic = explicit_time_steps(
            scene, packing, options, travel, nominal_speed(scene)
        )
        steps = _count((time + hold) / dt)
        expected = _count(steps * costs["EXPLICIT_STEP_GROWTH"])
        wall = expected * explicit_step_seconds(sizes.n_elements)
    else:
        dt = None
        speed = nominal_speed(scene)
        steps = implicit_increments(options, float(packing.die.height), speed * time)
        steps += options.hold_increments if hold > 0.0 else 0
        expected = math.ceil(steps * costs["IMPLICIT_INCREMENT_GROWTH"])
        wall = expected * implicit_increment_seconds(sizes.n_elements)
        if scene.mesh.rotation != 0.0:
            wall *= costs["TURNED_MESH_ITERATION_RATIO"]
        largest = options.increments(float(packing.die.height))[1] / float(packing.die.height)
        if largest > 1.01 * costs["CALIBRATED_LARGEST_INCREMENT"]:
            upper = wall * costs["LARGE_INCREMENT_WALL_RATIO"]
    return Plan(
        scene, sizes, travel, basis, time, dt, steps, expected, wall, upper,
        expected_error(scene.mesh.fineness, scene.mesh.rotation), stable, kinetic,
        memory_bytes(scene.solver.kind, sizes.n_elements),
    )  # fmt: skip


def _count(value: float) -> int:
    """``ceil(value)`` as an int, capped at 1e306 (a step of 1e-320 s gives an infinite count)."""
    return math.ceil(min(value, 1e306))


def with_fineness(scene: Scene, fineness: float, rotation: float | None = None) -> Scene:
    """The same scene at another mesh fineness (and mesh rotation, if given)."""
    mesh = dataclasses.replace(scene.mesh, fineness=fineness, accuracy=None)
    if rotation is not None:
        mesh = dataclasses.replace(mesh, rotation=rotation)
    return dataclasses.replace(scene, mesh=mesh)
