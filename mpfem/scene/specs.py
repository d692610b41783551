"""The scene as typed objects: one frozen dataclass per table, each applying its own defaults
and checks on construction (units as in the scene file: mm, MPa, s, g/cm^3).

A spec built in Python and the same table read from a scene file are the same object: the
TOML front end (:mod:`mpfem.scene.parse`) only checks the keys' names and calls these
constructors. Bad values raise :class:`SceneError` naming the table and the key.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import MISSING, asdict, dataclass, field, fields
from numbers import Integral
from pathlib import Path
from typing import Any

import tomli_w

from mpfem.material import JohnsonCook, LinearHardening, PerfectlyPlastic, PowerLaw
from mpfem.mesh.accuracy import (
    DEFAULT_FINENESS,
    best_charted,
    cheapest_fineness,
    default_rotation,
)
from mpfem.mesh.disc import (
    MeshParameterError,
    check_area_loss,
    divisions_for_fineness,
    structured_area_loss,
)
from mpfem.scene.errors import SceneError
from mpfem.scene.solver import OPTIONS, ExplicitOptions, ImplicitOptions

# law name -> (class, scene key -> constructor argument)
MATERIAL_LAWS: dict[str, tuple[type, dict[str, str]]] = {
    "power": (
        PowerLaw,
        {
            "E": "youngs_modulus",
            "nu": "poisson_ratio",
            "C": "strength_coefficient",
            "n": "hardening_exponent",
            "D": "rate_coefficient",
            "k": "rate_exponent",
        },
    ),
    "johnson_cook": (
        JohnsonCook,
        {
            "E": "youngs_modulus",
            "nu": "poisson_ratio",
            "A": "yield_stress",
            "B": "hardening_coefficient",
            "n": "hardening_exponent",
            "C": "rate_sensitivity",
            "epdot0": "reference_strain_rate",
        },
    ),
    "perfect": (
        PerfectlyPlastic,
        {"E": "youngs_modulus", "nu": "poisson_ratio", "sigma_y": "yield_stress"},
    ),
    "linear": (
        LinearHardening,
        {
            "E": "youngs_modulus",
            "nu": "poisson_ratio",
            "sigma_y": "yield_stress",
            "H": "hardening_modulus",
        },
    ),
}


def number(
    value: Any, name: str, where: str, *, low=None, high=None, low_open: bool = False
) -> float:
    """``value`` as a float, refused (naming ``[where] name``) unless a finite number (not a
    bool) within [low, high] (low excluded when ``low_open``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"[{where}] {name} must be a finite number, got {value!r}")
    value = float(value)
    if low is not None and (value < low or (low_open and value == low)):
        raise SceneError(f"[{where}] {name} must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and value > high:
        raise SceneError(f"[{where}] {name} must be <= {high}, got {value}")
    return value


def flag(value: Any, name: str, where: str) -> bool:
    """``value``, refused unless true or false."""
    if not isinstance(value, bool):
        raise SceneError(f"[{where}] {name} must be true or false, got {value!r}")
    return value


def choice(value: Any, name: str, where: str, choices: tuple[str, ...]) -> str:
    """``value``, refused unless one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise SceneError(
            f"[{where}] {name} must be one of {', '.join(map(repr, choices))}, got {value!r}"
        )
    return value


def _set(spec: Any, name: str, value: Any) -> None:
    """Store a checked or derived value on a frozen spec (inside ``__post_init__`` only)."""
    object.__setattr__(spec, name, value)


@dataclass(frozen=True)
class MaterialSpec:
    """A material of the scene: its flow-stress law (one of the classes of
    :data:`MATERIAL_LAWS`) and its mass density (g/cm^3; None where the scene gives none: the
    explicit solver and E_m need it)."""

    label: str
    law: Any
    density: float | None = None

    def __post_init__(self) -> None:
        where = f"materials.{self.label}"
        if not isinstance(self.label, str) or not self.label:
            raise SceneError(f"a material label must be a non-empty string, got {self.label!r}")
        if not any(type(self.law) is cls for cls, _ in MATERIAL_LAWS.values()):
            raise SceneError(
                f"[{where}] law must be one of {', '.join(map(repr, MATERIAL_LAWS))} (a "
                f"{', '.join(cls.__name__ for cls, _ in MATERIAL_LAWS.values())}), got {self.law!r}"
            )
        if self.density is not None:
            _set(self, "density", number(self.density, "density", where, low=0.0, low_open=True))

    @property
    def law_name(self) -> str:
        """The scene file's name of the law ("power", "johnson_cook", ...)."""
        return next(name for name, (cls, _) in MATERIAL_LAWS.items() if type(self.law) is cls)

    def table(self) -> dict[str, Any]:
        """The scene file's [materials.LABEL] table of this material: every parameter but the
        optional ones at their defaults (the rate terms of a rate-insensitive power law)."""
        name = self.law_name
        defaults = {f.name: f.default for f in fields(self.law) if f.default is not MISSING}
        out: dict[str, Any] = {"law": name}
        for key, argument in MATERIAL_LAWS[name][1].items():
            value = getattr(self.law, argument)
            if argument not in defaults or value != defaults[argument]:
                out[key] = value
        if self.density is not None:
            out["density"] = self.density
        return out


# [contact] friction_law values (ContactSpec.law_for resolves "auto")
FRICTION_LAWS = ("auto", "arctan", "stick_slip")


@dataclass(frozen=True)
class ContactSpec:
    """Contact settings (coefficients dimensionless, slip velocity mm/s).

    Friction per surface pair: ``friction`` between particles, ``punch_friction`` between
    particles and the punch faces (None given: the particle friction, as cu-packings-2d
    prescribes; the constructor stores that value), ``wall_friction`` between particles and the
    die walls. ``slip_velocity`` 0: 1% of the punch speed; ``penalty_factor``: normal penalty
    = factor x E*/h. ``surface``: the contact geometry of the particles, "smooth" (default:
    Gauss points on the C1 curves through the boundary nodes, a Quad9's own edges; its friction
    is work-conjugate, so it dissipates) or "faceted" (node-to-segment on the boundary
    polygon); see :class:`mpfem.contact.ContactSettings`.

    ``friction_law``: "arctan" (arctan-regularised Coulomb, MSC Marc's law, the one of the
    papers' implicit runs), "stick_slip" (penalty stick and Coulomb slip, the "penalty
    formulation" of Abaqus/Explicit that ti64-hvc-2d3d uses) or "auto" (default): arctan under
    the implicit solver, stick_slip under the explicit one (:meth:`law_for`). The arctan law's
    viscous slope mu p (2/pi) L / v_c is, in an explicit step, 13-38 times the node's m / dt, so
    the traction reverses every step (benchmarks/bench_friction_chatter.py: 49.5-83.8% of the
    contact points) and the turned 16-disc compact turns collectively and ends 9.4% off the
    implicit run; with stick_slip it reverses at none and agrees within 0.9%
    (benchmarks/bench_disc_rotation.py --stick-slip). The implicit solver does not converge on
    that compact with stick_slip, hence the split.
    """

    friction: float = 0.2
    wall_friction: float = 0.0
    punch_friction: float | None = None
    friction_law: str = "auto"
    slip_velocity: float = 0.0
    penalty_factor: float = 10.0
    augmented_lagrangian: bool = False
    surface: str = "smooth"

    def __post_init__(self) -> None:
        where = "contact"
        if self.punch_friction is None:
            _set(self, "punch_friction", self.friction)
        for name in ("friction", "wall_friction", "punch_friction", "slip_velocity"):
            _set(self, name, number(getattr(self, name), name, where, low=0.0))
        _set(
            self,
            "penalty_factor",
            number(self.penalty_factor, "penalty_factor", where, low=0.0, low_open=True),
        )
        choice(self.friction_law, "friction_law", where, FRICTION_LAWS)
        flag(self.augmented_lagrangian, "augmented_lagrangian", where)
        choice(self.surface, "surface", where, ("smooth", "faceted"))

    def law_for(self, solver_kind: str) -> str:
        """The friction law a run with this solver ("implicit" or "explicit") uses: the given
        one, or for "auto" arctan (implicit) or stick_slip (explicit)."""
        if self.friction_law != "auto":
            return self.friction_law
        return "stick_slip" if solver_kind == "explicit" else "arctan"


@dataclass(frozen=True)
class MeshSpec:
    """Meshing settings: fineness = diameter / element size; rotation: the turn of every
    particle mesh counter-clockwise, as a fraction of its boundary node spacing, in [0, 1).

    Rotation 0 puts a node of every structured disc mesh at 0, 90, 180 and 270 degrees: in a
    tetragonal lattice the contacts then start vertex against vertex, and node-to-segment
    contact engages there in jumps that the rho-P curve shows as steps of up to 50% at the
    same densities on every mesh (benchmarks/bench_speed_accuracy.py). A turn of a quarter
    spacing moves the contacts between nodes.

    ``order``: 1 (default) bilinear Quad4 elements, 2 biquadratic Quad9 elements of the same
    element size (structured only; both solvers, the explicit one with its F-bar element;
    :func:`mpfem.mesh.mesh_packing`): twice the boundary nodes, and every boundary edge a
    parabola through three points of the circle.

    ``accuracy`` (relative, instead of ``fineness``): the fineness is the cheapest one charted
    within it at this rotation, or at any charted rotation when none is given
    (:mod:`mpfem.mesh.accuracy`); None when the fineness was given. Both may be given only
    when they agree (as :meth:`Scene.to_toml` writes them).

    Defaults, applied by the constructor (``MeshSpec(fineness=8)`` and a scene file's
    ``fineness = 8`` give the same mesh), from the charts of :mod:`mpfem.mesh.accuracy`:
    fineness 20 and rotation 0.25, the cheapest charted setting within 2%; a fineness below 12
    and no rotation gets rotation 0, because the implicit solver stalled on turned meshes that
    coarse on its quasi-static path. The backward-Euler default no longer does (2026-12-25, the
    16-disc compact of examples/cu_tetragonal16.toml in Quad4 with the default solver, to rho
    0.95 and released: fineness 6, 8 and 10 turned by 0.25 completed in 29 / 31 / 34
    increments with 1 / 3 / 4 cutbacks, as unturned in 19 / 20 / 20); the rule stays until the
    accuracy charts are re-measured. A structured fineness whose polygon loses too much of the
    disc area is refused (gmsh meshes are checked where they are built).
    """

    fineness: float | None = None
    kind: str = "structured"
    rotation: float | None = None
    accuracy: float | None = None
    order: int = 1

    def __post_init__(self) -> None:
        where = "mesh"
        choice(self.kind, "kind", where, ("structured", "gmsh"))
        if self.order not in (1, 2) or isinstance(self.order, bool):
            raise SceneError(
                f"[mesh] order is the element order, 1 (Quad4) or 2 (Quad9), got {self.order!r}"
            )
        if self.order == 2 and self.kind != "structured":
            raise SceneError('[mesh] order = 2 (Quad9) meshes are structured: kind = "structured"')
        if self.order == 2 and self.accuracy is not None:
            raise SceneError(
                "[mesh] accuracy picks a fineness from charts measured with Quad4 meshes; give "
                "the fineness of an order = 2 mesh"
            )
        if self.fineness is not None:
            _set(self, "fineness", number(self.fineness, "fineness", where, low=2.0, high=200.0))
        if self.rotation is not None:
            _set(self, "rotation", number(self.rotation, "rotation", where, low=0.0))
            if self.rotation >= 1.0:
                raise SceneError(
                    f"[mesh] rotation is a fraction of the node spacing in [0, 1), got "
                    f"{self.rotation}"
                )
        if self.accuracy is not None:
            accuracy = number(self.accuracy, "accuracy", where, low=0.0, low_open=True, high=1.0)
            _set(self, "accuracy", accuracy)
            rotation, fineness = _setting_for(accuracy, self.kind, self.rotation)
            if self.fineness is not None and self.fineness != fineness:
                raise SceneError(
                    f"[mesh] give fineness or accuracy, not both (accuracy {accuracy:g} gives "
                    f"fineness {fineness:g} at rotation {rotation:g}, not {self.fineness:g})"
                )
            _set(self, "rotation", rotation)
            _set(self, "fineness", fineness)
        if self.fineness is None:
            _set(self, "fineness", DEFAULT_FINENESS)
        if self.rotation is None:
            _set(self, "rotation", default_rotation(self.fineness))
        if self.kind == "structured" and self.order == 1:
            _check_structured_area(self.fineness)


def _check_structured_area(fineness: float) -> None:
    """Refuse a structured fineness whose polygon loses too much of the disc area (arithmetic:
    the 4 m-gon of mpfem.mesh.disc; gmsh meshes are checked where they are built, gmsh
    fineness 2 already gives an octagon)."""
    try:
        check_area_loss(
            structured_area_loss(fineness),
            4 * divisions_for_fineness(fineness)[0],
            f"[mesh] fineness {fineness:g} (structured)",
        )
    except MeshParameterError as error:
        raise SceneError(str(error)) from None


def _setting_for(accuracy: float, kind: str, rotation: float | None) -> tuple[float, float]:
    """(rotation, fineness) of [mesh] accuracy: the cheapest charted fineness within it at
    ``rotation``, or over every charted rotation when None."""
    if kind != "structured":
        raise SceneError("[mesh] accuracy is charted for structured meshes only; give fineness")
    best = best_charted(accuracy)
    if rotation is None:
        if best is None:
            raise SceneError(
                f"[mesh] no charted mesh is within accuracy {accuracy:g}; give fineness"
            )
        return best[0], best[1]
    fineness = cheapest_fineness(accuracy, rotation)
    if fineness is None:
        hint = (
            f"; rotation = {best[0]:g} reaches it at fineness {best[1]:g} ({best[2]:.1%})"
            if best is not None
            else "; none of the charted settings does, give fineness"
        )
        raise SceneError(
            f"[mesh] no charted fineness at rotation {rotation:g} is within accuracy "
            f"{accuracy:g}{hint}"
        )
    return rotation, fineness


STOPS = ("target_density", "target_pressure", "punch_displacement")


@dataclass(frozen=True)
class LoadingSpec:
    """The loading program: stop criterion (exactly one of ``target_density`` (-),
    ``target_pressure`` (MPa), ``punch_displacement`` (mm)), punch motion, hold (s), release.

    ``punch_speed`` (mm/s) is None where the scene gives none: the run then takes the default
    of its solver (:func:`mpfem.compaction.model.nominal_speed`: 10 mm/s implicit, where the
    speed sets only the arctan slip velocity and rate effects; a quasi-static speed of the
    charts explicit, where it sets the number of steps). ``displacement_curve``: optional
    ((t_s, d_mm), ...) points with t increasing from 0, instead of a constant speed.
    """

    target_density: float | None = None
    target_pressure: float | None = None
    punch_displacement: float | None = None
    punch_speed: float | None = None
    displacement_curve: tuple[tuple[float, float], ...] = ()
    hold_time: float = 0.0
    unload: bool = True

    def __post_init__(self) -> None:
        where = "loading"
        stops = [name for name in STOPS if getattr(self, name) is not None]
        if len(stops) != 1:
            raise SceneError(
                "[loading] needs exactly one of target_density, target_pressure (MPa), "
                f"punch_displacement (mm); got {', '.join(stops) or 'none'}"
            )
        if self.target_density is not None:
            density = number(self.target_density, "target_density", where, low=0.0, low_open=True)
            if density >= 1.0:
                raise SceneError(f"[loading] target_density must be < 1, got {density}")
            _set(self, "target_density", density)
        for name in ("target_pressure", "punch_displacement", "punch_speed"):
            if getattr(self, name) is not None:
                _set(self, name, number(getattr(self, name), name, where, low=0.0, low_open=True))
        _set(self, "hold_time", number(self.hold_time, "hold_time", where, low=0.0))
        flag(self.unload, "unload", where)
        curve = self.displacement_curve
        empty = isinstance(curve, (list, tuple)) and len(curve) == 0
        _set(self, "displacement_curve", () if empty else _curve(curve))

    @property
    def stop(self) -> str:
        """The name of the stop criterion given."""
        return next(name for name in STOPS if getattr(self, name) is not None)


def _curve(value: Any) -> tuple[tuple[float, float], ...]:
    message = "[loading] displacement_curve must be [[t_s, d_mm], ...] with t increasing from 0"
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise SceneError(message)
    points = []
    for point in value:
        if not (isinstance(point, (list, tuple)) and len(point) == 2):
            raise SceneError(message)
        t, d = (number(v, "displacement_curve", "loading") for v in point)
        points.append((t, d))
    times = [t for t, _ in points]
    if times[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(times)):
        raise SceneError(message)
    return tuple(points)


@dataclass(frozen=True)
class SolverSpec:
    """Solver choice and its typed, checked controls (:mod:`mpfem.scene.solver` documents each
    key): ``options`` is an :class:`ImplicitOptions` or an :class:`ExplicitOptions`.

    ``kind`` ("implicit" or "explicit") follows from the options where only they are given;
    options None: the defaults of ``kind`` (default "implicit"); a kind that disagrees with the
    options' type is refused.
    """

    kind: str | None = None
    options: ImplicitOptions | ExplicitOptions | None = None

    def __post_init__(self) -> None:
        if self.kind is not None:
            choice(self.kind, "kind", "solver", tuple(OPTIONS))
        if self.options is None:
            _set(self, "options", OPTIONS[self.kind or "implicit"]())
        kind = next((k for k, cls in OPTIONS.items() if type(self.options) is cls), None)
        if kind is None:
            raise SceneError(
                "[solver] options must be ImplicitOptions or ExplicitOptions (see "
                f"mpfem.scene.solver), got {self.options!r}"
            )
        if self.kind is not None and self.kind != kind:
            raise SceneError(f"[solver] kind {self.kind!r} with options of kind {kind!r}")
        _set(self, "kind", kind)


@dataclass(frozen=True)
class OutputSpec:
    """Recording and checkpoint intervals: a history row every ``record_every`` steps
    (implicit) or ``record_every`` x 100 steps (explicit), a field snapshot every
    ``fields_every`` recorded rows, a checkpoint every ``checkpoint_every`` wall-clock s."""

    record_every: int = 1
    fields_every: int = 10
    checkpoint_every: float = 60.0

    def __post_init__(self) -> None:
        for name in ("record_every", "fields_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
                raise SceneError(f"[output] {name} must be a positive integer, got {value!r}")
            _set(self, name, int(value))
        _set(
            self,
            "checkpoint_every",
            number(self.checkpoint_every, "checkpoint_every", "output", low=0.0, low_open=True),
        )


@dataclass(frozen=True)
class Scene:
    """A validated scene: the packing file (mm), one :class:`MaterialSpec` per material label
    of the packing, and the settings of each table.

    ``source`` is the scene text as read, or :meth:`to_toml` of a scene built in Python
    (the run folder stores it; summaries echo it). It takes no part in comparisons: a scene
    read from a file equals the same scene built in Python.
    """

    packing_file: Path
    materials: dict[str, MaterialSpec]
    contact: ContactSpec = field(default_factory=ContactSpec)
    mesh: MeshSpec = field(default_factory=MeshSpec)
    loading: LoadingSpec | None = None
    solver: SolverSpec = field(default_factory=SolverSpec)
    output: OutputSpec = field(default_factory=OutputSpec)
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.packing_file, (str, Path)):
            raise SceneError(
                f'[packing] needs file = "PATH" (a packing JSON file), got {self.packing_file!r}'
            )
        _set(self, "packing_file", Path(self.packing_file))
        if not isinstance(self.materials, dict) or not self.materials:
            raise SceneError("[materials] is empty; give one [materials.LABEL] table per material")
        for label, spec in self.materials.items():
            if not isinstance(spec, MaterialSpec) or spec.label != label:
                raise SceneError(
                    f"[materials.{label}] must be a MaterialSpec labelled {label!r}, got {spec!r}"
                )
        if self.loading is None:
            raise SceneError(
                "[loading] needs exactly one of target_density, target_pressure (MPa), "
                "punch_displacement (mm); got none"
            )
        for name, cls in (
            ("contact", ContactSpec),
            ("mesh", MeshSpec),
            ("loading", LoadingSpec),
            ("solver", SolverSpec),
            ("output", OutputSpec),
        ):
            if not isinstance(getattr(self, name), cls):
                raise SceneError(f"[{name}] must be a {cls.__name__}, got {getattr(self, name)!r}")
        if not self.source:
            _set(self, "source", self.to_toml())

    def to_toml(self, base: str | Path | None = None) -> str:
        """The scene file text of this scene, which :func:`mpfem.scene.parse_scene` reads
        back to an equal scene (every value written, defaults included, floats as Python's
        shortest repr, which reads back to the same double). The packing path is
        written relative to ``base`` (the folder the file will lie in) where given."""
        return tomli_w.dumps(scene_tables(self, base))


def spec_fields(cls: type) -> set[str]:
    """The field names of a spec dataclass (the keys of its scene table)."""
    return {f.name for f in fields(cls)}


def scene_tables(scene: Scene, base: str | Path | None = None) -> dict[str, Any]:
    """The scene's TOML data: one dict per table, as the scene file holds them; the packing
    path relative to ``base`` where given (and below it)."""
    packing = Path(scene.packing_file)
    if base is not None:
        try:
            packing = packing.relative_to(Path(base))
        except ValueError:
            pass
    mesh = {f.name: getattr(scene.mesh, f.name) for f in fields(scene.mesh)}
    if mesh["accuracy"] is None:
        del mesh["accuracy"]
    loading = {k: v for k, v in asdict(scene.loading).items() if v is not None}
    loading["displacement_curve"] = [list(point) for point in scene.loading.displacement_curve]
    if not loading["displacement_curve"]:
        del loading["displacement_curve"]
    return {
        "packing": {"file": packing.as_posix()},
        "materials": {label: spec.table() for label, spec in scene.materials.items()},
        "contact": asdict(scene.contact),
        "mesh": mesh,
        "loading": loading,
        "solver": {"kind": scene.solver.kind, **asdict(scene.solver.options)},
        "output": asdict(scene.output),
    }
