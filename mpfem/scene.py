"""The scene file (TOML): packing, materials, contact, mesh, loading, solver, output.

Parsed once into frozen dataclasses; unknown tables or keys and bad values raise
:class:`SceneError` naming them. Units as everywhere at the boundary: mm, MPa, s, g/cm^3.

    [packing]
    file = "t.json"                 # packing file, relative to the scene file (mm)

    [materials.Cu]                  # one table per material label of the packing
    law = "power"                   # "power": E, nu, C, n (optional D, k)
    E = 120000.0                    # "johnson_cook": E, nu, A, B, C, n, epdot0
    nu = 0.3                        # "perfect": E, nu, sigma_y
    C = 448.0                       # "linear": E, nu, sigma_y, H
    n = 0.126                       # MPa for E, C, A, B, sigma_y, H, D; epdot0 in 1/s
    density = 8.96                  # g/cm^3 (needed by the explicit solver and E_m)

    [contact]
    friction = 0.2                  # particle-particle (and particle-punch) Coulomb coefficient
    wall_friction = 0.0             # particle-die wall coefficient
    friction_law = "arctan"         # or "stick_slip"
    slip_velocity = 0.0             # v_c of the arctan law, mm/s (0: 1% of the punch speed)
    penalty_factor = 10.0           # normal penalty = factor x E*/h
    augmented_lagrangian = false    # Uzawa iterations to bound penetration

    [mesh]
    fineness = 20                   # diameter / element size (per particle)
    kind = "structured"             # or "gmsh"
    rotation = 0.25                 # turn of each particle mesh, fraction of its node spacing
                                    # (default 0.25 from fineness 12 on, 0 below)
    # accuracy = 0.02               # instead of fineness: the cheapest charted fineness within
                                    # this relative pressure error (mpfem.mesh.accuracy)

    [loading]
    target_density = 0.95           # stop when reached; or target_pressure (MPa),
                                    # punch_displacement (mm)
    punch_speed = 10.0              # mm/s, top punch moving down
    displacement_curve = []         # optional [[t_s, d_mm], ...] instead of a constant speed
    hold_time = 0.0                 # s at the final punch position
    unload = true                   # retract until the punch force vanishes

    [solver]
    kind = "implicit"               # or "explicit"

    [output]
    record_every = 1                # history row every n steps (implicit) / n x 100 (explicit)
    fields_every = 10               # VTU snapshot every n recorded rows
    checkpoint_every = 60.0         # wall-clock seconds between checkpoints
"""

from __future__ import annotations

import itertools
import math
import os
import sys
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

from mpfem.material import JohnsonCook, LinearHardening, PerfectlyPlastic, PowerLaw
from mpfem.material.laws import MaterialParameterError
from mpfem.mesh.accuracy import (
    DEFAULT_FINENESS,
    DEFAULT_ROTATION,
    best_charted,
    cheapest_fineness,
    default_rotation,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


class SceneError(ValueError):
    """A scene file that cannot be run: unknown keys, missing keys, bad values."""


# law name -> (class, scene key -> constructor argument)
LAWS: dict[str, tuple[type, dict[str, str]]] = {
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


@dataclass(frozen=True)
class MaterialSpec:
    """A material of the scene: its flow-stress law and mass density (g/cm^3, or None)."""

    label: str
    law: Any
    density: float | None = None


@dataclass(frozen=True)
class ContactSpec:
    """Contact settings (coefficients dimensionless, slip velocity mm/s)."""

    friction: float = 0.2
    wall_friction: float = 0.0
    friction_law: str = "arctan"
    slip_velocity: float = 0.0
    penalty_factor: float = 10.0
    augmented_lagrangian: bool = False


@dataclass(frozen=True)
class MeshSpec:
    """Meshing settings: fineness = diameter / element size; rotation: the turn of every
    particle mesh counter-clockwise, as a fraction of its boundary node spacing, in [0, 1).

    Rotation 0 puts a node of every structured disc mesh at 0, 90, 180 and 270 degrees: in a
    tetragonal lattice the contacts then start vertex against vertex, and node-to-segment
    contact engages there in jumps that the rho-P curve shows as steps of up to 50% at the
    same densities on every mesh (benchmarks/bench_speed_accuracy.py). A turn of a quarter
    spacing moves the contacts between nodes.

    ``accuracy`` (relative, instead of ``fineness``): the fineness is the cheapest one charted
    within it at this rotation, or at any charted rotation when none is given
    (:mod:`mpfem.mesh.accuracy`); None when the fineness was given.

    Defaults, from the charts of :mod:`mpfem.mesh.accuracy`: fineness 20 and rotation 0.25, the
    cheapest charted setting within 2%; a scene that names a fineness below 12 and no rotation
    gets rotation 0, because the implicit solver stalls on turned meshes that coarse.
    """

    fineness: float = DEFAULT_FINENESS
    kind: str = "structured"
    rotation: float = DEFAULT_ROTATION
    accuracy: float | None = None


@dataclass(frozen=True)
class LoadingSpec:
    """The loading program: stop criterion (one of three), punch motion, hold, release."""

    target_density: float | None = None
    target_pressure: float | None = None
    punch_displacement: float | None = None
    punch_speed: float = 10.0
    displacement_curve: tuple[tuple[float, float], ...] = ()
    hold_time: float = 0.0
    unload: bool = True


@dataclass(frozen=True)
class SolverSpec:
    """Solver choice and its controls (see the solver modules for each key's meaning)."""

    kind: str = "implicit"
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class OutputSpec:
    """Recording and checkpoint intervals."""

    record_every: int = 1
    fields_every: int = 10
    checkpoint_every: float = 60.0


@dataclass(frozen=True)
class Scene:
    """A parsed, validated scene. ``source`` is the TOML text as read (echoed in summaries)."""

    packing_file: Path
    materials: dict[str, MaterialSpec]
    contact: ContactSpec
    mesh: MeshSpec
    loading: LoadingSpec
    solver: SolverSpec
    output: OutputSpec
    source: str = ""


def load_scene(path: str | os.PathLike) -> Scene:
    """Read and validate a scene file; relative packing paths are taken from its folder."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SceneError(f"cannot read scene file {path}: {e.strerror}") from None
    try:
        return parse_scene(text, base=path.parent)
    except SceneError as e:
        raise SceneError(f"{path}: {e}") from None


def parse_scene(text: str, base: str | os.PathLike = ".") -> Scene:
    """Parse scene TOML text (see the module docstring for the keys)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"not valid TOML: {e}") from None
    _known(data, {"packing", "materials", "contact", "mesh", "loading", "solver", "output"}, "")
    for required in ("packing", "materials"):
        if required not in data:
            raise SceneError(f"the scene needs a [{required}] table")
    packing = _table(data, "packing")
    _known(packing, {"file"}, "packing")
    if not isinstance(packing.get("file"), str):
        raise SceneError('[packing] needs file = "PATH" (a packing JSON file)')
    return Scene(
        packing_file=Path(base) / packing["file"],
        materials=_materials(_table(data, "materials")),
        contact=_contact(data.get("contact", {})),
        mesh=_mesh(data.get("mesh", {})),
        loading=_loading(data.get("loading", {})),
        solver=_solver(data.get("solver", {})),
        output=_output(data.get("output", {})),
        source=text,
    )


def _table(data: dict, key: str) -> dict:
    value = data[key]
    if not isinstance(value, dict):
        raise SceneError(f"[{key}] must be a table")
    return value


def _known(table: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        place = f"[{where}]" if where else "the scene"
        raise SceneError(
            f"unknown key(s) {', '.join(map(repr, unknown))} in {place}; "
            f"known: {', '.join(sorted(allowed))}"
        )


def _number(table: dict, key: str, where: str, *, low=None, high=None, low_open=False) -> float:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"[{where}] {key} must be a finite number, got {value!r}")
    value = float(value)
    if low is not None and (value < low or (low_open and value == low)):
        raise SceneError(f"[{where}] {key} must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and value > high:
        raise SceneError(f"[{where}] {key} must be <= {high}, got {value}")
    return value


def _flag(table: dict, key: str, where: str) -> bool:
    if not isinstance(table[key], bool):
        raise SceneError(f"[{where}] {key} must be true or false, got {table[key]!r}")
    return table[key]


def _choice(table: dict, key: str, where: str, choices: tuple[str, ...]) -> str:
    if table[key] not in choices:
        raise SceneError(
            f"[{where}] {key} must be one of {', '.join(map(repr, choices))}, got {table[key]!r}"
        )
    return table[key]


def _materials(table: dict) -> dict[str, MaterialSpec]:
    if not table:
        raise SceneError("[materials] is empty; give one [materials.LABEL] table per material")
    out = {}
    for label, spec in table.items():
        where = f"materials.{label}"
        if not isinstance(spec, dict):
            raise SceneError(f"[{where}] must be a table")
        if spec.get("law") not in LAWS:
            raise SceneError(f"[{where}] law must be one of {', '.join(map(repr, LAWS))}")
        cls, names = LAWS[spec["law"]]
        _known(spec, {"law", "density", *names}, where)
        optional = {f.name for f in fields(cls) if f.default is not MISSING}
        kwargs = {}
        for key, argument in names.items():
            if key in spec:
                kwargs[argument] = _number(spec, key, where)
            elif argument not in optional:
                raise SceneError(f"[{where}] law {spec['law']!r} needs {key}")
        try:
            law = cls(**kwargs)
        except MaterialParameterError as e:
            raise SceneError(f"[{where}] {e}") from None
        density = (
            _number(spec, "density", where, low=0.0, low_open=True) if "density" in spec else None
        )
        out[label] = MaterialSpec(label=label, law=law, density=density)
    return out


def _contact(table: dict) -> ContactSpec:
    where = "contact"
    _known(table, {f.name for f in fields(ContactSpec)}, where)
    kwargs: dict[str, Any] = {}
    for key in ("friction", "wall_friction", "slip_velocity"):
        if key in table:
            kwargs[key] = _number(table, key, where, low=0.0)
    if "penalty_factor" in table:
        kwargs["penalty_factor"] = _number(table, "penalty_factor", where, low=0.0, low_open=True)
    if "friction_law" in table:
        kwargs["friction_law"] = _choice(table, "friction_law", where, ("arctan", "stick_slip"))
    if "augmented_lagrangian" in table:
        kwargs["augmented_lagrangian"] = _flag(table, "augmented_lagrangian", where)
    return ContactSpec(**kwargs)


def _mesh(table: dict) -> MeshSpec:
    where = "mesh"
    _known(table, {"fineness", "kind", "rotation", "accuracy"}, where)
    kwargs: dict[str, Any] = {}
    if "fineness" in table:
        kwargs["fineness"] = _number(table, "fineness", where, low=2.0, high=200.0)
    if "kind" in table:
        kwargs["kind"] = _choice(table, "kind", where, ("structured", "gmsh"))
    if "rotation" in table:
        kwargs["rotation"] = _number(table, "rotation", where, low=0.0)
        if kwargs["rotation"] >= 1.0:
            raise SceneError(
                f"[mesh] rotation is a fraction of the node spacing in [0, 1), got "
                f"{table['rotation']}"
            )
    if "accuracy" in table:
        kwargs["accuracy"] = _number(table, "accuracy", where, low=0.0, low_open=True, high=1.0)
        kwargs["rotation"], kwargs["fineness"] = _setting_for(
            table, kwargs["accuracy"], kwargs.get("rotation")
        )
    elif "rotation" not in kwargs:
        kwargs["rotation"] = default_rotation(kwargs.get("fineness", DEFAULT_FINENESS))
    return MeshSpec(**kwargs)


def _setting_for(table: dict, accuracy: float, rotation: float | None) -> tuple[float, float]:
    """(rotation, fineness) of [mesh] accuracy: the cheapest charted fineness within it at
    ``rotation``, or over every charted rotation when None."""
    if "fineness" in table:
        raise SceneError("[mesh] give fineness or accuracy, not both")
    if table.get("kind", "structured") != "structured":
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


def _loading(table: dict) -> LoadingSpec:
    where = "loading"
    _known(table, {f.name for f in fields(LoadingSpec)}, where)
    kwargs: dict[str, Any] = {}
    stops = [k for k in ("target_density", "target_pressure", "punch_displacement") if k in table]
    if len(stops) != 1:
        raise SceneError(
            "[loading] needs exactly one of target_density, target_pressure (MPa), "
            f"punch_displacement (mm); got {', '.join(stops) or 'none'}"
        )
    if "target_density" in table:
        kwargs["target_density"] = _number(table, "target_density", where, low=0.0, low_open=True)
        if kwargs["target_density"] >= 1.0:
            raise SceneError(f"[loading] target_density must be < 1, got {table['target_density']}")
    for key in ("target_pressure", "punch_displacement", "punch_speed"):
        if key in table:
            kwargs[key] = _number(table, key, where, low=0.0, low_open=True)
    if "hold_time" in table:
        kwargs["hold_time"] = _number(table, "hold_time", where, low=0.0)
    if "unload" in table:
        kwargs["unload"] = _flag(table, "unload", where)
    if "displacement_curve" in table:
        kwargs["displacement_curve"] = _curve(table["displacement_curve"])
    return LoadingSpec(**kwargs)


def _curve(value: Any) -> tuple[tuple[float, float], ...]:
    message = "[loading] displacement_curve must be [[t_s, d_mm], ...] with t increasing from 0"
    if not isinstance(value, list) or len(value) < 2:
        raise SceneError(message)
    points = []
    for point in value:
        if not (isinstance(point, list) and len(point) == 2):
            raise SceneError(message)
        t, d = (_number({"v": v}, "v", "loading") for v in point)
        points.append((t, d))
    times = [t for t, _ in points]
    if times[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(times)):
        raise SceneError(message)
    return tuple(points)


def _solver(table: dict) -> SolverSpec:
    if "kind" in table:
        kind = _choice(table, "kind", "solver", ("implicit", "explicit"))
    else:
        kind = "implicit"
    options = {k: v for k, v in table.items() if k != "kind"}
    return SolverSpec(kind=kind, options=options)


def _output(table: dict) -> OutputSpec:
    where = "output"
    _known(table, {f.name for f in fields(OutputSpec)}, where)
    kwargs: dict[str, Any] = {}
    for key in ("record_every", "fields_every"):
        if key in table:
            value = table[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SceneError(f"[output] {key} must be a positive integer, got {value!r}")
            kwargs[key] = value
    if "checkpoint_every" in table:
        kwargs["checkpoint_every"] = _number(
            table, "checkpoint_every", where, low=0.0, low_open=True
        )
    return OutputSpec(**kwargs)
